"""How quickly ``holorender view`` follows the mouse: from a camera change to its first new
frame, and frames per second while dragging, at 100k and 1M spheres.

Run from the repository root::

    python benchmarks/bench_view.py                        # 100k and 1M, 320x240
    python benchmarks/bench_view.py --sizes 100000 --width 640 --height 480

For each size N: N random spheres in [-1, 1]^3 of radius 0.6 / cbrt(N), random colors (the
scene of ``bench_cycles.py``), the ``sun`` lighting, a floor, depth 4. A
:class:`~holorender.view.viewer.Viewer` is built and its first frame rendered (the kernels
compiled, from an empty kernel cache: *setup*); then, timed, in this process:

* **camera change -> first frame**: an orbit step and the quick frame that follows it (one
  sample in a quarter of the pixels, shown 2x2), PNG encoding included, as the server sends
  it; median of 20;
* **dragging**: 30 orbit steps, each followed by its quick frame: frames per second;
* **camera change -> full frame**: the first full-resolution pass of one sample after a
  change (what the page shows once the mouse stops);
* baseline, the same run: one warm pass of one sample over every pixel through
  ``Renderer.trace`` (a still's pass), and the kernels compiled by the timed frames
  (0: a camera move compiles nothing).

Targets (printed, not asserted): camera change -> first frame <= 0.2 s at 100k, 320x240.
"""

from __future__ import annotations

import argparse
import io
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_FIRST_FRAME_S = 0.2


def spheres_file(n: int, folder: Path) -> Path:
    import numpy as np

    from holorender.core.spheres import SphereSet
    from holorender.formats import save_spheres

    rng = np.random.default_rng(0)
    path = folder / f"random_{n}.ply"
    save_spheres(path, SphereSet(rng.uniform(-1, 1, (n, 3)), np.full(n, 0.6 / n ** (1 / 3)),
                                 rng.uniform(0.05, 0.95, (n, 3))))
    return path


def png(frame) -> bytes:
    buffer = io.BytesIO()
    frame.image.save(buffer, format="PNG", compress_level=1)  # as the server does
    return buffer.getvalue()


def moves(viewer, view, count: int, moving: bool) -> list[float]:
    """Seconds of ``count`` orbit steps, each with the frame that follows it (as sent)."""
    seconds = []
    for _ in range(count):
        start = time.perf_counter()
        view.orbit(3.0, 0.5)
        png(viewer.step(view, moving=moving))
        seconds.append(time.perf_counter() - start)
    return seconds


def measure(n: int, args, folder: Path) -> dict:
    import drjit as dr
    import numpy as np

    from holorender.app.scene import load_scene
    from holorender.renderer.passes import Pass
    from holorender.view.viewer import Viewer

    scene = load_scene(spheres_file(n, folder), width=args.width, height=args.height,
                       spp=args.spp, lighting="sun", max_depth=4)
    start = time.perf_counter()
    viewer = Viewer(scene, announce=lambda message: None)
    view = viewer.new_view()
    png(viewer.step(view, moving=True))
    png(viewer.step(view, moving=False))
    setup = time.perf_counter() - start

    dr.set_flag(dr.JitFlag.KernelHistory, True)
    dr.kernel_history()
    first = moves(viewer, view, 20, moving=True)
    fps = 30 / sum(moves(viewer, view, 30, moving=True))
    full = moves(viewer, view, 5, moving=False)
    compiled = sum(1 for k in dr.kernel_history()
                   if k["type"] == dr.KernelType.JIT and not k.get("cache_hit"))
    dr.set_flag(dr.JitFlag.KernelHistory, False)

    renderer = viewer.renderer
    pixels = np.arange(args.width * args.height, dtype=np.uint32)
    renderer.trace(Pass(0, 0, 1, 1, pixels))
    passes = []
    for seed in range(2, 7):
        start = time.perf_counter()
        renderer.trace(Pass(0, 0, 1, seed, pixels))
        passes.append(time.perf_counter() - start)
    return {"n": n, "setup": setup, "first": float(np.median(first)), "fps": fps,
            "full": float(np.median(full)), "pass": float(np.median(passes)),
            "compiled": compiled}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--spp", type=int, default=64)
    args = parser.parse_args(argv)
    os.environ["HOME"] = tempfile.mkdtemp(prefix="bench_view_home_")  # an empty kernel cache
    sys.path.insert(0, str(ROOT))
    with tempfile.TemporaryDirectory(prefix="bench_view_") as folder:
        rows = [measure(n, args, Path(folder)) for n in args.sizes]
    print(f"\nholorender view: {args.width}x{args.height}, sun, depth 4, seconds (medians)")
    print(f"{'N':>9} | {'setup':>6} {'change->frame':>13} {'drag fps':>8} "
          f"{'change->full':>12} | {'still pass (1 spp)':>18} {'compiled':>8}")
    for r in rows:
        print(f"{r['n']:>9,} | {r['setup']:6.2f} {r['first']:13.3f} {r['fps']:8.1f} "
              f"{r['full']:12.3f} | {r['pass']:18.3f} {r['compiled']:8d}")
    for r in rows:
        if r["n"] == 100_000 and (args.width, args.height) == (320, 240):
            verdict = "PASS" if r["first"] <= TARGET_FIRST_FRAME_S else "MISS"
            print(f"  [{verdict}] camera change -> first frame <= {TARGET_FIRST_FRAME_S} s at "
                  f"100k, 320x240: {r['first']:.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
