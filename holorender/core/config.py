"""Settings: every option of holorender with its default, its check and its help, in one place.

There are five groups of options, each a frozen dataclass whose fields are made by
:func:`setting`: :class:`RenderSettings` and :class:`OverlayOptions` (here),
:class:`~holorender.sources.objects.SpherizeOptions`,
:class:`~holorender.sources.pointcloud.CloudOptions` and
:class:`~holorender.sources.atoms.style.AtomOptions`.
A field carries its default, a check (which also turns accepted spellings into one value:
``"1,2,3"`` into ``(1.0, 2.0, 3.0)``) and its help text; the command line builds its flags
and their help from these, so a default is written once.

Values come in layers -- the defaults, a scene file (TOML), overrides -- each checked on its
own so that an error names where the value came from: ``scenes/x.toml: spp: must be a whole
number >= 1, got 0``, ``--spp: ...`` for a flag, ``spp: ...`` in Python::

    settings = RenderSettings(width=800, material="plastic")
    settings = settings.replace(spp=256)             # a checked copy

A scene file is TOML; ``source`` names the sphere file (relative to the TOML file's folder),
every other top-level key is a :class:`RenderSettings` field, and the tables ``[spherize]``,
``[cloud]``, ``[atoms]``, ``[overlays]`` and ``[golden]`` hold the options of their tools
(:func:`read_scene_file`)::

    source = "palm.scf"
    width = 800
    material = "plastic"
    lighting = "sunsky"

The looks (:data:`LOOKS`) and the preview (:func:`preview_layer`) are data here too.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
import string
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, ClassVar, Mapping

from ..errors import InputError

MATERIALS = ("matte", "plastic", "metal", "glass", "paper")
LIGHTINGS = ("studio", "sun", "sunsky", "headlight", "none")
BACKENDS = ("fast", "reference")
UP_AXES = ("y", "z")
SAMPLERS = ("multijitter", "sobol", "stratified", "independent", "ldsampler")
PROJECTIONS = ("perspective", "orthographic")
FRAMINGS = ("sphere", "box")
# the standard views (OVITO's Top, Front, Left ... viewports), in the data's up axis; iso
# from the (1, 1, 1) diagonal (see holorender.renderer.camera.standard_direction)
STANDARD_VIEWS = ("top", "bottom", "front", "back", "left", "right", "iso")
# The clamp on indirect light: above every preset's brightest area light (the studio key,
# radiance 10; skies and emitting spheres are 1 or less), so it holds only what finds the
# sunsky sun's disc (radiance ~2e4) after a bounce -- the sun's caustics through glass and
# off metal, the fireflies. Measured at 200x150, 64 spp: the catalogue's scenes unchanged
# against clamp 0 but for 0.13 % of atoms.toml's pixels (by 0.008 at most) and one of
# palm.toml's (by 0.08); atoms.toml under sunsky: brightest pixel 35.6 -> 0.18.
CLAMP_DEFAULT = 10.0


# --------------------------------------------------------------------------- checks
class Invalid(ValueError):
    """A value a check refuses; the message says why (``must be ..., got ...``)."""


class Check:
    """A check of one option's values: ``check(value)`` returns the value in its one
    spelling or raises :class:`Invalid`; ``check.parse(text)`` does the same for a flag's
    text. ``what`` says what is accepted (``a whole number >= 1``)."""

    what = "a value"

    def __call__(self, value):
        return value

    def parse(self, text: str):
        return self(text)

    def refuse(self, value):
        shown = f"{value:g}" if isinstance(value, float) else repr(value)
        raise Invalid(f"must be {self.what}, got {shown}")


class Whole(Check):
    def __init__(self, lo: int | None = None, hi: int | None = None, what: str | None = None):
        self.lo, self.hi = lo, hi
        self.what = what or ("a whole number" + (f" >= {lo}" if lo is not None else ""))

    def __call__(self, value):
        whole = isinstance(value, numbers.Integral) and not isinstance(value, bool)
        if not whole or (self.lo is not None and value < self.lo) \
                or (self.hi is not None and value >= self.hi):
            self.refuse(value)
        return int(value)

    def parse(self, text):
        try:
            value = int(text)
        except ValueError:
            self.refuse(text)
        return self(value)


class Number(Check):
    """A finite number; ``positive``: > 0; ``inside``: in the open interval ``(lo, hi)``;
    ``at_least``, ``at_most``: bounds that are allowed; ``nonzero``: not 0."""

    def __init__(self, positive: bool = False, inside: tuple[float, float] | None = None,
                 at_least: float | None = None, at_most: float | None = None,
                 nonzero: bool = False, what: str | None = None):
        self.positive, self.inside, self.nonzero = positive, inside, nonzero
        self.at_least, self.at_most = at_least, at_most
        self.what = what or ("a number > 0" if positive else
                             f"a number >= {at_least:g}" if at_least is not None else
                             f"in ({inside[0]:g}, {inside[1]:g})" if inside else "a finite number")

    def __call__(self, value):
        number = isinstance(value, numbers.Real) and not isinstance(value, bool)
        if not number or not math.isfinite(value) \
                or (self.positive and not value > 0) or (self.nonzero and value == 0) \
                or (self.at_least is not None and not value >= self.at_least) \
                or (self.at_most is not None and not value <= self.at_most) \
                or (self.inside and not self.inside[0] < value < self.inside[1]):
            self.refuse(value)
        return float(value)

    def parse(self, text):
        try:
            value = float(text)
        except ValueError:
            self.refuse(text)
        return self(value)


class Choice(Check):
    def __init__(self, options):
        self.options = tuple(options)
        self.what = "one of " + ", ".join(self.options)

    def __call__(self, value):
        if value not in self.options:
            self.refuse(value)
        return value


class Boolean(Check):
    what = "true or false"

    def __call__(self, value):
        if not isinstance(value, bool):
            self.refuse(value)
        return value


class Text(Check):
    what = "a name"

    def __call__(self, value):
        if not isinstance(value, str) or not value:
            self.refuse(value)
        return value


class Numbers(Check):
    """``count`` finite numbers from a sequence or an ``"x,y,z"`` / ``"x y z"`` string, as a
    tuple of floats; ``test(values)`` adds a condition (``what`` then says it)."""

    def __init__(self, count: int, what: str, test: Callable[[tuple], bool] | None = None):
        self.count, self.what, self.test = count, what, test

    def __call__(self, value):
        words = value.replace(",", " ").split() if isinstance(value, str) else value
        try:
            out = tuple(float(v) for v in words)
        except (TypeError, ValueError):
            out = ()
        if len(out) != self.count or not all(math.isfinite(v) for v in out) \
                or (self.test is not None and not self.test(out)):
            self.refuse(value)
        return out


TRIPLE = Numbers(3, "three finite numbers")
RGB = Numbers(3, "three numbers in [0, 1]", lambda c: all(0 <= v <= 1 for v in c))
DIRECTION = Numbers(3, "three finite numbers (a non-zero direction)", lambda d: any(d))
TERMS = Numbers(3, "three finite numbers >= 0", lambda c: all(v >= 0 for v in c))
FRAME = Numbers(4, "four finite numbers cx, cy, cz, radius with radius > 0", lambda f: f[3] > 0)


class Color(Check):
    """An RGB triple in [0, 1] from ``"r,g,b"``, ``"#rrggbb"`` (its bytes over 255, as
    given) or a list."""

    what = "r,g,b in [0, 1] or #rrggbb"

    def __call__(self, value):
        if isinstance(value, str):
            text = value.strip().lower()
            if text.startswith("#") and len(text) == 7:
                try:
                    return tuple(int(text[i:i + 2], 16) / 255 for i in (1, 3, 5))
                except ValueError:
                    self.refuse(value)
            if "," not in text and " " not in text:
                self.refuse(value)
        try:
            return RGB(value)
        except Invalid:
            self.refuse(value)


class Focus(Check):
    """A distance in front of the camera (> 0), or ``"auto"``."""

    what = "a distance > 0 in front of the camera, or auto"

    def __call__(self, value):
        if value == "auto":
            return value
        number = isinstance(value, numbers.Real) and not isinstance(value, bool)
        if not number or not math.isfinite(value) or not value > 0:
            self.refuse(value)
        return float(value)

    def parse(self, text):
        if text.strip().lower() == "auto":
            return "auto"
        try:
            value = float(text)
        except ValueError:
            self.refuse(text)
        return self(value)


class Background(Color):
    """``"environment"``, ``"transparent"``, or a :class:`Color`."""

    what = "environment, transparent, r,g,b in [0, 1] or #rrggbb"

    def __call__(self, value):
        if isinstance(value, str) and value.strip().lower() in ("environment", "transparent"):
            return value.strip().lower()
        return super().__call__(value)


class Names(Check):
    """Names from ``"H,water"``, a list, or one name or whole number (a TOML ``type = 2``),
    as a tuple of strings."""

    what = "names (H,water), a list of them, or one"

    def __call__(self, value):
        if isinstance(value, str):
            value = value.replace(";", ",").split(",")
        elif isinstance(value, numbers.Integral) and not isinstance(value, bool):
            value = [str(value)]
        if not isinstance(value, (list, tuple)):
            self.refuse(value)
        names = []
        for v in value:
            if isinstance(v, numbers.Integral) and not isinstance(v, bool):
                v = str(v)
            if not isinstance(v, str) or not v.strip():
                self.refuse(value)
            names.append(v.strip())
        return tuple(names)


class Pairs(Check):
    """``KEY=VALUE`` pairs, or a table ``{KEY = VALUE}``, as a tuple of ``(key, value)``
    pairs, each value checked by ``value``; ``keys``: the keys allowed (None: any name).
    In text, pairs are separated by commas, semicolons or spaces, and a value may hold
    commas itself: ``O=1,0,0,N=0.2,0.2,1`` is two pairs. A key given twice is refused."""

    SPLIT = re.compile(r"[,;\s]\s*(?=[^=,;\s]+\s*=)")

    def __init__(self, value: Check, what: str, keys=None):
        self.value, self.what, self.keys = value, what, keys

    def __call__(self, value):
        if isinstance(value, str):
            pairs = [item.split("=", 1) for item in self.SPLIT.split(value.strip()) if item]
        elif isinstance(value, Mapping):
            pairs = list(value.items())
        elif isinstance(value, (tuple, list)):  # as given back, or a TOML list of pairs
            pairs = list(value)
        else:
            self.refuse(value)
        out = []
        for pair in pairs:
            if len(pair) != 2 or not isinstance(pair[0], str) or not pair[0].strip() \
                    or (self.keys is not None and pair[0].strip() not in self.keys):
                self.refuse(value)
            item = pair[1].strip() if isinstance(pair[1], str) else pair[1]
            try:
                out.append((pair[0].strip(), self.value(item)))
            except Invalid:
                self.refuse(value)
        if len({key for key, _ in out}) != len(out):
            self.refuse(value)
        return tuple(out)


class Optional(Check):
    """``None`` (automatic), or what ``inner`` accepts."""

    def __init__(self, inner: Check):
        self.inner = inner
        self.what = inner.what

    def __call__(self, value):
        return None if value is None else self.inner(value)

    def parse(self, text):
        return self.inner.parse(text)


# --------------------------------------------------------------------------- options
@dataclass(frozen=True)
class Spec:
    """What a field of an options class knows of itself (see :func:`setting`)."""
    check: Check
    help: str
    group: str
    key: str | None = None      # its name in files and flags, if not the field's
    flag: bool = True           # the command line has a flag for it
    metavar: str | None = None
    shown: str | None = None    # the default as --help shows it, if not the value


def setting(default, check: Check, help: str, group: str, **spec):
    """A field of an options class: its default, check and help (and :class:`Spec`'s
    ``key``, ``flag``, ``metavar``, ``shown``)."""
    return dataclasses.field(default=default,
                             metadata={"spec": Spec(check, help, group, **spec)})


def plain(key: str) -> str:
    """How a value given in Python is named in an error: by its key."""
    return key


class Options:
    """The base of the option dataclasses: checked on construction, named by key.

    ``KIND`` names the group in errors (``unknown cloud setting 'x'``)."""

    KIND: ClassVar[str] = ""

    def __post_init__(self):
        for key, f in self.fields().items():
            object.__setattr__(self, f.name, _checked(f, key, getattr(self, f.name), plain))

    @classmethod
    def fields(cls) -> dict[str, dataclasses.Field]:
        """``{key: field}`` in order."""
        return {f.metadata["spec"].key or f.name: f for f in dataclasses.fields(cls)}

    @classmethod
    def check(cls, values: Mapping, name: Callable[[str], str] = plain,
              where: str | None = None, ignore_unknown: bool = False) -> dict:
        """``values`` (by key; ``None`` values dropped) checked: ``{key: value}``. A bad
        value is an :class:`InputError` ``{name(key)}: must be ...``; an unknown key one
        ``{where}: unknown setting 'x' (known: ...)``, unless ``ignore_unknown``."""
        known = cls.fields()
        out = {}
        for key, value in values.items():
            if value is None:
                continue
            if key not in known:
                if ignore_unknown:
                    continue
                prefix = f"{where}: " if where else ""
                raise InputError(f"{prefix}unknown {cls.KIND}setting {key!r} "
                                 f"(known: {', '.join(known)})")
            out[key] = _checked(known[key], key, value, name)
        return out

    @classmethod
    def from_layers(cls, *layers: Mapping):
        """Defaults, then each layer of checked ``{key: value}`` in order."""
        known = cls.fields()
        values = {}
        for layer in layers:
            values.update({known[k].name: v for k, v in layer.items()})
        return cls(**values)

    def replace(self, **changes):
        """A checked copy with ``changes`` (by key) applied; ``None`` values are ignored."""
        known = self.fields()
        changes = self.check(changes)
        return dataclasses.replace(self, **{known[k].name: v for k, v in changes.items()})

    def values(self) -> dict:
        """``{key: value}`` of every field."""
        return {key: getattr(self, f.name) for key, f in self.fields().items()}


def checked(check: Check, value, name: str):
    """``check(value)``, its refusal an :class:`InputError` ``{name}: must be ...``."""
    try:
        return check(value)
    except Invalid as exc:
        raise InputError(f"{name}: {exc}") from None


def _checked(f: dataclasses.Field, key: str, value, name: Callable[[str], str]):
    return checked(f.metadata["spec"].check, value, name(key))


# --------------------------------------------------------------------------- the looks
@dataclass(frozen=True)
class Look:
    """What a look does to the scene around the spheres.

    Attributes:
        help: one line for ``--look``.
        lit: the scene has lights (else only the spheres' own glow).
        lighting: a lighting preset of the look's own (None: the ``lighting`` setting).
        emits: every sphere emits exactly its color, with weight one.
        materials: material presets replaced (``{"matte": "paper"}``; ``"*"``: every one).
        backdrop: what the ``environment`` background becomes (None: the visible sky).
        ground: a floor by default (never behind a transparent background).
        shadow_catcher: the floor shows only its shadow (on the fast path).
        shared_frame: the images of a batch share one camera and point radius.
    """
    help: str
    lit: bool = True
    lighting: str | None = None
    emits: bool = False
    materials: Mapping[str, str] = dataclasses.field(default_factory=dict)
    backdrop: tuple | None = None
    ground: bool = True
    shadow_catcher: bool = False
    shared_frame: bool = False

    def material(self, preset: str) -> str:
        """The material preset the spheres get for the ``material`` setting ``preset``."""
        return self.materials.get(preset, self.materials.get("*", preset))


LOOKS = {
    "shaded": Look("path-traced spheres in their colors, under the lighting preset"),
    "holodeck": Look("every sphere glows in exactly its color, in the dark",
                     lit=False, emits=True, materials={"*": "black"}, backdrop=(0.0, 0.0, 0.0),
                     ground=False),
    "paper": Look("the point-cloud figure: white backdrop, soft light and shadow, slightly "
                  "glossy spheres; the floor shows only its shadow, also over a transparent "
                  "or colored background",
                  lighting="paper", materials={"matte": "paper"}, backdrop=(1.0, 1.0, 1.0),
                  shadow_catcher=True, shared_frame=True),
}


# --------------------------------------------------------------------------- render settings
@dataclass(frozen=True)
class RenderSettings(Options):
    """Everything that decides what a render looks like. Angles in degrees, lengths in the
    data's units.

    ``distance``, ``look_from`` and ``look_at`` left at ``None`` mean: frame the spheres
    automatically; ``standard_view`` puts the camera on an axis (or the iso diagonal) of the
    target instead. ``projection`` ``orthographic`` frames the bounding sphere by the view's
    size (``view_height``, else framed), ``aperture`` > 0 gives a perspective camera a lens
    focused at ``focus``. ``background`` is ``"environment"`` (the lighting's sky, visible),
    ``"transparent"`` (alpha in PNG and EXR) or an RGB triple in [0, 1]. ``look``: one of
    :data:`LOOKS`. ``frame_to``: a bounding sphere ``(cx, cy, cz, radius)`` that the
    automatic camera frames instead of the spheres' own, so that several sphere sets render
    with one camera (see :func:`holorender.app.figure.common_frame`).
    """

    # image
    width: int = setting(640, Whole(1), "pixels", "image")
    height: int = setting(480, Whole(1), "pixels", "image")
    spp: int = setting(64, Whole(1), "samples per pixel", "image")
    seed: int = setting(0, Whole(0, 2**31, "a whole number in [0, 2^31)"),
                        "random seed; the same seed gives the same image", "image")
    max_depth: int = setting(8, Whole(1), "longest light path (1: emitters only, 2: direct light)",
                             "image")
    exposure: float = setting(0.0, Number(), "stops of exposure for PNG (EXR stays radiometric)",
                              "image")
    backend: str = setting("fast", Choice(BACKENDS),
                           "fast: one shape of all spheres, holorender's integrator; "
                           "reference: one Mitsuba sphere per element, stock path tracer",
                           "image")
    sampler: str = setting("multijitter", Choice(SAMPLERS),
                           "sample generator (the fast path: one stratified pattern per "
                           "pixel for all passes, Owen-scrambled Sobol' points (sobol), or "
                           "independent samples)", "image")
    pass_spp: int | None = setting(None, Optional(Whole(1)),
                                   "samples per pixel per progress pass", "image",
                                   shown="automatic")
    noise_threshold: float | None = setting(
        None, Optional(Number(positive=True)),
        "adaptive sampling: stop sampling a pixel once its relative standard error is below "
        "this (0.02: 2 %); --spp is then the most a pixel gets", "image", shown="off")
    min_spp: int = setting(16, Whole(1), "with --noise-threshold: samples every pixel gets "
                           "before it may stop", "image")
    time_limit: float | None = setting(None, Optional(Number(positive=True)),
                                       "stop after the pass that reaches this many seconds, "
                                       "and save what was rendered", "image", shown="none")
    splitting: str = setting("off", Choice(("off", "learned")),
                             "the fast path's shadow rays and branches at each path's first "
                             "bounce: one of each, or learned per pixel by a pilot pass "
                             "(less error per sample under area lights, more time)", "image")
    clamp: float = setting(CLAMP_DEFAULT, Number(at_least=0),
                           "bound on the largest channel of each indirect contribution: "
                           "removes fireflies, biased (0: off; the reference path is never "
                           "clamped)", "image")
    # camera
    azimuth: float = setting(30.0, Number(), "degrees about the up axis (0: on the +z side)",
                             "camera")
    elevation: float = setting(20.0, Number(inside=(-90, 90), what="in (-90, 90) degrees"),
                               "degrees above the horizon", "camera")
    distance: float | None = setting(None, Optional(Number(positive=True)),
                                     "from the spheres' center", "camera", shown="automatic")
    fov: float = setting(35.0, Number(inside=(0, 180), what="in (0, 180) degrees"),
                         "field of view of the smaller side, degrees", "camera")
    look_from: tuple | None = setting(None, Optional(TRIPLE), "explicit camera position",
                                      "camera", metavar="X,Y,Z", shown="framed")
    look_at: tuple | None = setting(None, Optional(TRIPLE), "explicit point to look at", "camera",
                                    metavar="X,Y,Z", shown="the spheres' center")
    up: str = setting("y", Choice(UP_AXES), "the data's up axis", "camera")
    framing: str = setting(
        "sphere", Choice(FRAMINGS),
        "what the automatic camera fits in the view: sphere (the spheres' bounding sphere: "
        "the same distance from every side, as a turntable turns) or box (the corners of "
        "their bounding box, seen from this side: tighter, as OVITO's zoom to extents); a "
        "shared frame (a figure's, a film's) is a sphere", "camera",
        shown="box for crystals and simulation boxes, else sphere")
    projection: str = setting(
        "perspective", Choice(PROJECTIONS),
        "perspective (a pinhole, or a lens with --aperture) or orthographic (parallel rays: "
        "sizes compare across the image), e.g. --projection orthographic", "camera")
    view_height: float | None = setting(
        None, Optional(Number(positive=True)),
        "orthographic: the height of the view in the data's units, e.g. --view-height 12",
        "camera", shown="framed")
    aperture: float = setting(
        0.0, Number(at_least=0),
        "depth of field: the lens radius in the data's units (0: a pinhole), e.g. "
        "--aperture 0.05", "camera")
    focus: float | str = setting(
        "auto", Focus(),
        "with --aperture: the distance from the camera to the plane in focus, in the data's "
        "units, or auto (the surface at the image centre, else the framed center), e.g. "
        "--focus 4.5", "camera", metavar="DISTANCE|auto")
    standard_view: str | None = setting(
        None, Optional(Choice(STANDARD_VIEWS)),
        "a standard view in the data's up axis (iso: from the (1, 1, 1) diagonal); wins over "
        "azimuth, elevation and look_from, e.g. --standard-view top", "camera", shown="none")
    # the scene around the spheres
    lighting: str = setting("studio", Choice(LIGHTINGS),
                            "studio: a soft key light and a dim even environment; sun: a sun "
                            "and an even sky; sunsky: Mitsuba's sun and sky; headlight: a "
                            "light from beside the camera and a bright sky, as OVITO lights "
                            "a simulation box; none: only emitting spheres light the scene",
                            "scene", shown="headlight for simulation boxes, else studio")
    material: str = setting("matte", Choice(MATERIALS),
                            "sphere material; each sphere's color is its albedo", "scene")
    look: str = setting("shaded", Choice(LOOKS),
                        "; ".join(f"{k}: {v.help}" for k, v in LOOKS.items()), "scene")
    background: str | tuple = setting("environment", Background(),
                                      "environment (the lighting's sky), transparent, R,G,B in "
                                      "[0,1] or #rrggbb", "scene", metavar="BG")
    ground: bool | None = setting(None, Optional(Boolean()), "a matte floor under the spheres",
                                  "scene", shown="on, off for holodeck and transparent")
    as_mesh: bool = setting(False, Boolean(),
                            "render a mesh source's own triangles (smooth normals, the "
                            "spheres' camera, lights and colors) in place of its spheres: "
                            "the thesis' standard image", "scene")
    frame_to: tuple | None = setting(None, Optional(FRAME), "frame this bounding sphere",
                                     "camera", flag=False)

    def __post_init__(self):
        super().__post_init__()
        if self.aperture > 0 and self.projection != "perspective":
            raise InputError(f"aperture: depth of field needs the perspective projection; "
                             f"projection is {self.projection} (set aperture = 0)")

    @property
    def look_preset(self) -> Look:
        return LOOKS[self.look]


# --------------------------------------------------------------------------- overlays
# where an overlay goes: a corner, or the middle of the top or bottom edge
CORNERS = ("top-left", "top", "top-right", "bottom-left", "bottom", "bottom-right")
SHARE = Number(inside=(0, 1), what="a share of the image height, in (0, 1)")


CONVERSIONS = (None, "r", "s", "a")  # a label field's !r, !s, !a (Python's format syntax)


class Template(Text):
    """A label's text: Python's format syntax, its fields named (``step {timestep}``,
    ``t = {time:.1f} ps``); the names are checked against the source when it is read."""

    what = "a text with {name} or {name:spec} fields (Python's format syntax)"

    def __call__(self, value):
        value = super().__call__(value)
        try:
            fields = [(f, c) for _, f, _, c in string.Formatter().parse(value) if f is not None]
        except ValueError as exc:  # a lone brace
            raise Invalid(f"must be {self.what}: {exc} in {value!r}") from None
        if any(f == "" or f.isdigit() for f, _ in fields):
            raise Invalid(f"must be {self.what}: name each field, as {{timestep}}, in "
                          f"{value!r}")
        bad = next((c for _, c in fields if c not in CONVERSIONS), None)
        if bad is not None:  # (Python's parser leaves the conversion to format to check)
            raise Invalid(f"must be {self.what}: !{bad} is no conversion (!r, !s or !a) in "
                          f"{value!r}")
        return value


class Ink(Color):
    """``auto`` or a :class:`Color`."""

    what = "auto (dark on a light background, light on a dark one), r,g,b in [0, 1] or #rrggbb"

    def __call__(self, value):
        if isinstance(value, str) and value.strip().lower() == "auto":
            return "auto"
        return super().__call__(value)


def _corner(default: str, what: str):
    return setting(default, Choice(CORNERS), f"where {what} goes", "overlays",
                   metavar="CORNER")


def _share(default: float, what: str):
    return setting(default, SHARE, f"{what}, a share of the image height", "overlays",
                   metavar="SHARE")


@dataclass(frozen=True)
class OverlayOptions(Options):
    """What is drawn over the image (a scene file's ``[overlays]`` table): a color legend, a
    text label of the frame's values, a coordinate tripod and a scale bar, each in a corner
    (:data:`CORNERS`) and sized as a share of the image height (see
    :mod:`holorender.renderer.overlays`). A PNG gets them over its pixels, an EXR as a layer
    of its own."""

    KIND: ClassVar[str] = "overlays "

    legend: bool | None = setting(
        None, Optional(Boolean()), "a color legend: the colormap with its range, ticks and "
        "the property's name where atoms are colored by a property, else the key of their "
        "elements, types or chains", "overlays", shown="off")
    legend_corner: str = _corner("top-right", "the legend")
    legend_size: float = _share(0.3, "the legend's height (a colormap's bar)")
    label: str | None = setting(
        None, Optional(Template()), "a text label of the frame's values: {frame}, {frames}, "
        "{timestep}, {time}, {atoms}, {spheres}, {name} and any attribute of the source, with "
        "Python's format specs, e.g. --label 't = {time:.1f} ps'", "overlays", metavar="TEXT",
        shown="none")
    label_corner: str = _corner("top-left", "the label")
    label_size: float = _share(0.04, "the label's text height")
    tripod: bool | None = setting(None, Optional(Boolean()), "a coordinate tripod: where the "
                                  "data's x, y and z point in this view", "overlays",
                                  shown="off")
    tripod_corner: str = _corner("bottom-left", "the tripod")
    tripod_size: float = _share(0.1, "the tripod's arrows' length")
    scale_bar: bool | None = setting(None, Optional(Boolean()), "a scale bar in the data's "
                                     "units; needs an orthographic camera (--projection "
                                     "orthographic)", "overlays", shown="off")
    scale_bar_corner: str = _corner("bottom-right", "the scale bar")
    scale_bar_size: float = _share(0.035, "the scale bar's text height")
    scale_bar_length: float | None = setting(
        None, Optional(Number(positive=True)), "the scale bar's length in the data's units",
        "overlays", metavar="LENGTH", shown="a round length (1, 2 or 5 x 10^k) near a fifth "
        "of the view's width")
    scale_bar_unit: str | None = setting(
        None, Optional(Text()), "the unit written by the scale bar", "overlays",
        metavar="UNIT", shown="Å for molecules and crystals, a LAMMPS dump's ITEM: UNITS (lj: "
        "σ), else none")
    overlay_color: str | tuple = setting(
        "auto", Ink(), "the overlays' text and lines: auto (dark on a light background, light "
        "on a dark one), r,g,b in [0, 1] or #rrggbb; a halo of the other keeps them legible",
        "overlays", metavar="COLOR")
    overlay_margin: float = _share(0.02, "the overlays' distance from the image's edges")

    @property
    def drawn(self) -> bool:
        """Whether anything is drawn."""
        return bool(self.legend or self.label or self.tripod or self.scale_bar)

    def check_camera(self, settings: RenderSettings, name: Callable[[str], str] = plain):
        """:class:`InputError` for an overlay the camera of ``settings`` cannot have: a
        scale bar in a perspective view (its scale changes with the depth)."""
        if self.scale_bar and settings.projection != "orthographic":
            raise InputError(f"{name('scale_bar')}: a scale bar needs an orthographic camera "
                             "(--projection orthographic); in perspective the scale changes "
                             "with the depth")


# The preview: a quick look, not a production still (flags still win)
PREVIEW_SPP = 4
PREVIEW_MAX_DEPTH = 3
PREVIEW_SCALE = 0.5


def preview_layer(settings: RenderSettings) -> dict:
    """The preview's changes to ``settings``: :data:`PREVIEW_SPP` samples, at most
    :data:`PREVIEW_MAX_DEPTH` bounces, the size scaled by :data:`PREVIEW_SCALE`."""
    return {"spp": PREVIEW_SPP, "max_depth": min(settings.max_depth, PREVIEW_MAX_DEPTH),
            "width": max(1, round(settings.width * PREVIEW_SCALE)),
            "height": max(1, round(settings.height * PREVIEW_SCALE))}


# --------------------------------------------------------------------------- scene files
SCENE_TABLES = ("spherize", "cloud", "atoms", "overlays", "golden")
# arrays of tables: [[materials]] (holorender.sources.material_groups)
SCENE_ARRAYS = ("materials",)


@dataclass(frozen=True)
class SceneFile:
    """A scene file read: its ``path``, the ``source`` it names (resolved against the file's
    folder), its render ``settings`` (checked, by key) and its ``tables`` (``[spherize]``,
    ``[cloud]``, ``[atoms]``, ``[overlays]``, ``[golden]``, the list of ``[[materials]]``;
    raw, for the tools that read them)."""
    path: Path
    source: Path
    settings: dict
    tables: dict

    def name(self, key: str, table: str | None = None) -> str:
        """How an error names ``key`` of this file (of ``[table]``)."""
        return f"{self.path}: [{table}] {key}" if table else f"{self.path}: {key}"


def read_scene_file(path) -> SceneFile:
    """Read a scene file; :class:`InputError` for a missing or malformed file, a missing
    ``source``, an unknown key or table, or a bad value (naming the file and the key)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    if not isinstance(data.get("source"), str):
        raise InputError(f"{path}: needs a line source = \"spheres.scf\" naming its sphere file")
    source = path.parent / data.pop("source")
    tables = {k: data.pop(k) for k in [k for k, v in data.items()
                                       if isinstance(v, dict) or k in SCENE_ARRAYS]}
    unknown_tables = sorted(set(tables) - set(SCENE_TABLES) - set(SCENE_ARRAYS))
    if unknown_tables:
        raise InputError(f"{path}: unknown table [{unknown_tables[0]}] (known: "
                         f"{', '.join([*(f'[{t}]' for t in SCENE_TABLES), '[[materials]]'])})")
    scene = SceneFile(path, source, {}, tables)
    return dataclasses.replace(scene, settings=RenderSettings.check(
        data, scene.name, where=str(path)))
