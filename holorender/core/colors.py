"""The sRGB transfer function (IEC 61966-2-1), both ways, on NumPy arrays of any shape, and
the key of what a source's colors mean (:class:`ColorKey`, for a legend).

Files store 8-bit colors sRGB-encoded (PLY, OFF, LAS, colormaps); holorender works in linear
RGB and encodes again only for PNG.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ColorKey:
    """What the colors of a source's spheres mean, as the source colored them (its legend):
    a property through a matplotlib ``colormap`` whose ends are the values ``span`` ``(lo,
    hi)``, and/or named colors, ``entries`` ``((name, (r, g, b)), ...)`` in linear RGB, in
    the legend's order (elements, types, chains; or names recolored over a colormap).
    ``by`` names what the colors follow (``element``, ``b_factor``...), the legend's title.
    ``more``: the names left out of ``entries`` (a legend lists a few dozen at most)."""
    by: str
    colormap: str | None = None
    span: tuple[float, float] | None = None
    entries: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    more: int = 0


def srgb_to_linear(encoded) -> np.ndarray:
    """Decode sRGB-encoded values in [0, 1] to linear RGB (float64, same shape)."""
    c = np.asarray(encoded, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(linear) -> np.ndarray:
    """Encode linear values in [0, 1] with the sRGB curve (float32, same shape)."""
    linear = np.asarray(linear, dtype=np.float32)
    return np.where(linear <= 0.0031308,
                    12.92 * linear,
                    1.055 * np.power(np.maximum(linear, 0.0031308), 1 / 2.4) - 0.055).astype(np.float32)
