"""The film: what a render's samples add up to (:class:`Accumulator`), and the images written
of it -- linear OpenEXR with AOV layers, and sRGB PNG for viewing.

Arrays are float32 NumPy arrays with rows top to bottom:

- ``rgb``   (H, W, 3) linear radiance, premultiplied by ``alpha`` when there is one;
- ``alpha`` (H, W) pixel coverage in [0, 1];
- AOVs: ``albedo`` (H, W, 3) in [0, 1], ``normal`` (H, W, 3) world-space unit vectors,
  ``depth`` (H, W) in scene units.

EXR channel names follow the ``layer.channel`` convention that compositors (Nuke, Blender,
OpenImageIO) read as layers: ``R G B`` (+ ``A``) for the beauty image, then ``albedo.R
albedo.G albedo.B``, ``normal.X normal.Y normal.Z`` and ``depth.Z``. All are 32-bit float,
ZIP-compressed, and never have exposure applied. The overlays drawn over an image (a legend,
a label: :mod:`.overlays`) are composited over a PNG's pixels, and kept apart in an EXR, as
the layer ``overlay.R overlay.G overlay.B overlay.A`` (linear, premultiplied), the beauty
image as rendered.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import OpenEXR
from PIL import Image
from PIL.PngImagePlugin import PngInfo

from ..core.atomic import atomic_write
from ..core.colors import linear_to_srgb
from ..errors import InputError
from .overlays import Overlay

IMAGE_TYPES = (".png", ".exr")

# AOV name -> EXR channel names, in the order of the array's last axis
AOV_CHANNELS = {
    "albedo": ("albedo.R", "albedo.G", "albedo.B"),
    "normal": ("normal.X", "normal.Y", "normal.Z"),
    "depth": ("depth.Z",),
    "variance": ("variance.R", "variance.G", "variance.B"),  # of each pixel's mean
    "spp": ("spp.Y",),  # samples each pixel got (adaptive sampling gives them unequally)
}
OVERLAY_CHANNELS = ("overlay.R", "overlay.G", "overlay.B", "overlay.A")

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


class Accumulator:
    """Per-pixel sums over the passes of a render, for ``pixels`` pixels of ``channels``
    channels: of each channel, weighted by the pass's samples; and of each pass's finished
    color (what the pass alone would show) and of its luminance, and their squares, which
    give each pixel's variance from the spread of its passes.

    :meth:`add` takes a pass over some of the pixels; a pixel's passes need not be those of
    the others (adaptive sampling stops pixels early).
    """

    def __init__(self, pixels: int, channels: int):
        self.sums = np.zeros((pixels, channels))
        self.samples = np.zeros(pixels, dtype=np.int64)
        self.passes = np.zeros(pixels, dtype=np.int64)
        self.color = np.zeros((pixels, 4))          # rgb and luminance, weighted by samples
        self.color_squares = np.zeros((pixels, 4))

    def add(self, pixels: np.ndarray, sums: np.ndarray, count: int, color: np.ndarray) -> None:
        """A pass of ``count`` samples in each of ``pixels`` (ascending indices): their
        channel sums ``(P, C)`` and the pass's finished color ``(P, 3)``."""
        color = np.concatenate([color, (color @ LUMINANCE)[:, None]], axis=1)
        if len(pixels) == len(self.samples):  # every pixel, in order: added in place,
            pixels = slice(None)              # not gathered and scattered back (4x slower)
        self.sums[pixels] += sums
        self.samples[pixels] += count
        self.passes[pixels] += 1
        self.color[pixels] += color * count
        self.color_squares[pixels] += np.square(color) * count

    def mean(self) -> np.ndarray:
        """Each pixel's mean of each channel ``(pixels, C)``."""
        return self.sums / np.maximum(self.samples, 1)[:, None]

    def variance(self, pixels=slice(None)) -> np.ndarray | None:
        """Variance of each pixel's mean ``(P, 4)`` (rgb and luminance): the spread of its
        passes around the mean, weighted by their samples, over ``passes - 1``, divided by
        its passes. None while any of them has fewer than two passes."""
        passes = self.passes[pixels]
        if passes.size == 0 or passes.min() < 2:
            return None
        samples = self.samples[pixels][:, None]
        mean = self.color[pixels] / samples
        spread = np.maximum(self.color_squares[pixels] / samples - np.square(mean), 0)
        return spread / (passes - 1)[:, None]

    def relative_error(self, pixels: np.ndarray, floor: float) -> np.ndarray | None:
        """Relative standard error of the luminance of each of ``pixels``: its standard error
        over its mean, or over ``floor`` where the mean is darker; None while unknown."""
        variance = self.variance(pixels)
        if variance is None:
            return None
        mean = self.color[pixels, 3] / self.samples[pixels]
        return np.sqrt(variance[:, 3]) / np.maximum(mean, floor)


def check_output_path(path) -> Path:
    """Return ``path`` as a :class:`Path` if an image can be written there, else raise InputError.

    Checks the extension (``.png`` or ``.exr``, any case) and that the folder exists and is
    writable. Call it before rendering so that a typo costs no render time.
    """
    path = _image_path(path)
    folder = path.parent
    if not folder.is_dir():
        raise InputError(f"{path}: folder '{folder}' does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{path}: folder '{folder}' is not writable")
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not an image file")
    return path


def save_image(path, rgb, alpha=None, aovs=None, exposure=0.0,
               overlay: Overlay | None = None) -> Path:
    """Write an image to ``path``, as EXR or PNG by its extension; return the path.

    ``rgb`` (H, W, 3) linear radiance, premultiplied by ``alpha`` (H, W) if given. ``aovs``
    maps any of ``albedo``, ``normal``, ``depth`` to arrays (see the module docstring); only
    EXR stores them, PNG ignores them. ``exposure`` in stops scales PNG values by
    ``2**exposure``; EXR stays radiometric and ignores it. ``overlay``: drawn over a PNG's
    pixels, an EXR's layer of its own (the module docstring). The file is replaced
    atomically, so a failed write leaves an existing file as it was, and says why in one
    line (:class:`~holorender.errors.OutputError`).
    """
    path = _image_path(path)
    rgb, alpha, aovs = _checked_arrays(rgb, alpha, aovs or {})
    if overlay is not None and (overlay.height, overlay.width) != rgb.shape[:2]:
        raise ValueError(f"the overlay is {overlay.width}x{overlay.height}, the image "
                         f"{rgb.shape[1]}x{rgb.shape[0]}")
    if path.suffix.lower() == ".exr":
        _save_exr(path, rgb, alpha, aovs, overlay)
    else:
        _save_png(path, rgb, alpha, exposure, overlay)
    return path


def _image_path(path) -> Path:
    """``path`` as a Path if its extension is an image type; else :class:`InputError`."""
    path = Path(path)
    if path.suffix.lower() not in IMAGE_TYPES:
        raise InputError(f"{path}: unknown image type '{path.suffix}' (expected .png or .exr)")
    return path


def read_exr(path) -> dict[str, np.ndarray]:
    """Read an EXR written by :func:`save_image` (or any with R, G, B channels).

    Returns float32 arrays: ``rgb`` (H, W, 3), ``alpha`` (H, W) if the file has ``A``,
    ``albedo``/``normal`` (H, W, 3), ``depth`` (H, W) for the layers present, and ``overlay``
    (H, W, 4, linear premultiplied RGBA; :meth:`.overlays.Overlay.of_layer`). Raises
    InputError naming the file if it is missing, unreadable, or lacks R, G or B.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    try:
        with OpenEXR.File(str(path), separate_channels=True) as exr:
            channels = {name: ch.pixels for name, ch in exr.channels().items()}
    except RuntimeError as e:
        raise InputError(f"{path}: not a readable EXR image ({e})") from None

    def stack(names):
        return np.stack([channels[n].astype(np.float32) for n in names], axis=-1)

    missing = [n for n in "RGB" if n not in channels]
    if missing:
        raise InputError(f"{path}: EXR has no channel {', '.join(missing)} "
                         f"(has {', '.join(sorted(channels))})")
    out = {"rgb": stack("RGB")}
    if "A" in channels:
        out["alpha"] = channels["A"].astype(np.float32)
    for aov, names in AOV_CHANNELS.items():
        if all(n in channels for n in names):
            layer = stack(names)
            out[aov] = layer[..., 0] if len(names) == 1 else layer
    if all(n in channels for n in OVERLAY_CHANNELS):
        out["overlay"] = stack(OVERLAY_CHANNELS)
    return out


def exr_display(layers: dict, exposure: float = 0.0) -> np.ndarray:
    """uint8 ``(H, W, 3|4)``: an EXR read by :func:`read_exr` as its PNG would show it (see
    :func:`display_image`), its overlay layer composited over it."""
    overlay = layers.get("overlay")
    return np.asarray(display_image(layers["rgb"], layers.get("alpha"), exposure,
                                    None if overlay is None else Overlay.of_layer(overlay)))


def to_srgb8(rgb, exposure=0.0) -> np.ndarray:
    """Linear ``rgb`` (H, W, 3) -> uint8 (H, W, 3): times ``2**exposure``, sRGB-encoded, clipped.

    NaN becomes 0 and +inf 255, so that a stray bad sample shows as a dot instead of
    breaking the conversion.
    """
    scaled = np.asarray(rgb, dtype=np.float32) * np.float32(2.0 ** exposure)
    scaled = np.nan_to_num(np.clip(scaled, 0.0, 1.0), nan=0.0)
    return np.round(linear_to_srgb(scaled) * 255).astype(np.uint8)


def unpremultiply(rgb, alpha) -> np.ndarray:
    """``rgb / alpha`` where ``alpha > 0``, 0 where ``alpha == 0``; shapes (H, W, 3) and (H, W)."""
    rgb = np.asarray(rgb, dtype=np.float32)
    a = np.asarray(alpha, dtype=np.float32)[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(a > 0, rgb / a, 0.0).astype(np.float32)


def composite_background(rgb, alpha, color) -> np.ndarray:
    """Put a solid ``color`` (3,) linear RGB behind premultiplied ``rgb`` (H, W, 3) with
    ``alpha`` (H, W)."""
    color = np.asarray(color, dtype=np.float32).reshape(3)
    alpha = np.asarray(alpha, dtype=np.float32)
    return (np.asarray(rgb, dtype=np.float32) + (1 - alpha)[..., None] * color).astype(np.float32)


def _checked_arrays(rgb, alpha, aovs):
    """Return the arrays as float32, raising ValueError for shapes that do not fit together."""
    rgb = np.asarray(rgb, dtype=np.float32)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"rgb must have shape (H, W, 3), got {rgb.shape}")
    h, w = rgb.shape[:2]
    if alpha is not None:
        alpha = np.asarray(alpha, dtype=np.float32)
        if alpha.shape != (h, w):
            raise ValueError(f"alpha must have shape {(h, w)}, got {alpha.shape}")
    checked = {}
    for name, value in aovs.items():
        if name not in AOV_CHANNELS:
            raise ValueError(f"unknown AOV {name!r} (expected one of {', '.join(AOV_CHANNELS)})")
        value = np.asarray(value, dtype=np.float32)
        n = len(AOV_CHANNELS[name])
        expected = (h, w) if n == 1 else (h, w, n)
        if value.shape != expected:
            raise ValueError(f"AOV {name} must have shape {expected}, got {value.shape}")
        checked[name] = value
    return rgb, alpha, checked


def _save_exr(path, rgb, alpha, aovs, overlay):
    # Separate contiguous planes so that every channel is stored as FLOAT under its own name.
    planes = {c: rgb[..., i] for i, c in enumerate("RGB")}
    if alpha is not None:
        planes["A"] = alpha
    for name, value in aovs.items():
        names = AOV_CHANNELS[name]
        if len(names) == 1:
            planes[names[0]] = value
        else:
            planes.update({c: value[..., i] for i, c in enumerate(names)})
    if overlay is not None:
        layer = overlay.layer()
        planes.update({c: layer[..., i] for i, c in enumerate(OVERLAY_CHANNELS)})
    channels = {c: np.ascontiguousarray(p, dtype=np.float32) for c, p in planes.items()}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic_write(path) as f, OpenEXR.File(header, channels) as exr:
        exr.write(f)


def display_image(rgb, alpha=None, exposure=0.0, overlay: Overlay | None = None) -> Image.Image:
    """The 8-bit image a PNG holds: sRGB, ``exposure`` applied; RGBA of straight color
    where there is an ``alpha``; ``overlay`` drawn over it."""
    if alpha is None:
        pixels = to_srgb8(rgb, exposure)
    else:  # PNG stores straight (not premultiplied) colour; alpha itself is linear, not sRGB.
        color = to_srgb8(unpremultiply(rgb, alpha), exposure)
        a8 = np.round(np.clip(alpha, 0.0, 1.0) * 255).astype(np.uint8)
        pixels = np.dstack([color, a8])
    if overlay is not None:
        pixels = overlay.over(pixels)
    return Image.fromarray(pixels)


def subject_brightness(encoded, background=(1.0, 1.0, 1.0),
                       margin: float = 0.02) -> tuple[float, float]:
    """``(luminance, fill)`` of a picture's subject on a plain ``background``: the mean Rec.
    709 luminance of the sRGB-encoded values ``encoded`` ``(H, W, 3)`` in [0, 1] over the
    pixels farther than ``margin`` from the background in some channel, and the share of
    the image those pixels are -- how brightly the subject's colors read, and how much of
    the frame it fills, the same way for any renderer's PNG (benchmarks/bench_science.py)."""
    encoded = np.asarray(encoded, np.float64)
    subject = np.abs(encoded - np.asarray(background)).max(axis=-1) > margin
    if not subject.any():
        return 0.0, 0.0
    return float((encoded[subject] @ LUMINANCE).mean()), float(subject.mean())


def _save_png(path, rgb, alpha, exposure, overlay):
    info = PngInfo()
    info.add_text("Software", "holorender")
    with atomic_write(path) as f:
        display_image(rgb, alpha, exposure, overlay).save(f, format="PNG", pnginfo=info)
