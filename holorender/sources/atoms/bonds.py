"""Bonds and cells: found by distance, wrapped into the cell, and drawn as lines of spheres.

Bonds by distance follow ASE's rule (``ase.neighborlist.natural_cutoffs``): atoms ``i`` and
``j`` are bonded when closer than ``tolerance * (r_i + r_j)``, ``r`` their covalent radii.
ASE's ``neighbor_list`` itself took 7.4 s and 15 s (two runs, 2 shared cores) for the bonds
of 101,080 silicon atoms in a periodic cell and, without a cell, tried to allocate 152 GiB
for its pairs; the same rule through one ``scipy.spatial.cKDTree`` takes 0.6 s (0.3 s
without a cell) and finds the same bonds, so it is used here (``benchmarks/bench_bonds.py``).
Periodic cells (any shape) are handled with ghost atoms: the images, within the largest
cutoff of the cell, of the atoms near its faces.

Every function is vectorized over all atoms and bonds; lengths are in the file's units.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from ...errors import InputError
from ..geometry.primitives import _line_counts, frame_spheres, line_spheres


def fractional(positions: np.ndarray, cell: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """float64 ``(N, 3)``: ``positions`` ``(N, 3)`` in the cell's fractional coordinates
    (the rows of ``cell`` ``(3, 3)`` are a, b, c; ``origin`` ``(3,)`` its corner)."""
    # one 3x3 inverse and a product: a solve with a right-hand side per atom costs 5x more
    return (positions - origin) @ np.linalg.inv(cell)


def wrap(positions: np.ndarray, cell: np.ndarray, origin: np.ndarray,
         pbc: np.ndarray) -> np.ndarray:
    """float64 ``(N, 3)``: ``positions`` moved into the cell along its periodic axes
    (``pbc`` ``(3,)`` bool), fractional coordinates taken mod 1. Atoms inside keep their
    positions as they are (not the round trip through fractional coordinates)."""
    positions = np.asarray(positions, np.float64)
    inverse = np.linalg.inv(cell)

    def inside(chunk, axis):  # (a column at a time, no (N, 3) temporary nor BLAS call)
        f = sum((chunk[:, k] - origin[k]) * inverse[k, axis] for k in range(3))
        return (f >= 0) & (f < 1)

    chunks = range(0, len(positions), 1 << 16)
    axes = [axis for axis in np.flatnonzero(pbc)
            if not all(inside(positions[at:at + (1 << 16)], axis).all() for at in chunks)]
    if not axes:  # the usual dump: every atom inside already
        return positions
    outside = np.zeros(len(positions), bool)
    for at in chunks:
        part = positions[at:at + (1 << 16)]
        for axis in axes:
            outside[at:at + (1 << 16)] |= ~inside(part, axis)
    moved = fractional(positions[outside], cell, origin)
    for axis in axes:
        moved[:, axis] %= 1.0
    positions = positions.copy()
    positions[outside] = moved @ cell + origin
    return positions


def distance_bonds(positions: np.ndarray, radii: np.ndarray, tolerance: float,
                   cell: np.ndarray | None = None, origin: np.ndarray | None = None,
                   pbc: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The bonds of atoms at ``positions`` ``(N, 3)`` with covalent ``radii`` ``(N,)``:
    pairs closer than ``tolerance * (r_i + r_j)``, across the periodic faces of ``cell``
    (``(3, 3)``, rows a, b, c; ``pbc`` ``(3,)`` bool) where there is one.

    Returns ``(pairs (B, 2) int64, vectors (B, 3) float64)``: each bond once, ``i < j``
    (an atom bonded to its own image in a small cell: ``i == j``), and the vector from atom
    ``i`` to the image of ``j`` it is bonded to.
    """
    from scipy.spatial import cKDTree

    n = len(positions)
    reach = 2 * tolerance * float(radii.max()) if n else 0.0
    points, owner, shift = positions, np.arange(n), np.zeros((n, 3))
    periodic = cell is not None and pbc is not None and bool(np.any(pbc))
    if periodic:
        points, owner, shift = _with_ghosts(positions, cell, origin, pbc, reach)
    pairs = cKDTree(points).query_pairs(reach, output_type="ndarray")
    a, b = pairs[:, 0], pairs[:, 1]
    # a ghost pair is also found as an atom and a ghost; an atom and a ghost of its
    # partner are found twice (i with j's image, j with i's): keep the one with i < j
    i, j = owner[a], owner[b]
    keep = (a < n) & ((b < n) | (i < j) | ((i == j) & _positive(shift[b])))
    a, b, i, j = a[keep], b[keep], i[keep], j[keep]  # (query_pairs gives a < b)
    vectors = points[b] - points[a]
    bonded = np.linalg.norm(vectors, axis=1) < tolerance * (radii[i] + radii[j])
    return np.stack([i[bonded], j[bonded]], axis=1), vectors[bonded]


def _with_ghosts(positions, cell, origin, pbc, reach):
    """``(points (M, 3), owner (M,), shift (M, 3))``: the atoms wrapped into the cell,
    then the images of them that lie within ``reach`` of it (``shift``: the image's
    offset in cells)."""
    f = fractional(positions, cell, origin)
    f[:, pbc] %= 1.0
    volume = abs(np.linalg.det(cell))
    # the cell's width across each pair of faces, and how many cells the reach spans
    widths = volume / np.linalg.norm(np.cross(cell[[1, 2, 0]], cell[[2, 0, 1]]), axis=1)
    margin = np.where(pbc, reach / widths, 0.0)
    span = np.ceil(margin).astype(int)
    points, owner, shifts = [f], [np.arange(len(f))], [np.zeros((len(f), 3))]
    for s in itertools.product(*(range(-k, k + 1) for k in span)):  # 26 shifts, mostly
        s = np.array(s, float)
        if not s.any():
            continue
        g = f + s
        near = np.all((g >= -margin) & (g < 1 + margin) | ~pbc, axis=1)
        points.append(g[near])
        owner.append(np.nonzero(near)[0])
        shifts.append(np.broadcast_to(s, (int(near.sum()), 3)))
    return (np.concatenate(points) @ cell + origin, np.concatenate(owner),
            np.concatenate(shifts))


def _positive(shift: np.ndarray) -> np.ndarray:
    """Whether each shift ``(M, 3)`` is lexicographically positive (of an image pair
    ``s``, ``-s``: the one kept)."""
    first = np.argmax(shift != 0, axis=1)
    return shift[np.arange(len(shift)), first] > 0


def bond_vectors(positions: np.ndarray, pairs: np.ndarray, cell: np.ndarray | None,
                 pbc: np.ndarray) -> np.ndarray:
    """float64 ``(B, 3)``: the vector of each of a file's bonds ``pairs`` ``(B, 2)``, from
    atom ``i`` to the nearest image of ``j`` (the minimum image along periodic axes)."""
    vectors = positions[pairs[:, 1]] - positions[pairs[:, 0]]
    if cell is not None and np.any(pbc):
        f = np.linalg.solve(cell.T, vectors.T).T
        f[:, pbc] -= np.round(f[:, pbc])
        vectors = f @ cell
    return vectors


class Bonds(NamedTuple):
    """The bonds drawn in a frame: ``pairs`` int64 ``(B, 2)`` of atom rows, ``counts``
    int64 ``(B,)`` the spheres of each bond's line (:func:`bond_counts`), and ``kept``
    the frame's atoms that the rows are of (``(N,)`` bool; None: all of them), so that a
    frame whose selection keeps others does not take them."""
    pairs: np.ndarray
    counts: np.ndarray
    kept: np.ndarray | None = None


def bond_counts(vectors: np.ndarray, quality: float, radius: float) -> np.ndarray:
    """int64 ``(B,)``: the spheres of the line of each bond ``vectors`` ``(B, 3)`` long, at
    most ``2 radius / quality`` apart (:func:`~holorender.sources.geometry.primitives.
    line_spheres`)."""
    return _line_counts(np.zeros_like(vectors), vectors, quality, radius).astype(np.int64)


def bond_spheres(positions: np.ndarray, pairs: np.ndarray, vectors: np.ndarray,
                 quality: float, radius: float,
                 counts: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Each bond as the thesis' line of spheres, split at its midpoint: the half from
    each atom is that atom's (its color and labels), as ball-and-stick programs draw them.

    A bond from atom ``i`` at ``p`` along ``v`` (``pairs`` ``(B, 2)``, ``vectors``
    ``(B, 3)``) is the line ``p .. p + v`` of :func:`~holorender.sources.geometry.primitives.
    line_spheres`; its spheres with ``t < 1/2`` are ``i``'s, and the spheres of the line
    ``q .. q - v`` from ``j`` at ``q`` with ``t <= 1/2`` are ``j``'s: together the same
    line once where ``j`` is the image itself, two half-lines where the bond crosses a
    periodic face. The spheres at the atoms' centers (``t = 0``) are left out: the atoms
    cover them. ``counts`` ``(B,)``: each bond's line of that many spheres (another
    frame's :func:`bond_counts`), not of its length's.

    Returns ``(centers (M, 3) float64, atom (M,) int64)``: the spheres and whose each is.
    """
    i, j = pairs[:, 0], pairs[:, 1]
    starts = np.concatenate([positions[i], positions[j]])
    ends = starts + np.concatenate([vectors, -vectors])
    lines = None if counts is None else np.concatenate([counts, counts])
    centers, line, t = line_spheres(starts, ends, quality, radius, counts=lines)
    first_half = line < len(pairs)
    keep = (t > 0) & np.where(first_half, t < 0.5, t <= 0.5)
    return centers[keep], np.concatenate([i, j])[line[keep]]


#: The twelve edges of a cell, as pairs of its corners (corner k = the sum of the cell
#: vectors whose bits are set in k: bit 0 a, bit 1 b, bit 2 c).
CELL_EDGES = np.array([[k, k | bit] for k in range(8) for bit in (1, 2, 4) if not k & bit])


def cell_spheres(cell: np.ndarray, origin: np.ndarray, quality: float,
                 radius: float) -> np.ndarray:
    """float64 ``(M, 3)``: the twelve edges of ``cell`` ``(3, 3)`` (rows a, b, c) from
    ``origin`` ``(3,)`` as a frame of spheres (the thesis' frame primitive: each corner
    once, each edge's spheres at most ``2 radius / quality`` apart)."""
    if abs(np.linalg.det(cell)) == 0:
        raise InputError("cell: its vectors are not independent (a flat cell)")
    bits = (np.arange(8)[:, None] >> np.arange(3)) & 1
    corners = origin + bits @ cell
    return frame_spheres(corners, CELL_EDGES, quality, radius)[0]
