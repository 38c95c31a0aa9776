"""``hr.show``: the viewer as a notebook widget.

In this process, the widget without a notebook: what it sends over its comm (captured) and
what a view of it sends (handed to it as the notebook would), on small images (48x36, a
few samples). Then for real: JupyterLab started headless on loopback, a notebook opened in
Debian's Chromium through Playwright, the widget's frames, a drag, ``w.camera`` and
``w.still`` from the kernel (skipped, saying why, where JupyterLab, Playwright or Chromium
is missing).
"""

from __future__ import annotations

import contextlib
import gc
import io
import json
import os
import queue
import re
import time
import weakref
from pathlib import Path

import anywidget
import numpy as np
import pytest
from PIL import Image

import holorender as hr
from holorender.formats import save_spheres
from holorender.view import session, widget as view_widget

ROOT = Path(__file__).resolve().parents[1]
VIEW = ROOT / "holorender" / "view"
SETTINGS = dict(width=48, height=36, spp=8, lighting="studio", max_depth=4)


class Frontend:
    """A view of ``widget`` in the notebook, played in this process: what the widget sends
    it (``next``), and what it sends the widget (``say``), as the notebook hands it over."""

    def __init__(self, widget):
        self.widget, self.inbox = widget, queue.Queue()
        # (as JSON, as the comm sends it)
        widget.send = lambda content, buffers=None: self.inbox.put(
            (json.loads(json.dumps(content)), buffers))

    def say(self, **message) -> None:
        self.widget._received(self.widget, message, [])

    def next(self, kind: str, timeout: float = 30) -> tuple[dict, np.ndarray | None]:
        """The next message of type ``kind`` (those before it dropped), and a frame's
        image (RGB, uint8)."""
        while True:
            message, buffers = self.inbox.get(timeout=timeout)
            if message["type"] == kind:
                image = None
                if buffers:
                    image = np.asarray(Image.open(io.BytesIO(bytes(buffers[0]))).convert("RGB"))
                return message, image

    def converge(self, spp: int) -> tuple[dict, np.ndarray]:
        """Show each frame as it comes (saying so) until one has ``spp`` samples."""
        while True:
            frame, image = self.next("frame")
            self.say(op="shown", frame=frame["number"])
            if frame["spp"] == spp and not frame["moving"]:
                return frame, image


@contextlib.contextmanager
def shown(source, **settings):
    """``(widget, hello, frontend)``: ``hr.show(source, **settings)`` with a view, closed
    afterwards."""
    widget = hr.show(source, **settings)
    try:
        frontend = Frontend(widget)
        frontend.say(op="hello")
        yield widget, frontend.next("hello")[0], frontend
    finally:
        widget.close()


# ----------------------------------------------------------------------------------------
# The code: one loop, one camera and input module
# ----------------------------------------------------------------------------------------

def test_the_widgets_module_carries_the_pages_own_camera_and_input_code():
    controls = (VIEW / "controls.js").read_text()
    esm = view_widget.ViewWidget._esm
    assert controls in esm  # bundled as it is, in place of widget.js's import of it
    assert 'from "./controls.js"' not in esm and esm.rstrip().endswith("export default {render};")
    page = (VIEW / "page.html").read_text()
    assert 'import {attach, KEYS_HELP} from "/controls.js";' in page
    for code in (page, (VIEW / "widget.js").read_text()):  # the input code is in one place
        assert "pointerdown" not in code and "wheel" not in code and "ArrowLeft" not in code
    # one loop: the server's tabs and the widget's views are the same Session
    from holorender.view.server import Tab
    assert issubclass(Tab, session.Session) and issubclass(view_widget.WidgetSession,
                                                          session.Session)
    assert "frames" not in vars(Tab) and "frames" not in vars(view_widget.WidgetSession)


# ----------------------------------------------------------------------------------------
# The widget in this process
# ----------------------------------------------------------------------------------------

def test_frames_go_over_the_comm_as_pngs_and_wait_for_a_view_to_show_them(pile_file):
    with shown(pile_file, **SETTINGS) as (w, hello, frontend):
        assert isinstance(w, view_widget.ViewWidget)
        assert (hello["width"], hello["height"], hello["spheres"]) == (48, 36, 300)
        assert hello["frames"] == 1 and hello["views"][0] == "top"
        assert hello["options"]["look"] == [["shaded", "holodeck", "paper"], "shaded"]
        # before the view said it showed any, the widget sent a frame or two and waited
        first, image = frontend.next("frame")
        assert w._session.sent <= session.AHEAD
        assert first["moving"] and image.shape == (18, 24, 3)  # quick: half as wide and high
        frame, image = frontend.converge(8)
        assert frame["cap"] == 8 and len(frame["camera"]["look_from"]) == 3
        assert image.shape == (36, 48, 3)
        assert image.std() > 10  # the pile, lit, on its floor
        with pytest.raises(queue.Empty):  # converged: nothing more is rendered or sent
            frontend.next("frame", timeout=0.5)
        # a second view (the widget shown again) gets the hello and the last frame at once
        frontend.say(op="hello")
        frontend.next("hello")
        again, repeat = frontend.next("frame")
        assert again["number"] == frame["number"] and np.array_equal(repeat, image)


def test_python_and_the_view_talk_both_ways(pile_file, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with shown(pile_file, **SETTINGS) as (w, _, frontend):
        _, first = frontend.converge(8)
        start = w.camera

        frontend.say(op="orbit", azimuth=30, elevation=5)  # a drag in the view...
        assert w.camera["azimuth"] == pytest.approx(start["azimuth"] + 30)  # ...Python sees
        assert w.camera["elevation"] == pytest.approx(start["elevation"] + 5)
        frame, dragged = frontend.converge(8)
        assert frame["camera"]["azimuth"] == pytest.approx(start["azimuth"] + 30)
        assert np.abs(dragged.astype(float) - first).mean() > 2

        w.camera = {"azimuth": -60.0, "elevation": 35.0}  # Python moves the view
        frame, _ = frontend.converge(8)
        assert (frame["camera"]["azimuth"], frame["camera"]["elevation"]) == \
            pytest.approx((-60, 35))
        w.camera = "top"
        assert frontend.converge(8)[0]["camera"]["elevation"] == pytest.approx(90)
        w.camera = start  # a camera read back: the same view
        for key in ("look_from", "look_at", "distance", "azimuth", "elevation"):
            assert w.camera[key] == pytest.approx(start[key]), key
        with pytest.raises(hr.InputError, match=r"camera: unknown key 'azimut'"):
            w.camera = {"azimut": 3}
        with pytest.raises(hr.InputError, match=r"camera: look_at: must be 3 finite numbers"):
            w.camera = {"look_at": [0, 0]}
        with pytest.raises(hr.InputError, match=r"camera: focus is a lens's"):
            w.camera = {"focus": 3.0}

        # the settings: any of load_scene's, checked, re-rendered
        assert w.settings["look"] == "shaded" and w.settings["spp"] == 8
        w.settings.update(look="paper", spp=4)
        options, _ = frontend.next("options")
        assert options["options"]["look"][1] == "paper"
        frame, paper = frontend.converge(4)
        assert frame["cap"] == 4 and paper.mean() > first.mean() + 20  # the white paper look
        for key, value, said in [("spp", 0, "spp: must be a whole number >= 1, got 0"),
                                 ("look", "sepia", "look: must be one of"),
                                 ("colour", 1, "colour: unknown setting")]:
            with pytest.raises(hr.InputError, match=re.escape(said)):
                w.settings[key] = value
        assert (w.settings["look"], w.settings["spp"]) == ("paper", 4)  # nothing changed

        # a still of the view: the converged frame's own samples
        result = w.still("shot.png")
        assert Image.open(tmp_path / "shot.png").size == (48, 36) and result.spp == 4
        still = np.asarray(Image.open(tmp_path / "shot.png").convert("RGB"), float)
        assert np.abs(still - paper).mean() < 1
        big = w.still(tmp_path / "big.exr", spp=2, width=96, height=72)
        assert big.rgb.shape == (72, 96, 3) and big.spp == 2 and "depth" in big.aovs
        with pytest.raises(hr.InputError, match=r"shot\.jpg"):
            w.still("shot.jpg")

        # the scene file of the view renders it
        text = w.scene()
        assert text.startswith("# saved by holorender view") and 'look = "paper"' in text
        saved = w.scene(tmp_path / "view.toml")
        assert saved.read_text().startswith("# saved by holorender view: holorender render "
                                            "view.toml")
        rendered = hr.render(saved, progress=False)
        rendered.save(tmp_path / "again.png")
        again = np.asarray(Image.open(tmp_path / "again.png").convert("RGB"), float)
        assert np.abs(again - paper).mean() < 2  # (the camera re-derived from its numbers)
    with pytest.raises(hr.InputError, match="the widget is closed"):
        w.camera = "top"


def test_a_films_frames_step_by_the_slider_and_from_python(tmp_path):
    with shown(ROOT / "scenes" / "lj.dump", **{**SETTINGS, "spp": 2}) as (w, hello, frontend):
        assert hello["frames"] == 5 and hello["frame"] == 0 and w.frames == 5
        _, first = frontend.converge(2)
        frontend.say(op="frame", index=1)  # the slider, dragged: the last one counts
        frontend.say(op="frame", index=3)
        options, _ = frontend.next("options")
        frame, third = frontend.converge(2)
        assert frame["frame"] == 3 and w.frame == 3
        assert np.abs(third.astype(float) - first).mean() > 1  # the atoms moved
        assert "\n[atoms]\n" in w.scene() and "\nframe = 3\n" in w.scene()
        w.frame = -1
        assert frontend.converge(2)[0]["frame"] == 4
        with pytest.raises(hr.InputError, match=r"frame: must be a whole number in 0 \.\. 4"):
            w.frame = 5
        frontend.say(op="frame", index="two")
        error, _ = frontend.next("error")
        assert error["message"].startswith("frame: must be a whole number in 0 .. 4")


def test_atom_options_make_the_spheres_again_and_keep_the_camera():
    crystal = ROOT / "scenes" / "cristobalite.cif"

    def count(**options):
        return len(hr.load_scene(crystal, **options).spheres(lambda message: None))

    with shown(crystal, **{**SETTINGS, "spp": 2}) as (w, hello, frontend):
        assert hello["spheres"] == count()  # its field's picture: ball-and-stick
        _, first = frontend.converge(2)
        w.camera = {"azimuth": 10.0}
        camera = w.camera
        w.settings.update(atom_style="spacefill", hide=["O"])
        frontend.say(op="hello")
        spheres = frontend.next("hello")[0]["spheres"]  # made again, as render makes them
        assert spheres == count(atom_style="spacefill", hide=["O"]) != hello["spheres"]
        frame, silicon = frontend.converge(2)
        assert np.abs(silicon.astype(float) - first).mean() > 2
        for key in ("look_from", "look_at", "azimuth"):  # the camera stays where it was
            assert frame["camera"][key] == pytest.approx(camera[key]), key
        assert 'atom_style = "spacefill"' in w.scene() and 'hide = ["O"]' in w.scene()


def test_atoms_held_in_memory_show_as_a_file_would_and_a_list_of_them_is_a_film(tmp_path):
    ase_build = pytest.importorskip("ase.build")
    molecule = ase_build.molecule("C60")
    moved = [molecule.copy() for _ in range(3)]
    for step, atoms in enumerate(moved):
        atoms.positions += [0.5 * step, 0, 0]
    with shown(moved, **{**SETTINGS, "spp": 2}) as (w, hello, frontend):
        assert (hello["frames"], hello["spheres"]) == (3, 60)
        _, first = frontend.converge(2)
        frontend.say(op="frame", index=2)
        frame, last = frontend.converge(2)
        assert frame["frame"] == 2 and np.abs(last.astype(float) - first).mean() > 1
        saved = w.scene(tmp_path / "c60.toml")  # the spheres shown, frame 2, beside the file
        assert 'source = "c60.ply"' in saved.read_text()
        spheres = hr.load_scene(saved).spheres()
        assert len(spheres) == 60
        assert spheres.centers[:, 0].mean() == pytest.approx(molecule.positions[:, 0].mean()
                                                             + 1.0, abs=1e-4)


def test_spheres_from_python_and_what_the_page_may_not_ask(pile, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with shown(pile, **SETTINGS) as (w, hello, frontend):
        assert hello["spheres"] == 300 and hello["source"] == "spheres"
        frontend.converge(8)
        # the view writes no file: the kernel's Python does (still, scene)
        for op in ("save", "render"):
            frontend.say(op=op, path="x.toml")
            error, _ = frontend.next("error")
            assert error["message"].startswith(f"unknown op {op!r}")
        assert list(tmp_path.iterdir()) == []
        assert "# the source, a SphereSet, was held in memory" in w.scene()
        saved = w.scene("view.toml")  # and view.ply beside it: the spheres, its source
        assert 'source = "view.ply"' in saved.read_text()
        assert len(hr.load_scene(saved).spheres()) == len(pile)
    with pytest.raises(hr.InputError, match=r"missing\.scf: no such file"):
        hr.show(tmp_path / "missing.scf")
    with pytest.raises(hr.InputError, match=r"unknown setting 'colour'"):
        hr.show(pile, colour=1)


def listening_ports() -> set[int]:
    """The TCP ports this process listens on: its own sockets (by inode, from /proc/self/fd)
    that /proc/net's tables say are in LISTEN (state 0A)."""
    inodes = set()
    for fd in os.listdir("/proc/self/fd"):
        with contextlib.suppress(OSError):  # (an fd closed meanwhile)
            link = os.readlink(f"/proc/self/fd/{fd}")
            if link.startswith("socket:["):
                inodes.add(link[8:-1])
    ports = set()
    for table in ("tcp", "tcp6"):
        with contextlib.suppress(FileNotFoundError), open(f"/proc/self/net/{table}") as f:
            for line in f.readlines()[1:]:
                fields = line.split()
                if fields[3] == "0A" and fields[9] in inodes:
                    ports.add(int(fields[1].rpartition(":")[2], 16))
    return ports


@pytest.mark.skipif(not os.path.isdir("/proc/self/fd"), reason="reads Linux's /proc")
def test_the_widget_opens_no_port_and_adds_no_state_a_view_could_set(pile_file):
    # nothing outside the notebook's comm reaches the widget: no server of its own (its
    # requests come only by the comm's messages) and no synced trait of its own
    before = listening_ports()
    with shown(pile_file, **SETTINGS) as (w, _, frontend):
        frontend.converge(8)
        frontend.say(op="orbit", azimuth=10, elevation=0)
        frontend.converge(8)
        assert listening_ports() == before
        assert set(w.keys) - set(anywidget.AnyWidget().keys) == {"_css"}


def test_closing_the_widget_frees_its_scene(pile_file):
    with shown(pile_file, **SETTINGS) as (w, _, frontend):
        frontend.converge(8)
        viewer = weakref.ref(w._viewer)
    for _ in range(100):  # (its loops stop on their thread)
        gc.collect()
        if viewer() is None:
            break
        time.sleep(0.05)
    assert viewer() is None
    for use in (lambda: w.camera, lambda: w.settings["spp"], lambda: w.still("x.png"),
                lambda: w.scene()):
        with pytest.raises(hr.InputError, match="the widget is closed"):
            use()
    frontend.say(op="orbit", azimuth=1, elevation=0)  # a view still open: nothing happens
    with pytest.raises(queue.Empty):
        frontend.next("frame", timeout=0.3)


def test_the_view_fits_480_by_360_unless_a_size_is_given(pile_file):
    assert view_widget.display_size(hr.RenderSettings()) == {"width": 480, "height": 360}
    assert view_widget.display_size(hr.RenderSettings(width=1920, height=1080)) == \
        {"width": 480, "height": 270}
    assert view_widget.display_size(hr.RenderSettings(width=96, height=72)) == \
        {"width": 96, "height": 72}
    with shown(pile_file, spp=1, height=40) as (w, hello, _):  # a size given wins
        assert (w.settings["width"], w.settings["height"]) == (480, 40) == \
            (hello["width"], hello["height"])


# ----------------------------------------------------------------------------------------
# For real: JupyterLab, a notebook in Chromium
# ----------------------------------------------------------------------------------------

FRAME = "document.querySelector('.holorender-view img')"


def frame_pixels(page) -> np.ndarray:
    """The frame the widget shows, RGB."""
    data = page.evaluate(f"""async () => {{
        const blob = await (await fetch({FRAME}.src)).blob();
        return Array.from(new Uint8Array(await blob.arrayBuffer()));
    }}""")
    return np.asarray(Image.open(io.BytesIO(bytes(data))).convert("RGB"), float)


def wait_for(path: Path, page, timeout: float = 60) -> None:
    """Wait until the kernel has written ``path`` (the page kept alive meanwhile)."""
    for _ in range(int(timeout * 10)):
        if path.exists():
            return
        page.wait_for_timeout(100)
    raise AssertionError(f"{path.name} was not written")


def test_the_widget_in_jupyterlab_orbits_refines_and_writes_a_still(pile, tmp_path, browser):
    pytest.importorskip("jupyterlab", reason="JupyterLab is not installed (the test extra "
                                             "has it)")
    from jupyter_lab import notebook, open_notebook, run_cell, running_lab

    save_spheres(tmp_path / "pile.scf", pile)
    notebook(tmp_path / "view.ipynb",
             'import json\nimport holorender as hr\n'
             'w = hr.show("pile.scf", width=96, height=72, spp=4, lighting="studio", '
             'max_depth=4)\nw',
             'json.dump(w.camera, open("before.json", "w"))',
             'json.dump(w.camera, open("after.json", "w"))\n'
             'result = w.still("still.png")\nprint("still", result.rgb.shape, result.spp)',
             'json.dump(w.camera, open("top.json", "w"))')
    with running_lab(tmp_path) as (url, token):
        page, errors = open_notebook(browser, url, token, "view.ipynb")
        run_cell(page, 0)  # the widget: its first frame, then refined to 4 spp
        page.wait_for_function(f"{FRAME} && {FRAME}.dataset.spp === '4'", timeout=120_000)
        first = frame_pixels(page)
        assert first.shape == (72, 96, 3) and first.std() > 10
        run_cell(page, 1)
        wait_for(tmp_path / "before.json", page)
        before = json.loads((tmp_path / "before.json").read_text())

        frames = int(page.evaluate(f"{FRAME}.dataset.frames"))
        image = page.locator(".holorender-view img")
        image.scroll_into_view_if_needed()
        box = image.bounding_box()
        assert (box["width"], box["height"]) == (96, 72)  # its pixels, as rendered
        page.mouse.move(box["x"] + 20, box["y"] + 20)
        page.mouse.down()
        for step in range(1, 8):  # 84 px right, 28 down: -33.6 degrees azimuth, +11.2 up
            page.mouse.move(box["x"] + 20 + 12 * step, box["y"] + 20 + 4 * step)
            page.wait_for_timeout(30)
        page.mouse.up()
        page.wait_for_function(f"Number({FRAME}.dataset.frames) > {frames} && "
                               f"{FRAME}.dataset.spp === '4'", timeout=60_000)
        dragged = frame_pixels(page)
        assert np.abs(dragged - first).mean() > 2

        run_cell(page, 2)  # the kernel's w.camera followed the drag; w.still writes the view
        wait_for(tmp_path / "after.json", page)
        after = json.loads((tmp_path / "after.json").read_text())
        assert (after["azimuth"] - before["azimuth"]) % 360 == pytest.approx(360 - 33.6)
        assert after["elevation"] - before["elevation"] == pytest.approx(11.2)
        page.wait_for_function("document.body.innerText.includes('still (72, 96, 3) 4')",
                               timeout=60_000)
        still = np.asarray(Image.open(tmp_path / "still.png").convert("RGB"), float)
        assert np.abs(still - dragged).mean() < 1  # the converged frame is the still

        # a key on the clicked view turns it (the top view), not the notebook's cell
        frames = int(page.evaluate(f"{FRAME}.dataset.frames"))
        image.click()
        page.keyboard.press("1")
        page.wait_for_function(f"Number({FRAME}.dataset.frames) > {frames} && "
                               f"{FRAME}.dataset.spp === '4'", timeout=60_000)
        run_cell(page, 3)
        wait_for(tmp_path / "top.json", page)
        assert json.loads((tmp_path / "top.json").read_text())["elevation"] == \
            pytest.approx(90)
        assert page.evaluate("window.jupyterapp.shell.currentWidget.content.widgets.map("
                             "(cell) => cell.model.type)") == ["code"] * 4
        assert errors == []
