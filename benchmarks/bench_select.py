"""Selections and slices at a million atoms: holorender's expressions
(:func:`holorender.sources.atoms.selection.chosen`, :func:`~holorender.sources.atoms.
selection.sliced`) against the plain NumPy mask of the same condition, measured in the same
run, and OVITO's Expression selection on the same atoms where ``ovito`` imports.

The atoms: a LAMMPS-like frame of ``--atoms`` particles of two types in a 40 x 40 x 40 box
(types as the dump reader gives them, one-character text), with a ``c_pe`` column, and a
solvated protein's labels (residue names, atom names, chains, residue numbers: 3 % protein,
the rest water) for the words. Times are CPU seconds (``time.process_time``, the best of
``--repeat``), not disturbed by other users of the machine as wall-clock time is.

Run from the repository root::

    python benchmarks/bench_select.py                # about 20 s on 2 cores
    python benchmarks/bench_select.py --atoms 100000 --no-ovito
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from holorender.sources.atoms import Atoms
from holorender.sources.atoms.expression import parse
from holorender.sources.atoms.selection import chosen, sliced


def best(call, repeat: int) -> tuple[object, float]:
    """``(result, seconds)``: the least CPU time of ``repeat`` calls."""
    seconds = []
    for _ in range(repeat):
        started = time.process_time()
        out = call()
        seconds.append(time.process_time() - started)
    return out, min(seconds)


def frame(count: int, seed: int = 0) -> Atoms:
    rng = np.random.default_rng(seed)
    positions = rng.random((count, 3)) * 40.0
    types = rng.integers(1, 3, count).astype(str).astype("<U1")
    # a solvated protein's labels: residues of 10 atoms for 3 % of the atoms, waters after
    protein = count * 3 // 100 // 10 * 10
    waters = (count - protein) // 3
    rest = count - protein - 3 * waters
    residue = np.concatenate([np.repeat(np.array(["ALA", "GLY", "LYS", "SER"])[
        np.arange(protein // 10) % 4], 10), np.full(3 * waters + rest, "HOH")])
    atom_name = np.concatenate([np.tile(np.array(["N", "CA", "C", "O", "CB", "H", "HA",
                                                  "HB1", "HB2", "HB3"]), protein // 10),
                                np.tile(np.array(["OW", "HW1", "HW2"]), waters),
                                np.full(rest, "OW")])
    number = np.concatenate([np.repeat(np.arange(protein // 10), 10),
                             np.repeat(np.arange(waters), 3), np.arange(rest) + waters]
                            ).astype(np.float64)
    return Atoms(positions, types=types, ids=np.arange(1, count + 1),
                 properties={"c_pe": rng.normal(-3.0, 0.5, count), "residue_number": number},
                 labels={"residue": residue, "atom_name": atom_name,
                         "chain": np.full(count, "A")}, source="bench")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--atoms", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-ovito", action="store_true", help="skip OVITO's timing")
    args = parser.parse_args()
    atoms = frame(args.atoms)
    p, t, pe = atoms.positions, atoms.types, atoms.properties["c_pe"]
    residue, names = atoms.labels["residue"], atoms.labels["atom_name"]
    print(f"{len(atoms):,} atoms; CPU seconds, best of {args.repeat}")
    print(f"  {'selection':52s} {'holorender':>10s} {'NumPy':>8s}  selected")
    cases = [
        ("Position.Z > 10 && ParticleType == 2", lambda: (p[:, 2] > 10) & (t == "2")),
        ("z > 10 and type 2 and c_pe < -3", lambda: (p[:, 2] > 10) & (t == "2") & (pe < -3)),
        ("sqrt((x - 20)^2 + (y - 20)^2) < 10",
         lambda: np.sqrt((p[:, 0] - 20) ** 2 + (p[:, 1] - 20) ** 2) < 10),
        ("resname HOH WAT and not name OW", lambda: np.isin(residue, ["HOH", "WAT"])
         & (names != "OW")),
        # (the NumPy masks of the words: what they come to on these atoms' names)
        ("protein and not backbone", lambda: np.isin(residue, ["ALA", "GLY", "LYS", "SER"])
         & ~np.isin(names, ["N", "CA", "C", "O"])),
        ("water", lambda: residue == "HOH"),
    ]
    for text, plain in cases:
        parse.cache_clear()  # the parse is timed too
        mask, ours = best(lambda: chosen(atoms, text), args.repeat)
        expected, numpy_seconds = best(plain, args.repeat)
        assert np.array_equal(mask, expected), text
        print(f"  {text:52s} {ours:10.3f} {numpy_seconds:8.3f}  {int(mask.sum()):,}")
    normal = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    slab = ((1.0, 1.0, 0.0, 28.0, 4.0, False),)
    mask, ours = best(lambda: sliced(p, slab), args.repeat)
    expected, numpy_seconds = best(lambda: np.abs(p @ normal - 28.0) <= 2.0, args.repeat)
    assert np.array_equal(mask, expected)
    print(f"  {'slice 1,1,0,28,4 (a slab 4 wide)':52s} {ours:10.3f} {numpy_seconds:8.3f}"
          f"  {int(mask.sum()):,}")
    if not args.no_ovito:
        ovito_timing(atoms, "Position.Z > 10 && ParticleType == 2", args.repeat)


def ovito_timing(atoms: Atoms, expression: str, repeat: int) -> None:
    """OVITO's Expression selection of ``expression`` on the same atoms (the pipeline's
    evaluation alone: its input is cached)."""
    try:
        from ovito.data import DataCollection
        from ovito.modifiers import ExpressionSelectionModifier
        from ovito.pipeline import Pipeline, StaticSource
    except ImportError:
        print("  (ovito does not import here: its timing is skipped)")
        return
    data = DataCollection()
    data.create_cell(np.diag([40.0, 40.0, 40.0]), pbc=(True, True, True))
    particles = data.create_particles(count=len(atoms))
    particles.create_property("Position", data=atoms.positions)
    kinds = particles.create_property("Particle Type", data=atoms.types.astype(np.int32))
    for number in (1, 2):
        kinds.add_type_id(number, particles)
    pipeline = Pipeline(source=StaticSource(data=data))
    modifier = ExpressionSelectionModifier(expression=expression)
    pipeline.modifiers.append(modifier)
    seconds = []
    for i in range(repeat):
        modifier.expression = expression + " " * (i + 1)  # a change: evaluated afresh
        started = time.process_time()
        out = pipeline.compute()
        seconds.append(time.process_time() - started)
    count = int(np.count_nonzero(out.particles.selection))
    print(f"  OVITO {ExpressionSelectionModifier.__name__} of {expression!r}: "
          f"{min(seconds):.3f} s CPU (its threads' time too), {count:,} selected")


if __name__ == "__main__":
    main()
