"""Triangles and normals of a :class:`~holorender.mesh.Mesh` (polygons of any size, CSR form).

* :func:`triangulate` splits every face into triangles that keep its orientation: triangles
  as they are; quads along the diagonal that keeps both halves turned like the quad (right
  for non-convex "dart" quads too); larger faces that are convex as a fan, non-convex ones
  (an L-shaped hexagon, say) by ear clipping in the plane of the face's Newell normal.
  Triangles and quads are whole-array operations; faces of 5 or more vertices are grouped
  by size and checked for convexity at once, and only the non-convex ones are clipped one by
  one (a Python loop per such face: they are rare).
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
    scale = (np.linalg.norm(edges, axis=2) ** 2).max(axis=1)
    convex = (turns >= -1e-12 * scale[:, None]).all(axis=1) | ~(np.linalg.norm(n, axis=1) > 0)
    fan = np.stack([np.zeros(k - 2, np.int64), np.arange(1, k - 1), np.arange(2, k)], axis=1)
    local = np.broadcast_to(fan, (g, k - 2, 3)).copy()
    for row in np.flatnonzero(~convex):
        local[row] = _ear_clip(_project(p[row], n[row]))
    tris = np.take_along_axis(polys, local.reshape(g, -1), axis=1).reshape(g, k - 2, 3)
    return tris, np.repeat(faces, k - 2)


def _project(points: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """2-D coordinates ``(k, 2)`` of ``points`` in the plane of ``normal``: counter-clockwise
    around the normal is counter-clockwise in 2-D."""
    n = normal / np.linalg.norm(normal)
    axis = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, axis)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    rel = points - points.mean(axis=0)
    return np.column_stack([rel @ u, rel @ v])


def _ear_clip(pts: np.ndarray) -> np.ndarray:
    """``(k - 2, 3)`` local-index triangles of the simple counter-clockwise polygon ``pts``."""
    k = len(pts)
    eps = 1e-12 * float(((pts.max(0) - pts.min(0)) ** 2).sum())
    remaining = list(range(k))
    out = []
    while len(remaining) > 3:
        m = len(remaining)
        ring = np.array(remaining)
        a, b, c = pts[np.roll(ring, 1)], pts[ring], pts[np.roll(ring, -1)]
        cross = _cross2(b - a, c - b)
        best = None
        for t in np.flatnonzero(cross > eps):
            others = np.delete(ring, [(t - 1) % m, t, (t + 1) % m])
            q = pts[others]
            # the others must not be in the closed triangle, unless they coincide with a corner
            inside = ((_cross2(b[t] - a[t], q - a[t]) >= -eps)
                      & (_cross2(c[t] - b[t], q - b[t]) >= -eps)
                      & (_cross2(a[t] - c[t], q - c[t]) >= -eps))
            corner = np.zeros(len(q), bool)
            for corner_point in (a[t], b[t], c[t]):
                corner |= (np.abs(q - corner_point) <= 1e-12).all(axis=1)
            if not (inside & ~corner).any():
                best = int(t)
                break
        if best is None:  # degenerate (self-touching or collinear): clip the most convex corner
            best = int(np.argmax(cross))
        m_prev, m_next = remaining[(best - 1) % m], remaining[(best + 1) % m]
        out.append((m_prev, remaining[best], m_next))
        del remaining[best]
    out.append(tuple(remaining))
    return np.array(out, dtype=np.int64)


def _cross2(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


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
