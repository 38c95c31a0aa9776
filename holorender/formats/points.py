"""What the point-cloud readers share: checks of points, radii and colors, each one
whole-array test, whose errors name the file and the row or line (``where(i)``).

``where`` is a function of a row index that returns the start of the message, an
:class:`InputError` such as ``cloud.xyz:12: `` (text files) or ``cloud.npy: row 3: ``.
"""

from __future__ import annotations

import numpy as np

from ..core.colors import srgb_to_linear
from ..errors import InputError


def check_finite(points: np.ndarray, where, what: str = "point") -> None:
    """Every row of ``points`` ``(N, 3)`` finite."""
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{where(i)}{what} is not finite: {shown(points[i])}")


def check_positive(radii: np.ndarray, where) -> None:
    """Every radius ``(N,)`` finite and > 0."""
    bad = ~(np.isfinite(radii) & (radii > 0))
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{where(i)}radius must be > 0, got {radii[i]:g}")


def check_unit(rgb: np.ndarray, where, what: str = "color") -> None:
    """Every value of ``rgb`` ``(N, 3)`` finite and in [0, 1]."""
    bad = ~(np.isfinite(rgb) & (rgb >= 0) & (rgb <= 1)).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad.reshape(-1)))
        raise InputError(f"{where(i)}{what} outside [0, 1]: {shown(rgb.reshape(-1, 3)[i])}")


def number_colors(rgb: np.ndarray, where) -> np.ndarray:
    """Colors given as plain numbers ``(..., 3)``: floats in [0, 1] are linear; if any is
    > 1, they are 0-255 sRGB, decoded to linear."""
    flat = rgb.reshape(-1, 3)
    bad = ~(np.isfinite(flat) & (flat >= 0)).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{where(i)}color must be finite and >= 0: {shown(flat[i])}")
    if flat.max() > 1:
        over = (flat > 255).any(axis=1)
        if over.any():
            i = int(np.argmax(over))
            raise InputError(f"{where(i)}color above 255: {shown(flat[i])}")
        return srgb_to_linear(rgb / 255.0)
    return rgb


def radii_and_normals(columns: dict, used: set, where):
    """A ``radius`` (or ``scale``) column ``(N,)`` and ``nx ny nz`` normals ``(N, 3)`` from
    ``columns`` when present and not ``used`` yet (None each otherwise); marks them used."""
    radius = next((p for p in ("radius", "scale") if p in columns and p not in used), None)
    radii = None
    if radius is not None:
        radii = columns[radius]
        check_positive(radii, where)
        used.add(radius)
    normals = None
    axes = {"nx", "ny", "nz"}
    if axes <= set(columns) and not used & axes:
        normals = np.column_stack([columns["nx"], columns["ny"], columns["nz"]])
        used |= axes
    return radii, normals


def float32_or_none(colors):
    return None if colors is None else np.ascontiguousarray(colors, dtype=np.float32)


def shown(values) -> str:
    """``(1, 2.5, nan)``: a row as an error message shows it."""
    return "(" + ", ".join(f"{v:g}" for v in np.asarray(values).reshape(-1)) + ")"
