"""What the readers of scientific files share: a file's first bytes (gzipped or not) for
telling formats apart by content, element symbols in their usual case, and the one-line
error for a library's exception."""

from __future__ import annotations

import gzip
import os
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
    (``where``: the frame or line, if known)."""
    text = " ".join(str(error).split()) or type(error).__name__
    return InputError(f"{name}: {where}: {text}" if where else f"{name}: {text}")


def check_positions(name: str, where: str, positions: np.ndarray) -> None:
    """:class:`InputError` naming the first atom whose position is not finite."""
    bad = ~np.isfinite(positions).all(axis=1)
    if bad.any():
        raise InputError(f"{name}: {where}: atom {int(np.argmax(bad)) + 1} has a position "
                         "that is not a finite number")
