"""The .scf sphere file: plain text, seven numbers per sphere, ``x y z radius r g b``.

A file may carry more numbers per sphere, its material: then its first line names its
columns, the seven first, then any of ``emission_red emission_green emission_blue`` (all
three, radiance), ``emission`` (a strength times the sphere's color), ``roughness``,
``metallic``, ``transmission``, ``opacity`` (each in [0, 1]) and ``material`` (an index into
:data:`~holorender.core.spheres.MATERIAL_PRESETS`)::

    # columns: x y z radius r g b emission_red emission_green emission_blue opacity
    0 0 0 0.5 1 0.8 0.2 4 3.2 0.8 1

A file without that line is seven numbers a sphere, as the thesis wrote them.

Numbers are separated by any whitespace and a record may wrap across lines, so the file is
one stream of numbers read seven at a time. ``#`` starts a comment that runs to the end of
the line; blank lines and CRLF line endings are harmless. Centers and radii are in scene
units, colors are linear RGB in [0, 1]. A number is a decimal such as ``-1``, ``2.5`` or
``1e-3``; ``nan`` and ``inf`` are rejected, and so are hexadecimal floats and ``1_000``.

Reading is never a Python loop per sphere: NumPy's C code does the work. A file with the
same count of numbers on every line (what :func:`write_scf` writes) goes through
:func:`numpy.loadtxt`; any other layout is parsed as one stream by :func:`numpy.fromstring`.
Both read the same numbers and give the same errors. Values are checked with whole-array
tests; only when something is wrong is the text searched again, to name the line.
"""

from __future__ import annotations

import os
import re
import warnings

import numpy as np

from ..core.atomic import atomic_write
from ..errors import InputError, located
from ..core.spheres import MATERIAL_PRESETS, PER_SPHERE, SphereSet
from .base import EMISSION_COLUMNS, MATERIAL_COLUMNS, format_rows, material_columns, \
    read_bytes, spheres_from_columns

FIELDS = ("x", "y", "z", "radius", "r", "g", "b")
HEADER = b"# holorender scene file: x y z radius r g b\n"
COLUMNS = b"# columns:"  # the first line of a file with more columns
# each column's values: (lowest, highest, what the error says), a radius above 0
_RANGE = {"r": (0, 1, "color outside [0, 1]"), "g": (0, 1, "color outside [0, 1]"),
          "b": (0, 1, "color outside [0, 1]"),
          **{c: (0, np.inf, "emission must be >= 0") for c in (*EMISSION_COLUMNS, "emission")},
          **{c: (0, 1, f"{c} outside [0, 1]") for c in PER_SPHERE if c != "material"},
          "material": (0, len(MATERIAL_PRESETS) - 1,
                       f"material must be an index 0 to {len(MATERIAL_PRESETS) - 1}")}

_COMMENT = re.compile(rb"#[^\n]*")
# A whitespace-delimited token that is not a plain decimal number (the first bad one).
_BAD_TOKEN = re.compile(
    rb"(?<!\S)(?![+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?(?!\S))\S+")
_NON_FINITE = re.compile(rb"[+-]?(?:nan|inf|infinity)(?:\([^)]*\))?", re.IGNORECASE)
_TOKEN = re.compile(rb"\S+")
_BOM = b"\xef\xbb\xbf"


def read_scf(path) -> SphereSet:
    """Read an .scf file into a :class:`SphereSet` (float32 centers (N, 3), radii (N,), colors (N, 3)).

    Raises :class:`InputError` with one line ``path:line: problem`` for a bad number, a record
    cut short, a radius <= 0, a color outside [0, 1], NaN or infinity, and ``path: problem``
    for a missing, unreadable or empty file.
    """
    name = os.fspath(path)
    fields = _columns(name)
    values = _load_rows(name)
    if values is None or not _all_valid(values, fields):
        # Wrapped records, or something to report: parse the text as one stream of numbers.
        data = _clean_text(read_bytes(name))
        values = _parse_stream(name, data, fields)
        _check(name, data, values, fields)
    return _spheres_of(values, fields)


def write_scf(path, spheres: SphereSet) -> None:
    """Write ``spheres`` to ``path`` as .scf text, one ``x y z radius r g b`` record per line.

    Spheres with emission or materials of their own get the columns for them, named by a
    first line (see the module). Each value is the shortest decimal that reads back as the
    same float32, so :func:`read_scf` gives back the same arrays. The file is replaced
    atomically: a failed write leaves an existing file as it was. Raises
    :class:`InputError` for invalid spheres or an unwritable path.
    """
    name = os.fspath(path)
    spheres.validate(name)
    extra = material_columns(spheres)
    records = np.column_stack([spheres.centers, spheres.radii, spheres.colors,
                               *extra.values()]).astype(np.float32)
    header = (b" ".join([COLUMNS, *(c.encode() for c in (*FIELDS, *extra))]) + b"\n"
              if extra else HEADER)
    with atomic_write(name) as f:
        f.write(header)
        for chunk in format_rows(records):
            f.write(chunk)


def _columns(name: str) -> tuple[str, ...]:
    """The file's columns: :data:`FIELDS`, and those its first line names (see the module).
    InputError (line 1) for a column line that is not the seven, then known ones, once."""
    try:
        with open(name, "rb") as f:
            first = f.readline(4096)
    except OSError:
        return FIELDS  # read_bytes says what is wrong with the file
    first = first.removeprefix(_BOM).strip()
    if not first.lower().startswith(COLUMNS):
        return FIELDS
    fields = tuple(first[len(COLUMNS):].decode("latin-1").split())
    extra = fields[len(FIELDS):]
    if fields[:len(FIELDS)] != FIELDS:
        raise located(name, 1, f"the columns must start with {' '.join(FIELDS)}")
    unknown = [c for c in extra if c not in MATERIAL_COLUMNS]
    if unknown:
        raise located(name, 1, f"unknown column {unknown[0]!r} (known: "
                               f"{' '.join(MATERIAL_COLUMNS)})")
    twice = [c for c in extra if extra.count(c) > 1]
    if twice:
        raise located(name, 1, f"column {twice[0]!r} appears twice")
    emission = [c for c in extra if c in EMISSION_COLUMNS]
    if emission and (len(emission) < 3 or "emission" in extra):
        raise located(name, 1, "emission is the three columns emission_red emission_green "
                               "emission_blue, or one column emission")
    return fields


def _spheres_of(values: np.ndarray, fields: tuple[str, ...]) -> SphereSet:
    """The :class:`SphereSet` of the (M,) contiguous float32 numbers, ``len(fields)`` a
    record.

    Each field is copied out as one array of 12- or 4-byte items (``x y z`` as one item): in
    NumPy that is about 2.5x quicker than copying the strided float32 columns one by one.
    """
    n = values.size // len(fields)
    rows = values.view(np.uint8).reshape(n, 4 * len(fields))

    def field(start, stop):
        items = rows[:, 4 * start:4 * stop].view(f"V{4 * (stop - start)}")[:, 0].copy()
        return items.view(np.float32).reshape(n, stop - start)

    extra = {c: field(i, i + 1).reshape(n) for i, c in enumerate(fields) if i >= len(FIELDS)}
    return spheres_from_columns(field(0, 3), field(3, 4).reshape(n), field(4, 7), extra)


def _load_rows(name: str) -> np.ndarray | None:
    """All numbers of a file with the same count on every line, in order, (M,) float32; else None.

    The fast path: NumPy's C line reader skips comments itself and is quicker than
    :func:`numpy.fromstring` on the same text (measured: about 0.8 of its time). Non-ASCII
    text goes the slow path, which names the bad bytes.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
            rows = np.loadtxt(name, dtype=np.float32, comments="#", ndmin=2, encoding="ascii")
    except (ValueError, OSError):  # wrapped records, a bad token, a missing file...
        return None
    return rows.reshape(-1)


def _clean_text(data: bytes) -> bytes:
    """``data`` without a UTF-8 byte order mark and ``#`` comments; newlines (so line numbers) kept."""
    if data.startswith(_BOM):  # Windows editors like to start UTF-8 text with one
        data = data[len(_BOM):]
    return _COMMENT.sub(b"", data) if b"#" in data else data


def _parse_stream(name: str, data: bytes, fields: tuple[str, ...]) -> np.ndarray:
    """All numbers of ``data`` (comments removed) in order, (M,) float32, in one C-level call."""
    if not data or data.isspace():  # np.fromstring returns [-1.] for all-whitespace text
        raise InputError(f"{name}: empty file (no sphere records)")
    try:
        with warnings.catch_warnings():
            # Older NumPy only warns on an unparsable token and returns what it read so far.
            warnings.simplefilter("error", DeprecationWarning)
            return np.fromstring(data, dtype=np.float32, sep=" ")
    except (ValueError, DeprecationWarning):
        raise _bad_token_error(name, data, fields) from None


def _bad_values(records: np.ndarray, fields: tuple[str, ...]) -> np.ndarray:
    """Which of ``records`` (N, len(fields)) float32 are not finite or out of range."""
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(records)
        bad[:, 3] |= ~(records[:, 3] > 0)
        for i, c in enumerate(fields):
            if c in _RANGE:
                lo, hi, _ = _RANGE[c]
                bad[:, i] |= (records[:, i] < lo) | (records[:, i] > hi)
            if c == "material":
                bad[:, i] |= ~_integral(records[:, i])
    return bad


def _all_valid(values: np.ndarray, fields: tuple[str, ...]) -> bool:
    """Whether the (M,) numbers make whole records of finite values in range (whole-array
    tests: a min and a max a column)."""
    if values.size == 0 or values.size % len(fields):
        return False
    records = values.reshape(-1, len(fields))
    lo, hi = records.min(axis=0), records.max(axis=0)
    ranged = [i for i, c in enumerate(fields) if c in _RANGE]
    return bool(np.isfinite(values).all() and lo[3] > 0
                and all(_RANGE[fields[i]][0] <= lo[i] and hi[i] <= _RANGE[fields[i]][1]
                        for i in ranged)
                and ("material" not in fields
                     or _integral(records[:, fields.index("material")]).all()))


def _integral(values: np.ndarray) -> np.ndarray:
    return values == np.round(values)


def _check(name: str, data: bytes, values: np.ndarray, fields: tuple[str, ...]) -> None:
    """Raise the :class:`InputError` for the first problem with the numbers parsed from ``data``."""
    cut = values.size % len(fields)
    if cut:
        start = _token_start(data, values.size - cut)
        raise located(name, _line_of(data, start),
                      f"record cut short: {cut} of {len(fields)} numbers ({' '.join(fields)})")
    if not _all_valid(values, fields):
        raise _bad_value_error(name, data, values.reshape(-1, len(fields)), fields)


def _line_of(data: bytes, pos: int) -> int:
    return data.count(b"\n", 0, pos) + 1


def _token_start(data: bytes, index: int) -> int:
    """Byte offset of the ``index``-th (0-based) number in ``data``, found vectorized."""
    # Parsing succeeded, so every byte <= b' ' here is one of the ASCII whitespace separators.
    space = np.frombuffer(data, dtype=np.uint8) <= 32
    starts = np.flatnonzero(~space & np.concatenate(([True], space[:-1])))
    return int(starts[index])


def _bad_token_error(name: str, data: bytes, fields: tuple[str, ...]) -> InputError:
    """The error for the first token that is not a number (only called when parsing failed)."""
    match = _BAD_TOKEN.search(data)
    if match is None:  # NumPy refused something our grammar accepts: name no line
        return InputError(f"{name}: could not read the numbers")
    token, start = match.group(), match.start()
    before = len(data[:start].split()) if _NON_FINITE.fullmatch(token) else 0
    return _token_error(name, token, _line_of(data, start), before, fields)


def _token_error(name: str, token: bytes, line: int, before: int,
                 fields: tuple[str, ...] = FIELDS) -> InputError:
    """The error for ``token``, the first that is not a number, on ``line`` after ``before``
    numbers (which tell its field, for NaN or infinity)."""
    if _NON_FINITE.fullmatch(token):
        return located(name, line, f"NaN or infinity in {fields[before % len(fields)]}")
    try:
        text = token.decode("utf-8")
    except UnicodeDecodeError:
        return located(name, line, "undecodable bytes: this is not an .scf text file")
    shown = text if len(text) <= 40 else text[:40] + "..."
    return located(name, line, f"{shown!r} is not a number")


def _bad_value_error(name: str, data: bytes, records: np.ndarray,
                     fields: tuple[str, ...]) -> InputError:
    """The error for the first out-of-range value in file order; ``records`` is
    (N, len(fields)) float32."""
    index = int(np.argmax(_bad_values(records, fields).ravel()))
    field = fields[index % len(fields)]
    start = _token_start(data, index)
    token = _TOKEN.match(data, start).group()
    line = _line_of(data, start)
    if not np.isfinite(records.flat[index]):
        if _NON_FINITE.fullmatch(token):
            return located(name, line, f"NaN or infinity in {field}")
        # a finite decimal beyond float32's range, e.g. 1e39
        return located(name, line, f"{field} = {token.decode()} is too large for float32")
    token = token.decode()
    if field == "radius":
        return located(name, line, f"radius must be > 0, got {token}")
    return located(name, line, f"{_RANGE[field][2]}: {field} = {token}")
