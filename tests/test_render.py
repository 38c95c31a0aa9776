"""Tests of the renderer: backend agreement, determinism, backgrounds, the holodeck look,
z-up data, the camera, AOVs, the LLVM fallback, passes and Ctrl-C, and input errors.

Images are small (64x48 .. 160x120) and sample counts low, so the file runs in a few
minutes on two cores; every test asserts on pixel statistics, none on time.
"""

import contextlib
import dataclasses
import glob
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from holorender.core.config import MATERIALS, RenderSettings
from holorender.errors import InputError
from holorender.renderer import passes, variant
from holorender.renderer.passes import render
from holorender.renderer.variant import resolve_backend
from holorender.core.spheres import SphereSet


REPO = Path(__file__).resolve().parents[1]
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])

# Fireflies: a sun caustic through glass is a rare path of huge radiance (pixels of 38..330
# against an image whose brightest other pixel is 0.2, measured at 64..256 spp; the fast path
# made none in the glass pile). One such pixel in 19,200 moves the image mean by 1-12 % and
# a block mean by far more, and says nothing about bias. Before the agreement statistics,
# pixel values are therefore clamped at FIREFLY_CLAMP times the 99.9th percentile of the two
# images together: fireflies are far rarer than 0.1 % of the pixels, so the level is set by
# the real image (measured at 256 spp: 0.39 for glass, 1.0 for matte and plastic, 1.9 for
# studio; nothing but the reference's three glass fireflies was above it). Both backends
# estimate the same per-pixel radiance, so they estimate the same clamped mean too.
FIREFLY_CLAMP = 2.0


def rendered(spheres, aovs=False, **settings):
    """``render`` with quiet progress and test-sized defaults."""
    settings.setdefault("width", 64)
    settings.setdefault("height", 48)
    settings.setdefault("spp", 4)
    return render(spheres, RenderSettings(**settings), progress=False, aovs=aovs)


def block_means(img, rows=6, cols=8):
    """``img`` (H, W, C) averaged over a ``rows`` x ``cols`` grid of blocks: (rows, cols, C)."""
    h, w = img.shape[:2]
    assert h % rows == 0 and w % cols == 0
    return img.reshape(rows, h // rows, cols, w // cols, -1).mean(axis=(1, 3))


def image_stats(test, ref):
    """How far ``test`` is from ``ref`` (both (H, W, 3), linear), fireflies clamped (see
    FIREFLY_CLAMP):

    * ``luminance``: |mean luminance of test / that of ref - 1|;
    * ``channel``: the largest |per-channel mean ratio - 1|;
    * ``block``: the largest |block mean difference| over an 8x6 grid of blocks and the three
      channels, relative to that channel's whole-image mean in ``ref`` (normalizing by the
      image mean, not the block's own mean, keeps dark shadow blocks from dominating).
    """
    a, b = np.asarray(test, np.float64), np.asarray(ref, np.float64)
    level = FIREFLY_CLAMP * np.percentile(np.concatenate([a.ravel(), b.ravel()]), 99.9)
    a, b = np.minimum(a, level), np.minimum(b, level)
    channel_means = b.mean(axis=(0, 1))
    return {
        "luminance": abs((a @ LUMINANCE).mean() / (b @ LUMINANCE).mean() - 1),
        "channel": float(np.max(np.abs(a.mean(axis=(0, 1)) / channel_means - 1))),
        "block": float(np.max(np.abs(block_means(a) - block_means(b)) / channel_means)),
    }


def report(label, stats):
    """Print the figures (shown with ``pytest -s`` or on failure)."""
    print(label, " ".join(f"{k}={v:.4f}" for k, v in stats.items()))


# ----------------------------------------------------------------------------------------
# 1. The fast path and the reference path agree
# ----------------------------------------------------------------------------------------

# The agreement statistic: each pixel's difference against its standard error, from the
# variance of the passes both renders keep (16 passes of 16 samples), and the same for 4x4
# blocks of pixels. Measured on the pile at 96x72, 256 spp, seed 1, for the 15 cases below:
# no block beyond 4 sigma in any (largest block |z| 2.1 .. 2.9), at most 0.01 % of the pixels;
# the fast image against the mirrored reference: 23 .. 84 % of the pixels and 36 .. 91 %
# of the blocks. The reference made 1 % brighter passes, 2 % brighter fails the luminance
# bound, 5 % brighter puts 72 .. 93 % of the blocks beyond 4 sigma.
AGREE_SIZE = (96, 72)
AGREE_SPP = 256
AGREE_PASS_SPP = 16
SIGMAS = 4.0
PIXELS_BEYOND_BOUND = 0.005   # share of pixels (any channel) beyond 4 sigma
BLOCKS_BEYOND_BOUND = 0.01    # share of 4x4 blocks (any channel) beyond 4 sigma
LUMINANCE_BOUND = 0.01
CHANNEL_BOUND = 0.02
BLOCK_BOUND = 0.025           # image_stats' block figure (the same-backend units test)
# A standard error below this share of a pixel's value counts as this share: a pixel whose
# passes all agree may still miss light its paths never find. The far floor under a sun
# gets 1e-5 of its light from the sun's glints off the spheres; the fast path samples them
# (see the integrator's sample_glint), the reference's passes never do and show no spread
# (measured: 3.4 % of the pixels of plastic/sun beyond 4 sigma, all of them far floor,
# 1.2e-5 brighter, at a variance of 1e-12). 1e-4 is a fortieth of an 8-bit level.
SIGMA_FLOOR = 1e-4


def sigma_stats(test, ref) -> dict:
    """How much of ``test`` differs from ``ref`` (two RenderResults with variance) by more
    than SIGMAS standard errors: the share of pixels, and of 4x4 blocks (their means'
    variance is the pixels' summed over 256), where any channel does."""
    diff = test.rgb.astype(np.float64) - ref.rgb
    var = np.maximum(test.variance.astype(np.float64) + ref.variance,
                     np.square(SIGMA_FLOOR * np.abs(ref.rgb)))
    h, w = diff.shape[:2]
    block_diff = diff.reshape(h // 4, 4, w // 4, 4, 3).mean(axis=(1, 3))
    block_var = var.reshape(h // 4, 4, w // 4, 4, 3).sum(axis=(1, 3)) / 256

    def beyond(d, v):
        return float(np.mean(np.any(np.abs(d) > SIGMAS * np.sqrt(np.maximum(v, 1e-12)), axis=2)))

    return {"pixels": beyond(diff, var), "blocks": beyond(block_diff, block_var)}


def assert_backends_agree(spheres, label, power_check=False, **settings):
    """Render ``spheres`` on both backends, unclamped, and check the means (image_stats)
    and the shares beyond 4 sigma (sigma_stats). ``power_check``: also check that the
    statistic tells the image from its mirror image."""
    width, height = AGREE_SIZE
    kwargs = dict(width=width, height=height, spp=AGREE_SPP, pass_spp=AGREE_PASS_SPP, seed=1,
                  clamp=0) | settings
    fast = rendered(spheres, backend="fast", **kwargs)
    ref = rendered(spheres, backend="reference", **kwargs)
    assert (fast.backend, ref.backend) == ("fast", "reference"), \
        "the fast path is not available here"
    means, sigmas = image_stats(fast.rgb, ref.rgb), sigma_stats(fast, ref)
    report(label, means | sigmas)
    if power_check:
        mirrored = dataclasses.replace(ref, rgb=ref.rgb[:, ::-1], variance=ref.variance[:, ::-1])
        report(f"{label} (mirrored)", sigma_stats(fast, mirrored))
        assert sigma_stats(fast, mirrored)["blocks"] > 0.2
    assert means["luminance"] < LUMINANCE_BOUND, means
    assert means["channel"] < CHANNEL_BOUND, means
    assert sigmas["pixels"] < PIXELS_BEYOND_BOUND, sigmas
    assert sigmas["blocks"] < BLOCKS_BEYOND_BOUND, sigmas
    return fast, ref


@pytest.mark.parametrize("lighting", ["sunsky", "studio", "sun"])
@pytest.mark.parametrize("material", list(MATERIALS))
def test_fast_and_reference_agree(pile, material, lighting):
    """The 300-sphere pile (overlapping, 4 sizes, 5 colors, on the floor) rendered on both
    backends, unclamped, at 96x72 and 256 spp agrees within Monte Carlo noise, for every
    material preset under each lighting: mean luminance within 1 % and each channel's mean
    within 2 % (fireflies clamped, see FIREFLY_CLAMP), under 0.5 % of the pixels and 1 %
    of the 4x4 blocks beyond 4 standard errors (see sigma_stats)."""
    assert_backends_agree(pile, f"{material}/{lighting}", power_check=True, material=material,
                          lighting=lighting, ground=True)


@pytest.mark.parametrize("lighting", ["studio", "sunsky"])
def test_fast_and_reference_agree_with_learned_splitting(pile, lighting):
    """With the pilot's shadow rays and branches at the first bounce (``splitting =
    "learned"``, which under these lights sends more shadow rays and splits or roulettes
    branches), the agreement test's statistic and bounds still hold: unbiased."""
    assert_backends_agree(pile, f"plastic/{lighting} learned", material="plastic",
                          lighting=lighting, ground=True, splitting="learned")


@pytest.mark.parametrize("camera", [
    dict(projection="orthographic"),
    dict(projection="orthographic", standard_view="top", view_height=2.5),
    dict(aperture=0.4, focus="auto"),
    dict(aperture=0.3, focus=4.0, standard_view="iso"),
], ids=["orthographic", "orthographic-top", "lens-auto", "lens-iso"])
def test_fast_and_reference_agree_through_every_camera(pile, camera):
    """Mitsuba's orthographic and thinlens sensors on the reference path and the fast
    path's rays from the same sensors, its lens samples from the pixel's pattern, give the
    same image of the pile within noise: the statistic and bounds of the agreement test
    (matte under the sun, with its floor). The lenses blur enough that the fast path's
    pinhole does not agree with them (measured: 9 % and 32 % of the pixels beyond 4
    sigma)."""
    fast, ref = assert_backends_agree(pile, f"camera {camera}", power_check=True,
                                      material="matte", lighting="sun", ground=True, **camera)
    if camera.get("aperture"):
        pinhole = rendered(pile, backend="fast", width=fast.rgb.shape[1],
                           height=fast.rgb.shape[0], spp=AGREE_SPP, pass_spp=AGREE_PASS_SPP,
                           seed=1, clamp=0, material="matte", lighting="sun", ground=True,
                           **{**camera, "aperture": 0.0})
        assert sigma_stats(pinhole, ref)["pixels"] > 10 * PIXELS_BEYOND_BOUND


def glass_grid(scale=1.0):
    """49 white glass spheres of radius 0.2 * scale on a 7x7 grid (spacing 0.5 * scale)
    resting on y = 0: they do not touch each other, so no nested interfaces."""
    g = np.array([(x, z) for x in range(-3, 4) for z in range(-3, 4)], float) * 0.5
    centers = np.stack([g[:, 0], np.full(len(g), 0.2), g[:, 1]], axis=1)
    return SphereSet(centers * scale, np.full(len(g), 0.2 * scale), np.full((len(g), 3), 0.9))


@pytest.mark.parametrize("backend", ["reference", "fast"])
def test_glass_image_does_not_depend_on_scene_units(backend):
    """The same glass scene in units 10x larger (auto framing scales the camera with it) is
    the same image: same statistics and bounds as the agreement test, 64 spp.

    Measured (block / mean luminance vs scale 10): reference 0.0023 / 0.01 % at scale 1 and
    0.0047 / 0.01 % at scale 0.1; fast path 0.059 / 0.6 % at scale 1 and 0.21 / 2.5 % at
    scale 0.1. Cause (with the ``ellipsoids`` shape used before): its hit points lie off the
    sphere by up to ~1e-3 r (r = 0.2 seen from 5 units) .. 1e-2 r (r = 0.1), more than
    spawn_ray's offset of ~1e-4 (1 + |p|), so a ray refracted into a sphere can hit the same
    sphere's front face again right at its entry point (11 % of them for r = 0.2 at the
    origin seen from 5 units) and refract a second time."""
    width, height = AGREE_SIZE
    kwargs = dict(width=width, height=height, spp=64, seed=1, backend=backend, material="glass",
                  lighting="sunsky", ground=True)
    small = rendered(glass_grid(1.0), **kwargs)
    large = rendered(glass_grid(10.0), **kwargs)
    stats = image_stats(small.rgb, large.rgb)
    report(f"glass grid x1 vs x10 [{backend}]", stats)
    assert stats["luminance"] < LUMINANCE_BOUND, stats
    assert stats["channel"] < CHANNEL_BOUND, stats
    assert stats["block"] < BLOCK_BOUND, stats


def test_overlapping_glass_spheres_agree():
    """Two large glass spheres (r = 1, large enough that precision is no issue) that overlap
    by half their radius, both backends; the statistic and bounds of the agreement test.
    One of them alone agrees (the control); the pair once measured a mean luminance 2.9 %,
    a channel 4.2 % apart, before the fast path kept the spheres a path is inside."""
    kwargs = dict(material="glass", lighting="sunsky", ground=True)
    single = SphereSet([[0.0, 1, 0]], [1.0], [[0.9, 0.9, 0.9]])
    assert_backends_agree(single, "one glass sphere", **kwargs)
    pair = SphereSet([[-0.5, 1, 0], [0.5, 1, 0]], [1.0, 1.0], [[0.9, 0.9, 0.9]] * 2)
    assert_backends_agree(pair, "overlapping glass", **kwargs)


# ----------------------------------------------------------------------------------------
# 2. Determinism
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ["fast", "reference"])
def test_same_seed_same_image_other_seed_same_statistics(pile, backend):
    kwargs = dict(backend=backend, lighting="sunsky", material="plastic", spp=16, width=64,
                  height=48)
    first = rendered(pile, seed=3, **kwargs)
    again = rendered(pile, seed=3, **kwargs)
    other = rendered(pile, seed=4, **kwargs)
    assert first.backend == backend
    assert np.array_equal(first.rgb, again.rgb)
    assert not np.array_equal(first.rgb, other.rgb)
    stats = image_stats(other.rgb, first.rgb)
    report(f"seed 3 vs 4 [{backend}]", stats)
    assert stats["luminance"] < LUMINANCE_BOUND and stats["channel"] < CHANNEL_BOUND, stats


# ----------------------------------------------------------------------------------------
# 3. Backgrounds
# ----------------------------------------------------------------------------------------

CAMERA = dict(look_from=(0.0, 0.0, 16.0), look_at=(0.0, 0.0, 0.0), fov=35.0)


def center_pixels(spheres, width, height, look_from=CAMERA["look_from"], fov=CAMERA["fov"]):
    """(row, col) of the pixel under each center of ``spheres`` in the plane z = 0, seen by a
    camera at ``look_from`` = (0, 0, D) looking at the origin, y up, ``fov`` on the smaller
    side (square pixels)."""
    distance = look_from[2]
    half = math.tan(math.radians(fov) / 2) * distance
    side = min(width, height)
    out = []
    for x, y, _ in spheres.centers:
        out.append((int(height / 2 - y / half * side / 2), int(width / 2 + x / half * side / 2)))
    return out


CORNERS = (slice(0, 2), slice(0, 2)), (slice(0, 2), slice(-2, None)), \
          (slice(-2, None), slice(0, 2)), (slice(-2, None), slice(-2, None))


@pytest.mark.parametrize("backend", ["fast", "reference"])
def test_transparent_background(four_spheres, backend):
    result = rendered(four_spheres, backend=backend, background="transparent", lighting="studio",
                      width=96, height=72, spp=8, **CAMERA)
    alpha, rgb = result.alpha, result.rgb
    assert alpha is not None and alpha.shape == (72, 96)
    for rows, cols in CORNERS:
        assert np.all(alpha[rows, cols] == 0)
    for row, col in center_pixels(four_spheres, 96, 72):
        assert alpha[row, col] == pytest.approx(1.0, abs=1e-6)
    # premultiplied: nothing where nothing was hit
    assert np.abs(rgb[alpha == 0]).max() < 1e-6
    # no floor by default behind a transparent background: the lower half is not covered
    # except by the bottom sphere (a floor at its lowest point would fill the whole half)
    assert alpha[60:].mean() < 0.3
    assert np.isfinite(rgb).all()


@pytest.mark.parametrize("backend", ["fast", "reference"])
def test_solid_background_color(four_spheres, backend):
    result = rendered(four_spheres, backend=backend, background=(1, 0, 0), ground=False,
                      width=96, height=72, spp=4, **CAMERA)
    assert result.alpha is None
    for rows, cols in CORNERS:
        assert np.array_equal(result.rgb[rows, cols], np.broadcast_to([1, 0, 0], (2, 2, 3)))
    # and the spheres are in front of it, shaded
    row, col = center_pixels(four_spheres, 96, 72)[1]
    assert not np.allclose(result.rgb[row, col], [1, 0, 0], atol=0.05)


# ----------------------------------------------------------------------------------------
# 4. The holodeck look
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ["fast", "reference"])
def test_holodeck_spheres_glow_in_their_own_colors(four_spheres, backend):
    """Every sphere emits exactly its color and nothing else lights the scene: the pixel at a
    sphere's center is its color within 1e-3; the background is black."""
    result = rendered(four_spheres, backend=backend, look="holodeck", width=96, height=72,
                      spp=4, **CAMERA)
    assert result.backend == backend
    for (row, col), color in zip(center_pixels(four_spheres, 96, 72), four_spheres.colors):
        np.testing.assert_allclose(result.rgb[row, col], color, atol=1e-3,
                                   err_msg=f"sphere of color {color} at pixel {(row, col)}")
    for rows, cols in CORNERS:
        assert np.all(result.rgb[rows, cols] == 0)


# ----------------------------------------------------------------------------------------
# 5. z-up data
# ----------------------------------------------------------------------------------------

def z_up_copy(spheres):
    """The same spheres in a z-up frame: y-up (x, y, z) is z-up (x, -z, y), so that the
    renderer's z-up -> y-up rotation (x, y, z) -> (x, z, -y) gives the original back."""
    c = spheres.centers
    return SphereSet(np.stack([c[:, 0], -c[:, 2], c[:, 1]], axis=1), spheres.radii, spheres.colors)


def test_z_up_data_renders_like_y_up(pile):
    z_pile = z_up_copy(pile)
    kwargs = dict(lighting="sunsky", ground=True, width=80, height=60, spp=4, azimuth=60,
                  elevation=25)
    y_up = rendered(pile, **kwargs)
    z_up = rendered(z_pile, up="z", **kwargs)
    assert np.array_equal(y_up.rgb, z_up.rgb)
    # an explicit camera is given in the data's own frame
    y_cam = rendered(pile, look_from=(3, 2, 4), look_at=(0, 0.5, 0), **kwargs)
    z_cam = rendered(z_pile, up="z", look_from=(3, -4, 2), look_at=(0, 0, 0.5), **kwargs)
    assert np.array_equal(y_cam.rgb, z_cam.rgb)
    # and treating z-up data as y-up is a different picture (the test can fail)
    wrong = rendered(z_pile, **kwargs)
    assert image_stats(wrong.rgb, y_up.rgb)["block"] > BLOCK_BOUND


# ----------------------------------------------------------------------------------------
# 6. The camera
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("width, height, azimuth, elevation", [
    (64, 48, 0, 0),
    (64, 48, 135, 60),
    (64, 48, 250, -30),
    (96, 48, 30, 20),
    (48, 96, 30, 20),
    (64, 64, 90, 85),
])
def test_auto_framing_keeps_every_sphere_in_view(pile, width, height, azimuth, elevation):
    result = rendered(pile, background="transparent", width=width, height=height, spp=2,
                      azimuth=azimuth, elevation=elevation)
    alpha = result.alpha
    border = np.concatenate([alpha[0], alpha[-1], alpha[:, 0], alpha[:, -1]])
    assert border.max() < 0.01, "spheres cut off by the image border"
    assert alpha.mean() > 0.15, f"the spheres cover only {alpha.mean():.1%} of the image"


def test_explicit_camera_looks_where_it_is_told(four_spheres):
    """look_from / look_at: aimed at the green sphere from 5 units in front of it, that
    sphere fills the middle of the image and the others are out of view."""
    green = four_spheres.centers[1]
    result = rendered(four_spheres, look="holodeck", width=64, height=48, spp=2,
                      look_from=tuple(green + [0, 0, 5]), look_at=tuple(green))
    np.testing.assert_allclose(result.rgb[24, 32], four_spheres.colors[1], atol=1e-3)
    colors = result.rgb.reshape(-1, 3)
    lit = colors[colors.max(axis=1) > 0]
    # every lit pixel is the green sphere's color (shades of it on the antialiased rim)
    unit = four_spheres.colors[1] / np.linalg.norm(four_spheres.colors[1])
    assert np.all(lit @ unit > 0.999 * np.linalg.norm(lit, axis=1))


# ----------------------------------------------------------------------------------------
# 7. AOVs
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ["fast", "reference"])
def test_aovs_albedo_normal_depth(four_spheres, backend):
    width, height = 128, 96
    result = rendered(four_spheres, aovs=True, material="matte", width=width, height=height,
                      spp=4, backend=backend, **CAMERA)
    assert set(result.aovs) == {"albedo", "normal", "depth"}
    camera = np.array(CAMERA["look_from"])
    for (row, col), center, radius, color in zip(center_pixels(four_spheres, width, height),
                                                 four_spheres.centers, four_spheres.radii,
                                                 four_spheres.colors):
        np.testing.assert_allclose(result.aovs["albedo"][row, col], color, atol=1e-3)
        normal = result.aovs["normal"][row, col]
        to_camera = (camera - center) / np.linalg.norm(camera - center)
        assert np.linalg.norm(normal) == pytest.approx(1, abs=1e-2)
        assert normal @ to_camera > 0.99
        # distance from the camera to the sphere's surface; the pixel's ray is within a pixel
        # (0.1 units) of the center's, which changes it by < 0.01 units (2e-4 relative)
        expected = np.linalg.norm(camera - center) - radius
        assert result.aovs["depth"][row, col] == pytest.approx(expected, rel=2e-3), \
            "depth is not the distance from the camera"
    assert np.all(result.aovs["depth"][:2, :2] == 0)


@pytest.mark.parametrize("backend", ["fast", "reference"])
def test_orthographic_depth_is_the_distance_along_the_view_axis(four_spheres, backend):
    """An orthographic camera's depth layer is the distance from the camera's plane along
    its axis: at every pixel of a sphere, D - sqrt(r^2 - x^2 - y^2) for a sphere centered
    on the plane z = 0 seen from z = D (a perspective camera's ray distances grow off the
    axis instead); the normals face the camera's axis at the centers."""
    width, height, view_height = 96, 72, 12.0
    result = rendered(four_spheres, aovs=True, width=width, height=height, spp=16,
                      backend=backend, projection="orthographic", view_height=view_height,
                      **CAMERA)
    depth = result.aovs["depth"]
    size = view_height / height  # of a pixel, in the data's units
    cols, rows = np.meshgrid(np.arange(width), np.arange(height))
    x, y = (cols + 0.5 - width / 2) * size, (height / 2 - rows - 0.5) * size
    checked = 0
    for center, radius in zip(four_spheres.centers, four_spheres.radii):
        off_axis = (x - center[0]) ** 2 + (y - center[1]) ** 2
        inside = off_axis < (0.6 * radius) ** 2
        # (where the surface's slope is at most 0.75, a ray within half a pixel of the
        # pixel's center: the tolerance for the reference path's AOV pass of one sample;
        # the fast path's layer is the mean of 16)
        expected = CAMERA["look_from"][2] - np.sqrt(np.maximum(radius ** 2 - off_axis, 0))
        np.testing.assert_allclose(depth[inside], expected[inside],
                                   atol=(0.25 if backend == "fast" else 0.55) * size)
        checked += inside.sum()
        row, col = int(height / 2 - center[1] / size), int(width / 2 + center[0] / size)
        # (that pixel's rays are within a pixel, 0.14 r, of the center)
        assert result.aovs["normal"][row, col] @ [0, 0, 1] > 0.97
    assert checked > 200
    assert np.all(depth[:2, :2] == 0)  # the sky


def test_no_aovs_unless_asked_and_none_from_a_large_reference_render(four_spheres, monkeypatch):
    assert rendered(four_spheres).aovs == {}
    monkeypatch.setattr(passes, "REFERENCE_AOV_LIMIT", 3)
    notices = []
    result = render(four_spheres, RenderSettings(width=32, height=24, spp=1, backend="reference"),
                    progress=False, aovs=True, announce=notices.append)
    assert result.aovs == {}
    assert len(notices) == 1 and "no AOV layers" in notices[0] and "4 is over 3" in notices[0]



@pytest.mark.parametrize("material, look, says", [
    ("plastic", "shaded", True), ("matte", "paper", True), ("matte", "shaded", False),
    ("glass", "shaded", False)])
def test_reference_path_says_when_glossy_materials_take_long(four_spheres, monkeypatch,
                                                              material, look, says):
    monkeypatch.setattr(passes, "GLOSSY_NOTICE_COLORS", 2)
    notices = []
    render(four_spheres, RenderSettings(width=16, height=12, spp=1, backend="reference",
                                        material=material, look=look),
           progress=False, announce=notices.append)
    glossy = [n for n in notices if "precomputes" in n]
    assert bool(glossy) == says, notices
    if says:
        colors = len(np.unique(four_spheres.colors, axis=0))
        assert f"each of the {colors} sphere colors" in glossy[0]

def test_reference_path_says_a_clamp_is_left_out(four_spheres):
    def notices_and_image(**values):
        notices = []
        result = render(four_spheres, RenderSettings(width=16, height=12, spp=2, **values),
                        progress=False, announce=notices.append)
        return [n for n in notices if "clamp" in n], result.rgb

    said, clamped = notices_and_image(backend="reference", clamp=0.05)
    assert said == ["holorender: clamp 0.05 left out: the reference path, Mitsuba's stock "
                    "path integrator, is never clamped; the fast path clamps"]
    # left out indeed: the image is the unclamped one, bit for bit, where the same clamp
    # darkens the fast path's
    unsaid, unclamped = notices_and_image(backend="reference", clamp=0)
    assert unsaid == [] and np.array_equal(clamped, unclamped)
    fast_said, fast_clamped = notices_and_image(backend="fast", clamp=0.05)
    fast_unclamped = notices_and_image(backend="fast", clamp=0)[1]
    assert fast_said == [] and fast_clamped.mean() < 0.98 * fast_unclamped.mean()
    # the default clamp, on every render, is not said
    assert notices_and_image(backend="reference")[0] == []

# ----------------------------------------------------------------------------------------
# 8. The LLVM check and the fallback
# ----------------------------------------------------------------------------------------

@pytest.fixture
def old_llvm(monkeypatch):
    """Pretend Dr.Jit found LLVM 15; the once-per-process announcement starts afresh."""
    variant._announce_fallback.cache_clear()
    monkeypatch.setattr(variant, "llvm_status", lambda: (False, "LLVM 15.0.6 is too old"))
    yield
    variant._announce_fallback.cache_clear()


def test_old_llvm_falls_back_to_reference_with_one_notice(old_llvm):
    messages = []
    assert resolve_backend("fast", announce=messages.append) == "reference"
    assert resolve_backend("fast", announce=messages.append) == "reference"
    assert resolve_backend("reference", announce=messages.append) == "reference"
    assert len(messages) == 1, messages
    assert "\n" not in messages[0]
    assert "libllvm19" in messages[0] and "LLVM 15.0.6" in messages[0]


def test_old_llvm_render_uses_the_reference_path(old_llvm):
    messages = []
    spheres = SphereSet([[0, 0, 0]], [1.0], [[0.8, 0.2, 0.2]])
    result = render(spheres, RenderSettings(width=16, height=12, spp=2, backend="fast"),
                    progress=False, announce=messages.append)
    assert result.backend == "reference"
    assert np.isfinite(result.rgb).all() and result.rgb.mean() > 0
    assert len(messages) == 1


def test_usable_llvm_keeps_the_fast_path(monkeypatch):
    monkeypatch.setattr(variant, "llvm_status", lambda: (True, "LLVM 19.1.7"))
    messages = []
    assert resolve_backend("fast", announce=messages.append) == "fast"
    assert messages == []


def old_libllvm():
    """A libLLVM older than 17 on this machine, or None."""
    preferred = "/usr/lib/x86_64-linux-gnu/libLLVM-15.so.1"
    if os.path.exists(preferred):
        return preferred
    found = sorted(glob.glob("/usr/lib/x86_64-linux-gnu/libLLVM-1[456]*.so*")
                   + glob.glob("/usr/lib/llvm-1[456]/lib/libLLVM*.so*"))
    return found[0] if found else None


SUBPROCESS_RENDER = """
import json
from holorender.core.config import RenderSettings
from holorender.renderer.passes import render
from holorender.core.spheres import SphereSet
r = render(SphereSet([[0, 0, 0]], [1.0], [[0.8, 0.2, 0.2]]),
           RenderSettings(width=16, height=12, spp=2, backend="fast"), progress=False)
print(json.dumps({"backend": r.backend, "mean": float(r.rgb.mean()), "spp": r.spp}))
"""


def test_old_libllvm_in_a_real_process_falls_back_instead_of_aborting():
    """With Dr.Jit pointed at an LLVM that cannot compile its code (the process would abort
    with 'LLVM ERROR: Cannot select'), a render falls back, exits 0 and says so once."""
    library = old_libllvm()
    if library is None:
        pytest.skip("no libLLVM 14-16 on this machine to point DRJIT_LIBLLVM_PATH at")
    env = dict(os.environ, DRJIT_LIBLLVM_PATH=library,
               PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-c", SUBPROCESS_RENDER], env=env, cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "LLVM ERROR" not in proc.stderr
    notices = [line for line in proc.stderr.splitlines() if line.startswith("holorender:")]
    assert len(notices) == 1, proc.stderr
    assert "libllvm19" in notices[0]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["backend"] == "reference" and out["spp"] == 2 and out["mean"] > 0


# ----------------------------------------------------------------------------------------
# 9. Passes and Ctrl-C
# ----------------------------------------------------------------------------------------

@pytest.fixture
def render_calls(monkeypatch):
    """Record the samples per pixel of every pass, on either path."""
    calls = []
    real_trace = passes.Renderer.trace

    def counting_trace(self, work, aovs=False):
        calls.append(work.count)
        return real_trace(self, work, aovs)

    monkeypatch.setattr(passes.Renderer, "trace", counting_trace)
    return calls


def test_passes_add_up_to_the_requested_spp(pile, render_calls):
    result = rendered(pile, spp=16, pass_spp=4)
    assert render_calls == [4, 4, 4, 4]
    assert result.spp == 16 and not result.interrupted
    # a pass size that does not divide spp: the last pass is shorter
    render_calls.clear()
    result = rendered(pile, spp=16, pass_spp=5)
    assert render_calls == [5, 5, 5, 1]
    assert result.spp == 16 and not result.interrupted
    # on the reference path too
    render_calls.clear()
    result = rendered(pile, spp=8, pass_spp=4, backend="reference")
    assert render_calls == [4, 4] and result.spp == 8


def test_ctrl_c_stops_after_the_current_pass(pile, render_calls, monkeypatch):
    class StopAfterFirstPass:
        """A Ctrl-C that arrives while the first pass renders."""
        @property
        def requested(self):
            return len(render_calls) >= 1

    @contextlib.contextmanager
    def fake_stop_after_pass(notice=None):
        yield StopAfterFirstPass()

    monkeypatch.setattr(passes, "stop_after_pass", fake_stop_after_pass)
    result = rendered(pile, spp=16, pass_spp=4, lighting="sunsky", ground=True)
    assert render_calls == [4]
    assert result.interrupted and result.spp == 4
    assert np.isfinite(result.rgb).all()
    # what it has is a (noisier) image of the scene, not a fraction of one
    full = rendered(pile, spp=16, pass_spp=4, lighting="sunsky", ground=True)
    assert image_stats(result.rgb, full.rgb)["luminance"] < 0.02


def test_blas_runs_on_one_thread_while_rendering_and_as_it_was_after(pile):
    import threadpoolctl

    def blas_threads():
        return {lib["num_threads"] for lib in threadpoolctl.threadpool_info()
                if lib["user_api"] == "blas"}

    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        settings = RenderSettings(width=32, height=24, spp=4, pass_spp=2)
        renderer = passes.Renderer(pile, settings)
        during = []

        def tracer(work):
            during.append(blas_threads())
            return renderer.trace(work)

        renderer.render(progress=False, tracer=tracer)
        assert during == [{1}, {1}]
        assert blas_threads() == {2}


# ----------------------------------------------------------------------------------------
# 10. Input errors
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("centers, radii, words", [
    ([[0, 0, 0], [1, 0, 0]], [1.0, -0.5], "sphere 1: radius must be > 0"),
    ([[0, 0, 0], [1, float("nan"), 0]], [1.0, 0.5], "sphere 1: center is not finite"),
    ([[0, 0, 0]], [float("nan")], "sphere 0: radius is not finite"),
])
def test_bad_spheres_raise_input_error(centers, radii, words):
    spheres = SphereSet(centers, radii, [[0.5, 0.5, 0.5]] * len(radii))
    with pytest.raises(InputError, match=words):
        render(spheres, RenderSettings(width=16, height=12, spp=1), progress=False)


@pytest.mark.parametrize("setting, value", [
    ("width", 0), ("height", -3), ("spp", 0), ("material", "wood"), ("lighting", "candle"),
    ("backend", "gpu"), ("up", "x"), ("look", "cartoon"),
])
def test_bad_settings_raise_input_error_naming_the_setting(setting, value):
    with pytest.raises(InputError, match=rf"^{setting}: must be ") as info:
        RenderSettings(**{setting: value})
    assert str(info.value).endswith(f"got {value!r}")


@pytest.mark.parametrize("radius", [0.003, 0.5, 40.0])
def test_small_and_large_spheres_seen_from_afar_have_their_true_size(radius):
    """Mitsuba's ellipsoids shape (used before) mis-solves its quadratic for radii far from 1
    (a sphere of radius 0.01 seen from 5 units drew as radius 0.1, smaller ones vanished);
    scenes are therefore built in units of the median radius. Two spheres of the same
    radius, side by side, seen from 200 radii away, must cover the pixels the exact
    projection predicts."""
    spheres = SphereSet(np.array([[-1.5, 0, 0], [1.5, 0, 0]]) * radius, np.full(2, radius),
                        np.full((2, 3), 0.5))
    width = height = 96
    fov = 3.0
    result = rendered(spheres, width=width, height=height, spp=16, fov=fov, ground=False,
                      background="transparent", look_from=(0, 0, 200 * radius), look_at=(0, 0, 0))
    # each sphere subtends a disc of angular radius asin(r / distance) (distance ~ 200 r)
    pixel = 2 * np.tan(np.radians(fov / 2)) / width
    disc = np.pi * (np.tan(np.arcsin(1 / np.hypot(200, 1.5))) / pixel) ** 2
    assert result.alpha.sum() == pytest.approx(2 * disc, rel=0.03)


def test_the_spheres_held_in_space_order_render_as_in_the_callers_order(monkeypatch):
    from holorender.renderer import scene as scene_module
    from holorender.renderer.shapes import spatial_order

    # a shuffled grid of apart spheres, each with a color, a material and a glow of its own
    rng = np.random.default_rng(3)
    grid = np.stack(np.meshgrid(*[np.arange(5.0)] * 3), -1).reshape(-1, 3) * 2.5
    order = rng.permutation(len(grid))
    glows = rng.uniform(0, 1, (len(grid), 3)) * (rng.uniform(size=(len(grid), 1)) < 0.2)
    spheres = SphereSet(grid[order], np.full(len(grid), 1.0),
                        rng.uniform(0, 1, (len(grid), 3)), emission=glows,
                        material=rng.integers(0, 3, len(grid)))
    held = spatial_order(spheres.centers, *spheres.bounds)
    near = np.linalg.norm(np.diff(spheres.centers[held], axis=0), axis=1).mean()
    assert near < 0.5 * np.linalg.norm(np.diff(spheres.centers, axis=0), axis=1).mean()
    # (one camera for both sets below: framed on the grid, not on each)
    settings = RenderSettings(width=64, height=48, spp=4, seed=2, frame_to=(5, 5, 5, 10))
    built = passes.Renderer(spheres, settings).built
    assert sorted(built.order) == list(range(len(grid)))
    assert (built.order != np.arange(len(grid))).any()
    image = render(spheres, settings, progress=False).rgb
    monkeypatch.setattr(scene_module, "spatial_order", lambda c, lo, hi: np.arange(len(c))[::-1])
    np.testing.assert_allclose(render(spheres, settings, progress=False).rgb, image, atol=1e-5)
    # moved and recolored in the caller's order: as built there
    moved = spheres.replace(centers=spheres.centers + [0.3, 0, 0], colors=spheres.colors[::-1])
    renderer = passes.Renderer(spheres, settings)
    unit = renderer.built.unit
    renderer.built.move_spheres((moved.centers / unit).astype(np.float32))
    renderer.built.recolor(moved.colors)
    np.testing.assert_allclose(renderer.render(progress=False).rgb,
                               render(moved, settings, progress=False).rgb, atol=1e-5)


def test_space_order_is_a_stable_sort_of_the_morton_key_of_the_grid_cells():
    from holorender.renderer.shapes import ORDER_BITS, spatial_order

    rng = np.random.default_rng(4)
    centers = rng.uniform(-3, 5, (70_000, 3)).astype(np.float32)  # (past one chunk)
    centers[:5000] = centers[5000:10000]  # spheres of the same cell, the caller's order kept
    lo, hi = centers.min(axis=0), centers.max(axis=0)
    order = spatial_order(centers, lo, hi)
    assert order.dtype == np.uint32
    cells = np.clip(((centers - lo) * np.float32((1 << ORDER_BITS) / (hi - lo).max()))
                    .astype(np.int64), 0, (1 << ORDER_BITS) - 1)
    key = sum(((cells[:, axis] >> bit) & 1) << (3 * bit + axis)
              for bit in range(ORDER_BITS) for axis in range(3))
    np.testing.assert_array_equal(order, np.lexsort((np.arange(len(key)), key)))


@pytest.mark.parametrize("up", ["y", "z"])
def test_the_shapes_points_are_the_spheres_in_the_scenes_frame_and_units_exactly(up):
    from holorender.renderer.scene import to_y_up
    from holorender.renderer.shapes import SEGMENT

    rng = np.random.default_rng(2)
    spheres = SphereSet(rng.uniform(-40, 40, (500, 3)), rng.uniform(0.2, 3, 500),
                        np.full((500, 3), 0.5))
    built = passes.Renderer(spheres, RenderSettings(width=16, height=12, spp=1, up=up)).built
    unit = built.unit
    assert unit == float(np.median(spheres.radii))
    centers = (to_y_up(spheres.centers.astype(np.float64), up) / unit).astype(np.float32)
    np.testing.assert_array_equal(built.centers, centers)  # (the caller's order, read back)
    np.testing.assert_array_equal(built.radii, spheres.radii / np.float32(unit))
    held = built.points.numpy().reshape(-1, 8)  # (the shape's order)
    np.testing.assert_array_equal(held[:, :3], centers[built.order])
    np.testing.assert_array_equal(held[:, 4:7] - held[:, :3] > 0,  # the segments along x
                                  np.broadcast_to([True, False, False], (500, 3)))
    np.testing.assert_allclose(held[:, 4] - held[:, 0], SEGMENT * held[:, 3], rtol=1e-2)
    # moved by data-unit centers: the very points a new build makes
    moved = spheres.replace(centers=spheres.centers + np.float32(0.25))
    built.move_spheres(moved.centers, unit, up)
    fresh = passes.Renderer(moved, RenderSettings(width=16, height=12, spp=1, up=up)).built
    np.testing.assert_array_equal(built.points.numpy(), fresh.points.numpy())


@pytest.mark.parametrize("look", ["shaded", "paper", "holodeck"])
def test_moving_and_recoloring_the_spheres_compiles_no_new_kernel(pile, look):
    import drjit as dr

    settings = RenderSettings(width=24, height=16, spp=2, look=look)
    renderer = passes.Renderer(pile, settings)
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        def kernels():
            dr.kernel_history()
            renderer.render(progress=False)
            return {k["hash"] for k in dr.kernel_history()
                    if k.get("operation_count", 0) > 500}
        first = kernels()
        # (new arrays from NumPy come at other addresses: their alignment once changed the
        # render's kernel, so that a film's first moved frame compiled it again)
        for step in (0.1, 0.2, 0.3):
            renderer.built.move_spheres(renderer.built.centers + np.float32(step))
            if renderer.built.albedo is not None:
                renderer.built.recolor(pile.colors[::-1].copy())
            assert kernels() == first
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
