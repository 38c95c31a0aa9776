"""Benchmark spheres with materials of their own against the same spheres in one material.

Run it from the repository root::

    python benchmarks/bench_materials.py                 # 1M spheres, about 2 minutes
    python benchmarks/bench_materials.py --sizes 100000 1000000 --repeat 2

The spheres are bench_render.py's random cloud (N spheres in a box, the same for the same
seed), rendered by the fast path as bench_render.py does (sunsky, a floor, depth 4, its
warm-up passes, build / render / peak RSS measured alike, each case in a fresh process):

* **one material**: every sphere matte, the ``material`` setting (the baseline);
* **arrays, one look**: every per-sphere array given -- ``material`` (all matte),
  ``roughness``, ``metallic``, ``transmission``, ``opacity`` (all 1), ``emission`` (all 0):
  the baseline's image, at the cost of the per-sphere machinery alone (a mask for the
  opacities, their shadow rays, the gathers);
* **mixed materials**: every array given and varied: ``material`` uniform over the six
  presets (matte plastic metal glass paper principled), ``roughness`` uniform in [0, 1],
  ``metallic`` 1 on 30 %, ``transmission`` 1 on 10 %, ``opacity`` 0.5 on 20 % (not on
  spheres that transmit), ``emission`` 3 x the color on 2 %. Its paths do more than the
  baseline's (glossy and glass lobes, rays that pass spheres), so it measures the
  materials as much as their being per sphere.

It prints the three side by side with each one's time per sample over the baseline's, and
the targets (nothing asserted): mixed materials <= 1.3x the baseline's render time, and
the 1M build within 2 s and 1 GiB.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_render import (RESULT_TAG, TARGET_BUILD_S, TARGET_PEAK_MIB,  # noqa: E402
                          load_average, machine_lines, random_spheres, run_case)

CASES = {"one material": "the baseline: every sphere matte",
         "arrays, one look": "every array, values that give the baseline's image",
         "mixed materials": "every array, varied"}
TARGET_RATIO = 1.3


def case_spheres(case: str, n: int, seed: int):
    """The spheres of ``case`` (see the module docstring)."""
    spheres = random_spheres(n, seed)
    if case == "one material":
        return spheres
    if case == "arrays, one look":
        return spheres.replace(material=np.zeros(n, np.uint8), roughness=np.full(n, 0.5),
                               metallic=np.zeros(n), transmission=np.zeros(n),
                               opacity=np.ones(n), emission=np.zeros((n, 3)))
    rng = np.random.default_rng(seed + 1)
    material = rng.integers(0, 6, n)
    transmission = (rng.random(n) < 0.1).astype(np.float32)
    transmits = (material == 3) | ((material == 5) & (transmission > 0))
    glow = rng.random(n) < 0.02
    return spheres.replace(
        material=material, roughness=rng.random(n),
        metallic=(rng.random(n) < 0.3).astype(np.float32), transmission=transmission,
        opacity=np.where((rng.random(n) < 0.2) & ~transmits, 0.5, 1.0),
        emission=np.where(glow[:, None], 3 * spheres.colors, 0))


def spawn(case: str, n: int, args) -> dict:
    """The case ``args.repeat`` times in fresh processes (an empty kernel cache each); the
    fastest render is the result."""
    runs = []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="bench_materials_home_") as home:
            done = subprocess.run(
                [sys.executable, __file__, "--case", case, str(n), "--width", str(args.width),
                 "--height", str(args.height), "--spp", str(args.spp), "--seed",
                 str(args.seed)], stdout=subprocess.PIPE, text=True,
                env={**os.environ, "HOME": home}, timeout=args.timeout)
        lines = [ln for ln in done.stdout.splitlines() if ln.startswith(RESULT_TAG)]
        if done.returncode != 0 or not lines:
            return {"error": f"exit status {done.returncode}"}
        runs.append(json.loads(lines[-1][len(RESULT_TAG):]))
        print(f"  {case} N={n:,}: render {runs[-1]['render_s']:.2f} s", flush=True)
    return min(runs, key=lambda r: r["render_s"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1_000_000])
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--spp", type=int, default=16)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=1800)
    parser.add_argument("--case", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    # bench_render's case settings: sunsky, depth 4
    args.max_depth, args.lighting = 4, "sunsky"
    if args.case:
        case, n = args.case[0], int(args.case[1])
        result = run_case(n, "fast", args, case_spheres(case, n, args.seed))
        print(RESULT_TAG + json.dumps(result), flush=True)
        return 0

    before = load_average()
    results = {(case, n): spawn(case, n, args) for n in args.sizes for case in CASES}
    print()
    print(f"holorender materials benchmark: {args.width}x{args.height}, {args.spp} spp, "
          "depth 4, sunsky, floor, fast path; times in s (render: the timed passes after "
          "warm-up), peak RSS in MiB")
    for line in machine_lines():
        print(line)
    print(f"load average: {before} before, {load_average()} after")
    print()
    print(f"{'N':>9} | {'case':<17} | {'build':>6} | {'render':>7} | {'x base':>6} | "
          f"{'Mpath/s':>7} | {'peak':>6} | what")
    for n in args.sizes:
        base = results[("one material", n)]
        for case, what in CASES.items():
            r = results[(case, n)]
            if "error" in r:
                print(f"{n:>9,} | {case:<17} | {r['error']}")
                continue
            ratio = r["render_s"] / base["render_s"] if "error" not in base else float("nan")
            print(f"{n:>9,} | {case:<17} | {r['build_s']:>6.2f} | {r['render_s']:>7.2f} | "
                  f"{ratio:>6.2f} | {r['mpaths_s']:>7.3f} | {r['rss_peak_mib']:>6.0f} | {what}")
    print()
    print("targets")
    for n in args.sizes:
        base, mixed = results[("one material", n)], results[("mixed materials", n)]
        if "error" in base or "error" in mixed:
            continue
        ratio = mixed["render_s"] / base["render_s"]
        verdict = lambda good: "PASS" if good else "MISS"
        print(f"  [{verdict(ratio <= TARGET_RATIO)}] N={n:,}: mixed materials <= "
              f"{TARGET_RATIO:g}x one material's render time: {ratio:.2f}x")
        if n == 1_000_000:
            print(f"  [{verdict(mixed['build_s'] <= TARGET_BUILD_S)}] built in <= "
                  f"{TARGET_BUILD_S:g} s: {mixed['build_s']:.2f} s")
            print(f"  [{verdict(mixed['rss_peak_mib'] <= TARGET_PEAK_MIB)}] within 1 GiB peak: "
                  f"{mixed['rss_peak_mib']:.0f} MiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
