"""The interactive viewer's model: one scene built once, views of it that move and refine.

A :class:`Viewer` loads a source (any that ``load_scene`` takes: a file, a scene file,
atoms held in memory) and builds its scene once, on the fast path. Each browser tab gets a :class:`View`: an orbit camera (target, azimuth,
elevation, distance, in the scene's frame: y up, in units of the median radius) and the
samples gathered at that camera. :meth:`Viewer.step` renders the next frame of a view:

* while the camera moves, one sample in every other pixel of every other row -- a quarter
  of the work, the same kernels as a still (a camera move poses the built scene, as a
  turntable does, and compiles nothing);
* once it stops, passes over every pixel (1, 1, 2, 4, ... samples, at most
  :data:`PATHS_PER_PASS` paths) until ``spp``: the very samples a still of the same
  settings takes (:mod:`holorender.renderer.sampler`), so the
  converged frame is that still.

An orthographic view zooms by scaling its height; :meth:`View.standard` turns to a standard
view, :meth:`Viewer.focus_at` focuses a lens on the point under the cursor.

:meth:`Viewer.save_view` writes a scene file that renders the view (``holorender render
view.toml``), :meth:`Viewer.render_still` renders it in place. Look, material, lighting and
background are build settings: changing one rebuilds the scene for every view.

    viewer = Viewer(load_scene("scenes/palm.toml", width=320, height=240))
    viewer = Viewer(ase.build.molecule("C60"), width=320, height=240)   # held in memory
    view = viewer.new_view()
    view.orbit(30, 0)                     # degrees of azimuth, of elevation
    frame = viewer.step(view)             # Frame: the image, its samples, the camera
    viewer.save_view(view, "palm-view.toml")
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import mitsuba as mi
import numpy as np

from ..core.atomic import atomic_write
from ..core.config import LIGHTINGS, LOOKS, MATERIALS, STANDARD_VIEWS, RenderSettings
from ..errors import InputError, to_stderr
from ..renderer.camera import camera_pose, camera_up, orbit_direction, standard_direction, \
    view_angles
from ..renderer.film import display_image
from ..renderer.passes import Pass, Renderer
from ..renderer.scene import from_y_up
from ..app.scene import Scene, load_scene
from ..formats import save_spheres
from ..formats.memory import MemorySource

# what the page may change, and the values it offers
CHOICES = {"look": tuple(LOOKS), "material": MATERIALS, "lighting": LIGHTINGS,
           "background": ("environment", "transparent", "white", "black")}
BACKGROUND_COLORS = {"white": (1.0, 1.0, 1.0), "black": (0.0, 0.0, 0.0)}
PATHS_PER_PASS = 1 << 18  # a refining pass at most: ~0.2 s here, so a drag is never kept waiting
MAX_ELEVATION = 89.0
MIN_DISTANCE = 1e-3  # of the framed radius: zooming in stops short of the target


@dataclass(frozen=True)
class Frame:
    """A frame of a view: ``image`` (PIL, 8-bit, RGBA over a transparent background),
    ``spp`` (samples per pixel in it; 1 while moving), ``cap`` (the samples it refines
    to), ``moving`` (a quarter-resolution frame of a moving camera), ``seconds`` (its
    render time)."""
    image: object
    spp: int
    cap: int
    moving: bool
    seconds: float


class View:
    """A camera and the samples gathered at it. Angles in degrees; lengths in scene units
    (the median sphere radius). ``view_height``: an orthographic view's height (None for
    perspective); ``focus``: a lens's focus distance (None: the settings', ``auto`` found
    again at each camera). Every change clears the samples."""

    def __init__(self, viewer: "Viewer"):
        self.viewer = viewer
        self.generation = viewer.generation
        self.reset()

    # ---------------------------------------------------------------- the camera
    def reset(self) -> None:
        """Back to the camera of the scene's settings."""
        built = self.viewer.renderer.built
        origin, target = camera_pose(built.frame_center, built.frame_radius, built.view)
        self.view_height, self.focus = built.view_height, None
        self.look_at(origin, target)

    def look_at(self, origin, target) -> None:
        """The camera at ``origin`` looking at ``target`` (scene frame)."""
        offset = np.asarray(origin, float) - np.asarray(target, float)
        self.target = np.asarray(target, float)
        self.distance = max(float(np.linalg.norm(offset)), self._min_distance)
        self.elevation = math.degrees(math.asin(np.clip(offset[1] / self.distance, -1, 1)))
        self.azimuth = math.degrees(math.atan2(offset[0], offset[2]))
        self.changed()

    @property
    def origin(self) -> np.ndarray:
        return self.target + self.distance * orbit_direction(self.azimuth, self.elevation)

    @property
    def _min_distance(self) -> float:
        return MIN_DISTANCE * self.viewer.renderer.built.frame_radius

    def orbit(self, azimuth: float, elevation: float) -> None:
        """Turn about the target by these angles."""
        self.azimuth = (self.azimuth + azimuth + 180.0) % 360.0 - 180.0
        self.elevation = float(np.clip(self.elevation + elevation, -MAX_ELEVATION,
                                       MAX_ELEVATION))
        self.changed()

    def zoom(self, factor: float) -> None:
        """Move towards the target (``factor`` < 1) or away from it; an orthographic view
        is scaled instead (its camera's place changes nothing of its image)."""
        if self.view_height is not None:
            self.view_height = max(self.view_height * factor, self._min_distance)
        else:
            self.distance = max(self.distance * factor, self._min_distance)
        self.changed()

    def pan(self, right: float, up: float) -> None:
        """Move the camera and its target across the view, by these fractions of the
        distance (of an orthographic view's height)."""
        forward = -orbit_direction(self.azimuth, self.elevation)
        side = np.cross(forward, camera_up(forward))
        side /= np.linalg.norm(side)
        upward = np.cross(side, forward)
        extent = self.distance if self.view_height is None else self.view_height
        self.target = self.target + extent * (right * side + up * upward)
        self.changed()

    def standard(self, name: str) -> None:
        """Turn to a standard view (:data:`~holorender.core.config.STANDARD_VIEWS`, in the
        data's up axis) of the target, from the same distance."""
        if name not in STANDARD_VIEWS:
            raise InputError(f"view: must be one of {', '.join(STANDARD_VIEWS)}, got {name!r}")
        self.azimuth, self.elevation = view_angles(
            standard_direction(name, self.viewer.settings.up))
        self.changed()

    def changed(self) -> None:
        """The camera moved: the samples start again, the next frames are quick ones."""
        self.sums = None
        self.done = 0
        self.moved_at = time.monotonic()
        self.dirty = True  # no frame shows this camera yet

    def camera(self) -> dict:
        """The camera in numbers, in the data's units and axes (``look_from``,
        ``look_at``, ``distance``, an orthographic ``view_height``, a lens's ``aperture``
        and ``focus``) and the scene's angles (``azimuth``, ``elevation``)."""
        to_data, unit = self.viewer.to_data, self.viewer.renderer.built.unit
        settings = self.viewer.settings
        return {"look_from": to_data(self.origin), "look_at": to_data(self.target),
                "distance": self.distance * unit,
                "azimuth": self.azimuth, "elevation": self.elevation,
                "fov": settings.fov, "projection": settings.projection,
                "view_height": None if self.view_height is None else self.view_height * unit,
                "aperture": settings.aperture,
                "focus": settings.focus if self.focus is None else self.focus * unit}

    def aim(self) -> None:
        """Pose the viewer's built scene at this camera."""
        self.viewer.renderer.built.aim_camera(self.origin, self.target, self.view_height,
                                              self.focus)


class Viewer:
    """One scene built once for the views of it (see the module docstring). ``scene``: a
    :class:`~holorender.app.scene.Scene`, or a source (a file's path, atoms held in memory)
    loaded with :func:`~holorender.app.scene.load_scene` and the settings ``values``;
    ``announce``: one-line notices (default stderr). Methods that render are not
    thread-safe: call them from one thread."""

    def __init__(self, scene, announce=None, moving_for: float = 0.15, **values):
        self.announce = announce or to_stderr
        if not isinstance(scene, Scene):
            scene = load_scene(scene, **values)
        elif values:
            scene = scene.replace(**values)
        self.scene = scene
        self.spheres = scene.spheres(self.announce)
        self.surface = scene.surface()
        self.moving_for = moving_for  # seconds after a camera change that frames stay quick
        self.generation = -1
        self._build(scene.settings)

    def _build(self, settings: RenderSettings) -> None:
        renderer = Renderer(self.spheres, settings, self.announce, self.surface)
        if renderer.backend != "fast":
            raise InputError("holorender view needs the fast path (Dr.Jit with LLVM 17 or "
                             "newer); 'render' still works on the reference path")
        self.renderer = renderer
        self.channels = renderer.channels(aovs=False)
        self.pixels = np.arange(self.width * self.height, dtype=np.uint32)
        rows, cols = np.mgrid[0:self.height:2, 0:self.width:2]
        self.quarter = (rows * self.width + cols).ravel().astype(np.uint32)
        self.quarter_shape = rows.shape
        self.generation += 1  # every view's samples are of the scene before

    @property
    def settings(self) -> RenderSettings:
        return self.renderer.settings

    @property
    def width(self) -> int:
        return self.settings.width

    @property
    def height(self) -> int:
        return self.settings.height

    def new_view(self) -> View:
        return View(self)

    # ---------------------------------------------------------------- settings
    def options(self) -> dict:
        """The page's pickers: ``{key: (choices, current)}``."""
        current = {key: getattr(self.settings, key) for key in CHOICES}
        background = self.settings.background
        if isinstance(background, tuple):
            named = [k for k, v in BACKGROUND_COLORS.items() if v == background]
            current["background"] = named[0] if named else ",".join(f"{c:g}" for c in background)
        return {key: (list(CHOICES[key]), current[key]) for key in CHOICES}

    def set_option(self, key: str, value: str) -> None:
        """Change a build setting (look, material, lighting, background) and rebuild."""
        if key not in CHOICES:
            raise InputError(f"{key}: not a setting the viewer changes (one of "
                             f"{', '.join(CHOICES)})")
        value = BACKGROUND_COLORS.get(value, value) if key == "background" else value
        settings = self.settings.replace(**{key: value})  # checked: a bad value says so
        if settings != self.settings:
            self._build(settings)

    # ---------------------------------------------------------------- frames
    def moving(self, view: View) -> bool:
        return time.monotonic() - view.moved_at < self.moving_for

    def needs_work(self, view: View) -> bool:
        """Whether :meth:`step` would render something new for ``view``."""
        return (view.sums is None or view.generation != self.generation
                or view.done < self.settings.spp)

    def step(self, view: View, moving: bool | None = None) -> Frame:
        """Render ``view``'s next frame: a quick one while its camera moves (``moving``:
        default, within ``moving_for`` seconds of its last change), else one more pass."""
        start = time.perf_counter()
        moving = self.moving(view) if moving is None else moving
        if view.generation != self.generation:
            view.generation = self.generation
            view.changed()
        view.aim()
        view.dirty = False
        if moving:
            sums = self.renderer.trace(Pass(0, 0, 1, self.settings.seed, self.quarter))
            image = self._image(sums, self.quarter_shape)
            image = image.resize((self.width, self.height), resample=0)  # nearest
            return Frame(image, 1, self.settings.spp, True, time.perf_counter() - start)
        count = max(1, min(view.done, self.settings.spp - view.done,  # 1, 1, 2, 4, ...
                           PATHS_PER_PASS // len(self.pixels)))
        sums = self.renderer.trace(Pass(0, view.done, count, self.settings.seed, self.pixels))
        view.sums = sums.astype(np.float64) if view.sums is None else view.sums + sums
        view.done += count
        image = self._image(view.sums / view.done, (self.height, self.width))
        return Frame(image, view.done, self.settings.spp, False, time.perf_counter() - start)

    def _image(self, values: np.ndarray, shape):
        """The display image of per-pixel sums (one sample each) or means ``(P, C)``."""
        rgb, alpha = self.renderer.finish(values.reshape(*shape, -1), self.channels)
        return display_image(rgb, alpha, self.settings.exposure)

    def converged(self, view: View) -> tuple[np.ndarray, np.ndarray | None]:
        """``(rgb, alpha)`` linear, of the samples gathered at ``view``'s camera."""
        if view.sums is None:
            raise InputError("the view has no samples yet")
        return self.renderer.finish((view.sums / view.done).reshape(
            self.height, self.width, -1), self.channels)

    def pick(self, view: View, x: float, y: float) -> np.ndarray | None:
        """The scene point seen at image position ``(x, y)`` (pixels from the top left)
        through ``view``'s camera, or None where the ray finds nothing."""
        if not (0 <= x < self.width and 0 <= y < self.height):
            raise InputError(f"({x:g}, {y:g}) is outside the {self.width}x{self.height} image")
        built = self.renderer.built
        view.aim()
        # the ray through the pixel's center (and a lens's: the pinhole's ray)
        ray, _ = built.scene.sensors()[0].sample_ray(
            0.0, 0.0, mi.Point2f((x + 0.5) / self.width, (y + 0.5) / self.height),
            mi.Point2f(0.5))
        origin = np.array([ray.o.x, ray.o.y, ray.o.z], float).ravel()
        direction = np.array([ray.d.x, ray.d.y, ray.d.z], float).ravel()
        depth = built.hit_distance(origin, direction)
        return None if depth is None else origin + depth * direction

    def recenter(self, view: View, x: float, y: float) -> bool:
        """Aim ``view``'s camera, from where it stands, at the point under ``(x, y)``;
        False (nothing changed) where there is none."""
        point = self.pick(view, x, y)
        if point is None:
            return False
        view.look_at(view.origin, point)
        return True

    def focus_at(self, view: View, x: float, y: float) -> bool:
        """Focus ``view``'s lens on the point under ``(x, y)`` (its distance along the
        view's axis); False (nothing changed) where there is none. InputError for a
        camera without a lens."""
        if not self.settings.aperture > 0:
            raise InputError("focus: the camera has no lens; start the viewer with "
                             "--aperture R (the lens radius) for depth of field")
        point = self.pick(view, x, y)
        if point is None:
            return False
        forward = view.target - view.origin
        view.focus = float(np.dot(point - view.origin, forward / np.linalg.norm(forward)))
        view.changed()
        return True

    # ---------------------------------------------------------------- from view to still
    def to_data(self, point) -> list[float]:
        """A scene-frame point in the data's units and axes."""
        point = from_y_up(np.asarray(point, float) * self.renderer.built.unit, self.settings.up)
        return [float(v) for v in point]

    def view_settings(self, view: View) -> RenderSettings:
        """The render settings of a still of ``view``: the camera exactly, as look_from and
        look_at (``azimuth`` stays: it places the lights, which the viewer keeps), an
        orthographic view's height and a lens's focus."""
        camera = view.camera()
        settings = self.settings.replace(look_from=tuple(camera["look_from"]),
                                         look_at=tuple(camera["look_at"]),
                                         view_height=camera["view_height"],
                                         focus=camera["focus"])
        # (the exact camera replaces the framing and a standard view)
        return dataclasses.replace(settings, distance=None, standard_view=None)

    def spheres_file(self, path) -> Path | None:
        """The sphere file that :meth:`save_view` writes beside the scene file ``path`` for
        a source held in memory (``NAME.ply``); None for a file's source."""
        return Path(path).with_suffix(".ply") if isinstance(self.scene.source,
                                                             MemorySource) else None

    def save_view(self, view: View, path) -> Path:
        """Write a scene file (``.toml``) that renders ``view``: the source (relative to
        the file's folder), every render setting, the spherize, cloud, atom and overlay
        options that are not the defaults (the viewer draws no overlays; the still of the
        file does). Atomic; returns the path.

        A scene file names files, so it cannot hold a source held in memory (an
        ``ase.Atoms``, a ``Universe``, a pipeline): for one, the spheres the viewer shows
        (its frame, under its atom options and materials) are written as the binary PLY
        :meth:`spheres_file` beside the scene file, which names it as its source. That
        scene renders the view as it is; the object's other frames and the atom options
        (to change them) are not kept."""
        path = Path(path)
        if path.suffix.lower() != ".toml":
            raise InputError(f"{path}: a view is saved as a .toml scene file")
        if self.scene.index is not None:
            raise InputError(f"{self.scene.given}: one cloud of a batch file cannot be named "
                             "in a scene file")
        folder = path.parent.resolve()
        lines = [f"# saved by holorender view: holorender render {path.name}",
                 "# look_from and look_at place the camera; azimuth places the lights"]
        spheres = self.spheres_file(path)
        if spheres is not None:
            save_spheres(spheres, self.spheres)
            lines += [f"# the source, {self.scene.given}, was held in memory: its spheres as "
                      "shown are in", f"# {spheres.name} (its other frames and the [atoms] "
                      "options are not kept)"]
            source = spheres.name
        else:
            source = os.path.relpath(Path(self.scene.source).resolve(), folder)
        lines += [f"source = {_toml(Path(source).as_posix())}"]
        lines += [f"{key} = {_toml(value)}" for key, value in
                  self.view_settings(view).values().items() if value is not None]
        tables = (("spherize", self.scene.spherize), ("cloud", self.scene.cloud),
                  ("atoms", self.scene.atoms),
                  ("overlays", self.scene.overlays)) if spheres is None else ()
        for table, options in tables:
            defaults = type(options)().values()
            changed = {k: v for k, v in options.values().items()
                       if v is not None and v != defaults[k]}
            if changed:
                lines += ["", f"[{table}]"] + [f"{k} = {_toml(v)}" for k, v in changed.items()]
        with atomic_write(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        return path

    def render_still(self, view: View, path, on_pass=None):
        """Render ``view`` as a still of the settings' ``spp`` into ``path`` (PNG or EXR,
        atomic) on the built scene; ``on_pass(spp)`` after each pass. Returns the
        :class:`~holorender.renderer.passes.RenderResult`."""
        view.aim()
        result = self.renderer.render(progress=False, aovs=Path(path).suffix.lower() == ".exr",
                                      interruptible=False, on_pass=on_pass)
        result.save(path)
        return result


def _toml(value) -> str:
    """A TOML value: a string, a number, a boolean or an array of them."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    text = str(value).replace("\\", "\\\\").replace('"', '\\"')
    return f'"{text}"'
