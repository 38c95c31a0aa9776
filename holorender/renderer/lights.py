"""Lighting presets: emitter dicts placed relative to the spheres' bounding sphere, each with
the share of shadow rays it gets.

* ``studio``: a soft rectangular key light above and to the side of the camera, and a dim,
  even environment that fills the shadows;
* ``sun``: a sun (a directional light) of irradiance 2, from 45 degrees beside the camera
  and 35 degrees up, and an even sky of radiance 0.3;
* ``sunsky``: Mitsuba's ``sunsky`` (Hosek-Wilkie sky and sun), scaled to the same exposure;
* ``headlight``: a distant light from just above and left of the camera, as OVITO's
  renderers light a scene, and a bright even sky whose light the spheres keep from each
  other where they touch (OVITO's ambient occlusion, path-traced): every sphere the camera
  sees is lit, so a dense box of atoms reads in its atoms' colors (the simulation box's
  default: see :data:`holorender.app.scene.KIND_DEFAULTS`). It goes where the camera goes
  (a turntable's orbit, the viewer: :func:`headlight_to_world`), where the other lights
  stay with the scene;
* ``none``: no light at all, a black sky: the scene is lit by its emitting spheres alone;
* ``paper`` (the paper look's own): a large square area light high above the spheres and a
  white constant sky of radiance 1.1 (on the reference path also the white backdrop).

All but ``none`` and ``headlight`` aim for mid-grey on a white matte sphere at exposure 0, so
presets can be swapped without touching the exposure; the headlight is brighter, for the
many spheres that shade each other in a dense box.

Which light a shadow ray goes to (Mitsuba's ``sampling_weight``, :func:`sampling_weight`):
each light's irradiance at the spheres' center, times the share of it that sampling the
BSDF would not find -- one minus the light's projected solid angle over pi. A sun is all
shadow rays' (a BSDF sample never hits it), an even sky none's (a cosine-distributed BSDF
sample is the ideal way to find it; its shadow rays would only be weighted away by
multiple importance sampling), a rectangle in between. Measured on the sun-and-sky
benchmark scene: half the error per sample of Mitsuba's default of one each.
"""

from __future__ import annotations

import math

import numpy as np

from .camera import camera_up, orbit_direction, view_basis

STUDIO_KEY_RADIANCE = 10.0    # a (2 R)^2 light at 4 R: irradiance ~2.3 at the spheres
STUDIO_KEY_DISTANCE = 4.0     # in bounding radii R
STUDIO_FILL_RADIANCE = 0.15   # the environment's constant radiance
SUN_IRRADIANCE = 2.0
SUN_SKY_RADIANCE = 0.3
SUN_PLACE = (45.0, math.degrees(math.atan(1 / math.sqrt(2))))  # (azimuth from the camera's,
                                                              # elevation): from (1, 1, 1)
# headlight: a distant light where OVITO's renderers put theirs, (0.2, -0.2, -1) in the
# camera's frame (16 degrees above and left of the view), and an even sky that the atoms
# shade each other from (OVITO's ambient occlusion, here the path tracing's own). An atom in
# a dense box sees a third of its sky: lit so, it reads at its color (the box as bright as
# OVITO's Tachyon shows it: benchmarks/bench_science.py). A brighter sky makes a dense box
# brighter still but the atoms that see all of it -- a slab's white surface -- white on
# white (a sky of 1: radiance 1.95 on a white matte atom facing the camera; of 0.6: 1.55)
HEADLIGHT_IRRADIANCE = 3.0
HEADLIGHT_SKY_RADIANCE = 0.6
HEADLIGHT_OFFSET = 0.2        # towards the light: its tilt up and left, per unit towards the camera
SUNSKY_SCALE = 1.0
SUNSKY_PLACE = (-50.0, 45.0)  # the sunsky sun's (azimuth from the camera's, elevation)
# paper: a (2 * 5 R)^2 light 10 R above the center, tilted a little towards the camera's left
# so that the soft shadow falls beside the spheres and not only under them; high enough that
# a camera at the usual elevations does not see it
PAPER_LIGHT_HEIGHT = 10.0     # in bounding radii R
PAPER_LIGHT_HALF_SIZE = 5.0   # in R
PAPER_LIGHT_RADIANCE = 1.5    # irradiance ~1.1 at the spheres, on top of the sky's 1.1 pi
PAPER_SKY_RADIANCE = 1.1      # white with a margin: the backdrop and the unshaded floor clip to 1
                              # even in noisy pixels (the far floor sees the sky alone)
PAPER_LIGHT_TILT = (-60.0, 70.0)  # (azimuth from the camera's, elevation) of the light
# Mitsuba's sunsky is z-up in its own frame (with the identity transform the sky is the z > 0
# hemisphere); this turns it y-up. Its sun_direction is then given in world space.
SUNSKY_Z_UP_TO_Y_UP = [[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]]


def lighting_dicts(mi, preset: str, center, radius: float, camera_azimuth: float,
                   towards_camera=None) -> dict:
    """Emitters for ``preset`` around a bounding sphere (``center`` (3,), ``radius``), each
    with its ``sampling_weight`` (see the module docstring)."""
    center = np.asarray(center, float)
    if preset == "headlight":
        lights = {"headlight": _directional(headlight_direction(towards_camera),
                                            HEADLIGHT_IRRADIANCE),
                  "sky": _sky(HEADLIGHT_SKY_RADIANCE)}
    elif preset == "studio":
        distance = STUDIO_KEY_DISTANCE * radius
        position = center + distance * orbit_direction(camera_azimuth + 40, 50)
        lights = {"key_light": _area_light(mi, position, center, radius, STUDIO_KEY_RADIANCE,
                                           distance),
                  "fill_light": _sky(STUDIO_FILL_RADIANCE)}
    elif preset == "sun":
        lights = {"sun": _directional(sun_direction(preset, camera_azimuth), SUN_IRRADIANCE),
                  "sky": _sky(SUN_SKY_RADIANCE)}
    elif preset == "sunsky":  # one emitter: Mitsuba shares its rays between sun and sky
        sun = sun_direction(preset, camera_azimuth)
        lights = {"sun_and_sky": ({"type": "sunsky", "sun_direction": sun.tolist(),
                                   "to_world": mi.ScalarTransform4f(SUNSKY_Z_UP_TO_Y_UP),
                                   "sun_scale": SUNSKY_SCALE, "sky_scale": SUNSKY_SCALE}, 1.0)}
    elif preset == "paper":
        distance = PAPER_LIGHT_HEIGHT * radius
        position = center + distance * orbit_direction(camera_azimuth + PAPER_LIGHT_TILT[0],
                                                       PAPER_LIGHT_TILT[1])
        lights = {"paper_light": _area_light(mi, position, center, PAPER_LIGHT_HALF_SIZE * radius,
                                             PAPER_LIGHT_RADIANCE, distance),
                  "paper_sky": _sky(PAPER_SKY_RADIANCE)}
    elif preset == "none":
        lights = {}
    else:
        raise ValueError(f"unknown lighting preset {preset!r}")
    for light, weight in lights.values():
        (light["emitter"] if "emitter" in light else light)["sampling_weight"] = weight
    return {name: light for name, (light, _) in lights.items()}


def headlight_direction(towards_camera) -> np.ndarray:
    """The unit direction ``(3,)`` towards the headlight of a camera on the side
    ``towards_camera`` of the spheres: :data:`HEADLIGHT_OFFSET` above and left of it."""
    back = np.asarray(towards_camera, float) / np.linalg.norm(towards_camera)
    right, up, _ = view_basis(back, np.zeros(3))
    towards = back + HEADLIGHT_OFFSET * (up - right)
    return towards / np.linalg.norm(towards)


def headlight_to_world(mi, towards_camera):
    """The ``to_world`` of the headlight of a camera moved to the side ``towards_camera``:
    a frame whose z axis is the light's direction, as Mitsuba's ``directional`` light makes
    of its ``direction`` (its turn about that axis changes nothing)."""
    direction = -headlight_direction(towards_camera)
    return mi.ScalarTransform4f().look_at(origin=mi.ScalarPoint3f(0, 0, 0),
                                          target=mi.ScalarPoint3f(*direction),
                                          up=mi.ScalarVector3f(*camera_up(direction)))


def sun_direction(preset: str, camera_azimuth: float,
                  towards_camera=None) -> np.ndarray | None:
    """The unit direction towards the sun of ``preset`` (``sun``, ``sunsky``; the
    ``headlight``, from the camera's side ``towards_camera``), None for the presets without
    one."""
    if preset == "headlight":
        return headlight_direction(towards_camera)
    if preset == "sun":
        return orbit_direction(camera_azimuth + SUN_PLACE[0], SUN_PLACE[1])
    if preset == "sunsky":
        return orbit_direction(camera_azimuth + SUNSKY_PLACE[0], SUNSKY_PLACE[1])
    return None


def sampling_weight(irradiance: float, projected_solid_angle: float) -> float:
    """A light's share of the shadow rays (see the module docstring): its ``irradiance`` at
    the spheres, times the share of it a BSDF sample does not find."""
    return irradiance * max(0.0, 1.0 - projected_solid_angle / math.pi)


def square_projected_solid_angle(half_size: float, distance: float) -> float:
    """The projected solid angle of a square of side ``2 half_size`` facing a point at
    ``distance`` on its axis (pi times the point's form factor to it)."""
    a = half_size / distance
    root = math.sqrt(1 + a * a)
    return 4 * (a / root) * math.atan(a / root)  # four quadrants, pi * (their form factor)


def _area_light(mi, position, target, half_size: float, radiance: float, distance: float):
    """``(dict, weight)`` of a square area light ``2 half_size`` wide at ``position``,
    facing ``target`` at ``distance``."""
    omega = square_projected_solid_angle(half_size, distance)
    return ({"type": "rectangle",
             "to_world": mi.ScalarTransform4f().look_at(
                 origin=np.asarray(position).tolist(), target=np.asarray(target).tolist(),
                 up=[0, 1, 0]) @ mi.ScalarTransform4f().scale([half_size, half_size, 1]),
             "emitter": {"type": "area", "radiance": {"type": "rgb", "value": radiance}}},
            sampling_weight(radiance * omega, omega))


def _directional(towards: np.ndarray, irradiance: float):
    """``(dict, weight)`` of a distant light from the direction ``towards``: every shadow ray's
    (see the module docstring)."""
    return ({"type": "directional", "direction": (-towards).tolist(),
             "irradiance": {"type": "rgb", "value": irradiance}},
            sampling_weight(irradiance, 0.0))


def _sky(radiance: float):
    """``(dict, weight)`` of an even environment of constant radiance: no shadow rays (see
    the module docstring)."""
    return {"type": "constant", "radiance": {"type": "rgb", "value": radiance}}, 0.0
