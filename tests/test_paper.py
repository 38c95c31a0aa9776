"""The paper look (white backdrop, soft shadow, glossy spheres), one camera for a batch
(``frame_to`` / ``common_frame``), and grids of images (``tile``, ``save_grid``, ``--grid``).

Renders are 64x48 at 8 samples per pixel; every check is a robust pixel statistic.
"""

import numpy as np
import pytest
from PIL import Image

from holorender.app.figure import common_frame, save_grid, tile
from holorender.app.stills import figure
from holorender.core.config import RenderSettings
from holorender.core.spheres import SphereSet
from holorender.errors import InputError
from holorender.formats import save_spheres
from holorender.renderer.passes import catcher_alpha, render

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
RED = [0.8, 0.1, 0.1]
BLUE = [0.1, 0.2, 0.8]


def rendered(spheres, aovs=False, **settings):
    settings.setdefault("width", 64)
    settings.setdefault("height", 48)
    settings.setdefault("spp", 8)
    return render(spheres, RenderSettings(**settings), progress=False, aovs=aovs)


def one_sphere(color=RED):
    """A sphere of radius 1 resting on the plane y = 0."""
    return SphereSet(np.array([[0, 1, 0]], np.float32), np.ones(1, np.float32),
                     np.array([color], np.float32))


def test_paper_background_is_white():
    result = rendered(one_sphere(), look="paper")
    assert result.alpha is None
    lum = result.rgb @ LUMINANCE
    # the top rows (the far floor and beyond) and the four corners: the white backdrop
    assert np.median(lum[:4]) > 0.95
    for corner in (lum[:6, :8], lum[:6, -8:], lum[-6:, :8], lum[-6:, -8:]):
        assert np.median(corner) > 0.9, corner


def test_paper_shadow_under_the_sphere():
    result = rendered(one_sphere(), aovs=True, look="paper", spp=16)
    lum = result.rgb @ LUMINANCE
    top, bottom, middle = under_silhouette(result)
    # the floor just under the sphere is darker than the floor far from it (the top rows)
    under, far = lum[top:bottom, middle], lum[:4]
    assert np.median(under) < 0.8 * np.median(far), (np.median(under), np.median(far))


def test_paper_material_is_glossy():
    # The paper material's coat: seen along the mirror direction it reflects far more than
    # away from it (a matte BSDF, over the cosine, is the same everywhere)
    import mitsuba as mi

    from holorender.renderer.materials import material_dict
    from holorender.renderer.variant import use_variant

    use_variant("reference")
    bsdf = mi.load_dict(material_dict("paper", {"type": "rgb", "value": [0.7, 0.7, 0.7]}))
    si = mi.SurfaceInteraction3f()
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.wi = mi.Vector3f(0.5, 0, 0.8660254)

    def over_cosine(wo):
        return float(bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(*wo))[0]) / wo[2]

    mirror, away = over_cosine((-0.5, 0, 0.8660254)), over_cosine((0.5, 0, 0.8660254))
    assert mirror > 1.3 * away, (mirror, away)
    assert away > 0.05  # and a diffuse base in the sphere's color


def under_silhouette(result, color=RED):
    """The three rows of floor just under the sphere's silhouette, its middle columns."""
    on_sphere = np.abs(result.aovs["albedo"] - color).max(axis=-1) < 0.05
    rows, cols = np.nonzero(on_sphere)
    bottom = rows.max()
    middle = slice(int(np.percentile(cols, 30)), int(np.percentile(cols, 70)) + 1)
    assert not on_sphere[bottom + 1:bottom + 4, middle].any()
    return bottom + 1, bottom + 4, middle


def test_paper_transparent_background_keeps_the_shadow():
    result = rendered(one_sphere(), aovs=True, look="paper", background="transparent", spp=16)
    alpha = result.alpha
    assert alpha is not None
    for corner in (alpha[:4, :4], alpha[:4, -4:], alpha[-4:, :4], alpha[-4:, -4:]):
        assert np.all(corner == 0)  # the unshadowed floor is fully transparent
    assert alpha.max() == 1  # the sphere itself is opaque
    top, bottom, middle = under_silhouette(result)
    shadow = alpha[top:bottom, middle]
    # a soft shadow: partly opaque, black (the color is premultiplied)
    assert 0.1 < np.median(shadow) < 1, shadow
    assert np.median(result.rgb[top:bottom, middle]) < 0.01


def test_paper_colored_background_keeps_the_shadow():
    background = (0.2, 0.4, 0.6)
    result = rendered(one_sphere(), aovs=True, look="paper", background=background, spp=16)
    assert result.alpha is None
    for corner in (result.rgb[:4, :4], result.rgb[-4:, -4:]):  # the unshadowed floor
        np.testing.assert_allclose(corner, np.broadcast_to(background, (4, 4, 3)), atol=1e-6)
    top, bottom, middle = under_silhouette(result)
    assert np.median(result.rgb[top:bottom, middle] @ LUMINANCE) < 0.9 * (LUMINANCE @ background)


def test_catcher_alpha():
    cover = np.array([0.0, 1.0, 1.0, 0.5, 1.0])
    lit = np.array([0.0, 2.0, 0.25, 0.25, 0.0])   # floor radiance 1, 2, 0.25, 0.5, 0 (lit/cover)
    np.testing.assert_allclose(catcher_alpha(cover, lit), [0, 0, 0.75, 0.25, 1])


def test_reference_path_says_it_has_no_catcher():
    notices = []
    render(one_sphere(), RenderSettings(width=32, height=24, spp=1, look="paper",
                                                 background="transparent", backend="reference"),
                    progress=False, announce=notices.append)
    assert any("no floor shadow" in n and "fast path" in n for n in notices), notices


def test_frame_to_gives_one_camera_for_two_clouds():
    # the same red sphere in two clouds whose other (blue) spheres differ: framed on the
    # union of both, the red sphere covers the same pixels in both images
    red = [[0.0, 1.0, 0.0]]
    a = SphereSet(np.array(red + [[3.0, 1.0, 0.0], [-3.0, 1.0, 1.0]], np.float32),
                  np.ones(3, np.float32), np.array([RED, BLUE, BLUE], np.float32))
    b = SphereSet(np.array(red + [[6.0, 1.0, -2.0]], np.float32),
                  np.ones(2, np.float32), np.array([RED, BLUE], np.float32))
    frame = common_frame([a, b])
    assert frame[3] >= a.bounding_sphere()[1] and frame[3] >= b.bounding_sphere()[1]

    def red_mask(spheres, **settings):
        result = rendered(spheres, aovs=True, look="paper", spp=4, **settings)
        return np.abs(result.aovs["albedo"] - RED).max(axis=-1) < 0.05

    ma, mb = red_mask(a, frame_to=frame), red_mask(b, frame_to=frame)
    assert ma.sum() > 20
    assert (ma & mb).sum() / (ma | mb).sum() > 0.95
    # framed on their own bounds, the two images disagree
    own_a, own_b = red_mask(a), red_mask(b)
    assert (own_a & own_b).sum() / (own_a | own_b).sum() < 0.8


def test_frame_to_is_validated():
    assert RenderSettings(frame_to="1, 2, 3, 4").frame_to == (1.0, 2.0, 3.0, 4.0)
    with pytest.raises(InputError, match="frame_to"):
        RenderSettings(frame_to=(0, 0, 0, -1))
    with pytest.raises(InputError, match="frame_to"):
        RenderSettings(frame_to=(0, 0, 1))


def test_tile_layout_and_labels():
    images = [np.full((48, 64, 3), v, np.uint8) for v in (40, 120, 200)]
    plain = tile(images, pad=8)
    assert plain.size == (2 * 64 + 3 * 8, 2 * 48 + 3 * 8)  # 3 images: 2 x 2
    assert tile(images, columns=3, pad=0).size == (3 * 64, 48)
    labelled = np.asarray(tile(images, labels=["a", "bb", "ccc"], pad=8))
    assert labelled.shape[0] > plain.size[1]
    # under the first image (rows between it and the second row): the label's ink
    label_area = labelled[8 + 48:8 + 48 + (labelled.shape[0] - plain.size[1]) // 2 + 4, 8:8 + 64]
    assert label_area.min() < 128 and label_area.max() == 255
    # RGBA tiles are composited over the background; PIL images are accepted
    clear = np.zeros((10, 10, 4), np.uint8)
    assert np.asarray(tile([clear, Image.new("RGB", (10, 10), (255, 0, 0))], pad=0))[5, 5].tolist() == [255, 255, 255]
    with pytest.raises(ValueError):
        tile([])
    with pytest.raises(ValueError):
        tile(images, labels=["a"])


def test_save_grid_is_atomic(tmp_path):
    images = [np.full((12, 16, 3), v, np.uint8) for v in (40, 120, 200)]
    path = save_grid(tmp_path / "g.png", images)
    assert Image.open(path).size == (2 * 16 + 24, 2 * 12 + 24)
    before = path.read_bytes()
    with pytest.raises(ValueError):
        save_grid(path, [np.zeros((4, 4), np.uint8)])  # not an image: nothing written
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.png"]  # no temporary left


def test_figure_grid(tmp_path):
    rng = np.random.default_rng(3)
    sources = []
    for name, spread in (("a", 0.5), ("b", 1.0), ("c", 1.5)):
        centers = rng.normal(0, spread, (40, 3)).astype(np.float32)
        path = tmp_path / f"{name}.ply"
        save_spheres(path, SphereSet(centers, np.full(40, 0.1, np.float32),
                                     rng.uniform(0.2, 0.9, (40, 3)).astype(np.float32)))
        sources.append(path)
    grid = tmp_path / "g.png"
    batch = figure(sources, out_dir=tmp_path / "out", grid=grid, labels=True, look="paper",
                   width=64, height=48, spp=4, progress=False)
    assert not batch.failed and batch.grid == grid
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a.png", "b.png", "c.png"]
    width, height = Image.open(grid).size
    assert width == 2 * 64 + 3 * 8
    assert height > 2 * 48 + 3 * 8  # with the labels' rows
    with pytest.raises(InputError, match="--labels labels the tiles of --grid"):
        figure(sources, out_dir=tmp_path, labels=True)
