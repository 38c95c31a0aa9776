"""Less noise per second: the per-pixel sample patterns, the lights' shares of the shadow
rays, the clamp, adaptive sampling and the time limit.

Small images of the 300-sphere pile (conftest) and few samples; each test well under
ten seconds on two cores.
"""

from __future__ import annotations

import math
from pathlib import Path

import mitsuba as mi
import numpy as np
import pytest
from scipy.ndimage import maximum_filter, median_filter, minimum_filter

from holorender.app.scene import load_scene
from holorender.app.stills import render as render_scene
from holorender.cli import main
from holorender.core.config import RenderSettings
from holorender.core.spheres import SphereSet
from holorender.formats import load_spheres
from holorender.renderer import lights, passes, splitting
from holorender.renderer.film import read_exr, to_srgb8
from holorender.renderer.passes import Pass, Renderer, render
from holorender.renderer.variant import use_variant

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
SCENES = Path(__file__).resolve().parents[1] / "scenes"
PALM = SCENES / "palm.toml"


def settings(**changes) -> RenderSettings:
    return RenderSettings(width=48, height=36, spp=16, lighting="studio", ground=True,
                          clamp=0).replace(**changes)


def luminance(result) -> float:
    return float((result.rgb @ LUMINANCE).mean())


# ----------------------------------------------------------------------------------------
# Sample patterns
# ----------------------------------------------------------------------------------------

def test_each_pixels_pattern_is_stratified_in_every_dimension():
    use_variant("fast")
    from holorender.renderer.sampler import PatternSampler

    pixels, pattern = np.array([0, 7, 12345], np.uint32), 16
    key = mi.UInt32(np.repeat(pixels, pattern))
    index = mi.UInt32(np.tile(np.arange(pattern, dtype=np.uint32), len(pixels)))
    sampler = PatternSampler(key, index, pattern, seed=3)
    for dimension in range(3):
        p = sampler.next_2d()
        u = sampler.next_1d()
        x, y, u = (np.asarray(v).reshape(len(pixels), pattern) for v in (p.x, p.y, u))
        for i in range(len(pixels)):
            # a sample in each of the 16 columns, each of the 16 rows, each 4x4 cell
            assert sorted((x[i] * 16).astype(int)) == list(range(16)), dimension
            assert sorted((y[i] * 16).astype(int)) == list(range(16)), dimension
            cells = (x[i] * 4).astype(int) * 4 + (y[i] * 4).astype(int)
            assert sorted(cells) == list(range(16)), dimension
            assert sorted((u[i] * 16).astype(int)) == list(range(16)), dimension
    # another pixel or seed: another pattern
    again = PatternSampler(key, index, pattern, seed=4).next_2d()
    assert not np.allclose(np.asarray(again.x), np.asarray(PatternSampler(
        key, index, pattern, seed=3).next_2d().x))


def elementary_cells(points, splits) -> list[int]:
    """Each sample's cell of the grid of ``splits[d]`` halvings along dimension ``d``."""
    cells = np.zeros(len(points), int)
    for d, k in enumerate(splits):
        cells = (cells << k) + (points[:, d] * (1 << k)).astype(int)
    return sorted(cells)


def test_each_pixels_sobol_points_are_nets_in_pairs_of_dimensions():
    use_variant("fast")
    from holorender.renderer.sampler import SobolSampler

    for pattern in (16, 64):
        m = pattern.bit_length() - 1
        pixels = np.array([0, 7, 12345], np.uint32)
        key = mi.UInt32(np.repeat(pixels, pattern))
        index = mi.UInt32(np.tile(np.arange(pattern, dtype=np.uint32), len(pixels)))
        sampler = SobolSampler(key, index, pattern, seed=3)
        draws = []
        for _ in range(2):  # two pairs of draws: (2D, 2D), then (1D, 2D)
            p, q = sampler.next_2d(), sampler.next_2d()
            u, r = sampler.next_1d(), sampler.next_2d()
            draws += [(p, q), (u, r)]
        for first, second in draws:
            arrays = ([first] if isinstance(first, mi.Float) else [first.x, first.y]) + \
                [second.x, second.y]
            points = np.stack([np.asarray(a).reshape(len(pixels), pattern) for a in arrays], 2)
            for i in range(len(pixels)):
                # every coordinate: a sample in each of the pattern's strata
                for d in range(points.shape[2]):
                    assert elementary_cells(points[i][:, [d]], [m]) == list(range(pattern))
                if points.shape[2] < 4:
                    continue
                # the first draw a (0, m, 2)-net: one sample in each elementary interval,
                # 1 x pattern ... pattern x 1
                for k in range(m + 1):
                    assert elementary_cells(points[i][:, :2], [k, m - k]) == \
                        list(range(pattern)), (pattern, k)
                # both draws stratified together in 4D: 2x2x2x2 cells (16 samples), 4x4
                # by 2x2 (64)
                splits = [1, 1, 1, 1] if pattern == 16 else [2, 2, 1, 1]
                assert elementary_cells(points[i], splits) == list(range(pattern))
    # another pair of draws, another pixel: samples paired apart (independent shuffles)
    x, y = (np.asarray(v).reshape(len(pixels), pattern) for v in (draws[0][0].x, draws[2][0].x))
    assert abs(np.corrcoef(x.ravel(), y.ravel())[0, 1]) < 0.3
    assert not np.allclose(x[0], x[1])
    # another seed: other samples; the same seed: the same
    again = np.asarray(SobolSampler(key, index, pattern, seed=3).next_2d().x)
    np.testing.assert_array_equal(again, np.asarray(draws[0][0].x))
    assert not np.allclose(np.asarray(SobolSampler(key, index, pattern, seed=4).next_2d().x),
                           again)


@pytest.mark.parametrize("sampler", ["multijitter", "sobol"])
def test_a_pixels_sums_do_not_depend_on_the_other_pixels_or_the_pass_split(pile, sampler):
    renderer = Renderer(pile, settings(spp=16, sampler=sampler))
    everything = np.arange(48 * 36, dtype=np.uint32)
    whole = renderer.trace(Pass(0, 0, 16, 7, everything))
    some = everything[::5]
    np.testing.assert_array_equal(renderer.trace(Pass(0, 0, 16, 7, some)), whole[::5])
    halves = renderer.trace(Pass(0, 0, 8, 7, everything)) + \
        renderer.trace(Pass(1, 8, 8, 7, everything))
    np.testing.assert_allclose(halves, whole, rtol=1e-5, atol=1e-5)
    assert not np.allclose(renderer.trace(Pass(0, 0, 16, 8, everything)), whole)


def test_pixels_are_traced_square_by_square_and_their_sums_come_back_in_place(pile,
                                                                             monkeypatch):
    order = passes.tile_order(np.arange(10 * 7, dtype=np.uint32), 10, 4)
    assert sorted(order) == list(range(70))
    assert list(order[:8]) == [0, 1, 2, 3, 10, 11, 12, 13]  # the first square's rows
    renderer = Renderer(pile, settings(spp=4))
    some = np.arange(48 * 36, dtype=np.uint32)[::3]
    monkeypatch.setattr(passes, "TILE", 1 << 12)  # one square: row by row
    rows = renderer.trace(Pass(0, 0, 4, 7, some))
    monkeypatch.setattr(passes, "TILE", 5)
    np.testing.assert_array_equal(renderer.trace(Pass(0, 0, 4, 7, some)), rows)


def test_a_pattern_across_passes_has_less_error_than_independent_samples(pile):
    """Four passes of 4 samples from one 16-sample pattern against four independent
    samples per pass: the mean squared error against a 512-sample render, over 4 seeds
    (measured: 0.72 of the independent sampler's)."""
    reference = render(pile, settings(spp=512, seed=100), progress=False).rgb
    errors = {}
    for sampler in ("multijitter", "independent"):
        errors[sampler] = np.mean([
            np.mean((render(pile, settings(sampler=sampler, pass_spp=4, seed=seed),
                            progress=False).rgb - reference) ** 2) for seed in range(4)])
    assert errors["multijitter"] < 0.85 * errors["independent"], errors


def test_the_aovs_cost_nothing_to_the_image(pile):
    plain = render(pile, settings(), progress=False, aovs=False)
    layered = render(pile, settings(), progress=False, aovs=True)
    np.testing.assert_array_equal(plain.rgb, layered.rgb)
    assert plain.aovs == {} and set(layered.aovs) == {"albedo", "normal", "depth"}


# ----------------------------------------------------------------------------------------
# Which light a shadow ray goes to
# ----------------------------------------------------------------------------------------

def test_each_light_gets_shadow_rays_by_the_irradiance_bsdf_sampling_misses():
    use_variant("fast")
    center, radius = [0.0, 0.0, 0.0], 1.0

    def weights(preset):
        found = lights.lighting_dicts(mi, preset, center, radius, 30.0)
        return {name: (d["emitter"] if "emitter" in d else d)["sampling_weight"]
                for name, d in found.items()}

    assert weights("sun") == {"sun": lights.SUN_IRRADIANCE, "sky": 0.0}
    studio = weights("studio")
    omega = lights.square_projected_solid_angle(radius, lights.STUDIO_KEY_DISTANCE * radius)
    assert studio["fill_light"] == 0.0
    assert studio["key_light"] == pytest.approx(
        lights.STUDIO_KEY_RADIANCE * omega * (1 - omega / math.pi))
    assert 0 < weights("paper")["paper_light"] and weights("paper")["paper_sky"] == 0.0
    assert weights("sunsky") == {"sun_and_sky": 1.0}  # one emitter: nothing to share


def test_square_projected_solid_angle_limits():
    # far away: area over distance squared; infinitely large: the whole hemisphere, pi
    assert lights.square_projected_solid_angle(0.01, 10.0) == pytest.approx(4e-4 / 100, rel=1e-3)
    assert lights.square_projected_solid_angle(1e6, 1.0) == pytest.approx(math.pi, rel=1e-4)


def test_the_sun_lights_what_faces_it():
    # one sphere under the sun preset: the sun is 45 degrees to the camera's right and 35
    # up, so the upper right of the sphere is sunlit and its lower left sees only the sky
    ball = SphereSet([[0.0, 0, 0]], [1.0], [[0.8, 0.8, 0.8]])
    image = render(ball, settings(lighting="sun", ground=False, azimuth=0, elevation=0,
                                  width=64, height=64, spp=16), progress=False).rgb @ LUMINANCE
    sunlit, skylit = image[8:16, 44:52].mean(), image[44:52, 8:16].mean()
    assert sunlit > 2.5 * skylit
    # the sky alone: its radiance times the albedo, on every side turned from the sun
    assert skylit == pytest.approx(lights.SUN_SKY_RADIANCE * 0.8, rel=0.05)


# ----------------------------------------------------------------------------------------
# Splitting and roulette at the first bounce, learned per pixel
# ----------------------------------------------------------------------------------------

def trace_mean(renderer, splits, spp=256, seed=3):
    """The mean image ``(P, 3)`` of one pass of ``spp`` samples with every pixel at
    ``splits`` ((split, shadows), or None)."""
    pixels = np.arange(renderer.settings.width * renderer.settings.height, dtype=np.uint32)
    factors = None if splits is None else np.tile(np.float32(splits), (len(pixels), 1))
    return renderer.trace(Pass(0, 0, spp, seed, pixels, factors))[:, :3] / spp


@pytest.mark.parametrize("lighting", ["studio", "sunsky"])
def test_splitting_roulette_and_more_shadow_rays_keep_the_image(pile, lighting):
    """Any factors at the first bounce leave the image's expectation as it was: a roulette
    (0.4), splitting (3), several shadow rays (3), both, each against one of each, on the
    pile under an area light and under the sunsky (whose shadow rays may find nothing);
    mean luminance within 1 % and every 6x6 block's within 8 % (measured: 0.17 % and
    5.1 % at most; more shadow rays only where the first one found a light made the
    sunsky's image 2 % darker)."""
    renderer = Renderer(pile, settings(lighting=lighting, clamp=0))
    plain = trace_mean(renderer, None)
    blocks = plain.reshape(6, 6, 8, 6, 3).mean(axis=(1, 3)) @ LUMINANCE
    for factors in [(0.4, 1), (3, 1), (1, 3), (2, 2)]:
        image = trace_mean(renderer, factors, seed=4)
        assert (image @ LUMINANCE).mean() == pytest.approx((plain @ LUMINANCE).mean(),
                                                           rel=0.01), factors
        theirs = image.reshape(6, 6, 8, 6, 3).mean(axis=(1, 3)) @ LUMINANCE
        assert np.max(np.abs(theirs / blocks - 1)) < 0.08, factors


def pilot_factors(renderer, spp=16):
    """The factors a pilot pass of ``spp`` samples learns, ``(H, W, 2)`` (None: none gain
    enough)."""
    width, height = renderer.settings.width, renderer.settings.height
    pixels = np.arange(width * height, dtype=np.uint32)
    sums = renderer.trace(Pass(0, 0, spp, 5, pixels, learn=True))
    assert sums.shape[1] == len(renderer.channels()) + len(splitting.STATISTICS)
    factors = splitting.learn(sums[:, :3], sums[:, len(renderer.channels()):], spp, width,
                              height)
    return None if factors is None else factors.reshape(height, width, 2)


def test_the_pilot_sends_more_shadow_rays_where_an_area_light_is_partly_hidden(pile):
    """Under the studio's area light, shadow rays from the same point disagree (a soft
    shadow), so the pilot gives more of them to the pixels where that spread counts
    (measured: up to 6, more than one in 39 % of the pixels); under the sun (a direction:
    one point is lit or not) one is all it takes, and nothing else gains enough either."""
    studio = pilot_factors(Renderer(pile, settings(lighting="studio")))
    assert studio[..., 1].max() >= 3 and (studio[..., 1] > 1).mean() > 0.2
    assert np.isfinite(studio).all()
    assert ((studio[..., 0] >= splitting.SPLIT_RANGE[0])
            & (studio[..., 0] <= splitting.SPLIT_RANGE[1])).all()
    assert pilot_factors(Renderer(pile, settings(lighting="sun"))) is None


def test_a_branch_that_always_gives_the_same_is_neither_split_nor_rouletted():
    """The learning's arithmetic on made-up statistics of 4 samples per pixel: a branch
    with no spread from its vertex but a mean (a sky seen by every bounce off a convex
    sphere) keeps split 1 -- a roulette would add its mean square to the error; a branch
    that carries all the spread is split; a pixel whose branches give nothing (the sky seen
    directly) is rouletted to the least; the same statistics give the same factors."""
    n, width, height = 4, 15, 5
    stats = np.zeros((width * height, len(splitting.STATISTICS)))
    rgb = np.full((width * height, 3), 0.5 * n)
    branch = {name: i for i, name in enumerate(splitting.STATISTICS)}
    image = np.arange(width * height).reshape(height, width) % width
    steady, spread = (image < 5).ravel(), ((image >= 5) & (image < 10)).ravel()  # then empty
    stats[:, branch["luminance2"]] = n * 0.25            # every sample 0.5: no head spread
    stats[steady, branch["branch_product"]] = n * 0.0625  # two branches of 0.25, no spread
    stats[steady | spread, branch["branch_vertices"]] = 2 * n
    stats[spread, branch["branch_spread"]] = n * 0.5    # branches spread widely
    stats[spread, branch["luminance2"]] += n * 0.25
    factors = splitting.learn(rgb, stats, n, width, height).reshape(height, width, 2)
    assert (factors[:, :3, 0] == 1).all()
    assert (factors[:, 7:8, 0] > 1).all()
    assert (factors[:, 12:, 0] == splitting.SPLIT_RANGE[0]).all()
    assert (factors[..., 1] == 1).all()
    np.testing.assert_array_equal(splitting.learn(rgb, stats, n, width, height),
                                  factors.reshape(-1, 2))


def test_the_learned_factors_change_the_samples_not_the_image_and_are_asked_for(pile):
    """A render with the pilot's factors (``splitting = "learned"``) and one without (the
    default) are the same image within noise (mean luminance within 1 %), each the same
    again for its seed; the default traces no pilot."""
    learned = render(pile, settings(spp=64, seed=2, splitting="learned"), progress=False)
    off = render(pile, settings(spp=64, seed=2), progress=False)
    assert not np.array_equal(learned.rgb, off.rgb)
    assert luminance(learned) == pytest.approx(luminance(off), rel=0.01)
    np.testing.assert_array_equal(
        render(pile, settings(spp=64, seed=2, splitting="learned"), progress=False).rgb,
        learned.rgb)
    assert not Renderer(pile, settings(spp=64))._learns()


# ----------------------------------------------------------------------------------------
# The clamp
# ----------------------------------------------------------------------------------------

def test_the_clamp_holds_indirect_light_only(pile):
    unclamped = render(pile, settings(), progress=False)
    # a clamp above every contribution changes nothing
    np.testing.assert_array_equal(render(pile, settings(clamp=1e6), progress=False).rgb,
                                  unclamped.rgb)
    # a clamp near zero removes the indirect light (a tenth of this image's): about the
    # direct-light image (max_depth 2)
    held = luminance(render(pile, settings(clamp=1e-6), progress=False))
    direct = luminance(render(pile, settings(max_depth=2), progress=False))
    assert held == pytest.approx(direct, rel=0.02)
    assert held < 0.95 * luminance(unclamped)


def test_the_default_clamp_removes_the_sun_caustics():
    # atoms.scf's glass spheres under the sunsky: a path from the floor that finds the sun
    # through a sphere is a firefly hundreds of times brighter than the image (measured: one
    # of 64.8 against a 99.9th percentile of 0.2 in one of three seeds at 64x48, 64 spp)
    atoms = load_spheres(SCENES / "atoms.scf")
    kwargs = dict(material="glass", lighting="sunsky", width=64, height=48, spp=64,
                  ground=None)
    peaks = {}
    for clamp in (0, RenderSettings().clamp):
        images = [render(atoms, settings(**kwargs, seed=seed, clamp=clamp), progress=False).rgb
                  for seed in range(4)]
        peaks[clamp] = max(img.max() / np.percentile(img, 99.9) for img in images)
    assert peaks[0] > 30 and peaks[RenderSettings().clamp] < 3, peaks


def sunlit_floor_outliers(image: np.ndarray) -> tuple[int, int]:
    """Isolated bright pixels of an 8-bit sRGB ``image`` (H, W, 3) where it is flat: pixels
    more than 10 and 15 levels above their 5x5 median, counted where the image's 3x3 median
    (which fireflies do not reach) ranges less than 4 levels over 7x7 pixels (the sand, the
    sky; benchmarks/fireflies.py takes that range from a reference render instead)."""
    image = image.astype(np.int16)
    median = median_filter(image, (3, 3, 1), mode="nearest")
    flat = (maximum_filter(median, (7, 7, 1)) - minimum_filter(median, (7, 7, 1))).max(axis=2) < 4
    above = (image - median_filter(image, (5, 5, 1), mode="nearest")).max(axis=2)[flat]
    return int((above > 10).sum()), int((above > 15).sum())


def test_the_suns_glints_off_glossy_spheres_make_no_fireflies_on_the_sand():
    # palm.toml's metal palm at 160x120, 16 spp: a BSDF sample from the sand that lands on a
    # sphere's highlight of the sun used to be its only way to find that light (measured:
    # 43 and 46 pixels more than 10 levels up, 25 and 24 more than 15, seeds 0 and 1);
    # the sampled glints leave 4 .. 13 and 1 .. 4 (seeds 0 .. 2)
    scene = load_scene(PALM, material="metal", width=160, height=120, spp=16, seed=0)
    result = render_scene(scene, progress=False, aovs=False)
    above_10, above_15 = sunlit_floor_outliers(to_srgb8(result.rgb, result.exposure))
    assert above_10 <= 20 and above_15 <= 10, (above_10, above_15)


# ----------------------------------------------------------------------------------------
# Adaptive sampling and the time limit
# ----------------------------------------------------------------------------------------

def test_adaptive_sampling_stops_converged_pixels_and_stays_unbiased(pile, monkeypatch,
                                                                      tmp_path):
    traced = []
    real_trace = passes.Renderer.trace

    def counting_trace(self, work, aovs=False):
        traced.append(len(work.pixels))
        return real_trace(self, work, aovs)

    monkeypatch.setattr(passes.Renderer, "trace", counting_trace)
    adaptive = render(pile, settings(spp=128, noise_threshold=0.03, min_spp=16),
                      progress=False)
    samples = adaptive.samples
    # the even sky converges at once: its pixels stop at min_spp; the noisiest go on
    assert samples.min() == 16 and samples.max() == 128
    assert samples[0, 0] == 16  # the top-left corner sees the sky
    assert samples.mean() < 0.8 * 128
    # the early passes trace every pixel, the later ones fewer and fewer
    assert traced[0] == 48 * 36 and traced[-1] < traced[0]
    assert traced == sorted(traced, reverse=True)
    # unbiased: against a uniform 128-sample render, within noise
    uniform = render(pile, settings(spp=128, seed=9), progress=False)
    z = np.abs(adaptive.rgb - uniform.rgb) / np.sqrt(adaptive.variance + uniform.variance + 1e-12)
    assert np.mean(np.any(z > 4, axis=2)) < 0.005
    assert luminance(adaptive) == pytest.approx(luminance(uniform), rel=0.01)
    # the EXR carries the samples per pixel
    adaptive.save(tmp_path / "a.exr")
    layers = read_exr(tmp_path / "a.exr")
    np.testing.assert_array_equal(layers["spp"], samples)


def test_the_time_limit_stops_after_the_pass_that_reaches_it(pile, tmp_path, capsys):
    result = render(pile, settings(spp=64, pass_spp=4, time_limit=1e-6), progress=False)
    assert result.time_limited and not result.interrupted
    assert result.spp == 4 and np.isfinite(result.rgb).all()
    status = main(["render", str(PALM), "-o", str(tmp_path / "palm.png"), "--width", "32",
                   "--height", "24", "--spp", "4096", "--pass-spp", "4",
                   "--time-limit", "0.000001"])
    err = capsys.readouterr().err
    assert status == 0 and (tmp_path / "palm.png").exists()
    assert "4 spp of 4096, stopped at the time limit of 1e-06 s" in err


def test_adaptive_and_time_limit_flags_are_checked(tmp_path, capsys):
    for flags, message in ((["--noise-threshold", "0"], "--noise-threshold"),
                           (["--time-limit", "-1"], "--time-limit"),
                           (["--clamp", "-2"], "--clamp"),
                           (["--min-spp", "0"], "--min-spp")):
        status = main(["render", str(PALM), "-o", str(tmp_path / "a.png"), *flags])
        err = capsys.readouterr().err.strip()
        assert status == 2 and message in err and len(err.splitlines()) <= 2, err
        assert not (tmp_path / "a.png").exists()
