"""The camera: a perspective sensor framed automatically on the spheres, or aimed by hand.

Angles in degrees. ``azimuth`` turns the camera about the up axis (0: on the +z side,
looking towards -z; 90: on the +x side), ``elevation`` lifts it above the horizontal plane.
The scene is always y-up here: :func:`holorender.renderer.scene.to_y_up` turns z-up data first.
"""

from __future__ import annotations

import math

import numpy as np

FRAME_MARGIN = 1.08  # the bounding sphere fills the view's smaller side with a little air


def orbit_direction(azimuth: float, elevation: float) -> np.ndarray:
    """Unit vector ``(3,)`` from the target towards a camera at these angles (y up)."""
    az, el = math.radians(azimuth), math.radians(elevation)
    return np.array([math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)])


def framing_distance(radius: float, fov: float) -> float:
    """Distance at which a sphere of ``radius`` just fits a view of ``fov`` degrees."""
    return FRAME_MARGIN * radius / math.sin(math.radians(fov) / 2)


def camera_pose(center: np.ndarray, radius: float, settings) -> tuple[np.ndarray, np.ndarray]:
    """``(origin (3,), target (3,))`` from the settings and the spheres' bounding sphere.

    An explicit ``look_from`` / ``look_at`` wins; otherwise the camera orbits ``center``
    at ``settings.distance`` (or the framing distance) and the given angles.
    """
    target = np.asarray(settings.look_at if settings.look_at is not None else center, float)
    if settings.look_from is not None:
        return np.asarray(settings.look_from, float), target
    distance = settings.distance or framing_distance(radius, settings.fov)
    return target + distance * orbit_direction(settings.azimuth, settings.elevation), target


def sensor_dict(mi, origin, target, settings, film: dict, sampler: dict, scene_radius: float) -> dict:
    """A Mitsuba ``perspective`` sensor at ``origin`` looking at ``target``, y up."""
    forward = np.asarray(target, float) - np.asarray(origin, float)
    distance = float(np.linalg.norm(forward))
    # y is up, unless the camera looks straight along it
    up = [0, 1, 0] if abs(forward[1]) < 0.999 * distance else [0, 0, -1]
    return {
        "type": "perspective",
        "fov": settings.fov,
        "fov_axis": "smaller",
        # camera rays start on the near plane, so the depth AOV is short by this much
        "near_clip": 1e-5 * distance,
        "far_clip": distance + 2e4 * scene_radius,  # beyond the floor's edge
        "to_world": mi.ScalarTransform4f().look_at(origin=[float(v) for v in origin],
                                                 target=[float(v) for v in target], up=up),
        "film": film,
        "sampler": sampler,
    }
