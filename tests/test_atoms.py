"""Atoms into spheres: element colors and radii from ASE's tables, coloring, hiding, bonds and
cells as lines of spheres, wrapping, frames, [[materials]] by element, type and chain, the
options' errors, the defaults of the field's pictures, and a molecule rendered end to end."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ase.build import bulk, molecule
from ase.data import covalent_radii, vdw_radii
from ase.data.colors import jmol_colors
from ase.io import write
from ase.neighborlist import natural_cutoffs, neighbor_list

import holorender as hr
from holorender.app.scene import ATOM_LOOK
from holorender.core.colors import srgb_to_linear
from holorender.core.spheres import MATERIAL_PRESETS
from holorender.errors import InputError
from holorender.renderer.passes import RenderResult
from holorender.sources.atoms import Atoms
from holorender.sources.atoms.bonds import (
    CELL_EDGES,
    bond_spheres,
    distance_bonds,
    wrap,
)
from holorender.sources.atoms.elements import VDW_PER_COVALENT
from holorender.sources.atoms.style import (
    BALL_SCALE,
    AtomOptions,
    material_groups,
    to_spheres,
)
from holorender.sources.geometry.primitives import frame_sphere_count, line_sphere_count
from holorender.sources.material_groups import MaterialGroup, apply_groups, read_groups

ROOT = Path(__file__).resolve().parents[1]


def of_ase(a, **extra) -> Atoms:
    """An :class:`Atoms` of an ASE structure (its cell where it is periodic)."""
    periodic = bool(a.pbc.any())
    return Atoms(a.positions.copy(), np.array(a.get_chemical_symbols()),
                 cell=np.array(a.cell) if periodic else None, pbc=a.pbc.copy(),
                 source=extra.pop("source", a.get_chemical_formula()), **extra)


def water() -> Atoms:
    return of_ase(molecule("H2O"), source="water")


def atom_spheres(atoms, **options):
    return to_spheres(atoms, AtomOptions(**options))


def one_atom_each(atoms, spheres, labels):
    """The spheres of the atoms themselves (the first len(atoms))."""
    assert np.array_equal(labels.owner[:len(atoms)], np.arange(len(atoms)))
    return spheres.colors[:len(atoms)], spheres.radii[:len(atoms)]


# --------------------------------------------------------------------------- tables
def test_atoms_are_colored_by_element_from_jmols_table_decoded_to_linear():
    atoms = of_ase(molecule("CH3CH2OH"))
    spheres, labels = atom_spheres(atoms)
    colors, _ = one_atom_each(atoms, spheres, labels)
    by = {e: colors[atoms.elements == e][0] for e in ("O", "C", "H")}
    assert by["O"][0] > 0.9 and by["O"][1:].max() < 0.05            # red
    assert np.ptp(by["C"]) < 1e-6 and 0.15 < by["C"][0] < 0.4      # gray
    assert by["H"].min() > 0.99                                     # white
    for e, z in (("O", 8), ("C", 6), ("H", 1)):
        assert np.allclose(by[e], srgb_to_linear(jmol_colors[z]), atol=1e-6)


def test_space_filling_radii_are_van_der_waals_or_covalent_or_one_radius():
    atoms = of_ase(molecule("CH3CH2OH"))
    c, h = (atoms.elements == "C"), (atoms.elements == "H")
    for how, table in (("vdw", vdw_radii), ("covalent", covalent_radii)):
        spheres, labels = atom_spheres(atoms, atom_radius=how)
        radii = one_atom_each(atoms, spheres, labels)[1]
        assert radii[c][0] / radii[h][0] == pytest.approx(table[6] / table[1], rel=1e-6)
    vdw = one_atom_each(atoms, *atom_spheres(atoms))[1]
    covalent = one_atom_each(atoms, *atom_spheres(atoms, atom_radius="covalent"))[1]
    assert vdw[c][0] == pytest.approx(1.7) and covalent[c][0] == pytest.approx(0.76)
    scaled = one_atom_each(atoms, *atom_spheres(atoms, atom_scale=0.5))[1]
    assert np.allclose(scaled, vdw / 2)
    assert np.allclose(one_atom_each(atoms, *atom_spheres(atoms, atom_radius=0.3))[1], 0.3)


def test_elements_without_a_van_der_waals_radius_get_their_covalent_one_scaled():
    assert np.isnan(vdw_radii[26])  # iron: ASE's table has none
    iron = of_ase(bulk("Fe", "bcc", a=2.87))
    radius = atom_spheres(iron, cell="off")[0].radii[0]
    assert radius == pytest.approx(covalent_radii[26] * VDW_PER_COVALENT, rel=1e-6)
    assert 1.3 < VDW_PER_COVALENT < 1.6


def test_particles_of_types_get_a_color_per_type_and_the_files_radius_else_their_spacing():
    positions = np.stack([np.arange(6) * 2.0, np.zeros(6), np.zeros(6)], axis=1)
    types = np.array(["1", "2", "1", "10", "2", "1"])
    atoms = Atoms(positions, types=types, source="dump")
    spheres, _ = atom_spheres(atoms)
    colors = spheres.colors
    for t in ("1", "2", "10"):
        assert np.ptp(colors[types == t], axis=0).max() == 0
    assert len({tuple(c) for c in colors}) == 3
    assert np.allclose(spheres.radii, 1.0)  # half the spacing of 2
    sized = Atoms(positions, types=types, radii=np.full(6, 0.3), source="dump")
    assert np.allclose(atom_spheres(sized)[0].radii, 0.3)
    with pytest.raises(InputError, match=r"^dump: atom_radius: vdw radii need elements"):
        atom_spheres(atoms, atom_radius="vdw")


# --------------------------------------------------------------------------- choosing atoms
def test_hide_leaves_out_hydrogen_water_and_named_elements():
    protein = of_ase(molecule("CH3CH2OH"))
    n = len(protein)
    both = Atoms(np.concatenate([protein.positions, water().positions + 5]),
                 np.concatenate([protein.elements, water().elements]),
                 labels={"residue": np.array(["EOH"] * n + ["HOH"] * 3)}, source="mix")
    for hide, left in (("hydrogen", ["C", "C", "O", "O"]), ("water", list(protein.elements)),
                       ("water,hydrogen", ["C", "C", "O"]), ("O", None)):
        spheres, labels = atom_spheres(both, hide=hide)
        shown = labels.values["element"]
        if left is None:
            assert "O" not in shown and len(shown) == len(both) - 2
        else:
            assert sorted(shown) == sorted(left)
        assert len(spheres) == len(shown)
    notes = []
    to_spheres(both, AtomOptions(hide="Xe"), notes.append)
    assert notes == ["mix: hide: no atom is Xe (as element)"]
    with pytest.raises(InputError, match="^mix: hide: every atom is hidden"):
        atom_spheres(both, hide="C,H,O")


def test_recolor_by_element_and_by_type():
    spheres, labels = atom_spheres(water(), atom_colors="O=0,0,1,H=#ff0000")
    colors = one_atom_each(water(), spheres, labels)[0]
    assert np.allclose(colors[water().elements == "O"], [0, 0, 1])
    assert np.allclose(colors[water().elements == "H"], [1, 0, 0])
    typed = Atoms(np.eye(3) * 3, types=np.array(["1", "2", "2"]), source="dump")
    colors = atom_spheres(typed, atom_colors="2=0.5,0.5,0.5")[0].colors
    assert np.allclose(colors[1:], 0.5) and not np.allclose(colors[0], 0.5)


def test_color_by_chain_and_by_a_property_through_a_colormap_and_its_range():
    import matplotlib

    positions = np.stack([np.arange(4) * 4.0, np.zeros(4), np.zeros(4)], axis=1)
    atoms = Atoms(positions, np.array(["C"] * 4), labels={"chain": np.array(list("AABB"))},
                  properties={"b_factor": np.array([10.0, 20.0, 30.0, 40.0])}, source="pdb")
    colors = atom_spheres(atoms, atom_color_by="chain")[0].colors
    assert np.allclose(colors[0], colors[1]) and np.allclose(colors[2], colors[3])
    assert not np.allclose(colors[0], colors[2])
    ramp = matplotlib.colormaps["coolwarm"]  # b_factor's default
    colors = atom_spheres(atoms, atom_color_by="b_factor")[0].colors
    assert np.allclose(colors[0], srgb_to_linear(ramp(0.0)[:3]), atol=1e-6)
    assert np.allclose(colors[3], srgb_to_linear(ramp(1.0)[:3]), atol=1e-6)
    colors = atom_spheres(atoms, atom_color_by="b_factor", atom_colormap="viridis",
                          atom_color_range="20,30")[0].colors
    viridis = matplotlib.colormaps["viridis"]
    assert np.allclose(colors[:2], srgb_to_linear(viridis(0.0)[:3]), atol=1e-6)  # clipped
    assert np.allclose(colors[2:], srgb_to_linear(viridis(1.0)[:3]), atol=1e-6)
    with pytest.raises(InputError, match=r"^pdb: atom_color_by: it has no 'charge' "
                                         r"\(it has: element, chain, b_factor\)"):
        atom_spheres(atoms, atom_color_by="charge")
    # a property that is NaN at every atom has no range to color over: one line, not black
    # atoms under a legend of no ticks; the range is the finite values' (an infinite one
    # at its end, NaN the colormap's bad color)
    atoms.properties["q"] = np.array([np.nan, np.inf, np.nan, -np.inf])
    with pytest.raises(InputError, match=r"^pdb: atom_color_by: q is not a finite number at "
                                         r"any of its 4 atoms$"):
        atom_spheres(atoms, atom_color_by="q")
    atoms.properties["q"] = np.array([np.inf, 1.0, 2.0, 3.0])
    spheres, labels = atom_spheres(atoms, atom_color_by="q")
    viridis = [srgb_to_linear(matplotlib.colormaps["viridis"](t)[:3]) for t in (0.0, 0.5, 1.0)]
    assert np.allclose(spheres.colors, [viridis[2], viridis[0], viridis[1], viridis[2]],
                       atol=1e-6)
    assert labels.key.span == (1.0, 3.0)
    bare = Atoms(positions, source="arrays")
    with pytest.raises(InputError, match=r"^arrays: atom_color_by: it has no 'q' \(it has: "
                                         r"no elements, types, labels or properties\)$"):
        atom_spheres(bare, atom_color_by="q")


# --------------------------------------------------------------------------- bonds and cells
@pytest.mark.parametrize("structure, bonds", [
    (molecule("H2O"), 2), (molecule("CH3CH2OH"), 8), (molecule("C6H6"), 12),
    (bulk("NaCl", "rocksalt", a=5.64, cubic=True), 24),        # 8 atoms, 6 neighbours
    (bulk("Si", "diamond", a=5.43, cubic=True), 16),           # 8 atoms, 4 neighbours
    (bulk("Cu", "fcc", a=3.6), 6),                              # one atom, its 12 images
    (bulk("Si", "diamond", a=5.43).repeat((2, 1, 3)), 24)])     # a triclinic cell
def test_bonds_by_distance_follow_ases_covalent_rule(structure, bonds):
    atoms = of_ase(structure)
    radii = covalent_radii[structure.numbers]
    pairs, vectors = distance_bonds(atoms.positions, radii, 1.2, atoms.cell, atoms.origin,
                                    atoms.pbc)
    assert len(pairs) == bonds
    assert (pairs[:, 0] <= pairs[:, 1]).all()
    i, j, d = neighbor_list("ijd", structure, natural_cutoffs(structure, mult=1.2),
                            self_interaction=False)
    assert len(i) == 2 * bonds
    assert np.allclose(np.sort(np.linalg.norm(vectors, axis=1)), np.sort(d)[::2])


def test_bonds_are_lines_of_spheres_split_at_their_midpoints():
    for d, quality, radius in ((1.0, 4.0, 0.1), (1.5, 1.0, 0.2), (2.3, 2.5, 0.05)):
        positions = np.array([[0.0, 0, 0], [d, 0, 0]])
        pairs, vectors = np.array([[0, 1]]), np.array([[d, 0, 0]])
        centers, atom = bond_spheres(positions, pairs, vectors, quality, radius)
        # the line primitive's spheres less the two at the atoms' centers
        assert len(centers) == line_sphere_count(positions[:1], positions[1:], quality,
                                                 radius) - 2
        assert len(np.unique(centers.round(9), axis=0)) == len(centers)
        assert (centers[atom == 0, 0] < d / 2 + 1e-9).all()
        assert (centers[atom == 1, 0] >= d / 2 - 1e-9).all()
    spheres, labels = atom_spheres(water(), atom_style="ball-and-stick", atom_colors="H=0,1,0")
    bond = labels.owner >= 0
    bond[:3] = False
    o = water().elements == "O"
    for sphere in np.nonzero(bond)[0]:  # each half in its atom's color
        assert np.allclose(spheres.colors[sphere], [0, 1, 0] if not o[labels.owner[sphere]]
                           else spheres.colors[np.nonzero(o)[0][0]])


def test_auto_bonds_are_the_files_and_those_by_distance_each_once():
    atoms = of_ase(molecule("CH3CH2OH"))
    far = int(np.argmax(np.linalg.norm(atoms.positions - atoms.positions[0], axis=1)))
    listed = Atoms(atoms.positions, atoms.elements, bonds=np.array([[0, far], [1, 0]]),
                   source="pdb")  # one bond no distance finds, one it finds too
    by_distance = distance_bonds(atoms.positions, covalent_radii[molecule("CH3CH2OH").numbers],
                                 1.2)[0].tolist()
    assert [0, 1] in by_distance and [0, far] not in by_distance
    count = {how: len(atom_spheres(listed, atom_style="ball-and-stick", bonds=how,
                                   bond_radius=0.1)[0]) - len(listed)
             for how in ("auto", "file", "distance")}
    p = atoms.positions
    long_bond = line_sphere_count(p[[0]], p[[far]], 4.0, 0.1) - 2
    assert count["file"] == long_bond + line_sphere_count(p[[0]], p[[1]], 4.0, 0.1) - 2
    assert count["auto"] == count["distance"] + long_bond


def test_a_bond_across_a_periodic_face_is_two_halves_each_from_its_atom_out():
    cell = np.eye(3) * 10.0
    atoms = Atoms(np.array([[0.5, 5, 5], [9.6, 5, 5]]), np.array(["C", "C"]), cell=cell,
                  pbc=np.ones(3, bool), source="box")
    spheres, labels = atom_spheres(atoms, atom_style="ball-and-stick", cell="off")
    x, owner = spheres.centers[2:, 0], labels.owner[2:]
    assert (owner == 0).any() and (owner == 1).any()
    # each half ends at the midpoint with the other atom's image, 0.45 beyond its face,
    # and none crosses the cell
    assert ((x[owner == 0] >= 0.05 - 1e-5) & (x[owner == 0] < 0.5)).all()
    assert ((x[owner == 1] > 9.6) & (x[owner == 1] <= 10.05 + 1e-5)).all()


def test_the_cells_twelve_edges_are_a_frame_of_spheres():
    crystal = of_ase(bulk("NaCl", "rocksalt", a=5.64, cubic=True))
    spheres, labels = atom_spheres(crystal, cell_radius=0.05, bond_quality=2)
    edge = labels.owner == -1
    corners = (((np.arange(8)[:, None] >> np.arange(3)) & 1) * 5.64).astype(float)
    assert edge.sum() == frame_sphere_count(corners, CELL_EDGES, 2, 0.05)
    assert len(CELL_EDGES) == 12
    on_edges = spheres.centers[edge]
    # every sphere on an edge: two of its coordinates are 0 or a
    at_faces = np.isclose(on_edges, 0, atol=1e-5) | np.isclose(on_edges, 5.64, atol=1e-5)
    assert (at_faces.sum(axis=1) >= 2).all()
    assert np.allclose(spheres.radii[edge], 0.05)
    assert atom_spheres(crystal, cell="off")[1].owner.min() == 0
    with pytest.raises(InputError, match=r"^water: cell: it has no cell"):
        atom_spheres(water(), cell="on")
    # a macromolecule's crystal cell is not drawn unless asked
    protein = Atoms(crystal.positions, crystal.elements, cell=crystal.cell, pbc=crystal.pbc,
                    labels={"chain": np.array(["A"] * len(crystal))}, source="pdb")
    assert atom_spheres(protein)[1].owner.min() == 0
    assert atom_spheres(protein, cell="on")[1].owner.min() == -1


def test_atoms_are_wrapped_into_a_periodic_cell_along_its_periodic_axes():
    cell = np.array([[4.0, 0, 0], [1.0, 4.0, 0], [0, 0, 4.0]])
    positions = np.array([[5.0, 1.0, -1.0], [1.0, 1.0, 1.0]])
    pbc = np.array([True, True, False])
    moved = wrap(positions, cell, np.zeros(3), pbc)
    assert np.allclose(moved[0], [1.0, 1.0, -1.0])
    assert (moved[1] == positions[1]).all()  # inside: exactly as it was
    # every atom inside: the positions as they are; on the far face (fractional 1): moved
    # to the near one
    inside = np.array([[0.1, 0.3, 0.7], [3.9, 3.3, 9.0]])
    assert (wrap(inside, cell, np.zeros(3), pbc) == inside).all()
    assert np.allclose(wrap(np.array([[4.0, 0.0, 0.0]]), np.diag([4.0, 4, 4]), np.zeros(3),
                            pbc), 0)
    atoms = Atoms(positions, np.array(["Ar", "Ar"]), cell=cell, pbc=pbc, source="box")
    assert np.allclose(atom_spheres(atoms, cell="off")[0].centers[:2], moved)
    assert np.allclose(atom_spheres(atoms, cell="off", wrap=False)[0].centers[:2], positions)


def test_repeat_makes_a_supercell_whose_file_bonds_join_the_copies():
    cell = np.diag([10.0, 4.0, 4.0])
    atoms = Atoms(np.array([[0.5, 1, 1], [9.5, 1, 1]]), np.array(["C", "C"]), cell=cell,
                  pbc=np.ones(3, bool), bonds=np.array([[0, 1]]),
                  labels={"chain": np.array(["A", "B"])}, source="chain",
                  attributes={"time": 2.5})
    block = atoms.repeat((2, 1, 3))
    assert block.attributes == {"time": 2.5} == atoms.subset([1]).attributes
    assert len(block) == 12 and np.allclose(block.cell, np.diag([20.0, 4.0, 12.0]))
    assert list(block.labels["chain"][:4]) == ["A", "B", "A", "B"]
    assert np.allclose(block.positions[2], [0.5, 1, 5]) and np.allclose(block.positions[6],
                                                                         [10.5, 1, 1])
    # the bond crosses the face x = 0: each atom 0 joins the copy of atom 1 behind it,
    # across the block's face or between the copies, never the one in its own copy
    assert len(block.bonds) == 6
    joined = {tuple(sorted(block.positions[b][:, 0].round(6))) for b in block.bonds}
    assert joined == {(0.5, 19.5), (9.5, 10.5)}
    spheres, labels = atom_spheres(atoms, repeat="2,1,3", cell="off", bonds="file",
                                   atom_style="ball-and-stick")
    assert (labels.owner[12:] >= 0).all() and len(spheres) > 12
    with pytest.raises(InputError, match="^water: repeat: it has no cell"):
        atom_spheres(water(), repeat="2,2,2")
    with pytest.raises(InputError, match=r"^repeat: must be three whole numbers >= 1"):
        AtomOptions(repeat="2,0,1")


# --------------------------------------------------------------------------- material groups
def test_material_groups_pick_atoms_by_element_type_and_chain_with_their_half_bonds():
    atoms = Atoms(water().positions, water().elements, types=np.array(["1", "2", "2"]),
                  labels={"chain": np.array(["A", "A", "B"])}, source="w")
    spheres, labels = atom_spheres(atoms, atom_style="ball-and-stick")
    mine = labels.owner
    glass, metal = MATERIAL_PRESETS.index("glass"), MATERIAL_PRESETS.index("metal")
    groups = read_groups([{"element": "O", "material": "glass"},
                          {"type": 2, "chain": ["B"], "material": "metal"}],
                         lambda i, k: f"w.toml: [[materials]] {i + 1}: {k}", "w.toml")
    out = apply_groups(spheres, groups, "matte", "w", labels=labels)
    assert (out.material[mine == 0] == glass).all()
    assert (out.material[mine == 2] == metal).all()          # type 2 and chain B
    assert (out.material[mine == 1] == MATERIAL_PRESETS.index("matte")).all()
    assert (mine[3:] >= 0).all() and (out.material[3:][mine[3:] == 0] == glass).all()
    by_list = apply_groups(spheres, [MaterialGroup(element=("O", "H"), opacity=0.5)], "matte",
                           "w", labels=labels)
    assert np.allclose(by_list.opacity, 0.5)
    from_flag = material_groups(AtomOptions(atom_materials="H=metal"))
    assert (apply_groups(spheres, from_flag, "matte", "w", labels=labels
                         ).material[mine == 1] == metal).all()
    notes = []
    apply_groups(spheres, [MaterialGroup(element=("Fe",), material="metal")], "matte", "w",
                 notes.append, labels)
    assert notes == ["w: [[materials]] 1: no sphere has element Fe"]
    with pytest.raises(InputError, match=r"^w: \[\[materials\]\] 1: element: the source has "
                                         r"spheres of no atoms"):
        apply_groups(spheres, [MaterialGroup(element=("O",), material="metal")], "matte", "w")
    typed = Atoms(water().positions, types=np.array(["1", "2", "2"]), source="dump")
    spheres, labels = atom_spheres(typed)
    with pytest.raises(InputError, match=r"^d: \[\[materials\]\] 1: chain: the source has "
                                         r"atoms of no chains"):
        apply_groups(spheres, [MaterialGroup(chain=("A",), opacity=0.5)], "matte", "d",
                     labels=labels)


# --------------------------------------------------------------------------- files and the app
@pytest.fixture
def ethanol_file(tmp_path):
    path = tmp_path / "ethanol.xyz"
    write(path, molecule("CH3CH2OH"))
    return path


def test_scene_files_atoms_tables_groups_by_element_and_the_fields_look(tmp_path, ethanol_file):
    toml = tmp_path / "ethanol.toml"
    toml.write_text('source = "ethanol.xyz"\nspp = 8\n[atoms]\natom_style = "ball-and-stick"\n'
                    'hide = ["H"]\n[[materials]]\nelement = "O"\nemission = 2\n')
    scene = hr.load_scene(toml)
    assert scene.atoms.atom_style == "ball-and-stick" and scene.atoms.hide == ("H",)
    assert {k: scene.settings.values()[k] for k in ATOM_LOOK} == ATOM_LOOK
    spheres = scene.spheres()
    assert spheres.radii.max() == pytest.approx(1.7 * BALL_SCALE)
    glowing = spheres.emission.max(axis=1) > 0
    assert glowing.any() and np.allclose(spheres.colors[glowing][0], spheres.colors[glowing][-1])
    assert hr.load_scene(ethanol_file, look="holodeck").settings.background == "environment"
    assert hr.load_scene(toml, background="#000000").settings.background == (0, 0, 0)
    assert hr.load_scene(ROOT / "scenes" / "palm.toml").settings.background == "environment"


def test_frames_by_index_and_one_line_past_the_end(tmp_path):
    path = tmp_path / "three.xyz"
    frames = [molecule("H2O") for _ in range(3)]
    for k, f in enumerate(frames):
        f.positions += k * 10.0
    write(path, frames)
    first = hr.load_spheres(path)
    last = hr.load_spheres(path, frame=-1)
    assert np.allclose(last.centers - first.centers, 20.0, atol=1e-5)
    assert np.allclose(hr.load_spheres(path, frame=1).centers - first.centers, 10.0, atol=1e-5)
    with pytest.raises(InputError) as error:
        hr.load_scene(path, frame=3).spheres()
    assert str(error.value) == f"{path}: frame 3: it holds 3 frames (0 to 2)"
    with pytest.raises(InputError, match=r"unknown atoms setting 'spp'"):
        hr.load_spheres(path, spp=4)
    with pytest.raises(InputError, match=r"palm\.scf: frame: options are for molecule"):
        hr.load_spheres(ROOT / "scenes" / "palm.scf", frame=1)
    assert len(hr.load_spheres(ROOT / "scenes" / "palm.scf")) > 0


def test_bad_atom_options_are_one_line_naming_the_key_or_flag(tmp_path, ethanol_file):
    toml = tmp_path / "bad.toml"
    toml.write_text('source = "ethanol.xyz"\n[atoms]\natom_radius = "huge"\n')
    with pytest.raises(InputError, match=r"bad\.toml: \[atoms\] atom_radius: must be auto, "
                                         r"vdw, covalent, file or a number > 0, got 'huge'"):
        hr.load_scene(toml)
    toml.write_text('source = "ethanol.xyz"\n[atoms]\nbondz = "file"\n')
    with pytest.raises(InputError, match=r"bad\.toml: unknown atoms setting 'bondz'"):
        hr.load_scene(toml)
    with pytest.raises(InputError, match=r"^atom_colors: must be NAME=R,G,B pairs"):
        AtomOptions(atom_colors="O=red")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for flags, said in ((["--atom-style", "cartoon"], "--atom-style: must be one of spacefill, "
                                                     "ball-and-stick, sticks, got 'cartoon'"),
                        (["--frame", "9"], f"{ethanol_file}: frame 9: it holds 1 frame "
                                           "(0 to 0)"),
                        (["--bonds", "file"], f"{ethanol_file}[0]: bonds: it lists no "
                                              "bonds (use distance)")):
        run = subprocess.run([sys.executable, "-m", "holorender", "render", str(ethanol_file),
                              "-o", str(tmp_path / "x.png"), "--width", "8", "--height", "6",
                              "--spp", "1", *flags], capture_output=True, text=True, env=env,
                             timeout=600)
        assert run.returncode == 2, run.stderr
        assert said in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr


def test_render_results_show_inline_in_notebooks_as_png():
    rgb = np.zeros((4, 6, 3), np.float32)
    rgb[..., 0] = 1.0
    png = RenderResult(rgb, None)._repr_png_()
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    from io import BytesIO

    from PIL import Image
    image = np.asarray(Image.open(BytesIO(png)))
    assert image.shape == (4, 6, 3) and (image[..., 0] == 255).all() and image[..., 1:].max() == 0


def test_a_real_molecule_renders_with_its_oxygen_red_on_white():
    result = hr.render(ROOT / "scenes" / "1yjp.cif", width=64, height=48, spp=4,
                       progress=False)
    png = result._repr_png_()
    assert png.startswith(b"\x89PNG")
    rgb = result.rgb
    corners = np.concatenate([rgb[:3, :3].reshape(-1, 3), rgb[-3:, -3:].reshape(-1, 3)])
    assert np.allclose(corners, 1.0, atol=1e-3)                   # the white background
    red = (rgb[..., 0] > 0.05) & (rgb[..., 0] > 5 * rgb[..., 1:].max(axis=2))
    gray = (np.ptp(rgb, axis=2) < 0.02) & (rgb.mean(axis=2) < 0.5)
    assert red.sum() > 10 and gray.sum() > 10                     # oxygen and carbon


def test_bonds_across_periodic_faces_of_a_slab_open_along_one_axis():
    slab = bulk("Cu", "fcc", a=3.6, cubic=True).repeat((2, 2, 2))
    slab.pbc = [True, True, False]
    slab.positions[:, 2] += 20.0  # beyond the cell along the open axis
    atoms = of_ase(slab)
    pairs, _ = distance_bonds(atoms.positions, covalent_radii[slab.numbers], 1.2, atoms.cell,
                              atoms.origin, atoms.pbc)
    i, _, _ = neighbor_list("ijd", slab, natural_cutoffs(slab, mult=1.2))
    assert len(pairs) == len(i) // 2 > 0


def test_scene_file_groups_by_chain_and_type_on_real_files(tmp_path):
    from holorender import formats

    protein = formats.read(ROOT / "scenes" / "4e43.pdb.gz")[1][0]
    chain_b = int((protein.labels["chain"] == "B").sum())
    toml = tmp_path / "protein.toml"
    toml.write_text(f'source = "{ROOT / "scenes" / "4e43.pdb.gz"}"\n'
                    '[[materials]]\nchain = "B"\nopacity = 0.5\n')
    spheres = hr.load_scene(toml).spheres()
    assert len(spheres) == len(protein) and (spheres.opacity == 0.5).sum() == chain_b > 0
    liquid = formats.read(ROOT / "scenes" / "lj.dump")[1][0]
    toml.write_text(f'source = "{ROOT / "scenes" / "lj.dump"}"\n'
                    '[[materials]]\ntype = 2\nmaterial = "metal"\n')
    spheres = hr.load_scene(toml).spheres()
    metal = spheres.material == MATERIAL_PRESETS.index("metal")
    assert metal.sum() == (liquid.types == "2").sum() > 0
    spheres = hr.load_scene(ROOT / "scenes" / "lj.dump", atom_materials="1=glass").spheres()
    assert (spheres.material == MATERIAL_PRESETS.index("glass")).sum() == \
        (liquid.types == "1").sum()


def test_the_spherize_command_takes_atom_flags(tmp_path):
    out = tmp_path / "peptide.scf"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    run = subprocess.run([sys.executable, "-m", "holorender", "spherize",
                          str(ROOT / "scenes" / "1yjp.cif"), "-o", str(out), "--hide", "water",
                          "--atom-radius", "0.5", "-q"], capture_output=True, text=True,
                         env=env, timeout=600)
    assert run.returncode == 0, run.stderr
    spheres = hr.load_spheres(out)
    assert len(spheres) == 59 and np.allclose(spheres.radii, 0.5)  # 66 atoms less 7 waters


def test_a_saved_view_keeps_the_atom_options(tmp_path):
    from holorender.view.viewer import Viewer

    scene = hr.load_scene(ROOT / "scenes" / "1yjp.cif", width=32, height=24, spp=1,
                          atom_style="ball-and-stick", hide="water", atom_colors="O=0,0,1",
                          atom_materials="N=metal", atom_color_range="1,2")
    viewer = Viewer(scene, lambda message: None)
    path = viewer.save_view(viewer.new_view(), tmp_path / "view.toml")
    assert "[atoms]" in path.read_text()
    again = hr.load_scene(path)
    assert again.atoms == scene.atoms
    assert np.array_equal(again.spheres().colors, scene.spheres().colors)
