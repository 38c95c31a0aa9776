"""The Python API does all the command line does: scene files with their tables and
overrides, renders, batches and figures (one camera, one point radius); the manual's examples run in
test_manual.py."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import holorender as hr
from holorender.errors import InputError
from holorender.sources.pointcloud import Cloud, CloudOptions, to_spheres

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
SMALL = dict(width=48, height=36, spp=4, progress=False)


# --------------------------------------------------------------------------- scenes
def test_load_scene_merges_the_file_its_tables_and_overrides(tmp_path):
    (tmp_path / "t.tfo").write_text((SCENES / "tetrahedron-solid.tfo").read_text())
    toml = tmp_path / "t.toml"
    toml.write_text('source = "t.tfo"\nspp = 8\nmaterial = "plastic"\n'
                    "[spherize]\nradius = 0.2\nquality = 1\n")
    scene = hr.load_scene(toml)
    assert (scene.settings.spp, scene.settings.material, scene.settings.width) == (8, "plastic", 640)
    assert scene.spherize.radius == 0.2 and scene.source == tmp_path / "t.tfo"
    over = hr.load_scene(toml, spp=2, radius=0.3, look="holodeck")
    assert (over.settings.spp, over.spherize.radius, over.settings.look) == (2, 0.3, "holodeck")
    assert len(over.spheres()) < len(scene.spheres())  # larger spheres: fewer of them
    with pytest.raises(InputError) as info:
        hr.load_scene(toml, spp=0)
    assert str(info.value) == "spp: must be a whole number >= 1, got 0"
    with pytest.raises(InputError, match="^colour: unknown setting"):
        hr.load_scene(toml, colour="red")


def test_render_a_scene_file_with_its_layers(tmp_path):
    result = hr.render(SCENES / "atoms.toml", material="matte", background="transparent",
                       ground=False, pass_spp=2, **SMALL)  # passes: a variance layer
    assert result.rgb.shape == (36, 48, 3) and result.exposure == 0
    assert {"albedo", "normal", "depth"} <= set(result.aovs)  # on by default
    path = result.save(tmp_path / "atoms.exr")
    layers = hr.read_exr(path)
    assert {"alpha", "albedo", "normal", "depth", "variance"} <= set(layers)
    assert layers["alpha"][0, 0] == 0 and layers["alpha"][18, 24] == 1


def test_same_seed_same_png(tmp_path):
    a, b, c = (tmp_path / f"{n}.png" for n in "abc")
    for out, seed in ((a, 3), (b, 3), (c, 4)):
        hr.render(SCENES / "atoms.scf", seed=seed, **SMALL).save(out)
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()


def test_spherize_and_save_spheres(tmp_path):
    spheres = hr.spherize(SCENES / "tetrahedron-solid.tfo", announce=lambda m: None, quality=2)
    hr.save_spheres(tmp_path / "t.scf", spheres)
    back = hr.load_spheres(tmp_path / "t.scf")
    np.testing.assert_array_equal(back.centers, spheres.centers)
    with pytest.raises(InputError, match="quality: must be a number > 0"):
        hr.spherize(SCENES / "tetrahedron-solid.tfo", quality=0)


# --------------------------------------------------------------------------- batches and figures
def test_a_batch_reports_a_bad_source_and_renders_the_others(tmp_path):
    bad = tmp_path / "bad.scf"
    bad.write_text("0 0 0 1 0.5 0.5\n")
    failures = []
    batch = hr.render_batch([SCENES / "atoms.scf", bad], out_dir=tmp_path / "out",
                            on_failed=lambda source, error: failures.append(source), **SMALL)
    assert [still.output.name for still, _ in batch.saved] == ["atoms.png"]
    assert [source for source, _ in batch.failed] == failures == [str(bad)]
    assert "bad.scf:1:" in str(batch.failed[0][1])
    # a batch of one raises its error
    with pytest.raises(InputError, match="bad.scf:1:"):
        hr.render_batch([bad], out_dir=tmp_path / "out", **SMALL)


def test_point_clouds_render_one_image_each_into_a_grid(tmp_path):
    rng = np.random.default_rng(0)
    np.save(tmp_path / "cloud.npy", rng.normal(size=(400, 3)))
    np.save(tmp_path / "batch.npy", rng.normal(size=(3, 300, 3)))
    batch = hr.figure([tmp_path / "cloud.npy", tmp_path / "batch.npy"], out_dir=tmp_path / "out",
                      grid=tmp_path / "grid.png", labels=True, look="paper", normalize=True,
                      **SMALL)
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == ["batch_000.png", "batch_001.png", "batch_002.png", "cloud.png"]
    image = np.asarray(Image.open(tmp_path / "out" / "cloud.png").convert("RGB"), float)
    assert image[:4].mean() > 200  # the paper look's white backdrop
    assert batch.grid == tmp_path / "grid.png" and Image.open(batch.grid).size[0] > 2 * 48


def test_clouds_of_one_figure_share_one_radius(tmp_path):
    rng = np.random.default_rng(2)
    own, sources = [], []
    for name, count in (("sparse", 100), ("middle", 400), ("dense", 1600)):
        points = rng.uniform(size=(count, 3))
        np.save(tmp_path / f"{name}.npy", points)
        sources.append(tmp_path / f"{name}.npy")
        own.append(to_spheres(Cloud(points), CloudOptions(normalize=True)).radii[0])
    said = []
    batch = hr.render_batch(sources, out_dir=tmp_path / "out", look="paper", normalize=True,
                            announce=said.append, **SMALL)
    assert batch.radius == pytest.approx(float(np.median(own)), rel=1e-5)
    assert len(set(own)) == 3  # each cloud alone would have had its own
    assert [m for m in said if "share one radius" in m] == [
        f"holorender: the 3 point clouds share one radius, {batch.radius:.6g} (the median of "
        "their own; --point-radius sets another)"]
    # a radius asked for is kept: nothing to share
    batch = hr.render_batch(sources, out_dir=tmp_path / "out", look="paper", normalize=True,
                            point_radius=0.02, **SMALL)
    assert batch.radius is None


def red_pixels(path) -> np.ndarray:
    image = np.asarray(Image.open(path).convert("RGB"), float)
    return (image[..., 0] - image[..., 2]) > 60


def test_a_paper_batch_shares_one_camera(tmp_path):
    """The same cloud, and it with one far point added: under the paper look the batch is
    framed on the union, so the common points land on the same pixels in both images."""
    rng = np.random.default_rng(1)
    points = rng.normal(size=(200, 3))
    np.save(tmp_path / "a.npy", points)
    np.save(tmp_path / "b.npy", np.vstack([points, [[6.0, 0, 0]]]))
    hr.render_batch([tmp_path / "a.npy", tmp_path / "b.npy"], out_dir=tmp_path / "out",
                    look="paper", point_radius=0.1, color_by="color", color="0.9,0.1,0.1",
                    width=96, height=72, spp=4, progress=False)
    red_a, red_b = (red_pixels(tmp_path / "out" / f"{n}.png") for n in "ab")
    assert red_a.sum() > 50
    assert (red_a & red_b).sum() > 0.8 * red_a.sum()


def test_a_batch_of_paper_scene_files_shares_one_camera(tmp_path):
    """The look may come from the scene files, not an override: the batch is still framed
    together (it was not, when only the --look flag was looked at)."""
    rng = np.random.default_rng(1)
    points = rng.normal(size=(200, 3))
    np.save(tmp_path / "a.npy", points)
    np.save(tmp_path / "b.npy", np.vstack([points, [[6.0, 0, 0]]]))
    for name in "ab":
        (tmp_path / f"{name}.toml").write_text(
            f'source = "{name}.npy"\nlook = "paper"\nwidth = 96\nheight = 72\nspp = 4\n'
            '[cloud]\npoint_radius = 0.1\ncolor_by = "color"\ncolor = [0.9, 0.1, 0.1]\n')
    hr.render_batch([tmp_path / "a.toml", tmp_path / "b.toml"], out_dir=tmp_path / "out",
                    progress=False)
    red_a, red_b = (red_pixels(tmp_path / "out" / f"{n}.png") for n in "ab")
    assert red_a.sum() > 50
    assert (red_a & red_b).sum() > 0.8 * red_a.sum()
    alone = hr.render(tmp_path / "a.toml", progress=False)
    alone.save(tmp_path / "alone.png")
    assert (red_pixels(tmp_path / "alone.png") & red_a).sum() < 0.8 * red_a.sum()


def test_batch_outputs_and_their_errors(tmp_path):
    with pytest.raises(InputError, match="-o names one image"):
        hr.render_batch([SCENES / "atoms.scf", SCENES / "palm.scf"], output=tmp_path / "x.png")
    np.save(tmp_path / "b.npy", np.zeros((2, 5, 3)) + np.arange(5)[:, None])
    with pytest.raises(InputError, match="holds a batch of 2 point clouds; give --out-dir"):
        hr.render_batch([tmp_path / "b.npy"], output=tmp_path / "x.png")
    with pytest.raises(InputError, match="--grid writes a .png figure"):
        hr.figure([SCENES / "atoms.scf"], out_dir=tmp_path, grid=tmp_path / "g.jpg")
