"""Frames and stills across machines: a Dask LocalCluster of two single-threaded worker
processes on loopback stands in for the machines.

Tiny images (32x24, 4 spp) and few frames; the file runs in well under a minute.
"""

from __future__ import annotations

import collections
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

distributed = pytest.importorskip("distributed")

from holorender.app import cluster  # noqa: E402
from holorender.anim.frames import frame_is_complete, frames_on_disk, render_turntable  # noqa: E402
from holorender.app.stills import render_batch  # noqa: E402
from holorender.cli import main  # noqa: E402
from holorender.core.config import RenderSettings  # noqa: E402
from holorender.core.spheres import SphereSet  # noqa: E402
from holorender.formats import load_spheres as read_spheres  # noqa: E402
from holorender.renderer import passes  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PALM = ROOT / "scenes" / "palm.scf"
ATOMS = ROOT / "scenes" / "atoms.scf"
TINY = ["--width", "32", "--height", "24", "--spp", "4", "--quiet"]


@pytest.fixture(scope="module")
def local_cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as c:
        yield c


@pytest.fixture(scope="module")
def client(local_cluster):
    with distributed.Client(local_cluster, set_as_default=False) as c:
        c.wait_for_workers(2, timeout=60)
        yield c


def tiny_settings(**changes) -> RenderSettings:
    return RenderSettings(width=32, height=24, spp=4, max_depth=3).replace(**changes)


def names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))


# --------------------------------------------------------------------------- turntables
def test_cluster_turntable_writes_every_frame_equal_to_the_local_render(local_cluster, tmp_path):
    remote, local = tmp_path / "remote", tmp_path / "local"
    args = ["turntable", str(PALM), "--frames", "4", *TINY]
    assert main([*args, "--out", str(remote), "--scheduler", local_cluster.scheduler_address]) == 0
    assert main([*args, "--out", str(local)]) == 0
    assert names(remote) == [f"frame_{i:04d}.png" for i in range(4)] == names(local)
    for name in names(local):
        assert (remote / name).read_bytes() == (local / name).read_bytes(), name


def test_workers_build_the_scene_once_and_the_client_writes_each_frame(client, tmp_path,
                                                                      monkeypatch):
    spheres = read_spheres(PALM)
    saved = collections.Counter()
    real_save = cluster._save

    def counting_save(path, out, settings):
        saved[path.name] += 1
        real_save(path, out, settings)

    monkeypatch.setattr(cluster, "_save", counting_save)
    outs = []
    run = cluster.render_turntable_cluster(
        spheres, tiny_settings(seed=3), tmp_path, 6, 180.0, fmt="exr", progress=False,
        client=client, on_frame=lambda i, out: outs.append(out))
    assert sorted(run.rendered) == list(range(6)) and not run.interrupted
    assert saved == {f"frame_{i:04d}.exr": 1 for i in range(6)}
    builds = collections.Counter(o["worker"] for o in outs if o["built"])
    assert all(n == 1 for n in builds.values())  # each worker built its Turntable once
    assert sum(builds.values()) <= 2
    assert all(o["aovs"] for o in outs)  # EXR frames carry the AOV layers
    assert all(frame_is_complete(tmp_path / f"frame_{i:04d}.exr") for i in range(6))


def test_resume_on_the_cluster_renders_only_the_missing_frames(local_cluster, tmp_path):
    args = ["turntable", str(PALM), "--frames", "4", "--out", str(tmp_path), *TINY,
            "--scheduler", local_cluster.scheduler_address]
    assert main(args) == 0
    kept = (tmp_path / "frame_0001.png").stat().st_mtime_ns
    (tmp_path / "frame_0002.png").unlink()
    (tmp_path / "frame_0003.png").write_bytes(b"")  # a broken frame does not count
    assert main([*args, "--resume"]) == 0
    assert (tmp_path / "frame_0001.png").stat().st_mtime_ns == kept
    assert sorted(frames_on_disk(tmp_path)) == [0, 1, 2, 3]
    assert all(frame_is_complete(p) for p in frames_on_disk(tmp_path).values())


def test_a_worker_killed_mid_run_still_gives_every_frame_once_intact(client, tmp_path,
                                                                    monkeypatch):
    frames = 24
    spheres = read_spheres(PALM)
    settings = tiny_settings(seed=11)
    saved = collections.Counter()
    real_save = cluster._save
    killed, busy_at_kill = [], []

    def counting_save(path, out, settings_):
        saved[path.name] += 1
        real_save(path, out, settings_)

    def kill_after_first(index, out):
        if not killed:
            # the worker that rendered the first frame dies at once; frames are queued
            # and in progress on both workers
            busy = client.processing().get(out["worker"], ())
            os.kill(out["pid"], signal.SIGKILL)
            killed.append(out["pid"])
            busy_at_kill.extend(busy)

    monkeypatch.setattr(cluster, "_save", counting_save)
    run = cluster.render_turntable_cluster(spheres, settings, tmp_path, frames, progress=False,
                                           client=client, on_frame=kill_after_first)
    assert killed
    assert busy_at_kill  # it died with frames in progress, which were rendered again
    assert not process_alive(killed[0])  # it is gone
    assert sorted(run.rendered) == list(range(frames))
    assert saved == {f"frame_{i:04d}.png": 1 for i in range(frames)}  # once each
    on_disk = frames_on_disk(tmp_path)
    assert sorted(on_disk) == list(range(frames))
    for path in on_disk.values():
        with Image.open(path) as image:
            image.load()
            assert image.size == (32, 24)
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    # and the frames are the ones a local run makes (no frame damaged by the fault)
    local = tmp_path / "local"
    render_turntable(spheres, settings, local, frames, frames_range=range(0, frames, 7),
                     progress=False)
    for i in range(0, frames, 7):
        assert on_disk[i].read_bytes() == (local / on_disk[i].name).read_bytes()
    client.wait_for_workers(2, timeout=60)  # the nanny brings the killed worker back


def test_ctrl_c_stops_taking_frames_and_keeps_those_that_arrived(client, tmp_path):
    spheres = read_spheres(PALM)

    def interrupt(index, out):
        os.kill(os.getpid(), signal.SIGINT)  # the first Ctrl-C, after the first frame

    run = cluster.render_turntable_cluster(spheres, tiny_settings(), tmp_path, 40,
                                           progress=False, client=client, on_frame=interrupt)
    assert run.interrupted and len(run.rendered) == 1
    assert sorted(frames_on_disk(tmp_path)) == run.rendered
    assert frame_is_complete(run.path(run.rendered[0]))


# --------------------------------------------------------------------------- stills
def test_a_batch_of_stills_on_the_cluster_skips_a_bad_file(local_cluster, tmp_path, capsys):
    bad = tmp_path / "bad.scf"
    bad.write_text("this is not a sphere file\n")
    out = tmp_path / "stills"
    status = main(["render", str(PALM), str(bad), str(ATOMS), "--out-dir", str(out),
                   "--width", "32", "--height", "24", "--spp", "4",
                   "--scheduler", local_cluster.scheduler_address])
    err = capsys.readouterr().err
    assert status == 2
    assert names(out) == ["atoms.png", "palm.png"]
    assert "bad.scf" in err and "(skipped)" in err
    assert "rendered 2 of 3 images" in err and f"failed: {bad}" in err
    local = tmp_path / "local"
    batch = render_batch([PALM, ATOMS], out_dir=local, width=32, height=24, spp=4,
                         progress=False)
    assert [still.output.name for still, _ in batch.saved] == ["palm.png", "atoms.png"]
    for name in ("palm.png", "atoms.png"):
        assert (out / name).read_bytes() == (local / name).read_bytes(), name
    # and through the API on the cluster: the failure is in the batch, not raised
    batch = render_batch([PALM, bad], out_dir=tmp_path / "api", width=32, height=24, spp=4,
                         scheduler=local_cluster.scheduler_address)
    assert [s.output.name for s, _ in batch.saved] == ["palm.png"]
    assert [source for source, _ in batch.failed] == [str(bad)]


def test_a_paper_batch_on_the_cluster_is_the_local_figure(local_cluster, tmp_path):
    # one camera and one point radius for the batch, and the grid, as locally: the same files

    rng = np.random.default_rng(3)
    np.save(tmp_path / "a.npy", rng.normal(size=(150, 3)))
    np.save(tmp_path / "b.npy", rng.normal(size=(300, 3)) + [4.0, 0, 0])
    sources = [str(tmp_path / "a.npy"), str(tmp_path / "b.npy")]
    flags = ["--look", "paper", *TINY]
    assert main(["render", *sources, "--out-dir", str(tmp_path / "remote"), *flags,
                 "--grid", str(tmp_path / "remote.png"), "--labels",
                 "--scheduler", local_cluster.scheduler_address]) == 0
    assert main(["render", *sources, "--out-dir", str(tmp_path / "local"), *flags,
                 "--grid", str(tmp_path / "local.png"), "--labels"]) == 0
    assert (tmp_path / "remote.png").read_bytes() == (tmp_path / "local.png").read_bytes()
    alone = tmp_path / "alone"
    assert main(["render", sources[0], "--out-dir", str(alone), *flags]) == 0
    for name in ("a.png", "b.png"):
        assert (tmp_path / "remote" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    # and the figure is not what a.npy alone gives
    assert (alone / "a.png").read_bytes() != (tmp_path / "local" / "a.png").read_bytes()


# --------------------------------------------------------------------------- one still, split
def assert_same_result(remote, local):
    assert (remote.spp, remote.backend, remote.time_limited) == \
        (local.spp, local.backend, local.time_limited)
    for name in ("rgb", "alpha", "variance", "samples"):
        a, b = getattr(remote, name), getattr(local, name)
        assert (a is None) == (b is None), name
        if a is not None:
            np.testing.assert_array_equal(a, b, err_msg=name)
    assert remote.aovs.keys() == local.aovs.keys()
    for name in local.aovs:
        np.testing.assert_array_equal(remote.aovs[name], local.aovs[name], err_msg=name)


@pytest.mark.parametrize("changes", [
    dict(width=64, height=48, spp=16, pass_spp=4, seed=5),
    dict(width=64, height=48, spp=32, noise_threshold=0.05, min_spp=8, seed=2),
    dict(width=32, height=24, spp=8, pass_spp=2, backend="reference", background="transparent"),
    dict(width=32, height=24, spp=8, pass_spp=2, projection="orthographic", standard_view="top"),
    dict(width=32, height=24, spp=8, pass_spp=2, aperture=0.05, focus="auto"),
    dict(width=64, height=48, spp=32, seed=3, lighting="studio", splitting="learned"),
], ids=["fast", "adaptive", "reference", "orthographic", "lens", "learned-splitting"])
def test_one_still_split_over_the_workers_is_the_local_render(client, changes):
    spheres = read_spheres(PALM)
    settings = tiny_settings(**changes)
    queued = []
    remote, workers = cluster.render_split(spheres, settings, aovs=True, progress=False,
                                           client=client,
                                           on_pass=lambda work, futures: queued.append(
                                               (work.index, len(futures))))
    local = passes.render(spheres, settings, progress=False, aovs=True)
    assert workers == 2
    assert_same_result(remote, local)
    assert [index for index, _ in queued] == list(range(len(queued)))  # each pass once
    if settings.backend == "fast":  # every pass in chunks, for both workers
        assert all(chunks >= 2 for _, chunks in queued)
    if settings.noise_threshold is not None:  # adaptive: some pixels stopped early
        assert remote.samples.min() < settings.spp


def test_glowing_spheres_glow_on_the_workers_too(client):
    palm = read_spheres(PALM)
    emission = np.where((np.arange(len(palm)) % 9 == 0)[:, None], 3 * palm.colors, 0)
    spheres = SphereSet(palm.centers, palm.radii, palm.colors, emission)
    settings = tiny_settings(width=32, height=24, spp=4, lighting="none")
    remote, _ = cluster.render_split(spheres, settings, progress=False, client=client)
    local = passes.render(spheres, settings, progress=False)
    assert_same_result(remote, local)
    assert local.rgb.max() > 0  # lit by the spheres alone


def test_a_worker_killed_mid_still_still_gives_the_local_image(client):
    spheres = read_spheres(PALM)
    settings = tiny_settings(width=96, height=72, spp=32, pass_spp=2, seed=9)
    pids = client.run(os.getpid)
    killed = []

    def kill_a_busy_worker(work, futures):
        if work.index == 3 and not killed:
            deadline = time.monotonic() + 30
            while not killed and time.monotonic() < deadline:  # one that is tracing now
                busy = [w for w, keys in client.processing().items() if keys]
                if busy:
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    killed.append(pids[busy[0]])
                time.sleep(0.01)

    remote, _ = cluster.render_split(spheres, settings, progress=False, client=client,
                                     on_pass=kill_a_busy_worker)
    assert killed
    client.wait_for_workers(2, timeout=60)  # (the nanny starts another: later tests use it)
    assert not process_alive(killed[0])
    assert_same_result(remote, passes.render(spheres, settings, progress=False))


def process_alive(pid: int, wait: float = 10.0) -> bool:
    """Whether process ``pid`` is still there after up to ``wait`` seconds (a killed one
    lingers until its parent reaps it)."""
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        time.sleep(0.05)
    return True


def test_render_of_one_still_with_a_scheduler_splits_it(local_cluster, tmp_path, capsys):
    remote, local = tmp_path / "remote.exr", tmp_path / "local.exr"
    args = ["render", str(PALM), "--width", "48", "--height", "36", "--spp", "8"]
    assert main([*args, "-o", str(remote), "--scheduler", local_cluster.scheduler_address]) == 0
    assert "on 2 workers" in capsys.readouterr().err
    assert main([*args, "-o", str(local)]) == 0
    assert remote.read_bytes() == local.read_bytes()


@pytest.mark.parametrize("command", ["turntable", "render"])
def test_a_worker_with_another_holorender_fails_the_work_in_one_line(local_cluster, tmp_path,
                                                                     capsys, monkeypatch,
                                                                     command):
    # the client's code as if it had changed since the workers started
    monkeypatch.setattr(cluster, "code_digest", lambda: "0123456789ab")
    target = ["--frames", "2", "--out", str(tmp_path / "f")] if command == "turntable" else \
        ["-o", str(tmp_path / "a.png")]
    status = main([command, str(PALM), *target, *TINY,
                   "--scheduler", local_cluster.scheduler_address])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1, err
    assert "runs another holorender" in err and "the client's 0123456789ab" in err
    assert "install the same holorender on every worker" in err
    assert not list(tmp_path.rglob("*.png"))


def test_an_unreachable_scheduler_is_a_one_line_error_soon(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 2.0)
    started = time.perf_counter()
    status = main(["turntable", str(PALM), "--frames", "2", "--out", str(tmp_path / "f"),
                   *TINY, "--scheduler", "tcp://127.0.0.1:9"])
    elapsed = time.perf_counter() - started
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert elapsed < 15
    assert len(err.splitlines()) == 1 and err.startswith("holorender: error: --scheduler")
    status = main(["render", str(PALM), "-o", str(tmp_path / "a.png"), *TINY,
                   "--scheduler", "tcp://127.0.0.1:9"])
    assert status == 2 and not (tmp_path / "a.png").exists()


def test_commands_without_scheduler_do_not_import_dask():
    code = ("import sys; from holorender.cli import main; "
            "main(['render', %r, '-o', %r, '--width', '8', '--height', '6', '--spp', '1', "
            "'--quiet']); print('distributed' in sys.modules, 'dask' in sys.modules)")
    target = Path(shutil.os.environ.get("TMPDIR", "/tmp")) / f"nodask-{os.getpid()}.png"
    try:
        out = subprocess.run([sys.executable, "-c", code % (str(PALM), str(target))],
                             capture_output=True, text=True, check=True, timeout=120).stdout
    finally:
        target.unlink(missing_ok=True)
    assert out.split() == ["False", "False"]
