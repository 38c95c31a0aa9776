"""HOOMD-blue's GSD files (``.gsd``), through the ``gsd`` package: every frame read when asked
for.

A frame gives the particles' positions, ``types`` (the type names), ``radii`` (half the
``diameter``, where the file stores one), the box as ``cell`` (rows a, b, c: HOOMD's
``Lx Ly Lz xy xz yz``) and ``origin`` (HOOMD's box is centred on 0), ``pbc`` (z is not
periodic in 2D), ``bonds`` (``bonds/group``), ``timestep`` (``configuration/step``) and, as
properties, ``mass``, ``charge``, ``body`` and the image flags ``image_x image_y image_z``
where the file stores them (a value stored in frame 0 only holds for every frame, as GSD
defines). Binary and indexed: ``gsd`` reads a frame of a million particles in milliseconds.
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import InputError
from ..sources.atoms import AtomFrames, Atoms
from .atom_common import check_positions, head, library_error

_PROPERTIES = ("mass", "charge", "body")


def read_gsd(path) -> AtomFrames:
    """The frames of a GSD file, each read when it is asked for."""
    name = os.fspath(path)
    if not head(name, 16):  # also: no such file, one line
        raise InputError(f"{name}: no frames (the file is empty)")
    import gsd.hoomd

    try:
        trajectory = gsd.hoomd.open(name, "r")
        count = len(trajectory)
    except (RuntimeError, OSError, ValueError, KeyError) as e:  # not GSD, a bad index
        raise library_error(name, None, e) from None
    if count == 0:
        raise InputError(f"{name}: no frames")

    def frame(i: int) -> Atoms:
        try:
            snapshot = trajectory[i]
            stored = _stored(trajectory.file, i)
        except (RuntimeError, OSError, ValueError, KeyError) as e:  # a truncated frame
            raise library_error(name, f"frame {i}", e) from None
        particles = snapshot.particles
        positions = np.asarray(particles.position, dtype=np.float64).reshape(-1, 3)
        check_positions(name, f"frame {i}", positions)
        types = np.asarray(particles.types, dtype=str)
        typeid = np.asarray(particles.typeid, dtype=np.int64)
        if len(typeid) and (typeid.min() < 0 or typeid.max() >= len(types)):
            raise InputError(f"{name}: frame {i}: a typeid is not one of the "
                             f"{len(types)} types")
        properties = {k: np.asarray(getattr(particles, k), dtype=np.float64)
                      for k in _PROPERTIES if k in stored}
        if "image" in stored:
            image = np.asarray(particles.image, dtype=np.float64).reshape(-1, 3)
            properties.update({f"image_{a}": image[:, k] for k, a in enumerate("xyz")})
        cell, origin = _box(snapshot.configuration.box)
        bonds = None
        if snapshot.bonds.N:
            bonds = np.asarray(snapshot.bonds.group, dtype=np.int64).reshape(-1, 2)
        return Atoms(positions, types=types[typeid] if len(types) else None,
                     radii=np.asarray(particles.diameter, dtype=np.float64) / 2
                     if "diameter" in stored else None,
                     properties=properties, cell=cell, origin=origin,
                     pbc=np.array([True, True, snapshot.configuration.dimensions == 3]),
                     bonds=bonds, timestep=int(snapshot.configuration.step),
                     source=f"{name}[{i}]")

    return AtomFrames(count, frame, name, kind="box")


def _stored(file, i: int) -> set[str]:
    """The particle data frame ``i`` has (its own chunks, or frame 0's)."""
    return {k for k in ("diameter", "image", *_PROPERTIES)
            if file.chunk_exists(i, f"particles/{k}") or file.chunk_exists(0, f"particles/{k}")}


def _box(box) -> tuple[np.ndarray, np.ndarray]:
    """``(cell (3, 3), origin (3,))`` of HOOMD's ``[Lx, Ly, Lz, xy, xz, yz]``, centred on 0."""
    lx, ly, lz, xy, xz, yz = (float(v) for v in box)
    cell = np.array([[lx, 0, 0], [xy * ly, ly, 0], [xz * lz, yz * lz, lz]])
    return cell, -cell.sum(axis=0) / 2
