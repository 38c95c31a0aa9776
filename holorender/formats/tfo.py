"""The .tfo test-object file (thesis §4.1): primitives to be built of spheres.

The first line is the number of primitives; then, for each, a line ``nverts type fill``
followed by ``nverts`` lines ``x y z``. Blank lines and ``#`` comments are allowed.

The thesis' example writes ``type`` and ``fill`` as the letters ``t`` and ``f`` without
defining them. holorender reads them as true/false answers:

* ``type``: is the primitive three-dimensional? ``f`` (flat): 1 vertex a point, 2 a line,
  3 a triangle, 4 or more a planar polygon. ``t`` (a volume): 4 vertices a tetrahedron,
  5 a pyramid (four base corners in order, then the apex). Words: ``flat``/``volume``,
  or the primitive's name (``point``, ``line``, ``triangle``, ``polygon``, ``tetrahedron``,
  ``pyramid``).
* ``fill``: is it filled? ``f``: a frame (its edges only); ``t``: filled (flat) or solid
  (volume). Words: ``frame``, ``filled``, ``hollow`` (a volume's faces only), ``solid``.

Where the letter ``t`` contradicts the vertex count -- the thesis' own extract writes a
three-vertex primitive as ``3 t f`` -- the primitive is the one that count allows (three
vertices: a triangle; a frame stays a frame, anything else is filled), and its
:attr:`Primitive.note` says so, naming the line. Words are taken at their word: ``3 volume
solid`` is an error.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, located
from .base import read_bytes

FLAT_KINDS = {1: "point", 2: "line", 3: "triangle"}
VOLUME_KINDS = {4: "tetrahedron", 5: "pyramid"}
TYPE_WORDS = {"f": "flat", "flat": "flat", "t": "volume", "volume": "volume",
              "point": "flat", "line": "flat", "triangle": "flat", "polygon": "flat",
              "tetrahedron": "volume", "pyramid": "volume"}
FILL_WORDS = {"f": "frame", "frame": "frame", "t": "filled", "filled": "filled",
              "hollow": "hollow", "solid": "solid"}


@dataclass(frozen=True)
class Primitive:
    """One test object: ``kind`` (point, line, triangle, polygon, tetrahedron, pyramid),
    ``fill`` (frame, filled, hollow, solid) and its vertices, float64 ``(nverts, 3)``.
    ``note``: how it was read against its letters (``"x.tfo:2: ..."``), or ``""``."""
    kind: str
    fill: str
    vertices: np.ndarray
    note: str = ""


def read_tfo(path) -> list[Primitive]:
    """Read a .tfo file. Errors name the file and line. Test-object files are written by
    hand and hold a few primitives, so they are read a primitive at a time."""
    name = os.fspath(path)
    try:
        text = read_bytes(name).decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{name}: not a text file") from None
    lines = [(number, line.split("#", 1)[0].split())
             for number, line in enumerate(text.splitlines(), start=1)]
    lines = [(number, words) for number, words in lines if words]
    if not lines:
        raise InputError(f"{name}: empty file (expected the number of primitives)")
    rows = iter(lines)
    number, words = next(rows)
    count = _count(name, number, words)
    primitives = []
    for index in range(count):
        try:
            number, words = next(rows)
        except StopIteration:
            raise InputError(f"{name}: {count} primitives announced, "
                             f"the file ends after {index}") from None
        nverts, kind, fill, note = _header(name, number, words)
        vertices = np.empty((nverts, 3))
        for v in range(nverts):
            try:
                vnumber, vwords = next(rows)
            except StopIteration:
                raise located(name, number, f"primitive {index + 1} announces {nverts} "
                              f"vertices, the file ends after {v}") from None
            vertices[v] = _xyz(name, vnumber, vwords)
        primitives.append(Primitive(kind, fill, vertices, note))
    extra = next(rows, None)
    if extra is not None:
        raise located(name, extra[0], f"more lines than the {count} primitives announced")
    return primitives


def _count(name, number, words) -> int:
    if len(words) != 1 or not words[0].isdigit() or int(words[0]) < 1:
        raise located(name, number, f"expected the number of primitives, got {' '.join(words)!r}")
    return int(words[0])


def _header(name, number, words) -> tuple[int, str, str, str]:
    """``nverts type fill`` -> (nverts, kind, fill, note), with the letters and words
    resolved (``note``: see the module docstring)."""
    if len(words) != 3 or not words[0].isdigit():
        raise located(name, number, f"expected 'nverts type fill', got {' '.join(words)!r}")
    nverts, type_word, fill_word = int(words[0]), words[1].lower(), words[2].lower()
    if type_word not in TYPE_WORDS:
        raise located(name, number, f"unknown type {words[1]!r} (t or volume, f or flat)")
    if fill_word not in FILL_WORDS:
        raise located(name, number,
                      f"unknown fill {words[2]!r} (f or frame, t or filled, hollow, solid)")
    volume = TYPE_WORDS[type_word] == "volume"
    fill = FILL_WORDS[fill_word]
    contradicted = volume and type_word == "t" and nverts not in VOLUME_KINDS and nverts >= 1
    if contradicted:  # the letter against the count: the count wins
        volume = False
        fill = "frame" if fill == "frame" else "filled"
    if volume:
        if nverts not in VOLUME_KINDS:
            raise located(name, number, f"a volume has 4 vertices (tetrahedron) or 5 "
                          f"(pyramid), not {nverts}")
        kind = VOLUME_KINDS[nverts]
        fill = "solid" if fill == "filled" else fill
    else:
        if nverts < 1:
            raise located(name, number, "a primitive needs at least one vertex")
        kind = FLAT_KINDS.get(nverts, "polygon")
        if fill in ("hollow", "solid"):
            raise located(name, number, f"a flat {kind} is frame or filled, not {fill}")
    named = type_word not in ("t", "f", "flat", "volume")  # "tetrahedron", "line", ...
    if named and type_word != kind:
        raise located(name, number, f"a {type_word} cannot have {nverts} vertices")
    note = (f"{name}:{number}: {' '.join(words)!r} says a volume, which has 4 or 5 vertices; "
            f"read as the {kind} ({fill}) its {nverts} make" if contradicted else "")
    return nverts, kind, fill, note


def _xyz(name, number, words) -> np.ndarray:
    try:
        xyz = np.array([float(w) for w in words])
    except ValueError:
        raise located(name, number, f"expected 'x y z', got {' '.join(words)!r}") from None
    if xyz.shape != (3,):
        raise located(name, number, f"expected 'x y z', got {len(words)} numbers")
    if not np.isfinite(xyz).all():
        raise located(name, number, "NaN or infinity in a vertex")
    return xyz
