"""Turntables: the camera circles the spheres (or the spheres spin), one frame at a time.

The Mitsuba scene is built once (:class:`~holorender.renderer.passes.Renderer`); between
frames only the camera moves (with ``spin``: the spheres), through the built scene's
:meth:`~holorender.renderer.scene.BuiltScene.aim_camera` and
:meth:`~holorender.renderer.scene.BuiltScene.move_spheres`, so the kernels compiled for the
first frame serve the rest. :class:`Turntable` renders one frame per call of
:meth:`Turntable.render_frame` -- the seam for rendering frames elsewhere (a cluster worker
keeps its ``Turntable`` between frames).

Angles: frame ``i`` of ``frames`` is at ``azimuth + degrees * i / frames``, so a 360-degree
orbit ends one step before its start and the video loops without a repeated frame.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import InputError
from ..renderer.camera import CameraView, box_framed, box_framing, camera_pose, rotate_y, \
    view_direction
from ..renderer.overlays import overlaid
from ..renderer.passes import RenderResult, Renderer
from ..renderer.scene import to_y_up
from ..core.spheres import SphereSet


def orbit_angles(start: float, degrees: float, frames: int) -> np.ndarray:
    """Azimuths (degrees) of the frames: ``start + degrees * i / frames`` for i < frames."""
    return start + degrees * np.arange(frames, dtype=np.float64) / frames


def frame_seed(seed: int, index: int) -> int:
    """The seed of frame ``index`` of a turntable seeded ``seed`` (31 bits): a function of
    the two alone, so a frame rendered by itself matches the same frame of a full run."""
    return (seed * 0x2545F491 + (index + 1) * 0x9E3779B9 + 0x3C6EF372) & 0x7FFFFFFF


def orbit_framing(spheres: SphereSet, settings, angles: np.ndarray):
    """``settings`` with the ``box`` framing fixed for an orbit through ``angles``
    (azimuths, degrees): the distance (an orthographic view's height) at which the box fits
    the view from every frame's side, the largest of theirs (a cube seen across a corner is
    wider than seen face on: framed at the first frame's, it was cut at the others). Other
    framings, and a camera placed or framed by hand, as they are."""
    key = box_framed(settings)
    if key is None:
        return settings
    # the box and the camera's sides as build_scene frames them: y up, in the data's units
    center, radius = spheres.bounding_sphere()
    ends = to_y_up(np.stack(spheres.bounds).astype(np.float64), settings.up)
    lo, hi = ends.min(axis=0), ends.max(axis=0)
    target = to_y_up(np.asarray(center if settings.look_at is None else settings.look_at,
                                np.float64), settings.up)
    back = view_direction(settings)
    fit = max(box_framing(lo, hi, radius, target, rotate_y(back, angle - settings.azimuth),
                          settings) for angle in angles)
    return settings.replace(**{key: fit})


class Turntable:
    """One scene, built once, rendered from the frames' angles: ``render_frame(i)``.

    ``settings.azimuth`` is the start angle; ``elevation``, ``distance``, ``fov`` (or
    ``look_from`` / ``look_at`` or a ``standard_view``, whose offset then turns about the
    vertical through the target) place the camera as for a still; an orthographic view
    keeps its height, a lens its focus (``auto``: found again for each frame). The auto-framed distance fits the spheres'
    bounding sphere, which turning does not change, so every frame shows the whole object.
    ``spin``: the camera stays at the start angle and the spheres turn about the vertical
    axis through their bounding sphere's center by minus the frame's angle step -- the same
    views as the orbit, with the lights and the floor staying put. ``surface``: the object's
    own triangles in place of its spheres (``--as-mesh``; not with ``spin``). ``overlays``:
    the :class:`~holorender.renderer.overlays.Overlays` drawn over each frame (a tripod
    turns with the view), or None.
    """

    def __init__(self, spheres: SphereSet, settings, frames: int, degrees: float = 360.0,
                 spin: bool = False, announce=None, surface=None, overlays=None):
        if not isinstance(frames, int) or frames < 1:
            raise InputError(f"frames: must be a whole number >= 1, got {frames!r}")
        if not math.isfinite(degrees):
            raise InputError(f"degrees: must be a finite number, got {degrees!r}")
        if settings.standard_view in ("top", "bottom") and not spin:
            raise InputError(f"standard_view: a {settings.standard_view} view looks along "
                             "the axis an orbit turns about, so its frames would not move; "
                             "turn the spheres instead (--spin)")
        self.frames, self.degrees, self.spin = frames, float(degrees), spin
        self.angles = orbit_angles(settings.azimuth, self.degrees, frames)
        settings = orbit_framing(spheres, settings, self.angles)
        self.settings, self.overlays = settings, overlays
        start = time.perf_counter()
        self.renderer = Renderer(spheres, settings, announce, surface)
        built = self.renderer.built
        # the spheres' centers that spin turns: the scene's own frame, as build_scene made it
        # (y up, in units of the median radius)
        self._centers = built.centers.astype(np.float64) if spin else None
        self.center, self.radius, self._view = built.frame_center, built.frame_radius, built.view
        self._origin, self._target = camera_pose(self.center, self.radius, self._view)
        self._pose = None  # the angle step (degrees from the start) the spheres are posed at
        if spin:
            # posed now as every frame is (turned by a step from the centers): so frame 0
            # comes out the same whichever frames were rendered before it
            self._spin_to(0.0)
        self.setup_seconds = time.perf_counter() - start

    # -------------------------------------------------------------------- posing
    def camera(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """``(origin, target)`` of frame ``index``'s camera in scene units (y up)."""
        if self.spin:
            return self._origin, self._target
        step = float(self.angles[index] - self.settings.azimuth)
        if self._view.look_from is None and self._view.standard_view is None:
            return camera_pose(self.center, self.radius,
                               self._view.replace(azimuth=float(self.angles[index])))
        return self._target + rotate_y(self._origin - self._target, step), self._target

    def pose(self, index: int) -> None:
        """Put the scene into frame ``index``'s pose (the camera, or the spheres with spin)."""
        if self.spin:
            self._spin_to(float(self.angles[index] - self.settings.azimuth))
        else:
            self.renderer.built.aim_camera(*self.camera(index))

    def camera_view(self, index: int) -> CameraView:
        """Frame ``index``'s camera as its overlays see it, once posed (with ``spin`` the
        data's axes turn with the spheres)."""
        turn = float(self.angles[index] - self.settings.azimuth) if self.spin else 0.0
        return self.renderer.built.camera_view(turn)

    def set_centers(self, centers: np.ndarray, unit: float = 1.0, up: str = "y") -> None:
        """Move the spheres to ``centers`` ``(N, 3)`` (the scene's frame and units, or the
        data's axes ``up`` and ``unit`` long; radii and colors kept): a film's next frame.
        With ``spin`` they turn into the frame's pose at the next :meth:`pose`."""
        if self.spin:
            self._centers = to_y_up(np.asarray(centers, np.float64), up) / unit
            self._pose = None
        else:
            self.renderer.built.move_spheres(centers, unit, up)

    def _spin_to(self, step: float) -> None:
        if step != self._pose:
            self.renderer.built.move_spheres(
                self.center + rotate_y(self._centers - self.center, -step))
            self._pose = step

    # -------------------------------------------------------------------- rendering
    def render_frame(self, index: int, progress: bool | None = False, aovs: bool = False,
                     on_pass=None, interruptible: bool = False) -> RenderResult:
        """Render frame ``index`` (0-based, of the full orbit) with its own seed.

        The result depends on ``index`` and the settings alone, not on the frames rendered
        before it. ``interruptible``: Ctrl-C stops after the current pass (a partial frame);
        by default the caller handles Ctrl-C. ``on_pass(spp)`` is called after each pass.
        """
        if not 0 <= index < self.frames:
            raise InputError(f"frame {index} is not one of 0..{self.frames - 1}")
        if self.overlays is not None and index and not self.overlays.inked:
            self.render_frame(0)  # (the automatic ink is frame 0's: a resumed run's too)
        self.pose(index)
        result = self.renderer.render(seed=frame_seed(self.settings.seed, index),
                                      progress=progress, aovs=aovs, on_pass=on_pass,
                                      interruptible=interruptible)
        result.view = self.camera_view(index)
        return overlaid(result, self.overlays)
