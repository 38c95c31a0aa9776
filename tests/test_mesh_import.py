"""Mesh import: OFF (ASCII and binary, own reader), trimesh formats, triangulation, normals, .iof."""

import re
import struct
from pathlib import Path

import numpy as np
import pytest

from holorender.errors import InputError
from holorender import formats
from holorender.formats.iof import read_iof, write_iof
from holorender.formats.ply import ply_kind, write_ply_spheres
from holorender.formats.off import read_off
from holorender.sources.geometry.normals import (face_normals, polygon_normals, triangulate,
                                         vertex_normals)
from holorender.sources.geometry.normals import smooth_triangles
from holorender.sources.mesh import Mesh
from holorender.core.spheres import SphereSet


def read_mesh(path) -> Mesh:
    """A mesh file through the format registry (OFF by holorender's reader, the rest by
    trimesh); an error if it holds something else."""
    kind, mesh = formats.read(path)
    assert kind == "mesh", kind
    return mesh

MODELS = Path(__file__).resolve().parents[1] / "scenes"  # the pmp-data meshes (CREDITS.md)
REAL = sorted(MODELS.glob("*.off")) if MODELS.is_dir() else []
needs_models = pytest.mark.skipif(not REAL, reason=f"{MODELS} not found")


def header_counts(path: Path) -> tuple[int, int]:
    """V and F as the file's own header gives them (ASCII line 2, or binary int32 counts)."""
    data = path.read_bytes()
    if data.startswith(b"OFF BINARY\n"):
        counts = data[11:23]
        v, f, _ = struct.unpack("<3i", counts)
        if not 0 <= v < 10**8:
            v, f, _ = struct.unpack(">3i", counts)
        return v, f
    lines = [ln.split("#")[0].split() for ln in data.decode().splitlines()]
    lines = [ln for ln in lines if ln]
    return int(lines[1][0]), int(lines[1][1])


def shoelace(points2d: np.ndarray) -> float:
    x, y = points2d[:, 0], points2d[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def inside_polygon(point, polygon) -> bool:
    """Even-odd rule, ``point`` strictly inside ``polygon`` (k, 2)."""
    x, y = point
    inside = False
    for (x1, y1), (x2, y2) in zip(polygon, np.roll(polygon, -1, axis=0)):
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def error_of(path, *, reader=read_off) -> str:
    with pytest.raises(InputError) as info:
        reader(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    return message


# ----------------------------------------------------------------------------- real files

@needs_models
@pytest.mark.parametrize("path", REAL, ids=lambda p: p.name)
def test_real_models_load_with_header_counts(path):
    v, f = header_counts(path)
    mesh = read_off(path)
    assert mesh.vertices.shape == (v, 3) and mesh.vertices.dtype == np.float64
    assert len(mesh.face_sizes) == f
    assert mesh.face_sizes.min() >= 3
    assert mesh.face_indices.min() >= 0 and mesh.face_indices.max() < v
    assert np.isfinite(mesh.vertices).all()
    assert read_mesh(path).vertices.shape == (v, 3)


@needs_models
def test_beetle_is_little_endian_binary_without_color_counts():
    path = MODELS / "beetle.off"
    data = path.read_bytes()
    assert data.startswith(b"OFF BINARY\n")
    mesh = read_off(path)
    assert (len(mesh.vertices), len(mesh)) == (5105, 9664)
    assert (mesh.face_sizes == 3).all()
    # the file is header + counts + vertices + (n, i, j, k) per face: nothing else
    assert len(data) == 11 + 12 + 5105 * 12 + 9664 * 16
    first = np.frombuffer(data, "<f4", count=3, offset=23)
    np.testing.assert_array_equal(mesh.vertices[0], first)
    assert mesh.face_colors is None


@needs_models
def test_fandisk_all_quads_and_L_one_hexagon():
    fandisk = read_off(MODELS / "fandisk_quads.off")
    assert (fandisk.face_sizes == 4).all() and len(fandisk) == 764
    L = read_off(MODELS / "L.off")
    assert L.face_sizes.tolist() == [6]
    assert L.face_indices.tolist() == [0, 1, 2, 3, 4, 5]
    chamfer = read_off(MODELS / "chamfer-cube.off")
    assert set(chamfer.face_sizes.tolist()) == {3, 4}


@needs_models
def test_L_triangulation_covers_exactly_the_polygon():
    L = read_off(MODELS / "L.off")
    triangles, face_of = triangulate(L)
    assert triangles.shape == (4, 3) and (face_of == 0).all()
    poly = L.vertices[:, :2]
    area = sum(shoelace(poly[t]) for t in triangles)
    assert area == pytest.approx(shoelace(poly)) == pytest.approx(3.0)
    for t in triangles:
        assert inside_polygon(poly[t].mean(axis=0), poly)
    # same winding as the face: all normals along +z like the polygon's Newell normal
    np.testing.assert_allclose(polygon_normals(L), [[0, 0, 1]])
    np.testing.assert_allclose(face_normals(L.vertices, triangles), np.tile([0, 0, 1.0], (4, 1)))


@needs_models
def test_sphere_low_vertex_normals_point_outward():
    mesh = read_off(MODELS / "sphere_low.off")
    triangles, _ = triangulate(mesh)
    normals = vertex_normals(mesh.vertices, triangles)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    outward = mesh.vertices - mesh.vertices.mean(axis=0)
    assert np.mean((normals * outward).sum(axis=1) > 0) > 0.99


@needs_models
@pytest.mark.parametrize("name", ["fandisk_quads.off", "chamfer-cube.off"])
def test_quad_meshes_triangulate_like_their_faces(name):
    mesh = read_off(MODELS / name)
    triangles, face_of = triangulate(mesh)
    assert len(triangles) == int((mesh.face_sizes - 2).sum())
    assert np.all(np.diff(face_of) >= 0)
    v = mesh.vertices
    cross = np.cross(v[triangles[:, 1]] - v[triangles[:, 0]], v[triangles[:, 2]] - v[triangles[:, 0]])
    # every triangle turned like its face's Newell normal
    assert ((cross * polygon_normals(mesh)[face_of]).sum(axis=1) > 0).all()
    if name == "chamfer-cube.off":  # planar faces: the triangles' areas add up to the face's
        face_area = np.bincount(face_of, weights=0.5 * np.linalg.norm(cross, axis=1))
        starts = mesh.face_starts
        for f, (s, k) in enumerate(zip(starts, mesh.face_sizes)):
            p = v[mesh.face_indices[s:s + k]]
            newell = 0.5 * np.cross(p, np.roll(p, -1, axis=0)).sum(axis=0)
            assert face_area[f] == pytest.approx(np.linalg.norm(newell))


# ---------------------------------------------------------------- triangulation (synthetic)

def test_non_convex_quad_and_polygons():
    # a dart quad: the diagonal 0-2 lies outside; 1-3 must be used
    dart = np.array([[0, 0, 0], [2, 1, 0], [4, 0, 0], [2, 3, 0]], float)
    mesh = Mesh(dart, [4], [0, 1, 2, 3])
    triangles, _ = triangulate(mesh)
    assert sum(shoelace(dart[t, :2]) for t in triangles) == pytest.approx(shoelace(dart[:, :2]))
    assert (face_normals(dart, triangles)[:, 2] > 0).all()
    # a comb (non-convex 8-gon) and a convex octagon, in one mesh, off the xy plane
    comb = np.array([[0, 0], [5, 0], [5, 3], [4, 3], [4, 1], [1, 1], [1, 3], [0, 3]], float)
    angle = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    octagon = np.column_stack([np.cos(angle), np.sin(angle)]) + [10, 0]
    rot = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))[0]
    pts2 = np.concatenate([comb, octagon])
    pts3 = np.column_stack([pts2, np.zeros(16)]) @ rot.T
    mesh = Mesh(pts3, [8, 8], np.arange(16))
    triangles, face_of = triangulate(mesh)
    assert face_of.tolist() == [0] * 6 + [1] * 6
    for f, poly in ((0, comb), (1, octagon)):
        local = [t - 8 * f for t in triangles[face_of == f]]
        assert sum(shoelace(poly[t]) for t in local) == pytest.approx(shoelace(poly))
        for t in local:
            assert inside_polygon(poly[t].mean(axis=0), poly)
    normal = polygon_normals(mesh)
    np.testing.assert_allclose(face_normals(pts3, triangles), normal[face_of], atol=1e-9)


def test_normals_fallback_for_unused_vertex_and_degenerate_triangle():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5], [2, 0, 0]], float)
    tris = np.array([[0, 1, 2], [0, 1, 4]])  # the second has zero area
    n = vertex_normals(v, tris)
    np.testing.assert_allclose(n[3], [0, 1, 0])
    np.testing.assert_allclose(n[0], [0, 0, 1])
    np.testing.assert_allclose(face_normals(v, tris)[1], [0, 1, 0])


# ------------------------------------------------------------------------- OFF variants

def test_coff_int_colors_srgb_decoded(tmp_path):
    path = tmp_path / "c.off"
    path.write_text("COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 128 0 255\n0 1 0 0 0 255 255\n"
                    "3 0 1 2\n")
    mesh = read_off(path)
    assert mesh.vertex_colors.dtype == np.float32
    expected = ((128 / 255 + 0.055) / 1.055) ** 2.4
    np.testing.assert_allclose(mesh.vertex_colors, [[1, 0, 0], [0, expected, 0], [0, 0, 1]],
                               rtol=1e-6)


def test_coff_float_colors_and_face_colors(tmp_path):
    path = tmp_path / "c.off"
    path.write_text("COFF\n4 2 0\n0 0 0 0.5 0.25 0 1\n1 0 0 1 1 1 1\n1 1 0 0 0 0 1\n"
                    "0 1 0 0.1 0.2 0.3 1\n3 0 1 2 0.5 0.5 0.5\n3 0 2 3 1.0 0 0 0.5\n")
    mesh = read_off(path)
    np.testing.assert_allclose(mesh.vertex_colors[0], [0.5, 0.25, 0])
    np.testing.assert_allclose(mesh.face_colors, [[0.5, 0.5, 0.5], [1, 0, 0]])


def test_face_colors_as_bytes_and_missing_on_some_faces(tmp_path):
    path = tmp_path / "f.off"
    path.write_text("OFF\n4 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2 255 0 0\n"
                    "3 0 2 3\n4 0 1 2 3 0 255 0 128\n")
    mesh = read_off(path)
    np.testing.assert_allclose(mesh.face_colors, [[1, 0, 0], [1, 1, 1], [0, 1, 0]])
    assert mesh.face_sizes.tolist() == [3, 3, 4]
    assert mesh.face_indices.tolist() == [0, 1, 2, 0, 2, 3, 0, 1, 2, 3]


def test_noff_cnoff_stoff_and_comments_everywhere(tmp_path):
    noff = tmp_path / "n.off"
    noff.write_text("# leading comment\n\nNOFF # keyword comment\n# between\n3 1 3 # counts\n"
                    "0 0 0 0 0 1 # v0\n1 0 0 0 0 1\n\n# blank and comment\n0 1 0 0 0 1\r\n"
                    "3 0 1 2 # face\n# trailing\n")
    mesh = read_off(noff)
    assert mesh.vertices.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    assert mesh.vertex_colors is None
    cnoff = tmp_path / "cn.off"
    cnoff.write_text("CNOFF\n3 1 0\n0 0 0 0 0 1 1 0 0 1\n1 0 0 0 0 1 0 1 0 1\n"
                     "0 1 0 0 0 1 0 0 1 1\n3 0 1 2\n")
    mesh = read_off(cnoff)
    np.testing.assert_allclose(mesh.vertex_colors, np.eye(3))
    stoff = tmp_path / "st.off"
    stoff.write_text("STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n")
    assert read_off(stoff).vertices.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    no_keyword = tmp_path / "nk.off"
    no_keyword.write_text("3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    assert len(read_off(no_keyword)) == 1


def _binary_off(order, faces, colors=None, with_count=True, keyword=b"OFF"):
    """Bytes of a binary OFF with 5 vertices and the given faces (lists of indices)."""
    vertices = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 1.5, 0]])
    i4, f4 = np.dtype(order + "i4"), np.dtype(order + "f4")
    parts = [keyword + b" BINARY\n", np.array([5, len(faces), 0], i4).tobytes(),
             vertices.astype(f4).tobytes()]
    for k, face in enumerate(faces):
        parts.append(np.array([len(face), *face], i4).tobytes())
        if with_count:
            color = [] if colors is None or colors[k] is None else colors[k]
            parts.append(np.array([len(color)], i4).tobytes())
            parts.append(np.array(color, f4).tobytes())
    return b"".join(parts)


@pytest.mark.parametrize("order", [">", "<"])
def test_binary_off_both_byte_orders_with_face_colors(tmp_path, order):
    faces = [[0, 1, 2], [0, 2, 3], [0, 1, 2, 3], [0, 1, 2, 4, 3], [2, 4, 3]]
    colors = [[1, 0, 0], [0, 1, 0, 1], [0, 0, 1], None, [0.5, 0.5, 0.5, 0.25]]
    path = tmp_path / "b.off"
    path.write_bytes(_binary_off(order, faces, colors))
    mesh = read_off(path)
    assert mesh.face_sizes.tolist() == [3, 3, 4, 5, 3]
    assert mesh.face_indices.tolist() == sum(faces, [])
    np.testing.assert_allclose(mesh.vertices[4], [0.5, 1.5, 0])
    np.testing.assert_allclose(mesh.face_colors, [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1],
                                                  [0.5, 0.5, 0.5]])


def test_binary_off_without_color_counts_big_endian(tmp_path):
    path = tmp_path / "b.off"
    path.write_bytes(_binary_off(">", [[0, 1, 2], [0, 2, 3]], with_count=False))
    mesh = read_off(path)
    assert mesh.face_indices.tolist() == [0, 1, 2, 0, 2, 3]


def test_binary_coff_vertex_colors(tmp_path):
    rgba = np.array([[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1]], ">f4")
    xyz = np.eye(3, dtype=">f4")
    data = (b"COFF BINARY\n" + np.array([3, 1, 0], ">i4").tobytes()
            + np.concatenate([xyz, rgba], axis=1).astype(">f4").tobytes()
            + np.array([3, 0, 1, 2, 0], ">i4").tobytes())
    path = tmp_path / "c.off"
    path.write_bytes(data)
    mesh = read_off(path)
    np.testing.assert_allclose(mesh.vertex_colors, np.eye(3))
    np.testing.assert_allclose(mesh.vertices, np.eye(3))


# ----------------------------------------------------------------------------- bad input

GOOD_VERTICES = "0 0 0\n1 0 0\n0 1 0\n"


@pytest.mark.parametrize("text, line, words", [
    ("OFF\n4 1 0\n" + GOOD_VERTICES + "3 0 1 2\n", 6, "vertex 3"),          # too few vertices
    ("OFF\n3 2 0\n" + GOOD_VERTICES + "3 0 1 2\n", 6, "1 of 2 faces"),      # too few faces
    ("OFF\n3 1 0\n" + GOOD_VERTICES + "3 0 1 2\n3 0 1 2\n", 7, "more data"),
    ("OFF\n3 1 0\n" + GOOD_VERTICES + "3 0 1 3\n", 6, "out of range"),
    ("OFF\n3 1 0\n" + GOOD_VERTICES + "3 0 1 -1\n", 6, "out of range"),
    ("OFF\n3 1 0\n" + GOOD_VERTICES + "2 0 1\n", 6, "needs a whole number >= 3"),
    ("OFF\n3 1 0\n" + GOOD_VERTICES + "4 0 1 2\n", 6, "lists 3 indices"),
    ("OFF\n3 1 0\n" + GOOD_VERTICES + "3 0 1 2 7\n", 6, "colormap"),
    ("OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", 4, "'zero' is not a number"),
    ("OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", 4, "NaN or infinity"),
    ("OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", 4, "NaN or infinity"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n", 4, "file ends after 2 of 3 vertices"),
    ("OFF\n", 1, "counts"),
    ("COFF\n3 1 0\n0 0 0 1 0 0\n1 0 0 1.5 0 0\n0 1 0 0 0 1\n3 0 1 2\n", 4, "out of range"),
    ("OFF\n3 1 0\n" + GOOD_VERTICES + "3 0 1 2 300 0 0\n", 6, "out of range"),
    ("PLY\n3 1 0\n", 1, "not an OFF file"),
    ("# a comment\n4OFF\n3 1 0\n", 2, "4-D"),
    ("nOFF\n3\n3 1 0\n", 1, "nOFF"),
])
def test_bad_ascii_off_names_file_and_line(tmp_path, text, line, words):
    path = tmp_path / "bad.off"
    path.write_text(text)
    message = error_of(path)
    assert message.startswith(f"{path}:{line}: "), message
    assert words in message


def test_missing_and_empty_files(tmp_path):
    assert "no such file" in error_of(tmp_path / "nothing.off")
    (tmp_path / "empty.off").write_bytes(b"")
    assert "empty" in error_of(tmp_path / "empty.off")
    assert "folder" in error_of(tmp_path, reader=read_off)


@pytest.mark.parametrize("mutate, words", [
    (lambda d: d[:-6], "file ends"),
    (lambda d: d[:-4] + np.array([9], ">i4").tobytes(), "out of range"),
    (lambda d: d + b"garbage!", "after the last face"),
])
def test_bad_binary_off_names_byte_offset(tmp_path, mutate, words):
    path = tmp_path / "bad.off"
    path.write_bytes(mutate(_binary_off(">", [[0, 1, 2], [0, 2, 3]], with_count=False)))
    message = error_of(path)
    assert re.match(re.escape(str(path)) + r":byte \d+: ", message), message
    assert words in message


def test_binary_nan_vertex_and_short_counts(tmp_path):
    data = bytearray(_binary_off(">", [[0, 1, 2]]))
    data[11 + 12 + 4:11 + 12 + 8] = np.array([np.nan], ">f4").tobytes()
    path = tmp_path / "nan.off"
    path.write_bytes(bytes(data))
    assert re.search(r":byte 23: NaN or infinity in vertex 0", error_of(path))
    path.write_bytes(b"OFF BINARY\n\0\0")
    assert ":byte 11: " in error_of(path)


# ------------------------------------------------------------------------------- .iof

def test_iof_round_trip_exact(tmp_path):
    rng = np.random.default_rng(1)
    v = rng.normal(size=(50, 3, 3)) * 1e3
    n = rng.normal(size=(50, 3, 3))
    path = tmp_path / "t.iof"
    write_iof(path, v, n)
    v2, n2 = read_iof(path)
    assert v2.shape == n2.shape == (50, 3, 3) and v2.dtype == np.float64
    np.testing.assert_array_equal(v2, v)
    np.testing.assert_array_equal(n2, n)


def test_iof_comments_blank_lines(tmp_path):
    path = tmp_path / "t.iof"
    path.write_text("# one triangle\n\n0 0 0 0 0 1\n1 0 0 0 0 1 # v1\n\n0 1 0 0 0 1\r\n")
    v, n = read_iof(path)
    assert v.tolist() == [[[0, 0, 0], [1, 0, 0], [0, 1, 0]]]
    assert (n[..., 2] == 1).all()


@pytest.mark.parametrize("text, line, words", [
    ("0 0 0 0 0 1\n1 0 0 0 0\n0 1 0 0 0 1\n", 2, "6 numbers"),
    ("0 0 0 0 0 1\n1 0 0 0 0 1\n", 2, "multiple of 3"),
    ("0 0 0 0 0 1\n1 0 x 0 0 1\n0 1 0 0 0 1\n", 2, "'x' is not a number"),
    ("0 0 0 0 0 1\n1 0 0 0 nan 1\n0 1 0 0 0 1\n", 2, "NaN or infinity in ny"),
])
def test_bad_iof_names_line(tmp_path, text, line, words):
    path = tmp_path / "bad.iof"
    path.write_text(text)
    message = error_of(path, reader=read_iof)
    assert message.startswith(f"{path}:{line}: "), message
    assert words in message


@needs_models
def test_smooth_triangles_round_trip_through_iof(tmp_path):
    mesh = read_off(MODELS / "chamfer-cube.off")
    v, n = smooth_triangles(mesh)
    assert v.shape == n.shape == (44, 3, 3)
    np.testing.assert_allclose(np.linalg.norm(n, axis=2), 1.0)
    write_iof(tmp_path / "c.iof", v, n)
    v2, n2 = read_iof(tmp_path / "c.iof")
    np.testing.assert_array_equal(v2, v)
    np.testing.assert_array_equal(n2, n)


# ------------------------------------------------------------------------ trimesh formats

@pytest.fixture
def colored_box():
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box()
    colors = np.zeros((8, 4), np.uint8)
    colors[:, 0], colors[:, 3] = 255, 255
    colors[::2, 1] = 128
    box.visual.vertex_colors = colors
    return box


@pytest.mark.parametrize("ext", [".obj", ".stl", ".ply", ".glb"])
def test_trimesh_formats_load(tmp_path, colored_box, ext):
    path = tmp_path / f"box{ext}"
    colored_box.export(path)
    mesh = read_mesh(path)
    assert len(mesh) == 12 and (mesh.face_sizes == 3).all()
    np.testing.assert_allclose(np.abs(mesh.vertices).max(), 0.5)
    if ext == ".ply":
        assert ply_kind(path) == "mesh"
        assert mesh.vertex_colors is not None
        green = ((128 / 255 + 0.055) / 1.055) ** 2.4
        order = np.argsort(mesh.vertices @ [100, 10, 1])
        want = np.zeros((8, 3), np.float32)
        want[:, 0] = 1
        want[::2, 1] = green
        want = want[np.argsort(colored_box.vertices @ [100, 10, 1])]
        np.testing.assert_allclose(mesh.vertex_colors[order], want, rtol=1e-5)


def test_trimesh_face_colors_and_scene(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box()
    box.visual.face_colors = np.tile([0, 255, 0, 255], (12, 1)).astype(np.uint8)
    box.export(tmp_path / "f.ply")
    mesh = read_mesh(tmp_path / "f.ply")
    np.testing.assert_allclose(mesh.face_colors, np.tile([0, 1, 0], (12, 1)))
    scene = trimesh.Scene([trimesh.creation.box(),
                           trimesh.creation.icosphere(subdivisions=1)])
    scene.export(tmp_path / "s.glb")
    assert len(read_mesh(tmp_path / "s.glb")) == 12 + 80


def test_ply_kind_tells_meshes_spheres_and_clouds(tmp_path):
    spheres = SphereSet(np.zeros((2, 3), np.float32) + [[0, 0, 0], [1, 1, 1]],
                        np.ones(2, np.float32), np.ones((2, 3), np.float32))
    write_ply_spheres(tmp_path / "s.ply", spheres)
    assert ply_kind(tmp_path / "s.ply") == "spheres"
    (tmp_path / "c.ply").write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                    "property float y\nproperty float z\nend_header\n0 0 0\n")
    assert ply_kind(tmp_path / "c.ply") == "cloud"
    (tmp_path / "x.ply").write_text("not a ply\n")
    assert "not a PLY" in error_of(tmp_path / "x.ply", reader=ply_kind)


def test_trimesh_bad_files_one_line_errors(tmp_path):
    pytest.importorskip("trimesh")
    (tmp_path / "bad.glb").write_bytes(b"glTF\x07\0\0\0 garbage")
    assert "cannot read" in error_of(tmp_path / "bad.glb", reader=read_mesh)
    (tmp_path / "bad.stl").write_bytes(b"\x00" * 10)
    error_of(tmp_path / "bad.stl", reader=read_mesh)
    assert "no such file" in error_of(tmp_path / "none.obj", reader=read_mesh)
    assert "unknown file type '.mesh'" in error_of(tmp_path / "x.mesh", reader=formats.read)
