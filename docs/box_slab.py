"""The manual's figure of a slab through a million atoms: ``python docs/box_slab.py`` writes
``docs/box-slab.png``.

A nanocrystalline copper box of a million atoms in 16 grains, built by the generator of the
catalogue's small one (``scenes/make_atom_files.py``: random orientations in periodic
Voronoi cells, each atom's centrosymmetry by OVITO's CentroSymmetryModifier) as a LAMMPS
dump in a scratch folder, rendered by ``scenes/box-slab.toml`` -- the catalogue scene,
copied beside it, its settings as they are. It prints what the figure's caption says: the
atoms, the slab's, and the centrosymmetry inside the grains and at their boundaries. Needs
OVITO (pip's ``ovito``, in the test extra); about 1.5 GB.
"""

import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import holorender as hr

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scenes"))
from make_atom_files import boundary_distance, nanocrystal_dump

#: a million atoms: 16 grains, 11 nm across on average (a ball of their mean volume)
BOX = {"side": 229.6, "grains": 16, "seed": 30}


def main() -> None:
    with tempfile.TemporaryDirectory() as scratch:
        started = time.process_time()
        positions, seeds, values = nanocrystal_dump(Path(scratch) / "nanocrystal.dump", **BOX)
        built = time.process_time() - started
        depth = boundary_distance(positions, seeds, BOX["side"])
        print(f"{len(positions):,} atoms, built, analysed and written in {built:.1f} s of CPU")
        for name, where in (("inside the grains (>= 5 A from a boundary)", depth >= 5),
                            ("at the boundaries (< 1 A from one)", depth < 1)):
            low, middle, high = np.percentile(values[where], [1, 50, 99])
            print(f"centrosymmetry {name}: {where.sum():,} atoms, median {middle:.2f} A^2 "
                  f"(1-99 %: {low:.2f}-{high:.2f})")
        scene = Path(scratch) / "box-slab.toml"
        shutil.copy(ROOT / "scenes" / "box-slab.toml", scene)
        slab = len(hr.load_scene(scene).spheres().radii)
        started = time.perf_counter()
        hr.render(scene, progress=False, aovs=False).save(ROOT / "docs" / "box-slab.png")
    print(f"docs/box-slab.png: the slab's {slab:,} atoms, rendered in "
          f"{time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
