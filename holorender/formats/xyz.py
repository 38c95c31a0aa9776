"""Point clouds as text columns: ``.xyz``, ``.txt`` and ``.csv``, whitespace- or
comma-separated."""

from __future__ import annotations

import io
import os

import numpy as np

from ..errors import InputError, located
from ..sources.pointcloud import Cloud
from .base import read_bytes
from .points import check_finite, float32_or_none, number_colors, radii_and_normals


def read_columns(path) -> Cloud:
    """Read ``.xyz`` / ``.txt`` / ``.csv`` columns (whitespace- or comma-separated) as a cloud.

    Lines starting with ``#`` and blank lines are skipped. A first line of names (for example
    ``x,y,z,intensity``) is allowed: then ``x y z`` (else the first three columns) are the
    points, ``red green blue`` (or ``r g b``) the colors, ``radius``/``scale`` the radii,
    ``nx ny nz`` the normals and every other column a property by its name. Without names:
    3 columns are points, 6 points and colors, any other count points and properties
    ``c3``, ``c4``, ... Colors are floats in [0, 1] (linear) or, if any is > 1, 0-255 sRGB.
    """
    name = os.fspath(path)
    text = read_bytes(name).decode("utf-8", errors="replace")
    first, first_index = None, -1
    for index, line in enumerate(io.StringIO(text)):  # only up to the first data line
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            first, first_index = stripped, index
            break
    if first is None:
        raise InputError(f"{name}: no points (the file is empty)")
    delimiter = "," if "," in first else None
    tokens = [t.strip() for t in (first.split(",") if delimiter else first.split())]
    names = None
    if not all(_is_float(t) for t in tokens):
        names = [t.strip("\"'").lower() for t in tokens]
        if len(set(names)) != len(names):
            raise located(name, first_index + 1, "a column name appears twice")
    skip = first_index + 1 if names else 0
    width = len(tokens)
    if width < 3:
        raise located(name, first_index + 1, f"expected at least 3 columns (x y z), found {width}")
    try:
        values = np.loadtxt(io.StringIO(text), delimiter=delimiter, comments="#", skiprows=skip,
                            ndmin=2, dtype=np.float64)
    except ValueError:
        raise _text_error(name, text, skip, delimiter, width) from None
    if values.size == 0:
        raise InputError(f"{name}: no points (no data lines)")
    if values.shape[1] != width:
        raise _text_error(name, text, skip, delimiter, width)
    where = lambda i: located(name, _data_line(text, skip, i), "")  # noqa: E731
    if names is None:
        names = ["x", "y", "z"] + (["red", "green", "blue"] if width == 6
                                   else [f"c{i}" for i in range(3, width)])
    column = {n: values[:, i] for i, n in enumerate(names)}
    xyz = ("x", "y", "z") if all(a in column for a in "xyz") else tuple(names[:3])
    points = np.column_stack([column[a] for a in xyz])
    check_finite(points, where, "point")
    used = set(xyz)
    colors = None
    for rgb in (("red", "green", "blue"), ("r", "g", "b")):
        if all(c in column for c in rgb) and not used & set(rgb):
            colors = number_colors(np.column_stack([column[c] for c in rgb]), where)
            used |= set(rgb)
            break
    radii, normals = radii_and_normals(column, used, where)
    properties = {n: np.ascontiguousarray(column[n]) for n in names if n not in used}
    return Cloud(points, float32_or_none(colors), radii, normals, properties, name)




def _text_error(name, text, skip, delimiter, width) -> InputError:
    """The error for text columns that did not parse (the error path: line by line)."""
    for number, line in enumerate(text.splitlines()[skip:], start=skip + 1):
        stripped = line.split("#", 1)[0].strip()
        if not stripped:
            continue
        words = [w.strip() for w in (stripped.split(",") if delimiter else stripped.split())]
        bad = next((w for w in words if not _is_float(w)), None)
        if bad is not None:
            return located(name, number, f"{bad!r} is not a number")
        if len(words) != width:
            return located(name, number, f"expected {width} columns, found {len(words)}")
    return InputError(f"{name}: could not read the columns")


def _data_line(text, skip, row) -> int:
    """The 1-based file line of data row ``row`` (the error path: line by line)."""
    seen = -1
    for number, line in enumerate(text.splitlines()[skip:], start=skip + 1):
        if line.split("#", 1)[0].strip():
            seen += 1
            if seen == row:
                return number
    return skip + row + 1


def _is_float(token: str) -> bool:
    try:
        float(token)
        return True
    except ValueError:
        return False
