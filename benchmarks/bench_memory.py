"""Sources held in memory into spheres, at a million atoms: an ``ase.Atoms``, an OVITO
``DataCollection`` (a pipeline's, with a Color coding modifier's colors), an MDAnalysis
``Universe`` and NumPy arrays, beside the baseline of holorender's own ``Atoms`` made from
the same arrays (what every source becomes: the difference is the conversion).

The atoms: an FCC copper crystal of 63 x 63 x 63 cubic cells (1,000,188 atoms, the cell
drawn where the source has one). For each source, in turns (interleaved, so that a shared
machine's load falls on all alike), the best of ``--repeats`` of

* ``convert``: ``memory_source(obj).frames()[0]``, the object read into ``Atoms``;
* ``spheres``: ``hr.load_spheres(obj)``, the whole way to a SphereSet (convert included);

as CPU time of this process (``time.process_time``: threads' time adds up) and wall-clock
time. Run from the repository root::

    python benchmarks/bench_memory.py              # ASE, NumPy, and OVITO / MDAnalysis
    python benchmarks/bench_memory.py --cells 30   # 108,000 atoms
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import holorender as hr  # noqa: E402
from holorender.formats.memory import memory_source  # noqa: E402
from holorender.sources.atoms import Atoms  # noqa: E402


def sources(cells: int) -> dict:
    """The million atoms as each library holds them."""
    import ase.build

    crystal = ase.build.bulk("Cu", "fcc", a=3.61, cubic=True).repeat((cells,) * 3)
    n = len(crystal)
    found = {"holorender Atoms (baseline)": Atoms(
        crystal.positions.copy(), np.full(n, "Cu"), cell=crystal.cell.array.copy(),
        pbc=np.ones(3, bool)), "ase.Atoms": crystal,
        "NumPy arrays": {"positions": crystal.positions, "element": np.full(n, "Cu"),
                         "cell": crystal.cell.array}}
    try:
        from ovito.io.ase import ase_to_ovito
        from ovito.modifiers import ColorCodingModifier
        from ovito.pipeline import Pipeline, StaticSource

        pipeline = Pipeline(source=StaticSource(data=ase_to_ovito(crystal)))
        pipeline.modifiers.append(ColorCodingModifier(property="Position.X"))
        found["OVITO DataCollection"] = pipeline.compute()
    except ImportError:
        print("(no ovito: pip install ovito)")
    try:
        import MDAnalysis as mda

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            u = mda.Universe.empty(n, n_residues=n, atom_resindex=np.arange(n),
                                   trajectory=True)
            for attr, values in (("names", np.full(n, "CU")), ("elements", np.full(n, "Cu")),
                                 ("resnames", np.full(n, "CU"))):
                u.add_TopologyAttr(attr, values)
            u.atoms.positions = crystal.positions
            u.dimensions = [*crystal.cell.lengths(), 90, 90, 90]
        found["MDAnalysis Universe"] = u
    except ImportError:
        print("(no MDAnalysis: pip install 'holorender[md]')")
    return found


def timed(call) -> tuple[float, float, object]:
    cpu, wall = time.process_time(), time.perf_counter()
    out = call()
    return time.process_time() - cpu, time.perf_counter() - wall, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=63, help="cubic cells along each axis")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    objects = sources(args.cells)
    best = {name: [np.inf] * 4 for name in objects}
    counts = {}
    for _ in range(args.repeats):
        for name, obj in objects.items():  # interleaved
            a = timed(lambda: memory_source(obj).frames()[0])
            b = timed(lambda: hr.load_spheres(obj))
            counts[name] = (len(a[2]), len(b[2]))
            best[name] = [min(x, y) for x, y in zip(best[name], (*a[:2], *b[:2]))]
    print(f"{'source':30s} {'atoms':>10s} {'spheres':>10s}   convert cpu / wall   "
          "to spheres cpu / wall (s)")
    for name, (cc, cw, sc, sw) in best.items():
        atoms, spheres = counts[name]
        print(f"{name:30s} {atoms:10,d} {spheres:10,d}   {cc:6.3f} / {cw:6.3f}       "
              f"{sc:6.3f} / {sw:6.3f}")


if __name__ == "__main__":
    main()
