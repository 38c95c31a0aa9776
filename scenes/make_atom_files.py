"""Regenerate the simulated and converted atom files in this folder (see CREDITS.md):
``python scenes/make_atom_files.py``. Needs ASE, SciPy and OVITO (pip's ``ovito``, for the
centrosymmetry); every run writes the same files.

* ``cu_hot.extxyz`` -- 6 frames of a periodic block of 108 copper atoms heated in ASE's
  molecular dynamics (EMT potential, Langevin at 1,500 K), with ``Lattice``, ``pbc`` and
  ``Properties`` columns (species, positions, momenta, forces);
* ``lj.dump`` -- a LAMMPS text dump of 5 timesteps of a Lennard-Jones liquid of 256 atoms of
  two types (ASE's molecular dynamics, reduced units), columns ``id type x y z ix iy iz``;
* ``cristobalite.POSCAR`` -- the cristobalite of ``cristobalite.cif`` (COD 9017338), its
  space group applied by ASE, written by ASE as a VASP 5 POSCAR;
* ``nanocrystal.dump`` -- a nanocrystalline copper box of 4 grains (:func:`polycrystal`),
  each atom's centrosymmetry parameter computed by OVITO's CentroSymmetryModifier, as a
  LAMMPS dump (:func:`nanocrystal_dump`; ``docs/box_slab.py`` makes a box of a million
  atoms with it).
"""

from pathlib import Path

import numpy as np
from ase import units
from ase.build import bulk
from ase.calculators.emt import EMT
from ase.calculators.lj import LennardJones
from ase.io import read, write
from ase.lattice.cubic import FaceCenteredCubic
from ase.md.langevin import Langevin
from ase.md.velocitydistribution import thermalize_momenta
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

HERE = Path(__file__).parent


def hot_copper() -> list:
    atoms = bulk("Cu", "fcc", a=3.61, cubic=True).repeat((3, 3, 3))
    atoms.calc = EMT()
    rng = np.random.default_rng(1)
    thermalize_momenta(atoms, temperature_K=1500, rng=rng)
    md = Langevin(atoms, 5 * units.fs, temperature_K=1500, friction=0.02, rng=rng,
                  fixcm=False)
    frames = []
    for _ in range(6):
        md.run(20)
        frame = atoms.copy()
        frame.calc = None
        frame.arrays["forces"] = atoms.get_forces()
        frames.append(frame)
    return frames


def lj_dump(path: Path) -> None:
    atoms = FaceCenteredCubic("Ar", size=(4, 4, 4), latticeconstant=1.6)
    atoms.calc = LennardJones(sigma=1.0, epsilon=1.0, rc=2.5, smooth=True)
    types = np.where(np.arange(len(atoms)) % 4 == 0, 2, 1)
    atoms.set_masses(np.ones(len(atoms)))
    rng = np.random.default_rng(2)
    thermalize_momenta(atoms, temperature_K=1.5 / units.kB, rng=rng)
    md = Langevin(atoms, 0.004, temperature_K=1.5 / units.kB, friction=0.05, rng=rng,
                  fixcm=False)
    box = np.diag(atoms.cell.array)
    with open(path, "w") as f:
        for step in range(5):
            if step:
                md.run(25)
            scaled = atoms.get_positions() / box
            image = np.floor(scaled).astype(int)
            wrapped = (scaled - image) * box
            f.write(f"ITEM: TIMESTEP\n{step * 25}\nITEM: NUMBER OF ATOMS\n{len(atoms)}\n"
                    "ITEM: BOX BOUNDS pp pp pp\n"
                    + "".join(f"0 {length:.10g}\n" for length in box)
                    + "ITEM: ATOMS id type x y z ix iy iz\n")
            rows = np.column_stack([np.arange(1, len(atoms) + 1), types, wrapped, image])
            np.savetxt(f, rows, fmt=["%d", "%d", "%.6f", "%.6f", "%.6f", "%d", "%d", "%d"])


def polycrystal(side: float, grains: int, seed: int):
    """Nanocrystalline copper in a periodic cubic box ``side`` Å wide: ``grains`` grains of
    ASE's fcc copper (``bulk("Cu", cubic=True)``: a = 3.61 Å), each in a random orientation,
    filling the periodic Voronoi cells of seeds at random places (kept apart by 0.6 of their
    mean spacing: no grain much smaller than the rest). Of two atoms of neighbouring grains
    nearer than 0.75 of the crystal's nearest-neighbour distance one is left out, as LAMMPS'
    ``delete_atoms overlap`` does; the box is as built, not relaxed.

    Returns ``(positions, seeds)``: ``(N, 3)`` and ``(grains, 3)`` float64 in Å, in the box
    ``[-side/2, side/2)^3``."""
    rng = np.random.default_rng(seed)
    unit = bulk("Cu", cubic=True)
    a = unit.cell.lengths()[0]
    seeds = np.zeros((0, 3))
    while len(seeds) < grains:  # darts, one a grain
        dart = rng.uniform(0, side, 3)
        apart = np.abs(seeds - dart)
        apart = np.minimum(apart, side - apart)
        if (np.einsum("ij,ij->i", apart, apart) > (0.6 * side / grains ** (1 / 3)) ** 2).all():
            seeds = np.vstack([seeds, dart])
    orientations = Rotation.random(grains, random_state=rng).as_matrix()
    images = _periodic_images(seeds, side)
    tree = cKDTree(images)
    # each grain's reach: its cell's farthest point from its seed, found on a grid of 48^3
    step = side / 48
    grid = (np.indices((48, 48, 48)).reshape(3, -1).T + 0.5) * step
    distance, owner = tree.query(grid)
    reach = np.zeros(grains)
    np.maximum.at(reach, owner % grains, distance)
    reach += step * 3 ** 0.5 + a
    parts = []
    for g in range(grains):  # a ball of the turned crystal about the seed, less the others' cells
        n = int(np.ceil(reach[g] / a))
        cells = np.indices((2 * n,) * 3).reshape(3, -1).T - n
        local = ((cells[:, None] + unit.get_scaled_positions()) * a).reshape(-1, 3)
        local = local[np.einsum("ij,ij->i", local, local) <= reach[g] ** 2]
        points = local @ orientations[g].T + seeds[g]
        parts.append(points[tree.query(points)[1] == g])  # image 0 of seed g: index g
    positions = np.concatenate(parts) % side
    positions[positions >= side] = 0.0  # (x % side rounds to side for x just below 0)
    nearest = a / 2 ** 0.5
    pairs = cKDTree(positions, boxsize=side).query_pairs(0.75 * nearest, output_type="ndarray")
    keep = np.ones(len(positions), bool)
    keep[pairs.max(axis=1)] = False
    return positions[keep] - side / 2, seeds - side / 2


def _periodic_images(points: np.ndarray, side: float) -> np.ndarray:
    """``points`` ``(G, 3)`` and their 26 images in the neighbouring boxes, ``(27 G, 3)``,
    the points themselves first."""
    shifts = np.stack(np.meshgrid(*[[0, -1, 1]] * 3, indexing="ij"), -1).reshape(-1, 1, 3)
    return (points + shifts * side).reshape(-1, 3)


def boundary_distance(positions: np.ndarray, seeds: np.ndarray, side: float) -> np.ndarray:
    """Each atom's distance in Å to its grain's boundary (the nearest face of its seed's
    Voronoi cell: of the planes halfway to the other seeds, the nearest), ``(N,)``: to check
    that the centrosymmetry is high at the boundaries and nothing inside the grains."""
    images = _periodic_images(seeds, side)
    distance, which = cKDTree(images).query(positions, k=min(len(images), 16))
    gap = np.linalg.norm(images[which[:, 1:]] - images[which[:, :1]], axis=2)
    return ((distance[:, 1:] ** 2 - distance[:, :1] ** 2) / (2 * gap)).min(axis=1)


def centrosymmetry(positions: np.ndarray, side: float) -> np.ndarray:
    """Each atom's centrosymmetry parameter (Kelchner, Plimpton and Hamilton 1998) over its
    12 nearest neighbours, in Å², by OVITO's CentroSymmetryModifier, in the periodic box
    ``[-side/2, side/2)^3``: 0 in a perfect fcc crystal, high where the neighbours are not
    in opposite pairs (grain boundaries, surfaces). ``(N,)``."""
    from ovito.data import DataCollection
    from ovito.modifiers import CentroSymmetryModifier

    data = DataCollection()
    data.create_cell(np.column_stack([np.eye(3) * side, np.full(3, -side / 2)]),
                     pbc=(True, True, True))
    data.create_particles(count=len(positions)).create_property("Position", data=positions)
    data.apply(CentroSymmetryModifier(num_neighbors=12))
    return np.array(data.particles["Centrosymmetry"], np.float64)


def nanocrystal_dump(path: Path, side: float, grains: int, seed: int) -> tuple:
    """Write a :func:`polycrystal` copper box as one timestep of a LAMMPS dump (``metal``
    units, columns ``id type x y z centrosymmetry``, as ``compute centro/atom fcc`` with
    ``dump_modify colname`` would write it), positions to 0.001 Å. Returns ``(positions,
    seeds, values)``: the centrosymmetry of the positions as written, so that OVITO reading
    the file finds the same values (at a boundary the 12th and 13th nearest neighbours can
    be all but tied, and the rounding can swap them)."""
    positions, seeds = polycrystal(side, grains, seed)
    positions = np.round(positions, 3)
    values = centrosymmetry(positions, side)
    half = side / 2
    with open(path, "w") as f:
        f.write(f"ITEM: UNITS\nmetal\nITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{len(positions)}\n"
                "ITEM: BOX BOUNDS pp pp pp\n" + f"{-half:.10g} {half:.10g}\n" * 3
                + "ITEM: ATOMS id type x y z centrosymmetry\n")
        rows = np.column_stack([np.arange(1, len(positions) + 1), np.ones(len(positions)),
                                positions, values])
        np.savetxt(f, rows, fmt=["%d", "%d", "%.3f", "%.3f", "%.3f", "%.3f"])
    return positions, seeds, values


#: the catalogue's nanocrystal (scenes/box-slab.toml): a few thousand atoms of 4 grains
NANOCRYSTAL = {"side": 34.7, "grains": 4, "seed": 30}


def main() -> None:
    write(HERE / "cu_hot.extxyz", hot_copper(), format="extxyz")
    lj_dump(HERE / "lj.dump")
    write(HERE / "cristobalite.POSCAR", read(HERE / "cristobalite.cif"), format="vasp",
          direct=True, sort=True)
    nanocrystal_dump(HERE / "nanocrystal.dump", **NANOCRYSTAL)


if __name__ == "__main__":
    main()
