"""Geomview OFF meshes, ASCII and ``OFF BINARY``, read into a
:class:`~holorender.sources.mesh.Mesh`.

The header keyword is ``[ST][C][N][4][n]OFF``: ``ST`` texture coordinates, ``C`` vertex colors,
``N`` vertex normals per vertex (colors are kept, normals and texture coordinates are read and
dropped). ``4`` (homogeneous 4-D vertices) and ``n`` (a vertex dimension on its own line) are
recognized and refused with a clear message. The keyword itself may be left out (Geomview
allows that): a file that starts with a number is read as plain ``OFF``.

ASCII: ``#`` starts a comment anywhere, running to the end of the line. After the keyword
comes the counts ``V F E`` (``E`` is ignored), then one vertex a line
``x y z [nx ny nz] [r g b [a]] [s t]``, then one face a line ``n i1 ... in [color]``
(indices from 0, faces of any size >= 3, convex or not). A face color is 3 or 4 numbers
(alpha dropped); a single number (an index into a colormap) is refused.

Colors: a section of colors (the vertex colors, or the face colors) whose numbers are all
integers (no decimal point or exponent) with at least one above 1 is read as 8-bit values
0-255: they are divided by 255, taken as **sRGB-encoded** and decoded to linear RGB with the
sRGB curve (IEC 61966-2-1). Otherwise colors are floats in [0, 1], taken as linear RGB as is.
Where only some faces have a color, the others get white (1, 1, 1).

``OFF BINARY``: the line ``OFF BINARY`` (with the same prefixes), then int32 ``V F E``, then
``V`` vertices of float32 (3 coordinates, +3 for ``N``, +4 RGBA for ``C``, +2 for ``ST``), then
each face as int32 ``n``, ``n`` int32 indices, int32 color count ``nc`` and ``nc`` float32
components. Geomview's spec says big-endian, but files written little-endian exist
(``beetle.off`` of pmp-data), and some (that one too) have no per-face color count at all:
the reader tries both byte orders and both face layouts and takes the one whose counts fit
the file size with every face size and index in range.

Reading is vectorized: the text is split into numbers once (:func:`numpy.fromstring`), line
numbers come from a cumulative count of newlines, and the faces' CSR arrays from cumulative
sums; binary files are views of :func:`numpy.frombuffer` (a Python step per *run* of equally
sized faces, not per face). Errors are one line naming the file and the line (ASCII) or the
byte offset (binary).
"""

from __future__ import annotations

import os
import re
import warnings

import numpy as np

from ..core.colors import srgb_to_linear
from ..errors import InputError, located
from ..sources.mesh import Mesh
from .base import read_bytes

_BOM = b"\xef\xbb\xbf"
_COMMENT = re.compile(rb"#[^\n]*")
_HEAD = re.compile(rb"(?:\xef\xbb\xbf)?(?:\s+|#[^\n]*)*(\S+)")
_KEYWORD = re.compile(rb"(ST)?(C)?(N)?(4)?(n)?OFF")
_BINARY = re.compile(rb"[ \t]+BINARY[ \t]*\r?\n")
_NUMBER = re.compile(rb"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf(?:inity)?)",
                     re.IGNORECASE)
_BAD_TOKEN = re.compile(rb"(?<!\S)(?!" + _NUMBER.pattern + rb"(?!\S))\S+", re.IGNORECASE)
_DEFAULT_FACE_COLOR = (1.0, 1.0, 1.0)


def read_off(path) -> Mesh:
    """Read a Geomview OFF file (ASCII or ``OFF BINARY``) into a :class:`Mesh`.

    Vertices are float64 ``(V, 3)``; faces are kept as they are (any size, in CSR form);
    vertex colors (``C`` prefix) and face colors become float32 linear RGB ``(V, 3)`` /
    ``(F, 3)``. 8-bit colors (integers 0-255) are divided by 255 and decoded from sRGB to
    linear with the sRGB curve; float colors in [0, 1] are taken as linear. See the module
    docstring for the layouts.

    Raises :class:`InputError` with one line ``path:line: problem`` (``path:byte N: problem``
    for binary files): not an OFF file, an unsupported keyword, counts that don't match the
    data, a non-number, NaN or infinity in a coordinate, a face with fewer than 3 vertices,
    an index out of range, a colormap index as a face color, a color out of range, a file cut
    short; ``path: problem`` for a missing or unreadable file.
    """
    name = os.fspath(path)
    data = read_bytes(name)
    head = _HEAD.match(data)
    if head is None:
        raise InputError(f"{name}: empty file (no OFF header)")
    token = head.group(1)
    key = _KEYWORD.fullmatch(token)
    if key is None:
        if _NUMBER.fullmatch(token):  # no keyword: Geomview reads it as plain OFF
            return _read_ascii(name, data, head.start(1), flags=(False, False, False))
        shown = token[:30].decode("ascii", "replace")
        raise located(name, _line_of(data, head.start(1)),
                      f"not an OFF file: expected a header such as OFF, COFF, NOFF or "
                      f"OFF BINARY, got {shown!r}")
    st, c, n, four, ndim = (g is not None for g in key.groups())
    line = _line_of(data, head.start(1))
    if four:
        raise located(name, line, f"{token.decode()}: 4-D (homogeneous) OFF vertices are "
                                  "not supported; write x y z vertices (OFF)")
    if ndim:
        raise located(name, line, f"{token.decode()}: OFF with a vertex dimension (nOFF) is "
                                  "not supported; write x y z vertices (OFF)")
    binary = _BINARY.match(data, head.end(1))
    if binary is not None:
        return _read_binary(name, data, binary.end(), (st, c, n))
    if re.match(rb"\s+BINARY(?!\S)", data[head.end(1):head.end(1) + 64]):
        raise located(name, line, "BINARY must follow the keyword on the same line, "
                                  "then a newline")
    blank = data[:head.start(1)] + b" " * len(token) + data[head.end(1):]
    return _read_ascii(name, blank, head.start(1), (st, c, n))


# ----------------------------------------------------------------------------------- ASCII

class _Tokens:
    """All whitespace-separated tokens of a text: byte starts/ends, line numbers, values."""

    def __init__(self, name: str, data: bytes, what: str = "OFF"):
        if data.startswith(_BOM):
            data = b"   " + data[3:]
        if b"#" in data:  # blank comments, keeping every byte offset and newline
            data = _COMMENT.sub(lambda m: b" " * len(m.group()), data)
        self.name, self.data = name, data
        buf = np.frombuffer(data, dtype=np.uint8)
        space = buf <= 32
        word = ~space
        self.starts = np.flatnonzero(word & np.concatenate(([True], space[:-1])))
        self.ends = np.flatnonzero(word & np.concatenate((space[1:], [True]))) + 1
        newlines = np.flatnonzero(buf == 10)
        self.lines = np.searchsorted(newlines, self.starts) + 1
        self.values = self._parse(what)

    def _parse(self, what: str) -> np.ndarray:
        if len(self.starts) == 0:
            return np.zeros(0)
        values = None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", DeprecationWarning)
                values = np.fromstring(self.data, dtype=np.float64, sep=" ")
        except (ValueError, DeprecationWarning):
            pass
        if values is not None and len(values) == len(self.starts):
            return values
        # Find the first token that is not a number (only when something is wrong).
        match = _BAD_TOKEN.search(self.data)
        if match is None:  # NumPy refused something our grammar accepts: name no line
            raise InputError(f"{self.name}: could not read the numbers")
        line = _line_of(self.data, match.start())
        try:
            text = match.group().decode("utf-8")
        except UnicodeDecodeError:
            raise located(self.name, line,
                          f"undecodable bytes: this is not an {what} text file") from None
        shown = text if len(text) <= 40 else text[:40] + "..."
        raise located(self.name, line, f"{shown!r} is not a number")

    def line(self, index) -> int:
        """Line number of token ``index`` (the last line of the file when past the end)."""
        if index >= len(self.starts):
            return self.data.rstrip().count(b"\n") + 1
        return int(self.lines[index])

    def integer_literal(self, index: np.ndarray) -> np.ndarray:
        """bool, per token in ``index``: written without a decimal point or exponent."""
        buf = np.frombuffer(self.data, dtype=np.uint8)
        marks = np.flatnonzero(np.isin(buf, np.frombuffer(b".eEnNiI", dtype=np.uint8)))
        return (np.searchsorted(marks, self.ends[index])
                == np.searchsorted(marks, self.starts[index]))


def _read_ascii(name: str, data: bytes, first: int, flags) -> Mesh:
    """Parse the ASCII OFF ``data`` whose keyword (if any) is already blanked out."""
    st, c, n = flags
    tok = _Tokens(name, data)
    values = tok.values
    if len(values) < 3:
        raise located(name, tok.line(len(values)),
                      "file ends before the counts line 'V F E' (vertices faces edges)")
    counts = values[:3]
    if not (np.all(counts == np.round(counts)) and counts.min() >= 0):
        raise located(name, tok.line(0), "the counts 'V F E' must be whole numbers >= 0, got "
                      + " ".join(tok.data[tok.starts[i]:tok.ends[i]].decode() for i in range(3)))
    nv, nf = int(counts[0]), int(counts[1])
    counts_line = tok.line(0)

    # Lines holding tokens after the counts: a run of tokens per line.
    rest_lines = tok.lines[3:]
    change = np.flatnonzero(np.diff(rest_lines)) + 1
    run_starts = np.concatenate(([0], change)) + 3 if len(rest_lines) else np.zeros(0, np.int64)
    run_lens = np.diff(np.concatenate((run_starts, [len(values)]))).astype(np.int64)
    if len(run_starts) and tok.line(run_starts[0]) == counts_line:
        raise located(name, counts_line, "the counts line 'V F E' must have 3 numbers, "
                                         f"got {3 + run_lens[0]}")
    if len(run_starts) < nv:
        raise located(name, tok.line(len(values)),
                      f"file ends after {len(run_starts)} of {nv} vertices "
                      f"(the counts on line {counts_line})")

    # Vertices: every line the same count of numbers, as the keyword says.
    normal, tex = 3 * n, 2 * st
    allowed = [3 + normal + k + tex for k in ((3, 4) if c else (0,))]
    vlens = run_lens[:nv]
    vwidth = int(vlens[0]) if nv else allowed[0]
    bad = np.flatnonzero(vlens != vwidth) if vwidth in allowed else np.zeros(1, np.int64)
    if len(bad):
        i = int(bad[0])
        keyword = ("ST" if st else "") + ("C" if c else "") + ("N" if n else "") + "OFF"
        expected = " or ".join(map(str, allowed))
        raise located(name, tok.line(run_starts[i]),
                      f"vertex {i} has {vlens[i]} numbers, {keyword} expects {expected} "
                      f"(or the counts on line {counts_line} don't match the data)")
    vend = 3 + nv * vwidth
    vdata = values[3:vend].reshape(nv, vwidth)
    vertices = vdata[:, :3]
    if not np.isfinite(vertices).all():
        i = int(np.argmax(~np.isfinite(vertices).all(axis=1)))
        raise located(name, tok.line(run_starts[i]), f"NaN or infinity in vertex {i}")
    vertex_colors = None
    if c:
        ccount = vwidth - 3 - normal - tex
        rows = 3 + (3 + normal) + np.arange(nv)[:, None] * vwidth + np.arange(ccount)
        vertex_colors = _colors(tok, vdata[:, 3 + normal:3 + normal + 3], rows[:, :3],
                                "vertex")

    # Faces: one a line, 'n i1 .. in [color]'.
    fstarts, flens = run_starts[nv:], run_lens[nv:]
    if len(fstarts) < nf:
        raise located(name, tok.line(len(values)),
                      f"file ends after {len(fstarts)} of {nf} faces "
                      f"(the counts on line {counts_line})")
    if len(fstarts) > nf:
        raise located(name, tok.line(fstarts[nf]),
                      f"more data after the last of {nf} faces (the counts on line "
                      f"{counts_line} don't match the data)")
    sizes_f = values[fstarts] if nf else np.zeros(0)
    bad = np.flatnonzero((sizes_f != np.round(sizes_f)) | (sizes_f < 3))
    if len(bad):
        i = int(bad[0])
        raise located(name, tok.line(fstarts[i]),
                      f"face {i} has {_shown(tok, fstarts[i])} vertices (needs a whole "
                      "number >= 3)")
    sizes = sizes_f.astype(np.int64)
    extra = flens - 1 - sizes
    bad = np.flatnonzero(~np.isin(extra, (0, 3, 4)))
    if len(bad):
        i = int(bad[0])
        line = tok.line(fstarts[i])
        if extra[i] < 0:
            raise located(name, line, f"face {i} says {sizes[i]} vertices but lists "
                                      f"{flens[i] - 1} indices")
        if extra[i] == 1:
            raise located(name, line, f"face {i}: a color given as a colormap index is not "
                                      "supported; give 3 or 4 color components instead")
        raise located(name, line, f"face {i} has {extra[i]} numbers after its {sizes[i]} "
                                  "indices (expected none, or 3 or 4 color components)")
    offsets = np.cumsum(sizes) - sizes
    total = int(sizes.sum())
    positions = np.repeat(fstarts + 1 - offsets, sizes) + np.arange(total)
    index_f = values[positions]
    bad = np.flatnonzero((index_f != np.round(index_f)) | (index_f < 0) | (index_f >= nv))
    if len(bad):
        p = int(positions[bad[0]])
        face = int(np.searchsorted(offsets, bad[0], side="right") - 1)
        raise located(name, tok.line(p), f"face {face}: vertex index {_shown(tok, p)} out of "
                                         f"range (there are {nv} vertices, indexed from 0)")
    face_colors = None
    colored = np.flatnonzero(extra > 0)
    if len(colored):
        rows = (fstarts[colored] + 1 + sizes[colored])[:, None] + np.arange(3)
        got = _colors(tok, values[rows], rows, "face")
        face_colors = np.tile(np.float32(_DEFAULT_FACE_COLOR), (nf, 1))
        face_colors[colored] = got
    return Mesh(vertices, sizes, index_f.astype(np.int64), vertex_colors, face_colors)


def _shown(tok: _Tokens, index) -> str:
    return tok.data[tok.starts[index]:tok.ends[index]].decode("ascii", "replace")


def _colors(tok: _Tokens, rgb: np.ndarray, rows: np.ndarray, what: str) -> np.ndarray:
    """Linear float32 (K, 3) of the (K, 3) color numbers at token positions ``rows``."""
    eight_bit = bool(rgb.size and tok.integer_literal(rows.ravel()).all() and rgb.max() > 1)
    top = 255 if eight_bit else 1
    bad = ~((rgb >= 0) & (rgb <= top))
    if bad.any():
        p = int(rows.ravel()[np.argmax(bad.ravel())])
        scale = "integers 0-255" if eight_bit else "floats in [0, 1]"
        raise located(tok.name, tok.line(p), f"{what} color {_shown(tok, p)} out of range "
                                             f"(colors here are {scale})")
    if eight_bit:
        return srgb_to_linear(rgb / 255.0).astype(np.float32)
    return rgb.astype(np.float32)


def _line_of(data: bytes, pos: int) -> int:
    return data.count(b"\n", 0, pos) + 1


# ---------------------------------------------------------------------------------- binary

class _Misfit(Exception):
    """A binary layout that does not fit the file: message and byte offset."""

    def __init__(self, offset: int, message: str, progress: int = 0):
        super().__init__(message)
        self.offset, self.message, self.progress = offset, message, progress
        self.size_fit = False  # whether the file size fits this layout with every face like the first


def _read_binary(name: str, data: bytes, start: int, flags) -> Mesh:
    """Parse ``OFF BINARY`` data from byte ``start`` (just after the header line)."""
    st, c, n = flags
    vwidth = 3 + 3 * n + 4 * c + 2 * st
    candidates = []  # (order, with_count)
    for order in (">", "<"):
        if len(data) - start >= 12:
            nv, nf, ne = np.frombuffer(data, dtype=order + "i4", count=3, offset=start)
            fit = (nv >= 0 and nf >= 0 and ne >= 0
                   and start + 12 + 4 * int(nv) * vwidth <= len(data))
            if fit:
                candidates += [(order, True), (order, False)]
    if not candidates:
        if len(data) - start < 12:
            raise located(name, f"byte {start}", "file ends before the binary counts V F E")
        raise located(name, f"byte {start}", "binary counts V F E don't fit the file size in "
                      "either byte order (not an OFF BINARY file, or cut short)")
    failures, trailing_ok = [], []
    for order, with_count in candidates:
        try:
            result = _binary_layout(data, start, vwidth, order, with_count)
        except _Misfit as misfit:
            misfit.size_fit = _size_fits(data, start, vwidth, order, with_count)
            failures.append((misfit, order, with_count))
            continue
        rest = data[result[-1]:]
        if not rest:
            return _binary_mesh(name, data, start, vwidth, order, result, flags)
        if rest.isspace() or not rest.strip(b"\0"):
            trailing_ok.append((order, result))
        else:
            failures.append((_Misfit(result[-1], f"{len(rest)} bytes after the last face "
                                     "(counts don't match the data)", 1 << 62),
                             order, with_count))
    if trailing_ok:
        order, result = trailing_ok[0]
        return _binary_mesh(name, data, start, vwidth, order, result, flags)
    misfit, order, with_count = max(failures, key=lambda f: (f[0].size_fit, f[0].progress))
    endian = "big-endian" if order == ">" else "little-endian"
    layout = "with" if with_count else "without"
    raise located(name, f"byte {misfit.offset}",
                  f"{misfit.message} (read as {endian}, faces {layout} a color count)")


def _size_fits(data: bytes, start: int, vwidth: int, order: str, with_count: bool) -> bool:
    """Whether the file is exactly as long as this layout with all faces like the first says."""
    nv, nf, _ = (int(v) for v in np.frombuffer(data, dtype=order + "i4", count=3, offset=start))
    fo = start + 12 + 4 * nv * vwidth
    ints = np.frombuffer(data, dtype=order + "i4", offset=fo, count=(len(data) - fo) // 4)
    if len(ints) == 0 or not 3 <= ints[0] < len(ints):
        return False
    k = int(ints[0])
    nc = int(ints[k + 1]) if with_count and k + 1 < len(ints) else 0
    if not 0 <= nc <= 4:
        return False
    return fo + 4 * nf * (k + 1 + with_count + nc) == len(data)


def _binary_layout(data: bytes, start: int, vwidth: int, order: str, with_count: bool):
    """Faces of a binary OFF in one layout: ``(nv, ints, fo, with_count, firsts, sizes,
    ncolors, end)``: ``firsts`` the int position of each face's ``n`` in ``ints`` (the int32
    words from byte ``fo``), ``sizes`` and ``ncolors`` per face, ``end`` the byte after the
    last face. Raises :class:`_Misfit` where the layout does not fit the data.

    Runs of faces with the same size and color count are found as whole-array checks (one
    Python step per run); where runs are short (faces of mixed sizes) a plain scan over the
    words takes over for a stretch, which is quicker than array calls for tiny runs.
    """
    nv, nf, _ = (int(v) for v in np.frombuffer(data, dtype=order + "i4", count=3, offset=start))
    fo = start + 12 + 4 * nv * vwidth
    ints = np.frombuffer(data, dtype=order + "i4", offset=fo, count=(len(data) - fo) // 4)
    total = len(ints)
    parts_first, parts_size, parts_nc = [], [], []
    p, done, window, words = 0, 0, 64, None
    while done < nf:
        k, nc, stride = _binary_face(ints, p, done, nf, fo, with_count)
        most = min(nf - done, (total - p) // stride, window)
        block = ints[p:p + most * stride].reshape(most, stride)
        same = block[:, 0] == k
        if with_count:
            same &= block[:, 1 + k] == nc
        count = most if same.all() else int(np.argmin(same))
        if count >= 8 or count == nf - done:
            parts_first.append(p + stride * np.arange(count))
            parts_size.append(np.full(count, k))
            parts_nc.append(np.full(count, nc))
            p += count * stride
            done += count
            window = window * 2 if count == most else 64
            continue
        # short runs: scan face by face over native Python ints for a stretch
        if words is None:
            words = memoryview(ints.astype(np.int32))
        firsts, sizes, ncs = [], [], []
        stop = min(nf, done + 65536)
        while done < stop:
            if p >= total:
                raise _Misfit(fo + 4 * p, f"file ends after {done} of {nf} faces", done)
            k = words[p]
            if k < 3:
                raise _Misfit(fo + 4 * p, f"face {done} has {k} vertices (needs at least 3)",
                              done)
            nc = 0
            if with_count:
                if p + 1 + k >= total:
                    raise _Misfit(fo + 4 * p, f"file ends in face {done} of {nf}", done)
                nc = words[p + 1 + k]
                if not 0 <= nc <= 4 or nc == 2:
                    raise _Misfit(fo + 4 * (p + 1 + k), f"face {done} has a color count of "
                                  f"{nc} (expected 0, 3 or 4)", done)
            firsts.append(p)
            sizes.append(k)
            ncs.append(nc)
            p += k + 1 + with_count + nc
            done += 1
        if p > total:
            raise _Misfit(fo + 4 * firsts[-1], f"file ends in face {done - 1} of {nf}", done - 1)
        parts_first.append(np.array(firsts, np.int64))
        parts_size.append(np.array(sizes, np.int64))
        parts_nc.append(np.array(ncs, np.int64))
        window = 64
    cat = lambda parts: np.concatenate(parts).astype(np.int64) if parts else np.zeros(0, np.int64)
    firsts, sizes, ncolors = cat(parts_first), cat(parts_size), cat(parts_nc)
    positions = np.repeat(firsts + 1 - (np.cumsum(sizes) - sizes), sizes) + np.arange(sizes.sum())
    index = ints[positions]
    bad = (index < 0) | (index >= nv)
    if bad.any():
        first = int(np.argmax(bad))
        face = int(np.searchsorted(np.cumsum(sizes), first, side="right"))
        raise _Misfit(fo + 4 * int(positions[first]),
                      f"face {face}: vertex index {int(index[first])} out of range "
                      f"(there are {nv} vertices, indexed from 0)", face)
    return nv, ints, fo, with_count, firsts, sizes, ncolors, index, fo + 4 * p


def _binary_face(ints, p, done, nf, fo, with_count):
    """Size, color count and stride of the face whose ``n`` is at int ``p``; checked."""
    if p >= len(ints):
        raise _Misfit(fo + 4 * p, f"file ends after {done} of {nf} faces", done)
    k = int(ints[p])
    if k < 3:
        raise _Misfit(fo + 4 * p, f"face {done} has {k} vertices (needs at least 3)", done)
    nc = 0
    if with_count:
        if p + 1 + k >= len(ints):
            raise _Misfit(fo + 4 * p, f"file ends in face {done} of {nf}", done)
        nc = int(ints[p + 1 + k])
        if not 0 <= nc <= 4 or nc == 2:
            raise _Misfit(fo + 4 * (p + 1 + k), f"face {done} has a color count of {nc} "
                          "(expected 0, 3 or 4)", done)
    stride = k + 1 + with_count + nc
    if p + stride > len(ints):
        raise _Misfit(fo + 4 * p, f"file ends in face {done} of {nf}", done)
    return k, nc, stride


def _binary_mesh(name, data, start, vwidth, order, result, flags) -> Mesh:
    st, c, n = flags
    nv, ints, fo, with_count, firsts, sizes, ncolors, index, _ = result
    vdata = np.frombuffer(data, dtype=order + "f4", count=nv * vwidth,
                          offset=start + 12).reshape(nv, vwidth)
    vertices = vdata[:, :3].astype(np.float64)
    finite = np.isfinite(vertices).all(axis=1)
    if not finite.all():
        i = int(np.argmin(finite))
        raise located(name, f"byte {start + 12 + 4 * i * vwidth}", f"NaN or infinity in vertex {i}")
    vertex_colors = None
    if c:
        first = 3 + 3 * n
        vertex_colors = _binary_colors(name, vdata[:, first:first + 3],
                                       start + 12 + 4 * first + 4 * vwidth * np.arange(nv),
                                       "vertex")
    face_colors = None
    if ncolors.any():
        if (ncolors == 1).any():
            i = int(np.argmax(ncolors == 1))
            raise located(name, f"byte {fo + 4 * int(firsts[i] + sizes[i] + 2)}",
                          f"face {i}: a color given as a colormap index is not supported; "
                          "give 3 or 4 color components")
        colored = np.flatnonzero(ncolors >= 3)
        at = (firsts[colored] + sizes[colored] + 2)[:, None] + np.arange(3)
        rgb = ints.view(order + "f4")[at]
        face_colors = np.tile(np.float32(_DEFAULT_FACE_COLOR), (len(sizes), 1))
        face_colors[colored] = _binary_colors(name, rgb, fo + 4 * at[:, 0], "face")
    return Mesh(vertices, sizes, index.astype(np.int64), vertex_colors, face_colors)


def _binary_colors(name, rgb, row_offsets, what) -> np.ndarray:
    """float32 (K, 3) of the binary colors ``rgb`` (K, 3), checked; ``row_offsets`` (K,) bytes."""
    good = np.isfinite(rgb) & (rgb >= 0) & (rgb <= 1)
    if not good.all():
        first = int(np.argmin(good.ravel()))
        row, col = divmod(first, 3)
        raise located(name, f"byte {int(row_offsets[row]) + 4 * col}",
                      f"{what} color {float(rgb[row, col]):g} out of range [0, 1]")
    return rgb.astype(np.float32)
