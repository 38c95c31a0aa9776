"""Any input file as spheres: sphere files are read, objects are spherized on the way.

=====================  ==========================================================
``.scf``               spheres (holorender's scene file)
``.ply``               spheres when it has no faces (a point cloud of spheres), else a mesh
``.tfo``               test-object primitives, spherized
``.iof``               triangles with normals, spherized
``.off .obj .stl ...`` meshes, spherized
=====================  ==========================================================
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import InputError
from .formats import read_spheres
from .formats.iof import read_iof
from .formats.mesh import MESH_EXTENSIONS, ply_has_faces, read_mesh
from .formats.tfo import read_tfo
from .spheres import SphereSet
from .spherize import SpherizeOptions, spherize_mesh, spherize_primitives, spherize_triangles

SPHERE_EXTENSIONS = (".scf",)
OBJECT_EXTENSIONS = (".tfo", ".iof") + MESH_EXTENSIONS
SOURCE_EXTENSIONS = SPHERE_EXTENSIONS + OBJECT_EXTENSIONS


def is_object_file(path) -> bool:
    """Whether ``path`` holds objects to spherize (rather than spheres)."""
    ext = Path(path).suffix.lower()
    if ext == ".ply":
        return ply_has_faces(path)
    return ext in OBJECT_EXTENSIONS


def load_source(path, options: SpherizeOptions | None = None, announce=None) -> SphereSet:
    """The spheres of any source file (see the module docstring); objects are spherized
    with ``options`` (defaults when None). Raises :class:`InputError` for bad input."""
    name = os.fspath(path)
    ext = Path(name).suffix.lower()
    if ext not in SOURCE_EXTENSIONS:
        raise InputError(f"{name}: unknown source type '{ext}' (expected "
                         + ", ".join(SOURCE_EXTENSIONS) + ", or a .toml scene file)")
    if not is_object_file(name):
        return read_spheres(name)
    options = options or SpherizeOptions()
    if ext == ".tfo":
        return spherize_primitives(read_tfo(name), options, name, announce)
    if ext == ".iof":
        return spherize_triangles(*read_iof(name), options, name, announce)
    return spherize_mesh(read_mesh(name), options, name, announce)
