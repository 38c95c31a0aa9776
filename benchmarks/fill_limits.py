"""Why no fill meets both of issue 12's criteria on uneven meshes: how much of a plane each
arrangement of points leaves open at the two criteria's ratios.

Run from the repository root: ``python benchmarks/fill_limits.py`` (about a minute). For
points spaced with a median nearest-neighbour distance ``m``, a surface closed at q = 1.2
(no point farther than r from a center) while the median at q = 1 is within 10 % of 2r
needs ``r <= 0.667 m`` (a median of 0.9 x 2r at q = 1 is 1.5 r at q = 1.2), or
``r <= 0.6 m`` with the median at 2r. It prints, for a hexagonal lattice, a square grid, a
centroidal Voronoi tessellation (Lloyd's relaxation of random points, 80 rounds: the
best-spread irregular points there are), the share of the plane farther than ``0.6 m``
and ``0.667 m`` from every point. Only a lattice passes, and a mesh's surface (curved,
with edges, of uneven triangles) has none. Figures only; nothing is asserted.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def hexagonal(spacing):
    rows = np.arange(-1, int(1.2 / (spacing * 0.866)) + 1)
    x = np.arange(-1, int(1.2 / spacing) + 1) * spacing
    return np.concatenate([np.column_stack([x + (k % 2) * spacing / 2,
                                            np.full(len(x), k * spacing * 0.866)])
                           for k in rows])


def square(spacing):
    g = np.arange(-1, int(1.2 / spacing) + 1) * spacing
    return np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)


def lloyd(count, rounds, rng):
    points, samples = rng.random((count, 2)), rng.random((600_000, 2))
    for _ in range(rounds):
        cell = cKDTree(points).query(samples)[1]
        size = np.maximum(np.bincount(cell, minlength=count), 1)
        points = np.column_stack([np.bincount(cell, samples[:, k], minlength=count)
                                  for k in range(2)]) / size[:, None]
    return points


def main() -> None:
    rng = np.random.default_rng(0)
    probes = rng.random((400_000, 2)) * 0.8 + 0.1        # away from the arrangements' rims
    print(f"{'arrangement':<44} {'open at 0.6 m':>14} {'open at 0.667 m':>16}")
    for name, points in (("hexagonal lattice", hexagonal(0.02)), ("square grid", square(0.02)),
                         ("Lloyd-relaxed random points (80 rounds)", lloyd(3000, 80, rng))):
        inner = (points > 0.1).all(axis=1) & (points < 0.9).all(axis=1)
        tree = cKDTree(points)
        median = np.median(tree.query(points[inner], k=2)[0][:, 1])
        gap = tree.query(probes)[0]
        print(f"{name:<44} {100 * np.mean(gap > 0.6 * median):>13.3f}% "
              f"{100 * np.mean(gap > 0.667 * median):>15.3f}%")


if __name__ == "__main__":
    main()
