"""Overlays (issue 30): a color legend, a text label of the frame's values, a coordinate
tripod and a scale bar over stills, films and turntables; PNG composited, EXR a layer of its
own; flags, scene tables and errors.

Most checks draw over a made-up image (no render); a few tiny renders (96x72 .. 160x120, 2
samples) check the whole path.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest
from PIL import Image

import holorender as hr
from holorender.app.golden import compare, overlay_difference
from holorender.app.scene import load_scene
from holorender.cli import main
from holorender.core.colors import ColorKey, linear_to_srgb
from holorender.core.config import OverlayOptions, RenderSettings
from holorender.errors import InputError
from holorender.renderer.camera import CameraView
from holorender.renderer.film import display_image, exr_display, read_exr
from holorender.renderer.overlays import DARK, LIGHT, FrameInfo, Ink, Overlay, Overlays, \
    label_text, legend_tile, nice_length, tick_labels, tick_values, tripod_tile

ROOT = Path(__file__).resolve().parents[1]
LJ = ROOT / "scenes" / "lj.dump"
PDB = ROOT / "scenes" / "4e43.pdb.gz"
TINY = dict(width=160, height=120, spp=2, max_depth=2)
FRONT = CameraView((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0), 10.0)
DARK_INK = Ink(DARK, LIGHT)


def image(width=200, height=100, value=1.0, alpha=None, view=FRONT):
    """A made-up render result: a flat image of linear ``value``."""
    return SimpleNamespace(rgb=np.full((height, width, 3), value, np.float32), alpha=alpha,
                           exposure=0.0, view=view)


def drawn(options: dict, info: FrameInfo | None = None, result=None,
          settings=RenderSettings(projection="orthographic")) -> Overlay:
    return Overlays(OverlayOptions(**options), settings, info or INFO).draw(result or image())


KEY = ColorKey("charge", "viridis", (-1.0, 3.0))
INFO = FrameInfo({"name": "lj", "spheres": 10, "frame": 2, "frames": 5, "atoms": 10,
                  "timestep": 50, "time": 0.25, "energy": -3.5}, KEY, "Å", "lj.dump[2]")


def changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(H, W) bool: the pixels that differ."""
    return np.any(a != b, axis=-1)


def box(mask: np.ndarray) -> tuple[int, int, int, int]:
    """(top, left, bottom, right) of the True pixels, inclusive."""
    rows, columns = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
    return rows[0], columns[0], rows[-1], columns[-1]


# --------------------------------------------------------------------------- labels
def test_a_label_fills_the_frames_values_with_their_format_specs():
    assert label_text("step {timestep}", INFO) == "step 50"
    assert label_text("t = {time:.1f} ps, E = {energy:+.2e}", INFO) == "t = 0.2 ps, E = -3.50e+00"
    assert label_text("{name!r} {frame}/{frames} {{braces}}", INFO) == "'lj' 2/5 {braces}"
    assert label_text("no fields at all", INFO) == "no fields at all"


@pytest.mark.parametrize("text, says", [
    ("step {timestp}", "lj.dump[2]: label: no value 'timestp' in {timestp} (the source has: "
                       "atoms, energy, frame, frames, name, spheres, time, timestep)"),
    ("{time:.1q}", "label: {time:.1q}: Unknown format code 'q'"),
    ("{name:.2f}", "label: {name:.2f}: Unknown format code 'f' for object of type 'str' "
                   "(name is 'lj'; the source has: atoms, energy"),
])
def test_an_unknown_name_or_a_bad_spec_is_one_line_naming_the_names(text, says):
    with pytest.raises(InputError) as caught:
        label_text(text, INFO)
    assert says in str(caught.value) and "\n" not in str(caught.value)


@pytest.mark.parametrize("text", ["{", "step {timestep", "x {} y", "{0}", "", "{timestep!x}"])
def test_a_label_that_is_no_format_string_is_refused_as_it_is_given(text):
    with pytest.raises(InputError, match="^label: must be"):
        OverlayOptions(label=text)


def test_a_frames_values_come_from_its_file(tmp_path):
    dump = tmp_path / "time.dump"  # dump_modify time yes, units yes: items before the step
    lines = []
    for k, step in enumerate([0, 100, 200]):
        lines += (["ITEM: UNITS", "lj"] if k == 0 else []) + [
            "ITEM: TIME", f"{step * 0.005:g}", "ITEM: TIMESTEP", str(step),
            "ITEM: NUMBER OF ATOMS", "2", "ITEM: BOX BOUNDS pp pp pp", "0 4", "0 4", "0 4",
            "ITEM: ATOMS id type x y z", f"1 1 {1 + k * 0.1} 1 1 ", "2 2 3 3 3 "]
    dump.write_text("\n".join(lines) + "\n")
    _, _, info = load_scene(dump, frame=-1).loaded()
    assert info.values["timestep"] == 200 and info.values["time"] == pytest.approx(1.0)
    assert info.values["frame"] == 2 and info.values["frames"] == 3
    assert info.values["units"] == "lj" and info.unit == "σ"  # the scale bar's
    frames = hr.load_scene(dump).frames()
    assert [f.positions[0, 0] for f in frames] == pytest.approx([1.0, 1.1, 1.2])

    xyz = tmp_path / "hot.extxyz"
    xyz.write_text('2\nLattice="4 0 0 0 4 0 0 0 4" Properties=species:S:1:pos:R:3 time=1.5 '
                   'energy=-3.25 config=hot pbc="T T T"\nCu 0 0 0\nCu 2 2 2\n')
    _, _, info = load_scene(xyz).loaded()
    assert {k: info.values[k] for k in ("time", "energy", "config")} == \
        {"time": 1.5, "energy": -3.25, "config": "hot"}
    assert info.unit == "Å"

    pytest.importorskip("MDAnalysis")
    scene = load_scene(ROOT / "scenes" / "water-film.toml", frame=3)
    _, _, info = scene.loaded(lambda message: None)
    assert info.values["time"] == pytest.approx(4.0, abs=1e-3)  # ps, MDAnalysis' ts.time
    assert info.values["timestep"] == 4  # the DCD's step


# --------------------------------------------------------------------------- placing
def test_each_overlay_changes_its_corner_alone_and_the_rest_stays_byte_for_byte():
    base = image(240, 160, 0.8)
    plain = display_image(base.rgb)
    plain = np.asarray(plain)
    corners = {"legend": ({"legend": True}, "top-right"),
               "label": ({"label": "step {timestep}"}, "top-left"),
               "tripod": ({"tripod": True}, "bottom-left"),
               "scale_bar": ({"scale_bar": True}, "bottom-right")}
    for kind, (options, corner) in corners.items():
        overlay = drawn({**options, f"{kind}_size": 0.2}, result=base)
        over = np.asarray(display_image(base.rgb, overlay=overlay))
        moved = changed(over, plain)
        top, left, bottom, right = box(moved)
        (_, x, y, pixels), = overlay.tiles
        assert top >= y and left >= x and bottom < y + pixels.shape[0] \
            and right < x + pixels.shape[1], kind  # inside its tile
        vertical, horizontal = corner.split("-")
        margin = round(0.02 * 160)
        h, w = pixels.shape[:2]
        assert (y == margin) if vertical == "top" else (y + h == 160 - margin), kind
        assert (x == margin) if horizontal == "left" else (x + w == 240 - margin), kind
        assert moved.sum() > 30, kind
        outside = np.ones(moved.shape, bool)
        outside[y:y + pixels.shape[0], x:x + pixels.shape[1]] = False
        assert np.array_equal(over[outside], plain[outside]), kind


def test_overlays_of_one_corner_stack_with_a_gap_and_keep_the_margin():
    overlay = drawn({"legend": True, "label": "step {timestep}", "legend_corner": "top-left",
                     "overlay_margin": 0.05}, result=image(300, 200))
    (k1, x1, y1, p1), (k2, x2, y2, p2) = overlay.tiles
    assert (k1, k2) == ("legend", "label") and x1 == x2 == 10 and y1 == 10
    assert y2 >= y1 + p1.shape[0] + 1  # below the legend, apart


def test_the_ink_is_dark_on_light_pixels_and_light_on_dark_ones_and_stays_legible():
    for value, ink in ((0.9, DARK), (0.01, LIGHT)):
        overlay = drawn({"label": "step {timestep}", "label_size": 0.2},
                        result=image(value=value))
        pixels = overlay.tiles[0][3]
        solid = pixels[pixels[..., 3] == 255, :3].astype(int)
        colors = {tuple(c) for c in solid}
        assert tuple(round(255 * c) for c in ink) in colors
        halo = tuple(round(255 * c) for c in (LIGHT if ink == DARK else DARK))
        assert halo in colors  # the halo keeps it legible over anything
    transparent = image(value=0.0, alpha=np.zeros((100, 200), np.float32))
    pixels = drawn({"label": "x", "label_size": 0.2}, result=transparent).tiles[0][3]
    assert pixels[pixels[..., 3] == 255, :3].min() < 40  # a page shows through: dark ink


def test_a_given_overlay_color_is_used_and_the_same_inputs_give_the_same_pixels():
    options = {"label": "step {timestep}", "label_size": 0.2, "overlay_color": "1,0,0",
               "tripod": True}
    first, again = drawn(options), drawn(options)
    for (_, _, _, a), (_, _, _, b) in zip(first.tiles, again.tiles):
        assert np.array_equal(a, b)
    text = first.tiles[0][3]
    assert (text[text[..., 3] == 255][:, :3] == [255, 0, 0]).all(axis=1).any()


# --------------------------------------------------------------------------- legends
def test_the_legends_bar_is_the_colormap_over_its_range_at_its_ticks():
    length = 200
    pixels, layout = legend_tile(KEY, length, DARK_INK)
    x0, y0, x1, y1 = layout.bar
    assert y1 - y0 == length and x1 > x0
    values = [value for value, _ in layout.ticks]
    assert values == list(tick_values(KEY.span)) == [-1.0, 0.0, 1.0, 2.0, 3.0]
    cmap = matplotlib.colormaps["viridis"]
    lo, hi = KEY.span
    for value, y in layout.ticks:
        row = int(np.clip(round(y), y0, y1 - 1))
        want = np.asarray(cmap((value - lo) / (hi - lo)))[:3] * 255
        got = pixels[row, (x0 + x1) // 2, :3].astype(float)
        assert np.abs(got - want).max() <= 3, (value, got, want)
    # the ends: the colormap's ends, high values at the top
    assert np.abs(pixels[y0, x0, :3] - np.asarray(cmap(1.0))[:3] * 255).max() <= 3
    assert np.abs(pixels[y1 - 1, x0, :3] - np.asarray(cmap(0.0))[:3] * 255).max() <= 3
    # a tick mark beside the bar at each tick
    for _, y in layout.ticks:
        assert pixels[int(round(y)), x1 + 1, 3] > 0


def test_tick_values_are_round_inside_the_range_and_their_text_as_precise_as_their_step():
    for span in ((7.85, 67.92), (-0.013, 0.021), (1e6, 3.3e6), (0.0, 1.0), (5.0, 5.2)):
        ticks = tick_values(span)
        assert len(ticks) >= 2 and ticks.min() >= span[0] - 1e-9 and ticks.max() <= span[1] + 1e-9
        step = np.diff(ticks)
        assert np.allclose(step, step[0])
    assert tick_labels(np.array([0.0, 0.5, 1.0])) == ["0.0", "0.5", "1.0"]
    assert tick_labels(np.array([-0.01, 0.0, 0.01])) == ["-0.01", "0.00", "0.01"]
    assert tick_labels(np.array([10.0, 20.0, 30.0])) == ["10", "20", "30"]
    assert tick_labels(np.array([1e6, 2e6])) == ["1e+06", "2e+06"]


def test_a_property_legend_has_the_range_the_atoms_were_colored_over():
    scene = load_scene(PDB, hide="water", atom_color_by="b_factor", legend=True, **TINY)
    spheres, _, info = scene.loaded(lambda message: None)
    frame = scene.frames()[0]
    b = frame.properties["b_factor"][~np.isin(frame.labels["residue"], ["HOH"])]
    assert info.key.by == "b_factor" and info.key.colormap == "coolwarm"
    assert info.key.span == pytest.approx((b.min(), b.max()))
    given = load_scene(PDB, atom_color_by="b_factor", atom_color_range="0,100").loaded()[2]
    assert given.key.span == (0.0, 100.0)


def test_a_key_of_types_or_elements_has_each_ones_color_as_its_spheres_have_it():
    scene = load_scene(LJ, legend=True, atom_colors="2=0.9,0.5,0.1", **TINY)
    spheres, _, info = scene.loaded()
    atoms = scene.frames()[0]
    assert info.key.by == "type" and [n for n, _ in info.key.entries] == ["1", "2"]
    for name, rgb in info.key.entries:
        first = int(np.flatnonzero(atoms.types == name)[0])
        assert np.allclose(spheres.colors[first], rgb, atol=1e-6)
    assert dict(info.key.entries)["2"] == pytest.approx((0.9, 0.5, 0.1))
    # drawn: each entry's swatch shows its sRGB color
    pixels, _ = legend_tile(info.key, 120, DARK_INK)
    for _, rgb in info.key.entries:
        want = np.round(linear_to_srgb(np.asarray(rgb)) * 255)
        assert (np.abs(pixels[..., :3].astype(float) - want).max(-1) <= 1).sum() > 20
    elements = load_scene(PDB, hide="water").loaded()[2].key
    assert [n for n, _ in elements.entries] == ["C", "N", "O", "S"]  # by atomic number


def test_a_legend_of_spheres_whose_colors_mean_nothing_is_refused():
    with pytest.raises(InputError, match="legend: these spheres' colors have no key"):
        hr.render(ROOT / "scenes" / "atoms.scf", legend=True, progress=False, **TINY)


# --------------------------------------------------------------------------- tripods
def view_of(**settings) -> CameraView:
    return hr.render(ROOT / "scenes" / "atoms.scf", progress=False, width=8, height=6,
                     spp=1, max_depth=1, **settings).view


def test_the_tripod_shows_where_the_datas_axes_point_in_known_views():
    front = view_of(standard_view="front").axes()
    assert np.allclose(front, np.eye(3), atol=1e-6)  # x right, y up, z at the viewer
    top = view_of(standard_view="top").axes()  # looking down y: x right, z down the image
    assert np.allclose(top[0], [1, 0, 0], atol=1e-6) and np.allclose(top[2], [0, -1, 0],
                                                                     atol=1e-6)
    right = view_of(standard_view="right").axes()  # from +x: z points left, x at the viewer
    assert np.allclose(right[2], [-1, 0, 0], atol=1e-6) and np.allclose(right[0], [0, 0, 1],
                                                                        atol=1e-6)
    z_up = view_of(standard_view="front", up="z").axes()  # the data's z is up
    assert np.allclose(z_up[2], [0, 1, 0], atol=1e-6) and np.allclose(z_up[0], [1, 0, 0],
                                                                      atol=1e-6)


def test_the_tripods_x_arrow_points_right_where_the_image_shows_plus_x():
    spheres = hr.SphereSet(np.array([[0.0, 0, 0], [1.0, 0, 0]]), np.array([0.2, 0.2]),
                           np.array([[0.5, 0.5, 0.5], [1.0, 0.0, 0.0]]))
    result = hr.render(spheres, standard_view="front", tripod=True, tripod_size=0.4,
                       progress=False, width=120, height=90, spp=2, max_depth=2)
    red = result.rgb[..., 0] > 2 * result.rgb[..., 1] + 0.05
    assert np.flatnonzero(red.any(0)).mean() > 60  # the +x sphere is on the right
    (_, x, y, pixels), = result.overlay.tiles
    centre = pixels.shape[0] / 2  # (the tile is square, the arrows start at its centre)

    def seen(color):  # rows and columns of an arrow's pixels
        rgb = np.array(matplotlib.colors.to_rgb(color)) * 255
        return np.nonzero((np.abs(pixels[..., :3] - rgb).max(-1) < 30) & (pixels[..., 3] > 200))

    rows, columns = seen("#d62728")  # x, red: to the right, level
    assert columns.mean() > centre + 5 and abs(rows.mean() - centre) < 4
    rows, columns = seen("#2ca02c")  # y, green: up (rows count down)
    assert rows.mean() < centre - 5 and abs(columns.mean() - centre) < 4


def test_a_spinning_turntables_tripod_turns_with_its_spheres():
    from holorender.anim.orbit import Turntable

    spheres = hr.SphereSet(np.zeros((1, 3)), np.ones(1), np.ones((1, 3)) * 0.5)
    table = Turntable(spheres, RenderSettings(width=8, height=6, spp=1, standard_view="front"),
                      4, spin=True)
    table.pose(1)  # a quarter turn of the spheres
    axes = table.camera_view(1).axes()
    assert np.allclose(np.abs(axes[0]), [0, 0, 1], atol=1e-6)  # x now along the view
    assert np.allclose(np.abs(axes[2]), [1, 0, 0], atol=1e-6)  # z across it
    orbit = Turntable(spheres, RenderSettings(width=8, height=6, spp=1, standard_view="front"),
                      4)
    orbit.pose(1)
    assert np.allclose(np.abs(orbit.camera_view(1).axes()[0]), [0, 0, 1], atol=1e-6)


def test_a_tripod_tile_keeps_its_size_whatever_the_directions():
    a = tripod_tile(np.eye(3), 40, DARK_INK)
    b = tripod_tile(np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float), 40, DARK_INK)
    assert a.shape == b.shape


# --------------------------------------------------------------------------- scale bars
def test_nice_lengths_are_one_two_or_five_times_a_power_of_ten():
    assert [nice_length(v) for v in (4, 1, 9.9, 0.03, 250, 10)] == \
        pytest.approx([2, 1, 5, 0.02, 200, 10])


def bar_length(overlay: Overlay) -> int:
    """The longest run of the ink's pixels in a row of the scale bar's tile."""
    pixels = overlay.tiles[0][3]
    ink = (np.abs(pixels[..., :3].astype(int) - 0).max(-1) <= 1) & (pixels[..., 3] == 255)
    return int(ink.sum(axis=1).max())


def test_the_scale_bar_is_its_length_at_the_orthographic_scale():
    # 100 pixels high for 10 units: 10 pixels a unit; a fifth of 200 pixels is 4 units -> 2
    overlay = drawn({"scale_bar": True, "overlay_color": "0,0,0"})
    assert bar_length(overlay) == 20
    overlay = drawn({"scale_bar": True, "overlay_color": "0,0,0", "scale_bar_length": 3.5})
    assert bar_length(overlay) == 35
    wide = image(200, 100, view=dataclasses.replace(FRONT, view_height=2.5))  # 40 px a unit
    assert bar_length(drawn({"scale_bar": True, "overlay_color": "0,0,0"}, result=wide)) == 40
    # 20 units across: a bar of 15 fits, one of 21 (or 1e30: a tile as wide) is refused
    assert bar_length(drawn({"scale_bar": True, "overlay_color": "0,0,0",
                             "scale_bar_length": 15})) == 150
    for length in (21, 1e30):
        with pytest.raises(InputError, match=r"^scale_bar_length: .* is longer than the view "
                                             r"is wide \(20 across\)$"):
            drawn({"scale_bar": True, "scale_bar_length": length})


def test_a_rendered_scale_bar_matches_the_views_height():
    result = hr.render(ROOT / "scenes" / "atoms.scf", projection="orthographic",
                       view_height=8, scale_bar=True, overlay_color="0,0,0", progress=False,
                       **TINY)
    assert result.view.view_height == pytest.approx(8)
    assert bar_length(result.overlay) == round(nice_length(0.2 * 160 / 15) * 15)  # 15 px a unit


def test_a_scale_bar_in_perspective_is_refused_in_one_line():
    with pytest.raises(InputError, match="scale_bar: a scale bar needs an orthographic camera"):
        load_scene(LJ, scale_bar=True)
    with pytest.raises(InputError, match="a scale bar needs an orthographic camera"):
        load_scene(LJ, scale_bar=True, projection="orthographic").replace(
            projection="perspective")


# --------------------------------------------------------------------------- files
def test_an_exr_keeps_its_beauty_and_carries_the_overlay_as_a_layer(tmp_path):
    scene = dict(frame=2, label="step {timestep}", legend=True, label_size=0.1,
                 progress=False, **TINY)
    result = hr.render(LJ, **scene)
    plain = hr.render(LJ, **{k: v for k, v in scene.items() if k not in ("label", "legend",
                                                                          "label_size")})
    assert np.array_equal(result.rgb, plain.rgb) and plain.overlay is None
    result.save(tmp_path / "a.exr")
    result.save(tmp_path / "a.png")
    layers = read_exr(tmp_path / "a.exr")
    assert np.array_equal(layers["rgb"], plain.rgb)  # the beauty image as rendered
    layer = layers["overlay"]
    assert layer.shape == (120, 160, 4) and np.array_equal(layer, result.overlay.layer())
    assert np.all(layer[..., :3] <= layer[..., 3:] + 1e-6)  # premultiplied
    with Image.open(tmp_path / "a.png") as png:
        png = np.asarray(png)
    assert np.abs(exr_display(layers).astype(int) - png).max() <= 1  # the PNG, from the EXR
    drawn_ = layer[..., 3] > 0
    assert drawn_[:30, :60].any() and drawn_[:40, -40:].any() and not drawn_[60:].any()


def test_a_transparent_png_gets_the_overlay_over_its_alpha():
    alpha = np.zeros((100, 200), np.float32)
    alpha[:, 100:] = 1
    base = image(value=0.5, alpha=alpha)
    base.rgb *= alpha[..., None]
    overlay = drawn({"label": "step {timestep}", "label_size": 0.2}, result=base)
    plain = np.asarray(display_image(base.rgb, alpha))
    over = np.asarray(display_image(base.rgb, alpha, overlay=overlay))
    moved = changed(over, plain)
    assert moved.any() and (over[moved, 3] > 0).all()
    (_, x, y, pixels), = overlay.tiles
    outside = np.ones(moved.shape, bool)
    outside[y:y + pixels.shape[0], x:x + pixels.shape[1]] = False
    assert np.array_equal(over[outside], plain[outside])


def test_an_overlay_layer_round_trips_to_its_8_bit_pixels():
    overlay = drawn({"label": "step {timestep}", "legend": True, "tripod": True})
    back = Overlay.of_layer(overlay.layer())
    base = np.full((100, 200, 3), 90, np.uint8)
    assert np.abs(back.over(base).astype(int) - overlay.over(base)).max() <= 1


def test_the_golden_check_compares_the_overlay_layer():
    rgb = np.full((100, 200, 3), 0.5, np.float32)
    one = drawn({"label": "step {timestep}", "label_size": 0.15}).layer()
    other = drawn({"label": "step {timestep}", "label_size": 0.15},
                  info=dataclasses.replace(INFO, values={**INFO.values, "timestep": 75})).layer()
    assert overlay_difference(one, one) == 0.0
    assert overlay_difference(other, one) > 0.05
    same = compare(rgb, rgb, new_overlay=one, golden_overlay=one)
    assert same.passed and same.overlay == 0.0 and "overlay 0.00 %" in same.figures()
    moved = compare(rgb, rgb, new_overlay=other, golden_overlay=one)
    assert moved.failed == ["overlay"]
    missing = compare(rgb, rgb, new_overlay=one)
    assert missing.failed == ["overlay"] and "the golden has no overlay layer" in missing.figures()
    assert compare(rgb, rgb).overlay is None and "overlay" not in compare(rgb, rgb).figures()


# --------------------------------------------------------------------------- films and turntables
def test_a_films_frames_have_their_own_labels_and_one_legend(tmp_path):
    dump = tmp_path / "charged.dump"
    lines = []
    for k, step in enumerate((0, 10, 20)):
        lines += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", "8",
                  "ITEM: BOX BOUNDS pp pp pp", "0 4", "0 4", "0 4", "ITEM: ATOMS id type x y z q"]
        lines += [f"{i + 1} 1 {i % 2 * 2 + 1} {i // 2 % 2 * 2 + 1} {i // 4 * 2 + 1} "
                  f"{(i - 3.5) * (k + 1):g} " for i in range(8)]
    dump.write_text("\n".join(lines) + "\n")
    run = hr.animate(dump, tmp_path / "frames", label="step {timestep}", legend=True,
                     label_size=0.1, legend_size=0.5, atom_color_by="q", fmt="exr",
                     progress=False, **TINY)
    layers = [read_exr(run.path(k))["overlay"] for k in range(3)]
    left, right = (slice(0, 60), slice(0, 80)), (slice(0, 120), slice(100, 160))
    assert not np.array_equal(layers[0][left], layers[1][left])  # step 0, step 10
    assert np.array_equal(layers[0][right], layers[2][right])  # the film's legend, the same
    from holorender.anim.trajectory import Trajectory, plan_film

    scene = load_scene(dump, legend=True, atom_color_by="q", **TINY)
    plan = plan_film(scene, scene.frames(), range(3))
    film = Trajectory(scene, plan)
    for k in range(3):
        film.render_frame(k)
        assert film.info.key.span == plan.color_range == (-10.5, 10.5)
        assert film.info.values["timestep"] == 10 * k


def test_a_film_with_a_label_it_cannot_fill_stops_before_a_frame_renders(tmp_path):
    with pytest.raises(InputError, match="label: no value 'time'"):
        hr.animate(LJ, tmp_path / "frames", label="t = {time}", progress=False, **TINY)
    assert not list((tmp_path / "frames").glob("frame_*"))


def test_a_turntables_tripod_turns_and_its_video_shows_the_overlay(tmp_path):
    run = hr.turntable(ROOT / "scenes" / "atoms.scf", tmp_path / "t", frames=4, tripod=True,
                       tripod_size=0.3, fmt="exr", video=tmp_path / "t.gif", progress=False,
                       width=64, height=48, spp=1, max_depth=1)
    first, second = (read_exr(run.path(k))["overlay"] for k in (0, 1))
    assert not np.array_equal(first, second)
    from holorender.anim.video import video_frame

    frame = video_frame(run.path(0))
    assert np.abs(frame.astype(int) - exr_display(read_exr(run.path(0)))[..., :3]).max() <= 1
    assert (tmp_path / "t.gif").is_file()


# a camera at (0, 0, 6) before a black sphere of radius 3 at x = -3 (the left half of the
# image: a light label over it) and the other, far behind, at +3 (the top left corner is
# the white background there: a dark label); a turntable of 180 degrees swaps them
DARK_LEFT = dict(label="{name}", background=(1, 1, 1), ground=False, width=64, height=48,
                 spp=1, max_depth=1, progress=False)


def test_a_turntables_automatic_ink_is_its_first_frames_whichever_frames_it_renders(tmp_path):
    spheres = tmp_path / "two.scf"
    spheres.write_text("-3 0 0 3 0 0 0\n3 0 0 0.1 1 1 1\n")
    orbit = dict(frames=2, degrees=180, azimuth=0, elevation=0, distance=6, **DARK_LEFT)
    whole = hr.turntable(spheres, tmp_path / "whole", **orbit)
    alone = hr.turntable(spheres, tmp_path / "alone", frames_range="1:2", **orbit)
    assert alone.rendered == [1]
    with Image.open(whole.path(1)) as a, Image.open(alone.path(1)) as b:
        assert np.array_equal(np.asarray(a), np.asarray(b))


def test_a_resumed_films_automatic_ink_is_its_first_frames(tmp_path):
    xyz = tmp_path / "two.xyz"
    xyz.write_text("".join("2\nProperties=species:S:1:pos:R:3\n" f"H {a} 0 0\nH {-a} 0 -100\n"
                           for a in (-3, 3)))
    film = dict(look_from=(0, 0, 6), look_at=(0, 0, 0), atom_radius=3, atom_colors="H=0,0,0",
                **DARK_LEFT)
    run = hr.animate(xyz, tmp_path / "film", **film)
    with Image.open(run.path(1)) as image:
        whole = np.asarray(image)
    run.path(1).unlink()
    run = hr.animate(xyz, tmp_path / "film", resume=True, **film)
    assert run.rendered == [1] and run.skipped == [0]
    with Image.open(run.path(1)) as image:
        assert np.array_equal(np.asarray(image), whole)


# --------------------------------------------------------------------------- flags and tables
def cli(capsys, *args) -> tuple[int, str]:
    """``holorender ARGS`` in this process: its exit status and what it said on stderr."""
    capsys.readouterr()
    status = main([str(a) for a in args])
    return status, capsys.readouterr().err


def test_flags_draw_the_overlays_and_bad_ones_exit_2_in_one_line(tmp_path, capsys):
    out, plain = tmp_path / "lj.png", tmp_path / "plain.png"
    size = ["--frame", "2", "--width", 160, "--height", 120, "--spp", 2, "-q"]
    status, said = cli(capsys, "render", LJ, *size, "--label", "step {timestep}",
                       "--label-size", "0.1", "--legend", "-o", out)
    assert status == 0, said
    assert cli(capsys, "render", LJ, *size, "-o", plain)[0] == 0
    with Image.open(out) as a, Image.open(plain) as b:
        moved = changed(np.asarray(a), np.asarray(b))
    assert moved[:30, :80].any() and moved[:50, 100:].any() and not moved[70:].any()
    for args, says in (
            (["--label", "{nope}"], "label: no value 'nope' in {nope} (the source has: atoms, "),
            (["--label", "{"], "--label: must be a text with {name}"),
            (["--legend-corner", "middle"], "--legend-corner: must be one of top-left, top, "),
            (["--label-size", "2"], "--label-size: must be a share of the image height"),
            (["--scale-bar"], "--scale-bar: a scale bar needs an orthographic camera"),
            (["--overlay-color", "bright"], "--overlay-color: must be auto")):
        status, said = cli(capsys, "render", LJ, *args, "-o", tmp_path / "x.png")
        assert status == 2, (args, said)
        assert says in said and len(said.strip().splitlines()) == 1, said
    assert not (tmp_path / "x.png").exists()


def test_a_scene_files_overlays_table(tmp_path, capsys):
    toml = tmp_path / "lj.toml"
    toml.write_text(f'source = "{LJ.as_posix()}"\nprojection = "orthographic"\n'
                    '[overlays]\nlabel = "step {timestep}"\nscale_bar = true\n'
                    'scale_bar_corner = "bottom"\n')
    scene = load_scene(toml)
    assert scene.overlays.label == "step {timestep}" and scene.overlays.scale_bar
    assert load_scene(toml, scale_bar=False).overlays.scale_bar is False  # a flag wins
    toml.write_text(f'source = "{LJ.as_posix()}"\n[overlays]\nlegnd = true\n')
    with pytest.raises(InputError, match="unknown overlays setting 'legnd'"):
        load_scene(toml)
    toml.write_text(f'source = "{LJ.as_posix()}"\n[overlays]\nscale_bar = true\n')
    with pytest.raises(InputError, match=r"lj.toml: \[overlays\] scale_bar: a scale bar needs"):
        load_scene(toml)
    # the command line's flags not given (None) leave the file's key its name
    status, said = cli(capsys, "render", toml, "-o", tmp_path / "x.png")
    assert status == 2 and "lj.toml: [overlays] scale_bar: a scale bar needs" in said, said
    assert not (tmp_path / "x.png").exists()


def test_a_figures_images_carry_their_overlays_into_its_grid(tmp_path):
    batch = hr.figure([LJ, ROOT / "scenes" / "cu_hot.extxyz"], out_dir=tmp_path, fmt="exr",
                      grid=tmp_path / "grid.png", label="{name}", label_size=0.15,
                      progress=False, **TINY)
    assert len(batch.saved) == 2 and batch.grid is not None
    for still, result in batch.saved:
        assert [kind for kind, *_ in result.overlay.tiles] == ["label"]
        assert "overlay" in read_exr(still.output)
    with Image.open(batch.grid) as grid:
        pixels = np.asarray(grid.convert("RGB"))
    first = exr_display(read_exr(batch.saved[0][0].output))[..., :3]
    h, w = first.shape[:2]
    cell = pixels[8:8 + h, 8:8 + w]  # the first tile, 8 pixels in (save_grid's pad)
    assert np.array_equal(cell, first)
