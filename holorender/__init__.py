"""holorender: path-traced images made solely of spheres.

    import holorender as hr
    scene = hr.load_scene("scenes/palm.toml", spp=128)     # a source, its settings, overrides
    result = hr.render(scene)                              # path-traced on the CPU
    result.save("palm.exr")                                # EXR with AOV layers, or PNG

Everything the ``holorender`` command does is here: :func:`load_scene`, :func:`spherize`,
:func:`render`, :func:`render_batch` and :func:`figure`, :func:`turntable` and :func:`video`,
:func:`animate` (a film of a simulation's frames), :func:`convert`,
and the :mod:`holorender.app.golden` checks; :func:`show` is ``holorender view`` in a
notebook (a widget that orbits and refines). The names are imported when first used, so that
``import holorender.formats`` (the file readers) does not load the renderer.

The package's folders are the pipeline's stages, from the bottom up: :mod:`.core` (the
sphere set and the settings), :mod:`.sources` (objects, meshes, point clouds and atoms
becoming spheres), :mod:`.formats` (the files they are read from and written to),
:mod:`.renderer` (Mitsuba), :mod:`.anim` (orbits, frames, videos), :mod:`.app` (what a
command does), :mod:`.view` (the interactive viewer) and :mod:`.cli` (the command).
"""

import importlib

from . import _moved

__version__ = "0.1.0"

# public name -> the module that defines it
_EXPORTS = {
    "InputError": "errors",
    "TLS": "app.cluster",
    "SphereSet": "core.spheres",
    "MATERIAL_PRESETS": "core.spheres",
    "Mesh": "sources.mesh",
    "RenderSettings": "core.config",
    "load_spheres": "app.scene",
    "save_spheres": "formats",
    "RenderResult": "renderer.passes",
    "save_image": "renderer.film",
    "read_exr": "renderer.film",
    "Scene": "app.scene",
    "load_scene": "app.scene",
    "spherize": "app.scene",
    "convert": "app.scene",
    "render": "app.stills",
    "render_batch": "app.stills",
    "figure": "app.stills",
    "turntable": "app.turntable",
    "video": "app.turntable",
    "animate": "app.film",
    "show": "view.widget",
}

__all__ = sorted(_EXPORTS) + ["golden", "__version__"]

_moved.install(__name__)


def __getattr__(name):
    if name == "golden":
        return importlib.import_module(".app.golden", __name__)
    if name not in _EXPORTS:
        raise AttributeError(f"module 'holorender' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    globals()[name] = value  # the next access is a plain lookup
    return value


def __dir__():
    return __all__
