"""The AOV layers the renderer returns, by name: the film channels each one is made of.

holorender's integrator writes these channels, and Mitsuba's ``aov`` integrator (the
reference path's AOV pass, :data:`REFERENCE_AOV_INTEGRATOR`) writes the same ones, so both
paths are split into layers by channel name (:func:`split`), never by position.
"""

from __future__ import annotations

import numpy as np

LAYERS = {
    "albedo": ("albedo.R", "albedo.G", "albedo.B"),  # each sphere's own color
    "normal": ("nn.X", "nn.Y", "nn.Z"),              # world-space shading normal
    "depth": ("dd.T",),                              # distance along the camera ray
}
CHANNELS = [name for names in LAYERS.values() for name in names]
# a shadow catcher's two more: the share of samples on it, and the light that reaches it
CATCHER_COVER, CATCHER_LIT = "catcher.cover", "catcher.lit"
REFERENCE_AOV_INTEGRATOR = {"type": "aov", "aovs": "albedo:albedo,nn:sh_normal,dd:depth"}


def split(image: np.ndarray, channels: list[str]) -> dict[str, np.ndarray]:
    """The layers of :data:`LAYERS` from ``image`` ``(H, W, C)`` whose last axis holds
    ``channels`` (names, in order): ``(H, W, 3)`` each, ``(H, W)`` for one channel."""
    index = {name: i for i, name in enumerate(channels)}
    out = {}
    for layer, names in LAYERS.items():
        values = image[..., [index[n] for n in names]].astype(np.float32)
        out[layer] = values[..., 0] if len(names) == 1 else values
    return out
