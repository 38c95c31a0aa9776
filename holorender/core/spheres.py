"""The SphereSet: the one data type that flows through holorender's pipeline."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .config import MATERIALS

# the per-sphere parameters of a principled material, and what one not given is when
# another is
MATERIAL_DEFAULTS = {"roughness": 0.5, "metallic": 0.0, "transmission": 0.0}
# the table the per-sphere ``material`` index names: the --material presets, then
# ``principled`` (the sphere's own roughness, metallic and transmission)
MATERIAL_PRESETS = (*MATERIALS, "principled")
PRINCIPLED = MATERIAL_PRESETS.index("principled")


@dataclass(frozen=True, eq=False)
class SphereSet:
    """N spheres as three NumPy arrays (never a Python object per sphere).

    Attributes:
        centers: float32 ``(N, 3)`` sphere centers, scene units.
        radii:   float32 ``(N,)`` radii, scene units, all > 0.
        colors:  float32 ``(N, 3)`` linear RGB in [0, 1].
        emission: float32 ``(N, 3)`` radiance each sphere emits, linear RGB >= 0, or None
            (none emits; the holodeck look makes every sphere emit its color instead).
        roughness, metallic, transmission: float32 ``(N,)`` in [0, 1] each, or None: the
            parameters of a ``principled`` material (Mitsuba's, the sphere's color its base
            color), the others then 0.5, 0 and 0 (:data:`MATERIAL_DEFAULTS`). Without a
            ``material`` index every sphere is principled when any is given.
        opacity: float32 ``(N,)`` in [0, 1], or None (1): the share of the rays that meet a
            sphere that it stops; the others pass it untouched (a thin transparency, as
            Mitsuba's ``mask``, over the whole sphere: the light it lets through is
            ``1 - opacity``, whatever its size). 0 and 1 cut a sphere out or keep it.
        material: uint8 ``(N,)`` or None: each sphere's preset, an index into
            :data:`MATERIAL_PRESETS` (``matte plastic metal glass paper principled``);
            None: every sphere the ``material`` setting's preset (or principled, above).
    """

    centers: np.ndarray
    radii: np.ndarray
    colors: np.ndarray
    emission: np.ndarray | None = None
    roughness: np.ndarray | None = None
    metallic: np.ndarray | None = None
    transmission: np.ndarray | None = None
    opacity: np.ndarray | None = None
    material: np.ndarray | None = None

    def __post_init__(self):
        centers = np.ascontiguousarray(self.centers, dtype=np.float32).reshape(-1, 3)
        radii = np.ascontiguousarray(self.radii, dtype=np.float32).reshape(-1)
        colors = np.ascontiguousarray(self.colors, dtype=np.float32).reshape(-1, 3)
        if not (len(centers) == len(radii) == len(colors)):
            raise InputError(
                f"sphere arrays disagree in length: {len(centers)} centers, "
                f"{len(radii)} radii, {len(colors)} colors")
        object.__setattr__(self, "centers", centers)
        object.__setattr__(self, "radii", radii)
        object.__setattr__(self, "colors", colors)
        if self.emission is not None:
            emission = np.ascontiguousarray(self.emission, dtype=np.float32).reshape(-1, 3)
            if len(emission) != len(radii):
                raise InputError(f"sphere arrays disagree in length: {len(radii)} spheres, "
                                 f"{len(emission)} emissions")
            object.__setattr__(self, "emission", emission)
        for name, dtype in PER_SPHERE.items():
            values = getattr(self, name)
            if values is not None:
                if dtype == np.uint8:
                    values = _indices(values)
                values = np.ascontiguousarray(values, dtype=dtype).reshape(-1)
                if len(values) != len(radii):
                    raise InputError(f"sphere arrays disagree in length: {len(radii)} "
                                     f"spheres, {len(values)} {name} values")
                object.__setattr__(self, name, values)

    def parameter(self, name: str) -> np.ndarray:
        """The per-sphere principled parameter ``name`` ``(N,)``, its default where not
        given."""
        values = getattr(self, name)
        return (np.full(len(self), MATERIAL_DEFAULTS[name], np.float32) if values is None
                else values)

    def presets(self, preset: str) -> np.ndarray:
        """Each sphere's preset, an index ``(N,)`` into :data:`MATERIAL_PRESETS`: its
        ``material``; else principled for spheres with parameters of their own, else
        ``preset`` (the ``material`` setting's) for every sphere."""
        if self.material is not None:
            return self.material
        own = any(getattr(self, name) is not None for name in MATERIAL_DEFAULTS)
        return np.full(len(self), PRINCIPLED if own else MATERIAL_PRESETS.index(preset),
                       np.uint8)

    def take(self, indices: np.ndarray) -> "SphereSet":
        """The spheres ``indices`` ``(M,)``, in that order, with all their arrays."""
        # (np.take: a fancy index of the (N, 3) arrays costs 4x more)
        return dataclasses.replace(self, **{f.name: np.take(getattr(self, f.name), indices, 0)
                                            for f in dataclasses.fields(self)
                                            if getattr(self, f.name) is not None})

    def replace(self, **arrays) -> "SphereSet":
        """A copy with these arrays replaced (``None`` drops an optional one)."""
        return dataclasses.replace(self, **arrays)

    def __len__(self) -> int:
        return len(self.radii)

    def __repr__(self) -> str:
        return f"SphereSet({len(self)} spheres)"

    @functools.cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds of the spheres' surfaces: ``(lo (3,), hi (3,))``, found once
        (a set's arrays are not changed in place: :meth:`replace` makes another set)."""
        return surface_bounds(self.centers, self.radii)

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """A sphere enclosing every sphere: ``(center (3,), radius)``, centered on the bounds."""
        return enclosing_sphere(self.centers, self.radii, *self.bounds)

    def validate(self, source: str = "spheres") -> "SphereSet":
        """Raise :class:`InputError` naming ``source`` and the first bad sphere (0-based)."""
        if len(self) == 0:
            raise InputError(f"{source}: no spheres")
        # (check, what): a check is a whole-array reduction that passes good arrays
        # without a mask of N; the mask, to name the first bad sphere, only where it fails
        checks = [(_within(self.centers), "center is not finite"),
                  (_within(self.radii), "radius is not finite"),
                  (_within(self.radii, low=0, open_low=True), "radius must be > 0"),
                  (_within(self.colors), "color is not finite"),
                  (_within(self.colors, 0, 1), "color outside [0, 1]")]
        if self.emission is not None:
            checks += [(_within(self.emission), "emission is not finite"),
                       (_within(self.emission, low=0), "emission must be >= 0")]
        for name in (*MATERIAL_DEFAULTS, "opacity"):
            values = getattr(self, name)
            if values is not None:
                checks.append((_within(values, 0, 1), f"{name} outside [0, 1]"))
        if self.material is not None:
            checks.append((_within(self.material, high=len(MATERIAL_PRESETS) - 1),
                           f"material must be an index 0 to {len(MATERIAL_PRESETS) - 1} "
                           f"({' '.join(MATERIAL_PRESETS)})"))
        for bad, what in checks:
            if bad is not None:
                raise InputError(f"{source}: sphere {bad}: {what}")
        return self


CHUNK = 1 << 16  # spheres a reduction takes at a time: its temporaries stay in the caches


def surface_bounds(centers: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds ``(lo (3,), hi (3,))`` of the surfaces of the spheres ``centers``
    ``(N, 3)``, ``radii`` ``(N,)`` (any float arrays, views too), in their type. A chunk and
    an axis at a time: no temporary of N, and no reduction across the rows of an ``(N, 3)``
    array, which NumPy does a row at a time (at 10M spheres: 0.8 s -> 0.03 s)."""
    if len(radii) == 0:
        raise ValueError("the bounds of no spheres")
    lows, highs = [], []
    for start in range(0, len(radii), CHUNK):
        c, r = centers[start:start + CHUNK], radii[start:start + CHUNK]
        lows.append([(c[:, k] - r).min() for k in range(3)])
        highs.append([(c[:, k] + r).max() for k in range(3)])
    return np.min(lows, axis=0).astype(centers.dtype), np.max(highs, axis=0).astype(centers.dtype)


def enclosing_sphere(centers: np.ndarray, radii: np.ndarray, lo: np.ndarray,
                     hi: np.ndarray) -> tuple[np.ndarray, float]:
    """A sphere ``(center (3,) float64, radius)`` centered on the bounds ``lo``, ``hi`` of
    the spheres ``centers`` ``(N, 3)``, ``radii`` ``(N,)`` that encloses them all, a chunk at a
    time, in the arrays' type (the sums of squares as ``np.linalg.norm`` adds them)."""
    center = (lo + hi) / 2
    reach = 0.0
    for start in range(0, len(radii), CHUNK):
        c = centers[start:start + CHUNK]
        d = [c[:, k] - center[k] for k in range(3)]
        distance = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        reach = max(reach, float((distance + radii[start:start + CHUNK]).max()))
    return center.astype(np.float64), reach


def _within(values: np.ndarray, low=-np.inf, high=np.inf, open_low: bool = False):
    """The first row of ``values`` ``(N,)`` or ``(N, k)`` with a value that is not finite
    or outside ``[low, high]`` (``(low, high]`` if ``open_low``), or None if there is none.
    NaN and inf show in the minimum or maximum: good arrays cost two reductions."""
    lo, hi = values.min(), values.max()  # (validate has spheres: never empty)
    if (lo > low if open_low else lo >= low) and hi <= high and np.isfinite(lo) \
            and np.isfinite(hi):
        return None
    good = np.isfinite(values) & (values <= high) & ((values > low) if open_low
                                                     else (values >= low))
    return int(np.argmin(good.reshape(len(values), -1).all(axis=1)))


# the optional per-sphere arrays of one value a sphere, and their types
PER_SPHERE = {"roughness": np.float32, "metallic": np.float32, "transmission": np.float32,
              "opacity": np.float32, "material": np.uint8}


def _indices(values) -> np.ndarray:
    """Material indices as uint8, a value that is no whole number 0..254 (as a file's float
    column may hold) as 255, which :meth:`SphereSet.validate` refuses, naming the source."""
    values = np.asarray(values)
    if values.dtype == np.uint8:
        return values
    with np.errstate(invalid="ignore"):
        good = (values == np.round(values)) & (values >= 0) & (values < 255)
    return np.where(good, values, 255).astype(np.uint8)
