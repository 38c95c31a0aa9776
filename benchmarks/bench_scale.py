"""holorender against OVITO's OSPRay at scale: a still of 1M and 10M spheres (100M with
``--huge``), whole process and peak memory side by side in one run, holorender's stages and
where its bytes go; a 1M-atom LAMMPS dump to spheres; a moved frame of a 10M-atom film.

The scene (OVITO's peer scene, the same spheres on both sides): N random spheres in
[-1, 1]^3 of radius 0.6 / cbrt(N), random colors, made by NumPy in each worker (float64, as a
caller's arrays come; ``--huge``: float32, which holorender takes without a copy, so that
100M fit this machine); 160x120, 4 samples per pixel, each engine's own camera and lights.
Every measurement runs in a fresh process of its own (its peak memory, the maximum resident
set, that side's alone), timed from the worker's first line (the arrays made, the imports,
the render, the PNG written) to its last:

* holorender: ``holorender.render(SphereSet(centers, radii, colors), width=160, height=120,
  spp=4)`` as :class:`~holorender.renderer.passes.Renderer` + ``render`` + the PNG, with
  the build's stages (``BuiltScene.stages``, each with the memory it left and its peak),
  the first pass (the render's kernel, compiled or from Dr.Jit's cache) and the others;
* OVITO: ``DataCollection`` particles of the same positions, radii and colors, a
  ``Pipeline`` on them, ``Viewport.render_image`` with ``OSPRayRenderer(samples_per_pixel=4,
  refinement_iterations=1)``.

``--dump`` (on by default at 1M): a 1M-atom dump (``bench_science``'s) to spheres in a
fresh process, holorender's ``load_spheres`` against OVITO's ``import_file(...).compute()``,
wall and CPU seconds; with ``--huge``, a 100M-atom dump (6.6 GB of text, made once in
``--cache``) rendered as a still from the file. ``--film``: a 10M-atom dump of two frames,
its first frame rendered as a film's first (640x480, 16 spp), then its second moved in (read,
spheres, the move) and rendered: the moved frame's seconds against the still's passes.

Run from the repository root, one command for the whole table (a quiet machine: the figures
are the machine's, and another engineer's tests on the same cores move them by 2x)::

    python benchmarks/bench_scale.py --ovito ~/ovito-venv/bin/python
    python benchmarks/bench_scale.py --ovito ~/ovito-venv/bin/python --huge --film

Without ``--ovito`` (or ``$HOLORENDER_OVITO``) it prints holorender's side alone. OVITO's
renderers need a Vulkan loader even to render in software (Debian: ``apt-get install
libvulkan1 mesa-vulkan-drivers``).
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import bench_science  # its worker runner and dumps (benchmarks/ is on a script's path)

ROOT = Path(__file__).resolve().parents[1]
WIDTH, HEIGHT, SPP = 160, 120, 4
FILM_WIDTH, FILM_HEIGHT, FILM_SPP = 640, 480, 16


def scene_arrays(n: int, dtype: str = "float64"):
    """``(centers (N, 3), radii (N,), colors (N, 3))`` of the peer scene, of ``dtype``."""
    import numpy as np

    rng = np.random.default_rng(0)
    centers = rng.uniform(-1, 1, (n, 3)).astype(dtype, copy=False)
    colors = rng.uniform(0.05, 0.95, (n, 3)).astype(dtype, copy=False)
    return centers, np.full(n, 0.6 / n ** (1 / 3), dtype), colors


def memory() -> tuple[float, float]:
    """This process' ``(resident, peak resident)`` memory, MB, from /proc."""
    status = Path("/proc/self/status").read_text()
    return tuple(int(status.split(key + ":")[1].split()[0]) / 1024 for key in ("VmRSS", "VmHWM"))


PEAKS = [0.0]  # the peaks before each reset_peak, MB


def reset_peak() -> None:
    """Make the peak resident memory the present one (Linux: ``clear_refs`` 5; the kernel's
    own peak then starts again, so :func:`peak` keeps the one before)."""
    PEAKS.append(memory()[1])
    Path("/proc/self/clear_refs").write_text("5")


def peak() -> float:
    """This process' peak resident memory, MB, across :func:`reset_peak`."""
    return max(max(PEAKS), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)


# --------------------------------------------------------------------------- the workers
def holorender_still(job: dict) -> dict:
    start = time.perf_counter()
    marks = []  # (stage, seconds, cpu seconds, resident MB after it, its peak MB)

    def mark(stage, began, cpu):
        marks.append((stage, time.perf_counter() - began, time.process_time() - cpu,
                      *memory()))
        reset_peak()
        return time.perf_counter(), time.process_time()

    clock = mark("python's start", start, 0.0)
    if job.get("dump"):
        import holorender
        from holorender.renderer.passes import Renderer

        clock = mark("import", *clock)
        spheres = holorender.load_spheres(job["dump"])  # (the automatic radius)
        clock = mark("read + spheres", *clock)
    else:
        centers, radii, colors = scene_arrays(job["n"], job.get("dtype", "float64"))
        clock = mark("arrays", *clock)
        import holorender
        from holorender.renderer.passes import Renderer

        clock = mark("import", *clock)
        spheres = holorender.SphereSet(centers, radii, colors)
        clock = mark("spheres", *clock)
    from holorender.renderer import scene

    done, build_memory = scene.Stages.done, {}

    def done_and_measured(self, name):  # each build stage's memory, after it and at its peak
        done(self, name)
        build_memory[name] = memory()
        reset_peak()

    scene.Stages.done = done_and_measured
    renderer = Renderer(spheres, holorender.RenderSettings(width=WIDTH, height=HEIGHT,
                                                           spp=SPP))
    stages = renderer.built.stages
    built_rss, built_peak = memory()
    clock = time.perf_counter(), time.process_time()
    passes = []

    def on_pass(count):
        passes.append((time.perf_counter(), time.process_time()))

    result = renderer.render(progress=False, on_pass=on_pass)
    first = (passes[0][0] - clock[0], passes[0][1] - clock[1])
    rest = (passes[-1][0] - passes[0][0], passes[-1][1] - passes[0][1])
    clock = mark("render", *clock)
    holorender.save_image(job["image"], result.rgb, result.alpha, exposure=result.exposure)
    mark("save", *clock)
    return {"seconds": time.perf_counter() - start, "peak_mb": peak(), "marks": marks,
            "first_pass": first, "other_passes": rest,
            "stages": {name: list(times) for name, times in stages.items()},
            "build_rss": built_rss, "build_peak": built_peak, "spheres": len(spheres),
            "stage_memory": build_memory}


def ovito_still(job: dict) -> dict:
    start = time.perf_counter()
    centers, radii, colors = scene_arrays(job["n"], job.get("dtype", "float64"))
    from ovito.data import DataCollection
    from ovito.pipeline import Pipeline, StaticSource
    from ovito.vis import OSPRayRenderer, Viewport

    data = DataCollection()
    particles = data.create_particles(count=job["n"])
    particles.create_property("Position", data=centers)
    particles.create_property("Radius", data=radii)
    particles.create_property("Color", data=colors)
    Pipeline(source=StaticSource(data=data)).add_to_scene()
    viewport = Viewport(type=Viewport.Type.Perspective, camera_dir=(-1, -1, -1))
    viewport.zoom_all((WIDTH, HEIGHT))
    viewport.render_image(size=(WIDTH, HEIGHT), filename=job["image"],
                          renderer=OSPRayRenderer(samples_per_pixel=SPP,
                                                  refinement_iterations=1))
    return {"seconds": time.perf_counter() - start,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def holorender_dump(job: dict) -> dict:
    start, cpu = time.perf_counter(), time.process_time()
    import holorender

    spheres = holorender.load_spheres(job["path"])
    return {"seconds": time.perf_counter() - start, "cpu": time.process_time() - cpu,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "spheres": len(spheres)}


def ovito_dump(job: dict) -> dict:
    start, cpu = time.perf_counter(), time.process_time()
    from ovito.io import import_file

    count = import_file(job["path"]).compute().particles.count
    return {"seconds": time.perf_counter() - start, "cpu": time.process_time() - cpu,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "spheres": count}


def holorender_film(job: dict) -> dict:
    """A film's first frame, rendered twice (the second its passes alone: a still's, warm),
    then its second frame moved in: each step's ``(seconds, CPU seconds)``."""
    from holorender.anim.trajectory import Trajectory, plan_film
    from holorender.app.scene import load_scene

    scene = load_scene(job["path"], width=FILM_WIDTH, height=FILM_HEIGHT, spp=FILM_SPP,
                       atom_radius=bench_science.RADIUS)
    frames = scene.frames()
    plan = plan_film(scene, frames, range(len(frames)), frame_on="first")
    film = Trajectory(scene, plan, frames=frames)
    steps = {}

    def timed(step, work):
        clock = time.perf_counter(), time.process_time()
        out = work()
        steps.setdefault(step, []).append((time.perf_counter() - clock[0],
                                           time.process_time() - clock[1]))
        return out

    def render():
        film.renderer.render(seed=film.settings.seed, progress=False)

    timed("passes (the first frame's, its kernel compiled)", render)
    timed("passes (a still's, warm)", render)
    atoms = timed("read (the second frame)", lambda: frames[1])
    spheres, _ = timed("spheres", lambda: film.scene.frame_spheres(atoms, lambda message: None,
                                                                   film._bonds))
    # moved in as Trajectory does it (its read and spheres timed above)
    timed("move", lambda: film.table.set_centers(spheres.centers,
                                                 film.table.renderer.built.unit,
                                                 film.settings.up))
    timed("passes (the moved frame's)", render)
    return {"steps": steps, "builds": film.builds,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


WORKERS = {"holorender_still": holorender_still, "ovito_still": ovito_still,
           "holorender_dump": holorender_dump, "ovito_dump": ovito_dump,
           "holorender_film": holorender_film}


def run(python: str, job: dict) -> dict:
    return bench_science.run(python, job, __file__)


# --------------------------------------------------------------------------- the report
def measure_stills(args) -> None:
    out = Path(args.cache)
    sizes = [(n, "float64") for n in args.sizes] + ([(100_000_000, "float32")] if args.huge
                                                   else [])
    print(f"{WIDTH}x{HEIGHT} still at {SPP} spp, whole process (the caller's arrays made, "
          "imports, build, render, PNG): seconds, peak RSS MB")
    rows = []
    for n, dtype in sizes:
        job = {"n": n, "dtype": dtype}
        ours = run(sys.executable, {**job, "worker": "holorender_still",
                                    "image": str(out / f"scale_holorender_{n}.png")})
        theirs = run(args.ovito, {**job, "worker": "ovito_still",
                                  "image": str(out / f"scale_ospray_{n}.png")}) \
            if args.ovito and n < 100_000_000 else None
        line = f"{n:>11,} ({dtype}): holorender " + _cell(ours)
        if theirs is not None:
            line += " | OVITO OSPRay " + _cell(theirs)
            if "error" not in ours and "error" not in theirs:
                line += (f" | {ours['seconds'] / theirs['seconds']:.2f}x its time, "
                         f"{ours['peak_mb'] / theirs['peak_mb']:.2f}x its memory")
        print(line, flush=True)
        rows.append((n, ours))
    if args.huge:
        dump = bench_science.make_dump(Path(args.cache) / "random_100000000.dump",
                                       100_000_000)
        ours = run(sys.executable, {"worker": "holorender_still", "dump": str(dump),
                                    "image": str(out / "scale_holorender_dump.png")})
        print(f"100,000,000 atoms from a {dump.stat().st_size / 1e9:.1f} GB LAMMPS dump: "
              "holorender " + _cell(ours), flush=True)
        rows.append(("100M dump", ours))
    for n, ours in rows:
        if "error" not in ours:
            print_stages(n, ours)


def _cell(result: dict) -> str:
    if "error" in result:
        return result["error"]
    return f"{result['seconds']:.2f} s {result['peak_mb']:,.0f} MB"


def print_stages(n, result: dict) -> None:
    """holorender's stages of one still, with what each left in memory (MB, and bytes per
    sphere) and its peak."""
    count = result["spheres"]
    print(f"\nholorender at {n if isinstance(n, str) else f'{n:,}'}: stage, seconds (CPU "
          "seconds of all threads), resident MB after it, its peak MB, bytes a sphere it "
          "added")
    before = 0.0
    rows = [(name, s, c, rss, peak) for name, s, c, rss, peak in result["marks"]
            if name not in ("render", "save")]
    for name, (s, c) in result["stages"].items():
        rows.append((f"  build: {name}", s, c, *result["stage_memory"].get(name, (None, None))))
    rows.append(("  first pass (the kernel)", *result["first_pass"], None, None))
    rows.append(("  the other passes", *result["other_passes"], None, None))
    rows += [(name, s, c, rss, peak) for name, s, c, rss, peak in result["marks"]
             if name in ("render", "save")]
    for name, seconds, cpu, rss, peak in rows:
        memory_cells = ""
        if rss is not None:
            memory_cells = (f" {rss:>9,.0f} {peak:>9,.0f} "
                            f"{(rss - before) * 2 ** 20 / count:>7.1f}")
            before = rss
        print(f"  {name:<34} {seconds:>8.2f} ({cpu:>6.2f}){memory_cells}")
    print(f"  {'the build, whole':<34} {sum(s for s, _ in result['stages'].values()):>8.2f}"
          f" ({sum(c for _, c in result['stages'].values()):>6.2f})"
          f" {result['build_rss']:>9,.0f}")


def measure_dumps(args) -> None:
    dump = bench_science.make_dump(Path(args.cache) / "random_1000000.dump", 1_000_000)
    print(f"\na 1M-atom LAMMPS dump ({dump.stat().st_size / 1e6:.0f} MB) to spheres in a "
          "fresh process: seconds (CPU seconds), peak RSS MB; best of "
          f"{args.repeats}")
    sides = [("holorender load_spheres", sys.executable, "holorender_dump")]
    if args.ovito:
        sides.append(("OVITO import_file + compute", args.ovito, "ovito_dump"))
    best = {}
    for _ in range(args.repeats):  # interleaved, so that the machine's load falls on both
        for label, python, worker in sides:
            result = run(python, {"worker": worker, "path": str(dump)})
            if "error" in result:
                best[label] = result
            elif label not in best or result["seconds"] < best[label]["seconds"]:
                best[label] = result
    for label, result in best.items():
        print(f"  {label:<28} " + (result["error"] if "error" in result else
                                   f"{result['seconds']:.2f} s ({result['cpu']:.2f}) "
                                   f"{result['peak_mb']:.0f} MB"))
    if len(best) == 2 and all("error" not in r for r in best.values()):
        ours, theirs = best.values()
        print(f"  holorender / OVITO: {ours['seconds'] / theirs['seconds']:.2f}x the time, "
              f"{ours['cpu'] / theirs['cpu']:.2f}x the CPU")


def measure_film(args) -> None:
    dump = bench_science.make_dump(Path(args.cache) / "random_10000000_2.dump", 10_000_000,
                                   frames=2)
    result = run(sys.executable, {"worker": "holorender_film", "path": str(dump)})
    print(f"\na film of a 10M-atom dump, {FILM_WIDTH}x{FILM_HEIGHT} at {FILM_SPP} spp: "
          "seconds (CPU seconds of all threads)")
    if "error" in result:
        print("  " + result["error"])
        return
    steps = {name: times[0] for name, times in result["steps"].items()}
    for name, (seconds, cpu) in steps.items():
        print(f"  {name:<50} {seconds:7.2f} ({cpu:6.2f})")
    still = steps["passes (a still's, warm)"]
    moved = [sum(steps[name][k] for name in list(steps)[2:]) for k in (0, 1)]
    update = [moved[k] - steps["passes (the moved frame's)"][k] for k in (0, 1)]
    print(f"  the moved frame, whole: {moved[0]:.2f} s ({moved[1]:.2f}) = "
          f"{moved[0] / still[0]:.2f}x ({moved[1] / still[1]:.2f}x) a still's passes; its "
          f"update (read, spheres, move) {update[0]:.2f} s ({update[1]:.2f}); scenes built: "
          f"{result['builds']}; peak {result['peak_mb']:,.0f} MB")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[1_000_000, 10_000_000],
                        help="the stills' sphere counts (none: no stills)")
    parser.add_argument("--ovito", default=os.environ.get("HOLORENDER_OVITO"),
                        help="Python of a virtual environment with ovito")
    parser.add_argument("--huge", action="store_true",
                        help="also 100M spheres from float32 arrays and from a 100M-atom "
                        "dump (holorender alone; about 20 GB of memory, 7 GB of disk)")
    parser.add_argument("--film", action="store_true",
                        help="a moved frame of a 10M-atom film against a still's passes")
    parser.add_argument("--no-dump", action="store_true", help="leave out the 1M dump")
    parser.add_argument("--repeats", type=int, default=3,
                        help="runs of the dump's reading, interleaved (the best counts)")
    parser.add_argument("--cache", default=os.path.join(tempfile.gettempdir(),
                                                        "holorender_bench_scale"),
                        help="folder the dumps and images are made in (dumps kept)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        return bench_science.answer(args.worker, WORKERS)
    sys.path.insert(0, str(ROOT))
    Path(args.cache).mkdir(parents=True, exist_ok=True)
    print(time.strftime("%Y-%m-%d %H:%M"), f"({os.cpu_count()} cores)")
    measure_stills(args)
    if not args.no_dump:
        measure_dumps(args)
    if args.film:
        measure_film(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
