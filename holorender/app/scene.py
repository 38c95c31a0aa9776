"""Scenes: a source of spheres with everything that says how to render it.

A source is any file holorender reads (:mod:`holorender.formats`): a sphere file, an object
to spherize (mesh, ``.iof``, ``.tfo``), a point cloud, one cloud of a batch (``clouds.npy[2]``),
or a ``.toml`` scene file that names one. :func:`load_scene` merges, in this order, the
defaults, the scene file's settings and its ``[spherize]`` and ``[cloud]`` tables, and
overrides -- keyword values in Python, flags on the command line::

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
from ..config import RenderSettings, SceneFile, plain, preview_layer, read_scene_file
from ..errors import InputError
from ..geometry.normals import smooth_triangles
from ..material_groups import MaterialGroup, apply_groups, read_groups
from ..formats.iof import write_iof
from ..objects import SpherizeOptions, Surface
from ..objects import spherize as spherize_object
from ..objects import resolved_shading
from ..objects import surface as object_surface
from ..pointcloud import CloudOptions, sized_by_spacing, to_spheres
from ..spheres import SphereSet

BATCH = re.compile(r"^(.*)\[(\d+)\]$")  # "clouds.npy[2]": the third cloud of a batch
OPTION_GROUPS = (RenderSettings, SpherizeOptions, CloudOptions)


@dataclass(frozen=True)
class Overrides:
    """Values over a scene file's, by key, for any of the option groups (render settings,
    spherizing, point clouds); ``None`` values are left out. A key two groups share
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
        source: the file that holds the spheres, objects or point cloud.
        settings: the :class:`~holorender.config.RenderSettings`.
        spherize: the :class:`~holorender.objects.SpherizeOptions` for objects.
        cloud: the :class:`~holorender.pointcloud.CloudOptions` for point clouds.
        index: which cloud of a batch file (``clouds.npy[2]``), or None.
        given: the source as given (``scenes/palm.toml``, ``clouds.npy[2]``), for messages.
        file: the scene file read, if there was one.
        materials: the scene file's ``[[materials]]`` groups
            (:mod:`~holorender.material_groups`).
    """
    source: Path
    settings: RenderSettings
    spherize: SpherizeOptions
    cloud: CloudOptions
    index: int | None = None
    given: str = ""
    file: SceneFile | None = None
    materials: tuple[MaterialGroup, ...] = ()

    @property
    def name(self) -> str:
        """The name of its image: the given file's stem, ``clouds_002`` for a batch's cloud."""
        batch = BATCH.match(self.given)
        if batch:
            return f"{Path(batch[1]).stem}_{int(batch[2]):03d}"
        return Path(self.given).stem

    def spheres(self, announce=None) -> SphereSet:
        """The spheres: read, spherized or sized on the way. ``announce`` gets one-line
        notices (an automatic radius, a cloud colored by position; default: stderr)."""
        return self.load(announce)[0]

    def load(self, announce=None) -> tuple[SphereSet, bool]:
        """``(spheres, spaced)``: :meth:`spheres` (with the scene file's ``[[materials]]``),
        and whether a point cloud's radius came from the spacing of its points (a figure
        may then give its clouds one radius)."""
        spheres, spaced = self._read(announce)
        return apply_groups(spheres, list(self.materials), self.settings.material,
                            self.given or os.fspath(self.source), announce), spaced

    def _read(self, announce) -> tuple[SphereSet, bool]:
        name = os.fspath(self.source)
        kind, data = formats.read(self.source)
        if kind == "spheres":
            return data, False
        if kind != "clouds":
            return spherize_object(kind, data, self._shading(kind, data), name,
                                   announce), False
        if self.index is None and len(data) > 1:
            raise InputError(f"{self.given or name}: holds a batch of {len(data)} point "
                             "clouds; render it with --out-dir (one image each)")
        if self.index is not None and self.index >= len(data):
            raise InputError(f"{self.given}: the file holds {len(data)} clouds, "
                             f"not {self.index + 1}")
        cloud = data[self.index or 0]
        return (to_spheres(cloud, self.cloud, announce, self.settings.up),
                sized_by_spacing(cloud, self.cloud))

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
                              self.given or os.fspath(self.source))

    def _shading(self, kind: str, data) -> SpherizeOptions:
        """The spherize options with ``auto`` shading resolved for this render: the
        thesis' Phong under the holodeck look (the spheres' colors are the image), the
        file's colors or ``--color`` under path-traced light."""
        return resolved_shading(self.spherize, kind, data,
                                baked=self.settings.look_preset.emits)

    def replace(self, **settings) -> "Scene":
        """The scene with these render settings changed (by key, checked)."""
        return dataclasses.replace(self, settings=self.settings.replace(**settings))


def load_scene(source, overrides: Overrides | Mapping | None = None, *,
               profile: Callable[[RenderSettings], dict] | None = None, **values) -> Scene:
    """A :class:`Scene` from a source (see the module docstring), with ``overrides`` (an
    :class:`Overrides` or a dict) and keyword ``values`` over the scene file's values.

    ``profile(settings)``: changes applied between the scene file and the overrides (the
    preview's smaller image, a golden check's settings). :class:`InputError` for a bad
    scene file or value, naming where it was given; the source file itself is read by
    :meth:`Scene.spheres`.
    """
    overrides = Overrides.of(overrides, values)
    given = os.fspath(source)
    batch = BATCH.match(given)
    file, materials = None, ()
    if batch:
        path, index, file_layers = Path(batch[1]), int(batch[2]), ({}, {}, {})
    elif Path(given).suffix.lower() == ".toml":
        file = read_scene_file(given)
        path, index = file.source, None
        file_layers = (file.settings,
                       SpherizeOptions.check(file.tables.get("spherize", {}),
                                             lambda k: file.name(k, "spherize"), given),
                       CloudOptions.check(file.tables.get("cloud", {}),
                                          lambda k: file.name(k, "cloud"), given))
        materials = tuple(read_groups(file.tables.get("materials", []),
                                      lambda i, k: f"{given}: [[materials]] {i + 1}: {k}",
                                      given))
    else:
        path, index, file_layers = Path(given), None, ({}, {}, {})
    settings_layers = [file_layers[0]]
    if profile is not None:
        settings_layers.append(profile(RenderSettings.from_layers(*settings_layers)))
    settings = RenderSettings.from_layers(*settings_layers, overrides.layer(RenderSettings))
    return Scene(path, settings,
                 SpherizeOptions.from_layers(file_layers[1], overrides.layer(SpherizeOptions)),
                 CloudOptions.from_layers(file_layers[2], overrides.layer(CloudOptions)),
                 index, given, file, materials)


def preview(source, overrides: Overrides | Mapping | None = None, **values) -> Scene:
    """:func:`load_scene` with the preview's changes (a quick look: see
    :func:`~holorender.config.preview_layer`) under the overrides."""
    return load_scene(source, overrides, profile=preview_layer, **values)


def expand(sources) -> list[str]:
    """The sources with each batch of point clouds (a ``(B, N, 3)`` ``.npy``/``.npz``) as B
    sources ``file[b]``; a file that cannot be read stays as it is, to be reported when
    it is loaded."""
    out = []
    for source in map(os.fspath, sources):
        count = 1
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
    ``fill``, ``shading``, ... see :class:`~holorender.objects.SpherizeOptions`; over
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
        raise InputError(f"{os.fspath(source)}: not a mesh (convert reads .off .obj .ply "
                         ".stl .glb)")
    vertices, normals = smooth_triangles(mesh)
    write_iof(output, vertices, normals)
    return len(vertices)
