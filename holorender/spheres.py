"""The SphereSet: the one data type that flows through holorender's pipeline."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError

# the per-sphere material parameters, and what one not given is when another is
MATERIAL_DEFAULTS = {"roughness": 0.5, "metallic": 0.0, "transmission": 0.0}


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
            spheres' own material (Mitsuba's ``principled``: a sphere's color its base
            color); any given replaces the ``material`` preset for every sphere, the others
            then 0.5, 0 and 0 (:data:`MATERIAL_DEFAULTS`).
    """

    centers: np.ndarray
    radii: np.ndarray
    colors: np.ndarray
    emission: np.ndarray | None = None
    roughness: np.ndarray | None = None
    metallic: np.ndarray | None = None
    transmission: np.ndarray | None = None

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
        for name in MATERIAL_DEFAULTS:
            values = getattr(self, name)
            if values is not None:
                values = np.ascontiguousarray(values, dtype=np.float32).reshape(-1)
                if len(values) != len(radii):
                    raise InputError(f"sphere arrays disagree in length: {len(radii)} "
                                     f"spheres, {len(values)} {name} values")
                object.__setattr__(self, name, values)

    @property
    def has_materials(self) -> bool:
        """Whether the spheres carry material parameters of their own."""
        return any(getattr(self, name) is not None for name in MATERIAL_DEFAULTS)

    def material(self, name: str) -> np.ndarray:
        """The per-sphere ``name`` parameter ``(N,)``, its default where not given."""
        values = getattr(self, name)
        return (np.full(len(self), MATERIAL_DEFAULTS[name], np.float32) if values is None
                else values)

    def __len__(self) -> int:
        return len(self.radii)

    def __repr__(self) -> str:
        return f"SphereSet({len(self)} spheres)"

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds of the spheres' surfaces: ``(lo (3,), hi (3,))``."""
        r = self.radii[:, None]
        return (self.centers - r).min(axis=0), (self.centers + r).max(axis=0)

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """A sphere enclosing every sphere: ``(center (3,), radius)``, centered on the bounds."""
        lo, hi = self.bounds
        center = (lo + hi) / 2
        reach = np.linalg.norm(self.centers - center, axis=1) + self.radii
        return center.astype(np.float64), float(reach.max())

    def validate(self, source: str = "spheres") -> "SphereSet":
        """Raise :class:`InputError` naming ``source`` and the first bad sphere (0-based)."""
        if len(self) == 0:
            raise InputError(f"{source}: no spheres")
        checks = (
            (~np.isfinite(self.centers).all(axis=1), "center is not finite"),
            (~np.isfinite(self.radii), "radius is not finite"),
            (~(self.radii > 0), "radius must be > 0"),
            (~np.isfinite(self.colors).all(axis=1), "color is not finite"),
            (((self.colors < 0) | (self.colors > 1)).any(axis=1), "color outside [0, 1]"),
        )
        if self.emission is not None:
            checks += ((~np.isfinite(self.emission).all(axis=1), "emission is not finite"),
                       ((self.emission < 0).any(axis=1), "emission must be >= 0"))
        for name in MATERIAL_DEFAULTS:
            values = getattr(self, name)
            if values is not None:
                checks += ((~((values >= 0) & (values <= 1))), f"{name} outside [0, 1]"),
        for bad, what in checks:
            if bad.any():
                i = int(np.argmax(bad))
                raise InputError(f"{source}: sphere {i}: {what}")
        return self
