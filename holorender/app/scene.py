"""Scenes: a source of spheres with everything that says how to render it.

A source is any file holorender reads (:mod:`holorender.formats`): a sphere file, an object
to spherize (mesh, ``.iof``, ``.tfo``), a point cloud, one cloud of a batch (``clouds.npy[2]``),
atoms (a molecule, a crystal, a simulation: one frame of it), or a ``.toml`` scene file that
names one; or atoms held in memory (an ``ase.Atoms``, an MDAnalysis ``Universe``, a
``gemmi.Structure``, an OVITO ``Pipeline``, NumPy arrays: :mod:`holorender.formats.memory`). :func:`load_scene` merges, in this order, the defaults (for atoms, the look of
their field's pictures: :data:`ATOM_LOOK`), the scene file's settings and its
``[spherize]``, ``[cloud]``, ``[atoms]`` and ``[overlays]`` tables, and overrides -- keyword
values in Python, flags on the command line::

    scene = load_scene("scenes/palm.toml", spp=128, material="plastic")
    scene.settings.spp            # 128
    spheres = scene.spheres()     # the SphereSet, spherized or sized on the way

Every value is checked where it is given, and an error names that place: ``scenes/x.toml:
spp: ...``, ``--spp: ...`` (:class:`Overrides` says how its values are named).
"""

from __future__ import annotations

import dataclasses
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

from .. import formats
from ..sources.atoms.bonds import Bonds
from ..sources.atoms.frames import AtomFrames, Atoms, kind_of_frames
from ..sources.atoms.style import AtomOptions, material_groups as atom_groups
from ..sources.atoms.selection import SelectionError
from ..sources.atoms.style import spheres_and_bonds
from ..core.colors import ColorKey
from ..core.config import OverlayOptions, RenderSettings, SceneFile, plain, preview_layer, \
    read_scene_file
from ..errors import InputError
from ..sources.geometry.normals import smooth_triangles
from ..sources.material_groups import Labels, MaterialGroup, apply_groups, read_groups
from ..formats.iof import write_iof
from ..formats.md import read_trajectory
from ..formats.memory import MemorySource, memory_source
from ..sources.objects import SpherizeOptions, Surface
from ..sources.objects import spherize as spherize_object
from ..sources.objects import resolved_shading
from ..sources.objects import surface as object_surface
from ..sources.pointcloud import CloudOptions, sized_by_spacing, to_spheres
from ..core.spheres import SphereSet
from ..renderer.overlays import FrameInfo, Overlays, frame_info

BATCH = re.compile(r"^(.*)\[(\d+)\]$")  # "clouds.npy[2]": the third cloud of a batch
OPTION_GROUPS = (RenderSettings, SpherizeOptions, CloudOptions, AtomOptions, OverlayOptions)
# Atoms look as their field's pictures do (OVITO, VESTA, ASE's viewer, figures in papers):
# on white, floating (no floor), glossy under the studio light. Under the shaded look only:
# the other looks have backdrops and materials of their own.
ATOM_LOOK = {"background": (1.0, 1.0, 1.0), "ground": False, "material": "plastic"}
# What each kind of atoms (holorender.sources.atoms.frames.kind_of) gets by default, under
# the scene file and the overrides: (render settings over ATOM_LOOK, [atoms] options).
# A crystal as VESTA draws it: ball-and-stick, its bonds, the atoms on the cell's boundary
# at every equivalent place, the cell filling the view. A simulation box as OVITO shows
# it: lit from beside the camera (every atom the camera sees is lit, its color read at full
# strength) under an even sky that darkens where atoms touch, its box filling the view.
# (Boundary atoms are never a box's default: a dump's atoms are particles, each counted
# once, its box no unit of symmetry, and a million of them would pay for the search.)
KIND_DEFAULTS = {
    "molecule": ({}, {"boundary": False}),
    "crystal": ({"framing": "box"}, {"atom_style": "ball-and-stick", "boundary": True}),
    "box": ({"lighting": "headlight", "framing": "box"}, {"boundary": False}),
}


@dataclass(frozen=True)
class Overrides:
    """Values over a scene file's, by key, for any of the option groups (render settings,
    spherizing, point clouds, atoms, overlays); ``None`` values are left out. A key two groups share
    (``color``, ``seed``) goes to both. ``name(key)`` says how an error names a value:
    by its key in Python, ``--spp`` for a flag."""
    values: Mapping = dataclasses.field(default_factory=dict)
    name: Callable[[str], str] = plain

    def __post_init__(self):
        known = {key for group in OPTION_GROUPS for key in group.fields()}
        unknown = sorted(k for k, v in self.values.items() if v is not None and k not in known)
        if unknown:
            raise InputError(f"{self.name(unknown[0])}: unknown setting (known: "
                             f"{', '.join(sorted(known))})")

    def layer(self, group) -> dict:
        """The values of the options class ``group``, checked."""
        return group.check(self.values, self.name, ignore_unknown=True)

    @classmethod
    def of(cls, overrides: "Overrides | Mapping | None" = None, values: Mapping | None = None):
        """Overrides from an :class:`Overrides` or a dict, with keyword ``values`` over them."""
        if isinstance(overrides, cls):
            return dataclasses.replace(overrides, values={**overrides.values, **(values or {})})
        return cls({**(overrides or {}), **(values or {})})


@dataclass(frozen=True)
class Scene:
    """A source and how to render it.

    Attributes:
        source: the file that holds the spheres, objects, point cloud or atoms, or the
            :class:`~holorender.formats.memory.MemorySource` of atoms held in memory.
        settings: the :class:`~holorender.core.config.RenderSettings`.
        spherize: the :class:`~holorender.sources.objects.SpherizeOptions` for objects.
        cloud: the :class:`~holorender.sources.pointcloud.CloudOptions` for point clouds.
        atoms: the :class:`~holorender.sources.atoms.style.AtomOptions` for molecules, crystals
            and simulations (``frame``: which of a file's frames).
        index: which cloud of a batch file (``clouds.npy[2]``), or None.
        given: the source as given (``scenes/palm.toml``, ``clouds.npy[2]``; an object
            held in memory by its name, ``ase.Atoms (64 atoms)``), for messages.
        file: the scene file read, if there was one.
        materials: the scene file's ``[[materials]]`` groups
            (:mod:`~holorender.sources.material_groups`).
        atom_keys: ``(key, name)`` pairs: how an error names an ``[atoms]`` value that
            turns out bad once the source is read (a ``select`` of a name the source does
            not have): ``scene.toml: [atoms] select``, ``--select``.
        overlays: the :class:`~holorender.core.config.OverlayOptions`: what is drawn over
            its images (a legend, a label, a tripod, a scale bar).
    """
    source: Path | MemorySource
    settings: RenderSettings
    spherize: SpherizeOptions
    cloud: CloudOptions
    index: int | None = None
    given: str = ""
    file: SceneFile | None = None
    materials: tuple[MaterialGroup, ...] = ()
    atoms: AtomOptions = AtomOptions()
    atom_keys: tuple[tuple[str, str], ...] = ()
    overlays: OverlayOptions = OverlayOptions()

    @property
    def name(self) -> str:
        """The name of its image: the given file's stem, ``clouds_002`` for a batch's cloud,
        an object's held in memory (``atoms``; a ``gemmi.Structure``'s name)."""
        if isinstance(self.source, MemorySource):
            return self.source.stem
        batch = BATCH.match(self.given)
        if batch:
            return f"{Path(batch[1]).stem}_{int(batch[2]):03d}"
        return Path(self.given).stem

    def spheres(self, announce=None) -> SphereSet:
        """The spheres: read, spherized or sized on the way. ``announce`` gets one-line
        notices (an automatic radius, a cloud colored by position; default: stderr)."""
        return self.load(announce)[0]

    def load(self, announce=None) -> tuple[SphereSet, bool]:
        """``(spheres, spaced)``: :meth:`spheres` (with the scene file's ``[[materials]]``,
        then for atoms the ``atom_materials`` groups, picked by the atoms' labels), and
        whether a point cloud's radius came from the spacing of its points (a figure may
        then give its clouds one radius)."""
        return self.loaded(announce)[:2]

    def loaded(self, announce=None) -> tuple[SphereSet, bool, FrameInfo]:
        """:meth:`load`, and what the source tells its overlays: the
        :class:`~holorender.renderer.overlays.FrameInfo` of the frame read."""
        spheres, spaced, labels, info = self._read(announce)
        return self._grouped(spheres, labels, announce), spaced, info

    def frame_spheres(self, atoms: Atoms, announce=None,
                      bonds: Bonds | None = None) -> tuple[SphereSet, Bonds]:
        """``(spheres, bonds)``: the spheres of ``atoms`` (a frame of this scene's source)
        as :meth:`load` makes them, with the ``[[materials]]`` groups, and the
        :class:`~holorender.sources.atoms.bonds.Bonds` drawn (``bonds``: draw these, see
        :func:`~holorender.sources.atoms.style.spheres_and_bonds`)."""
        return self.keyed_frame_spheres(atoms, announce, bonds)[:2]

    def keyed_frame_spheres(self, atoms: Atoms, announce=None, bonds: Bonds | None = None
                            ) -> tuple[SphereSet, Bonds, ColorKey | None]:
        """:meth:`frame_spheres`, and what their colors mean (a
        :class:`~holorender.core.colors.ColorKey`, for a legend): ``(spheres, bonds,
        key)``."""
        spheres, labels, bonds = self._atom_spheres(atoms, announce, bonds)
        return self._grouped(spheres, labels, announce), bonds, labels.key

    def overlays_of(self, info: FrameInfo | None = None) -> Overlays | None:
        """The :class:`~holorender.renderer.overlays.Overlays` that draw this scene's
        overlays over its images (``info``: the source's, checked against them now), or
        None where none is asked for."""
        if not self.overlays.drawn:
            return None
        return Overlays(self.overlays, self.settings, info)

    def _atom_spheres(self, atoms: Atoms, announce, bonds: Bonds | None = None):
        """:func:`~holorender.sources.atoms.style.spheres_and_bonds`, a selection's error
        naming where the selection was given."""
        try:
            return spheres_and_bonds(atoms, self.atoms, announce, bonds)
        except SelectionError as e:
            name = dict(self.atom_keys).get(e.key)
            if name is None:
                raise
            raise InputError(f"{name}: {e.source}: {e.detail}") from None

    def _grouped(self, spheres: SphereSet, labels: Labels | None, announce) -> SphereSet:
        groups = list(self.materials)
        names = [f"[[materials]] {i}" for i in range(1, len(groups) + 1)]
        if labels is not None:  # --atom-materials: groups after the scene file's
            groups += atom_groups(self.atoms)
            names += [f"atom_materials {name}" for name, _ in self.atoms.atom_materials]
        return apply_groups(spheres, groups, self.settings.material,
                            self.given or str(self.source), announce, labels, names)

    def _read(self, announce) -> tuple[SphereSet, bool, Labels | None, FrameInfo]:
        """``(spheres, spaced, labels, info)``: see :meth:`loaded`; ``labels``: whose atom
        each sphere is, for a source of atoms (else None)."""
        name = str(self.source)
        kind, data = (("atoms", self.frames()) if self.atoms.trajectory is not None
                      else formats.read(self.source))
        if kind == "atoms":
            atoms, index = self._frame(data)
            spheres, labels, _ = self._atom_spheres(atoms, announce)
            return spheres, False, labels, frame_info(atoms, index, len(data), labels.key,
                                                      len(spheres), self.name)
        if kind == "spheres":
            spheres, spaced = data, False
        elif kind != "clouds":
            spheres, spaced = spherize_object(kind, data, self._shading(kind, data), name,
                                              announce), False
        else:
            if self.index is None and len(data) > 1:
                raise InputError(f"{self.given or name}: holds a batch of {len(data)} point "
                                 "clouds; render it with --out-dir (one image each)")
            if self.index is not None and self.index >= len(data):
                raise InputError(f"{self.given}: the file holds {len(data)} clouds, "
                                 f"not {self.index + 1}")
            cloud = data[self.index or 0]
            spheres = to_spheres(cloud, self.cloud, announce, self.settings.up)
            spaced = sized_by_spacing(cloud, self.cloud)
        return spheres, spaced, None, FrameInfo({"name": self.name, "spheres": len(spheres)},
                                                source=self.given or name)

    def frames(self) -> AtomFrames:
        """The frames of a source of atoms (with ``atoms.trajectory``: the trajectory's, the
        source its topology), each read when asked for; :class:`InputError` for any other
        source."""
        if self.atoms.trajectory is not None:
            if isinstance(self.source, MemorySource):
                raise InputError(f"{self.given}: trajectory: names the trajectory of a "
                                 "topology file; this source holds its own frames")
            return read_trajectory(self.source, self.atoms.trajectory)
        kind, data = formats.read(self.source)
        if kind != "atoms":
            raise InputError(f"{self.given or str(self.source)}: not a molecule, crystal "
                             "or simulation file (its frames are what a film shows)")
        return data

    def _frame(self, frames: AtomFrames) -> tuple[Atoms, int]:
        """``(atoms, index)``: the frame of ``frames`` that ``atoms.frame`` asks for
        (negative: from the end; None: the one an object in memory is at), and its index
        from the start; past the end, :class:`InputError` naming the file and how many it
        holds."""
        count = len(frames)
        index = frames.current if self.atoms.frame is None else self.atoms.frame
        if not -count <= index < count:
            raise InputError(f"{self.given or str(self.source)}: frame {index}: it "
                             f"holds {count} frame{'' if count == 1 else 's'} "
                             f"(0 to {count - 1})")
        return frames[index], index % count

    def surface(self, scheduler: str | None = None) -> Surface | None:
        """The source's own triangles when ``settings.as_mesh`` asks for them (a mesh or an
        .iof file, shaded as its spheres are), else None. They render here only: with a
        ``scheduler`` (a cluster's), InputError."""
        if not self.settings.as_mesh:
            return None
        if scheduler:
            raise InputError("--as-mesh renders here, not on a cluster (leave out --scheduler)")
        kind, data = formats.read(self.source)
        return object_surface(kind, data, self._shading(kind, data),
                              self.given or str(self.source))

    def _shading(self, kind: str, data) -> SpherizeOptions:
        """The spherize options with ``auto`` shading resolved for this render: the
        thesis' Phong under the holodeck look (the spheres' colors are the image), the
        file's colors or ``--color`` under path-traced light."""
        return resolved_shading(self.spherize, kind, data,
                                baked=self.settings.look_preset.emits)

    def replace(self, **settings) -> "Scene":
        """The scene with these render settings and overlay options changed (by key,
        checked)."""
        overlays = {k: v for k, v in settings.items() if k in OverlayOptions.fields()}
        scene = dataclasses.replace(
            self, settings=self.settings.replace(**{k: v for k, v in settings.items()
                                                    if k not in overlays}),
            overlays=self.overlays.replace(**overlays))
        scene.overlays.check_camera(scene.settings)
        return scene


def load_scene(source, overrides: Overrides | Mapping | None = None, *,
               profile: Callable[[RenderSettings], dict] | None = None, **values) -> Scene:
    """A :class:`Scene` from a source (see the module docstring: a file's path, or atoms
    held in memory), with ``overrides`` (an :class:`Overrides` or a dict) and keyword
    ``values`` over the scene file's values.

    ``profile(settings)``: changes applied between the scene file and the overrides (the
    preview's smaller image, a golden check's settings). :class:`InputError` for a bad
    scene file or value, naming where it was given, or an object of a kind not taken
    (naming its type); the source itself is read by :meth:`Scene.spheres`.
    """
    overrides = Overrides.of(overrides, values)
    memory = memory_source(source)
    given = memory.name if memory is not None else os.fspath(source)
    batch = BATCH.match(given) if memory is None else None
    file, materials = None, ()
    tables = {"spherize": SpherizeOptions, "cloud": CloudOptions, "atoms": AtomOptions,
              "overlays": OverlayOptions}
    file_layers = {table: {} for table in tables}
    if memory is not None:
        path, index, file_settings = memory, None, {}
    elif batch:
        path, index, file_settings = Path(batch[1]), int(batch[2]), {}
    elif Path(given).suffix.lower() == ".toml":
        file = read_scene_file(given)
        path, index, file_settings = file.source, None, file.settings
        file_layers = {table: group.check(file.tables.get(table, {}),
                                          lambda k, t=table: file.name(k, t), given)
                       for table, group in tables.items()}
        materials = tuple(read_groups(file.tables.get("materials", []),
                                      lambda i, k: f"{given}: [[materials]] {i + 1}: {k}",
                                      given))
    else:
        path, index, file_settings = Path(given), None, {}
    settings_layers = [file_settings]
    given_atoms = AtomOptions.from_layers(file_layers["atoms"], overrides.layer(AtomOptions))
    trajectory = given_atoms.trajectory
    # (a topology with a trajectory, read by MDAnalysis: its atoms have segments, the
    # chains that make its frames a molecule's picture by kind_of, known without reading)
    kind = "molecule" if trajectory is not None else _atoms_kind(path, given_atoms.frame)
    kind_settings, kind_options = KIND_DEFAULTS.get(kind, ({}, {}))
    options = {table: group.from_layers(kind_options if table == "atoms" else {},
                                        file_layers[table], overrides.layer(group))
               for table, group in tables.items()}
    if trajectory is not None and file is not None and "trajectory" in file_layers["atoms"] \
            and overrides.values.get("trajectory") is None:
        # a scene file's trajectory is relative to it, as its source is
        options["atoms"] = options["atoms"].replace(
            trajectory=os.fspath(file.path.parent / trajectory))
    if kind is not None:
        look = RenderSettings.from_layers(file_settings, overrides.layer(RenderSettings)).look
        if look == "shaded":
            settings_layers.insert(0, {**ATOM_LOOK, **kind_settings})
    if profile is not None:
        settings_layers.append(profile(RenderSettings.from_layers(*settings_layers)))
    settings = RenderSettings.from_layers(*settings_layers, overrides.layer(RenderSettings))
    atom_keys = {**{k: file.name(k, "atoms") for k in file_layers["atoms"]},
                 **{k: overrides.name(k) for k in overrides.layer(AtomOptions)}}
    overlays = options["overlays"]
    # (the command line gives every flag, those not given None)
    flagged = overrides.values.get("scale_bar") is not None
    overlays.check_camera(settings, overrides.name if flagged else
                          (lambda key: file.name(key, "overlays")) if file else plain)
    return Scene(path, settings, options["spherize"], options["cloud"], index, given, file,
                 materials, options["atoms"], tuple(atom_keys.items()), overlays)


def _atoms_kind(path: Path | MemorySource, frame: int | None) -> str | None:
    """What the file at ``path`` holds, if atoms (:data:`KIND_DEFAULTS`' keys), by its reader
    and its frame ``frame`` (a file's frames are kept, and read again from there; atoms held
    in memory are read twice, by their frame's arrays); None for any other file, and for a
    file that cannot be read (it says what is wrong when it is)."""
    if not _holds_atoms(path):
        return None
    try:
        return kind_of_frames(formats.read(path)[1], frame)
    except (InputError, IndexError):
        return "molecule"


def _holds_atoms(path: Path | MemorySource) -> bool:
    """Whether the file at ``path`` is a molecule, crystal or simulation (by its format;
    a file that cannot be told is not, and says what is wrong when it is read); atoms
    held in memory are."""
    if isinstance(path, MemorySource):
        return True
    try:
        return formats.format_of(path).kind == "atoms"
    except InputError:
        return False


def load_spheres(path, **options) -> SphereSet:
    """The spheres of a sphere file (``.scf``, a ``.ply`` of spheres), or of one frame of a
    molecule, crystal or simulation file, or of atoms held in memory (an ``ase.Atoms``, an
    MDAnalysis ``Universe``, ...: see :mod:`holorender.formats.memory`), under the atom
    ``options`` (``frame``: which, the first by default; ``atom_style``, ``hide``, ... see
    :class:`~holorender.sources.atoms.style.AtomOptions`)::

        spheres = load_spheres("scenes/4e43.pdb.gz", frame=0, hide="water")
        spheres = load_spheres(ase.build.bulk("Cu").repeat(4), atom_style="ball-and-stick")

    :class:`InputError` for any other file (a mesh, a point cloud: load it with
    :func:`load_scene`) or an option other than the atoms'."""
    memory = memory_source(path)
    if memory is not None or _holds_atoms(Path(path)):
        where = memory.name if memory is not None else os.fspath(path)
        AtomOptions.check(options, where=where)  # an unknown key, named
        return load_scene(memory or path, options).spheres()
    if options:
        raise InputError(f"{os.fspath(path)}: {sorted(options)[0]}: options are for "
                         "molecule, crystal and simulation files")
    return formats.load_spheres(path)


def preview(source, overrides: Overrides | Mapping | None = None, **values) -> Scene:
    """:func:`load_scene` with the preview's changes (a quick look: see
    :func:`~holorender.core.config.preview_layer`) under the overrides."""
    return load_scene(source, overrides, profile=preview_layer, **values)


def expand(sources) -> list:
    """The sources with each batch of point clouds (a ``(B, N, 3)`` ``.npy``/``.npz``) as B
    sources ``file[b]`` (paths as strings; objects held in memory as they are); a file that
    cannot be read stays as it is, to be reported when it is loaded."""
    out = []
    for source in sources:
        if not isinstance(source, (str, os.PathLike)):
            out.append(source)
            continue
        source, count = os.fspath(source), 1
        if Path(source).suffix.lower() in (".npy", ".npz"):
            try:
                count = len(formats.read(source)[1])
            except InputError:
                pass
        out += [source] if count == 1 else [f"{source}[{b}]" for b in range(count)]
    return out


def spherize(source, announce=None, overrides: Overrides | Mapping | None = None,
             **options) -> SphereSet:
    """The spheres of an object file (a mesh, ``.iof`` or ``.tfo``), or of a sphere file or
    point cloud as they are, under the spherize ``options`` (``quality``, ``radius``,
    ``fill``, ``shading``, ... see :class:`~holorender.sources.objects.SpherizeOptions`; over
    ``overrides``). ``auto`` shading is the thesis' Phong here: the colors of a sphere file
    are its image::

        spheres = spherize("bunny.off", quality=3, radius=0.002)
        save_spheres("bunny.scf", spheres)
    """
    scene = load_scene(source, overrides, **options)
    if scene.spherize.shading == "auto":
        scene = dataclasses.replace(scene, spherize=scene.spherize.replace(shading="thesis"))
    return scene.spheres(announce)


def convert(source, output) -> int:
    """The thesis' OFFConverter: write the mesh ``source``'s triangles with smooth vertex
    normals as the ``.iof`` file ``output`` (atomically). Returns the number of triangles."""
    output = Path(output)
    if output.suffix.lower() != ".iof":
        raise InputError(f"{output}: convert writes .iof, not '{output.suffix}'")
    kind, mesh = formats.read(source)
    if kind != "mesh":
        held = memory_source(source)
        raise InputError(f"{held or os.fspath(source)}: not a mesh (convert reads .off .obj "
                         ".ply .stl .glb)")
    vertices, normals = smooth_triangles(mesh)
    write_iof(output, vertices, normals)
    return len(vertices)
