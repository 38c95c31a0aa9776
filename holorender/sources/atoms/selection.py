"""Which atoms are drawn: selections by name or expression, and slices by planes.

Functions of any :class:`~holorender.sources.atoms.Atoms`, used by the ``[atoms]`` options
``select``, ``hide`` and ``slice`` (see :func:`kept`), by ``[[materials]]`` groups and
``atom_colors``, and by the readers' options::

    mask = chosen(atoms, "resname HOH or (element O and z > 10)")   # (N,) bool
    mask = chosen(atoms, ("H", "water"))                             # names
    mask = sliced(atoms.positions, ((0, 0, 1, 10.0, 4.0, False),))   # a slab 4 wide at z = 10
    protein = without_waters(without_hydrogens(frames[0]))

A selection is either *names* -- elements (``Fe``; types in a file of types: ``1``, ``A``) or
words, ``"H,O"``, ``["water", "Na"]`` -- or an *expression* of the grammar in
:mod:`holorender.sources.atoms.expression` over the atoms' names (:func:`names`): the
columns every frame has (``element``, ``type``, ``id``, ``index``, ``x``, ``y``, ``z``,
``radius``), the file's properties and labels (``b_factor``, ``residue``, a dump's ``c_pe``),
the spellings of VMD, PyMOL and OVITO for them (:data:`ALIASES`: ``resname``, ``name``,
``beta``, ``Position.Z``, ``ParticleType``), and the words of the field (:data:`WORDS`).

The words, as VMD, ChimeraX and PyMOL define them: a residue is a run of atoms of one chain,
residue number and residue name; it is ``protein`` (``nucleic``) where the PDB's chemical
component dictionary, through gemmi's table of residues, has its name as an amino acid
(a nucleotide), and, for names the table does not know (those of MD force fields: ``HSD``,
``CYX``, ``DA5``), where it has the atoms ``N``, ``CA`` and ``C`` (``C1'``, ``C4'`` and
``O4'``), VMD's rule by atom names. ``backbone`` is the atoms ``N CA C O OXT OT1 OT2`` of
protein residues and ``P OP1 OP2 OP3 O1P O2P O5' C5' C4' C3' O3'`` of nucleic ones (as
ChimeraX). ``water`` is the residues :data:`WATERS`, ``ion`` a residue of one atom that is
not water (ChimeraX's monatomic ions), ``ligand`` every other residue (ChimeraX's ligand:
not polymer, solvent or ion; buffers such as glycerol too), ``hydrogen`` the elements H
and D. A source without residue names has no protein, nucleic, water, ion or ligand atoms.

Slices are OVITO's Slice modifier's (``normal``, ``distance``, ``slab_width``, ``inverse``),
measured there: the plane is the points ``p`` with ``n . p = distance``, ``n`` the normal
made unit length (a normal need not be: ``0,0,2`` is ``0,0,1``), in the data's coordinates
(not the cell's origin's: a film's slices stay put). Without a width, the atoms on the side
the normal points to are cut (``n . p - distance > 0``) and those on the plane kept;
``invert`` keeps that side instead (and the plane's atoms). With a width, the atoms within
half of it of the plane are kept (``|n . p - distance| <= width / 2``), and ``invert`` keeps
the rest. Whole atoms are kept or cut, never parts of spheres.
"""

from __future__ import annotations

import difflib
import math
import numbers
import re
from functools import lru_cache
from typing import Callable, Mapping

import numpy as np

from ...core.config import Check, Invalid
from ...errors import InputError
from .expression import ExpressionError, ExpressionSyntaxError, Value, evaluate, parse
from .frames import Atoms, has_elements

WATERS = ("HOH", "WAT", "H2O", "DOD", "D2O", "SOL", "TIP", "TIP3", "TIP4", "TIP5", "TIP3P",
          "TIP4P", "SPC", "SPCE", "T3P", "T4P", "OPC")
HYDROGENS = ("H", "D")  # deuterium too: neutron structures
PROTEIN_ATOMS = ("N", "CA", "C")             # VMD's rule for residue names not tabulated
NUCLEIC_ATOMS = ("C1'", "C4'", "O4'")
PROTEIN_BACKBONE = ("N", "CA", "C", "O", "OXT", "OT1", "OT2")
NUCLEIC_BACKBONE = ("P", "OP1", "OP2", "OP3", "O1P", "O2P", "O5'", "C5'", "C4'", "C3'",
                    "O3'")
#: Other programs' spellings of the atoms' names: VMD and MDAnalysis (``resname``, ``name``,
#: ``resid``, ``beta``, ``segid``), PyMOL (``resn``, ``resi``, ``elem``), OVITO
#: (``Position.Z``, ``ParticleType``, ``ParticleIdentifier``); each the names it may stand
#: for, the first the source has.
ALIASES = {
    "name": ("atom_name",), "atomname": ("atom_name",),
    "resname": ("residue",), "resn": ("residue",),
    "resid": ("residue_number",), "resi": ("residue_number",),
    "resnum": ("residue_number",), "resseq": ("residue_number",),
    "chainid": ("chain",), "chainID": ("chain",), "segid": ("chain",), "segname": ("chain",),
    "beta": ("b_factor",), "bfactor": ("b_factor",), "tempfactor": ("b_factor",),
    "occ": ("occupancy",), "elem": ("element",), "serial": ("id",),
    "charge": ("charge", "q"), "mass": ("mass",),
    "Position.X": ("x",), "Position.Y": ("y",), "Position.Z": ("z",),
    "ParticleType": ("type",), "ParticleIdentifier": ("id",), "ParticleIndex": ("index",),
    "Radius": ("radius",), "Charge": ("charge", "q"), "Mass": ("mass",),
    **{f"{ovito}.{axis.upper()}": tuple(f"{name}{axis}" for name in names)
       for ovito, names in (("Velocity", ("v", "velocities_", "velocity_")),
                            ("Force", ("f", "forces_", "force_")))
       for axis in "xyz"},
}
# names-lists: "H,O", "water, Na" (no character of an expression)
_NAMES = re.compile(r"[^\s,()<>=!&|\"'+*/%^]+(?:\s*,\s*[^\s,()<>=!&|\"'+*/%^]+)*")


# --------------------------------------------------------------------------- the words
def is_hydrogen(atoms: Atoms) -> np.ndarray:
    """``(N,)`` bool: the hydrogen (and deuterium) atoms, by element."""
    if atoms.elements is None:
        return np.zeros(len(atoms), bool)
    return np.isin(atoms.elements, HYDROGENS)


def is_water(atoms: Atoms) -> np.ndarray:
    """``(N,)`` bool: the atoms of water residues (``HOH``, ``WAT``, ``DOD``, ``SOL``, ...,
    in capitals, small letters or capitalized)."""
    residue = atoms.labels.get("residue")
    if residue is None:
        return np.zeros(len(atoms), bool)
    return _waters(residue)


def _waters(residue_names: np.ndarray) -> np.ndarray:
    """bool, shaped as ``residue_names``: which are the names of water."""
    # (np.isin of a few spellings: 4x faster than recasing every atom's name)
    return np.isin(residue_names, [w for name in WATERS
                                   for w in (name, name.lower(), name.capitalize())])


def without_hydrogens(atoms: Atoms) -> Atoms:
    """The atoms less hydrogens (bonds to them dropped)."""
    return atoms.subset(~is_hydrogen(atoms))


def without_waters(atoms: Atoms) -> Atoms:
    """The atoms less waters (bonds to them dropped)."""
    return atoms.subset(~is_water(atoms))


def residues(atoms: Atoms) -> tuple[np.ndarray, np.ndarray] | None:
    """``(residue (N,) int64, starts (R,) int64)``: each atom's residue, a run of
    consecutive atoms of one chain, residue number and residue name (those the source has),
    and the first atom of each; None for a source without residue names."""
    name = atoms.labels.get("residue")
    if name is None or len(atoms) == 0:
        return None
    change = np.ones(len(atoms), bool)
    change[1:] = name[1:] != name[:-1]
    for key in (atoms.labels.get("chain"), atoms.properties.get("residue_number")):
        if key is not None:
            change[1:] |= key[1:] != key[:-1]
    return np.cumsum(change) - 1, np.flatnonzero(change)


@lru_cache(maxsize=4096)
def _tabulated(name: str) -> str:
    """What gemmi's table of residues (the PDB's chemical components) says ``name`` is:
    ``protein``, ``nucleic``, ``other``, or ``unknown`` (a name it does not have)."""
    import gemmi

    found = gemmi.find_tabulated_residue(name)
    if found is None or found.kind == gemmi.ResidueKind.UNKNOWN:
        return "unknown"
    return "protein" if found.is_amino_acid() else "nucleic" if found.is_nucleic_acid() \
        else "other"


def residue_kinds(atoms: Atoms) -> dict[str, np.ndarray] | None:
    """``{"protein" | "nucleic" | "water" | "ion" | "ligand" | "backbone": (N,) bool}``:
    the atoms of each kind of residue, and the backbone's (see the module docstring); None
    without residue names."""
    found = residues(atoms)
    if found is None:
        return None
    residue, starts = found
    count = len(starts)
    # each residue's name looked up once among the few distinct ones
    unique, inverse = np.unique(atoms.labels["residue"][starts], return_inverse=True)
    table = np.array([_tabulated(str(name)) for name in unique.tolist()])[inverse]
    water = _waters(unique)[inverse]
    atom_names = atoms.labels.get("atom_name")

    def having(wanted) -> np.ndarray:  # (R,): the residues with every atom name wanted
        has = np.ones(count, bool)
        for wanted_name in wanted:
            one = np.zeros(count, bool)
            if atom_names is not None:
                one[residue[atom_names == wanted_name]] = True
            has &= one
        return has

    unknown = table == "unknown"
    protein = (table == "protein") | (unknown & having(PROTEIN_ATOMS))
    nucleic = (table == "nucleic") | (unknown & having(NUCLEIC_ATOMS))
    sizes = np.diff(starts, append=len(atoms))
    ion = (sizes == 1) & ~water & ~protein & ~nucleic
    ligand = ~(protein | nucleic | water | ion)
    kinds = {k: v[residue] for k, v in (("protein", protein), ("nucleic", nucleic),
                                        ("water", water), ("ion", ion), ("ligand", ligand))}
    kinds["backbone"] = np.zeros(len(atoms), bool) if atom_names is None else \
        (kinds["protein"] & np.isin(atom_names, PROTEIN_BACKBONE)) \
        | (kinds["nucleic"] & np.isin(atom_names, NUCLEIC_BACKBONE))
    return kinds


#: The words, each naming the atoms it says (see the module docstring).
WORDS = ("all", "none", "hydrogen", "water", "protein", "nucleic", "backbone", "ion",
         "ligand")


class Words:
    """The words' ``(N,)`` bool masks of ``atoms``, ``words("protein")``; the residues'
    kinds are found once for all the words that need them."""

    def __init__(self, atoms: Atoms):
        self.atoms, self._kinds = atoms, None

    def __call__(self, word: str) -> np.ndarray:
        atoms = self.atoms
        if word in ("all", "none"):
            return np.full(len(atoms), word == "all")
        if word == "hydrogen":
            return is_hydrogen(atoms)
        if word == "water":
            return is_water(atoms)
        if self._kinds is None:
            self._kinds = residue_kinds(atoms) or {}
        found = self._kinds.get(word)
        return np.zeros(len(atoms), bool) if found is None else found


# --------------------------------------------------------------------------- names
def names(atoms: Atoms) -> dict[str, Callable[[], np.ndarray]]:
    """The names of ``atoms`` an expression can use, each a function giving its ``(N,)``
    values (numbers or text): the columns every frame has, then the file's properties and
    labels."""
    found = {"element": (lambda: atoms.elements) if has_elements(atoms) else None,
             "type": (lambda: atoms.types) if atoms.types is not None else None,
             "id": (lambda: atoms.ids) if atoms.ids is not None else None,
             "index": lambda: np.arange(len(atoms)),
             "x": lambda: atoms.positions[:, 0], "y": lambda: atoms.positions[:, 1],
             "z": lambda: atoms.positions[:, 2],
             "radius": (lambda: atoms.radii) if atoms.radii is not None else None}
    found = {k: v for k, v in found.items() if v is not None}
    for group in (atoms.properties, atoms.labels):
        found.update({k: (lambda v=v: v) for k in group if k not in found
                      for v in (group[k],)})
    return found


def _lookup(atoms: Atoms) -> Callable[[str], Value | None]:
    own, words = names(atoms), Words(atoms)

    def lookup(name: str) -> Value | None:
        column = name if name in own else next(
            (c for c in ALIASES.get(name, ()) if c in own), None)
        if column is not None:
            values = np.asarray(own[column]())
            kind = "text" if values.dtype.kind in "USO" else "number"
            return Value(kind, values.astype(str) if values.dtype.kind == "O" else values,
                         name, column)
        if name.lower() in WORDS:
            return Value("condition", words(name.lower()), name)
        return None
    return lookup


def _said_names(atoms: Atoms) -> str:
    return (f"{', '.join(names(atoms))}; and the words {', '.join(WORDS)}")


class SelectionError(InputError):
    """A selection that cannot be evaluated on these atoms: ``key`` (``select``) and
    ``detail`` (what is wrong, naming the source's names where a name is unknown), its
    message ``{source}: {key}: {detail}``."""

    def __init__(self, source: str, key: str, detail: str):
        super().__init__(f"{source}: {key}: {detail}")
        self.source, self.key, self.detail = source, key, detail


def chosen(atoms: Atoms, selection, key: str = "select",
           announce: Callable[[str], None] | None = None) -> np.ndarray:
    """``(N,)`` bool: the atoms ``selection`` names -- a tuple of names (elements where the
    file has them, else types, or words; ``announce`` hears of a name no atom has) or an
    expression. :class:`SelectionError` naming the source and ``key`` where the expression
    cannot be evaluated here (an unknown name: one line listing the names it has)."""
    if isinstance(selection, str):
        try:
            return evaluate(selection, _lookup(atoms), len(atoms))
        except ExpressionError as e:
            detail = f"{e} in {selection!r}"
            if e.unknown is not None:
                own = names(atoms)
                known = [*own, *(a for a, c in ALIASES.items() if set(c) & set(own)), *WORDS]
                close = difflib.get_close_matches(e.unknown, known, n=1)
                hint = f" (did you mean {close[0]}?)" if close else ""
                if e.unknown in ALIASES:
                    hint = f" ({e.unknown}: {' or '.join(ALIASES[e.unknown])}, which it lacks)"
                detail += f"{hint}; it has: {_said_names(atoms)}"
            raise SelectionError(atoms.source, key, detail) from None
    mask, words = np.zeros(len(atoms), bool), Words(atoms)
    for name in selection:  # a few names, each a vectorized test
        one, what = named(atoms, name, words)
        if announce is not None and not one.any():
            column = name in names(atoms) or name in ALIASES
            announce(f"{atoms.source}: {key}: no atom is {name}"
                     + ("" if what == "word" else f" (as {what}"
                        + (f"; to select by the atoms' {name}, compare it: {name} > 0)"
                           if column else ")")))
        mask |= one
    return mask


def named(atoms: Atoms, name: str, words: Words | None = None) -> tuple[np.ndarray, str]:
    """``(chosen (N,) bool, what)``: the atoms of ``name``, a word or an element where the
    file has elements, else a type; and what the name was taken for. ``words``: the
    :class:`Words` of ``atoms``, if made already."""
    if name in WORDS:
        return (words or Words(atoms))(name), "word"
    if has_elements(atoms):
        return atoms.elements == name, "element"
    if atoms.types is not None:
        return atoms.types == name, "type"
    return np.zeros(len(atoms), bool), "element or type"


# --------------------------------------------------------------------------- slices
def sliced(positions: np.ndarray, slices) -> np.ndarray:
    """``(N,)`` bool: the atoms at ``positions`` ``(N, 3)`` that every slice of ``slices``
    keeps, each ``(nx, ny, nz, distance, width, invert)`` (see the module docstring)."""
    keep = np.ones(len(positions), bool)
    for nx, ny, nz, distance, width, invert in slices:
        normal = np.array([nx, ny, nz]) / math.hypot(nx, ny, nz)
        side = positions @ normal - distance  # (N,): the signed distance to the plane
        if width > 0:
            keep &= (np.abs(side) > width / 2) if invert else (np.abs(side) <= width / 2)
        else:
            keep &= (side >= 0) if invert else (side <= 0)
    return keep


def kept(atoms: Atoms, select=None, hide=(), slices=(),
         announce: Callable[[str], None] | None = None) -> np.ndarray | None:
    """``(N,)`` bool: the atoms ``select`` (None: all), ``hide`` (none) and every slice of
    ``slices`` leave (names or expressions: :func:`chosen`; slices: :func:`sliced`), or
    None where nothing is asked (every atom is kept). :class:`InputError` if none is
    left."""
    if select is None and not hide and not slices:
        return None
    keep = np.ones(len(atoms), bool) if select is None else \
        chosen(atoms, select, "select", announce)
    if hide:
        hidden = chosen(atoms, hide, "hide", announce)
        if isinstance(hide, str) and announce is not None and not hidden.any():
            announce(f"{atoms.source}: hide: no atom matches {hide!r}")
        keep &= ~hidden
    if slices:
        keep &= sliced(np.asarray(atoms.positions, np.float64), slices)
    if not keep.any():
        asked = [key for key, given in (("select", select is not None), ("hide", hide),
                                        ("slice", slices)) if given]
        said = {"select": "no atom is selected", "hide": "every atom is hidden",
                "slice": "every atom is cut"}
        raise InputError(f"{atoms.source}: {', '.join(asked)}: "
                         + (said[asked[0]] if len(asked) == 1 else "no atom is left"))
    return keep


# --------------------------------------------------------------------------- the checks
class Selection(Check):
    """Names (``"H,water"``, a list, one name or a whole number: a type) as a tuple of
    strings, or an expression (one string, checked by the grammar) as it is given."""

    what = 'names (H,water), a list of them, or an expression ("resname HOH or z > 10")'

    def __call__(self, value):
        if isinstance(value, numbers.Integral) and not isinstance(value, bool):
            return (str(value),)
        if isinstance(value, str):
            text = value.strip()
            if _NAMES.fullmatch(text):
                return tuple(name.strip() for name in text.split(","))
            try:
                parse(text)
            except ExpressionSyntaxError as e:
                raise Invalid(str(e)) from None
            return text
        if not isinstance(value, (list, tuple)):
            self.refuse(value)
        items = [str(v) if isinstance(v, numbers.Integral) and not isinstance(v, bool) else v
                 for v in value]
        if not all(isinstance(v, str) and _NAMES.fullmatch(v.strip()) and "," not in v
                   for v in items):
            raise Invalid("a list holds names (H, water); write an expression as one "
                          f"string, got {value!r}")
        return tuple(v.strip() for v in items)


class Slices(Check):
    """Slices, each ``(nx, ny, nz, distance, width, invert)`` (floats, and a bool), from
    ``"NX,NY,NZ,DISTANCE[,WIDTH][,invert]"`` (several separated by ``;``), a list of four
    to six numbers (and ``true`` or ``"invert"`` last), a table ``{normal = [0, 0, 1],
    distance = 10, width = 4, invert = true}``, or a list of those. ``repeatable``: a flag
    given again adds a slice."""

    what = ("NX,NY,NZ,DISTANCE[,WIDTH][,invert]: a plane's normal (not zero) and distance "
            "from the origin, a slab's width >= 0")
    repeatable = True

    def __call__(self, value):
        if isinstance(value, str):
            parts = [p for p in value.split(";") if p.strip()]
            if not parts:
                self.refuse(value)
            return tuple(self.one(p) for p in parts)
        if isinstance(value, Mapping) or self.single(value):
            return (self.one(value),)
        if not isinstance(value, (list, tuple)):
            self.refuse(value)
        return tuple(s for item in value for s in self(item))

    def parse(self, text):
        """One slice of a flag's text (the flag, given again, adds more)."""
        slices = self(text)
        if len(slices) != 1:
            self.refuse(text)
        return slices[0]

    @staticmethod
    def single(value) -> bool:
        """Whether ``value`` is one slice's list of numbers (not a list of slices)."""
        return isinstance(value, (list, tuple)) and bool(value) and all(
            isinstance(v, (numbers.Real, str)) for v in value) and not isinstance(value[0], str)

    def one(self, value) -> tuple:
        if isinstance(value, Mapping):
            unknown = set(value) - {"normal", "distance", "width", "invert"}
            normal = value.get("normal")
            if unknown or not isinstance(normal, (list, tuple)) or len(normal) != 3:
                self.refuse(value)
            items = [*normal, value.get("distance", 0.0), value.get("width", 0.0),
                     value.get("invert", False)]
        elif isinstance(value, str):
            items = [v.strip() for v in value.replace(" ", ",").split(",") if v.strip()]
        else:
            items = list(value)
        invert = False
        if items and (isinstance(items[-1], bool) or
                      (isinstance(items[-1], str) and items[-1].lower() == "invert")):
            invert = items.pop() is not False
        try:
            values = [float(v) for v in items if not isinstance(v, bool)]
        except (TypeError, ValueError):
            self.refuse(value)
        if len(values) != len(items) or len(values) not in (4, 5) \
                or not all(math.isfinite(v) for v in values) or not any(values[:3]):
            self.refuse(value)
        width = values[4] if len(values) == 5 else 0.0
        if width < 0:
            self.refuse(value)
        return (*values[:4], width, invert)
