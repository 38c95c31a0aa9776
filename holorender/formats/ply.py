"""PLY point clouds as spheres: vertex properties ``x y z radius red green blue``.

Reading accepts ``binary_little_endian``, ``binary_big_endian`` and ``ascii`` files, ``scale``
as another name for ``radius``, and colors either as ``uchar`` (0-255, taken as sRGB-encoded
as 8-bit colors in PLY files are, and decoded to linear RGB) or as ``float``/``double``
(taken as linear RGB in [0, 1], as holorender writes them). Other vertex properties and other
elements are ignored.

Writing produces a standard header (``ply``, ``format binary_little_endian 1.0``,
``element vertex N``, ``property float x`` ...) with every property a float32, colors
included: a linear float color survives a round trip exactly, where 8 bits would not.
Viewers that expect ``uchar`` colors may show such colors as black or grey; the geometry
opens everywhere (MeshLab, Blender, ParaView).
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..atomic import atomic_write
from ..errors import InputError, located
from ..spheres import SphereSet
from .scf import format_rows, read_bytes

# PLY scalar type names (both the classic and the sized spellings) -> NumPy type codes.
_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_FORMATS = {"binary_little_endian": "<", "binary_big_endian": ">", "ascii": "ascii"}
_END_HEADER = re.compile(rb"^end_header[ \t]*(?:\r?\n|\Z)", re.MULTILINE)
_NUMBER = re.compile(rb"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf(?:inity)?)",
                     re.IGNORECASE)
_COLORS = ("red", "green", "blue")
_WRITTEN = ("x", "y", "z", "radius", "red", "green", "blue")


@dataclass
class _Element:
    """One ``element`` of the header: its name, item count, header line and properties."""

    name: str
    count: int
    line: int
    props: list[tuple[str, str, int]] = field(default_factory=list)  # (name, PLY type, line)
    list_line: int | None = None  # header line of its first list property, if any


def read_vertex_columns(path, check=None):
    """A PLY file's vertex element as arrays: ``(name, header lines, format, elements,
    vertex element, {property: (N,) array})``. ``check(name, vertex)`` runs on the header
    before the data is read. :class:`InputError` for a file that is not PLY, has no plain
    vertex element, or whose data is cut short or malformed."""
    name = os.fspath(path)
    data = read_bytes(name)
    if not (data.startswith(b"ply\n") or data.startswith(b"ply\r\n")):
        raise located(name, 1, "not a PLY file (it does not start with 'ply')")
    end = _END_HEADER.search(data)
    if end is None:
        raise InputError(f"{name}: PLY header has no 'end_header' line")
    header = data[:end.start()].decode("latin-1").split("\n")
    fmt, elements = _parse_header(name, header)
    vertex = next((e for e in elements if e.name == "vertex"), None)
    if vertex is None:
        raise InputError(f"{name}: PLY header has no 'element vertex'")
    if vertex.list_line is not None:
        raise located(name, vertex.list_line, "list properties of vertices are not supported")
    if check is not None:
        check(name, vertex)
    body_line = len(header) + 1  # the file line where the data starts (ascii only)
    if fmt == "ascii":
        columns = _read_ascii(name, data[end.end():], body_line, elements, vertex)
    else:
        columns = _read_binary(name, data, end.end(), fmt, elements, vertex)
    return name, header, fmt, elements, vertex, columns


def read_ply_spheres(path) -> SphereSet:
    """Read the vertices of a PLY file as spheres: float32 centers (N, 3), radii (N,), colors (N, 3).

    Raises :class:`InputError` naming the file and, where there is one, the header line:
    not a PLY file, an unsupported format or property type, a missing ``x``/``y``/``z``,
    ``radius`` (or ``scale``) or color property, data cut short, or invalid spheres.
    """
    name, _, _, _, vertex, columns = read_vertex_columns(path, check=_check_vertex)
    return _to_spheres(name, columns, vertex, _check_vertex(name, vertex))


def write_ply_spheres(path, spheres: SphereSet, binary: bool = True) -> None:
    """Write ``spheres`` as a PLY point cloud, binary little endian (or ASCII if ``binary=False``).

    Seven float32 vertex properties ``x y z radius red green blue``; colors are linear RGB
    in [0, 1] (not 0-255), so :func:`read_ply_spheres` gives back the same arrays. The file is
    replaced atomically. Raises :class:`InputError` for invalid spheres or an unwritable path.
    """
    name = os.fspath(path)
    spheres.validate(name)
    records = np.column_stack([spheres.centers, spheres.radii, spheres.colors]).astype("<f4")
    header = "\n".join([
        "ply",
        f"format {'binary_little_endian' if binary else 'ascii'} 1.0",
        "comment holorender spheres: red green blue are linear RGB floats in [0, 1]",
        f"element vertex {len(records)}",
        *(f"property float {p}" for p in _WRITTEN),
        "end_header",
        "",
    ]).encode("ascii")
    try:
        with atomic_write(name) as f:
            f.write(header)
            if binary:
                f.write(records.tobytes())
            else:
                for chunk in format_rows(records):
                    f.write(chunk)
    except OSError as e:
        raise InputError(f"{name}: cannot write: {e.strerror or e}") from None


def _parse_header(name: str, lines: list[str]) -> tuple[str, list[_Element]]:
    """Return the format (``"<"``, ``">"`` or ``"ascii"``) and the elements of a PLY header."""
    fmt, elements = None, []
    for number, raw in enumerate(lines[1:], start=2):
        words = raw.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        keyword = words[0]
        if keyword == "format" and len(words) == 3:
            if words[1] not in _FORMATS:
                raise located(name, number, f"unsupported PLY format '{words[1]}'")
            fmt = _FORMATS[words[1]]
        elif keyword == "element" and len(words) == 3 and words[2].isdigit():
            elements.append(_Element(words[1], int(words[2]), number))
        elif keyword == "property" and elements and len(words) >= 3:
            element = elements[-1]
            if words[1] == "list" and len(words) == 5:
                if element.list_line is None:
                    element.list_line = number
                continue
            if len(words) != 3:
                raise located(name, number, f"malformed header line: {raw.strip()!r}")
            if words[1] not in _TYPES:
                raise located(name, number, f"unsupported property type '{words[1]}'")
            if any(p[0] == words[2] for p in element.props):
                raise located(name, number, f"property '{words[2]}' appears twice")
            element.props.append((words[2], words[1], number))
        else:
            raise located(name, number, f"malformed header line: {raw.strip()!r}")
    if fmt is None:
        raise InputError(f"{name}: PLY header has no 'format' line")
    return fmt, elements


def _read_binary(name, data, offset, byte_order, elements, vertex) -> dict[str, np.ndarray]:
    """Return each vertex property as an (N,) array, read in one ``np.frombuffer``."""
    for element in elements[:elements.index(vertex)]:
        if element.list_line is not None:  # its size is only known by reading every item
            raise located(name, element.list_line,
                          f"cannot skip element '{element.name}' with list properties "
                          "stored before the vertices")
        offset += element.count * _dtype(element, byte_order).itemsize
    dtype = _dtype(vertex, byte_order)
    available = max(len(data) - offset, 0)
    if available < vertex.count * dtype.itemsize:
        raise located(name, vertex.line,
                      f"data cut short: {vertex.count} vertices need "
                      f"{vertex.count * dtype.itemsize} bytes, the file has {available}")
    table = np.frombuffer(data, dtype=dtype, count=vertex.count, offset=offset)
    return {p: table[p] for p in dtype.names}


def _read_ascii(name, body, first_line, elements, vertex) -> dict[str, np.ndarray]:
    """Return each vertex property as an (N,) float64 array; one vertex per line of ``body``."""
    skip = sum(e.count for e in elements[:elements.index(vertex)])
    lines = body.split(b"\n", skip + vertex.count)
    vertex_lines = lines[skip:skip + vertex.count]
    if len(lines) <= skip + vertex.count:  # the data ends early: blank lines at the end don't count
        while vertex_lines and not vertex_lines[-1].strip():
            vertex_lines.pop()
    width = len(vertex.props)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", DeprecationWarning)  # older NumPy only warns
            text = b"\n".join(vertex_lines)
            # NumPy's parser returns [-1.] for all-whitespace text
            values = np.fromstring(text, sep=" ") if text and not text.isspace() else np.empty(0)
    except (ValueError, DeprecationWarning):
        values = None
    if values is None or values.size != vertex.count * width:
        raise _ascii_error(name, vertex_lines, first_line + skip, vertex)
    values = values.reshape(vertex.count, width)
    return {p[0]: values[:, i] for i, p in enumerate(vertex.props)}


def _ascii_error(name, vertex_lines, first_line, vertex) -> InputError:
    """The error for ASCII vertex data that did not parse (the error path: line by line)."""
    width = len(vertex.props)
    for number, line in enumerate(vertex_lines, start=first_line):
        words = line.split()
        bad = next((w for w in words if not _NUMBER.fullmatch(w)), None)
        if bad is not None:
            return located(name, number, f"{bad.decode('latin-1')!r} is not a number")
        if len(words) != width:
            return located(name, number, f"expected {width} numbers per vertex, found {len(words)}")
    if len(vertex_lines) < vertex.count:
        return located(name, vertex.line, f"data cut short: {vertex.count} vertices declared, "
                                          f"{len(vertex_lines)} found")
    return InputError(f"{name}: could not read the vertex data")


def _dtype(element: _Element, byte_order: str) -> np.dtype:
    return np.dtype([(p, byte_order + _TYPES[kind]) for p, kind, _ in element.props])


def _check_vertex(name: str, vertex: _Element) -> str:
    """Check that the vertices have what a sphere needs; return the radius property's name."""
    types = {p: kind for p, kind, _ in vertex.props}
    for p in ("x", "y", "z"):
        if p not in types:
            raise located(name, vertex.line, f"vertex element has no '{p}' property")
    radius = next((p for p in ("radius", "scale") if p in types), None)
    if radius is None:
        raise located(name, vertex.line, "vertex element has no 'radius' (or 'scale') property")
    for c in _COLORS:
        if c not in types:
            raise located(name, vertex.line, f"vertex element has no '{c}' property")
        if _TYPES[types[c]] not in ("u1", "f4", "f8"):
            line = next(n for p, _, n in vertex.props if p == c)
            raise located(name, line, f"color '{c}' must be uchar or float, got {types[c]}")
    return radius


def _to_spheres(name, columns, vertex, radius) -> SphereSet:
    """The validated spheres from the vertex columns, each an (N,) array."""
    types = {p: _TYPES[kind] for p, kind, _ in vertex.props}
    colors = [_srgb_to_linear(columns[c] / 255.0) if types[c] == "u1" else columns[c]
              for c in _COLORS]
    spheres = SphereSet(np.column_stack([columns["x"], columns["y"], columns["z"]]),
                        columns[radius], np.column_stack(colors))
    return spheres.validate(name)


def _srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """Decode sRGB-encoded values (any shape, in [0, 1]) to linear RGB."""
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
