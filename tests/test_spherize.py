"""Objects into spheres: holorender.sources.objects, the API's spherize and the CLI around them.

The primitives and the shading model have their own tests (tests/test_primitives.py); here
they are checked only as the spherizer puts them together: counts, positions, radii,
colors, refusals and messages, on the real meshes in scenes/ and the .tfo examples.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import holorender as hr
from holorender.app.scene import convert, spherize
from holorender.cli import main
from holorender.core.colors import srgb_to_linear
from holorender.errors import InputError
from holorender.formats import load_spheres as read_spheres
from holorender.formats.iof import read_iof
from holorender.formats.off import read_off
from holorender.formats.tfo import read_tfo
from holorender.sources.geometry import primitives as prim
from holorender.sources.geometry.normals import smooth_triangles
from holorender.sources.geometry.surface_fill import surface_sphere_count
from holorender.sources.mesh import Mesh
from holorender.sources.objects import SpherizeOptions, spherize_mesh, spherize_primitives, \
    spherize_triangles
from holorender.sources.shading import PhongParams


def load_source(path, options: SpherizeOptions | None = None, announce=None):
    """The spheres of ``path`` spherized with ``options``, through the API."""
    return spherize(path, announce, **(options.values() if options else {}))


def spherize_options(values, where="scene.toml"):
    """Options from a scene file's ``[spherize]`` table, as the scene loader checks them."""
    return SpherizeOptions.from_layers(
        SpherizeOptions.check(values, lambda key: f"{where}: [spherize] {key}", where))

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
MODELS = Path(__file__).resolve().parents[1] / "scenes"  # the pmp-data meshes (CREDITS.md)
MODEL_FILES = sorted(MODELS.glob("*.off"))
TFO_FILES = sorted(SCENES.glob("*.tfo"))

# two triangles sharing the edge 0-2: a unit square in the plane z = 0, facing +z
SQUARE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
SQUARE_TRIS = np.array([[0, 1, 2], [0, 2, 3]])


def run_cli(*args, cwd=None):
    """The command in a fresh process, as a user runs it."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "holorender", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=300)


def median_edge_radius(mesh: Mesh) -> float:
    """A quarter of the median length of the mesh's unique polygon edges, computed here."""
    pairs = set()
    for face in np.split(mesh.face_indices, np.cumsum(mesh.face_sizes)[:-1]):
        for a, b in zip(face, np.roll(face, -1)):
            if a != b:
                pairs.add((min(a, b), max(a, b)))
    e = np.array(sorted(pairs))
    return 0.25 * float(np.median(np.linalg.norm(mesh.vertices[e[:, 0]] - mesh.vertices[e[:, 1]],
                                                 axis=1)))


def one_error_line(proc) -> str:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("holorender: error: "), proc.stderr
    return lines[0]




# ------------------------------------------------------------------- 1. the real meshes
def test_the_models_folder_is_there():
    assert len(MODEL_FILES) >= 8, MODELS


@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda p: p.name)
def test_every_model_spherizes_filled_and_frame(path):
    mesh = read_off(path)
    radius = median_edge_radius(mesh)
    for fill in ("filled", "frame"):
        said = []
        spheres = load_source(path, SpherizeOptions(quality=1, fill=fill), announce=said.append)
        spheres.validate(path.name)
        assert len(spheres) > 0
        np.testing.assert_allclose(spheres.radii, radius, rtol=1e-6)
        assert np.ptp(spheres.radii) == 0  # all the same radius
        # the auto radius is said once, naming the file and the value
        assert said == [f"holorender: {path}: no --radius given, using {radius:.6g} "
                        "(a quarter of the median edge length)"]
        # every sphere is within the mesh's bounds (filled: on a triangle; frame: on an edge)
        lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
        tol = 1e-5 * max(1.0, float(np.abs(mesh.vertices).max()))
        assert (spheres.centers >= lo - tol).all() and (spheres.centers <= hi + tol).all()


def test_convert_writes_an_iof_for_every_model(tmp_path, capsys):
    for path in MODEL_FILES:
        out = tmp_path / (path.stem + ".iof")
        mesh = read_off(path)
        want = int((mesh.face_sizes - 2).sum())
        assert convert(path, out) == want
        vertices, normals = read_iof(out)
        assert vertices.shape == normals.shape == (want, 3, 3), path.name
        np.testing.assert_allclose(np.linalg.norm(normals, axis=2), 1.0, atol=1e-9)
    assert main(["convert", str(MODEL_FILES[0]), "-o", str(out)]) == 0
    assert f"{out}: " in capsys.readouterr().err
    # and the .iof spherizes (through load_source, by extension)
    spheres = load_source(tmp_path / "chamfer-cube.iof", SpherizeOptions(radius=0.2),
                          announce=lambda m: None)
    assert len(spheres.validate()) > 0 and (spheres.radii == np.float32(0.2)).all()


# ------------------------------------------------------------------- 2. the auto radius
def test_auto_radius_is_a_quarter_of_the_median_edge_and_said_once():
    # edges 1, 1, 1, 1 (square sides) and sqrt(2) (the diagonal): median 1 -> 0.25
    said = []
    spheres = spherize_mesh(Mesh.from_triangles(SQUARE, SQUARE_TRIS),
                            SpherizeOptions(fill="frame"), "square.off", said.append)
    assert said == ["holorender: square.off: no --radius given, using 0.25 "
                    "(a quarter of the median edge length)"]
    assert (spheres.radii == np.float32(0.25)).all()
    # a radius given: nothing said, that radius used
    said.clear()
    spheres = spherize_mesh(Mesh.from_triangles(SQUARE, SQUARE_TRIS),
                            SpherizeOptions(radius=0.07), "square.off", said.append)
    assert said == [] and (spheres.radii == np.float32(0.07)).all()


def test_auto_radius_of_a_tfo_triangle_counts_all_three_edges():
    """triangle-filled.tfo: edges 2, 1.803, 1.803: median 1.803, radius 0.4507.

    BUG: the .tfo auto radius takes only consecutive vertex pairs (np.diff), so it drops
    each polygon's closing edge (and 3 of a tetrahedron's 6 edges): it gives 0.4753."""
    prims = read_tfo(SCENES / "triangle-filled.tfo")
    v = prims[0].vertices
    edges = np.linalg.norm(v - np.roll(v, -1, axis=0), axis=1)
    want = 0.25 * float(np.median(edges))
    said = []
    spheres = spherize_primitives(prims, SpherizeOptions(), "triangle-filled.tfo", said.append)
    assert said == [f"holorender: triangle-filled.tfo: no --radius given, using {want:.6g} "
                    "(a quarter of the median edge length)"]
    np.testing.assert_allclose(spheres.radii, want, rtol=1e-6)


def test_auto_radius_of_points_alone():
    said = []
    prims = read_tfo(SCENES / "point.tfo")
    spheres = spherize_primitives(prims, SpherizeOptions(), "point.tfo", said.append)
    assert len(spheres) == 1 and spheres.radii[0] == np.float32(0.1)
    assert said == ["holorender: point.tfo: no --radius given, using 0.1 (a default)"]


# ------------------------------------------------------------------------- 3. counts
@pytest.mark.parametrize("quality, radius", [(1, 0.1), (2, 0.05), (0.5, 0.3)])
def test_frame_of_two_triangles_draws_each_edge_and_vertex_once(quality, radius):
    mesh = Mesh.from_triangles(SQUARE, SQUARE_TRIS)
    spheres = spherize_mesh(mesh, SpherizeOptions(fill="frame", quality=quality, radius=radius))
    edges = np.array([[0, 1], [1, 2], [0, 2], [2, 3], [0, 3]])  # 5 unique edges
    interior = sum(prim.line_sphere_count(SQUARE[a], SQUARE[b], quality, radius) - 2
                   for a, b in edges)
    assert len(spheres) == 4 + interior
    assert len(spheres) == prim.frame_sphere_count(SQUARE, edges, quality, radius)
    # exactly one sphere at each vertex, all others on the edges' insides
    for corner in SQUARE:
        assert (np.linalg.norm(spheres.centers - corner, axis=1) < 1e-6).sum() == 1
    assert len(np.unique(spheres.centers, axis=0)) == len(spheres)


@pytest.mark.parametrize("quality, radius", [(1, 0.1), (3, 0.2), (1, 0.02)])
def test_filled_mesh_count_and_spheres_on_the_plane(quality, radius):
    # the square, tilted out of every axis plane, and a third triangle on the same plane
    rot = np.linalg.qr(np.array([[1.0, 0.3, 0.2], [0.1, 1.0, 0.4], [0.5, 0.2, 1.0]]))[0]
    verts = np.vstack([SQUARE, [[2, 0.5, 0]]]) * [2.0, 1.5, 1] @ rot.T + [0.3, -1.0, 2.0]
    tris = np.vstack([SQUARE_TRIS, [[1, 4, 2]]])
    spheres = spherize_mesh(Mesh.from_triangles(verts, tris),
                            SpherizeOptions(quality=quality, radius=radius))
    assert len(spheres) == surface_sphere_count(verts, tris, quality, radius)
    thesis = spherize_mesh(Mesh.from_triangles(verts, tris),
                           SpherizeOptions(quality=quality, radius=radius, fill="thesis"))
    assert len(thesis) == prim.filled_triangle_count(verts[tris], quality, radius)
    normal = rot[:, 2]
    distance = (spheres.centers - verts[0]) @ normal
    assert np.abs(distance).max() < 1e-5
    # and inside the triangles: back in the plane's own coordinates
    local = ((spheres.centers - [0.3, -1.0, 2.0]) @ rot) / [2.0, 1.5, 1]
    x, y = local[:, 0], local[:, 1]
    in_square = (x >= -1e-5) & (x <= 1 + 1e-5) & (y >= -1e-5) & (y <= 1 + 1e-5)
    in_third = (x >= 1 - 1e-5) & (y >= 0.5 * (x - 1) - 1e-5) & (y <= 1 - 0.5 * (x - 1) + 1e-5)
    assert (in_square | in_third).all()


def test_filled_L_mesh_leaves_its_missing_square_empty():
    # L.off: the strip 0<=y<=1 and the column 1<=x<=2; the square x<1, y>1 is not in it
    spheres = load_source(MODELS / "L.off", SpherizeOptions(radius=0.05), announce=None)
    x, y, z = spheres.centers.T
    assert np.abs(z).max() == 0
    assert not ((x < 1 - 1e-6) & (y > 1 + 1e-6)).any()
    assert ((x < 1) & (y < 1)).any() and ((x > 1) & (y > 1)).any()  # both arms covered


def test_iof_frame_draws_shared_edges_and_vertices_once():
    """BUG: an .iof is a triangle soup (each triangle its own 3 vertices), and
    spherize_triangles builds its frame on those unshared indices: the edge two triangles
    share is drawn twice and each shared corner gets one sphere per triangle (here 36
    spheres, 9 of them duplicates, where the mesh's frame has 27)."""
    mesh = Mesh.from_triangles(SQUARE, SQUARE_TRIS)
    options = SpherizeOptions(fill="frame", radius=0.1)
    from_mesh = spherize_mesh(mesh, options)
    from_iof = spherize_triangles(*smooth_triangles(mesh), options)
    assert len(np.unique(from_iof.centers, axis=0)) == len(from_iof)
    assert len(from_iof) == len(from_mesh)


# ------------------------------------------------------------------- 4. --max-spheres
def test_max_spheres_refusal_names_the_count_mesh():
    mesh = Mesh.from_triangles(SQUARE, SQUARE_TRIS)
    want = surface_sphere_count(SQUARE, SQUARE_TRIS, 1, 0.01)
    assert want > 1000
    with pytest.raises(InputError, match=rf"sq\.off: would make {want:,} spheres, more than "
                                         r"the limit of 1,000"):
        spherize_mesh(mesh, SpherizeOptions(radius=0.01, max_spheres=1000), "sq.off")
    edges = np.array([[0, 1], [1, 2], [0, 2], [2, 3], [0, 3]])
    want = prim.frame_sphere_count(SQUARE, edges, 1, 0.001)
    with pytest.raises(InputError, match=rf"would make {want:,} spheres"):
        spherize_mesh(mesh, SpherizeOptions(fill="frame", radius=0.001, max_spheres=1000))
    # exactly at the limit is fine
    assert len(spherize_mesh(mesh, SpherizeOptions(fill="frame", radius=0.001,
                                                   max_spheres=want))) == want


@pytest.mark.parametrize("name, radius", [
    ("tetrahedron-solid.tfo", 0.01),
    ("triangle-filled.tfo", 0.01),
    ("line.tfo", 1e-8),      # more than the primitives' own default limit of 50 million
])
def test_max_spheres_refusal_names_the_count_tfo(name, radius):
    """BUG: for .tfo files the refusal comes from the primitives, before spherize's own
    check: 'tetrahedra: 2.62e+05 spheres exceed the limit of 1000' (a rounded count), and
    for lines and points, which are built without options.max_spheres, the primitives'
    default limit: 'lines: 1.03e+08 spheres exceed the limit of 50000000' although the
    user's limit was 1,000 (and up to 50 million spheres are allocated before the check)."""
    prims = read_tfo(SCENES / name)
    p = prims[0]
    if p.kind == "tetrahedron":
        want = prim.tetrahedron_count(p.vertices, p.fill, 1, radius)
    elif p.kind == "line":
        want = prim.line_sphere_count(p.vertices[0], p.vertices[1], 1, radius)
    else:
        want = surface_sphere_count(p.vertices, [[0, 1, 2]], 1, radius)
    assert want > 1000
    with pytest.raises(InputError, match=rf"{re.escape(name)}: would make {want:,} spheres, "
                                         r"more than the limit of 1,000"):
        spherize_primitives(prims, SpherizeOptions(radius=radius, max_spheres=1000), name)


def test_max_spheres_on_the_command_line(tmp_path):
    out = tmp_path / "c.scf"
    want = load_source(MODELS / "chamfer-cube.off", SpherizeOptions(radius=0.05)).__len__()
    proc = run_cli("spherize", MODELS / "chamfer-cube.off", "-o", out, "--radius", "0.05",
                   "--max-spheres", "100")
    line = one_error_line(proc)
    assert f"would make {want:,} spheres, more than the limit of 100" in line
    assert not out.exists() and list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- 5. shading
def test_flat_shading_is_exactly_the_color():
    color = (0.9, 0.5, 0.1)
    for fill in ("filled", "frame"):
        spheres = spherize_mesh(read_off(MODELS / "chamfer-cube.off"),
                                SpherizeOptions(radius=0.1, fill=fill, shading="flat",
                                                color=color))
        assert (spheres.colors == np.float32(color)).all()
    spheres = load_source(SCENES / "pyramid.tfo",
                          SpherizeOptions(radius=0.2, shading="flat", color=color))
    assert (spheres.colors == np.float32(color)).all()


def expected_phong(n, light, view, exponent, red=(1, 1, 1), green=(0.3, 0.9, 0), blue=(0.3, 0, 0.6)):
    """The thesis' model written out: I = ka + kd max(0, n.l) + ks max(0, n.h)^e."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    l = -np.asarray(light, float) / np.linalg.norm(light)
    v = -np.asarray(view, float) / np.linalg.norm(view)
    h = (l + v) / np.linalg.norm(l + v)
    out = []
    for ka, kd, ks in (red, green, blue):
        out.append(ka + kd * max(0.0, n @ l) + ks * max(0.0, n @ h) ** exponent)
    return np.clip(out, 0, 1)


@pytest.mark.parametrize("fill", ["filled", "frame"])
def test_thesis_shading_of_a_square_facing_the_viewer(fill):
    spheres = spherize_mesh(Mesh.from_triangles(SQUARE, SQUARE_TRIS),
                            SpherizeOptions(radius=0.1, fill=fill))
    want = expected_phong((0, 0, 1), (0.1, 0.2, -1), (0, 0, -1), 6)
    assert want[2] < 1 and want[2] > 0.3  # the blue channel is not clamped: it tests e, h
    np.testing.assert_allclose(spheres.colors, np.tile(want, (len(spheres), 1)), atol=1e-6)


def test_thesis_shading_follows_light_view_and_exponent():
    options = spherize_options({"light": "0.3,-0.2,-1", "view": "0.2,0.1,-1",
                                "exponent": 2, "radius": 0.1})
    spheres = spherize_mesh(Mesh.from_triangles(SQUARE, SQUARE_TRIS), options)
    want = expected_phong((0, 0, 1), (0.3, -0.2, -1), (0.2, 0.1, -1), 2)
    np.testing.assert_allclose(spheres.colors, np.tile(want, (len(spheres), 1)), atol=1e-6)
    # light from behind: n.l < 0 for every sphere, green is its ambient 0.3
    spheres = spherize_mesh(Mesh.from_triangles(SQUARE, SQUARE_TRIS),
                            spherize_options({"light": "0,0,1", "radius": 0.1}))
    np.testing.assert_allclose(spheres.colors[:, 1], 0.3, atol=1e-6)


def write_coff(path, colors):
    lines = ["COFF", "4 2 0"]
    lines += [f"{x:g} {y:g} {z:g} {r} {g} {b} 255" for (x, y, z), (r, g, b) in zip(SQUARE, colors)]
    lines += ["3 0 1 2", "3 0 2 3"]
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("fill", ["filled", "frame"])
def test_mesh_shading_single_color_coff(tmp_path, fill):
    path = tmp_path / "one.off"
    write_coff(path, [(200, 100, 50)] * 4)
    want = read_off(path).vertex_colors[0]
    np.testing.assert_allclose(want, srgb_to_linear(np.array([200, 100, 50]) / 255), atol=1e-6)
    spheres = load_source(path, SpherizeOptions(radius=0.1, shading="mesh", fill=fill))
    np.testing.assert_allclose(spheres.colors, np.tile(want, (len(spheres), 1)), atol=1e-6)


def test_mesh_shading_vertex_colors_at_the_vertices(tmp_path):
    path = tmp_path / "four.off"
    write_coff(path, [(255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 255)])
    colors = read_off(path).vertex_colors
    spheres = load_source(path, SpherizeOptions(radius=0.1, shading="mesh", fill="frame"))
    for corner, color in zip(SQUARE, colors):
        at = np.linalg.norm(spheres.centers - corner, axis=1) < 1e-6
        np.testing.assert_allclose(spheres.colors[at], [color], atol=1e-6)
    # filled: colors interpolated, so each channel stays within the corners' range
    spheres = load_source(path, SpherizeOptions(radius=0.1, shading="mesh"))
    assert (spheres.colors >= 0).all() and (spheres.colors <= 1).all()
    assert len(np.unique(spheres.colors, axis=0)) > 4


def test_mesh_shading_without_colors_is_one_line_error():
    with pytest.raises(InputError) as info:
        load_source(MODELS / "chamfer-cube.off", SpherizeOptions(radius=0.1, shading="mesh"))
    message = str(info.value)
    assert "\n" not in message
    assert "chamfer-cube.off" in message and "no vertex or face colors" in message
    for name in ("line.tfo",):
        with pytest.raises(InputError, match="no colors for --shading mesh"):
            load_source(SCENES / name, SpherizeOptions(radius=0.1, shading="mesh"))


# ------------------------------------------------------------------------- 6. .tfo files
@pytest.mark.parametrize("path", TFO_FILES, ids=lambda p: p.name)
def test_every_tfo_example_spherizes(path):
    spheres = load_source(path, SpherizeOptions(radius=0.1), announce=None)
    spheres.validate(path.name)
    assert len(spheres) > 0 and (spheres.radii == np.float32(0.1)).all()
    vertices = np.concatenate([p.vertices for p in read_tfo(path)])
    lo, hi = vertices.min(axis=0) - 1e-6, vertices.max(axis=0) + 1e-6
    assert ((spheres.centers >= lo) & (spheres.centers <= hi)).all()


def barycentric(tet, points):
    """Barycentric coordinates ``(M, 4)`` of points in the tetrahedron ``(4, 3)``: solve
    [v1-v0 v2-v0 v3-v0] w = p - v0."""
    w = np.linalg.solve((tet[1:] - tet[0]).T, (points - tet[0]).T).T
    return np.column_stack([1 - w.sum(axis=1), w])


def test_solid_tetrahedron_spheres_lie_inside():
    tet = read_tfo(SCENES / "tetrahedron-solid.tfo")[0].vertices
    spheres = load_source(SCENES / "tetrahedron-solid.tfo", SpherizeOptions(radius=0.1))
    assert len(spheres) == prim.tetrahedron_count(tet, "solid", 1, 0.1)
    bary = barycentric(tet, spheres.centers)
    assert (bary >= -1e-6).all()   # float32 centers; the shell's on the faces
    assert (np.abs(bary).min(axis=1) < 1e-6).sum() == prim.tetrahedron_count(tet, "hollow", 1, 0.1)


def test_hollow_and_frame_tetrahedra_lie_on_faces_and_edges():
    tet = read_tfo(SCENES / "tetrahedron-hollow.tfo")[0].vertices
    hollow = load_source(SCENES / "tetrahedron-hollow.tfo", SpherizeOptions(radius=0.1))
    assert len(hollow) == prim.tetrahedron_count(tet, "hollow", 1, 0.1)
    bary = barycentric(tet, hollow.centers)
    assert (bary >= -1e-6).all() and (np.abs(bary).min(axis=1) < 1e-6).all()  # on a face
    frame = load_source(SCENES / "tetrahedron-frame.tfo", SpherizeOptions(radius=0.1))
    assert len(frame) == prim.tetrahedron_count(tet, "frame", 1, 0.1)
    bary = barycentric(tet, frame.centers)
    assert ((np.abs(bary) < 1e-6).sum(axis=1) >= 2).all()  # two zero weights: on an edge


def test_line_spheres_on_the_segment_with_both_ends():
    a, b = read_tfo(SCENES / "line.tfo")[0].vertices
    spheres = load_source(SCENES / "line.tfo", SpherizeOptions(radius=0.05))
    assert len(spheres) == prim.line_sphere_count(a, b, 1, 0.05)
    d = b - a
    t = (spheres.centers - a) @ d / (d @ d)
    off = np.linalg.norm(spheres.centers - (a + t[:, None] * d), axis=1)
    assert off.max() < 1e-6 and t.min() >= -1e-7 and t.max() <= 1 + 1e-7
    for end in (a, b):
        assert (np.linalg.norm(spheres.centers - end, axis=1) < 1e-6).sum() == 1
    gaps = np.diff(np.sort(t)) * np.linalg.norm(d)
    assert gaps.max() <= 2 * 0.05 + 1e-6  # at quality 1 neighbours touch: no gaps


def L_in_missing_corner(centers, x0=0.0):
    x, y = centers[:, 0] - x0, centers[:, 1]
    return (x > 0.7 + 1e-6) & (x <= 2 + 1e-6) & (y > 0.7 + 1e-6) & (y <= 2 + 1e-6)


def test_polygon_tfo_filled_L_covers_only_the_L():
    prims = read_tfo(SCENES / "polygon.tfo")
    filled = [p for p in prims if p.fill == "filled"][0].vertices
    # the L of the file: its missing square is x in (0.7, 2], y in (0.7, 2]
    assert set(map(tuple, filled[:, :2])) == {(0, 0), (2, 0), (2, 0.7), (0.7, 0.7),
                                               (0.7, 2), (0, 2)}
    spheres = load_source(SCENES / "polygon.tfo", SpherizeOptions(radius=0.04))
    mine = spheres.centers[spheres.centers[:, 0] < 2.25]  # the filled L; the frame is right
    assert len(mine) > 0 and not L_in_missing_corner(mine).any()
    assert np.abs(spheres.centers[:, 2]).max() == 0


@pytest.mark.parametrize("start", range(6))
def test_filled_L_any_starting_vertex_covers_only_the_L(tmp_path, start):
    """From vertex (0, 0) a fan happens to cover the L right; from other starts a fan
    triangulation would put spheres in the missing square."""
    L = [(0, 0), (2, 0), (2, 0.7), (0.7, 0.7), (0.7, 2), (0, 2)]
    L = L[start:] + L[:start]
    path = tmp_path / "L.tfo"
    path.write_text("1\n6 f t\n" + "".join(f"{x} {y} 0\n" for x, y in L))
    spheres = load_source(path, SpherizeOptions(radius=0.04))
    assert not L_in_missing_corner(spheres.centers).any()
    # area covered: about the L's area (2*0.7 + 0.7*1.3 = 2.31), each sphere ~ one sub-triangle
    x, y = spheres.centers[:, 0], spheres.centers[:, 1]
    assert ((x < 0.7) & (y > 0.7)).any() and ((x > 0.7) & (y < 0.7)).any()


# ------------------------------------------------------------------ 7. spherize_options
def test_options_map_to_phong_and_fields():
    o = spherize_options({"light": "1,2,3", "view": [0, 1, 0], "exponent": 3, "quality": 2,
                          "radius": 0.5, "color": "0.1, 0.2, 0.3", "fill": "frame",
                          "shading": "flat", "max_spheres": 7, "seed": None})
    assert isinstance(o.phong, PhongParams)
    np.testing.assert_allclose(o.phong.light, np.array([1, 2, 3]) / np.sqrt(14))
    np.testing.assert_allclose(o.phong.view, [0, 1, 0])
    assert o.phong.exponent == 3.0
    assert (o.quality, o.radius, o.fill, o.shading, o.max_spheres) == (2, 0.5, "frame", "flat", 7)
    assert o.color == (0.1, 0.2, 0.3)
    # "x y z" with spaces too; None values ignored; defaults otherwise
    o = spherize_options({"light": "0 0 -1", "radius": None})
    np.testing.assert_allclose(o.phong.light, [0, 0, -1])
    assert o.radius is None and o.quality == 1.0 and o.phong.exponent == 6.0
    np.testing.assert_allclose(o.phong.view, [0, 0, -1])


@pytest.mark.parametrize("key, value", [
    ("radius", -1), ("radius", 0), ("quality", 0), ("quality", float("nan")),
    ("exponent", "abc"), ("exponent", -1),
    ("light", "1,2"), ("light", "a,b,c"), ("view", "0,0,0"),
    ("color", "red"), ("color", [2, 0, 0]), ("max_spheres", 1.5), ("max_spheres", 0),
    ("fill", "blob"), ("shading", "gouraud"),
])
def test_options_bad_values_name_the_key(key, value):
    with pytest.raises(InputError) as info:
        spherize_options({key: value}, "scene.toml")
    message = str(info.value)
    assert message.startswith(f"scene.toml: [spherize] {key}: must be ") and "\n" not in message


@pytest.mark.parametrize("key, value", [("quality", "high"), ("radius", "0.1")])
def test_options_non_numbers_name_the_key(key, value):
    """A string for quality or radius (e.g. radius = "0.1" in a scene file) is refused by
    the key's own check, not by whatever NumPy would say."""
    with pytest.raises(InputError) as info:
        spherize_options({key: value}, "scene.toml")
    assert str(info.value) == f"scene.toml: [spherize] {key}: must be a number > 0, got {value!r}"


def test_options_unknown_key():
    with pytest.raises(InputError, match=r"scene\.toml: unknown spherize setting 'colour'"):
        spherize_options({"colour": "0,0,1", "radius": 1}, "scene.toml")


# ------------------------------------------------------------------ 8. command line
def test_cli_spherize_tfo_to_scf(tmp_path):
    out = tmp_path / "t.scf"
    proc = run_cli("spherize", SCENES / "tetrahedron-solid.tfo", "-o", out,
                   "--quality", "1", "--radius", "0.1")
    assert proc.returncode == 0, proc.stderr
    tet = read_tfo(SCENES / "tetrahedron-solid.tfo")[0].vertices
    want = prim.tetrahedron_count(tet, "solid", 1, 0.1)
    spheres = read_spheres(out).validate()
    assert len(spheres) == want
    np.testing.assert_allclose(spheres.radii, 0.1, rtol=1e-6)
    direct = load_source(SCENES / "tetrahedron-solid.tfo", SpherizeOptions(radius=0.1))
    np.testing.assert_allclose(spheres.centers, direct.centers, atol=1e-5)
    np.testing.assert_allclose(spheres.colors, direct.colors, atol=2e-3)
    assert f"{out}: {want:,} spheres from" in proc.stderr
    assert "no --radius given" not in proc.stderr


def test_cli_spherize_flags_reach_the_spheres(tmp_path, capsys):
    out = tmp_path / "c.scf"
    assert main(["spherize", str(MODELS / "chamfer-cube.off"), "-o", str(out), "--fill",
                 "frame", "--radius", "0.15", "--shading", "flat", "--color", "0.9,0.5,0.1",
                 "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    spheres = read_spheres(out)
    want = spherize_mesh(read_off(MODELS / "chamfer-cube.off"),
                         SpherizeOptions(fill="frame", radius=0.15))
    assert len(spheres) == len(want)
    np.testing.assert_allclose(spheres.colors, np.tile([0.9, 0.5, 0.1], (len(want), 1)),
                               atol=2e-3)


def test_cli_render_a_mesh(tmp_path):
    out = tmp_path / "c.png"
    proc = run_cli("render", MODELS / "chamfer-cube.off", "-o", out, "--quality", "2",
                   "--width", "48", "--height", "36", "--spp", "4", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # --quiet: not even the auto-radius notice
    image = np.asarray(Image.open(out))
    assert image.shape == (36, 48, 3)
    assert image.std() > 10 and len(np.unique(image.reshape(-1, 3), axis=0)) > 20


def test_cli_render_toml_with_spherize_table(tmp_path):
    (tmp_path / "x.tfo").write_text((SCENES / "tetrahedron-solid.tfo").read_text())
    (tmp_path / "s.toml").write_text('source = "x.tfo"\nwidth = 40\nheight = 30\nspp = 2\n'
                                     "[spherize]\nradius = 0.2\nquality = 1\n")
    tet = read_tfo(SCENES / "tetrahedron-solid.tfo")[0].vertices
    want = prim.tetrahedron_count(tet, "solid", 1, 0.2)
    auto = len(load_source(SCENES / "tetrahedron-solid.tfo", announce=lambda m: None))
    assert want != auto  # so the count shows the table was used
    proc = run_cli("render", "s.toml", "-o", "s.png", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert f"40x30, 2 spp, {want:,} spheres" in proc.stderr
    assert "no --radius given" not in proc.stderr
    assert Image.open(tmp_path / "s.png").size == (40, 30)
    # a flag beats the table
    again = prim.tetrahedron_count(tet, "solid", 1, 0.3)
    assert again != want
    proc = run_cli("render", "s.toml", "-o", "s.png", "--radius", "0.3", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert f"{again:,} spheres" in proc.stderr
    # a bad table is one line naming the file
    (tmp_path / "bad.toml").write_text('source = "x.tfo"\n[spherize]\nradious = 0.2\n')
    line = one_error_line(run_cli("render", "bad.toml", "-o", "b.png", cwd=tmp_path))
    assert "bad.toml" in line and "unknown spherize setting 'radious'" in line
    assert not (tmp_path / "b.png").exists()


@pytest.mark.parametrize("args, message", [
    (["spherize", "missing.off", "-o", "m.scf"], "missing.off: no such file"),
    (["render", "missing.off", "-o", "m.png", "--quiet"], "missing.off: no such file"),
    (["spherize", "{syntax}", "-o", "m.scf"], "syntax.tfo:4:"),
    (["spherize", "{mesh}", "-o", "m.scf", "--fill", "solid"],
     "'filled', 'thesis' or 'frame', not 'solid'"),
    (["spherize", "{mesh}", "-o", "m.png"], "spheres are written as .scf or .ply"),
    (["convert", "{tfo}", "-o", "m.iof"], "x.tfo: not a mesh"),
    (["convert", "{mesh}", "-o", "m.scf"], "convert writes .iof"),
    (["spherize", "{mesh}", "-o", "m.scf", "--quality", "0"], "--quality: must be a number > 0"),
    (["render", "{mesh}", "-o", "m.png", "--quality", "0"], "--quality: must be a number > 0"),
    (["spherize", "{mesh}", "-o", "m.scf", "--light", "1,2"], "--light: must be three"),
    (["spherize", "{mesh}", "-o", "m.scf", "--shading", "mesh", "--radius", "0.1"],
     "x.off: the mesh has no vertex or face colors"),
])
def test_cli_bad_input_one_line_status_2_no_output(tmp_path, args, message):
    (tmp_path / "syntax.tfo").write_text("# a triangle with a bad coordinate\n1\n3 f t\n"
                                         "0 0 zero\n1 0 0\n0 1 0\n")
    (tmp_path / "x.tfo").write_text((SCENES / "triangle-filled.tfo").read_text())
    (tmp_path / "x.off").write_text((MODELS / "chamfer-cube.off").read_text())
    before = sorted(p.name for p in tmp_path.iterdir())
    args = [a.format(syntax="syntax.tfo", mesh="x.off", tfo="x.tfo") for a in args]
    line = one_error_line(run_cli(*args, cwd=tmp_path))
    assert message in line
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


# --------------------------------------------------------------------------- auto shading
CUBE = Path(__file__).resolve().parents[1] / "scenes" / "chamfer-cube.off"


def test_auto_shading_bakes_phong_only_where_the_colors_are_the_image(tmp_path):
    small = dict(quality=1, radius=0.1)
    thesis = hr.load_scene(CUBE, shading="thesis", **small).spheres(lambda m: None).colors
    assert len(np.unique(thesis, axis=0)) > 10  # Phong: light and shade baked in
    # under path-traced light, a mesh without colors is a neutral --color ...
    shaded = hr.load_scene(CUBE, **small).spheres(lambda m: None).colors
    np.testing.assert_allclose(np.unique(shaded, axis=0), [[0.8, 0.8, 0.8]], atol=1e-7)
    # ... and one with colors keeps them
    colored = tmp_path / "colored.off"
    colored.write_text("COFF\n4 2 0\n0 0 0 1 0 0 1\n1 0 0 1 0 0 1\n1 1 0 1 0 0 1\n"
                       "0 1 0 1 0 0 1\n3 0 1 2\n3 0 2 3\n")
    red = hr.load_scene(colored, quality=1, radius=0.05).spheres(lambda m: None).colors
    np.testing.assert_allclose(np.unique(red, axis=0), [[1, 0, 0]])
    # the holodeck look shows the spheres' own colors: the thesis' Phong
    holodeck = hr.load_scene(CUBE, look="holodeck", **small).spheres(lambda m: None).colors
    np.testing.assert_array_equal(holodeck, thesis)
    # so do sphere files: spherize, in Python and on the command line
    np.testing.assert_array_equal(hr.spherize(CUBE, lambda m: None, **small).colors, thesis)
    assert main(["spherize", str(CUBE), "-o", str(tmp_path / "cube.scf"), "--quiet",
                 "--quality", "1", "--radius", "0.1"]) == 0
    np.testing.assert_allclose(read_spheres(tmp_path / "cube.scf").colors, thesis, atol=1e-6)
    # and a shading given is the shading used
    flat = hr.load_scene(CUBE, look="holodeck", shading="flat", color=(0.1, 0.2, 0.3),
                         **small).spheres(lambda m: None).colors
    np.testing.assert_allclose(np.unique(flat, axis=0), [[0.1, 0.2, 0.3]], atol=1e-7)
