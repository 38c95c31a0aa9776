"""Turntables: frames of an orbit (or a spin), resume, slices, Ctrl-C, videos, the commands.

Tiny images (32x24), few samples and few frames: the file runs in well under a minute.
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from holorender.anim import frames as anim_frames
from holorender.anim.frames import frame_name, ordered_frames, parse_frames_range, \
    render_turntable
from holorender.anim.orbit import Turntable, frame_seed, orbit_angles
from holorender.anim.video import write_video
from holorender.app.turntable import turntable, video
from holorender.cli import main
from holorender.core.config import RenderSettings
from holorender.errors import InputError
from holorender.core.progress import StopRequest

ROOT = Path(__file__).resolve().parents[1]
PALM = ROOT / "scenes" / "palm.scf"
TINY = ["--width", "32", "--height", "24", "--spp", "4", "--quiet"]
SMALL = dict(width=32, height=24, spp=4, progress=False)


def settings(**changes) -> RenderSettings:
    return RenderSettings(width=32, height=24, spp=4, max_depth=3).replace(**changes)


def pixels(path) -> np.ndarray:
    return np.asarray(Image.open(path), dtype=np.float32)


@pytest.fixture(scope="module")
def orbit(tmp_path_factory):
    """Six frames of a full orbit of palm.scf."""
    out = tmp_path_factory.mktemp("orbit")
    run = turntable(PALM, out, frames=6, **SMALL)
    assert run.rendered == list(range(6)) and run.spheres == 1243
    return out


# --------------------------------------------------------------------------- the orbit
def test_angles_cover_the_orbit_in_equal_steps_and_stop_one_short():
    angles = orbit_angles(30.0, 360.0, 8)
    assert angles[0] == 30.0
    assert np.allclose(np.diff(angles), 45.0)
    assert np.isclose(angles[-1] + 45.0, 30.0 + 360.0)  # the next step would repeat frame 0
    assert np.allclose(orbit_angles(0.0, 90.0, 3), [0, 30, 60])


def test_frames_are_numbered_and_differ_as_the_camera_turns(orbit):
    names = sorted(p.name for p in orbit.iterdir() if not p.name.startswith("."))
    assert names == [f"frame_{i:04d}.png" for i in range(6)]
    images = [pixels(orbit / n) for n in names]
    assert all(im.shape == (24, 32, 3) for im in images)
    for a, b in zip(images, images[1:] + images[:1]):  # also the last frame against the first
        assert np.abs(a - b).mean() > 2


def test_a_frame_rendered_alone_is_the_same_frame(orbit, tmp_path):
    assert turntable(PALM, tmp_path, frames=6, frames_range="3:4", **SMALL).rendered == [3]
    assert sorted(p.name for p in tmp_path.glob("frame_*")) == ["frame_0003.png"]
    assert (tmp_path / "frame_0003.png").read_bytes() == (orbit / "frame_0003.png").read_bytes()


def test_frame_seeds_differ_and_depend_on_seed_and_index_alone():
    seeds = {frame_seed(0, i) for i in range(1000)} | {frame_seed(1, i) for i in range(1000)}
    assert len(seeds) == 2000 and all(0 <= s < 2**31 for s in seeds)


def test_the_camera_keeps_its_distance_and_the_object_in_view(pile):
    table = Turntable(pile, settings(background="transparent", elevation=35.0), 8)
    distances = [np.linalg.norm(table.camera(i)[0] - table.center) for i in range(8)]
    assert np.allclose(distances, distances[0])
    for i in (0, 3, 5):
        alpha = table.render_frame(i).alpha
        assert alpha.mean() > 0.05
        # nothing of the object touches the border: the framing fits every azimuth
        border = np.concatenate([alpha[0], alpha[-1], alpha[:, 0], alpha[:, -1]])
        assert border.max() < 0.5


def test_spin_turns_the_spheres_in_front_of_a_still_camera(pile):
    s = settings(background="transparent", look="holodeck")
    spin = Turntable(pile, s, 4, spin=True)
    frames = [spin.render_frame(i) for i in range(4)]
    assert len({tuple(spin.camera(i)[0]) for i in range(4)}) == 1
    for a, b in zip(frames, frames[1:]):
        assert np.abs(a.rgb - b.rgb).mean() > 1e-3
    assert all(f.alpha.mean() > 0.05 for f in frames)
    # the holodeck has no lights: spinning the object shows what the orbit shows
    orbit = Turntable(pile, s, 4)
    for i in (1, 2):
        assert np.abs(orbit.render_frame(i).alpha - frames[i].alpha).mean() < 0.02


def test_spin_on_the_reference_path(four_spheres):
    s = settings(background="transparent", backend="reference", elevation=0.0)
    spin = Turntable(four_spheres, s, 4, spin=True, degrees=90.0)
    a, b = spin.render_frame(0), spin.render_frame(1)
    assert np.abs(a.alpha - b.alpha).mean() > 0.01
    assert b.alpha.mean() > 0.05


# --------------------------------------------------------------------------- resume, slices, Ctrl-C
def test_resume_renders_only_missing_frames_and_ignores_leftover_temp_files(tmp_path, pile,
                                                                            monkeypatch):
    s = settings()
    render_turntable(pile, s, tmp_path, 5, frames_range=range(0, 2), progress=False)
    render_turntable(pile, s, tmp_path, 5, frames_range=range(4, 5), progress=False)
    (tmp_path / ".frame_0002.png.1a2b3c4d.tmp").write_bytes(b"\x89PNG half")  # an interrupted write
    (tmp_path / "frame_0003.png").write_bytes(b"")  # not ours, and empty
    before = {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("frame_*.png")}
    calls = []
    original = Turntable.render_frame
    monkeypatch.setattr(Turntable, "render_frame",
                        lambda self, i, **kw: calls.append(i) or original(self, i, **kw))
    time.sleep(0.01)
    run = render_turntable(pile, s, tmp_path, 5, resume=True, progress=False)
    assert calls == [2, 3] and run.rendered == [2, 3] and run.skipped == [0, 1, 4]
    after = {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("frame_*.png")}
    assert all(after[n] == before[n] for n in ("frame_0000.png", "frame_0001.png", "frame_0004.png"))
    assert [p.name for p in ordered_frames(tmp_path)] == [frame_name(i) for i in range(5)]
    # everything there: nothing is rendered, not even the scene built
    calls.clear()
    assert render_turntable(pile, s, tmp_path, 5, resume=True, progress=False).rendered == []
    assert calls == []


def test_resume_refuses_frames_of_other_settings(tmp_path, pile):
    render_turntable(pile, settings(), tmp_path, 3, frames_range=range(1), progress=False)
    with pytest.raises(InputError, match="spp"):
        render_turntable(pile, settings(spp=8), tmp_path, 3, resume=True, progress=False)


def test_ctrl_c_finishes_the_current_frame_and_stops(tmp_path, pile, monkeypatch, capsys):
    stop = StopRequest()

    @contextlib.contextmanager
    def fake_stop_after_pass(notice=None):
        yield stop

    original = Turntable.render_frame

    def render_and_press(self, i, **kw):
        result = original(self, i, **kw)
        if i == 1:
            stop.requested = True  # Ctrl-C while frame 1 renders
        return result

    monkeypatch.setattr(anim_frames, "stop_after_pass", fake_stop_after_pass)
    monkeypatch.setattr(Turntable, "render_frame", render_and_press)
    status = main(["turntable", str(PALM), "--frames", "5", "--out", str(tmp_path), *TINY])
    assert status == 130
    assert sorted(p.name for p in tmp_path.glob("frame_*")) == ["frame_0000.png", "frame_0001.png"]
    assert "--resume" in capsys.readouterr().err


def test_a_second_ctrl_c_abandons_the_frame_and_writes_nothing_partial(tmp_path, pile,
                                                                       monkeypatch, capsys):
    original = Turntable.render_frame

    def interrupted(self, i, **kw):
        if i == 2:
            raise KeyboardInterrupt
        return original(self, i, **kw)

    monkeypatch.setattr(Turntable, "render_frame", interrupted)
    status = main(["turntable", str(PALM), "--frames", "4", "--out", str(tmp_path), *TINY])
    assert status == 130
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".")) == [
        "frame_0000.png", "frame_0001.png"]
    assert not list(tmp_path.glob("*.tmp"))
    assert "2 of 4 frames" in capsys.readouterr().err


def test_frames_ranges_are_python_slices():
    assert list(parse_frames_range("2:5", 10)) == [2, 3, 4]
    assert list(parse_frames_range("8:", 10)) == [8, 9]
    assert list(parse_frames_range(":2", 10)) == [0, 1]
    assert list(parse_frames_range("-3:", 10)) == [7, 8, 9]
    assert list(parse_frames_range("5:50", 10)) == [5, 6, 7, 8, 9]
    for bad in ("5", "a:b", "1:2:3", "5:5", "20:30"):
        with pytest.raises(InputError):
            parse_frames_range(bad, 10)


# --------------------------------------------------------------------------- video
def test_turntable_writes_an_mp4_and_exr_frames(tmp_path):
    out, mp4 = tmp_path / "frames", tmp_path / "orbit.mp4"
    # odd sizes: H.264 in yuv420p needs even ones, the frames are padded
    run = turntable(PALM, out, frames=4, fmt="exr", video=mp4, width=33, height=25, spp=2,
                    progress=False)
    assert run.video == mp4
    assert sorted(p.name for p in out.glob("frame_*")) == [f"frame_{i:04d}.exr" for i in range(4)]
    import imageio.v3 as iio
    frames = iio.imread(mp4, index=None)
    assert frames.shape[0] == 4 and frames.shape[1:3] == (26, 34)
    assert not list(tmp_path.glob(".*.tmp*"))


def test_video_of_frames_on_disk_as_a_looping_gif_and_an_mp4(orbit, tmp_path):
    gif = tmp_path / "orbit.gif"
    assert video(orbit, gif, fps=10) == gif
    with Image.open(gif) as image:
        assert image.n_frames == 6 and image.info.get("loop") == 0
        assert image.info.get("duration") == 100
    mp4 = tmp_path / "orbit.mp4"
    assert main(["video", str(orbit), "-o", str(mp4), "--quiet"]) == 0  # the command too
    import imageio.v2 as iio2
    reader = iio2.get_reader(mp4)
    assert reader.count_frames() == 6
    reader.close()


def test_video_of_frames_with_alpha_and_arrays(tmp_path):
    rgba = np.zeros((5, 7, 4), np.uint8)
    rgba[2, 3] = (255, 0, 0, 255)
    for i in range(3):
        Image.fromarray(rgba).save(tmp_path / frame_name(i))
    gif = write_video(ordered_frames(tmp_path), tmp_path / "a.gif", fps=5)
    with Image.open(gif) as image:
        first = np.asarray(image.convert("RGB"))
    assert tuple(first[0, 0]) == (255, 255, 255) and tuple(first[2, 3]) == (255, 0, 0)
    arrays = [np.full((5, 7, 3), 40 * i, np.uint8) for i in range(3)]
    assert write_video(arrays, tmp_path / "b.mp4").stat().st_size > 0


def test_video_command_names_the_missing_frame(tmp_path, capsys):
    for i in (0, 1, 3):
        Image.new("RGB", (4, 4)).save(tmp_path / frame_name(i))
    assert main(["video", str(tmp_path), "-o", str(tmp_path / "v.mp4")]) == 2
    err = capsys.readouterr().err
    assert "frame_0002.png" in err and err.count("\n") == 1
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["video", str(empty), "-o", str(tmp_path / "v.mp4")]) == 2
    assert "no frames" in capsys.readouterr().err


# --------------------------------------------------------------------------- command-line errors
@pytest.mark.parametrize("flags, message", [
    (["--frames", "0"], "--frames"),
    (["--frames-range", "7:9"], "selects no frame"),
    (["--frames-range", "x"], "A:B"),
    (["--video", "out.avi"], "unknown video type"),
    (["--fps", "0"], "--fps"),
    (["--degrees", "0"], "--degrees"),
    (["--spp", "0"], "spp"),
])
def test_turntable_errors_are_one_line_and_exit_2(tmp_path, capsys, flags, message):
    status = main(["turntable", str(PALM), "--frames", "5", "--out", str(tmp_path / "f"),
                   *TINY, *flags])
    err = capsys.readouterr().err
    assert status == 2 and message in err and err.count("\n") == 1, err


def test_turntable_accepts_a_scene_file_and_video_needs_every_frame(tmp_path, capsys):
    status = main(["turntable", str(ROOT / "scenes" / "atoms.toml"), "--frames", "4",
                   "--out", str(tmp_path / "f"), "--frames-range", "0:2",
                   "--video", str(tmp_path / "v.gif"), *TINY])
    assert status == 2
    assert "frame_0002.png" in capsys.readouterr().err
    assert len(list((tmp_path / "f").glob("frame_*.png"))) == 2
    assert not (tmp_path / "v.gif").exists()


def test_help_has_examples(capsys):
    for command in ("turntable", "video"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        assert f"holorender {command} " in capsys.readouterr().out
