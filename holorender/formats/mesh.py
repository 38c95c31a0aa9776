"""Mesh files by extension: ``.off`` by holorender's own reader, the rest through trimesh.

``.off`` goes to :func:`~.off.read_off` (the whole Geomview format, binary included, which
trimesh reads only in part). ``.obj``, ``.ply``, ``.stl``, ``.glb`` and ``.gltf`` are read by
trimesh (``trimesh.load(path, force="mesh", process=False)``: a scene of several geometries
comes back as one mesh, its parts concatenated with their transforms applied). Colors that
trimesh finds (per vertex or per face; 8-bit, so taken as sRGB-encoded) are decoded to linear
RGB floats; textures are not sampled.

``.ply`` is also holorender's sphere point-cloud format (:mod:`.ply`). Which reader a PLY goes
to is the caller's choice: :func:`ply_has_faces` reads only the header to tell.
"""

from __future__ import annotations

import os
import re

import numpy as np

from ..errors import InputError, located
from ..mesh import Mesh
from .off import read_off
from .ply import _srgb_to_linear

TRIMESH_EXTENSIONS = (".obj", ".ply", ".stl", ".glb", ".gltf")
MESH_EXTENSIONS = (".off",) + TRIMESH_EXTENSIONS
_HEADER_LIMIT = 1 << 16
_END_HEADER = re.compile(rb"^end_header[ \t]*\r?$", re.MULTILINE)


def read_mesh(path) -> Mesh:
    """Read a mesh file into a :class:`Mesh`, by extension (see the module docstring).

    Raises :class:`InputError` (one line naming the file) for an unknown extension, a
    missing or unreadable file, a file trimesh cannot parse, or one with no faces.
    """
    name = os.fspath(path)
    ext = os.path.splitext(name)[1].lower()
    if ext == ".off":
        return read_off(name)
    if ext not in TRIMESH_EXTENSIONS:
        raise InputError(f"{name}: unknown mesh file type '{ext}' (expected "
                         + ", ".join(MESH_EXTENSIONS) + ")")
    return _read_trimesh(name)


def ply_has_faces(path) -> bool:
    """Whether the PLY file at ``path`` declares a non-empty ``face`` element (header only).

    Raises :class:`InputError` for a missing or unreadable file or one that is not PLY.
    """
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            head = f.read(_HEADER_LIMIT)
    except OSError as e:
        from .scf import _read_error
        raise _read_error(name, e) from None
    if not head.startswith(b"ply"):
        raise located(name, 1, "not a PLY file (it must start with 'ply')")
    end = _END_HEADER.search(head)
    if end is None:
        raise InputError(f"{name}: PLY header has no 'end_header' line in its first "
                         f"{_HEADER_LIMIT} bytes")
    for line in head[:end.start()].decode("ascii", "replace").splitlines():
        words = line.split()
        if len(words) >= 3 and words[0] == "element" and words[1] in ("face", "tristrips"):
            try:
                if int(words[2]) > 0:
                    return True
            except ValueError:
                continue
    return False


def _read_trimesh(name: str) -> Mesh:
    try:
        import trimesh
    except ImportError:  # pragma: no cover - trimesh is a dependency
        raise InputError(f"{name}: reading this file type needs trimesh "
                         "(pip install trimesh)") from None
    if not os.path.exists(name):
        raise InputError(f"{name}: no such file")
    if os.path.isdir(name):
        raise InputError(f"{name}: is a folder, not a file")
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
    return _srgb_to_linear(np.asarray(rgb8, dtype=np.float64) / 255.0).astype(np.float32)
