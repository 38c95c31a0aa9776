"""LAMMPS text dumps (``.dump``, ``.lammpstrj``): every timestep a frame, read when asked for.

The file is scanned once for the byte offsets of its ``ITEM: TIMESTEP`` lines (a search in
C, one step a frame); a frame is then read from its byte range alone. Its header gives the
step, the atom count and the box in each form LAMMPS writes::

    ITEM: BOX BOUNDS pp pp pp               xlo xhi / ylo yhi / zlo zhi      (orthogonal)
    ITEM: BOX BOUNDS xy xz yz pp pp pp      xlo_bound xhi_bound xy / ... yz  (triclinic)
    ITEM: BOX BOUNDS abc origin pp pp pp    ax ay az x0 / bx by bz y0 / cx cy cz z0
                                                                     (general triclinic)

as ``cell`` (rows a, b, c), ``origin`` (the box's corner) and ``pbc`` (``p`` periodic), and
the items ``dump_modify`` adds before a frame's step, ``ITEM: TIME`` (the simulated time,
``time`` of the frame's ``attributes``) and the first frame's ``ITEM: UNITS`` (``units``,
``lj``, ``metal``..., said for every frame). The
``ITEM: ATOMS`` columns may come in any order: positions from ``x y z`` (else unwrapped
``xu yu zu``, used as given, else scaled ``xs ys zs`` or ``xsu ysu zsu``, turned into
Cartesian with the box); ``id`` the ids, ``type`` the types (numbers or LAMMPS type labels),
``element`` the elements, ``radius`` (or half the ``diameter``) the radii; every other
column (image flags ``ix iy iz``, ``q``, ``vx``, ``c_pe``, ...) a numeric property by its
name. The atom count may change from frame to frame.

The atom lines are parsed in bulk by Apache Arrow's CSV reader, read from the file in pieces
(in C++, on every core, outside the GIL), as LAMMPS writes them: one space between values
(and one after the last). 1,000,000 atoms of ``id type x y z`` at full precision (a 64 MB
frame) read in 0.14-0.18 s plus 0.04 s to import it, where pandas' C parser took
0.22-0.30 s plus 0.25 s; NumPy's ``fromstring`` took 2.3 s, ``loadtxt`` 2.2 s, orjson over the
lines made JSON 0.9 s (``benchmarks/bench_science.py`` sets it beside OVITO's
``import_file``). Lines Arrow does not read as they are -- runs of spaces, a word among
numbers, a cut frame -- are read by pandas, by runs of whitespace, whose errors name what is
wrong.
"""

from __future__ import annotations

import io
import mmap
import os
import warnings

import numpy as np

from ..errors import InputError
from ..sources.atoms import AtomFrames, Atoms
from ..sources.atoms.elements import arrow_values
from .atom_common import NOT_TEXT, first_non_text, normal_case
from .base import read_error

_TIMESTEP = b"ITEM: TIMESTEP"
# what dump_modify time / units write before a frame's TIMESTEP (LAMMPS' header_item)
_BEFORE_STEP = (b"ITEM: TIME", b"ITEM: UNITS")
_POSITIONS = (("x", "y", "z"), ("xu", "yu", "zu"), ("xs", "ys", "zs"), ("xsu", "ysu", "zsu"))
_HEAD = 1 << 16  # bytes read first for a frame's header
_ARROW_PIECE = 1 << 24  # bytes of atom lines Arrow parses at a time (see _arrow_table)
_SCAN = 1 << 26  # bytes of the mapped file searched for frames at a time (a multiple of pages)
_STRINGS = ("element",)  # columns of words
_WORDS = ("element", "type")  # type may be words too (LAMMPS type labels)


def read_dump(path) -> AtomFrames:
    """The timesteps of a LAMMPS text dump as frames, each read when it is asked for."""
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            size = os.fstat(f.fileno()).st_size
            if size == 0:
                raise InputError(f"{name}: no atoms (the file is empty)")
            with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
                offsets = _frame_offsets(mm)
                before = mm[:offsets[0]].strip() if offsets else b""
                if not offsets or (before and not before.startswith(b"ITEM:")):
                    raise InputError(f"{name}:1: not a LAMMPS dump (expected "
                                     "'ITEM: TIMESTEP')")
                units = _units(mm[:_HEAD])  # (written once, before the first frame's step)
    except OSError as e:
        raise read_error(name, e) from None
    ends = offsets[1:] + [size]
    return AtomFrames(len(offsets), lambda i: _frame(name, i, offsets[i], ends[i], units),
                      name, concurrent=True, kind="box")


def _frame_offsets(mm) -> list[int]:
    """The byte offsets where the frames start: their ``ITEM: TIMESTEP`` lines (each at a
    line's start), or the items ``dump_modify`` writes before it (:data:`_BEFORE_STEP`).
    Searched in C, a window of :data:`_SCAN` bytes at a time, each window's pages given back
    once searched (a mapped file's pages count in the process's memory once touched: a
    100M-atom dump's 6.6 GB)."""
    offsets = []
    for window in range(0, len(mm), _SCAN):
        stop = min(len(mm), window + _SCAN + len(_TIMESTEP) - 1)  # (a match across windows)
        at = mm.find(_TIMESTEP, window, stop)
        while at >= 0:
            if at == 0 or mm[at - 1] == 10:
                offsets.append(_items_before(mm, at))
            at = mm.find(_TIMESTEP, at + len(_TIMESTEP), stop)
        mm.madvise(mmap.MADV_DONTNEED, window, min(_SCAN, len(mm) - window))
    return offsets


def _items_before(mm, at: int) -> int:
    """The start of the :data:`_BEFORE_STEP` items (each a line and its value's line)
    just before offset ``at``, or ``at``."""
    while at > 0:
        value = mm.rfind(b"\n", 0, at - 1) + 1  # the line before, and the one before it
        item = mm.rfind(b"\n", 0, value - 1) + 1 if value > 0 else -1
        if item < 0 or value == 0 or mm[item:value].rstrip() not in _BEFORE_STEP:
            return at
        at = item
    return at


def _units(head: bytes) -> str | None:
    """The units an ``ITEM: UNITS`` line in ``head`` (the file's first bytes) says, or
    None."""
    at = head.find(b"ITEM: UNITS")
    if at < 0 or (at > 0 and head[at - 1] != 10):
        return None
    item, _, rest = head[at:].partition(b"\n")
    if item.rstrip() != b"ITEM: UNITS":  # (a CRLF file's line ends in "\r")
        return None
    value = rest.split(b"\n", 1)[0].strip()
    return value.decode("ascii", errors="replace") or None


class _Place:
    """Where a frame is, for messages: ``frame 3 (line 1,000,012)``; the line is counted
    only when a message needs it."""

    def __init__(self, name: str, index: int, start: int):
        self.name, self.index, self.start = name, index, start

    def line(self, offset_in_frame: int = 0) -> int:
        left, lines = self.start + offset_in_frame, 1
        with open(self.name, "rb") as f:
            while left > 0:  # in pieces: the frame may be gigabytes into the file
                piece = f.read(min(left, 1 << 24))
                if not piece:
                    break
                lines += piece.count(b"\n")
                left -= len(piece)
        return lines

    def error(self, message: str, offset_in_frame: int = 0, lines_after: int = 0):
        line = self.line(offset_in_frame) + lines_after
        return InputError(f"{self.name}: frame {self.index} (line {line:,}): {message}")


def _frame(name: str, index: int, start: int, end: int, units: str | None) -> Atoms:
    place = _Place(name, index, start)
    try:
        with open(name, "rb") as f:
            f.seek(start)
            head = f.read(min(end - start, _HEAD))
            atoms_at = head.find(b"\nITEM: ATOMS")
            body_at = head.find(b"\n", atoms_at + 1) if atoms_at >= 0 else -1
            if body_at < 0 and len(head) < end - start:  # a header longer than _HEAD
                head += f.read(end - start - len(head))
                atoms_at = head.find(b"\nITEM: ATOMS")
                body_at = head.find(b"\n", atoms_at + 1) if atoms_at >= 0 else -1
            if atoms_at < 0:
                raise place.error("no 'ITEM: ATOMS' line (the file is truncated?)")
            body_at = end - start if body_at < 0 else body_at + 1
            header = _header(head[:atoms_at].decode("ascii", errors="replace"), place)
            columns = head[atoms_at + 13:body_at].decode("ascii", errors="replace").split()
            kind = next((p for p in _POSITIONS if set(p) <= set(columns)), ())
            _check_count(f, start + body_at, end, len(columns), header["count"], place,
                         body_at)
            table = _table(f, start + body_at, end, columns, header["count"], place, body_at,
                           kind)
    except OSError as e:
        raise read_error(name, e) from None
    cell, origin, pbc = header["box"]
    positions = _positions(table, kind, columns, cell, origin, place, atoms_at, body_at)
    if not np.isfinite(positions).all():  # (one reduction; the row only to name it)
        row = int(np.argmax(~np.isfinite(positions).all(axis=1)))
        raise place.error("position is not a finite number", body_at, row)
    used = {"id", "type", "element", "radius", "diameter", *kind}
    radii = None
    if "radius" in table:
        radii = _numeric(table, "radius", place, body_at)
    elif "diameter" in table:
        radii = _numeric(table, "diameter", place, body_at) / 2
    properties = {c: _numeric(table, c, place, body_at) for c in columns if c not in used}
    attributes = {"time": header["time"]} if "time" in header else {}
    if units is not None:
        attributes["units"] = units
    return Atoms(positions,
                 elements=normal_case(table["element"]) if "element" in table else None,
                 types=_words(table["type"]) if "type" in table else None,
                 radii=radii,
                 ids=_ids(table, place, body_at) if "id" in table else None,
                 properties=properties, cell=cell, origin=origin, pbc=pbc,
                 timestep=header["timestep"], source=f"{name}[{index}]",
                 attributes=attributes)


def _header(text: str, place: _Place) -> dict:
    """The step, atom count and box of a frame's header lines (before ``ITEM: ATOMS``)."""
    lines = text.splitlines()
    items = {}
    for number, line in enumerate(lines):
        if line.startswith("ITEM:"):
            key = line[5:].split()
            items[" ".join(key[:2]) if key[:2] == ["BOX", "BOUNDS"] else " ".join(key)] = \
                (number, key[2:] if key[:2] == ["BOX", "BOUNDS"] else [])
    found = {}
    for item, what in (("TIMESTEP", "timestep"), ("NUMBER OF ATOMS", "count")):
        if item not in items:
            raise place.error(f"no 'ITEM: {item}' line")
        number = items[item][0] + 1
        try:
            found[what] = int(lines[number].split()[0])
        except (IndexError, ValueError):
            raise place.error(f"ITEM: {item}: expected a whole number", 0, number) from None
    if found["count"] < 0:
        raise place.error(f"ITEM: NUMBER OF ATOMS: {found['count']:,} is below 0", 0,
                          items["NUMBER OF ATOMS"][0] + 1)
    if "TIME" in items:
        number = items["TIME"][0] + 1
        try:
            found["time"] = float(lines[number].split()[0])
        except (IndexError, ValueError):
            raise place.error("ITEM: TIME: expected a number", 0, number) from None
    if "BOX BOUNDS" not in items:
        raise place.error("no 'ITEM: BOX BOUNDS' line")
    number, flags = items["BOX BOUNDS"]
    try:
        rows = np.array([lines[number + k].split() for k in (1, 2, 3)], dtype=np.float64)
        found["box"] = _box(rows, flags)
    except (IndexError, ValueError):
        raise place.error("ITEM: BOX BOUNDS: expected 3 lines of 2, 3 or 4 numbers "
                          "(lo hi [tilt], or a vector and an origin)", 0, number) from None
    if not np.isfinite(rows).all():
        raise place.error("ITEM: BOX BOUNDS: a bound that is not a finite number", 0,
                          number + 1 + int(np.argmax(~np.isfinite(rows).all(axis=1))))
    return found


def _check_count(file, start: int, end: int, width: int, count: int, place: _Place,
                 body_at: int) -> None:
    """:class:`InputError` for an atom count above the lines of ``width`` values that the
    frame's atom lines (bytes ``start:end`` of ``file``) can hold, a value and a space or
    line end each: said before any array of ``count`` rows is made (a count of 10^12
    would be terabytes). The line that is cut or short where one is, as :func:`_table`
    says it."""
    most = (end - start) // (2 * max(width, 1))
    if count <= most:
        return
    file.seek(start)
    raise _shape_error(file.read(end - start), width, count, place, body_at) \
        or place.error(f"says {count:,} atoms, the frame's {end - start:,} bytes of atom "
                       f"lines hold at most {most:,} (the file is truncated?)", body_at)


def _box(rows: np.ndarray, flags: list[str]):
    """``(cell (3, 3), origin (3,), pbc (3,))`` of a ``BOX BOUNDS`` header's three rows."""
    boundary = [f for f in flags if f not in ("xy", "xz", "yz", "abc", "origin")]
    pbc = np.array([f.startswith("p") for f in boundary] if len(boundary) == 3
                   else [True] * 3)
    if "abc" in flags:  # general triclinic: the vectors a, b, c and the origin, as given
        if rows.shape != (3, 4):
            raise ValueError
        return rows[:, :3].copy(), rows[:, 3].copy(), pbc
    if "xy" in flags:  # restricted triclinic: the bounds enclose the tilted box
        if rows.shape != (3, 3):
            raise ValueError
        xy, xz, yz = rows[:, 2]
        xlo = rows[0, 0] - min(0.0, xy, xz, xy + xz)
        xhi = rows[0, 1] - max(0.0, xy, xz, xy + xz)
        ylo, yhi = rows[1, 0] - min(0.0, yz), rows[1, 1] - max(0.0, yz)
        zlo, zhi = rows[2, :2]
        cell = np.array([[xhi - xlo, 0, 0], [xy, yhi - ylo, 0], [xz, yz, zhi - zlo]])
        return cell, np.array([xlo, ylo, zlo]), pbc
    if rows.shape != (3, 2):
        raise ValueError
    return np.diag(rows[:, 1] - rows[:, 0]), rows[:, 0].copy(), pbc


class _Range(io.RawIOBase):
    """The bytes ``start:end`` of an open file, read from it as they are asked for: pandas
    parses a frame in chunks, never the whole frame held twice, nor past its end."""

    def __init__(self, file, start: int, end: int):
        super().__init__()
        self.file, self.left = file, end - start
        file.seek(start)

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        size = min(len(buffer), self.left)
        got = self.file.readinto(memoryview(buffer)[:size]) if size > 0 else 0
        self.left -= got
        return got


def _table(file, start: int, end: int, columns: list[str], count: int, place: _Place,
           body_at: int, xyz: tuple = ()):
    """The frame's atom lines (bytes ``start:end`` of ``file``) as ``{column: (count,)
    array}`` of the named columns (those of ``xyz`` also as one ``(count, 3)`` array under
    :data:`XYZ`, where Arrow reads them)."""
    if count == 0:
        return {c: np.zeros(0) for c in columns}
    if len(set(columns)) != len(columns) or not columns:
        raise place.error(f"ITEM: ATOMS: the column names {' '.join(columns)!r} are "
                          "missing or repeated", body_at - 1)
    # the first line's width before pandas: it makes a column object per name even for
    # lines that do not fit them (0.5 ms a name: a header of a million names took minutes)
    file.seek(start)
    first = file.readline(end - start)
    if first.split() and len(first.split()) != len(columns):
        raise _shape_error(first, len(columns), 1, place, body_at)
    table = _arrow_table(file.name, start, end, columns, count, first, xyz)
    if table is not None:
        return table
    import pandas as pd

    # by runs of whitespace (any spacing; Arrow read the single-spaced lines it could)
    table = None
    stream = io.BufferedReader(_Range(file, start, end), 1 << 20)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", pd.errors.ParserWarning)
        try:
            parsed = pd.read_csv(stream, sep=r"\s+", header=None, names=columns, nrows=count,
                                 engine="c", na_filter=False, index_col=False,
                                 dtype={c: str for c in _STRINGS if c in columns})
        # (bytes that are not text: named below)
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
            parsed = None
    # more words on the lines than names (a ParserWarning): pandas would drop the last
    if parsed is not None and not any(issubclass(w.category, pd.errors.ParserWarning)
                                      for w in caught):
        table = {c: parsed[c].to_numpy() for c in columns}
        words = [c for c in columns if table[c].dtype.kind == "O" and c not in _WORDS]
        if len(parsed) == count and not words:
            return table
    file.seek(start)  # the error path: the lines one by one
    body = file.read(end - start)
    error = _shape_error(body, len(columns), count, place, body_at) or _text_error(
        body, count, place, body_at)
    if error is not None:
        raise error
    if table is None:
        raise place.error("the atom lines could not be read", body_at)
    return table  # a word where a number belongs: the column says which


def _arrow_table(name: str, start: int, end: int, columns: list[str], count: int,
                 first: bytes, xyz: tuple = ()) -> dict | None:
    """The atom lines (bytes ``start:end`` of the file ``name``; ``first`` the first one)
    by Arrow's CSV reader, as :func:`_table` returns them; None where they are not ``count``
    lines of single-spaced values that it reads as they are (pandas reads those). The
    columns ``xyz`` (three names, the positions') come as float64 columns of one
    ``(count, 3)`` array, also under :data:`XYZ`.

    In pieces of :data:`_ARROW_PIECE` bytes (at line ends, :func:`_pieces`), each piece's
    numbers copied into the frame's arrays (made once, of ``count`` rows) before the next
    is read: a parse holds about four times its bytes (1M atoms at once peaked at 335 MB, in
    16 MB pieces at 224 MB, in the same time), and neither the text nor a column is held
    twice (a 100M-atom frame is its 4 GB of numbers, not also the 6.6 GB of its text). The
    first piece's types of ids and types hold for the others (a piece that does not fit
    them: pandas reads the frame)."""
    import pyarrow as pa
    from pyarrow import csv

    names = list(columns)
    if first.rstrip(b"\r\n").endswith(b" "):  # LAMMPS writes a space after every value
        names.append(" ")  # (an empty field: never an ITEM: ATOMS name, which are words)
    # numbers as float64 from the first piece on (a charge of 0 before -0.8 in a later
    # piece), words as words; ids and types as the first piece shows them
    types = {c: pa.string() if c in _STRINGS else pa.float64() for c in columns
             if c not in ("id", "type")}
    table, words, rows = {}, {}, 0
    try:
        for piece in _pieces(name, start, end):
            parsed = csv.read_csv(
                pa.BufferReader(piece), read_options=csv.ReadOptions(column_names=names),
                parse_options=csv.ParseOptions(delimiter=" "),
                convert_options=csv.ConvertOptions(
                    include_columns=columns, null_values=[], strings_can_be_null=False,
                    column_types=types))
            types = {c: parsed.schema.field(c).type for c in columns}
            size = parsed.num_rows
            if rows + size > count:
                return None  # more lines than atoms: pandas' path names them
            for c in columns:
                values = arrow_values(parsed.column(c))
                if values is None:
                    return None
                # words (elements, type labels) as wide as each piece's longest: joined
                # below (an array made by the first piece's would cut a later one's)
                if values.dtype.kind == "U":
                    words.setdefault(c, []).append(values)
                    continue
                if c not in table:
                    table[c] = _frame_column(table, c, xyz, count, values.dtype)
                table[c][rows:rows + size] = values
            rows += size
            del parsed  # (copied out: its memory goes back before the next piece)
    except (pa.ArrowException, OSError):
        return None
    finally:
        pa.default_memory_pool().release_unused()
    table.update({c: np.concatenate(v) if len(v) > 1 else v[0] for c, v in words.items()})
    if rows != count or any(v.dtype.kind == "U" and c not in _WORDS for c, v in table.items()
                            if c != XYZ):
        return None  # a cut frame, a word among numbers: pandas' path names them
    return table


XYZ = " xyz"  # the key of a table's positions (N, 3), where read so (never a column's name)


def _frame_column(table: dict, column: str, xyz: tuple, count: int, dtype) -> np.ndarray:
    """The array of ``count`` rows a frame's ``column`` is read into: for one of ``xyz``,
    its column of the positions' ``(count, 3)`` float64 array (made with the first)."""
    if column not in xyz or dtype.kind != "f":
        return np.empty(count, dtype)
    if XYZ not in table:
        table[XYZ] = np.empty((count, 3), np.float64)
    return table[XYZ][:, xyz.index(column)]


def _pieces(name: str, start: int, end: int):
    """The bytes ``start:end`` of the file ``name`` in pieces of about :data:`_ARROW_PIECE`
    bytes, each ending at a line's end (the last at ``end``). Read, not mapped: a mapped
    file's pages count in the process's memory once touched (a 100M-atom frame: 6.6 GB)."""
    with open(name, "rb") as f:
        f.seek(start)
        left, carry = end - start, b""
        while left > 0:
            piece = carry + f.read(min(_ARROW_PIECE, left))
            left -= len(piece) - len(carry)
            if len(piece) == len(carry):  # (the file ends before its frame does)
                left = 0
            cut = piece.rfind(b"\n") + 1 if left > 0 else len(piece)
            if cut == 0:  # a line longer than a piece: read on
                carry = piece
                continue
            piece, carry = piece[:cut], piece[cut:]
            yield piece
        if carry:
            yield carry


def _shape_error(body: bytes, width: int, count: int, place: _Place,
                 body_at: int) -> InputError | None:
    """The first atom line of the wrong length, or too few lines (the error path: line by
    line)."""
    lines = body.split(b"\n")
    for row, line in enumerate(lines[:count]):
        got = len(line.split())
        if got != width:
            if got == 0 and row == len(lines) - 1:
                break
            return place.error(f"expected {width} columns, got {got}", body_at, row)
    found = sum(1 for line in lines[:count] if line.strip())
    if found < count:
        return place.error(f"says {count:,} atoms, the frame ends after {found:,} "
                           "(the file is truncated?)", body_at, found)
    return None


def _text_error(body: bytes, count: int, place: _Place, body_at: int) -> InputError | None:
    """The first atom line with bytes that are not UTF-8 text (the error path)."""
    found = first_non_text(body)
    if found is None or found[0] >= count:
        return None
    return place.error(f"byte {found[1]:#04x} {NOT_TEXT}", body_at, found[0])


def _numeric(table, column: str, place: _Place, body_at: int) -> np.ndarray:
    """A column as float64 (ids and types stay exact: they are below 2^53)."""
    values = table[column]
    if values.dtype.kind in "iufb":
        return values.astype(np.float64, copy=False)
    import pandas as pd

    converted = np.asarray(pd.to_numeric(values, errors="coerce"), dtype=np.float64)
    bad = np.flatnonzero(np.isnan(converted) & ~np.isin(values, ("nan", "NaN")))
    if len(bad):
        raise place.error(f"{column}: {values[bad[0]]!r} is not a number", body_at,
                          int(bad[0]))
    return converted


def _ids(table, place: _Place, body_at: int) -> np.ndarray:
    """The ``id`` column as int64, exact (LAMMPS' 64-bit ids may pass 2^53)."""
    values = table["id"]
    if values.dtype.kind in "iu":
        return values.astype(np.int64, copy=False)
    return _numeric(table, "id", place, body_at).astype(np.int64)


def _words(values) -> np.ndarray:
    """A type column as ``(N,)`` str (``"1"``, or a type label as written)."""
    values = np.asarray(values)
    if values.dtype.kind in "iu" and len(values) and values.min() >= 0:
        # type numbers are few and small: a table of their names, O(N), as wide as the
        # longest (not NumPy's 21 characters of an int64: 84 MB a million atoms)
        names = np.arange(values.max() + 1).astype(str)
        return names.astype(f"U{len(names[-1])}")[values]
    unique, inverse = np.unique(values.astype(str), return_inverse=True)
    return unique[inverse]


def _positions(table, kind, columns, cell, origin, place, atoms_at, body_at) -> np.ndarray:
    """``(N, 3)`` Cartesian positions from the columns ``kind`` (the first of x/xu/xs/xsu
    the frame has)."""
    if not kind:
        raise place.error("no x/xs/xu column (ITEM: ATOMS " + " ".join(columns) + ")",
                          atoms_at + 1)
    xyz = table[XYZ] if XYZ in table else \
        np.column_stack([_numeric(table, c, place, body_at) for c in kind])
    return origin + xyz @ cell if kind[0].startswith("xs") else xyz
