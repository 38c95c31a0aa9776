"""The tables atoms are drawn by: element colors and radii from ASE, palettes for categories.

Every number comes from ASE's tables (``ase.data``), never typed here:

* colors: Jmol's CPK colors (``ase.data.colors.jmol_colors``). They are display colors
  (sRGB-encoded), so they are decoded to linear RGB: the image then shows Jmol's colors;
* van der Waals radii (``ase.data.vdw_radii``, Å): space-filling models. The table has
  none (NaN) for most transition metals, lanthanides and actinides; those get their covalent
  radius times :data:`VDW_PER_COVALENT`, the median ratio of the two radii over the elements
  that have both (about 1.42), so a missing radius is as big as its neighbours' in the table;
* covalent radii (``ase.data.covalent_radii``, Å): bonds, and ``atom_radius = covalent``.

A symbol the table does not know (``""``, ``"X"``, a force field's ``"CA1"``) is element 0:
Jmol's deep pink for unknown atoms, and the median radius of the known ones.
"""

from __future__ import annotations

import functools
from types import SimpleNamespace

import numpy as np

from ...core.colors import srgb_to_linear

#: Jmol's color for atoms of no known element (#FF1493), linear.
UNKNOWN_COLOR = srgb_to_linear(np.array([255, 20, 147]) / 255)
# matplotlib's qualitative tab10 and tab20 (Tableau's), sRGB in [0, 1], as matplotlib has
# them (a test holds them to it): importing matplotlib for them took a fifth of a second of
# every file of types
TAB10, TAB20 = (np.array([[int(c[i:i + 2], 16) for i in (0, 2, 4)] for c in hexes.split()])
                / 255 for hexes in (
    "1f77b4 ff7f0e 2ca02c d62728 9467bd 8c564b e377c2 7f7f7f bcbd22 17becf",
    "1f77b4 aec7e8 ff7f0e ffbb78 2ca02c 98df8a d62728 ff9896 9467bd c5b0d5 8c564b c49c94 "
    "e377c2 f7b6d2 7f7f7f c7c7c7 bcbd22 dbdb8d 17becf 9edae5"))


@functools.cache
def _tables() -> SimpleNamespace:
    """ASE's tables, read when first needed (importing ASE takes a few tenths of a second,
    and ``import holorender`` leaves it out until atoms need it): ``radii`` by kind and
    atomic number (Å), the missing van der Waals radii filled in; linear ``colors``;
    ``symbols`` to atomic numbers (deuterium and tritium, as PDB files name them, are
    hydrogen), and back (``names``); ``vdw_per_covalent``."""
    from ase.data import atomic_numbers, chemical_symbols, covalent_radii, vdw_radii
    from ase.data.colors import jmol_colors

    has_vdw = ~np.isnan(vdw_radii)
    has_vdw[0] = False  # "X", the dummy atom
    per_covalent = float(np.median(vdw_radii[has_vdw]
                                   / covalent_radii[:len(vdw_radii)][has_vdw]))
    vdw = np.full(len(covalent_radii), np.nan)
    vdw[:len(vdw_radii)] = vdw_radii
    return SimpleNamespace(
        radii={"vdw": np.where(np.isnan(vdw), covalent_radii * per_covalent, vdw),
               "covalent": np.asarray(covalent_radii, np.float64)},
        colors=srgb_to_linear(np.asarray(jmol_colors, np.float64)),
        symbols={**atomic_numbers, "D": 1, "T": 1}, names=np.array(chemical_symbols),
        vdw_per_covalent=per_covalent)


def __getattr__(name):
    if name == "VDW_PER_COVALENT":
        #: The factor from a covalent radius to a van der Waals radius where the table has
        #: none.
        return _tables().vdw_per_covalent
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def distinct(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(names, inverse)`` of the strings ``values`` ``(N,)``, as ``np.unique(values,
    return_inverse=True)`` gives them, but by hashing (Arrow's ``dictionary_encode``): 0.014 s
    against pandas' ``factorize``'s 0.047 s and NumPy's sort of the strings' 0.9 s for 1M
    atoms of 3 types, once a frame in a film; strings of one character by counting their
    code points (no import of Arrow's compute functions, 0.05-0.1 s)."""
    values = np.asarray(values, dtype=str).reshape(-1)
    if values.dtype.itemsize == 4:  # one character (a LAMMPS type 1-9): counted, in NumPy
        codes = np.ascontiguousarray(values).view(np.uint32)
        present = np.flatnonzero(np.bincount(codes))
        rank = np.zeros(len(present) and present[-1] + 1, np.int64)
        rank[present] = np.arange(len(present))
        return present.astype(np.uint32).view(values.dtype), rank[codes]
    import pyarrow as pa
    import pyarrow.compute as pc

    short = values.dtype.itemsize == 8  # two characters (types, elements):
    if short:  # hashed as numbers, handed over as they lie (pa.array would import pandas)
        keys = np.ascontiguousarray(values).view(f"u{values.dtype.itemsize}")
        keys = pa.Array.from_buffers(pa.from_numpy_dtype(keys.dtype), len(keys),
                                     [None, pa.py_buffer(keys)])
    else:
        keys = pa.array(values)
    encoded = pc.dictionary_encode(keys)
    codes = arrow_values(encoded.indices).astype(np.int64)
    names = arrow_values(encoded.dictionary)
    names = names.view(values.dtype) if short else names
    order = np.argsort(names, kind="stable")
    rank = np.empty(len(order), np.int64)
    rank[order] = np.arange(len(order))
    return names[order], rank[codes]


def arrow_values(column) -> np.ndarray | None:
    """An Arrow array (or chunked array) of numbers as a NumPy array, of words as ``str``
    (through their few distinct ones, not a Python object per atom); None for one of
    another type or with nulls. Numbers are copied out of Arrow's buffer: its ``to_numpy``
    imports pandas (0.25 s)."""
    import pyarrow as pa

    array = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    if pa.types.is_string(array.type) or pa.types.is_large_string(array.type):
        import pyarrow.compute as pc  # (0.1-0.3 s to import: only for words)

        encoded = pc.dictionary_encode(array)
        words = np.array(encoded.dictionary.to_pylist(), dtype=str)
        return words[arrow_values(encoded.indices)] if len(words) else np.zeros(len(array), str)
    if not (pa.types.is_integer(array.type) or pa.types.is_floating(array.type)) \
            or array.null_count:
        return None
    kind = "f" if pa.types.is_floating(array.type) else \
        "u" if pa.types.is_unsigned_integer(array.type) else "i"
    dtype = np.dtype(f"{kind}{array.type.bit_width // 8}")
    return np.frombuffer(array.buffers()[1], dtype, len(array),
                         array.offset * dtype.itemsize).copy()


def atomic_numbers_of(symbols: np.ndarray) -> np.ndarray:
    """int64 ``(N,)`` atomic numbers of the element ``symbols`` ``(N,)`` (any case:
    ``"FE"`` is iron); 0 for a symbol the table does not know (or has no color for)."""
    names, inverse = distinct(symbols)
    tables = _tables()
    # one lookup per distinct symbol, not per atom
    numbers = np.array([tables.symbols.get(n[:1].upper() + n[1:].lower(), 0) for n in names],
                       np.int64)
    numbers[numbers >= len(tables.colors)] = 0
    return numbers[inverse]


def element_symbols(numbers: np.ndarray) -> np.ndarray:
    """``(N,)`` str element symbols of the atomic ``numbers`` ``(N,)`` (``"X"`` for 0,
    ASE's dummy atom; ``""`` past the table), by one lookup in the table."""
    names = _tables().names
    numbers = np.asarray(numbers, np.int64)
    known = (numbers >= 0) & (numbers < len(names))
    return np.where(known, names[np.where(known, numbers, 0)], "")


def element_colors(numbers: np.ndarray) -> np.ndarray:
    """float64 ``(N, 3)`` linear RGB: Jmol's color of each atomic number (``UNKNOWN_COLOR``
    for 0)."""
    return np.where(numbers[:, None] > 0, _tables().colors[numbers], UNKNOWN_COLOR)


def element_radii(numbers: np.ndarray, kind: str) -> np.ndarray:
    """float64 ``(N,)`` radii in Å of ``kind`` ``"vdw"`` or ``"covalent"`` for each atomic
    number; the unknown (0) get the median of the known ones' (1.5 Å if none is known)."""
    radii = _tables().radii[kind][numbers]
    known = numbers > 0
    return np.where(known, radii, np.median(radii[known]) if known.any() else 1.5)


def category_colors(values: np.ndarray) -> np.ndarray:
    """float32 ``(N, 3)`` linear RGB (the spheres' type: no float64 copy of N): one color
    per distinct value of ``values`` ``(N,)`` (types, chains, residues) from matplotlib's
    qualitative ``tab10`` (``tab20`` for more than ten, repeating beyond twenty), in
    natural order: type ``"2"`` before ``"10"``."""
    names, inverse = distinct(values)
    order = sorted(range(len(names)), key=lambda k: _natural(names[k]))
    rank = np.empty(len(names), np.int64)
    rank[order] = np.arange(len(names))
    palette = TAB10 if len(names) <= 10 else TAB20
    return srgb_to_linear(palette[rank % len(palette)]).astype(np.float32)[inverse]


def _natural(name: str):
    """A sort key that puts numbers first, in numeric order, then names."""
    return (0, int(name), "") if name.isdigit() else (1, 0, name)
