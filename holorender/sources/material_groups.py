"""Materials by group: a scene file's ``[[materials]]`` tables, each giving the spheres of
one color (or all of them) a preset, parameters, an opacity or a glow::

    [[materials]]
    color = [0.9, 0.9, 1.0]     # the spheres of this color (linear RGB, as the file has it)
    material = "glass"

    [[materials]]
    color = [1.0, 0.2, 0.1]
    emission = 4                # a strength times the sphere's color, or [r, g, b] radiance

    [[materials]]               # no color: every sphere
    opacity = 0.8

The spheres of atoms (molecules, crystals, simulations) are also picked by their atoms'
``element``, ``type`` or ``chain``, each a name or a list of names, or by ``select``: names
or an expression, as the ``[atoms]`` table's ``select``
(:mod:`holorender.sources.atoms.selection`); a group that gives several keys picks the
spheres that match them all (and a ``color``, if given)::

    [[materials]]
    element = ["Fe", "Ni"]      # the atoms and half-bonds of iron and nickel
    material = "metal"

    [[materials]]
    chain = "B"
    opacity = 0.3

    [[materials]]
    select = "protein and not backbone"
    opacity = 0.4

Which atom a sphere is comes with the spheres (:class:`Labels`, from
:func:`holorender.sources.atoms.style.to_spheres`), not in the
:class:`~holorender.core.spheres.SphereSet`.

Groups apply in order, a later one over an earlier one where both match. A group that
sets ``roughness``, ``metallic`` or ``transmission`` makes its spheres ``principled``; the
spheres no group's material touches keep the ``material`` setting's preset.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..core.config import RGB, TRIPLE, Check, Choice, Invalid, Names, Number, Optional, Options, \
    setting
from ..core.colors import ColorKey
from ..errors import InputError
from ..core.spheres import MATERIAL_DEFAULTS, MATERIAL_PRESETS, SphereSet
from .atoms.frames import Atoms
from .atoms.selection import Selection, SelectionError
from .atoms.selection import chosen as atoms_chosen


class Emission(Check):
    """A strength (a number >= 0, times the sphere's color) or an RGB radiance."""

    what = "a number >= 0 (times the sphere's color) or three numbers >= 0 (r, g, b)"

    def __call__(self, value):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not value >= 0 or value == float("inf"):
                self.refuse(value)
            return float(value)
        try:
            rgb = TRIPLE(value)
        except Invalid:
            self.refuse(value)
        if min(rgb) < 0:
            self.refuse(value)
        return rgb


UNIT = Number(at_least=0, at_most=1, what="a number in [0, 1]")
#: What a group can pick atoms by, besides color.
CATEGORIES = ("element", "type", "chain")


@dataclass(frozen=True, eq=False)
class Labels:
    """Whose the spheres are: ``owner`` int64 ``(N,)``, each sphere's atom (a row of
    ``values``' arrays; -1: no atom's, as a cell's edges), ``values``, the atoms'
    categories ``{"element" | "type" | "chain": (A,) str}`` that the file has, ``atoms``,
    the :class:`~holorender.sources.atoms.Atoms` drawn (for ``select``), and ``key``, what
    the atoms' colors mean (:class:`~holorender.core.colors.ColorKey`, a legend's), where
    known."""
    owner: np.ndarray
    values: dict
    atoms: Atoms | None = None
    key: ColorKey | None = None

    def picks(self, key: str, names: tuple) -> np.ndarray:
        """bool ``(N,)``: the spheres whose atom's ``key`` is one of ``names``."""
        return self.spheres_of(np.isin(self.values[key], names))

    def spheres_of(self, atoms: np.ndarray) -> np.ndarray:
        """bool ``(N,)``: the spheres of the atoms ``atoms`` ``(A,)`` bool picks."""
        return np.append(atoms, False)[self.owner]  # [-1]: no atom


@dataclass(frozen=True)
class MaterialGroup(Options):
    """One ``[[materials]]`` table: which spheres (``color``, None: all) and what they get
    (None: left as they are)."""

    KIND = "materials "

    color: tuple | None = setting(None, Optional(RGB), "the spheres of this color", "scene")
    element: tuple | None = setting(None, Optional(Names()), "the atoms of these elements",
                                    "scene")
    type: tuple | None = setting(None, Optional(Names()), "the atoms of these types", "scene")
    chain: tuple | None = setting(None, Optional(Names()), "the atoms of these chains",
                                  "scene")
    select: tuple | str | None = setting(None, Optional(Selection()), "the atoms of these "
                                         "names or of this expression", "scene")
    tolerance: float = setting(1e-3, Number(at_least=0), "how far a color may be from "
                               "``color`` in each channel", "scene")
    material: str | None = setting(None, Optional(Choice(MATERIAL_PRESETS)), "their preset",
                                   "scene")
    roughness: float | None = setting(None, Optional(UNIT), "their roughness", "scene")
    metallic: float | None = setting(None, Optional(UNIT), "their metallic", "scene")
    transmission: float | None = setting(None, Optional(UNIT), "their transmission", "scene")
    opacity: float | None = setting(None, Optional(UNIT), "their opacity", "scene")
    emission: float | tuple | None = setting(None, Optional(Emission()), "their glow",
                                             "scene")

    def selects(self, colors: np.ndarray, labels: Labels | None = None,
                where: str = "materials") -> np.ndarray:
        """Which of the spheres of ``colors`` (N, 3) the group is for: bool (N,); by
        category from ``labels`` (:class:`InputError` naming ``where`` and the key if the
        spheres have no such category)."""
        chosen = np.ones(len(colors), bool)
        if self.color is not None:
            chosen &= (np.abs(colors - np.asarray(self.color, np.float32))
                       <= self.tolerance).all(1)
        for key in CATEGORIES:
            names = getattr(self, key)
            if names is None:
                continue
            if labels is None or key not in labels.values:
                have = "spheres of no atoms" if labels is None else \
                    "atoms of no " + ("chains" if key == "chain" else key + "s")
                raise InputError(f"{where}: {key}: the source has {have}")
            chosen &= labels.picks(key, names)
        if self.select is not None:
            if labels is None or labels.atoms is None:
                raise InputError(f"{where}: select: the source has spheres of no atoms")
            try:
                chosen &= labels.spheres_of(atoms_chosen(labels.atoms, self.select))
            except SelectionError as e:
                raise InputError(f"{where}: select: {e.detail}") from None
        return chosen

    def said(self) -> str:
        """What the group picks, in words (``the color 1, 0, 0``, ``element Fe, Ni``)."""
        parts = [f"{key} {', '.join(getattr(self, key))}" for key in CATEGORIES
                 if getattr(self, key) is not None]
        if self.select is not None:
            parts.append("select " + (self.select if isinstance(self.select, str)
                                      else ", ".join(self.select)))
        if self.color is not None:
            parts.insert(0, f"the color {', '.join(f'{c:g}' for c in self.color)}")
        return " and ".join(parts) or "any color"


def read_groups(tables, name: Callable[[int, str], str], where: str) -> list[MaterialGroup]:
    """The checked groups of a scene file's ``[[materials]]`` list; ``name(i, key)`` names
    a value in an error (``scene.toml: [[materials]] 2: opacity``)."""
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise InputError(f"{where}: materials must be [[materials]] tables")
    return [MaterialGroup.from_layers(MaterialGroup.check(table, lambda k, i=i: name(i, k),
                                                          f"{where}: [[materials]] {i + 1}"))
            for i, table in enumerate(tables)]


def apply_groups(spheres: SphereSet, groups: list[MaterialGroup], preset: str,
                 source: str, announce: Callable[[str], None] | None = None,
                 labels: Labels | None = None, names: list[str] | None = None) -> SphereSet:
    """``spheres`` with each group's materials given to the spheres it selects; ``preset``:
    the ``material`` setting, which the others keep; ``labels``: the spheres' atoms, for
    groups by element, type or chain. ``announce`` hears of a group that selects no sphere
    (a mistyped color or element); ``names``: how it and errors name each group (default
    ``[[materials]] 1``, ...)."""
    if not groups:
        return spheres
    n = len(spheres)
    # each array a copy of the spheres' own, else of what its absence means
    start = {**{key: spheres.parameter(key) for key in MATERIAL_DEFAULTS},
             "material": spheres.presets(preset),
             "opacity": np.ones(n, np.float32) if spheres.opacity is None else spheres.opacity,
             "emission": (np.zeros((n, 3), np.float32) if spheres.emission is None
                          else spheres.emission)}
    arrays = {}
    names = names or [f"[[materials]] {number}" for number in range(1, len(groups) + 1)]
    for name, group in zip(names, groups):
        chosen = group.selects(spheres.colors, labels, f"{source}: {name}")
        if not chosen.any() and announce is not None:
            announce(f"{source}: {name}: no sphere has {group.said()}")
        given = {key: getattr(group, key) for key in (*MATERIAL_DEFAULTS, "opacity")
                 if getattr(group, key) is not None}
        if group.material is not None or set(given) & set(MATERIAL_DEFAULTS):
            given["material"] = MATERIAL_PRESETS.index(group.material or "principled")
        if group.emission is not None:
            given["emission"] = (group.emission * spheres.colors[chosen]
                                 if isinstance(group.emission, float) else group.emission)
        for key, value in given.items():
            arrays.setdefault(key, start[key].copy())[chosen] = value
    return spheres.replace(**arrays).validate(source)
