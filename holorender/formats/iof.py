"""The .iof triangle file: one vertex a line ``x y z nx ny nz``, three lines a triangle.

Each triangle has its own three vertices with per-vertex normals (for Phong shading).
``#`` starts a comment that runs to the end of the line; blank lines and CRLF are harmless,
but every vertex must be on one line of exactly six numbers. :func:`write_iof` writes the
shortest decimal of each float64, so :func:`read_iof` gives back the same arrays.
"""

from __future__ import annotations

import os

import numpy as np

from ..core.atomic import atomic_write
from ..errors import InputError, located
from .base import format_rows, read_bytes
from .off import _Tokens

HEADER = b"# holorender triangles: x y z nx ny nz, one vertex a line, three lines a triangle\n"
_FIELDS = ("x", "y", "z", "nx", "ny", "nz")


def write_iof(path, vertices, normals) -> None:
    """Write triangles ``vertices`` (T, 3, 3) with per-vertex ``normals`` (T, 3, 3) to ``path``.

    The file is replaced atomically. Raises :class:`InputError` for arrays of the wrong
    shape, NaN or infinity, or an unwritable path.
    """
    name = os.fspath(path)
    v = np.asarray(vertices, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    if v.ndim != 3 or v.shape[1:] != (3, 3) or n.shape != v.shape:
        raise InputError(f"{name}: vertices and normals must both be (T, 3, 3) arrays, got "
                         f"{v.shape} and {n.shape}")
    rows = np.concatenate([v.reshape(-1, 3), n.reshape(-1, 3)], axis=1)
    if not np.isfinite(rows).all():
        raise InputError(f"{name}: NaN or infinity in triangle "
                         f"{int(np.argmin(np.isfinite(rows).all(axis=1))) // 3}")
    with atomic_write(name) as f:
        f.write(HEADER)
        for chunk in format_rows(rows):
            f.write(chunk)


def read_iof(path) -> tuple[np.ndarray, np.ndarray]:
    """Read an .iof file: float64 ``vertices`` (T, 3, 3) and ``normals`` (T, 3, 3).

    Raises :class:`InputError` with one line ``path:line: problem``: a line without exactly
    six numbers, a non-number, NaN or infinity, a vertex count that is not a multiple of 3;
    ``path: problem`` for a missing, unreadable or empty file.
    """
    name = os.fspath(path)
    tok = _Tokens(name, read_bytes(name), what=".iof")
    if len(tok.values) == 0:
        raise InputError(f"{name}: empty file (no triangles)")
    lines = tok.lines
    change = np.flatnonzero(np.diff(lines)) + 1
    run_starts = np.concatenate(([0], change))
    run_lens = np.diff(np.concatenate((run_starts, [len(tok.values)])))
    bad = np.flatnonzero(run_lens != 6)
    if len(bad):
        i = int(bad[0])
        raise located(name, tok.line(run_starts[i]),
                      f"a vertex line needs 6 numbers (x y z nx ny nz), got {run_lens[i]}")
    rows = tok.values.reshape(-1, 6)
    finite = np.isfinite(rows)
    if not finite.all():
        first = int(np.argmin(finite.ravel()))
        raise located(name, tok.line(first), f"NaN or infinity in {_FIELDS[first % 6]}")
    if len(rows) % 3:
        raise located(name, tok.line(run_starts[-1]),
                      f"{len(rows)} vertex lines: not a multiple of 3 (the last triangle has "
                      f"{len(rows) % 3} of 3 vertices)")
    return (np.ascontiguousarray(rows[:, :3]).reshape(-1, 3, 3),
            np.ascontiguousarray(rows[:, 3:]).reshape(-1, 3, 3))
