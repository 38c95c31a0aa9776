"""Batched ear clipping of non-convex faces: the contract of :func:`triangulate` and agreement
with the per-polygon ear clipper it replaced (kept below as the reference)."""

import numpy as np
import pytest

from holorender.sources.geometry.normals import _ear_clip, _project, polygon_normals, triangulate
from holorender.sources.mesh import Mesh


# ------------------------------------------------ reference: the former per-polygon clipper

def reference_project(points: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """2-D coordinates ``(k, 2)`` of ``points`` ``(k, 3)`` in the plane of ``normal``."""
    n = normal / np.linalg.norm(normal)
    axis = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, axis)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    rel = points - points.mean(axis=0)
    return np.column_stack([rel @ u, rel @ v])


def reference_ear_clip(pts: np.ndarray) -> np.ndarray:
    """``(k - 2, 3)`` local-index triangles of the counter-clockwise polygon ``pts`` ``(k, 2)``."""
    k = len(pts)
    eps = 1e-12 * float(((pts.max(0) - pts.min(0)) ** 2).sum())
    remaining = list(range(k))
    out = []
    while len(remaining) > 3:
        m = len(remaining)
        ring = np.array(remaining)
        a, b, c = pts[np.roll(ring, 1)], pts[ring], pts[np.roll(ring, -1)]
        cross = cross2(b - a, c - b)
        best = None
        for t in np.flatnonzero(cross > eps):
            others = np.delete(ring, [(t - 1) % m, t, (t + 1) % m])
            q = pts[others]
            inside = ((cross2(b[t] - a[t], q - a[t]) >= -eps)
                      & (cross2(c[t] - b[t], q - b[t]) >= -eps)
                      & (cross2(a[t] - c[t], q - c[t]) >= -eps))
            corner = np.zeros(len(q), bool)
            for corner_point in (a[t], b[t], c[t]):
                corner |= (np.abs(q - corner_point) <= 1e-12).all(axis=1)
            if not (inside & ~corner).any():
                best = int(t)
                break
        if best is None:
            best = int(np.argmax(cross))
        m_prev, m_next = remaining[(best - 1) % m], remaining[(best + 1) % m]
        out.append((m_prev, remaining[best], m_next))
        del remaining[best]
    out.append(tuple(remaining))
    return np.array(out, dtype=np.int64)


def cross2(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def newell(points: np.ndarray) -> np.ndarray:
    """Unnormalized Newell normal of one polygon ``(k, 3)``."""
    rel = points - points[0]
    return np.cross(rel, np.roll(rel, -1, axis=0)).sum(axis=0)


# ------------------------------------------------------------------- random test polygons

def star(rng, k: int) -> np.ndarray:
    """``(k, 2)`` counter-clockwise star: jittered angles, radii alternating far and near."""
    angle = (np.arange(k) + rng.uniform(-0.2, 0.2, k)) * 2 * np.pi / k
    radius = np.where(np.arange(k) % 2 == 0, rng.uniform(1.0, 1.5, k), rng.uniform(0.1, 0.25, k))
    return radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])


def ragged(rng, k: int) -> np.ndarray:
    """``(k, 2)`` counter-clockwise polygon of random radii, one vertex at a random angle in
    each of ``k`` equal sectors (so no gap reaches pi: star-shaped around 0, simple)."""
    angle = (np.arange(k) + rng.uniform(0, 1, k)) * 2 * np.pi / k
    radius = rng.uniform(0.05, 1, k)
    return radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])


def ell(rng, k: int) -> np.ndarray:
    """``(k, 2)`` L shape, with ``k - 6`` extra vertices on its edges (collinear ones)."""
    w, h = rng.uniform(2, 4, 2)
    tw, th = rng.uniform(0.3, 1.5, 2)
    corners = np.array([[0, 0], [w, 0], [w, th], [tw, th], [tw, h], [0, h]])
    return subdivide(rng, corners, k)


def comb(rng, k: int) -> np.ndarray:
    """``(k, 2)`` comb of 2 or 3 teeth (8 or 12 corners) with extra vertices on its edges."""
    teeth = 2 if k < 12 else 3
    x = np.sort(rng.uniform(0, 10, 2 * teeth))
    x[0], x[-1] = 0.0, 10.0
    base, top = rng.uniform(0.5, 1.5), rng.uniform(2, 4, teeth) + 1.5
    pts = [[0, 0], [10, 0]]
    for i in reversed(range(teeth)):  # right to left along the top: tooth, then gap
        pts += [[x[2 * i + 1], top[i]], [x[2 * i], top[i]]]
        if i:
            pts += [[x[2 * i], base], [x[2 * i - 1], base]]
    pts = np.array(pts[:2] + pts[2:], float)
    return subdivide(rng, pts, k)


def subdivide(rng, corners: np.ndarray, k: int) -> np.ndarray:
    """``corners`` ``(c, 2)`` with ``k - c`` points added at random places on random edges."""
    pts = corners
    while len(pts) < k:
        i = int(rng.integers(len(pts)))
        point = pts[i] + rng.uniform(0.2, 0.8) * (pts[(i + 1) % len(pts)] - pts[i])
        pts = np.insert(pts, i + 1, point, axis=0)
    return pts


def random_polygons(seed: int = 0, count: int = 300) -> list[np.ndarray]:
    """``count`` non-convex polygons ``(k, 3)``, k in 5..12: in the xy plane or rotated and
    moved into random planes, some wound clockwise in xy (seen from -z counter-clockwise)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        kind = rng.choice(["star", "ragged", "ell", "comb"])
        if kind in ("star", "ragged"):
            p2 = (star if kind == "star" else ragged)(rng, int(rng.integers(5, 13)))
        elif kind == "ell":
            p2 = ell(rng, int(rng.integers(6, 13)))
        else:
            p2 = comb(rng, int(rng.integers(8, 13)))
        edges = np.roll(p2, -1, axis=0) - p2
        if cross2(np.roll(edges, 1, axis=0), edges).min() > -1e-6 * (edges ** 2).sum(1).max():
            continue  # (nearly) convex: triangulate fans it, there is nothing to clip
        if rng.random() < 0.3:
            p2 = p2[::-1]
        p3 = np.column_stack([p2, np.zeros(len(p2))])
        if rng.random() < 0.6:
            rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
            p3 = p3 @ rot.T + rng.uniform(-5, 5, 3)
        out.append((p2, p3))
    return out


def shoelace(points2d: np.ndarray) -> float:
    x, y = points2d[:, 0], points2d[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def as_mesh(polygons: list[np.ndarray]) -> Mesh:
    sizes = [len(p) for p in polygons]
    return Mesh(np.concatenate(polygons), sizes, np.arange(sum(sizes)))


# ------------------------------------------------------------------------------- tests

def test_random_non_convex_polygons_keep_the_contract_and_match_the_reference():
    polygons = random_polygons()
    mesh = as_mesh([p3 for _, p3 in polygons])
    triangles, face_of = triangulate(mesh)
    normals = polygon_normals(mesh)
    v = mesh.vertices
    sizes = mesh.face_sizes
    assert set(sizes.tolist()) == set(range(5, 13))
    assert np.array_equal(np.bincount(face_of, minlength=len(sizes)), sizes - 2)
    a = v[triangles[:, 0]]
    cross = np.cross(v[triangles[:, 1]] - a, v[triangles[:, 2]] - a)
    signed = 0.5 * (cross * normals[face_of]).sum(axis=1)
    assert (signed > 0).all()  # every triangle counter-clockwise around its face's normal
    area = np.bincount(face_of, weights=signed)
    for f, ((p2, p3), start) in enumerate(zip(polygons, mesh.face_starts)):
        assert area[f] == pytest.approx(shoelace(p2), rel=1e-9)
        expected = reference_ear_clip(reference_project(p3, newell(p3))) + start
        assert np.array_equal(triangles[face_of == f], expected), f


def test_batched_ear_clip_equals_the_reference_per_size():
    polygons = random_polygons(seed=1, count=200)
    for k in range(5, 13):
        group = np.array([p3 for _, p3 in polygons if len(p3) == k])
        if not len(group):
            continue
        normals = np.array([newell(p) for p in group])
        pts = _project(group, normals)
        expected = np.array([reference_ear_clip(reference_project(p, n))
                             for p, n in zip(group, normals)])
        np.testing.assert_allclose(pts, [reference_project(p, n) for p, n in zip(group, normals)],
                                   rtol=0, atol=1e-12)
        assert np.array_equal(_ear_clip(pts), expected)


def test_clipping_a_vertex_unblocks_a_corner_further_on():
    # a self-intersecting pentagon (edges 0-1 and 2-3 cross), as a non-planar face may
    # project: vertex 0 alone lies in corner 3's triangle (2, 3, 4); once 0 is clipped,
    # corner 3 is the first ear
    pts = np.array([[0.489, 0.138], [0.089, 0.108], [0.29, 0.94], [-0.009, -0.304],
                    [0.835, -0.317]])
    expected = [[4, 0, 1], [2, 3, 4], [1, 2, 4]]
    assert reference_ear_clip(pts).tolist() == expected
    assert _ear_clip(pts[None]).tolist() == [expected]


def test_ear_clip_in_blocks_equals_one_block(monkeypatch):
    polygons = [p3 for _, p3 in random_polygons(seed=2, count=300) if len(p3) == 8]
    group = np.array(polygons)
    pts = _project(group, np.array([newell(p) for p in group]))
    whole = _ear_clip(pts)
    monkeypatch.setattr("holorender.sources.geometry.normals._EAR_BLOCK", 7 * 64)
    assert np.array_equal(_ear_clip(pts), whole)


def test_degenerate_polygons_do_not_crash():
    collinear = np.column_stack([np.arange(6.0), 2 * np.arange(6.0), np.zeros(6)])
    ell6 = np.array([[0, 0, 0], [3, 0, 0], [3, 1, 0], [1, 1, 0], [1, 3, 0], [0, 3, 0]], float)
    repeated = np.insert(ell6, 1, ell6[1], axis=0)  # a corner twice: a zero-length edge
    # two squares touching at (1, 1): a vertex visited twice, not adjacently
    touching = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0], [2, 2, 0], [1, 2, 0],
                         [1, 1, 0], [0, 1, 0]], float)
    spike = np.array([[0, 0, 0], [4, 0, 0], [4, 2, 0], [2, 2, 0], [2, 5, 0], [2, 2, 0],
                      [0, 2, 0]], float)  # a zero-width spike out of a rectangle
    faces = [collinear, repeated, touching, spike]
    mesh = as_mesh(faces)
    triangles, face_of = triangulate(mesh)
    assert np.array_equal(np.bincount(face_of), mesh.face_sizes - 2)
    v = mesh.vertices
    a = v[triangles[:, 0]]
    cross = np.cross(v[triangles[:, 1]] - a, v[triangles[:, 2]] - a)
    area = np.bincount(face_of, weights=0.5 * cross[:, 2])
    np.testing.assert_allclose(area, [0, 5, 2, 8], atol=1e-12)
    for f, start in zip((1, 2, 3), mesh.face_starts[1:]):
        p = faces[f]
        expected = reference_ear_clip(reference_project(p, newell(p))) + start
        assert np.array_equal(triangles[face_of == f], expected)
    # no ear anywhere, only the fallback (the most convex corner): collinear points, and a
    # pentagon wound clockwise whose least reflex corner is not its first
    line = np.column_stack([np.arange(5.0), np.arange(5.0)])
    clockwise = np.array([[0, 0], [0, 2], [1, 3], [3, 2.5], [2, 0]], float)
    pts = np.stack([line, clockwise])
    assert np.array_equal(_ear_clip(pts), [reference_ear_clip(p) for p in pts])


def test_a_repeated_reflex_vertex_is_not_taken_for_convex():
    # an L whose reflex corner (1, 1) is listed twice: the zero-length edge hides its turn,
    # and a fan from the first vertex, (3, 0), would leave the L
    ell = np.array([[3, 0, 0], [3, 1, 0], [1, 1, 0], [1, 1, 0], [1, 3, 0], [0, 3, 0],
                    [0, 0, 0]], float)
    triangles, face_of = triangulate(as_mesh([ell]))
    a = ell[triangles[:, 0]]
    signed = 0.5 * np.cross(ell[triangles[:, 1]] - a, ell[triangles[:, 2]] - a)[:, 2]
    assert len(triangles) == 5
    assert (signed >= -1e-12).all(), signed
    assert signed.sum() == pytest.approx(5)
