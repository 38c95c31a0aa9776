"""The interactive viewer's model: one scene built once, views of it that move and refine.

A :class:`Viewer` loads a source (any that ``load_scene`` takes: a file, a scene file,
atoms held in memory; or spheres as they are) and builds its scene once, on the fast path.
Each browser tab or notebook widget gets a :class:`View`: an orbit camera (target, azimuth,
elevation, distance, in the scene's frame: y up, in units of the median radius) and the
samples gathered at that camera. :meth:`Viewer.step` renders the next frame of a view:

* while the camera moves, one sample in every other pixel of every other row -- a quarter
  of the work, the same kernels as a still (a camera move poses the built scene, as a
  turntable does, and compiles nothing) -- an image of half the width and height, which
  the page stretches 2x2 (a quarter of the PNG to encode and send);
* once it stops, passes over every pixel (1, 1, 2, 4, ... samples, at most
  :data:`PATHS_PER_PASS` paths) until ``spp``: the very samples a still of the same
  settings takes (:mod:`holorender.renderer.sampler`), so the
  converged frame is that still.

An orthographic view zooms by scaling its height; :meth:`View.standard` turns to a standard
view, :meth:`Viewer.focus_at` focuses a lens on the point under the cursor.

A source of atoms with several frames (a simulation, a trajectory, the models of an NMR
structure) is a film: :meth:`Viewer.show_frame` puts another of its frames into the scene,
through :class:`~holorender.anim.trajectory.Trajectory` (its spheres moved where the next
frame has the same ones, as ``animate`` does; its colormap range and spacing radius fixed at
the first frame's, so that a color means one value in every frame).

:meth:`Viewer.save_view` writes a scene file that renders the view (``holorender render
view.toml``), :meth:`Viewer.render_still` renders it in place. :meth:`Viewer.update`
changes settings (look, lighting, spp, atom options...): the scene is built again for every
view, its spheres made again where the change reaches them, and each view keeps its camera
(in the data's units) but where the change is to the camera's own settings.

    viewer = Viewer(load_scene("scenes/palm.toml", width=320, height=240))
    viewer = Viewer(ase.build.molecule("C60"), width=320, height=240)   # held in memory
    view = viewer.new_view()
    view.orbit(30, 0)                     # degrees of azimuth, of elevation
    frame = viewer.step(view)             # Frame: the image, its samples, the camera
    viewer.save_view(view, "palm-view.toml")
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import mitsuba as mi
import numpy as np

from .. import formats
from ..anim.trajectory import Trajectory, plan_film
from ..app.scene import KIND_DEFAULTS, Overrides, Scene, load_scene
from ..core.atomic import atomic_write
from ..core.config import LIGHTINGS, LOOKS, MATERIALS, STANDARD_VIEWS, Options, \
    RenderSettings
from ..core.spheres import SphereSet
from ..errors import InputError, to_stderr
from ..renderer.camera import camera_pose, camera_up, orbit_direction, standard_direction, \
    view_angles
from ..renderer.film import check_output_path, display_image
from ..renderer.passes import Pass, Renderer
from ..renderer.scene import from_y_up, to_y_up
from ..formats import save_spheres
from ..formats.memory import MemorySource

# what the page may change, and the values it offers
CHOICES = {"look": tuple(LOOKS), "material": MATERIALS, "lighting": LIGHTINGS,
           "background": ("environment", "transparent", "white", "black")}
BACKGROUND_COLORS = {"white": (1.0, 1.0, 1.0), "black": (0.0, 0.0, 0.0)}
# render settings that place the camera: a change to one puts every view at the new camera
CAMERA_SETTINGS = ("azimuth", "elevation", "distance", "look_from", "look_at", "up",
                   "projection", "view_height", "standard_view", "frame_to")
KIND_ATOM_OPTIONS = {key for _, options in KIND_DEFAULTS.values() for key in options}
PATHS_PER_PASS = 1 << 18  # a refining pass at most: ~0.2 s here, so a drag is never kept waiting
MAX_ELEVATION = 89.0
MIN_DISTANCE = 1e-3  # of the framed radius: zooming in stops short of the target


@dataclass(frozen=True)
class Frame:
    """A frame of a view: ``image`` (PIL, 8-bit, RGBA over a transparent background),
    ``spp`` (samples per pixel in it; 1 while moving), ``cap`` (the samples it refines
    to), ``moving`` (a moving camera's quick frame: half the width and height, to be shown
    stretched 2x2), ``seconds`` (its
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
        self.unit, self.cameras = built.unit, self.viewer.cameras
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

    def place(self, camera: dict) -> None:
        """Move to the camera ``camera`` describes, in the data's units and axes, as
        :meth:`camera` gives it: ``look_from`` and ``look_at`` (either kept where left out),
        or ``azimuth``, ``elevation`` and ``distance`` about the target; an orthographic
        ``view_height``, a lens's ``focus`` (a distance, or ``auto``). InputError names a
        key it does not know or a value that is not a number."""
        known = ("look_from", "look_at", "azimuth", "elevation", "distance", "view_height",
                 "focus", "fov", "projection", "aperture")  # the last three: only read
        if not isinstance(camera, dict):
            raise InputError(f"camera: a dict of {', '.join(known[:7])}, got "
                             f"{type(camera).__name__}")
        unknown = sorted(set(camera) - set(known))
        if unknown:
            raise InputError(f"camera: unknown key {unknown[0]!r} (known: {', '.join(known)})")
        unit, up = self.viewer.renderer.built.unit, self.viewer.settings.up

        def point(key, default):
            if camera.get(key) is None:
                return default
            value = _numbers(camera[key], 3, f"camera: {key}")
            return to_y_up(np.asarray(value, float), up) / unit

        def length(key):
            value = _numbers(camera[key], 1, f"camera: {key}")[0]
            if not value > 0:
                raise InputError(f"camera: {key} must be > 0, got {value:g}")
            return value / unit

        if camera.get("look_from") is not None or camera.get("look_at") is not None:
            self.look_at(point("look_from", self.origin), point("look_at", self.target))
        for key in ("azimuth", "elevation"):
            if camera.get(key) is not None:
                setattr(self, key, _numbers(camera[key], 1, f"camera: {key}")[0])
        self.azimuth = (self.azimuth + 180.0) % 360.0 - 180.0
        self.elevation = float(np.clip(self.elevation, -MAX_ELEVATION, MAX_ELEVATION))
        if camera.get("distance") is not None:
            self.distance = max(length("distance"), self._min_distance)
        if camera.get("view_height") is not None:
            if self.view_height is None:
                raise InputError("camera: view_height is an orthographic view's; this one "
                                 "is perspective (projection = orthographic makes one)")
            self.view_height = length("view_height")
        if camera.get("focus") == "auto":  # (as camera() reads a pinhole's too)
            self.focus = None
        elif camera.get("focus") is not None:
            if not self.viewer.settings.aperture > 0:
                raise InputError("camera: focus is a lens's; this camera has none (aperture "
                                 "> 0 gives it one)")
            self.focus = length("focus")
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
        self.viewer.sync(self)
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
        self.viewer.sync(self)
        self.viewer.renderer.built.aim_camera(self.origin, self.target, self.view_height,
                                              self.focus)


class Viewer:
    """One scene built once for the views of it (see the module docstring). ``scene``: a
    :class:`~holorender.app.scene.Scene`, or a source (a file's path, atoms held in memory)
    loaded with :func:`~holorender.app.scene.load_scene` and the settings ``values``;
    ``spheres``: the scene's spheres where they are not read from its source (a
    :class:`~holorender.core.spheres.SphereSet` shown as it is); ``announce``: one-line
    notices (default stderr). Methods that render are not thread-safe: call them from one
    thread."""

    def __init__(self, scene, announce=None, moving_for: float = 0.15,
                 spheres: SphereSet | None = None, **values):
        self.announce = announce or to_stderr
        if not isinstance(scene, Scene):
            scene = load_scene(scene, **values)
        elif values:
            scene = scene.replace(**values)
        self.moving_for = moving_for  # seconds after a camera change that frames stay quick
        self.given_spheres = spheres
        self.generation = -1  # of the built scene: a view of an older one starts again
        self.cameras = 0      # of the camera settings: a view of older ones is reset
        self.kind = None if spheres is not None else _kind(scene)  # what the source holds
        frames = None if spheres is not None else film_frames(scene, self.kind)
        self.frames = frames if frames is not None and len(frames) > 1 else None
        self.frame = self._frame_asked(scene)
        self._load(scene)

    def _frame_asked(self, scene: Scene) -> int:
        """The film's frame ``scene`` asks for (``atoms.frame``; None: the one its source
        shows now), or 0 for a source of one frame."""
        if self.frames is None:
            return 0
        index = self.frames.current if scene.atoms.frame is None else scene.atoms.frame
        return index % len(self.frames)

    def _load(self, scene: Scene, spheres_too: bool = True) -> None:
        """Build ``scene`` (its spheres made again unless ``spheres_too`` is False)."""
        if self.given_spheres is not None and scene.settings.as_mesh:
            raise InputError("as_mesh: renders a mesh source's own triangles; a SphereSet "
                             "has none")
        if self.frames is not None:
            plan = plan_film(scene, self.frames, range(len(self.frames)), "first")
            film = Trajectory(scene, plan, frames=self.frames, announce=self.announce)
            film.show_frame(self.frame)
            self.film, renderer = film, film.renderer
        else:
            if spheres_too:
                self.spheres = (self.given_spheres if self.given_spheres is not None
                                else scene.spheres(self.announce))
                self.surface = scene.surface()
            self.film = None
            renderer = Renderer(self.spheres, scene.settings, self.announce, self.surface)
        if renderer.backend != "fast":
            raise InputError("holorender view needs the fast path (Dr.Jit with LLVM 17 or "
                             "newer); 'render' still works on the reference path")
        self.scene = scene
        self._built(renderer)

    def _built(self, renderer: Renderer) -> None:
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

    @property
    def shown_spheres(self) -> SphereSet:
        """The spheres in the scene now (a film's: its frame's)."""
        return self.film.spheres if self.film is not None else self.spheres

    def new_view(self) -> View:
        return View(self)

    def sync(self, view: View) -> None:
        """Bring ``view`` to the scene built now: its samples cleared; its camera kept, in
        the data's units (the scene's unit, the median radius, may have changed), unless
        the camera's settings changed, which put it at their camera."""
        if view.generation == self.generation:
            return
        view.generation = self.generation
        if view.cameras != self.cameras:
            view.reset()
            return
        scale = view.unit / self.renderer.built.unit
        if scale != 1:
            view.unit = self.renderer.built.unit
            view.target = view.target * scale
            view.distance *= scale
            view.view_height = None if view.view_height is None else view.view_height * scale
            view.focus = None if view.focus is None else view.focus * scale
        view.changed()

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
        """Change a build setting the page picks (look, material, lighting, background)."""
        if key not in CHOICES:
            raise InputError(f"{key}: not a setting the viewer changes (one of "
                             f"{', '.join(CHOICES)})")
        self.update(**{key: BACKGROUND_COLORS.get(value, value) if key == "background"
                       else value})

    def values(self) -> dict:
        """Every setting of the scene by key: the render settings, then the options of its
        kind of source (atoms, spherizing, point clouds; none for spheres)."""
        scene = self.scene
        options = {"atoms": scene.atoms, "clouds": scene.cloud, "spheres": None,
                   None: None}.get("atoms" if self.frames is not None else self.kind,
                                   scene.spherize)
        return {**scene.settings.values(), **(options.values() if options else {})}

    def update(self, **values) -> None:
        """Change settings by key (any of ``load_scene``'s: render settings, atom,
        spherize and point-cloud options), each checked (a bad one is an InputError naming
        it, and nothing changes), and build the scene again where they change it."""
        overrides = Overrides.of(values)
        scene = self.scene
        groups = [f.name for f in dataclasses.fields(scene)  # settings, spherize, atoms...
                  if isinstance(getattr(scene, f.name), Options)]
        changed = dataclasses.replace(scene, **{
            name: getattr(scene, name).replace(**overrides.layer(type(getattr(scene, name))))
            for name in groups})
        changed.overlays.check_camera(changed.settings)
        if changed == scene:
            return
        before, after = scene.settings, changed.settings
        if self.frames is not None and changed.atoms.frame != scene.atoms.frame:
            self.frame = self._frame_asked(changed)
        if any(getattr(before, key) != getattr(after, key) for key in CAMERA_SETTINGS):
            self.cameras += 1
        # the spheres depend on the render settings through the look (the thesis' shading of
        # objects under one that glows) and the material (which [[materials]] groups keep)
        groups = scene.materials or scene.atoms.atom_materials
        spheres_too = (changed.spherize != scene.spherize or changed.cloud != scene.cloud
                       or changed.atoms != scene.atoms or before.as_mesh != after.as_mesh
                       or before.look_preset.emits != after.look_preset.emits
                       or (groups and before.material != after.material))
        self._load(changed, spheres_too)

    # ---------------------------------------------------------------- a film's frames
    def show_frame(self, index: int) -> None:
        """Put frame ``index`` of the film into the scene (negative: from the end); every
        view starts again at its camera. InputError past the film's frames, or for a source
        of one frame."""
        count = len(self.frames) if self.frames is not None else 1
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) \
                or not -count <= index < count:
            raise InputError(f"frame: must be a whole number in 0 .. {count - 1} (the "
                             f"source's frames), got {index!r}")
        index = int(index) % count
        if index != self.frame:
            self.frame = index
            self.film.show_frame(index)
            self._built(self.film.renderer)

    # ---------------------------------------------------------------- frames
    def moving(self, view: View) -> bool:
        return self.moving_left(view) > 0

    def moving_left(self, view: View) -> float:
        """Seconds until ``view``'s camera counts as still (0 or less: it is)."""
        return view.moved_at + self.moving_for - time.monotonic()

    def needs_work(self, view: View) -> bool:
        """Whether :meth:`step` would render something new for ``view``."""
        return (view.sums is None or view.generation != self.generation
                or view.done < self.settings.spp)

    def step(self, view: View, moving: bool | None = None) -> Frame:
        """Render ``view``'s next frame: a quick one while its camera moves (``moving``:
        default, within ``moving_for`` seconds of its last change), else one more pass."""
        start = time.perf_counter()
        self.sync(view)
        moving = self.moving(view) if moving is None else moving
        view.aim()
        view.dirty = False
        if moving:
            sums = self.renderer.trace(Pass(0, 0, 1, self.settings.seed, self.quarter))
            image = self._image(sums, self.quarter_shape)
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

    @property
    def in_memory(self) -> str | None:
        """How messages name the source where it is not a file (spheres given as they are,
        atoms held in memory: ``ase.Atoms (64 atoms)``), else None."""
        if self.given_spheres is not None:
            return "a SphereSet"
        return self.scene.given if isinstance(self.scene.source, MemorySource) else None

    def spheres_file(self, path) -> Path | None:
        """The sphere file that :meth:`save_view` writes beside the scene file ``path`` for
        a source held in memory (``NAME.ply``); None for a file's source."""
        return Path(path).with_suffix(".ply") if self.in_memory else None

    def scene_text(self, view: View, folder=None, name: str = "view.toml") -> str:
        """The scene file (TOML) that renders ``view``: the source (relative to ``folder``,
        default the working folder), every render setting, the spherize, cloud, atom and
        overlay options that are not the defaults (a film's: the frame shown, and the radius
        and colormap range fixed for the film; the viewer draws no overlays, the still of
        the file does). ``name``: the file's. A source held in memory is named as the
        :meth:`spheres_file` of ``name``, which :meth:`save_view` writes."""
        if self.scene.index is not None:
            raise InputError(f"{self.scene.given}: one cloud of a batch file cannot be named "
                             "in a scene file")
        folder = Path(folder or ".").resolve()
        lines = [f"# saved by holorender view: holorender render {name}",
                 "# look_from and look_at place the camera; azimuth places the lights"]
        spheres = self.spheres_file(name)
        if spheres is not None:
            lines += [f"# the source, {self.in_memory}, was held in memory: its spheres as "
                      "shown are in", f"# {spheres.name} (its other frames and the [atoms] "
                      "options are not kept)"]
            source = spheres.name
        else:
            source = _relative(self.scene.source, folder)
        lines.append(f"source = {_toml(source)}")
        lines += [f"{key} = {_toml(value)}" for key, value in
                  self.view_settings(view).values().items() if value is not None]
        scene = self.scene
        atoms = scene.atoms
        if self.film is not None:
            atoms = self.film.scene.atoms.replace(frame=self.frame)
        if atoms.trajectory is not None:  # a scene file's trajectory is relative to it
            atoms = dataclasses.replace(atoms, trajectory=_relative(atoms.trajectory, folder))
        tables = (("spherize", scene.spherize), ("cloud", scene.cloud), ("atoms", atoms),
                  ("overlays", scene.overlays)) if spheres is None else ()
        for table, options in tables:
            defaults = type(options)().values()
            # (the options a kind of atoms has defaults of its own for are written as they
            # are: a crystal's spacefill, the class's default, is not the crystal's)
            changed = {k: v for k, v in options.values().items() if v is not None and (
                v != defaults[k] or (table == "atoms" and k in KIND_ATOM_OPTIONS))}
            if changed:
                lines += ["", f"[{table}]"] + [f"{k} = {_toml(v)}" for k, v in changed.items()]
        return "\n".join(lines) + "\n"

    def save_view(self, view: View, path) -> Path:
        """Write :meth:`scene_text` of ``view`` as the scene file ``path`` (``.toml``),
        the source relative to its folder. Atomic; returns the path.

        A scene file names files, so it cannot hold a source held in memory (an
        ``ase.Atoms``, a ``Universe``, a pipeline, spheres given as they are): for one, the
        spheres the viewer shows (its frame, under its atom options and materials) are
        written as the binary PLY :meth:`spheres_file` beside the scene file, which names it
        as its source. That scene renders the view as it is; the object's other frames and
        the atom options (to change them) are not kept."""
        path = Path(path)
        if path.suffix.lower() != ".toml":
            raise InputError(f"{path}: a view is saved as a .toml scene file")
        text = self.scene_text(view, path.parent, path.name)
        spheres = self.spheres_file(path)
        if spheres is not None:
            save_spheres(spheres, self.shown_spheres)
        with atomic_write(path, "w") as f:
            f.write(text)
        return path

    def render_still(self, view: View, path, on_pass=None, spp: int | None = None,
                     **settings):
        """Render ``view`` as a still into ``path`` (PNG or EXR, atomic): of the settings'
        ``spp`` (or ``spp``) on the built scene, or with other render ``settings``
        (``width``, ``max_depth``...) on a scene built for it; ``on_pass(spp)`` after each
        pass. Returns the :class:`~holorender.renderer.passes.RenderResult`."""
        path = check_output_path(path)
        aovs = path.suffix.lower() == ".exr"
        if settings:  # (not the built scene's: a scene of its own, the view's camera exactly)
            still = self.view_settings(view).replace(**settings, spp=spp)
            renderer = Renderer(self.shown_spheres, still, self.announce,
                                None if self.film is not None else self.surface)
        else:
            view.aim()
            renderer = self.renderer
            if spp is not None and spp != self.settings.spp:  # the same scene, more samples
                renderer = copy.copy(renderer)
                renderer.settings = self.settings.replace(spp=spp)
        result = renderer.render(progress=False, aovs=aovs, interruptible=False,
                                 on_pass=on_pass)
        result.save(path)
        return result


def film_frames(scene: Scene, kind: str | None):
    """The :class:`~holorender.sources.atoms.frames.AtomFrames` of a source of atoms (one
    that holds ``kind``), None for any other source."""
    if scene.atoms.trajectory is None and kind != "atoms":
        return None
    return scene.frames()


def _kind(scene: Scene) -> str:
    """What the scene's source holds: by its format, or ``atoms`` (held in memory)."""
    if isinstance(scene.source, MemorySource):
        return "atoms"
    return formats.format_of(scene.source).kind


def _relative(path, folder: Path) -> str:
    """``path`` relative to ``folder``, with forward slashes."""
    return Path(os.path.relpath(Path(path).resolve(), folder)).as_posix()


def _numbers(value, count: int, name: str) -> list[float]:
    """``value`` as ``count`` finite numbers (one: a number alone); InputError naming it."""
    values = [value] if count == 1 and not isinstance(value, (list, tuple, np.ndarray)) \
        else list(np.ravel(value)) if isinstance(value, np.ndarray) else value
    if not isinstance(values, (list, tuple)) or len(values) != count or any(
            isinstance(v, bool) or not isinstance(v, (int, float, np.number))
            or not math.isfinite(v) for v in values):
        what = "a finite number" if count == 1 else f"{count} finite numbers"
        raise InputError(f"{name}: must be {what}, got {value!r}")
    return [float(v) for v in values]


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
