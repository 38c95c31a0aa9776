"""Overlays: what is drawn over a rendered image -- a color legend, a text label of the
frame's values, a coordinate tripod and a scale bar (OVITO's viewport layers *Color legend*,
*Text label*, *Coordinate tripod* and its Python scale bars; ChimeraX's ``key`` and
``2dlabels``), set by :class:`~holorender.core.config.OverlayOptions`.

Each overlay is a small RGBA tile drawn by matplotlib's Agg renderer in its own DejaVu Sans
(FreeType lays the text out and anti-aliases it), the ink ringed by a halo of the other
shade so that it reads over light and dark pixels alike; ``overlay_color = auto`` takes dark
ink where the pixels under the tile are light, light ink where they are dark. Tiles go in a
corner (or the middle of the top or bottom edge) at ``overlay_margin`` from the edges; those
of one corner stack away from it in the order legend, label, tripod, scale bar. Sizes are
shares of the image height:

- **legend** (``legend_size``: the bar's length): where the atoms are colored by a property,
  the colormap as a bar, its ends the range the spheres were colored over (a film's range is
  the whole film's), ticks at round values and the property's name; else a key of the
  elements, types or chains present, each in its atoms' color (a
  :class:`~holorender.core.colors.ColorKey`, made by the atoms' own coloring). The bar's
  pixels are the colormap's sRGB colors, the spheres' albedo as a PNG encodes it;
- **label** (``label_size``: the text's height): a Python format string over the frame's
  values (:class:`FrameInfo`; :func:`label_text`);
- **tripod** (``tripod_size``: an arrow's full length): arrows along the data's x (red), y
  (green) and z (blue) as this camera sees them, shortened as they turn towards the
  viewer, the nearer drawn over the farther; its origin keeps its place from frame to frame;
- **scale bar** (``scale_bar_size``: the text's height): a round length (1, 2 or 5 x 10^k,
  about a fifth of the view's width, or ``scale_bar_length``) of an orthographic view, its
  pixels exactly that length at the view's scale, and its unit (Å for atoms).

An :class:`Overlay` is the tiles of one image. A PNG gets them composited over its 8-bit sRGB
pixels inside the tiles only, every other pixel byte for byte the render's; an EXR keeps its
beauty image as rendered and stores the overlay as a layer of its own, ``overlay.R G B A``,
linear and premultiplied as compositors take layers (:func:`Overlay.layer`).
:class:`Overlays` draws them for one scene frame after frame, keeping the tiles that do not
change (a film's legend, a still camera's tripod). The same inputs give the same pixels.
"""

from __future__ import annotations

import functools
import math
import os
import string
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..core.colors import ColorKey, linear_to_srgb, srgb_to_linear
from ..core.config import OverlayOptions
from ..errors import InputError

MIN_FONT = 5.0          # pixels: text is never drawn smaller
DARK = (0.07, 0.07, 0.07)    # sRGB inks, and each one's halo
LIGHT = (0.97, 0.97, 0.97)
LIGHT_BACKGROUND = 0.18      # mean linear luminance under a tile above which the ink is dark
AXIS_COLORS = ("#d62728", "#2ca02c", "#1f77b4")  # x, y, z: red, green, blue (matplotlib's)
ORDER = ("legend", "label", "tripod", "scale_bar")  # the stacking order within a corner
KEEP = 32                    # tiles kept for the next frames
# what a scale bar says for the units a LAMMPS dump names (``ITEM: UNITS``)
LAMMPS_UNITS = {"lj": "σ", "real": "Å", "metal": "Å", "si": "m", "cgs": "cm",
                "electron": "a₀", "micro": "µm", "nano": "nm"}
ATOM_UNIT = "Å"


# --------------------------------------------------------------------------- what is drawn
@dataclass(frozen=True)
class FrameInfo:
    """What a source tells its overlays: ``values``, the names a label may use (``frame``,
    ``frames``, ``timestep``, ``time``, ``atoms``, ``spheres``, ``name`` and the frame's own
    attributes), the :class:`~holorender.core.colors.ColorKey` of its colors (None: none is
    known, as for a sphere file's), the ``unit`` of its lengths (None: not known) and
    ``source``, for messages."""
    values: dict = field(default_factory=dict)
    key: ColorKey | None = None
    unit: str | None = None
    source: str = ""


def frame_info(atoms, index: int, count: int, key: ColorKey | None, spheres: int,
               name: str) -> FrameInfo:
    """The :class:`FrameInfo` of frame ``index`` of ``count`` of a source of atoms (an
    :class:`~holorender.sources.atoms.frames.Atoms`), colored as ``key`` says, drawn as
    ``spheres`` spheres, of the scene ``name``. Its attributes (a simulation's ``time``,
    ASE's ``info``) come first, holorender's own names over them. Its ``unit``: the one a
    LAMMPS dump names (``ITEM: UNITS``), else Å where the atoms have elements, else none."""
    values = {key_: value for key_, value in atoms.attributes.items()
              if isinstance(key_, str)}
    values.update(name=name, spheres=spheres, frame=index, frames=count, atoms=len(atoms))
    if atoms.timestep is not None:
        values["timestep"] = atoms.timestep
    units = atoms.attributes.get("units")
    # Å for molecules and crystals (their files' unit); a simulation of types alone is in
    # units of its own unless the file says (a LAMMPS dump's ITEM: UNITS)
    unit = LAMMPS_UNITS.get(units) or (ATOM_UNIT if atoms.elements is not None else None)
    return FrameInfo(values, key, unit, atoms.source)


def label_text(template: str, info: FrameInfo) -> str:
    """``template`` (Python's format syntax, fields by name: ``t = {time:.1f} ps``) filled
    with ``info``'s values. :class:`InputError` for a name the source lacks or a spec its
    value does not take, listing the names it has."""
    have = ", ".join(sorted(info.values))
    where = f"{info.source}: " if info.source else ""
    out = []
    for literal, name, spec, conversion in string.Formatter().parse(template):
        out.append(literal)
        if name is None:
            continue
        if name not in info.values:
            raise InputError(f"{where}label: no value {name!r} in {{{name}}} (the source "
                             f"has: {have})")
        value = info.values[name]
        if conversion:
            value = {"r": repr, "s": str, "a": ascii}[conversion](value)
        try:
            out.append(format(value, spec))
        except (ValueError, TypeError) as exc:
            raise InputError(f"{where}label: {{{name}:{spec}}}: {exc} ({name} is "
                             f"{value!r}; the source has: {have})") from None
    return "".join(out)


def nice_length(length: float) -> float:
    """The largest of 1, 2 and 5 times a power of ten that is at most ``length`` (> 0)."""
    power = 10.0 ** math.floor(math.log10(length))
    return next(m * power for m in (5, 2, 1) if m * power <= length * (1 + 1e-9))


def tick_values(span: tuple[float, float]) -> np.ndarray:
    """A colormap bar's ticks: round values inside ``span`` (1, 2 or 5 times a power of
    ten apart, by matplotlib's locator), its ends where fewer than two fall inside."""
    from matplotlib.ticker import MaxNLocator

    lo, hi = span
    ticks = MaxNLocator(5, steps=[1, 2, 5, 10]).tick_values(lo, hi)
    slack = 1e-9 * (hi - lo)
    ticks = ticks[(ticks >= lo - slack) & (ticks <= hi + slack)]
    return ticks if len(ticks) >= 2 else np.array([lo, hi])


def tick_labels(ticks: np.ndarray) -> list[str]:
    """The ticks as text, with as many decimals as their step needs."""
    step = float(np.min(np.diff(ticks))) if len(ticks) > 1 else 1.0
    biggest = float(np.max(np.abs(ticks)))
    if biggest >= 1e6 or 0 < biggest < 1e-3:
        return [f"{t + 0.0:.3g}" for t in ticks]
    digits = max(0, -math.floor(math.log10(step) + 1e-9)) if step > 0 else 0
    return [f"{(t if t != 0 else 0.0):.{digits}f}" for t in ticks]


# --------------------------------------------------------------------------- the tiles
@dataclass(frozen=True)
class Ink:
    """The color of an overlay's text and lines, and of the halo around them (sRGB)."""
    color: tuple
    halo: tuple


def ink_of(color) -> Ink:
    """The :class:`Ink` of ``overlay_color`` ``color`` (linear RGB, as every color
    holorender is given), its halo the shade that stands out from it."""
    srgb = tuple(float(c) for c in linear_to_srgb(np.asarray(color)))
    light = 0.2126 * color[0] + 0.7152 * color[1] + 0.0722 * color[2] > LIGHT_BACKGROUND
    return Ink(srgb, DARK if light else LIGHT)


@functools.cache
def _font(size: float):
    """DejaVu Sans, the file matplotlib ships (never a system font of that name: the same
    glyphs everywhere), at ``size`` pixels."""
    import matplotlib
    from matplotlib.font_manager import FontProperties

    return FontProperties(fname=os.path.join(matplotlib.get_data_path(), "fonts", "ttf",
                                             "DejaVuSans.ttf"), size=size)


@functools.cache
def _metrics(text: str, size: float) -> tuple[float, float, float]:
    """``(width, height, descent)`` in pixels of one line of ``text`` at ``size``, as its
    outlines lie (a halo draws the text as paths, unhinted: a little wider than Agg's
    hinted glyphs measure)."""
    from matplotlib.textpath import TextToPath

    return TextToPath().get_text_width_height_descent(text, _font(size), ismath=False)


def _line_box(size: float) -> tuple[float, float]:
    """``(ascent, descent)`` of a line of any text at ``size``: its height does not change
    with the letters (a film's label keeps its place)."""
    _, height, descent = _metrics("ÅÉgjpqy|", size)
    return height - descent, descent


class _Canvas:
    """A transparent ``width`` x ``height`` matplotlib figure drawn on in pixels, ``y`` down
    from the top (as the image's rows), one point a pixel."""

    # (the rc values that change how Agg draws; a user's matplotlibrc must not)
    RC = {"text.antialiased": True, "text.hinting": "force_autohint",
          "lines.antialiased": True, "patch.antialiased": True, "path.simplify": True,
          "path.snap": True, "path.effects": [], "path.sketch": None, "agg.path.chunksize": 0}

    def __init__(self, width: int, height: int, ink: Ink, halo: float):
        from matplotlib import patheffects
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.transforms import Affine2D

        self.width, self.height, self.ink = width, height, ink
        self.figure = Figure(figsize=(width / 72, height / 72), dpi=72)
        self.figure.patch.set_alpha(0)
        self.canvas = FigureCanvasAgg(self.figure)
        self.transform = Affine2D().scale(1, -1).translate(0, height)  # y down
        self.halo = [patheffects.withStroke(linewidth=2 * halo, foreground=ink.halo)]

    def text(self, x, y, text, size, color=None, ha="left"):
        """``text`` with its baseline's ``ha`` end at ``(x, y)``."""
        self.figure.text(x, y, text, fontproperties=_font(size), color=color or self.ink.color,
                         transform=self.transform, ha=ha, va="baseline", parse_math=False,
                         path_effects=self.halo)

    def add(self, artist):
        artist.set_transform(self.transform)
        artist.set_path_effects(self.halo + [_normal()])
        self.figure.add_artist(artist)

    def pixels(self) -> np.ndarray:
        """uint8 ``(height, width, 4)``: straight (not premultiplied) sRGB and alpha."""
        import matplotlib

        with matplotlib.rc_context(self.RC):
            self.canvas.draw()
        return np.array(self.canvas.buffer_rgba())


def _normal():
    from matplotlib import patheffects

    return patheffects.Normal()


def _halo_width(size: float) -> float:
    return max(1.0, 0.1 * size)


def _pad(size: float) -> int:
    """The pixels around a tile's text: its halo, and room for glyphs that reach past
    their advance (a j's hook, an f's arm)."""
    return math.ceil(_halo_width(size) + 0.08 * size) + 1


def label_tile(text: str, size: float, align: str, ink: Ink) -> np.ndarray:
    """A text label, ``size`` pixels high, lines aligned ``left``, ``center`` or ``right``."""
    lines = text.split("\n")
    ascent, descent = _line_box(size)
    halo = _halo_width(size)
    pad = _pad(size)
    step = (ascent + descent) * 1.15
    widths = [_metrics(line, size)[0] if line else 0.0 for line in lines]
    width = math.ceil(max(widths)) + 2 * pad
    height = math.ceil(ascent + descent + step * (len(lines) - 1)) + 2 * pad
    canvas = _Canvas(width, height, ink, halo)
    x = {"left": pad, "center": width / 2, "right": width - pad}[align]
    for k, line in enumerate(lines):
        if line:
            canvas.text(x, pad + ascent + k * step, line, size, ha=align)
    return canvas.pixels()


@dataclass(frozen=True)
class LegendLayout:
    """Where a colormap legend's parts lie in its tile (pixels, rows from the top):
    ``bar`` ``(x0, y0, x1, y1)`` (the pixels ``[y0, y1) x [x0, x1)``), and ``ticks``
    ``((value, y), ...)``, the rows the tick marks are centred on."""
    bar: tuple[int, int, int, int]
    ticks: tuple[tuple[float, float], ...]


def legend_tile(key: ColorKey, length: float, ink: Ink,
                height_limit: float | None = None) -> tuple[np.ndarray, LegendLayout | None]:
    """The legend of ``key``: its colormap as a bar ``length`` pixels long, then its named
    colors one a row; the text a tenth of ``length`` high (smaller where the rows would
    pass ``height_limit`` pixels). Returns the tile and, where there is a bar, its
    :class:`LegendLayout`."""
    from matplotlib.patches import Circle

    rows = len(key.entries) + (key.more > 0)
    size = max(MIN_FONT, 0.1 * length)
    if height_limit is not None and rows:
        budget = height_limit - (length + 2 * size if key.colormap else 0)
        size = max(MIN_FONT, min(size, budget / (1.45 * (rows + 1.5))))
    halo = _halo_width(size)
    pad = _pad(size)
    ascent, descent = _line_box(size)
    line = ascent + descent
    row = 1.45 * size
    bar_width = max(3, round(0.1 * length)) if key.colormap else 0
    bar_length = round(length) if key.colormap else 0
    tick = 0.35 * bar_width
    ticks = tick_values(key.span) if key.colormap else np.zeros(0)
    labels = tick_labels(ticks) if key.colormap else []
    names = [name for name, _ in key.entries] + ([f"+ {key.more} more"] if key.more else [])
    width = max([_metrics(key.by, size)[0]]
                + [bar_width + tick + 0.3 * size + _metrics(t, size)[0] for t in labels]
                + [row + _metrics(n, size)[0] for n in names])
    top = pad + line + 0.4 * size                      # below the title
    bar_top = round(top + line / 2) if key.colormap else top
    rows_top = bar_top + bar_length + (line / 2 + 0.4 * size if key.colormap else 0)
    width = math.ceil(width) + 2 * pad
    height = math.ceil(rows_top + row * rows) + pad
    canvas = _Canvas(width, height, ink, halo)
    canvas.text(pad, pad + ascent, key.by, size)
    layout = None
    if key.colormap:
        x0, y0 = pad, bar_top
        x1, y1 = x0 + bar_width, y0 + bar_length
        lo, hi = key.span
        places = []
        for value, text in zip(ticks, labels):
            y = y0 + (hi - value) / (hi - lo) * bar_length
            places.append((float(value), y - 0.5))
            canvas.add(_line(x1, y, x1 + tick, y, max(1.0, 0.08 * size), ink.color))
            canvas.text(x1 + tick + 0.3 * size, y + (ascent - descent) / 2, text, size)
        layout = LegendLayout((x0, y0, x1, y1), tuple(places))
    for k, (name, rgb) in enumerate(key.entries):
        y = rows_top + (k + 0.5) * row
        color = tuple(float(c) for c in linear_to_srgb(np.clip(rgb, 0, 1)))
        canvas.add(Circle((pad + 0.45 * size, y), 0.42 * size, facecolor=color,
                          edgecolor=ink.color, linewidth=max(0.6, 0.06 * size)))
        canvas.text(pad + row, y + (ascent - descent) / 2, name, size)
    if key.more:
        canvas.text(pad + row, rows_top + (len(key.entries) + 0.5) * row
                    + (ascent - descent) / 2, names[-1], size)
    pixels = canvas.pixels()
    if layout is not None:  # the bar's colors exactly: one value a row, high at the top
        import matplotlib

        x0, y0, x1, y1 = layout.bar
        unit = 1 - (np.arange(y1 - y0) + 0.5) / (y1 - y0)
        colors = np.asarray(matplotlib.colormaps[key.colormap](unit))[:, :3]
        _frame(pixels, layout.bar, ink)
        pixels[y0:y1, x0:x1, :3] = np.round(colors * 255).astype(np.uint8)[:, None]
        pixels[y0:y1, x0:x1, 3] = 255
    return pixels, layout


def _legend(key: ColorKey, length: float, limit: float, ink: Ink) -> np.ndarray:
    return legend_tile(key, length, ink, limit)[0]


def _line(x0, y0, x1, y1, width, color):
    from matplotlib.lines import Line2D

    return Line2D([x0, x1], [y0, y1], linewidth=width, color=color, solid_capstyle="butt")


def tripod_tile(axes: np.ndarray, length: float, ink: Ink) -> np.ndarray:
    """A coordinate tripod: for each row of ``axes`` (``(3, 3)``, see
    :meth:`~holorender.renderer.camera.CameraView.axes`) an arrow from the tile's centre,
    ``length`` pixels where the axis lies in the image plane, named x, y, z at its tip."""
    from matplotlib.patches import FancyArrow

    size = max(MIN_FONT, 0.3 * length)
    halo = _halo_width(size)
    width = max(1.5, 0.06 * length)
    reach = length + 1.2 * size + 2 * halo
    side = 2 * math.ceil(reach) + 2
    canvas = _Canvas(side, side, ink, halo)
    centre = side / 2
    ascent, descent = _line_box(size)
    for i in np.argsort(axes[:, 2], kind="stable"):  # the farthest first
        dx, dy = axes[i, 0] * length, -axes[i, 1] * length  # (rows grow downwards)
        shown = math.hypot(dx, dy)
        head = min(3.5 * width, 0.6 * shown)
        if shown > 0.5:
            canvas.add(FancyArrow(centre, centre, dx, dy, width=width, head_width=3 * width,
                                  head_length=head, length_includes_head=True,
                                  color=AXIS_COLORS[i], linewidth=0))
        direction = np.array([dx, dy]) / shown if shown > 0.15 * length else \
            np.array([0.7, -0.7])  # along the view: beside the origin
        tip = np.array([centre + dx, centre + dy]) + direction * 0.75 * size
        canvas.text(tip[0], tip[1] + (ascent - descent) / 2, "xyz"[i], size,
                    color=AXIS_COLORS[i], ha="center")
    return canvas.pixels()


def scale_bar_tile(length_px: float, text: str, size: float, ink: Ink) -> np.ndarray:
    """A scale bar ``round(length_px)`` pixels long under ``text`` (``size`` pixels high),
    its pixels drawn as they are (:func:`_frame`)."""
    halo = _halo_width(size)
    pad = _pad(size)
    ascent, descent = _line_box(size)
    bar = max(1, round(length_px))
    thick = max(2, round(0.25 * size))
    text_width = _metrics(text, size)[0]
    width = max(bar + 2, math.ceil(text_width)) + 2 * pad
    height = math.ceil(ascent + descent + 0.3 * size) + thick + 2 + 2 * pad
    canvas = _Canvas(width, height, ink, halo)
    canvas.text(width / 2, pad + ascent, text, size, ha="center")
    pixels = canvas.pixels()
    x0 = (width - bar) // 2
    y0 = height - pad - thick - 1
    _frame(pixels, (x0, y0, x0 + bar, y0 + thick), ink, 0)
    return pixels


def _frame(pixels: np.ndarray, rectangle: tuple, ink: Ink, border: int = 1) -> None:
    """Fill the pixels ``[y0, y1) x [x0, x1)`` of ``rectangle`` ``(x0, y0, x1, y1)`` with
    the ink, ``border`` of them more around it, and a pixel of halo around that (where
    nothing is drawn yet: a tick mark stays): lines drawn as they are (no smoothing),
    their ends exact."""
    x0, y0, x1, y1 = (v + d for v, d in zip(rectangle, (-border, -border, border, border)))
    around = pixels[y0 - 1:y1 + 1, x0 - 1:x1 + 1]
    around[around[..., 3] < 128] = [*_bytes(ink.halo), 255]
    pixels[y0:y1, x0:x1] = [*_bytes(ink.color), 255]


def _bytes(srgb) -> list[int]:
    return [int(round(c * 255)) for c in srgb]


# --------------------------------------------------------------------------- an image's
@dataclass(frozen=True, eq=False)
class Overlay:
    """The overlays of one ``width`` x ``height`` image: ``tiles``, each ``(kind, x, y,
    pixels)``, its top left corner at column ``x``, row ``y`` (a tile may reach past the
    image's edges: what lies outside is not drawn), ``pixels`` uint8 ``(h, w, 4)`` straight
    sRGB and alpha."""
    width: int
    height: int
    tiles: tuple = ()

    def _clipped(self):
        """``(kind, rows, columns, pixels)``: each tile's part inside the image, and where."""
        for kind, x, y, pixels in self.tiles:
            h, w = pixels.shape[:2]
            top, left = max(0, -y), max(0, -x)
            bottom, right = min(h, self.height - y), min(w, self.width - x)
            if bottom > top and right > left:
                yield (kind, slice(y + top, y + bottom), slice(x + left, x + right),
                       pixels[top:bottom, left:right])

    def over(self, image: np.ndarray) -> np.ndarray:
        """``image`` (uint8 ``(H, W, 3)`` sRGB, or ``(H, W, 4)`` with straight alpha) with
        the tiles composited over it, a copy; outside them every byte is as it was."""
        out = np.array(image, dtype=np.uint8)
        for _, rows, columns, pixels in self._clipped():
            region = out[rows, columns].astype(np.int64)
            a = pixels[..., 3:].astype(np.int64)
            color = pixels[..., :3].astype(np.int64)
            if out.shape[2] == 3:
                region = (color * a + region * (255 - a) + 127) // 255
            else:  # straight alpha both: "over", then divided by the new alpha, rounded
                under = region[..., 3:]
                alpha = a * 255 + under * (255 - a)  # (times 255)
                mixed = color * a * 255 + region[..., :3] * under * (255 - a)
                color = (2 * mixed + alpha) // (2 * np.maximum(alpha, 1))
                region = np.where(a > 0, np.concatenate([color, (alpha + 127) // 255], -1),
                                  region)
            out[rows, columns] = region.astype(np.uint8)
        return out

    def layer(self) -> np.ndarray:
        """float32 ``(H, W, 4)``: the tiles as an EXR layer holds them, linear RGB
        premultiplied by alpha (as compositors take layers), 0 where nothing is drawn."""
        layer = np.zeros((self.height, self.width, 4), np.float32)
        for _, rows, columns, pixels in self._clipped():
            a = pixels[..., 3:].astype(np.float64) / 255
            tile = np.concatenate([srgb_to_linear(pixels[..., :3] / 255) * a, a], axis=-1)
            layer[rows, columns] = tile + layer[rows, columns] * (1 - a)
        return layer

    @classmethod
    def of_layer(cls, layer: np.ndarray) -> "Overlay":
        """The overlay an EXR's layer holds (see :meth:`layer`), as one tile."""
        layer = np.asarray(layer, np.float32)
        height, width = layer.shape[:2]
        drawn = layer[..., 3] > 0
        if not drawn.any():
            return cls(width, height)
        rows, columns = np.flatnonzero(drawn.any(1)), np.flatnonzero(drawn.any(0))
        part = layer[rows[0]:rows[-1] + 1, columns[0]:columns[-1] + 1]
        a = part[..., 3:]
        straight = np.where(a > 0, part[..., :3] / np.maximum(a, 1e-12), 0)
        pixels = np.concatenate([np.round(linear_to_srgb(np.clip(straight, 0, 1)) * 255),
                                 np.round(np.clip(a, 0, 1) * 255)], axis=-1).astype(np.uint8)
        return cls(width, height, (("layer", int(columns[0]), int(rows[0]), pixels),))


# --------------------------------------------------------------------------- a scene's
@dataclass(frozen=True)
class _Item:
    """One overlay to draw: its ``kind``, ``corner``, tile size ``(w, h)``, what it shows
    (``content``, hashable: with the ink, the tile's cache key) and ``paint(ink)``."""
    kind: str
    corner: str
    size: tuple[int, int]
    content: tuple
    paint: Callable[[Ink], np.ndarray]


class Overlays:
    """The overlays ``options`` asks for, drawn over the images of one scene (a still, a
    turntable's or a film's frames) rendered under ``settings``; ``info``: the source's
    :class:`FrameInfo` (a film's frames give their own to :meth:`draw`). Tiles are kept
    from frame to frame while what they show is the same, and the automatic ink, once
    chosen at the first frame drawn, holds for the film (a film or turntable draws its
    frame 0 first, whichever frame it is asked for: :attr:`inked`). :class:`InputError`
    (:meth:`check`) for overlays the source or camera cannot have."""

    def __init__(self, options: OverlayOptions, settings, info: FrameInfo | None = None):
        options.check_camera(settings)
        self.options, self.info = options, info
        self._tiles: dict = {}
        self._inks: dict = {}
        if info is not None:
            self.check(info)

    @property
    def inked(self) -> bool:
        """Whether the inks are known: given (``overlay_color``), or chosen at a frame."""
        return self._fixed_ink() is not None or bool(self._inks)

    def check(self, info: FrameInfo) -> None:
        """:class:`InputError` for a label ``info`` cannot fill, or a legend of a source
        whose colors have no key."""
        options = self.options
        if options.label:
            label_text(options.label, info)
        if options.legend and info.key is None:
            where = f"{info.source}: " if info.source else ""
            raise InputError(f"{where}legend: these spheres' colors have no key (a legend "
                             "shows what the colors of atoms mean: by element, type, chain "
                             "or a property)")

    def draw(self, result, info: FrameInfo | None = None) -> Overlay | None:
        """The overlay of a render ``result`` (a
        :class:`~holorender.renderer.passes.RenderResult`: its image, exposure and camera
        view), with ``info`` (default: this scene's); None where nothing is asked for."""
        options = self.options
        if not options.drawn:
            return None
        info = info or self.info or FrameInfo()
        height, width = result.rgb.shape[:2]
        items = self._items(info, result.view, width, height)
        placed = _place(items, width, height, options.overlay_margin * height)
        tiles = []
        for item, (x, y) in placed:
            ink = self._ink(item, result, x, y)
            cache = (item.kind, item.content, ink)
            pixels = self._tiles.pop(cache, None)
            if pixels is None:
                pixels = item.paint(ink)
            self._tiles[cache] = pixels  # the newest last
            while len(self._tiles) > KEEP:
                self._tiles.pop(next(iter(self._tiles)))
            tiles.append((item.kind, x, y, pixels))
        return Overlay(width, height, tuple(tiles))

    def _items(self, info: FrameInfo, view, width: int, height: int) -> list[_Item]:
        options = self.options
        items = []
        if options.legend:
            if info.key is None:
                self.check(info)  # (says why)
            key, length = info.key, options.legend_size * height
            limit = height * (1 - 2 * options.overlay_margin)
            items.append(self._measured("legend", options.legend_corner, (key, length, limit),
                                        functools.partial(_legend, key, length, limit)))
        if options.label:
            text = label_text(options.label, info)
            size = max(MIN_FONT, options.label_size * height)
            align = _align(options.label_corner)
            items.append(self._measured("label", options.label_corner, (text, size, align),
                                        functools.partial(label_tile, text, size, align)))
        if options.tripod:
            axes = np.round(view.axes(), 4)  # (a still camera: the same tile each frame)
            length = options.tripod_size * height
            items.append(self._measured("tripod", options.tripod_corner,
                                        (axes.tobytes(), length),
                                        functools.partial(tripod_tile, axes, length)))
        if options.scale_bar:
            if view is None or view.view_height is None:
                raise InputError("scale_bar: a scale bar needs an orthographic camera "
                                 "(--projection orthographic)")
            per_unit = height / view.view_height
            length = options.scale_bar_length or nice_length(0.2 * width / per_unit)
            if length * per_unit > width:  # (its tile would be wider still)
                raise InputError(f"scale_bar_length: {length:g} is longer than the view is "
                                 f"wide ({width / per_unit:.4g} across)")
            unit = options.scale_bar_unit if options.scale_bar_unit is not None \
                else (info.unit or "")
            text = f"{length:g} {unit}".strip()
            size = max(MIN_FONT, options.scale_bar_size * height)
            pixels = length * per_unit
            items.append(self._measured("scale_bar", options.scale_bar_corner,
                                        (pixels, text, size),
                                        functools.partial(scale_bar_tile, pixels, text, size)))
        return items

    def _measured(self, kind: str, corner: str, content: tuple, paint) -> _Item:
        """An :class:`_Item` whose size is its tile's, drawn and kept (a tile's size does
        not depend on its ink: it is drawn in the ink the kind took before, else dark)."""
        ink = self._fixed_ink() or self._inks.get(kind, _ink(DARK))
        probe = (kind, content, ink)
        if probe not in self._tiles:
            self._tiles[probe] = paint(ink)
        h, w = self._tiles[probe].shape[:2]
        return _Item(kind, corner, (w, h), content, paint)

    def _fixed_ink(self) -> Ink | None:
        color = self.options.overlay_color
        return None if color == "auto" else ink_of(color)

    def _ink(self, item: _Item, result, x: int, y: int) -> Ink:
        """The ink of ``item`` at ``(x, y)``: ``overlay_color``'s, or (auto) dark over light
        pixels and light over dark ones, chosen at the first frame."""
        fixed = self._fixed_ink()
        if fixed is not None:
            return fixed
        if item.kind not in self._inks:
            self._inks[item.kind] = _ink(DARK if _light_under(result, x, y, *item.size)
                                         else LIGHT)
        return self._inks[item.kind]


def overlaid(result, overlays: Overlays | None, info: FrameInfo | None = None):
    """``result`` (a :class:`~holorender.renderer.passes.RenderResult`) with ``overlays``
    drawn over it (its ``overlay``; ``info``: see :meth:`Overlays.draw`), or as it is where
    there are none."""
    if overlays is not None:
        result.overlay = overlays.draw(result, info)
    return result


def _ink(color: tuple) -> Ink:
    return Ink(color, LIGHT if color == DARK else DARK)


def _light_under(result, x: int, y: int, w: int, h: int) -> bool:
    """Whether the pixels of ``result`` under a tile are light: their mean luminance (the
    exposure applied) above :data:`LIGHT_BACKGROUND`; a transparent background counts as
    light (a page)."""
    height, width = result.rgb.shape[:2]
    rows = slice(max(0, y), min(height, y + h))
    columns = slice(max(0, x), min(width, x + w))
    rgb = np.asarray(result.rgb[rows, columns], np.float64)
    if rgb.size == 0:
        return True
    luminance = rgb.reshape(-1, 3) @ np.array([0.2126, 0.7152, 0.0722]) \
        * 2.0 ** result.exposure
    if result.alpha is not None:  # what shows through is the page: light
        a = np.asarray(result.alpha[rows, columns], np.float64).ravel()
        luminance = luminance + (1 - a)
    return float(luminance.mean()) > LIGHT_BACKGROUND


def _align(corner: str) -> str:
    return "left" if corner.endswith("left") else "right" if corner.endswith("right") \
        else "center"


def _place(items: list[_Item], width: int, height: int, margin: float):
    """``[(item, (x, y))]``: each item at its corner, ``margin`` pixels from the edges,
    those of one corner stacked away from it in :data:`ORDER`, half a margin apart."""
    margin = round(margin)
    gap = max(1, round(margin / 2))
    used: dict[str, int] = {}
    out = []
    for item in sorted(items, key=lambda i: ORDER.index(i.kind)):
        w, h = item.size
        corner = item.corner
        along = used.get(corner, margin)
        x = {"left": margin, "right": width - margin - w}.get(_align(corner),
                                                               (width - w) // 2)
        y = along if corner.startswith("top") else height - along - h
        used[corner] = along + h + gap
        out.append((item, (x, y)))
    return out
