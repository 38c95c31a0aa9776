"""SphereSet + RenderSettings -> a loaded Mitsuba scene, for either backend.

The fast path puts every sphere into one ``ellipsoids`` shape colored by the
``sphere_color`` texture and renders it with ``holorender_path``; the reference path
gives each sphere its own ``sphere`` shape and renders with Mitsuba's stock ``path``.
Everything else -- camera, lights, floor, film -- is the same dict for both.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mitsuba as mi
import numpy as np

from ..spheres import SphereSet
from . import integrator as integrator_plugin
from . import texture as texture_plugin
from .camera import camera_pose, sensor_dict
from .lights import lighting_dicts
from .materials import material_dict
from .shapes import ellipsoids_dict, ground_plane_dict, sphere_dicts

# z-up data turned into holorender's y-up frame: (x, y, z) -> (x, z, -y), a proper rotation
Z_UP_TO_Y_UP = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], dtype=np.float64)


def to_y_up(points: np.ndarray, up: str) -> np.ndarray:
    """Points ``(..., 3)`` in the y-up frame the renderer uses."""
    return points if up == "y" else points @ Z_UP_TO_Y_UP.T


@functools.lru_cache(maxsize=None)
def register_plugins(variant: str) -> None:
    """Register holorender's Python plugins once for each variant that uses them."""
    texture_plugin.register()
    integrator_plugin.register()


@dataclass
class BuiltScene:
    """A loaded scene and what the film needs to know about it."""
    scene: "mi.Scene"
    has_alpha: bool            # the film carries an alpha channel
    background: object         # "environment", "transparent" or an RGB triple to composite
    aov_names: list[str]       # AOV channels the integrator writes, in order


def build_scene(spheres: SphereSet, settings, backend: str, pass_spp: int) -> BuiltScene:
    """Load the Mitsuba scene for ``spheres`` under ``settings`` on a resolved ``backend``.

    The variant (``llvm_ad_rgb`` or ``scalar_rgb``) must already be selected.
    """
    holodeck = settings.look == "holodeck"
    centers = to_y_up(spheres.centers.astype(np.float64), settings.up).astype(np.float32)
    view = settings
    if settings.up != "y":
        view = settings.replace(
            look_from=None if settings.look_from is None else tuple(to_y_up(np.array(settings.look_from), "z")),
            look_at=None if settings.look_at is None else tuple(to_y_up(np.array(settings.look_at), "z")))
    placed = SphereSet(centers, spheres.radii, spheres.colors)
    center, radius = placed.bounding_sphere()
    origin, target = camera_pose(center, radius, view)

    # Film: alpha whenever the background is not the visible environment
    # The holodeck glows in the dark: black unless a background is asked for
    background = (0.0, 0.0, 0.0) if holodeck and settings.background == "environment" else settings.background
    has_alpha = background != "environment"
    film = {"type": "hdrfilm", "width": settings.width, "height": settings.height,
            "pixel_format": "rgba" if has_alpha else "rgb", "component_format": "float32",
            "rfilter": {"type": "box"}}
    sampler = {"type": settings.sampler, "sample_count": pass_spp}
    scene = {"type": "scene",
             "camera": sensor_dict(mi, origin, target, view, film, sampler, radius)}

    # Lights: none in the holodeck, where the spheres themselves glow
    if not holodeck:
        scene.update(lighting_dicts(mi, settings.lighting, center, radius, settings.azimuth))
    # A floor by default, except in the holodeck and behind a transparent background
    if settings.ground if settings.ground is not None else not holodeck and background != "transparent":
        floor = float(placed.bounds[0][1])
        scene["ground"] = ground_plane_dict(mi, floor, center, radius)

    material = "black" if holodeck else settings.material
    emission = spheres.colors if holodeck else None
    # Hide the environment behind a background; the holodeck has none (and Mitsuba's path
    # would hide the glowing spheres too)
    hide = background != "environment" and not holodeck
    if backend == "fast":
        register_plugins(mi.variant())
        albedo = mi.load_dict({"type": texture_plugin.PLUGIN})
        albedo.set_colors(spheres.colors)
        scene["spheres"] = ellipsoids_dict(mi, centers, spheres.radii, material_dict(material, albedo))
        integrator = {"type": integrator_plugin.PLUGIN, "max_depth": settings.max_depth,
                      "hide_emitters": hide}
    else:
        scene.update(sphere_dicts(centers, spheres.radii, spheres.colors, material, emission))
        integrator = {"type": "path", "max_depth": settings.max_depth, "hide_emitters": hide}
    scene["integrator"] = integrator
    loaded = mi.load_dict(scene)

    aov_names = []
    if backend == "fast":
        shape = next(s for s in loaded.shapes() if s.id() == "spheres")
        loaded.integrator().set_spheres(shape, centers, spheres.radii, spheres.colors, emission)
        aov_names = list(loaded.integrator().aov_names())
    return BuiltScene(loaded, has_alpha, background, aov_names)
