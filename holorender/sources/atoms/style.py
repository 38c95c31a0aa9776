"""How atoms become spheres: the look of each field's pictures, by default.

:func:`to_spheres` turns one frame (:class:`~holorender.sources.atoms.frames.Atoms`) into a
:class:`~holorender.core.spheres.SphereSet` under :class:`AtomOptions` (a scene file's
``[atoms]`` table, the ``--atom-*`` flags), every step vectorized:

1. ``wrap``: atoms moved into a periodic cell (fractional coordinates mod 1),
   ``repeat``: copies of the cell (a supercell), and ``boundary``: the atoms on the cell's
   (the block's) faces, edges and corners repeated at each equivalent boundary, as VESTA
   draws a crystal (:mod:`~holorender.sources.atoms.boundary`; bonds then join the atoms
   drawn);
2. ``select``, ``hide`` and ``slice`` (:func:`~holorender.sources.atoms.selection.kept`): the
   atoms left out by names or expressions and cut by planes, with their bonds. After wrap
   and repeat (and the copies of boundary atoms they make), so that a slab through a crystal
   keeps every atom in it, images and copies too, and ``z > 10`` means where an atom is
   drawn; before sizes and colors (a colormap spans the atoms shown) and before bonds (none
   is found or drawn to an atom left out);
3. size: ``atom_radius`` (the source's own, van der Waals, covalent, a number) times
   ``atom_scale``, and the style's share of it (ball-and-stick: :data:`BALL_SCALE`);
4. color: ``atom_color_by`` the source's own colors (an OVITO pipeline's), element (Jmol's
   colors), type or any category (chain, residue: a qualitative palette) or per-atom
   property (b_factor, charge: a colormap), then ``atom_colors`` recolors elements or types;
5. bonds (the file's and/or by distance, :mod:`~holorender.sources.atoms.bonds`) and the cell's
   twelve edges as the thesis' lines of spheres.

A *name* in ``select``, ``hide``, ``atom_colors`` and ``atom_materials`` is an element where
the file has elements (``O``, ``Fe``, as the file spells them), else a type (``1``, ``A``), or
a word (``water``, ``protein``, ``ligand``: :data:`~holorender.sources.atoms.selection.WORDS`);
``select`` and ``hide`` also take an expression
(:mod:`~holorender.sources.atoms.expression`).

The spheres come with their :class:`~holorender.sources.material_groups.Labels`: whose atom each
sphere is (a half-bond is its atom's), and the atoms' elements, types and chains, so that
``[[materials]]`` groups can pick atoms by them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, ClassVar

import numpy as np

from ...core.colors import ColorKey
from ...core.config import Boolean, Check, Choice, Color, Number, Numbers, Optional, \
    Options, Pairs, Text, Whole, setting
from ...errors import InputError
from ..material_groups import Labels, MaterialGroup
from ..pointcloud import Colormap, automatic_radius, colormapped
from ...core.spheres import MATERIAL_PRESETS, SphereSet
from .bonds import Bonds, bond_counts, bond_spheres, bond_vectors, cell_spheres, \
    distance_bonds, wrap
from .boundary import TOLERANCE, with_images
from .elements import _natural, atomic_numbers_of, category_colors, distinct, element_colors, \
    element_radii
from .frames import Atoms, has_elements, is_periodic
from .selection import WATERS, Selection, Slices, kept, named

STYLES = ("spacefill", "ball-and-stick", "sticks")
BONDS = ("auto", "off", "file", "distance")
CELLS = ("auto", "on", "off")
#: Ball-and-stick: the balls' share of the space-filling radius.
BALL_SCALE = 0.25
#: Ball-and-stick: the bonds' radius as a share of the median ball's (a carbon's van der
#: Waals ball 0.43 Å, its bonds 0.17 Å).
BOND_SCALE = 0.4
#: Sticks: bonds and atoms of one radius, this share of the median space-filling radius
#: (0.26 Å among carbons, as licorice models).
STICK_SCALE = 0.15
#: The cell's edges: this share of the median atom's drawn radius, or
#: :data:`CELL_LENGTHS` of the sum of the cell vectors' lengths if that is thicker (a box
#: of many small particles).
CELL_SCALE = 0.1
CELL_LENGTHS = 0.001
#: A legend lists this many names at most (elements, types, chains), then how many more.
KEY_ENTRIES = 24


class AtomRadius(Check):
    """``auto``, ``vdw``, ``covalent``, ``file`` or a number > 0."""

    what = "auto, vdw, covalent, file or a number > 0"
    WORDS = ("auto", "vdw", "covalent", "file")

    def __call__(self, value):
        if value in self.WORDS:
            return value
        return Number(positive=True, what=self.what)(value)

    def parse(self, text):
        return text if text in self.WORDS else Number(positive=True, what=self.what).parse(text)


SPAN = Numbers(2, "two numbers lo,hi with lo < hi", lambda s: s[0] < s[1])
REPEAT = Numbers(3, "three whole numbers >= 1 (2,2,1)",
                 lambda n: all(v >= 1 and v == int(v) for v in n))


@dataclass(frozen=True)
class AtomOptions(Options):
    """How atoms become spheres (a scene file's ``[atoms]`` table); lengths in the file's
    units (Å for molecules and crystals)."""

    KIND: ClassVar[str] = "atoms "

    frame: int | None = setting(None, Optional(Whole()), "which frame of a file of many "
                                "(0: the first; -1: the last)", "atoms",
                                shown="0; an MDAnalysis Universe held in memory: its "
                                "current frame")
    trajectory: str | None = setting(
        None, Optional(Text()), "a trajectory (DCD, XTC, TRR, ...) of the source's atoms, the "
        "source its topology (PSF, PDB, GRO, TPR), read through MDAnalysis (the md extra); "
        "in a scene file, relative to it", "atoms", metavar="FILE", shown="none")
    atom_style: str = setting("spacefill", Choice(STYLES),
                              "spacefill (atoms at their van der Waals radii), ball-and-stick "
                              f"(balls at {BALL_SCALE:g} of that, bonds), sticks (bonds and "
                              "atoms of one thin radius)", "atoms",
                              shown="ball-and-stick for crystals, else spacefill")
    atom_radius: str | float = setting(
        "auto", AtomRadius(), "vdw, covalent, file (the source's radii) or one radius; auto: "
        "the source's radii where it gives them (a dump's radius, a GSD's diameter, OVITO's "
        "Radius or its types' radii), else vdw where it has elements, else half the median "
        "nearest-neighbour distance", "atoms", metavar="{auto,vdw,covalent,file,R}")
    atom_scale: float = setting(1.0, Number(positive=True), "every atom's radius times this",
                                "atoms")
    atom_color_by: str = setting(
        "auto", Text(), "element (Jmol's colors; types where the source has no elements), "
        "type, a category of the source (chain, residue: a palette) or a per-atom property "
        "(b_factor, charge: a colormap); auto: the source's own colors where it has them "
        "(an OVITO pipeline's Color, its types' colors), else element", "atoms",
        metavar="BY")
    atom_colormap: str | None = setting(
        None, Optional(Colormap()), "matplotlib colormap for a property", "atoms",
        metavar="NAME", shown="coolwarm for b_factor, as PyMOL's blue-white-red, else viridis")
    atom_color_range: tuple | None = setting(
        None, Optional(SPAN), "the property values at the colormap's ends", "atoms",
        metavar="LO,HI", shown="the values' range")
    atom_colors: tuple = setting(
        (), Pairs(Color(), "NAME=R,G,B pairs (O=1,0,0,Fe=#e06633), linear RGB or #rrggbb"),
        "recolor elements or types", "atoms", metavar="NAME=R,G,B,...", shown="none")
    atom_materials: tuple = setting(
        (), Pairs(Choice(MATERIAL_PRESETS), "NAME=PRESET pairs (Fe=metal,O=glass), PRESET one "
                  "of " + ", ".join(MATERIAL_PRESETS)),
        "material presets for elements or types, as [[materials]] groups after the scene "
        "file's", "atoms", metavar="NAME=PRESET,...", shown="none")
    select: tuple | str | None = setting(
        None, Optional(Selection()), "keep only these atoms: names (elements, types, words "
        "such as protein, ligand) or an expression (\"resname HOH or z > 10\", "
        "\"Position.Z > 10 && ParticleType == 2\")", "atoms", metavar="EXPR",
        shown="all")
    hide: tuple | str = setting((), Selection(), "leave out these elements or types, "
                                f"hydrogen, water (residues {', '.join(WATERS[:3])}, ...), "
                                "any word, or the atoms of an expression", "atoms",
                                metavar="NAME,...|EXPR", shown="none")
    slice: tuple = setting((), Slices(), "keep the atoms on one side of a plane, n . p <= "
                           "DISTANCE (n the unit NORMAL), or within WIDTH/2 of it; invert: "
                           "the other side, or outside the slab, as OVITO's Slice. Given "
                           "again, each applies", "atoms",
                           metavar="NX,NY,NZ,DISTANCE[,WIDTH][,invert]", shown="none")
    bonds: str = setting("auto", Choice(BONDS), "file (the file's bonds), distance (ASE's "
                         "covalent-radius rule), off; auto: for ball-and-stick and sticks, "
                         "the file's and those by distance where the file has elements "
                         "(a PDB's CONECT records list only the unusual ones)", "atoms")
    bond_tolerance: float = setting(
        1.2, Number(positive=True), "bonded when closer than this times the sum of the "
        "covalent radii (ASE's natural_cutoffs factor)", "atoms")
    bond_radius: float | None = setting(
        None, Optional(Number(positive=True)), "the bonds' radius", "atoms", metavar="R",
        shown=f"{BOND_SCALE:g} of the median ball's")
    bond_quality: float = setting(4.0, Number(positive=True),
                                  "the bonds' and cell's spheres 2r/q apart (the line "
                                  "primitive's quality)", "atoms", metavar="Q")
    cell: str = setting("auto", Choice(CELLS), "draw the periodic cell's edges; auto: for "
                        "crystals and simulation boxes (a periodic cell, no chains)", "atoms")
    cell_radius: float | None = setting(
        None, Optional(Number(positive=True)), "the cell's edges' radius", "atoms",
        metavar="R", shown="thin")
    cell_color: tuple = setting((0.0, 0.0, 0.0), Color(), "the cell's edges' color (black, "
                                "as VESTA and OVITO draw them)", "atoms",
                                metavar="R,G,B")
    repeat: tuple = setting((1, 1, 1), REPEAT, "copies of the cell along a, b, c (a "
                            "supercell; the cell drawn is the whole block)", "atoms",
                            metavar="NA,NB,NC")
    wrap: bool | None = setting(None, Optional(Boolean()), "move atoms into the periodic "
                                "cell along its periodic axes (a bond across a face is "
                                "drawn as two halves, each from its atom out)", "atoms",
                                shown="on")
    boundary: bool | None = setting(
        None, Optional(Boolean()), "repeat the wrapped atoms on the cell's faces, edges and "
        "corners at each equivalent boundary, along its periodic axes (VESTA's cell: a "
        "corner atom at all eight corners); bonds then join the atoms drawn, none pointing "
        "out of the cell", "atoms",
        shown="on for crystals (CIF, POSCAR), off for simulation boxes and molecules")
    boundary_tolerance: float = setting(
        TOLERANCE, Number(inside=(0, 0.5)), "boundary: an atom within this fractional "
        "distance of a face is on it", "atoms", metavar="T")


def to_spheres(atoms: Atoms, options: AtomOptions | None = None,
               announce: Callable[[str], None] | None = None) -> tuple[SphereSet, Labels]:
    """The spheres of one frame of ``atoms`` under ``options`` (see the module docstring),
    with their :class:`~holorender.sources.material_groups.Labels`. :class:`InputError` names
    the frame's source."""
    return spheres_and_bonds(atoms, options, announce)[:2]


def spheres_and_bonds(atoms: Atoms, options: AtomOptions | None = None,
                      announce: Callable[[str], None] | None = None,
                      bonds: Bonds | None = None) -> tuple[SphereSet, Labels, Bonds]:
    """:func:`to_spheres`, and the bonds drawn: ``(spheres, labels, bonds)``, the
    :class:`~holorender.sources.atoms.bonds.Bonds`' pairs rows of the atoms left after
    ``repeat``, ``select``, ``hide`` and ``slice``. ``bonds``: draw these (another frame's,
    of as many atoms: the same pairs, each of as many spheres) instead of finding them -- a
    film keeps its first frame's bonds, as finding them by distance costs more than the rest
    of a frame's spheres, and a bond that stretches keeps its spheres, so the frame's spheres
    can be moved; unless this frame's selection keeps other atoms (a slab through a liquid),
    then its own are found."""
    options = options or AtomOptions()
    source = atoms.source
    say = announce or (lambda message: None)
    if len(atoms) == 0:
        raise InputError(f"{source}: no atoms")
    periodic = is_periodic(atoms)
    wrapped = options.wrap is not False and periodic
    if wrapped:
        atoms = dataclasses.replace(atoms, positions=wrap(atoms.positions, atoms.cell,
                                                          atoms.origin, atoms.pbc))
    if options.repeat != (1, 1, 1):
        if atoms.cell is None:
            raise InputError(f"{source}: repeat: it has no cell")
        atoms = atoms.repeat(options.repeat)
    if options.boundary and wrapped:
        atoms = with_images(atoms, options.boundary_tolerance)
        bonds = None  # (another frame's images may be others)
    keep = kept(atoms, options.select, options.hide, options.slice, say)
    if keep is not None:
        # particles of types alone are sized by the spacing of them all, not of those
        # kept (a slab, every tenth atom), as a film is by its first frame's
        radius = spacing_radius(atoms, options)
        if radius is not None:
            options = options.replace(atom_radius=radius)
        atoms = atoms.subset(keep)
    positions = np.asarray(atoms.positions, np.float64)
    numbers = _numbers(atoms)
    full = _radii(atoms, positions, numbers, options)
    if options.atom_scale != 1:  # (a copy of N only where it changes them)
        full = full * options.atom_scale
    colors, key = _colors(atoms, numbers, options, say)

    style = options.atom_style
    bond_radius = options.bond_radius
    if style == "sticks":
        radii = np.full(len(atoms), bond_radius or STICK_SCALE * _median(full))
        bond_radius = radii[0]
    else:
        radii = full * BALL_SCALE if style == "ball-and-stick" else full
        bond_radius = bond_radius or _median(radii) * BOND_SCALE
    # the atoms' spheres, then their bonds', then the cell's: each array's parts
    centers, owners, sizes, paints = [positions], [np.arange(len(atoms))], [radii], [colors]
    if bonds is not None and not _same_kept(bonds.kept, keep):
        bonds = None  # a film's frame whose selection keeps other atoms: its own bonds
    if bonds is None:
        pairs, vectors = _bonds(atoms, positions, numbers, options, say)
        bonds = Bonds(pairs, bond_counts(vectors, options.bond_quality, bond_radius), keep)
    else:
        pairs = bonds.pairs
        vectors = bond_vectors(positions, pairs, atoms.cell, atoms.pbc)
    if len(pairs):
        bond_centers, bond_atoms = bond_spheres(positions, pairs, vectors,
                                                options.bond_quality, bond_radius,
                                                bonds.counts)
        centers.append(bond_centers)
        owners.append(bond_atoms)
        sizes.append(np.full(len(bond_atoms), bond_radius))
        paints.append(np.take(colors, bond_atoms, 0))  # (a fancy index costs 4x more)
    if _draws_cell(atoms, options, periodic):
        edge = options.cell_radius or max(
            CELL_SCALE * _median(radii),
            CELL_LENGTHS * float(np.linalg.norm(atoms.cell, axis=1).sum()))
        cell = cell_spheres(atoms.cell, atoms.origin, options.bond_quality, edge)
        centers.append(cell)
        owners.append(np.full(len(cell), -1))
        sizes.append(np.full(len(cell), edge))
        paints.append(np.broadcast_to(options.cell_color, cell.shape))
    spheres = SphereSet(*map(_joined, (centers, sizes, paints))).validate(source)
    return spheres, Labels(_joined(owners, np.int64), _categories(atoms), atoms, key), bonds


def _joined(parts: list, dtype=np.float32) -> np.ndarray:
    """The arrays ``parts`` one after another as one array of ``dtype`` (the spheres'),
    made once: no float64 copy of N on the way (nor any copy of one part of that type)."""
    if len(parts) == 1 and parts[0].dtype == dtype:
        return parts[0]
    joined = np.empty((sum(len(part) for part in parts), *parts[0].shape[1:]), dtype)
    at = 0
    for part in parts:
        joined[at:at + len(part)] = part
        at += len(part)
    return joined


def _median(radii: np.ndarray) -> float:
    """The median radius (of one radius: no partition of N)."""
    lo = float(radii.min())
    return lo if lo == radii.max() else float(np.median(radii))


def material_groups(options: AtomOptions) -> list[MaterialGroup]:
    """The ``atom_materials`` of ``options`` as ``[[materials]]`` groups, each picking
    the atoms of its name (a word, or an element where the atoms have elements, else a
    type)."""
    return [MaterialGroup(material=preset, select=(name,))
            for name, preset in options.atom_materials]


# ---------------------------------------------------------------------------------------------
# The steps


def _numbers(atoms: Atoms) -> np.ndarray | None:
    """The atoms' atomic numbers ``(N,)``, or None for a file of types only."""
    if not has_elements(atoms):
        return None
    return atomic_numbers_of(atoms.elements)


def _same_kept(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    """Whether two frames' selections (:func:`~holorender.sources.atoms.selection.kept`)
    keep the same atoms."""
    return (a is None and b is None) or (a is not None and b is not None
                                         and np.array_equal(a, b))


def spacing_radius(atoms: Atoms, options: AtomOptions) -> float | None:
    """The radius ``atom_radius = auto`` gives ``atoms`` of types alone (no elements, no
    radii in the file): half the median nearest-neighbour distance; None where ``auto``
    means something else. A film fixes it at its first frame's, as it changes with the
    spacing from frame to frame."""
    if options.atom_radius != "auto" or _numbers(atoms) is not None or atoms.radii is not None:
        return None
    return automatic_radius(np.asarray(atoms.positions, np.float64), 0.5, atoms.source)


def _radii(atoms, positions, numbers, options) -> np.ndarray:
    """The space-filling radius of each atom, ``(N,)`` float64 (before ``atom_scale``)."""
    how = options.atom_radius
    if how == "auto":
        how = "file" if atoms.radii is not None else "vdw" if numbers is not None else None
    if how is None:  # particles of types alone: sized by their spacing, as point clouds
        return np.full(len(atoms), spacing_radius(atoms, options))
    if how == "file":
        if atoms.radii is None:
            raise InputError(f"{atoms.source}: atom_radius: it gives no radii (use auto, "
                             "vdw, covalent or a number)")
        return np.asarray(atoms.radii, np.float64)
    if how in ("vdw", "covalent"):
        if numbers is None:
            raise InputError(f"{atoms.source}: atom_radius: {how} radii need elements; it "
                             "has none (use auto, file or a number)")
        return element_radii(numbers, how)
    return np.full(len(atoms), float(how))


def _colors(atoms, numbers, options, say) -> tuple[np.ndarray, ColorKey]:
    """Each atom's linear RGB, ``(N, 3)`` float64 (float32 by category), and what they mean
    (their legend's :class:`~holorender.core.colors.ColorKey`, made of the same colors)."""
    by = options.atom_color_by
    if by == "auto" and atoms.colors is not None:
        colors = np.array(atoms.colors, np.float64)
        key = None if atoms.types is None else _category_key("type", atoms.types, colors,
                                                              uniform=True)
    elif by in ("auto", "element") and numbers is not None:
        colors = element_colors(numbers)
        key = _element_key(atoms.elements, numbers, colors)
    elif by in ("auto", "element", "type"):
        if by == "type" and atoms.types is None:
            raise InputError(f"{atoms.source}: atom_color_by: it has no types")
        types = atoms.types if atoms.types is not None else np.full(len(atoms), "")
        colors = category_colors(types)
        key = _category_key("type", types, colors)
    elif by in atoms.labels:
        colors = category_colors(atoms.labels[by])
        key = _category_key(by, atoms.labels[by], colors)
    elif by in atoms.properties:
        name = options.atom_colormap or ("coolwarm" if by == "b_factor" else "viridis")
        values = np.asarray(atoms.properties[by], np.float64)
        span = options.atom_color_range
        if span is None:  # the finite values' own range (one value: its colormap's middle);
            # an infinite value gets its end's color, NaN the colormap's bad color
            finite = np.isfinite(values)
            if not finite.any():
                raise InputError(f"{atoms.source}: atom_color_by: {by} is not a finite number "
                                 f"at any of its {len(values):,} atoms")
            lo = float(values.min(where=finite, initial=np.inf))
            hi = float(values.max(where=finite, initial=-np.inf))
            span = (lo, hi) if hi > lo else (lo - 0.5, lo + 0.5)
        colors = colormapped(values, name, span)
        key = ColorKey(by, name, span)
    else:
        have = ", ".join([*(["element"] if numbers is not None else []),
                          *(["type"] if atoms.types is not None else []),
                          *sorted(atoms.labels), *sorted(atoms.properties)])
        raise InputError(f"{atoms.source}: atom_color_by: it has no {by!r} "
                         f"(it has: {have or 'no elements, types, labels or properties'})")
    for name, rgb in options.atom_colors:  # a few names
        chosen, what = named(atoms, name)
        if not chosen.any():
            say(f"{atoms.source}: atom_colors: no atom is {name}"
                + ("" if what == "word" else f" (as {what})"))
            continue
        colors[chosen] = rgb
        if key is not None:  # the name's entry recolored, or one of its own
            entries = dict(key.entries)
            entries[name] = tuple(map(float, rgb))
            key = dataclasses.replace(key, entries=tuple(entries.items()))
    return colors, key


def _element_key(elements: np.ndarray, numbers: np.ndarray, colors: np.ndarray) -> ColorKey:
    """The legend of atoms colored by element: each element present, by atomic number,
    spelled as the file spells it, in its atoms' color."""
    first = _firsts(numbers, int(numbers.max()) + 1)
    present = np.flatnonzero(np.bincount(numbers))
    return _key("element", [(str(elements[i]), colors[i]) for i in first[present]])


def _category_key(by: str, values: np.ndarray, colors: np.ndarray,
                  uniform: bool = False) -> ColorKey | None:
    """The legend of atoms colored by the categories ``values`` ``(N,)``: each name with
    its atoms' color, in natural order (type ``"2"`` before ``"10"``). ``uniform`` (colors
    the source gave, OVITO's): None unless each name's atoms have one color (a color
    coding's meaning is not handed over)."""
    names, inverse = distinct(values)
    first = _firsts(inverse, len(names))
    if uniform and not np.array_equal(colors, colors[first[inverse]]):
        return None
    order = sorted(range(len(names)), key=lambda k: _natural(str(names[k])))  # a few names
    return _key(by, [(str(names[k]), colors[first[k]]) for k in order])


def _firsts(inverse: np.ndarray, count: int) -> np.ndarray:
    """int64 ``(count,)``: the first row of each of ``count`` values, from ``inverse``
    ``(N,)``, each row's value."""
    first = np.zeros(count, np.int64)
    first[inverse[::-1]] = np.arange(len(inverse) - 1, -1, -1)
    return first


def _key(by: str, entries: list) -> ColorKey:
    """A :class:`ColorKey` of ``(name, rgb)`` entries, :data:`KEY_ENTRIES` of them at most."""
    return ColorKey(by, entries=tuple((name, tuple(map(float, rgb)))
                                      for name, rgb in entries[:KEY_ENTRIES]),
                    more=max(0, len(entries) - KEY_ENTRIES))


def _bonds(atoms, positions, numbers, options, say) -> tuple[np.ndarray, np.ndarray]:
    """``(pairs (B, 2), vectors (B, 3))`` of the bonds asked for (none: empty)."""
    none = np.zeros((0, 2), np.int64), np.zeros((0, 3))
    how = options.bonds
    has_file = atoms.bonds is not None and len(atoms.bonds) > 0
    if how == "off" or (how == "auto" and options.atom_style == "spacefill"):
        return none
    if how == "auto" and numbers is None and not has_file:
        say(f"{atoms.source}: no bonds listed and no elements to find them by; "
            "drawing atoms alone")
        return none
    if how == "file" and not has_file:
        raise InputError(f"{atoms.source}: bonds: it lists no bonds (use distance)")
    if how == "distance" and numbers is None:
        raise InputError(f"{atoms.source}: bonds: finding bonds by distance needs elements; "
                         "it has types only (use file)")
    found = [none]
    if has_file and how in ("auto", "file"):
        pairs = np.sort(np.asarray(atoms.bonds, np.int64), axis=1)
        found.append((pairs, bond_vectors(positions, pairs, atoms.cell, atoms.pbc)))
    if numbers is not None and how in ("auto", "distance"):
        found.append(distance_bonds(positions, element_radii(numbers, "covalent"),
                                    options.bond_tolerance, atoms.cell, atoms.origin,
                                    atoms.pbc))
    pairs, vectors = (np.concatenate(parts) for parts in zip(*found))
    # a bond both in the file and found by distance is drawn once; two bonds of one pair
    # of atoms to different images of the other (a small periodic cell) are two bonds
    key = pairs[:, 0] * len(atoms) + pairs[:, 1]
    if is_periodic(atoms):
        crossed = np.rint(np.linalg.solve(atoms.cell.T, (
            vectors - positions[pairs[:, 1]] + positions[pairs[:, 0]]).T).T).astype(np.int64)
        key = key * 125 + (crossed.clip(-2, 2) + 2) @ np.array([25, 5, 1])
    _, first = np.unique(key, return_index=True)
    return pairs[first], vectors[first]


def _draws_cell(atoms: Atoms, options: AtomOptions, periodic: bool) -> bool:
    if options.cell == "on" and atoms.cell is None:
        raise InputError(f"{atoms.source}: cell: it has no cell")
    if options.cell == "auto":
        # a macromolecule's cell is its crystal's, not part of its picture
        return periodic and "chain" not in atoms.labels
    return options.cell == "on"


def _categories(atoms: Atoms) -> dict[str, np.ndarray]:
    """The atoms' categories a group can pick by, ``{name: (N,) str}``."""
    found = {"element": atoms.elements if _numbers(atoms) is not None else None,
             "type": atoms.types, "chain": atoms.labels.get("chain")}
    return {k: np.asarray(v, str) for k, v in found.items() if v is not None}
