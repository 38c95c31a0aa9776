"""Spheres generated per second when objects become spheres.

Run from the repository root: ``python benchmarks/bench_spherize.py``. It spherizes the real
meshes in ``scenes/`` (the default ``filled`` fill beside the thesis' FilledTriangle3,
``thesis``, at quality 1 and 3, and the frame at 3; radius a quarter of the median edge
length), a 1.3-million-triangle sphere and synthetic batches of primitives, and prints the
spheres made, the time (best of 3, the big sphere once; including normals and Phong
shading, excluding file reading) and the rate. It prints figures only; nothing is asserted.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import trimesh

from holorender.formats.off import read_off
from holorender.sources.geometry import primitives as prim
from holorender.sources.mesh import Mesh
from holorender.sources.objects import SpherizeOptions, spherize_mesh

MODELS = Path(__file__).resolve().parents[1] / "scenes"  # the pmp-data meshes (CREDITS.md)


def best_of(runs: int, work):
    times, result = [], None
    for _ in range(runs):
        start = time.perf_counter()
        result = work()
        times.append(time.perf_counter() - start)
    return min(times), result


def row(label: str, spheres: int, seconds: float) -> None:
    print(f"{label:<44} {spheres:>11,} {seconds:>9.3f} {spheres / seconds / 1e6:>10.2f}")


def main() -> None:
    print(f"{'case':<44} {'spheres':>11} {'seconds':>9} {'M sph/s':>10}")
    quiet = lambda message: None
    for name in ("bunny_adaptive.off", "fandisk_quads.off", "beetle.off"):
        mesh = read_off(MODELS / name)
        for fill, quality in (("filled", 1), ("thesis", 1), ("filled", 3), ("thesis", 3),
                              ("frame", 3)):
            options = SpherizeOptions(quality=quality, fill=fill)
            seconds, spheres = best_of(3, lambda: spherize_mesh(mesh, options, name, quiet))
            row(f"{name} {fill} q={quality}", len(spheres), seconds)
    sphere = trimesh.creation.icosphere(subdivisions=8)   # 1.3 M evenly sized triangles
    mesh = Mesh.from_triangles(sphere.vertices, sphere.faces)
    for fill in ("filled", "thesis"):
        options = SpherizeOptions(fill=fill)
        seconds, spheres = best_of(1, lambda: spherize_mesh(mesh, options, "icosphere", quiet))
        row(f"icosphere, 1.3M triangles, {fill} q=1", len(spheres), seconds)
    rng = np.random.default_rng(0)
    tets = rng.uniform(-1, 1, (10_000, 4, 3))
    for surface in ("filled", "thesis"):
        seconds, spheres = best_of(3, lambda: prim.tetrahedron_spheres(
            tets, "solid", 2, 0.05, max_spheres=None, surface=surface))
        row(f"10,000 random tetrahedra, solid {surface}, q=2 r=0.05", len(spheres), seconds)
    a, b = rng.uniform(-1, 1, (100_000, 3)), rng.uniform(-1, 1, (100_000, 3))
    seconds, (centers, _, _) = best_of(3, lambda: prim.line_spheres(a, b, 1, 0.01))
    row("100,000 random lines, q=1 r=0.01", len(centers), seconds)


if __name__ == "__main__":
    main()
