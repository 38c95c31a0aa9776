"""Macromolecules: PDB and PDBx/mmCIF files (``.pdb .ent .cif .mmcif``, gzipped too), through
gemmi.

Each model of the file is a frame. Every frame gives ``elements`` (``"Fe"``; ``""`` where the
file has none), ``ids`` (the atom serials), ``properties`` ``b_factor`` (Å²), ``occupancy``
and ``residue_number`` (the author's), ``labels`` ``atom_name``, ``residue`` (its three-letter
name) and ``chain`` (the author's chain id), the crystal's ``cell`` where the file gives one
(CRYST1 / ``_cell``; ``pbc`` stays False: the atoms are the asymmetric unit, not a periodic
system) and the ``bonds`` the file lists: a PDB file's CONECT records, an mmCIF's
``_struct_conn`` (disulfides, links, metal coordination; not those to symmetry mates).

Alternate locations are resolved per residue: the conformer of highest occupancy (summed over
the residue's atoms; the first letter on a tie) is kept, the others dropped. Hydrogens and
waters are kept unless the reader is told otherwise (``hydrogens=False``, ``waters=False``);
the filters are those of :mod:`holorender.sources.atoms.selection`, for any
:class:`~holorender.sources.atoms.Atoms`.

Why gemmi: it parses in C++ and hands over whole columns (``_atom_site``, which it also makes
from a PDB file), so no step is taken per atom in Python. Measured on 2 cores (best of 3):
3KPR (13,434 atoms) 0.067 s as ``.pdb.gz`` and ``.cif.gz`` against biotite's 0.28 s and
0.47 s; a 268,680-atom mmCIF 2.7 s against biotite's 7.7 s.
"""

from __future__ import annotations

import os
import re

import numpy as np

from ..sources.atoms import AtomFrames, Atoms
from ..sources.atoms.selection import without_hydrogens, without_waters
from ..errors import InputError
from .atom_common import check_positions, head, library_error, normal_case, \
    not_text_error, read_text_bytes


_TAGS = ("id", "type_symbol", "label_atom_id", "label_alt_id", "label_comp_id",
         "auth_asym_id", "auth_seq_id", "pdbx_PDB_ins_code", "Cartn_x", "Cartn_y", "Cartn_z",
         "occupancy", "B_iso_or_equiv", "pdbx_PDB_model_num")
_NUMBERS = {"id", "auth_seq_id", "Cartn_x", "Cartn_y", "Cartn_z", "occupancy",
            "B_iso_or_equiv", "pdbx_PDB_model_num"}
_DDL2_TAG = re.compile(rb"^\s*_[A-Za-z0-9_\[\]]+\.[A-Za-z0-9_]", re.M)
_MMCIF_ATOMS = re.compile(rb"^\s*_atom_site\.", re.M)
_CRYSTAL_ATOMS = re.compile(rb"^\s*_atom_site_", re.M)


def cif_is_macromolecule(path) -> bool:
    """Whether a ``.cif`` is PDBx/mmCIF (``_atom_site.Cartn_x``) rather than a small-molecule
    crystal's CIF (``_atom_site_fract_x``): by its atom tags where its first 64 kB show them,
    else by its other tags (mmCIF's are all ``_category.item``)."""
    text = head(path)
    if _MMCIF_ATOMS.search(text):
        return True
    if _CRYSTAL_ATOMS.search(text):
        return False
    return bool(_DDL2_TAG.search(text))


def read_macromolecule(path, hydrogens: bool = True, waters: bool = True) -> AtomFrames:
    """The models of a PDB or PDBx/mmCIF file (gzipped or not) as frames.

    The file is parsed once, by gemmi; each model's :class:`Atoms` is made when asked for.
    ``hydrogens`` / ``waters``: False drops them.
    """
    name = os.fspath(path)
    if not head(name, 4096).strip():  # also: no such file, not gzip, one line each
        raise InputError(f"{name}: no atoms (the file is empty)")
    try:
        return _read_macromolecule(name, hydrogens, waters)
    except UnicodeDecodeError:  # gemmi hands over a damaged file's bytes as they are
        raise not_text_error(name) from None


def _read_macromolecule(name: str, hydrogens: bool, waters: bool) -> AtomFrames:
    import gemmi

    try:
        if cif_is_macromolecule(name) and not _is_pdb_name(name):
            block, conect, serials = gemmi.cif.read(name).sole_block(), None, None
        else:
            structure = gemmi.read_structure(name, merge_chain_parts=False)
            block, conect = _structure_block(structure, gemmi)
            # gemmi numbers the block's atoms 1, 2, ...: the file's serials are its own
            serials = lambda count: _pdb_serials(read_text_bytes(name), count)  # noqa: E731
    except (RuntimeError, ValueError) as e:  # gemmi's parse errors, one line
        raise library_error(name, None, e) from None
    return _model_frames(name, block, conect, serials, hydrogens, waters, gemmi)


def structure_frames(structure, name: str) -> AtomFrames:
    """The models of a ``gemmi.Structure`` held in memory as frames, named ``name`` in
    messages: read as a PDB file is once gemmi has read it (its atoms as an mmCIF block,
    its CONECT records; a structure read from an mmCIF file, its ``_struct_conn``), the
    atoms' serials as the structure holds them."""
    import gemmi

    from_mmcif = structure.input_format == gemmi.CoorFormat.Mmcif
    try:
        block, conect = _structure_block(structure, gemmi, connections=from_mmcif)
    except (RuntimeError, ValueError) as e:
        raise library_error(name, None, e) from None
    options = gemmi.PdbWriteOptions(minimal_file=True)
    options.preserve_serial = True

    def serials(count: int) -> list[str] | None:
        try:
            text = structure.make_pdb_string(options)
        except RuntimeError:  # a chain's name longer than PDB's two characters (an
            # mmCIF's assembly): the serials of a copy with its names shortened
            copy = structure.clone()
            copy.shorten_chain_names()
            text = copy.make_pdb_string(options)
        return _pdb_serials(text.encode(), count)

    return _model_frames(name, block, None if from_mmcif else conect, serials, True, True,
                         gemmi)


def _structure_block(structure, gemmi, connections: bool = False):
    """``(block, conect)``: a structure's atoms and cell as an mmCIF block (with its
    ``_struct_conn`` if ``connections``), and its CONECT records."""
    groups = gemmi.MmcifOutputGroups(False, atoms=True, cell=True, conn=connections)
    return structure.make_mmcif_block(groups), structure.conect_map


def _model_frames(name: str, block, conect, serials, hydrogens: bool, waters: bool,
                  gemmi) -> AtomFrames:
    """The frames of an mmCIF ``block``'s ``_atom_site`` models; ``conect``: a PDB file's
    CONECT records (else the block's ``_struct_conn`` are the bonds); ``serials(count)``:
    the atoms' serials where the block's ids are not theirs (None: they are)."""
    columns = _columns(block)
    if columns is not None and serials is not None:
        ids = serials(len(columns["id"]))
        if ids is not None:
            columns["id"] = ids
    cell = _cell(block, gemmi)
    if columns is None:
        raise InputError(f"{name}: no atoms (no ATOM/HETATM records or _atom_site loop)")
    try:
        numbers = {k: _numbers(columns.pop(k), k) for k in _NUMBERS}
    except ValueError as e:
        raise InputError(f"{name}: _atom_site: {e}") from None
    columns = {k: _strings(v) for k, v in columns.items()}
    keep = _altloc_kept(columns, numbers)
    models, first = np.unique(numbers["pdbx_PDB_model_num"], return_index=True)
    models = models[np.argsort(first)]  # in the file's order
    # bonds: a PDB file's CONECT serials, an mmCIF's struct_conn partners (by atom key)
    bonds, key = _conect_pairs(conect) if conect is not None else _struct_conn(block), None
    if conect is None and len(bonds):
        key = _atom_key(columns["auth_asym_id"],
                        numbers["auth_seq_id"].astype(np.int64).astype(str),
                        columns["pdbx_PDB_ins_code"], columns["label_atom_id"])
    many = len(models) > 1

    def frame(i: int) -> Atoms:
        rows = np.flatnonzero(keep & (numbers["pdbx_PDB_model_num"] == models[i]))
        source = f"{name}[{i}]" if many else name
        positions = np.column_stack([numbers[c][rows] for c in ("Cartn_x", "Cartn_y",
                                                                  "Cartn_z")])
        check_positions(name, f"model {int(models[i])}", positions)
        ids = numbers["id"][rows].astype(np.int64)
        atoms = Atoms(
            positions,
            normal_case(np.where(np.isin(columns["type_symbol"][rows], ("?", ".")), "",
                                 columns["type_symbol"][rows])),
            ids=ids,
            properties={"b_factor": numbers["B_iso_or_equiv"][rows],
                        "occupancy": numbers["occupancy"][rows],
                        "residue_number": numbers["auth_seq_id"][rows]},
            labels={"atom_name": columns["label_atom_id"][rows],
                    "residue": columns["label_comp_id"][rows],
                    "chain": columns["auth_asym_id"][rows]},
            cell=cell, bonds=_rows_of(bonds, ids if key is None else key[rows]),
            source=source)
        if not hydrogens:
            atoms = without_hydrogens(atoms)
        if not waters:
            atoms = without_waters(atoms)
        return atoms

    return AtomFrames(len(models), frame, name, kind="molecule")


def _pdb_serials(text: bytes, count: int) -> list[str] | None:
    """The serial numbers of a PDB file's ATOM/HETATM records (its bytes ``text``), in file
    order (the order of gemmi's block, chain parts not merged); None if they are not all
    decimal (hybrid-36) or do not match the block's ``count`` atoms."""
    data = np.frombuffer(text, np.uint8)
    starts = np.concatenate([[0], np.flatnonzero(data == 10) + 1])
    starts = starts[starts + 11 <= len(data)]
    fields = data[starts[:, None] + np.arange(11)].view("S11").ravel()
    records = np.strings.slice(fields, 0, 6)
    serials = np.char.strip(np.strings.slice(fields[(records == b"ATOM  ") |
                                                    (records == b"HETATM")], 6, 11))
    if len(serials) != count or not np.char.isdigit(serials).all():
        return None
    return serials.astype(str).tolist()


def _is_pdb_name(name: str) -> bool:
    lower = name.lower().removesuffix(".gz")
    return lower.endswith((".pdb", ".ent"))


def _columns(block) -> dict[str, list] | None:
    """The ``_atom_site`` columns as lists of their raw values; None if the block has none."""
    table = block.find("_atom_site.", [_TAGS[0], *("?" + t for t in _TAGS[1:])])
    if not table.width() or not len(table):
        return None
    missing = {"pdbx_PDB_model_num": "1", "pdbx_PDB_ins_code": "?"}
    return {tag: list(table.column(k)) if table.has_column(k)
            else [missing.get(tag, "?")] * len(table) for k, tag in enumerate(_TAGS)}


def _strings(values: list) -> np.ndarray:
    """A column as a ``(N,)`` str array, quotes taken off (``"O5'"``: a name with a prime)."""
    values = np.array(values, dtype=str)
    quoted = np.strings.startswith(values, "'") | np.strings.startswith(values, '"')
    return np.where(quoted, np.strings.slice(values, 1, -1), values) if quoted.any() else values


def _numbers(values: list, tag: str) -> np.ndarray:
    """A numeric column as float64 (``?`` and ``.``, unknown, as 0; NaN for positions)."""
    try:  # float() in C over the list: 4x faster than NumPy's str to float
        return np.fromiter(map(float, values), np.float64, len(values))
    except ValueError:
        pass
    text = np.array(values, dtype=str)
    filled = np.where(np.isin(text, ("?", ".")), "nan" if tag.startswith("Cartn") else "0", text)
    try:
        return filled.astype(np.float64)
    except ValueError:
        bad = next(v for v in np.unique(filled) if not _is_number(v))
        row = int(np.argmax(filled == bad))
        raise ValueError(f"atom {row + 1}: {tag} {bad!r} is not a number") from None


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _altloc_kept(columns, numbers) -> np.ndarray:
    """``(N,)`` bool: atoms with no alternate location, and those of the conformer of highest
    summed occupancy in their residue (the first letter on a tie)."""
    alt = columns["label_alt_id"]
    has_alt = ~np.isin(alt, ("?", ".", ""))
    keep = ~has_alt
    if not has_alt.any():
        return keep
    chain = np.unique(columns["auth_asym_id"][has_alt], return_inverse=True)[1]
    code = np.unique(columns["pdbx_PDB_ins_code"][has_alt], return_inverse=True)[1]
    residue = np.column_stack([numbers["pdbx_PDB_model_num"][has_alt], chain,
                               numbers["auth_seq_id"][has_alt], code])
    residue_index = np.unique(residue, axis=0, return_inverse=True)[1].ravel()
    letters, letter_index = np.unique(alt[has_alt], return_inverse=True)
    pair = residue_index * len(letters) + letter_index
    pairs, pair_index = np.unique(pair, return_inverse=True)
    occupancy = np.bincount(pair_index, numbers["occupancy"][has_alt])
    # per residue, the pair of highest occupancy; ties to the lowest letter
    order = np.lexsort((pairs % len(letters), -occupancy, pairs // len(letters)))
    residues_sorted = (pairs // len(letters))[order]
    best = order[np.r_[True, residues_sorted[1:] != residues_sorted[:-1]]]
    chosen = np.zeros(len(pairs), bool)
    chosen[best] = True
    keep[np.flatnonzero(has_alt)[chosen[pair_index]]] = True
    return keep


def _cell(block, gemmi) -> np.ndarray | None:
    """The ``_cell`` of the block as rows a, b, c (Å), None without one (or PDB's 1 Å
    placeholder of entries that are no crystal)."""
    values = [block.find_value(f"_cell.{k}") for k in ("length_a", "length_b", "length_c",
                                                       "angle_alpha", "angle_beta",
                                                       "angle_gamma")]
    try:
        numbers = [float(gemmi.cif.as_string(v)) for v in values]
    except (TypeError, ValueError):
        return None
    if min(numbers[:3]) <= 1.0:
        return None
    cell = gemmi.UnitCell(*numbers)
    return np.array(cell.orth.mat.tolist(), dtype=np.float64).T


def _atom_key(chain, number, code, atom) -> np.ndarray:
    """``(N,)`` str keys naming atoms as struct_conn does: chain, residue number, insertion
    code, atom name (one conformer of each is kept, so the key is one atom of a model)."""
    code = np.where(np.isin(code, ("?", ".")), "", code)
    return np.char.add(np.char.add(np.char.add(chain, "/"), np.char.add(number, code)),
                       np.char.add("/", atom))


def _struct_conn(block) -> np.ndarray:
    """An mmCIF's ``_struct_conn`` partners as ``(B, 2)`` atom keys (:func:`_atom_key`);
    links to a symmetry mate (not ``1_555``) are left out: their partner is not in the file."""
    sides = [[f"ptnr{k}_auth_asym_id", f"ptnr{k}_auth_seq_id", f"pdbx_ptnr{k}_PDB_ins_code",
              f"ptnr{k}_label_atom_id", f"ptnr{k}_symmetry"] for k in (1, 2)]
    tags = [t for side in sides for t in side]
    table = block.find("_struct_conn.", [tags[0], *("?" + t for t in tags[1:])])
    if not table.width() or not len(table):
        return np.zeros((0, 2), str)
    values = [_strings(list(table.column(k))) if table.has_column(k)
              else np.full(len(table), "?") for k in range(len(tags))]
    keys = [_atom_key(*values[5 * k:5 * k + 4]) for k in (0, 1)]
    same = (np.isin(values[4], ("1_555", "?", ".")) & np.isin(values[9], ("1_555", "?", ".")))
    return np.column_stack(keys)[same]


def _conect_pairs(conect: dict) -> np.ndarray:
    """The CONECT records as ``(B, 2)`` serial pairs, each bond once."""
    pairs = np.array([(a, b) for a, partners in conect.items() for b in partners],
                     dtype=np.int64).reshape(-1, 2)
    pairs = np.sort(pairs, axis=1)
    return np.unique(pairs, axis=0) if len(pairs) else pairs


def _rows_of(pairs: np.ndarray, ids: np.ndarray) -> np.ndarray | None:
    """Pairs of serials (or atom keys) as pairs of rows of this frame, where ``ids`` are the
    rows' serials (keys); bonds to atoms not in it dropped."""
    if not len(pairs):
        return None
    order = np.argsort(ids, kind="stable")
    at = np.clip(np.searchsorted(ids[order], pairs), 0, len(ids) - 1)
    found = (ids[order][at] == pairs).all(axis=1)
    return order[at[found]]
