"""Turntables: the camera circles the spheres (or the spheres spin), frame by frame, into
numbered images and a video.

The Mitsuba scene is built once (:class:`~holorender.render.renderer.Renderer`); between
frames only the sensor's ``to_world`` changes, through ``mi.traverse`` (with ``spin``: the
spheres' positions instead), so the kernels compiled for the first frame serve the rest.
:class:`Turntable` holds that scene and renders one frame per call of
:meth:`Turntable.render_frame` -- the seam for rendering frames elsewhere (a worker keeps its
``Turntable`` between frames). :func:`render_turntable` writes the frames of an orbit into a
folder (atomically, resumable, Ctrl-C safe) and :func:`write_video` makes an MP4 (H.264) or a
looping GIF of them.

Angles: frame ``i`` of ``frames`` is at ``azimuth + degrees * i / frames``, so a 360-degree
orbit ends one step before its start and the video loops without a repeated frame.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import secrets
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .atomic import atomic_write
from .errors import InputError
from .render import save_result
from .render.camera import camera_pose, sensor_dict
from .render.film import composite_background, read_exr, to_srgb8
from .render.progress import stop_after_pass
from .render.renderer import RenderResult, Renderer
from .spheres import SphereSet

FRAME_TYPES = ("png", "exr")
VIDEO_TYPES = (".mp4", ".gif")
FRAME_NAME = re.compile(r"^frame_(\d+)\.(png|exr)$")
MANIFEST = ".turntable.json"  # what the frames in a folder were rendered with, for --resume
DEFAULT_FPS = 30.0
VIDEO_BACKGROUND = 1.0  # transparent frames are put on white in videos (MP4 and GIF have no alpha)
STOP_FRAME_NOTICE = "stopping after this frame (Ctrl-C again to abandon it)"


# --------------------------------------------------------------------------- the orbit
def orbit_angles(start: float, degrees: float, frames: int) -> np.ndarray:
    """Azimuths (degrees) of the frames: ``start + degrees * i / frames`` for i < frames."""
    return start + degrees * np.arange(frames, dtype=np.float64) / frames


def frame_seed(seed: int, index: int) -> int:
    """The seed of frame ``index`` of a turntable seeded ``seed`` (31 bits): a function of
    the two alone, so a frame rendered by itself matches the same frame of a full run."""
    return (seed * 0x2545F491 + (index + 1) * 0x9E3779B9 + 0x3C6EF372) & 0x7FFFFFFF


def frame_name(index: int, fmt: str = "png", frames: int = 0) -> str:
    """``frame_0007.png``: four digits, more when the orbit needs them."""
    digits = max(4, len(str(max(frames - 1, 0))))
    return f"frame_{index:0{digits}d}.{fmt}"


def parse_frames_range(text: str, frames: int) -> range:
    """``A:B`` in Python slice semantics (either end may be left out or negative) over the
    frame indices ``0 .. frames-1``; raises InputError for malformed or empty ranges."""
    parts = str(text).split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        a, b = (int(p) if p.strip() else None for p in parts)
    except ValueError:
        raise InputError(f"--frames-range must be A:B (frame indices, as a Python slice), "
                         f"got {text!r}") from None
    selected = range(frames)[slice(a, b)]
    if len(selected) == 0:
        raise InputError(f"--frames-range {text} selects no frame of 0..{frames - 1}")
    return selected


def _rotate_y(vectors: np.ndarray, degrees: float) -> np.ndarray:
    """Turn ``(..., 3)`` vectors about +y the way the azimuth grows (+z towards +x)."""
    t = math.radians(degrees)
    c, s = math.cos(t), math.sin(t)
    v = np.asarray(vectors, dtype=np.float64)
    out = v.copy()
    out[..., 0] = v[..., 0] * c + v[..., 2] * s
    out[..., 2] = -v[..., 0] * s + v[..., 2] * c
    return out


class Turntable:
    """One scene, built once, rendered from the frames' angles: ``render_frame(i)``.

    ``settings.azimuth`` is the start angle; ``elevation``, ``distance``, ``fov`` (or
    ``look_from`` / ``look_at``, whose offset then turns about the vertical through the
    target) place the camera as for a still. The auto-framed distance fits the spheres'
    bounding sphere, which turning does not change, so every frame shows the whole object.
    ``spin``: the camera stays at the start angle and the spheres turn about the vertical
    axis through their bounding sphere's center by minus the frame's angle step -- the same
    views as the orbit, with the lights and the floor staying put.
    """

    def __init__(self, spheres: SphereSet, settings, frames: int, degrees: float = 360.0,
                 spin: bool = False, announce=None):
        if not isinstance(frames, int) or frames < 1:
            raise InputError(f"frames must be a whole number >= 1, got {frames!r}")
        if not math.isfinite(degrees):
            raise InputError(f"degrees must be a finite number, got {degrees!r}")
        import mitsuba as mi  # after the variant choice in Renderer

        self.frames, self.degrees, self.spin = frames, float(degrees), spin
        self.settings = settings
        self.angles = orbit_angles(settings.azimuth, self.degrees, frames)
        start = time.perf_counter()
        self.renderer = Renderer(spheres, settings, announce)
        built = self.renderer.built
        # the scene's own frame, as build_scene made it (y up, in units of the median radius)
        self._centers = built.centers.astype(np.float64)
        self._radii = built.radii
        self.center, self.radius, self._view = built.frame_center, built.frame_radius, built.view
        self._origin, self._target = camera_pose(self.center, self.radius, self._view)
        self._mi = mi
        self._params = mi.traverse(built.scene)
        self._emission = spheres.colors if settings.look == "holodeck" else None
        self._colors = spheres.colors
        self._pose = None  # the angle step (degrees from the start) the spheres are posed at
        if spin:
            # pose once now: the first update through mi.traverse changes the kernel the
            # integrator traces (measured: one more compilation at frame 1 otherwise)
            self._spin_to(0.0)
        self.setup_seconds = time.perf_counter() - start

    # -------------------------------------------------------------------- posing
    def camera(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """``(origin, target)`` of frame ``index``'s camera in scene units (y up)."""
        if self.spin:
            return self._origin, self._target
        step = float(self.angles[index] - self.settings.azimuth)
        if self._view.look_from is None:
            return camera_pose(self.center, self.radius,
                               self._view.replace(azimuth=float(self.angles[index])))
        return self._target + _rotate_y(self._origin - self._target, step), self._target

    def pose(self, index: int) -> None:
        """Put the scene into frame ``index``'s pose (the camera, or the spheres with spin)."""
        mi, params = self._mi, self._params
        if self.spin:
            self._spin_to(float(self.angles[index] - self.settings.azimuth))
            return
        origin, target = self.camera(index)
        to_world = sensor_dict(mi, origin, target, self._view, {}, {}, self.radius)["to_world"]
        params["camera.to_world"] = to_world
        params.update()

    def _spin_to(self, step: float) -> None:
        if step == self._pose:
            return
        mi, params = self._mi, self._params
        centers = self.center + _rotate_y(self._centers - self.center, -step)
        if self.renderer.backend == "fast":
            from .render.shapes import ellipsoids_data
            import drjit as dr
            data = mi.TensorXf(ellipsoids_data(centers.astype(np.float32), self._radii).ravel())
            params["spheres.data"] = data
            params.update()
            scene = self.renderer.built.scene
            shape = next(s for s in scene.shapes() if s.id() == "spheres")
            integrator = scene.integrator()
            integrator.set_spheres(shape, centers.astype(np.float32), self._radii,
                                   self._colors, self._emission)
            dr.make_opaque(integrator.centers)
        else:  # the reference path: one sphere shape each
            for i, (c, r) in enumerate(zip(centers.tolist(), self._radii.tolist())):
                params[f"sphere_{i}.to_world"] = (mi.ScalarTransform4f().translate(c)
                                                  @ mi.ScalarTransform4f().scale(r))
            params.update()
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
        self.pose(index)
        return self.renderer.render(seed=frame_seed(self.settings.seed, index),
                                    progress=progress, aovs=aovs, on_pass=on_pass,
                                    interruptible=interruptible)


# --------------------------------------------------------------------------- frames on disk
def frame_is_complete(path: Path) -> bool:
    """A frame file that can be read back. Frames are written atomically (a temporary file
    renamed into place), so a present file is normally complete; this also rejects empty or
    cut-short files that something else left under a frame's name."""
    try:
        if path.stat().st_size == 0:
            return False
        if path.suffix.lower() == ".png":
            from PIL import Image
            with Image.open(path) as image:
                image.load()
        else:
            read_exr(path)
        return True
    except Exception:  # noqa: BLE001 -- any failure to read means: render it again
        return False


def frames_on_disk(folder, fmt: str | None = None) -> dict[int, Path]:
    """``{index: path}`` of the files named ``frame_NNNN.png`` / ``.exr`` in ``folder``
    (temporary files of interrupted writes, ``.frame_NNNN.png.*.tmp``, never match).
    ``fmt``: only that type; ``None``: PNG if there are any, else EXR."""
    folder = Path(folder)
    found: dict[str, dict[int, Path]] = {"png": {}, "exr": {}}
    if folder.is_dir():
        for entry in folder.iterdir():
            m = FRAME_NAME.match(entry.name)
            if m and entry.is_file():
                found[m.group(2)][int(m.group(1))] = entry
    if fmt is None:
        fmt = "png" if found["png"] else "exr"
    return dict(sorted(found[fmt].items()))


def ordered_frames(folder, fmt: str | None = None) -> list[Path]:
    """The frames in ``folder`` in order; InputError if there are none or one is missing."""
    frames = frames_on_disk(folder, fmt)
    if not frames:
        kind = f".{fmt}" if fmt else ".png or .exr"
        raise InputError(f"{folder}: no frames (frame_0000{kind} ...) in this folder")
    last = max(frames)
    missing = [i for i in range(last + 1) if i not in frames]
    if missing:
        sample = next(iter(frames.values()))
        name = frame_name(missing[0], sample.suffix[1:], last + 1)
        more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
        raise InputError(f"{folder}: frame {missing[0]} ({name}) is missing{more}; "
                         f"frames must be numbered 0..{last} without gaps")
    return list(frames.values())


# --------------------------------------------------------------------------- video
def check_video_path(path) -> Path:
    """``path`` as a Path if a video can be written there (.mp4 or .gif, folder exists)."""
    path = Path(path)
    if path.suffix.lower() not in VIDEO_TYPES:
        raise InputError(f"{path}: unknown video type '{path.suffix}' (expected .mp4 or .gif)")
    if not path.parent.is_dir():
        raise InputError(f"{path}: folder '{path.parent}' does not exist")
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise InputError(f"{path}: folder '{path.parent}' is not writable")
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not a video file")
    return path


def check_fps(fps) -> float:
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 1000):
        raise InputError(f"--fps must be a number in (0, 1000], got {fps!r}")
    return float(fps)


def video_frame(path: Path, exposure: float = 0.0) -> np.ndarray:
    """A frame file as uint8 RGB ``(H, W, 3)``: EXR through the PNG conversion (sRGB,
    ``exposure``), transparency put on white."""
    if path.suffix.lower() == ".exr":
        layers = read_exr(path)
        rgb = layers["rgb"]
        if "alpha" in layers:
            rgb = composite_background(rgb, layers["alpha"], np.full(3, VIDEO_BACKGROUND))
        return to_srgb8(rgb, exposure)
    from PIL import Image
    with Image.open(path) as image:
        if image.mode in ("RGBA", "LA", "P"):
            rgba = np.asarray(image.convert("RGBA"), dtype=np.float32)
            a = rgba[..., 3:4] / 255
            rgb = rgba[..., :3] * a + 255 * VIDEO_BACKGROUND * (1 - a)
            return np.round(rgb).astype(np.uint8)
        return np.asarray(image.convert("RGB"))


def _even(frame: np.ndarray) -> np.ndarray:
    """Pad to even width and height by repeating the last row / column: H.264 in yuv420p
    needs even sizes, and padding keeps the pixels unscaled."""
    h, w = frame.shape[:2]
    return np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")


def write_video(frames, path, fps: float = DEFAULT_FPS, exposure: float = 0.0,
                quality: float = 8.0) -> Path:
    """Write ``frames`` (frame files, or uint8 ``(H, W, 3)`` arrays) as ``path``: ``.mp4``
    (H.264, yuv420p, through imageio-ffmpeg; odd sizes padded to even) or ``.gif`` (looping
    forever; GIF delays are whole hundredths of a second, so ``fps`` is rounded to one).
    Written to a temporary file in the same folder and renamed, so a failed or interrupted
    write leaves no partial video under ``path``."""
    path = check_video_path(path)
    fps = check_fps(fps)
    frames = list(frames)
    if not frames:
        raise InputError(f"{path}: no frames to write")

    def images():
        for f in frames:
            yield f if isinstance(f, np.ndarray) else video_frame(Path(f), exposure)

    suffix = path.suffix.lower()
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp{suffix}")
    try:
        if suffix == ".mp4":
            import imageio.v2 as iio
            writer = iio.get_writer(tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                                    quality=quality, pixelformat="yuv420p", macro_block_size=1,
                                    ffmpeg_log_level="error")
            try:
                for image in images():
                    writer.append_data(_even(image))
            finally:
                writer.close()
        else:
            from PIL import Image
            pictures = [Image.fromarray(image) for image in images()]
            pictures[0].save(tmp, format="GIF", save_all=True, append_images=pictures[1:],
                             duration=max(10, round(1000 / fps / 10) * 10), loop=0,
                             disposal=1, optimize=False)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


# --------------------------------------------------------------------------- a whole turntable
@dataclass
class TurntableRun:
    """What :func:`render_turntable` did.

    ``rendered``: frame indices rendered now, in order; ``skipped``: already complete on
    disk (``resume``); ``interrupted``: Ctrl-C stopped the run (every frame in ``rendered``
    is on disk; the one in progress was not written); ``setup_seconds``: the build;
    ``frame_seconds``: each rendered frame's time (the first includes kernel compilation).
    """
    out_dir: Path
    frames: int
    selected: list[int]
    rendered: list[int] = field(default_factory=list)
    skipped: list[int] = field(default_factory=list)
    interrupted: bool = False
    setup_seconds: float = 0.0
    frame_seconds: list[float] = field(default_factory=list)
    backend: str = "fast"
    fmt: str = "png"

    def path(self, index: int) -> Path:
        return self.out_dir / frame_name(index, self.fmt, self.frames)


class FrameProgress:
    """A bar over the frames on stderr -- frame i of N, time per frame, time left -- with the
    current frame's samples per pixel folded in as its postfix. ``enabled=None``: only on a
    terminal; ``False``: nothing."""

    def __init__(self, total: int, spp: int, enabled: bool | None = None):
        from tqdm import tqdm
        if enabled is None:
            enabled = sys.stderr is not None and sys.stderr.isatty()
        self.spp, self.done_spp, self.frame = spp, 0, None
        self._bar = tqdm(total=total, desc="turntable", unit="frame", file=sys.stderr,
                         disable=not enabled, dynamic_ncols=True, mininterval=0, miniters=1,
                         smoothing=0.3,
                         bar_format="{desc}: frame {n_fmt}/{total_fmt} |{bar}| "
                                    "[{elapsed}<{remaining}, {rate_inv_fmt}{postfix}]")

    def start(self, name: str) -> None:
        self.frame, self.done_spp = name, 0
        self._bar.set_postfix_str(f"{name}: 0/{self.spp} spp", refresh=True)

    def on_pass(self, spp: int) -> None:
        self.done_spp += spp
        self._bar.set_postfix_str(f"{self.frame}: {self.done_spp}/{self.spp} spp", refresh=True)

    def finish(self) -> None:
        self._bar.update(1)

    def close(self) -> None:
        self._bar.close()


def _manifest(settings, frames: int, degrees: float, spin: bool, fmt: str) -> dict:
    values = dataclasses.asdict(settings)
    values.update(frames=frames, degrees=float(degrees), spin=bool(spin), format=fmt)
    return json.loads(json.dumps(values))  # tuples as lists, as read back


def check_manifest(out_dir: Path, manifest: dict) -> None:
    """InputError if ``out_dir``'s frames were rendered with other settings."""
    path = out_dir / MANIFEST
    try:
        previous = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return  # no record (or an unreadable one): trust the frames
    for key in sorted(set(manifest) | set(previous)):
        if previous.get(key) != manifest.get(key):
            raise InputError(f"{out_dir}: its frames were rendered with {key} = "
                             f"{previous.get(key)!r}, not {manifest.get(key)!r}; "
                             f"drop --resume to render them again, or use another --out")


def plan_run(settings, out_dir, frames: int, degrees: float, spin: bool, fmt: str,
             resume: bool, frames_range: range | None) -> tuple["TurntableRun", list[int]]:
    """Check the request, write the run's manifest (after checking the old one when
    resuming) and return the run and the frame indices still to render."""
    if fmt not in FRAME_TYPES:
        raise InputError(f"frame format must be png or exr, got {fmt!r}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    selected = list(frames_range if frames_range is not None else range(frames))
    run = TurntableRun(out_dir, frames, selected, fmt=fmt)
    manifest = _manifest(settings, frames, degrees, spin, fmt)
    if resume:
        check_manifest(out_dir, manifest)
    with atomic_write(out_dir / MANIFEST, "w") as f:
        json.dump(manifest, f, indent=1)
    todo = []
    for index in selected:
        if resume and frame_is_complete(run.path(index)):
            run.skipped.append(index)
        else:
            todo.append(index)
    return run, todo


def render_turntable(spheres: SphereSet, settings, out_dir, frames: int, degrees: float = 360.0,
                     spin: bool = False, fmt: str = "png", resume: bool = False,
                     frames_range: range | None = None, progress: bool | None = None,
                     announce=None, turntable: Turntable | None = None) -> TurntableRun:
    """Render the frames of an orbit into ``out_dir`` as ``frame_NNNN.<fmt>``.

    ``frames_range``: the frame indices to render (default all); ``resume``: skip frames
    already complete on disk. Each frame is written atomically with ``save_result`` (EXR with
    the AOV layers and the variance, like ``render``). The first Ctrl-C lets the current
    frame finish and be written, then stops (``interrupted`` set); a second abandons the
    current frame at once (KeyboardInterrupt propagates; nothing partial is left, every
    finished frame stays). ``turntable``: a prepared :class:`Turntable` for these settings.
    """
    run, todo = plan_run(settings, out_dir, frames, degrees, spin, fmt, resume, frames_range)
    if not todo:
        return run
    table = turntable or Turntable(spheres, settings, frames, degrees, spin, announce)
    run.setup_seconds = table.setup_seconds if turntable is None else 0.0
    run.backend = table.renderer.backend
    bar = FrameProgress(len(todo), settings.spp, progress)
    try:
        with stop_after_pass(notice=None if progress is False else STOP_FRAME_NOTICE) as stop:
            for index in todo:
                if stop.requested:
                    break
                began = time.perf_counter()
                path = run.path(index)
                bar.start(path.name)
                result = table.render_frame(index, aovs=fmt == "exr", on_pass=bar.on_pass)
                save_result(path, result, settings.exposure)
                run.rendered.append(index)
                run.frame_seconds.append(time.perf_counter() - began)
                bar.finish()
            run.interrupted = stop.requested and len(run.rendered) < len(todo)
    finally:
        bar.close()
    return run


# --------------------------------------------------------------------------- command line
def add_turntable_commands(commands) -> None:
    """``holorender turntable`` and ``holorender video`` (called by :mod:`holorender.cli`)."""
    import argparse

    from .cli import add_scene_flags

    cmd = commands.add_parser(
        "turntable", help="frames of the camera circling the spheres, and a video of them",
        description="Render an orbit: the camera circles the spheres' center at the framing "
                    "distance (or --distance, --elevation, --fov; --azimuth is the start) in "
                    "--frames steps over --degrees, or --spin turns the spheres in front of a "
                    "still camera. Frames are written as OUT/frame_0000.png ... (atomically); "
                    "--video makes an MP4 (H.264) or a looping GIF of them. Every setting of "
                    "'render' applies. The first Ctrl-C finishes the current frame and stops; "
                    "--resume then renders only the frames that are missing.",
        epilog="examples:\n"
               "  holorender turntable scenes/palm.scf --frames 120 --out frames/ --video palm.mp4\n"
               "  holorender turntable scenes/palm.toml --frames 60 --out frames/ --spin --video palm.gif --fps 20\n"
               "  holorender turntable scenes/palm.scf --frames 120 --out frames/ --frames-range 0:60\n"
               "  holorender turntable scenes/palm.scf --frames 120 --out frames/ --resume --video palm.mp4",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    cmd.add_argument("sources", nargs=1, metavar="SOURCE",
                     help="sphere file (.scf, .ply), object file to spherize on the way (mesh, "
                          ".iof, .tfo), or scene file (.toml naming its source)")
    g = cmd.add_argument_group("turntable")
    g.add_argument("--frames", type=int, default=120, metavar="N",
                   help="frames in the whole orbit (default 120)")
    g.add_argument("--out", required=True, metavar="DIR",
                   help="folder for the frames (created if missing)")
    g.add_argument("--video", metavar="FILE", help="also write a video of all frames: .mp4 or .gif")
    g.add_argument("--degrees", type=float, default=360.0,
                   help="angle the orbit covers (default 360: the last frame is one step "
                        "before the first, so the video loops)")
    g.add_argument("--spin", action="store_true",
                   help="turn the spheres instead of the camera (the lights stay put)")
    g.add_argument("--fps", type=float, default=DEFAULT_FPS, help="video frame rate (default 30)")
    g.add_argument("--format", choices=FRAME_TYPES, default="png", help="frame type (default png)")
    g.add_argument("--resume", action="store_true",
                   help="keep the frames already complete in DIR, render the rest")
    g.add_argument("--frames-range", metavar="A:B",
                   help="render only frames A..B-1 of the orbit (a Python slice: 0:60, 60:, --frames-range=-10: for the last ten)")
    g.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    g.add_argument("--scheduler", metavar="ADDRESS",
                   help="render the frames on the Dask distributed cluster whose scheduler is "
                        "at ADDRESS (tcp://host:8786); the frames and the video are written here")
    add_scene_flags(cmd)
    cmd.set_defaults(run=run_turntable, preview=False)

    video = commands.add_parser(
        "video", help="make a video of frames already on disk",
        description="Write the frames FRAMES_DIR/frame_0000.png, frame_0001.png, ... (or .exr) "
                    "as an MP4 (H.264) or a looping GIF, without rendering. The frames must be "
                    "numbered from 0 without gaps; transparent frames are put on white.",
        epilog="examples:\n"
               "  holorender video frames/ -o palm.mp4\n"
               "  holorender video frames/ -o palm.gif --fps 15",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    video.add_argument("folder", metavar="FRAMES_DIR", help="folder of frame_NNNN.png/.exr files")
    video.add_argument("-o", "--output", required=True, metavar="VIDEO", help=".mp4 or .gif to write")
    video.add_argument("--fps", type=float, default=DEFAULT_FPS, help="frame rate (default 30)")
    video.add_argument("--format", choices=FRAME_TYPES,
                       help="use these frames (default: png if there are any, else exr)")
    video.add_argument("--exposure", type=float, default=0.0,
                       help="stops of exposure for EXR frames (default 0)")
    video.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    video.set_defaults(run=run_video)


def _resume_command(args) -> str:
    import shlex
    argv = [a for a in args.argv if a != "--resume"]
    return "holorender " + shlex.join(argv + ["--resume"])


def run_turntable(args) -> int:
    from .cli import SETTING_FLAGS, resolve

    if args.frames < 1:
        raise InputError(f"--frames must be a whole number >= 1, got {args.frames}")
    if not math.isfinite(args.degrees) or args.degrees == 0:
        raise InputError(f"--degrees must be a finite number other than 0, got {args.degrees}")
    check_fps(args.fps)
    selected = (parse_frames_range(args.frames_range, args.frames)
                if args.frames_range is not None else range(args.frames))
    video = check_video_path(args.video) if args.video else None
    out_dir = Path(args.out)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"{out_dir}: is a file, not a folder for frames")
    if not out_dir.parent.is_dir() and not out_dir.exists():
        raise InputError(f"{out_dir}: folder '{out_dir.parent}' does not exist")
    out_dir.mkdir(exist_ok=True)
    overrides = {name: getattr(args, name) for name in SETTING_FLAGS}
    spheres, settings, _ = resolve((args.sources[0], out_dir / f"frame_0000.{args.format}"),
                                   overrides, args)
    quiet = args.quiet
    started = time.perf_counter()
    renderer, where = render_turntable, {}
    if getattr(args, "scheduler", None):  # across machines; Dask only imported then
        from .cluster import render_turntable_cluster
        renderer, where = render_turntable_cluster, {"scheduler": args.scheduler}
    try:
        run = renderer(spheres, settings, out_dir, args.frames, args.degrees, args.spin,
                       args.format, args.resume, selected,
                       progress=False if quiet else None,
                       announce=(lambda m: None) if quiet else None, **where)
    except KeyboardInterrupt:
        done = len(frames_on_disk(out_dir, args.format))
        print(f"holorender: interrupted; the frame in progress was not written, {done} of "
              f"{args.frames} frames are in {out_dir}; to go on: {_resume_command(args)}",
              file=sys.stderr)
        return 130
    if run.interrupted:
        left = len(selected) - len(run.skipped) - len(run.rendered)
        print(f"holorender: stopped after {len(run.rendered)} frames, {left} not rendered; "
              f"the finished frames are in {out_dir}; to go on: {_resume_command(args)}",
              file=sys.stderr)
        return 130
    if not quiet:
        per = (f", {np.mean(run.frame_seconds[1:]):.2f} s a frame after the first"
               if len(run.frame_seconds) > 1 else "")
        skipped = f", {len(run.skipped)} already there" if run.skipped else ""
        print(f"{out_dir}: {len(run.rendered)} frames rendered{skipped} "
              f"({settings.width}x{settings.height}, {settings.spp} spp, {len(spheres):,} "
              f"spheres, {run.backend} path, setup {run.setup_seconds:.1f} s{per}; "
              f"{time.perf_counter() - started:.1f} s in all)", file=sys.stderr)
    if video is not None:
        frames = frames_on_disk(out_dir, args.format)
        missing = [i for i in range(args.frames) if i not in frames]
        if missing:
            raise InputError(f"{video}: not written: {frame_name(missing[0], args.format, args.frames)}"
                             f" and {len(missing) - 1} more frames of the orbit are missing; "
                             f"render them, then: holorender video {out_dir} -o {video}"
                             if len(missing) > 1 else
                             f"{video}: not written: {frame_name(missing[0], args.format, args.frames)} "
                             f"is missing; render it, then: holorender video {out_dir} -o {video}")
        write_video([frames[i] for i in range(args.frames)], video, args.fps, settings.exposure)
        if not quiet:
            print(f"{video}: {args.frames} frames at {args.fps:g} fps", file=sys.stderr)
    return 0


def run_video(args) -> int:
    check_fps(args.fps)
    video = check_video_path(args.output)
    folder = Path(args.folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: no such folder")
    frames = ordered_frames(folder, args.format)
    started = time.perf_counter()
    write_video(frames, video, args.fps, args.exposure)
    if not args.quiet:
        print(f"{video}: {len(frames)} frames from {folder} at {args.fps:g} fps "
              f"({time.perf_counter() - started:.1f} s)", file=sys.stderr)
    return 0
