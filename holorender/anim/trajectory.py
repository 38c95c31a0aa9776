"""Films of simulations: each frame of a trajectory one image, under one camera.

:func:`plan_film` looks at the frames once, before any is rendered, for what must be the
same in all of them: the camera's framing (the bounds of every frame, or of the first), so
nothing jumps, and the range of a colormapped property over the whole film, so a color
means the same value in every frame. :class:`Trajectory` then renders film frame ``k``
(trajectory frame ``plan.indices[k]``) through a :class:`~holorender.anim.orbit.Turntable`
built on the first frame: where the next frame has the same spheres but for their
centers and colors (the particle count holds, the radii are the same), the spheres are moved
(:meth:`~holorender.renderer.scene.BuiltScene.move_spheres`) and recolored
(:meth:`~holorender.renderer.scene.BuiltScene.recolor`), so the kernels compiled for the
first frame serve the rest; where they differ (particles appear or vanish) the scene is
built afresh for that frame.

Bonds: finding bonds by distance (a k-d tree over the frame) costs more than the rest of a
frame's spheres, so the first frame's bonds are kept while the atom count holds, and found
again only in a frame whose count differs, or whose ``select``, ``hide`` or ``slice`` keeps
other atoms (a slab through a liquid: atoms come and go). Bonds that break or form during
the film are therefore not shown; a file's own bonds (PSF, GSD) do not change anyway.

Selections and slices: a slice is a plane in the data's coordinates, so it stays where it
is from frame to frame (atoms cross it); the camera frames the atoms each frame shows.

Noise: a film at low spp must not shimmer where nothing moves. Each frame is rendered with
the same seed (``seeds="same"``): a pixel whose paths meet the same spheres gets the same
samples in every frame, so a still part of the scene stays still, where fresh seeds made it
flicker with the noise (``benchmarks/bench_trajectory.py``: the mean frame-to-frame
difference of static pixels, measured both ways). With ``orbit`` no pixel is static, and a
noise pattern fixed to the screen over a moving picture reads as a dirty lens, so an
orbiting film takes fresh seeds (``seeds="auto"``).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import sys
import time
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from ..sources.atoms.bonds import wrap
from ..sources.atoms.selection import kept
from ..sources.atoms.style import spacing_radius
from ..sources.atoms.frames import AtomFrames, Atoms, is_periodic
from ..errors import InputError
from ..renderer.overlays import frame_info, overlaid
from ..core.spheres import SphereSet
from .orbit import Turntable, frame_seed

FRAME_ON = ("all", "first")
SEEDS = ("auto", "same", "fresh")


@dataclass(frozen=True)
class FilmPlan:
    """What every frame of a film shares, found by :func:`plan_film`.

    ``indices``: the trajectory frame of each film frame; ``frame_to``: the camera's
    bounding sphere ``(cx, cy, cz, radius)`` in the file's units and axes; ``color_range``:
    the colormapped property's ``(lo, hi)`` over the film, or None; ``counts``: the fewest
    and most atoms in a frame (None: not looked at, ``frame_on="first"``); ``spheres``:
    how many spheres the first frame has; ``atom_radius``: the radius of particles sized
    by their spacing, fixed at the first frame's (:func:`~holorender.sources.atoms.style.
    spacing_radius`), or None.
    """
    indices: tuple[int, ...]
    frame_to: tuple[float, float, float, float]
    spheres: int
    color_range: tuple[float, float] | None = None
    counts: tuple[int, int] | None = None
    atom_radius: float | None = None


def sorted_by_id(atoms: Atoms) -> Atoms:
    """``atoms`` in the order of their ids (a LAMMPS dump's order may change from step to
    step; moving spheres needs atom ``i`` to be the same atom in every frame)."""
    if atoms.ids is None or len(atoms) < 2 or bool(np.all(np.diff(atoms.ids) > 0)):
        return atoms
    return atoms.subset(np.argsort(atoms.ids, kind="stable"))


def _colormapped(scene, atoms: Atoms) -> str | None:
    """The property ``scene``'s atoms are colored by through a colormap, if any, without a
    range given (the rules of :func:`~holorender.sources.atoms.style.to_spheres`)."""
    by = scene.atoms.atom_color_by
    if scene.atoms.atom_color_range is not None or by in ("auto", "element", "type") \
            or by in atoms.labels or by not in atoms.properties:
        return None
    return by


def _shown(scene, atoms: Atoms) -> Atoms:
    """The atoms as drawn, for the film's framing and colors: wrapped into a periodic cell,
    less those that ``select``, ``hide`` and ``slice`` leave out."""
    if scene.atoms.wrap is not False and is_periodic(atoms):
        atoms = dataclasses.replace(atoms, positions=wrap(atoms.positions, atoms.cell,
                                                          atoms.origin, atoms.pbc))
    options = scene.atoms
    keep = kept(atoms, options.select, options.hide, options.slice)
    return atoms if keep is None else atoms.subset(keep)


def plan_film(scene, frames: AtomFrames, indices, frame_on: str = "all",
              announce=None, progress: bool | None = False) -> FilmPlan:
    """Look at the film's frames (``indices`` of ``frames``, the trajectory of ``scene``)
    for what they share (see :class:`FilmPlan`). ``frame_on="all"`` reads every frame once
    (its positions and the colormapped property), ``"first"`` only the first (but every
    frame still when colors follow a property, for its range), with a bar on stderr if
    ``progress`` (None: on a terminal). ``announce`` is told once if the particle count
    changes. :class:`InputError` for overlays the first frame cannot have (a label of a
    value it lacks)."""
    if frame_on not in FRAME_ON:
        raise InputError(f"frame_on: must be all or first, got {frame_on!r}")
    indices = tuple(int(i) for i in indices)
    first = frames[indices[0]]
    radius = spacing_radius(first, scene.atoms)
    if radius is not None:  # one size for the film: the first frame's spacing
        scene = dataclasses.replace(scene, atoms=scene.atoms.replace(atom_radius=radius))
    spheres, _, key = scene.keyed_frame_spheres(sorted_by_id(first), lambda message: None)
    # a label the frames cannot fill, a legend of no key: said before any frame renders
    scene.overlays_of(frame_info(first, indices[0], len(frames), key, len(spheres), scene.name))
    # the first frame's center; the reach of every frame from it (one pass, and as tight as
    # the still's framing where the system stays put)
    center, reach = spheres.bounding_sphere()
    grow = float(spheres.radii.max())
    prop = _colormapped(scene, first)
    values, counts = [], None
    if frame_on == "all" or prop is not None:
        sizes = []
        if progress is None:
            progress = sys.stderr is not None and sys.stderr.isatty()
        read = itertools.chain([first], frames.each(indices[1:]))  # (the first is read)
        bar = tqdm(read, desc="reading the frames", unit="frame",
                   total=len(indices), file=sys.stderr,
                   disable=not progress or len(indices) < 2, dynamic_ncols=True)
        for atoms in bar:  # a few frames in memory at a time
            sizes.append(len(atoms))
            shown = _shown(scene, atoms)
            if prop is not None:
                v = np.asarray(shown.properties[prop], np.float64)
                values.append((float(np.nanmin(v)), float(np.nanmax(v))))
            if frame_on == "all":
                p = np.asarray(shown.positions, np.float64)
                reach = max(reach, float(np.linalg.norm(p - center, axis=1).max()) + grow)
        counts = (min(sizes), max(sizes))
        if counts[0] != counts[1] and announce is not None:
            announce(f"{frames.source}: the particle count changes between frames "
                     f"({counts[0]:,} to {counts[1]:,}); the frames where it changes are "
                     "built afresh")
    color_range = None
    if values:
        lows, highs = zip(*values)
        color_range = (min(lows), max(highs))
        if not color_range[0] < color_range[1]:  # one value throughout: any range holds it
            color_range = (color_range[0] - 0.5, color_range[0] + 0.5)
    return FilmPlan(indices, (*map(float, center), reach), len(spheres), color_range, counts,
                    radius)


def _same_but(a: SphereSet, b: SphereSet, changed=("centers",)) -> bool:
    """Whether ``b`` is ``a`` but for the fields ``changed``: the same count, and the same
    radii, colors, materials... (whichever are not ``changed``)."""
    if len(a) != len(b):
        return False
    for f in dataclasses.fields(a):
        if f.name in changed:
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if (x is None) != (y is None) or (x is not None and not np.array_equal(x, y)):
            return False
    return True


class Trajectory:
    """A film of ``scene``'s trajectory under ``plan``: ``render_frame(k)`` renders film
    frame ``k`` (0-based, of ``len(plan.indices)``).

    ``orbit``: degrees the camera turns about the scene's center over the film (0: it holds
    still), the lights staying with the scene; ``lights_follow``: the spheres turn instead,
    so the lights keep their place to the camera. ``seeds``: ``same`` (every frame the same
    samples per pixel), ``fresh`` (each frame its own, as turntables), ``auto`` (same unless
    the camera orbits; see the module). ``frames``: the scene's
    :class:`~holorender.sources.atoms.frames.AtomFrames`, if already open.

    ``builds``: how many times a scene was built (1 while the spheres only move);
    ``setup_seconds``: the first build. The scene's overlays are drawn over each frame, its
    label of that frame's values (trajectory frame, timestep, time...), its legend of the
    film's colors (one range, so the same tile every frame).
    """

    def __init__(self, scene, plan: FilmPlan, orbit: float = 0.0, lights_follow: bool = False,
                 seeds: str = "auto", frames: AtomFrames | None = None, announce=None):
        if seeds not in SEEDS:
            raise InputError(f"seeds: must be one of {', '.join(SEEDS)}, got {seeds!r}")
        if not math.isfinite(orbit):
            raise InputError(f"orbit: must be a finite number, got {orbit!r}")
        start = time.perf_counter()
        self.scene, self.plan = scene, plan
        self.settings = scene.settings.replace(frame_to=plan.frame_to)
        fixed = {"atom_color_range": plan.color_range, "atom_radius": plan.atom_radius}
        self.scene = dataclasses.replace(scene, atoms=scene.atoms.replace(**fixed))
        self.frames = frames if frames is not None else scene.frames()
        self.overlays = self.scene.overlays_of()
        self.orbit, self.lights_follow = float(orbit), bool(lights_follow)
        self.same_seed = seeds == "same" or (seeds == "auto" and self.orbit == 0)
        self.announce = announce
        self.builds, self._told = 0, False
        self._shown = None  # the trajectory frame the scene holds now
        self._show(plan.indices[0])
        self.setup_seconds = time.perf_counter() - start

    @property
    def renderer(self):
        return self.table.renderer

    def _show(self, index: int) -> None:
        """Put trajectory frame ``index`` into the scene: its spheres moved in, or a scene
        built for them."""
        if index == self._shown:
            return
        atoms = sorted_by_id(self.frames[index])
        keep = self._shown is not None and len(atoms) == self._atoms
        spheres, bonds, key = self.scene.keyed_frame_spheres(
            atoms, lambda message: None, self._bonds if keep else None)
        self.info = frame_info(atoms, index, len(self.frames), key, len(spheres),
                               self.scene.name)
        if keep and self._movable(spheres):
            built = self.table.renderer.built
            if not np.array_equal(self.spheres.colors, spheres.colors):
                built.recolor(spheres.colors)
            self.table.set_centers(spheres.centers, built.unit, self.settings.up)
        else:
            # (said once: by the plan where it saw the count change)
            told = self._told or (self.plan.counts is not None
                                  and self.plan.counts[0] != self.plan.counts[1])
            if self._shown is not None and not told and self.announce is not None:
                self.announce(f"{atoms.source}: its spheres differ from the frame before "
                              f"({len(spheres):,} against {len(self.spheres):,}, or other "
                              "radii or materials); such frames are built afresh")
                self._told = True
            self.table = Turntable(spheres, self.settings, len(self.plan.indices), self.orbit,
                                   self.lights_follow, announce=lambda message: None)
            self.builds += 1
        self.spheres, self._bonds, self._atoms = spheres, bonds, len(atoms)
        self._shown = index

    def show_frame(self, index: int) -> None:
        """Put film frame ``index`` into the scene, without rendering it (a viewer steps
        through the frames)."""
        self._show(self.plan.indices[index])

    def _movable(self, spheres: SphereSet) -> bool:
        """Whether the scene can show ``spheres`` by moving (and recoloring) its own."""
        # new colors can be set where they are the albedo alone, not the emission too
        recolor = self.table.renderer.built.albedo is not None and spheres.emission is None \
            and not self.settings.look_preset.emits
        return _same_but(self.spheres, spheres,
                         ("centers", "colors") if recolor else ("centers",))

    def render_frame(self, index: int, progress: bool | None = False, aovs: bool = False,
                     on_pass=None, interruptible: bool = False):
        """Render film frame ``index``: a :class:`~holorender.renderer.passes.RenderResult`
        that depends on ``index`` and the film alone, not on the frames rendered before."""
        count = len(self.plan.indices)
        if not 0 <= index < count:
            raise InputError(f"frame {index} is not one of 0..{count - 1}")
        if self.overlays is not None and index and not self.overlays.inked:
            self.render_frame(0)  # (the automatic ink is frame 0's: a resumed run's too)
        self._show(self.plan.indices[index])
        self.table.pose(index)
        seed = self.settings.seed if self.same_seed else frame_seed(self.settings.seed, index)
        result = self.table.renderer.render(seed=seed, progress=progress, aovs=aovs,
                                            on_pass=on_pass, interruptible=interruptible)
        result.view = self.table.camera_view(index)
        return overlaid(result, self.overlays, self.info)
