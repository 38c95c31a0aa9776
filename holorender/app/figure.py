"""Figures of many renders: one camera for a batch (:func:`common_frame`), one radius for its
point clouds (:func:`share_radius`), and a tiled grid of the images with optional labels
(:func:`tile`, :func:`save_grid`, :func:`grid_tile`)."""

from __future__ import annotations

import dataclasses

import io
import math
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ..core.atomic import atomic_write
from ..renderer.film import exr_display, read_exr
from ..core.spheres import SphereSet

WHITE = (255, 255, 255)
LABEL_GAP = 4  # pixels between a tile and its label


def common_frame(sphere_sets) -> tuple[float, float, float, float]:
    """One bounding sphere ``(cx, cy, cz, radius)`` enclosing every sphere of every set, in
    the data's axes and units: give it as ``RenderSettings.frame_to`` to render all the sets
    with one camera (the same scale and view). Centered on the union of the sets' bounds."""
    sets = list(sphere_sets)
    if not sets:
        raise ValueError("common_frame needs at least one sphere set")
    bounds = [s.bounds for s in sets]
    lo = np.min([b[0] for b in bounds], axis=0).astype(np.float64)
    hi = np.max([b[1] for b in bounds], axis=0).astype(np.float64)
    center = (lo + hi) / 2
    radius = max(float((np.linalg.norm(s.centers.astype(np.float64) - center, axis=1)
                        + s.radii).max()) for s in sets)
    return (float(center[0]), float(center[1]), float(center[2]), radius)


def share_radius(sphere_sets: list[SphereSet], spaced: list[bool]):
    """The sets of one figure with the point clouds sized by their spacing (``spaced``)
    given one radius, the median of theirs, so that they render at one scale as they do
    with one camera. Returns ``(sets, radius)``; radius None when fewer than two clouds were
    sized by their spacing (the sets are then as they were)."""
    which = [i for i, s in enumerate(spaced) if s]
    if len(which) < 2:
        return list(sphere_sets), None
    radius = float(np.median([sphere_sets[i].radii[0] for i in which]))
    out = list(sphere_sets)
    for i in which:
        s = out[i]
        out[i] = dataclasses.replace(s, radii=np.full(len(s), radius, dtype=np.float32))
    return out, radius


def grid_tile(path: Path, exposure: float = 0.0):
    """A written image as a tile: 8-bit RGB(A) (an EXR tone-mapped as its PNG would be, its
    overlay layer over it)."""
    if path.suffix.lower() == ".exr":
        return exr_display(read_exr(path), exposure)
    with Image.open(path) as image:
        return image.convert("RGBA")


def _as_image(image) -> Image.Image:
    if isinstance(image, Image.Image):
        return image.convert("RGBA")
    array = np.asarray(image)
    if array.dtype != np.uint8 or array.ndim != 3 or array.shape[2] not in (3, 4):
        raise ValueError(f"a tile must be an (H, W, 3|4) uint8 array or a PIL image, "
                         f"got {array.dtype} {array.shape}")
    return Image.fromarray(array, "RGB" if array.shape[2] == 3 else "RGBA").convert("RGBA")


def tile(images, columns: int | None = None, labels=None, pad: int = 8,
         background=WHITE) -> Image.Image:
    """Tile ``images`` (``(H, W, 3|4)`` uint8 arrays or PIL images) into one RGB figure.

    Row-major, ``columns`` a row (default ``ceil(sqrt(n))``), every cell as large as the
    largest image, images centered in their cells, ``pad`` pixels around and between the
    cells. ``labels`` (one string, or None, for each image) are drawn centered under the
    images in Pillow's default font. Transparent tiles are composited over ``background``
    (an RGB triple 0..255).
    """
    tiles = [_as_image(i) for i in images]
    n = len(tiles)
    if n == 0:
        raise ValueError("tile needs at least one image")
    if labels is not None and len(labels) != n:
        raise ValueError(f"{len(labels)} labels for {n} images")
    columns = columns or math.ceil(math.sqrt(n))
    if columns < 1:
        raise ValueError("columns must be >= 1")
    rows = math.ceil(n / columns)
    cell_w = max(t.width for t in tiles)
    cell_h = max(t.height for t in tiles)
    font = ImageFont.load_default()
    label_h = 0
    if labels is not None and any(labels):
        probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
        label_h = max(probe.textbbox((0, 0), str(text), font=font)[3]
                      for text in labels if text) + LABEL_GAP
    background = tuple(int(c) for c in background)
    figure = Image.new("RGB", (columns * cell_w + (columns + 1) * pad,
                               rows * (cell_h + label_h) + (rows + 1) * pad), background)
    draw = ImageDraw.Draw(figure)
    for i, image in enumerate(tiles):
        row, col = divmod(i, columns)
        x0 = pad + col * (cell_w + pad)
        y0 = pad + row * (cell_h + label_h + pad)
        figure.paste(image, (x0 + (cell_w - image.width) // 2, y0 + (cell_h - image.height) // 2),
                     image)
        if labels is not None and labels[i]:
            text = str(labels[i])
            width = draw.textlength(text, font=font)
            draw.text((x0 + (cell_w - width) / 2, y0 + cell_h + LABEL_GAP), text,
                      fill=(0, 0, 0), font=font)
    return figure


def save_grid(path, images, columns: int | None = None, labels=None, pad: int = 8,
              background=WHITE) -> Path:
    """:func:`tile` the images and write the figure to ``path`` atomically (the type from its
    extension: .png, .jpg, ...). Returns the path."""
    path = Path(path)
    figure = tile(images, columns, labels, pad, background)
    buffer = io.BytesIO()
    figure.save(buffer, format=Image.registered_extensions().get(path.suffix.lower(), "PNG"))
    with atomic_write(path) as f:
        f.write(buffer.getvalue())
    return path
