"""Render a SphereSet: choose the backend, build the scene once, path-trace it in passes.

:func:`render` is the entry point; :class:`Renderer` keeps the built scene to render it again
(another seed, a moved camera or spheres: turntables). A render is a series of passes, each
``count`` more samples in every pixel still rendering; the film (:class:`~.film.Accumulator`)
adds them up, and the spread of the passes gives each pixel's variance.

* The fast path traces the pixels itself (:meth:`~.integrator.HolorenderPathIntegrator.trace`):
  every pixel draws from one stratified pattern of samples for the whole render, the passes
  taking its samples in turn (:mod:`.sampler`), and a pass may trace only some pixels.
* The reference path renders each pass with ``mi.render`` (a pattern of its own per pass,
  every pixel).

Adaptive sampling (``noise_threshold``): once every pixel has ``min_spp`` samples in
:data:`ADAPTIVE_MIN_PASSES` passes or more, a pixel whose relative standard error (of its
luminance, from the spread of its passes) is below the threshold stops; the fast path's
later passes trace only the others, the reference path stops when all are done. A time limit
stops after the pass that reaches it, and Ctrl-C after the current pass; the result holds
what was rendered.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import io
import itertools
import time
from dataclasses import dataclass, field

import mitsuba as mi
import numpy as np

from ..core.config import CLAMP_DEFAULT
from ..errors import to_stderr
from ..core.progress import STOP_NOTICE, PassProgress, StopRequest, stop_after_pass
from ..core.spheres import SphereSet
from . import aovs, splitting
from .camera import CameraView
from .film import Accumulator, composite_background, display_image, save_image
from .overlays import Overlay
from .scene import Stages, build_scene, from_y_up
from .variant import one_blas_thread, resolve_backend, use_variant

REFERENCE_AOV_LIMIT = 10_000
# Mitsuba's roughplastic tabulates its coat when it is made (~6.5 ms on this project's
# machine), once per distinct color: the reference path's one material per sphere pays it
GLOSSY_PRESETS = ("plastic", "paper")
GLOSSY_BUILD_S = 0.0065
GLOSSY_NOTICE_COLORS = 1_000
PATHS_PER_PASS = 2_000_000  # enough work per pass to keep both cores busy, short enough for a bar
MIN_PASSES = 4              # passes of a render at least: its variance is known
ADAPTIVE_MIN_PASSES = 8     # passes before a pixel may stop: its variance is known well enough
RELATIVE_FLOOR = 0.05       # pixels darker than this are judged against it, not their mean
# squares of pixels traced in turn (see tile_order): measured at 1M spheres, 640x480, 4 spp
# a pass, 8 interleaved runs, median / best: 64 -11 % / -4 % time against rows, 32 -6 % / 0,
# 128 -5 % / -2 %
TILE = 64


@dataclass
class RenderResult:
    """A finished (or interrupted) render.

    Attributes:
        rgb: float32 ``(H, W, 3)`` linear radiance; premultiplied by ``alpha`` where there is one.
        alpha: float32 ``(H, W)`` coverage in [0, 1] for a transparent background, else None.
        aovs: ``albedo`` ``(H, W, 3)``, ``normal`` ``(H, W, 3)`` (world space, in the
            data's own axes), ``depth`` ``(H, W)`` (distance along the camera ray, the
            data's units; orthographic: from the camera's plane; 0 where it misses);
            empty unless asked for.
        variance: float32 ``(H, W, 3)`` variance of each pixel's mean (the square of its
            standard error), estimated from the spread of the passes; None with one pass.
        samples: float32 ``(H, W)`` samples each pixel got (fewer than ``spp`` where
            adaptive sampling stopped it).
        spp: the most samples any pixel got (fewer than asked when stopped early).
        interrupted: the render stopped early on Ctrl-C.
        time_limited: the render stopped at its time limit.
        backend: ``"fast"`` or ``"reference"``, the one that rendered.
        seconds: wall-clock time of the build and the passes.
        exposure: stops applied when saved as PNG (the settings').
        view: the camera it was rendered from, as overlays see it
            (:class:`~holorender.renderer.camera.CameraView`), or None.
        overlay: what is drawn over the image (:class:`~holorender.renderer.overlays.Overlay`:
            a legend, a label...; over a PNG's pixels, an EXR's layer of its own), or None.
    """
    rgb: np.ndarray
    alpha: np.ndarray | None
    aovs: dict = field(default_factory=dict)
    variance: np.ndarray | None = None
    spp: int = 0
    interrupted: bool = False
    backend: str = "fast"
    seconds: float = 0.0
    exposure: float = 0.0
    samples: np.ndarray | None = None
    time_limited: bool = False
    view: CameraView | None = None
    overlay: Overlay | None = None

    def save(self, path):
        """Write the image atomically by the extension of ``path``: PNG (the exposure
        applied, the overlay drawn over it), or EXR with the AOV layers, when known the
        variance and sample-count layers (linear, 32-bit float), and the overlay's layer.
        Returns the path."""
        layers = dict(self.aovs)
        if str(path).lower().endswith(".exr"):
            if self.variance is not None:
                layers["variance"] = self.variance
            if self.samples is not None:
                layers["spp"] = self.samples
        return save_image(path, self.rgb, self.alpha, layers, self.exposure, self.overlay)

    def _repr_png_(self) -> bytes:
        """The image as a PNG file's bytes (sRGB, the exposure applied, as :meth:`save`
        writes it): a notebook shows a result inline."""
        buffer = io.BytesIO()
        display_image(self.rgb, self.alpha, self.exposure, self.overlay).save(buffer,
                                                                              format="PNG")
        return buffer.getvalue()


@dataclass(frozen=True)
class Pass:
    """One pass of a render: samples ``first .. first + count - 1`` of each of ``pixels``
    (uint32 ids, row by row; the reference path renders them all), the ``index``-th pass of
    the render seeded ``seed``. The fast path's ``splits``: float32 ``(len(pixels), 2)``,
    each pixel's factors at the first bounce (:mod:`.splitting`), None: none; ``learn``: a
    pilot pass, whose sums end with the statistics the factors are learned from."""
    index: int
    first: int
    count: int
    seed: int
    pixels: np.ndarray
    splits: np.ndarray | None = None
    learn: bool = False

    def of_pixels(self, part: np.ndarray) -> "Pass":
        """The pass for some of its pixels (their places in ``pixels``: a cluster's chunk)."""
        return dataclasses.replace(self, pixels=self.pixels[part], splits=None
                                   if self.splits is None else self.splits[part])


def pass_size(spp_left: int, pixels: int, spp: int, requested: int | None = None,
              passes: int = MIN_PASSES) -> int:
    """Samples per pixel in the next pass, of ``spp_left`` still to render in ``pixels``
    pixels (of ``spp`` in all): the requested size, or the largest power of two that keeps
    a pass near :data:`PATHS_PER_PASS` paths, short enough that ``spp`` takes ``passes``
    passes at least."""
    if requested is not None:
        return min(requested, spp_left)
    target = min(max(1, PATHS_PER_PASS // max(pixels, 1)), max(1, spp // passes))
    return min(1 << (target.bit_length() - 1), spp_left)


def tile_order(pixels: np.ndarray, width: int, tile: int) -> np.ndarray:
    """The order ``(P,)`` in which to trace ``pixels`` (uint32 ids, ascending: row by row,
    of an image ``width`` wide): square by square of ``tile`` pixels a side, row by row in
    each. A thread's share of the lanes then holds rays that meet the same spheres, so their
    part of the BVH stays in the caches; the sums of a pixel do not depend on the order."""
    y, x = np.divmod(pixels.astype(np.int64), width)
    square = (y // tile) * -(-width // tile) + x // tile
    # a stable sort by square alone keeps each square's pixels row by row; as 16-bit keys
    # NumPy sorts by radix, in linear time (0.18 -> 0.06 s for 1920x1080)
    return np.argsort(square.astype(np.uint16) if square.max(initial=0) < 1 << 16 else square,
                      kind="stable")


def pass_seed(seed: int, index: int) -> int:
    """A 32-bit seed for pass ``index`` of a render seeded ``seed``; no two (seed, pass)
    pairs of a realistic render share one, so renders with nearby seeds stay independent."""
    return (seed * 0x9E3779B1 + index * 0x85EBCA77 + 0x165667B1) & 0xFFFFFFFF


def render(spheres: SphereSet, settings, progress: bool | None = None, aovs: bool = False,
           announce=None, surface=None) -> RenderResult:
    """Path-trace ``spheres`` under ``settings`` (a
    :class:`~holorender.core.config.RenderSettings`).

    ``progress``: ``None`` shows a bar when stderr is a terminal, ``False`` stays quiet.
    ``aovs``: also return albedo, normal and depth layers. The fast path writes them as it
    renders; the reference path needs a separate pass of Mitsuba's ``aov`` integrator at
    one sample per pixel, whose cost grows with the number of spheres (measured: 0.6 s for
    64x48 pixels at 3,000 spheres), so above :data:`REFERENCE_AOV_LIMIT` spheres it skips
    them and says so.
    ``announce``: where one-line notices go (the LLVM fallback, skipped AOVs; default: stderr).
    ``surface``: render the object's own triangles in their place (see
    :func:`~holorender.renderer.scene.build_scene`).
    Ctrl-C stops after the current pass; the result then holds what was accumulated and
    ``interrupted`` is set. The same inputs and ``settings.seed`` give the same image.

    This is :class:`Renderer` built once and rendered once; build a :class:`Renderer` to
    render the same scene again (another seed, a moved camera) without building it anew.
    """
    start = time.perf_counter()
    result = Renderer(spheres, settings, announce, surface).render(progress=progress, aovs=aovs,
                                                                   announce=announce)
    result.seconds = time.perf_counter() - start
    return result


class Renderer:
    """A scene built once (:func:`~holorender.renderer.scene.build_scene`) and rendered in
    passes as often as asked: ``Renderer(spheres, settings).render(seed=...)``.

    Attributes: ``spheres``, ``settings``, ``backend`` (resolved), ``built`` (the
    :class:`~holorender.renderer.scene.BuiltScene`, which can be posed between renders: a
    turntable moves its camera or spheres; its ``stages``: what each step of the build
    took), ``build_seconds``.
    """

    @one_blas_thread
    def __init__(self, spheres: SphereSet, settings, announce=None, surface=None):
        start = time.perf_counter()
        stages = Stages()
        spheres.validate()
        stages.done("validate")
        self.spheres = spheres
        self.settings = settings
        self.backend = resolve_backend(settings.backend, announce)
        use_variant(self.backend)
        stages.done("variant")
        look = settings.look_preset
        material = look.material(settings.material)
        if self.backend == "reference" and material in GLOSSY_PRESETS and surface is None:
            colors = len(np.unique(spheres.colors, axis=0))
            if colors > GLOSSY_NOTICE_COLORS:
                (announce or to_stderr)(
                    f"holorender: the reference path precomputes a {material} material for "
                    f"each of the {colors:,} sphere colors (about {colors * GLOSSY_BUILD_S:.0f} "
                    "s); the fast path does not")
        pixels = settings.width * settings.height
        self.built = build_scene(spheres, settings, self.backend,
                                 pass_size(settings.spp, pixels, settings.spp, settings.pass_spp),
                                 surface)
        self.built.stages = {**stages, **self.built.stages}
        self.build_seconds = time.perf_counter() - start
        if (look.shadow_catcher and settings.background != "environment"
                and settings.ground is not False and self.backend == "reference"):
            (announce or to_stderr)(
                "holorender: no floor shadow: over a transparent or colored background the "
                "paper look's shadow needs the fast path's shadow catcher")
        # Mitsuba's stock path has no clamp, and a clamp of our own would make the reference
        # path no longer Mitsuba's: a clamp asked for (not the default, which every render
        # has) is said to be left out
        if self.backend == "reference" and settings.clamp not in (0, CLAMP_DEFAULT):
            (announce or to_stderr)(
                f"holorender: clamp {settings.clamp:g} left out: the reference path, "
                "Mitsuba's stock path integrator, is never clamped; the fast path clamps")

    @one_blas_thread
    def trace(self, work: Pass, aovs: bool = False) -> np.ndarray:
        """Render one pass: each pixel's sums of :meth:`channels` ``(P, C)`` -- the fast
        path's traced pixels, the reference path's every pixel. What a cluster worker
        computes for its share of a render; ``aovs``: the fast path writes its AOVs (they
        cost time when not asked for)."""
        use_variant(self.backend)  # another render in between may have selected the other one
        scene = self.built.scene
        if self.backend == "fast":
            order = tile_order(work.pixels, self.settings.width, TILE)
            traced = scene.integrator().trace(
                scene, work.pixels[order], work.first, work.count, self.pattern, work.seed,
                write_aovs=aovs, splits=None if work.splits is None else work.splits[order],
                learn=work.learn)
            sums = np.empty_like(traced)
            sums[order] = traced  # back in the pass's order of pixels
            return sums
        # every pixel, a pattern of its own per pass
        image = mi.render(scene, spp=work.count, seed=pass_seed(work.seed, work.index))
        return np.array(image, dtype=np.float64).reshape(len(work.pixels), -1) * work.count

    @property
    def pattern(self) -> int:
        """The samples of each pixel's pattern (see :mod:`.sampler`): ``spp`` rounded up to a
        power of two, or 1 (independent samples)."""
        if self.settings.sampler == "independent":
            return 1
        return 1 << max(0, int(self.settings.spp - 1).bit_length())

    @one_blas_thread
    def render(self, seed: int | None = None, progress: bool | None = None, aovs: bool = False,
               announce=None, interruptible: bool = True, on_pass=None,
               tracer=None) -> RenderResult:
        """Path-trace the built scene; ``seed`` defaults to ``settings.seed``.

        ``progress``, ``aovs``, ``announce``: as for :func:`render`. ``interruptible``:
        Ctrl-C stops after the current pass (False: no handler is installed, the caller
        deals with Ctrl-C). ``on_pass(spp)``: called after each pass instead of drawing a
        bar of its own (a caller's bar folds the samples in). ``tracer``: renders the passes
        in place of :meth:`trace` (a cluster's workers): ``tracer(work)`` returns the
        pass's sums, and ``tracer.ahead(works)``, if it has one, is first handed this pass
        and those that will follow whatever it gives (their pixels are known), to start
        them early.
        ``seconds`` of the result counts the passes only.
        """
        start = time.perf_counter()
        settings = self.settings
        seed = settings.seed if seed is None else seed
        tracer = tracer or functools.partial(self.trace, aovs=aovs)
        ahead = getattr(tracer, "ahead", None)
        channels = self.channels(aovs)
        pixels = settings.width * settings.height
        film = Accumulator(pixels, len(channels))
        active = np.arange(pixels, dtype=np.uint32)
        done = passes = 0
        splits = None  # each pixel's factors at the first bounce, once the pilot has run
        time_limited = False
        bar = PassProgress(settings.spp, settings.width, settings.height,
                           enabled=False if on_pass is not None else progress)
        stopping = (stop_after_pass(notice=None if progress is False else STOP_NOTICE)
                    if interruptible else contextlib.nullcontext(StopRequest()))
        with bar, stopping as stop:
            while len(active) and done < settings.spp and not (stop.requested and done > 0):
                count = self._pass_size(done, len(active))
                learn = passes == 0 and self._learns()
                if learn:
                    count = min(count, splitting.pilot_size(settings.spp))
                work = Pass(passes, done, count, seed, active,
                            None if splits is None else splits[active], learn)
                if ahead is not None:
                    ahead(itertools.chain([work], self._passes_after(work)))
                sums = tracer(work)
                if work.learn:
                    statistics = sums[:, len(channels):]
                    sums = sums[:, :len(channels)]
                    splits = splitting.learn(sums[:, :3], statistics, work.count,
                                             settings.width, settings.height)
                film.add(active, sums, work.count, self.finish(sums / work.count, channels)[0])
                done += work.count
                passes += 1
                active = self._unconverged(film, active, done, passes)
                bar.update(work.count, len(work.pixels),
                           1 - len(active) / pixels if settings.noise_threshold else None)
                if on_pass is not None:
                    on_pass(work.count)
                if settings.time_limit is not None and \
                        time.perf_counter() - start >= settings.time_limit and done < settings.spp:
                    time_limited = bool(len(active))
                    break

        shape = (settings.height, settings.width)
        mean = film.mean().reshape(*shape, -1)
        rgb, alpha = self.finish(mean, channels)
        variance = film.variance()
        layers = self._aov_layers(mean, channels, seed, announce) if aovs else {}
        return RenderResult(
            np.ascontiguousarray(rgb, dtype=np.float32),
            None if alpha is None else alpha.astype(np.float32), layers,
            None if variance is None else variance[:, :3].reshape(*shape, 3).astype(np.float32),
            done, stop.requested and done < settings.spp, self.backend,
            time.perf_counter() - start, settings.exposure,
            film.samples.reshape(shape).astype(np.float32), time_limited,
            self.built.camera_view())

    def _pass_size(self, done: int, pixels: int) -> int:
        """Samples per pixel of the pass after ``done``, in ``pixels`` pixels."""
        settings = self.settings
        if settings.noise_threshold is not None and done < settings.min_spp:
            # the samples before a pixel may stop, in enough passes to judge it
            return pass_size(min(settings.min_spp, settings.spp) - done, pixels,
                             settings.min_spp, settings.pass_spp, ADAPTIVE_MIN_PASSES)
        return pass_size(settings.spp - done, pixels, settings.spp, settings.pass_spp)

    def _learns(self) -> bool:
        """Whether the first pass is a pilot that learns the factors of the passes after it
        (:mod:`.splitting`): on the fast path, where passes follow it."""
        return (self.backend == "fast" and self.settings.splitting == "learned"
                and splitting.pilot_size(self.settings.spp) < self.settings.spp)

    def _passes_after(self, work: Pass):
        """The passes that follow ``work`` whatever it and they give: while adaptive
        sampling cannot stop a pixel (see :meth:`_unconverged`), each one's pixels (and
        factors) are ``work``'s; after a pilot, none (their factors come from its sums). A
        generator; the time limit and Ctrl-C may still end the render first."""
        settings = self.settings
        done, index = work.first + work.count, work.index + 1
        while done < settings.spp and not self._may_stop(done, index) and not work.learn:
            count = self._pass_size(done, len(work.pixels))
            yield Pass(index, done, count, work.seed, work.pixels, work.splits)
            done, index = done + count, index + 1

    def _may_stop(self, done: int, passes: int) -> bool:
        """Whether adaptive sampling may stop pixels after ``passes`` passes of ``done``
        samples."""
        settings = self.settings
        return (settings.noise_threshold is not None and done >= settings.min_spp
                and passes >= ADAPTIVE_MIN_PASSES)

    def _unconverged(self, film: Accumulator, active, done: int, passes: int):
        """The pixels still rendering after a pass: those above the noise threshold once
        adaptive sampling may stop pixels (the reference path renders all or none)."""
        if not self._may_stop(done, passes):
            return active
        threshold = self.settings.noise_threshold
        error = film.relative_error(np.arange(len(film.samples)), RELATIVE_FLOOR)
        if error is None:
            return active
        from scipy.ndimage import maximum_filter  # a third of a second to import: only here

        # a pixel stops once it and its neighbours are below the threshold: each one's error
        # is an estimate from a few passes, and the largest of nine is a safe one
        error = maximum_filter(error.reshape(self.settings.height, self.settings.width), 3)
        above = error.ravel()[active] >= threshold
        if self.backend == "fast":
            return active[above]
        return active if above.any() else active[:0]

    def channels(self, aovs: bool = False) -> list[str]:
        """What :meth:`trace` sums, in order: the fast path's R G B A and AOVs (those of
        ``aovs`` too, if asked for), or the reference path's R G B (A for a transparent
        background)."""
        if self.backend == "fast":
            return self.built.scene.integrator().channels(aovs)
        return list("RGBA" if self.built.has_alpha else "RGB")

    def finish(self, image: np.ndarray, channels: list[str]):
        """``(rgb, alpha)`` of film channels ``(..., C)``: the catcher's shadow joined to
        the alpha, the background composited (alpha None then)."""
        built = self.built
        channel = {name: i for i, name in enumerate(channels)}
        rgb = image[..., 0:3]
        alpha = image[..., channel["A"]] if built.has_alpha else None
        if built.shadow_catcher:  # the floor's shadow joins the alpha, as black
            alpha = np.clip(alpha + catcher_alpha(image[..., channel[aovs.CATCHER_COVER]],
                                                  image[..., channel[aovs.CATCHER_LIT]]), 0, 1)
        if isinstance(built.background, tuple):
            return composite_background(rgb, alpha, built.background), None
        return rgb, alpha

    def _aov_layers(self, mean: np.ndarray, channels: list[str], seed: int, announce) -> dict:
        """The AOV layers in the data's units and axes: the fast path's from the film, the
        reference path's from a pass of Mitsuba's ``aov`` integrator (skipped, and said,
        above :data:`REFERENCE_AOV_LIMIT` spheres)."""
        built = self.built
        if self.backend == "fast":
            layers = aovs.split(mean, channels)
        elif len(self.spheres) > REFERENCE_AOV_LIMIT:
            (announce or to_stderr)(
                f"holorender: no AOV layers: the reference path's aov pass costs time per sphere "
                f"and {len(self.spheres):,} is over {REFERENCE_AOV_LIMIT:,}; the fast path "
                "writes them")
            return {}
        else:
            integrator = mi.load_dict(aovs.REFERENCE_AOV_INTEGRATOR)
            image = np.array(mi.render(built.scene, spp=1, seed=seed, integrator=integrator))
            layers = aovs.split(image, integrator.aov_names())
        layers["depth"] *= built.unit  # back into the data's units and axes
        layers["normal"] = from_y_up(layers["normal"], self.settings.up)
        return layers


def catcher_alpha(cover, lit, white: float = 1.0):
    """Opacity of the shadow catcher in each pixel, from the pixel means of the catcher AOVs
    (arrays of one shape): the floor's share of the pixel times how far the light that
    reaches it falls short of ``white`` -- a white floor's shadow as an image shows it, its
    floor lit beyond white clipping to white wherever no shadow darkens it below."""
    cover, lit = np.asarray(cover), np.asarray(lit)
    radiance = lit / np.where(cover > 0, cover, 1)  # the mean over the samples on the floor
    return cover * np.clip(1 - radiance / white, 0, 1)
