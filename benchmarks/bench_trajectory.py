"""Films of trajectories: seconds per frame with the spheres moved between frames
(``holorender animate``) against a fresh build per frame and against OVITO's
``Viewport.render_anim`` (Tachyon and OSPRay) on the same file; and the flicker of the two
seed choices.

``--speed``: a LAMMPS dump (made once, kept in ``--cache``) of ``--frames`` timesteps of N
atoms of 3 types in a cubic periodic box of number density 0.8, each atom taking a random
step of 0.05 between timesteps; 640x480, 16 spp; every particle of OVITO's default radius,
0.5, on both sides (as in ``bench_science.py``: the same spheres). Each side runs in a fresh
process of its own and reports the whole film's seconds over its frames (read, spheres,
scene, kernels, passes, PNG) and, for holorender, the frames after the first:

* ``moved``: ``holorender.animate(dump, frames/)``: built once, the spheres moved;
* ``fresh``: each frame's spheres built into a new scene
  (:class:`~holorender.renderer.passes.Renderer`), under the same camera and seed;
* ``OVITO tachyon`` / ``OVITO ospray``: ``import_file(dump)`` + ``render_anim`` of every
  frame, ``TachyonRenderer(antialiasing_samples=16)`` and
  ``OSPRayRenderer(samples_per_pixel=16, refinement_iterations=1)``.

``--flicker``: a film at 4 spp, 320x240, of 2,000 atoms of which those on the left stay put
and those on the right move each frame, rendered with the same seed in every frame and with
a fresh seed per frame; the mean absolute frame-to-frame difference of the static pixels
(the image's left 40 %, where only still atoms are seen) and of the moving ones, and the
error of one frame against a 1024-spp reference (the seed choice must not make a frame
worse).

Run from the repository root (OVITO in a virtual environment of its own, as in
``bench_science.py``)::

    python benchmarks/bench_trajectory.py --flicker
    python benchmarks/bench_trajectory.py --speed --ovito ~/ovito-venv/bin/python

Timings on a shared machine are noisy: run it twice and compare the runs.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import bench_science  # its worker runner and dumps (benchmarks/ is on a script's path)

ROOT = Path(__file__).resolve().parents[1]
WIDTH, HEIGHT, SPP = 640, 480, 16
STEP = 0.05  # how far the atoms move between timesteps


# --------------------------------------------------------------------------- the workers
def holorender_moved(job: dict) -> dict:
    import holorender

    start = time.perf_counter()
    run = holorender.animate(job["path"], job["out"], width=WIDTH, height=HEIGHT, spp=SPP,
                             atom_radius=bench_science.RADIUS, progress=False,
                             announce=lambda message: None)
    total = time.perf_counter() - start
    return {"per_frame": total / len(run.rendered),
            "after_first": sum(run.frame_seconds[1:]) / max(1, len(run.frame_seconds) - 1)}


def holorender_fresh(job: dict) -> dict:
    import numpy as np
    from holorender.anim.trajectory import plan_film
    from holorender.app.scene import load_scene
    from holorender.renderer.film import save_image
    from holorender.renderer.passes import Renderer

    start = time.perf_counter()
    scene = load_scene(job["path"], width=WIDTH, height=HEIGHT, spp=SPP,
                       atom_radius=bench_science.RADIUS)
    frames = scene.frames()
    plan = plan_film(scene, frames, range(len(frames)))
    settings = scene.settings.replace(frame_to=plan.frame_to)
    times = []
    for i in range(len(frames)):
        began = time.perf_counter()
        spheres, _ = scene.frame_spheres(frames[i])
        result = Renderer(spheres, settings, lambda message: None).render(seed=settings.seed,
                                                                          progress=False)
        save_image(Path(job["out"]) / f"frame_{i:04d}.png", result.rgb, result.alpha)
        times.append(time.perf_counter() - began)
    total = time.perf_counter() - start
    return {"per_frame": total / len(frames), "after_first": float(np.mean(times[1:]))}


def ovito_anim(job: dict) -> dict:
    start = time.perf_counter()
    renderer, pipeline, viewport = bench_science.ovito_scene(job)
    frames = pipeline.num_frames
    viewport.render_anim(size=(WIDTH, HEIGHT), filename=str(Path(job["out"]) / "frame.png"),
                         renderer=renderer)
    return {"per_frame": (time.perf_counter() - start) / frames}


def flicker(job: dict) -> dict:
    import numpy as np
    from holorender.anim.trajectory import Trajectory, plan_film
    from holorender.app.scene import load_scene
    from holorender.sources.atoms import AtomFrames, Atoms

    rng = np.random.default_rng(1)
    n, count = 2000, 6
    still = rng.uniform([-12, -6, -6], [-1, 6, 6], (n // 2, 3))
    moving = rng.uniform([1, -6, -6], [12, 6, 6], (n // 2, 3))
    frames = []
    for f in range(count):
        p = np.concatenate([still, moving + rng.normal(0, 0.3, moving.shape) * (f > 0)])
        frames.append(Atoms(p, elements=np.full(n, "C"), source=f"flicker[{f}]"))
    film = AtomFrames.of(frames, "flicker")
    scene = load_scene(ROOT / "scenes" / "lj.dump", width=320, height=240, spp=4, azimuth=0,
                       elevation=0)
    plan = plan_film(scene, film, range(count))
    out = {}
    left = slice(0, int(0.4 * 320))
    right = slice(int(0.6 * 320), 320)
    reference = Trajectory(scene.replace(spp=1024), plan, frames=film).render_frame(0).rgb
    for seeds in ("same", "fresh"):
        movie = Trajectory(scene, plan, seeds=seeds, frames=film)
        images = [np.clip(movie.render_frame(k).rgb, 0, 1) for k in range(count)]
        diffs = [np.abs(b - a) for a, b in zip(images, images[1:])]
        out[seeds] = {"static": float(np.mean([d[:, left].mean() for d in diffs])),
                      "moving": float(np.mean([d[:, right].mean() for d in diffs])),
                      "frame_mse": float(np.mean((images[0] - np.clip(reference, 0, 1)) ** 2))}
    return out


WORKERS = {"holorender_moved": holorender_moved, "holorender_fresh": holorender_fresh,
           "ovito_anim": ovito_anim, "flicker": flicker}


def run(python: str, job: dict) -> dict:
    """One of this file's workers in a fresh ``python`` process (bench_science's runner)."""
    return bench_science.run(python, job, __file__)


def measure_speed(args) -> None:
    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    print(f"{WIDTH}x{HEIGHT}, {SPP} spp, {args.frames} frames: seconds per frame over the whole "
          "film (holorender: also the frames after the first)")
    for n in args.sizes:
        path = bench_science.make_dump(cache / f"film_{n}_{args.frames}.dump", n,
                                       frames=args.frames, step=STEP)
        sides = [("moved", sys.executable, {"worker": "holorender_moved"}),
                 ("fresh", sys.executable, {"worker": "holorender_fresh"})]
        if args.ovito:
            sides += [(f"OVITO {r}", args.ovito, {"worker": "ovito_anim", "renderer": r})
                      for r in ("tachyon", "ospray")]
        for name, python, job in sides:
            with tempfile.TemporaryDirectory() as out:
                result = run(python, {**job, "path": str(path), "out": out})
            said = result.get("error") or (
                f"{result['per_frame']:.2f} s/frame"
                + (f", {result['after_first']:.2f} after the first" if "after_first" in result
                   else ""))
            print(f"{n:>9,} atoms  {name:<14} {said}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", action="store_true", help="seconds per frame")
    parser.add_argument("--flicker", action="store_true", help="the seed choices' flicker")
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--frames", type=int, default=4)
    parser.add_argument("--ovito", default=os.environ.get("HOLORENDER_OVITO"),
                        help="OVITO's Python (its own virtual environment)")
    parser.add_argument("--cache", default=os.path.join(tempfile.gettempdir(),
                                                        "holorender-bench-trajectory"))
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        job = json.loads(args.worker)
        print("RESULT " + json.dumps(WORKERS[job["worker"]](job)), flush=True)
        return
    if args.flicker:
        result = run(sys.executable, {"worker": "flicker"})
        print("flicker, 320x240 at 4 spp, 6 frames: mean |frame - previous frame| (linear RGB)")
        for seeds, r in (result.items() if "error" not in result else [("error", result)]):
            print(f"  {seeds:<6} {r}")
    if args.speed:
        measure_speed(args)


if __name__ == "__main__":
    main()
