"""The ``holorender`` command end to end, on the examples in ``scenes/``."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from holorender.cli import main
from holorender.render.film import read_exr

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
SMALL = ["--width", "48", "--height", "36", "--spp", "4", "--quiet"]


def run_cli(*args, cwd=None):
    """The command in a fresh process, as a user runs it."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "holorender", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=600)


def test_render_example_scene_to_png(tmp_path):
    out = tmp_path / "palm.png"
    proc = run_cli("render", SCENES / "palm.toml", "-o", out, "--width", "64", "--height", "48",
                   "--spp", "4")
    assert proc.returncode == 0, proc.stderr
    assert "64x48, 4 spp, 1,243 spheres, fast path" in proc.stderr
    image = np.asarray(Image.open(out))
    assert image.shape == (48, 64, 3)
    # a sky above, a floor below, a tree in between: not a flat or black image
    assert image.mean() > 40 and image.std() > 10


def test_render_exr_has_layers_and_flags_override_the_scene_file(tmp_path):
    out = tmp_path / "atoms.exr"
    assert main(["render", str(SCENES / "atoms.toml"), "-o", str(out), *SMALL,
                 "--material", "matte", "--background", "transparent", "--no-ground"]) == 0
    layers = read_exr(out)
    assert layers["rgb"].shape == (36, 48, 3)
    assert {"alpha", "albedo", "normal", "depth"} <= set(layers)
    assert layers["alpha"][0, 0] == 0 and layers["alpha"][18, 24] == 1


def test_preview_writes_a_small_quick_image(tmp_path):
    proc = run_cli("preview", SCENES / "palm.scf", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    image = Image.open(tmp_path / "palm-preview.png")
    assert image.size == (320, 240)


def test_batch_skips_a_bad_file_and_reports_it(tmp_path, capsys):
    bad = tmp_path / "bad.scf"
    bad.write_text("0 0 0 1 0.5 0.5\n")  # six numbers: a record cut short
    out_dir = tmp_path / "stills"
    status = main(["render", str(SCENES / "atoms.scf"), str(bad), str(SCENES / "palm.scf"),
                   "--out-dir", str(out_dir), *SMALL[:-1]])
    err = capsys.readouterr().err
    assert status == 2
    assert sorted(p.name for p in out_dir.iterdir()) == ["atoms.png", "palm.png"]
    assert "bad.scf:1:" in err and "(skipped)" in err
    assert "rendered 2 of 3 images" in err and "failed: " + str(bad) in err


@pytest.mark.parametrize("args, message", [
    (["render", "missing.scf"], "missing.scf: no such file"),
    (["render", "{scf}", "-o", "out.jpg"], "unknown image type '.jpg'"),
    (["render", "{scf}", "--spp", "0"], "spp must be a whole number >= 1"),
    (["render", "{scf}", "--background", "purple"], "background must be"),
    (["render", "{scf}", "--look-at", "1,2"], "look_at must be three finite numbers"),
    (["render", "{nan}"], "nan.scf:2:"),
    (["render", "{toml}"], "unknown setting 'colour'"),
    (["render", "{table}"], "table.toml: unknown table [clod] (known: [spherize], [cloud], [golden])"),
    (["render", "{cloud_key}"], "cloud_key.toml: unknown cloud setting 'radius'"),
    (["render", "{cloud_value}"], "cloud_value.toml: max points must be a whole number >= 1"),
])
def test_bad_input_is_one_line_and_status_2(tmp_path, args, message):
    scf = tmp_path / "ok.scf"
    scf.write_text("0 0 0 1 0.5 0.5 0.5\n")
    nan = tmp_path / "nan.scf"
    nan.write_text("0 0 0 1 0.5 0.5 0.5\n0 nan 0 1 0.5 0.5 0.5\n")
    (tmp_path / "cloud.xyz").write_text("0 0 0\n1 0 0\n0 1 0\n")
    tomls = {"toml": 'source = "ok.scf"\ncolour = "red"\n',
             "table": 'source = "cloud.xyz"\n[clod]\nnormalize = true\n',
             "cloud_key": 'source = "cloud.xyz"\n[cloud]\nradius = 0.1\n',
             "cloud_value": 'source = "cloud.xyz"\n[cloud]\nmax_points = 0\n'}
    paths = {}
    for name, text in tomls.items():
        paths[name] = tmp_path / f"{name}.toml"
        paths[name].write_text(text)
    args = [a.format(scf=scf, nan=nan, **paths) for a in args]
    proc = run_cli(*args, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("holorender: error: "), proc.stderr
    assert message in lines[0]
    assert "Traceback" not in proc.stderr


def test_a_batch_never_writes_two_images_to_one_file(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    for folder in "ab":
        (tmp_path / folder / "x.scf").write_text("0 0 0 1 0.5 0.5 0.5\n")
    proc = run_cli("render", "a/x.scf", "b/x.scf", "--out-dir", "out", cwd=tmp_path)
    assert proc.returncode == 2
    assert "b/x.scf: a/x.scf would also be saved as out/x.png" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_wrong_flag_exits_2_without_traceback():
    proc = run_cli("render", "x.scf", "--colour", "red")
    assert proc.returncode == 2
    assert "unrecognized arguments: --colour" in proc.stderr and "Traceback" not in proc.stderr


def test_a_failed_render_leaves_the_existing_image_alone(tmp_path):
    out = tmp_path / "keep.png"
    out.write_bytes(b"the user's image")
    bad = tmp_path / "bad.scf"
    bad.write_text("0 0 0 -1 0.5 0.5 0.5\n")
    assert main(["render", str(bad), "-o", str(out), *SMALL]) == 2
    assert out.read_bytes() == b"the user's image"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.scf", "keep.png"]  # no temp files


def test_same_seed_same_png(tmp_path):
    a, b, c = (tmp_path / f"{n}.png" for n in "abc")
    for out, seed in ((a, 3), (b, 3), (c, 4)):
        assert main(["render", str(SCENES / "atoms.scf"), "-o", str(out), *SMALL,
                     "--seed", str(seed)]) == 0
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()


@pytest.mark.parametrize("command", ["render", "preview"])
def test_help_explains_itself_with_an_example(command):
    proc = run_cli(command, "--help")
    assert proc.returncode == 0
    assert "example" in proc.stdout and f"holorender {command} scenes/" in proc.stdout
    assert "--spp" in proc.stdout and "--backend" in proc.stdout


def test_point_clouds_render_one_image_each_at_one_scale(tmp_path):
    rng = np.random.default_rng(0)
    np.save(tmp_path / "cloud.npy", rng.normal(size=(400, 3)))
    np.save(tmp_path / "batch.npy", rng.normal(size=(3, 300, 3)))
    proc = run_cli("render", "cloud.npy", "batch.npy", "--out-dir", "out", "--look", "paper",
                   "--normalize", "--grid", "grid.png", "--labels", *SMALL, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == ["batch_000.png", "batch_001.png", "batch_002.png", "cloud.png"]
    image = np.asarray(Image.open(tmp_path / "out" / "cloud.png").convert("RGB"), float)
    assert image[:4].mean() > 200  # the paper look's white backdrop
    assert Image.open(tmp_path / "grid.png").size[0] > 2 * 48


def test_clouds_of_one_figure_share_one_radius(tmp_path):
    import re

    from holorender.pointcloud import Cloud, CloudOptions, to_spheres

    rng = np.random.default_rng(2)
    own = []
    for name, count in (("sparse", 100), ("middle", 400), ("dense", 1600)):
        points = rng.uniform(size=(count, 3))
        np.save(tmp_path / f"{name}.npy", points)
        own.append(to_spheres(Cloud(points), CloudOptions(normalize=True)).radii[0])
    sources = ["sparse.npy", "middle.npy", "dense.npy"]
    flags = ["--out-dir", "out", "--look", "paper", "--normalize", "--width", "32",
             "--height", "24", "--spp", "2"]
    proc = run_cli("render", *sources, *flags, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    shared = re.search(r"the 3 point clouds share one radius, ([0-9.e-]+) \(the median", proc.stderr)
    assert shared, proc.stderr
    assert float(shared[1]) == pytest.approx(float(np.median(own)), rel=1e-5)
    assert len(set(own)) == 3  # each cloud alone would have had its own
    # a radius asked for is kept: nothing to share
    proc = run_cli("render", *sources, *flags, "--point-radius", "0.02", cwd=tmp_path)
    assert proc.returncode == 0 and "share one radius" not in proc.stderr, proc.stderr


def test_a_pickled_array_is_refused_not_unpickled(tmp_path):
    np.save(tmp_path / "evil.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    proc = run_cli("render", "evil.npy", "-o", "x.png", cwd=tmp_path)
    assert proc.returncode == 2
    assert "evil.npy" in proc.stderr and "pickle" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.png").exists()


def test_a_paper_batch_shares_one_camera(tmp_path):
    """The same cloud, and it with one far point added: under the paper look the batch is
    framed on the union, so the common points land on the same pixels in both images."""
    rng = np.random.default_rng(1)
    points = rng.normal(size=(200, 3))
    np.save(tmp_path / "a.npy", points)
    np.save(tmp_path / "b.npy", np.vstack([points, [[6.0, 0, 0]]]))
    proc = run_cli("render", "a.npy", "b.npy", "--out-dir", "out", "--look", "paper",
                   "--point-radius", "0.1", "--color-by", "color", "--color", "0.9,0.1,0.1",
                   "--width", "96", "--height", "72", "--spp", "4", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    a, b = (np.asarray(Image.open(tmp_path / "out" / f"{n}.png").convert("RGB"), float)
            for n in "ab")
    red_a = (a[..., 0] - a[..., 2]) > 60
    red_b = (b[..., 0] - b[..., 2]) > 60
    assert red_a.sum() > 50
    assert (red_a & red_b).sum() > 0.8 * red_a.sum()
