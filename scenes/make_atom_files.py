"""Regenerate the simulated and converted atom files in this folder (see CREDITS.md):
``python scenes/make_atom_files.py``. Needs ASE only; every run writes the same files.

* ``cu_hot.extxyz`` -- 6 frames of a periodic block of 108 copper atoms heated in ASE's
  molecular dynamics (EMT potential, Langevin at 1,500 K), with ``Lattice``, ``pbc`` and
  ``Properties`` columns (species, positions, momenta, forces);
* ``lj.dump`` -- a LAMMPS text dump of 5 timesteps of a Lennard-Jones liquid of 256 atoms of
  two types (ASE's molecular dynamics, reduced units), columns ``id type x y z ix iy iz``;
* ``cristobalite.POSCAR`` -- the cristobalite of ``cristobalite.cif`` (COD 9017338), its
  space group applied by ASE, written by ASE as a VASP 5 POSCAR.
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


def main() -> None:
    write(HERE / "cu_hot.extxyz", hot_copper(), format="extxyz")
    lj_dump(HERE / "lj.dump")
    write(HERE / "cristobalite.POSCAR", read(HERE / "cristobalite.cif"), format="vasp",
          direct=True, sort=True)


if __name__ == "__main__":
    main()
