"""Spheres with light and materials of their own (``SphereSet.emission``, ``roughness``,
``metallic``, ``transmission``, ``opacity``, ``material``) in the renderer, on both paths,
and as the only light of a scene (``--lighting none``); where they come from (files,
clouds, scene files) is tests/test_material_sources.py."""

from __future__ import annotations

import numpy as np
import pytest

import holorender as hr
from holorender.errors import InputError

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


def glowing(pile, every: int = 15, strength: float = 4.0) -> hr.SphereSet:
    """The pile with every ``every``-th sphere emitting ``strength`` times its color."""
    emission = np.zeros((len(pile), 3), np.float32)
    glow = np.arange(len(pile)) % every == 0
    emission[glow] = strength * pile.colors[glow]
    return hr.SphereSet(pile.centers, pile.radii, pile.colors, emission)


def assert_paths_agree(spheres, kwargs, mean: float, beyond: float, reference_spp=None):
    """The fast and reference renders of ``spheres`` agree within noise: mean luminance
    within ``mean`` (relative), under ``beyond`` of the pixels more than 4 standard errors
    apart. ``reference_spp``: the reference path's samples, where they are more (its
    noise under many glowing spheres is heavy-tailed: it shares its shadow rays among them
    alike, so that a few passes underestimate it). Returns the fast render."""
    fast = hr.render(spheres, backend="fast", **kwargs)
    more = {} if reference_spp is None else {"spp": reference_spp, "pass_spp": 64}
    reference = hr.render(spheres, backend="reference", **{**kwargs, **more})
    assert (fast.rgb @ LUMINANCE).mean() == pytest.approx((reference.rgb @ LUMINANCE).mean(),
                                                          rel=mean)
    sigma = np.sqrt(fast.variance + reference.variance + 1e-12)
    assert (np.abs(fast.rgb - reference.rgb) > 4 * sigma).any(axis=-1).mean() < beyond
    return fast


def test_bad_emission_is_refused(pile):
    with pytest.raises(InputError, match="300 spheres, 2 emissions"):
        hr.SphereSet(pile.centers, pile.radii, pile.colors, np.zeros((2, 3)))
    emission = np.zeros((len(pile), 3))
    emission[7] = -1
    with pytest.raises(InputError, match="spheres: sphere 7: emission must be >= 0"):
        hr.SphereSet(pile.centers, pile.radii, pile.colors, emission).validate()


def test_a_scene_lit_only_by_its_spheres_agrees_on_both_paths(pile):
    """No lamp, a black sky: the glowing spheres light the others and the floor, sampled
    as lights on both paths (the fast path: one chosen by its power, a direction in its
    cone; the reference path: Mitsuba's area lights), and by BSDF samples. Measured at
    48x36, the fast path at 256 spp, the reference at 2048: means within 0.5 %, 0.35 % of
    the pixels beyond 4 standard errors."""
    kwargs = dict(width=48, height=36, spp=256, pass_spp=16, lighting="none", ground=True,
                  clamp=0, aovs=False, progress=False)
    assert_paths_agree(glowing(pile), kwargs, mean=0.02, beyond=0.01, reference_spp=2048)
    # and without the glow, no light at all
    dark = hr.render(hr.SphereSet(pile.centers, pile.radii, pile.colors), **kwargs)
    assert dark.rgb.max() == 0.0


def mixed(pile) -> hr.SphereSet:
    """The pile as matte, glass, metal and glowing spheres in turn."""
    kind = np.arange(len(pile)) % 4
    return hr.SphereSet(pile.centers, pile.radii, pile.colors,
                        np.where((kind == 3)[:, None], 3 * pile.colors, 0),
                        roughness=np.where(kind == 0, 1.0, np.where(kind == 2, 0.25, 0.05)),
                        metallic=(kind == 2).astype(float), transmission=(kind == 1).astype(float))


def test_material_values_are_checked(pile):
    with pytest.raises(InputError, match="300 spheres, 3 roughness values"):
        hr.SphereSet(pile.centers, pile.radii, pile.colors, roughness=[0.1, 0.2, 0.3])
    with pytest.raises(InputError, match="spheres: sphere 0: transmission outside \\[0, 1\\]"):
        hr.SphereSet(pile.centers, pile.radii, pile.colors,
                     transmission=np.full(len(pile), 1.5)).validate()


def test_matte_glass_metal_and_glowing_spheres_agree_on_both_paths(pile):
    """One image of all four, lit by the glowing ones alone: the fast path's one
    principled BSDF reads each sphere's parameters by its index, the reference path gives
    each sphere its own. Measured at 48x36, 256 spp: means within 0.2 %, no pixel beyond
    4 standard errors. (Under a lamp too as many glowing spheres as here make the reference
    path share its shadow rays among 75 lights: the noise is then heavy-tailed, and 16
    passes underestimate it; at 4096 spp the paths agree there as well.)"""
    spheres = mixed(pile)
    kwargs = dict(width=48, height=36, spp=256, pass_spp=16, lighting="none", ground=True,
                  clamp=0, aovs=False, progress=False)
    fast = assert_paths_agree(spheres, kwargs, mean=0.02, beyond=0.005, reference_spp=2048)
    # the parameters matter: all matte is another image
    matte = hr.SphereSet(spheres.centers, spheres.radii, spheres.colors, spheres.emission)
    assert np.abs(hr.render(matte, **kwargs).rgb - fast.rgb).mean() > 0.05 * fast.rgb.mean()


def presets_and_opacity(pile) -> hr.SphereSet:
    """The pile in the six presets by index in turn, every second one not glass seen
    through (opacity 0.35)."""
    kind = np.arange(len(pile)) % 6
    see_through = (kind % 2 == 0) & (kind != 3)
    return hr.SphereSet(pile.centers, pile.radii, pile.colors, material=kind,
                        opacity=np.where(see_through, 0.35, 1.0))


def test_presets_by_index_and_opacity_agree_on_both_paths(pile):
    """Matte, plastic, metal, glass, paper and principled spheres, some seen through, over
    a transparent background: the fast path's table of BSDFs and random passes agree with
    the reference path's mask per sphere under volpath, in color and in alpha. Measured at
    48x36, 256 spp: means within 0.2 %, alpha within 0.2 %, no pixel beyond 4 standard
    errors."""
    spheres = presets_and_opacity(pile)
    kwargs = dict(width=48, height=36, spp=256, pass_spp=16, ground=False, clamp=0,
                  background="transparent", aovs=False, progress=False)
    fast = hr.render(spheres, backend="fast", **kwargs)
    reference = hr.render(spheres, backend="reference", **kwargs)
    assert (fast.rgb @ LUMINANCE).mean() == pytest.approx((reference.rgb @ LUMINANCE).mean(),
                                                          rel=0.02)
    sigma = np.sqrt(fast.variance + reference.variance + 1e-12)
    assert (np.abs(fast.rgb - reference.rgb) > 4 * sigma).any(axis=-1).mean() < 0.005
    assert fast.alpha.mean() == pytest.approx(reference.alpha.mean(), rel=0.01)
    # the presets matter: all of them matte and opaque is another image
    plain = hr.render(hr.SphereSet(pile.centers, pile.radii, pile.colors), **kwargs)
    assert np.abs(plain.rgb - fast.rgb).mean() > 0.1 * fast.rgb.mean()
    assert plain.alpha.mean() > fast.alpha.mean() + 0.01


def test_opacity_lets_a_share_of_light_and_view_through():
    """One sphere over a floor in the sun: at opacity 1 it renders as without opacities,
    bit for bit; at 0.5 half the rays that meet it see past it (alpha 0.5 over a
    transparent background) and half the sun reaches its shadow; at 0 it is gone."""
    sphere = hr.SphereSet([[0, 1, 0]], [1.0], [[0.8, 0.3, 0.2]])
    kwargs = dict(width=40, height=30, spp=256, lighting="sun", elevation=35, clamp=0,
                  aovs=False, progress=False)
    seen = dict(kwargs, ground=False, background="transparent")
    plain = hr.render(sphere, **seen)
    opaque = hr.render(sphere.replace(opacity=[1.0]), **seen)
    np.testing.assert_array_equal(opaque.rgb, plain.rgb)
    half = hr.render(sphere.replace(opacity=[0.5]), **seen)
    covered = plain.alpha > 0.999
    assert half.alpha[covered].mean() == pytest.approx(0.5, abs=0.03)
    gone = hr.render(sphere.replace(opacity=[0.0]), **seen)
    assert gone.alpha.max() == 0.0
    # its shadow on the floor, where the sphere does not cover the floor: as dark as the
    # sun's share that passes it
    floor = [hr.render(sphere.replace(opacity=[o]), **kwargs).rgb @ LUMINANCE
             for o in (1.0, 0.5, 0.0)]
    dark, middle, bright = floor
    shadow = ~(plain.alpha > 0) & (dark < 0.5 * bright)
    assert shadow.sum() > 20
    passed = (middle[shadow] - dark[shadow]).mean() / (bright[shadow] - dark[shadow]).mean()
    assert passed == pytest.approx(0.5, abs=0.05)


def test_the_reference_path_refuses_glass_seen_through(pile):
    glass = hr.SphereSet(pile.centers[:4], pile.radii[:4], pile.colors[:4],
                         material=[3, 0, 0, 0], opacity=[0.5, 1, 1, 1])
    with pytest.raises(InputError, match="sphere 0: an opacity below 1 on a sphere that "
                                         "transmits \\(glass\\) renders on the fast path only"):
        hr.render(glass, backend="reference", width=8, height=6, spp=1, progress=False)
    assert hr.render(glass, width=8, height=6, spp=4, progress=False).rgb.mean() > 0
