"""OVITO's data held in memory: a ``DataCollection`` (one frame) or a ``Pipeline`` (each of
its frames computed when asked for, its modifiers applied), read by OVITO's own attributes,
so that an OVITO user keeps OVITO's analysis and renders with holorender.

What a frame gives:

==================================  ====================================================
OVITO                               here
==================================  ====================================================
``Position``                        ``positions``
``Particle Type`` (its types'       ``types`` (a type's name, else its number);
names, colors and radii)            ``elements`` where the names are element symbols
``Color`` (what Color coding,       ``colors``, decoded from OVITO's display values
structure identification, Assign    (sRGB) to linear, as Jmol's colors are, so the image
color set), else the types' colors  shows OVITO's colors; selected particles
                                    (``Selection``) in the selection color, as OVITO
                                    draws them
``Radius``, else the types' radii   ``radii``: each particle's own where it is > 0, else
                                    its type's, else the particles' default; times the
                                    visual element's ``scaling``. None where neither
                                    gives one (holorender then sizes the particles)
``Particle Identifier``             ``ids``
every other property                ``properties`` by its name in snake case
                                    (``Potential Energy`` -> ``potential_energy``, a
                                    vector's ``velocity_x velocity_y velocity_z``); a
                                    typed one (``Structure Type``) ``labels``, its types'
                                    names (``FCC``)
the simulation cell                 ``cell`` (its three vectors), ``origin``, ``pbc``
bonds (``Topology``)                ``bonds``
global attributes                   ``attributes`` (``Timestep`` also the ``timestep``)
==================================  ====================================================

Every step is on whole arrays (OVITO hands its properties over as NumPy arrays without a
copy); the types, a few, are looked up once each.
"""

from __future__ import annotations

import re
from types import SimpleNamespace

import numpy as np

from ..core.colors import srgb_to_linear
from ..errors import InputError
from ..sources.atoms import AtomFrames, Atoms
from ..sources.atoms.elements import atomic_numbers_of
from .atom_common import check_positions, library_error, normal_case, put_column, scalars

# read into their own fields, not properties
_OWN = ("Position", "Particle Type", "Color", "Radius", "Particle Identifier", "Selection")


def data_frames(data, name: str) -> AtomFrames:
    """The one frame of an OVITO ``DataCollection``, named ``name`` in messages. OVITO's
    data is a simulation's (``kind`` box: drawn as OVITO shows it)."""
    return AtomFrames(1, lambda i: from_ovito(data, name), name, kind="box")


def pipeline_frames(pipeline, name: str) -> AtomFrames:
    """The frames of an OVITO ``Pipeline``, each computed (its modifiers applied) when
    asked for; named ``name`` (``name[i]`` for frame ``i`` of several) in messages."""
    count = max(1, int(pipeline.num_frames))

    def frame(i: int) -> Atoms:
        source = f"{name}[{i}]" if count > 1 else name
        try:
            data = pipeline.compute(i)
        except Exception as e:  # noqa: BLE001 -- a modifier's or a file's error, one line
            raise library_error(name, f"frame {i}: OVITO's pipeline failed", e) from None
        return from_ovito(data, source)

    return AtomFrames(count, frame, name, kind="box")


def from_ovito(data, source: str) -> Atoms:
    """The :class:`Atoms` of an OVITO ``DataCollection`` (see the module docstring);
    ``source`` names it in messages."""
    particles = data.particles
    if particles is None or particles.count == 0:
        raise InputError(f"{source}: no particles")
    positions = np.array(particles["Position"], np.float64)
    check_positions(source, "particles", positions)
    n = len(positions)
    types = elements = type_colors = type_radii = None
    if "Particle Type" in particles:
        prop = particles["Particle Type"]
        index, table, names = _type_index(prop)
        types = names[index]
        symbols = normal_case(names)
        known = atomic_numbers_of(symbols) > 0
        if known.any():
            elements = np.where(known, symbols, "")[index]
        type_colors = np.array([t.color for t in table], np.float64).reshape(-1, 3)[index]
        type_radii = np.array([t.radius for t in table], np.float64)[index]
    vis = particles.vis
    colors = None
    if "Color" in particles:
        colors = np.asarray(particles["Color"], np.float64)
    elif type_colors is not None:
        colors = type_colors
    if "Selection" in particles and vis is not None:
        selected = np.asarray(particles["Selection"]) != 0
        if selected.any():
            colors = np.array(colors if colors is not None
                              else np.broadcast_to(vis.default_color, (n, 3)), np.float64)
            colors[selected] = vis.selection_color
    radii = _radii(particles, type_radii, vis)
    properties, labels = {}, {}
    for key in particles.keys():
        if key in _OWN:
            continue
        prop = particles[key]
        name = snake_case(key)
        if len(prop.types):  # a typed property: its types' names
            index, _, names = _type_index(prop)
            labels[name] = names[index]
            continue
        if np.dtype(prop.dtype).kind in "TUSO":  # words (an ASE array of strings)
            labels[name] = np.array(list(prop), str)  # (OVITO hands no array of them over)
            continue
        # numbers (others, a few, left out), a vector by its components' names
        put_column(name, np.asarray(prop), properties, labels,
                   [c.lower() for c in prop.component_names])
    ids = (np.asarray(particles["Particle Identifier"], np.int64)
           if "Particle Identifier" in particles else None)
    cell, origin, pbc = None, np.zeros(3), np.zeros(3, bool)
    if data.cell is not None:
        matrix = np.asarray(data.cell, np.float64)  # columns a, b, c, origin
        cell, origin, pbc = matrix[:, :3].T.copy(), matrix[:, 3].copy(), \
            np.array(data.cell.pbc, bool)
        if not np.any(cell):
            cell = None
    bonds = None
    if particles.bonds is not None and particles.bonds.count:
        bonds = np.array(particles.bonds.topology, np.int64).reshape(-1, 2)
    attributes = scalars(data.attributes)
    timestep = attributes.get("Timestep")
    return Atoms(positions, elements, types, radii, ids, properties, labels, cell, origin,
                 pbc, bonds, int(timestep) if isinstance(timestep, (int, float)) else None,
                 source, attributes,
                 None if colors is None else srgb_to_linear(np.clip(colors, 0, 1)))


def _type_index(prop) -> tuple[np.ndarray, list, np.ndarray]:
    """``(index (N,), types, names)``: each particle's row in ``types``, a typed property's
    types (found by their ids; a value no type has gets a row of its own, named by its
    number, in OVITO's white), and their names (str, a type's number where it has none)."""
    values = np.asarray(prop, np.int64)
    table = list(prop.types)
    ids = np.array([t.id for t in table], np.int64)
    unknown = ~np.isin(values, ids)
    if unknown.any():
        table += [SimpleNamespace(id=int(v), name=str(v), color=(1.0, 1.0, 1.0), radius=0.0)
                  for v in np.unique(values[unknown])]
        ids = np.array([t.id for t in table], np.int64)
    order = np.argsort(ids)
    names = np.array([t.name or str(t.id) for t in table], str)
    return order[np.searchsorted(ids, values, sorter=order)], table, names


def _radii(particles, type_radii, vis) -> np.ndarray | None:
    """Each particle's radius as OVITO draws it, ``(N,)``, or None where neither a
    ``Radius`` property nor a type gives one."""
    own = np.asarray(particles["Radius"], np.float64) if "Radius" in particles else None
    has_type = type_radii is not None and bool(np.any(type_radii > 0))
    if own is None and not has_type:
        return None
    default = float(vis.radius) if vis is not None else 0.5
    radii = np.where(type_radii > 0, type_radii, default) if has_type \
        else np.full(len(particles["Position"]), default)
    if own is not None:
        radii = np.where(own > 0, own, radii)
    return radii * (float(getattr(vis, "scaling", 1.0)) if vis is not None else 1.0)


def snake_case(name: str) -> str:
    """An OVITO property's name as a word of letters, digits and underscores, in lower
    case: ``Potential Energy`` -> ``potential_energy``, ``c_pe`` as it is."""
    return re.sub(r"\W+", "_", name).strip("_").lower()
