"""Sources held in memory (issue 30, item 1): the objects of ASE, MDAnalysis, gemmi, OVITO
and NumPy, taken wherever a file's path is, read into the Atoms a file's reader gives, the
[atoms] options applied as to a file; objects of other kinds a one-line error; and no
holorender import loading any of those libraries.

Every object is a real one, made by its library (ase.build, MDAnalysis from the repo's PSF
and DCD and from its own constructors, gemmi.read_structure, OVITO pipelines with
modifiers that color the particles). OVITO is pip's ``ovito`` (the test extra); it runs in
one process with Mitsuba and Dr.Jit, imported before or after them (tested here).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import holorender as hr
from holorender.core.colors import srgb_to_linear
from holorender.errors import InputError
from holorender.formats.pdb import read_macromolecule
from holorender.sources.atoms.elements import atomic_numbers_of, element_colors, \
    element_radii

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
PSF, DCD = SCENES / "tip125_tric_C36.psf", SCENES / "tip125_tric_C36.dcd"
TINY = dict(width=32, height=24, spp=2, progress=False)
LIBRARIES = ("ase", "MDAnalysis", "gemmi", "ovito")


def quiet(message):
    pass


def one_line(error) -> str:
    text = str(error.value)
    assert "\n" not in text and "Traceback" not in text
    return text


def cell_edges(spheres, atoms: int) -> int:
    return len(spheres) - atoms


# ------------------------------------------------------------------------------------- ASE
@pytest.fixture
def copper():
    ase_build = pytest.importorskip("ase.build")
    atoms = ase_build.bulk("Cu", "fcc", a=3.61, cubic=True).repeat((2, 2, 2))  # 32 atoms
    atoms.info.update(energy=-3.5, comment="relaxed", stress=np.zeros(6))
    atoms.set_initial_charges(np.linspace(-1, 1, len(atoms)))
    atoms.new_array("site", np.array(["corner", "face"] * 16))
    return atoms


def test_an_ase_atoms_is_read_by_its_own_attributes(copper):
    scene = hr.load_scene(copper)
    assert scene.given == "ase.Atoms (32 atoms)" and scene.name == "atoms"
    assert scene.settings.background == (1.0, 1.0, 1.0)  # the look of atoms, as a file's
    atoms = scene.frames()[0]
    assert atoms.elements.tolist() == ["Cu"] * 32 and atoms.pbc.all()
    assert np.allclose(atoms.positions, copper.positions) and np.allclose(atoms.cell,
                                                                          copper.cell)
    assert atoms.properties["initial_charges"][[0, -1]].tolist() == [-1, 1]
    assert atoms.labels["site"][:2].tolist() == ["corner", "face"]
    # info: its numbers and words as the frame's attributes (the stress array left out)
    assert atoms.attributes == {"energy": -3.5, "comment": "relaxed"}
    # (a cell of 32 atoms is a crystal: ball-and-stick with its boundary atoms by default)
    spheres = hr.load_spheres(copper, atom_style="spacefill", boundary=False)
    cu = atomic_numbers_of(np.array(["Cu"]))
    assert cell_edges(spheres, 32) > 0  # a periodic cell is drawn, as for a file's crystal
    assert np.allclose(spheres.radii[:32], element_radii(cu, "vdw")[0])
    assert np.allclose(spheres.colors[:32], element_colors(cu)[0], atol=1e-6)


def test_the_atom_options_apply_to_an_ase_atoms_as_to_a_file(copper):
    colored = hr.load_spheres(copper, atom_color_by="initial_charges", cell="off",
                              atom_style="spacefill", boundary=False)
    assert len(colored) == 32 and len(np.unique(colored.colors, axis=0)) > 10
    supercell = hr.load_spheres(copper, repeat="2,1,1", cell="off",
                                atom_style="ball-and-stick", boundary=False)
    assert np.sum(supercell.radii == supercell.radii.max()) == 64  # the atoms, then bonds
    assert len(supercell) > 64
    with pytest.raises(InputError) as error:
        hr.load_spheres(copper, atom_color_by="charge")
    assert one_line(error) == ("ase.Atoms (32 atoms): atom_color_by: it has no 'charge' (it "
                               "has: element, site, initial_charges)")
    with pytest.raises(InputError) as error:
        hr.load_spheres(copper, atom_stlye="sticks")
    assert one_line(error).startswith("ase.Atoms (32 atoms): unknown atoms setting "
                                      "'atom_stlye'")


def test_an_ase_calculators_results_per_atom_are_told_by_ases_table(copper):
    """A 3-atom water's dipole (3,) is the molecule's, not one value an atom; a tensor an
    atom (N, 3, 3) is nine properties that select and color as any other."""
    from ase.build import molecule
    from ase.calculators.singlepoint import SinglePointCalculator

    water = molecule("H2O")
    water.calc = SinglePointCalculator(water, energy=-14.2, dipole=np.array([0.0, 0.0, 0.4]),
                                       forces=np.zeros((3, 3)), charges=[-0.8, 0.4, 0.4])
    atoms = hr.load_scene(water).frames()[0]
    assert sorted(atoms.properties) == ["charges", "forces_x", "forces_y", "forces_z"]
    assert atoms.attributes == {"energy": -14.2}
    copper.new_array("born", np.arange(32 * 9, dtype=float).reshape(32, 3, 3))
    atoms = hr.load_scene(copper).frames()[0]
    assert [f"born_{k}" in atoms.properties for k in range(9)] == [True] * 9
    assert atoms.properties["born_4"][1] == 13.0
    assert len(hr.load_spheres(copper, select="born_0 >= 9 * 16", atom_style="spacefill",
                               boundary=False, cell="off")) == 16


def test_a_list_of_ase_atoms_and_an_ase_trajectory_are_frames(copper, tmp_path):
    from ase.io import Trajectory

    moved = [copper.copy() for _ in range(3)]
    for k, atoms in enumerate(moved):
        atoms.positions += 0.1 * k
        atoms.info["time"] = 10.0 * k
    scene = hr.load_scene(moved, frame=-1)
    assert scene.given == "a list of 3 ase.Atoms"
    last = scene.frames()[2]
    assert last.attributes["time"] == 20.0 and last.source == "a list of 3 ase.Atoms[2]"
    assert np.allclose(hr.load_spheres(moved, frame=-1, cell="off").centers,
                       moved[2].positions, atol=1e-5)
    with Trajectory(tmp_path / "cu.traj", "w") as writer:
        for atoms in moved:
            writer.write(atoms)
    with Trajectory(tmp_path / "cu.traj") as trajectory:
        frames = hr.load_scene(trajectory).frames()
        assert len(frames) == 3 and frames.source == "ase.io.Trajectory (3 frames)"
        assert np.allclose(frames[1].positions, moved[1].positions)
    with pytest.raises(InputError) as error:
        hr.load_spheres(moved, frame=3)
    assert one_line(error) == "a list of 3 ase.Atoms: frame 3: it holds 3 frames (0 to 2)"


def test_an_ase_atoms_renders_its_oxygen_red_on_white():
    from ase.build import molecule

    result = hr.render(molecule("H2O"), width=48, height=36, spp=4, progress=False)
    rgb = np.clip(result.rgb, 0, 1)
    corner = rgb[:4, :4].reshape(-1, 3).mean(axis=0)
    assert np.all(corner > 0.9)  # the white of atoms' figures
    red = (rgb[..., 0] > 2 * rgb[..., 1]) & (rgb[..., 0] > 0.2)  # the oxygen
    assert red.sum() > 0.05 * red.size


def test_a_position_that_is_not_a_number_is_one_line(copper):
    copper.positions[5] = np.nan
    with pytest.raises(InputError) as error:
        hr.load_spheres(copper)
    assert one_line(error) == ("ase.Atoms (32 atoms): atoms: atom 6 has a position that is "
                               "not a finite number")
    copper.positions[5] = 0
    copper.cell[1, 1] = np.nan  # (was drawn: a cell of NaN edges)
    with pytest.raises(InputError) as error:
        hr.load_spheres(copper)
    assert one_line(error) == ("ase.Atoms (32 atoms): atoms: the cell has a value that is not "
                               "a finite number")


# ------------------------------------------------------------------------------ MDAnalysis
@pytest.fixture
def universe():
    mda = pytest.importorskip("MDAnalysis")
    return mda.Universe(str(PSF), str(DCD))


def test_an_mdanalysis_universe_shows_its_current_frame_and_is_left_there(universe):
    universe.trajectory[4]
    scene = hr.load_scene(universe)
    assert scene.given == ("MDAnalysis Universe of tip125_tric_C36.psf (375 atoms, "
                           "10 frames)") and scene.name == "tip125_tric_C36"
    frames = scene.frames()
    assert len(frames) == 10 and frames.current == 4
    shown = hr.load_spheres(universe, wrap=False)
    assert np.allclose(shown.centers[:375], universe.atoms.positions, atol=1e-4)
    seventh = frames[7]
    assert universe.trajectory.ts.frame == 4  # reading another frame put it back
    assert seventh.attributes["frame"] == 7 and seventh.attributes["time"] > 0
    assert not np.allclose(seventh.positions, frames[4].positions)
    assert seventh.elements[:3].tolist() == ["O", "H", "H"]  # guessed from OH2, H1, H2
    assert seventh.labels["atom_name"][:3].tolist() == ["OH2", "H1", "H2"]
    assert seventh.labels["residue"][0] == "TIP3" and seventh.labels["chain"][0] == "SOLV"
    assert {"charge", "mass", "residue_number"} <= set(seventh.properties)
    assert seventh.bonds.shape == (375, 2) and seventh.cell.shape == (3, 3)
    # the frame option still picks any frame, and the film reads them in order
    assert np.allclose(hr.load_scene(universe, frame=0).frames()[0].positions,
                       universe.trajectory[0].positions, atol=1e-6)


def test_a_universe_moved_in_memory_is_shown_and_left_as_the_user_holds_it(universe):
    """Positions changed in memory (a translate, a centering) are what the frame shows,
    and are still there after other frames are read: no frame is read again from its
    file over them; the timestep is the object it was, and iteration goes on from there."""
    universe.trajectory[3]
    timestep = universe.trajectory.ts
    universe.atoms.translate([100.0, 0.0, 0.0])
    moved = universe.atoms.positions.copy()
    shown = hr.load_spheres(universe, wrap=False)
    assert np.allclose(shown.centers[:375], moved, atol=1e-3)
    frames = hr.load_scene(universe).frames()
    assert not np.allclose(frames[7].positions, moved, atol=1)
    assert np.allclose(frames[3].positions, moved)
    assert universe.trajectory.ts is timestep and timestep.frame == 3
    assert np.allclose(universe.atoms.positions, moved)
    assert universe.trajectory.next().frame == 4


def test_an_atomgroup_keeps_its_atoms_and_the_bonds_between_them(universe):
    oxygens = universe.select_atoms("name OH2")
    scene = hr.load_scene(oxygens, atom_style="ball-and-stick")
    assert scene.given == ("MDAnalysis AtomGroup of tip125_tric_C36.psf (125 of 375 atoms, "
                           "10 frames)")
    atoms = scene.frames()[0]
    assert len(atoms) == 125 and len(atoms.bonds) == 0  # no O-O bonds in water
    first_water = universe.residues[0].atoms
    # (the PSF's rigid TIP3P water lists its H-H bond too)
    assert np.array_equal(hr.load_scene(first_water).frames()[0].bonds,
                          [[0, 1], [0, 2], [1, 2]])
    spheres = hr.load_spheres(first_water, atom_style="ball-and-stick", cell="off")
    assert len(spheres) > 3  # three balls and the bonds between them
    # an updating selection: the atoms it holds when read, in every frame
    right = universe.select_atoms("prop x > 0", updating=True)
    frames = hr.load_scene(right).frames()
    assert len(frames[0]) == len(frames[9]) == len(right)


def test_a_universe_made_in_mdanalysis_gives_its_b_factors_chains_and_bonds():
    mda = pytest.importorskip("MDAnalysis")
    u = mda.Universe.empty(4, n_residues=2, atom_resindex=[0, 0, 1, 1], trajectory=True)
    for attr, values in (("names", ["N", "CA", "O", "C"]), ("elements", ["N", "C", "O", "C"]),
                         ("tempfactors", [10.0, 20.0, 30.0, 40.0]),
                         ("resnames", ["GLY", "HOH"]), ("chainIDs", ["A", "A", "B", "B"]),
                         ("occupancies", [1.0, 0.5, 1.0, 1.0])):
        u.add_TopologyAttr(attr, values)
    u.add_bonds([(0, 1), (2, 3)])
    u.atoms.positions = [[0, 0, 0], [1.45, 0, 0], [5, 0, 0], [6.2, 0, 0]]
    atoms = hr.load_scene(u).frames()[0]
    assert atoms.properties["b_factor"].tolist() == [10, 20, 30, 40]
    assert atoms.labels["chain"].tolist() == ["A", "A", "B", "B"]
    assert np.array_equal(atoms.bonds, [[0, 1], [2, 3]]) and atoms.cell is None
    by_b = hr.load_spheres(u, atom_color_by="b_factor", hide="water")
    assert len(by_b) == 2 and not np.allclose(by_b.colors[0], by_b.colors[1])


def test_a_universe_without_a_trajectory_names_or_finite_positions_is_one_input_error():
    mda = pytest.importorskip("MDAnalysis")
    for u in (mda.Universe.empty(3), mda.Universe.empty(0)):  # no trajectory: AttributeError
        with pytest.raises(InputError) as error:
            hr.load_spheres(u)
        assert one_line(error).endswith(" frames): no frames")
    u = mda.Universe.empty(3, trajectory=True)  # no names, elements or types: atoms as such
    u.atoms.positions = [[0, 0, 0], [1.5, 0, 0], [0, 1.5, 0]]
    assert len(hr.load_spheres(u)) == 3
    u.atoms.positions = [[0, 0, 0], [np.nan, 0, 0], [0, 1.5, 0]]
    with pytest.raises(InputError) as error:
        hr.load_spheres(u)
    assert one_line(error) == ("MDAnalysis Universe (3 atoms, 1 frame): frame 0: atom 2 has "
                               "a position that is not a finite number")


def test_a_universe_is_a_film(universe, tmp_path):
    universe.trajectory[2]
    run = hr.animate(universe, tmp_path / "film", frames="0:3", width=24, height=18, spp=1,
                     progress=False)
    assert sorted(run.rendered) == [0, 1, 2] and universe.trajectory.ts.frame == 2
    manifest = json.loads((tmp_path / "film" / ".turntable.json").read_text())
    assert "MDAnalysis Universe of tip125_tric_C36.psf" in json.dumps(manifest)
    with pytest.raises(InputError) as error:
        hr.animate(universe, tmp_path / "film", scheduler="tcp://127.0.0.1:1")
    assert "held in memory renders here" in one_line(error)
    with pytest.raises(InputError) as error:
        hr.load_spheres(universe, trajectory=str(DCD))
    assert "holds its own frames" in one_line(error)


# ----------------------------------------------------------------------------------- gemmi
def test_a_gemmi_structure_is_read_as_its_file_is():
    gemmi = pytest.importorskip("gemmi")
    structure = gemmi.read_structure(str(SCENES / "2juy.pdb.gz"))
    scene = hr.load_scene(structure)
    assert scene.given == "gemmi.Structure 2juy (24 models)" and scene.name == "2juy"
    ours, files = scene.frames(), read_macromolecule(SCENES / "2juy.pdb.gz")
    assert len(ours) == len(files) == 24
    a, b = ours[3], files[3]
    for field in ("positions", "elements", "ids", "bonds"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    for key in b.labels:
        assert np.array_equal(a.labels[key], b.labels[key]), key
    for key in b.properties:
        assert np.array_equal(a.properties[key], b.properties[key]), key
    assert np.array_equal(hr.load_spheres(structure, frame=3).colors,
                          hr.load_spheres(SCENES / "2juy.pdb.gz", frame=3).colors)


def test_a_gemmi_structure_from_mmcif_keeps_its_struct_conn_bonds_and_hides_water():
    gemmi = pytest.importorskip("gemmi")
    structure = gemmi.read_structure(str(SCENES / "5pti.cif.gz"))
    ours, theirs = hr.load_scene(structure).frames()[0], \
        read_macromolecule(SCENES / "5pti.cif.gz")[0]
    assert np.array_equal(ours.ids, theirs.ids) and np.array_equal(ours.bonds, theirs.bonds)
    assert len(ours.bonds) == 3  # the disulfides
    protein = gemmi.read_structure(str(SCENES / "4e43.pdb.gz"))
    dry = hr.load_spheres(protein, hide="water")
    assert len(dry) == len(hr.load_spheres(SCENES / "4e43.pdb.gz", hide="water"))
    # a chain named longer than a PDB file can (an assembly's "A-2"): its serials all the same
    structure[0][0].name = "A-2"
    renamed = hr.load_scene(structure).frames()[0]
    assert np.array_equal(renamed.ids, theirs.ids) and renamed.labels["chain"][0] == "A-2"
    assert structure[0][0].name == "A-2"


# ----------------------------------------------------------------------------------- OVITO
@pytest.fixture
def ovito_copper(copper):
    pytest.importorskip("ovito")
    from ovito.io.ase import ase_to_ovito

    copper.rattle(0.02, seed=3)
    del copper[[0, 9]]  # vacancies: their neighbours are no longer FCC
    return ase_to_ovito(copper)


def test_an_ovito_pipelines_colors_from_structure_identification_are_used_as_they_are(
        ovito_copper):
    from ovito.modifiers import CommonNeighborAnalysisModifier
    from ovito.pipeline import Pipeline, StaticSource

    pipeline = Pipeline(source=StaticSource(data=ovito_copper))
    pipeline.modifiers.append(CommonNeighborAnalysisModifier())
    scene = hr.load_scene(pipeline)
    assert scene.given == "OVITO Pipeline (1 frame)"
    data = pipeline.compute()
    ovito_colors = np.asarray(data.particles["Color"], np.float64)
    spheres = hr.load_spheres(pipeline, cell="off")
    assert len(spheres) == 30
    assert np.allclose(spheres.colors, srgb_to_linear(ovito_colors), atol=1e-6)
    assert len(np.unique(spheres.colors, axis=0)) == 2  # FCC green, other white
    # the type's radius as OVITO holds it (1.28 A for Cu), not the van der Waals table's
    assert np.allclose(spheres.radii, data.particles.particle_types.types[0].radius)
    atoms = scene.frames()[0]
    assert set(atoms.labels["structure_type"]) == {"FCC", "Other"}
    assert atoms.attributes["CommonNeighborAnalysis.counts.FCC"] == \
        data.attributes["CommonNeighborAnalysis.counts.FCC"]
    # coloring by something else is the user's choice: element, a label, a recolor
    by_element = hr.load_spheres(pipeline, cell="off", atom_color_by="element")
    assert np.allclose(by_element.colors, element_colors(atomic_numbers_of(
        np.array(["Cu"])))[0], atol=1e-6)
    by_structure = hr.load_spheres(pipeline, cell="off", atom_color_by="structure_type")
    assert len(np.unique(by_structure.colors, axis=0)) == 2
    recolored = hr.load_spheres(pipeline, cell="off", atom_colors="Cu=0,0,1")
    assert np.allclose(recolored.colors, [0, 0, 1])
    # a property of several components: one property each, by OVITO's names for them
    stressed = ovito_copper.clone()  # (the pipeline's source holds the fixture's)
    stressed.particles_.create_property("Stress Tensor", data=np.arange(180.).reshape(30, 6))
    stress = hr.load_scene(stressed).frames()[0].properties
    assert np.array_equal(stress["stress_tensor_xy"], np.arange(180.).reshape(30, 6)[:, 3])
    assert {"stress_tensor_xx", "stress_tensor_yz"} <= set(stress)


def test_an_ovito_data_collection_of_a_file_with_color_coding_and_bonds():
    pytest.importorskip("ovito")
    from ovito.io import import_file
    from ovito.modifiers import ColorCodingModifier, CreateBondsModifier

    pipeline = import_file(str(SCENES / "lj.dump"))
    pipeline.modifiers.append(ColorCodingModifier(property="Position.Z"))
    pipeline.modifiers.append(CreateBondsModifier(cutoff=1.0))
    scene = hr.load_scene(pipeline, atom_style="ball-and-stick")
    assert scene.given == "OVITO Pipeline of lj.dump (5 frames)" and scene.name == "lj"
    frames = scene.frames()
    assert len(frames) == 5
    third = frames[2]
    data = pipeline.compute(2)
    assert third.timestep == 50 and third.attributes["Timestep"] == 50
    assert np.array_equal(third.ids, np.asarray(data.particles["Particle Identifier"]))
    assert np.array_equal(third.bonds, np.asarray(data.particles.bonds.topology))
    assert sorted(set(third.types)) == ["1", "2"] and third.elements is None
    assert {"periodic_image_x", "periodic_image_z"} <= set(third.properties)
    assert third.radii is None  # no radii in the dump or its types: sized by spacing
    collection = hr.load_scene(data)
    assert collection.given == "OVITO DataCollection (256 particles)"
    spheres = hr.load_spheres(data, cell="off")
    assert len(spheres) == 256
    assert np.allclose(spheres.colors, srgb_to_linear(
        np.asarray(data.particles["Color"], np.float64)), atol=1e-6)
    z = third.positions[:, 2]  # the color coding's blue end is the lowest z
    assert spheres.colors[np.argmin(z), 2] > spheres.colors[np.argmin(z), 0]
    assert len(hr.load_spheres(data, atom_style="ball-and-stick", cell="off")) > 256


def test_an_ovito_pipeline_is_a_film(tmp_path):
    pytest.importorskip("ovito")
    from ovito.io import import_file

    run = hr.animate(import_file(str(SCENES / "lj.dump")), tmp_path / "lj", frames="0:2",
                     width=24, height=18, spp=1, progress=False)
    assert sorted(run.rendered) == [0, 1]


def test_ovito_runs_beside_mitsuba_imported_before_or_after_it(tmp_path):
    pytest.importorskip("ovito")
    render = ("import numpy as np, holorender as hr\n"
              "r = hr.render(hr.SphereSet(np.zeros((1, 3)), np.ones(1), np.ones((1, 3))),"
              " width=16, height=12, spp=1, progress=False)\n"
              "assert r.rgb.max() > 0\n")
    ovito = ("from ovito.io import import_file\n"
             f"p = import_file({str(SCENES / 'lj.dump')!r})\n"
             "assert hr.load_spheres(p, frame=1).centers.shape[0] > 256\n")
    for code in ("import ovito\n" + render + ovito, render + ovito):
        run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=600)
        assert run.returncode == 0, run.stderr[-2000:]


# ----------------------------------------------------------------------------------- NumPy
def test_numpy_positions_and_a_mapping_of_per_atom_arrays():
    rng = np.random.default_rng(0)
    positions = rng.uniform(0, 10, (40, 3))
    plain = hr.load_scene(positions)
    assert plain.given == "NumPy positions (40 atoms)"
    assert len(plain.spheres(quiet)) == 40  # no elements: sized by their spacing
    arrays = {"positions": positions, "element": ["o"] * 20 + ["Fe"] * 20,
              "charge": np.linspace(-1, 1, 40), "velocity": rng.normal(size=(40, 3)),
              "chain": ["A"] * 10 + ["B"] * 30, "cell": np.eye(3) * 10}
    atoms = hr.load_scene(arrays).frames()[0]
    assert atoms.elements[[0, -1]].tolist() == ["O", "Fe"] and atoms.pbc.all()
    assert {"charge", "velocity_x", "velocity_z"} <= set(atoms.properties)
    assert atoms.labels["chain"][0] == "A"
    spheres = hr.load_spheres(arrays, cell="off", atom_color_by="chain")
    assert len(np.unique(spheres.colors, axis=0)) == 2
    own = hr.load_spheres({"positions": positions, "radius": np.full(40, 0.3),
                           "color": np.tile([0.1, 0.2, 0.9], (40, 1)),
                           "bonds": [[0, 1], [2, 3]]}, atom_style="ball-and-stick")
    assert np.allclose(own.colors, [0.1, 0.2, 0.9]) and len(own) > 40
    assert len(hr.load_scene({"positions": positions, "bonds": []}).frames()[0].bonds) == 0
    assert np.allclose(own.radii[:40], 0.3 * 0.25)  # its radii, at ball-and-stick's share
    film = hr.load_scene({"positions": np.stack([positions, positions + 1]),
                          "type": ["a", "b"] * 20}, frame=1)
    assert len(film.frames()) == 2
    assert np.allclose(film.spheres(quiet).centers, positions + 1, atol=1e-5)
    # each frame read as its own float64 copy: the user's array is not the frame's
    whole = np.stack([positions, positions + 1]).astype(np.float32)
    second = hr.load_scene(whole).frames()[1].positions
    assert second.dtype == np.float64 and np.array_equal(second, whole[1])
    whole = np.stack([positions, positions + 1])  # float64: still a copy
    assert not np.shares_memory(hr.load_scene(whole).frames()[1].positions, whole)


@pytest.mark.parametrize("arrays, said", [
    ({"element": ["C"]}, "NumPy arrays (no positions): no 'positions' (N, 3) among the "
                         "arrays (element)"),
    ({"positions": np.zeros((4, 2))}, "NumPy arrays (4 atoms): positions must be (N, 3) "
                                      "numbers (or (F, N, 3), F frames), got float64 (4, 2)"),
    ({"positions": np.zeros((4, 3)), "charge": [1, 2]},
     "NumPy arrays (4 atoms): 'charge' has shape (2,): a per-atom array has 4 rows, one an "
     "atom"),
    ({"positions": np.zeros((4, 3)), "color": np.full((4, 3), 255)},
     "NumPy arrays (4 atoms): 'color' must be (N, 3) linear RGB in [0, 1], got int64 (4, 3) "
     "outside [0, 1]"),
    ({"positions": np.zeros((4, 3)), "bonds": [[0, 4]]},
     "NumPy arrays (4 atoms): 'bonds' must be (B, 2) atom indices, got int64 (1, 2) (an "
     "index past the 4 atoms)"),
    ({"positions": np.zeros((4, 3)), "bonds": [[0.0, 1.0]]},
     "NumPy arrays (4 atoms): 'bonds' must be (B, 2) atom indices, got float64 (1, 2)"),
    ({"positions": np.zeros((4, 3)), "bonds": [[0, -1]]},
     "NumPy arrays (4 atoms): 'bonds' must be (B, 2) atom indices, got int64 (1, 2) (a "
     "negative index)"),
    ({"positions": np.zeros((4, 3)), "cell": np.eye(3), "pbc": [True, False]},
     "NumPy arrays (4 atoms): 'pbc' must be (3,) or one bool, got bool (2,)"),
    ({"positions": np.zeros((4, 3)), "cell": np.diag([1.0, np.nan, 1.0])},
     "NumPy arrays (4 atoms): 'cell' must be (3, 3) rows a, b, c, got a value that is not a "
     "finite number"),
    ({"positions": [[0, 0, 0], [1, 2]]}, "NumPy arrays (2 atoms): 'positions' is not an "
                                          "array (rows of different lengths?)"),
    ({"positions": np.zeros((4, 3)), "site": [["a"], "b", "c", "d"]},
     "NumPy arrays (4 atoms): 'site' is not an array (rows of different lengths?)"),
    ({"positions": np.zeros((0, 4, 3))}, "NumPy arrays (4 atoms, 0 frames): positions must "
                                         "be (N, 3) numbers (or (F, N, 3), F frames), got "
                                         "float64 (0, 4, 3)"),
    ({"positions": np.zeros((2, 3)), "id": [1.5, 2]},
     "NumPy arrays (2 atoms): 'id' must be (N,) whole numbers, got an id that is not a whole "
     "number"),
    ({"positions": np.zeros((4, 3)), "origin": [0, 0, np.inf]},
     "NumPy arrays (4 atoms): 'origin' must be (3,), got a value that is not a finite "
     "number"),
])
def test_numpy_arrays_that_are_not_atoms_are_one_line(arrays, said):
    with pytest.raises(InputError) as error:
        hr.load_spheres(arrays)
    assert one_line(error) == said


# ----------------------------------------------------------------- every entry, any kind
@pytest.mark.parametrize("thing, said", [
    (3, "int: not a source holorender reads (it takes a file's path, or held in memory an "
        "ase.Atoms"),
    (object(), "object: not a source holorender reads"),
    (["a.pdb", "b.pdb"], "a list of 2 paths is not one source (render_batch and figure take "
                         "several)"),
    ([1, 2], "list: not a source"),
])
@pytest.mark.parametrize("entry", ["render", "load_spheres", "load_scene", "animate",
                                   "turntable", "viewer", "figure", "spherize", "convert"])
def test_an_object_of_another_kind_is_one_line_naming_its_type(thing, said, entry,
                                                               tmp_path):
    calls = {"render": lambda: hr.render(thing), "load_spheres": lambda: hr.load_spheres(thing),
             "load_scene": lambda: hr.load_scene(thing),
             "animate": lambda: hr.animate(thing, tmp_path / "f"),
             "turntable": lambda: hr.turntable(thing, tmp_path / "t"),
             "figure": lambda: hr.figure([thing]), "spherize": lambda: hr.spherize(thing),
             "convert": lambda: hr.convert(thing, tmp_path / "x.iof"),
             "viewer": lambda: __import__("holorender.view.viewer", fromlist=["Viewer"])
             .Viewer(thing)}
    with pytest.raises(InputError) as error:
        calls[entry]()
    assert one_line(error).startswith(said)
    assert "OVITO DataCollection or Pipeline" in str(error.value) or "paths" in said


def test_a_figure_of_objects_names_each_image_by_its_place(copper, tmp_path):
    water = pytest.importorskip("ase.build").molecule("H2O")
    batch = hr.figure([copper, water, SCENES / "atoms.scf"], out_dir=tmp_path,
                      grid=tmp_path / "grid.png", **TINY)
    assert [s.output.name for s, _ in batch.saved] == ["atoms_000.png", "atoms_001.png",
                                                       "atoms.png"]
    assert [s.source for s, _ in batch.saved][:2] == ["ase.Atoms (32 atoms)",
                                                      "ase.Atoms (3 atoms)"]
    assert batch.grid.exists() and not batch.failed
    one = hr.render_batch([copper], out_dir=tmp_path / "one", **TINY)
    assert one.saved[0][0].output.name == "atoms.png"
    failed = hr.render_batch([copper, 7], out_dir=tmp_path / "two", **TINY)
    assert failed.failed[0][0] == "sources[1]" and "int: not a source" in str(
        failed.failed[0][1])


def test_an_object_spherizes_as_its_atoms_and_is_no_mesh(copper, tmp_path):
    assert len(hr.spherize(copper, cell="off", atom_style="spacefill", boundary=False)) == 32
    with pytest.raises(InputError) as error:
        hr.convert(copper, tmp_path / "cu.iof")
    assert one_line(error) == ("ase.Atoms (32 atoms): not a mesh (convert reads .off .obj "
                               ".ply .stl .glb)")


def test_a_turntable_of_an_object(copper, tmp_path):
    run = hr.turntable(copper, tmp_path / "spin", frames=2, width=16, height=12, spp=1,
                       progress=False)
    assert sorted(run.rendered) == [0, 1] and run.spheres > 32


def test_a_view_of_an_object_is_saved_with_its_spheres_beside_it(copper, tmp_path):
    dr = pytest.importorskip("drjit")
    from holorender.view.viewer import Viewer

    viewer = Viewer(copper, quiet, width=32, height=24, spp=1, atom_style="ball-and-stick")
    assert viewer.scene.given == "ase.Atoms (32 atoms)"
    path = viewer.save_view(viewer.new_view(), tmp_path / "cu-view.toml")
    text = path.read_text()
    assert 'source = "cu-view.ply"' in text and "ase.Atoms (32 atoms), was held in memory" \
        in text and "\n[atoms]" not in text
    again = hr.load_scene(path)
    spheres = again.spheres(quiet)
    assert len(spheres) == len(viewer.spheres)
    assert np.allclose(spheres.colors, viewer.spheres.colors, atol=1e-6)
    assert again.settings.look_from == viewer.view_settings(viewer.new_view()).look_from
    del dr


# --------------------------------------------------------------- the libraries stay out
def test_holorender_and_its_file_readers_import_none_of_the_libraries():
    code = (
        "import sys, numpy as np\n"
        "import holorender as hr\n"
        "import holorender.formats, holorender.app.scene, holorender.formats.memory\n"
        f"hr.load_scene({str(SCENES / 'lj.dump')!r}).spheres(lambda m: None)\n"
        f"hr.load_spheres({str(SCENES / 'atoms.scf')!r})\n"
        "hr.load_spheres(np.random.default_rng(0).random((20, 3)))\n"
        "try:\n    hr.load_spheres(3)\nexcept hr.InputError:\n    pass\n"
        f"print([m for m in {LIBRARIES!r} if m in sys.modules])\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip() == "[]"
