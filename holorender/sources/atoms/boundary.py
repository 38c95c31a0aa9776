"""Boundary atoms: a crystal's cell drawn as its field draws it.

VESTA draws the atoms of a closed range of fractional coordinates, ``[0, 1]`` along each
axis by default, so an atom on a face of the cell is drawn on both faces, one on an edge at
its four edges, one at a corner at all eight corners: the cell then shows the crystal's
symmetry (the fcc conventional cell's 14 atoms, not its 4). OVITO 3.17 does the same for
particles sitting on a cell face (``ParticlesVis.periodic_image_mode``), off by default.

:func:`boundary_images` finds, for atoms wrapped into a periodic cell, the images that lie on
its boundary -- those within ``tolerance`` (in fractional coordinates) of a face -- along
its periodic axes only (a slab's open axis has no other side); :func:`with_images` adds
them to a frame as atoms of their own. The frame is then a finite drawing of the crystal,
not a periodic cell: its bonds are those between the atoms drawn (VESTA's *do not search
atoms beyond the boundary*), each once, and no half-bond points out of the cell to an atom
that is not drawn (as OVITO hides them with its images).

Every step is vectorized: one pass over the atoms to find those near a face, then a pass
per shift (26 at most) over those alone.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from .bonds import fractional
from .frames import Atoms

#: The default tolerance: an atom within this fractional distance of a face is on it (ASE
#: finds a CIF's equivalent sites with the same ``symprec``; a CIF's 4-decimal coordinates,
#: 0.3333 for a third, are within it).
TOLERANCE = 1e-3
#: The shifts of a cell's 26 neighbours, in cells along a, b, c.
SHIFTS = np.array([s for s in itertools.product((-1, 0, 1), repeat=3) if any(s)], np.int64)


def boundary_images(f: np.ndarray, pbc: np.ndarray,
                    tolerance: float = TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """The images on the cell's boundary of atoms at fractional coordinates ``f`` ``(N, 3)``,
    wrapped into ``[0, 1)`` along the periodic axes ``pbc`` ``(3,)`` bool.

    An atom within ``tolerance`` of the face at 0 of a periodic axis has an image on the face
    at 1 (shifted by +1), one within ``tolerance`` of 1 an image at 0 (-1); along several
    axes at once every combination (a corner atom: 7 images). Returns ``(rows (M,) int64,
    shifts (M, 3) int64)``: the atom of each image and its shift in cells, image after image
    of one shift at a time.
    """
    low = (f < tolerance) & pbc    # (N, 3): may move up one cell along each axis
    high = (f > 1 - tolerance) & pbc
    near = np.flatnonzero((low | high).any(axis=1))  # the few atoms near a face
    low, high = low[near], high[near]
    rows, shifts = [], []
    for shift in SHIFTS:  # 26 shifts, each over the atoms near a face
        fits = np.ones(len(near), bool)
        for axis, s in enumerate(shift):
            if s:
                fits &= low[:, axis] if s > 0 else high[:, axis]
        count = int(fits.sum())
        if count:
            rows.append(near[fits])
            shifts.append(np.broadcast_to(shift, (count, 3)))
    if not rows:
        return np.zeros(0, np.int64), np.zeros((0, 3), np.int64)
    return np.concatenate(rows), np.concatenate(shifts)


def with_images(atoms: Atoms, tolerance: float = TOLERANCE) -> Atoms:
    """``atoms`` (wrapped into their periodic cell) followed by an atom for each of their
    :func:`boundary_images`, every per-atom array taken from its atom. The result has no
    periodic axis: a finite drawing whose bonds are between atoms drawn. A bond of the
    file joins every copy of its atom to the copy of its partner at the place it would
    have (the nearest image), where that copy is drawn."""
    f = fractional(atoms.positions, atoms.cell, atoms.origin)
    rows, shifts = boundary_images(f, np.asarray(atoms.pbc, bool), tolerance)
    # (the bonds of the copies are _image_bonds', not subset's of the atoms taken)
    drawn = dataclasses.replace(atoms, bonds=None).subset(
        np.concatenate([np.arange(len(atoms)), rows]))
    drawn.positions[len(atoms):] += shifts @ atoms.cell  # (subset's own copy)
    bonds = None if atoms.bonds is None else \
        _image_bonds(f, atoms.bonds, atoms.pbc, rows, shifts, len(atoms))
    return dataclasses.replace(drawn, pbc=np.zeros(3, bool), bonds=bonds)


def _image_bonds(f, bonds, pbc, rows, shifts, n) -> np.ndarray:
    """int64 ``(B', 2)``: the file's ``bonds`` ``(B, 2)`` between the copies drawn (rows of
    :func:`with_images`' atoms: the ``n`` atoms, then the images ``rows`` at ``shifts``)."""
    i, j = bonds[:, 0], bonds[:, 1]
    # the partner's place: the nearest image of j from i along periodic axes
    crossing = np.where(pbc, -np.round(f[j] - f[i]), 0).astype(np.int64)  # (B, 3)
    # every copy, keyed by (atom, shift): shift in -1..1 per axis, 27 values
    copy_atoms = np.concatenate([np.arange(n), rows])
    copy_shifts = np.concatenate([np.zeros((n, 3), np.int64), shifts])
    keys = copy_atoms * 27 + _code(copy_shifts)
    order = np.argsort(keys)
    pairs = []
    for shift in np.concatenate([np.zeros((1, 3), np.int64), SHIFTS]):  # each copy of i
        partner = shift + crossing
        inside = (np.abs(partner) <= 1).all(axis=1)
        a = _find(keys, order, i * 27 + _code(np.broadcast_to(shift, (len(i), 3))))
        b = _find(keys, order, np.where(inside, j * 27 + _code(np.clip(partner, -1, 1)), -1))
        both = (a >= 0) & (b >= 0) & inside
        pairs.append(np.stack([a[both], b[both]], axis=1))
    return np.sort(np.concatenate(pairs), axis=1)


def _code(shifts: np.ndarray) -> np.ndarray:
    """int64 ``(M,)``: each shift ``(M, 3)`` in -1..1 as one number in 0..26."""
    return (shifts + 1) @ np.array([9, 3, 1], np.int64)


def _find(keys: np.ndarray, order: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """int64: the row of ``keys`` holding each of ``wanted``, -1 where none does."""
    at = np.searchsorted(keys, wanted, sorter=order).clip(max=len(keys) - 1)
    rows = order[at]
    return np.where(keys[rows] == wanted, rows, -1)
