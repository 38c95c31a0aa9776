"""What each subcommand does: call the Python API with the flags' values, print what happened.

Each function takes the parsed arguments and returns the exit status. Notices go to stderr
(nothing but errors with ``--quiet``); errors are raised and printed by
:func:`holorender.cli.main`.
"""

from __future__ import annotations

import shlex
import sys
import time
import webbrowser
from pathlib import Path

import numpy as np

from ..app import cluster
from ..app import golden as golden_checks
from ..anim.frames import frames_on_disk, parse_frames_range
from ..app.film import animate as render_film
from ..app.scene import Overrides, convert as convert_mesh, load_scene
from ..app.scene import spherize as spherize_source
from ..app.stills import compare as compare_mesh
from ..app.stills import render_batch
from ..app.turntable import turntable as render_turntable
from ..app.turntable import video as write_video
from ..view.viewer import Viewer
from ..sources.atoms.style import AtomOptions
from ..errors import InputError, to_stderr
from ..formats import SPHERE_WRITERS, save_spheres
from ..sources.objects import SpherizeOptions
from ..view.security import OutputFolder
from .parser import SCENE_OPTIONS, flag


def say(*parts) -> None:
    print(*parts, file=sys.stderr)


def overrides(args, groups=SCENE_OPTIONS) -> Overrides:
    """The option flags given, as overrides named by their flags in errors."""
    keys = {key for group in groups for key in group.fields()}
    return Overrides({key: getattr(args, key) for key in keys if hasattr(args, key)}, flag)


def announcer(args):
    return (lambda message: None) if args.quiet else to_stderr


def progress(args):
    return False if args.quiet else None


def tls(args) -> cluster.TLS | None:
    """The ``--tls-*`` files given, None if none is (checked with ``--scheduler`` by the
    API: :func:`holorender.app.cluster.check_scheduler`)."""
    files = (args.tls_ca_file, args.tls_cert, args.tls_key)
    return None if all(f is None for f in files) else cluster.TLS(*files)


# --------------------------------------------------------------------------- stills
def samples_said(result, settings) -> str:
    """The samples of a render in words: adaptive sampling's mean, the time limit's stop."""
    if settings.noise_threshold is not None and result.samples is not None:
        said = (f"{result.samples.mean():.1f} spp on average ({result.samples.min():.0f} .. "
                f"{result.samples.max():.0f})")
    else:
        said = f"{result.spp} spp"
    if result.time_limited:
        said += f" of {settings.spp}, stopped at the time limit of {settings.time_limit:g} s"
    return said


def render(args) -> int:
    """``holorender render`` and ``holorender preview``."""
    def saved(still, result, spheres, worker):
        settings = still.scene.settings
        if result.interrupted:
            say(f"holorender: interrupted after {result.spp} of {settings.spp} "
                f"samples per pixel; saved what was rendered to {still.output}")
        elif not args.quiet:
            h, w = result.rgb.shape[:2]
            what = "the mesh itself" if settings.as_mesh else f"{spheres:,} spheres"
            say(f"{still.output}: {w}x{h}, {samples_said(result, settings)}, {what}, "
                f"{result.backend} path, {result.seconds:.1f} s"
                + (f" on {worker}" if worker else ""))

    def failed(source, error):
        say(f"holorender: error: {error} (skipped)")

    if args.compare:
        if len(args.sources) > 1 or args.out_dir or args.grid or args.scheduler or tls(args):
            raise InputError("--compare: one source, an -o image, rendered here")
        started = time.perf_counter()
        path = compare_mesh(args.sources[0], args.output, overrides(args),
                            progress=progress(args), announce=announcer(args))
        if not args.quiet:
            say(f"{path}: the mesh and its spheres, side by side "
                f"({time.perf_counter() - started:.1f} s)")
        return 0

    batch = render_batch(args.sources, overrides(args), output=args.output,
                         out_dir=args.out_dir, fmt=args.format, preview=args.preview,
                         grid=args.grid, labels=args.labels, scheduler=args.scheduler,
                         tls=tls(args), progress=progress(args), announce=announcer(args),
                         on_saved=saved, on_failed=failed)
    if batch.interrupted:
        if args.scheduler:
            say("holorender: interrupted; the images that arrived are saved")
        return 130
    if (len(batch.stills) > 1 or batch.grid is not None) and (not args.quiet or batch.failed):
        say(f"holorender: rendered {len(batch.saved)} of {len(batch.stills)} images in "
            f"{batch.seconds:.1f} s" + (f", tiled into {batch.grid}" if batch.grid else "")
            + (f"; failed: {', '.join(s for s, _ in batch.failed)}" if batch.failed else ""))
    return 2 if batch.failed else 0


def spherize(args) -> int:
    output = Path(args.output)
    if output.suffix.lower() not in SPHERE_WRITERS:
        raise InputError(f"{output}: spheres are written as .scf or .ply, not '{output.suffix}'")
    started = time.perf_counter()
    spheres = spherize_source(args.source, announcer(args),
                              overrides(args, (SpherizeOptions, AtomOptions)))
    save_spheres(output, spheres)
    if not args.quiet:
        say(f"{output}: {len(spheres):,} spheres from {args.source} "
            f"in {time.perf_counter() - started:.1f} s")
    return 0


def convert(args) -> int:
    count = convert_mesh(args.source, args.output)
    if not args.quiet:
        say(f"{args.output}: {count:,} triangles from {args.source}")
    return 0


# --------------------------------------------------------------------------- animations
def turntable(args) -> int:
    frames_range = (parse_frames_range(args.frames_range, args.frames, "--frames-range")
                    if args.frames_range is not None else None)
    return _frames(args, lambda: render_turntable(
        args.sources[0], args.out, frames=args.frames, degrees=args.degrees, spin=args.spin,
        fmt=args.format, resume=args.resume, frames_range=frames_range, video=args.video,
        fps=args.fps, scheduler=args.scheduler, tls=tls(args), progress=progress(args),
        announce=announcer(args), overrides=overrides(args)), args.frames)


def animate(args) -> int:
    return _frames(args, lambda: render_film(
        args.sources[0], args.out, frames=args.frames, orbit=args.orbit,
        frame_on=args.frame_on, lights_follow=args.lights_follow, seeds=args.seeds,
        fmt=args.format, resume=args.resume, video=args.video, fps=args.fps,
        scheduler=args.scheduler, tls=tls(args), progress=progress(args),
        announce=announcer(args), overrides=overrides(args)))


def _frames(args, render_run, total: int | None = None) -> int:
    """Run a turntable's or a film's ``render_run()`` (``total`` frames, if known before)
    and say what it did: how to go on after Ctrl-C (the same command with --resume), else
    the frames and their times."""
    started = time.perf_counter()
    resume = "holorender " + shlex.join([a for a in args.argv if a != "--resume"] + ["--resume"])
    try:
        run = render_run()
    except KeyboardInterrupt:
        done = len(frames_on_disk(args.out, args.format))
        of = f" of {total}" if total is not None else ""
        say(f"holorender: interrupted; the frame in progress was not written, {done}{of} "
            f"frames are in {args.out}; to go on: {resume}")
        return 130
    if run.interrupted:
        left = len(run.selected) - len(run.skipped) - len(run.rendered)
        say(f"holorender: stopped after {len(run.rendered)} frames, {left} not rendered; the "
            f"finished frames are in {args.out}; to go on: {resume}")
        return 130
    if not args.quiet:
        s = run.settings
        per = (f", {np.mean(run.frame_seconds[1:]):.2f} s a frame after the first"
               if len(run.frame_seconds) > 1 else "")
        skipped = f", {len(run.skipped)} already there" if run.skipped else ""
        say(f"{args.out}: {len(run.rendered)} frames rendered{skipped} ({s.width}x{s.height}, "
            f"{s.spp} spp, {run.spheres:,} spheres, {run.backend} path, setup "
            f"{run.setup_seconds:.1f} s{per}; {time.perf_counter() - started:.1f} s in all)")
        if run.video is not None:
            say(f"{run.video}: {run.frames} frames at {args.fps:g} fps")
    return 0


def video(args) -> int:
    started = time.perf_counter()
    path = write_video(args.folder, args.output, args.fps, args.format, args.exposure)
    if not args.quiet:
        say(f"{path}: {len(frames_on_disk(args.folder, args.format))} frames from "
            f"{args.folder} at {args.fps:g} fps ({time.perf_counter() - started:.1f} s)")
    return 0


# --------------------------------------------------------------------------- the viewer
def view(args) -> int:
    """``holorender view``: serve the page until Ctrl-C."""
    from ..view.server import ViewServer, listen  # aiohttp is loaded for this command alone

    sock = listen(args.port)  # a port in use, or a bad folder, says so before the scene is built
    folder = OutputFolder(args.out_dir)
    announce = announcer(args)
    # refusals are said even with --quiet: someone tried to use the server
    server = ViewServer(Viewer(load_scene(args.sources[0], overrides(args)), announce),
                        folder, args.token, announce=to_stderr)

    def ready(url):
        say(f"holorender view: {url} (Ctrl-C stops)")
        if args.browser:
            webbrowser.open(url)

    server.serve_forever(sock, ready)
    if not args.quiet:
        say("holorender view: stopped")
    return 0


# --------------------------------------------------------------------------- goldens
def golden(args) -> int:
    scenes = golden_checks.find_scenes(args.scenes, args.scenes_dir)
    if args.golden_command == "check":
        return golden_checks.check(scenes, args.golden_dir, args.report_dir, quiet=args.quiet)
    return golden_checks.update(scenes, args.golden_dir, quiet=args.quiet)
