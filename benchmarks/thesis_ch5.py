"""The thesis' chapter 5 (its results), reproduced: time per frame against quality and against
radius for a palm tree of filled and of frame triangles, and its figures of objects.

Run from the repository root (about 6 minutes on 2 cores)::

    python benchmarks/thesis_ch5.py                 # writes benchmarks/ch5/
    python benchmarks/thesis_ch5.py --out /tmp/ch5 --still 640 480 64

It builds a palm tree as a triangle mesh (a bent trunk tube and nine drooping fronds, vertex
colors) and spherizes it -- filled the thesis' way (FilledTriangle3, ``--fill thesis``),
filled by the default fill (spheres ``2r/q`` apart) and as a frame -- at each quality
(radius fixed) and each radius (quality 1). For every case it measures, in this process,
the spheres made and the time of one frame on a scene built and warm (its kernels
compiled, as in a turntable or the viewer): the preview (``holorender preview``'s
settings) and a final still. It writes:

* ``fig12.png``: seconds per frame against quality (Figure 12), the sphere counts on a
  second axis; ``fig13.png`` the same against radius (Figure 13);
* ``ch5.md``: both as Markdown tables (docs/thesis-chapter-5.md shows them);
* ``fig15.png``: the palm's mesh beside its spheres (``--compare``); ``fig16.png``: one
  object of each primitive kind (the ``.tfo`` scenes); ``fig17.png``: the holodeck look
  beside the path-traced look.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")  # files only, no screen
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the repository's holorender, installed or not

import holorender as hr  # noqa: E402
from holorender.app.figure import save_grid  # noqa: E402
from holorender.app.scene import load_scene  # noqa: E402
from holorender.app.stills import compare  # noqa: E402
from holorender.core.config import preview_layer  # noqa: E402
from holorender.renderer.film import display_image  # noqa: E402
from holorender.renderer.passes import Renderer  # noqa: E402
QUALITIES = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0)
RADII = (0.01, 0.015, 0.02, 0.03, 0.05, 0.08)
RADIUS = 0.02    # Figure 12's radius
QUALITY = 1.0    # Figure 13's quality
FILLS = ("thesis", "filled", "frame")
PRIMITIVE_SCENES = ("point", "line", "triangle-filled", "polygon", "tetrahedron-solid",
                    "pyramid")


# --------------------------------------------------------------------------- the palm mesh
def palm_mesh():
    """``(vertices (V, 3), triangles (T, 3), colors (V, 3))`` of a palm tree: a trunk tube
    along a gentle curve, 3 units tall, and nine fronds, each a strip drooping from the
    crown."""
    vertices, triangles, colors = [], [], []

    def add(v, t, c):
        triangles.append(t + sum(len(x) for x in vertices))
        vertices.append(v)
        colors.append(c)

    # the trunk: rings around the curve (0.6 t^2, 3 t, 0.1 t), thinning upwards
    t = np.linspace(0, 1, 40)
    axis = np.stack([0.6 * t**2, 3.0 * t, 0.1 * t], axis=1)
    radius = 0.16 - 0.05 * t
    around = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    ring = np.stack([np.cos(around), np.zeros_like(around), np.sin(around)], axis=1)
    trunk = (axis[:, None] + radius[:, None, None] * ring[None]).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(len(t) - 1), np.arange(len(around)), indexing="ij")
    a, b = i * len(around) + j, i * len(around) + (j + 1) % len(around)
    quads = np.stack([a, b, b + len(around), a + len(around)], -1).reshape(-1, 4)
    brown = np.where(((np.arange(len(t)) // 3) % 2)[:, None] == 0, [0.32, 0.20, 0.10],
                     [0.45, 0.30, 0.16])
    add(trunk, np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]),
        np.repeat(brown, len(around), axis=0))

    # the fronds: strips between the two leaflet edges of a drooping spine
    top = axis[-1]
    s = np.linspace(0.05, 1, 24)
    rng = np.random.default_rng(0)
    for angle in np.linspace(0, 2 * np.pi, 9, endpoint=False):
        direction = np.array([np.cos(angle), 0, np.sin(angle)])
        lift = 0.5 + 0.3 * rng.random()
        spine = top + 1.6 * s[:, None] * direction + (lift * s - 1.1 * s**2)[:, None] * [0, 1, 0]
        side = np.cross(direction, [0, 1, 0])
        width = 0.35 * np.sin(np.pi * s)[:, None]
        edges = np.concatenate([spine + width * side, spine - width * side])
        n = len(s)
        k = np.arange(n - 1)
        strip = np.concatenate([np.stack([k, k + 1, n + k + 1], 1),
                                np.stack([k, n + k + 1, n + k], 1)])
        add(edges, strip, np.tile([0.12, 0.50, 0.10], (len(edges), 1)))
    return np.concatenate(vertices), np.concatenate(triangles), np.concatenate(colors)


def write_off(path: Path) -> Path:
    """The palm mesh as a COFF file (colors as floats in [0, 1])."""
    vertices, triangles, colors = palm_mesh()
    with path.open("w") as f:
        f.write(f"COFF\n{len(vertices)} {len(triangles)} 0\n")
        np.savetxt(f, np.column_stack([vertices, colors, np.ones(len(vertices))]), "%.6g")
        np.savetxt(f, np.column_stack([np.full(len(triangles), 3), triangles]), "%d")
    return path


# --------------------------------------------------------------------------- measuring
def frame_seconds(spheres, settings) -> float:
    """One frame's time on a scene built and warm (kernels compiled)."""
    renderer = Renderer(spheres, settings, announce=lambda message: None)
    renderer.render(seed=1, progress=False)
    start = time.perf_counter()
    renderer.render(seed=2, progress=False)
    return time.perf_counter() - start


def measure(source: Path, args) -> list[dict]:
    rows = []
    cases = ([("quality", q, q, RADIUS) for q in QUALITIES]
             + [("radius", r, QUALITY, r) for r in RADII])
    width, height, spp = args.still
    for sweep, value, quality, radius in cases:
        for fill in FILLS:
            scene = load_scene(source, width=width, height=height, spp=spp, lighting="sunsky",
                               elevation=12, quality=quality, radius=radius, fill=fill)
            start = time.perf_counter()
            spheres = scene.spheres(lambda message: None)
            spherize = time.perf_counter() - start
            preview = scene.settings.replace(**preview_layer(scene.settings))
            rows.append({"sweep": sweep, "value": value, "fill": fill, "spheres": len(spheres),
                         "spherize": spherize,
                         "preview": frame_seconds(spheres, preview),
                         "still": frame_seconds(spheres, scene.settings)})
            r = rows[-1]
            print(f"  {sweep} {value:<6g} {fill:<6} {r['spheres']:>9,} spheres  spherize "
                  f"{spherize:6.3f} s  preview {r['preview']:6.3f} s  still {r['still']:6.2f} s",
                  flush=True)
    return rows


# --------------------------------------------------------------------------- writing
def plot(rows, sweep: str, label: str, path: Path, args) -> None:
    fig, seconds = plt.subplots(figsize=(7, 4.2), dpi=110)
    counts = seconds.twinx()
    width, height, spp = args.still
    for fill, color in zip(FILLS, ("tab:green", "tab:blue", "tab:brown"), strict=True):
        own = [r for r in rows if r["sweep"] == sweep and r["fill"] == fill]
        x = [r["value"] for r in own]
        seconds.plot(x, [r["still"] for r in own], "o-", color=color,
                     label=f"{fill}: still ({width}x{height}, {spp} spp)")
        seconds.plot(x, [r["preview"] for r in own], "s--", color=color, alpha=0.6,
                     label=f"{fill}: preview")
        counts.plot(x, [r["spheres"] for r in own], ":", color=color, alpha=0.5,
                    label=f"{fill}: spheres")
    seconds.set_xlabel(label)
    seconds.set_ylabel("seconds per frame (warm)")
    counts.set_ylabel("spheres")
    seconds.set_ylim(bottom=0)
    counts.set_ylim(bottom=0)
    if sweep == "radius":
        seconds.set_xscale("log")
    lines = seconds.get_legend_handles_labels()
    more = counts.get_legend_handles_labels()
    seconds.legend(lines[0] + more[0], lines[1] + more[1], fontsize=7, loc="upper center")
    seconds.set_title(f"The palm tree: time per frame against {sweep} (thesis Figure "
                      f"{12 if sweep == 'quality' else 13})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def table(rows, sweep: str, args) -> str:
    width, height, spp = args.still
    head = (f"| {sweep} | fill | spheres | spherize s | preview s/frame | still s/frame "
            f"({width}x{height}, {spp} spp) |\n| ---: | --- | ---: | ---: | ---: | ---: |\n")
    return head + "".join(
        f"| {r['value']:g} | {r['fill']} | {r['spheres']:,} | {r['spherize']:.3f} | "
        f"{r['preview']:.3f} | {r['still']:.2f} |\n" for r in rows if r["sweep"] == sweep)


def figures(source: Path, out: Path) -> None:
    quiet = dict(progress=False, announce=lambda message: None)
    small = dict(width=320, height=240, spp=32, lighting="sunsky", elevation=12)
    compare(source, out / "fig15.png", quality=2, radius=RADIUS, **small, **quiet)

    def image(scene, **values):
        result = hr.render(scene, aovs=False, **{**small, **values}, **quiet)
        return display_image(result.rgb, result.alpha, 0.0)

    kinds = [image(ROOT / "scenes" / f"{name}.tfo", quality=2, width=200, height=150)
             for name in PRIMITIVE_SCENES]
    save_grid(out / "fig16.png", kinds, columns=3, labels=list(PRIMITIVE_SCENES))
    palm = ROOT / "scenes" / "palm.scf"
    save_grid(out / "fig17.png", [image(palm, look="holodeck"), image(palm)], columns=2,
              labels=["holodeck (the spheres' own colors)", "shaded (path-traced, sunsky)"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "ch5")
    parser.add_argument("--still", type=int, nargs=3, default=[320, 240, 32],
                        metavar=("WIDTH", "HEIGHT", "SPP"), help="the final still's settings")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="thesis_ch5_") as folder:
        source = write_off(Path(folder) / "palm.off")
        print("the palm tree's mesh: filled (the thesis' way and the default) and frame "
              "triangles")
        rows = measure(source, args)
        plot(rows, "quality", f"quality (radius {RADIUS})", args.out / "fig12.png", args)
        plot(rows, "radius", f"radius (quality {QUALITY:g})", args.out / "fig13.png", args)
        figures(source, args.out)
    text = (f"Against quality (radius {RADIUS}):\n\n{table(rows, 'quality', args)}\n"
            f"Against radius (quality {QUALITY:g}):\n\n{table(rows, 'radius', args)}")
    (args.out / "ch5.md").write_text(text)
    print("\n" + text)
    print(f"wrote {args.out}/fig12.png fig13.png fig15.png fig16.png fig17.png ch5.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
