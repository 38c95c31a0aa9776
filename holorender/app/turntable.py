"""Turntables: the frames of an orbit (or a spin) of a scene into a folder, here or on a Dask
cluster, and a video of them.

    run = turntable("scenes/palm.toml", "frames/", frames=120, video="palm.mp4")
    run.rendered          # the frame indices rendered now
    video("frames/", "palm.gif", fps=15)      # a video of frames on disk

See :mod:`holorender.anim` for the orbit, the frame files and the video.
"""

from __future__ import annotations

from pathlib import Path

from . import cluster
from ..anim.frames import FRAME_TYPES, TurntableRun, frame_name, frames_on_disk, \
    ordered_frames, parse_frames_range, render_turntable
from ..anim.video import DEFAULT_FPS, check_fps, check_video_path, write_video
from ..core.config import Number, Whole, checked
from ..errors import InputError
from .scene import Overrides, Scene, load_scene

FRAMES = Whole(1)
DEGREES = Number(nonzero=True, what="a finite number other than 0")



def frames_folder(out_dir) -> Path:
    """``out_dir`` as a Path, once it can hold frames (a folder, or one that can be made in
    a folder that exists); InputError otherwise."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"{out_dir}: is a file, not a folder for frames")
    if not out_dir.exists() and not out_dir.parent.is_dir():
        raise InputError(f"{out_dir}: folder '{out_dir.parent}' does not exist")
    return out_dir

def turntable(scene, out_dir, *, frames: int = 120, degrees: float = 360.0, spin: bool = False,
              fmt: str = "png", resume: bool = False, frames_range=None, video=None,
              fps: float = DEFAULT_FPS, scheduler: str | None = None,
              tls: cluster.TLS | None = None, progress: bool | None = None, announce=None,
              overrides=None,
              **values) -> TurntableRun:
    """Render a turntable of ``scene`` (a :class:`~holorender.app.scene.Scene` or a source,
    loaded with ``overrides`` and keyword ``values``) into ``out_dir`` as
    ``frame_0000.png`` ... (or ``.exr``), and with ``video`` (``.mp4`` or ``.gif``) a video of
    all ``frames`` at ``fps``.

    The camera circles the scene's center (``spin``: the spheres turn instead) over
    ``degrees`` in ``frames`` steps. ``frames_range``: a ``range`` or ``"A:B"`` (a Python
    slice) of the frames to render now; ``resume``: keep the frames already complete in
    ``out_dir``. ``scheduler``: render the frames on the Dask cluster there (written here);
    ``tls``: the :class:`~holorender.app.cluster.TLS` files of a ``tls://`` scheduler.
    Returns the :class:`~holorender.anim.frames.TurntableRun`; Ctrl-C ends the run after
    the current frame (``interrupted``), a second at once (KeyboardInterrupt, every finished
    frame kept). The video needs every frame of the orbit on disk: :class:`InputError`
    naming the missing one otherwise.
    """
    scheduler = cluster.check_scheduler(scheduler, tls)
    frames = checked(FRAMES, frames, "frames")
    degrees = checked(DEGREES, degrees, "degrees")
    if fmt not in FRAME_TYPES:
        raise InputError(f"format: must be one of {', '.join(FRAME_TYPES)}, got {fmt!r}")
    fps = check_fps(fps)
    if isinstance(frames_range, str):
        frames_range = parse_frames_range(frames_range, frames)
    video = check_video_path(video) if video is not None else None
    out_dir = frames_folder(out_dir)
    if not isinstance(scene, Scene):
        scene = load_scene(scene, Overrides.of(overrides, values))
    elif values:
        scene = scene.replace(**values)
    surface = scene.surface(scheduler)
    out_dir.mkdir(exist_ok=True)
    spheres, _, info = scene.loaded(announce)
    overlays = scene.overlays_of(info)
    if scheduler:
        run = cluster.render_turntable_cluster(
            spheres, scene.settings, out_dir, frames, degrees, spin, fmt, resume, frames_range,
            progress=progress, announce=announce, scheduler=scheduler, tls=tls,
            overlays=overlays)
    else:
        run = render_turntable(spheres, scene.settings, out_dir, frames, degrees, spin, fmt,
                               resume, frames_range, progress=progress, announce=announce,
                               surface=surface, overlays=overlays)
    run.spheres = len(spheres)
    if video is not None and not run.interrupted:
        run.video = video_of_frames(out_dir, fmt, frames, video, fps, scene.settings.exposure)
    return run


def video_of_frames(out_dir: Path, fmt: str, frames: int, video: Path, fps: float,
                    exposure: float) -> Path:
    """Write frames ``0 .. frames-1`` in ``out_dir`` as ``video``; :class:`InputError`
    naming the first missing one, and the command that writes the video later, if any is
    missing."""
    on_disk = frames_on_disk(out_dir, fmt)
    missing = [frame_name(i, fmt, frames) for i in range(frames) if i not in on_disk]
    if missing:
        more = f" and {len(missing) - 1} more frames are" if len(missing) > 1 else " is"
        raise InputError(f"{video}: not written: {missing[0]}{more} missing; render them, "
                         f"then: holorender video {out_dir} -o {video}")
    return write_video([on_disk[i] for i in range(frames)], video, fps, exposure)


def video(folder, output, fps: float = DEFAULT_FPS, fmt: str | None = None,
          exposure: float = 0.0) -> Path:
    """Write the frames already in ``folder`` (``frame_0000.png`` ..., or ``.exr``; ``fmt``
    picks one where both are there) as the video ``output`` (``.mp4`` or ``.gif``), without
    rendering. The frames must be numbered from 0 without gaps. Returns the video's path."""
    fps = check_fps(fps)
    output = check_video_path(output)
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: no such folder")
    return write_video(ordered_frames(folder, fmt), output, fps, exposure)
