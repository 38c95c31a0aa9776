"""Sphere files: read and write a :class:`~holorender.spheres.SphereSet` by file extension.

``.scf`` is holorender's text format (:mod:`.scf`), ``.ply`` a PLY point cloud (:mod:`.ply`).
"""

from __future__ import annotations

import os

from ..errors import InputError
from ..spheres import SphereSet
from .ply import read_ply_spheres, write_ply_spheres
from .scf import read_scf, write_scf

_READERS = {".scf": read_scf, ".ply": read_ply_spheres}
_WRITERS = {".scf": write_scf, ".ply": write_ply_spheres}


def _kind(path) -> str:
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext not in _READERS:
        raise InputError(f"{os.fspath(path)}: unknown sphere file type '{ext}' "
                         "(expected .scf or .ply)")
    return ext


def read_spheres(path) -> SphereSet:
    """Read a sphere file (.scf or .ply, by extension); :class:`InputError` on any problem."""
    return _READERS[_kind(path)](path)


def write_spheres(path, spheres: SphereSet) -> None:
    """Write ``spheres`` atomically as .scf or binary .ply, chosen by the extension of ``path``."""
    _WRITERS[_kind(path)](path, spheres)


__all__ = ["read_spheres", "write_spheres", "read_scf", "write_scf",
           "read_ply_spheres", "write_ply_spheres"]
