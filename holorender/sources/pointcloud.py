"""Point clouds as sphere sets: one sphere per point, sized, placed and colored.

The readers (:mod:`holorender.formats`: PLY, NumPy, text columns, LAS) give a list of
:class:`Cloud` (a ``(B, N, 3)`` array gives B of them): float64 points, and whatever the file
has of colors (linear RGB), radii, normals and named scalar properties. :func:`to_spheres`
turns one into spheres under :class:`CloudOptions`, each step vectorized (no Python loop per
point): subsampling (``max_points``, seeded), ``normalize`` (bounding box centered at 0,
longest side 1), the radius (``point_radius``, else the file's radii, else
``radius_fraction`` times the median nearest-neighbour distance), and the coloring
(``color_by``).

Colors: colormap colors are sRGB-encoded (they are display colors), so they are decoded to
linear: the rendered image then shows matplotlib's colors. ``position`` coloring and
``color`` are linear values as given (``position`` is the classic Mitsuba "RGB from XYZ" look).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, ClassVar

import numpy as np

from ..core.colors import srgb_to_linear
from ..core.config import RGB, Boolean, Check, Choice, Number, Optional, Options, Pairs, Text, \
    Whole, setting
from ..errors import InputError
from ..core.spheres import SphereSet

COLOR_BY = ("file", "position", "height", "property", "color")
# what a cloud's properties can set (--map): the spheres' material parameters and emission
MAPPABLE = ("roughness", "metallic", "transmission", "opacity", "emission", "material")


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


class Colormap(Check):
    """A matplotlib colormap's name (matplotlib is imported to check it, but for the
    :data:`BUILT_IN` ones: every scene's settings are checked, and the import takes half a
    second)."""

    what = "a matplotlib colormap name (viridis, plasma, magma, turbo, gray, ...)"

    def __call__(self, value):
        if not isinstance(value, str) or (value not in BUILT_IN and _colormap(value) is None):
            self.refuse(value)
        return value


#: colormaps every matplotlib since 3.4 has (the defaults among them)
BUILT_IN = ("viridis", "plasma", "inferno", "magma", "cividis", "turbo", "coolwarm", "gray")


#: ``PARAM=PROP,...`` (or a table ``{PARAM = "PROP"}``): sphere parameters each set from a
#: property of the points, as a tuple of ``(param, prop)`` pairs.
PROPERTY_MAP = Pairs(Text(), "PARAM=PROP pairs, PARAM one of " + ", ".join(MAPPABLE)
                     + " (roughness=intensity,emission=temperature)", MAPPABLE)


@dataclass(frozen=True)
class CloudOptions(Options):
    """How a :class:`Cloud` becomes spheres (a scene file's ``[cloud]`` table).

    ``point_radius`` is in normalized units when ``normalize`` is set.
    """

    KIND: ClassVar[str] = "cloud "

    point_radius: float | None = setting(
        None, Optional(Number(positive=True)), "every point's sphere radius", "cloud",
        shown="the file's, else half the median nearest-neighbour distance")
    radius_fraction: float = setting(
        0.5, Number(positive=True), "the automatic radius as a fraction of the median "
        "nearest-neighbour distance", "cloud", flag=False)
    normalize: bool = setting(False, Boolean(),
                              "center the cloud and scale it to a unit box, as paper figures do",
                              "cloud")
    max_points: int | None = setting(None, Optional(Whole(1)),
                                     "subsample (seeded, reproducible) to this many", "cloud",
                                     shown="all")
    seed: int = setting(0, Whole(0), "the subsampling seed", "cloud")
    color_by: str = setting("file", Choice(COLOR_BY),
                            "file (the file's colors, else position), position (RGB from XYZ), "
                            "height, property, or color (--color)", "cloud")
    colormap: str = setting("viridis", Colormap(), "matplotlib colormap for height and property",
                            "cloud")
    property_name: str | None = setting(None, Optional(Text()),
                                        "the scalar property --color-by property uses", "cloud",
                                        key="property", shown="none")
    color: tuple = setting((0.8, 0.8, 0.8), RGB, "every point's color for --color-by color",
                           "cloud", metavar="R,G,B")
    map: tuple = setting((), PROPERTY_MAP,
                         "set sphere parameters from point properties, each scaled to "
                         "[0, 1] over its range (material: the preset index as it is): "
                         "roughness, metallic, transmission, opacity, emission, material",
                         "cloud", metavar="PARAM=PROP,...", shown="none")
    emission_colormap: str | None = setting(
        None, Optional(Colormap()), "with --map emission=PROP: the glow's color from this "
        "matplotlib colormap", "cloud", metavar="NAME", shown="the sphere's color")
    emission_strength: float = setting(1.0, Number(positive=True),
                                       "with --map emission=PROP: the brightest glow's "
                                       "radiance", "cloud", metavar="RADIANCE")
    def __post_init__(self):
        super().__post_init__()
        if self.color_by == "property" and not self.property_name:
            raise InputError("color_by: coloring by property needs a property name (property)")


def to_spheres(cloud: Cloud, options: CloudOptions | None = None,
               announce: Callable[[str], None] | None = None, up: str = "y") -> SphereSet:
    """The spheres of ``cloud`` under ``options``: subsample, normalize, radius, coloring.

    ``announce`` receives one-line notes (for example that a file without colors is colored
    by position); ``up`` is the data's up axis, which ``height`` coloring follows. Raises
    :class:`InputError` naming the cloud's source.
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
    elif sized_by_spacing(cloud, options):
        radii = np.full(len(points), automatic_radius(points, options.radius_fraction, source))
    colors = _coloring(cloud, points, options, announce, up)
    return SphereSet(points, radii, colors, **_mapped(cloud, options, colors)).validate(source)


def sized_by_spacing(cloud: Cloud, options: CloudOptions) -> bool:
    """Whether :func:`to_spheres` sizes the points of ``cloud`` by their spacing (no radius
    in the file, none asked for)."""
    return options.point_radius is None and cloud.radii is None


RADIUS_SAMPLE = 10_000  # points whose nearest neighbours size a large cloud


def automatic_radius(points: np.ndarray, fraction: float = 0.5, source: str = "cloud") -> float:
    """``fraction`` times the median distance from each point to its nearest other point
    (duplicate points, at distance 0, are left out of the median). Past
    :data:`RADIUS_SAMPLE` points the median is that of a fixed (seeded) sample of them,
    each against all the points (:func:`nearest_distances`): within a fraction of a percent
    of the whole median."""
    if len(points) < 2:
        raise InputError(f"{source}: cannot size spheres automatically from a single point; "
                         "give a point radius")
    asked = np.arange(len(points))
    if len(points) > RADIUS_SAMPLE:
        asked = np.random.default_rng(0).choice(len(points), RADIUS_SAMPLE, replace=False)
    nearest = nearest_distances(points, asked)
    nearest = nearest[nearest > 0]
    if nearest.size == 0:
        raise InputError(f"{source}: cannot size spheres automatically: all points coincide; "
                         "give a point radius")
    return float(fraction * np.median(nearest))


CELL_POINTS = 2  # the points nearest_distances' grid would have in a cell of a full box
# ... and in an asked point's cell, at most (a mean: the grid's work and memory grow with the
# sum of those, so a dense cluster beside an even spread is the k-d tree's)
CROWDED = 16
AROUND = np.stack(np.meshgrid(*[[-1, 0, 1]] * 3, indexing="ij"), -1).reshape(-1, 3)


def nearest_distances(points: np.ndarray, asked: np.ndarray) -> np.ndarray:
    """The distance from each of the points ``points[asked]`` (``points`` ``(N, 3)``, N >= 2,
    ``asked`` ``(Q,)`` indices) to its nearest other point, float64 ``(Q,)``, exact (0 where
    it has a duplicate).

    Points that fill their box about evenly (a simulation's box, a crystal, a scan) go on a
    grid of cubic cells that would hold :data:`CELL_POINTS` points each: the points in the
    27 cells around each asked point's are sorted by cell (a counting sort: linear), and
    the nearest of them, if it is within a cell's side, is the nearest of all; the asked
    points whose nearest is farther look again on a grid of cells twice the size. 10,000
    asked of 1M random points: 0.16 s, where SciPy's k-d tree took 1.0 s (0.4 of them its
    import). Points crowded into a few of the cells (a surface, far clusters, a dense cluster
    amid a sparse spread: more than :data:`CROWDED` in an asked point's cell, on average) go
    to SciPy's k-d tree."""
    asked = np.asarray(asked)
    # (a column at a time: NumPy reduces the rows of an (N, 3) array one by one)
    lo = np.array([points[:, k].min() for k in range(3)], np.float64)
    side = max(max(float(points[:, k].max()) - lo[k] for k in range(3)), 1e-300)
    level = int(np.clip(np.round(np.log2(len(points) / CELL_POINTS) / 3), 0, 20))
    mine = np.take(points, asked, 0).astype(np.float64)
    nearest = np.full(len(asked), np.inf)
    left = np.arange(len(asked))
    while len(left):
        grid = _Grid(points, lo, side, level, mine[left])
        if len(left) == len(asked) and grid.own.mean() > CROWDED:
            from scipy.spatial import cKDTree  # (0.4 s to import: only for such points)

            # (an unbalanced tree builds 3x faster and answers these queries as fast)
            tree = cKDTree(points, balanced_tree=False, compact_nodes=False)
            return tree.query(mine, k=2)[0][:, 1]
        found = np.concatenate([grid.nearest(points, mine[part], asked[part])
                                for part in np.array_split(left, -(-len(left) // 8192))])
        # nothing nearer than a cell's side lies outside the 27 cells (nor on a grid of
        # one cell, which holds them all)
        done = (found <= grid.side * (1 - 1e-12)) | (level == 0)
        nearest[left[done]] = found[done]
        left, level = left[~done], level - 1
    return nearest


class _Grid:
    """A grid of ``2^level`` cubic cells a side over the box ``lo`` (3,), ``side``, and the
    points in the 27 cells around each of ``near`` ``(M, 3)`` (all, where that is most of
    them) sorted by cell: ``order`` (their rows, cell by cell), ``starts`` (the first of each
    cell's, by cell id, and one more at the end) and ``own`` (how many are in each of
    ``near``'s cells)."""

    def __init__(self, points, lo, side, level, near):
        self.lo, self.size = lo, 1 << level
        self.side, self.scale = side / self.size, self.size / side
        count = self.size ** 3
        ids = np.empty(len(points), np.int32 if count < 1 << 31 else np.int64)
        for start in range(0, len(points), 1 << 16):  # (no (N, 3) temporaries)
            ids[start:start + (1 << 16)] = self._ids(self.cells(points[start:start + (1 << 16)]))
        rows = None
        wanted = (self.cells(near)[:, None, :] + AROUND).reshape(-1, 3)
        if len(wanted) < count // 4:  # few asked points: the points around them alone
            marked = np.zeros(count, bool)
            marked[self._ids(wanted[self._inside(wanted)])] = True
            rows = np.flatnonzero(marked[ids])
            ids = ids[rows]
        # (a stable sort by keys of 16 bits is NumPy's radix sort, linear: by the low 16
        # bits, then the high)
        order = np.argsort((ids & 0xFFFF).astype(np.uint16), kind="stable")
        if count > 1 << 16:
            high = np.take(ids, order) >> 16
            order = np.take(order, np.argsort(high.astype(np.uint16), kind="stable")
                            if count <= 1 << 32 else np.argsort(high, kind="stable"))
        self.order = order if rows is None else np.take(rows, order)
        self.starts = np.zeros(count + 1, np.int64)
        np.cumsum(np.bincount(ids, minlength=count), out=self.starts[1:])
        start, end = self.runs(self.cells(near))
        self.own = end - start

    def cells(self, points):
        """The cells ``(M, 3)`` (int64) of ``points`` ``(M, 3)``."""
        return np.clip(((points - self.lo) * self.scale).astype(np.int64), 0, self.size - 1)

    def _ids(self, cells):
        return (cells[..., 2] * self.size + cells[..., 1]) * self.size + cells[..., 0]

    def _inside(self, cells):
        inside = np.ones(len(cells), bool)
        for k in range(3):  # (a column at a time)
            inside &= (cells[:, k] >= 0) & (cells[:, k] < self.size)
        return inside

    def runs(self, cells):
        """The rows ``(start, end)`` in ``order`` of the points in ``cells`` ``(M, 3)``
        (none for cells outside the grid)."""
        ids = self._ids(np.clip(cells, 0, self.size - 1))
        start, end = self.starts[ids], self.starts[ids + 1]
        outside = ~self._inside(cells)
        end[outside] = start[outside]
        return start, end

    def nearest(self, points, mine, asked) -> np.ndarray:
        """The distance from each of ``mine`` ``(M, 3)`` (the points ``asked`` ``(M,)``) to
        the nearest other point in the 27 cells around its own (inf where none is)."""
        start, end = self.runs((self.cells(mine)[:, None, :] + AROUND).reshape(-1, 3))
        counts = end - start
        owner = np.repeat(np.repeat(np.arange(len(mine)), 27), counts)  # (ascending)
        which = np.take(self.order, np.repeat(start - np.cumsum(counts) + counts, counts)
                        + np.arange(counts.sum()))
        near, far = np.take(points, which, 0).astype(np.float64), np.take(mine, owner, 0)
        d = np.sqrt(sum((near[:, k] - far[:, k]) ** 2 for k in range(3)))
        d[which == np.take(asked, owner)] = np.inf  # (not itself)
        best = np.full(len(mine), np.inf)
        some = np.flatnonzero(np.bincount(owner, minlength=len(mine)))
        if len(some):
            best[some] = np.minimum.reduceat(d, np.searchsorted(owner, some))
        return best


def _coloring(cloud, points, options, announce, up) -> np.ndarray:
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
        values = points[:, 1 if up == "y" else 2]
    else:
        values = _property(cloud, options.property_name, "to color by")
    return colormapped(values, options.colormap).astype(np.float32)


def colormapped(values: np.ndarray, name: str, span: tuple | None = None) -> np.ndarray:
    """float64 ``(N, 3)`` linear RGB: ``values`` ``(N,)`` through the matplotlib colormap
    ``name``, scaled to [0, 1] over ``span`` ``(lo, hi)`` (clipped) or their own range."""
    if span is None:
        unit = _unit(values[:, None])[:, 0]
    else:
        unit = np.clip((values - span[0]) / (span[1] - span[0]), 0, 1)
    return srgb_to_linear(np.asarray(_colormap(name)(unit), dtype=np.float64)[:, :3])


def _mapped(cloud, options, colors) -> dict:
    """The sphere parameters ``options.map`` sets from the cloud's properties, by name."""
    out = {}
    for param, name in options.map:
        values = _property(cloud, name, f"to map to {param}")
        if param == "material":
            out[param] = values
        elif param == "emission":
            glow = _unit(values[:, None])
            if options.emission_colormap is not None:
                out[param] = (glow * colormapped(values, options.emission_colormap)
                              * options.emission_strength)
            else:
                out[param] = glow * colors * options.emission_strength
        else:
            out[param] = _unit(values[:, None])[:, 0]
    return out


def _property(cloud, name: str, why: str) -> np.ndarray:
    """The cloud's property ``name`` (N,) float64; InputError naming the ones it has."""
    if name not in cloud.properties:
        have = ", ".join(sorted(cloud.properties)) or "none"
        raise InputError(f"{cloud.source}: no property {name!r} {why} (properties: {have})")
    return np.asarray(cloud.properties[name], dtype=np.float64)


def _colormap(name: str):
    """matplotlib's colormap ``name``, or None if there is none of that name."""
    import matplotlib  # half a second to import: only when a colormap is named

    return matplotlib.colormaps.get(name)


# ---------------------------------------------------------------------------------------------
# Helpers


def _unit(values: np.ndarray) -> np.ndarray:
    """Each column of ``values`` (N, k) scaled to [0, 1] over its range (0.5 where constant)."""
    lo, hi = np.nanmin(values, axis=0), np.nanmax(values, axis=0)
    span = hi - lo
    safe = np.where(span > 0, span, 1.0)
    return np.where(span > 0, (values - lo) / safe, 0.5).clip(0, 1)
