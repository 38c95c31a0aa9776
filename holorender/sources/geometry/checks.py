"""Checks and roundings shared by the sphere generators: quality and radius, arrays of points
and of vertex indices and the limit on the number of spheres, each failing with a one-line
:class:`~holorender.errors.InputError`; and the floor and ceiling of the count formulas."""

from __future__ import annotations

import math

import numpy as np

from ...errors import InputError

__all__ = ["check_qr", "as_points", "as_indices", "check_limit", "tolerant_ceil",
           "tolerant_floor"]

# Relative tolerance of the floor/ceil in the count formulas, so that a length of exactly
# 5 diameters gives 5 intervals and not 6 because 1/0.2 came out as 5.000000000000001.
_TOL = 1e-9


def check_qr(quality, radius):
    try:
        q, r = float(quality), float(radius)
    except (TypeError, ValueError):
        raise InputError(f"quality and radius must be numbers, got {quality!r}, {radius!r}")
    if not (math.isfinite(q) and q > 0):
        raise InputError(f"quality must be a finite number > 0, got {quality!r}")
    if not (math.isfinite(r) and r > 0):
        raise InputError(f"radius must be a finite number > 0, got {radius!r}")
    return q, r


def as_points(x, tail: tuple[int, ...], name: str) -> np.ndarray:
    """``x`` as float64 ``(K, *tail)``; a single primitive ``tail`` gets a leading axis."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name}: not an array of numbers")
    if a.shape == tail:
        a = a[None]
    if a.ndim != len(tail) + 1 or a.shape[1:] != tail:
        want = "(K, " + ", ".join(map(str, tail)) + ")"
        raise InputError(f"{name}: expected shape {want}, got {a.shape}")
    if not np.isfinite(a).all():
        i = int(np.argmax(~np.isfinite(a).reshape(len(a), -1).all(axis=1)))
        raise InputError(f"{name}: entry {i} is not finite")
    return a


def as_indices(x, n: int, width: int | None, name: str) -> np.ndarray:
    a = np.asarray(x)
    if a.size == 0:
        a = a.reshape((0, width) if width else (0,))
    if not (np.issubdtype(a.dtype, np.integer)
            or (np.issubdtype(a.dtype, np.floating) and np.array_equal(a, np.round(a)))):
        raise InputError(f"{name}: indices must be integers")
    a = a.astype(np.int64)
    if width is not None and (a.ndim != 2 or a.shape[1] != width):
        raise InputError(f"{name}: expected shape (E, {width}), got {a.shape}")
    if width is None and a.ndim != 1:
        raise InputError(f"{name}: expected a 1-D array, got shape {a.shape}")
    if a.size and (a.min() < 0 or a.max() >= n):
        bad = int(a[(a < 0) | (a >= n)].flat[0])
        raise InputError(f"{name}: vertex index {bad} out of range (0..{n - 1})")
    return a


def check_limit(total: int, max_spheres, what: str) -> None:
    if total > (max_spheres if max_spheres is not None else 2 ** 62):
        raise InputError(
            f"{what}: {float(total):.3g} spheres exceed the limit of {max_spheres} "
            f"(use a larger radius or a lower quality)")


def tolerant_ceil(x: np.ndarray) -> np.ndarray:
    return np.ceil(x - _TOL * np.maximum(1.0, np.abs(x)))


def tolerant_floor(x: np.ndarray) -> np.ndarray:
    return np.floor(x + _TOL * np.maximum(1.0, np.abs(x)))
