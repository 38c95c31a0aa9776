"""Which atoms are hydrogens or waters, and the atoms without them.

Functions of any :class:`~holorender.sources.atoms.Atoms` that has elements and residue names (a
PDB or mmCIF frame, say), used by the readers' options and by ``hide``::

    protein = without_waters(without_hydrogens(frames[0]))
    mask = is_water(atoms)        # (N,) bool
"""

from __future__ import annotations

import numpy as np

from .frames import Atoms

WATERS = ("HOH", "WAT", "H2O", "DOD", "D2O", "SOL", "TIP", "TIP3", "TIP4", "SPC")
HYDROGENS = ("H", "D")  # deuterium too: neutron structures


def is_hydrogen(atoms: Atoms) -> np.ndarray:
    """``(N,)`` bool: the hydrogen (and deuterium) atoms, by element."""
    if atoms.elements is None:
        return np.zeros(len(atoms), bool)
    return np.isin(atoms.elements, HYDROGENS)


def is_water(atoms: Atoms) -> np.ndarray:
    """``(N,)`` bool: the atoms of water residues (``HOH``, ``WAT``, ``DOD``, ``SOL``, ...)."""
    residue = atoms.labels.get("residue")
    if residue is None:
        return np.zeros(len(atoms), bool)
    return np.isin(np.char.upper(residue), WATERS)


def without_hydrogens(atoms: Atoms) -> Atoms:
    """The atoms less hydrogens (bonds to them dropped)."""
    return atoms.subset(~is_hydrogen(atoms))


def without_waters(atoms: Atoms) -> Atoms:
    """The atoms less waters (bonds to them dropped)."""
    return atoms.subset(~is_water(atoms))
