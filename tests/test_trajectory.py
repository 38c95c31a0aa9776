"""Films of trajectories: one camera and one color range for the film, spheres moved (not
rebuilt) between frames, counts that change, seeds, resume after a kill, a lost worker, the
MDAnalysis reader and the command.

Tiny images (32x24 .. 64x48), few samples and few frames.
"""

from __future__ import annotations

import builtins
import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from holorender.anim.frames import frames_on_disk, plan_run
from holorender.anim.trajectory import Trajectory, plan_film
from holorender.app.film import FilmJob, animate
from holorender.app.scene import load_scene
from holorender.cli import main
from holorender.errors import InputError
from holorender.formats.md import read_trajectory
from holorender.sources.atoms import AtomFrames, Atoms

ROOT = Path(__file__).resolve().parents[1]
LJ = ROOT / "scenes" / "lj.dump"
PSF = ROOT / "scenes" / "tip125_tric_C36.psf"
DCD = ROOT / "scenes" / "tip125_tric_C36.dcd"
SMALL = dict(width=32, height=24, spp=4, max_depth=3)


def pixels(path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image, dtype=np.float32)


def lattice_frames(moves, n: int = 27, energies=None) -> AtomFrames:
    """Frames of ``n`` carbon atoms on a 3x3x3 lattice 3 Å apart; ``moves[f]``: the shift
    ``(3,)`` of atom 0 in frame ``f``; ``energies[f]``: each atom's ``energy`` there."""
    grid = np.stack(np.meshgrid(*[np.arange(3.0)] * 3, indexing="ij"), -1).reshape(-1, 3) * 3
    frames = []
    for f, move in enumerate(moves):
        p = grid[:n].copy()
        p[0] += move
        props = {} if energies is None else {"energy": np.asarray(energies[f], float)}
        frames.append(Atoms(p, elements=np.full(n, "C"), properties=props,
                            source=f"lattice[{f}]"))
    return AtomFrames.of(frames, "lattice")


def carbon_scene(**values):
    return load_scene(LJ, {**SMALL, **values})


# --------------------------------------------------------------------------- the plan
def test_the_camera_is_framed_on_every_frame_or_the_first_by_choice():
    frames = lattice_frames([(0, 0, 0), (0, 0, 0), (-40.0, 0, 0)])
    scene = carbon_scene()
    everything = plan_film(scene, frames, range(3))
    first = plan_film(scene, frames, range(3), frame_on="first")
    center, radius = np.array(everything.frame_to[:3]), everything.frame_to[3]
    # the atom that wanders off in frame 2 is inside the film's framing sphere...
    assert np.linalg.norm(frames[2].positions - center, axis=1).max() < radius
    # ...and outside the first frame's
    c1, r1 = np.array(first.frame_to[:3]), first.frame_to[3]
    assert np.linalg.norm(frames[2].positions[0] - c1) > r1
    assert np.linalg.norm(frames[0].positions - c1, axis=1).max() < r1
    assert everything.counts == (27, 27) and first.counts is None


def test_colors_by_a_property_use_one_range_over_the_whole_film():
    energies = [np.linspace(0, 1, 27), np.linspace(0, 10, 27)]
    frames = lattice_frames([(0, 0, 0), (0, 0, 0)], energies=energies)
    scene = carbon_scene(atom_color_by="energy")
    plan = plan_film(scene, frames, range(2))
    assert plan.color_range == (0.0, 10.0)
    film = Trajectory(scene, plan, frames=frames)
    a = film.scene.frame_spheres(frames[0])[0].colors
    b = film.scene.frame_spheres(frames[1])[0].colors
    assert np.allclose(a[0], b[0])  # energy 0 in both frames: one color
    assert not np.allclose(a[26], b[26])  # 1 in frame 0, 10 in frame 1: other colors
    # a still of frame 0 alone spans its own range (0..1): its atom 26 takes the top color,
    # which in the film belongs to energy 10 (frame 1's atom 26) alone
    still = load_scene(LJ, {**SMALL, "atom_color_by": "energy"}).frame_spheres(frames[0])[0]
    assert np.allclose(still.colors[26], b[26]) and not np.allclose(still.colors[26], a[26])


# --------------------------------------------------------------------------- cheap frames
def test_the_scene_is_built_once_and_moved_frames_are_the_fresh_build():
    scene = carbon_scene(spp=8)
    frames = scene.frames()
    plan = plan_film(scene, frames, range(5))
    film = Trajectory(scene, plan, frames=frames)
    images = [film.render_frame(k).rgb for k in range(5)]
    assert film.builds == 1  # five frames, one build: the spheres were moved
    assert not np.allclose(images[0], images[4])  # they did move
    # frame 4 of the film, built afresh for it alone (the same camera), is the moved frame
    alone = Trajectory(scene, dataclasses.replace(plan, indices=(4,)), frames=frames)
    fresh = alone.render_frame(0).rgb
    assert np.abs(fresh - images[4]).mean() < 1e-3 * max(float(images[4].mean()), 1e-3)


def test_colors_of_a_property_that_changes_are_set_not_rebuilt():
    rng = np.random.default_rng(3)
    energies = [rng.uniform(0, 1, 27) for _ in range(3)]
    frames = lattice_frames([(0, 0, 0), (0.5, 0, 0), (1.0, 0, 0)], energies=energies)
    # (under the studio light: the recolored glossy lobes keep the first colors' sampling,
    # whose noise stays within the bound there; the box's brighter headlight makes more)
    scene = carbon_scene(atom_color_by="energy", spp=8, lighting="studio")
    plan = plan_film(scene, frames, range(3))
    film = Trajectory(scene, plan, frames=frames)
    images = [film.render_frame(k).rgb for k in range(3)]
    assert film.builds == 1  # moved and recolored
    alone = Trajectory(scene, dataclasses.replace(plan, indices=(2,)), frames=frames)
    fresh = alone.render_frame(0).rgb
    assert np.abs(fresh - images[2]).mean() < 1e-3 * float(images[2].mean())
    assert np.abs(images[1] - images[2]).mean() > 10 * np.abs(fresh - images[2]).mean()


def test_a_count_that_changes_builds_that_frame_afresh_and_says_so_once(tmp_path):
    told = []
    grid = np.stack(np.meshgrid(*[np.arange(4.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    text = []
    for step, (n, shift) in enumerate([(64, 0.0), (60, 0.1), (60, 0.2), (64, 0.3)]):
        text += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(n),
                 "ITEM: BOX BOUNDS pp pp pp", "0 4", "0 4", "0 4", "ITEM: ATOMS id type x y z"]
        text += [f"{i + 1} {1 + i % 2} {x + shift} {y} {z}" for i, (x, y, z) in
                 enumerate(grid[:n])]
    dump = tmp_path / "deleted.dump"
    dump.write_text("\n".join(text) + "\n")
    run = animate(dump, tmp_path / "out", progress=False, announce=told.append, **SMALL)
    assert run.rendered == [0, 1, 2, 3]
    assert len(told) == 1 and "particle count changes" in told[0] and "60 to 64" in told[0]
    scene = load_scene(dump, SMALL)
    film = Trajectory(scene, plan_film(scene, scene.frames(), range(4)))
    for k in range(4):
        film.render_frame(k)
    assert film.builds == 3  # frame 0, then 1 (fewer) and 3 (more); frame 2 moved


def test_the_first_frames_bonds_are_kept_while_the_count_holds():
    # a chain of carbons 1.4 A apart; frame 1 pulls atom 0 1 A away, past the bond cutoff
    chain = np.zeros((6, 3))
    chain[:, 0] = 1.4 * np.arange(6)
    pulled = chain.copy()
    pulled[0, 0] -= 1.0
    frames = AtomFrames.of([Atoms(p, elements=np.full(6, "C"), source=f"chain[{i}]")
                            for i, p in enumerate((chain, pulled))], "chain")
    scene = carbon_scene(atom_style="ball-and-stick", bonds="distance")
    film = Trajectory(scene, plan_film(scene, frames, range(2)), frames=frames)
    film.render_frame(0)
    n0 = len(film.spheres)
    film.render_frame(1)
    assert len(film.spheres) == n0 and film.builds == 1  # the bond of frame 0 is drawn
    assert len(scene.frame_spheres(frames[1])[0]) < n0  # a still of frame 1 has lost it


def test_an_orbit_turns_the_camera_or_with_lights_follow_the_spheres():
    frames = lattice_frames([(0, 0, 0)] * 3)
    scene = carbon_scene(spp=8)
    plan = plan_film(scene, frames, range(3))
    still = Trajectory(scene, plan, frames=frames)
    orbit = Trajectory(scene, plan, orbit=90, frames=frames)
    spin = Trajectory(scene, plan, orbit=90, lights_follow=True, frames=frames)
    images = {name: [film.render_frame(k).rgb for k in range(3)]
              for name, film in (("still", still), ("orbit", orbit), ("spin", spin))}
    assert np.abs(images["still"][2] - images["still"][0]).mean() < 1e-6  # nothing moves
    for name in ("orbit", "spin"):
        assert np.abs(images[name][2] - images[name][0]).mean() > 1e-3  # the view turns
    assert spin.builds == orbit.builds == 1
    # the spheres turned in front of the lights, or the camera about them: other shading
    assert np.abs(images["spin"][2] - images["orbit"][2]).mean() > 1e-4


# --------------------------------------------------------------------------- flicker
def test_with_the_same_seed_what_does_not_move_does_not_shimmer():
    frames = lattice_frames([(0, 0, 0), (0, 0, 0)])
    scene = carbon_scene(spp=2)
    plan = plan_film(scene, frames, range(2))
    same = Trajectory(scene, plan, seeds="same", frames=frames)
    fresh = Trajectory(scene, plan, seeds="fresh", frames=frames)
    a, b = same.render_frame(0).rgb, same.render_frame(1).rgb
    assert np.array_equal(a, b)  # nothing moved, nothing changed
    c, d = fresh.render_frame(0).rgb, fresh.render_frame(1).rgb
    assert np.abs(c - d).mean() > 1e-3  # the noise of 2 spp, drawn anew
    assert Trajectory(scene, plan, orbit=30, frames=frames).same_seed is False  # auto


# --------------------------------------------------------------------------- the film on disk
def test_animate_writes_the_selected_frames_and_a_video(tmp_path):
    run = animate(LJ, tmp_path / "f", frames="1:5:2", video=tmp_path / "lj.gif",
                  progress=False, **SMALL)
    assert run.rendered == [0, 1] and run.frames == 2
    assert sorted(p.name for p in (tmp_path / "f").iterdir()) == [
        ".turntable.json", "frame_0000.png", "frame_0001.png"]
    with Image.open(tmp_path / "lj.gif") as gif:
        assert gif.n_frames == 2
    # resumed with other frames: refused, naming what differs
    with pytest.raises(InputError, match="indices"):
        animate(LJ, tmp_path / "f", frames="0:4:2", resume=True, progress=False, **SMALL)


def test_a_killed_run_resumes_where_it_stopped(tmp_path):
    out = tmp_path / "frames"
    argv = [sys.executable, "-m", "holorender", "animate", str(LJ), "-o", str(out),
            "--width", "64", "--height", "48", "--spp", "64", "--quiet"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen(argv, env=env)
    try:
        deadline = time.monotonic() + 120
        while not (out / "frame_0001.png").exists() and time.monotonic() < deadline:
            time.sleep(0.02)
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait()
    done = sorted(frames_on_disk(out))
    assert 2 <= len(done) < 5, done  # killed mid-film
    before = {i: (out / f"frame_{i:04d}.png").stat().st_mtime_ns for i in done}
    assert main(["animate", str(LJ), "-o", str(out), "--width", "64", "--height", "48",
                 "--spp", "64", "--quiet", "--resume"]) == 0
    assert sorted(frames_on_disk(out)) == [0, 1, 2, 3, 4]
    for i in done:  # the frames that were there were kept, not rendered again
        assert (out / f"frame_{i:04d}.png").stat().st_mtime_ns == before[i]
    # and the film is the one an uninterrupted run makes
    whole = tmp_path / "whole"
    assert main(["animate", str(LJ), "-o", str(whole), "--width", "64", "--height", "48",
                 "--spp", "64", "--quiet"]) == 0
    for i in range(5):
        name = f"frame_{i:04d}.png"
        assert np.abs(pixels(out / name) - pixels(whole / name)).mean() < 0.5


# --------------------------------------------------------------------------- the cluster
def test_a_worker_lost_mid_film_still_gives_every_frame_once(tmp_path):
    distributed = pytest.importorskip("distributed")
    from holorender.app import cluster

    scene = carbon_scene()
    frames = scene.frames()
    plan = plan_film(scene, frames, range(5))
    run, todo = plan_run(scene.settings, tmp_path, 5, "png", False, None, {"film": "lj"})
    killed = []

    def kill_first(index, out):
        if not killed:
            os.kill(out["pid"], signal.SIGKILL)
            killed.append(index)

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as c, \
            distributed.Client(c, set_as_default=False) as client:
        client.wait_for_workers(2, timeout=60)
        cluster.render_job_cluster(
            lambda: FilmJob(scene, plan, 0.0, False, "auto", False, cluster.code_digest()),
            run, todo, progress=False, client=client, on_frame=kill_first)
    assert killed and sorted(run.rendered) == [0, 1, 2, 3, 4]
    local = Trajectory(scene, plan, frames=frames)
    for k in range(5):  # the workers' frames are the local film's
        on_disk = pixels(tmp_path / f"frame_{k:04d}.png") / 255
        here = np.clip(local.render_frame(k).rgb, 0, 1) ** (1 / 2.2)
        assert np.abs(on_disk[..., :3] - here).mean() < 0.05


# --------------------------------------------------------------------------- MDAnalysis
def test_a_topology_and_its_dcd_are_read_frame_by_frame():
    pytest.importorskip("MDAnalysis")
    frames = read_trajectory(PSF, DCD)
    assert len(frames) == 10
    a, b = frames[0], frames[9]
    assert len(a) == 375 and a.elements[:3].tolist() == ["O", "H", "H"]
    assert a.cell.shape == (3, 3) and a.pbc.all() and a.bonds.shape[1] == 2
    assert not np.allclose(a.positions, b.positions)  # the water moved
    assert np.allclose(frames[0].positions, a.positions)  # and frame 0 reads back the same


@pytest.mark.parametrize("kind", ["xtc", "trr"])
def test_an_xtc_or_trr_is_read_frame_by_frame_too(tmp_path, kind):
    mda = pytest.importorskip("MDAnalysis")
    universe = mda.Universe(str(PSF), str(DCD))
    path = tmp_path / f"water.{kind}"
    with mda.Writer(str(path), universe.atoms.n_atoms) as writer:
        for _ in universe.trajectory[:4]:
            writer.write(universe.atoms)
    frames = read_trajectory(PSF, path)
    assert len(frames) == 4
    # XTC keeps 3 decimals of nm (0.01 A); frames read out of order are still the right ones
    for i in (3, 0, 2):
        assert np.allclose(frames[i].positions, read_trajectory(PSF, DCD)[i].positions,
                           atol=0.011)


def test_without_mdanalysis_a_trajectory_is_one_line_naming_the_extra(monkeypatch):
    real = builtins.__import__

    def no_mda(name, *args, **kwargs):
        if name.startswith("MDAnalysis"):
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_mda)
    with pytest.raises(InputError) as e:
        read_trajectory(PSF, DCD)
    assert "holorender[md]" in str(e.value) and "\n" not in str(e.value)


def test_the_command_refuses_bad_flags_in_one_line(tmp_path, capsys):
    for flags, said in ((["--frames", "0:x"], "--frames"), (["--frames", "3:1"], "--frames"),
                        (["--orbit", "far"], "--orbit"),
                        (["--trajectory", str(tmp_path / "none.dcd")], "none.dcd")):
        source = str(PSF if "--trajectory" in flags else LJ)
        assert main(["animate", source, "-o", str(tmp_path / "o"), *flags]) == 2
        err = capsys.readouterr().err.strip()
        assert said in err and len(err.splitlines()) == 1, err
    # a trajectory named as the source: the line says how to name its topology
    assert main(["animate", str(DCD), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "--trajectory" in err and len(err.splitlines()) == 1, err
