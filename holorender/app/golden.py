"""Golden-image regression checks: render each catalogue scene small and compare it with
its committed reference render, ``golden/<scene stem>.exr``.

A scene is a TOML scene file (``scenes/*.toml``). Its optional ``[golden]`` table sets the
golden render and the thresholds, overriding the scene's own values::

    [golden]
    width = 160        # golden render size (default 160 x 120)
    height = 120
    spp = 32           # samples per pixel (default 32)
    seed = 0           # (default 0)
    pass_spp = 4       # samples per pass (default spp // 8, so >= 4 passes: the variance layer)
    flip = 0.03        # most mean FLIP error that passes (default: THRESHOLDS)
    mean_rel = 0.01    # most relative error of the image mean, per channel (fraction)
    beyond = 0.01      # most fraction of pixels differing by more than k standard errors
    k = 4              # the k of ``beyond``
    overlay = 0.01     # most share of the overlays' drawn pixels that differ

A golden EXR holds linear ``R G B`` (+ ``A`` for a transparent background), the
``variance.R/G/B`` layer: the variance of each pixel's mean, from the spread of the passes,
and, for a scene with overlays (``[overlays]``: a legend, a label...), their
``overlay.R/G/B/A`` layer.

The comparison (:func:`compare`) has three figures, and two more for alpha:

* **flip**: the mean of NVIDIA's FLIP error (``flip_evaluator``, LDR mode) between the two
  images tonemapped to sRGB (``to_srgb8``), in [0, 1]: what a person would see;
* **mean rel**: ``|mean(new_c) - mean(golden_c)| / mean(golden_c)``, the largest over the
  three channels: a global brightness or color shift (a darker light, a changed color);
* **beyond kσ**: the fraction of pixels where, in some channel, ``|new - golden|`` exceeds
  ``k`` standard errors ``sqrt(var_golden + var_new + floor²)``; the noise-aware figure that
  catches small local changes (a dropped sphere, a changed highlight) while tolerating
  the Monte Carlo noise of another seed.
* **alpha mean rel**, **alpha beyond kσ**: where the golden has alpha (a transparent
  background), the same two figures for the coverage, under the ``mean_rel`` and ``beyond``
  thresholds -- premultiplied rgb hides a change of coverage where the pixels are black
  (the paper look's shadow is alpha alone). Alpha has no variance layer, so its standard
  error is the most a mean of ``n`` samples in [0, 1] can have, ``sqrt(a (1 - a) / n)``,
  with the same floor.

* **overlay**: where the golden or the new render has an overlay layer, the share of the
  pixels either draws (alpha above 0.5) where they differ -- alpha by more than 0.5, or, where
  both draw, the sRGB color by more than a tenth: a changed digit of a label, a moved tile,
  a recolored swatch, another ink. Not the noise-aware figures: overlays are drawn, not sampled, and the
  same inputs give the same pixels; the slack is for anti-aliased edges another FreeType or
  matplotlib may place a little apart. The overlay is compared apart from the image, whose
  figures are of the render alone (the EXR's beauty image is as rendered). A golden
  without an overlay layer against a render with one (or the other way) fails, saying so.

A scene fails when any figure is over its threshold.
"""

from __future__ import annotations

import html
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from ..core.atomic import atomic_write
from ..core.config import RenderSettings
from ..errors import InputError
from ..core.colors import linear_to_srgb
from ..renderer.film import read_exr, save_image, to_srgb8
from ..renderer.overlays import Overlay, overlaid
from ..renderer.passes import RenderResult, render
from .scene import Scene, load_scene

# The golden render when the scene's [golden] table does not say
GOLDEN_DEFAULTS = {"width": 160, "height": 120, "spp": 32, "seed": 0}
PASSES = 8  # default passes of a golden render: pass_spp = spp // PASSES (at least 4 passes)
GOLDEN_KEYS = ("width", "height", "spp", "seed", "pass_spp", "same_as")

# Default thresholds, set from a measurement of run-to-run noise (holorender at 7dac61d,
# 2-core x86-64 CPU, Mitsuba llvm_ad_rgb; the 17 scenes/*.toml at their [golden] settings,
# 128x96 or 160x120, 16 or 32 spp, 8 passes):
#
# * the same seed twice, and the same seed with Dr.Jit's thread count 1 and 2: bitwise
#   identical rgb and variance on every scene (flip 0, mean rel 0, beyond 0);
# * the golden's seed against 8 other seeds (threads 2 and 1 alternating), worst per scene:
#     flip       0.007 (palm-holodeck) .. 0.058 (materials-metal); 0.085 atoms (glass)
#     mean rel   0.04 % .. 0.41 %; 0.71 % atoms (glass)
#     beyond 4σ  pixels 0.02 % .. 0.49 % (backend-fast, sunsky); 2x2, 4x4 and 8x8 blocks at
#                most one block (0.13 %, 0.17 %, 0.33 %), which is let off
#   the test scene (20 matte spheres, 96x72, 32 spp) against 30 other seeds: flip <= 0.030,
#   mean rel <= 0.19 %, beyond <= 0.25 %.
# Defaults: about twice the worst other-seed figure. FLIP at these sample counts mostly
# measures the noise, so it only guards against gross changes; the noise-aware beyond-kσ
# figure catches the small ones. On the catalogue, with these defaults, the camera turned
# 3 degrees fails every scene but fig6-triangles (flat, face-on); plastic for matte (or
# back) fails every scene whose look has materials; 10 % darker sphere colors fail every
# scene; dropping the topmost sphere fails 9 of the 17 (the atoms, the materials, fig4,
# fig7, both backends), not where one sphere is hidden or sub-pixel (palm, the meshes,
# fig6, tetrahedra). The test scene's four changes fail by 4.6x or more.
THRESHOLDS = {"flip": 0.15, "mean_rel": 0.015, "beyond": 0.01, "k": 4.0, "overlay": 0.01}
# The overlay's limit, measured on lj-film's golden (240x180: a label, a key of two types,
# a tripod): drawn again, 0 % of its drawn pixels differ; with "step 75" for "step 50",
# 5.2 %; type 2's swatch recolored (1, 0.21, 0) -> (0.9, 0.5, 0.1), 2.2 %; recolored
# (1, 0.25, 0.01), 0 % (under the color's tenth); the tripod 10 % larger, 47 %.
THRESHOLD_KEYS = tuple(THRESHOLDS)
# alpha's figures are held to the rgb ones' thresholds. Against 8 other seeds the three
# transparent scenes reached alpha mean rel 0.78 % (paper-transparent: its shadow is alpha,
# made from pixel means, not a mean of coverage samples) and alpha beyond 4σ 0.02 %.
ALPHA_LIMITS = {"alpha_mean_rel": "mean_rel", "alpha_beyond": "beyond"}

# absolute and relative floor of the standard error, so that noiseless pixels (a solid
# background, a holodeck sphere's inside) tolerate float rounding across machines
SIGMA_FLOOR_ABS = 1e-4
SIGMA_FLOOR_REL = 2e-3
BLOCK_SCALES = (1, 2, 4, 8)  # block sizes of the beyond-k-sigma figure, pixels


# --------------------------------------------------------------------------- scenes
def scene_name(scene_toml) -> str:
    """A scene's name: its file's stem (``scenes/palm.toml`` -> ``palm``)."""
    return Path(scene_toml).stem


def find_scenes(names=(), scenes_dir="scenes") -> list[Path]:
    """The scene files: every ``scenes_dir/*.toml`` (sorted) when ``names`` is empty, else
    each name (``palm``) or path (``x/palm.toml``) in order. Unknown names raise
    :class:`InputError` listing the known ones."""
    scenes_dir = Path(scenes_dir)
    known = sorted(scenes_dir.glob("*.toml")) if scenes_dir.is_dir() else []
    if not names:
        if not known:
            raise InputError(f"{scenes_dir}: no scene files (*.toml)")
        return known
    out = []
    for name in names:
        path = Path(name)
        if path.suffix.lower() == ".toml" or os.sep in name or "/" in name:
            if not path.is_file():
                raise InputError(f"{name}: no such scene file")
        else:
            path = scenes_dir / f"{name}.toml"
            if not path.is_file():
                raise InputError(f"unknown scene {name!r} (known in {scenes_dir}: "
                                 + (", ".join(p.stem for p in known) or "none") + ")")
        if path not in out:
            out.append(path)
    return out


@dataclass
class GoldenScene:
    """A scene read for golden use (see :func:`golden_config`): the
    :class:`~holorender.app.scene.Scene` at its golden settings, the thresholds, and the
    scene whose golden it is checked against (``same_as``)."""
    path: Path
    scene: Scene
    thresholds: dict
    same_as: str | None

    @property
    def name(self) -> str:
        return scene_name(self.path)

    @property
    def settings(self) -> RenderSettings:
        return self.scene.settings

    def golden_path(self, golden_dir) -> Path:
        """``golden_dir/<name>.exr``, or the golden of the scene ``same_as`` names (to hold
        two scenes, such as one scene on both backends, to one image)."""
        return Path(golden_dir) / f"{self.same_as or self.name}.exr"


def golden_config(scene_toml) -> GoldenScene:
    """Read a scene for golden use.

    The ``[golden]`` table's ``width height spp seed pass_spp`` override the scene's values
    (defaults :data:`GOLDEN_DEFAULTS`, ``pass_spp = spp // PASSES``); its ``flip mean_rel
    beyond k`` override :data:`THRESHOLDS`; ``same_as`` names another scene's golden.
    Raises :class:`InputError` for bad values, naming the file and the key.
    """
    scene = load_scene(scene_toml)
    file = scene.file
    table = file.tables.get("golden", {}) if file is not None else {}
    unknown = sorted(set(table) - set(GOLDEN_KEYS) - set(THRESHOLD_KEYS))
    if unknown:
        raise InputError(f"{scene_toml}: unknown [golden] setting {unknown[0]!r} (known: "
                         f"{', '.join(GOLDEN_KEYS + THRESHOLD_KEYS)})")
    values = {**GOLDEN_DEFAULTS,
              **{k: table[k] for k in GOLDEN_KEYS if k in table and k != "same_as"}}
    values = RenderSettings.check(values, lambda key: file.name(key, "golden"))
    values.setdefault("pass_spp", max(1, values["spp"] // PASSES))
    thresholds = dict(THRESHOLDS)
    for key in THRESHOLD_KEYS:
        if key in table:
            value = table[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
                raise InputError(f"{file.name(key, 'golden')}: must be a number >= 0, "
                                 f"got {value!r}")
            thresholds[key] = float(value)
    same_as = table.get("same_as")
    if same_as is not None and not isinstance(same_as, str):
        raise InputError(f"{file.name('same_as', 'golden')}: must name a scene, got {same_as!r}")
    return GoldenScene(Path(scene_toml), scene.replace(**values), thresholds, same_as)


def golden_render(scene) -> RenderResult:
    """Render a scene (a .toml path or a :class:`GoldenScene`) at its golden settings,
    quietly.

    Returns the :class:`RenderResult`: ``rgb`` (H, W, 3) linear, ``alpha`` (H, W) or None,
    ``variance`` (H, W, 3) of each pixel's mean (None only if ``pass_spp`` leaves one pass),
    and the scene's ``overlay`` (or None).
    """
    scene = scene if isinstance(scene, GoldenScene) else golden_config(scene)
    quiet = lambda message: None  # noqa: E731
    spheres, _, info = scene.scene.loaded(quiet)
    overlays = scene.scene.overlays_of(info)
    return overlaid(render(spheres, scene.settings, progress=False, announce=quiet), overlays)


# --------------------------------------------------------------------------- comparing
@dataclass
class Comparison:
    """The figures of one new render against its golden, and the verdict.

    Attributes:
        flip: mean FLIP error in [0, 1] of the sRGB-tonemapped images.
        mean_rel: largest relative error of the image mean over the 3 channels (fraction).
        mean_rel_channels: float ``(3,)`` the per-channel relative errors.
        beyond: the largest of ``beyond_scales``; None when both variance layers are missing.
        beyond_scales: ``{s: fraction}`` of ``s`` x ``s`` pixel blocks differing by more
            than ``k`` standard errors in some channel, ``s`` in :data:`BLOCK_SCALES`.
        thresholds: the limits used (keys of :data:`THRESHOLDS`).
        alpha_mean_rel: relative error of the mean alpha; None when the golden has no alpha.
        alpha_beyond: the largest fraction of pixel blocks whose alpha differs by more than
            ``k`` standard errors (as ``beyond_scales``); None when the golden has no alpha.
        failed: names of the figures over their limits (``flip``, ``mean_rel``,
            ``beyond``, ``alpha_mean_rel``, ``alpha_beyond``, ``overlay``, or ``size`` when
            the images differ in shape); empty when it passes.
        error_map: float32 ``(H, W)`` FLIP error per pixel (None when the sizes differ).
    """
    flip: float
    mean_rel: float
    mean_rel_channels: np.ndarray
    beyond: float | None
    thresholds: dict
    failed: list = field(default_factory=list)
    error_map: np.ndarray | None = None
    note: str = ""
    beyond_scales: dict = field(default_factory=dict)
    alpha_mean_rel: float | None = None
    alpha_beyond: float | None = None
    overlay: float | None = None  # the overlays' figure; None: neither has an overlay layer
    overlay_note: str = ""        # why the overlays were not compared, where they were not

    @property
    def passed(self) -> bool:
        return not self.failed

    def figures(self) -> str:
        """``flip 0.012, mean rel 0.3 %, beyond 4σ 0.1 %`` (and ``alpha mean rel 0.1 %, alpha
        beyond 4σ 0.0 %`` where the golden has alpha), each over its limit marked ``> limit``."""
        if "size" in self.failed:
            return self.note
        t = self.thresholds
        k = f"{t['k']:g}σ"

        def over(name, text):
            limit = ALPHA_LIMITS.get(name, name)
            return text + (f" > {limit_text(limit, t[limit])}" if name in self.failed else "")

        parts = [over("flip", f"flip {self.flip:.3f}"),
                 over("mean_rel", f"mean rel {100 * self.mean_rel:.2f} %"),
                 over("beyond", f"beyond {k} {100 * self.beyond:.2f} %") if self.beyond is not None
                 else f"beyond {k} n/a (no variance layer)"]
        if self.alpha_mean_rel is not None:
            parts += [over("alpha_mean_rel", f"alpha mean rel {100 * self.alpha_mean_rel:.2f} %"),
                      over("alpha_beyond", f"alpha beyond {k} {100 * self.alpha_beyond:.2f} %")]
        if self.overlay_note:
            parts.append(f"overlay not compared: {self.overlay_note}")
        elif self.overlay is not None:
            parts.append(over("overlay", f"overlay {100 * self.overlay:.2f} %"))
        return ", ".join(parts)

    def verdict(self, name: str) -> str:
        """One line: ``PASS palm: flip 0.012, ...`` or ``FAIL palm: flip 0.080 > 0.050, ...``."""
        return f"{'PASS' if self.passed else 'FAIL'} {name}: {self.figures()}"


def limit_text(name: str, value: float) -> str:
    return f"{value:.3f}" if name == "flip" else f"{100 * value:g} %"


def compare(new_rgb, golden_rgb, golden_variance=None, new_variance=None,
            thresholds: dict | None = None, new_alpha=None, golden_alpha=None,
            samples=1, new_overlay=None, golden_overlay=None) -> Comparison:
    """Compare a new render with its golden.

    ``new_rgb``, ``golden_rgb``: (H, W, 3) linear RGB; ``golden_variance``, ``new_variance``:
    (H, W, 3) variance of each pixel's mean, or None (a missing one counts as 0; both
    missing: no ``beyond`` figure). ``thresholds``: any of :data:`THRESHOLDS`' keys, the
    rest default. ``new_alpha``, ``golden_alpha``: (H, W) coverage in [0, 1] or None (no
    alpha figures without the golden's; a new render without alpha is opaque, 1);
    ``samples``: the samples of each pixel's mean, a number or (H, W), for alpha's standard
    error (1 when not given: the widest). ``new_overlay``, ``golden_overlay``: (H, W, 4)
    overlay layers (:meth:`~holorender.renderer.overlays.Overlay.layer`) or None. See the
    module docstring for the figures.
    """
    import flip_evaluator  # slow to import; only the check needs it

    limits = dict(THRESHOLDS)
    limits.update(thresholds or {})
    new = np.asarray(new_rgb, dtype=np.float64)
    gold = np.asarray(golden_rgb, dtype=np.float64)
    if new.shape != gold.shape:
        return Comparison(1.0, 1.0, np.ones(3), 1.0, limits, ["size"],
                          note=f"size {new.shape[1]}x{new.shape[0]} differs from the golden's "
                               f"{gold.shape[1]}x{gold.shape[0]}")
    # perceptual: FLIP on what a viewer sees, the sRGB images in [0, 1]
    error_map, flip, _ = flip_evaluator.evaluate(
        (to_srgb8(gold) / 255).astype(np.float32), (to_srgb8(new) / 255).astype(np.float32),
        "LDR", applyMagma=False)
    error_map = np.asarray(error_map, dtype=np.float32).reshape(gold.shape[:2])
    # global: the image mean per channel
    gold_mean, new_mean = gold.reshape(-1, 3).mean(0), new.reshape(-1, 3).mean(0)
    rel = np.abs(new_mean - gold_mean) / np.maximum(np.abs(gold_mean), 1e-6)
    rel = np.where((gold_mean == 0) & (new_mean == 0), 0.0, rel)
    # noise-aware: the pixels (and blocks of pixels) beyond k standard errors
    beyond, beyond_scales = None, {}
    if golden_variance is not None or new_variance is not None:
        var = np.zeros_like(gold)
        for v in (golden_variance, new_variance):
            if v is not None:
                var = var + np.maximum(np.asarray(v, dtype=np.float64), 0)
        beyond_scales = beyond_fractions(new, gold, var, limits["k"])
        beyond = max(beyond_scales.values())
    figures = {"flip": float(flip), "mean_rel": float(rel.max()), "beyond": beyond,
               "alpha_mean_rel": None, "alpha_beyond": None}
    if golden_alpha is not None:
        gold_a = np.asarray(golden_alpha, dtype=np.float64)
        new_a = np.ones_like(gold_a) if new_alpha is None else np.asarray(new_alpha, np.float64)
        gold_am, new_am = gold_a.mean(), new_a.mean()
        figures["alpha_mean_rel"] = (0.0 if gold_am == new_am == 0 else
                                     float(abs(new_am - gold_am) / max(gold_am, 1e-6)))
        # the variance of a mean of samples in [0, 1] is at most a (1 - a) / n
        var_a = sum(np.clip(a, 0, 1) * (1 - np.clip(a, 0, 1)) for a in (gold_a, new_a))
        var_a = var_a / np.maximum(np.asarray(samples, dtype=np.float64), 1)
        figures["alpha_beyond"] = max(beyond_fractions(
            new_a[..., None], gold_a[..., None], var_a[..., None], limits["k"]).values())
    figures["overlay"], note = None, ""
    if golden_overlay is None and new_overlay is not None:
        figures["overlay"], note = 1.0, "the golden has no overlay layer; update it"
    elif golden_overlay is not None and new_overlay is None:
        figures["overlay"], note = 1.0, "the golden has an overlay layer, the render draws none"
    elif golden_overlay is not None:
        figures["overlay"] = overlay_difference(new_overlay, golden_overlay)
    failed = [name for name in ("flip", "mean_rel", "beyond", "alpha_mean_rel", "alpha_beyond",
                                "overlay")
              if figures[name] is not None
              and not figures[name] <= limits[ALPHA_LIMITS.get(name, name)]]
    return Comparison(figures["flip"], figures["mean_rel"], rel, beyond, limits, failed,
                      error_map, beyond_scales=beyond_scales,
                      alpha_mean_rel=figures["alpha_mean_rel"],
                      alpha_beyond=figures["alpha_beyond"], overlay=figures["overlay"],
                      overlay_note=note)


def overlay_difference(new, gold) -> float:
    """The share of the pixels either overlay layer ``(H, W, 4)`` draws (alpha above 0.5)
    where they differ: alpha by more than 0.5, or, where both draw, the straight sRGB color
    by more than a tenth in some channel (see the module docstring)."""
    new, gold = np.asarray(new, np.float64), np.asarray(gold, np.float64)
    if new.shape != gold.shape:
        return 1.0
    new_a, gold_a = new[..., 3], gold[..., 3]
    drawn = (new_a > 0.5) | (gold_a > 0.5)
    if not drawn.any():
        return 0.0

    def color(layer):
        a = layer[..., 3:]
        return linear_to_srgb(np.where(a > 0, layer[..., :3] / np.maximum(a, 1e-12), 0))

    both = (new_a > 0.5) & (gold_a > 0.5)
    differ = (np.abs(new_a - gold_a) > 0.5) | (
        both & (np.abs(color(new) - color(gold)).max(axis=-1) > 0.1))
    return float(np.count_nonzero(differ & drawn) / np.count_nonzero(drawn))


def beyond_fractions(new, gold, var, k: float, scales=BLOCK_SCALES) -> dict:
    """For each block size ``s`` in ``scales``: the fraction of ``s`` x ``s`` pixel blocks whose
    mean differs in some channel by more than ``k`` standard errors.

    ``new``, ``gold``: (H, W, C) linear; ``var``: (H, W, C) the sum of both images' variances
    of the pixel means. A block's standard error is ``sqrt(sum(var) / s**4 + floor**2)``, the
    floor :data:`SIGMA_FLOOR_ABS` + :data:`SIGMA_FLOOR_REL` times the larger block mean.
    Single pixels (s = 1) catch sharp local changes; larger blocks average the noise away
    and catch faint ones over an area (a slightly darker object). For ``s > 1`` the single
    worst block is not counted: the noise of a block mean has heavier tails than a normal
    distribution's (a rare bright path), and at a coarse scale one block is already about
    1 % of a small image. Partial blocks at the right and bottom edges are left out.
    Returns ``{s: fraction}``.
    """
    out = {}
    h, w = gold.shape[:2]
    for s in scales:
        bh, bw = h // s, w // s
        if bh == 0 or bw == 0:
            continue

        def blocks(a):
            return a[:bh * s, :bw * s].reshape(bh, s, bw, s, -1).mean(axis=(1, 3))

        n_mean, g_mean = blocks(new), blocks(gold)
        floor = SIGMA_FLOOR_ABS + SIGMA_FLOOR_REL * np.maximum(np.abs(g_mean), np.abs(n_mean))
        sigma = np.sqrt(blocks(var) / (s * s) + floor ** 2)
        count = int(np.count_nonzero(np.any(np.abs(n_mean - g_mean) > k * sigma, axis=-1)))
        if s > 1:  # blocks are few (108 of 8 x 8 in 96 x 72): one noisy block is let off
            count = max(0, count - 1)
        out[s] = count / (bh * bw)
    return out


# --------------------------------------------------------------------------- check / update
def check(scenes, golden_dir="golden", report_dir="golden-report", quiet=False, out=None) -> int:
    """Render each scene and compare it with its golden; print one verdict line per scene
    (only the failures when ``quiet``) to ``out`` (default stdout).

    On any failure writes ``report_dir``: per failed scene the new image (``NAME-new.png``,
    ``NAME-new.exr``), the golden (``NAME-golden.png``) and the FLIP heat-map
    (``NAME-flip.png``), and ``index.html`` showing them side by side with the figures.
    A missing golden fails with the command that creates it. Returns 0 when every scene
    passes, 1 otherwise. Bad scene files raise :class:`InputError`.
    """
    out = out or sys.stdout
    golden_dir, report_dir = Path(golden_dir), Path(report_dir)
    started = time.perf_counter()
    failures = []  # (name, line, result, golden dict or None, comparison or None)
    for scene in scenes:
        config = golden_config(scene)  # bad TOML: an error before rendering
        name, thresholds = config.name, config.thresholds
        result = golden_render(config)
        path = config.golden_path(golden_dir)
        if not path.is_file():
            line = (f"FAIL {name}: no golden {path}; create it with: "
                    f"holorender golden update {name}")
            failures.append((name, line, result, None, None))
            print(line, file=out, flush=True)
            continue
        try:
            golden = read_exr(path)
        except InputError as exc:
            line = f"FAIL {name}: {exc}; recreate it with: holorender golden update {name}"
            failures.append((name, line, result, None, None))
            print(line, file=out, flush=True)
            continue
        comparison = compare(result.rgb, golden["rgb"], golden.get("variance"),
                             result.variance, thresholds, result.alpha, golden.get("alpha"),
                             result.samples, _layer(result), golden.get("overlay"))
        line = comparison.verdict(name)
        if not comparison.passed:
            failures.append((name, line, result, golden, comparison))
        if not quiet or not comparison.passed:
            print(line, file=out, flush=True)
    seconds = time.perf_counter() - started
    if failures:
        index = write_report(report_dir, failures)
        print(f"golden: {len(failures)} of {len(scenes)} scenes failed in {seconds:.1f} s; "
              f"report: {index}", file=out, flush=True)
        return 1
    if not quiet:
        print(f"golden: all {len(scenes)} scenes pass in {seconds:.1f} s", file=out, flush=True)
    return 0


def update(scenes, golden_dir="golden", quiet=False, out=None) -> int:
    """Render each scene and write its golden ``golden_dir/NAME.exr`` atomically (rgb, alpha,
    variance layer); print for each what changed: ``new``, ``changed`` with the figures
    against the old golden, or ``unchanged`` (bitwise the same; the file is left alone).
    Returns 0."""
    out = out or sys.stdout
    golden_dir = Path(golden_dir)
    golden_dir.mkdir(parents=True, exist_ok=True)
    for scene in scenes:
        config = golden_config(scene)
        name, settings, thresholds = config.name, config.settings, config.thresholds
        if config.same_as:
            print(f"shared {name}: checked against {config.same_as}'s golden, "
                  "which updating that scene writes", file=out, flush=True)
            continue
        result = golden_render(config)
        path = config.golden_path(golden_dir)
        size = f"{settings.width}x{settings.height}, {result.spp} spp"
        if path.is_file():
            try:
                old = read_exr(path)
            except InputError:
                old = None
            if old is not None and _same(result, old):
                print(f"unchanged {name}: {path}", file=out, flush=True)
                continue
            status = "changed" if old is not None else "replaced unreadable"
            if old is not None:
                comparison = compare(result.rgb, old["rgb"], old.get("variance"),
                                     result.variance, thresholds, result.alpha,
                                     old.get("alpha"), result.samples, _layer(result),
                                     old.get("overlay"))
                status += (f" {name}: {comparison.figures()}"
                           + ("" if comparison.passed else " (outside the thresholds)"))
            else:
                status += f" {name}"
        else:
            status = f"new {name}"
        write_golden(path, result)
        if not quiet or not status.startswith("new"):
            print(f"{status}; wrote {path} ({size})", file=out, flush=True)
    return 0


def write_golden(path, result: RenderResult) -> Path:
    """Write a golden EXR atomically: rgb (H, W, 3), alpha, the variance layer and the
    overlay's."""
    return result.save(path)


def _layer(result: RenderResult):
    """The result's overlay as an EXR's layer, or None."""
    return None if result.overlay is None else result.overlay.layer()


def _same(result: RenderResult, old: dict) -> bool:
    def eq(a, b):
        if a is None or b is None:
            return a is None and b is None
        return a.shape == b.shape and np.array_equal(a.astype(np.float32), b.astype(np.float32))

    return (eq(result.rgb, old["rgb"]) and eq(result.alpha, old.get("alpha"))
            and eq(result.variance, old.get("variance"))
            and eq(_layer(result), old.get("overlay")))


# --------------------------------------------------------------------------- the report
# magma-like ramp: (position, R, G, B) in 0..255, black through purple and orange to pale yellow
HEAT_RAMP = np.array([
    [0.000, 0, 0, 4], [0.125, 28, 16, 68], [0.250, 79, 18, 123], [0.375, 129, 37, 129],
    [0.500, 181, 54, 122], [0.625, 229, 80, 100], [0.750, 251, 135, 97],
    [0.875, 254, 194, 135], [1.000, 252, 253, 191]], dtype=np.float64)


def heat_map(error) -> np.ndarray:
    """An error map (H, W) in [0, 1] as a uint8 (H, W, 3) magma-like color image."""
    e = np.clip(np.nan_to_num(np.asarray(error, dtype=np.float64)), 0, 1)
    rgb = [np.interp(e, HEAT_RAMP[:, 0], HEAT_RAMP[:, c]) for c in (1, 2, 3)]
    return np.round(np.stack(rgb, axis=-1)).astype(np.uint8)


def write_report(report_dir, failures) -> Path:
    """Write the images of the failed scenes and ``index.html`` into ``report_dir``;
    ``failures``: ``(name, verdict line, RenderResult, golden dict or None, Comparison or None)``.
    Returns the path of ``index.html``."""
    report_dir = Path(report_dir)
    report_dir.mkdir(parents=True, exist_ok=True)
    sections = []
    for name, line, result, golden, comparison in failures:
        result.save(report_dir / f"{name}-new.exr")
        result.save(report_dir / f"{name}-new.png")
        cells = []
        if golden is not None:
            overlay = golden.get("overlay")
            save_image(report_dir / f"{name}-golden.png", golden["rgb"], golden.get("alpha"),
                       overlay=None if overlay is None else Overlay.of_layer(overlay))
            cells.append((f"{name}-golden.png", "golden"))
        cells.append((f"{name}-new.png", f"new (<a href=\"{html.escape(name)}-new.exr\">EXR</a>)"))
        if comparison is not None and comparison.error_map is not None:
            with atomic_write(report_dir / f"{name}-flip.png") as f:
                Image.fromarray(heat_map(comparison.error_map)).save(f, format="PNG")
            cells.append((f"{name}-flip.png", "FLIP error (black 0, yellow 1)"))
        figures = "".join(f"<figure><img src=\"{html.escape(src)}\" alt=\"{html.escape(src)}\">"
                          f"<figcaption>{caption}</figcaption></figure>" for src, caption in cells)
        sections.append(f"<section id=\"{html.escape(name)}\"><h2>{html.escape(name)}</h2>"
                        f"<p class=\"verdict\">{html.escape(line)}</p>"
                        f"<div class=\"row\">{figures}</div></section>")
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<title>holorender golden check: failures</title><style>"
            "body{font-family:sans-serif;background:#222;color:#eee;margin:1em}"
            ".row{display:flex;gap:1em;flex-wrap:wrap}figure{margin:0}"
            "img{width:320px;image-rendering:pixelated;background:"
            "repeating-conic-gradient(#777 0 25%,#999 0 50%) 0 0/16px 16px}"
            "a{color:#9cf}.verdict{font-family:monospace}</style></head><body>\n"
            f"<h1>holorender golden check: {len(failures)} failed</h1>\n"
            + "\n".join(sections)
            + "\n<p>Accept a change with <code>holorender golden update NAME</code>.</p>"
              "</body></html>\n")
    index = report_dir / "index.html"
    with atomic_write(index) as f:
        f.write(page.encode("utf-8"))
    return index
