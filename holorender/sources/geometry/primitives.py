"""The thesis' primitives built of spheres: points, lines, frames, filled triangles,
tetrahedra and pyramids, all vectorized over many primitives at once.

Every function works on whole arrays: many primitives go in, one array of sphere centers
comes out, together with what per-sphere shading needs (which primitive, and where on it:
``t`` along an edge, barycentric weights in a triangle). There is never a Python call per
primitive, per triangle or per sphere; the only Python loops run over subdivision *levels*
or over the few distinct level counts found in the input.

Quality ``q`` and radius ``r``
------------------------------
All spheres have the radius ``r``; ``q`` says how densely they are packed. Below ``q = 1``
neighbouring spheres leave gaps, at ``q = 1`` they (about) touch, above 1 they overlap:

* lines: neighbours at most ``2r/q`` apart (exactly touching at ``q = 1``);
* filled triangles the thesis' way (FilledTriangle3): ``k = floor(q * log4(area / (pi r^2)))``
  levels of midpoint subdivision (the default fill of surfaces, spheres ``2r/q`` apart, is
  :mod:`~holorender.sources.geometry.surface_fill`);
* solid tetrahedra: split while ``cbrt(V / 2.3 / pi) > r / q`` (see
  :func:`tetrahedron_levels` for why ``r / q`` and not the brief's ``q * r``).

Sizes
-----
Tiny radii or high qualities can ask for absurd numbers of spheres. Nothing is capped
silently: every ``*_count`` function gives the exact number without allocating anything,
and every generating function first counts and raises :class:`InputError` when the count
exceeds ``max_spheres`` (default :data:`MAX_SPHERES`; pass ``None`` for no limit).

All returned arrays are float64 (centers, ``t``, weights) or int64 (indices); the caller
converts centers to the SphereSet's float32.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ...errors import InputError
from .checks import (as_indices, as_points, check_limit, check_qr, tolerant_ceil,
                     tolerant_floor)
from .surface_fill import surface_sphere_count, surface_spheres

__all__ = [
    "MAX_SPHERES", "TET_EDGES", "TET_FACES", "PYRAMID_EDGES", "PYRAMID_FACES", "PYRAMID_TETS",
    "VOLUME_FILLS", "PrimitiveSpheres",
    "point_spheres",
    "line_spheres", "line_sphere_count",
    "unique_edges", "triangle_edges", "polygon_edges", "frame_spheres", "frame_sphere_count",
    "triangle_areas", "triangle_levels", "filled_triangle_spheres", "filled_triangle_count",
    "barycentric",
    "tetrahedron_volumes", "tetrahedron_levels", "solid_tetrahedron_spheres",
    "tetrahedron_spheres", "tetrahedron_count",
    "pyramid_spheres", "pyramid_count",
]

#: Default refusal threshold of the generating functions (spheres per call).
MAX_SPHERES = 20_000_000

#: The six edges of a tetrahedron, as pairs of local vertex indices (0..3).
TET_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]], dtype=np.int64)
#: The four faces of a tetrahedron; face ``i`` is the one opposite vertex ``i``. For a
#: positively oriented tetrahedron (``det(v1-v0, v2-v0, v3-v0) > 0``) every face is
#: counter-clockwise seen from outside (its right-hand normal points outwards).
TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], dtype=np.int64)
#: The eight edges of a pyramid (local vertices 0..3: base corners in order, 4: apex).
PYRAMID_EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [0, 4], [1, 4], [2, 4], [3, 4]],
                         dtype=np.int64)
#: The pyramid's faces as triangles: four sides, then the base split along diagonal 0-2.
#: With the base counter-clockwise seen from the apex, every face's right-hand normal points
#: outwards.
PYRAMID_FACES = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4], [0, 2, 1], [0, 3, 2]],
                         dtype=np.int64)
#: The two tetrahedra of a solid pyramid (split along the base diagonal 0-2).
PYRAMID_TETS = np.array([[0, 1, 2, 4], [0, 2, 3, 4]], dtype=np.int64)

#: Fill modes of tetrahedra and pyramids.
VOLUME_FILLS = ("frame", "hollow", "solid")

# Levels are clipped here (4**60 spheres are refused by any limit anyway); it keeps the
# level arithmetic finite for absurd radii.
_MAX_LEVEL = 60


# --------------------------------------------------------------------------- helpers

def _exact_total(levels: np.ndarray, base: int) -> int:
    """Exact ``sum(base ** levels)`` as a Python int (no overflow)."""
    if levels.size == 0:
        return 0
    ks, n = np.unique(levels, return_counts=True)
    return sum(int(c) * base ** int(k) for k, c in zip(ks, n))


def _normalize_fill(fill) -> str:
    f = str(fill).strip().lower()
    if f not in VOLUME_FILLS:
        raise InputError(f"fill must be one of {', '.join(VOLUME_FILLS)}, got {fill!r}")
    return f


# --------------------------------------------------------------------------- points

def point_spheres(p, radius) -> tuple[np.ndarray, np.ndarray]:
    """One sphere per point: ``p (K,3)`` -> ``(centers (K,3) float64, owner (K,) int64)``."""
    check_qr(1.0, radius)
    c = as_points(p, (3,), "points").copy()
    return c, np.arange(len(c), dtype=np.int64)


# --------------------------------------------------------------------------- lines

def _line_counts(a: np.ndarray, b: np.ndarray, q: float, r: float) -> np.ndarray:
    """Spheres per line (float64, may be inf for absurd inputs): ``n + 1`` with
    ``n = max(1, ceil(d q / 2r))`` intervals, 1 for a zero-length line."""
    d = np.linalg.norm(b - a, axis=1)
    with np.errstate(over="ignore", invalid="ignore"):
        x = d * q / (2.0 * r)
        n = np.maximum(1.0, tolerant_ceil(x))
    return np.where(d > 0, n + 1.0, 1.0)


def _spread(counts: np.ndarray, first: int, denom: np.ndarray):
    """For items with ``counts`` samples each: ``owner`` (item of each sample) and
    ``t = (first + j) / denom[owner]`` with ``j`` the sample's index within its item."""
    owner = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
    start = np.cumsum(counts) - counts
    t = np.arange(len(owner), dtype=np.float64)
    t -= np.repeat((start - first).astype(np.float64), counts)
    t /= np.repeat(denom.astype(np.float64), counts)
    return owner, t


def _along(a: np.ndarray, d: np.ndarray, counts: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``a + t d`` per sample, the line's ``a`` and ``d`` repeated ``counts`` times."""
    c = np.repeat(d, counts, axis=0)
    c *= t[:, None]
    c += np.repeat(a, counts, axis=0)
    return c


def _float_total_to_int(counts: np.ndarray, what: str) -> int:
    total = float(counts.sum())
    if not math.isfinite(total):
        raise InputError(f"{what}: the number of spheres is not finite "
                         f"(radius too small for the size)")
    if total < 2.0 ** 62:
        return int(counts.astype(np.int64).sum())
    return int(total)


def line_sphere_count(a, b, quality, radius) -> int:
    """Number of spheres :func:`line_spheres` makes, without allocating them."""
    q, r = check_qr(quality, radius)
    a, b = as_points(a, (3,), "line starts"), as_points(b, (3,), "line ends")
    if a.shape != b.shape:
        raise InputError(f"lines: {len(a)} starts but {len(b)} ends")
    return _float_total_to_int(_line_counts(a, b, q, r), "lines")


def line_spheres(a, b, quality, radius, *, max_spheres=MAX_SPHERES, counts=None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Spheres along ``L`` lines from ``a (L,3)`` to ``b (L,3)``, both ends included.

    A line of length ``d`` gets ``n = max(1, ceil(d q / (2 r)))`` intervals, i.e. ``n + 1``
    evenly spaced spheres at most ``2r/q`` apart (a zero-length line gets one sphere): at
    ``q = 1`` neighbours touch, below 1 they leave gaps, above 1 they overlap. (The thesis'
    pseudo-code uses ``q d / r`` spheres, which spaces them ``r/q`` apart and so overlaps
    them at ``q = 1``, against its own definition of quality; we follow the definition.)

    ``counts`` ``(L,)``: the spheres of each line in place of its length's (a film's bonds
    keep their first frame's, so that a bond that stretches keeps its spheres).

    Returns ``(centers (M,3), owner (M,) int64 line index, t (M,) in [0, 1])`` with
    ``center = a[owner] + t (b - a)[owner]``; spheres are grouped by line, in order of ``t``.
    """
    q, r = check_qr(quality, radius)
    a, b = as_points(a, (3,), "line starts"), as_points(b, (3,), "line ends")
    if a.shape != b.shape:
        raise InputError(f"lines: {len(a)} starts but {len(b)} ends")
    counts = _line_counts(a, b, q, r) if counts is None else np.asarray(counts, np.float64)
    total = _float_total_to_int(counts, "lines")
    check_limit(total, max_spheres, "lines")
    counts = counts.astype(np.int64)
    owner, t = _spread(counts, first=0, denom=np.maximum(counts - 1, 1))
    centers = _along(a, b - a, counts, t)
    return centers, owner, t


# --------------------------------------------------------------------------- frames

def unique_edges(edges) -> np.ndarray:
    """Undirected unique edges of ``edges (E,2)``: each as ``(min, max)``, sorted
    lexicographically, self-loops ``(i, i)`` dropped. ``(E',2) int64``."""
    e = np.asarray(edges)
    e = (e.reshape(0, 2) if e.size == 0 else e).astype(np.int64)
    if e.ndim != 2 or e.shape[1] != 2:
        raise InputError(f"edges: expected shape (E, 2), got {e.shape}")
    e = np.sort(e, axis=1)
    e = e[e[:, 0] != e[:, 1]]
    if not len(e):
        return e
    # one integer per pair, in the pairs' lexicographic order: sorting those is many times
    # faster than unique(axis=0) on the rows (or NumPy's hashing unique on the integers)
    n = int(e[:, 1].max()) + 1
    key = np.sort(e[:, 0] * n + e[:, 1])
    key = key[np.concatenate(([True], key[1:] != key[:-1]))]
    return np.stack([key // n, key % n], axis=1)


def triangle_edges(triangles) -> np.ndarray:
    """Unique undirected edges ``(E,2)`` of triangles given as vertex indices ``(T,3)``."""
    t = np.asarray(triangles)
    t = (t.reshape(0, 3) if t.size == 0 else t).astype(np.int64)
    if t.ndim != 2 or t.shape[1] != 3:
        raise InputError(f"triangles: expected shape (T, 3), got {t.shape}")
    return unique_edges(t[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2))


def polygon_edges(face_sizes, face_indices) -> np.ndarray:
    """Unique undirected edges ``(E,2)`` of polygons in CSR form: face ``f`` has
    ``face_sizes[f]`` vertices, listed in order in the flat ``face_indices``; each face is
    closed (its last vertex joins its first). Faces of size 0 or 1 contribute no edge."""
    sizes = np.asarray(face_sizes).astype(np.int64).reshape(-1)
    idx = np.asarray(face_indices).astype(np.int64).reshape(-1)
    if (sizes < 0).any():
        raise InputError("polygons: negative face size")
    if sizes.sum() != len(idx):
        raise InputError(f"polygons: face sizes add up to {int(sizes.sum())} "
                         f"but {len(idx)} indices given")
    start = np.cumsum(sizes) - sizes
    nxt = np.arange(1, len(idx) + 1, dtype=np.int64)
    nonempty = sizes > 0
    nxt[(start + sizes - 1)[nonempty]] = start[nonempty]   # close each face
    return unique_edges(np.stack([idx, idx[nxt] if len(idx) else idx], axis=1))


def _frame_plan(vertices, edges, quality, radius):
    q, r = check_qr(quality, radius)
    v = as_points(vertices, (3,), "vertices")
    e = as_indices(edges, len(v), 2, "edges")
    if len(e) == 0:
        return v, e, np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
    lo, hi = e.min(axis=1), e.max(axis=1)
    _, first = np.unique(lo * len(v) + hi, return_index=True)
    first = np.sort(first)                      # unique edges, as first given, in order
    ue = e[first]
    counts = _line_counts(v[ue[:, 0]], v[ue[:, 1]], q, r)
    interior = np.maximum(counts - 2.0, 0.0)
    used = np.unique(ue)
    return v, e, first, interior, used


def frame_sphere_count(vertices, edges, quality, radius) -> int:
    """Number of spheres :func:`frame_spheres` makes, without allocating them."""
    _, _, _, interior, used = _frame_plan(vertices, edges, quality, radius)
    return len(used) + _float_total_to_int(interior, "frame")


def frame_spheres(vertices, edges, quality, radius, *, max_spheres=MAX_SPHERES):
    """A wire frame of spheres: every undirected edge drawn once, every vertex once.

    ``vertices (V,3)``, ``edges (E,2)`` vertex indices. Edges given twice (in either
    direction) are drawn once; each line emits only its interior spheres (spaced as in
    :func:`line_spheres`), and each vertex used by an edge gets exactly one sphere, so a
    vertex shared by many edges is not drawn many times over.

    Returns ``(centers (M,3), owner_edge (M,) int64, t (M,), is_vertex (M,) bool,
    vertex_id (M,) int64 or -1)``. ``owner_edge`` indexes the *given* ``edges`` (the first
    occurrence of a repeated edge) and ``t`` runs along it as given, so
    ``center = V[e0] + t (V[e1] - V[e0])`` with ``(e0, e1) = edges[owner_edge]``. A vertex
    sphere carries one of its edges with ``t`` 0 or 1, so per-vertex attributes (normals)
    interpolated with ``t`` along ``owner_edge`` give the vertex's own value. The vertex
    spheres come first (by vertex index), then the edges' interior spheres, edge by edge.
    """
    v, e, first, interior, used = _frame_plan(vertices, edges, quality, radius)
    total = len(used) + _float_total_to_int(interior, "frame")
    check_limit(total, max_spheres, "frame")
    if len(e) == 0:
        return (np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros(0), np.zeros(0, bool),
                np.zeros(0, np.int64))
    ue = e[first]
    nu = len(ue)
    # vertex spheres: each used vertex with the first unique edge that touches it
    ends = np.concatenate([ue[:, 0], ue[:, 1]])
    vid, at = np.unique(ends, return_index=True)
    v_edge = first[at % nu]
    v_t = (at >= nu).astype(np.float64)
    # interior spheres
    interior = interior.astype(np.int64)
    k, t_in = _spread(interior, first=1, denom=interior + 1)
    a, b = v[ue[:, 0]], v[ue[:, 1]]
    centers = np.concatenate([v[vid], _along(a, b - a, interior, t_in)])
    owner = np.concatenate([v_edge, first[k]])
    t = np.concatenate([v_t, t_in])
    is_vertex = np.zeros(len(centers), bool)
    is_vertex[:len(vid)] = True
    vertex_id = np.concatenate([vid, np.full(len(k), -1, np.int64)])
    return centers, owner, t, is_vertex, vertex_id


# --------------------------------------------------------------------------- triangles

def triangle_areas(tri) -> np.ndarray:
    """Areas ``(T,)`` of triangles ``(T,3,3)``."""
    tri = as_points(tri, (3, 3), "triangles")
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


def _levels_from_log(log_ratio: np.ndarray, positive: np.ndarray, rounding) -> np.ndarray:
    with np.errstate(invalid="ignore", over="ignore"):
        k = rounding(log_ratio)
    k = np.nan_to_num(np.where(positive, k, 0.0), nan=0.0, posinf=_MAX_LEVEL, neginf=0.0)
    return np.clip(k, 0, _MAX_LEVEL).astype(np.int64)


def triangle_levels(tri, quality, radius) -> np.ndarray:
    """Subdivision levels ``k (T,) int64`` of filled triangles (the thesis' FilledTriangle3):
    ``k = floor(q log4(area / (pi r^2)))``, and 0 where that is negative or the triangle
    is degenerate (one sphere at the centroid). Each level quarters every sub-triangle, so
    at ``q = 1`` a sub-triangle has between one and four times the area of a disc of
    radius ``r``."""
    q, r = check_qr(quality, radius)
    area = triangle_areas(tri)
    with np.errstate(divide="ignore"):
        x = q * (np.log(area) - math.log(math.pi) - 2.0 * math.log(r)) / math.log(4.0)
    return _levels_from_log(x, area > 0, tolerant_floor)


def filled_triangle_count(tri, quality, radius) -> int:
    """Number of spheres :func:`filled_triangle_spheres` makes: ``sum(4 ** k)``."""
    return _exact_total(triangle_levels(tri, quality, radius), 4)


@lru_cache(maxsize=32)
def _triangle_template(k: int) -> np.ndarray:
    """Barycentric weights ``(4**k, 3)`` of the sub-triangle centroids after ``k`` levels of
    midpoint subdivision.

    ``k`` rounds of midpoint subdivision of a triangle give exactly the regular grid of
    side ``n = 2**k`` (``n**2`` sub-triangles: ``n(n+1)/2`` pointing up, ``n(n-1)/2`` down),
    so the whole last level is written down at once from integer lattice coordinates; the
    weights are integers over ``3n``, exact up to that one division."""
    n = 1 << k
    a, b = np.triu_indices(n)              # i = a, j = b - a, i + j <= n - 1
    i, j = a.astype(np.int64), (b - a).astype(np.int64)
    up = np.stack([3 * (n - i - j) - 2, 3 * i + 1, 3 * j + 1], axis=1)
    a, b = np.triu_indices(n - 1)          # i + j <= n - 2
    i, j = a.astype(np.int64), (b - a).astype(np.int64)
    down = np.stack([3 * (n - i - j) - 4, 3 * i + 2, 3 * j + 2], axis=1)
    w = np.concatenate([up, down]) / (3.0 * n)
    w.flags.writeable = False
    return w


def filled_triangle_spheres(tri, quality, radius, *, max_spheres=MAX_SPHERES):
    """Filled triangles of spheres (the thesis' FilledTriangle3), vectorized.

    Each triangle of ``tri (T,3,3)`` is split by ``k`` levels of midpoint subdivision (see
    :func:`triangle_levels`) into ``4**k`` sub-triangles, and gets one sphere at each
    sub-triangle's centroid. Triangles are grouped by ``k`` (a loop over the few distinct
    ``k``), each group done as whole arrays.

    Returns ``(centers (M,3), owner (M,) int64 triangle index, bary (M,3))``, grouped by
    triangle in input order; ``bary`` are the exact barycentric weights of each center
    with respect to its triangle's vertices (from the subdivision, not by inverting), so
    ``center = bary @ tri[owner]`` and per-vertex normals interpolate with them directly.
    """
    tri = as_points(tri, (3, 3), "triangles")
    k = triangle_levels(tri, quality, radius)
    return _from_templates(tri, k, 4, _triangle_template, max_spheres, "triangles")


def _from_templates(simplices, levels, base, template, max_spheres, what, reserve=0):
    """The spheres of simplices ``(K, n, 3)`` split ``levels`` ``(K,)`` times into ``base``
    parts a level, from the template of each level (``template(level)``: ``(base ** level,
    n)`` barycentric weights of the sphere centers). Returns ``(centers (M, 3), owner (M,)
    int64, weights (M, n))``, grouped by simplex in input order; one array operation per
    level, none per simplex. The first ``reserve`` rows are left for the caller to fill
    (spheres of its own before these, without copying these)."""
    total = _exact_total(levels, base)
    check_limit(total, max_spheres, what)
    per = np.power(np.int64(base), levels)
    start = np.cumsum(per) - per + reserve
    total += reserve
    centers = np.empty((total, 3))
    owner = np.empty(total, np.int64)
    weights = np.empty((total, simplices.shape[1]))
    for level in np.unique(levels):
        idx = np.flatnonzero(levels == level)
        w = template(int(level))                                     # (s, n)
        pos = start[idx][:, None] + np.arange(len(w), dtype=np.int64)  # (g, s)
        centers[pos] = w @ simplices[idx]                  # (s, n) @ (g, n, 3) -> (g, s, 3)
        weights[pos] = w
        owner[pos] = idx[:, None]
    return centers, owner, weights


def barycentric(points, tri) -> np.ndarray:
    """Barycentric weights ``(M,3)`` of ``points (M,3)`` w.r.t. triangles ``tri (M,3,3)``
    (or one triangle ``(3,3)`` for all points).

    Points off the triangle's plane are projected onto it first (this is the least-squares
    solution). Uses the standard dot-product formulas (``v0 = B - A``, ``v1 = C - A``,
    ``v2 = P - A``; ``den = d00 d11 - d01^2``), which need no division by a coordinate, so
    vertices with zero coordinates and points on edges or vertices are fine (the thesis'
    formula divides by vertex coordinates and breaks there). Weights sum to 1; they lie in
    [0, 1] exactly for points inside. A degenerate triangle (collinear vertices) falls back
    to the weights along its longest edge; one collapsed to a point gives 1/3 each.
    """
    p = as_points(points, (3,), "points")
    tri = np.asarray(tri, dtype=np.float64)
    if tri.shape == (3, 3):
        tri = np.broadcast_to(tri, (len(p), 3, 3))
    tri = as_points(tri, (3, 3), "triangles")
    if len(tri) != len(p):
        raise InputError(f"barycentric: {len(p)} points but {len(tri)} triangles")
    A, B, C = tri[:, 0], tri[:, 1], tri[:, 2]
    v0, v1, v2 = B - A, C - A, p - A
    d00 = np.einsum("ij,ij->i", v0, v0)
    d01 = np.einsum("ij,ij->i", v0, v1)
    d11 = np.einsum("ij,ij->i", v1, v1)
    d20 = np.einsum("ij,ij->i", v2, v0)
    d21 = np.einsum("ij,ij->i", v2, v1)
    den = d00 * d11 - d01 * d01
    ok = den > 1e-12 * d00 * d11
    safe = np.where(ok, den, 1.0)
    wb = (d11 * d20 - d01 * d21) / safe
    wc = (d00 * d21 - d01 * d20) / safe
    out = np.stack([1.0 - wb - wc, wb, wc], axis=1)
    if not ok.all():
        out[~ok] = _degenerate_barycentric(p[~ok], tri[~ok])
    return out


def _degenerate_barycentric(p, tri):
    """Weights for collinear / collapsed triangles: along the longest edge."""
    pairs = np.array([[0, 1], [1, 2], [2, 0]])
    ends = tri[:, pairs]                                   # (m, 3 edges, 2, 3)
    d = ends[:, :, 1] - ends[:, :, 0]
    L2 = np.einsum("mec,mec->me", d, d)
    e = np.argmax(L2, axis=1)
    m = np.arange(len(p))
    a, dd, l2 = ends[m, e, 0], d[m, e], L2[m, e]
    s = np.where(l2 > 0, np.einsum("mc,mc->m", p - a, dd) / np.where(l2 > 0, l2, 1.0), 0.0)
    w = np.zeros((len(p), 3))
    w[m, pairs[e, 0]] = 1.0 - s
    w[m, pairs[e, 1]] += s
    w[l2 == 0] = 1.0 / 3.0
    return w


# --------------------------------------------------------------------------- tetrahedra

def tetrahedron_volumes(tets) -> np.ndarray:
    """Volumes ``(K,)`` of tetrahedra ``(K,4,3)``."""
    t = as_points(tets, (4, 3), "tetrahedra")
    return np.abs(np.linalg.det(t[:, 1:] - t[:, :1])) / 6.0


def tetrahedron_levels(tets, quality, radius) -> np.ndarray:
    """Split levels ``L (K,) int64`` of solid tetrahedra; each gives ``8 ** L`` leaves.

    One split cuts a piece of volume ``V`` into its four corner tetrahedra and its central
    octahedron, the octahedron as the thesis does it: two pyramids of two tetrahedra each,
    i.e. four tetrahedra around one diagonal. All eight children have volume ``V / 8``
    (exactly: affine image of the regular case), so every leaf of a tetrahedron sits at the
    same level, and ``cbrt(V / 2.3 / pi)`` halves at each level. Splitting goes on while
    ``cbrt(V / 2.3 / pi) > r / q``, hence ``L = max(0, ceil(log2(cbrt(V / 2.3 / pi) q / r)))``.

    Why ``r / q``: the brief (after the thesis) writes the test as ``> q r``, which makes a
    *higher* quality give *fewer*, bigger pieces and so gaps above ``q = 1``, against the
    definition of quality followed by lines and triangles (above 1: overlap). At ``q = 1``
    both read the same.
    """
    q, r = check_qr(quality, radius)
    vol = tetrahedron_volumes(tets)
    with np.errstate(divide="ignore"):
        x = ((np.log(vol) - math.log(2.3 * math.pi)) / 3.0 + math.log(q) - math.log(r)) \
            / math.log(2.0)
    return _levels_from_log(x, vol > 0, tolerant_ceil)


@lru_cache(maxsize=8)
def _tet_leaf_template(L: int) -> np.ndarray:
    """Integer barycentric coordinates ``(8**L, 4 vertices, 4 weights)`` of the leaves after
    ``L`` recursive splits, each weight over ``2**L``; one whole-array step per level."""
    if L > 20:
        raise InputError(f"tetrahedron: {L} split levels are too many")
    v = np.eye(4, dtype=np.int64)[None]                    # (1, 4, 4)
    for _ in range(L):
        V = [2 * v[:, i] for i in range(4)]
        m = {(i, j): v[:, i] + v[:, j] for i in range(4) for j in range(i + 1, 4)}
        children = [
            (V[0], m[0, 1], m[0, 2], m[0, 3]), (m[0, 1], V[1], m[1, 2], m[1, 3]),
            (m[0, 2], m[1, 2], V[2], m[2, 3]), (m[0, 3], m[1, 3], m[2, 3], V[3]),
            # the octahedron: apexes m01 and m23 over the square m02 m03 m13 m12, both
            # pyramids cut along its diagonal m02-m13
            (m[0, 1], m[0, 2], m[0, 3], m[1, 3]), (m[0, 1], m[0, 2], m[1, 3], m[1, 2]),
            (m[2, 3], m[0, 2], m[0, 3], m[1, 3]), (m[2, 3], m[0, 2], m[1, 3], m[1, 2]),
        ]
        v = np.stack([np.stack(c, axis=1) for c in children], axis=1).reshape(-1, 4, 4)
    v.flags.writeable = False
    return v


@lru_cache(maxsize=8)
def _tet_centroid_template(L: int) -> np.ndarray:
    w = _tet_leaf_template(L).sum(axis=1) / float(4 << L)   # (8**L, 4)
    w.flags.writeable = False
    return w


def _solid_count(tets, q, r) -> int:
    return _exact_total(tetrahedron_levels(tets, q, r), 8)


def solid_tetrahedron_spheres(tets, quality, radius, *, max_spheres=MAX_SPHERES, reserve=0):
    """Solid tetrahedra: one sphere at each leaf centroid of the recursive split
    (:func:`tetrahedron_levels`). Returns ``(centers (M,3), owner (M,) int64,
    weights (M,4))``, the leaf centroids' exact barycentric weights w.r.t. the four
    vertices, grouped by tetrahedron in input order. The first ``reserve`` rows are left
    unset, for spheres of the caller's own (a solid's shell) ahead of the leaves without
    copying arrays of tens of millions of rows."""
    t = as_points(tets, (4, 3), "tetrahedra")
    L = tetrahedron_levels(t, quality, radius)
    return _from_templates(t, L, 8, _tet_centroid_template, max_spheres, "tetrahedra",
                           reserve)


@dataclass(frozen=True, eq=False)
class PrimitiveSpheres:
    """Spheres of many tetrahedra or pyramids, plus what shading needs.

    Attributes:
        fill:      ``"frame"``, ``"hollow"`` or ``"solid"``.
        centers:   ``(M,3)`` float64.
        owner:     ``(M,)`` int64 primitive index.
        part:      ``(M,)`` int64 local part: frame, the edge (row of ``TET_EDGES`` /
                   ``PYRAMID_EDGES``); hollow, the face (row of ``TET_FACES`` /
                   ``PYRAMID_FACES``); solid, the tetrahedron (0; for pyramids the row of
                   ``PYRAMID_TETS``).
        t:         frame only: ``(M,)`` position along the part's edge, from its first
                   local vertex to its second (vertex spheres: 0 or 1).
        bary:      hollow only: ``(M,3)`` barycentric weights w.r.t. the part's face.
        weights:   solid only: ``(M,4)`` barycentric weights w.r.t. the part's tetrahedron.
        is_vertex: frame only: ``(M,)`` bool, the sphere sits on a vertex.
        vertex_id: frame only: ``(M,)`` int64 local vertex index, or -1.

    Solid primitives are shaded by the direction from the primitive's centroid
    (:func:`holorender.sources.shading.radial_normals`).
    """

    fill: str
    centers: np.ndarray
    owner: np.ndarray
    part: np.ndarray
    t: np.ndarray | None = None
    bary: np.ndarray | None = None
    weights: np.ndarray | None = None
    is_vertex: np.ndarray | None = None
    vertex_id: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.owner)


def _stacked(local, K, P) -> np.ndarray:
    """Edges or faces ``local (n, k)`` (corner indices) of K primitives of P corners each,
    as indices into their stacked corners: ``(K n, k)``."""
    stacked = local[None] + P * np.arange(K, dtype=np.int64)[:, None, None]
    return stacked.reshape(-1, local.shape[1])


def _local_frame(pts, local_edges, q, r, max_spheres, what):
    K, P = pts.shape[:2]
    E = len(local_edges)
    edges = _stacked(local_edges, K, P)
    try:
        c, own, t, isv, vid = frame_spheres(pts.reshape(-1, 3), edges, q, r,
                                            max_spheres=max_spheres)
    except InputError as exc:
        raise InputError(str(exc).replace("frame:", f"{what}:", 1)) from None
    return PrimitiveSpheres("frame", c, own // E, own % E, t=t, is_vertex=isv,
                            vertex_id=np.where(vid >= 0, vid % P, -1))


def _local_frame_count(pts, local_edges, q, r):
    K, P = pts.shape[:2]
    return frame_sphere_count(pts.reshape(-1, 3), _stacked(local_edges, K, P), q, r)


def _local_hollow(pts, faces, q, r, max_spheres, what, surface):
    """The faces ``(F, 3)`` (local corner indices) of every primitive in ``pts (K, P, 3)``
    as one surface (``surface="filled"``: the fill that honours quality, edges shared
    between a primitive's faces drawn once; ``"thesis"``: FilledTriangle3 per face)."""
    K, P = pts.shape[:2]
    F = len(faces)
    try:
        if surface == "thesis":
            c, own, bary = filled_triangle_spheres(pts[:, faces].reshape(-1, 3, 3), q, r,
                                                   max_spheres=max_spheres)
        else:
            c, own, bary = surface_spheres(pts.reshape(-1, 3), _stacked(faces, K, P), q,
                                           r, max_spheres=max_spheres)
    except InputError as exc:
        raise InputError(str(exc).replace("triangles:", f"{what}:", 1)) from None
    return PrimitiveSpheres("hollow", c, own // F, own % F, bary=bary)




def _hollow_count(pts, faces, q, r, surface) -> int:
    K, P = pts.shape[:2]
    if surface == "thesis":
        return filled_triangle_count(pts[:, faces].reshape(-1, 3, 3), q, r)
    return surface_sphere_count(pts.reshape(-1, 3), _stacked(faces, K, P), q, r)


def _face_in_tet(faces, tets) -> tuple[np.ndarray, np.ndarray]:
    """For each face (row of ``faces``), a tetrahedron (row of ``tets``) holding its three
    corners and where they sit in it: ``(tet (F,), position (F, 3))``."""
    tet = np.array([next(t for t, c in enumerate(tets) if set(f) <= set(c)) for f in faces])
    where = np.array([[list(tets[t]).index(v) for v in f] for f, t in zip(faces, tet)])
    return tet, where


# The two polyhedra: corners, edges (frame), triangles (hollow), tetrahedra (solid)
_POLYHEDRA = {"tetrahedra": (4, TET_EDGES, TET_FACES, np.arange(4)[None]),
              "pyramids": (5, PYRAMID_EDGES, PYRAMID_FACES, PYRAMID_TETS)}


def _polyhedron_count(what, points, fill, quality, radius, surface) -> int:
    corners, edges, faces, tets = _POLYHEDRA[what]
    fill = _normalize_fill(fill)
    q, r = check_qr(quality, radius)
    p = as_points(points, (corners, 3), what)
    if fill == "frame":
        return _local_frame_count(p, edges, q, r)
    if fill == "hollow":
        return _hollow_count(p, faces, q, r, surface)
    inside = _solid_count(p[:, tets].reshape(-1, 4, 3), q, r)
    return inside + (0 if surface == "thesis" else _hollow_count(p, faces, q, r, surface))


def _polyhedron_spheres(what, points, fill, quality, radius, max_spheres,
                        surface) -> PrimitiveSpheres:
    corners, edges, faces, tets = _POLYHEDRA[what]
    fill = _normalize_fill(fill)
    q, r = check_qr(quality, radius)
    p = as_points(points, (corners, 3), what)
    if fill == "frame":
        return _local_frame(p, edges, q, r, max_spheres, what)
    if fill == "hollow":
        return _local_hollow(p, faces, q, r, max_spheres, what, surface)
    if max_spheres is not None:
        check_limit(_polyhedron_count(what, p, fill, q, r, surface), max_spheres, what)
    # the leaves' centroids leave the faces open: a shell on them, its spheres first
    shell = None if surface == "thesis" else _local_hollow(p, faces, q, r, None, what, surface)
    reserve = 0 if shell is None else len(shell)
    try:
        c, own, w = solid_tetrahedron_spheres(p[:, tets].reshape(-1, 4, 3), q, r,
                                              max_spheres=None, reserve=reserve)
    except InputError as exc:
        raise InputError(str(exc).replace("tetrahedra:", f"{what}:", 1)) from None
    owner, part = own, np.zeros(len(own), np.int64)
    if len(tets) > 1:  # pyramids' two tetrahedra; tetrahedra skip dividing by 1, in place
        np.divmod(own[reserve:], len(tets), out=(owner[reserve:], part[reserve:]))
    if shell is not None:
        tet, where = _face_in_tet(faces, tets)
        c[:reserve], owner[:reserve], part[:reserve] = shell.centers, shell.owner, tet[shell.part]
        for face, corners in enumerate(where):  # a face's weights onto its tetrahedron's
            rows = np.flatnonzero(shell.part == face)
            w[rows] = shell.bary[rows] @ np.eye(4)[corners]
    return PrimitiveSpheres("solid", c, owner, part, weights=w)


def tetrahedron_count(tets, fill, quality, radius, surface="filled") -> int:
    """Number of spheres :func:`tetrahedron_spheres` makes, without allocating them."""
    return _polyhedron_count("tetrahedra", tets, fill, quality, radius, surface)


def tetrahedron_spheres(tets, fill, quality, radius, *, max_spheres=MAX_SPHERES,
                        surface="filled") -> PrimitiveSpheres:
    """Tetrahedra ``(K,4,3)`` of spheres: ``fill`` ``"frame"`` (the six edges as a frame,
    one sphere per vertex), ``"hollow"`` (the four faces filled) or ``"solid"`` (leaf
    centroids of the recursive split, :func:`tetrahedron_levels`, inside the hollow
    faces). ``surface`` says how faces are filled: ``"filled"``, spheres ``2r/q`` apart
    (:func:`~holorender.sources.geometry.surface_fill.surface_spheres`, a tetrahedron's shared
    edges drawn once); ``"thesis"``, each face by FilledTriangle3 and a solid by its leaf
    centroids alone, as the thesis does. See :class:`PrimitiveSpheres`."""
    return _polyhedron_spheres("tetrahedra", tets, fill, quality, radius, max_spheres, surface)


# --------------------------------------------------------------------------- pyramids

def pyramid_count(pyr, fill, quality, radius, surface="filled") -> int:
    """Number of spheres :func:`pyramid_spheres` makes, without allocating them."""
    return _polyhedron_count("pyramids", pyr, fill, quality, radius, surface)


def pyramid_spheres(pyr, fill, quality, radius, *, max_spheres=MAX_SPHERES,
                    surface="filled") -> PrimitiveSpheres:
    """Pyramids ``(K,5,3)`` (four base corners in order, then the apex) of spheres:
    ``"frame"`` (8 edges, one sphere per vertex), ``"hollow"`` (4 triangular sides and the
    base as two triangles, :data:`PYRAMID_FACES`) or ``"solid"`` (split along the base
    diagonal 0-2 into two tetrahedra, :data:`PYRAMID_TETS`, each solid as in
    :func:`tetrahedron_spheres`); ``surface`` as there. See :class:`PrimitiveSpheres`."""
    return _polyhedron_spheres("pyramids", pyr, fill, quality, radius, max_spheres, surface)
