"""A turntable's frames on disk: ``OUT/frame_0000.png`` ..., each written atomically, and the
record that lets an interrupted run resume (:func:`plan_run`, :func:`render_turntable`)."""

from __future__ import annotations

import dataclasses
import json
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

from PIL import Image

from ..core.atomic import atomic_write
from ..core.progress import STOP_FRAME_NOTICE, FrameProgress, stop_after_pass
from ..core.spheres import SphereSet
from ..errors import InputError
from ..renderer.film import read_exr
from .orbit import Turntable

FRAME_TYPES = ("png", "exr")
FRAME_NAME = re.compile(r"^frame_(\d+)\.(png|exr)$")
MANIFEST = ".turntable.json"  # what the frames in a folder were rendered with, for --resume


def frame_name(index: int, fmt: str = "png", frames: int = 0) -> str:
    """``frame_0007.png``: four digits, more when the orbit needs them."""
    digits = max(4, len(str(max(frames - 1, 0))))
    return f"frame_{index:0{digits}d}.{fmt}"


def parse_frames_range(text: str, frames: int, name: str = "frames_range",
                       step: bool = False) -> range:
    """``A:B`` (with ``step``, also ``A:B:STEP``) in Python slice semantics (either end may
    be left out or negative) over the frame indices ``0 .. frames-1``; raises InputError
    naming ``name`` for malformed or empty ranges."""
    parts = str(text).split(":")
    form = "A:B or A:B:STEP" if step else "A:B"
    try:
        if len(parts) not in ((2, 3) if step else (2,)):
            raise ValueError
        a, b, *step = (int(p) if p.strip() else None for p in parts)
        step = step[0] if step else None
        if step is not None and step < 1:
            raise ValueError
    except ValueError:
        raise InputError(f"{name}: must be {form} (frame indices, as a Python slice"
                         f"{', STEP >= 1' if step else ''}), got {text!r}") from None
    selected = range(frames)[slice(a, b, step)]
    if len(selected) == 0:
        raise InputError(f"{name}: {text} selects no frame of 0..{frames - 1}")
    return selected


def frame_is_complete(path: Path) -> bool:
    """A frame file that can be read back. Frames are written atomically (a temporary file
    renamed into place), so a present file is normally complete; this also rejects empty or
    cut-short files that something else left under a frame's name."""
    try:
        if path.stat().st_size == 0:
            return False
        if path.suffix.lower() == ".png":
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


# --------------------------------------------------------------------------- a whole turntable
@dataclass
class TurntableRun:
    """What :func:`render_turntable` did.

    ``rendered``: frame indices rendered now, in order; ``skipped``: already complete on
    disk (``resume``); ``interrupted``: Ctrl-C stopped the run (every frame in ``rendered``
    is on disk; the one in progress was not written); ``setup_seconds``: the build;
    ``frame_seconds``: each rendered frame's time (the first includes kernel compilation);
    ``spheres``: how many; ``video``: the video written of the frames, if one was;
    ``settings``: the render settings; ``kind``: what the frames are of (the progress
    bar's label: ``turntable``, ``film``).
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
    spheres: int = 0
    video: Path | None = None
    settings: object = None
    kind: str = "turntable"

    def path(self, index: int) -> Path:
        return self.out_dir / frame_name(index, self.fmt, self.frames)


def _manifest(settings, frames: int, fmt: str, record: dict) -> dict:
    values = dataclasses.asdict(settings)
    values.update(frames=frames, format=fmt, **record)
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


def plan_run(settings, out_dir, frames: int, fmt: str, resume: bool,
             frames_range: range | None, record: dict) -> tuple["TurntableRun", list[int]]:
    """Check the request, write the run's manifest (``settings``, ``frames``, ``fmt`` and
    ``record``: what else makes the frames -- a turntable's degrees and spin, a film's
    trajectory frames), after checking the old one when resuming, and return the run and the
    frame indices still to render."""
    if fmt not in FRAME_TYPES:
        raise InputError(f"frame format must be png or exr, got {fmt!r}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    selected = list(frames_range if frames_range is not None else range(frames))
    run = TurntableRun(out_dir, frames, selected, fmt=fmt, settings=settings)
    manifest = _manifest(settings, frames, fmt, record)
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


def turntable_record(degrees: float, spin: bool, overlays=None) -> dict:
    """What a turntable's manifest records besides the settings (the options of its
    ``overlays``, where it has some: they are drawn into its frames)."""
    record = {"degrees": float(degrees), "spin": bool(spin)}
    if overlays is not None:
        record["overlays"] = dataclasses.asdict(overlays.options)
    return record


def render_turntable(spheres: SphereSet, settings, out_dir, frames: int, degrees: float = 360.0,
                     spin: bool = False, fmt: str = "png", resume: bool = False,
                     frames_range: range | None = None, progress: bool | None = None,
                     announce=None, turntable: Turntable | None = None,
                     surface=None, overlays=None) -> TurntableRun:
    """Render the frames of an orbit into ``out_dir`` as ``frame_NNNN.<fmt>``.

    ``frames_range``: the frame indices to render (default all); ``resume``: skip frames
    already complete on disk. Each frame is written atomically (``RenderResult.save``: EXR with
    the AOV layers and the variance, like ``render``). The first Ctrl-C lets the current
    frame finish and be written, then stops (``interrupted`` set); a second abandons the
    current frame at once (KeyboardInterrupt propagates; nothing partial is left, every
    finished frame stays). ``turntable``: a prepared :class:`Turntable` for these settings;
    ``surface``: the object's own triangles in place of its spheres (``--as-mesh``);
    ``overlays``: the :class:`~holorender.renderer.overlays.Overlays` drawn over each frame.
    """
    run, todo = plan_run(settings, out_dir, frames, fmt, resume, frames_range,
                         turntable_record(degrees, spin, overlays))
    if turntable is not None:
        return render_frames(run, todo, lambda: turntable, progress, built=False)
    return render_frames(run, todo, lambda: Turntable(spheres, settings, frames, degrees, spin,
                                                      announce, surface, overlays), progress)


def render_frames(run: TurntableRun, todo: list[int], build, progress: bool | None = None,
                  built: bool = True) -> TurntableRun:
    """Render the frames ``todo`` of ``run`` (from :func:`plan_run`) with the scene
    ``build()`` makes -- a :class:`Turntable`, a film's
    :class:`~holorender.anim.trajectory.Trajectory`: anything with ``render_frame(index,
    aovs=, on_pass=)``, ``renderer`` and ``setup_seconds`` -- built only if a frame is left
    (``built``: its setup counts as this run's). Ctrl-C as :func:`render_turntable`."""
    if not todo:
        return run
    table = build()
    run.setup_seconds = table.setup_seconds if built else 0.0
    settings, fmt = run.settings, run.fmt
    run.backend = table.renderer.backend
    bar = FrameProgress(len(todo), settings.spp, progress, run.kind)
    try:
        with stop_after_pass(notice=None if progress is False else STOP_FRAME_NOTICE) as stop:
            for index in todo:
                if stop.requested:
                    break
                began = time.perf_counter()
                path = run.path(index)
                bar.start(path.name)
                result = table.render_frame(index, aovs=fmt == "exr", on_pass=bar.on_pass)
                result.save(path)
                run.rendered.append(index)
                run.frame_seconds.append(time.perf_counter() - began)
                bar.finish()
            run.interrupted = stop.requested and len(run.rendered) < len(todo)
    finally:
        bar.close()
    return run
