"""Atoms and their frames: what the readers of scientific files give.

A molecule, a crystal or one timestep of a particle simulation is an :class:`Atoms`: plain
NumPy arrays, one row per atom (never a Python object per atom). A file holds one or more
frames (the models of a PDB entry, the timesteps of a LAMMPS dump or GSD file, the frames of
an extended XYZ): an :class:`AtomFrames`, a sequence whose frames are read when asked for, so
a long trajectory is never held in memory whole::

    frames = formats.read("traj.dump")[1]   # ("atoms", AtomFrames)
    len(frames)                             # the number of timesteps
    first = frames[0]                       # an Atoms, read now
"""

from __future__ import annotations

import collections
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator, Sequence

import numpy as np

# frames read at once by :meth:`AtomFrames.each`, where the reader allows it: one a core
READ_AHEAD = max(1, min(4, os.cpu_count() or 1))


@dataclass
class Atoms:
    """One frame of atoms (or particles) as read from a file.

    Attributes:
        positions: float64 ``(N, 3)``, the file's units (Å for molecules and crystals),
            Cartesian, in the file's axes.
        elements: ``(N,)`` str array of element symbols in their usual case (``"C"``,
            ``"Fe"``), ``""`` where the file does not say; or None (a file of types only).
        types: ``(N,)`` str array of particle types as the file names them (a LAMMPS
            ``type`` number as a string, a GSD type name), or None.
        radii: float64 ``(N,)`` radii the file gives (a dump's ``radius`` or half its
            ``diameter``, a GSD ``diameter`` / 2), or None.
        ids: int64 ``(N,)`` the atoms' ids in the file (LAMMPS ``id``, PDB serial), or
            None: they follow an atom from frame to frame where the order changes.
        properties: named numeric ``(N,)`` arrays (``b_factor``, ``occupancy``,
            ``residue_number``, ``charge``, any other per-atom column of a dump).
        labels: named str ``(N,)`` arrays of categories (``atom_name``, ``residue``,
            ``chain``).
        cell: float64 ``(3, 3)`` the periodic cell, its rows the vectors a, b, c, or None.
        origin: float64 ``(3,)`` the cell's corner (LAMMPS ``xlo ylo zlo``), zeros if the
            file has none.
        pbc: ``(3,)`` bool: which of a, b, c are periodic.
        bonds: int64 ``(B, 2)`` pairs of atom indices (rows of this frame) bonded in the
            file, or None (the file lists none).
        timestep: the frame's step (LAMMPS ``TIMESTEP``, GSD ``step``), or None.
        source: where it came from (file name, and ``[frame]``), for messages.
        attributes: the frame's own named values, numbers or strings (a simulation's
            ``time``, ASE's ``info``, OVITO's global attributes), for labels and legends.
        colors: float64 ``(N, 3)`` linear RGB in [0, 1], the source's own color of each
            atom (an OVITO pipeline's ``Color``, as its modifiers set it, or its particle
            types' colors), or None: atoms are then colored by ``atom_color_by``.
    """

    positions: np.ndarray
    elements: np.ndarray | None = None
    types: np.ndarray | None = None
    radii: np.ndarray | None = None
    ids: np.ndarray | None = None
    properties: dict[str, np.ndarray] = field(default_factory=dict)
    labels: dict[str, np.ndarray] = field(default_factory=dict)
    cell: np.ndarray | None = None
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pbc: np.ndarray = field(default_factory=lambda: np.zeros(3, bool))
    bonds: np.ndarray | None = None
    timestep: int | None = None
    source: str = "atoms"
    attributes: dict[str, object] = field(default_factory=dict)
    colors: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.positions)

    def subset(self, index: np.ndarray) -> "Atoms":
        """The atoms at ``index`` (an integer or boolean array), every array taken alike;
        bonds kept where both ends are kept, renumbered."""
        rows = np.arange(len(self))[index]
        def take(a):  # (np.take: a fancy index of (N, 3) positions costs 4x more)
            return None if a is None else np.take(a, rows, 0)
        bonds = None
        if self.bonds is not None:
            new = np.full(len(self), -1, np.int64)
            new[rows] = np.arange(len(rows))
            kept = new[self.bonds]
            bonds = kept[(kept >= 0).all(axis=1)]
        return Atoms(take(self.positions), take(self.elements), take(self.types),
                     take(self.radii), take(self.ids),
                     {k: take(v) for k, v in self.properties.items()},
                     {k: take(v) for k, v in self.labels.items()},
                     self.cell, self.origin, self.pbc, bonds, self.timestep, self.source,
                     self.attributes, take(self.colors))


    def repeat(self, counts) -> "Atoms":
        """The atoms of ``counts`` (three whole numbers >= 1) copies of the cell along a, b
        and c, as ``ase.Atoms.repeat``: copy ``(i, j, k)`` shifted by ``i a + j b + k c``,
        copy after copy, every per-atom array repeated alike; the cell becomes the whole
        block. A bond of the file joins an atom to the copy of its partner across the face
        it crosses (the nearest image along periodic axes), so bonds between copies join."""
        counts = np.asarray(counts, np.int64)
        copies = np.stack(np.meshgrid(*map(np.arange, counts), indexing="ij"),
                          axis=-1).reshape(-1, 3)
        n, k = len(self), len(copies)
        positions = (self.positions[None] + (copies @ self.cell)[:, None]).reshape(-1, 3)
        def tile(a):
            return None if a is None else np.tile(a, (k,) + (1,) * (a.ndim - 1))
        bonds = None
        if self.bonds is not None:
            i, j = self.bonds[:, 0], self.bonds[:, 1]
            f = np.linalg.solve(self.cell.T, (self.positions[j] - self.positions[i]).T).T
            crossed = np.where(self.pbc, -np.round(f), 0).astype(np.int64)  # (B, 3)
            partner = (copies[:, None] + crossed[None]) % counts              # (k, B, 3)
            copy_of = np.ravel_multi_index(partner.reshape(-1, 3).T, counts).reshape(k, -1)
            bonds = np.stack([i[None] + n * np.arange(k)[:, None], j[None] + n * copy_of],
                             axis=-1).reshape(-1, 2)
        return Atoms(positions, tile(self.elements), tile(self.types), tile(self.radii),
                     tile(self.ids), {key: np.tile(v, k) for key, v in self.properties.items()},
                     {key: np.tile(v, k) for key, v in self.labels.items()},
                     self.cell * counts[:, None], self.origin, self.pbc, bonds, self.timestep,
                     self.source, self.attributes, tile(self.colors))


class AtomFrames(Sequence):
    """The frames of one file, each read when it is asked for.

    ``count``: the number of frames; ``frame(i)``: reads frame ``i`` (0-based) as an
    :class:`Atoms`; ``source``: the file, for messages; ``concurrent``: frames may be read
    in threads at once (each read opens the file itself, and its parser lets go of
    Python's lock: :meth:`each` then reads ahead); ``current``: the frame shown where none
    is asked for (the first; an MDAnalysis Universe's own current frame). Readers that hold
    every frame anyway (a small PDB) use :meth:`of`. ``kind``: what the file holds where its
    format says it (``molecule``, ``crystal``, ``box``: see :func:`kind_of`), None where its
    atoms tell.
    """

    def __init__(self, count: int, frame: Callable[[int], Atoms], source: str = "atoms",
                 concurrent: bool = False, current: int = 0, kind: str | None = None):
        self.count, self._frame, self.source = count, frame, source
        self.concurrent, self.current, self.kind = concurrent, current, kind

    @classmethod
    def of(cls, frames: Sequence[Atoms], source: str = "atoms",
           kind: str | None = None) -> "AtomFrames":
        frames = list(frames)
        return cls(len(frames), frames.__getitem__, source, kind=kind)

    def __len__(self) -> int:
        return self.count

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(self.count))]
        if index < 0:
            index += self.count
        if not 0 <= index < self.count:
            raise IndexError(f"{self.source}: frame {index} of {self.count}")
        return self._frame(index)

    def each(self, indices: Iterable[int], ahead: int = READ_AHEAD) -> Iterator[Atoms]:
        """The frames ``indices``, in order. Where the reader allows (``concurrent``) the
        next ``ahead`` are read in threads meanwhile, on as many cores (a 1M-atom LAMMPS
        frame's parse is 0.37 s of one core); no more than that are held at once."""
        if not self.concurrent or ahead < 2:
            yield from (self[i] for i in indices)
            return
        with ThreadPoolExecutor(ahead) as pool:
            reading = collections.deque()
            for i in indices:
                reading.append(pool.submit(self.__getitem__, i))
                if len(reading) == ahead:
                    yield reading.popleft().result()
            while reading:
                yield reading.popleft().result()


#: What a frame of atoms is drawn as (:func:`kind_of`; the defaults each gets are
#: :data:`holorender.app.scene.KIND_DEFAULTS`).
KINDS = ("molecule", "crystal", "box")
#: A periodic cell of more atoms than this, of a source that does not say what it holds (an
#: extended XYZ, an ase.Atoms, NumPy arrays), is a simulation box, not a crystal's cell: a
#: crystal's conventional cell holds a few to a few hundred atoms (a DFT supercell up to a
#: thousand), a simulation thousands to billions.
CRYSTAL_ATOMS = 1000


def kind_of(count: int, periodic: bool, chains: bool = False, frames: int = 1) -> str:
    """What ``count`` atoms are drawn as, where their source does not say (see
    :data:`KINDS`): a ``molecule`` without a periodic cell or with chains (a
    macromolecule's cell is its crystal's, not part of its picture); else a ``box`` (a
    simulation's) when there are several ``frames`` or more than :data:`CRYSTAL_ATOMS`
    atoms, and a ``crystal`` otherwise."""
    if not periodic or chains:
        return "molecule"
    return "box" if frames > 1 or count > CRYSTAL_ATOMS else "crystal"


def is_periodic(atoms: Atoms) -> bool:
    """Whether ``atoms`` have a periodic cell: a cell, a periodic axis, and a volume (a flat
    cell, of a vector 0 along an open axis, has no fractional coordinates)."""
    return atoms.cell is not None and bool(np.any(atoms.pbc)) \
        and abs(np.linalg.det(atoms.cell)) > 0


def has_elements(atoms: Atoms) -> bool:
    """Whether ``atoms`` have elements: an ``elements`` array with a symbol at some atom (a
    file of types alone has none, or only empty ones)."""
    return atoms.elements is not None and bool(np.any(atoms.elements != ""))


def kind_of_frames(frames: AtomFrames, index: int | None = None) -> str:
    """What ``frames`` are drawn as: their reader's ``kind``, else what frame ``index``'s
    atoms are (:func:`kind_of`; None: the frame shown, ``frames.current``)."""
    if frames.kind is not None:
        return frames.kind
    atoms = frames[frames.current if index is None else index]
    return kind_of(len(atoms), is_periodic(atoms), "chain" in atoms.labels, len(frames))
