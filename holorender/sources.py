"""Any input file as spheres: sphere files are read, objects are spherized on the way.

=====================  ==========================================================
``.scf``               spheres (holorender's scene file)
``.ply``               a mesh when it has faces; spheres when its vertices have a radius and
                       colors (holorender's sphere PLY); else a point cloud
``.npy .npz .xyz .txt  point clouds, one sphere per point (a ``(B, N, 3)`` array: B clouds)
.csv .las .laz``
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
from .pointcloud import CloudOptions
from .pointcloud import EXTENSIONS as CLOUD_EXTENSIONS
from .pointcloud import load_cloud, to_spheres
from .spheres import SphereSet
from .spherize import SpherizeOptions, spherize_mesh, spherize_primitives, spherize_triangles

SPHERE_EXTENSIONS = (".scf",)
OBJECT_EXTENSIONS = (".tfo", ".iof") + MESH_EXTENSIONS
SOURCE_EXTENSIONS = tuple(dict.fromkeys(SPHERE_EXTENSIONS + OBJECT_EXTENSIONS + CLOUD_EXTENSIONS))


def is_object_file(path) -> bool:
    """Whether ``path`` holds objects to spherize (rather than spheres)."""
    ext = Path(path).suffix.lower()
    if ext == ".ply":
        return ply_has_faces(path)
    return ext in OBJECT_EXTENSIONS


def is_cloud_file(path) -> bool:
    """Whether ``path`` holds a point cloud (rather than spheres or objects)."""
    ext = Path(path).suffix.lower()
    if ext == ".ply":
        return not is_object_file(path) and not _sphere_ply(path)
    return ext in CLOUD_EXTENSIONS


def load_source(path, options: SpherizeOptions | None = None, announce=None,
                cloud_options: CloudOptions | None = None) -> SphereSet:
    """The spheres of a source file holding one set (see :func:`load_sources`)."""
    sets = load_sources(path, options, announce, cloud_options)
    if len(sets) != 1:
        raise InputError(f"{os.fspath(path)}: holds a batch of {len(sets)} point clouds; "
                         "render it with --out-dir (one image each)")
    return sets[0]


def load_sources(path, options: SpherizeOptions | None = None, announce=None,
                 cloud_options: CloudOptions | None = None,
                 index: int | None = None) -> list[SphereSet]:
    """The sphere sets of any source file (see the module docstring): one, or one per
    cloud of a batch (only cloud ``index`` when given). Objects are spherized with
    ``options``, point clouds sized and colored with ``cloud_options`` (defaults when None).
    Raises :class:`InputError` for bad input."""
    name = os.fspath(path)
    ext = Path(name).suffix.lower()
    if ext not in SOURCE_EXTENSIONS:
        raise InputError(f"{name}: unknown source type '{ext}' (expected "
                         + ", ".join(SOURCE_EXTENSIONS) + ", or a .toml scene file)")
    if is_cloud_file(name):
        clouds = load_cloud(name)
        return [to_spheres(c, cloud_options, announce)
                for c in (clouds if index is None else clouds[index:index + 1])]
    return [_load_one(name, ext, options, announce)]


def _sphere_ply(path) -> bool:
    """Whether a PLY's vertices carry a radius and colors (holorender's sphere files)."""
    with open(path, "rb") as f:
        header = f.read(65536).split(b"end_header", 1)[0].decode("ascii", "replace")
    properties = {line.split()[-1] for line in header.splitlines() if line.startswith("property")}
    return bool(properties & {"radius", "scale"}) and {"red", "green", "blue"} <= properties


def _load_one(name, ext, options, announce) -> SphereSet:
    if not is_object_file(name):
        return read_spheres(name)
    options = options or SpherizeOptions()
    if ext == ".tfo":
        return spherize_primitives(read_tfo(name), options, name, announce)
    if ext == ".iof":
        return spherize_triangles(*read_iof(name), options, name, announce)
    return spherize_mesh(read_mesh(name), options, name, announce)
