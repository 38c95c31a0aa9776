"""The ``holorender`` command: the main job end to end, parsing, one-line errors and exit
statuses. What the commands do is tested through the Python API (tests/test_app.py)."""

from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from holorender.core import atomic
from holorender.app import stills
from holorender.cli import main

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
SMALL = ["--width", "48", "--height", "36", "--spp", "4", "--quiet"]


def run_cli(*args, cwd=None):
    """The command in a fresh process, as a user runs it."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "holorender", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=600)


def one_error_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("holorender: error: "), stderr
    assert "Traceback" not in stderr
    return lines[0][len("holorender: error: "):]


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
    (["render", "{scf}", "-o", "out.jpg"], "out.jpg: unknown image type '.jpg'"),
    (["render", "{scf}", "--spp", "0"], "--spp: must be a whole number >= 1, got 0; see "
                                        "'holorender render --help'"),
    (["render", "{scf}", "--spp", "high"], "--spp: must be a whole number >= 1, got 'high'"),
    (["render", "{scf}", "--background", "purple"], "--background: must be environment, "
                                                    "transparent, r,g,b in [0, 1] or #rrggbb"),
    (["render", "{scf}", "--look-at", "1,2"], "--look-at: must be three finite numbers, got '1,2'"),
    (["render", "{scf}", "--material", "wood"], "--material: must be one of matte, plastic"),
    (["render", "{scf}", "--colour", "red"], "unrecognized arguments: --colour red (did you "
                                             "mean --color?); see 'holorender render --help'"),
    (["render", "{scf}", "-o", "a.png", "--out-dir", "d"], "--out-dir: not allowed with "
                                                           "argument -o/--output"),
    (["turntable", "{scf}", "--out", "f", "--frames", "x"], "--frames: must be a whole number"),
    (["golden", "check", "--report"], "--report: expected one argument; see "
                                      "'holorender golden check --help'"),
    (["render", "{nan}"], "nan.scf:2:"),
    (["render", "{toml}"], "toml.toml: unknown setting 'colour' (known: width, height, "),
    (["render", "{text}"], "text.toml: spp: must be a whole number >= 1, got 'high'"),
    (["render", "{table}"], "table.toml: unknown table [clod] (known: [spherize], [cloud], "
                            "[atoms], [overlays], [golden], [[materials]])"),
    (["render", "{cloud_key}"], "cloud_key.toml: unknown cloud setting 'radius'"),
    (["render", "{cloud_value}"], "cloud_value.toml: [cloud] max_points: must be a whole "
                                  "number >= 1, got 0"),
])
def test_bad_input_is_one_line_and_status_2(tmp_path, args, message):
    scf = tmp_path / "ok.scf"
    scf.write_text("0 0 0 1 0.5 0.5 0.5\n")
    nan = tmp_path / "nan.scf"
    nan.write_text("0 0 0 1 0.5 0.5 0.5\n0 nan 0 1 0.5 0.5 0.5\n")
    (tmp_path / "cloud.xyz").write_text("0 0 0\n1 0 0\n0 1 0\n")
    tomls = {"toml": 'source = "ok.scf"\ncolour = "red"\n',
             "text": 'source = "ok.scf"\nspp = "high"\n',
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
    assert message in one_error_line(proc.stderr)


def test_a_batch_never_writes_two_images_to_one_file(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    for folder in "ab":
        (tmp_path / folder / "x.scf").write_text("0 0 0 1 0.5 0.5 0.5\n")
    proc = run_cli("render", "a/x.scf", "b/x.scf", "--out-dir", "out", cwd=tmp_path)
    assert proc.returncode == 2
    assert "b/x.scf: a/x.scf would also be saved as out/x.png" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_a_failed_render_leaves_the_existing_image_alone(tmp_path):
    out = tmp_path / "keep.png"
    out.write_bytes(b"the user's image")
    bad = tmp_path / "bad.scf"
    bad.write_text("0 0 0 -1 0.5 0.5 0.5\n")
    assert main(["render", str(bad), "-o", str(out), *SMALL]) == 2
    assert out.read_bytes() == b"the user's image"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.scf", "keep.png"]  # no temp files


def test_a_full_disk_at_save_is_one_line_status_1_and_nothing_partial(tmp_path, capsys,
                                                                      monkeypatch):
    out = tmp_path / "palm.png"
    out.write_bytes(b"the user's image")

    def full(src, dst):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(atomic.os, "replace", full)
    assert main(["render", str(SCENES / "palm.scf"), "-o", str(out), *SMALL]) == 1
    assert one_error_line(capsys.readouterr().err) == \
        f"{out}: cannot write: No space left on device"
    assert out.read_bytes() == b"the user's image"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["palm.png"]


def test_a_folder_removed_before_save_is_one_line_status_1(tmp_path, capsys, monkeypatch):
    out_dir = tmp_path / "stills"
    real = stills.render_spheres

    def render_then_remove_the_folder(*args, **kwargs):
        result = real(*args, **kwargs)
        out_dir.rmdir()
        return result

    monkeypatch.setattr(stills, "render_spheres", render_then_remove_the_folder)
    status = main(["render", str(SCENES / "palm.scf"), "--out-dir", str(out_dir), *SMALL])
    assert status == 1
    assert one_error_line(capsys.readouterr().err) == \
        f"{out_dir / 'palm.png'}: cannot write: No such file or directory"
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["render", "preview", "spherize", "convert", "turntable",
                                     "video", "golden"])
def test_help_explains_itself_with_an_example(command, capsys):
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert "example" in out and f"holorender {command} " in out.split("example", 1)[1]
    if command in ("render", "preview", "turntable"):
        # the settings' flags, with the defaults from the settings' one home
        assert "--spp SPP" in out and "samples per pixel (default 64)" in out
        assert "--backend" in out and "--quality" in out and "--point-radius" in out


def test_a_pickled_array_is_refused_not_unpickled(tmp_path):
    np.save(tmp_path / "evil.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    proc = run_cli("render", "evil.npy", "-o", "x.png", cwd=tmp_path)
    assert proc.returncode == 2
    assert "evil.npy" in proc.stderr and "pickle" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.png").exists()


def test_an_xyz_cut_in_its_last_frame_is_one_line_status_2(tmp_path):
    # frame 0 is whole; frame 1's last line is cut: its line count is whole
    (tmp_path / "cut.xyz").write_text("2\na\nC 0 0 0\nH 1 0 0\n2\nb\nC 0 0 0\nH 1 0")
    proc = run_cli("render", "cut.xyz", "-o", "x.png", *SMALL, cwd=tmp_path)
    assert proc.returncode == 2
    assert one_error_line(proc.stderr) == ("cut.xyz: frame 1 (line 8): expected 4 columns, "
                                           "got 3 (the file is truncated?)")
    assert not (tmp_path / "x.png").exists()
