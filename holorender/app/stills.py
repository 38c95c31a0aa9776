"""Stills: one image of a scene (:func:`render`), or a batch of them written to files
(:func:`render_batch`), here or on a Dask cluster, and figures whose images share one camera
and one point radius, tiled into a grid (:func:`figure`).

    result = render("scenes/palm.toml", spp=16)                # a RenderResult
    result.save("palm.png")
    batch = render_batch(["a.scf", "b.ply"], out_dir="stills")   # a.png, b.png
    figure(["a.ply", "b.ply"], out_dir="figs", grid="grid.png", look="paper")
    compare("bunny.off", "fig15.png", quality=2)                 # the mesh beside its spheres

A batch reports a source that fails and goes on with the others (:class:`Batch` lists both);
a batch of one source raises its error instead.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping

from ..core.config import RenderSettings, preview_layer
from ..core.spheres import SphereSet
from ..errors import InputError, to_stderr
from ..renderer.film import IMAGE_TYPES, check_output_path, display_image
from ..renderer.overlays import FrameInfo, overlaid
from ..renderer.passes import RenderResult
from ..renderer.passes import render as render_spheres
from ..sources.objects import SpherizeOptions
from ..sources.pointcloud import CloudOptions
from . import cluster
from .figure import common_frame, grid_tile, save_grid, share_radius
from .scene import Overrides, Scene, expand, load_scene

FORMATS = tuple(t.lstrip(".") for t in IMAGE_TYPES)


def render(scene, settings: RenderSettings | None = None, *, progress: bool | None = None,
           aovs: bool = True, announce=None, scheduler: str | None = None,
           tls: cluster.TLS | None = None, **overrides) -> RenderResult:
    """Path-trace a scene: a :class:`~holorender.app.scene.Scene`, a source file (loaded
    with :func:`~holorender.app.scene.load_scene` and ``overrides``), or a
    :class:`~holorender.core.spheres.SphereSet` (with ``settings``, default
    :class:`~holorender.core.config.RenderSettings`). ``overrides`` of a Scene or SphereSet are
    render settings and overlay options (a SphereSet's label knows ``name`` and ``spheres``;
    it has no legend); the result carries its overlays (``overlay``).

    ``aovs``: the result carries the albedo, normal and depth layers that an EXR stores (up
    to 7 % of a sample's time on the fast path; the reference path renders them in a pass of their
    own). ``progress``: None shows a bar on a terminal, False nothing. ``scheduler``
    (``tcp://host:8786``, or ``tls://host:8786`` with ``tls``, a
    :class:`~holorender.app.cluster.TLS` of the CA, certificate and key files): the workers of
    that Dask cluster trace the passes, the same image.
    See :func:`holorender.renderer.passes.render` for Ctrl-C and the notices.
    """
    scheduler = cluster.check_scheduler(scheduler, tls)
    if isinstance(scene, SphereSet):
        spheres, scene = scene, Scene(Path("spheres"), settings or RenderSettings(),
                                      SpherizeOptions(), CloudOptions(), given="spheres")
        scene = scene.replace(**overrides)
        if scene.settings.as_mesh:
            raise InputError("as_mesh: renders a mesh source's own triangles; a SphereSet "
                             "has none")
        info = FrameInfo({"name": "spheres", "spheres": len(spheres)}, source="spheres")
    else:
        if not isinstance(scene, Scene):
            scene = load_scene(scene, **overrides)
        elif overrides:
            scene = scene.replace(**overrides)
        spheres, _, info = scene.loaded(announce)
    settings = scene.settings
    overlays = scene.overlays_of(info)  # (a label the source cannot fill: said before rendering)
    surface = scene.surface(scheduler)
    if scheduler:
        result = cluster.render_split(spheres, settings, aovs, progress, announce, scheduler,
                                      tls)[0]
    else:
        result = render_spheres(spheres, settings, progress, aovs, announce, surface)
    return overlaid(result, overlays)


@dataclass(frozen=True, eq=False)
class Still:
    """One image of a batch: its scene (or the error its source gave) and where it goes."""
    source: str
    output: Path
    scene: Scene | None = None
    error: InputError | None = None


@dataclass
class Batch:
    """What :func:`render_batch` did.

    Attributes:
        saved: ``(still, result)`` of every image written, in the order they were written.
        failed: ``(source, error)`` of the sources that failed, in the order of the sources.
        interrupted: Ctrl-C stopped the batch (the image in progress was saved as it was).
        radius: the one radius the figure's point clouds were given, or None.
        grid: the grid figure written, or None.
        seconds: the whole batch's wall-clock time.
    """
    stills: list[Still]
    saved: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    interrupted: bool = False
    radius: float | None = None
    grid: Path | None = None
    seconds: float = 0.0


def plan_batch(sources, overrides: Overrides | Mapping | None = None, *, output=None,
               out_dir=None, fmt: str = "png", preview: bool = False) -> list[Still]:
    """The stills of ``sources`` (batch files expanded, one still per cloud), each with its
    scene loaded (a source whose scene file is bad gets its error instead) and its output:
    ``output`` for one source, else ``out_dir`` (or the current folder) /
    ``NAME[-preview].fmt`` (a source held in memory among several: ``NAME_K``, K its place
    in the list, from 000). :class:`InputError` for a request that cannot be met:
    ``output`` for several images, an unknown format, two images to one file."""
    overrides = Overrides.of(overrides)
    sources = [os.fspath(s) if isinstance(s, (str, os.PathLike)) else s for s in sources]
    if output is not None and len(sources) > 1:
        raise InputError("-o names one image: give one SOURCE, or --out-dir for many")
    if fmt not in FORMATS:
        raise InputError(f"--format: must be one of {', '.join(FORMATS)}, got {fmt!r}")
    expanded = expand(sources)
    if output is not None and len(expanded) > 1:
        raise InputError(f"{sources[0]}: holds a batch of {len(expanded)} point clouds; "
                         "give --out-dir for one image each")
    stills, seen = [], {}
    for k, source in enumerate(expanded):
        held = not isinstance(source, str)  # in memory
        try:
            scene = load_scene(source, overrides, profile=preview_layer if preview else None)
            name, error = scene.name, None
        except InputError as exc:
            scene, name, error = None, "source" if held else Path(source).stem, exc
        if held:
            source = scene.given if scene is not None else f"sources[{k}]"
            name = f"{name}_{k:03d}" if len(expanded) > 1 else name
        path = Path(output) if output is not None else \
            Path(out_dir or ".") / f"{name}{'-preview' if preview else ''}.{fmt}"
        if seen.setdefault(path.resolve(), source) != source:
            raise InputError(f"{source}: {seen[path.resolve()]} would also be saved as {path}; "
                             "give sources different names")
        stills.append(Still(source, path, scene, error))
    return stills


def render_batch(sources, overrides: Overrides | Mapping | None = None, *, output=None,
                 out_dir=None, fmt: str = "png", preview: bool = False, figure: bool = False,
                 grid=None, labels: bool = False, scheduler: str | None = None,
                 tls: cluster.TLS | None = None, progress: bool | None = None, announce=None,
                 on_saved: Callable | None = None, on_failed: Callable | None = None,
                 **values) -> Batch:
    """Render ``sources`` into image files (see :func:`plan_batch` for their names), here
    or, with ``scheduler`` (``tcp://host:8786``; ``tls://host:8786`` with ``tls``, see
    :func:`render`), on a Dask cluster (the files are written here). ``overrides`` and
    keyword ``values``: settings over the scene files'.

    A figure -- ``figure``, a ``grid``, or several sources whose look shares a frame (the
    paper look) -- gives every image one camera (the union of the sources' bounds) and the
    point clouds sized by their spacing one radius; ``grid`` then tiles the images into one
    PNG, ``labels`` naming each tile. ``on_saved(still, result, spheres, worker)`` is called
    after each image is written, ``on_failed(source, error)`` for each source that fails
    (a batch of one raises its error instead). Ctrl-C stops after the current image (its
    pass, locally), which is saved as it is.
    """
    started = time.perf_counter()
    overrides = Overrides.of(overrides, values)
    scheduler = cluster.check_scheduler(scheduler, tls)
    if labels and not grid:
        raise InputError("--labels labels the tiles of --grid: give --grid FILE.png too")
    if grid is not None and Path(grid).suffix.lower() != ".png":
        raise InputError(f"{grid}: --grid writes a .png figure, not '{Path(grid).suffix}'")
    stills = plan_batch(sources, overrides, output=output, out_dir=out_dir, fmt=fmt,
                        preview=preview)
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
    stills = [_writable(still) for still in stills]
    batch = Batch(stills)
    single = len(stills) == 1 and grid is None
    announce = announce or to_stderr
    # a figure shares one frame; so do several images of a look that asks for it
    looks = [s.scene.settings.look_preset for s in stills if s.scene is not None]
    figure = figure or grid is not None or (
        len(stills) > 1 and bool(looks) and all(look.shared_frame for look in looks))

    def failed(still, error):
        if single:
            raise error
        batch.failed.append((still.source, error))
        if on_failed is not None:
            on_failed(still.source, error)

    for still in stills:
        if still.error is not None:
            failed(still, still.error)
    work = [s for s in stills if s.error is None]
    loaded = _load_figure(work, batch, failed, announce) if figure else None
    if loaded is not None:
        work = [s for s in work if s in loaded]
    outcomes = (_on_cluster(work, loaded, scheduler, tls, progress, announce) if scheduler else
                _here(work, loaded, progress, announce))
    try:
        with contextlib.closing(outcomes):
            for still, outcome, spheres, worker in outcomes:
                if isinstance(outcome, InputError):
                    failed(still, outcome)
                    continue
                outcome.save(still.output)
                batch.saved.append((still, outcome))
                if on_saved is not None:
                    on_saved(still, outcome, spheres, worker)
                if outcome.interrupted:  # Ctrl-C: this image was saved, the batch stops
                    batch.interrupted = True
                    break
    except KeyboardInterrupt:
        if not scheduler:
            raise
        batch.interrupted = True  # on a cluster: the images that arrived are saved
    if grid is not None and batch.saved and not batch.interrupted:
        written = {still.output: result for still, result in batch.saved}
        batch.grid = save_grid(grid, [grid_tile(s.output, written[s.output].exposure)
                                      for s in stills if s.output in written],
                               labels=[s.output.stem for s in stills if s.output in written]
                               if labels else None)
    order = {s.source: i for i, s in enumerate(stills)}
    batch.failed.sort(key=lambda f: order[f[0]])
    batch.seconds = time.perf_counter() - started
    return batch


def figure(sources, overrides: Overrides | Mapping | None = None, *, out_dir=None,
           grid=None, labels: bool = False, **kwargs) -> Batch:
    """:func:`render_batch` as one figure: one camera and point radius for every image,
    tiled into ``grid`` (a PNG) if given. ``figure(["a.ply", "b.ply"], out_dir="figs",
    grid="grid.png", labels=True, look="paper")``."""
    return render_batch(sources, overrides, out_dir=out_dir, grid=grid, labels=labels,
                        figure=True, **kwargs)


def compare(scene, output=None, overrides: Overrides | Mapping | None = None, *,
            progress: bool | None = None, announce=None, **values) -> Path:
    """The thesis' Figure 15: a mesh source rendered as itself (``as_mesh``) and as its
    spheres, under one camera, lights and colors, side by side in one image (``output``,
    default ``NAME-compare.png``), labelled. ``scene``: a :class:`Scene` or a source, with
    ``overrides`` and keyword ``values``. Returns the figure's path."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene, Overrides.of(overrides, values))
    elif values:
        scene = scene.replace(**values)
    output = Path(output or f"{scene.name}-compare.png")
    if output.suffix.lower() == ".exr":
        raise InputError(f"{output}: a comparison is a figure: .png or .jpg")
    check_output_path(output)
    announce = announce or to_stderr
    mesh = scene.replace(as_mesh=True)
    surface = mesh.surface()  # a source that is no mesh says so before anything renders
    spheres = scene.spheres(announce)
    images = []
    for settings, shape in ((mesh.settings, surface), (scene.settings.replace(as_mesh=False),
                                                         None)):
        result = render_spheres(spheres, settings, progress, False, announce, shape)
        images.append(display_image(result.rgb, result.alpha, settings.exposure))
    return save_grid(output, images, columns=2,
                     labels=["the mesh", f"{len(spheres):,} spheres"])


def _load_figure(stills, batch: Batch, failed, announce) -> dict:
    """``{still: (spheres, settings)}`` for the stills of a figure, loaded (a source that
    fails is reported and left out), its clouds sized by their spacing given one radius and
    every still one camera."""
    loaded = []
    for still in stills:
        try:
            loaded.append((still, *still.scene.loaded(announce)))
        except InputError as exc:
            failed(still, exc)
    if not loaded:
        return {}
    sets, batch.radius = share_radius([spheres for _, spheres, _, _ in loaded],
                                      [spaced for _, _, spaced, _ in loaded])
    if batch.radius is not None:
        announce(f"holorender: the {sum(s for _, _, s, _ in loaded)} point clouds share one "
                 f"radius, {batch.radius:.6g} (the median of their own; --point-radius sets "
                 "another)")
    frame = common_frame(sets)
    return {still: (spheres, still.scene.settings.replace(
                frame_to=still.scene.settings.frame_to or frame), info)
            for (still, _, _, info), spheres in zip(loaded, sets)}


def _writable(still: Still) -> Still:
    """The still, or, if no image can be written where it goes, the still with that error."""
    try:
        check_output_path(still.output)
    except InputError as exc:
        return still if still.error is not None else dataclasses.replace(still, error=exc)
    return still


def _resolved(still: Still, loaded, announce, scheduler: str | None = None):
    """``(spheres, settings, surface, overlays)`` of a still: the figure's, or its scene's
    (see :meth:`Scene.surface` for the ``scheduler``), and the
    :class:`~holorender.renderer.overlays.Overlays` drawn over it (checked: before it
    renders)."""
    surface = still.scene.surface(scheduler)
    if loaded is not None:
        spheres, settings, info = loaded[still]
    else:
        spheres, _, info = still.scene.loaded(announce)
        settings = still.scene.settings
    return spheres, settings, surface, still.scene.overlays_of(info)


def _aovs(still: Still) -> bool:
    return still.output.suffix.lower() == ".exr"


def _here(stills, loaded, progress, announce):
    """Render the stills here, one after the other (each loaded just before it renders):
    ``(still, result or error, spheres, None)``."""
    for still in stills:
        try:
            spheres, settings, surface, overlays = _resolved(still, loaded, announce)
            result = overlaid(render_spheres(spheres, settings, progress, _aovs(still),
                                             announce, surface), overlays)
        except InputError as exc:
            yield still, exc, 0, None
            continue
        yield still, result, len(spheres), None


def _on_cluster(stills, loaded, scheduler, tls, progress, announce):
    """Render the stills on the cluster at ``scheduler`` (with ``tls``), loaded here first:
    ``(still, result or error, spheres, worker)`` as they arrive. Several stills go to a
    worker each; one still has its passes shared out over the workers."""
    if len(stills) == 1:
        still = stills[0]
        try:
            spheres, settings, _, overlays = _resolved(still, loaded, announce, scheduler)
            result, workers = cluster.render_split(spheres, settings, _aovs(still), progress,
                                                   announce, scheduler, tls)
            result = overlaid(result, overlays)
        except InputError as exc:
            yield still, exc, 0, None
            return
        yield still, result, len(spheres), f"{workers} worker{'s' * (workers != 1)}"
        return
    jobs, ready, drawn = [], [], []
    for still in stills:
        try:
            spheres, settings, _, overlays = _resolved(still, loaded, announce, scheduler)
        except InputError as exc:
            yield still, exc, 0, None
            continue
        jobs.append((spheres, settings, _aovs(still)))
        ready.append(still)
        drawn.append(overlays)
    if not jobs:
        return
    with contextlib.closing(cluster.render_stills(jobs, scheduler, tls)) as arriving:
        for i, outcome, worker in arriving:
            if isinstance(outcome, cluster.ClusterError):  # name the source it failed for
                outcome = cluster.ClusterError(f"{ready[i].source}: {outcome}")
            elif isinstance(outcome, RenderResult):
                outcome = overlaid(outcome, drawn[i])
            yield ready[i], outcome, len(jobs[i][0]), worker
