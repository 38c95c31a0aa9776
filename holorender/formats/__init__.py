"""Every file holorender reads, by extension: one registry, :data:`FORMATS`.

=========================  ============  ===============================================
extension                  holds         reader
=========================  ============  ===============================================
``.scf``                   spheres       :func:`.scf.read_scf` (holorender's scene file)
``.ply``                   by header     a mesh with faces (trimesh), holorender's spheres
                                         (vertices with radius and colors), else a point
                                         cloud (:func:`.ply.ply_kind` tells which)
``.off``                   a mesh        :func:`.off.read_off` (all of Geomview's OFF)
``.obj .stl .glb .gltf``   a mesh        :func:`.trimesh_io.read_trimesh`
``.tfo``                   primitives    :func:`.tfo.read_tfo` (the thesis' test objects)
``.iof``                   triangles     :func:`.iof.read_iof` (triangles with normals)
``.npy .npz``              clouds        :func:`.npy.read_numpy` (``(B, N, 3)``: B clouds)
``.xyz .txt .csv``         a cloud       :func:`.xyz.read_columns`
``.las .laz``              a cloud       :func:`.las.read_las`
``.xyz`` of atoms          atoms         :func:`.ase_io.read_xyz_atoms` (an atom count, a
``.extxyz``                              comment, element symbols; :func:`.ase_io.
                                         xyz_holds_atoms` tells it from columns)
``.pdb .ent .mmcif``       atoms         :func:`.pdb.read_macromolecule` (gemmi; each
(and ``.gz``)                            model a frame)
``.cif`` (``.cif.gz``)     by content    PDBx/mmCIF (``_atom_site.`` tags):
                                         :func:`.pdb.read_macromolecule`; a crystal
                                         (``_atom_site_fract_x``): :func:`.ase_io.
                                         read_crystal` (:func:`.pdb.cif_is_macromolecule`)
``.dump .lammpstrj``       atoms         :func:`.lammps.read_dump` (LAMMPS text dumps; each
                                         timestep a frame)
``.gsd``                   atoms         :func:`.gsd_io.read_gsd` (HOOMD-blue; each frame)
``POSCAR CONTCAR .vasp``   atoms         :func:`.ase_io.read_poscar` (also ``POSCAR_x``,
                                         ``x.POSCAR``)
=========================  ============  ===============================================

:func:`read` gives ``(kind, data)``: ``"spheres"`` a :class:`~holorender.core.spheres.SphereSet`,
``"mesh"`` a :class:`~holorender.sources.mesh.Mesh`, ``"primitives"`` a list of
:class:`~.tfo.Primitive`, ``"triangles"`` ``(vertices, normals)`` arrays ``(T, 3, 3)``,
``"clouds"`` a list of :class:`~holorender.sources.pointcloud.Cloud`, ``"atoms"`` an
:class:`~holorender.sources.atoms.AtomFrames` (frames of
:class:`~holorender.sources.atoms.Atoms`, each read when asked for). Which reader a file gets is told by :func:`format_of` from its name (a
``.gz`` ending counts with the extension before it; ``POSCAR`` and ``CONTCAR`` have none)
and, for ``.ply``, ``.xyz`` and ``.cif``, from its first bytes. Sphere files are written by
:func:`save_spheres` (``.scf`` or binary ``.ply``). Nothing here needs the renderer.

Objects of the field's libraries held in memory (``ase.Atoms``, an MDAnalysis ``Universe``,
a ``gemmi.Structure``, an OVITO ``Pipeline``, NumPy arrays) are sources too:
:func:`.memory.memory_source` tells them, and :func:`read` reads one as a file of atoms.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..errors import InputError
from ..core.spheres import SphereSet
from .iof import read_iof
from .las import read_las
from .npy import read_numpy
from .off import read_off
from .ply import ply_kind, read_ply_cloud, read_ply_spheres, write_ply_spheres
from .scf import read_scf, write_scf
from .tfo import read_tfo
from .trimesh_io import read_trimesh
from .ase_io import read_crystal, read_poscar, read_xyz_atoms, xyz_holds_atoms
from .gsd_io import read_gsd
from .lammps import read_dump
from .memory import memory_source
from .pdb import cif_is_macromolecule, read_macromolecule
from .xyz import read_columns

#: trajectories without their atoms, read with a topology (:mod:`.md`, ``--trajectory``)
TRAJECTORIES = (".dcd", ".xtc", ".trr", ".nc", ".ncdf", ".mdcrd")
KINDS = ("spheres", "mesh", "primitives", "triangles", "clouds", "atoms")


@dataclass(frozen=True)
class Format:
    """A file format: what its reader gives (one of :data:`KINDS`) and the reader."""
    kind: str
    read: Callable


def _one(read):
    return lambda path: [read(path)]


FORMATS = {
    ".scf": Format("spheres", read_scf),
    ".off": Format("mesh", read_off),
    **{ext: Format("mesh", read_trimesh) for ext in (".obj", ".stl", ".glb", ".gltf")},
    ".tfo": Format("primitives", read_tfo),
    ".iof": Format("triangles", read_iof),
    ".npy": Format("clouds", read_numpy),
    ".npz": Format("clouds", read_numpy),
    **{ext: Format("clouds", _one(read_columns)) for ext in (".xyz", ".txt", ".csv")},
    ".las": Format("clouds", _one(read_las)),
    ".laz": Format("clouds", _one(read_las)),
    **{ext: Format("atoms", read_macromolecule)
       for ext in (".pdb", ".pdb.gz", ".ent", ".ent.gz", ".mmcif", ".mmcif.gz")},
    ".extxyz": Format("atoms", read_xyz_atoms),
    ".dump": Format("atoms", read_dump),
    ".lammpstrj": Format("atoms", read_dump),
    ".gsd": Format("atoms", read_gsd),
    ".vasp": Format("atoms", read_poscar),
}
# a PLY holds what its header says
PLY_FORMATS = {"mesh": Format("mesh", read_trimesh),
               "spheres": Format("spheres", read_ply_spheres),
               "cloud": Format("clouds", _one(read_ply_cloud))}
# files told apart by content: (what the first bytes say, the format each answer gets)
SNIFFED = {
    ".ply": (ply_kind, PLY_FORMATS),
    ".xyz": (lambda path: "atoms" if xyz_holds_atoms(path) else "cloud",
             {"atoms": Format("atoms", read_xyz_atoms), "cloud": FORMATS[".xyz"]}),
    **{ext: (lambda path: "macromolecule" if cif_is_macromolecule(path) else "crystal",
             {"macromolecule": Format("atoms", read_macromolecule),
              "crystal": Format("atoms", read_crystal)}) for ext in (".cif", ".cif.gz")},
}
POSCAR = Format("atoms", read_poscar)  # VASP's files, by their usual names
EXTENSIONS = tuple(sorted({*FORMATS, *SNIFFED}))
GZIPPED = tuple(ext.removesuffix(".gz") for ext in EXTENSIONS if ext.endswith(".gz"))
SPHERE_WRITERS = {".scf": write_scf, ".ply": write_ply_spheres}


def format_of(path) -> Format:
    """The :class:`Format` of the file at ``path`` (a PLY's header is read to tell);
    :class:`InputError` for an extension holorender does not read."""
    name = os.fspath(path)
    ext = extension(name)
    if ext in SNIFFED:
        kind_of, formats = SNIFFED[ext]
        return formats[kind_of(name)]
    if ext in FORMATS:
        return FORMATS[ext]
    base = Path(name).name.upper()
    if base.startswith(("POSCAR", "CONTCAR")) or base.endswith((".POSCAR", ".CONTCAR")):
        return POSCAR
    if ext in TRAJECTORIES:
        raise InputError(f"{name}: a trajectory holds positions alone: give its topology as "
                         f"the source and this file as --trajectory {name}")
    raise InputError(f"{name}: unknown file type '{ext or '(none)'}' (expected "
                     + ", ".join(e for e in EXTENSIONS if not e.endswith(".gz"))
                     + f" ({' '.join(GZIPPED)} gzipped too), POSCAR or CONTCAR, "
                     "or a .toml scene file)")


def extension(name: str) -> str:
    """The lower-case extension that picks a file's reader: ``.pdb``, and with a ``.gz``
    ending the one before it too (``.cif.gz``); ``""`` for none."""
    path = Path(name)
    ext = path.suffix.lower()
    if ext == ".gz" and Path(path.stem).suffix:
        return Path(path.stem).suffix.lower() + ext
    return ext


def read(path):
    """``(kind, data)`` of the file at ``path`` (see the module docstring), or of atoms held
    in memory (``("atoms", their frames)``, :mod:`.memory`). Everything but sphere files
    is kept for the last few files read (by path, size and time of change), so the clouds
    of one batch, asked for one by one, and a mesh rendered as itself and as its spheres
    (``--as-mesh``, ``--compare``) read their file once."""
    held = memory_source(path)
    if held is not None:
        return "atoms", held.read()
    fmt = format_of(path)
    if fmt.kind == "spheres":  # large, and read once
        return fmt.kind, fmt.read(path)
    name = os.fspath(path)
    try:
        info = os.stat(name)
    except OSError:
        return fmt.kind, fmt.read(name)  # the reader says what is wrong
    data = _kept(name, info.st_size, info.st_mtime_ns)
    return fmt.kind, list(data) if isinstance(data, list) else data  # a list of one's own


@functools.lru_cache(maxsize=4)
def _kept(name: str, size: int, mtime_ns: int):
    return format_of(name).read(name)


def load_spheres(path) -> SphereSet:
    """Read a sphere file (``.scf``, or a ``.ply`` of spheres); :class:`InputError` on any
    problem, also for a file that holds something else (a mesh, a point cloud)."""
    kind, data = read(path)
    if kind != "spheres":
        raise InputError(f"{os.fspath(path)}: holds {_HOLDS[kind]}, not spheres (load it with "
                         "load_scene, or spherize it)")
    return data


_HOLDS = {"mesh": "a mesh", "primitives": "test objects", "triangles": "triangles",
          "clouds": "a point cloud", "atoms": "atoms"}


def save_spheres(path, spheres: SphereSet) -> None:
    """Write ``spheres`` atomically as ``.scf`` or binary ``.ply``, by the extension."""
    name = os.fspath(path)
    ext = Path(name).suffix.lower()
    if ext not in SPHERE_WRITERS:
        raise InputError(f"{name}: spheres are written as .scf or .ply, not '{ext}'")
    SPHERE_WRITERS[ext](name, spheres)
