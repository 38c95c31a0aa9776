"""Render a SphereSet: choose the backend, build the scene once, path-trace it in passes.

:func:`render` is the entry point; :class:`Renderer` keeps the built scene to render it again
(another seed, a moved camera or spheres: turntables). Each pass is one ``mi.render`` call of
:func:`pass_size` samples per pixel with its own seed (:func:`pass_seed`); the passes' means
are accumulated, and their spread gives each pixel's variance (:func:`mean_variance`).
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field

import mitsuba as mi
import numpy as np

from ..errors import to_stderr
from ..progress import STOP_NOTICE, PassProgress, StopRequest, stop_after_pass
from ..spheres import SphereSet
from . import aovs
from .film import composite_background, save_image
from .scene import Z_UP_TO_Y_UP, build_scene
from .variant import resolve_backend, use_variant

REFERENCE_AOV_LIMIT = 10_000
# Mitsuba's roughplastic tabulates its coat when it is made (~6.5 ms on this project's
# machine), once per distinct color: the reference path's one material per sphere pays it
GLOSSY_PRESETS = ("plastic", "paper")
GLOSSY_BUILD_S = 0.0065
GLOSSY_NOTICE_COLORS = 1_000
PATHS_PER_PASS = 2_000_000  # enough work per pass to keep both cores busy, short enough for a bar


@dataclass
class RenderResult:
    """A finished (or interrupted) render.

    Attributes:
        rgb: float32 ``(H, W, 3)`` linear radiance; premultiplied by ``alpha`` where there is one.
        alpha: float32 ``(H, W)`` coverage in [0, 1] for a transparent background, else None.
        aovs: ``albedo`` ``(H, W, 3)``, ``normal`` ``(H, W, 3)`` (world space, in the
            data's own axes), ``depth`` ``(H, W)`` (distance along the camera ray, the
            data's units; 0 where it misses); empty unless asked for.
        variance: float32 ``(H, W, 3)`` variance of each pixel's mean (the square of its
            standard error), estimated from the spread of the passes; None with one pass.
        spp: samples per pixel rendered (fewer than asked when interrupted).
        interrupted: the render stopped early on Ctrl-C.
        backend: ``"fast"`` or ``"reference"``, the one that rendered.
        seconds: wall-clock time of the build and the passes.
        exposure: stops applied when saved as PNG (the settings').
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

    def save(self, path):
        """Write the image atomically by the extension of ``path``: PNG (the exposure
        applied), or EXR with the AOV layers and, when known, the variance layer (linear,
        32-bit float). Returns the path."""
        layers = dict(self.aovs)
        if str(path).lower().endswith(".exr") and self.variance is not None:
            layers["variance"] = self.variance
        return save_image(path, self.rgb, self.alpha, layers, self.exposure)


def pass_size(spp: int, pixels: int, requested: int | None = None) -> int:
    """Samples per pixel in one pass: the requested size, or the largest divisor of ``spp``
    that keeps a pass near :data:`PATHS_PER_PASS` (equal passes reuse one compiled kernel)."""
    if requested is not None:
        return min(requested, spp)
    target = max(1, PATHS_PER_PASS // max(pixels, 1))
    return max(d for d in range(1, min(spp, target) + 1) if spp % d == 0)


def pass_seed(seed: int, index: int) -> int:
    """A 32-bit seed for pass ``index`` of a render seeded ``seed``; no two (seed, pass)
    pairs of a realistic render share one, so renders with nearby seeds stay independent."""
    return (seed * 0x9E3779B1 + index * 0x85EBCA77 + 0x165667B1) & 0xFFFFFFFF


def render(spheres: SphereSet, settings, progress: bool | None = None, aovs: bool = False,
           announce=None) -> RenderResult:
    """Path-trace ``spheres`` under ``settings`` (a :class:`~holorender.config.RenderSettings`).

    ``progress``: ``None`` shows a bar when stderr is a terminal, ``False`` stays quiet.
    ``aovs``: also return albedo, normal and depth layers. The fast path writes them as it
    renders; the reference path needs a separate pass of Mitsuba's ``aov`` integrator at
    one sample per pixel, whose cost grows with the number of spheres (measured: 0.6 s for
    64x48 pixels at 3,000 spheres), so above :data:`REFERENCE_AOV_LIMIT` spheres it skips
    them and says so.
    ``announce``: where one-line notices go (the LLVM fallback, skipped AOVs; default: stderr).
    Ctrl-C stops after the current pass; the result then holds what was accumulated and
    ``interrupted`` is set. The same inputs and ``settings.seed`` give the same image.

    This is :class:`Renderer` built once and rendered once; build a :class:`Renderer` to
    render the same scene again (another seed, a moved camera) without building it anew.
    """
    start = time.perf_counter()
    result = Renderer(spheres, settings, announce).render(progress=progress, aovs=aovs,
                                                          announce=announce)
    result.seconds = time.perf_counter() - start
    return result


class Renderer:
    """A scene built once (:func:`~holorender.renderer.scene.build_scene`) and rendered in
    passes as often as asked: ``Renderer(spheres, settings).render(seed=...)``.

    Attributes: ``spheres``, ``settings``, ``backend`` (resolved), ``per_pass`` (samples per
    pixel in one pass), ``built`` (the :class:`~holorender.renderer.scene.BuiltScene`, which
    can be posed between renders: a turntable moves its camera or spheres), ``build_seconds``.
    """

    def __init__(self, spheres: SphereSet, settings, announce=None):
        start = time.perf_counter()
        spheres.validate()
        self.spheres = spheres
        self.settings = settings
        self.backend = resolve_backend(settings.backend, announce)
        use_variant(self.backend)
        look = settings.look_preset
        material = look.material(settings.material)
        if self.backend == "reference" and material in GLOSSY_PRESETS:
            colors = len(np.unique(spheres.colors, axis=0))
            if colors > GLOSSY_NOTICE_COLORS:
                (announce or to_stderr)(
                    f"holorender: the reference path precomputes a {material} material for "
                    f"each of the {colors:,} sphere colors (about {colors * GLOSSY_BUILD_S:.0f} "
                    "s); the fast path does not")
        self.per_pass = pass_size(settings.spp, settings.width * settings.height,
                                  settings.pass_spp)
        self.built = build_scene(spheres, settings, self.backend, self.per_pass)
        self.build_seconds = time.perf_counter() - start
        if (look.shadow_catcher and settings.background != "environment"
                and settings.ground is not False and not self.built.shadow_catcher):
            (announce or to_stderr)(
                "holorender: no floor shadow: over a transparent or colored background the "
                "paper look's shadow needs the fast path's shadow catcher")

    def render(self, seed: int | None = None, progress: bool | None = None, aovs: bool = False,
               announce=None, interruptible: bool = True, on_pass=None) -> RenderResult:
        """Path-trace the built scene; ``seed`` defaults to ``settings.seed``.

        ``progress``, ``aovs``, ``announce``: as for :func:`render`. ``interruptible``:
        Ctrl-C stops after the current pass (False: no handler is installed, the caller
        deals with Ctrl-C). ``on_pass(spp)``: called after each pass instead of drawing a
        bar of its own (a caller's bar folds the samples in). ``seconds`` of the result
        counts the passes only.
        """
        start = time.perf_counter()
        settings, built = self.settings, self.built
        seed = settings.seed if seed is None else seed
        use_variant(self.backend)  # another render in between may have selected the other one
        total = final_sum = final_squares = 0.0
        done = passes = 0
        bar = PassProgress(settings.spp, settings.width, settings.height,
                           enabled=False if on_pass is not None else progress)
        stopping = (stop_after_pass(notice=None if progress is False else STOP_NOTICE)
                    if interruptible else contextlib.nullcontext(StopRequest()))
        with bar, stopping as stop:
            while done < settings.spp and not (stop.requested and done > 0):
                n = min(self.per_pass, settings.spp - done)
                image = np.array(mi.render(built.scene, spp=n, seed=pass_seed(seed, passes)),
                                 dtype=np.float64)
                total = total + image * n
                # the spread of what each pass would show, the catcher's shadow included
                final = self._finish(image)[0]
                final_sum = final_sum + final * n
                final_squares = final_squares + np.square(final) * n
                done += n
                passes += 1
                bar.update(n)
                if on_pass is not None:
                    on_pass(n)

        mean = total / done
        rgb, alpha = self._finish(mean)
        variance = mean_variance(final_sum, final_squares, done, passes)
        layers = self._aov_layers(mean, seed, announce) if aovs else {}
        return RenderResult(np.ascontiguousarray(rgb, dtype=np.float32),
                            None if alpha is None else alpha.astype(np.float32), layers,
                            variance, done, done < settings.spp, self.backend,
                            time.perf_counter() - start, settings.exposure)

    def _finish(self, image: np.ndarray):
        """``(rgb, alpha)`` of a film image ``(H, W, C)``: the catcher's shadow joined to
        the alpha, the background composited (alpha None then)."""
        built = self.built
        channel = {name: i for i, name in enumerate(built.channels)}
        rgb = image[..., 0:3]
        alpha = image[..., channel["A"]] if built.has_alpha else None
        if built.shadow_catcher:  # the floor's shadow joins the alpha, as black
            alpha = np.clip(alpha + catcher_alpha(image[..., channel[aovs.CATCHER_COVER]],
                                                  image[..., channel[aovs.CATCHER_LIT]]), 0, 1)
        if isinstance(built.background, tuple):
            return composite_background(rgb, alpha, built.background), None
        return rgb, alpha

    def _aov_layers(self, mean: np.ndarray, seed: int, announce) -> dict:
        """The AOV layers in the data's units and axes: the fast path's from the film, the
        reference path's from a pass of Mitsuba's ``aov`` integrator (skipped, and said,
        above :data:`REFERENCE_AOV_LIMIT` spheres)."""
        built = self.built
        if self.backend == "fast":
            layers = aovs.split(mean, built.channels)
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
        if self.settings.up == "z":
            layers["normal"] = layers["normal"] @ Z_UP_TO_Y_UP
        return layers


def catcher_alpha(cover, lit, white: float = 1.0):
    """Opacity of the shadow catcher in each pixel, from the pixel means of the catcher AOVs
    (arrays of one shape): the floor's share of the pixel times how far the light that
    reaches it falls short of ``white`` -- a white floor's shadow as an image shows it, its
    floor lit beyond white clipping to white wherever no shadow darkens it below."""
    cover, lit = np.asarray(cover), np.asarray(lit)
    radiance = lit / np.where(cover > 0, cover, 1)  # the mean over the samples on the floor
    return cover * np.clip(1 - radiance / white, 0, 1)


def mean_variance(weighted_sum, weighted_squares, samples: int, passes: int):
    """Variance of each pixel's mean from ``passes`` pass means weighted by their samples:
    the weighted spread of the passes around the mean, over ``passes - 1``, divided by
    the passes. None for one pass, where there is no spread to see."""
    if passes < 2:
        return None
    mean = weighted_sum / samples
    spread = np.maximum(weighted_squares / samples - np.square(mean), 0)
    return (spread / (passes - 1)).astype(np.float32)
