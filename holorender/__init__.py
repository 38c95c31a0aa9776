"""holorender: path-traced images made solely of spheres.

    import holorender as hr
    spheres = hr.load_spheres("scenes/palm.scf")
    result = hr.render(spheres, hr.RenderSettings(width=800, height=600, spp=128))
    hr.save_image("palm.png", result.rgb, result.alpha, result.aovs)
"""

from .config import RenderSettings
from .errors import InputError
from .formats import read_spheres as load_spheres
from .formats import write_spheres as save_spheres
from .render import RenderResult, render, save_image
from .spheres import SphereSet

__version__ = "0.1.0"

__all__ = ["RenderSettings", "InputError", "SphereSet", "RenderResult", "load_spheres",
           "save_spheres", "render", "save_image", "__version__"]
