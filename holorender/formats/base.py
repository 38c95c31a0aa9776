"""What every reader and writer of :mod:`holorender.formats` shares: reading a file's bytes
with one-line errors, writing rows of numbers as text, and the columns of the spheres' own
light and materials (PLY properties and ``.scf`` columns of the same names).
"""

from __future__ import annotations

import numpy as np
import orjson

from ..core.spheres import PER_SPHERE, SphereSet
from ..errors import InputError

ROWS_PER_CHUNK = 1 << 18  # rows formatted at a time: bounded memory, one C call each


def read_bytes(path) -> bytes:
    """The bytes of the file at ``path``; :class:`InputError` naming it if it can't be read."""
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as e:
        raise read_error(path, e) from None


def read_error(path, e: OSError) -> InputError:
    """The one-line :class:`InputError` for failing to open or read ``path``."""
    if isinstance(e, FileNotFoundError):
        return InputError(f"{path}: no such file")
    if isinstance(e, IsADirectoryError):
        return InputError(f"{path}: is a folder, not a file")
    if isinstance(e, PermissionError):
        return InputError(f"{path}: permission denied")
    return InputError(f"{path}: cannot read: {e.strerror or e}")


EMISSION_COLUMNS = ("emission_red", "emission_green", "emission_blue")  # radiance, linear RGB
# what a sphere file may hold beyond x y z radius r g b; a lone ``emission`` is a strength
# times the sphere's color
MATERIAL_COLUMNS = (*EMISSION_COLUMNS, "emission", *PER_SPHERE)


def material_columns(spheres: SphereSet) -> dict[str, np.ndarray]:
    """The spheres' own light and material as named columns ``{name: (N,)}``, those they
    have, in :data:`MATERIAL_COLUMNS` order (emission as its three channels)."""
    columns = {} if spheres.emission is None else dict(zip(EMISSION_COLUMNS, spheres.emission.T))
    columns.update({name: getattr(spheres, name) for name in PER_SPHERE
                    if getattr(spheres, name) is not None})
    return columns


def spheres_from_columns(centers, radii, colors, columns) -> SphereSet:
    """The :class:`SphereSet` of ``centers (N, 3)``, ``radii (N,)``, ``colors (N, 3)`` and
    whatever of :data:`MATERIAL_COLUMNS` ``columns`` (a mapping of ``(N,)`` arrays) has."""
    emission = None
    if set(EMISSION_COLUMNS) <= set(columns):
        emission = np.column_stack([columns[c] for c in EMISSION_COLUMNS])
    elif "emission" in columns:  # a strength, times the sphere's color
        emission = np.asarray(columns["emission"])[:, None] * colors
    return SphereSet(centers, radii, colors, emission,
                     **{name: columns.get(name) for name in PER_SPHERE})


_SPACES = bytes.maketrans(b",", b" ")


def format_rows(values: np.ndarray):
    """Yield ``values`` ``(N, K)`` (float32 or float64) as ASCII lines of K numbers, in
    chunks (bytes-like: write them, or ``b"".join`` them).

    Each number is the shortest decimal that reads back as the same float32 (float64)
    value -- ``0.1``, ``12.573022``, ``1e-7`` -- as orjson writes it (Ryu, in C). The JSON
    list ``[a,b,c,d,...]`` of a chunk's numbers becomes ``a b c d ...`` in one byte-level
    pass, and every K-th space a newline in one NumPy pass: never a Python step per number
    (measured: 4x faster than ``%`` formatting at 1M rows).
    """
    kind = np.float32 if values.dtype == np.float32 else np.float64
    columns = values.shape[1]
    for start in range(0, len(values), ROWS_PER_CHUNK):
        block = np.ascontiguousarray(values[start:start + ROWS_PER_CHUNK], dtype=kind).ravel()
        text = orjson.dumps(block, option=orjson.OPT_SERIALIZE_NUMPY)[1:-1].translate(_SPACES)
        chars = np.empty(len(text) + 1, dtype=np.uint8)
        chars[:-1] = np.frombuffer(text, dtype=np.uint8)
        chars[-1] = ord(" ")
        chars[np.flatnonzero(chars == ord(" "))[columns - 1::columns]] = ord("\n")
        yield memoryview(chars)
