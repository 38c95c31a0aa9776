"""Depth of field converges as fast as a pinhole: relMSE per spp of a lens render against a
pinhole render of the same scene, each against its own high-spp reference.

Run it from the repository root (no install needed; about 3 minutes on 2 cores)::

    python benchmarks/bench_cameras.py                      # scenes/dof.toml, 160x120
    python benchmarks/bench_cameras.py --scene scenes/palm.toml --aperture 0.3

For each camera -- the scene's pinhole (``aperture = 0``), its lens (the scene's aperture, or
``--aperture``), and the lens with its samples drawn independently of the pixel's pattern
(the ablation: what stratifying the lens samples with the pattern gives) -- it renders
``--reference-spp`` samples once, then 4 .. 256 spp with ``--seeds`` other seeds, and
prints the relative MSE (the README's benchmarks' measure: mean of (x - ref)^2 /
(ref^2 + 1e-2)) at each spp, its slope against spp on log-log axes (-1: plain Monte Carlo),
the seconds per spp (a render's build included), and the lens's relMSE over the
pinhole's.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
RELATIVE_EPSILON = 1e-2
SPPS = (4, 16, 64, 256)


def relative_mse(image, reference) -> float:
    image, reference = np.asarray(image, np.float64), np.asarray(reference, np.float64)
    return float(np.mean(np.square(image - reference) / (np.square(reference) + RELATIVE_EPSILON)))


@contextlib.contextmanager
def independent_lens():
    """The ablation: the lens sample (the pattern's second 2D dimension) replaced by an
    independent one, hashed from the pixel, the sample and the seed."""
    from holorender.renderer import sampler

    original = sampler.PatternSampler.next_2d

    import drjit as dr
    import mitsuba as mi

    def next_2d(self, active=True):
        lens = self.dim == 1  # (dimension 0: the position in the pixel, 1: on the lens)
        stratified = original(self, active)
        bits = sampler.hash32(self.key ^ sampler.hash32(self.index * 0x2C1B3C6D + 0x297A2D39))
        free = mi.Point2f(sampler.unit_float(bits), sampler.unit_float(sampler.hash32(bits)))
        return dr.select(lens, free, stratified)

    sampler.PatternSampler.next_2d = next_2d
    try:
        yield
    finally:
        sampler.PatternSampler.next_2d = original


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scene", default=str(ROOT / "scenes" / "dof.toml"))
    parser.add_argument("--width", type=int, default=160)
    parser.add_argument("--height", type=int, default=120)
    parser.add_argument("--aperture", type=float, default=None)
    parser.add_argument("--reference-spp", type=int, default=2048)
    parser.add_argument("--seeds", type=int, default=2)
    args = parser.parse_args()

    import holorender as hr

    base = hr.load_scene(args.scene, width=args.width, height=args.height)
    aperture = args.aperture if args.aperture is not None else base.settings.aperture
    if not aperture > 0:
        raise SystemExit(f"{args.scene}: no aperture; give --aperture R")
    spheres = base.spheres()
    cameras = {"pinhole": (0.0, contextlib.nullcontext),
               "lens": (aperture, contextlib.nullcontext),
               "lens, independent samples": (aperture, independent_lens)}
    print(f"{args.scene}, {args.width}x{args.height}, aperture {aperture:g}, focus "
          f"{base.settings.focus}; relMSE against each camera's own {args.reference_spp}-spp "
          f"render, mean of {args.seeds} seeds")
    table, per_spp = {}, {}
    for name, (radius, context) in cameras.items():
        settings = base.settings.replace(aperture=radius)
        with context():
            reference = hr.render(spheres, settings.replace(spp=args.reference_spp, seed=999),
                                  progress=False, aovs=False).rgb
            errors, seconds = [], 0.0
            for spp in SPPS:
                runs = [hr.render(spheres, settings.replace(spp=spp, seed=seed),
                                  progress=False, aovs=False) for seed in range(args.seeds)]
                errors.append(np.mean([relative_mse(r.rgb, reference) for r in runs]))
                seconds += sum(r.seconds for r in runs)
            table[name] = errors
            per_spp[name] = seconds / (args.seeds * sum(SPPS))
    print(f"| camera | {' | '.join(f'{s} spp' for s in SPPS)} | slope | s/spp |")
    print(f"| --- | {' | '.join('---:' for _ in SPPS)} | ---: | ---: |")
    for name, errors in table.items():
        slope = np.polyfit(np.log(SPPS), np.log(errors), 1)[0]
        print(f"| {name} | {' | '.join(f'{e:.3e}' for e in errors)} | {slope:.2f} | "
              f"{per_spp[name]:.4f} |")
    for name in list(cameras)[1:]:
        ratios = np.array(table[name]) / np.array(table["pinhole"])
        print(f"{name} / pinhole: {' '.join(f'{r:.2f}' for r in ratios)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
