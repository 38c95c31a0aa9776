"""Scientific files: PDB / mmCIF, (extended) XYZ, CIF crystals, POSCAR, LAMMPS dumps and GSD
read as atoms -- the real files in scenes/ and small hand-written ones -- and their bad
inputs, each a one-line error naming the file and the place."""

import gzip
import shutil
from pathlib import Path

import numpy as np
import pytest

from holorender import formats
from holorender.sources.atoms import AtomFrames, Atoms
from holorender.errors import InputError
from holorender.sources.atoms.selection import (is_hydrogen, is_water, without_hydrogens,
                                                without_waters)
from holorender.formats.pdb import read_macromolecule

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def frames_of(path) -> AtomFrames:
    kind, frames = formats.read(path)
    assert kind == "atoms"
    assert isinstance(frames, AtomFrames)
    return frames


def error_of(path, frame=0) -> str:
    with pytest.raises(InputError) as info:
        frames_of(path)[frame]
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    return message


def write(tmp_path, name, text) -> Path:
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def atom_lines(path) -> list[str]:
    with gzip.open(path, "rt") as f:
        return [line for line in f if line.startswith(("ATOM", "HETATM"))]


# --- PDB and mmCIF ----------------------------------------------------------------------------

def test_pdb_gz_fields_cell_altlocs_and_conect():
    atoms = frames_of(SCENES / "4e43.pdb.gz")[0]
    lines = atom_lines(SCENES / "4e43.pdb.gz")
    # every atom without an alternate location is kept, and one conformer of each residue
    # that has them (here A, 0.60 against B's 0.40, everywhere)
    plain = sum(line[16] == " " for line in lines)
    assert len(atoms) == plain + sum(line[16] == "A" for line in lines)
    assert len(atoms) < len(lines)
    np.testing.assert_array_equal(atoms.positions[0], [0.401, 40.138, 17.790])
    assert atoms.elements[0] == "N" and atoms.labels["atom_name"][0] == "N"
    assert atoms.labels["residue"][0] == "PRO" and atoms.labels["chain"][0] == "A"
    assert atoms.ids[0] == 1
    glu34 = (atoms.labels["residue"] == "GLU") & (atoms.properties["residue_number"] == 34) \
        & (atoms.labels["chain"] == "A") & (atoms.labels["atom_name"] == "CA")
    np.testing.assert_array_equal(atoms.positions[glu34], [[15.005, 25.177, 3.305]])
    assert atoms.properties["occupancy"][glu34] == pytest.approx(0.60)
    assert atoms.properties["b_factor"][glu34] == pytest.approx(12.28)
    np.testing.assert_allclose(np.linalg.norm(atoms.cell, axis=1), [58.29, 86.26, 46.30],
                               atol=0.01)
    assert not atoms.pbc.any()
    # CONECT records, each bond once, between atoms near each other
    assert atoms.bonds is not None and len(atoms.bonds) > 0
    assert len({tuple(b) for b in atoms.bonds.tolist()}) == len(atoms.bonds)
    lengths = np.linalg.norm(np.subtract(*atoms.positions[atoms.bonds.T]), axis=1)
    assert lengths.max() < 3.0


def test_pdb_with_bytes_that_are_not_text_is_an_error_naming_the_line(tmp_path):
    text = gzip.open(SCENES / "2juy.pdb.gz").read().split(b"\n")
    row = next(i for i, line in enumerate(text) if line.startswith(b"ATOM")) + 3
    text[row] = text[row][:13] + b"\xee" + text[row][14:]  # in the atom's name
    for name, data in (("damaged.pdb", b"\n".join(text)),
                       ("damaged.pdb.gz", gzip.compress(b"\n".join(text)))):
        path = write(tmp_path, name, data)
        assert error_of(path) == (f"{path}:{row + 1}: byte 0xee is not text (a binary file, "
                                  "or a damaged one?)")


def test_pdb_waters_and_hydrogens_filtered_by_option_and_by_function():
    path = SCENES / "4e43.pdb.gz"
    atoms = frames_of(path)[0]
    waters = is_water(atoms)
    assert waters.sum() == sum(line[17:20] == "HOH" for line in atom_lines(path))
    dry = read_macromolecule(path, waters=False)[0]
    assert len(dry) == len(atoms) - waters.sum()
    assert not (dry.labels["residue"] == "HOH").any()
    np.testing.assert_array_equal(without_waters(atoms).positions, dry.positions)

    nmr = frames_of(SCENES / "2juy.pdb.gz")
    first = nmr[0]
    hydrogens = is_hydrogen(first)
    assert 0 < hydrogens.sum() < len(first)
    heavy = read_macromolecule(SCENES / "2juy.pdb.gz", hydrogens=False)[0]
    assert len(heavy) == len(first) - hydrogens.sum()
    assert set(heavy.elements) == set(first.elements) - {"H"}
    np.testing.assert_array_equal(without_hydrogens(first).ids, heavy.ids)


def test_pdb_models_are_frames():
    frames = frames_of(SCENES / "2juy.pdb.gz")
    assert len(frames) == 24
    first, last = frames[0], frames[-1]
    assert len(first) == len(last) == 392
    np.testing.assert_array_equal(first.labels["atom_name"], last.labels["atom_name"])
    assert not np.allclose(first.positions, last.positions)
    assert first.source.endswith("[0]") and last.source.endswith("[23]")


def test_altloc_of_highest_occupancy_kept_per_residue(tmp_path):
    # B has the higher occupancy here: both of its atoms are kept, neither of A's
    rows = [("N", " ", "ALA", 1, 0.0, 1.00), ("CA", "A", "SER", 2, 1.0, 0.30),
            ("CB", "A", "SER", 2, 2.0, 0.30), ("CA", "B", "SER", 2, 1.5, 0.70),
            ("CB", "B", "SER", 2, 2.5, 0.70), ("O", " ", "HOH", 3, 9.0, 1.00)]
    text = "".join(
        f"{'HETATM' if res == 'HOH' else 'ATOM  '}{i + 1:5d}  {name:<3s}{alt}{res} A"
        f"{num:4d}    {x:8.3f}{0:8.3f}{0:8.3f}{occ:6.2f}{10:6.2f}          "
        f"{name[0]:>2s}\n" for i, (name, alt, res, num, x, occ) in enumerate(rows)) + "END\n"
    atoms = frames_of(write(tmp_path, "alt.pdb", text))[0]
    np.testing.assert_array_equal(atoms.positions[:, 0], [0.0, 1.5, 2.5, 9.0])
    np.testing.assert_array_equal(atoms.ids, [1, 4, 5, 6])
    assert atoms.cell is None and atoms.bonds is None
    assert len(read_macromolecule(tmp_path / "alt.pdb", waters=False)[0]) == 3


def test_mmcif_read_and_told_from_a_crystal_cif(tmp_path):
    assert formats.format_of(SCENES / "1yjp.cif").read is read_macromolecule
    atoms = frames_of(SCENES / "1yjp.cif")[0]
    assert len(atoms) == 66 and is_water(atoms).sum() == 7
    np.testing.assert_array_equal(atoms.positions[0], [-9.009, 4.612, 6.102])
    assert atoms.labels["residue"][0] == "GLY" and atoms.elements[0] == "N"
    np.testing.assert_allclose(np.linalg.norm(atoms.cell, axis=1), [21.937, 4.866, 23.477],
                               atol=0.001)
    # the same, gzipped, and the same entry as .mmcif
    packed = tmp_path / "1yjp.cif.gz"
    packed.write_bytes(gzip.compress((SCENES / "1yjp.cif").read_bytes()))
    np.testing.assert_array_equal(frames_of(packed)[0].positions, atoms.positions)
    shutil.copy(SCENES / "1yjp.cif", tmp_path / "1yjp.mmcif")
    assert len(frames_of(tmp_path / "1yjp.mmcif")[0]) == 66


def test_mmcif_struct_conn_bonds():
    atoms = frames_of(SCENES / "5pti.cif.gz")[0]
    assert atoms.bonds.shape == (3, 2)  # BPTI's three disulfides
    assert (atoms.labels["atom_name"][atoms.bonds] == "SG").all()
    assert (atoms.labels["residue"][atoms.bonds] == "CYS").all()
    pairs = np.sort(atoms.properties["residue_number"][atoms.bonds], axis=1)
    assert sorted(map(tuple, pairs.tolist())) == [(5, 55), (14, 38), (30, 51)]
    lengths = np.linalg.norm(np.subtract(*atoms.positions[atoms.bonds.T]), axis=1)
    np.testing.assert_allclose(sorted(lengths), [2.022, 2.030, 2.043], atol=0.002)


def test_mmcif_quoted_atom_names_lose_their_quotes(tmp_path):
    text = ("data_x\nloop_\n_atom_site.group_PDB\n_atom_site.id\n_atom_site.type_symbol\n"
            "_atom_site.label_atom_id\n_atom_site.label_comp_id\n_atom_site.auth_asym_id\n"
            "_atom_site.auth_seq_id\n_atom_site.Cartn_x\n_atom_site.Cartn_y\n"
            "_atom_site.Cartn_z\n_atom_site.occupancy\n_atom_site.B_iso_or_equiv\n"
            "ATOM 1 O \"O5'\" DA A 1 1.0 2.0 3.0 1.0 20.0\n"
            "ATOM 2 FE FE FE A 2 4.0 5.0 6.0 ? ?\n")
    atoms = frames_of(write(tmp_path, "q.cif", text))[0]
    assert atoms.labels["atom_name"].tolist() == ["O5'", "FE"]
    assert atoms.elements.tolist() == ["O", "Fe"]
    np.testing.assert_array_equal(atoms.properties["occupancy"], [1.0, 0.0])


# --- crystals: CIF and POSCAR ------------------------------------------------------------------

def test_crystal_cif_applies_the_space_group(tmp_path):
    path = SCENES / "mos2.cif"
    assert formats.format_of(path).read is formats.read_crystal
    atoms = frames_of(path)[0]
    assert sorted(atoms.elements.tolist()) == ["Mo"] * 3 + ["S"] * 6  # 3R-MoS2, Z = 3
    a, b, c = atoms.cell
    assert np.linalg.norm(a) == pytest.approx(3.163) and np.linalg.norm(c) == pytest.approx(18.37)
    assert np.degrees(np.arccos(a @ b / (a @ a))) == pytest.approx(120)
    assert atoms.pbc.all()
    packed = tmp_path / "mos2.cif.gz"
    packed.write_bytes(gzip.compress(path.read_bytes()))
    np.testing.assert_array_equal(frames_of(packed)[0].positions, atoms.positions)


def test_crystal_cif_with_dotted_tags_is_still_a_crystal(tmp_path):
    # CIF 2 (DDLm) writers may dot other categories; the atom tags say what the file is
    text = (SCENES / "cristobalite.cif").read_text().replace(
        "_space_group_symop_operation_xyz", "_space_group_symop.operation_xyz")
    path = write(tmp_path, "c.cif", text)
    assert formats.format_of(path).read is formats.read_crystal


@pytest.mark.parametrize("name", ["POSCAR", "CONTCAR", "POSCAR_relaxed", "si.POSCAR",
                                  "cristobalite.vasp"])
def test_poscar_by_its_usual_names(tmp_path, name):
    shutil.copy(SCENES / "cristobalite.POSCAR", tmp_path / name)
    atoms = frames_of(tmp_path / name)[0]
    assert sorted(atoms.elements.tolist()) == ["O"] * 8 + ["Si"] * 4
    np.testing.assert_allclose(atoms.cell, np.diag([4.9727, 4.9727, 6.9257]))
    # the same crystal as its CIF, once the CIF's symmetry is applied
    crystal = frames_of(SCENES / "cristobalite.cif")[0]
    order = np.lexsort(np.round(crystal.positions, 4).T)
    again = np.lexsort(np.round(atoms.positions, 4).T)
    np.testing.assert_allclose(atoms.positions[again], crystal.positions[order], atol=1e-9)


# --- XYZ and extended XYZ ----------------------------------------------------------------------

def test_extended_xyz_frames_lattice_and_properties(tmp_path):
    frames = frames_of(SCENES / "cu_hot.extxyz")
    assert len(frames) == 6
    last = frames[5]
    assert len(last) == 108 and set(last.elements) == {"Cu"}
    np.testing.assert_allclose(last.cell, np.eye(3) * 10.83)
    assert last.pbc.all()
    assert {"forces_x", "forces_y", "forces_z", "momenta_x"} <= set(last.properties)
    assert not np.allclose(frames[0].positions, last.positions)
    # named .xyz, the same file is told from columns by its content
    shutil.copy(SCENES / "cu_hot.extxyz", tmp_path / "cu.xyz")
    again = frames_of(tmp_path / "cu.xyz")
    np.testing.assert_array_equal(again[5].positions, last.positions)


def test_an_xyz_comment_line_past_the_limit_is_an_error_naming_it(tmp_path):
    from holorender.formats.ase_io import COMMENT_LIMIT

    lattice = "1 " * (COMMENT_LIMIT // 2 + 1)
    path = write(tmp_path, "big.extxyz", f'2\nLattice="{lattice}"\nC 0 0 0\nC 1 1 1\n')
    assert error_of(path) == (f"{path}: frame 0 (line 2): a comment line of "
                              f"{len(lattice) + 10:,} bytes, more than an extended XYZ "
                              f"header's {COMMENT_LIMIT:,} (key=value pairs)")
    assert len(frames_of(write(tmp_path, "ok.extxyz", '1\nLattice="1 0 0 0 1 0 0 0 1"\n'
                                                      'C 0 0 0\n'))) == 1


def test_xyz_atoms_and_xyz_columns_told_apart(tmp_path):
    molecule = write(tmp_path, "water.xyz", "3\nwater, Angstrom\nO 0 0 0.1173\n"
                     "H 0 0.7572 -0.4692\nh 0 -0.7572 -0.4692\n\n")
    atoms = frames_of(molecule)[0]
    assert atoms.elements.tolist() == ["O", "H", "H"]
    np.testing.assert_array_equal(atoms.positions[1], [0, 0.7572, -0.4692])
    assert atoms.cell is None
    for name, text, points in (("a.xyz", "0 0 0\n1 2 3\n", 2),
                               ("b.xyz", "x y z\n1 2 3\n4 5 6\n", 2),
                               ("c.xyz", "# 3 points\n1 2 3 0.5 0.5 0.5\n", 1),
                               ("d.xyz", "2\n1 2 3\n4 5 6\n", None)):
        path = write(tmp_path, name, text)
        assert formats.format_of(path).kind == "clouds"
        if points is not None:
            assert len(formats.read(path)[1][0].points) == points


def test_xyz_frames_of_changing_size(tmp_path):
    path = write(tmp_path, "two.xyz", "1\nfirst\nC 1 2 3\n2\nsecond\nN 0 0 0\nO 1 1 1\n")
    frames = frames_of(path)
    assert len(frames) == 2 and len(frames[0]) == 1
    assert frames[1].elements.tolist() == ["N", "O"]


def test_xyz_cut_in_its_last_frame_is_an_error_naming_the_line(tmp_path):
    whole = (SCENES / "cu_hot.extxyz").read_text()
    lines = whole.splitlines(keepends=True)
    frames = len(frames_of(SCENES / "cu_hot.extxyz"))
    assert frames > 1 and len(lines) == frames * 110
    # cut after a whole atom line: the count line says more atoms than follow
    path = write(tmp_path, "lines.extxyz", "".join(lines[:-3]))
    assert error_of(path) == (f"{path}: frame {frames - 1} (line {len(lines) - 2}): says 108 "
                              "atoms, the frame ends after 105 (the file is truncated?)")
    # cut mid-line: as many lines as the count says, the last one short of its columns
    path = write(tmp_path, "mid.extxyz", whole[:whole.rindex("\n", 0, -1) + 40])
    assert error_of(path) == (f"{path}: frame {frames - 1} (line {len(lines)}): expected 10 "
                              "columns, got 3 (the file is truncated?)")
    path = write(tmp_path, "plain.xyz", "2\na\nC 0 0 0\nH 1 0 0\n2\nb\nC 0 0 0\nH 1 0")
    assert error_of(path) == (f"{path}: frame 1 (line 8): expected 4 columns, got 3 (the "
                              "file is truncated?)")
    # whole files without a last newline read as before: every frame, every column
    path = write(tmp_path, "whole.extxyz", whole.rstrip("\n"))
    assert len(frames_of(path)) == frames
    assert np.array_equal(frames_of(path)[-1].properties["forces_z"],
                          frames_of(SCENES / "cu_hot.extxyz")[-1].properties["forces_z"])
    path = write(tmp_path, "extra.xyz", "2\na\nC 0 0 0 7\nH 1 0 0")  # ASE ignores extras
    assert frames_of(path)[0].positions[1].tolist() == [1, 0, 0]


# --- LAMMPS dumps ------------------------------------------------------------------------------

def dump(step, columns, rows, box="pp pp pp\n0 10\n0 20\n0 30\n") -> str:
    return (f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(rows)}\n"
            f"ITEM: BOX BOUNDS {box}ITEM: ATOMS {columns}\n"
            + "".join(" ".join(map(str, row)) + "\n" for row in rows))


def test_lammps_dump_frames_types_and_image_flags():
    frames = frames_of(SCENES / "lj.dump")
    assert len(frames) == 5
    assert [frames[i].timestep for i in range(5)] == [0, 25, 50, 75, 100]
    last = frames[4]
    assert len(last) == 256 and set(last.types) == {"1", "2"} and last.elements is None
    np.testing.assert_array_equal(last.ids, np.arange(1, 257))
    assert set(last.properties) == {"ix", "iy", "iz"}
    np.testing.assert_allclose(last.cell, np.eye(3) * 6.4)
    assert ((last.positions >= 0) & (last.positions <= 6.4)).all()
    np.testing.assert_array_equal(frames[0].positions[1], [0.8, 0.8, 0.0])


def test_the_nanocrystal_dump_is_its_generators_with_ovitos_centrosymmetry(tmp_path):
    """scenes/nanocrystal.dump (box-slab.toml's) is what make_atom_files.py writes (to the
    file's 0.001, in case a newer library rounds one value the other way), and its
    centrosymmetry column OVITO's analysis of the file: 0 deep inside the grains, high at
    their boundaries; no two atoms of neighbouring grains left on top of each other."""
    pytest.importorskip("ovito", reason="OVITO's Python module (pip ovito) is not installed")
    from importlib.util import module_from_spec, spec_from_file_location

    from ovito.io import import_file
    from ovito.modifiers import CentroSymmetryModifier
    from scipy.spatial import cKDTree

    spec = spec_from_file_location("make_atom_files", SCENES / "make_atom_files.py")
    make = module_from_spec(spec)
    spec.loader.exec_module(make)
    box = make.NANOCRYSTAL
    positions, seeds, values = make.nanocrystal_dump(tmp_path / "n.dump", **box)
    atoms = frames_of(SCENES / "nanocrystal.dump")[0]
    assert len(atoms) == len(positions) == 3235 and atoms.attributes["units"] == "metal"
    np.testing.assert_allclose(atoms.cell, np.eye(3) * box["side"])
    np.testing.assert_allclose(atoms.positions, positions, atol=1.5e-3)
    np.testing.assert_allclose(atoms.properties["centrosymmetry"], values, atol=1.5e-3)
    pipeline = import_file(str(SCENES / "nanocrystal.dump"))
    pipeline.modifiers.append(CentroSymmetryModifier())
    np.testing.assert_allclose(pipeline.compute().particles["Centrosymmetry"],
                               atoms.properties["centrosymmetry"], atol=1.5e-3)
    depth = make.boundary_distance(positions, seeds, box["side"])
    inside, boundary = values[depth >= 5], values[depth < 1]
    assert len(inside) > 400 and inside.max() < 1e-3  # a perfect fcc one, to 0.001 Å
    assert len(boundary) > 400 and np.median(boundary) > 5 and boundary.min() > 1
    wrapped = (positions + box["side"] / 2) % box["side"]
    nearest = cKDTree(wrapped, boxsize=box["side"]).query(wrapped, k=2)[0][:, 1]
    spacing = 3.61 / 2 ** 0.5  # ASE's copper: a = 3.61 Å
    assert nearest.min() >= 0.75 * spacing and abs(np.median(nearest) - spacing) < 2e-3


def test_lammps_triclinic_scaled_matches_ase(tmp_path):
    import ase.io

    path = SCENES / "albite_triclinic.dump"
    atoms = frames_of(path)[0]
    reference = ase.io.read(path, format="lammps-dump-text")  # ASE sorts by id
    order = np.argsort(atoms.ids)
    np.testing.assert_allclose(atoms.cell, reference.cell.array, atol=1e-12)
    np.testing.assert_allclose(atoms.positions[order] - atoms.origin,
                               reference.get_positions(), atol=1e-9)
    assert atoms.types.tolist() == ["1"] * 17


def test_lammps_orthogonal_scaled_unwrapped_and_any_column_order(tmp_path):
    text = (dump(0, "xs ys zs id type", [(0.5, 0.25, 1.0, 7, 2)],
                 box="pp ff pp\n-1 1\n0 4\n2 6\n")
            + dump(10, "z y x id mass diameter", [(3, 2, 1, 1, 4.5, 0.8),
                                                  (6, 5, 4, 2, 1.0, 2.0)])
            + dump(20, "id xu yu zu x y z", [(1, 12.5, -3, 40, 2.5, 7, 0)]))
    frames = frames_of(write(tmp_path, "t.lammpstrj", text))
    assert len(frames) == 3
    first = frames[0]
    np.testing.assert_allclose(first.positions, [[0.0, 1.0, 6.0]])  # origin + s * L
    np.testing.assert_array_equal(first.pbc, [True, False, True])
    np.testing.assert_array_equal(first.origin, [-1, 0, 2])
    assert first.ids.tolist() == [7] and first.types.tolist() == ["2"]
    second = frames[1]  # two atoms now: the count may change from step to step
    np.testing.assert_array_equal(second.positions, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(second.radii, [0.4, 1.0])
    assert set(second.properties) == {"mass"} and second.types is None
    third = frames[2]  # x y z before unwrapped ones; those are kept as properties
    np.testing.assert_array_equal(third.positions, [[2.5, 7, 0]])
    assert third.properties["xu"].tolist() == [12.5] and third.timestep == 20


def test_lammps_units_and_time_items_and_large_ids(tmp_path):
    # dump_modify units yes time yes: items before each TIMESTEP; ids past 2^53 stay exact
    big = 2**62 + 1
    text = "".join("ITEM: UNITS\nreal\nITEM: TIME\n0.5\n"
                   + dump(step, "id x y z", [(big, 1, 2, step)]) for step in (0, 7))
    frames = frames_of(write(tmp_path, "units.dump", text))
    assert len(frames) == 2 and frames[1].timestep == 7
    assert frames[0].ids.tolist() == [big]
    np.testing.assert_array_equal(frames[1].positions, [[1, 2, 7]])


def test_lammps_units_and_time_of_a_file_of_crlf_lines(tmp_path):
    text = "".join("ITEM: UNITS\nmetal\nITEM: TIME\n0.5\n"
                   + dump(step, "id x y z", [(1, 1, 2, step)]) for step in (0, 7))
    frames = frames_of(write(tmp_path, "crlf.dump", text.replace("\n", "\r\n")))
    assert len(frames) == 2 and frames[1].timestep == 7
    assert frames[1].attributes == {"time": 0.5, "units": "metal"}
    np.testing.assert_array_equal(frames[1].positions, [[1, 2, 7]])


def test_lammps_unwrapped_positions_used_as_given(tmp_path):
    frames = frames_of(write(tmp_path, "u.dump", dump(0, "id xu yu zu", [(1, 25, -3, 40)])))
    np.testing.assert_array_equal(frames[0].positions, [[25, -3, 40]])


def test_lammps_triclinic_and_general_triclinic_boxes(tmp_path):
    # restricted triclinic: the bounds enclose the tilted box, xy = 2, xz = -1, yz = 1
    tilted = dump(0, "id xs ys zs", [(1, 1, 0, 0), (2, 0, 1, 0), (3, 0, 0, 1)],
                  box="xy xz yz pp pp pp\n-2 11 2\n0 5 -1\n0 4 1\n")
    atoms = frames_of(write(tmp_path, "tri.dump", tilted))[0]
    np.testing.assert_allclose(atoms.cell, [[10, 0, 0], [2, 4, 0], [-1, 1, 4]])
    np.testing.assert_allclose(atoms.origin, [-1, 0, 0])
    np.testing.assert_allclose(atoms.positions, atoms.origin + atoms.cell)
    # general triclinic: the edge vectors and the origin as written
    general = dump(0, "id type xs ys zs", [(1, 1, 0.5, 0.5, 0.5), (2, 1, 0, 0, 0)],
                   box="abc origin pp pp pp\n2 0 0 1\n1 2 0 1\n0 0 3 1\n")
    atoms = frames_of(write(tmp_path, "gen.dump", general))[0]
    np.testing.assert_array_equal(atoms.cell, [[2, 0, 0], [1, 2, 0], [0, 0, 3]])
    np.testing.assert_allclose(atoms.positions, [[2.5, 2, 2.5], [1, 1, 1]])


def test_lammps_elements_type_labels_and_irregular_spacing(tmp_path):
    text = ("ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp pp\n"
            "0 1\n0 1\n0 1\nITEM: ATOMS id type element x y z q radius\n"
            "1 Ow  O  0.1 0.2 0.3 -0.8 1.5 \n"
            "  2\tHw H 0.4  0.5 0.6 0.4 1.0\n"
            "3 Hw  H 0.7 0.8 0.9 0.4 1.0\n")
    atoms = frames_of(write(tmp_path, "w.dump", text))[0]
    assert atoms.elements.tolist() == ["O", "H", "H"]
    assert atoms.types.tolist() == ["Ow", "Hw", "Hw"]
    np.testing.assert_array_equal(atoms.positions[1], [0.4, 0.5, 0.6])
    np.testing.assert_array_equal(atoms.properties["q"], [-0.8, 0.4, 0.4])
    np.testing.assert_array_equal(atoms.radii, [1.5, 1.0, 1.0])


def test_lammps_lines_as_lammps_writes_them_are_read_by_arrow_as_pandas_reads_them(
        tmp_path, monkeypatch):
    from holorender.formats import lammps

    # a space after every value, as LAMMPS' dump custom writes it; type labels, elements,
    # ids past 2^53 and a property
    rows = [(2**62 + 1, "Ow", "O", 0.1, 0.2, 0.3, -0.8), (7, "Hw", "h", 0.4, 0.5, 0.6, 0.4),
            (9, "Hw", "H", 0.7, 0.8, 0.9, 0.4)]
    text = dump(0, "id type element x y z q", rows).replace("\n", " \n")
    path = write(tmp_path, "lammps.dump", text.replace("ITEM: ATOMS id type element x y z q \n",
                                                    "ITEM: ATOMS id type element x y z q\n"))
    arrow = []
    real = lammps._arrow_table
    monkeypatch.setattr(lammps, "_arrow_table", lambda *a: arrow.append(real(*a)) or arrow[-1])
    atoms = frames_of(path)[0]
    # in pieces of about a line (the first piece's types holding for the others)
    monkeypatch.setattr(lammps, "_ARROW_PIECE", 30)
    in_pieces = frames_of(path)[0]
    assert arrow[0] is not None and arrow[1] is not None  # Arrow read them, not pandas
    monkeypatch.setattr(lammps, "_arrow_table", lambda *a: None)
    by_pandas = frames_of(path)[0]
    for atoms_ in (atoms, in_pieces, by_pandas):
        assert atoms_.ids.tolist() == [2**62 + 1, 7, 9]
        assert atoms_.types.tolist() == ["Ow", "Hw", "Hw"]
        assert atoms_.elements.tolist() == ["O", "H", "H"]
        np.testing.assert_array_equal(atoms_.positions, [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6],
                                                         [0.7, 0.8, 0.9]])
        np.testing.assert_array_equal(atoms_.properties["q"], [-0.8, 0.4, 0.4])


def test_lammps_spacing_never_shifts_or_drops_columns(tmp_path):
    # two spaces before the last column on every line: read by runs of whitespace
    text = dump(0, "id x y z element", [(1, 1, 2, 3, "C"), (2, 4, 5, 6, "N")])
    atoms = frames_of(write(tmp_path, "s.dump", text.replace(" C\n", "  C\n")
                            .replace(" N\n", "  N\n")))[0]
    assert atoms.elements.tolist() == ["C", "N"]
    np.testing.assert_array_equal(atoms.positions, [[1, 2, 3], [4, 5, 6]])
    # a column more on every line than the header names is an error, not a dropped word
    path = write(tmp_path, "more.dump", text.replace(" C\n", " C 7\n").replace(" N\n", " N 8\n"))
    assert error_of(path) == f"{path}: frame 0 (line 10): expected 5 columns, got 6"


def test_lammps_frames_read_one_at_a_time_from_their_byte_range(tmp_path):
    path = write(tmp_path, "m.dump", dump(0, "id x y z", [(1, 0, 0, 0)])
                 + dump(1, "id x y z", [(1, 9, 9, 9)]))
    frames = frames_of(path)
    text = path.read_text()
    path.write_text(text.replace("9 9 9", "8 8 8"))  # same length: frame 1 read now
    np.testing.assert_array_equal(frames[1].positions, [[8, 8, 8]])


def test_lammps_frames_read_ahead_in_threads_come_in_order_and_errors_at_their_frame(tmp_path):
    rows = [(i, 1, i, 0.5, 0.5) for i in range(1, 5)]
    text = "".join(dump(k, "id type x y z", [(i, t, x + k, y, z) for i, t, x, y, z in rows])
                   for k in range(6))
    frames = frames_of(write(tmp_path, "m.dump", text))
    assert frames.concurrent
    read = list(frames.each(range(1, 6), ahead=3))
    assert [f.timestep for f in read] == [1, 2, 3, 4, 5]
    np.testing.assert_array_equal(read[2].positions[:, 0], [4, 5, 6, 7])
    bad = text.replace("ITEM: TIMESTEP\n4\n", "ITEM: TIMESTEP\nfour\n")
    frames = frames_of(write(tmp_path, "bad.dump", bad))
    each = frames.each(range(6), ahead=3)
    assert [next(each).timestep for _ in range(4)] == [0, 1, 2, 3]  # the frames before it
    with pytest.raises(InputError, match="frame 4 .*expected a whole number"):
        next(each)


def test_frames_read_ahead_hold_no_more_than_asked():
    started = []
    frames = AtomFrames(10, lambda i: started.append(i) or Atoms(np.zeros((1, 3))),
                        concurrent=True)
    each = frames.each(range(10), ahead=2)
    next(each)
    assert max(started) <= 1  # the frame handed over and the next one, not all ten
    assert len(list(each)) == 9 and sorted(started) == list(range(10))
    plain = AtomFrames(3, lambda i: started.append(i) or Atoms(np.zeros((1, 3))))
    assert not plain.concurrent and len(list(plain.each(range(3)))) == 3


# --- GSD ---------------------------------------------------------------------------------------

def test_gsd_frames_types_box_and_bonds():
    import gsd.hoomd

    frames = frames_of(SCENES / "example_bonds.gsd")
    assert len(frames) == 3
    atoms = frames[2]
    with gsd.hoomd.open(SCENES / "example_bonds.gsd", "r") as trajectory:
        snapshot = trajectory[2]
        assert atoms.timestep == snapshot.configuration.step
        np.testing.assert_array_equal(atoms.positions, snapshot.particles.position)
        lengths = snapshot.configuration.box[:3]
    assert len(atoms) == 490 and set(atoms.types) == {"A", "B"}
    np.testing.assert_allclose(atoms.cell, np.diag(lengths))
    np.testing.assert_allclose(atoms.origin, -np.asarray(lengths) / 2)
    assert ((atoms.positions >= atoms.origin) & (atoms.positions <= -atoms.origin)).all()
    assert atoms.bonds.shape == (441, 2)
    assert atoms.radii is None  # the file stores no diameter


def test_gsd_written_here_diameter_image_and_tilt(tmp_path):
    import gsd.hoomd

    path = tmp_path / "w.gsd"
    with gsd.hoomd.open(path, "w") as trajectory:
        for step in (0, 100):
            frame = gsd.hoomd.Frame()
            frame.configuration.step = step
            frame.configuration.box = [4, 5, 6, 0.5, 0, 0]
            frame.particles.N = 2
            frame.particles.types = ["A", "B"]
            frame.particles.typeid = [1, 0]
            frame.particles.position = [[0, 0, 0], [1, step / 100, 0]]
            frame.particles.diameter = [1.0, 3.0]
            frame.particles.image = [[0, 0, 0], [1, -1, 0]]
            trajectory.append(frame)
    frames = frames_of(path)
    atoms = frames[1]
    assert atoms.timestep == 100 and atoms.types.tolist() == ["B", "A"]
    np.testing.assert_array_equal(atoms.radii, [0.5, 1.5])
    np.testing.assert_array_equal(atoms.properties["image_x"], [0, 1])
    np.testing.assert_allclose(atoms.cell, [[4, 0, 0], [2.5, 5, 0], [0, 0, 6]])
    np.testing.assert_allclose(atoms.origin, -(np.array([4, 0, 0]) + [2.5, 5, 0] + [0, 0, 6]) / 2)


# --- the registry ------------------------------------------------------------------------------

def test_registry_names_and_double_extensions():
    assert formats.extension("a/b.PDB.GZ") == ".pdb.gz"
    assert formats.extension("x.tar.gz") == ".tar.gz"
    assert formats.extension("POSCAR") == ""
    assert formats.format_of("traj.lammpstrj").kind == "atoms"
    assert formats.format_of("t.gsd").read is formats.read_gsd
    with pytest.raises(InputError, match=r"unknown file type '\.tar\.gz'"):
        formats.format_of("x.tar.gz")
    assert "atoms" in formats.KINDS


def test_atoms_are_not_spheres():
    with pytest.raises(InputError, match="holds atoms, not spheres"):
        formats.load_spheres(SCENES / "1yjp.cif")


# --- bad inputs --------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["gone.pdb", "gone.cif", "gone.xyz", "gone.extxyz",
                                  "gone.dump", "gone.gsd", "POSCAR", "gone.pdb.gz"])
def test_missing_file(tmp_path, name):
    with pytest.raises(InputError) as info:
        frames_of(tmp_path / name)[0]
    assert str(info.value) == f"{tmp_path / name}: no such file"


@pytest.mark.parametrize("name", ["e.pdb", "e.cif", "e.extxyz", "e.dump", "e.gsd", "POSCAR",
                                  "e.mmcif"])
def test_empty_file(tmp_path, name):
    message = error_of(write(tmp_path, name, ""))
    assert "empty" in message


def test_lammps_wrong_column_count_names_frame_and_line(tmp_path):
    rows = [(i, 1, 0.5, 0.5, 0.5) for i in range(1, 5)]
    text = dump(0, "id type x y z", rows) + dump(1, "id type x y z", rows)
    text = text[:-1] + " 9 9\n"  # the last line of frame 1 has 7 columns
    path = write(tmp_path, "traj.dump", text)
    assert error_of(path, 1) == f"{path}: frame 1 (line 26): expected 5 columns, got 7"
    text = dump(0, "id type x y z", rows).replace("3 1 0.5 0.5 0.5", "3 1 0.5 0.5")
    path = write(tmp_path, "short.dump", text)
    assert error_of(path) == f"{path}: frame 0 (line 12): expected 5 columns, got 4"


def test_lammps_a_header_of_more_names_than_the_lines_have_stops_before_pandas(tmp_path,
                                                                             monkeypatch):
    import pandas as pd

    names = " ".join(f"c{i}" for i in range(100_000))  # pandas made an object per name
    path = write(tmp_path, "wide.dump", dump(0, "id x y z", [(1, 0, 0, 0)])
                 .replace("ITEM: ATOMS id x y z", f"ITEM: ATOMS id x y z {names}"))

    def refuse(*args, **kwargs):
        raise AssertionError("the lines were handed to pandas")

    monkeypatch.setattr(pd, "read_csv", refuse)
    assert error_of(path) == f"{path}: frame 0 (line 10): expected 100004 columns, got 4"


def test_lammps_truncated_missing_columns_nan_and_words(tmp_path):
    rows = [(i, 1, 0.5, 0.5, 0.5) for i in range(1, 5)]
    whole = dump(0, "id type x y z", rows)
    path = write(tmp_path, "cut.dump", whole[:whole.rindex("4 1")])
    assert error_of(path) == (f"{path}: frame 0 (line 13): says 4 atoms, the frame ends "
                              "after 3 (the file is truncated?)")
    path = write(tmp_path, "head.dump", whole[:whole.index("ITEM: ATOMS")])
    assert "frame 0 (line 1): no 'ITEM: ATOMS' line" in error_of(path)
    path = write(tmp_path, "noxyz.dump", dump(0, "id type q", [(1, 1, 0.5)]))
    assert error_of(path) == (f"{path}: frame 0 (line 9): no x/xs/xu column "
                              "(ITEM: ATOMS id type q)")
    path = write(tmp_path, "nan.dump", whole.replace("2 1 0.5 0.5 0.5", "2 1 nan 0.5 0.5"))
    assert error_of(path) == f"{path}: frame 0 (line 11): position is not a finite number"
    path = write(tmp_path, "word.dump", whole.replace("2 1 0.5 0.5 0.5", "2 1 0.5 abc 0.5"))
    assert error_of(path) == f"{path}: frame 0 (line 11): y: 'abc' is not a number"
    # bytes that are not text, in a number and in a type (pandas raised UnicodeDecodeError)
    for line in (b"3 1 0.5 0.\xee 0.5", b"3 \xee\xff 0.5 0.5 0.5"):
        path = write(tmp_path, "binary.dump", whole.encode().replace(b"3 1 0.5 0.5 0.5", line))
        assert error_of(path) == (f"{path}: frame 0 (line 12): byte 0xee is not text (a "
                                  "binary file, or a damaged one?)")
    path = write(tmp_path, "box.dump", whole.replace("0 20\n", "0\n"))
    assert "frame 0 (line 5): ITEM: BOX BOUNDS: expected 3 lines" in error_of(path)
    path = write(tmp_path, "count.dump", whole.replace("ATOMS\n4", "ATOMS\nfour"))
    assert "frame 0 (line 4): ITEM: NUMBER OF ATOMS: expected a whole number" in error_of(path)
    path = write(tmp_path, "not.dump", "hello\n")
    assert error_of(path) == f"{path}:1: not a LAMMPS dump (expected 'ITEM: TIMESTEP')"


def test_lammps_counts_below_zero_or_past_the_frames_bytes_and_boxes_not_finite(tmp_path):
    whole = dump(0, "id type x y z", [(i, 1, 0.5, 0.5, 0.5) for i in range(1, 5)])
    path = write(tmp_path, "neg.dump", whole.replace("ATOMS\n4", "ATOMS\n-5"))
    assert error_of(path) == f"{path}: frame 0 (line 4): ITEM: NUMBER OF ATOMS: -5 is below 0"
    # a count of 10^12: said from the file's lines, no array of 10^12 rows made first
    path = write(tmp_path, "huge.dump", whole.replace("ATOMS\n4", "ATOMS\n1000000000000"))
    assert error_of(path) == (f"{path}: frame 0 (line 14): says 1,000,000,000,000 atoms, the "
                              "frame ends after 4 (the file is truncated?)")
    path = write(tmp_path, "box.dump", whole.replace("0 20\n", "0 nan\n"))
    assert error_of(path) == (f"{path}: frame 0 (line 7): ITEM: BOX BOUNDS: a bound that is "
                              "not a finite number")


def test_a_trajectory_cut_in_its_header_is_one_line_and_nothing_said_after(tmp_path,
                                                                              monkeypatch):
    pytest.importorskip("MDAnalysis")
    import gc
    import sys

    from holorender.formats.md import read_trajectory

    # MDAnalysis' DCDReader failed in __init__, then raised from __del__ when collected,
    # which Python printed (a traceback after the one-line error)
    said = []
    monkeypatch.setattr(sys, "unraisablehook", said.append)
    path = write(tmp_path, "cut.dcd", (SCENES / "tip125_tric_C36.dcd").read_bytes()[:50])
    with pytest.raises(InputError) as error:
        read_trajectory(SCENES / "tip125_tric_C36.psf", path)
    del error
    gc.collect()
    assert said == []


def test_pdb_and_mmcif_bad_inputs(tmp_path):
    packed = (SCENES / "4e43.pdb.gz").read_bytes()
    path = write(tmp_path, "cut.pdb.gz", packed[:len(packed) // 2])
    assert "truncated or corrupt" in error_of(path) or ":" in error_of(path)
    path = write(tmp_path, "plain.pdb.gz", b"ATOM not gzip")
    assert error_of(path) == f"{path}: not a gzip file"
    path = write(tmp_path, "junk.pdb", "hello\nworld\n")
    assert "no atoms" in error_of(path)
    path = write(tmp_path, "bad.cif", "data_x\nloop_\n_atom_site.id\n_atom_site.Cartn_x\n1 2 3\n")
    assert error_of(path).startswith(f"{path}:2: ")
    line = "ATOM      1  N   ALA A   1      11.104   6.134  -6.504  1.00  0.00           N\n"
    path = write(tmp_path, "nan.pdb", line.replace("  11.104", "     nan"))
    assert error_of(path).startswith(f"{path}:")


def test_xyz_crystal_poscar_and_gsd_bad_inputs(tmp_path):
    path = write(tmp_path, "short.xyz", "3\ncomment\nC 0 0 0\nH 1 0 0\n")
    assert error_of(path) == (f"{path}: frame 0 (line 5): says 3 atoms, the frame ends after 2 "
                              "(the file is truncated?)")
    path = write(tmp_path, "two.extxyz", "1\na\nC 0 0 0\nx\nb\nC 0 0 0\n")
    assert error_of(path) == f"{path}:4: frame 1: expected the number of atoms, got 'x'"
    path = write(tmp_path, "word.extxyz", "1\na\nC 0 zz 0\n")
    assert error_of(path).startswith(f"{path}: frame 0 (line 1): ")
    path = write(tmp_path, "nan.extxyz", "1\na\nC 0 nan 0\n")
    assert error_of(path) == (f"{path}: frame 0 (line 1): atom 1 has a position that is "
                              "not a finite number")
    # a Properties of more columns than the lines have (ASE looped over them for minutes)
    path = write(tmp_path, "wide.extxyz", "1\nProperties=species:S:1:pos:R:3:forces:R:"
                 "999999999999\nC 0 0 0 1 1 1\n")
    assert error_of(path) == (f"{path}: frame 0 (line 3): expected 1,000,000,000,003 columns "
                              "(the comment line's Properties), got 7")
    path = write(tmp_path, "cell.extxyz", '1\nLattice="nan 0 0 0 2 0 0 0 2"\nC 0 0 0\n')
    assert error_of(path) == (f"{path}: frame 0 (line 1): the cell has a value that is not a "
                              "finite number")
    poscar = (SCENES / "cristobalite.POSCAR").read_text()
    path = write(tmp_path, "big.POSCAR", poscar.replace("   8   4", "   100000000   4"))
    assert error_of(path) == (f"{path}:7: says 100,000,004 atoms, the file ends 14 lines "
                              "after (the file is truncated?)")
    path = write(tmp_path, "POSCAR", "not a poscar\n")
    assert error_of(path).startswith(f"{path}: ")
    path = write(tmp_path, "crystal.cif", "data_x\n_cell_length_a 3\n")
    assert error_of(path).startswith(f"{path}: ")
    path = write(tmp_path, "junk.gsd", "hello")
    assert error_of(path) == f"{path}: Not a GSD file"
    whole = (SCENES / "example_bonds.gsd").read_bytes()
    path = write(tmp_path, "cut.gsd", whole[:len(whole) // 2])
    assert error_of(path).startswith(f"{path}: ")


def test_lammps_frames_found_and_read_a_window_and_a_piece_at_a_time(tmp_path, monkeypatch):
    import mmap

    from holorender.formats import lammps

    rows = [(i + 1, 1 + i % 3, 0.001 * i, 0.5, 12.25 + i) for i in range(400)]
    text = "".join(dump(step, "id type x y z", rows) for step in range(3))
    path = write(tmp_path, "w.dump", text)
    whole = frames_of(path)
    # windows of a page (frames across them), pieces shorter than most lines (read on to a
    # line's end)
    monkeypatch.setattr(lammps, "_SCAN", mmap.PAGESIZE)
    monkeypatch.setattr(lammps, "_ARROW_PIECE", 16)
    pieces = frames_of(path)
    assert len(whole) == len(pieces) == 3 and len(text) > 3 * mmap.PAGESIZE
    for a, b in zip(whole, pieces):
        assert a.timestep == b.timestep
        np.testing.assert_array_equal(a.positions, b.positions)
        np.testing.assert_array_equal(a.ids, b.ids)
        assert a.types.tolist() == b.types.tolist()
    np.testing.assert_array_equal(pieces[2].positions[:, 2], [r[4] for r in rows])
    assert pieces[1].positions.flags.c_contiguous and pieces[1].positions.dtype == np.float64


def test_lammps_type_labels_longer_in_a_later_piece_are_read_whole(tmp_path, monkeypatch):
    from holorender.formats import lammps

    rows = [(i + 1, "C" if i < 200 else "Cl", 0.1 * i, 0.5, 1.0) for i in range(400)]
    path = write(tmp_path, "labels.dump", dump(0, "id type x y z", rows))
    assert sorted(set(frames_of(path)[0].types)) == ["C", "Cl"]
    monkeypatch.setattr(lammps, "_ARROW_PIECE", 64)  # (the first pieces' labels are "C")
    types = frames_of(path)[0].types
    assert types.tolist() == [row[1] for row in rows]


def test_type_colors_are_matplotlibs_palettes():
    import matplotlib

    from holorender.sources.atoms.elements import TAB10, TAB20, distinct

    np.testing.assert_array_equal(TAB10, matplotlib.colormaps["tab10"].colors)
    np.testing.assert_array_equal(TAB20, matplotlib.colormaps["tab20"].colors)
    for values in (np.array(list("31232"), str), np.array(["He", "H", "C", "H"]), np.array(["x"])):
        names, inverse = distinct(values)
        expected = np.unique(values, return_inverse=True)
        np.testing.assert_array_equal(names, expected[0])
        np.testing.assert_array_equal(inverse, expected[1])
