"""Render settings: their defaults, a TOML scene file, and command-line overrides.

A scene file is TOML; ``source`` names the sphere file (relative to the TOML file's folder)
and every other top-level key is a :class:`RenderSettings` field::

    source = "palm.scf"
    width = 800
    material = "plastic"
    lighting = "sunsky"
    background = "transparent"

Flags on the command line override the file, and the file overrides the defaults.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError

MATERIALS = ("matte", "plastic", "metal", "glass", "paper")
LIGHTINGS = ("studio", "sunsky")
LOOKS = ("shaded", "holodeck", "paper")
BACKENDS = ("fast", "reference")
UP_AXES = ("y", "z")
SAMPLERS = ("multijitter", "stratified", "independent", "ldsampler")


@dataclass
class RenderSettings:
    """Everything that decides what a render looks like. Angles in degrees, lengths in scene units.

    ``distance``, ``look_from`` and ``look_at`` left at ``None`` mean: frame the spheres
    automatically. ``background`` is ``"environment"`` (the lighting's sky, visible),
    ``"transparent"`` (alpha in PNG and EXR) or an RGB triple in [0, 1].

    ``look = "paper"`` is the point-cloud figure of papers: a white backdrop (for the
    ``"environment"`` background), a soft shadow on a floor just below the spheres, a large
    soft area light above, and the slightly glossy ``paper`` material in place of the
    default ``matte`` (another ``material`` is kept); the ``lighting`` preset is not used.
    On the fast path the floor is a shadow catcher: only its shadow shows, over white, a
    color or a transparent background. The reference path has a white floor under a white
    sky instead, and no floor over a transparent or colored background.
    ``frame_to``: a bounding sphere ``(cx, cy, cz, radius)`` in the data's axes and units
    that the automatic camera frames instead of the spheres' own, so that several sphere sets
    render with one camera (see :func:`holorender.grid.common_frame`).
    """

    width: int = 640
    height: int = 480
    spp: int = 64
    seed: int = 0
    max_depth: int = 8
    backend: str = "fast"
    sampler: str = "multijitter"
    # camera
    azimuth: float = 30.0
    elevation: float = 20.0
    distance: float | None = None
    fov: float = 35.0
    look_from: tuple[float, float, float] | None = None
    look_at: tuple[float, float, float] | None = None
    up: str = "y"
    # the scene around the spheres
    lighting: str = "studio"
    ground: bool | None = None  # None: a floor for the shaded look, none for the holodeck
    background: str | tuple[float, float, float] = "environment"
    material: str = "matte"
    look: str = "shaded"
    exposure: float = 0.0
    # frame this bounding sphere (cx, cy, cz, radius; data units) instead of the spheres' own
    frame_to: tuple[float, float, float, float] | None = None
    # passes: samples per pixel rendered between two progress updates (None: automatic)
    pass_spp: int | None = None

    def __post_init__(self):
        self.validate()

    def replace(self, **changes) -> "RenderSettings":
        """A copy with ``changes`` applied (keys that are ``None`` are ignored)."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

    def validate(self, where: str = "settings") -> None:
        """Raise :class:`InputError` for the first setting out of range."""
        def bad(name, why):
            raise InputError(f"{where}: {name} {why}, got {getattr(self, name)!r}")

        for name in ("width", "height", "spp"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                bad(name, "must be a whole number >= 1")
        if not isinstance(self.max_depth, int) or self.max_depth < 1:
            bad("max_depth", "must be a whole number >= 1")
        if not isinstance(self.seed, int) or not 0 <= self.seed < 2**31:
            bad("seed", "must be a whole number in [0, 2^31)")
        if self.pass_spp is not None and (not isinstance(self.pass_spp, int) or self.pass_spp < 1):
            bad("pass_spp", "must be a whole number >= 1")
        for name, allowed in (("material", MATERIALS), ("lighting", LIGHTINGS), ("look", LOOKS),
                              ("backend", BACKENDS), ("up", UP_AXES), ("sampler", SAMPLERS)):
            if getattr(self, name) not in allowed:
                bad(name, f"must be one of {', '.join(allowed)}")
        for name in ("azimuth", "elevation", "fov", "exposure"):
            if not isinstance(getattr(self, name), (int, float)) or not math.isfinite(getattr(self, name)):
                bad(name, "must be a finite number")
        if not 0 < self.fov < 180:
            bad("fov", "must be in (0, 180) degrees")
        if not -90 < self.elevation < 90:
            bad("elevation", "must be in (-90, 90) degrees")
        if self.distance is not None and not (isinstance(self.distance, (int, float))
                                              and math.isfinite(self.distance) and self.distance > 0):
            bad("distance", "must be a number > 0")
        for name in ("look_from", "look_at"):
            value = getattr(self, name)
            if value is not None:
                setattr(self, name, parse_triple(value, name, where))
        if self.frame_to is not None:
            self.frame_to = parse_frame(self.frame_to, where)
        if self.ground is not None and not isinstance(self.ground, bool):
            bad("ground", "must be true or false")
        self.background = parse_background(self.background, where)


def parse_numbers(value, count: int, name: str, where: str, what: str = "") -> tuple:
    """``count`` finite numbers from a sequence or an ``"x,y,z"`` / ``"x y z"`` string."""
    words = value.replace(",", " ").split() if isinstance(value, str) else value
    try:
        out = tuple(float(v) for v in words)
    except (TypeError, ValueError):
        out = ()
    if len(out) != count or not all(math.isfinite(v) for v in out):
        numbers = {3: "three", 4: "four"}.get(count, str(count))
        raise InputError(f"{where}: {name} must be {numbers} finite numbers{what}, got {value!r}")
    return out


def parse_triple(value, name: str, where: str) -> tuple[float, float, float]:
    """Three finite numbers from a sequence or an ``"x,y,z"`` / ``"x y z"`` string."""
    return parse_numbers(value, 3, name, where)


def parse_frame(value, where: str = "settings") -> tuple[float, float, float, float]:
    """A bounding sphere ``(cx, cy, cz, radius)``: four finite numbers, the radius > 0."""
    what = " cx, cy, cz, radius with radius > 0"
    out = parse_numbers(value, 4, "frame_to", where, what)
    if not out[3] > 0:
        raise InputError(f"{where}: frame_to must be four finite numbers{what}, got {value!r}")
    return out


def parse_background(value, where: str = "settings"):
    """``"environment"``, ``"transparent"``, or an RGB triple from ``"r,g,b"``, ``"#rrggbb"`` or a list."""
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("environment", "transparent"):
            return text
        if text.startswith("#") and len(text) == 7:
            try:
                return tuple(int(text[i:i + 2], 16) / 255 for i in (1, 3, 5))
            except ValueError:
                pass
        elif "," in text or " " in text:
            value = text
        else:
            raise InputError(f"{where}: background must be environment, transparent, "
                             f"r,g,b or #rrggbb, got {value!r}")
    rgb = parse_triple(value, "background", where)
    if not all(0 <= c <= 1 for c in rgb):
        raise InputError(f"{where}: background color must be in [0, 1], got {value!r}")
    return rgb


FIELDS = {f.name for f in dataclasses.fields(RenderSettings)}


# a scene file's tables: how to spherize an object, how to size and color a point cloud,
# how to check the scene's golden image
SCENE_TABLES = ("spherize", "cloud", "golden")


def load_scene_toml(path: str | Path) -> tuple[Path, dict]:
    """Read a scene file. Returns ``(source path, settings dict)``; raises :class:`InputError`.

    The dict holds only the keys the file sets; unknown keys are an error that names them.
    The tables of :data:`SCENE_TABLES` are returned under their own names for the tools
    that read them; another table is an error.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    if "source" not in data or not isinstance(data["source"], str):
        raise InputError(f"{path}: needs a line source = \"spheres.scf\" naming its sphere file")
    source = (path.parent / data.pop("source"))
    tables = {k: data.pop(k) for k in [k for k, v in data.items() if isinstance(v, dict)]}
    unknown_tables = sorted(set(tables) - set(SCENE_TABLES))
    if unknown_tables:
        raise InputError(f"{path}: unknown table [{unknown_tables[0]}] "
                         f"(known: {', '.join(f'[{t}]' for t in SCENE_TABLES)})")
    unknown = sorted(set(data) - FIELDS)
    if unknown:
        raise InputError(f"{path}: unknown setting {unknown[0]!r} (known: {', '.join(sorted(FIELDS))})")
    settings = dict(data)
    try:
        RenderSettings(**settings).validate(str(path))
    except TypeError as exc:
        raise InputError(f"{path}: {exc}") from None
    settings.update(tables)
    return source, settings


def settings_from(toml_values: dict | None = None, overrides: dict | None = None,
                  where: str = "settings") -> RenderSettings:
    """Defaults, then the scene file's values, then the overrides (``None`` values ignored)."""
    values = {k: v for k, v in (toml_values or {}).items() if k in FIELDS}
    values.update({k: v for k, v in (overrides or {}).items() if v is not None})
    settings = RenderSettings.__new__(RenderSettings)
    for f in dataclasses.fields(RenderSettings):
        setattr(settings, f.name, values.get(f.name, f.default))
    settings.validate(where)
    return settings
