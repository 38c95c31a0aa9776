"""Molecules and crystals through ASE: (extended) XYZ, small-molecule CIF, VASP POSCAR.

=====================================  ==================================================
file                                   what is read
=====================================  ==================================================
``.xyz`` of atoms, ``.extxyz``         every frame (an atom count line, a comment line,
                                       ``symbol x y z`` lines); extended XYZ's
                                       ``Lattice`` (the cell, periodic), ``pbc`` and
                                       ``Properties`` columns (numbers become
                                       ``properties``, a ``(N, 3)`` column ``forces``
                                       three: ``forces_x forces_y forces_z``; strings
                                       become ``labels``)
``.cif`` crystal (``_atom_site_fract``)  each data block a frame: the unit cell's atoms,
                                       the space group's symmetry applied by ASE
``POSCAR``, ``CONTCAR``, ``.vasp``      the cell and its atoms (direct or Cartesian)
=====================================  ==================================================

ASE is the library of the field for these (it writes them for most simulation codes). An
XYZ file's frames are found once by their atom count lines (one step per frame, not per
atom) and each is read from its byte range and parsed when asked for, so a long trajectory
is never held in memory whole. A file cut in its last frame is an error as it is opened,
naming the line: fewer lines than its atom count says, or a last line (no newline after it)
with fewer columns than its ``Properties`` name.
:func:`xyz_holds_atoms` tells an ``.xyz`` of atoms from one of point-cloud columns.
"""

from __future__ import annotations

import io
import os
import re
import warnings

import numpy as np

from ..errors import InputError
from ..sources.atoms import AtomFrames, Atoms
from ..sources.atoms.elements import element_symbols
from ..sources.atoms.frames import kind_of
from .atom_common import check_positions, head, library_error, put_column, scalars
from .base import read_bytes, read_error

_SYMBOL = re.compile(rb"^[A-Za-z][a-z]?$")
# the longest comment line read: a frame's key=value pairs (Lattice, Properties, its
# energy...) take hundreds of bytes; one of 40 MB took ASE 13 s and a gigabyte
COMMENT_LIMIT = 1 << 20


def xyz_holds_atoms(path) -> bool:
    """Whether an ``.xyz`` file holds atoms (a line that is one whole number, a comment
    line, then a line ``symbol x y z ...``) rather than columns of numbers."""
    lines = head(path, 8192).splitlines()
    if len(lines) < 3 or not lines[0].strip().isdigit():
        return False
    words = lines[2].split()
    return len(words) >= 4 and bool(_SYMBOL.match(words[0]))


def read_xyz_atoms(path) -> AtomFrames:
    """The frames of an XYZ / extended XYZ file, each read when asked for."""
    name = os.fspath(path)
    data = read_bytes(name)
    if not data.strip():
        raise InputError(f"{name}: no atoms (the file is empty)")
    ends = np.flatnonzero(np.frombuffer(data, np.uint8) == 10)
    if not data.endswith(b"\n"):
        ends = np.append(ends, len(data))
    starts = np.concatenate([[0], ends[:-1] + 1])
    line_count = len(ends)
    frames = []  # (first line, first byte, end byte) of each frame: one step a frame
    line = 0
    while line < line_count:
        text = data[starts[line]:ends[line]].strip()
        if not text:  # blank lines between or after frames
            line += 1
            continue
        if not text.isdigit():
            raise InputError(f"{name}:{line + 1}: frame {len(frames)}: expected the number "
                             f"of atoms, got {text[:40].decode(errors='replace')!r}")
        count = int(text)
        if line + 2 + count > line_count:  # named as LAMMPS dumps name it: the first gone
            raise InputError(f"{name}: frame {len(frames)} (line {line_count + 1}): says "
                             f"{count} atoms, the frame ends after "
                             f"{max(line_count - line - 2, 0)} (the file is truncated?)")
        comment = int(ends[line + 1] - starts[line + 1])
        if comment > COMMENT_LIMIT:  # ASE would parse it for seconds, in gigabytes
            raise InputError(f"{name}: frame {len(frames)} (line {line + 2}): a comment line "
                             f"of {comment:,} bytes, more than an extended XYZ header's "
                             f"{COMMENT_LIMIT:,} (key=value pairs)")
        frames.append((line, int(starts[line]), int(ends[line + 1 + count])))
        line += 2 + count
    if frames and not data.endswith(b"\n"):  # a cut mid-line leaves the line count whole
        first, _, end = frames[-1]
        if end == len(data) and line_count - first > 2:  # the last line is an atom line
            want = _columns(data[starts[first + 1]:ends[first + 1]])
            got = len(data[starts[-1]:].split())
            if got < want:
                raise InputError(f"{name}: frame {len(frames) - 1} (line {line_count}): "
                                 f"expected {want} columns, got {got} (the file is "
                                 "truncated?)")
    # what the file holds, by its first frame's count and comment lines (not parsed twice)
    first = frames[0][0]
    kind = kind_of(int(data[starts[first]:ends[first]]),
                   _periodic(data[starts[first + 1]:ends[first + 1]]), frames=len(frames))
    del data  # frames are read again from the file, by their byte range

    def frame(i: int) -> Atoms:
        first, start, end = frames[i]
        try:
            with open(name, "rb") as f:
                f.seek(start)
                block = f.read(end - start)
        except OSError as e:
            raise read_error(name, e) from None
        where = f"frame {i} (line {first + 1})"
        # Properties naming more columns than the atom lines have: ASE would loop over
        # them one by one before it says so (R:999999999999 ran for minutes)
        lines = block.split(b"\n", 3)
        want, got = _columns(lines[1]), len(lines[2].split())
        if want > got:
            raise InputError(f"{name}: frame {i} (line {first + 3}): expected {want:,} "
                             f"columns (the comment line's Properties), got {got}")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                import ase.io
                atoms = ase.io.read(io.StringIO(block.decode("utf-8", errors="replace")),
                                    format="extxyz")
        except Exception as e:  # ASE's many exceptions become one line
            raise library_error(name, where, e) from None
        return from_ase(atoms, f"{name}[{i}]", name, where)

    return AtomFrames(len(frames), frame, name, kind=kind)


def _periodic(comment: bytes) -> bool:
    """Whether a frame's comment line gives a periodic cell: a ``Lattice`` and a ``pbc``
    with an axis ``T`` (ASE's default with a ``Lattice``: all three)."""
    try:
        from ase.io.extxyz import key_val_str_to_dict

        info = key_val_str_to_dict(comment.decode("utf-8", errors="replace").strip())
    except Exception:  # noqa: BLE001 -- a bad comment line is reported when its frame is read
        return False
    return "Lattice" in info and bool(np.any(info.get("pbc", True)))


def _columns(comment: bytes) -> int:
    """The columns an atom line needs by its frame's comment line: the widths its
    ``Properties`` names (ASE's default ``species:S:1:pos:R:3``, 4, without one), as ASE
    reads them (more are ignored); 0 where ASE cannot read the comment."""
    try:
        from ase.io.extxyz import key_val_str_to_dict

        info = key_val_str_to_dict(comment.decode("utf-8", errors="replace").strip())
        return sum(int(n) for n in str(info.get("Properties", "species:S:1:pos:R:3"))
                   .split(":")[2::3])
    except Exception:  # noqa: BLE001 -- a bad comment line is reported when its frame is read
        return 0


def read_crystal(path) -> AtomFrames:
    """The data blocks of a small-molecule or inorganic ``.cif`` (``.cif.gz``), each a frame:
    the cell's atoms with the space group's symmetry applied."""
    return _read_all(path, "cif")


def read_poscar(path) -> AtomFrames:
    """A VASP ``POSCAR`` / ``CONTCAR`` / ``.vasp`` file: one frame, with its cell."""
    _check_poscar_counts(os.fspath(path))
    return _read_all(path, "vasp")


def _check_poscar_counts(name: str) -> None:
    """:class:`InputError` for atom counts (line 6, or 7 below the symbols) that add up
    to more atoms than the file has lines after them: ASE made arrays of the count first
    (a count of 10^8 took 1.7 GB before it failed)."""
    if not os.path.isfile(name):
        return  # (said by the read)
    with open(name, "rb") as f:
        lines = f.read().split(b"\n")
    for number in (5, 6):
        words = lines[number].split() if number < len(lines) else []
        if words and all(w.isdigit() for w in words):
            total = sum(int(w) for w in words)
            if total > len(lines) - number - 1:
                raise InputError(f"{name}:{number + 1}: says {total:,} atoms, the file ends "
                                 f"{len(lines) - number - 1:,} lines after (the file is "
                                 "truncated?)")
            return


_READ_AS = {"cif": "CIF crystal", "vasp": "VASP POSCAR"}


def _read_all(path, fmt: str) -> AtomFrames:
    name = os.fspath(path)
    if not head(name, 4096).strip():  # also: no such file, one line
        raise InputError(f"{name}: no atoms (the file is empty)")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import ase.io
            blocks = ase.io.read(name, index=":", format=fmt)
    except Exception as e:  # ASE's many exceptions become one line; ASE names no line
        raise library_error(name, f"not a readable {_READ_AS[fmt]} (ASE said)", e) from None
    if not blocks:
        raise InputError(f"{name}: no atoms in the file")
    many = len(blocks) > 1
    return AtomFrames.of([from_ase(a, f"{name}[{i}]" if many else name, name,
                                   f"frame {i}" if many else "atoms")
                          for i, a in enumerate(blocks)], name, kind="crystal")


def from_ase(atoms, source: str, name: str, where: str) -> Atoms:
    """The :class:`Atoms` of an ``ase.Atoms``: its elements (by atomic number), positions
    (Å), cell (rows a, b, c; None where ASE has none), pbc, every other per-atom array
    (``arrays``, and a calculator's per-atom results: an extended XYZ's forces) as a
    property or, of words, a label, and the numbers and words of its ``info`` and its
    calculator's results of one value (the ``energy`` ASE takes from an extended XYZ's
    comment line) as ``attributes``."""
    positions = np.asarray(atoms.get_positions(), dtype=np.float64)
    check_positions(name, where, positions)
    cell = np.asarray(atoms.cell.array, dtype=np.float64)
    if not np.isfinite(cell).all():
        raise InputError(f"{name}: {where}: the cell has a value that is not a finite number")
    properties, labels = {}, {}
    arrays = dict(atoms.arrays)
    if atoms.calc is not None:  # per-atom results ASE read (an extended XYZ's forces)
        arrays.update({k: v for k, v in atoms.calc.results.items()
                       if _per_atom(k, v, len(positions))})
    for key, values in arrays.items():
        if key not in ("numbers", "positions"):
            put_column(key, values, properties, labels)
    return Atoms(positions, element_symbols(atoms.numbers),
                 properties=properties, labels=labels,
                 cell=cell if np.any(cell) else None, pbc=np.asarray(atoms.pbc, bool),
                 source=source, attributes=scalars(
                     {**(atoms.calc.results if atoms.calc is not None else {}), **atoms.info}))


def _per_atom(key: str, value, count: int) -> bool:
    """Whether a calculator's result is one value an atom: by ASE's own table of what each
    result is (a 3-atom water's ``dipole`` (3,) is the molecule's), else by its length."""
    from ase.outputs import all_outputs

    known = all_outputs.get(key)
    if known is not None:
        return known.shapespec[:1] == ("natoms",)
    return np.ndim(value) > 0 and len(value) == count


def ase_frames(frames, name: str) -> AtomFrames:
    """The frames of ``ase.Atoms`` held in memory: a sequence of them (a list, an
    ``ase.io.Trajectory``, each of its frames read when asked for), named ``name`` in
    messages (``ase.Atoms (64 atoms)``)."""
    many = len(frames) > 1

    def frame(i: int) -> Atoms:
        where = f"frame {i}" if many else "atoms"
        try:
            atoms = frames[i]
        except Exception as e:  # noqa: BLE001 -- a trajectory's file cut short, one line
            raise library_error(name, where, e) from None
        return from_ase(atoms, f"{name}[{i}]" if many else name, name, where)

    return AtomFrames(len(frames), frame, name)
