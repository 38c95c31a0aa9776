"""Benchmark holorender's two render backends on random sphere clouds of growing size.

Run it from the repository root (no install needed; it puts the repository on ``sys.path``
when ``holorender`` is not importable)::

    python benchmarks/bench_render.py                      # defaults: about 1.5 min on 2 cores
    python benchmarks/bench_render.py --sizes 10000 100000 1000000 --reference-max 100000 \\
        --width 640 --height 480 --spp 16

For each size N it makes N random spheres (seeded NumPy: centers uniform in the box
[-1, 1]^3, radii uniform in [0.5, 1.5] x ``0.8 N^(-1/3)`` so the cloud's density -- about a
third of the box nominally filled, the spheres overlapping somewhat -- stays alike for every
N, random colors) and renders them with the fast backend (one ``linearcurve`` shape,
``llvm_ad_rgb``, holorender's integrator tracing the pixels itself) and, for N <=
``--reference-max``, the reference backend (one Mitsuba ``sphere`` per element,
``scalar_rgb``, stock ``path``). The scene is
the renderer's own (``holorender.renderer.scene.build_scene``): a camera framing the cloud, the
``sunsky`` lighting and a floor by default, path depth 4, matte spheres -- the setup of the
measurements in DESIGN.md.

Each (N, backend) case runs in a fresh Python process (this script with ``--case``), so the
memory high-water mark belongs to that case alone. It measures:

* **build**: wall time of ``Renderer(...)``, that is ``build_scene`` (the scene dict,
  ``mi.load_dict`` with the acceleration structure, the integrator's sphere data), followed
  by a ``dr.sync_thread()`` so that no queued Dr.Jit work is left out; on ``llvm_ad_rgb``
  with an empty kernel cache this includes compiling the small kernels that loading a scene
  launches (~0.2 s);
* **render**: wall time of the requested spp, in the renderer's own passes
  (``Renderer.trace`` of the passes ``render()`` runs: the pass size of
  ``holorender.renderer.passes.pass_size``, each pass's sums copied to NumPy and added up).
  Warm-up passes of the same size are rendered *before* the timed passes -- two on
  ``llvm_ad_rgb`` (see ``WARMUP_PASSES``), one on ``scalar_rgb`` -- so the render time and
  the throughput (M paths/s, paths = width x height x spp) exclude the kernel compilation;
* **compile**: the warm-up passes' time less what they cost once compiled -- Dr.Jit's
  tracing and LLVM compilation (about 0 on ``scalar_rgb``). Dr.Jit keeps compiled kernels on
  disk in ``$HOME/.drjit``; each run gets an empty one (``HOME`` pointed at a temporary
  folder), since Mitsuba bakes scene constants (bounds, camera, lights) into the kernels and
  a new scene compiles anew anyway. ``--warm-kernel-cache`` uses the real one instead;
* **end to end**: build + compile + render, what ``render(..., aovs=False)`` of the
  requested spp costs in a fresh process (the process start and the imports not counted;
  the reference path's separate AOV pass, which ``aovs=True`` adds, not included);
* **CPU use**: CPU seconds / wall seconds of the timed passes (2.0 = both cores busy); a
  low figure means the machine was shared with other work and the times are inflated (the
  load average before and after the run is printed too);
* **peak RSS**: ``getrusage(RUSAGE_SELF).ru_maxrss`` at the end of the case, and the same
  figure before building (after the imports, the variant selection and the sphere arrays),
  so the table shows the peak and the increase that the build and the render caused.

Each case runs ``--repeat`` times (default 2), each time in a fresh process, and the run
that was fastest end to end is reported (all runs' end-to-end times are in the details):
the machine may be shared, and the minimum is the figure least disturbed by other work.

Then it prints one table with both backends side by side per N and the end-to-end speed-up
of fast over reference, the details of each case, and the targets with PASS/MISS next to
them (nothing is asserted): a 1M-sphere scene built in <= 2 s within <= 1 GiB peak memory
(fast backend), and the fast backend >= 5x faster than the reference end to end at 100k
spheres. It also prints the machine (cores, CPU model), the mitsuba, drjit and LLVM versions.

At the defaults (640x480, 16 spp, depth 4) the reference backend at 100k spheres takes
about 10 s end to end on 2 cores (about 3.7 s of it building one ``sphere`` shape per
sphere, ~700 MiB), so the comparison runs at the full default resolution and spp; the whole
default run takes about 1.5 minutes (``--repeat 1`` halves it).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import resource
import site
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if importlib.util.find_spec("holorender") is None:
    sys.path.insert(0, str(ROOT))

BOX_HALF = 1.0          # centers uniform in [-BOX_HALF, BOX_HALF]^3
RADIUS_SCALE = 0.8      # mean radius = RADIUS_SCALE * BOX_HALF * N^(-1/3)
RESULT_TAG = "BENCH_RESULT "
# In a fresh process the first two passes may trace kernels that differ (the same code, one
# literal placed elsewhere in the IR), so both compile when Dr.Jit's kernel cache does not
# hold them yet; from the third pass on the second one is reused.
WARMUP_PASSES = 2
TARGET_BUILD_S = 2.0
TARGET_PEAK_MIB = 1024.0
TARGET_SPEEDUP = 5.0


# ---------------------------------------------------------------------------------- spheres
def random_spheres(n: int, seed: int):
    """``n`` random spheres as a SphereSet, the same ones for the same ``(n, seed)``."""
    import numpy as np

    from holorender.core.spheres import SphereSet

    rng = np.random.default_rng(seed)
    centers = rng.uniform(-BOX_HALF, BOX_HALF, (n, 3))
    radii = RADIUS_SCALE * BOX_HALF * n ** (-1 / 3) * rng.uniform(0.5, 1.5, n)
    colors = rng.uniform(0.05, 0.95, (n, 3))
    return SphereSet(centers, radii, colors)


def cpu_seconds() -> float:
    """User + system CPU time of this process (all its threads), seconds."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def maxrss_mib() -> float:
    """The process's resident-set high-water mark, MiB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# ------------------------------------------------------------------------------- one case
def run_case(n: int, backend: str, args, spheres=None) -> dict:
    """Build and render one (N, backend) case in this process (``spheres``: these, not
    :func:`random_spheres`); returns its figures."""
    import drjit as dr
    import numpy as np

    from holorender.core.config import RenderSettings
    from holorender.renderer.passes import Pass, Renderer, pass_size
    from holorender.renderer.variant import resolve_backend, use_variant

    settings = RenderSettings(width=args.width, height=args.height, spp=args.spp,
                              max_depth=args.max_depth, lighting=args.lighting,
                              seed=args.seed, backend=backend)
    spheres = (random_spheres(n, args.seed) if spheres is None else spheres).validate()
    variant = use_variant(resolve_backend(backend))
    jit = variant.startswith(("llvm", "cuda"))
    pixels = np.arange(settings.width * settings.height, dtype=np.uint32)
    rss_base = maxrss_mib()

    start = time.perf_counter()
    renderer = Renderer(spheres, settings)
    if jit:
        dr.sync_thread()
    build_s = time.perf_counter() - start
    rss_build = maxrss_mib()

    # The passes render() would run: their sizes, samples and seeds.
    works, done = [], 0
    while done < settings.spp:
        count = pass_size(settings.spp - done, len(pixels), settings.spp, settings.pass_spp)
        works.append(Pass(len(works), done, count, settings.seed, pixels))
        done += count

    # Warm-up passes of the timed passes' size (the same kernels), seeds they do not use:
    # two on a JIT variant (see WARMUP_PASSES). Their time beyond what the passes cost once
    # compiled counts as compile time, never as render time.
    warmup = WARMUP_PASSES if jit else 1
    start = time.perf_counter()
    for index in range(warmup):
        renderer.trace(Pass(index, 0, works[0].count, settings.seed + 1, pixels))
    warmup_s = time.perf_counter() - start

    cpu_start = cpu_seconds()
    total, passes = 0.0, []
    for work in works:
        start = time.perf_counter()
        total = total + renderer.trace(work).astype(np.float64)
        passes.append(time.perf_counter() - start)
    render_s = sum(passes)
    render_cpu = (cpu_seconds() - cpu_start) / render_s
    compile_s = max(0.0, warmup_s - warmup * render_s * works[0].count / settings.spp)
    image = total / settings.spp

    return {
        "n": n, "backend": backend, "resolved": renderer.backend, "variant": variant,
        "build_s": build_s, "warmup_passes": warmup, "warmup_s": warmup_s, "compile_s": compile_s,
        "render_s": render_s, "passes": len(passes), "pass_spp": works[0].count,
        "mpaths_s": len(pixels) * settings.spp / render_s / 1e6,
        "end_to_end_s": build_s + compile_s + render_s,
        "rss_base_mib": rss_base, "rss_build_mib": rss_build, "rss_peak_mib": maxrss_mib(),
        "render_cpu": render_cpu, "mean_rgb": float(image[:, 0:3].mean()),
        "threads": dr.thread_count(),
    }


def spawn_case(n: int, backend: str, args) -> dict:
    """Run one case ``args.repeat`` times, each in a fresh interpreter; the fastest run end
    to end is the result (``e2e_runs`` lists them all)."""
    command = [sys.executable, str(Path(__file__).resolve()), "--case", str(n), backend,
               "--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp),
               "--max-depth", str(args.max_depth), "--lighting", args.lighting,
               "--seed", str(args.seed)]
    print(f"  N={n:>9,}  {backend:<9}", end="", flush=True)
    runs = []
    for _ in range(args.repeat):
        env = dict(os.environ)
        with tempfile.TemporaryDirectory(prefix="bench_render_home_") as home:
            if not args.warm_kernel_cache:
                # Dr.Jit keeps compiled kernels in $HOME/.drjit: an empty one per run, so
                # that every run compiles what a first render of this scene compiles
                env.update(HOME=home, PYTHONUSERBASE=site.getuserbase())
            start = time.perf_counter()
            try:
                done = subprocess.run(command, stdout=subprocess.PIPE, text=True, env=env,
                                      timeout=args.timeout)
            except subprocess.TimeoutExpired:
                print(f" timed out after {args.timeout:g} s")
                return {"n": n, "backend": backend, "error": f"timed out after {args.timeout:g} s"}
            wall = time.perf_counter() - start
        lines = [line for line in done.stdout.splitlines() if line.startswith(RESULT_TAG)]
        if done.returncode != 0 or not lines:
            print(f" failed (exit status {done.returncode})")
            return {"n": n, "backend": backend, "error": f"exit status {done.returncode}"}
        result = json.loads(lines[-1][len(RESULT_TAG):])
        result["process_s"] = wall
        runs.append(result)
        print(f"  {result['end_to_end_s']:.2f} s", end="", flush=True)
    best = min(runs, key=lambda r: r["end_to_end_s"])
    best["e2e_runs"] = [r["end_to_end_s"] for r in runs]
    print(" end to end")
    return best


# ------------------------------------------------------------------------------ reporting
def machine_lines() -> list[str]:
    import drjit as dr
    import mitsuba as mi
    import numpy as np

    from holorender.renderer.variant import llvm_status

    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    llvm = llvm_status()[1] + ("" if llvm_status()[0] else " (not usable: fast path falls back)")
    return [
        f"machine : {usable} usable cores ({os.cpu_count()} online), {model}, {platform.machine()}, "
        f"{platform.system()} {platform.release()}",
        f"software: mitsuba {mi.__version__}, drjit {dr.__version__}, {llvm}, "
        f"Python {platform.python_version()}, NumPy {np.__version__}",
    ]


def load_average() -> str:
    try:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "unknown"


def side(result: dict | None) -> list[str]:
    """The five cells of one backend in the main table."""
    if result is None:
        return ["-"] * 5
    if "error" in result:
        return [result["error"][:8], "", "", "", ""]
    peak = f"{result['rss_peak_mib']:.0f} (+{result['rss_peak_mib'] - result['rss_base_mib']:.0f})"
    return [f"{result['build_s']:.2f}", f"{result['render_s']:.2f}", f"{result['mpaths_s']:.3f}",
            f"{result['end_to_end_s']:.2f}", peak]


def ok(result: dict | None) -> bool:
    return result is not None and "error" not in result


def report(results: dict, args, load_before: str, load_after: str) -> None:
    sizes = sorted({n for n, _ in results})
    paths = args.width * args.height * args.spp
    print()
    print(f"holorender render benchmark: {args.width}x{args.height}, {args.spp} spp "
          f"({paths / 1e6:.2f} M paths), max depth {args.max_depth}, {args.lighting} lighting, "
          f"matte spheres, floor, seed {args.seed}")
    for line in machine_lines():
        print(line)
    print(f"load average (1, 5, 15 min): {load_before} before the run, {load_after} after it")
    print(f"best of {args.repeat} run(s) per case, "
          + ("Dr.Jit's kernel cache in ~/.drjit" if args.warm_kernel_cache else
             "an empty Dr.Jit kernel cache per run") + "; times in s (render excludes the kernel "
          "compilation: warm-up passes run first; end to end = build + compile + render);")
    print("throughput in M paths/s; peak = RSS high-water mark of the case's own process in MiB "
          "(+ increase over the process before building)")
    print()

    head1 = f"{'':>9} | {'fast (linearcurve, llvm_ad_rgb)':^49} | {'reference (sphere per element, scalar_rgb)':^49} | {'speed-up':>8}"
    cols = f"{'build':>7} {'render':>7} {'Mpath/s':>7} {'e2e':>7} {'peak (+inc)':>17}"
    head2 = f"{'N':>9} | {cols} | {cols} | {'e2e':>8}"
    print(head1)
    print(head2)
    print("-" * len(head2))
    for n in sizes:
        fast, ref = results.get((n, "fast")), results.get((n, "reference"))
        cells_f, cells_r = side(fast), side(ref)
        speedup = (f"{ref['end_to_end_s'] / fast['end_to_end_s']:.1f}x"
                   if ok(fast) and ok(ref) else "-")
        row = lambda c: f"{c[0]:>7} {c[1]:>7} {c[2]:>7} {c[3]:>7} {c[4]:>17}"
        print(f"{n:>9,} | {row(cells_f)} | {row(cells_r)} | {speedup:>8}")
    if any(n > args.reference_max for n in sizes):
        print(f"(reference not run above N = {args.reference_max:,}: --reference-max)")

    print()
    print("details per case")
    print("(thr: Dr.Jit threads; pass: spp per pass; warm-up: passes x s; CPU: CPU s / wall s of "
          "the timed passes; RSS in MiB: before building, after building, peak; mean RGB: of the "
          "image; process: the case's wall time incl. start; runs: end to end s of every run)")
    print(f"{'N':>9} {'backend':<9} {'variant':<11} {'thr':>3} {'pass':>4} {'passes':>6} "
          f"{'warm-up':>9} {'compile':>7} {'CPU':>4} {'RSS base':>8} {'built':>6} {'peak':>6} "
          f"{'mean RGB':>8} {'process':>7}  runs")
    for (n, backend), r in sorted(results.items()):
        if not ok(r):
            print(f"{n:>9,} {backend:<9} {r['error']}")
            continue
        name = r["variant"] + ("" if r["resolved"] == backend else " (fallback)")
        warm = f"{r['warmup_passes']} x {r['warmup_s'] / r['warmup_passes']:.2f}"
        print(f"{n:>9,} {backend:<9} {name:<11} {r['threads']:>3} {r['pass_spp']:>4} {r['passes']:>6} "
              f"{warm:>9} {r['compile_s']:>7.2f} {r['render_cpu']:>4.1f} {r['rss_base_mib']:>8.0f} "
              f"{r['rss_build_mib']:>6.0f} {r['rss_peak_mib']:>6.0f} {r['mean_rgb']:>8.4f} "
              f"{r['process_s']:>7.1f}  {' '.join(f'{v:.2f}' for v in r['e2e_runs'])}")

    print()
    print("targets")
    big = results.get((1_000_000, "fast"))
    big_ok = ok(big) and big["resolved"] == "fast"
    verdict = lambda good: "PASS" if good else "MISS"
    if big_ok:
        print(f"  [{verdict(big['build_s'] <= TARGET_BUILD_S)}] 1M spheres built in <= "
              f"{TARGET_BUILD_S:g} s (fast): {big['build_s']:.2f} s")
        print(f"  [{verdict(big['rss_peak_mib'] <= TARGET_PEAK_MIB)}] 1M spheres within <= 1 GiB "
              f"peak memory (fast, build and render): {big['rss_peak_mib']:.0f} MiB "
              f"(+{big['rss_peak_mib'] - big['rss_base_mib']:.0f} MiB over the process before building)")
    else:
        print("  [n/a ] 1M spheres built in <= 2 s within <= 1 GiB: the fast backend was not run at "
              "N = 1,000,000 (add it to --sizes)")
    fast, ref = results.get((100_000, "fast")), results.get((100_000, "reference"))
    if ok(fast) and ok(ref) and fast["resolved"] == "fast":
        speedup = ref["end_to_end_s"] / fast["end_to_end_s"]
        print(f"  [{verdict(speedup >= TARGET_SPEEDUP)}] fast >= {TARGET_SPEEDUP:g}x faster than "
              f"reference end to end at 100k spheres: {speedup:.1f}x "
              f"({fast['end_to_end_s']:.2f} s vs {ref['end_to_end_s']:.2f} s)")
    else:
        print("  [n/a ] fast >= 5x reference at 100k: both backends must run at N = 100,000 "
              "(--sizes 100000, --reference-max >= 100000)")


# ------------------------------------------------------------------------------------ main
def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000],
                        help="sphere counts N (default: 10000 100000 1000000)")
    parser.add_argument("--reference-max", type=int, default=100_000,
                        help="run the reference backend only for N up to this (default: 100000)")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--spp", type=int, default=16)
    parser.add_argument("--max-depth", type=int, default=4)
    parser.add_argument("--lighting", default="sunsky", choices=["studio", "sunsky"])
    parser.add_argument("--seed", type=int, default=0, help="seed of the spheres and the render")
    parser.add_argument("--repeat", type=int, default=2,
                        help="runs of each case, each in a fresh process; the table shows the "
                             "fastest end to end (default: 2)")
    parser.add_argument("--warm-kernel-cache", action="store_true",
                        help="let the cases use Dr.Jit's kernel cache in ~/.drjit (default: an "
                             "empty cache per run, so compile times are those of a first render)")
    parser.add_argument("--timeout", type=float, default=1800,
                        help="seconds after which one case is abandoned (default: 1800)")
    parser.add_argument("--json", type=Path, help="also write every case's figures to this file")
    parser.add_argument("--case", nargs=2, metavar=("N", "BACKEND"), help=argparse.SUPPRESS)
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.case:
        result = run_case(int(args.case[0]), args.case[1], args)
        print(RESULT_TAG + json.dumps(result), flush=True)
        return 0

    cases = [(n, backend) for n in args.sizes for backend in ("fast", "reference")
             if backend == "fast" or n <= args.reference_max]
    load_before = load_average()
    print(f"running {len(cases)} cases, {args.repeat} run(s) each, each run in its own process "
          f"(end to end, s):")
    results = {(n, backend): spawn_case(n, backend, args) for n, backend in cases}
    report(results, args, load_before, load_average())
    if args.json:
        args.json.write_text(json.dumps(list(results.values()), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
