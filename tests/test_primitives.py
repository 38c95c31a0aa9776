"""Primitives built of spheres (holorender.sources.geometry.primitives) and per-sphere Phong shading
(holorender.sources.shading)."""

import math
import time

import numpy as np
import pytest

from holorender.errors import InputError
from holorender.sources.geometry import primitives as P
from holorender.sources.geometry.surface_fill import surface_sphere_count
from holorender.sources import shading as S


def seg_distance(p, a, b):
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.einsum("ij,ij->i", d, d), 0, 1)
    return np.linalg.norm(p - (a + t[:, None] * d), axis=1)


def nearest_neighbour(c):
    d = np.linalg.norm(c[:, None] - c[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return d.min(axis=1)


# ----------------------------------------------------------------------------- lines

@pytest.mark.parametrize("length, q, r, want", [
    (1.0, 1.0, 0.1, 6),      # 5 intervals of exactly 2r
    (1.0, 2.0, 0.1, 11),     # 10 intervals of r
    (1.0, 0.5, 0.1, 4),      # ceil(2.5) = 3 intervals
    (0.01, 1.0, 0.1, 2),     # shorter than a diameter: still both ends
    (0.0, 1.0, 0.1, 1),      # zero length: one sphere
    (3.0, 1.0, 0.25, 7),
])
def test_line_counts(length, q, r, want):
    a, b = np.zeros((1, 3)), np.array([[0.0, length, 0.0]])
    assert P.line_sphere_count(a, b, q, r) == want
    c, owner, t = P.line_spheres(a, b, q, r)
    assert len(c) == want and (owner == 0).all()
    assert t[0] == 0 and t[-1] == (1.0 if length > 0 else 0.0)


def test_line_counts_formula_many():
    rng = np.random.default_rng(1)
    a, b = rng.uniform(-2, 2, (500, 3)), rng.uniform(-2, 2, (500, 3))
    q, r = 1.7, 0.06
    d = np.linalg.norm(b - a, axis=1)
    want = np.maximum(1, np.ceil(d * q / (2 * r))) + 1
    c, owner, t = P.line_spheres(a, b, q, r)
    assert np.array_equal(np.bincount(owner, minlength=500), want)
    assert P.line_sphere_count(a, b, q, r) == want.sum() == len(c)
    # on the segment, at the stated t, evenly spaced, ends included
    assert seg_distance(c, a[owner], b[owner]).max() < 1e-12
    assert np.allclose(c, a[owner] + t[:, None] * (b - a)[owner])
    assert t.min() == 0 and t.max() == 1
    ends = np.flatnonzero(np.diff(owner)) + 1
    assert (t[ends] == 0).all() and (t[ends - 1] == 1).all()


@pytest.mark.parametrize("q, check", [
    (1.0, lambda nn, r: (nn <= 2 * r + 1e-12).all() and (nn > r).all()),       # touching
    (0.5, lambda nn, r: (nn > 2 * r).all()),                                    # gaps
    (2.0, lambda nn, r: (nn < 2 * r).all()),                                    # overlap
])
def test_line_quality_semantics(q, check):
    rng = np.random.default_rng(2)
    r = 0.05
    for _ in range(20):
        a = rng.uniform(-1, 1, 3)
        u = rng.normal(size=3)
        b = a + u / np.linalg.norm(u) * rng.uniform(4 * r, 2.0)
        c, _, _ = P.line_spheres(a[None], b[None], q, r)
        assert check(nearest_neighbour(c), r)


def test_line_touching_exactly_at_q1():
    c, _, _ = P.line_spheres([[0, 0, 0]], [[1, 0, 0]], 1.0, 0.1)
    assert np.allclose(nearest_neighbour(c), 0.2)


def test_line_errors():
    with pytest.raises(InputError):
        P.line_spheres([[0, 0, 0]], [[1, 0, 0]], 0, 0.1)
    with pytest.raises(InputError):
        P.line_spheres([[0, 0, 0]], [[1, 0, 0]], 1, -0.1)
    with pytest.raises(InputError):
        P.line_spheres([[0, 0, 0]], [[1, 0, 0], [2, 0, 0]], 1, 0.1)
    with pytest.raises(InputError):
        P.line_spheres([[0, 0, np.nan]], [[1, 0, 0]], 1, 0.1)
    with pytest.raises(InputError, match="limit"):
        P.line_spheres([[0, 0, 0]], [[1, 0, 0]], 1, 1e-9)
    assert P.line_sphere_count([[0, 0, 0]], [[1, 0, 0]], 1, 1e-9) == 500_000_001


def test_point_spheres():
    c, owner = P.point_spheres([[1, 2, 3], [0, 0, 0]], 0.1)
    assert c.shape == (2, 3) and c.dtype == np.float64 and list(owner) == [0, 1]


# ----------------------------------------------------------------------------- frames

SQUARE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
TWO_TRIANGLES = np.array([[0, 1, 2], [0, 2, 3]])


def test_triangle_edges_two_triangles():
    e = P.triangle_edges(TWO_TRIANGLES)
    assert e.tolist() == [[0, 1], [0, 2], [0, 3], [1, 2], [2, 3]]


def test_polygon_edges_csr():
    # a square and a triangle sharing the edge 1-2 (given in the other direction)
    e = P.polygon_edges([4, 3], [0, 1, 2, 3, 2, 1, 4])
    assert e.tolist() == [[0, 1], [0, 3], [1, 2], [1, 4], [2, 3], [2, 4]]
    assert P.polygon_edges([], []).shape == (0, 2)


def test_frame_one_sphere_per_vertex():
    q, r = 1.0, 0.05
    edges = P.triangle_edges(TWO_TRIANGLES)
    c, owner, t, isv, vid = P.frame_spheres(SQUARE, edges, q, r)
    assert isv.sum() == 4 and sorted(vid[isv]) == [0, 1, 2, 3] and (vid[~isv] == -1).all()
    assert np.allclose(c[isv], SQUARE[vid[isv]])
    # no sphere twice: nothing coincides
    assert nearest_neighbour(c).min() > 1e-6
    # count: vertices + interior spheres of each unique edge
    d = np.linalg.norm(SQUARE[edges[:, 1]] - SQUARE[edges[:, 0]], axis=1)
    n = np.maximum(1, np.ceil(d * q / (2 * r)))
    assert len(c) == 4 + (n - 1).sum() == P.frame_sphere_count(SQUARE, edges, q, r)
    # owner_edge and t locate every sphere on its edge, vertex spheres at t = 0 or 1
    a, b = SQUARE[edges[owner, 0]], SQUARE[edges[owner, 1]]
    assert np.allclose(c, a + t[:, None] * (b - a))
    assert set(np.unique(t[isv])) <= {0.0, 1.0}
    assert ((t[~isv] > 0) & (t[~isv] < 1)).all()
    # neighbours along an edge touch at q = 1 (the square's sides are 10 diameters)
    assert nearest_neighbour(c).max() <= 2 * r + 1e-12


def test_frame_deduplicates_edges_given_twice():
    per_triangle = TWO_TRIANGLES[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2)   # 6, 0-2 twice
    assert len(per_triangle) == 6
    both_ways = np.concatenate([per_triangle, per_triangle[:, ::-1]])
    c1 = P.frame_spheres(SQUARE, P.triangle_edges(TWO_TRIANGLES), 1.0, 0.05)[0]
    c2, owner, t, isv, _ = P.frame_spheres(SQUARE, both_ways, 1.0, 0.05)
    assert len(c1) == len(c2)
    assert np.allclose(np.sort(c1, axis=0), np.sort(c2, axis=0))
    assert (owner < 6).all()     # the first occurrences
    a, b = SQUARE[both_ways[owner, 0]], SQUARE[both_ways[owner, 1]]
    assert np.allclose(c2, a + t[:, None] * (b - a))


def test_frame_errors():
    with pytest.raises(InputError, match="out of range"):
        P.frame_spheres(SQUARE, [[0, 4]], 1, 0.1)
    c = P.frame_spheres(SQUARE, np.zeros((0, 2), int), 1, 0.1)[0]
    assert c.shape == (0, 3)


# ----------------------------------------------------------------------------- triangles

def right_triangle(area):
    leg = math.sqrt(2 * area)
    return np.array([[0, 0, 0], [leg, 0, 0], [0, leg, 0]], float)


@pytest.mark.parametrize("m, q, want_k", [(0, 1, 0), (1, 1, 1), (2, 1, 2), (3, 1, 3),
                                           (2, 2, 4), (3, 0.5, 1), (2, 1.5, 3)])
def test_triangle_levels_vs_area(m, q, want_k):
    r = 0.05
    tri = right_triangle(math.pi * r * r * 4 ** m * 1.5)     # between 4^m and 4^(m+1) discs
    assert P.triangle_levels(tri, q, r)[0] == want_k
    assert P.filled_triangle_count(tri, q, r) == 4 ** want_k
    c, owner, bary = P.filled_triangle_spheres(tri, q, r)
    assert len(c) == 4 ** want_k


def test_triangle_levels_exact_powers():
    r = 0.1
    for m in range(5):
        tri = right_triangle(math.pi * r * r * 4 ** m)        # exactly 4^m discs
        assert P.triangle_levels(tri, 1, r)[0] == m


def test_small_or_degenerate_triangle_is_one_centroid_sphere():
    tris = np.array([right_triangle(1e-6),
                     [[0, 0, 0], [1, 0, 0], [2, 0, 0]],        # collinear
                     [[1, 1, 1], [1, 1, 1], [1, 1, 1]]], float)  # a point
    c, owner, bary = P.filled_triangle_spheres(tris, 1, 0.1)
    assert len(c) == 3 and list(owner) == [0, 1, 2]
    assert np.allclose(c, tris.mean(axis=1)) and np.allclose(bary, 1 / 3)


def reference_subdivision(k):
    """Midpoint subdivision done the obvious recursive way (barycentric vertices)."""
    tris = [np.eye(3)]
    for _ in range(k):
        nxt = []
        for a, b, c in tris:
            ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
            nxt += [np.array(x) for x in ([a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca])]
        tris = nxt
    return np.array([t.mean(axis=0) for t in tris])


@pytest.mark.parametrize("k", [0, 1, 2, 3, 4])
def test_triangle_template_is_midpoint_subdivision(k):
    got = P._triangle_template(k)
    want = reference_subdivision(k)
    assert got.shape == want.shape == (4 ** k, 3)
    key = lambda w: w[np.lexsort(np.round(w, 12).T)]
    assert np.allclose(key(got), key(want), atol=1e-12)


def test_filled_triangles_inside_and_exact_bary():
    rng = np.random.default_rng(3)
    tri = rng.uniform(-1, 1, (200, 3, 3))
    tri[0] = [[0, 0, 0], [0, 1, 0], [0, 0, 1]]     # zero coordinates
    q, r = 1.3, 0.04
    c, owner, bary = P.filled_triangle_spheres(tri, q, r)
    k = P.triangle_levels(tri, q, r)
    assert np.array_equal(np.bincount(owner, minlength=200), 4 ** k)
    assert len(c) == P.filled_triangle_count(tri, q, r)
    assert (np.diff(owner) >= 0).all()                      # grouped in input order
    assert bary.min() > 0 and bary.max() < 1 and np.allclose(bary.sum(axis=1), 1)
    assert np.allclose(np.einsum("mv,mvc->mc", bary, tri[owner]), c)
    assert np.allclose(P.barycentric(c, tri[owner]), bary, atol=1e-8)
    # no two spheres of one triangle coincide
    big = np.flatnonzero(owner == np.argmax(k))
    assert nearest_neighbour(c[big]).min() > 1e-9


def test_filled_triangle_refuses_absurd_sizes():
    tri = right_triangle(1.0)
    assert P.filled_triangle_count(tri, 1, 1e-6) == 4 ** 19
    with pytest.raises(InputError, match="limit"):
        P.filled_triangle_spheres(tri, 1, 1e-6)
    with pytest.raises(InputError, match="limit"):
        P.filled_triangle_spheres(tri, 1, 0.01, max_spheres=100)


# ----------------------------------------------------------------------------- barycentric

def test_barycentric_vertices_and_sum():
    rng = np.random.default_rng(4)
    tri = rng.uniform(-1, 1, (50, 3, 3))
    for i in range(3):
        w = P.barycentric(tri[:, i], tri)
        assert np.allclose(w, np.eye(3)[i], atol=1e-9)
    p = rng.uniform(-1, 1, (50, 3))
    assert np.allclose(P.barycentric(p, tri).sum(axis=1), 1)


def test_barycentric_zero_coordinates_edges_and_projection():
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)    # a vertex at the origin
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0],            # vertices
                    [0.5, 0, 0], [0, 0.5, 0], [0.5, 0.5, 0],    # edge midpoints
                    [0.25, 0.25, 3.0]])                         # off the plane
    w = P.barycentric(pts, tri)
    want = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5],
            [0.5, 0.25, 0.25]]
    assert np.allclose(w, want, atol=1e-12)
    assert np.isfinite(w).all()
    # a triangle in a coordinate plane, every vertex with zero coordinates
    tri2 = np.array([[0, 0, 0], [0, 0, 2], [0, 3, 0]], float)
    assert np.allclose(P.barycentric(tri2, tri2), np.eye(3))


def test_barycentric_degenerate_is_finite():
    tri = np.array([[[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[1, 1, 1]] * 3], float)
    w = P.barycentric([[0.5, 0, 0], [1, 1, 1]], tri)
    assert np.isfinite(w).all() and np.allclose(w.sum(axis=1), 1)
    assert np.allclose(w @ np.ones(3), 1)
    assert np.allclose(np.einsum("mv,mvc->mc", w, tri), [[0.5, 0, 0], [1, 1, 1]])


# ----------------------------------------------------------------------------- tetrahedra

UNIT_TET = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)


def expected_levels(volume, q, r):
    L = 0
    while math.cbrt(volume / 8 ** L / 2.3 / math.pi) > r / q * (1 + 1e-9):
        L += 1
    return L


def tet_weights(p, tet):
    """Barycentric weights of points in tetrahedra by solving the 3x3 system."""
    m = np.transpose(tet[:, 1:] - tet[:, :1], (0, 2, 1))
    w = np.linalg.solve(m, (p - tet[:, 0])[..., None])[..., 0]
    return np.concatenate([1 - w.sum(axis=1, keepdims=True), w], axis=1)


@pytest.mark.parametrize("scale, q, r", [(1, 1, 0.05), (1, 1, 0.5), (2, 1, 0.05),
                                         (1, 2, 0.05), (1, 0.5, 0.05), (0.1, 1, 0.05)])
def test_solid_tetrahedron_counts(scale, q, r):
    tet = UNIT_TET * scale
    L = expected_levels(scale ** 3 / 6, q, r)
    assert P.tetrahedron_levels(tet, q, r)[0] == L
    assert P.tetrahedron_count(tet, "solid", q, r, surface="thesis") == 8 ** L
    res = P.tetrahedron_spheres(tet, "solid", q, r, surface="thesis")
    assert len(res) == 8 ** L and res.fill == "solid"
    # by default the leaves sit inside a shell of the filled faces
    shell = P.tetrahedron_count(tet, "hollow", q, r)
    assert P.tetrahedron_count(tet, "solid", q, r) == 8 ** L + shell
    assert len(P.tetrahedron_spheres(tet, "solid", q, r)) == 8 ** L + shell


def test_solid_tetrahedra_inside_and_split_volumes():
    rng = np.random.default_rng(5)
    tets = rng.uniform(-1, 1, (30, 4, 3))
    q, r = 1.0, 0.06
    res = P.tetrahedron_spheres(tets, "solid", q, r, surface="thesis")
    L = P.tetrahedron_levels(tets, q, r)
    assert np.array_equal(np.bincount(res.owner, minlength=30), 8 ** L)
    w = tet_weights(res.centers, tets[res.owner])
    assert w.min() > 0 and np.allclose(w, res.weights)
    # every leaf of an L-level split has volume V / 8^L, and they fill the tetrahedron
    for level in range(4):
        leaves = np.einsum("nvw,wc->nvc", P._tet_leaf_template(level) / 2.0 ** level, UNIT_TET)
        vol = P.tetrahedron_volumes(leaves)
        assert np.allclose(vol, 1 / 6 / 8 ** level)
    assert len(np.unique(np.round(res.centers, 9), axis=0)) == len(res)
    # with the shell: its spheres on the faces (one weight zero), the leaves inside
    full = P.tetrahedron_spheres(tets, "solid", q, r)
    w = tet_weights(full.centers, tets[full.owner])
    assert w.min() > -1e-9 and np.allclose(w, full.weights)
    on_face = np.abs(w).min(axis=1) < 1e-9
    assert on_face.sum() == P.tetrahedron_count(tets, "hollow", q, r)


def test_tetrahedron_frame_and_hollow():
    q, r = 1.0, 0.05
    fr = P.tetrahedron_spheres(UNIT_TET, "frame", q, r)
    assert fr.is_vertex.sum() == 4 and sorted(fr.vertex_id[fr.is_vertex]) == [0, 1, 2, 3]
    d = np.linalg.norm(UNIT_TET[P.TET_EDGES[:, 1]] - UNIT_TET[P.TET_EDGES[:, 0]], axis=1)
    n = np.maximum(1, np.ceil(d * q / (2 * r)))
    assert len(fr) == 4 + (n - 1).sum() == P.tetrahedron_count(UNIT_TET, "frame", q, r)
    e = P.TET_EDGES[fr.part]
    a, b = UNIT_TET[e[:, 0]], UNIT_TET[e[:, 1]]
    assert np.allclose(fr.centers, a + fr.t[:, None] * (b - a))

    faces = UNIT_TET[P.TET_FACES]
    k = P.triangle_levels(faces, q, r)
    thesis = P.tetrahedron_spheres(UNIT_TET, "hollow", q, r, surface="thesis")
    assert len(thesis) == (4 ** k).sum() == P.tetrahedron_count(UNIT_TET, "hollow", q, r,
                                                                 surface="thesis")
    ho = P.tetrahedron_spheres(UNIT_TET, "hollow", q, r)
    # the four faces as one surface: the six edges and four corners drawn once
    assert len(ho) == surface_sphere_count(UNIT_TET, P.TET_FACES, q, r) \
        == P.tetrahedron_count(UNIT_TET, "hollow", q, r)
    assert len(np.unique(np.round(ho.centers, 9), axis=0)) == len(ho)
    for res in (thesis, ho):
        assert np.allclose(np.einsum("mv,mvc->mc", res.bary, faces[res.part]), res.centers)
        assert res.bary.min() >= 0
        # on the surface: some weight w.r.t. the tetrahedron is zero
        w = tet_weights(res.centers, np.broadcast_to(UNIT_TET, (len(res), 4, 3)))
        assert np.abs(w).min(axis=1).max() < 1e-12 and w.min() > -1e-12


def test_tet_faces_point_outwards():
    for pts, faces in ((UNIT_TET, P.TET_FACES),
                       (np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [.5, .5, 1]]),
                        P.PYRAMID_FACES)):
        tri = pts[faces]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        assert (np.einsum("ij,ij->i", n, tri[:, 0] - pts.mean(axis=0)) > 0).all()


def test_bad_fill():
    with pytest.raises(InputError, match="fill"):
        P.tetrahedron_spheres(UNIT_TET, "filled", 1, 0.1)
    with pytest.raises(InputError, match="shape"):
        P.tetrahedron_spheres(UNIT_TET[:3], "solid", 1, 0.1)


# ----------------------------------------------------------------------------- pyramids

PYR = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 0.8]], float)


def test_pyramid_frame():
    q, r = 1.0, 0.05
    res = P.pyramid_spheres(PYR, "frame", q, r)
    assert res.is_vertex.sum() == 5 and sorted(res.vertex_id[res.is_vertex]) == list(range(5))
    e = P.PYRAMID_EDGES
    d = np.linalg.norm(PYR[e[:, 1]] - PYR[e[:, 0]], axis=1)
    n = np.maximum(1, np.ceil(d * q / (2 * r)))
    assert len(res) == 5 + (n - 1).sum() == P.pyramid_count(PYR, "frame", q, r)
    assert nearest_neighbour(res.centers).min() > 1e-6


def test_pyramid_hollow_and_solid():
    q, r = 1.0, 0.04
    faces = PYR[P.PYRAMID_FACES]
    thesis = P.pyramid_spheres(PYR, "hollow", q, r, surface="thesis")
    assert len(thesis) == (4 ** P.triangle_levels(faces, q, r)).sum()
    ho = P.pyramid_spheres(PYR, "hollow", q, r)
    assert len(ho) == surface_sphere_count(PYR, P.PYRAMID_FACES, q, r)
    for res in (thesis, ho):
        assert set(np.unique(res.part)) == set(range(6))
        assert np.allclose(np.einsum("mv,mvc->mc", res.bary, faces[res.part]), res.centers)

    tets = PYR[P.PYRAMID_TETS]
    L = P.tetrahedron_levels(tets, q, r)
    so = P.pyramid_spheres(PYR, "solid", q, r, surface="thesis")
    assert len(so) == (8 ** L).sum() == P.pyramid_count(PYR, "solid", q, r, surface="thesis")
    w = tet_weights(so.centers, tets[so.part])
    assert w.min() > 0                                    # inside its half of the pyramid
    so = P.pyramid_spheres(PYR, "solid", q, r)            # inside the hollow pyramid's shell
    assert len(so) == (8 ** L).sum() + len(ho) == P.pyramid_count(PYR, "solid", q, r)
    w = tet_weights(so.centers, tets[so.part])
    assert w.min() > -1e-9 and np.allclose(w, so.weights)
    # several pyramids at once: each sphere in its own
    many = np.stack([PYR, PYR * 2 + 1])
    res = P.pyramid_spheres(many, "solid", q, r)
    assert set(res.owner) == {0, 1} and len(res) == P.pyramid_count(many, "solid", q, r)
    w = tet_weights(res.centers, many[res.owner][:, P.PYRAMID_TETS][np.arange(len(res)),
                                                                      res.part])
    assert w.min() > -1e-9
    # the thesis' solids (leaves alone) come grouped by pyramid, in order
    leaves = P.pyramid_spheres(many, "solid", q, r, surface="thesis")
    assert (np.diff(leaves.owner) >= 0).all() and set(leaves.owner) == {0, 1}
    assert len(leaves) == P.pyramid_count(many, "solid", q, r, surface="thesis")


# ----------------------------------------------------------------------------- vectorized

def test_vectorized_smoke_10k_triangles():
    rng = np.random.default_rng(6)
    base = rng.uniform(-1, 1, (10_000, 1, 3))
    tri = base + rng.uniform(-0.3, 0.3, (10_000, 3, 3))
    t0 = time.perf_counter()
    c, owner, bary = P.filled_triangle_spheres(tri, 3.0, 0.08)
    elapsed = time.perf_counter() - t0
    assert len(c) == P.filled_triangle_count(tri, 3.0, 0.08)
    assert len(np.unique(P.triangle_levels(tri, 3.0, 0.08))) > 3      # several k groups
    print(f"10k triangles at q=3: {len(c)} spheres in {elapsed:.3f} s")   # no time assert


# ----------------------------------------------------------------------------- shading

def test_phong_defaults_and_convention():
    p = S.PhongParams()
    assert np.isclose(np.linalg.norm(p.light), 1) and np.isclose(np.linalg.norm(p.view), 1)
    assert np.allclose(p.to_eye, [0, 0, 1])
    # a sphere facing the viewer is lit (diffuse yellow on the red ambient)
    col = S.phong_colors([[0, 0, 1]], p)[0]
    assert col.dtype == np.float32
    assert col[0] == 1.0 and col[1] > 0.9 and col[2] > 0.3      # green 0.3 + 0.9*0.976: clamped
    # facing away: ambient only
    assert np.allclose(S.phong_colors([[0, 0, -1]], p)[0], [1.0, 0.3, 0.3])


def test_phong_full_diffuse_facing_light():
    p = S.PhongParams(red=(0, 0.5, 0), green=(0.1, 0.25, 0), blue=(0, 0, 0))
    col = S.phong_colors(p.to_light[None] * 3.0, p)[0]      # not unit: normalized inside
    assert np.allclose(col, [0.5, 0.35, 0.0], atol=1e-6)


def test_phong_true_halfway_vector():
    p = S.PhongParams(light=(0.3, -0.7, -0.4), view=(0.2, 0.1, -1.0),
                      red=(0, 0, 0.8), green=(0, 0, 0.8), blue=(0, 0, 0.8), exponent=50)
    h = (p.to_light + p.to_eye) / np.linalg.norm(p.to_light + p.to_eye)
    assert np.allclose(p.halfway, h)
    assert np.allclose(S.phong_colors(h[None], p)[0], 0.8)      # n along h: ks fully
    # the thesis' slip (every component of h from the x components) is not it
    slip = np.full(3, p.to_light[0] + p.to_eye[0])
    assert S.phong_colors((slip / np.linalg.norm(slip))[None], p)[0, 0] < 0.5


def test_phong_clamps():
    p = S.PhongParams(red=(0.8, 0.9, 0.7))
    n = np.random.default_rng(7).normal(size=(1000, 3))
    col = S.phong_colors(n, p)
    assert col.min() >= 0 and col.max() <= 1
    assert S.phong_colors(p.halfway[None], p)[0, 0] == 1.0     # 0.8 + ... clamped
    assert np.allclose(S.phong_colors([[0, 0, 0]], p)[0], [0.8, 0.3, 0.3])  # zero: ambient


def test_phong_errors():
    with pytest.raises(InputError):
        S.PhongParams(light=(0, 0, 0))
    with pytest.raises(InputError):
        S.PhongParams(red=(1, 1))
    with pytest.raises(InputError):
        S.phong_colors(np.zeros((3, 2)))


def test_normal_interpolation():
    vn = np.array([[[1, 0, 0], [0, 1, 0], [0, 0, 1]]] * 4, float)
    bary = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1 / 3, 1 / 3, 1 / 3]])
    n = S.interpolate_normals(vn, bary)
    assert np.allclose(n[:3], np.eye(3)) and np.allclose(n[3], np.ones(3) / math.sqrt(3))
    n0, n1 = np.array([[1, 0, 0.]] * 3), np.array([[0, 1, 0.]] * 3)
    m = S.lerp_normals(n0, n1, [0, 1, 0.5])
    assert np.allclose(m, [[1, 0, 0], [0, 1, 0], [2 ** -0.5, 2 ** -0.5, 0]])
    assert np.allclose(np.linalg.norm(m, axis=1), 1)
    # solids: direction from the centroid; a sphere at the centroid faces the viewer
    r = S.radial_normals([[2, 0, 0], [0, 0, 0]], [0, 0, 0])
    assert np.allclose(r, [[1, 0, 0], [0, 0, 1]])


def test_frame_shading_pipeline_vertex_normal_exact():
    """Vertex spheres of a frame, shaded by lerp along owner_edge, get the vertex normal."""
    vn = S.normalize(SQUARE - [0.5, 0.5, -1.0])
    edges = P.triangle_edges(TWO_TRIANGLES)
    c, owner, t, isv, vid = P.frame_spheres(SQUARE, edges, 1.0, 0.1)
    n = S.lerp_normals(vn[edges[owner, 0]], vn[edges[owner, 1]], t)
    assert np.allclose(n[isv], vn[vid[isv]])
