"""Regenerate the example sphere files in this folder: ``python scenes/make_examples.py``.

* ``palm.scf``  -- a palm tree of ~1,200 spheres: a curved trunk, fronds, coconuts;
* ``atoms.scf`` -- a small lattice of large spheres, for the material presets;
* ``fig4-lines.scf``, ``fig6-triangles.scf``, ``fig7-tetrahedra.scf`` -- the thesis'
  Figures 4, 6 and 7 as sphere scenes: one line and one triangle at several qualities,
  solid tetrahedra without and with a frame;
* ``knot.ply`` -- a point cloud (x y z only) of 4,000 points on the surface of a trefoil-knot
  tube, for the paper look.
"""

from pathlib import Path

import numpy as np
import trimesh

from holorender import SphereSet, save_spheres
from holorender.formats.tfo import Primitive
from holorender.objects import SpherizeOptions, spherize_primitives

HERE = Path(__file__).parent


def palm(rng: np.random.Generator) -> SphereSet:
    # Trunk: a gently bent column, rings of two browns, thinning towards the top
    t = np.linspace(0, 1, 160)
    trunk = np.stack([0.6 * t**2, 3.0 * t, 0.1 * t], axis=1)
    trunk_r = 0.16 - 0.05 * t
    ring = (np.arange(len(t)) // 6) % 2
    trunk_c = np.where(ring[:, None] == 0, [0.32, 0.20, 0.10], [0.45, 0.30, 0.16])

    # Fronds: arcs drooping out of the crown, leaflets on both sides
    top = trunk[-1]
    s = np.linspace(0.05, 1, 40)
    fronds, leaves = [], []
    for k, angle in enumerate(np.linspace(0, 2 * np.pi, 9, endpoint=False)):
        direction = np.array([np.cos(angle), 0, np.sin(angle)])
        lift = 0.5 + 0.3 * rng.random()
        spine = top + 1.6 * s[:, None] * direction + (lift * s - 1.1 * s**2)[:, None] * [0, 1, 0]
        side = np.cross(direction, [0, 1, 0])
        fronds.append(spine)
        width = 0.35 * np.sin(np.pi * s)[:, None]
        leaves += [spine + width * side - 0.1 * width * [0, 1, 0],
                   spine - width * side - 0.1 * width * [0, 1, 0]]
    fronds, leaves = np.concatenate(fronds), np.concatenate(leaves)
    green = np.array([0.10, 0.45, 0.08])
    frond_c = np.clip(green + 0.06 * rng.standard_normal((len(fronds), 3)), 0, 1)
    leaf_c = np.clip(green * 1.2 + 0.08 * rng.standard_normal((len(leaves), 3)), 0, 1)

    coconuts = top + np.array([[0.12, -0.18, 0.05], [-0.1, -0.2, 0.1], [0.02, -0.22, -0.13]])
    return SphereSet(
        np.concatenate([trunk, fronds, leaves, coconuts]),
        np.concatenate([trunk_r, np.full(len(fronds), 0.06), np.full(len(leaves), 0.045),
                        np.full(3, 0.11)]),
        np.concatenate([trunk_c, frond_c, leaf_c, np.tile([0.35, 0.22, 0.08], (3, 1))]))


def atoms() -> SphereSet:
    grid = np.stack(np.meshgrid(*[np.arange(3)] * 3, indexing="ij"), -1).reshape(-1, 3)
    colors = np.array([[0.8, 0.15, 0.1], [0.9, 0.75, 0.2], [0.15, 0.35, 0.8]])
    return SphereSet(grid * 0.9 + [0, 0.4, 0], np.full(len(grid), 0.4),
                     colors[grid.sum(axis=1) % 3])


QUALITIES = (0.5, 1.0, 2.0, 3.0)


def side_by_side(kind: str, fill: str, vertices: np.ndarray, qualities=QUALITIES,
                 radius: float = 0.06, spacing: float = 1.2) -> SphereSet:
    """One primitive spherized at each quality, the copies side by side along x."""
    parts = []
    for i, quality in enumerate(qualities):
        shifted = vertices + [i * spacing, 0, 0]
        parts.append(spherize_primitives([Primitive(kind, fill, shifted)],
                                         SpherizeOptions(quality=quality, radius=radius)))
    return SphereSet(np.concatenate([p.centers for p in parts]),
                     np.concatenate([p.radii for p in parts]),
                     np.concatenate([p.colors for p in parts]))


def figure7() -> SphereSet:
    """A solid tetrahedron, and beside it the same one with its frame drawn over it."""
    tet = np.array([[-0.5, 0, -0.3], [0.5, 0, -0.3], [0, 0, 0.55], [0, 0.8, 0]])
    options = SpherizeOptions(quality=1.0, radius=0.04)
    parts = [spherize_primitives([Primitive("tetrahedron", "solid", tet)], options),
             spherize_primitives([Primitive("tetrahedron", "solid", tet + [1.3, 0, 0]),
                                  Primitive("tetrahedron", "frame", tet + [1.3, 0, 0])], options)]
    return SphereSet(np.concatenate([p.centers for p in parts]),
                     np.concatenate([p.radii for p in parts]),
                     np.concatenate([p.colors for p in parts]))


def knot_cloud(rng: np.random.Generator, count: int = 4000, tube: float = 0.45) -> np.ndarray:
    """``(count, 3)`` points scattered on a tube around a trefoil knot (z up)."""
    t = rng.uniform(0, 2 * np.pi, count)
    around = rng.uniform(0, 2 * np.pi, count)

    def curve(t):
        return np.stack([np.sin(t) + 2 * np.sin(2 * t), np.cos(t) - 2 * np.cos(2 * t),
                         -np.sin(3 * t)], axis=1)

    tangent = curve(t + 1e-4) - curve(t - 1e-4)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    # a frame around the tangent: any vector across it, then the third by a cross product
    across = np.cross(tangent, [0.0, 0.0, 1.0])
    across /= np.linalg.norm(across, axis=1, keepdims=True)
    third = np.cross(tangent, across)
    ring = np.cos(around)[:, None] * across + np.sin(around)[:, None] * third
    return curve(t) + tube * ring


if __name__ == "__main__":
    rng = np.random.default_rng(2002)
    save_spheres(HERE / "palm.scf", palm(rng))
    save_spheres(HERE / "atoms.scf", atoms())
    save_spheres(HERE / "fig4-lines.scf",
                 side_by_side("line", "filled", np.array([[0, 0, 0], [0, 1, 0]]), spacing=0.5))
    save_spheres(HERE / "fig6-triangles.scf",
                 side_by_side("triangle", "filled", np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.9, 0]]),
                              qualities=(0.5, 1.0, 1.5, 2.0)))
    save_spheres(HERE / "fig7-tetrahedra.scf", figure7())
    trimesh.PointCloud(knot_cloud(rng)).export(HERE / "knot.ply")
