"""Surfaces of spheres that honour *quality*: the default ``filled`` fill of meshes.

Neighbouring spheres stand about ``s = 2r/q`` apart across the whole surface, whatever the
triangles' sizes and shapes, and the surface is covered without holes from ``q`` of about
1.2 up (a point of the surface farther than ``r`` from every center is one a ray along the
normal passes through). The fill conforms across shared edges, so faces of different sizes
meet without gaps and without doubled spheres:

* every vertex gets one sphere (vertices at one position are one vertex);
* every edge, once however many triangles share it, gets ``ceil(L/s) - 1`` spheres
  evenly between its ends, so neighbours along it are at most ``s`` apart;
* a triangle's inside gets the barycentric grid of ``n = max`` of its edges' interval
  counts (sub-triangles no longer than ``s`` on any side: every point of the triangle
  within ``s / sqrt(3)`` of a sphere); a *thin* triangle (height over its longest side
  under a third of that side) gets staggered rows of spheres parallel to its longest
  side instead, so that a sliver is not crowded with the grid's short rows.

The thesis' own FilledTriangle3
(:func:`~holorender.sources.geometry.primitives.filled_triangle_spheres`)
ignores the spacing wherever its level rounds to 0 and never reaches a triangle's corners;
it stays available as the ``thesis`` fill.

Everything is whole arrays: one loop runs over the few distinct grid sizes.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ...errors import InputError
from .checks import as_indices, as_points, check_limit, check_qr, tolerant_ceil

__all__ = ["SurfaceFill", "surface_spheres", "surface_sphere_count", "THIN"]

#: A triangle whose height over its longest side is under this fraction of that side is
#: filled in rows rather than with the barycentric grid.
THIN = 1.0 / 3.0
_ROW = math.sqrt(3.0) / 2.0   # row spacing of a hexagonal arrangement, in spacings
_LIMIT = 2.0 ** 40            # more spheres than this are refused before any counting


def _repeat_index(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For items with ``counts`` samples each: the item of each sample and its index j
    (0-based) within the item."""
    item = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
    start = np.cumsum(counts) - counts
    return item, np.arange(len(item), dtype=np.int64) - np.repeat(start, counts)


def _labels(a: np.ndarray) -> tuple[np.ndarray, int]:
    """Labels ``(N,)`` int64 numbering the distinct values (``a (N,)``) or rows
    (``a (N, k)``) of ``a`` in sorted order, and how many there are."""
    order = np.lexsort(a.T[::-1]) if a.ndim == 2 else np.argsort(a)
    ordered = a[order]
    new = np.ones(len(a), bool)
    differ = ordered[1:] != ordered[:-1]
    new[1:] = differ.any(axis=1) if a.ndim == 2 else differ
    labels = np.empty(len(a), np.int64)
    labels[order] = np.cumsum(new) - 1
    return labels, int(new.sum())


def _one_of_each(labels: np.ndarray, n: int | None = None) -> np.ndarray:
    """For each label 0..n-1 the index of one item bearing it (-1 for none): ``(n,)``.
    (Assigning through repeated indices keeps one of their values, deterministically; no
    sort is needed for "one", where "the first" would need a stable one.)"""
    if n is None:
        n = int(labels.max()) + 1 if len(labels) else 0
    one = np.full(n, -1, np.int64)
    one[labels] = np.arange(len(labels), dtype=np.int64)
    return one


def _intervals(length: np.ndarray, spacing: float) -> np.ndarray:
    """``max(1, ceil(length / spacing))`` as float64 (may be huge for absurd radii)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return np.maximum(1.0, tolerant_ceil(length / spacing))


@lru_cache(maxsize=64)
def _grid(n: int) -> np.ndarray:
    """Barycentric weights ``((n-1)(n-2)/2, 3)`` of the inside nodes of the grid of side n."""
    i, j = np.meshgrid(np.arange(1, n), np.arange(1, n), indexing="ij")
    k = n - i - j
    inside = k >= 1
    w = np.stack([k[inside], i[inside], j[inside]], axis=1) / float(n)
    w.flags.writeable = False
    return w


class SurfaceFill:
    """The fill of one surface, planned before any sphere is made: the welded triangles,
    their edges and interval counts, the grid of each wide triangle and the rows of each
    thin one. ``len()`` is its sphere count; :meth:`spheres` makes them. ``triangles
    (T, 3)`` index ``vertices (V, 3)``."""

    def __init__(self, vertices, triangles, quality, radius):
        quality, radius = check_qr(quality, radius)
        vertices = as_points(vertices, (3,), "vertices")
        triangles = as_indices(triangles, len(vertices), 3, "triangles")
        spacing = 2.0 * radius / quality
        weld, count = _labels(vertices)
        points = np.empty((count, 3))
        points[weld] = vertices
        tri = weld[triangles]                                                 # (T, 3)
        self.points, self.tri, self.T = points, tri, len(tri)
        # edges: side c of triangle t runs from corner c to corner c+1, stored at c*T + t
        self.side_start = tri.T.reshape(-1)
        side_end = np.roll(tri, -1, axis=1).T.reshape(-1)
        low, high = np.minimum(self.side_start, side_end), np.maximum(self.side_start, side_end)
        side_edge, _ = _labels(low * len(points) + high)
        self.edge_side = _one_of_each(side_edge)               # a side that is each edge
        self.edges = np.stack([low, high], axis=1)[self.edge_side]          # (E, 2)
        side_edge = side_edge.reshape(3, -1).T                                # (T, 3)
        ends = points[self.edges]
        self.edge_intervals = _intervals(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1),
                                         spacing)
        corner_of = _one_of_each(tri.reshape(-1), len(points))  # a corner that is each vertex
        self.vertex_ids = np.flatnonzero(corner_of >= 0)
        self.vertex_corner = corner_of[self.vertex_ids]
        # each triangle: its longest side, height over it, and whether it is thin
        corners = points[tri]                                                 # (T, 3, 3)
        length = np.sqrt(np.square(np.roll(corners, -1, axis=1) - corners).sum(axis=2))
        self.longest = length.argmax(axis=1)
        longest = length.max(axis=1)
        twice_area = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0],
                                             corners[:, 2] - corners[:, 0]), axis=1)
        height = np.divide(twice_area, longest, out=np.zeros(self.T), where=longest > 0)
        thin = height < THIN * longest
        self.grid_size = np.where(thin, 1.0, self.edge_intervals[side_edge].max(axis=1))
        self.thin = np.flatnonzero(thin)
        self.rows = _intervals(height[self.thin] / (_ROW * spacing), 1.0)
        n = self.grid_size
        counts = [len(self.vertex_ids), (self.edge_intervals - 1).sum(),
                  ((n - 1) * (n - 2) / 2).sum(),
                  ((self.rows - 1) * (_intervals(longest[self.thin], spacing) + 1)).sum()]
        if not math.isfinite(sum(counts)) or sum(counts) > _LIMIT:
            raise InputError("triangles: the number of spheres is absurd "
                             "(radius too small for the size)")
        # the rows of thin triangles: the triangle of each, its height fraction y, its
        # spheres' interval count and whether it is shifted half a step
        self.row_tri, k = _repeat_index((self.rows - 1).astype(np.int64))
        self.row_y = (k + 1) / self.rows[self.row_tri]
        span = (1.0 - self.row_y) * longest[self.thin][self.row_tri]
        self.row_intervals = _intervals(span, spacing).astype(np.int64)
        self.row_shifted = k % 2 == 0   # the first row sits half a step off the side's spheres
        self.row_spheres = np.where(self.row_shifted, self.row_intervals,
                                    self.row_intervals - 1)

    def __len__(self) -> int:
        n = self.grid_size.astype(np.int64)
        return int(len(self.vertex_ids) + (self.edge_intervals.astype(np.int64) - 1).sum()
                   + ((n - 1) * (n - 2) // 2).sum() + self.row_spheres.sum())

    def spheres(self):
        """``(centers (M, 3) float64, owner (M,) int64 triangle index, bary (M, 3))`` with
        ``center = bary @ vertices[triangles[owner]]``: a vertex's or an edge's sphere names
        one of the triangles it belongs to, so per-corner normals and colors interpolate
        with ``bary`` directly. Vertex spheres come first, then the edges', then the
        insides'."""
        parts = [_vertex_spheres(self), _edge_spheres(self), *_grid_spheres(self),
                 _row_spheres(self)]
        owner, bary, centers = (np.concatenate(column) for column in zip(*parts))
        return centers, owner, bary


def surface_sphere_count(vertices, triangles, quality, radius) -> int:
    """Number of spheres :func:`surface_spheres` makes, without allocating them."""
    return len(SurfaceFill(vertices, triangles, quality, radius))


def surface_spheres(vertices, triangles, quality, radius, *, max_spheres=None):
    """The surface of triangles ``(T, 3)`` (indices into ``vertices (V, 3)``) filled with
    spheres about ``2r/q`` apart (see the module's docstring); returns
    :meth:`SurfaceFill.spheres`. InputError when the count exceeds ``max_spheres`` (None:
    no limit)."""
    fill = SurfaceFill(vertices, triangles, quality, radius)
    check_limit(len(fill), max_spheres, "triangles")
    return fill.spheres()


def _vertex_spheres(fill: SurfaceFill):
    """One sphere per vertex, on one of the triangle corners that are it."""
    owner, corner = fill.vertex_corner // 3, fill.vertex_corner % 3
    bary = np.zeros((len(owner), 3))
    bary[np.arange(len(owner)), corner] = 1.0
    return owner, bary, fill.points[fill.vertex_ids]


def _edge_spheres(fill: SurfaceFill):
    """The inside spheres of every edge, on one of the triangle sides that are it."""
    intervals = fill.edge_intervals.astype(np.int64)
    edge, j = _repeat_index(intervals - 1)
    t = (j + 1) / intervals[edge]
    low, high = fill.points[fill.edges[edge, 0]], fill.points[fill.edges[edge, 1]]
    centers = low + t[:, None] * (high - low)
    side = fill.edge_side[edge]
    owner, corner = side % fill.T, side // fill.T
    # the side runs from its corner to the next; the edge from its lower vertex index
    t = np.where(fill.side_start[side] == fill.edges[edge, 0], t, 1.0 - t)
    rows = np.arange(len(edge))
    bary = np.zeros((len(edge), 3))
    bary[rows, corner] = 1.0 - t
    bary[rows, (corner + 1) % 3] = t
    return owner, bary, centers


def _grid_spheres(fill: SurfaceFill):
    """The inside nodes of each wide triangle's grid, a group per grid size."""
    for n in np.unique(fill.grid_size[fill.grid_size >= 3]).astype(np.int64):
        tri = np.flatnonzero(fill.grid_size == n)
        w = _grid(int(n))
        centers = w @ fill.points[fill.tri[tri]]             # (s, 3) @ (g, 3, 3) -> (g, s, 3)
        yield np.repeat(tri, len(w)), np.tile(w, (len(tri), 1)), centers.reshape(-1, 3)


def _row_spheres(fill: SurfaceFill):
    """Thin triangles' rows parallel to their longest side (corners a -> b), the apex c
    opposite; row at height fraction y runs from (1-y) a + y c to (1-y) b + y c."""
    row, i = _repeat_index(fill.row_spheres)
    f = np.where(fill.row_shifted[row], i + 0.5, i + 1.0) / fill.row_intervals[row]
    y = fill.row_y[row]
    tri = fill.thin[fill.row_tri[row]]
    a = fill.longest[tri]
    rows = np.arange(len(row))
    bary = np.zeros((len(row), 3))
    bary[rows, a] = (1.0 - f) * (1.0 - y)
    bary[rows, (a + 1) % 3] = f * (1.0 - y)
    bary[rows, (a + 2) % 3] = y
    return tri, bary, np.einsum("mk,mkc->mc", bary, fill.points[fill.tri[tri]])
