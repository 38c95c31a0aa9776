"""A topology and its trajectory (DCD, XTC, TRR, ...) through MDAnalysis: each frame read
when asked for, never the whole trajectory.

Molecular dynamics keeps what the atoms are (names, residues, bonds: a ``.psf``, ``.pdb``,
``.gro``, ``.tpr``) apart from where they go (a ``.dcd``, ``.xtc``, ``.trr``), so the two
files are named apart too: the topology is the source, the trajectory the ``trajectory``
atom option (``--trajectory traj.xtc``, ``[atoms] trajectory = "traj.xtc"``). MDAnalysis
(``pip install 'holorender[md]'``) reads both; one :class:`MDAnalysis.Universe` is opened and
each frame is a seek in its trajectory (DCD and XTC seek by offsets, one frame in memory).
Positions are in Å, the cell from the frame's box lengths and angles; a frame's
``timestep`` is the trajectory's step where it records one (else the frame's index), its
``time`` attribute MDAnalysis' ``ts.time`` (ps).
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from ..errors import InputError
from ..sources.atoms import AtomFrames, Atoms
from .atom_common import normal_case
from .base import read_error

EXTRA = "pip install 'holorender[md]'"


def _mdanalysis(name: str):
    try:
        import MDAnalysis
    except ImportError:
        raise InputError(f"{name}: a topology with a trajectory is read by MDAnalysis, which "
                         f"is not installed: {EXTRA}") from None
    return MDAnalysis


def read_trajectory(topology, trajectory) -> AtomFrames:
    """The frames of ``trajectory`` over the atoms of ``topology`` (paths), each read when
    asked for; :class:`InputError` naming the file for a missing or unreadable one or one
    whose atom count is not the topology's."""
    top, traj = os.fspath(topology), os.fspath(trajectory)
    for name in (top, traj):
        if not os.path.isfile(name):
            raise read_error(name, FileNotFoundError(2, "No such file or directory"))
    mda = _mdanalysis(traj)
    try:
        with warnings.catch_warnings():  # its notes on guessed masses and missing fields
            warnings.simplefilter("ignore")
            universe = mda.Universe(top, traj)
    except Exception as e:  # noqa: BLE001 -- MDAnalysis raises many kinds; one line of it
        text = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise InputError(f"{traj} with {top}: MDAnalysis cannot read them ({text[:200]})") \
            from None
    atoms = universe.atoms
    count = len(universe.trajectory)
    if count == 0 or len(atoms) == 0:
        raise InputError(f"{traj}: no frames" if count == 0 else f"{top}: no atoms")
    elements = _elements(universe)
    labels = {key: np.asarray(getattr(atoms, attr), dtype=str)
              for key, attr in (("atom_name", "names"), ("residue", "resnames"),
                                ("chain", "segids")) if hasattr(atoms, attr)}
    properties = {key: np.asarray(getattr(atoms, attr), dtype=np.float64)
                  for key, attr in (("charge", "charges"), ("residue_number", "resids"))
                  if hasattr(atoms, attr)}
    try:
        bonds = np.asarray(universe.bonds.indices, np.int64).reshape(-1, 2)
    except (AttributeError, mda.exceptions.NoDataError):
        bonds = None
    types = np.asarray(atoms.types, dtype=str) if hasattr(atoms, "types") else None
    from MDAnalysis.lib.mdamath import triclinic_vectors

    def frame(i: int) -> Atoms:
        try:
            step = universe.trajectory[i]
        except Exception as e:  # noqa: BLE001 -- a truncated or corrupt frame
            raise InputError(f"{traj}: frame {i}: cannot be read ({e})") from None
        positions = np.array(atoms.positions, dtype=np.float64)
        cell, pbc = None, np.zeros(3, bool)
        if step.dimensions is not None and np.all(step.dimensions[:3] > 0):
            cell = np.asarray(triclinic_vectors(step.dimensions), np.float64)
            pbc = np.ones(3, bool)
        return Atoms(positions, elements=elements, types=types, ids=np.asarray(atoms.ids),
                     properties=properties, labels=labels, cell=cell, pbc=pbc, bonds=bonds,
                     timestep=int(step.data.get("step", step.frame)), source=f"{traj}[{i}]",
                     attributes={"time": float(step.time)})

    return AtomFrames(count, frame, traj)


def _elements(universe) -> np.ndarray:
    """The atoms' elements ``(N,)``: the topology's, else guessed from the atom names as
    MDAnalysis guesses them (``OH2`` -> ``O``, ``CA`` -> ``C``)."""
    atoms = universe.atoms
    if not hasattr(atoms, "elements"):
        from MDAnalysis.guesser.default_guesser import DefaultGuesser

        guessed = DefaultGuesser(universe).guess_types(atom_types=atoms.names)
        return normal_case(guessed)
    return normal_case(atoms.elements)
