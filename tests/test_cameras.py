"""Tests of the cameras: the orthographic projection (framing, its height, one scale for a
figure, turntables), depth of field (what is sharp, the auto focus, determinism), the
standard views (where each puts the data's axes, y-up and z-up) and the one-line errors
of bad values. The agreement of the two paths through these cameras and the orthographic
depth layer are in test_render.py; the viewer's side in test_view.py.

Images are small (48x36 .. 96x72) and samples few; every test asserts on pixels.
"""

import math

import numpy as np
import pytest
from PIL import Image

import holorender as hr
from holorender.anim.orbit import Turntable, frame_seed
from holorender.cli import main
from holorender.core.config import STANDARD_VIEWS, RenderSettings
from holorender.core.spheres import SphereSet
from holorender.errors import InputError
from holorender.renderer.camera import camera_pose, standard_direction
from holorender.renderer.passes import Renderer

RED, GREEN, BLUE, WHITE = (0.9, 0.05, 0.05), (0.05, 0.9, 0.05), (0.05, 0.05, 0.9), (0.5,) * 3


def glowing(centers, radii, colors) -> SphereSet:
    """Spheres under the holodeck look are their colors exactly: the pixels say which."""
    return SphereSet(np.asarray(centers, np.float32), np.asarray(radii, np.float32),
                     np.asarray(colors, np.float32))


def render(spheres, **settings):
    settings = {"width": 64, "height": 48, "spp": 4, "look": "holodeck", **settings}
    return hr.render(spheres, RenderSettings(**settings), progress=False, aovs=False)


def mask(rgb, color) -> np.ndarray:
    """Pixels mostly of ``color``'s dominant channel (or grey, for WHITE)."""
    rgb = np.asarray(rgb)
    if color == WHITE:
        return (rgb.min(axis=-1) > 0.2) & (rgb.max(axis=-1) < 1.5 * rgb.min(axis=-1))
    k = int(np.argmax(color))
    others = np.delete(rgb, k, axis=-1)
    return (rgb[..., k] > 0.2) & (rgb[..., k] > 3 * others.max(axis=-1))


def centroid(rgb, color):
    """``(right, up)`` of ``color``'s pixels from the image's center, in pixels, or None."""
    rows, cols = np.nonzero(mask(rgb, color))
    if len(rows) < 4:
        return None
    h, w = rgb.shape[:2]
    return cols.mean() + 0.5 - w / 2, h / 2 - rows.mean() - 0.5


# ----------------------------------------------------------------------------------------
# The orthographic projection
# ----------------------------------------------------------------------------------------

def test_orthographic_spheres_keep_their_size_at_any_distance():
    """Two equal spheres, one 8 units further away: the same size orthographically, the
    far one clearly smaller in perspective (the test can fail)."""
    spheres = glowing([[-1.5, 0, 0], [1.5, 0, -8]], [1.0, 1.0], [RED, GREEN])
    camera = dict(look_from=(0, 0, 6), look_at=(0, 0, -4), spp=16)
    ortho = render(spheres, projection="orthographic", view_height=6.0, **camera).rgb
    near, far = mask(ortho, RED).sum(), mask(ortho, GREEN).sum()
    assert far == pytest.approx(near, rel=0.05) and near > 150
    persp = render(spheres, **camera).rgb
    assert mask(persp, GREEN).sum() < 0.5 * mask(persp, RED).sum()


def test_view_height_sets_the_scale_in_the_data_units():
    """A sphere of radius 1 in a view 4 units high, 48 pixels: 24 pixels across, round
    (the width's scale is the height's), whatever the image's shape."""
    sphere = glowing([[0.3, -0.2, 0]], [1.0], [WHITE])
    for width in (64, 36):
        rgb = render(sphere, projection="orthographic", view_height=4.0, width=width,
                     height=48, spp=16, look_from=(0.3, -0.2, 5), look_at=(0.3, -0.2, 0)).rgb
        covered = rgb.mean(axis=-1) / 0.5  # each pixel's share of the sphere
        assert covered.sum() == pytest.approx(math.pi * 12 ** 2, rel=0.03)
        assert covered.max(axis=0).sum() == pytest.approx(24, abs=1.0)  # across
        assert covered.max(axis=1).sum() == pytest.approx(24, abs=1.0)  # up


@pytest.mark.parametrize("width, height, azimuth, elevation", [
    (64, 48, 0, 0), (64, 48, 135, 60), (48, 96, 30, 20), (64, 64, 250, -30)])
def test_orthographic_auto_framing_keeps_every_sphere_in_view(pile, width, height, azimuth,
                                                               elevation):
    result = render(pile, look="shaded", background="transparent", width=width,
                    height=height, spp=2, azimuth=azimuth, elevation=elevation,
                    projection="orthographic")
    alpha = result.alpha
    border = np.concatenate([alpha[0], alpha[-1], alpha[:, 0], alpha[:, -1]])
    assert border.max() < 0.01, "spheres cut off by the image border"
    assert alpha.mean() > 0.15, f"the spheres cover only {alpha.mean():.1%} of the image"


def test_an_orthographic_figure_has_one_scale_for_every_tile(tmp_path):
    """A figure's tiles share one view height: the same sphere is as large in the tile
    of its set alone as in the tile of a set four times wider (alone, it fills its
    image)."""
    alone, wide = tmp_path / "alone.scf", tmp_path / "wide.scf"
    alone.write_text("0 0 0 0.5 0.5 0.5 0.5\n")
    wide.write_text("0 0 0 0.5 0.5 0.5 0.5\n4 0 0 0.5 0.9 0.05 0.05\n")
    settings = dict(width=64, height=48, spp=8, look="holodeck", projection="orthographic",
                    standard_view="front")
    batch = hr.figure([alone, wide], out_dir=tmp_path / "figure", grid=tmp_path / "grid.png",
                      **settings)
    assert not batch.failed and batch.grid.exists()
    sizes = [mask(np.asarray(Image.open(tmp_path / "figure" / f"{name}.png").convert("RGB"))
                  / 255.0, WHITE).sum() for name in ("alone", "wide")]
    assert sizes[0] == pytest.approx(sizes[1], rel=0.05) and sizes[0] > 20
    own = mask(render(glowing([[0, 0, 0]], [0.5], [WHITE]), **settings).rgb, WHITE).sum()
    assert own > 3 * sizes[0]


def test_an_orthographic_turntable_orbits_at_one_scale(pile):
    """Every frame of an orthographic orbit keeps the framed height (the pile's coverage
    changes little as it turns), frame 0 is the still of the same seed, the frames
    differ, and a standard view turns too."""
    settings = RenderSettings(width=48, height=36, spp=2, projection="orthographic",
                              background="transparent")
    table = Turntable(pile, settings, frames=4)
    frames = [table.render_frame(i) for i in range(4)]
    still = Renderer(pile, settings).render(seed=frame_seed(settings.seed, 0), progress=False)
    covers = [f.alpha.mean() for f in frames]
    assert max(covers) < 1.3 * min(covers)
    assert not np.array_equal(frames[0].rgb, frames[1].rgb)
    assert np.array_equal(still.rgb, frames[0].rgb)
    front = Turntable(pile, settings.replace(standard_view="front"), frames=4)
    a, b = front.render_frame(0), front.render_frame(1)
    assert not np.array_equal(a.alpha > 0.5, b.alpha > 0.5)
    # from the top an orbit would not move: the spheres spin instead
    with pytest.raises(InputError, match=r"standard_view: a top view .* \(--spin\)"):
        Turntable(pile, settings.replace(standard_view="top"), frames=4)
    top = Turntable(pile, settings.replace(standard_view="top"), frames=4, spin=True)
    assert not np.array_equal(top.render_frame(0).alpha > 0.5, top.render_frame(1).alpha > 0.5)


# ----------------------------------------------------------------------------------------
# Depth of field
# ----------------------------------------------------------------------------------------

# a near red sphere on the left and a far green one on the right, the camera at z = 6
NEAR_FAR = glowing([[-1.2, 0, 0], [3.5, 0, -10]], [0.7, 1.4], [RED, GREEN])
LENS_CAMERA = dict(look_from=(0, 0, 6), look_at=(0, 0, 0), width=96, height=72, spp=64,
                   background="transparent")


def edge_pixels(result, color) -> int:
    """Pixels partly covered by the sphere of ``color``: the wider its blur, the more."""
    share = np.where(mask(result.rgb / np.maximum(result.alpha, 1e-6)[..., None], color),
                     result.alpha, 0)
    return int(((share > 0.05) & (share < 0.95)).sum())


def test_depth_of_field_blurs_what_is_out_of_focus():
    pinhole = render(NEAR_FAR, **LENS_CAMERA)
    near_focus = render(NEAR_FAR, aperture=0.25, focus=5.3, **LENS_CAMERA)
    far_focus = render(NEAR_FAR, aperture=0.25, focus=14.6, **LENS_CAMERA)
    sharp_near, sharp_far = edge_pixels(pinhole, RED), edge_pixels(pinhole, GREEN)
    assert edge_pixels(near_focus, RED) < 1.5 * sharp_near
    assert edge_pixels(near_focus, GREEN) > 3 * sharp_far
    assert edge_pixels(far_focus, GREEN) < 1.5 * sharp_far
    assert edge_pixels(far_focus, RED) > 3 * sharp_near
    # what the lens blurs it keeps: the spheres' light in the image is the pinhole's
    for result in (near_focus, far_focus):
        assert result.alpha.sum() == pytest.approx(pinhole.alpha.sum(), rel=0.03)


def test_auto_focus_is_the_surface_at_the_image_centre_or_the_framed_center():
    """``focus = auto``: the distance to the surface the centre ray meets (the near
    sphere's front, 6 - 0.7 from a camera aimed at its center), or, where that ray meets
    nothing, to the framed center along the view's axis; in the data's units whatever the
    scene's."""
    for backend in ("fast", "reference"):
        settings = RenderSettings(width=32, height=24, spp=1, look="holodeck", aperture=0.1,
                                  backend=backend, look_from=(-1.2, 0, 6), look_at=(-1.2, 0, 0))
        built = Renderer(NEAR_FAR, settings).built
        focus = float(np.asarray(built.params["camera.focus_distance"]).ravel()[0])
        assert focus * built.unit == pytest.approx(6 - 0.7, rel=1e-4), backend
        missing = Renderer(NEAR_FAR, settings.replace(look_at=(-1.2, 5, 0))).built
        focus = float(np.asarray(missing.params["camera.focus_distance"]).ravel()[0])
        forward = np.array([0, 5, -6]) / math.hypot(5, 6)
        expected = (missing.frame_center * missing.unit - [-1.2, 0, 6]) @ forward
        assert focus * missing.unit == pytest.approx(expected, rel=1e-4), backend


def test_a_lens_keeps_the_depth_and_normal_layers():
    """Through a lens the layers are the first hits' still: at the focused sphere's center,
    the distance to its front and a normal facing the camera, as the pinhole's."""
    settings = RenderSettings(width=64, height=48, spp=16, look="holodeck", aperture=0.25,
                              focus="auto", look_from=(-1.2, 0, 6), look_at=(-1.2, 0, 0))
    lens = hr.render(NEAR_FAR, settings, progress=False, aovs=True).aovs
    pinhole = hr.render(NEAR_FAR, settings.replace(aperture=0.0), progress=False,
                        aovs=True).aovs
    assert lens["depth"][24, 32] == pytest.approx(6 - 0.7, rel=2e-3)
    assert lens["depth"][24, 32] == pytest.approx(pinhole["depth"][24, 32], rel=2e-3)
    assert lens["normal"][24, 32] @ [0, 0, 1] > 0.99


def test_the_same_seed_gives_the_same_lens_image():
    settings = dict(LENS_CAMERA, aperture=0.25, focus="auto", spp=8)
    a, b = render(NEAR_FAR, **settings), render(NEAR_FAR, **settings)
    assert np.array_equal(a.rgb, b.rgb)
    assert not np.array_equal(a.rgb, render(NEAR_FAR, seed=3, **settings).rgb)


def test_a_pinhole_draws_no_lens_sample():
    """A lens of radius 0 is the pinhole, bit for bit: the lens takes a dimension of the
    pattern only when there is one (so default renders stay what they were)."""
    settings = dict(LENS_CAMERA, spp=4)
    pinhole = render(NEAR_FAR, **settings)
    assert np.array_equal(pinhole.rgb, render(NEAR_FAR, aperture=0.0, focus=3.0,
                                              **settings).rgb)
    # and a lens of next to no radius frames the view as the pinhole does
    tiny = render(NEAR_FAR, aperture=1e-7, focus=3.0, **settings)
    assert np.abs(tiny.alpha - pinhole.alpha).max() < 1e-3


# ----------------------------------------------------------------------------------------
# Standard views
# ----------------------------------------------------------------------------------------

# a grey sphere at the origin and markers on the data's +x (red), +y (green), +z (blue)
AXES = [[0, 0, 0], [2.5, 0, 0], [0, 2.5, 0], [0, 0, 2.5]]
MARKERS = glowing(AXES, [1.0, 0.4, 0.4, 0.4], [WHITE, RED, GREEN, BLUE])
# where each view shows the markers of y-up data: (right, up) signs, 0 in the middle (in
# front of the grey sphere), None hidden behind it
Y_UP = {"front": {RED: (1, 0), GREEN: (0, 1), BLUE: (0, 0)},
        "back": {RED: (-1, 0), GREEN: (0, 1), BLUE: None},
        "right": {RED: (0, 0), GREEN: (0, 1), BLUE: (-1, 0)},
        "left": {RED: None, GREEN: (0, 1), BLUE: (1, 0)},
        "top": {RED: (1, 0), GREEN: (0, 0), BLUE: (0, -1)},
        "bottom": {RED: (-1, 0), GREEN: None, BLUE: (0, -1)}}
# z-up data as OVITO shows it: front from -y with z up, top from +z with y up
Z_UP = {"front": {RED: (1, 0), GREEN: None, BLUE: (0, 1)},
        "top": {RED: (1, 0), GREEN: (0, 1), BLUE: (0, 0)},
        "right": {RED: (0, 0), GREEN: (1, 0), BLUE: (0, 1)}}


def assert_markers(rgb, expected, label):
    for color, where in expected.items():
        found = centroid(rgb, color)
        if where is None:
            assert found is None, f"{label}: {color} should be hidden"
            continue
        assert found is not None, f"{label}: {color} not seen"
        for got, sign in zip(found, where):
            assert (abs(got) < 2 if sign == 0 else got * sign > 6), (label, color, found)


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_standard_views_put_the_data_axes_where_they_belong(projection):
    for view, expected in Y_UP.items():
        rgb = render(MARKERS, standard_view=view, projection=projection, spp=2,
                     look_at=(0, 0, 0)).rgb
        assert_markers(rgb, expected, f"{view} ({projection})")
    z_up = glowing(AXES, [1.0, 0.4, 0.4, 0.4], [WHITE, RED, GREEN, BLUE])
    for view, expected in Z_UP.items():
        rgb = render(z_up, up="z", standard_view=view, projection=projection, spp=2,
                     look_at=(0, 0, 0)).rgb
        assert_markers(rgb, expected, f"{view} of z-up data ({projection})")


def test_iso_is_the_data_diagonal_and_a_standard_view_wins_over_the_angles():
    for up, camera in (("y", (1, 1, 1)), ("z", (1, 1, -1))):  # z-up data's (1, 1, 1)
        direction = standard_direction("iso", up)
        np.testing.assert_allclose(direction, np.array(camera) / math.sqrt(3))
    settings = RenderSettings(standard_view="iso", azimuth=200, elevation=-40,
                              look_from=(9, 9, 9), look_at=(1, 0, 0), distance=5)
    origin, target = camera_pose(np.zeros(3), 1.0, settings)
    np.testing.assert_allclose(target, [1, 0, 0])
    np.testing.assert_allclose(origin, [1, 0, 0] + 5 * np.ones(3) / math.sqrt(3))
    assert set(STANDARD_VIEWS) == {*Y_UP, "iso"}


def test_a_view_from_below_the_floor_leaves_the_floor_out(pile):
    """The floor would hide everything from below (its underside is black): the bottom
    view renders without it, seeing the spheres against the sky, unless asked for."""
    def black(**settings):
        rgb = render(pile, look="shaded", standard_view="bottom", spp=2, **settings).rgb
        return (rgb.max(axis=-1) < 1e-4).mean()

    assert black() < 0.01
    assert black(ground=True) > 0.9
    # nor does the paper look's shadow catcher hide the spheres from below
    notices = []
    seen = hr.render(pile, RenderSettings(width=64, height=48, spp=2, look="paper",
                                          standard_view="bottom", background="transparent"),
                     progress=False, aovs=False, announce=notices.append)
    assert seen.alpha.mean() > 0.3 and notices == []


# ----------------------------------------------------------------------------------------
# Settings and errors
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("flags, message", [
    (["--aperture", "-0.1"], "--aperture: must be a number >= 0, got -0.1"),
    (["--focus", "-2"], "--focus: must be a distance > 0 in front of the camera, or auto, "
                        "got -2"),
    (["--focus", "near"], "--focus: must be a distance > 0 in front of the camera, or auto, "
                          "got 'near'"),
    (["--view-height", "0"], "--view-height: must be a number > 0, got 0"),
    (["--projection", "fisheye"], "--projection: must be one of perspective, orthographic, "
                                  "got 'fisheye'"),
    (["--standard-view", "side"], "--standard-view: must be one of top, bottom, front, "),
    (["--projection", "orthographic", "--aperture", "0.1"],
     "aperture: depth of field needs the perspective projection; projection is orthographic"),
])
def test_bad_camera_flags_are_one_line_and_status_2(tmp_path, capsys, flags, message):
    scf = tmp_path / "one.scf"
    scf.write_text("0 0 0 1 0.5 0.5 0.5\n")
    assert main(["render", str(scf), "-o", str(tmp_path / "x.png"), *flags]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], lines
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("line, message", [
    ("aperture = -1", "aperture: must be a number >= 0, got -1"),
    ("focus = 0", "focus: must be a distance > 0 in front of the camera, or auto, got 0"),
    ("view_height = 0", "view_height: must be a number > 0, got 0"),
    ('standard_view = "above"', "standard_view: must be one of top, "),
])
def test_bad_camera_keys_of_a_scene_file_name_the_file_and_key(tmp_path, line, message):
    (tmp_path / "one.scf").write_text("0 0 0 1 0.5 0.5 0.5\n")
    scene = tmp_path / "cam.toml"
    scene.write_text(f'source = "one.scf"\n{line}\n')
    with pytest.raises(InputError) as error:
        hr.load_scene(scene)
    assert str(error.value).startswith(f"{scene}: {message}")


def test_a_scene_file_and_the_command_line_set_the_camera(tmp_path, capsys):
    (tmp_path / "one.scf").write_text("0 0 0 1 0.5 0.5 0.5\n0 2 0 0.5 0.9 0.1 0.1\n")
    scene = tmp_path / "cam.toml"
    scene.write_text('source = "one.scf"\nprojection = "orthographic"\nview_height = 8\n'
                     'standard_view = "top"\nfocus = "auto"\n')
    settings = hr.load_scene(scene, aperture=0.0).settings
    assert (settings.projection, settings.view_height, settings.standard_view,
            settings.focus) == ("orthographic", 8.0, "top", "auto")
    out = tmp_path / "cam.png"
    assert main(["render", str(scene), "-o", str(out), "--width", "32", "--height", "24",
                 "--spp", "2", "--view-height", "4", "--quiet"]) == 0
    assert out.exists()


def test_help_shows_each_camera_flag_with_an_example(capsys):
    with pytest.raises(SystemExit):
        main(["render", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    for example in ("--projection orthographic", "--view-height 12", "--aperture 0.05",
                    "--focus 4.5", "--standard-view top"):
        assert f"e.g. {example}" in out, example
