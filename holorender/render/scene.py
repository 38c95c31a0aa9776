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
from .materials import material_dict, paper_ground_dict
from .shapes import ellipsoids_dict, ground_plane_dict, sphere_dicts

# z-up data turned into holorender's y-up frame: (x, y, z) -> (x, z, -y), a proper rotation
Z_UP_TO_Y_UP = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], dtype=np.float64)


def to_y_up(points: np.ndarray, up: str) -> np.ndarray:
    """Points ``(..., 3)`` in the y-up frame the renderer uses."""
    return points if up == "y" else points @ Z_UP_TO_Y_UP.T


def scene_unit(radii: np.ndarray) -> float:
    """The length that becomes 1 in the Mitsuba scene: the median radius.

    Mitsuba's ``ellipsoids`` shape solves its ray-sphere quadratic from a point it means to
    be the ray's closest approach to the center, but it divides by ``|d|`` where
    ``|d|^2`` is due (``d``: the direction in the unit-sphere frame, of length 1 / radius).
    The point is right only for radius 1; elsewhere float32 cancellation shifts hits and
    loses small spheres seen from afar. In units of the median radius every sphere of a
    one-radius set is exact, and mixed radii stay near 1.
    """
    return float(np.median(radii))


def _to_scene(point, up: str, unit: float):
    """A point given in the data's axes and units, in the scene's (y up, ``unit`` long)."""
    return None if point is None else tuple(to_y_up(np.asarray(point, float), up) / unit)


def sphere_material(settings) -> str:
    """The material preset the spheres get under ``settings``: ``black`` in the holodeck
    (they only glow), the paper look's own ``paper`` for the default ``matte``."""
    if settings.look == "holodeck":
        return "black"
    if settings.look == "paper" and settings.material == "matte":
        return "paper"
    return settings.material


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
    shadow_catcher: bool       # the floor is a shadow catcher: its AOVs follow the others
    unit: float                # one scene unit in the data's units (see scene_unit)
    # the scene's own frame (y up, in units): the spheres, and what the camera framed
    centers: np.ndarray        # float32 (N, 3)
    radii: np.ndarray          # float32 (N,)
    frame_center: np.ndarray   # (3,) the center the camera was framed on
    frame_radius: float        # the radius it was framed to fit
    view: object               # the settings with look_from, look_at, distance in units


def build_scene(spheres: SphereSet, settings, backend: str, pass_spp: int) -> BuiltScene:
    """Load the Mitsuba scene for ``spheres`` under ``settings`` on a resolved ``backend``.

    The variant (``llvm_ad_rgb`` or ``scalar_rgb``) must already be selected.
    """
    holodeck = settings.look == "holodeck"
    paper = settings.look == "paper"
    unit = scene_unit(spheres.radii)
    centers = (to_y_up(spheres.centers.astype(np.float64), settings.up) / unit).astype(np.float32)
    radii = spheres.radii / np.float32(unit)
    view = settings.replace(
        look_from=_to_scene(settings.look_from, settings.up, unit),
        look_at=_to_scene(settings.look_at, settings.up, unit),
        distance=None if settings.distance is None else settings.distance / unit)
    placed = SphereSet(centers, radii, spheres.colors)
    lo, _ = placed.bounds
    center, radius = placed.bounding_sphere()
    if settings.frame_to is not None:  # one camera for many sphere sets (a batch, a grid)
        center = np.asarray(_to_scene(settings.frame_to[:3], settings.up, unit), np.float64)
        radius = float(settings.frame_to[3]) / unit
    origin, target = camera_pose(center, radius, view)

    # The holodeck glows in the dark: black unless a background is asked for. The paper
    # figure on the fast path is its shadow catcher's over white (see below). The film has
    # alpha whenever the background is not the visible environment.
    background = settings.background
    if holodeck and background == "environment":
        background = (0.0, 0.0, 0.0)
    if paper and background == "environment" and backend == "fast":
        background = (1.0, 1.0, 1.0)
    has_alpha = background != "environment"
    film = {"type": "hdrfilm", "width": settings.width, "height": settings.height,
            "pixel_format": "rgba" if has_alpha else "rgb", "component_format": "float32",
            "rfilter": {"type": "box"}}
    sampler = {"type": settings.sampler, "sample_count": pass_spp}
    scene = {"type": "scene",
             "camera": sensor_dict(mi, origin, target, view, film, sampler, radius)}

    # Lights: none in the holodeck, where the spheres themselves glow; the paper look has its
    # own (a big soft light above and a white sky, the figure's backdrop)
    if not holodeck:
        scene.update(lighting_dicts(mi, "paper" if paper else settings.lighting, center, radius,
                                    settings.azimuth))
    # A floor by default, except in the holodeck and behind a transparent background. On the
    # fast path the paper look's floor is a shadow catcher: only its shadow shows, over
    # white, a color or nothing. The reference path has no catcher: its white figure has a
    # white floor under a white sky, clipping to the backdrop where no shadow darkens it.
    catcher = paper and backend == "fast" and settings.ground is not False
    ground = settings.ground
    if ground is None:
        ground = not holodeck and background != "transparent"
    if ground or catcher:
        scene["ground"] = ground_plane_dict(mi, float(lo[1]), center, radius)
        if paper:  # white, so that it fades into the white sky and only the shadow shows
            scene["ground"]["bsdf"] = paper_ground_dict()

    material = sphere_material(settings)
    emission = spheres.colors if holodeck else None
    # Hide the environment behind a background; the holodeck has none (and Mitsuba's path
    # would hide the glowing spheres too)
    hide = background != "environment" and not holodeck
    if backend == "fast":
        register_plugins(mi.variant())
        albedo = mi.load_dict({"type": texture_plugin.PLUGIN})
        albedo.set_colors(spheres.colors)
        scene["spheres"] = ellipsoids_dict(mi, centers, radii, material_dict(material, albedo))
        integrator = {"type": integrator_plugin.PLUGIN, "max_depth": settings.max_depth,
                      "hide_emitters": hide}
    else:
        scene.update(sphere_dicts(centers, radii, spheres.colors, material, emission))
        integrator = {"type": "path", "max_depth": settings.max_depth, "hide_emitters": hide}
    scene["integrator"] = integrator
    loaded = mi.load_dict(scene)

    aov_names = []
    if backend == "fast":
        shape = next(s for s in loaded.shapes() if s.id() == "spheres")
        loaded.integrator().set_spheres(shape, centers, radii, spheres.colors, emission)
        if catcher:
            loaded.integrator().set_shadow_catcher(
                next(s for s in loaded.shapes() if s.id() == "ground"))
        aov_names = list(loaded.integrator().aov_names())
    return BuiltScene(loaded, has_alpha, background, aov_names, catcher, unit, centers, radii,
                      center, radius, view)
