"""What the readers of scientific files share: a file's first bytes (gzipped or not) for
telling formats apart by content, element symbols in their usual case, the one-line error
for a library's exception, a frame's named values, and its per-atom arrays as properties
and labels."""

from __future__ import annotations

import gzip
import os
import re
import zlib

import numpy as np

from ..errors import InputError
from .base import read_error

HEAD_BYTES = 1 << 16  # enough to see a format's first lines and its first loop


def head(path, size: int = HEAD_BYTES) -> bytes:
    """The first ``size`` bytes of ``path``, decompressed if it ends in ``.gz``;
    :class:`InputError` naming it if it can't be read."""
    name = os.fspath(path)
    try:
        if name.lower().endswith(".gz"):
            with gzip.open(name, "rb") as f:
                return f.read(size)
        with open(name, "rb") as f:
            return f.read(size)
    except OSError as e:
        if isinstance(e, gzip.BadGzipFile):
            raise InputError(f"{name}: not a gzip file") from None
        raise read_error(name, e) from None
    except (EOFError, zlib.error):
        raise InputError(f"{name}: the gzip stream is truncated or corrupt") from None


def read_text_bytes(path) -> bytes:
    """All the bytes of ``path``, decompressed if it ends in ``.gz`` (after :func:`head` has
    checked that it can be read)."""
    return head(path, -1)


NOT_TEXT = "is not text (a binary file, or a damaged one?)"


def first_non_text(data: bytes) -> tuple[int, int] | None:
    """``(line, byte)``: the 0-based line of ``data`` with its first byte that is not UTF-8
    text, and that byte; None if it is all text (one decode, in C)."""
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as e:
        return data.count(b"\n", 0, e.start), data[e.start]
    return None


def not_text_error(path) -> InputError:
    """The one-line error for a text format's file with bytes that are not UTF-8 text,
    naming its first such line."""
    name = os.fspath(path)
    found = first_non_text(read_text_bytes(name))
    if found is None:
        return InputError(f"{name}: bytes that are not text (a binary file, or a damaged "
                          "one?)")
    return InputError(f"{name}:{found[0] + 1}: byte {found[1]:#04x} {NOT_TEXT}")


def normal_case(symbols) -> np.ndarray:
    """``(N,)`` str element symbols as written (``"FE"``, ``"fe"``, ``" C"``) in their usual
    case (``"Fe"``, ``"C"``); ``""`` stays ``""``."""
    symbols = np.char.strip(np.asarray(symbols, dtype=str))
    # the few distinct symbols are recased, then spread back (never a step per atom)
    unique, inverse = np.unique(symbols, return_inverse=True)
    fixed = np.array([s[:1].upper() + s[1:].lower() for s in unique.tolist()], dtype=str)
    return fixed[inverse].reshape(symbols.shape) if len(unique) else symbols


def library_error(name: str, where: str | None, error: BaseException) -> InputError:
    """The one-line :class:`InputError` for ``error`` raised by a library reading ``name``
    (``where``: the frame or line, if known). A line the library names (gemmi's ``12:0(7):``
    and ``Problem in line 12:``) becomes ``name:12:``; the file's name is not said twice."""
    text = " ".join(str(error).split()) or type(error).__name__
    text = text.replace(f"{name}:", "").replace(f": {name}", "").strip()
    line = _LIBRARY_LINE.match(text)
    if line and not where:
        return InputError(f"{name}:{line.group(1) or line.group(2)}: {text[line.end():]}")
    return InputError(f"{name}: {where}: {text}" if where else f"{name}: {text}")


_LIBRARY_LINE = re.compile(r"(?:(\d+):\d+(?:\(\d+\))?:|Problem in line (\d+):)\s*")


def check_positions(name: str, where: str, positions: np.ndarray) -> None:
    """:class:`InputError` naming the first atom whose position is not finite."""
    bad = ~np.isfinite(positions).all(axis=1)
    if bad.any():
        raise InputError(f"{name}: {where}: atom {int(np.argmax(bad)) + 1} has a position "
                         "that is not a finite number")


def scalars(values) -> dict[str, object]:
    """The numbers and words of a mapping (ASE's ``info``, OVITO's global attributes, an
    MDAnalysis frame's ``data``) as Python numbers and strings, the rest left out: a
    frame's :attr:`~holorender.sources.atoms.Atoms.attributes`."""
    out = {}
    for key, value in values.items():
        if isinstance(value, np.generic) and value.dtype.kind in "biufU":
            value = value.item()
        if isinstance(value, (bool, int, float, str)):
            out[str(key)] = value
    return out


def put_column(key: str, values, properties: dict, labels: dict, parts=None) -> bool:
    """The per-atom array ``values`` ``(N,)`` or ``(N, K, ...)`` put under ``key`` (an ASE
    array, a NumPy source's, an OVITO property): words a label (of their first column),
    numbers a property, each column of more one, ``key_x key_y key_z`` (K = 3) or ``key_0
    key_1 ...``, or ``key_{part}`` for each of the columns' names ``parts`` where given (an
    OVITO property's components). False, nothing put, for values of another kind (complex
    numbers, ...)."""
    values = np.asarray(values)
    if values.dtype.kind in "USO":
        labels[key] = values.astype(str).reshape(len(values), -1)[:, 0]
    elif values.dtype.kind not in "biuf":
        return False
    elif values.ndim == 1:
        properties[key] = values.astype(np.float64)
    else:  # (N, K): one property a column; (N, 3, 3) (a tensor an atom) its 9
        values = values.reshape(len(values), -1)
        if not parts:
            parts = "xyz" if values.shape[1] == 3 else map(str, range(values.shape[1]))
        properties.update({f"{key}_{part}": values[:, k].astype(np.float64)
                           for k, part in enumerate(parts)})
    return True
