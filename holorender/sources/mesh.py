"""Mesh: polygons with optional colors, the input of spherizing (one NumPy array a concern)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError


@dataclass(frozen=True, eq=False)
class Mesh:
    """A polygon mesh in CSR form, so faces of any size need no Python object each.

    Attributes:
        vertices:      float64 ``(V, 3)`` positions, scene units.
        face_sizes:    int64 ``(F,)`` vertex count of each face (>= 3).
        face_indices:  int64 ``(face_sizes.sum(),)`` vertex indices of all faces, in order.
        vertex_colors: float32 ``(V, 3)`` linear RGB in [0, 1], or None.
        face_colors:   float32 ``(F, 3)`` linear RGB in [0, 1], or None.
    """

    vertices: np.ndarray
    face_sizes: np.ndarray
    face_indices: np.ndarray
    vertex_colors: np.ndarray | None = None
    face_colors: np.ndarray | None = None

    def __post_init__(self):
        set_ = lambda name, value: object.__setattr__(self, name, value)
        set_("vertices", np.ascontiguousarray(self.vertices, dtype=np.float64).reshape(-1, 3))
        set_("face_sizes", np.ascontiguousarray(self.face_sizes, dtype=np.int64).reshape(-1))
        set_("face_indices", np.ascontiguousarray(self.face_indices, dtype=np.int64).reshape(-1))
        for name in ("vertex_colors", "face_colors"):
            value = getattr(self, name)
            if value is not None:
                set_(name, np.ascontiguousarray(value, dtype=np.float32).reshape(-1, 3))
        if self.face_sizes.sum() != len(self.face_indices):
            raise InputError(f"mesh: face sizes add up to {self.face_sizes.sum()}, "
                             f"but there are {len(self.face_indices)} indices")

    @classmethod
    def from_triangles(cls, vertices, triangles, vertex_colors=None, face_colors=None) -> "Mesh":
        """A mesh of triangles ``(F, 3)`` int."""
        triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
        return cls(vertices, np.full(len(triangles), 3), triangles.ravel(), vertex_colors,
                   face_colors)

    @property
    def face_starts(self) -> np.ndarray:
        """int64 ``(F,)`` offset of each face's first index in ``face_indices``."""
        return np.concatenate(([0], np.cumsum(self.face_sizes)[:-1])).astype(np.int64)

    def __len__(self) -> int:
        return len(self.face_sizes)

    def __repr__(self) -> str:
        return f"Mesh({len(self.vertices)} vertices, {len(self)} faces)"
