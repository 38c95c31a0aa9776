"""Crystals as their field draws them and boxes as OVITO shows them: the atoms on a cell's
boundary repeated at every equivalent place (counts for known cells, triclinic and slab cells,
the tolerance, the flag, the bonds of the images), the defaults each kind of source gets, the
box framing and the headlight, and a dense box's luminance and fill."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import holorender as hr
from holorender.app.scene import load_scene
from holorender.core.config import RenderSettings
from holorender.renderer.camera import (BOX_MARGIN, box_framing, framing_distance,
                                        rotate_y, view_basis, view_direction)
from holorender.renderer.film import subject_brightness
from holorender.renderer.lights import HEADLIGHT_OFFSET, headlight_direction
from holorender.renderer.passes import Renderer
from holorender.sources.atoms import AtomFrames, Atoms
from holorender.sources.atoms.boundary import TOLERANCE, boundary_images
from holorender.sources.atoms.frames import CRYSTAL_ATOMS, kind_of, kind_of_frames
from holorender.sources.atoms.style import AtomOptions, spheres_and_bonds, to_spheres

ROOT = Path(__file__).resolve().parents[1]
SIC = ROOT / "scenes" / "1011031.cif"  # 3C silicon carbide (COD 1011031), gemmi's test file
ATOMS_ONLY = dict(boundary=True, cell="off", atom_style="spacefill")


def crystal(fractions, cell, elements=None, pbc=(True, True, True), **extra) -> Atoms:
    """Atoms at ``fractions`` ``(N, 3)`` of ``cell`` ``(3, 3)`` (rows a, b, c)."""
    f = np.atleast_2d(np.asarray(fractions, float))
    cell = np.asarray(cell, float)
    elements = elements or ["Cu"] * len(f)
    return Atoms(f @ cell, np.array(elements), cell=cell, pbc=np.array(pbc), source="test",
                 **extra)


def count(atoms, **options) -> int:
    return len(to_spheres(atoms, AtomOptions(**{**ATOMS_ONLY, **options}))[0])


CUBIC = np.eye(3) * 3.6
FCC = [(0, 0, 0), (0, 0.5, 0.5), (0.5, 0, 0.5), (0.5, 0.5, 0)]


# --------------------------------------------------------------------------- the images
def test_a_corner_atom_is_drawn_at_all_eight_corners():
    spheres, _ = to_spheres(crystal([(0, 0, 0)], CUBIC), AtomOptions(**ATOMS_ONLY))
    bits = (np.arange(8)[:, None] >> np.arange(3)) & 1
    assert len(spheres) == 8
    assert np.allclose(np.sort(spheres.centers, axis=0), np.sort(bits @ CUBIC, axis=0))


def test_the_fcc_conventional_cell_shows_its_14_atoms():
    # 8 corners and 6 face centres: 4 atoms of the cell, each on its boundary
    assert count(crystal(FCC, CUBIC)) == 14


def test_an_edge_atom_at_four_edges_a_face_atom_on_both_faces_an_inside_atom_once():
    assert count(crystal([(0.5, 0, 0)], CUBIC)) == 4
    assert count(crystal([(0.5, 0.5, 0)], CUBIC)) == 2
    assert count(crystal([(0.5, 0.5, 0.5)], CUBIC)) == 1


def test_a_triclinic_cell_repeats_its_atoms_at_its_own_corners_and_faces():
    cell = np.array([[4.0, 0, 0], [1.2, 3.5, 0], [0.8, 0.9, 3.1]])
    atoms = crystal([(0, 0, 0), (0.5, 0, 0.3)], cell)
    spheres, _ = to_spheres(atoms, AtomOptions(**ATOMS_ONLY))
    assert len(spheres) == 8 + 2  # the corner atom at 8 corners, the face atom on 2 faces
    bits = (np.arange(8)[:, None] >> np.arange(3)) & 1
    corners = bits @ cell
    found = np.linalg.norm(spheres.centers[:, None] - corners[None], axis=-1).min(axis=0)
    assert found.max() < 1e-5  # every corner of the parallelepiped holds an atom
    face = np.array([0.5, 1.0, 0.3]) @ cell  # the face atom's image on the face b = 1
    assert np.linalg.norm(spheres.centers - face, axis=1).min() < 1e-5


def test_a_slab_repeats_along_its_periodic_axis_only():
    slab = dict(pbc=(False, False, True))
    assert count(crystal([(0, 0, 0)], CUBIC, **slab)) == 2    # along c only
    assert count(crystal([(0, 0, 0.5)], CUBIC, **slab)) == 1  # on no periodic face
    rows, shifts = boundary_images(np.array([[0.0, 0.0, 0.0]]), np.array([False, False, True]))
    assert rows.tolist() == [0] and shifts.tolist() == [[0, 0, 1]]


def test_the_tolerance_is_in_fractional_coordinates():
    near = crystal([(5e-4, 0.5, 0.5)], CUBIC)  # 0.0018 Å from the face a = 0
    assert TOLERANCE == 1e-3
    assert count(near) == 2
    assert count(near, boundary_tolerance=1e-4) == 1
    # just below the face at 1: drawn there and on the face at 0
    spheres, _ = to_spheres(crystal([(1 - 5e-4, 0.5, 0.5)], CUBIC), AtomOptions(**ATOMS_ONLY))
    assert np.allclose(np.sort(spheres.centers[:, 0]) / 3.6, [-0.0005, 0.9995])
    with pytest.raises(hr.InputError, match="boundary_tolerance"):
        AtomOptions(boundary_tolerance=0.5)


def test_off_by_the_flag_without_wrapping_and_in_to_spheres_alone():
    atoms = crystal(FCC, CUBIC)
    assert count(atoms, boundary=False) == 4
    assert count(atoms, wrap=False) == 4  # boundary atoms are of the wrapped cell
    assert len(to_spheres(atoms, AtomOptions(cell="off"))[0]) == 4  # None: no kind known
    molecule = Atoms(np.zeros((1, 3)), np.array(["C"]), source="test")
    assert count(molecule) == 1  # no cell: nothing to repeat


def test_a_supercell_shows_the_images_on_the_blocks_boundary():
    # 2 x 2 x 2 simple cubic cells: the 3 x 3 x 3 grid of points, as VESTA draws the block
    assert count(crystal([(0, 0, 0)], CUBIC), repeat=(2, 2, 2)) == 27


# --------------------------------------------------------------------------- their bonds
def rock_salt() -> Atoms:
    na = np.array(FCC, float)
    return crystal(np.concatenate([na, (na + [0.5, 0, 0]) % 1]), np.eye(3) * 5.64,
                   ["Na"] * 4 + ["Cl"] * 4)


def test_rock_salt_has_27_atoms_and_54_bonds_each_drawn_once():
    # VESTA's NaCl: 14 Na (corners, faces), 13 Cl (edges, centre); a bond along each half
    # edge (24), from each face centre to its 4 edges (24), from the centre to the 6 faces
    atoms = rock_salt()
    options = AtomOptions(boundary=True, atom_style="ball-and-stick", bond_tolerance=1.1,
                          cell="off")
    spheres, labels, bonds = spheres_and_bonds(atoms, options)
    assert labels.owner.max() == 26  # 27 atoms drawn, the first 27 spheres
    assert (labels.values["element"][:27] == "Na").sum() == 14
    pairs = bonds.pairs
    assert len(pairs) == 54 and len(np.unique(pairs, axis=0)) == 54
    drawn = spheres.centers[:27]
    lengths = np.linalg.norm(drawn[pairs[:, 0]] - drawn[pairs[:, 1]], axis=1)
    assert np.allclose(lengths, 2.82)  # whole bonds between atoms drawn: none across a face
    # no half-bond points out of the cell: every sphere lies within it
    r = float(spheres.radii.max())
    assert spheres.centers.min() > -r and spheres.centers.max() < 5.64 + r


def test_without_images_the_same_cell_has_half_bonds_across_its_faces():
    options = AtomOptions(boundary=False, atom_style="ball-and-stick", bond_tolerance=1.1,
                          cell="off")
    spheres, _, bonds = spheres_and_bonds(rock_salt(), options)
    assert len(bonds.pairs) == 24  # 8 atoms, 6 neighbours each, periodic
    assert spheres.centers.min() < -0.5  # a half-bond out of the cell


def test_a_file_bond_joins_the_image_where_its_partner_would_be():
    # atom 0 on the face a = 0, atom 1 at a = 0.8, bonded across the face in the file: the
    # bond is drawn from atom 1 to atom 0's image on the face a = 1, not out of the cell
    atoms = crystal([(0, 0.5, 0.5), (0.8, 0.5, 0.5)], np.eye(3) * 4.0, ["C", "C"],
                    bonds=np.array([[0, 1]]))
    options = AtomOptions(boundary=True, atom_style="ball-and-stick", bonds="file",
                          cell="off")
    spheres, _, bonds = spheres_and_bonds(atoms, options)
    assert bonds.pairs.tolist() == [[1, 2]]  # atom 1 and the image (row 2) of atom 0
    assert np.allclose(spheres.centers[2], [4.0, 2.0, 2.0])
    assert spheres.centers[:, 0].min() > -1e-5  # nothing left of the face a = 0


def test_silicon_carbide_as_vesta_draws_it():
    # the file of the issue: 8 atoms of the cell, drawn as 14 Si (corners, faces) and 4 C,
    # each C bonded to its 4 Si
    spheres = hr.load_spheres(SIC, atom_style="spacefill", cell="off")
    assert len(spheres) == 18
    assert len(hr.load_spheres(SIC, atom_style="spacefill", cell="off", boundary=False)) == 8
    options = load_scene(SIC).atoms
    assert options.atom_style == "ball-and-stick" and options.boundary is True
    _, _, bonds = spheres_and_bonds(hr.formats.read(SIC)[1][0], options)
    assert len(bonds.pairs) == 16


# --------------------------------------------------------------------------- the kinds
def test_what_a_source_holds_where_it_does_not_say():
    assert kind_of(10, periodic=False) == "molecule"
    assert kind_of(10, periodic=True, chains=True) == "molecule"  # a protein's crystal cell
    assert kind_of(10, periodic=True) == "crystal"
    assert kind_of(CRYSTAL_ATOMS + 1, periodic=True) == "box"
    assert kind_of(10, periodic=True, frames=6) == "box"  # a trajectory
    atoms = crystal(FCC, CUBIC)
    assert kind_of_frames(AtomFrames.of([atoms])) == "crystal"
    assert kind_of_frames(AtomFrames.of([atoms], kind="box")) == "box"


@pytest.mark.parametrize("source, kind", [
    ("1011031.cif", "crystal"), ("mos2.cif", "crystal"), ("cristobalite.POSCAR", "crystal"),
    ("lj.dump", "box"), ("example_bonds.gsd", "box"), ("cu_hot.extxyz", "box"),
    ("4e43.pdb.gz", "molecule"), ("5pti.cif.gz", "molecule"), ("palm.scf", None),
])
def test_each_kind_of_source_gets_its_defaults(source, kind):
    scene = load_scene(ROOT / "scenes" / source)
    s, a = scene.settings, scene.atoms
    assert s.lighting == ("headlight" if kind == "box" else "studio")
    assert s.framing == ("box" if kind in ("box", "crystal") else "sphere")
    assert (s.background, s.ground) == (((1.0, 1.0, 1.0), False) if kind else
                                        ("environment", None))
    assert a.atom_style == ("ball-and-stick" if kind == "crystal" else "spacefill")
    assert a.boundary is (None if kind is None else kind == "crystal")


def test_a_trajectory_is_a_molecule_and_settings_win_over_the_kinds_defaults(tmp_path):
    film = load_scene(ROOT / "scenes" / "water-film.toml")  # (MDAnalysis: segments, chains)
    assert (film.settings.lighting, film.settings.framing) == ("studio", "sphere")
    assert kind_of_frames(film.frames()) == "molecule"
    scene = load_scene(SIC, atom_style="sticks", boundary=False, lighting="sun")
    assert (scene.atoms.atom_style, scene.atoms.boundary, scene.settings.lighting) == \
        ("sticks", False, "sun")
    toml = tmp_path / "box.toml"
    toml.write_text(f'source = "{ROOT / "scenes" / "lj.dump"}"\nlighting = "studio"\n'
                    "[atoms]\nboundary = true\n")
    scene = load_scene(toml)
    assert (scene.settings.lighting, scene.settings.framing, scene.atoms.boundary) == \
        ("studio", "box", True)
    assert load_scene(ROOT / "scenes" / "lj.dump", look="holodeck").settings.lighting == \
        "studio"  # another look keeps its own scene


@pytest.mark.parametrize("lattice, frames, kind", [
    ('Lattice="4 0 0 0 4 0 0 0 4" ', 1, "crystal"), ("", 1, "molecule"),
    ('Lattice="4 0 0 0 4 0 0 0 4" ', 2, "box"),
    ('Lattice="4 0 0 0 4 0 0 0 4" pbc="F F F" ', 1, "molecule"),
])
def test_an_extended_xyz_says_by_its_first_frame(tmp_path, lattice, frames, kind):
    path = tmp_path / "cu.extxyz"
    frame = f"2\n{lattice}Properties=species:S:1:pos:R:3\nCu 0 0 0\nCu 2 2 0\n"
    path.write_text(frame * frames)
    assert kind_of_frames(hr.formats.read(path)[1]) == kind


# --------------------------------------------------------------------------- the box look
def test_the_box_framing_fits_the_corners_and_never_more_than_the_sphere():
    settings = RenderSettings(width=320, height=240)
    lo, hi = -np.ones(3), np.ones(3)
    back = view_direction(settings)
    distance = box_framing(lo, hi, math.sqrt(3), np.zeros(3), back, settings)
    assert distance < framing_distance(math.sqrt(3), settings.fov)
    right, up, _ = view_basis(back, np.zeros(3))
    bits = (np.arange(8)[:, None] >> np.arange(3)) & 1
    corners = np.where(bits, hi, lo)
    depth = distance - corners @ back
    tangent = math.tan(math.radians(settings.fov) / 2)
    vertical = np.abs(corners @ up) / depth / tangent
    horizontal = np.abs(corners @ right) / depth / (tangent * 320 / 240)
    assert max(vertical.max(), horizontal.max()) == pytest.approx(1 / BOX_MARGIN)
    # a round cluster: its box's corners stand far outside it, the sphere is tighter
    assert box_framing(lo, hi, 0.5, np.zeros(3), back, settings) == \
        pytest.approx(framing_distance(0.5, settings.fov))


def test_the_headlight_shines_from_just_above_left_of_the_camera():
    back = view_direction(RenderSettings())
    towards = headlight_direction(back)
    right, up, _ = view_basis(back, np.zeros(3))
    assert math.degrees(math.acos(towards @ back)) == pytest.approx(
        math.degrees(math.atan(HEADLIGHT_OFFSET * math.sqrt(2))))
    assert towards @ up > 0 > towards @ right


def test_the_headlight_goes_with_a_turntables_camera(tmp_path):
    # lit from behind at 180 degrees, the box read 0.34 against 0.46 from the front
    run = hr.turntable(ROOT / "scenes" / "nanocrystal.dump", tmp_path, frames=2,
                       width=64, height=48, spp=4, progress=False)
    front, back = (subject_brightness(np.asarray(Image.open(run.path(k)).convert("RGB")) / 255)
                   for k in (0, 1))
    assert front[0] > 0.4 and back[0] == pytest.approx(front[0], abs=0.02)


def test_the_headlight_turns_the_glints_sun_and_keeps_their_choice_of_sphere():
    # which glossy sphere a glint comes from goes by the spheres' areas alone: made once,
    # not again (a pass over every sphere) each time the camera, and the headlight, moves
    spheres = hr.SphereSet(np.array([[0, 0, 0], [2, 0, 0]], np.float32),
                           np.ones(2, np.float32), np.full((2, 3), 0.5, np.float32))
    built = Renderer(spheres, RenderSettings(width=16, height=12, spp=1, backend="fast",
                                             lighting="headlight", material="plastic")).built
    integrator = built.scene.integrator()
    pick = integrator.glint_pick
    assert pick is not None
    origin, target = built.pose[:2]
    turned = target + rotate_y(origin - target, 90)
    built.aim_camera(turned, target)
    assert integrator.glint_pick is pick
    assert np.ravel(integrator.sun.numpy()) == pytest.approx(
        headlight_direction(turned - target), abs=1e-6)


def test_a_turntable_fits_the_box_from_every_frames_side(tmp_path):
    # framed face on, as the still is, the cube seen across its edge at 45 degrees was cut
    # at the top and bottom rows
    run = hr.turntable(ROOT / "scenes" / "nanocrystal.dump", tmp_path, frames=2, degrees=90,
                       standard_view="front", width=96, height=72, spp=2, progress=False)
    for k in (0, 1):
        pixels = np.asarray(Image.open(run.path(k)).convert("RGB")) / 255
        subject = np.abs(pixels - 1).max(axis=-1) > 0.02
        rows, columns = np.flatnonzero(subject.any(1)), np.flatnonzero(subject.any(0))
        assert rows[0] > 0 and rows[-1] < 71 and columns[0] > 0 and columns[-1] < 95, k
    assert rows[-1] - rows[0] > 0.8 * 72  # (still the box's framing: it fills the view)


def random_box(path: Path, n: int = 8000) -> Path:
    """A LAMMPS dump of ``n`` atoms of 3 types at random in a cubic box of density 0.8
    (benchmarks/bench_science.py's boxes, smaller)."""
    rng = np.random.default_rng(0)
    side = (n / 0.8) ** (1 / 3)
    rows = np.column_stack([np.arange(1, n + 1), rng.integers(1, 4, n),
                            rng.uniform(0, side, (n, 3))])
    with open(path, "w") as f:
        f.write(f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp pp pp\n"
                + f"0 {side}\n" * 3 + "ITEM: ATOMS id type x y z\n")
        np.savetxt(f, rows, fmt=["%d", "%d", "%.6f", "%.6f", "%.6f"])
    return path


def test_a_dense_box_reads_brightly_and_fills_the_frame(tmp_path):
    # OVITO's Tachyon and OSPRay on bench_science's box of the same spheres: mean luminance
    # 0.445 and 0.391, fill 41 %; holorender's studio light and sphere framing: 0.27, 32 %
    box = random_box(tmp_path / "box.dump")
    measured = {}
    for name, look in (("box", {}), ("studio", {"lighting": "studio", "framing": "sphere"})):
        result = hr.render(box, width=96, height=72, spp=8, atom_radius=0.5, progress=False,
                           **look)
        png = hr.save_image(tmp_path / f"{name}.png", result.rgb, result.alpha)
        measured[name] = subject_brightness(np.asarray(Image.open(png).convert("RGB")) / 255)
    (luminance, fill), (before, before_fill) = measured["box"], measured["studio"]
    assert luminance > 0.46 and luminance > before + 0.12
    assert fill > 0.37 and fill > before_fill + 0.04


def test_atoms_held_in_memory_are_told_by_their_library_or_their_atoms():
    ase_build = pytest.importorskip("ase.build")
    salt = ase_build.bulk("NaCl", "rocksalt", a=5.64, cubic=True)
    scene = load_scene(salt)
    assert (scene.atoms.atom_style, scene.atoms.boundary) == ("ball-and-stick", True)
    assert scene.settings.lighting == "studio"
    slab = ase_build.fcc111("Cu", size=(12, 12, 8), vacuum=4.0, periodic=True)  # 1,152 atoms
    assert load_scene(slab).settings.lighting == "headlight"
    ovito_io = pytest.importorskip("ovito.io.ase", reason="OVITO's pip package")
    data = load_scene(ovito_io.ase_to_ovito(salt))  # OVITO's data: a simulation's
    assert (data.settings.lighting, data.atoms.boundary) == ("headlight", False)


def test_a_slab_through_a_crystal_keeps_the_boundary_atoms_in_it():
    # the images are made before the selection step: the plane z = 0 of 3C SiC holds its 4
    # corner atoms and the face centre between them, not the 2 atoms of the cell there
    plane = dict(atom_style="spacefill", cell="off", slice="0,0,1,0,0.2")
    assert len(hr.load_spheres(SIC, **plane)) == 5
    assert len(hr.load_spheres(SIC, boundary=False, **plane)) == 2
