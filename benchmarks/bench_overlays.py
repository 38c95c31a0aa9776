"""What an overlay costs at 1920x1080, beside what writing the frame's PNG costs anyway.

Run it from the repository root (no install needed; about half a minute on 2 cores)::

    python benchmarks/bench_overlays.py
    python benchmarks/bench_overlays.py --width 3840 --height 2160 --repeats 20

Over a made-up 1920x1080 frame (a smooth gradient, linear RGB, as a render gives it) it
times, in CPU seconds of this process (``time.process_time``: the machine is shared, and
matplotlib draws on one core), each overlay alone -- the legend of a colormap, the key of
three elements, a label, a tripod, a scale bar -- and all four at once:

- ``first``: the first frame, every tile drawn (a still);
- ``next``: a film's next frame, the label's step and the tripod's camera changed, the
  legend and the scale bar taken from the tiles kept (what a film pays a frame);
- ``png``: the tiles composited over the 8-bit image (:meth:`Overlay.over`);
- ``exr``: the overlay's EXR layer (:meth:`Overlay.layer`);

and, measured in the same run as the baseline, the frame's own PNG write (sRGB conversion,
encoding, the atomic write) and its 8-bit conversion alone. The median of ``--repeats``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def cpu(work, repeats: int) -> float:
    """The median CPU seconds of ``work()`` over ``repeats`` runs."""
    times = []
    for k in range(repeats):
        start = time.process_time()
        work(k)
        times.append(time.process_time() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()

    from holorender.core.colors import ColorKey
    from holorender.core.config import OverlayOptions, RenderSettings
    from holorender.renderer.camera import CameraView
    from holorender.renderer.film import display_image, save_image
    from holorender.renderer.overlays import FrameInfo, Overlays

    w, h = args.width, args.height
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    rgb = np.stack([x / w, y / h, 0.5 * np.ones_like(x)], axis=-1) * 0.8
    settings = RenderSettings(width=w, height=h, projection="orthographic")
    colormap = ColorKey("b_factor", "coolwarm", (7.85, 67.92))
    elements = ColorKey("element", entries=(("C", (0.28, 0.28, 0.28)),
                                            ("N", (0.03, 0.08, 0.94)),
                                            ("O", (1.0, 0.0, 0.0))))

    def result(k: int):
        """Frame ``k``: the camera a little turned each frame (a tripod's tile anew)."""
        turn = np.radians(k)
        view = CameraView((np.cos(turn), 0.0, -np.sin(turn)), (0.0, 1.0, 0.0),
                          (-np.sin(turn), 0.0, -np.cos(turn)), 40.0)
        return SimpleNamespace(rgb=rgb, alpha=None, exposure=0.0, view=view)

    def info(k: int, key=colormap):
        return FrameInfo({"timestep": 1000 * k, "time": 0.002 * k}, key, "Å")

    cases = {
        "legend (colormap)": ({"legend": True}, colormap),
        "legend (3 elements)": ({"legend": True}, elements),
        "label": ({"label": "step {timestep}, t = {time:.3f} ps"}, colormap),
        "tripod": ({"tripod": True}, colormap),
        "scale bar": ({"scale_bar": True}, colormap),
        "all four": ({"legend": True, "label": "step {timestep}, t = {time:.3f} ps",
                      "tripod": True, "scale_bar": True}, colormap),
    }
    with tempfile.TemporaryDirectory() as folder:
        png = Path(folder) / "frame.png"
        write = cpu(lambda k: save_image(png, rgb), args.repeats)
        convert = cpu(lambda k: display_image(rgb), args.repeats)
        base = np.asarray(display_image(rgb))
        print(f"{w}x{h}, CPU ms, median of {args.repeats}; baseline in this run: the frame's "
              f"PNG write {1e3 * write:.1f} ms, its 8-bit conversion alone "
              f"{1e3 * convert:.1f} ms")
        print(f"{'overlay':22} {'first':>8} {'next':>8} {'png':>8} {'exr':>8}  "
              f"{'first+png':>10} {'/ write':>8}")
        for name, (options, key) in cases.items():
            options = OverlayOptions(**options)

            def first(k):  # a fresh scene each time: every tile drawn
                Overlays(options, settings).draw(result(k), info(k, key))

            film = Overlays(options, settings)
            film.draw(result(0), info(0, key))
            after = cpu(lambda k: film.draw(result(k + 1), info(k + 1, key)), args.repeats)
            drawn = film.draw(result(1), info(1, key))
            over = cpu(lambda k: drawn.over(base), args.repeats)
            layer = cpu(lambda k: drawn.layer(), args.repeats)
            cold = cpu(first, args.repeats)
            print(f"{name:22} {1e3 * cold:8.1f} {1e3 * after:8.1f} {1e3 * over:8.1f} "
                  f"{1e3 * layer:8.1f}  {1e3 * (cold + over):10.1f} "
                  f"{(cold + over) / write:8.2f}")


if __name__ == "__main__":
    main()
