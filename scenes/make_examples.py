"""Regenerate the example sphere files in this folder: ``python scenes/make_examples.py``.

* ``palm.scf``  -- a palm tree of ~1,200 spheres: a curved trunk, fronds, coconuts;
* ``atoms.scf`` -- a small lattice of large spheres, for the material presets;
* ``fig4-lines.scf``, ``fig6-triangles.scf``, ``fig7-tetrahedra.scf`` -- the thesis'
  Figures 4, 6 and 7 as sphere scenes: one line and one triangle at several qualities,
  solid tetrahedra without and with a frame;
* ``knot.ply`` -- a point cloud (x y z only) of 4,000 points on the surface of a trefoil-knot
  tube, for the paper look;
* ``roughness.ply``, ``metallic.ply``, ``transmission.ply``, ``opacity.ply``,
  ``emission.ply`` -- a row of six spheres each, the parameter rising from 0 to its most
  left to right (see-through ones in front of a row of colored spheres);
* ``presets.scf`` -- one sphere in each material preset, by the ``material`` column;
* ``molecule.ply`` -- an atom model: a cluster of matte and metal atoms, a few glowing,
  in a cage of glass beads.
"""

from pathlib import Path

import numpy as np
import trimesh

from holorender import SphereSet, save_spheres
from holorender.formats.tfo import Primitive
from holorender.sources.objects import SpherizeOptions, spherize_primitives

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
    """One primitive spherized at each quality the thesis' way (its figures), the copies
    side by side along x."""
    parts = []
    for i, quality in enumerate(qualities):
        shifted = vertices + [i * spacing, 0, 0]
        parts.append(spherize_primitives([Primitive(kind, fill, shifted)],
                                         SpherizeOptions(quality=quality, radius=radius,
                                                         fill="thesis")))
    return SphereSet(np.concatenate([p.centers for p in parts]),
                     np.concatenate([p.radii for p in parts]),
                     np.concatenate([p.colors for p in parts]))


def figure7() -> SphereSet:
    """A solid tetrahedron, and beside it the same one with its frame drawn over it (the
    thesis' fill)."""
    tet = np.array([[-0.5, 0, -0.3], [0.5, 0, -0.3], [0, 0, 0.55], [0, 0.8, 0]])
    options = SpherizeOptions(quality=1.0, radius=0.04, fill="thesis")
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


ROW = np.linspace(0, 1, 6)


def row(color, y: float = 0.4, z: float = 0.0, **arrays) -> SphereSet:
    """Six spheres of radius 0.4 in a row along x, resting on y = 0, of one ``color``."""
    centers = np.column_stack([np.arange(6) * 1.0 - 2.5, np.full(6, y), np.full(6, z)])
    return SphereSet(centers, np.full(6, 0.4), np.tile(color, (6, 1)), **arrays)


def behind(spheres: SphereSet) -> SphereSet:
    """``spheres`` with a row of small matte spheres of six colors behind them, to see
    through them."""
    colors = np.array([[0.8, 0.15, 0.1], [0.9, 0.75, 0.2], [0.2, 0.6, 0.2],
                       [0.15, 0.35, 0.8], [0.6, 0.2, 0.7], [0.9, 0.9, 0.9]])
    back = SphereSet(np.column_stack([np.arange(6) - 2.5, np.full(6, 0.25), np.full(6, -0.9)]),
                     np.full(6, 0.25), colors)
    arrays = {name: np.concatenate([getattr(spheres, name), fill])
              for name, fill in (("transmission", np.zeros(6)), ("opacity", np.ones(6)),
                                 ("roughness", np.full(6, 0.5)))
              if getattr(spheres, name) is not None}
    return SphereSet(np.concatenate([spheres.centers, back.centers]),
                     np.concatenate([spheres.radii, back.radii]),
                     np.concatenate([spheres.colors, back.colors]), **arrays)


def presets() -> SphereSet:
    """matte, plastic, metal, glass, paper and principled (its parameters' defaults)."""
    return row([0.85, 0.55, 0.2], material=np.arange(6))


def molecule(rng: np.random.Generator, beads: int = 240) -> SphereSet:
    """An atom cluster of matte and metal atoms, five of them glowing, in a cage of
    ``beads`` glass beads (a Fibonacci sphere)."""
    shell = np.array([p for p in np.ndindex(3, 3, 3)], float) - 1
    shell = shell[(np.abs(shell).sum(1) == 2)]                      # the 12 neighbours
    core = np.concatenate([[[0, 0, 0]], shell * 0.55, shell * 1.1,
                           rng.normal(size=(30, 3)) * 0.45])
    n = len(core)
    metal = rng.random(n) < 0.35
    glow = np.zeros(n, bool)
    glow[rng.choice(n, 5, replace=False)] = True
    colors = np.where(metal[:, None], [0.95, 0.75, 0.35], [0.25, 0.3, 0.35])
    colors = np.where(glow[:, None], [1.0, 0.45, 0.15], colors)
    k = np.arange(beads) + 0.5
    polar, turn = np.arccos(1 - 2 * k / beads), np.pi * (1 + 5 ** 0.5) * k
    cage = 1.9 * np.column_stack([np.sin(polar) * np.cos(turn), np.cos(polar),
                                  np.sin(polar) * np.sin(turn)])
    return SphereSet(np.concatenate([core, cage]) + [0, 2.1, 0],
                     np.concatenate([np.full(n, 0.3), np.full(beads, 0.16)]),
                     np.concatenate([colors, np.tile([0.9, 0.95, 1.0], (beads, 1))]),
                     emission=np.concatenate([np.where(glow[:, None], 4 * colors, 0),
                                              np.zeros((beads, 3))]),
                     roughness=np.concatenate([np.where(metal, 0.25, 0.7), np.zeros(beads)]),
                     metallic=np.concatenate([metal.astype(float), np.zeros(beads)]),
                     material=np.concatenate([np.where(glow, 0, 5), np.full(beads, 3)]))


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
    save_spheres(HERE / "roughness.ply", row([0.95, 0.75, 0.35], roughness=ROW,
                                             metallic=np.ones(6)))
    save_spheres(HERE / "metallic.ply", row([0.9, 0.45, 0.3], roughness=np.full(6, 0.25),
                                            metallic=ROW))
    save_spheres(HERE / "transmission.ply", behind(row([0.9, 0.95, 1.0], z=0.3,
                                                       roughness=np.zeros(6),
                                                       transmission=ROW)))
    save_spheres(HERE / "opacity.ply", behind(row([0.85, 0.85, 0.85], z=0.3, opacity=ROW)))
    save_spheres(HERE / "emission.ply",
                 row([1.0, 0.6, 0.25], emission=3 * ROW[:, None] * [1.0, 0.6, 0.25]))
    save_spheres(HERE / "presets.scf", presets())
    save_spheres(HERE / "molecule.ply", molecule(np.random.default_rng(14)))
