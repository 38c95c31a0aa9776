"""Meshes read through trimesh: ``.obj``, ``.ply`` (with faces), ``.stl``, ``.glb``, ``.gltf``.

``trimesh.load(path, force="mesh", process=False)``: a scene of several geometries comes back
as one mesh, its parts concatenated with their transforms applied. Colors that trimesh finds
(per vertex or per face; 8-bit, so taken as sRGB-encoded) are decoded to linear RGB floats;
textures are not sampled. ``.off`` has a reader of its own (:mod:`.off`): trimesh reads only
part of that format.
"""

from __future__ import annotations

import os

import numpy as np

from ..core.colors import srgb_to_linear
from ..errors import InputError
from ..sources.mesh import Mesh

EXTENSIONS = (".obj", ".ply", ".stl", ".glb", ".gltf")


def read_trimesh(path) -> Mesh:
    """Read a mesh file through trimesh into a :class:`Mesh`.

    Raises :class:`InputError` (one line naming the file) for a missing file, one trimesh
    cannot parse, or one with no faces.
    """
    name = os.fspath(path)
    if not os.path.exists(name):
        raise InputError(f"{name}: no such file")
    if os.path.isdir(name):
        raise InputError(f"{name}: is a folder, not a file")
    import trimesh  # about a second to import: only when a mesh is read

    try:
        loaded = trimesh.load(name, force="mesh", process=False)
    except Exception as e:  # trimesh raises anything from KeyError to struct.error
        message = " ".join(str(e).split()) or type(e).__name__
        if len(message) > 160:
            message = message[:160] + "..."
        raise InputError(f"{name}: cannot read as a mesh: {message}") from None
    faces = getattr(loaded, "faces", None)
    vertices = getattr(loaded, "vertices", None)
    if vertices is None or faces is None or len(faces) == 0:
        raise InputError(f"{name}: has no faces (a point cloud? sphere .ply files are read "
                         "as spheres, not as meshes)")
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if not np.isfinite(vertices).all():
        raise InputError(f"{name}: NaN or infinity in vertex "
                         f"{int(np.argmin(np.isfinite(vertices).all(axis=1)))}")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise InputError(f"{name}: a face index is out of range "
                         f"(there are {len(vertices)} vertices)")
    vertex_colors, face_colors = _colors_of(loaded, len(vertices), len(faces))
    return Mesh.from_triangles(vertices, faces, vertex_colors, face_colors)


def _colors_of(mesh, nv: int, nf: int):
    """(vertex_colors, face_colors) as linear float32, or None, from a trimesh mesh's visual."""
    visual = getattr(mesh, "visual", None)
    kind = getattr(visual, "kind", None)
    if kind == "vertex":
        rgb = np.asarray(visual.vertex_colors)[:, :3]
        if len(rgb) == nv:
            return _linear(rgb), None
    elif kind == "face":
        rgb = np.asarray(visual.face_colors)[:, :3]
        if len(rgb) == nf:
            return None, _linear(rgb)
    return None, None


def _linear(rgb8: np.ndarray) -> np.ndarray:
    return srgb_to_linear(np.asarray(rgb8, dtype=np.float64) / 255.0).astype(np.float32)
