"""PLY files: holorender's sphere files, point clouds, and which of those (or a mesh) a PLY is.

One header parser (:func:`read_header`) serves every reader. What a PLY holds is told from the
header alone (:func:`ply_kind`): faces make a mesh (read by trimesh, see
:mod:`.trimesh_io`); vertices with a radius and colors are holorender's spheres; any other
vertices are a point cloud.

Spheres, vertex properties ``x y z radius red green blue``: reading accepts
``binary_little_endian``, ``binary_big_endian`` and ``ascii`` files, ``scale`` as another
name for ``radius``, and colors either as ``uchar`` (0-255, taken as sRGB-encoded as 8-bit
colors in PLY files are, and decoded to linear RGB) or as ``float``/``double`` (taken as
linear RGB in [0, 1], as holorender writes them). Writing produces a standard header with
every property a float32, colors included: a linear float color survives a round trip
exactly, where 8 bits would not. Viewers that expect ``uchar`` colors may show such colors as
black or grey; the geometry opens everywhere (MeshLab, Blender, ParaView).

Point clouds (:func:`read_ply_cloud`): ``x y z``, and whatever else the vertices have.
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..core.atomic import atomic_write
from ..core.colors import srgb_to_linear
from ..errors import InputError, located
from ..sources.pointcloud import Cloud
from ..core.spheres import MATERIAL_PRESETS, SphereSet
from .base import format_rows, material_columns, read_bytes, read_error, spheres_from_columns
from .points import check_finite, check_unit, float32_or_none, radii_and_normals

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
_HEADER_LIMIT = 1 << 16  # bytes of a file read to tell what it holds


@dataclass
class _Element:
    """One ``element`` of the header: its name, item count, header line and properties."""

    name: str
    count: int
    line: int
    props: list[tuple[str, str, int]] = field(default_factory=list)  # (name, PLY type, line)
    list_line: int | None = None  # header line of its first list property, if any

    @property
    def types(self) -> dict[str, str]:
        """``{property: NumPy type code}``."""
        return {p: _TYPES[kind] for p, kind, _ in self.props}


@dataclass
class PlyHeader:
    """A parsed PLY header: ``format`` (``"<"``, ``">"`` or ``"ascii"``), the elements in
    order, the header's line count and the byte offset where the data starts."""

    format: str
    elements: list[_Element]
    lines: int
    data_offset: int

    def element(self, name: str) -> _Element | None:
        return next((e for e in self.elements if e.name == name), None)


def read_header(name: str, data: bytes) -> PlyHeader:
    """Parse the header at the start of ``data`` (the file's bytes, or its first part).
    :class:`InputError` naming ``name`` and the line for anything malformed."""
    if not (data.startswith(b"ply\n") or data.startswith(b"ply\r\n")):
        raise located(name, 1, "not a PLY file (it does not start with 'ply')")
    end = _END_HEADER.search(data)
    if end is None:
        raise InputError(f"{name}: PLY header has no 'end_header' line")
    lines = data[:end.start()].decode("latin-1").split("\n")
    fmt, elements = _parse_header(name, lines)
    return PlyHeader(fmt, elements, len(lines), end.end())


def ply_kind(path) -> str:
    """What the PLY file at ``path`` holds, from its header: ``"mesh"`` (a non-empty
    ``face`` or ``tristrips`` element), ``"spheres"`` (vertices with a radius and colors) or
    ``"cloud"``. :class:`InputError` for a file that cannot be read or is not PLY."""
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            head = f.read(_HEADER_LIMIT)
    except OSError as e:
        raise read_error(name, e) from None
    header = read_header(name, head)
    if any(e.name in ("face", "tristrips") and e.count > 0 for e in header.elements):
        return "mesh"
    vertex = header.element("vertex")
    names = set(vertex.types) if vertex is not None else set()
    return "spheres" if names & {"radius", "scale"} and set(_COLORS) <= names else "cloud"


def read_vertex_columns(path, check=None):
    """A PLY file's vertex element as arrays: ``(name, header, vertex element, {property:
    (N,) array})``. ``check(name, vertex)`` runs on the header before the data is read.
    :class:`InputError` for a file that is not PLY, has no plain vertex element, or whose
    data is cut short or malformed."""
    name = os.fspath(path)
    data = read_bytes(name)
    header = read_header(name, data)
    vertex = header.element("vertex")
    if vertex is None:
        raise InputError(f"{name}: PLY header has no 'element vertex'")
    if vertex.list_line is not None:
        raise located(name, vertex.list_line, "list properties of vertices are not supported")
    if check is not None:
        check(name, vertex)
    if header.format == "ascii":
        columns = _read_ascii(name, data[header.data_offset:], header.lines + 1,
                              header.elements, vertex)
    else:
        columns = _read_binary(name, data, header.data_offset, header.format,
                               header.elements, vertex)
    return name, header, vertex, columns


def read_ply_spheres(path) -> SphereSet:
    """Read the vertices of a PLY file as spheres: float32 centers (N, 3), radii (N,), colors
    (N, 3).

    Raises :class:`InputError` naming the file and, where there is one, the header line:
    not a PLY file, an unsupported format or property type, a missing ``x``/``y``/``z``,
    ``radius`` (or ``scale``) or color property, data cut short, or invalid spheres.
    """
    name, _, vertex, columns = read_vertex_columns(path, check=_check_vertex)
    return _to_spheres(name, columns, vertex, _check_vertex(name, vertex))


def read_ply_cloud(path) -> Cloud:
    """Read the vertices of a PLY file (binary little/big endian or ASCII) as a :class:`Cloud`.

    ``x y z`` are required; ``red green blue`` (uchar 0-255 or ushort: sRGB, decoded; float:
    linear in [0, 1]), ``radius`` (or ``scale``) and ``nx ny nz`` are used when present; every
    other scalar vertex property is kept by name. Other elements (faces) are skipped.
    """
    name, header, vertex, columns = read_vertex_columns(path, check=_check_points)
    types = vertex.types
    lines = {p: n for p, _, n in vertex.props}
    if header.format == "ascii":
        body_line = header.lines + 1 + sum(
            e.count for e in header.elements[:header.elements.index(vertex)])
        where = lambda i: located(name, body_line + i, "")  # noqa: E731
    else:
        where = lambda i: InputError(f"{name}: vertex {i}: ")  # noqa: E731
    col = {p: np.asarray(v, dtype=np.float64) for p, v in columns.items()}
    points = np.column_stack([col["x"], col["y"], col["z"]])
    check_finite(points, where, "point")
    used = {"x", "y", "z"}
    colors = None
    if all(c in types for c in _COLORS):
        kinds = {types[c] for c in _COLORS}
        if len(kinds) != 1 or kinds.pop() not in ("u1", "u2", "f4", "f8"):
            raise located(name, lines["red"], "colors 'red green blue' must all be uchar, "
                                              "ushort or all float")
        rgb = np.column_stack([col[c] for c in _COLORS])
        if types["red"] == "u1":
            colors = srgb_to_linear(rgb / 255.0)
        elif types["red"] == "u2":
            colors = srgb_to_linear(rgb / 65535.0)
        else:
            check_unit(rgb, where, "color")
            colors = rgb
        used |= set(_COLORS)
    radii, normals = radii_and_normals(col, used, where)
    properties = {p: col[p] for p, _, _ in vertex.props if p not in used}
    return Cloud(points, float32_or_none(colors), radii, normals, properties, name)


def _check_points(name, vertex) -> None:
    """A point cloud's vertex element needs x, y, z and at least one point."""
    for p in ("x", "y", "z"):
        if p not in vertex.types:
            raise located(name, vertex.line, f"vertex element has no '{p}' property")
    if vertex.count == 0:
        raise located(name, vertex.line, "no points (element vertex 0)")


def write_ply_spheres(path, spheres: SphereSet, binary: bool = True) -> None:
    """Write ``spheres`` as a PLY point cloud, binary little endian (or ASCII if ``binary=False``).

    Seven float32 vertex properties ``x y z radius red green blue``, then those of the
    spheres' own light and material where they have them: ``emission_red emission_green
    emission_blue``, ``roughness``, ``metallic``, ``transmission``, ``opacity``,
    ``material`` (the preset's index, a whole number: a comment in the header names the
    presets). Colors are linear RGB in [0, 1] (not 0-255), so :func:`read_ply_spheres`
    gives back the same arrays. The file is replaced atomically. Raises
    :class:`InputError` for invalid spheres or an unwritable path.
    """
    name = os.fspath(path)
    spheres.validate(name)
    extra = material_columns(spheres)
    records = np.column_stack([spheres.centers, spheres.radii, spheres.colors,
                               *extra.values()]).astype("<f4")
    header = "\n".join([
        "ply",
        f"format {'binary_little_endian' if binary else 'ascii'} 1.0",
        "comment holorender spheres: red green blue are linear RGB floats in [0, 1]",
        *([f"comment material: {' '.join(f'{i} {p}' for i, p in enumerate(MATERIAL_PRESETS))}"]
          if spheres.material is not None else []),
        f"element vertex {len(records)}",
        *(f"property float {p}" for p in (*_WRITTEN, *extra)),
        "end_header",
        "",
    ]).encode("ascii")
    with atomic_write(name) as f:
        f.write(header)
        if binary:
            f.write(records.tobytes())
        else:
            for chunk in format_rows(records):
                f.write(chunk)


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
    colors = [srgb_to_linear(columns[c] / 255.0) if types[c] == "u1" else columns[c]
              for c in _COLORS]
    spheres = spheres_from_columns(np.column_stack([columns["x"], columns["y"], columns["z"]]),
                                   columns[radius], np.column_stack(colors), columns)
    return spheres.validate(name)
