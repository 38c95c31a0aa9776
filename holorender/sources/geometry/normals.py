"""Triangles and normals of a :class:`~holorender.sources.mesh.Mesh` (polygons of any size, CSR
form).

* :func:`triangulate` splits every face into triangles that keep its orientation: triangles
  as they are; quads along the diagonal that keeps both halves turned like the quad (right
  for non-convex "dart" quads too); larger faces that are convex as a fan, non-convex ones
  (an L-shaped hexagon, say) by ear clipping in the plane of the face's Newell normal.
  Triangles and quads are whole-array operations; faces of 5 or more vertices are grouped
  by size and checked for convexity at once, and the non-convex ones of a size are ear-clipped
  together (a Python loop over the ``k - 3`` clipping steps, none per face).
* :func:`face_normals`, :func:`polygon_normals` (Newell's method), :func:`vertex_normals`
  (area-weighted). Where a normal is undefined (a zero-area face, a vertex no face uses)
  it is the unit fallback ``(0, 1, 0)``: y is up in holorender.
"""

from __future__ import annotations

import numpy as np

from ..mesh import Mesh

FALLBACK_NORMAL = np.array([0.0, 1.0, 0.0])


def triangulate(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of ``mesh``: int64 ``(T, 3)`` vertex indices and int64 ``(T,)`` face of each.

    Triangles come in face order and wind like their face (counter-clockwise seen from
    the side its Newell normal points to). A face of ``k`` vertices gives ``k - 2``
    triangles, so their areas add up to the face's area (for a planar face).
    """
    sizes, flat = mesh.face_sizes, mesh.face_indices
    starts = mesh.face_starts
    vertices = mesh.vertices
    parts_tri, parts_face = [], []
    for k in np.unique(sizes):
        k = int(k)
        faces = np.flatnonzero(sizes == k)
        polys = flat[starts[faces][:, None] + np.arange(k)]  # (G, k)
        if k == 3:
            tris, owner = polys, faces
        elif k == 4:
            tris, owner = _quads(vertices, polys), np.repeat(faces, 2)
        else:
            tris, owner = _polygons(vertices, polys, faces)
        parts_tri.append(tris.reshape(-1, 3))
        parts_face.append(owner)
    if not parts_tri:
        return np.zeros((0, 3), np.int64), np.zeros(0, np.int64)
    triangles = np.concatenate(parts_tri).astype(np.int64)
    face_of = np.concatenate(parts_face).astype(np.int64)
    order = np.argsort(face_of, kind="stable")
    return triangles[order], face_of[order]


def _newell(points: np.ndarray) -> np.ndarray:
    """Unnormalized Newell normals (twice the vector area) of polygons ``(G, k, 3)``."""
    rel = points - points[:, :1]
    return np.cross(rel, np.roll(rel, -1, axis=1)).sum(axis=1)


def _quads(vertices: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """``(G, 2, 3)`` triangles of quads ``(G, 4)``, split along the diagonal that keeps both
    halves oriented like the quad's Newell normal (a-c if both diagonals do)."""
    p = vertices[quads]
    n = _newell(p)
    a, b, c, d = p[:, 0], p[:, 1], p[:, 2], p[:, 3]
    ok_ac = ((np.cross(b - a, c - a) * n).sum(1) > 0) & ((np.cross(c - a, d - a) * n).sum(1) > 0)
    ok_bd = ((np.cross(c - b, d - b) * n).sum(1) > 0) & ((np.cross(d - b, a - b) * n).sum(1) > 0)
    use_bd = ~ok_ac & ok_bd
    q = quads
    split_ac = np.stack([q[:, [0, 1, 2]], q[:, [0, 2, 3]]], axis=1)
    split_bd = np.stack([q[:, [1, 2, 3]], q[:, [1, 3, 0]]], axis=1)
    return np.where(use_bd[:, None, None], split_bd, split_ac)


def _polygons(vertices, polys, faces):
    """Triangles and owners of polygons ``(G, k)``, k >= 5: fans where convex, else ears."""
    g, k = polys.shape
    p = vertices[polys]
    n = _newell(p)
    edges = np.roll(p, -1, axis=1) - p
    turns = (np.cross(np.roll(edges, 1, axis=1), edges) * n[:, None, :]).sum(axis=2)
    lengths = np.linalg.norm(edges, axis=2)
    scale = (lengths ** 2).max(axis=1)
    # a zero-length edge (a vertex repeated) hides the turn at that corner: clip such faces
    convex = ((turns >= -1e-12 * scale[:, None]).all(axis=1) & (lengths > 0).all(axis=1)
              | ~(np.linalg.norm(n, axis=1) > 0))
    fan = np.stack([np.zeros(k - 2, np.int64), np.arange(1, k - 1), np.arange(2, k)], axis=1)
    local = np.broadcast_to(fan, (g, k - 2, 3)).copy()
    bent = np.flatnonzero(~convex)
    if len(bent):
        local[bent] = _ear_clip(_project(p[bent], n[bent]))
    tris = np.take_along_axis(polys, local.reshape(g, -1), axis=1).reshape(g, k - 2, 3)
    return tris, np.repeat(faces, k - 2)


def _project(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """2-D coordinates ``(G, k, 2)`` of polygons ``(G, k, 3)`` in the planes of their nonzero
    ``normals`` ``(G, 3)``: counter-clockwise around the normal is counter-clockwise in 2-D."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    # the coordinate axis least along n is never parallel to it
    axis = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    u = np.cross(n, axis)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(n, u)
    rel = points - points.mean(axis=1, keepdims=True)
    return np.stack([np.einsum("gkd,gd->gk", rel, u), np.einsum("gkd,gd->gk", rel, v)], axis=2)


# Polygons per block of _ear_clip: G * k * k of them at most, so the (G, k, k) temporaries
# of the first point-in-triangle test stay near 16 MB each
_EAR_BLOCK = 1 << 21


def _ear_clip(pts: np.ndarray) -> np.ndarray:
    """``(G, k - 2, 3)`` local-index triangles of simple counter-clockwise polygons ``pts``
    ``(G, k, 2)``, in blocks of polygons so that memory stays bounded for large ``k``."""
    g, k = pts.shape[:2]
    block = max(1, _EAR_BLOCK // (k * k))
    return np.concatenate([_ear_clip_block(pts[i:i + block]) for i in range(0, g, block)])


def _ear_clip_block(pts: np.ndarray) -> np.ndarray:
    """:func:`_ear_clip` of polygons ``(G, k, 2)`` all at once.

    Each of the ``k - 3`` steps clips, in every polygon, the first remaining vertex (in
    index order) that is an ear: a corner turning left by more than ``eps`` whose closed
    triangle holds no other remaining vertex, except ones coinciding with its corners. Where
    there is none (a degenerate polygon: self-touching or collinear) it clips the most convex
    corner. The three vertices left make the last triangle.

    The remaining vertices form a ring of ``prev``/``nxt`` links. Clipping a vertex changes
    only its two neighbours' triangles, so only their rows of ``blocks`` (which vertices lie in
    each corner's triangle) are recomputed; every other corner just stops counting the
    clipped vertex: O(G * k) per step after the first O(G * k * k) test.
    """
    g, k = pts.shape[:2]
    rows = np.arange(g)
    x, y = np.ascontiguousarray(pts[..., 0]), np.ascontiguousarray(pts[..., 1])
    eps = 1e-12 * ((pts.max(axis=1) - pts.min(axis=1)) ** 2).sum(axis=1)  # (G,)
    ring = np.broadcast_to(np.arange(k), (g, k))
    prev, nxt = (ring - 1) % k, (ring + 1) % k
    alive = np.ones((g, k), bool)
    cross, blocks = _corners(x, y, eps, ring, prev, nxt, alive)  # (G, k), (G, k, k)
    count = blocks.sum(axis=2)  # (G, k) remaining vertices in each corner's triangle
    out = np.empty((g, k - 2, 3), np.int64)
    for step in range(k - 3):
        ear = (cross > eps[:, None]) & (count == 0)
        best = np.where(ear.any(axis=1), ear.argmax(axis=1), cross.argmax(axis=1))
        before, after = prev[rows, best], nxt[rows, best]
        out[:, step] = np.stack([before, best, after], axis=1)
        alive[rows, best] = False
        cross[rows, best] = -np.inf  # never clipped again, not even as the fallback
        nxt[rows, before], prev[rows, after] = after, before
        count -= blocks[rows, :, best]
        both = np.stack([before, after], axis=1)  # (G, 2)
        turn, new = _corners(x, y, eps, both, prev, nxt, alive)
        cross[rows[:, None], both] = turn
        blocks[rows[:, None], both] = new
        count[rows[:, None], both] = new.sum(axis=2)
    out[:, k - 3] = np.nonzero(alive)[1].reshape(g, 3)
    return out


def _corners(x, y, eps, corner, prev, nxt, alive):
    """Turns ``(G, n)`` and blocking vertices ``(G, n, k)`` of the corners ``corner`` ``(G, n)``
    of polygons with coordinates ``x``, ``y`` ``(G, k)`` and current neighbours ``prev``,
    ``nxt`` ``(G, k)``: vertex j blocks corner t if it is remaining (``alive``), neither t nor
    one of its neighbours, in t's closed triangle (within ``eps`` ``(G,)``) and on none of
    the triangle's corners."""
    rows = np.arange(len(x))[:, None]
    before, after = prev[rows, corner], nxt[rows, corner]
    ends = [(x[rows, i], y[rows, i]) for i in (before, corner, after)]  # a, b, c: (G, n) each
    (ax, ay), (bx, by), (cx, cy) = ends
    cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx)
    j = np.arange(x.shape[1])
    blocks = (alive[:, None, :] & (j != corner[..., None]) & (j != before[..., None])
              & (j != after[..., None]))
    on_corner = np.zeros_like(blocks)
    tol = -eps[:, None, None]
    # in the closed triangle: left of, or within eps of, each of the edges a-b, b-c, c-a
    for (px, py), (sx, sy) in zip(ends, ends[1:] + ends[:1]):
        dx, dy = x[:, None] - px[..., None], y[:, None] - py[..., None]
        blocks &= (sx - px)[..., None] * dy - (sy - py)[..., None] * dx >= tol
        on_corner |= (np.abs(dx) <= 1e-12) & (np.abs(dy) <= 1e-12)
    return cross, blocks & ~on_corner


def _unit(vectors: np.ndarray) -> np.ndarray:
    """Rows of ``vectors`` scaled to length 1; zero rows become :data:`FALLBACK_NORMAL`."""
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    good = length[:, 0] > 0
    out = np.empty_like(vectors, dtype=np.float64)
    out[good] = vectors[good] / length[good]
    out[~good] = FALLBACK_NORMAL
    return out


def face_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """float64 ``(T, 3)`` unit normals of ``triangles`` (T, 3) (right-hand rule on the winding);
    a zero-area triangle gets ``(0, 1, 0)``."""
    v = np.asarray(vertices, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    a = v[t[:, 0]]
    return _unit(np.cross(v[t[:, 1]] - a, v[t[:, 2]] - a))


def polygon_normals(mesh: Mesh) -> np.ndarray:
    """float64 ``(F, 3)`` unit normals of the faces of ``mesh`` by Newell's method (right for
    non-convex and slightly non-planar faces); a zero-area face gets ``(0, 1, 0)``."""
    if len(mesh) == 0:
        return np.zeros((0, 3))
    sizes, flat, starts = mesh.face_sizes, mesh.face_indices, mesh.face_starts
    face = np.repeat(np.arange(len(sizes)), sizes)
    nxt = np.arange(len(flat)) + 1
    ends = starts + sizes
    nxt[ends - 1] = starts  # each face's last vertex joins its first
    origin = mesh.vertices[flat[starts]][face]  # relative to the first vertex: less rounding
    p = mesh.vertices[flat] - origin
    q = mesh.vertices[flat[nxt]] - origin
    return _unit(np.add.reduceat(np.cross(p, q), starts, axis=0))


def vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """float64 ``(V, 3)`` area-weighted unit vertex normals.

    Each vertex's normal is the normalized sum of the unnormalized cross products (twice the
    areas times the normals) of the triangles using it. A vertex that no triangle uses, or
    whose sum is zero, gets ``(0, 1, 0)``.
    """
    v = np.asarray(vertices, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    a = v[t[:, 0]]
    cross = np.cross(v[t[:, 1]] - a, v[t[:, 2]] - a)
    owners = t.ravel()
    weights = np.repeat(cross, 3, axis=0)
    total = np.column_stack([np.bincount(owners, weights=weights[:, i], minlength=len(v))
                             for i in range(3)])
    return _unit(total)


def corner_normals(vertices: np.ndarray, triangles: np.ndarray,
                   crease_degrees: float = 60.0) -> np.ndarray:
    """float64 ``(T, 3, 3)`` unit normals at each triangle's corners, smooth but for creases:
    a corner's normal is the area-weighted sum over the triangles at its vertex whose face
    normals are within ``crease_degrees`` of its own triangle's, so that a cube's edge stays
    an edge (with plain vertex normals its faces would shade as if bent round it, and dark
    where the camera sees a face past its bent normal). A degenerate triangle's corners get
    ``(0, 1, 0)``."""
    v = np.asarray(vertices, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    cross = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])  # 2 area x normal
    unit = _unit(cross)
    corner_vertex = t.ravel()
    corner_face = np.repeat(np.arange(len(t)), 3)
    # the faces at each vertex, as runs of corners sorted by vertex
    order = np.argsort(corner_vertex, kind="stable")
    counts = np.bincount(corner_vertex, minlength=len(v))
    starts = np.cumsum(counts) - counts
    # every (corner, face at the corner's vertex) pair
    degree = counts[corner_vertex]
    pair_corner = np.repeat(np.arange(len(corner_vertex)), degree)
    step = np.arange(len(pair_corner)) - np.repeat(np.cumsum(degree) - degree, degree)
    pair_face = corner_face[order[starts[corner_vertex[pair_corner]] + step]]
    near = np.einsum("ij,ij->i", unit[corner_face[pair_corner]], unit[pair_face]) \
        >= np.cos(np.radians(crease_degrees))
    weights = cross[pair_face] * near[:, None]
    total = np.column_stack([np.bincount(pair_corner, weights=weights[:, i],
                                         minlength=len(corner_vertex)) for i in range(3)])
    return _unit(total).reshape(-1, 3, 3)


def smooth_triangles(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """The triangles of ``mesh`` with smooth normals, as an .iof file holds them: corner
    positions ``(T, 3, 3)`` and the area-weighted vertex normals at the corners ``(T, 3, 3)``."""
    triangles, _ = triangulate(mesh)
    normals = vertex_normals(mesh.vertices, triangles)
    return mesh.vertices[triangles], normals[triangles]
