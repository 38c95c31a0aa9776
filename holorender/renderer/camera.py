"""The camera: framed automatically on the spheres, aimed by hand, or on a standard view;
a perspective pinhole, a thin lens (depth of field) or an orthographic projection.

Angles in degrees. ``azimuth`` turns the camera about the up axis (0: on the +z side,
looking towards -z; 90: on the +x side), ``elevation`` lifts it above the horizontal plane.
The scene is always y-up here: :func:`holorender.renderer.scene.to_y_up` turns z-up data first.

Both paths use Mitsuba's own sensors -- ``perspective``, ``thinlens`` (``aperture`` > 0)
and ``orthographic`` -- so a camera ray is the same on both: the fast path asks the sensor
for its rays, its lens samples drawn from the pixel's pattern (see
:meth:`~holorender.renderer.integrator.HolorenderPathIntegrator.trace`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FRAME_MARGIN = 1.08  # the bounding sphere fills the view's smaller side with a little air
BOX_MARGIN = 1.02    # a bounding box's corners touch the view: less air (OVITO's zoom all has none)
# An orthographic camera's plane, by default this many bounding radii from the center: just
# outside the framed sphere, so what stands in front of a perspective camera's view (the
# studio key light at 4 radii) stays out of the orthographic one, which sees everything in
# front of its plane
ORTHOGRAPHIC_DISTANCE = 1.5

# The standard views' directions from the target to the camera, in the scene's y-up frame.
# top .. right are the same for y-up and z-up data (z-up data's front, -y, is the scene's
# +z); the (1, 1, 1) diagonal of the data is the scene's (1, 1, 1) or, for z-up, (1, 1, -1).
STANDARD_DIRECTIONS = {"top": (0, 1, 0), "bottom": (0, -1, 0), "front": (0, 0, 1),
                       "back": (0, 0, -1), "left": (-1, 0, 0), "right": (1, 0, 0)}
ISO_DIRECTIONS = {"y": (1, 1, 1), "z": (1, 1, -1)}


@dataclass(frozen=True)
class CameraView:
    """A camera as the overlays drawn over its image see it (a tripod, a scale bar): the
    image's ``right``, ``up`` and ``forward`` (into the image) as unit vectors in the data's
    own axes, and an orthographic view's height in the data's units (``view_height``; None:
    a perspective camera)."""
    right: tuple[float, float, float]
    up: tuple[float, float, float]
    forward: tuple[float, float, float]
    view_height: float | None = None

    def axes(self) -> np.ndarray:
        """Where the data's x, y and z point in the image: ``(3, 3)``, row ``i`` axis
        ``i``'s components along the image's right, its up and towards the viewer."""
        return np.stack([self.right, self.up, -np.asarray(self.forward)], axis=1)


def rotate_y(vectors: np.ndarray, degrees: float) -> np.ndarray:
    """Turn ``(..., 3)`` vectors about +y the way the azimuth grows (+z towards +x)."""
    t = math.radians(degrees)
    c, s = math.cos(t), math.sin(t)
    v = np.asarray(vectors, dtype=np.float64)
    out = v.copy()
    out[..., 0] = v[..., 0] * c + v[..., 2] * s
    out[..., 2] = -v[..., 0] * s + v[..., 2] * c
    return out


def view_basis(origin, target) -> np.ndarray:
    """The image's right, up and forward (rows, ``(3, 3)``, unit) of a camera at ``origin``
    looking at ``target``, with :func:`camera_up`'s up (as Mitsuba's ``look_at`` makes it)."""
    forward = np.asarray(target, float) - np.asarray(origin, float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, camera_up(forward))
    right /= np.linalg.norm(right)
    return np.stack([right, np.cross(right, forward), forward])


def orbit_direction(azimuth: float, elevation: float) -> np.ndarray:
    """Unit vector ``(3,)`` from the target towards a camera at these angles (y up)."""
    az, el = math.radians(azimuth), math.radians(elevation)
    return np.array([math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)])


def standard_direction(view: str, up: str) -> np.ndarray:
    """Unit vector ``(3,)`` from the target towards the camera of a standard ``view``
    (:data:`~holorender.core.config.STANDARD_VIEWS`) of data whose up axis is ``up``."""
    d = np.asarray(ISO_DIRECTIONS[up] if view == "iso" else STANDARD_DIRECTIONS[view], float)
    return d / np.linalg.norm(d)


def view_angles(direction) -> tuple[float, float]:
    """``(azimuth, elevation)`` of a direction from the target towards the camera."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    return (math.degrees(math.atan2(d[0], d[2])),
            math.degrees(math.asin(float(np.clip(d[1], -1, 1)))))


def framing_distance(radius: float, fov: float) -> float:
    """Distance at which a sphere of ``radius`` just fits a view of ``fov`` degrees."""
    return FRAME_MARGIN * radius / math.sin(math.radians(fov) / 2)


def framing_height(radius: float, width: int, height: int) -> float:
    """Height of an orthographic view whose smaller side a sphere of ``radius`` just fits
    (as :func:`framing_distance` fits the perspective view's)."""
    side = 2 * FRAME_MARGIN * radius
    return side if height <= width else side * height / width


def box_framing(lo: np.ndarray, hi: np.ndarray, radius: float, target: np.ndarray,
                towards_camera, settings) -> float:
    """The ``box`` framing (``settings.framing``): the distance from ``target`` (perspective)
    or the view's height (orthographic) at which the eight corners of the bounding box ``lo``
    .. ``hi`` ``(3,)`` just fit the view of a camera looking at ``target`` from the
    direction ``towards_camera`` ``(3,)``, with :data:`BOX_MARGIN`'s air -- or the bounding
    sphere of ``radius`` does, where that is closer (a round cluster's box corners lie far
    outside it)."""
    back = np.asarray(towards_camera, float) / np.linalg.norm(towards_camera)
    right, up, _ = view_basis(back, np.zeros(3))
    bits = (np.arange(8)[:, None] >> np.arange(3)) & 1
    corners = np.where(bits, hi, lo) - target                   # (8, 3)
    across = np.abs(corners @ np.stack([up, right], axis=1))    # (8, 2): up, right
    # the tangents of the half view angles, up and right (fov_axis "smaller")
    aspect = settings.width / settings.height
    half = math.tan(math.radians(settings.fov) / 2)
    tangents = np.array([half, half * aspect] if aspect >= 1 else [half / aspect, half])
    if settings.projection == "orthographic":
        return min(2 * BOX_MARGIN * float(np.max(across / (tangents / tangents[0]))),
                   framing_height(radius, settings.width, settings.height))
    # each corner in view: its offset across over its depth within the tangents
    return min(float(np.max(corners @ back + BOX_MARGIN * np.max(across / tangents, axis=1))),
               framing_distance(radius, settings.fov))


def box_framed(settings) -> str | None:
    """The setting the ``box`` framing fixes for ``settings`` -- ``distance``, or an
    orthographic view's ``view_height`` (see :func:`box_framing`) -- or None where it fixes
    none: the ``sphere`` framing, a shared frame (``frame_to``), that setting given, a
    camera placed by hand (``look_from`` without a standard view)."""
    key = "view_height" if settings.projection == "orthographic" else "distance"
    if settings.framing != "box" or settings.frame_to is not None \
            or getattr(settings, key) is not None \
            or (settings.look_from is not None and settings.standard_view is None):
        return None
    return key


def camera_pose(center: np.ndarray, radius: float, settings) -> tuple[np.ndarray, np.ndarray]:
    """``(origin (3,), target (3,))`` from the settings and the spheres' bounding sphere.

    A standard view puts the camera on its axis of the target; else an explicit
    ``look_from`` / ``look_at`` wins; otherwise the camera orbits ``center`` at
    ``settings.distance`` (or the framing distance; orthographic:
    :data:`ORTHOGRAPHIC_DISTANCE`) and the given angles.
    """
    target = np.asarray(settings.look_at if settings.look_at is not None else center, float)
    distance = settings.distance or (ORTHOGRAPHIC_DISTANCE * radius
                                     if settings.projection == "orthographic" else
                                     framing_distance(radius, settings.fov))
    if settings.look_from is not None and settings.standard_view is None:
        return np.asarray(settings.look_from, float), target
    return target + distance * view_direction(settings), target


def view_direction(settings) -> np.ndarray:
    """Unit vector ``(3,)`` from the target towards the camera of a standard view or of the
    orbit's angles (not of an explicit ``look_from``)."""
    if settings.standard_view is not None:
        return standard_direction(settings.standard_view, settings.up)
    return orbit_direction(settings.azimuth, settings.elevation)


def camera_up(forward) -> list:
    """The up vector of a camera looking along ``forward``: y, unless it looks straight
    along it (a top or bottom view: then -z, the data's +y for z-up data, is up)."""
    forward = np.asarray(forward, float)
    return [0, 1, 0] if abs(forward[1]) < 0.999 * np.linalg.norm(forward) else [0, 0, -1]


def sensor_dict(mi, origin, target, settings, film: dict, sampler: dict, scene_radius: float,
                view_height: float | None = None, focus: float | None = None) -> dict:
    """A Mitsuba sensor at ``origin`` looking at ``target``: ``perspective`` (a pinhole),
    ``thinlens`` (``settings.aperture`` > 0, focused at ``focus``) or ``orthographic``
    (``view_height`` high); lengths in scene units."""
    forward = np.asarray(target, float) - np.asarray(origin, float)
    distance = float(np.linalg.norm(forward))
    to_world = mi.ScalarTransform4f().look_at(origin=[float(v) for v in origin],
                                              target=[float(v) for v in target],
                                              up=camera_up(forward))
    sensor = {
        "type": "perspective",
        "fov": settings.fov,
        "fov_axis": "smaller",
        # camera rays start on the near plane, so the depth AOV is short by this much
        "near_clip": 1e-5 * distance,
        "far_clip": distance + 2e4 * scene_radius,  # beyond the floor's edge
        "to_world": to_world,
        "film": film,
        "sampler": sampler,
    }
    if settings.projection == "orthographic":
        # Mitsuba's orthographic view is 2 units wide before to_world's scale
        scale = view_height * settings.width / settings.height / 2
        del sensor["fov"], sensor["fov_axis"]
        sensor.update(type="orthographic",
                      to_world=to_world @ mi.ScalarTransform4f().scale([scale, scale, 1]))
    elif settings.aperture > 0:
        sensor.update(type="thinlens", aperture_radius=settings.aperture,
                      focus_distance=focus)
    return sensor
