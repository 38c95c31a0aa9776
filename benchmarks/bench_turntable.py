"""Benchmark a turntable against a still: what the first frame costs, what each later one costs.

Run it from the repository root (no install needed)::

    python benchmarks/bench_turntable.py                       # palm.scf, 320x240, 16 spp, 12 frames
    python benchmarks/bench_turntable.py --source scenes/atoms.scf --width 640 --height 480 \\
        --spp 64 --frames 24 --spin

In one process it measures, on the fast backend (``llvm_ad_rgb``) unless ``--backend`` says:

* **setup**: building the turntable's scene (``Turntable(...)``: ``build_scene``, the
  traversal of its parameters) plus the first frame, which compiles the kernels (Dr.Jit's
  on-disk kernel cache is pointed at an empty temporary folder first, so this is the cold
  cost; ``--warm-kernel-cache`` keeps the real one);
* **per frame**: the mean time of frames 2..N as ``render_turntable`` renders them (posing
  the camera through ``mi.traverse``, the passes, writing the PNG atomically), and their
  spread; with the kernel history on, it counts the kernels that frames 2..N compiled
  (0: every frame reused frame 1's kernels);
* **still**: ``render()`` of the same settings twice, and the second call's time -- a warm
  still (kernels compiled, the scene built anew, as every ``holorender render`` does), and
  ``Renderer.render`` on that built scene (the passes alone);

and prints them side by side with the ratio per frame / still (target: within 10 %).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--source", default=str(ROOT / "scenes" / "palm.scf"))
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--spp", type=int, default=16)
    parser.add_argument("--frames", type=int, default=12)
    parser.add_argument("--backend", default="fast", choices=("fast", "reference"))
    parser.add_argument("--spin", action="store_true", help="turn the spheres, not the camera")
    parser.add_argument("--warm-kernel-cache", action="store_true",
                        help="keep Dr.Jit's on-disk kernel cache (default: an empty one)")
    args = parser.parse_args()
    if not args.warm_kernel_cache:  # before Dr.Jit starts: it reads $HOME for its cache
        os.environ["HOME"] = tempfile.mkdtemp(prefix="holorender-bench-")
    sys.path.insert(0, str(ROOT))

    import drjit as dr
    import numpy as np
    import mitsuba as mi

    from holorender.anim.frames import render_turntable
    from holorender.anim.orbit import Turntable
    from holorender.app.scene import load_scene
    from holorender.core.config import RenderSettings
    from holorender.renderer.passes import Renderer, render

    spheres = load_scene(args.source).spheres(announce=lambda m: None)
    settings = RenderSettings(width=args.width, height=args.height, spp=args.spp,
                              backend=args.backend)

    # the turntable first, so that its first frame compiles the kernels
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    dr.kernel_history()
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        table = Turntable(spheres, settings, args.frames, spin=args.spin)
        build = time.perf_counter() - t0
        first = render_turntable(spheres, settings, out, args.frames, spin=args.spin,
                                 frames_range=range(0, 1), progress=False, turntable=table)
        compiled_first = sum(1 for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT
                             and not k.get("cache_hit"))
        rest = render_turntable(spheres, settings, out, args.frames, spin=args.spin,
                                frames_range=range(1, args.frames), progress=False,
                                turntable=table)
        history = [k for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT]
        compiled_rest = sum(1 for k in history if not k.get("cache_hit"))
    setup = build + first.frame_seconds[0]
    per_frame = np.array(rest.frame_seconds)

    render(spheres, settings, progress=False)          # a still, compiled
    still = render(spheres, settings, progress=False)  # a warm still
    renderer = Renderer(spheres, settings)
    renderer.render(progress=False)
    t0 = time.perf_counter()
    renderer.render(progress=False)
    passes = time.perf_counter() - t0

    print(f"holorender turntable benchmark: {Path(args.source).name}, {len(spheres):,} spheres, "
          f"{args.width}x{args.height}, {args.spp} spp, {args.frames} frames"
          f"{' (spin)' if args.spin else ''}, {first.backend} path ({mi.variant()}), "
          f"{os.cpu_count()} cores, mitsuba {mi.__version__}, drjit {dr.__version__}")
    print(f"  setup (build {build:.3f} s + first frame {first.frame_seconds[0]:.3f} s, "
          f"{compiled_first} kernels compiled)          {setup:8.3f} s")
    print(f"  per frame after the first (mean of {len(per_frame)}, "
          f"min {per_frame.min():.3f}, max {per_frame.max():.3f})   {per_frame.mean():8.3f} s")
    print(f"    kernels compiled by frames 2..{args.frames}: {compiled_rest} "
          f"({len(history)} launches, all cache hits)" if compiled_rest == 0 else
          f"    kernels compiled by frames 2..{args.frames}: {compiled_rest} of {len(history)}")
    print(f"  warm still, render() (build + passes)                   {still.seconds:8.3f} s")
    print(f"  warm still, passes alone (Renderer.render)              {passes:8.3f} s")
    ratio = per_frame.mean() / still.seconds
    print(f"  per frame / warm still = {ratio:.2f}  "
          f"({'PASS' if ratio <= 1.10 else 'MISS'}: target <= 1.10);  "
          f"per frame / passes alone = {per_frame.mean() / passes:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
