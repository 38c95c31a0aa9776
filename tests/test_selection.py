"""Selections by expression and slices by planes: the grammar (precedence, in, arithmetic,
text against numbers, VMD's and OVITO's spellings), its one-line errors, the field's words on
real protein files, selections on every reader's atoms, slices and slabs as OVITO's Slice
(counts on a lattice, several slices, a film's frames), the bonds of atoms left out, scene
files, [[materials]] groups and the command line's exit status."""

from __future__ import annotations

import gzip
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import holorender as hr
from holorender import formats
from holorender.cli import main
from holorender.errors import InputError
from holorender.formats.md import read_trajectory
from holorender.sources.atoms import AtomFrames, Atoms
from holorender.sources.atoms.expression import ExpressionSyntaxError, parse
from holorender.sources.atoms.selection import Selection, Slices, chosen, kept, sliced
from holorender.sources.atoms.style import AtomOptions, spheres_and_bonds, to_spheres
from holorender.sources.material_groups import MaterialGroup, apply_groups

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"


def toy() -> Atoms:
    """Six atoms with every kind of name: numbers, text, types written as numbers."""
    return Atoms(np.column_stack([np.arange(6.0), np.zeros(6), np.arange(6.0) * 2]),
                 np.array(["O", "C", "H", "Fe", "N", "C"]), types=np.array(list("121212")),
                 ids=np.arange(10, 16), properties={"b_factor": np.array([5., 10, 15, 20,
                                                                          25, 30])},
                 labels={"residue": np.array(["HOH", "ALA", "HOH", "GLY", "SOL", "ALA"]),
                         "chain": np.array(list("AABBxx")),
                         "atom_name": np.array(["O", "CA", "H1", "FE", "N", "CB"])},
                 source="toy")


def picked(expression: str, atoms: Atoms | None = None) -> list[int]:
    return np.flatnonzero(chosen(atoms or toy(), expression)).tolist()


# --------------------------------------------------------------------------- the grammar
@pytest.mark.parametrize("expression, rows", [
    # precedence: not over and over or; arithmetic as in algebra; ^ binds right
    ("x < 1 or x > 3 and type == 2", [0, 5]),
    ("(x < 1 or x > 3) and type == 2", [5]),
    ("not x > 3 and type == 2", [1, 3]),
    ("not (x > 3 and type == 2)", [0, 1, 2, 3, 4]),
    ("x + 2 * 3 == 9", [3]), ("(x + 2) * 3 == 9", [1]), ("2 ^ 3 ^ 2 == 512", list(range(6))),
    ("-2 ^ 2 == -4", list(range(6))), ("x % 2 == 1", [1, 3, 5]), ("z / x == 2", [1, 2, 3, 4, 5]),
    ("0 < x < 3", [1, 2]), ("abs(x - 3) <= 1", [2, 3, 4]), ("max(x, 4) == 4", [0, 1, 2, 3, 4]),
    ("sqrt(x^2 + z^2) > 10", [5]),
    # in, not in, VMD's keyword form and ranges
    ("resname in (HOH, SOL)", [0, 2, 4]), ("resname not in ('HOH', \"SOL\")", [1, 3, 5]),
    ("resname HOH SOL", [0, 2, 4]), ("name CA CB", [1, 5]),
    ("id 11 to 12", [1, 2]), ("id 10:11 15", [0, 1, 5]), ("b_factor in (10, 30)", [1, 5]),
    # text and numbers: a type written "2" is == 2 (LAMMPS), and < compares it as a number
    ("type == 2", [1, 3, 5]), ("type == '2'", [1, 3, 5]), ("type 2", [1, 3, 5]),
    ("type > 1", [1, 3, 5]), ("type in (1)", [0, 2, 4]),
    ("resname == HOH", [0, 2]), ("resname != ALA", [0, 2, 3, 4]),
    ('chain == "x"', [4, 5]), ("chain x", [4, 5]),  # x quoted, or a keyword's value: text
    # elements match in any case; words; OVITO's and VMD's spellings
    ("element FE", [3]), ("element == 'fe' or elem c", [1, 3, 5]), ("water", [0, 2, 4]),
    ("hydrogen || element == N", [2, 4]), ("!water && Position.Z > 3", [3, 5]),
    ("ParticleType == 1 && ParticleIdentifier >= 12", [2, 4]), ("beta > 20", [4, 5]),
    ("all and not none", list(range(6))), ("NOT water AND x > 2 OR x == 0", [0, 3, 5]),
])
def test_the_grammar_evaluates_on_the_atoms_arrays(expression, rows):
    assert picked(expression) == rows


@pytest.mark.parametrize("expression, message", [
    ("x > > 3", "column 5 of 'x > > 3': expected a number, a name or '(', found '>'"),
    ("x >", "column 4 of 'x >': expected a number, a name or '(', found the end"),
    ("(x > 3", "column 7 of '(x > 3': expected ')' to close (, found the end"),
    ("x > 3)", "column 6 of 'x > 3)': expected and, or or the end, found ')'"),
    ("x $ 3", "column 3 of 'x $ 3': unexpected character '$'"),
    ("x in 3", "column 6 of 'x in 3': expected '(' after in, found '3'"),
    ("resid 1 to A", "column 7 of 'resid 1 to A': a range (10 to 20) is of two numbers"),
    ("x == 1HB", "column 6 of 'x == 1HB': '1HB' is not a number or a name (quote it: \"1HB\")"),
    ("cbrt(x) > 1", "column 1 of 'cbrt(x) > 1': unknown function 'cbrt' (known: abs, sqrt, "
                    "exp, log, log10, sin, cos, tan, floor, ceil, min, max)"),
])
def test_a_syntax_error_is_one_line_naming_its_column(expression, message):
    with pytest.raises(ExpressionSyntaxError) as caught:
        parse(expression)
    assert str(caught.value) == message


@pytest.mark.parametrize("expression, message", [
    ("resnam HOH", "toy: select: unknown name 'resnam' in 'resnam HOH' (did you mean resname?); "
                   "it has: element, type, id, index, x, y, z, b_factor, residue, chain, "
                   "atom_name; and the words all, none, hydrogen, water, protein, nucleic, "
                   "backbone, ion, ligand"),
    ("resid 1 to 3", "toy: select: unknown name 'resid' in 'resid 1 to 3' (resid: "
                     "residue_number, which it lacks); it has: element, type, id, index, x, y, "
                     "z, b_factor, residue, chain, atom_name; and the words all, none, "
                     "hydrogen, water, protein, nucleic, backbone, ion, ligand"),
    ("x + 1", "toy: select: 'x + 1' is a number, not a condition (compare it: x + 1 > 0) in "
              "'x + 1'"),
    ("resname", "toy: select: 'resname' is text, not a condition (compare it: resname == "
                "\"...\") in 'resname'"),
    ("resname + 1 > 2", "toy: select: 'resname' is text: arithmetic and functions need numbers "
                        "in 'resname + 1 > 2'"),
    ("resname > ALA", "toy: select: 'resname' and 'ALA' are text: text is compared with ==, != "
                      "and in in 'resname > ALA'"),
    ("chain > 1", "toy: select: 'chain' is text that is not all numbers: compare it with == or "
                  "in in 'chain > 1'"),
    ("water == 1", "toy: select: 'water' is a condition; it cannot be compared (combine "
                   "conditions with and, or, not) in 'water == 1'"),
    ("x in (y)", "toy: select: 'y': in (...) takes numbers and text, not the atoms' values in "
                 "'x in (y)'"),
])
def test_an_expression_that_cannot_be_evaluated_is_one_line_naming_the_source(expression,
                                                                              message):
    with pytest.raises(InputError) as caught:
        chosen(toy(), expression)
    assert str(caught.value) == message


def test_a_long_list_of_alternatives_is_evaluated_and_deep_nesting_is_one_line():
    """A selection made by a program (2,000 ids joined by or) is no recursion; a nesting
    deeper than Python's stack is one line, from the check of the value and from
    evaluating it."""
    assert picked(" or ".join(f"id == {10 + k % 6}" for k in range(2000))) == list(range(6))
    assert picked(" and ".join(["x > 1"] * 2000)) == [2, 3, 4, 5]
    for text in ("(" * 400 + "x > 1" + ")" * 400, "not " * 1000 + "x > 1"):
        with pytest.raises(hr.InputError) as caught:
            AtomOptions.check({"select": text})
        assert str(caught.value).endswith("': nested too deeply")
    with pytest.raises(InputError) as caught:
        chosen(toy(), "1 + " * 2000 + "x > 1")
    assert str(caught.value).startswith("toy: select: it is nested too deeply in '1 + 1 + ")


def test_a_parenthesized_part_is_named_with_its_parentheses():
    with pytest.raises(InputError) as caught:
        chosen(toy(), "(x > 1) in (1, 2)")
    assert "'(x > 1) in (1, 2)': (x > 1) is a condition" in str(caught.value)
    with pytest.raises(InputError) as caught:
        chosen(toy(), "(x + resname) * 2 > 1")
    assert "'resname' is text: arithmetic" in str(caught.value)
    assert parse("(x + 1) * 2 > 1").items[1][0].start == 0


def test_python_is_never_evaluated():
    """A scene file is not code: Python's syntax is only the grammar's, names only the
    atoms'."""
    for text in ("__import__('os').system('true')", "x.__class__ == 1", "[x for x in y]"):
        with pytest.raises((ExpressionSyntaxError, InputError)):
            chosen(toy(), text)


# --------------------------------------------------------------------------- the checks
def test_names_stay_names_and_expressions_are_checked_where_given():
    check = Selection()
    assert check("H,O") == ("H", "O") and check(["water", 2]) == ("water", "2")
    assert check(2) == ("2",) and check("water") == ("water",)
    assert check("  resname HOH  ") == "resname HOH"
    with pytest.raises(InputError, match=r"^select: column 5 of 'x > > 3': expected"):
        AtomOptions(select="x > > 3")
    with pytest.raises(InputError, match=r"^hide: a list holds names \(H, water\); write an "
                                         r"expression as one string"):
        AtomOptions(hide=["x > 3"])


def test_slices_are_read_from_text_lists_and_tables():
    check = Slices()
    assert check("0,0,1,10") == ((0.0, 0.0, 1.0, 10.0, 0.0, False),)
    assert check("0 0 2 10 4 invert") == ((0.0, 0.0, 2.0, 10.0, 4.0, True),)
    assert check("1,0,0,0; 0,1,0,5,2") == ((1.0, 0.0, 0.0, 0.0, 0.0, False),
                                            (0.0, 1.0, 0.0, 5.0, 2.0, False))
    assert check([0, 0, 1, 10, 4, True]) == ((0.0, 0.0, 1.0, 10.0, 4.0, True),)
    assert check([[0, 0, 1, 10], {"normal": [1, 0, 0], "distance": 2, "width": 1,
                                  "invert": True}]) == ((0.0, 0.0, 1.0, 10.0, 0.0, False),
                                                        (1.0, 0.0, 0.0, 2.0, 1.0, True))
    assert check(check("0,0,1,10;1,0,0,3")) == check("0,0,1,10;1,0,0,3")  # as given back
    for bad in ("0,0,0,3", "0,0,1", "0,0,1,2,-1", "0,0,1,2,3,4", "a,b,c,d",
                {"normal": [0, 0, 1], "depth": 2}):
        with pytest.raises(InputError, match=r"^slice: must be NX,NY,NZ,DISTANCE"):
            AtomOptions(slice=bad)


# --------------------------------------------------------------------------- the words
def test_the_words_on_a_protein_with_its_ligand_and_waters():
    """PDB 5S8R's own count of its atoms (REMARK 3: 990 protein, 20 heterogen, 193 solvent)."""
    atoms = formats.read(SCENES / "5s8r.pdb.gz")[1][0]
    with gzip.open(SCENES / "5s8r.pdb.gz", "rt") as f:
        remark = {m[1]: int(m[2]) for m in map(re.compile(
            r"REMARK   3   (PROTEIN ATOMS|HETEROGEN ATOMS|SOLVENT ATOMS) +: (\d+)").match, f)
            if m}
    count = {word: int(chosen(atoms, word).sum()) for word in
             ("protein", "ligand", "water", "ion", "nucleic", "hydrogen", "backbone")}
    assert remark == {"PROTEIN ATOMS": 990, "HETEROGEN ATOMS": 20, "SOLVENT ATOMS": 193}
    assert (count["protein"], count["ligand"], count["water"]) == (990, 20, 193)
    assert count["ion"] == count["nucleic"] == count["hydrogen"] == 0
    assert set(atoms.labels["residue"][chosen(atoms, "ligand")]) == {"Y0A"}
    backbone = chosen(atoms, "backbone")
    assert set(atoms.labels["atom_name"][backbone]) <= {"N", "CA", "C", "O", "OXT"}
    residues = {(c, n) for c, n in zip(atoms.labels["chain"][chosen(atoms, "protein")],
                                       atoms.properties["residue_number"][
                                           chosen(atoms, "protein")])}
    assert count["backbone"] == 4 * len(residues) + int((atoms.labels["atom_name"] ==
                                                         "OXT").sum())
    assert np.array_equal(chosen(atoms, "protein or ligand"), ~chosen(atoms, "water"))


def test_ions_ligands_and_water_of_other_entries():
    bpti = formats.read(SCENES / "5pti.cif.gz")[1][0]   # PO4, an unknown atom UNX, D2O
    assert set(bpti.labels["residue"][chosen(bpti, "ligand")]) == {"PO4"}
    assert set(bpti.labels["residue"][chosen(bpti, "ion")]) == {"UNX"}
    assert set(bpti.labels["residue"][chosen(bpti, "water")]) == {"DOD"}
    protease = formats.read(SCENES / "4e43.pdb.gz")[1][0]  # crystallization's additives
    assert set(protease.labels["residue"][chosen(protease, "ligand")]) == \
        {"ACT", "BME", "DMS", "GOL"}
    # an MD force field's names, which the PDB's table does not have: by their atoms
    md = Atoms(np.zeros((7, 3)), np.array(["N", "C", "C", "O", "Na", "C", "O"]),
               labels={"residue": np.array(["HSD"] * 4 + ["SOD", "LIG", "LIG"]),
                       "atom_name": np.array(["N", "CA", "C", "O", "SOD", "C1", "O1"])},
               properties={"residue_number": np.array([1., 1, 1, 1, 2, 3, 3])}, source="md")
    assert picked("protein", md) == [0, 1, 2, 3] and picked("backbone", md) == [0, 1, 2, 3]
    assert picked("ion", md) == [4] and picked("ligand", md) == [5, 6]
    # a source without residues has none of them
    dump = formats.read(SCENES / "lj.dump")[1][0]
    assert not chosen(dump, "protein or water or ligand").any()


# --------------------------------------------------------------------------- every reader
@pytest.mark.parametrize("source, expression, expected", [
    ("4e43.pdb.gz", "chain B and resname LEU and name CA",
     lambda a: (a.labels["chain"] == "B") & (a.labels["residue"] == "LEU")
     & (a.labels["atom_name"] == "CA")),
    ("5pti.cif.gz", "beta > 30 and occupancy < 1 or resid 1 to 3",
     lambda a: (a.properties["b_factor"] > 30) & (a.properties["occupancy"] < 1)
     | ((a.properties["residue_number"] >= 1) & (a.properties["residue_number"] <= 3))),
    ("cristobalite.cif", "element Si and z > 3", lambda a: (a.elements == "Si")
     & (a.positions[:, 2] > 3)),
    ("cristobalite.POSCAR", "element == O", lambda a: a.elements == "O"),
    ("cu_hot.extxyz", "forces_x > 0 && momenta_z < 0", lambda a: (a.properties["forces_x"] > 0)
     & (a.properties["momenta_z"] < 0)),
    ("lj.dump", "ParticleType == 2 && Position.Z > 3 and ix == 0",
     lambda a: (a.types == "2") & (a.positions[:, 2] > 3) & (a.properties["ix"] == 0)),
    ("albite_triclinic.dump", "id % 2 == 0", lambda a: a.ids % 2 == 0),
    ("example_bonds.gsd", "type A and x < 0", lambda a: (a.types == "A")
     & (a.positions[:, 0] < 0)),
])
def test_selections_on_each_readers_atoms(source, expression, expected):
    atoms = formats.read(SCENES / source)[1][0]
    mask = chosen(atoms, expression)
    assert np.array_equal(mask, expected(atoms)) and 0 < mask.sum() < len(atoms)


def test_selections_on_an_mdanalysis_topology_and_trajectory():
    atoms = read_trajectory(SCENES / "tip125_tric_C36.psf", SCENES / "tip125_tric_C36.dcd")[3]
    assert chosen(atoms, "water").all()              # its waters are TIP3
    assert np.array_equal(chosen(atoms, "name OH2 and resid < 10"),
                          (atoms.labels["atom_name"] == "OH2")
                          & (atoms.properties["residue_number"] < 10))
    assert np.array_equal(chosen(atoms, "charge < 0"), atoms.properties["charge"] < 0)


# --------------------------------------------------------------------------- slices
def lattice(n: int = 5) -> Atoms:
    """``n`` x ``n`` x ``n`` atoms 1 apart, at whole coordinates 0 .. n - 1."""
    grid = np.stack(np.meshgrid(*[np.arange(float(n))] * 3, indexing="ij"), -1).reshape(-1, 3)
    return Atoms(grid, np.full(len(grid), "Cu"), source="lattice")


@pytest.mark.parametrize("slices, count", [
    ("0,0,1,2", 75),                     # z <= 2: three layers, the plane's kept
    ("0,0,1,2,invert", 75),              # z >= 2: the plane's kept this way too, as in OVITO
    ("0,0,3,2", 75),                     # the normal is made unit length: still z <= 2
    ("0,0,-1,-2", 75),                   # -z <= -2: z >= 2
    ("0,0,1,2,2", 75),                   # a slab, |z - 2| <= 1: three layers
    ("0,0,1,2,2,invert", 50),            # and the rest
    ("0,0,1,2,1.9", 25),                 # one layer
    ("1,1,0,2.12132034,0.5", 20),        # x + y = 3 (3 / sqrt 2 along the unit normal)
    ("0,0,1,2;1,0,0,0", 15),             # both: z <= 2 and x <= 0
    ("0,0,1,1.5,1;1,0,0,2,1", 10),       # z in 1, 2 and x = 2
])
def test_slices_keep_the_atoms_ovitos_slice_keeps_on_a_lattice(slices, count):
    atoms = lattice()
    keep = sliced(atoms.positions, Slices()(slices))
    x, y, z = atoms.positions.T
    expected = {"0,0,1,2": z <= 2, "0,0,1,2,invert": z >= 2, "0,0,3,2": z <= 2,
                "0,0,-1,-2": z >= 2, "0,0,1,2,2": np.abs(z - 2) <= 1,
                "0,0,1,2,2,invert": np.abs(z - 2) > 1, "0,0,1,2,1.9": z == 2,
                "1,1,0,2.12132034,0.5": x + y == 3, "0,0,1,2;1,0,0,0": (z <= 2) & (x <= 0),
                "0,0,1,1.5,1;1,0,0,2,1": np.isin(z, [1, 2]) & (x == 2)}[slices]
    assert np.array_equal(keep, expected) and int(keep.sum()) == count
    spheres, labels = to_spheres(atoms, AtomOptions(slice=slices))
    assert len(spheres) == count  # whole atoms: one sphere each


def test_slices_match_ovitos_slice_modifier():
    ovito = pytest.importorskip("ovito", reason="OVITO's Python module (pip ovito) is not "
                                                "installed here")
    from ovito.data import DataCollection
    from ovito.modifiers import SliceModifier
    from ovito.pipeline import Pipeline, StaticSource

    rng = np.random.default_rng(1)
    positions = np.round(rng.random((400, 3)) * 10, 1)  # many atoms on the planes
    data = DataCollection()
    data.create_cell(np.diag([10.0, 10.0, 10.0]), pbc=(False, False, False))
    data.create_particles(count=len(positions)).create_property("Position", data=positions)
    for normal, distance, width, invert in [((0, 0, 1), 4.0, 0.0, False),
                                            ((0, 0, 2), 4.0, 0.0, True),
                                            ((1, 1, 0), 6.0, 2.0, False),
                                            ((1, -2, 1), 1.0, 3.0, True)]:
        pipeline = Pipeline(source=StaticSource(data=data))
        pipeline.modifiers.append(SliceModifier(normal=normal, distance=distance,
                                                slab_width=width, inverse=invert))
        left = pipeline.compute().particles.positions
        keep = sliced(positions, ((*normal, distance, width, invert),))
        assert sorted(map(tuple, left)) == sorted(map(tuple, positions[keep])), \
            (normal, distance, width, invert, ovito.version)


def test_a_slab_through_a_repeated_crystal_keeps_the_copies_in_it():
    """Selection comes after wrap and repeat: the slab is through the supercell drawn."""
    cell = np.eye(3) * 2.0
    atoms = Atoms(np.array([[0.5, 0.5, 0.5], [1.5, 1.5, 1.5]]), np.array(["Na", "Cl"]),
                  cell=cell, pbc=np.ones(3, bool), source="salt")
    spheres, labels = to_spheres(atoms, AtomOptions(repeat="3,3,3", slice="0,0,1,3,2",
                                                    cell="off"))
    # z of the copies: 0.5 1.5 2.5 3.5 4.5 5.5; |z - 3| <= 1: 2.5 and 3.5, 9 copies of each
    assert len(spheres) == 18
    assert np.allclose(np.sort(np.unique(spheres.centers[:, 2])), [2.5, 3.5])
    wrapped = Atoms(np.array([[0.5, 0.5, 2.5]]), np.array(["Na"]), cell=cell,
                    pbc=np.ones(3, bool), source="out")
    # a z = 2.5 atom of a 2-high cell is drawn at 0.5: "z < 1" means where it is drawn
    assert len(to_spheres(wrapped, AtomOptions(select="z < 1", cell="off"))[0]) == 1


def test_a_films_slice_stays_where_it_is_as_atoms_cross_it(tmp_path):
    """Atoms move up through a fixed slab 2 < z < 4; each frame shows those in it then, in
    the data's coordinates, and its bonds are its own (the atoms kept change)."""
    frames = []
    base = np.array([[0.0, 0.0, z] for z in np.arange(0.0, 6.0, 0.5)])
    for step in range(3):
        frames.append(Atoms(base + [0, 0, 0.6 * step], np.full(len(base), "C"),
                            ids=np.arange(len(base)), source=f"film[{step}]"))
    film = tmp_path / "film.extxyz"
    from ase import Atoms as AseAtoms
    from ase.io import write

    write(film, [AseAtoms(symbols=["C"] * len(f), positions=f.positions) for f in frames])
    scene = hr.load_scene(film, slice="0,0,1,3,2", atom_style="ball-and-stick")
    trajectory = scene.frames()
    bonds = None
    for step in range(3):
        spheres, bonds = scene.frame_spheres(trajectory[step], bonds=bonds)
        z = frames[step].positions[:, 2]
        inside = np.abs(z - 3) <= 1
        assert np.array_equal(bonds.kept, inside)
        atoms_z = np.sort(spheres.centers[:len(bonds.kept[bonds.kept])][:, 2])
        assert np.allclose(atoms_z, np.sort(z[inside]))
        fresh, fresh_bonds = scene.frame_spheres(trajectory[step])
        assert np.array_equal(fresh.centers, spheres.centers)  # as if found afresh
        assert np.array_equal(fresh_bonds.pairs, bonds.pairs)
    from holorender.anim.trajectory import plan_film

    plan = plan_film(scene, trajectory, range(3))
    # framed on what the frames show: the slab's atoms (z 1.6 .. 4.2), not the whole chain
    assert plan.frame_to[3] < 2.0


def test_particles_sized_by_their_spacing_keep_their_size_when_some_are_left_out():
    dump = formats.read(SCENES / "lj.dump")[1][0]      # types alone: sized by the spacing
    whole = to_spheres(dump, AtomOptions(cell="off"))[0]
    sparse = to_spheres(dump, AtomOptions(select="id % 10 == 0", cell="off"))[0]
    assert len(sparse) < len(whole) / 5 and np.allclose(sparse.radii, whole.radii[0])


# --------------------------------------------------------------------------- bonds
def test_the_bonds_of_atoms_left_out_go_with_them():
    gsd = formats.read(SCENES / "example_bonds.gsd")[1][0]    # 441 bonds in the file
    options = dict(atom_style="ball-and-stick", bonds="file", cell="off")
    spheres, labels, bonds = spheres_and_bonds(gsd, AtomOptions(select="type A", **options))
    a = np.flatnonzero(gsd.types == "A")
    both = np.isin(gsd.bonds, a).all(axis=1)
    assert len(bonds.pairs) == int(both.sum()) < len(gsd.bonds)
    assert (labels.owner < len(a)).all()  # every sphere an atom's kept, bonds' halves too
    assert set(labels.atoms.types) == {"A"}
    # bonds by distance: none found to an atom left out
    water = Atoms(np.array([[0.0, 0, 0], [0.96, 0, 0], [-0.24, 0.93, 0]]),
                  np.array(["O", "H", "H"]), source="water")
    spheres, labels, bonds = spheres_and_bonds(water, AtomOptions(
        atom_style="ball-and-stick", hide="x > 0.5"))
    assert bonds.pairs.tolist() == [[0, 1]] and set(labels.owner) == {0, 1}


# --------------------------------------------------------------------------- hide and kept
def test_hide_takes_the_names_it_took_and_expressions_and_says_what_matched_nothing():
    atoms = toy()
    notes = []
    assert picked("hydrogen", atoms) == [2]
    assert np.flatnonzero(kept(atoms, hide=("H", "O"))).tolist() == [1, 3, 4, 5]
    assert np.flatnonzero(kept(atoms, hide="resname ALA or x > 3")).tolist() == [0, 2, 3]
    assert np.flatnonzero(kept(atoms, select="x > 0", hide=("water",),
                               slices=Slices()("1,0,0,3"))).tolist() == [1, 3]
    kept(atoms, hide=("Xe",), announce=notes.append)
    kept(atoms, hide="x > 100", announce=notes.append)
    assert notes == ["toy: hide: no atom is Xe (as element)",
                     "toy: hide: no atom matches 'x > 100'"]
    for given, said in ((dict(select="x > 100"), "select: no atom is selected"),
                        (dict(hide="all"), "hide: every atom is hidden"),
                        (dict(slices=Slices()("1,0,0,-1")), "slice: every atom is cut"),
                        (dict(select="x > 3", slices=Slices()("1,0,0,1")),
                         "select, slice: no atom is left")):
        with pytest.raises(InputError, match=f"^toy: {said}$"):
            kept(atoms, **given)
    assert kept(atoms) is None  # nothing asked: every atom, no mask made


def test_groups_and_colors_pick_atoms_by_expression_and_by_word():
    atoms = formats.read(SCENES / "5s8r.pdb.gz")[1][0]
    options = AtomOptions(hide="water", atom_colors="protein=0.9,0.9,0.9")
    spheres, labels = to_spheres(atoms, options)
    ligand = labels.atoms.labels["residue"] == "Y0A"
    assert np.allclose(spheres.colors[:len(ligand)][~ligand], 0.9)
    assert not np.allclose(spheres.colors[:len(ligand)][ligand], 0.9)
    group = MaterialGroup(select="protein and not backbone", opacity=0.25)
    out = apply_groups(spheres, [group], "plastic", "5s8r", labels=labels)
    side = labels.spheres_of(labels.atoms.labels["residue"] != "Y0A") \
        & ~labels.spheres_of(np.isin(labels.atoms.labels["atom_name"],
                                     ["N", "CA", "C", "O", "OXT"]))
    assert np.allclose(out.opacity[side], 0.25) and np.allclose(out.opacity[~side], 1.0)
    with pytest.raises(InputError, match=r"^5s8r: \[\[materials\]\] 1: select: unknown name "
                                         r"'chian' in 'chian A' \(did you mean chain\?\); it "
                                         r"has: element, id, index"):
        apply_groups(spheres, [MaterialGroup(select="chian A", opacity=0.5)], "plastic",
                     "5s8r", labels=labels)


# --------------------------------------------------------------------------- scene files, API
def test_a_scene_files_bad_selection_names_the_file_and_the_key(tmp_path):
    (tmp_path / "p.pdb.gz").write_bytes((SCENES / "5s8r.pdb.gz").read_bytes())
    toml = tmp_path / "bad.toml"
    toml.write_text('source = "p.pdb.gz"\n[atoms]\nselect = "protein and and ligand"\n')
    with pytest.raises(InputError) as caught:
        hr.load_scene(toml)
    assert str(caught.value) == (f"{toml}: [atoms] select: column 13 of 'protein and and "
                                 "ligand': expected a number, a name or '(', found 'and'")
    toml.write_text('source = "p.pdb.gz"\n[atoms]\nhide = "resnam HOH"\n')
    with pytest.raises(InputError) as caught:
        hr.load_scene(toml).spheres()
    assert str(caught.value).startswith(
        f"{toml}: [atoms] hide: {tmp_path / 'p.pdb.gz'}: unknown name 'resnam' in 'resnam HOH'"
        " (did you mean resname?); it has: element, id, index, x, y, z, b_factor,")
    toml.write_text('source = "p.pdb.gz"\n[atoms]\nselect = "protein or ligand"\n'
                    'slice = [[0, 0, 1, 20], {normal = [1, 0, 0], distance = 0, '
                    'invert = true}]\n')
    scene = hr.load_scene(toml)
    assert scene.atoms.slice == ((0.0, 0.0, 1.0, 20.0, 0.0, False),
                                 (1.0, 0.0, 0.0, 0.0, 0.0, True))
    atoms = formats.read(SCENES / "5s8r.pdb.gz")[1][0]
    z, x = atoms.positions[:, 2], atoms.positions[:, 0]
    expected = ~chosen(atoms, "water") & (z <= 20) & (x >= 0)
    assert len(scene.spheres()) == int(expected.sum())
    # keyword overrides (the API's select=, hide=, slice=) name the key alone
    with pytest.raises(InputError, match=r"^select: .*p\.pdb\.gz: unknown name 'q'"):
        hr.load_spheres(tmp_path / "p.pdb.gz", select="q > 1")
    assert len(hr.load_spheres(tmp_path / "p.pdb.gz", select="ligand")) == 20


def test_the_command_line_exits_2_with_one_line(tmp_path, capsys):
    out = tmp_path / "x.png"
    small = ["-o", str(out), "--width", "16", "--height", "12", "--spp", "1", "--quiet"]
    pdb = str(SCENES / "5s8r.pdb.gz")
    for flags, said in (
            (["--select", "x > > 3"], "--select: column 5 of 'x > > 3': expected a number, a "
                                      "name or '(', found '>'; see 'holorender render "
                                      "--help'"),
            (["--hide", "resnam HOH"], f"--hide: {pdb}: unknown name 'resnam' in 'resnam HOH' "
                                       "(did you mean resname?); it has: element, id,"),
            (["--slice", "0,0,0,1"], "--slice: must be NX,NY,NZ,DISTANCE[,WIDTH][,invert]"),
            (["--select", "ligand", "--slice", "0,0,1,-100"], f"{pdb}: select, slice: no "
                                                              "atom is left")):
        assert main(["render", pdb, *flags, *small]) == 2
        err = capsys.readouterr().err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"holorender: error: {said}"), err
        assert not out.exists()
    env = dict(os.environ, PYTHONPATH=str(ROOT))  # as a user runs it, in its own process
    run = subprocess.run([sys.executable, "-m", "holorender", "render", pdb, "--select",
                          "name CA and", *small], capture_output=True, text=True, env=env,
                         timeout=600)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.strip() == ("holorender: error: --select: column 12 of 'name CA and': "
                                  "expected a number, a name or '(', found the end; see "
                                  "'holorender render --help'")


def test_several_slice_flags_each_apply(tmp_path):
    from holorender.cli.commands import overrides
    from holorender.cli.parser import build_parser

    args = build_parser().parse_args(["render", str(SCENES / "5s8r.pdb.gz"), "-o", "x.png",
                                      "--slice", "0,0,1,20", "--slice", "1,0,0,0,10,invert",
                                      "--hide", "H,O", "--select", "not water"])
    scene = hr.load_scene(args.sources[0], overrides(args))
    assert scene.atoms.slice == ((0.0, 0.0, 1.0, 20.0, 0.0, False),
                                 (1.0, 0.0, 0.0, 0.0, 10.0, True))
    assert scene.atoms.hide == ("H", "O") and scene.atoms.select == "not water"
    atoms = formats.read(SCENES / "5s8r.pdb.gz")[1][0]
    z, x = atoms.positions[:, 2], atoms.positions[:, 0]
    expected = ~chosen(atoms, "water") & ~np.isin(atoms.elements, ["H", "O"]) & (z <= 20) \
        & (np.abs(x) > 5)
    assert len(scene.spheres()) == int(expected.sum())


def test_a_saved_view_keeps_the_selection_and_slices(tmp_path):
    from holorender.view.viewer import Viewer

    scene = hr.load_scene(SCENES / "1yjp.cif", width=16, height=12, spp=1,
                          select="not water and resid 2 to 6", hide="H,N",
                          slice="0,0,1,5;1,1,0,2,6,invert")
    viewer = Viewer(scene, lambda message: None)
    path = viewer.save_view(viewer.new_view(), tmp_path / "view.toml")
    again = hr.load_scene(path)
    assert again.atoms == scene.atoms
    assert np.array_equal(again.spheres().centers, scene.spheres().centers)


def test_frames_of_a_list_are_selected_alike():
    """An AtomFrames of atoms made in NumPy: the same expression, each frame its own
    atoms."""
    frames = AtomFrames.of([toy(), toy()])
    assert [picked("type 2 and x > 1", f) for f in frames] == [[3, 5], [3, 5]]
