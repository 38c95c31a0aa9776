"""Sources held in memory: the objects of the field's Python libraries, taken wherever a
file's path is (``hr.render(atoms)``, ``hr.load_scene(universe)``, ``hr.animate(pipeline,
"film")``), each read by its library's own attributes into the
:class:`~holorender.sources.atoms.AtomFrames` a file's reader gives:

=======================================  ==============================================
object                                   frames (read by)
=======================================  ==============================================
``ase.Atoms``; a list of them, an         one; each (:func:`.ase_io.ase_frames`)
``ase.io.Trajectory``
MDAnalysis ``Universe``, ``AtomGroup``   its trajectory's, the current one shown by
                                         default (:func:`.md.group_frames`)
``gemmi.Structure``                      its models (:func:`.pdb.structure_frames`)
OVITO ``DataCollection``, ``Pipeline``   one; each computed (:mod:`.ovito_io`)
NumPy ``(N, 3)`` positions, or a         one; ``(F, N, 3)`` positions: F
mapping of per-atom arrays               (:func:`numpy_frames`)
holorender's own ``Atoms``,              as they are
``AtomFrames``
=======================================  ==============================================

An object is known by its type's module and name (its class's or a base's), never by
importing its library: ``import holorender`` and reading a file load none of them.
:func:`memory_source` makes a :class:`MemorySource` of an object, or says in one line
that it is none of these.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import InputError
from ..sources.atoms import AtomFrames, Atoms
from .ase_io import ase_frames
from .atom_common import check_positions, normal_case, put_column
from .md import group_frames, universe_trajectory
from .ovito_io import data_frames, pipeline_frames
from .pdb import structure_frames

#: What :func:`memory_source` takes, for messages.
TAKEN = ("a file's path, or held in memory an ase.Atoms (a list of them, an "
         "ase.io.Trajectory), an MDAnalysis Universe or AtomGroup, a gemmi.Structure, an "
         "OVITO DataCollection or Pipeline, NumPy positions (N, 3) or a mapping of per-atom "
         "arrays")


@dataclass(frozen=True, eq=False)
class MemorySource:
    """A source held in memory. ``data``: the object; ``name``: how messages name it
    (``ase.Atoms (64 atoms)``); ``stem``: its images' name (``atoms``, a structure's
    ``4e43``); ``read()``: its frames, read from it now."""
    data: object
    name: str
    stem: str
    read: Callable[[], AtomFrames]

    def __str__(self) -> str:
        return self.name


def memory_source(obj) -> MemorySource | None:
    """The :class:`MemorySource` of ``obj``, or None for a file's path (a ``str`` or
    ``os.PathLike``). :class:`InputError` naming its type and what is taken for anything
    else."""
    if isinstance(obj, (str, os.PathLike)):
        return None
    if isinstance(obj, MemorySource):
        return obj
    for test, make in _KINDS:
        if test(obj):
            return make(obj)
    if isinstance(obj, (list, tuple)) and obj and all(isinstance(o, (str, os.PathLike))
                                                     for o in obj):
        raise InputError(f"a {type(obj).__name__} of {len(obj)} paths is not one source "
                         "(render_batch and figure take several)")
    raise InputError(f"{_type_name(obj)}: not a source holorender reads (it takes {TAKEN})")


def _type_name(obj) -> str:
    kind = type(obj)
    module = kind.__module__
    return kind.__qualname__ if module == "builtins" else f"{module}.{kind.__qualname__}"


def _is(obj, module: str, *names: str) -> bool:
    """Whether ``obj``'s class, or a base of it, is one of ``names`` in the package
    ``module`` (by name: nothing is imported)."""
    return any(cls.__name__ in names and (cls.__module__ == module
                                          or cls.__module__.startswith(module + "."))
               for cls in type(obj).__mro__)


def _count(n: int, what: str) -> str:
    return f"{n:,} {what}{'' if n == 1 else 's'}"


# ------------------------------------------------------------------------- the libraries
def _ase(obj) -> MemorySource:
    if _is(obj, "ase", "Atoms"):
        name, frames = f"ase.Atoms ({_count(len(obj), 'atom')})", [obj]
    elif isinstance(obj, (list, tuple)):
        name, frames = f"a list of {len(obj):,} ase.Atoms", list(obj)
    else:
        name, frames = f"ase.io.Trajectory ({_count(len(obj), 'frame')})", obj
    return MemorySource(obj, name, "atoms", lambda: ase_frames(frames, name))


def _is_ase_list(obj) -> bool:
    return isinstance(obj, (list, tuple)) and bool(obj) and all(_is(o, "ase", "Atoms")
                                                                for o in obj)


def _mdanalysis(obj) -> MemorySource:
    universe = obj.universe
    group = obj.atoms if _is(obj, "MDAnalysis", "Universe") else obj
    trajectory = universe_trajectory(universe)
    frames = len(trajectory) if trajectory is not None else 0
    topology = getattr(universe, "filename", None)
    of = f" of {os.path.basename(topology)}" if isinstance(topology, str) else ""
    if _is(obj, "MDAnalysis", "Universe"):
        atoms = _count(len(group), "atom")
        name = f"MDAnalysis Universe{of} ({atoms}, {_count(frames, 'frame')})"
    else:
        atoms = f"{len(group):,} of {_count(len(universe.atoms), 'atom')}"
        name = f"MDAnalysis AtomGroup{of} ({atoms}, {_count(frames, 'frame')})"
    stem = os.path.splitext(os.path.basename(topology))[0] if of else "universe"
    return MemorySource(obj, name, stem, lambda: group_frames(group, name))


def _gemmi(obj) -> MemorySource:
    label = f" {obj.name}" if obj.name else ""
    name = f"gemmi.Structure{label} ({_count(len(obj), 'model')})"
    return MemorySource(obj, name, obj.name or "structure",
                        lambda: structure_frames(obj, name))


def _ovito(obj) -> MemorySource:
    if _is(obj, "ovito", "DataCollection"):
        count = obj.particles.count if obj.particles is not None else 0
        name = f"OVITO DataCollection ({_count(count, 'particle')})"
        return MemorySource(obj, name, "particles", lambda: data_frames(obj, name))
    path = getattr(obj.source, "source_path", None)  # a FileSource's file
    path = path if isinstance(path, str) and path else None
    base = os.path.basename(path) if path else ""
    name = (f"OVITO Pipeline{f' of {base}' if base else ''} "
            f"({_count(max(1, obj.num_frames), 'frame')})")
    stem = os.path.splitext(base)[0] if base else "pipeline"
    return MemorySource(obj, name, stem, lambda: pipeline_frames(obj, name))


def _own(obj) -> MemorySource:
    """holorender's own :class:`~holorender.sources.atoms.Atoms` (one frame) or
    :class:`~holorender.sources.atoms.AtomFrames`, as they are."""
    if isinstance(obj, AtomFrames):
        name = obj.source if obj.source != "atoms" else f"AtomFrames ({_count(len(obj), 'frame')})"
        return MemorySource(obj, name, "atoms", lambda: obj)
    name = obj.source if obj.source != "atoms" else f"Atoms ({_count(len(obj), 'atom')})"
    return MemorySource(obj, name, "atoms", lambda: AtomFrames.of([obj], name))


def _numpy(obj) -> MemorySource:
    arrays = obj if isinstance(obj, Mapping) else {"positions": obj}
    try:
        count = np.shape(arrays.get("positions", ()))
    except ValueError:  # rows of different lengths: said as they are read
        count = (len(arrays["positions"]), 0)
    atoms = _count(count[-2], "atom") if len(count) >= 2 else "no positions"
    what = "NumPy positions" if isinstance(obj, np.ndarray) else "NumPy arrays"
    name = f"{what} ({atoms}{f', {count[0]} frames' if len(count) == 3 else ''})"
    return MemorySource(obj, name, "atoms", lambda: numpy_frames(arrays, name))


_KINDS = (
    (lambda o: _is(o, "ase", "Atoms", "TrajectoryReader") or _is_ase_list(o), _ase),
    (lambda o: _is(o, "MDAnalysis", "Universe", "AtomGroup"), _mdanalysis),
    (lambda o: _is(o, "gemmi", "Structure"), _gemmi),
    (lambda o: _is(o, "ovito", "DataCollection", "Pipeline"), _ovito),
    (lambda o: isinstance(o, (Atoms, AtomFrames)), _own),
    (lambda o: isinstance(o, (np.ndarray, Mapping)), _numpy),
)


# ------------------------------------------------------------------------- NumPy
#: A mapping's keys that are not per-atom arrays: what they are.
NUMPY_KEYS = {"positions": "(N, 3) or (F, N, 3): F frames", "element": "(N,) symbols",
              "type": "(N,) names or numbers", "radius": "(N,)", "id": "(N,) whole numbers",
              "color": "(N, 3) linear RGB in [0, 1]", "cell": "(3, 3) rows a, b, c",
              "origin": "(3,)", "pbc": "(3,) or one bool", "bonds": "(B, 2) atom indices"}


def numpy_frames(arrays: Mapping, name: str) -> AtomFrames:
    """The frames of NumPy arrays: ``positions`` ``(N, 3)`` (``(F, N, 3)``: F frames),
    and, each optional, ``element``, ``type``, ``radius``, ``id``, ``color``, ``cell``,
    ``origin``, ``pbc``, ``bonds`` (:data:`NUMPY_KEYS`); every other ``(N,)`` array a
    property (numbers) or label (words), an ``(N, K)`` one K properties ``name_x ...``.
    :class:`InputError` naming the array that is not what it must be."""
    if "positions" not in arrays:
        raise InputError(f"{name}: no 'positions' (N, 3) among the arrays "
                         f"({', '.join(map(str, arrays)) or 'none'})")
    for key in arrays:
        if not isinstance(key, str):
            raise InputError(f"{name}: the arrays' names must be words, got {key!r}")
    arrays = {key: _array(value, key, name) for key, value in arrays.items()}
    positions = arrays["positions"]
    if positions.dtype.kind not in "biuf" or positions.ndim not in (2, 3) \
            or positions.shape[-1] != 3 or 0 in positions.shape[:-1]:
        raise InputError(f"{name}: positions must be (N, 3) numbers (or (F, N, 3), F frames), "
                         f"got {positions.dtype} {positions.shape}")
    # (F, N, 3) as it is: each frame's float64 copy made when the frame is read, not all F
    # at once (nor again each time the source is read)
    positions = positions.reshape(-1, *positions.shape[-2:])
    n = positions.shape[1]
    for key, value in arrays.items():
        if key not in ("cell", "origin", "pbc", "bonds", "positions") \
                and value.shape[:1] != (n,):
            raise InputError(f"{name}: {key!r} has shape {value.shape}: a per-atom array "
                             f"has {n:,} rows, one an atom")
    take = {key: arrays[key] for key in NUMPY_KEYS if key in arrays}
    properties, labels = {}, {}
    for key, value in arrays.items():
        if key in NUMPY_KEYS:
            continue
        if value.ndim > 2 or not put_column(key, value, properties, labels):
            raise InputError(f"{name}: {key!r}: expected (N,) or (N, K) numbers or words, "
                             f"got {value.dtype} {value.shape}")
    fixed = _numpy_fields(take, n, name)
    many = len(positions) > 1

    def frame(i: int) -> Atoms:
        source = f"{name}[{i}]" if many else name
        xyz = np.array(positions[i], np.float64)
        check_positions(name, f"frame {i}" if many else "positions", xyz)
        return Atoms(xyz, properties=properties, labels=labels, source=source, **fixed)

    return AtomFrames(len(positions), frame, name)


def _array(value, key: str, name: str) -> np.ndarray:
    """``value`` as an array; :class:`InputError` naming ``key`` where NumPy cannot make
    one of it (rows of different lengths)."""
    try:
        return np.asarray(value)
    except ValueError:
        raise InputError(f"{name}: {key!r} is not an array (rows of different lengths?)") \
            from None


def _numpy_fields(take: dict, n: int, name: str) -> dict:
    """The :class:`Atoms` fields of a mapping's named arrays, checked."""
    def bad(key, got):
        return InputError(f"{name}: {key!r} must be {NUMPY_KEYS[key]}, got {got}")

    fields = {}
    if "element" in take:
        fields["elements"] = normal_case(take["element"].astype(str))
    if "type" in take:
        fields["types"] = take["type"].astype(str)
    for key, field, dtype in (("radius", "radii", np.float64), ("id", "ids", np.int64)):
        if key in take:
            value = take[key]
            if value.ndim != 1 or value.dtype.kind not in "biuf":
                raise bad(key, f"{value.dtype} {value.shape}")
            if key == "radius" and not (np.isfinite(value).all() and (value > 0).all()):
                raise bad(key, "a radius that is not a number > 0")
            if key == "id" and not (np.isfinite(value).all() and (value % 1 == 0).all()):
                raise bad(key, "an id that is not a whole number")
            fields[field] = value.astype(dtype)
    if "color" in take:
        color = take["color"]
        if color.shape != (n, 3) or color.dtype.kind not in "biuf" \
                or not ((color >= 0) & (color <= 1)).all():
            raise bad("color", f"{color.dtype} {color.shape}"
                      + (" outside [0, 1]" if color.shape == (n, 3) else ""))
        fields["colors"] = color.astype(np.float64)
    for key, shape in (("cell", (3, 3)), ("origin", (3,))):
        if key in take:
            value = take[key]
            if value.shape != shape or value.dtype.kind not in "biuf":
                raise bad(key, f"{value.dtype} {value.shape}")
            if not np.isfinite(value).all():
                raise bad(key, "a value that is not a finite number")
            fields[key] = value.astype(np.float64)
    if "pbc" in take:
        pbc = take["pbc"]
        if pbc.shape not in ((), (3,)) or pbc.dtype.kind not in "biu":
            raise bad("pbc", f"{pbc.dtype} {pbc.shape}")
        fields["pbc"] = np.broadcast_to(pbc.astype(bool), (3,)).copy()
    elif "cell" in take:
        fields["pbc"] = np.ones(3, bool)  # a cell given is a periodic one
    if "bonds" in take:
        bonds = take["bonds"]
        if bonds.size == 0:  # none: [] or an empty (0, 2)
            bonds = np.zeros((0, 2), np.int64)
        if bonds.dtype.kind not in "iu" or bonds.ndim != 2 or bonds.shape[1] != 2:
            raise bad("bonds", f"{bonds.dtype} {bonds.shape}")
        if len(bonds) and (bonds.min() < 0 or bonds.max() >= n):
            raise bad("bonds", f"{bonds.dtype} {bonds.shape} (" + (
                f"an index past the {n:,} atoms)" if bonds.max() >= n else "a negative index)"))
        fields["bonds"] = bonds.astype(np.int64)
    return fields
