"""A topology and its trajectory (DCD, XTC, TRR, ...) through MDAnalysis: each frame read
when asked for, never the whole trajectory; and an MDAnalysis ``Universe`` or ``AtomGroup``
held in memory, read the same way (:func:`group_frames`).

Molecular dynamics keeps what the atoms are (names, residues, bonds: a ``.psf``, ``.pdb``,
``.gro``, ``.tpr``) apart from where they go (a ``.dcd``, ``.xtc``, ``.trr``), so the two
files are named apart too: the topology is the source, the trajectory the ``trajectory``
atom option (``--trajectory traj.xtc``, ``[atoms] trajectory = "traj.xtc"``). MDAnalysis
(``pip install 'holorender[md]'``) reads both; one :class:`MDAnalysis.Universe` is opened and
each frame is a seek in its trajectory (DCD and XTC seek by offsets, one frame in memory).
Positions are in Å, the cell from the frame's box lengths and angles.

What a frame gives, where the topology has it: ``elements`` (else guessed from the atom
names, as MDAnalysis guesses them), ``types``, ``ids``, ``radii`` (a PQR's), ``labels``
``atom_name``, ``residue``, ``chain`` (the chain ids, else the segment ids) and ``segment``,
``properties`` ``charge``, ``mass``, ``residue_number``, ``b_factor``, ``occupancy`` and the
frame's ``velocity_x ...`` and ``force_x ...``, the ``bonds`` within the atoms, as
``attributes`` the frame's ``time`` (ps), ``frame`` and MDAnalysis' other numbers of it
(``step``, ``dt``), and as its ``timestep`` the trajectory's step where it records one (a
DCD's, an XTC's), else the frame's index.
"""

from __future__ import annotations

import gc
import os
import sys
import traceback
import warnings

import numpy as np

from ..errors import InputError
from ..sources.atoms import AtomFrames, Atoms
from .atom_common import check_positions, normal_case, scalars
from .base import read_error

EXTRA = "pip install 'holorender[md]'"
# (topology attribute, its name here): categories, then numbers
_LABELS = (("names", "atom_name"), ("resnames", "residue"), ("segids", "segment"))
_PROPERTIES = (("charges", "charge"), ("masses", "mass"), ("resids", "residue_number"),
               ("tempfactors", "b_factor"), ("occupancies", "occupancy"))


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
        _drop_quietly(e)
        raise InputError(f"{traj} with {top}: MDAnalysis cannot read them ({text[:200]})") \
            from None
    if len(universe.atoms) == 0:
        raise InputError(f"{top}: no atoms")
    return group_frames(universe.atoms, traj, restore=False)


def _drop_quietly(error: BaseException) -> None:
    """The objects ``error``'s frames hold, let go now, their ``__del__`` errors unsaid: a
    reader that failed in its ``__init__`` (a DCD cut inside its header) raises from
    ``__del__`` as well (DCDReader has no ``_file``), which Python printed, a traceback
    after the one-line error, whenever it was collected."""
    hook = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: None
    try:
        traceback.clear_frames(error.__traceback__)
        gc.collect()
    finally:
        sys.unraisablehook = hook


def group_frames(group, name: str, restore: bool = True) -> AtomFrames:
    """The frames of an MDAnalysis ``AtomGroup`` (a Universe's ``atoms``): its universe's
    trajectory, each frame a seek in it, read when asked for and named ``name`` in
    messages. The topology's arrays are taken once, each frame's positions, box and time
    when it is read. ``restore`` (a Universe the user holds): its current frame is read as
    it holds it, not again from its file, and after reading another the trajectory is put
    back as it was (:func:`_put_back`); ``current`` is that frame. An
    updating selection's atoms are those it holds now, in every frame (the topology's
    arrays are one frame's)."""
    import MDAnalysis as mda
    from MDAnalysis.lib.mdamath import triclinic_vectors

    group = group.atoms  # (an UpdatingAtomGroup's atoms now, a static group)
    trajectory = universe_trajectory(group.universe)
    count = len(trajectory) if trajectory is not None else 0
    if count == 0 or len(group) == 0:
        raise InputError(f"{name}: no frames" if count == 0 else f"{name}: no atoms")
    with warnings.catch_warnings():  # its notes on guessed elements
        warnings.simplefilter("ignore")
        elements = _elements(group)
    labels = {key: np.asarray(getattr(group, attr), dtype=str)
              for attr, key in _LABELS if hasattr(group, attr)}
    chains = getattr(group, "chainIDs", None)
    if chains is not None and np.any(np.asarray(chains, dtype=str) != ""):
        labels["chain"] = np.asarray(chains, dtype=str)
    elif "segment" in labels:
        labels["chain"] = labels["segment"]
    properties = {key: np.asarray(getattr(group, attr), dtype=np.float64)
                  for attr, key in _PROPERTIES if hasattr(group, attr)}
    types = np.asarray(group.types, dtype=str) if hasattr(group, "types") else None
    radii = np.asarray(group.radii, np.float64) if hasattr(group, "radii") else None
    ids = np.asarray(group.ids, np.int64) if hasattr(group, "ids") else None
    bonds = _bonds(group, mda)
    many = count > 1

    def frame(i: int) -> Atoms:
        if restore and i == trajectory.ts.frame:
            # the frame a Universe held in memory is at, as it holds it (the user's edits,
            # a translate or a centering, too): not read again from its file
            return atoms_of(trajectory.ts, i)
        held = trajectory.ts
        saved = held.copy() if restore else None  # (N, 3) floats: a frame's own cost
        try:
            try:
                step = trajectory[i]
            except Exception as e:  # noqa: BLE001 -- a truncated or corrupt frame
                raise InputError(f"{name}: frame {i}: cannot be read ({e})") from None
            return atoms_of(step, i)
        finally:
            if restore:
                _put_back(trajectory, held, saved)

    def atoms_of(step, i: int) -> Atoms:
        positions = np.array(group.positions, dtype=np.float64)
        check_positions(name, f"frame {i}", positions)
        moving = dict(properties)
        for has, attr, key in (("has_velocities", "velocities", "velocity"),
                               ("has_forces", "forces", "force")):
            if getattr(step, has, False):
                values = np.asarray(getattr(group, attr), np.float64)
                moving.update({f"{key}_{a}": values[:, k] for k, a in enumerate("xyz")})
        cell, pbc = None, np.zeros(3, bool)
        if step.dimensions is not None and np.all(step.dimensions[:3] > 0):
            cell = np.asarray(triclinic_vectors(step.dimensions), np.float64)
            pbc = np.ones(3, bool)
        with warnings.catch_warnings():  # a reader without dt says it assumes 1 ps
            warnings.simplefilter("ignore")
            attributes = {**scalars(step.data), "time": float(step.time),
                          "frame": int(step.frame)}
        return Atoms(positions, elements=elements, types=types, radii=radii, ids=ids,
                     properties=moving, labels=labels, cell=cell, pbc=pbc, bonds=bonds,
                     timestep=int(step.data.get("step", step.frame)),
                     source=f"{name}[{i}]" if many else name,
                     attributes=attributes)

    return AtomFrames(count, frame, name, current=int(trajectory.ts.frame) if restore else 0)


def universe_trajectory(universe):
    """``universe``'s trajectory; None where it has none (``Universe.empty(n)`` without
    ``trajectory=True``, whose ``trajectory`` raises AttributeError)."""
    try:
        return universe.trajectory
    except AttributeError:
        return None


def _put_back(trajectory, held, saved) -> None:
    """A trajectory the user holds back as it was before another frame was read: at the
    frame it was at (where it reads on from), its timestep the object ``held`` it was,
    holding what it held (``saved``, a copy of it: positions changed in memory too, which
    reading the frame again from its file would lose)."""
    trajectory[saved.frame]
    for attr in ("positions", "velocities", "forces"):
        has = getattr(saved, f"has_{attr}")
        setattr(held, f"has_{attr}", has)
        if has:
            setattr(held, attr, getattr(saved, attr))
    held.dimensions, held.frame = saved.dimensions, saved.frame
    held.data.clear()
    held.data.update(saved.data)
    trajectory.ts = held  # (some readers read each frame into a copy of the last)


def _bonds(group, mda) -> np.ndarray | None:
    """The topology's bonds between atoms of ``group``, ``(B, 2)`` rows of it; None where
    the topology has none."""
    try:
        pairs = np.asarray(group.universe.bonds.indices, np.int64).reshape(-1, 2)
    except (AttributeError, mda.exceptions.NoDataError):
        return None
    row = np.full(len(group.universe.atoms), -1, np.int64)
    row[group.indices] = np.arange(len(group))
    pairs = row[pairs]
    return pairs[(pairs >= 0).all(axis=1)]


def _elements(group) -> np.ndarray | None:
    """The atoms' elements ``(N,)``: the topology's, else guessed from the atom names as
    MDAnalysis guesses them (``OH2`` -> ``O``, ``CA`` -> ``C``); None where it has
    neither (a Universe made empty in memory: its atoms told apart by nothing)."""
    if not hasattr(group, "elements"):
        if not hasattr(group, "names"):
            return None
        from MDAnalysis.guesser.default_guesser import DefaultGuesser

        guessed = DefaultGuesser(group.universe).guess_types(atom_types=group.names)
        return normal_case(guessed)
    return normal_case(group.elements)
