"""Films of simulations: one image per frame of a trajectory, into a folder, here or on a Dask
cluster, and a video of them -- the turntable's frames, manifest, resume, Ctrl-C, progress
bar and video, with the frames of a file in place of the angles of an orbit.

    run = animate("scenes/lj.dump", "frames/", video="lj.mp4")
    run = animate("top.psf", "frames/", trajectory="traj.dcd", frames="0:100:2", orbit=90)

See :mod:`holorender.anim.trajectory` for the camera, the colors, the moved spheres, the bonds
and the seeds.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
from dataclasses import dataclass

from . import cluster
from ..anim.frames import FRAME_TYPES, TurntableRun, parse_frames_range, plan_run, \
    render_frames
from ..anim.trajectory import FRAME_ON, SEEDS, FilmPlan, Trajectory, plan_film
from ..anim.video import DEFAULT_FPS, check_fps, check_video_path
from ..core.config import Number, checked, plain
from ..errors import InputError
from ..formats.memory import MemorySource
from .scene import Overrides, Scene, load_scene
from .turntable import frames_folder, video_of_frames

ORBIT = Number(what="a finite number of degrees")


@dataclass(frozen=True)
class FilmJob:
    """Everything a cluster worker needs to render any frame of a film: the scene (its
    trajectory is read on the worker, at the same path), the plan, the camera's orbit."""
    scene: Scene
    plan: FilmPlan
    orbit: float
    lights_follow: bool
    seeds: str
    aovs: bool
    code: str  # the client's code_digest()

    @property
    def key(self) -> str:
        h = hashlib.sha1()
        for path in (self.scene.source, self.scene.atoms.trajectory):
            if path is not None:  # the files as they are now: a rewritten file is a new job
                stat = os.stat(path)
                h.update(repr((os.fspath(path), stat.st_size, stat.st_mtime_ns)).encode())
        h.update(repr((self.scene.settings, self.scene.atoms, self.scene.materials,
                       self.scene.overlays, self.plan, self.orbit, self.lights_follow,
                       self.seeds, self.aovs)).encode())
        return h.hexdigest()[:20]

    def build(self) -> Trajectory:
        """On a worker: the film, its first frame built."""
        return Trajectory(self.scene, self.plan, self.orbit, self.lights_follow, self.seeds)


def animate(source, out_dir, *, frames=None, orbit: float = 0.0, frame_on: str = "all",
            lights_follow: bool = False, seeds: str = "auto", fmt: str = "png",
            resume: bool = False, video=None, fps: float = DEFAULT_FPS,
            scheduler: str | None = None, tls: cluster.TLS | None = None,
            progress: bool | None = None, announce=None, overrides=None,
            **values) -> TurntableRun:
    """Render a film of the frames of ``source`` (a simulation or molecule file of many
    frames, a topology with ``trajectory=``, a ``.toml`` scene naming one, frames held in
    memory -- a list of ``ase.Atoms``, an MDAnalysis ``Universe``, an OVITO ``Pipeline``,
    see :mod:`holorender.formats.memory` -- or a :class:`~holorender.app.scene.Scene`;
    loaded with ``overrides`` and keyword ``values``)
    into ``out_dir`` as ``frame_0000.png`` ... (or ``.exr``), one image per trajectory
    frame, and with ``video`` (``.mp4`` or ``.gif``) a video of them at ``fps``.

    ``frames``: the trajectory frames to show, ``"START:STOP:STEP"`` (a Python slice) or a
    ``range`` (default all); film frame ``k`` is the ``k``-th of them. The camera is framed
    on the bounds of all of them (``frame_on="first"``: of the first); ``orbit``: degrees it
    turns over the film, the lights staying with the scene (``lights_follow``: they turn
    with the camera); ``seeds``: see :class:`~holorender.anim.trajectory.Trajectory`.
    ``resume``, ``scheduler``, ``tls``, Ctrl-C and the returned
    :class:`~holorender.anim.frames.TurntableRun` as for
    :func:`~holorender.app.turntable.turntable`; a film of frames held in memory renders
    here, not on a cluster (its workers read the frames from the files).
    """
    scheduler = cluster.check_scheduler(scheduler, tls)
    orbit = checked(ORBIT, orbit, "orbit")
    if frame_on not in FRAME_ON:
        raise InputError(f"frame_on: must be one of {', '.join(FRAME_ON)}, got {frame_on!r}")
    if seeds not in SEEDS:
        raise InputError(f"seeds: must be one of {', '.join(SEEDS)}, got {seeds!r}")
    if fmt not in FRAME_TYPES:
        raise InputError(f"format: must be one of {', '.join(FRAME_TYPES)}, got {fmt!r}")
    fps = check_fps(fps)
    video = check_video_path(video) if video is not None else None
    out_dir = frames_folder(out_dir)
    if isinstance(source, Scene):
        scene = source.replace(**values) if values else source
    else:
        scene = load_scene(source, Overrides.of(overrides, values))
    if scheduler and isinstance(scene.source, MemorySource):
        raise InputError(f"{scene.given}: a film of frames held in memory renders here: a "
                         "cluster's workers read a film's frames from its files (leave out "
                         "scheduler, or save the frames to a file)")
    trajectory = scene.frames()
    name = overrides.name if isinstance(overrides, Overrides) else plain  # --frames
    if isinstance(frames, str):
        frames = parse_frames_range(frames, len(trajectory), name("frames"), step=True)
    indices = list(frames) if frames is not None else list(range(len(trajectory)))
    if not indices or not all(-len(trajectory) <= i < len(trajectory) for i in indices):
        raise InputError(f"{name('frames')}: {frames} is not within the {len(trajectory)} "
                         f"frames of {trajectory.source}")
    indices = [i % len(trajectory) for i in indices]
    count = len(indices)
    record = {"film": str(scene.source), "trajectory": scene.atoms.trajectory,
              "atoms": dataclasses.asdict(scene.atoms), "indices": indices, "orbit": orbit,
              "frame_on": frame_on, "lights_follow": bool(lights_follow), "seeds": seeds}
    if scene.overlays.drawn:  # (drawn into the frames)
        record["overlays"] = dataclasses.asdict(scene.overlays)
    run, todo = plan_run(scene.settings, out_dir, count, fmt, resume, None, record)
    run.kind = "film"
    if todo:  # (the frames are read for the plan only when one is left to render)
        plan = plan_film(scene, trajectory, indices, frame_on, announce, progress)
        run.spheres = plan.spheres
        if scheduler:
            cluster.render_job_cluster(
                lambda: FilmJob(scene, plan, orbit, bool(lights_follow), seeds, fmt == "exr",
                                cluster.code_digest()),
                run, todo, progress, announce, scheduler, tls)
        else:
            render_frames(run, todo, lambda: Trajectory(scene, plan, orbit, lights_follow,
                                                        seeds, trajectory, announce), progress)
    if video is not None and not run.interrupted:
        run.video = video_of_frames(out_dir, fmt, count, video, fps, scene.settings.exposure)
    return run
