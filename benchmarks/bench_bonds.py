"""Bonds by distance at a hundred thousand atoms: ASE's ``neighbor_list`` against holorender's
k-d tree (:func:`holorender.sources.atoms.bonds.distance_bonds`), the same rule
(``natural_cutoffs``' covalent radii times ``--tolerance``), and what ball-and-stick makes of
them (:func:`holorender.sources.atoms.style.to_spheres`).

The atoms: diamond-cubic silicon, 19 x 19 x 35 cubic cells (101,080 atoms), in its periodic
cell and, for the open case, the same atoms without one. ASE is run on the periodic cell only
by default: without a cell its ``neighbor_list`` puts every atom in one bin and asks for an
``(2, N, N)`` array (152 GiB here); ``--ase-open`` tries anyway.

Run from the repository root::

    python benchmarks/bench_bonds.py                  # about 15 s on 2 cores
    python benchmarks/bench_bonds.py --cells 10 10 10
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from ase.build import bulk
from ase.neighborlist import natural_cutoffs, neighbor_list

from holorender.sources.atoms import Atoms
from holorender.sources.atoms.bonds import distance_bonds
from holorender.sources.atoms.style import AtomOptions, to_spheres


def timed(call):
    started = time.perf_counter()
    out = call()
    return out, time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cells", type=int, nargs=3, default=(19, 19, 35), metavar="N")
    parser.add_argument("--tolerance", type=float, default=1.2)
    parser.add_argument("--ase-open", action="store_true",
                        help="also run ASE without a cell (needs O(N^2) memory)")
    args = parser.parse_args()
    crystal = bulk("Si", "diamond", a=5.43, cubic=True).repeat(tuple(args.cells))
    radii = np.asarray(natural_cutoffs(crystal, mult=1.0))
    cell, pbc = np.array(crystal.cell), crystal.pbc.copy()
    print(f"{len(crystal):,} silicon atoms, tolerance {args.tolerance:g}")

    (i, _), seconds = timed(lambda: neighbor_list(
        "ij", crystal, natural_cutoffs(crystal, mult=args.tolerance)))
    print(f"  ASE neighbor_list, periodic: {len(i) // 2:,} bonds in {seconds:.2f} s")
    (pairs, _), seconds = timed(lambda: distance_bonds(
        crystal.positions, radii, args.tolerance, cell, np.zeros(3), pbc))
    print(f"  holorender k-d tree, periodic: {len(pairs):,} bonds in {seconds:.2f} s")
    (pairs, _), seconds = timed(lambda: distance_bonds(crystal.positions, radii,
                                                       args.tolerance))
    print(f"  holorender k-d tree, no cell: {len(pairs):,} bonds in {seconds:.2f} s")
    if args.ase_open:
        open_crystal = crystal.copy()
        open_crystal.pbc, open_crystal.cell = False, np.zeros((3, 3))
        (i, _), seconds = timed(lambda: neighbor_list(
            "ij", open_crystal, natural_cutoffs(open_crystal, mult=args.tolerance)))
        print(f"  ASE neighbor_list, no cell: {len(i) // 2:,} bonds in {seconds:.2f} s")

    atoms = Atoms(crystal.positions, np.array(crystal.get_chemical_symbols()), cell=cell,
                  pbc=pbc, source="silicon")
    for style in ("spacefill", "ball-and-stick"):
        (spheres, _), seconds = timed(lambda: to_spheres(
            atoms, AtomOptions(atom_style=style, bond_tolerance=args.tolerance)))
        print(f"  {style}: {len(spheres):,} spheres in {seconds:.2f} s")


if __name__ == "__main__":
    main()
