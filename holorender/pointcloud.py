"""Point clouds as sphere sets: load ``.ply``, ``.npy``/``.npz``, ``.xyz``/``.txt``/``.csv`` and
``.las``/``.laz`` point clouds, then size, place and color them as a :class:`SphereSet`.

Two steps, each vectorized (no Python loop per point):

* :func:`load_cloud` reads a file into a list of :class:`Cloud` (one per cloud: a ``(B, N, 3)``
  array gives B of them): float64 points, and whatever the file has of colors (linear RGB),
  radii, normals and named scalar properties.
* :func:`to_spheres` turns one :class:`Cloud` into spheres under :class:`CloudOptions`:
  subsampling (``max_points``, seeded), ``normalize`` (bounding box centered at 0, longest side
  1), the radius (``point_radius``, else the file's radii, else ``radius_fraction`` times the
  median nearest-neighbour distance), and the coloring (``color_by``).

:func:`load_spheres` does both. Every problem is an :class:`InputError` of one line naming the
file and, where there is one, the line or row.

Colors: 8-bit (0-255) and 16-bit colors in files are taken as sRGB-encoded and decoded to
linear RGB, float colors in [0, 1] as linear already (as :mod:`holorender.formats.ply` does).
Colormap colors are sRGB-encoded too (they are display colors), so they are decoded to linear:
the rendered image then shows matplotlib's colors. ``position`` coloring and ``color`` are
linear values as given (``position`` is the classic Mitsuba "RGB from XYZ" look).
"""

from __future__ import annotations

import io
import functools
import os
import re
import zipfile
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .config import parse_triple
from .errors import InputError, located
from .formats.ply import _TYPES, _srgb_to_linear, read_vertex_columns
from .formats.scf import _read_error, read_bytes
from .spheres import SphereSet

COLOR_BY = ("file", "position", "height", "property", "color")
EXTENSIONS = (".ply", ".npy", ".npz", ".xyz", ".txt", ".csv", ".las", ".laz")
_NPZ_KEYS = ("points", "pcd", "xyz")
_NPZ_COLOR_KEYS = ("colors", "rgb")


@dataclass
class Cloud:
    """One point cloud as read from a file.

    Attributes:
        points: float64 ``(N, 3)``.
        colors: float32 ``(N, 3)`` linear RGB in [0, 1], or None.
        radii: ``(N,)`` per-point radii, or None.
        normals: ``(N, 3)``, or None.
        properties: named scalar ``(N,)`` arrays (for example ``intensity``).
        source: where it came from (the file name, and ``[b]`` for the b-th cloud of a batch),
            used in error messages.
    """

    points: np.ndarray
    colors: np.ndarray | None = None
    radii: np.ndarray | None = None
    normals: np.ndarray | None = None
    properties: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = "cloud"

    def __len__(self) -> int:
        return len(self.points)

    def subset(self, index: np.ndarray) -> "Cloud":
        """The cloud of the points at ``index`` (an integer array), every array taken alike."""
        def take(a):
            return None if a is None else a[index]
        return Cloud(self.points[index], take(self.colors), take(self.radii), take(self.normals),
                     {k: v[index] for k, v in self.properties.items()}, self.source)


@dataclass
class CloudOptions:
    """How a :class:`Cloud` becomes spheres; checked on construction (one-line InputError).

    Attributes:
        point_radius: absolute radius of every sphere (in normalized units if ``normalize``);
            None: the file's radii if it has some, else automatic.
        radius_fraction: automatic radius = this fraction of the median nearest-neighbour distance.
        normalize: center the bounding box at 0 and scale its longest side to 1 (before the
            automatic radius is computed; the file's radii are scaled alike).
        max_points: keep at most this many points, chosen at random with ``seed`` (reproducible),
            in file order.
        seed: the subsampling seed.
        color_by: ``file`` (the file's colors, or ``position`` if it has none), ``position``
            (x, y, z each scaled to [0, 1] over the cloud's bounds, as r, g, b), ``height``
            (the ``up`` coordinate through ``colormap``), ``property`` (the property
            ``property_name`` through ``colormap``) or ``color`` (every sphere ``color``).
        colormap: a matplotlib colormap name.
        property_name: the property for ``color_by="property"``.
        color: linear RGB in [0, 1] for ``color_by="color"``.
        up: the up axis for ``height``: ``"y"`` or ``"z"``.
    """

    point_radius: float | None = None
    radius_fraction: float = 0.5
    normalize: bool = False
    max_points: int | None = None
    seed: int = 0
    color_by: str = "file"
    colormap: str = "viridis"
    property_name: str | None = None
    color: tuple = (0.7, 0.7, 0.7)
    up: str = "y"

    def __post_init__(self):
        if self.point_radius is not None and not (_is_number(self.point_radius)
                                                  and np.isfinite(self.point_radius)
                                                  and self.point_radius > 0):
            raise InputError(f"point radius must be a number > 0, got {self.point_radius!r}")
        if not (_is_number(self.radius_fraction) and np.isfinite(self.radius_fraction)
                and self.radius_fraction > 0):
            raise InputError(f"radius fraction must be a number > 0, got {self.radius_fraction!r}")
        if self.max_points is not None and not (isinstance(self.max_points, (int, np.integer))
                                                and not isinstance(self.max_points, bool)
                                                and self.max_points >= 1):
            raise InputError(f"max points must be a whole number >= 1, got {self.max_points!r}")
        if not isinstance(self.seed, (int, np.integer)) or isinstance(self.seed, bool):
            raise InputError(f"seed must be a whole number, got {self.seed!r}")
        if self.color_by not in COLOR_BY:
            raise InputError(f"unknown coloring {self.color_by!r} (choose one of: "
                             f"{', '.join(COLOR_BY)})")
        _colormap(self.colormap)
        if self.color_by == "property" and not self.property_name:
            raise InputError("coloring by property needs a property name")
        try:
            color = np.asarray(self.color, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            color = np.empty(0)
        if color.size != 3 or not np.isfinite(color).all() or (color < 0).any() or (color > 1).any():
            raise InputError(f"color must be three numbers in [0, 1], got {self.color!r}")
        self.color = tuple(float(c) for c in color)
        if self.up not in ("y", "z"):
            raise InputError(f"up axis must be 'y' or 'z', got {self.up!r}")


# a scene file's [cloud] table and the flags: these keys (``property`` is ``property_name``)
CLOUD_KEYS = ("point_radius", "radius_fraction", "normalize", "max_points", "seed", "color_by",
              "colormap", "property", "color")


def cloud_options(values: dict, where: str = "cloud") -> CloudOptions:
    """Options from a dict of :data:`CLOUD_KEYS` (a scene file's ``[cloud]`` table, or the
    flags); ``color`` is three numbers or ``"r,g,b"``. None values are ignored; an unknown
    key or a bad value is an InputError that names ``where``."""
    values = {k: v for k, v in values.items() if v is not None}
    unknown = sorted(set(values) - set(CLOUD_KEYS))
    if unknown:
        raise InputError(f"{where}: unknown cloud setting {unknown[0]!r} "
                         f"(known: {', '.join(CLOUD_KEYS)})")
    if "property" in values:
        values["property_name"] = values.pop("property")
    if "color" in values:
        values["color"] = parse_triple(values["color"], "color", where)
    try:
        return CloudOptions(**values)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


# ---------------------------------------------------------------------------------------------
# Loading


def load_cloud(path) -> list[Cloud]:
    """Read the point cloud(s) at ``path``, by extension (see :data:`EXTENSIONS`).

    A ``(B, N, 3)`` or ``(B, N, 6)`` array gives B clouds; every other file one. The last
    few files read are kept (by path, size and time of change), so a batch's clouds, asked
    for one by one, read their file once.
    """
    name = os.fspath(path)
    try:
        stat = os.stat(name)
    except OSError:
        return _read_clouds(name)  # the reader names what is wrong
    return list(_cached_clouds(name, stat.st_size, stat.st_mtime_ns))


@functools.lru_cache(maxsize=4)
def _cached_clouds(name: str, size: int, mtime_ns: int) -> tuple:
    return tuple(_read_clouds(name))


def _read_clouds(name: str) -> list[Cloud]:
    ext = os.path.splitext(name)[1].lower()
    loaders = {".ply": load_ply, ".npy": load_numpy, ".npz": load_numpy, ".xyz": load_text,
               ".txt": load_text, ".csv": load_text, ".las": load_las, ".laz": load_las}
    if ext not in loaders:
        raise InputError(f"{name}: unknown point cloud format '{ext or '(no extension)'}' "
                         f"(known: {', '.join(EXTENSIONS)})")
    clouds = loaders[ext](name)
    return clouds if isinstance(clouds, list) else [clouds]


def load_ply(path) -> Cloud:
    """Read the vertices of a PLY file (binary little/big endian or ASCII) as a :class:`Cloud`.

    ``x y z`` are required; ``red green blue`` (uchar 0-255 or ushort: sRGB, decoded; float:
    linear in [0, 1]), ``radius`` (or ``scale``) and ``nx ny nz`` are used when present; every
    other scalar vertex property is kept by name. Other elements (faces) are skipped.
    """
    name, header, fmt, elements, vertex, columns = read_vertex_columns(path, check=_check_points)
    types = {p: _TYPES[kind] for p, kind, _ in vertex.props}
    lines = {p: n for p, _, n in vertex.props}
    if fmt == "ascii":
        body_line = len(header) + 1 + sum(e.count for e in elements[:elements.index(vertex)])
        where = lambda i: located(name, body_line + i, "")  # noqa: E731
    else:
        where = lambda i: InputError(f"{name}: vertex {i}: ")  # noqa: E731
    col = {p: np.asarray(v, dtype=np.float64) for p, v in columns.items()}
    points = np.column_stack([col["x"], col["y"], col["z"]])
    _check_finite(points, where, "point")
    used = {"x", "y", "z"}
    colors = None
    if all(c in types for c in ("red", "green", "blue")):
        kinds = {types[c] for c in ("red", "green", "blue")}
        if len(kinds) != 1 or kinds.pop() not in ("u1", "u2", "f4", "f8"):
            raise located(name, lines["red"], "colors 'red green blue' must all be uchar, "
                                              "ushort or all float")
        rgb = np.column_stack([col["red"], col["green"], col["blue"]])
        if types["red"] == "u1":
            colors = _srgb_to_linear(rgb / 255.0)
        elif types["red"] == "u2":
            colors = _srgb_to_linear(rgb / 65535.0)
        else:
            _check_unit(rgb, where, "color")
            colors = rgb
        used |= {"red", "green", "blue"}
    radii, normals = _radii_and_normals(col, used, where)
    properties = {p: col[p] for p, _, _ in vertex.props if p not in used}
    return Cloud(points, _f32(colors), radii, normals, properties, name)


def _check_points(name, vertex) -> None:
    """A point cloud's vertex element needs x, y, z and at least one point."""
    names = {p for p, _, _ in vertex.props}
    for p in ("x", "y", "z"):
        if p not in names:
            raise located(name, vertex.line, f"vertex element has no '{p}' property")
    if vertex.count == 0:
        raise located(name, vertex.line, "no points (element vertex 0)")


def load_numpy(path) -> list[Cloud]:
    """Read a ``.npy`` or ``.npz`` array as clouds, never unpickling (``allow_pickle=False``).

    Shapes: ``(N, 3)`` points, ``(N, 6)`` points and colors (floats in [0, 1] taken as linear;
    if any value is > 1, 0-255 sRGB, decoded), ``(B, N, 3)`` / ``(B, N, 6)`` a batch of B clouds.
    In a ``.npz`` the points are the array named ``points``, ``pcd`` or ``xyz`` (the first of
    these it has), else its first array; an array named ``colors`` or ``rgb`` of the same
    ``(..., 3)`` shape next to them gives the colors.
    """
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            magic = f.read(6)
    except OSError as e:
        raise _read_error(name, e) from None
    if not (magic == b"\x93NUMPY" or magic.startswith(b"PK")):
        raise InputError(f"{name}: not a NumPy .npy or .npz file (no NumPy or zip signature)")
    try:
        loaded = np.load(name, allow_pickle=False)
        if isinstance(loaded, np.lib.npyio.NpzFile):
            with loaded:
                if not loaded.files:
                    raise InputError(f"{name}: the .npz file holds no arrays")
                key = next((k for k in _NPZ_KEYS if k in loaded.files), loaded.files[0])
                array = loaded[key]
                ckey = next((k for k in _NPZ_COLOR_KEYS if k in loaded.files and k != key), None)
                extra = loaded[ckey] if ckey is not None else None
        else:
            array, extra = loaded, None
    except OSError as e:
        if isinstance(e, (FileNotFoundError, IsADirectoryError, PermissionError)):
            raise _read_error(name, e) from None
        raise InputError(f"{name}: not a NumPy array file ({e})") from None
    except (ValueError, zipfile.BadZipFile, EOFError) as e:
        if "pickle" in str(e).lower():
            raise InputError(f"{name}: the file holds pickled Python objects, which holorender "
                             "refuses to unpickle (unpickling runs arbitrary code); save a "
                             "numeric array instead") from None
        raise InputError(f"{name}: not a NumPy array file ({str(e).splitlines()[0]})") from None
    array = _numeric(name, array)
    if extra is not None:
        extra = _numeric(name, extra)
        if extra.shape != array.shape or array.shape[-1:] != (3,):
            extra = None
        else:
            array = np.concatenate([array, extra], axis=-1)
    if array.ndim not in (2, 3) or array.shape[-1] not in (3, 6) or array.shape[-2] == 0:
        raise InputError(f"{name}: expected an array of shape (N, 3), (N, 6), (B, N, 3) or "
                         f"(B, N, 6), got {array.shape}")
    batch = array.ndim == 3
    array = array.astype(np.float64, copy=False)
    if not batch:
        array = array[None]
    colors = None
    if array.shape[-1] == 6:
        colors = _file_colors(array[..., 3:6],
                              lambda i: InputError(f"{name}: row {_row(i, array.shape[1], batch)}: "))
    clouds = []
    for b in range(len(array)):
        points = np.ascontiguousarray(array[b, :, :3])
        source = f"{name}[{b}]" if batch else name
        _check_finite(points, lambda i, s=source: InputError(f"{s}: row {i}: "), "point")
        clouds.append(Cloud(points, None if colors is None else _f32(colors[b]), source=source))
    return clouds


def load_text(path) -> Cloud:
    """Read ``.xyz`` / ``.txt`` / ``.csv`` columns (whitespace- or comma-separated) as a cloud.

    Lines starting with ``#`` and blank lines are skipped. A first line of names (for example
    ``x,y,z,intensity``) is allowed: then ``x y z`` (else the first three columns) are the
    points, ``red green blue`` (or ``r g b``) the colors, ``radius``/``scale`` the radii,
    ``nx ny nz`` the normals and every other column a property by its name. Without names:
    3 columns are points, 6 points and colors, any other count points and properties
    ``c3``, ``c4``, ... Colors are floats in [0, 1] (linear) or, if any is > 1, 0-255 sRGB.
    """
    name = os.fspath(path)
    text = read_bytes(name).decode("utf-8", errors="replace")
    first, first_index = None, -1
    for index, line in enumerate(io.StringIO(text)):  # only up to the first data line
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            first, first_index = stripped, index
            break
    if first is None:
        raise InputError(f"{name}: no points (the file is empty)")
    delimiter = "," if "," in first else None
    tokens = [t.strip() for t in (first.split(",") if delimiter else first.split())]
    names = None
    if not all(_is_float(t) for t in tokens):
        names = [t.strip("\"'").lower() for t in tokens]
        if len(set(names)) != len(names):
            raise located(name, first_index + 1, "a column name appears twice")
    skip = first_index + 1 if names else 0
    width = len(tokens)
    if width < 3:
        raise located(name, first_index + 1, f"expected at least 3 columns (x y z), found {width}")
    try:
        values = np.loadtxt(io.StringIO(text), delimiter=delimiter, comments="#", skiprows=skip,
                            ndmin=2, dtype=np.float64)
    except ValueError:
        raise _text_error(name, text, skip, delimiter, width) from None
    if values.size == 0:
        raise InputError(f"{name}: no points (no data lines)")
    if values.shape[1] != width:
        raise _text_error(name, text, skip, delimiter, width)
    where = lambda i: located(name, _data_line(text, skip, i), "")  # noqa: E731
    if names is None:
        names = ["x", "y", "z"] + (["red", "green", "blue"] if width == 6
                                   else [f"c{i}" for i in range(3, width)])
    column = {n: values[:, i] for i, n in enumerate(names)}
    xyz = ("x", "y", "z") if all(a in column for a in "xyz") else tuple(names[:3])
    points = np.column_stack([column[a] for a in xyz])
    _check_finite(points, where, "point")
    used = set(xyz)
    colors = None
    for rgb in (("red", "green", "blue"), ("r", "g", "b")):
        if all(c in column for c in rgb) and not used & set(rgb):
            colors = _file_colors(np.column_stack([column[c] for c in rgb]), where)
            used |= set(rgb)
            break
    radii, normals = _radii_and_normals(column, used, where)
    properties = {n: np.ascontiguousarray(column[n]) for n in names if n not in used}
    return Cloud(points, _f32(colors), radii, normals, properties, name)


def load_las(path) -> Cloud:
    """Read a ``.las`` / ``.laz`` lidar file with laspy: scaled ``x y z``, colors from
    ``red green blue`` (16-bit sRGB, /65535 and decoded; files whose colors all fit in 0-255
    are taken as 8-bit), ``intensity`` and ``classification`` as properties. ``.laz`` needs a
    LAZ backend for laspy: lazrs, which holorender installs; without one, a one-line error
    says so.
    """
    name = os.fspath(path)
    try:
        import laspy
    except ImportError:
        raise InputError(f"{name}: reading LAS files needs the 'laspy' package "
                         "(pip install laspy)") from None
    try:
        las = laspy.read(name)
    except OSError as e:
        raise _read_error(name, e) from None
    except Exception as e:  # laspy raises LaspyException, ValueError, ... for bad files
        message = str(e).splitlines()[0] if str(e) else type(e).__name__
        if re.search(r"laz|backend|decompress", message, re.IGNORECASE):
            raise InputError(f"{name}: reading compressed LAZ needs a LAZ backend for laspy: "
                             "pip install lazrs (or laspy[lazrs])") from None
        raise InputError(f"{name}: not a readable LAS file ({message})") from None
    if len(las.points) == 0:
        raise InputError(f"{name}: no points")
    points = np.column_stack([np.asarray(las.x, dtype=np.float64),
                              np.asarray(las.y, dtype=np.float64),
                              np.asarray(las.z, dtype=np.float64)])
    where = lambda i: InputError(f"{name}: point {i}: ")  # noqa: E731
    _check_finite(points, where, "point")
    dims = set(las.point_format.dimension_names)
    colors = None
    if {"red", "green", "blue"} <= dims:
        rgb = np.column_stack([np.asarray(las[c], dtype=np.float64)
                               for c in ("red", "green", "blue")])
        scale = 255.0 if rgb.max() <= 255 else 65535.0
        colors = _srgb_to_linear(rgb / scale)
    properties = {p: np.asarray(las[p], dtype=np.float64)
                  for p in ("intensity", "classification") if p in dims}
    return Cloud(points, _f32(colors), properties=properties, source=name)


# ---------------------------------------------------------------------------------------------
# Spheres


def to_spheres(cloud: Cloud, options: CloudOptions | None = None,
               announce: Callable[[str], None] | None = None) -> SphereSet:
    """The spheres of ``cloud`` under ``options``: subsample, normalize, radius, coloring.

    ``announce`` receives one-line notes (for example that a file without colors is colored
    by position). Raises :class:`InputError` naming the cloud's source.
    """
    options = options or CloudOptions()
    source = cloud.source
    if len(cloud) == 0:
        raise InputError(f"{source}: no points")
    if options.max_points is not None and len(cloud) > options.max_points:
        rng = np.random.default_rng(options.seed)
        cloud = cloud.subset(np.sort(rng.choice(len(cloud), options.max_points, replace=False)))
    points = np.asarray(cloud.points, dtype=np.float64)
    radii = None if cloud.radii is None else np.asarray(cloud.radii, dtype=np.float64)
    if options.normalize:
        lo, hi = points.min(axis=0), points.max(axis=0)
        side = float((hi - lo).max())
        scale = 1.0 / side if side > 0 else 1.0
        points = (points - (lo + hi) / 2) * scale
        if radii is not None:
            radii = radii * scale
    if options.point_radius is not None:
        radii = np.full(len(points), float(options.point_radius))
    elif radii is None:
        radii = np.full(len(points), automatic_radius(points, options.radius_fraction, source))
    colors = _coloring(cloud, points, options, announce)
    return SphereSet(points, radii, colors).validate(source)


def load_spheres(path, options: CloudOptions | None = None,
                 announce: Callable[[str], None] | None = None) -> list[SphereSet]:
    """:func:`load_cloud` then :func:`to_spheres` for each cloud of the file."""
    return [to_spheres(c, options, announce) for c in load_cloud(path)]


def automatic_radius(points: np.ndarray, fraction: float = 0.5, source: str = "cloud") -> float:
    """``fraction`` times the median distance from each point to its nearest other point
    (duplicate points, at distance 0, are left out of the median)."""
    from scipy.spatial import cKDTree

    if len(points) < 2:
        raise InputError(f"{source}: cannot size spheres automatically from a single point; "
                         "give a point radius")
    distances, _ = cKDTree(points).query(points, k=2)
    nearest = distances[:, 1]
    nearest = nearest[nearest > 0]
    if nearest.size == 0:
        raise InputError(f"{source}: cannot size spheres automatically: all points coincide; "
                         "give a point radius")
    return float(fraction * np.median(nearest))


def _coloring(cloud, points, options, announce) -> np.ndarray:
    by = options.color_by
    if by == "file":
        if cloud.colors is not None:
            return np.asarray(cloud.colors, dtype=np.float32)
        if announce is not None:
            announce(f"{cloud.source}: the file has no colors; coloring by position")
        by = "position"
    if by == "position":
        return _unit(points).astype(np.float32)
    if by == "color":
        return np.broadcast_to(np.asarray(options.color, dtype=np.float32), points.shape)
    if by == "height":
        values = points[:, 1 if options.up == "y" else 2]
    else:
        name = options.property_name
        if name not in cloud.properties:
            have = ", ".join(sorted(cloud.properties)) or "none"
            raise InputError(f"{cloud.source}: no property {name!r} to color by "
                             f"(properties: {have})")
        values = np.asarray(cloud.properties[name], dtype=np.float64)
    cmap = _colormap(options.colormap)
    rgb = np.asarray(cmap(_unit(values[:, None])[:, 0]), dtype=np.float64)[:, :3]
    return _srgb_to_linear(rgb).astype(np.float32)


def _colormap(name):
    import matplotlib

    try:
        return matplotlib.colormaps[name]
    except (KeyError, TypeError, ValueError):
        known = ", ".join(c for c in ("viridis", "plasma", "inferno", "magma", "cividis",
                                      "turbo", "coolwarm", "gray") if c in matplotlib.colormaps)
        raise InputError(f"unknown colormap {name!r} (for example: {known}; any matplotlib "
                         "colormap name)") from None


# ---------------------------------------------------------------------------------------------
# Helpers


def _unit(values: np.ndarray) -> np.ndarray:
    """Each column of ``values`` (N, k) scaled to [0, 1] over its range (0.5 where constant)."""
    lo, hi = np.nanmin(values, axis=0), np.nanmax(values, axis=0)
    span = hi - lo
    safe = np.where(span > 0, span, 1.0)
    return np.where(span > 0, (values - lo) / safe, 0.5).clip(0, 1)


def _radii_and_normals(columns: dict, used: set, where):
    """A ``radius`` (or ``scale``) column ``(N,)`` and ``nx ny nz`` normals ``(N, 3)`` from
    ``columns`` when present and not ``used`` yet (None each otherwise); marks them used."""
    radius = next((p for p in ("radius", "scale") if p in columns and p not in used), None)
    radii = None
    if radius is not None:
        radii = columns[radius]
        _check_positive(radii, where)
        used.add(radius)
    normals = None
    axes = {"nx", "ny", "nz"}
    if axes <= set(columns) and not used & axes:
        normals = np.column_stack([columns["nx"], columns["ny"], columns["nz"]])
        used |= axes
    return radii, normals


def _check_finite(points, where, what):
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{where(i)}{what} is not finite: {_fmt(points[i])}")


def _check_positive(radii, where):
    bad = ~(np.isfinite(radii) & (radii > 0))
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{where(i)}radius must be > 0, got {radii[i]:g}")


def _check_unit(rgb, where, what):
    bad = ~(np.isfinite(rgb) & (rgb >= 0) & (rgb <= 1)).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad.reshape(-1)))
        raise InputError(f"{where(i)}{what} outside [0, 1]: {_fmt(rgb.reshape(-1, 3)[i])}")


def _file_colors(rgb, where) -> np.ndarray:
    """Colors given as numbers: floats in [0, 1] are linear; if any is > 1, 0-255 sRGB."""
    flat = rgb.reshape(-1, 3)
    bad = ~(np.isfinite(flat) & (flat >= 0)).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{where(i)}color must be finite and >= 0: {_fmt(flat[i])}")
    if flat.max() > 1:
        over = (flat > 255).any(axis=1)
        if over.any():
            i = int(np.argmax(over))
            raise InputError(f"{where(i)}color above 255: {_fmt(flat[i])}")
        return _srgb_to_linear(rgb / 255.0)
    return rgb


def _numeric(name, array) -> np.ndarray:
    if not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)
            or array.dtype == np.bool_):
        raise InputError(f"{name}: expected a numeric array, got dtype {array.dtype}")
    return array


def _row(i, n, batch):
    return f"{i // n}, {i % n}" if batch else f"{i}"


def _text_error(name, text, skip, delimiter, width) -> InputError:
    """The error for text columns that did not parse (the error path: line by line)."""
    for number, line in enumerate(text.splitlines()[skip:], start=skip + 1):
        stripped = line.split("#", 1)[0].strip()
        if not stripped:
            continue
        words = [w.strip() for w in (stripped.split(",") if delimiter else stripped.split())]
        bad = next((w for w in words if not _is_float(w)), None)
        if bad is not None:
            return located(name, number, f"{bad!r} is not a number")
        if len(words) != width:
            return located(name, number, f"expected {width} columns, found {len(words)}")
    return InputError(f"{name}: could not read the columns")


def _data_line(text, skip, row) -> int:
    """The 1-based file line of data row ``row`` (the error path: line by line)."""
    seen = -1
    for number, line in enumerate(text.splitlines()[skip:], start=skip + 1):
        if line.split("#", 1)[0].strip():
            seen += 1
            if seen == row:
                return number
    return skip + row + 1


def _is_float(token: str) -> bool:
    try:
        float(token)
        return True
    except ValueError:
        return False


def _is_number(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def _fmt(values) -> str:
    return "(" + ", ".join(f"{v:g}" for v in np.asarray(values).reshape(-1)) + ")"


def _f32(colors):
    return None if colors is None else np.ascontiguousarray(colors, dtype=np.float32)
