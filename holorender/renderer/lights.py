"""Lighting presets: emitter dicts placed relative to the spheres' bounding sphere.

* ``studio``: a soft rectangular key light above and to the side of the camera, and a dim,
  even environment that fills the shadows;
* ``sunsky``: Mitsuba's ``sunsky`` (Hosek-Wilkie sky and sun), scaled to the same exposure;
* ``paper`` (the paper look's own): a large square area light high above the spheres and a
  white constant sky of radiance 1.1 (on the reference path also the white backdrop).

Both aim for mid-grey on a white matte sphere at exposure 0, so presets can be swapped
without touching the exposure.
"""

from __future__ import annotations

import numpy as np

from .camera import orbit_direction

STUDIO_KEY_RADIANCE = 10.0    # a (2 R)^2 light at 4 R: irradiance ~2.5 at the spheres
STUDIO_FILL_RADIANCE = 0.15   # the environment's constant radiance
SUNSKY_SCALE = 1.0
# paper: a (2 * 5 R)^2 light 10 R above the center, tilted a little towards the camera's left
# so that the soft shadow falls beside the spheres and not only under them; high enough that
# a camera at the usual elevations does not see it
PAPER_LIGHT_HEIGHT = 10.0     # in bounding radii R
PAPER_LIGHT_HALF_SIZE = 5.0   # in R
PAPER_LIGHT_RADIANCE = 1.5    # irradiance ~0.6 pi at the spheres, on top of the sky's pi
PAPER_SKY_RADIANCE = 1.1      # white with a margin: the backdrop and the unshaded floor clip to 1
                              # even in noisy pixels (the far floor sees the sky alone)
PAPER_LIGHT_TILT = (-60.0, 70.0)  # (azimuth from the camera's, elevation) of the light
# Mitsuba's sunsky is z-up in its own frame (with the identity transform the sky is the z > 0
# hemisphere); this turns it y-up. Its sun_direction is then given in world space.
SUNSKY_Z_UP_TO_Y_UP = [[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]]


def lighting_dicts(mi, preset: str, center, radius: float, camera_azimuth: float) -> dict:
    """Emitters for ``preset`` around a bounding sphere (``center`` (3,), ``radius``)."""
    center = np.asarray(center, float)
    if preset == "studio":
        key_position = center + 4 * radius * orbit_direction(camera_azimuth + 40, 50)
        return {"key_light": _area_light(mi, key_position, center, radius, STUDIO_KEY_RADIANCE),
                "fill_light": _sky(STUDIO_FILL_RADIANCE)}
    if preset == "sunsky":
        sun = orbit_direction(camera_azimuth - 50, 45)
        return {"sun_and_sky": {"type": "sunsky", "sun_direction": sun.tolist(),
                                "to_world": mi.ScalarTransform4f(SUNSKY_Z_UP_TO_Y_UP),
                                "sun_scale": SUNSKY_SCALE, "sky_scale": SUNSKY_SCALE}}
    if preset == "paper":
        position = center + PAPER_LIGHT_HEIGHT * radius * orbit_direction(
            camera_azimuth + PAPER_LIGHT_TILT[0], PAPER_LIGHT_TILT[1])
        return {"paper_light": _area_light(mi, position, center, PAPER_LIGHT_HALF_SIZE * radius,
                                           PAPER_LIGHT_RADIANCE),
                "paper_sky": _sky(PAPER_SKY_RADIANCE)}
    raise ValueError(f"unknown lighting preset {preset!r}")


def _area_light(mi, position, target, half_size: float, radiance: float) -> dict:
    """A square area light ``2 half_size`` wide at ``position``, facing ``target``."""
    return {"type": "rectangle",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=np.asarray(position).tolist(), target=np.asarray(target).tolist(),
                up=[0, 1, 0]) @ mi.ScalarTransform4f().scale([half_size, half_size, 1]),
            "emitter": {"type": "area", "radiance": {"type": "rgb", "value": radiance}}}


def _sky(radiance: float) -> dict:
    """An even environment of constant radiance."""
    return {"type": "constant", "radiance": {"type": "rgb", "value": radiance}}
