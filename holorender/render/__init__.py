"""The renderer, split the way light flows: camera, shapes, materials, lights, integrator, film.

``render(spheres, settings)`` is the entry point; ``save_image`` writes its result.
"""

from .film import save_image
from .renderer import RenderResult, render, save_result

__all__ = ["render", "RenderResult", "save_image", "save_result"]
