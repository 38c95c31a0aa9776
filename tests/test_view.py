"""``holorender view``: the viewer's model, its server, and the page in a real browser.

The model and the server run in this process on small images (48x36 .. 96x72, a few
samples); the flood runs against the command in a subprocess (160x120), whose memory it
measures; the browser tests drive Debian's Chromium (installed by ``.ci/run``) with
Playwright and skip, saying why, where either is missing. The tests of issue 20 attack the
server as a foreign page or script would: through real sockets, and in Chromium.
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import http.server
import json
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.parse
import urllib.request
from io import BytesIO
from pathlib import Path

import aiohttp
import drjit as dr
import numpy as np
import pytest
from PIL import Image

from holorender.app.scene import load_scene
from holorender.cli import main
from holorender.errors import InputError
from holorender.renderer.film import read_exr
from holorender.view import server as view_server
from holorender.view.server import ViewServer, listen
from holorender.view.viewer import Viewer

SETTINGS = dict(width=48, height=36, spp=8, lighting="studio", max_depth=4)


@pytest.fixture(scope="module")
def viewer(pile_file):
    return Viewer(load_scene(pile_file, **SETTINGS), announce=lambda message: None)


def converge(viewer, view):
    """Step ``view`` until it has every sample; its last frame."""
    frame = viewer.step(view, moving=False)
    while viewer.needs_work(view):
        frame = viewer.step(view, moving=False)
    return frame


def luminance(image) -> np.ndarray:
    return np.asarray(image.convert("L"), dtype=np.float64)


def assert_agrees(still_exr: Path, rgb: np.ndarray) -> None:
    """A still (an EXR with its variance layer) and a converged frame agree within noise:
    the same samples but for a camera re-derived from the saved numbers (sphere edges may
    flip a sample). Measured: 0.05 % mean difference, 1.4 % of pixels above 1e-3."""
    still = read_exr(still_exr)
    difference = np.abs(still["rgb"] - rgb)
    sigma = np.sqrt(np.maximum(still["variance"], 1e-12))
    assert difference.mean() < 0.005 * rgb.mean()
    assert (difference > 4 * sigma + 1e-4).any(axis=-1).mean() < 0.01


# ----------------------------------------------------------------------------------------
# The model
# ----------------------------------------------------------------------------------------

def test_the_camera_orbits_zooms_pans_and_resets(viewer):
    view = viewer.new_view()
    start = view.camera()
    view.orbit(30, 10)
    assert view.camera()["azimuth"] == pytest.approx(start["azimuth"] + 30)
    assert view.camera()["elevation"] == pytest.approx(start["elevation"] + 10)
    assert view.camera()["look_at"] == pytest.approx(start["look_at"])
    view.zoom(0.5)
    assert view.camera()["distance"] == pytest.approx(start["distance"] / 2)
    view.pan(0.1, 0.0)  # along the view's right: the target moves, so does the camera
    moved = np.subtract(view.camera()["look_at"], start["look_at"])
    assert np.linalg.norm(moved) == pytest.approx(0.1 * start["distance"] / 2)
    assert abs(moved[1]) < 1e-9  # sideways in a level view
    view.orbit(0, 500)
    assert view.camera()["elevation"] == 89.0  # never over the pole
    view.reset()
    back = view.camera()
    assert back.keys() == start.keys()
    for key, value in start.items():  # pytest.approx takes no nested dicts (pytest >= 9.2)
        assert back[key] == pytest.approx(value), key


def test_moving_frames_are_quarter_frames_and_compile_nothing(viewer):
    view = viewer.new_view()
    converge(viewer, view)
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()
        frames = []
        for _ in range(3):
            view.orbit(7, 2)
            frames.append(viewer.step(view, moving=True))
        view.zoom(0.9)
        still = converge(viewer, view)
        compiled = [k for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT
                    and not k.get("cache_hit")]
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    assert compiled == []
    assert all(f.moving and f.spp == 1 for f in frames) and still.spp == SETTINGS["spp"]
    # a quarter of the pixels: half the width and height (the page shows each 2x2)
    assert frames[-1].image.size == (24, 18) and still.image.size == (48, 36)
    assert not np.array_equal(luminance(frames[0].image), luminance(frames[-1].image))


def test_a_saved_view_renders_as_the_converged_frame(viewer, pile_file, tmp_path):
    view = viewer.new_view()
    view.orbit(-40, 15)
    view.zoom(0.8)
    view.pan(0.05, -0.03)
    converge(viewer, view)
    rgb, alpha = viewer.converged(view)
    saved = viewer.save_view(view, tmp_path / "shot.toml")
    text = saved.read_text()
    assert "look_from = [" in text and "look_at = [" in text and "spp = 8" in text
    assert load_scene(saved).source.resolve() == pile_file.resolve()  # relative to the file
    assert main(["render", str(saved), "-o", str(tmp_path / "shot.exr"), "--quiet"]) == 0
    assert alpha is None
    assert_agrees(tmp_path / "shot.exr", rgb)
    # and not the scene's default camera
    assert main(["render", str(pile_file), "-o", str(tmp_path / "default.exr"), "--quiet",
                 *[f"--{k.replace('_', '-')}={v}" for k, v in SETTINGS.items()]]) == 0
    assert np.abs(read_exr(tmp_path / "default.exr")["rgb"] - rgb).mean() > 0.01


def test_double_click_centers_on_the_sphere_under_the_cursor(viewer, pile):
    view = viewer.new_view()
    converge(viewer, view)
    origin = view.camera()["look_from"]
    # the pixel at the image center sees the pile; a corner above it sees the sky
    point = viewer.pick(view, 24, 18)
    distance_to_surface = np.abs(np.linalg.norm(pile.centers - viewer.to_data(point), axis=1)
                                 - pile.radii)
    assert distance_to_surface.min() < 1e-3
    assert viewer.recenter(view, 24, 18)
    assert view.camera()["look_at"] == pytest.approx(viewer.to_data(point))
    assert view.camera()["look_from"] == pytest.approx(origin)
    sky = viewer.new_view()
    sky.orbit(0, -25)  # from a little below the pile's center: the top left sees the sky
    assert viewer.pick(sky, 0, 0) is None and not viewer.recenter(sky, 0, 0)
    with pytest.raises(InputError, match=r"outside the 48x36 image"):
        viewer.pick(view, 60, 5)


def test_orthographic_zoom_standard_views_and_focus_at_a_point(pile_file, pile, tmp_path):
    """An orthographic view zooms by its height (its camera stays), turns to a standard
    view and is saved with its height; a lens focuses on the point under the cursor, its
    distance along the view's axis, and is saved with that focus; the saved views render
    as the converged frames."""
    ortho = Viewer(load_scene(pile_file, projection="orthographic", **SETTINGS),
                   announce=lambda message: None)
    view = ortho.new_view()
    start = view.camera()
    view.zoom(0.5)
    assert view.camera()["view_height"] == pytest.approx(start["view_height"] / 2)
    assert view.camera()["distance"] == pytest.approx(start["distance"])
    view.standard("top")
    assert view.camera()["elevation"] == pytest.approx(90)
    np.testing.assert_allclose(np.subtract(view.camera()["look_from"], start["look_at"]),
                               [0, start["distance"], 0], atol=1e-6)
    view.pan(0.1, 0.0)  # from the top too: along the image's right, +x
    moved = np.subtract(view.camera()["look_at"], start["look_at"])
    np.testing.assert_allclose(moved, [0.1 * start["view_height"] / 2, 0, 0], atol=1e-6)
    with pytest.raises(InputError, match="view: must be one of top, bottom"):
        view.standard("above")
    converge(ortho, view)
    saved = ortho.save_view(view, tmp_path / "top.toml")
    assert "view_height = " in saved.read_text() and "standard_view" not in saved.read_text()
    assert main(["render", str(saved), "-o", str(tmp_path / "top.exr"), "--quiet"]) == 0
    assert_agrees(tmp_path / "top.exr", ortho.converged(view)[0])

    lens = Viewer(load_scene(pile_file, aperture=0.15, **SETTINGS),
                  announce=lambda message: None)
    view = lens.new_view()
    with pytest.raises(InputError, match="no lens"):
        Viewer(load_scene(pile_file, **SETTINGS), announce=lambda m: None).focus_at(
            view, 10, 10)
    assert lens.focus_at(view, 24, 18)
    point = lens.pick(view, 24, 18)
    forward = view.target - view.origin
    expected = (point - view.origin) @ forward / np.linalg.norm(forward) * \
        lens.renderer.built.unit
    assert view.camera()["focus"] == pytest.approx(expected)
    sky = lens.new_view()
    sky.orbit(0, -25)  # the top left sees the sky: nothing to focus on, nothing changes
    assert not lens.focus_at(sky, 0, 0) and sky.focus is None
    converge(lens, view)
    saved = lens.save_view(view, tmp_path / "lens.toml")
    assert f"focus = {view.camera()['focus']!r}" in saved.read_text()
    assert main(["render", str(saved), "-o", str(tmp_path / "lens.exr"), "--quiet"]) == 0
    assert_agrees(tmp_path / "lens.exr", lens.converged(view)[0])


def test_the_pickers_rebuild_and_refuse_bad_values(pile_file):
    viewer = Viewer(load_scene(pile_file, **SETTINGS), announce=lambda message: None)
    view = viewer.new_view()
    shaded = converge(viewer, view)
    viewer.set_option("look", "paper")
    assert viewer.options()["look"][1] == "paper" and viewer.needs_work(view)
    paper = converge(viewer, view)
    assert luminance(paper.image).mean() > luminance(shaded.image).mean() + 20  # white
    viewer.set_option("background", "black")
    assert viewer.settings.background == (0.0, 0.0, 0.0)
    assert viewer.options()["background"][1] == "black"
    with pytest.raises(InputError, match=r"material: must be one of .*got 'wood'"):
        viewer.set_option("material", "wood")
    with pytest.raises(InputError, match=r"spp: not a setting the viewer changes"):
        viewer.set_option("spp", "4")
    with pytest.raises(InputError, match=r"x\.png: a view is saved as a \.toml scene file"):
        viewer.save_view(view, "x.png")


# ----------------------------------------------------------------------------------------
# The server, in this process
# ----------------------------------------------------------------------------------------

@pytest.fixture
def served(request, tmp_path):
    """``(server, url)``: a ViewServer over ``viewer`` (or the viewer fixture named by an
    indirect parameter) on a free port, its loop on a thread, writing into ``tmp_path``;
    the lines it says are ``server.said``. Stopped afterwards."""
    viewer = request.getfixturevalue(getattr(request, "param", "viewer"))
    said = []
    server = ViewServer(viewer, folder=tmp_path, announce=said.append)
    server.said = said
    loop = asyncio.new_event_loop()
    url = loop.run_until_complete(server.start(listen(0)))
    thread = threading.Thread(target=loop.run_forever, daemon=True)
    thread.start()
    yield server, url
    asyncio.run_coroutine_threadsafe(server.stop(), loop).result(30)
    loop.call_soon_threadsafe(loop.stop)
    thread.join(10)


def socket_url(url, token=None) -> str:
    """The socket's URL of the page at ``url`` (``http://HOST:PORT/?token=T``), with the
    page's token or ``token``."""
    base, _, given = url.partition("/?token=")
    return f"{base}/ws?token={given if token is None else token}"


def talk(url, script, token=None, **connect):
    """Open a WebSocket to the server whose page is at ``url``, as its page does (with its
    token) but for ``token`` and ``connect``'s arguments to ``ws_connect`` (``headers``,
    ``origin``), and run ``script(ws)`` (a coroutine function) against it; its result."""
    async def run():
        async with aiohttp.ClientSession() as session:
            async with session.ws_connect(socket_url(url, token), **connect) as ws:
                return await script(ws)
    return asyncio.run(run())


async def next_message(ws, kind):
    while True:
        message = await asyncio.wait_for(ws.receive(), 30)
        if message.type.name == "TEXT" and json.loads(message.data)["type"] == kind:
            return json.loads(message.data)


def test_the_server_listens_on_loopback_and_answers_bad_requests_with_errors(served):
    server, url = served
    assert url.startswith("http://127.0.0.1:")

    async def script(ws):
        hello = await next_message(ws, "hello")
        replies = []
        for bad in ["not json", json.dumps([1]), json.dumps({"op": "fly"}),
                    json.dumps({"op": "orbit", "azimuth": "left", "elevation": 0}),
                    json.dumps({"op": "zoom", "factor": -1}),
                    json.dumps({"op": "set", "key": "look", "value": "sepia"}),
                    json.dumps({"op": "recenter", "x": 1e6, "y": 0}),
                    json.dumps({"op": "save", "path": ""}),
                    json.dumps({"op": "view", "name": "above"}),
                    json.dumps({"op": "focus", "x": 1, "y": 1})]:
            await ws.send_str(bad)
            replies.append((await next_message(ws, "error"))["message"])
        await ws.send_str(json.dumps({"op": "orbit", "azimuth": 10, "elevation": 0}))
        frame = await next_message(ws, "frame")  # still serving
        return hello, replies, frame

    hello, replies, frame = talk(url, script)
    assert (hello["width"], hello["height"]) == (48, 36)
    assert hello["options"]["look"] == [["shaded", "holodeck", "paper"], "shaded"]
    assert "Expecting value" in replies[0]
    assert replies[1] == "a message is a JSON object with an 'op'"
    assert replies[2].startswith("unknown op 'fly' (one of orbit, zoom, pan, reset")
    assert replies[3] == "orbit: azimuth must be a finite number, got 'left'"
    assert replies[4] == "zoom: factor must be > 0, got -1"
    assert replies[5].startswith("look: must be one of")
    assert "outside the 48x36 image" in replies[6]
    assert replies[7] == "save: needs a file name"
    assert replies[8].startswith("view: must be one of top, bottom, front")
    assert replies[9].startswith("focus: the camera has no lens")
    assert hello["views"] == ["top", "bottom", "front", "back", "left", "right", "iso"]
    assert server.said == []  # nothing refused
    assert frame["spp"] >= 1 and len(frame["camera"]["look_from"]) == 3


def test_a_frame_that_fails_is_said_and_the_next_change_renders_again(served, monkeypatch):
    server, url = served
    step, failures = server.viewer.step, []

    def failing_once(view, moving=None):
        if not failures:
            failures.append(1)
            raise RuntimeError("out of memory")
        return step(view, moving)

    monkeypatch.setattr(server.viewer, "step", failing_once)

    async def script(ws):
        error = await next_message(ws, "error")
        await ws.send_str(json.dumps({"op": "orbit", "azimuth": 5, "elevation": 0}))
        return error, await next_message(ws, "frame")

    error, frame = talk(url, script)
    assert error["message"] == "rendering failed: out of memory"
    assert frame["spp"] >= 1


def test_two_tabs_see_one_scene_and_a_closed_tab_is_dropped(served):
    server, url = served

    async def script(ws):
        await next_message(ws, "frame")
        async with aiohttp.ClientSession() as session:
            async with session.ws_connect(socket_url(url)) as other:
                await next_message(other, "frame")
                tabs = len(server.tabs)
                await other.send_str(json.dumps({"op": "set", "key": "lighting",
                                                 "value": "sun"}))
                changed = [(await next_message(w, "options"))["options"]["lighting"][1]
                           for w in (other, ws)]
        for _ in range(100):
            if len(server.tabs) == 1:
                break
            await asyncio.sleep(0.05)
        return tabs, changed, len(server.tabs)

    tabs, changed, left = talk(url, script)
    assert tabs == 2 and changed == ["sun", "sun"] and left == 1
    server.viewer.set_option("lighting", "studio")


# ----------------------------------------------------------------------------------------
# Who may talk to the server, and where the page may write: attacks, through real sockets
# ----------------------------------------------------------------------------------------

def port_of(url) -> int:
    return int(re.match(r"http://[^:/]+:(\d+)/", url)[1])


def handshake(url, **connect) -> int:
    """The status a WebSocket handshake to ``url`` is answered with (101: let in)."""
    async def run():
        async with aiohttp.ClientSession() as session:
            try:
                async with session.ws_connect(url, **connect):
                    return 101
            except aiohttp.WSServerHandshakeError as exc:
                return exc.status
    return asyncio.run(run())


def get_status(url, headers=None) -> int:
    """The status a GET of ``url`` is answered with."""
    try:
        with urllib.request.urlopen(urllib.request.Request(url, headers=headers or {}),
                                    timeout=30) as response:
            return response.status
    except urllib.error.HTTPError as exc:
        return exc.code


def test_the_issues_attack_is_refused_and_the_file_stays(served, tmp_path_factory):
    """The report of issue 20: a script with a forged Origin and Host asked to save a scene
    file over a project's pyproject.toml, and did."""
    server, url = served
    project = tmp_path_factory.mktemp("project") / "pyproject.toml"
    project.write_text("[project]\nname = 'theirs'\n")

    async def script(ws):
        await next_message(ws, "hello")
        await ws.send_str(json.dumps({"op": "save", "path": str(project)}))
        return await next_message(ws, "saved")

    for token in ("", server.token):  # not even the right token gets a foreign page in
        with pytest.raises(aiohttp.WSServerHandshakeError, match="403"):
            talk(url, script, token, origin="http://evil.example",
                 headers={"Host": "attacker.example:8877"})
    assert project.read_text() == "[project]\nname = 'theirs'\n"
    assert len(server.said) == 1 and "refused GET '/ws': Host 'attacker.example:8877'" in \
        server.said[0]


FORGED = {  # what a request carries (besides its token) -> the line the server says
    "a foreign page's Origin": ({"origin": "http://evil.example"},
                                "Origin 'http://evil.example' is not this server's page"),
    "another local port's Origin": ({"origin": "http://127.0.0.1:9"},
                                    "Origin 'http://127.0.0.1:9' is not this server's page"),
    "a sandboxed page's Origin": ({"origin": "null"}, "Origin 'null' is not this server's page"),
    "a rebinding name's Host": ({"headers": {"Host": "attacker.example:{port}"}},
                                "Host 'attacker.example:{port}' is not 127.0.0.1:{port} or "
                                "localhost:{port} (DNS rebinding?)"),
    "a Host of another port": ({"headers": {"Host": "127.0.0.1:9"}}, "Host '127.0.0.1:9'"),
}


@pytest.mark.parametrize("forged", FORGED)
def test_a_forged_origin_or_host_is_refused_with_403_and_a_line(served, forged):
    server, url = served
    port = port_of(url)
    connect, said = FORGED[forged]
    connect = json.loads(json.dumps(connect).replace("{port}", str(port)))
    assert handshake(socket_url(url), **connect) == 403  # with the right token, even
    assert len(server.said) == 1
    assert server.said[0].startswith("holorender view: refused GET '/ws': "
                                     + said.replace("{port}", str(port)))
    assert server.token not in server.said[0]


@pytest.mark.parametrize("token", ["", "wrong-but-well-formed-token-0123456789abcdefgh", "tökén"])
def test_no_token_or_a_wrong_one_is_refused_for_the_socket_and_the_page(served, token):
    server, url = served
    base = url.partition("?")[0]
    assert handshake(socket_url(url, token)) == 403
    assert handshake(base + "ws") == 403  # no token at all
    assert get_status(f"{base}?token={urllib.parse.quote(token)}") == 403
    assert get_status(base) == 403
    why = "a wrong token" if token else "no token (open the URL printed at the start)"
    assert server.said == [f"holorender view: refused GET '/ws': {why}"]  # then the 10th...
    assert server.token not in server.said[0] and (not token or token not in server.said[0])


def test_the_servers_own_page_and_a_client_without_origin_are_let_in(served):
    server, url = served
    port = port_of(url)
    assert get_status(url) == 200
    assert handshake(socket_url(url), origin=f"http://127.0.0.1:{port}") == 101
    assert handshake(socket_url(url).replace("127.0.0.1", "localhost"),
                     origin=f"http://localhost:{port}") == 101
    assert handshake(socket_url(url)) == 101  # no Origin: not a browser; it has the token
    assert get_status(url.partition("?")[0] + "favicon.ico") == 204  # asks no token
    # the page's script: the same for every launch, so it asks no token (but the Host check)
    with urllib.request.urlopen(url.partition("?")[0] + "controls.js", timeout=30) as response:
        assert response.headers["Content-Type"].startswith("text/javascript")
        assert response.read().decode() == (Path(view_server.__file__).parent
                                            / "controls.js").read_text()
    assert server.said == []
    assert get_status(url.partition("?")[0] + "controls.js",
                      {"Host": f"evil.example:{port}"}) == 403


def test_a_scan_of_the_port_says_a_few_lines_not_hundreds(served):
    server, url = served
    base = url.partition("?")[0]

    async def scan():
        async with aiohttp.ClientSession() as session:
            for _ in range(250):
                async with session.get(base) as response:
                    assert response.status == 403
    asyncio.run(scan())
    assert server.said == ["holorender view: refused GET '/': no token (open the URL printed "
                           "at the start)"] + [
        f"holorender view: refused GET '/': no token (open the URL printed at the start) "
        f"({n} of these so far)" for n in (10, 100)]


def ask(url, *requests, until=("saved", "rendered", "error", "exists")):
    """Send ``requests`` to the server one after the other, each answered (a reply of a type
    in ``until``) before the next; the replies."""
    async def script(ws):
        await next_message(ws, "hello")
        replies = []
        for request in requests:
            await ws.send_str(json.dumps(request))
            while True:
                message = await asyncio.wait_for(ws.receive(), 60)
                if message.type.name == "TEXT" and json.loads(message.data)["type"] in until:
                    replies.append(json.loads(message.data))
                    break
        return replies
    return talk(url, script)


def test_writes_outside_the_folder_are_refused(served, tmp_path, tmp_path_factory):
    server, url = served
    outside = tmp_path_factory.mktemp("outside")
    victim = outside / "pyproject.toml"
    victim.write_text("theirs\n")
    image = outside / "photo.png"
    image.write_bytes(b"their photo")
    (tmp_path / "link.toml").symlink_to(victim)
    (tmp_path / "link.png").symlink_to(outside / "new.png")  # a link to nothing yet, outside
    (tmp_path / "up").symlink_to(outside)
    (tmp_path / "sub").mkdir()
    requests = [("save", "../victim.toml"), ("save", str(victim)), ("render", str(image)),
                ("save", "link.toml"), ("render", "link.png"), ("save", "up/pyproject.toml"),
                ("render", "sub/still.png"), ("save", "sub\\x.toml"), ("save", ".."),
                ("render", "sub"), ("save", "bell\a.toml")]
    replies = ask(url, *({"op": op, "path": path} for op, path in requests))
    assert [r["type"] for r in replies] == ["error"] * len(requests)
    said = [r["message"] for r in replies]
    folder = tmp_path.resolve()
    assert said[0] == (f"save: '../victim.toml' leads out of the folder: views and stills go "
                       f"into {folder}, by file name (--out-dir chooses the folder)")
    assert said[1].startswith(f"save: '{victim}' is an absolute path: views and stills go "
                              f"into {folder}")
    assert said[2].startswith(f"render: '{image}' is an absolute path")
    assert said[3] == (f"save: {folder / 'link.toml'} is a symbolic link (to {victim}): "
                       "holorender view writes plain files only")
    assert said[4].startswith(f"render: {folder / 'link.png'} is a symbolic link")
    assert said[5].startswith("save: 'up/pyproject.toml' names a folder")
    assert said[6].startswith("render: 'sub/still.png' names a folder")
    assert said[7].startswith("save: 'sub\\\\x.toml' names a folder")
    assert said[8].startswith("save: '..' leads out of the folder")
    assert said[9] == f"render: {folder / 'sub'} is a folder"
    assert said[10] == "save: 'bell\\x07.toml': a file name has no control characters"
    assert victim.read_text() == "theirs\n" and image.read_bytes() == b"their photo"
    assert sorted(p.name for p in outside.iterdir()) == ["photo.png", "pyproject.toml"]
    assert not (tmp_path.parent / "victim.toml").exists()
    assert list((tmp_path / "sub").iterdir()) == []


def test_a_file_the_server_did_not_write_is_replaced_only_when_asked(served, tmp_path):
    server, url = served
    notes, photo = tmp_path / "notes.toml", tmp_path / "shot.png"
    notes.write_text("# my notes\n")
    photo.write_bytes(b"my photo")
    replies = ask(url, {"op": "save", "path": "notes.toml"},
                  {"op": "save", "path": "notes.toml", "overwrite": "yes"},  # only true asks
                  {"op": "render", "path": " shot.png"})
    assert [(r["type"], r.get("name"), r.get("path")) for r in replies] == [
        ("exists", "notes.toml", str(notes.resolve())),
        ("exists", "notes.toml", str(notes.resolve())),
        ("exists", "shot.png", str(photo.resolve()))]
    assert notes.read_text() == "# my notes\n" and photo.read_bytes() == b"my photo"

    replies = ask(url, {"op": "save", "path": "notes.toml", "overwrite": True},
                  {"op": "save", "path": "notes.toml"},  # its own file: replaced unasked
                  {"op": "render", "path": "shot.png", "overwrite": True},
                  {"op": "render", "path": "shot.png"})
    assert [r["type"] for r in replies] == ["saved", "saved", "rendered", "rendered"]
    assert notes.read_text().startswith("# saved by holorender view")
    assert Image.open(photo).size == (48, 36)
    with notes.open("a") as f:  # edited since: no longer the server's to replace
        f.write("# my edit\n")
    assert [r["type"] for r in ask(url, {"op": "save", "path": "notes.toml"})] == ["exists"]
    assert notes.read_text().endswith("# my edit\n")


# ----------------------------------------------------------------------------------------
# The server under abuse
# ----------------------------------------------------------------------------------------

def raw_tab(url, receive_buffer=None) -> tuple[socket.socket, bytes]:
    """A WebSocket client on a plain socket, past the handshake, and the first byte the
    server sent on it (``b"\\x81"``: a text frame, the hello; ``b"\\x88"``: a close frame).
    ``receive_buffer``: the socket's receive buffer (None: the system's)."""
    port = port_of(url)
    sock = socket.socket()
    if receive_buffer is not None:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, receive_buffer)
    sock.connect(("127.0.0.1", port))
    sock.sendall((f"GET {socket_url(url).split(str(port), 1)[1]} HTTP/1.1\r\n"
                  f"Host: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                  f"Sec-WebSocket-Key: {base64.b64encode(os.urandom(16)).decode()}\r\n"
                  "Sec-WebSocket-Version: 13\r\n\r\n").encode())
    answer = b""
    while b"\r\n\r\n" not in answer:
        answer += sock.recv(1)
    assert answer.startswith(b"HTTP/1.1 101")
    return sock, sock.recv(1)


def stalled_client(url) -> socket.socket:
    """A tab that, past the first byte of its hello, never reads (its receive buffer small,
    so that the server's messages back up soon). Refused while the tabs are all taken, it
    tries again until one is free."""
    for _ in range(300):
        sock, first = raw_tab(url, receive_buffer=4096)
        if first == b"\x81":
            return sock
        sock.close()
        time.sleep(0.1)
    raise AssertionError("no tab was free")


def text_frame(text: str) -> bytes:
    """``text`` as a client's (masked) WebSocket frame."""
    payload = text.encode()
    n = len(payload)
    length = bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + n.to_bytes(2, "big")
    mask = os.urandom(4)
    return bytes([0x81]) + length + mask + bytes(np.frombuffer(payload, np.uint8)
                                                 ^ np.resize(np.frombuffer(mask, np.uint8), n))


def flood_unread(sock, bursts=100) -> None:
    """Send bursts of an orbit step (a frame to send) and requests that change nothing but
    are each answered with the pickers' options, some 400 bytes, and read nothing: the
    server's messages back up until it cuts the socket off (or stops reading it: then the
    sending stops)."""
    burst = text_frame(json.dumps({"op": "orbit", "azimuth": 2, "elevation": 0})) \
        + text_frame(json.dumps({"op": "set", "key": "look", "value": "shaded"})) * 200
    sock.settimeout(5)
    with contextlib.suppress(OSError):  # reset by the server, or a send that waits
        for _ in range(bursts):
            sock.sendall(burst)


def slow_link(sock: socket.socket) -> socket.socket:
    """``sock``, a listening socket, with a small send buffer for the connections it
    accepts, as over a slow link: a page that stops reading backs the server's messages
    up after some 100 kB, not after the 4 MB the kernel lets a loopback connection's
    buffer grow to (which takes the server ten seconds of answers to fill)."""
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 16)
    return sock


@pytest.fixture
def on_a_slow_link(monkeypatch):
    """``served``'s server, when asked for before it, on a :func:`slow_link`."""
    monkeypatch.setattr(sys.modules[__name__], "listen",
                        lambda port, listen=listen: slow_link(listen(port)))


def test_a_tab_that_stops_reading_is_dropped_and_the_others_go_on(on_a_slow_link, served,
                                                                   monkeypatch):
    server, url = served
    monkeypatch.setattr(view_server, "SEND_TIMEOUT", 0.5)
    sock = stalled_client(url)
    try:
        flood_unread(sock)
        for _ in range(600):
            if server.said and not server.tabs:
                break
            time.sleep(0.05)
        assert server.said == ["holorender view: dropped a tab that stopped reading"]
        assert not server.tabs

        async def script(ws):  # the server still answers
            await next_message(ws, "hello")
            return await next_message(ws, "frame")
        assert talk(url, script)["spp"] >= 1
    finally:
        sock.close()


def test_a_message_over_the_limit_closes_that_socket_only(served):
    server, url = served

    async def script(ws):
        await next_message(ws, "hello")
        await ws.send_str(json.dumps({"op": "save", "path": "x" * view_server.MAX_MESSAGE}))
        while (await asyncio.wait_for(ws.receive(), 30)).type.name not in ("CLOSE", "CLOSED"):
            pass
        return ws.close_code

    assert talk(url, script) == aiohttp.WSCloseCode.MESSAGE_TOO_BIG

    async def after(ws):
        return await next_message(ws, "hello")
    assert talk(url, after)["width"] == 48


def test_tabs_past_the_limit_are_told_so_and_a_burst_of_moves_is_one_move(served):
    server, url = served
    limit = view_server.MAX_TABS

    async def script(ws):
        hello = await next_message(ws, "hello")
        start = (await next_message(ws, "frame"))["camera"]["azimuth"]
        async with aiohttp.ClientSession() as session:  # the limit: one open here already
            others = [await session.ws_connect(socket_url(url)) for _ in range(limit + 2)]
            closed = [(await o.receive()).type.name == "CLOSE" and o.close_code for o in others]
            for other in others:
                await other.close()
        for _ in range(10_000):  # 10 degrees in thousandths, as fast as the socket takes them
            await ws.send_str('{"op": "orbit", "azimuth": 0.001, "elevation": 0}')
        await ws.send_str(json.dumps({"op": "recenter", "x": 1e6, "y": 0}))  # after the moves
        error = await next_message(ws, "error")
        await ws.send_str(json.dumps({"op": "zoom", "factor": 1}))  # a frame of the last camera
        camera = (await next_message(ws, "frame"))["camera"]
        return hello, start, closed, error, camera

    hello, start, closed, error, camera = talk(url, script)
    assert closed == [False] * (limit - 1) + [aiohttp.WSCloseCode.TRY_AGAIN_LATER] * 3
    assert server.said == ["holorender view: refused a tab: 8 are open"]
    assert "outside the 48x36 image" in error["message"]
    assert (camera["azimuth"] - start) % 360 == pytest.approx(10, abs=1e-6)


# ----------------------------------------------------------------------------------------
# The flood, against the command, its memory measured
# ----------------------------------------------------------------------------------------

FLOOD_SETTINGS = dict(width=160, height=120, spp=4, lighting="studio", max_depth=2)
RSS_MARGIN = 8 << 20  # bytes; measured: +1.5 .. +3.4 MiB over two floods, of 185 MiB (a
# leak of the views of the tabs a flood opens would be 8 x 0.6 MB a flood)


SLOW_VIEW = """if True:  # holorender view on a slow_link, dropping a tab after 1 s, not 10
    import socket, sys
    import holorender.view.server as server
    from holorender.cli import main

    def slow_link(port, listen=server.listen):
        sock = listen(port)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 16)
        return sock

    server.listen, server.SEND_TIMEOUT = slow_link, 1.0
    sys.exit(main(sys.argv[1:]))"""


def resident(pid: int) -> int:
    """The resident memory of process ``pid``, in bytes (``/proc/PID/statm``)."""
    with open(f"/proc/{pid}/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def flood(url, said) -> None:
    """The abuse of issue 20, once, against the server whose page is at ``url`` (``said``:
    the lines on its terminal, as they come): a message over the size limit, 10,000
    messages in a burst, a hundred tabs opened and dropped, a tab that stops reading. Each
    time the server answers or drops that client, and then still serves a new tab."""
    async def oversized(ws):
        await next_message(ws, "hello")
        await ws.send_str("x" * (1 << 20))
        while (await asyncio.wait_for(ws.receive(), 30)).type.name not in ("CLOSE", "CLOSED"):
            pass
        return ws.close_code
    # closed as too big; or, where the server closes its end with most of the message not
    # yet read, reset before the close frame is read
    assert talk(url, oversized) in (aiohttp.WSCloseCode.MESSAGE_TOO_BIG,
                                    aiohttp.WSCloseCode.ABNORMAL_CLOSURE)

    async def burst(ws):
        await next_message(ws, "hello")
        for i in range(10_000):
            await ws.send_str('{"op": "orbit", "azimuth": 0.01, "elevation": 0}' if i % 2
                              else "x")
        await ws.send_str(json.dumps({"op": "recenter", "x": 1e6, "y": 0}))
        while "outside" not in (await next_message(ws, "error"))["message"]:
            pass
    talk(url, burst)

    tabs = [raw_tab(url)[0] for _ in range(100)]  # all open at once, then cut off
    for tab in tabs:
        tab.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))  # a reset
        tab.close()

    dropped = said.count("holorender view: dropped a tab that stopped reading")
    with contextlib.closing(stalled_client(url)) as stalled:  # once the hundred are gone
        flood_unread(stalled)
        for _ in range(600):
            if said.count("holorender view: dropped a tab that stopped reading") > dropped:
                break
            time.sleep(0.05)
        else:
            raise AssertionError(f"the tab that stopped reading was not dropped: {said}")

    async def served(ws):  # and a new tab is served to the last sample
        await next_message(ws, "hello")
        while (await next_message(ws, "frame"))["spp"] < FLOOD_SETTINGS["spp"]:
            pass
    talk(url, served)


def test_the_server_stays_up_under_a_flood_and_its_memory_stays_bounded(pile_file, tmp_path):
    command = [sys.executable, "-c", SLOW_VIEW, "view", str(pile_file), "--no-browser",
               "--out-dir", str(tmp_path),
               *[f"--{k.replace('_', '-')}={v}" for k, v in FLOOD_SETTINGS.items()]]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    said = []
    try:
        url = re.search(r"(http://\S+)", process.stderr.readline())[1]
        threading.Thread(target=lambda: said.extend(line.rstrip("\n")
                                                    for line in process.stderr),
                         daemon=True).start()
        flood(url, said)  # once, so that what a flood first allocates is there before
        before = resident(process.pid)
        for _ in range(2):
            flood(url, said)
        after = resident(process.pid)
        print(f"resident memory: {before / 2**20:.1f} MiB before, {after / 2**20:.1f} MiB "
              f"after two more floods ({(after - before) / 2**20:+.1f} MiB)")
        assert after - before < RSS_MARGIN
        assert process.poll() is None
        process.send_signal(signal.SIGINT)
        assert process.wait(30) == 0
    finally:
        process.kill()
    # refused tabs said at the 1st, 10th, 100th; a line for each dropped tab, and no other
    refused = [line for line in said if "refused" in line]
    assert refused == ["holorender view: refused a tab: 8 are open"] + [
        f"holorender view: refused a tab: 8 are open ({n:,} of these so far)"
        for n in (10, 100, 1000)][:len(refused) - 1]
    assert len(refused) >= 3  # 92 and more a flood
    assert set(said) - set(refused) == {"holorender view: dropped a tab that stopped reading",
                                        "holorender view: stopped"}


# ----------------------------------------------------------------------------------------
# The page, in Chromium
# ----------------------------------------------------------------------------------------

def _distance(camera_text: str) -> float:
    return float(re.search(r"distance\s+([\d.]+)", camera_text)[1])


def wait_converged(page, spp=SETTINGS["spp"]):
    page.wait_for_function(f"document.getElementById('status').dataset.spp === '{spp}'",
                           timeout=60_000)


def shown(page) -> np.ndarray:
    """The frame the page shows, as luminance."""
    data = page.evaluate("""async () => {
        const blob = await (await fetch(document.getElementById('frame').src)).blob();
        return Array.from(new Uint8Array(await blob.arrayBuffer()));
    }""")
    return luminance(Image.open(BytesIO(bytes(data))))


def opened(browser, url, spp=SETTINGS["spp"]):
    """``(page, errors)``: ``url`` in a new 900x600 page, its first image converged (to
    ``spp``), and the list its script errors go to."""
    page = browser.new_page(viewport={"width": 900, "height": 600})
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(url)
    wait_converged(page, spp)
    return page, errors


def test_the_page_follows_a_drag_and_the_pickers_and_saves_the_view(served, browser,
                                                                   tmp_path):
    server, url = served
    page, errors = opened(browser, url)
    first, camera = shown(page), page.inner_text("#camera")
    assert "look_from" in camera and page.inner_text("#title").endswith("300 spheres")

    box = page.locator("#frame").bounding_box()
    page.mouse.move(box["x"] + 50, box["y"] + 50)
    page.mouse.down()
    for step in range(1, 8):
        page.mouse.move(box["x"] + 50 + 12 * step, box["y"] + 50 + 4 * step)
        page.wait_for_timeout(20)
    page.mouse.up()
    page.wait_for_function(f"document.getElementById('camera').textContent !== {camera!r}")
    wait_converged(page)
    dragged = shown(page)
    assert page.inner_text("#camera") != camera
    assert np.abs(dragged - first).mean() > 2

    # two fingers moving apart: closer to the target
    distance = page.evaluate("document.getElementById('camera').textContent")
    page.evaluate("""() => {
        const frame = document.getElementById('frame'), box = frame.getBoundingClientRect();
        const at = (id, x, type) => frame.dispatchEvent(new PointerEvent(type, {
            pointerId: id, pointerType: 'touch', isPrimary: id === 1, bubbles: true,
            clientX: box.left + x, clientY: box.top + 40}));
        at(1, 100, 'pointerdown'); at(2, 140, 'pointerdown');
        at(2, 200, 'pointermove'); at(1, 60, 'pointermove');
        at(1, 60, 'pointerup'); at(2, 200, 'pointerup');
    }""")
    page.wait_for_function(f"document.getElementById('camera').textContent !== {distance!r}")
    zoomed = page.inner_text("#camera")
    assert _distance(zoomed) < 0.5 * _distance(distance)  # the fingers spread 40 -> 140 px
    wait_converged(page)

    page.select_option("#pick-look", "paper")
    page.wait_for_function("document.getElementById('status').dataset.spp !== '8'")
    wait_converged(page)
    assert shown(page).mean() > dragged.mean() + 20  # the white paper look

    page.fill("#save-path", "dragged.toml")
    page.click("#save")
    page.wait_for_function("document.getElementById('job').textContent.startsWith('saved')")
    saved = tmp_path / "dragged.toml"
    assert 'look = "paper"' in saved.read_text()
    (tab,) = server.tabs
    rgb, alpha = server.viewer.converged(tab.view)
    assert main(["render", str(saved), "-o", str(tmp_path / "dragged.exr"), "--quiet"]) == 0
    assert_agrees(tmp_path / "dragged.exr", rgb)

    page.fill("#still-path", "still.png")
    page.click("#render")
    page.wait_for_function("document.getElementById('job').textContent.startsWith('rendered')",
                           timeout=60_000)
    assert (tmp_path / "still.png").stat().st_size > 0
    assert errors == []
    server.viewer.set_option("look", "shaded")


def test_the_page_asks_before_replacing_a_file_it_did_not_write(served, browser, tmp_path):
    server, url = served
    mine = tmp_path / "mine.toml"
    mine.write_text("# my notes\n")
    page = browser.new_page()
    errors, dialogs = [], []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(url)
    page.wait_for_function("document.getElementById('folder').textContent !== ''")
    assert page.inner_text("#folder") == f"files go into {tmp_path.resolve()}"
    page.fill("#save-path", "mine.toml")
    answers = [False, True]  # the user's answers to the dialogs, in turn; then no more

    def answer(dialog):
        dialogs.append((dialog.type, dialog.message))
        dialog.accept() if answers and answers.pop(0) else dialog.dismiss()

    def save_and_wait(start):
        page.evaluate("document.getElementById('job').textContent = ''")
        page.click("#save")
        page.wait_for_function(f"document.getElementById('job').textContent.startsWith('{start}')")

    page.on("dialog", answer)
    save_and_wait("not")
    assert page.inner_text("#job") == f"not replaced: {mine.resolve()}"
    assert mine.read_text() == "# my notes\n"
    save_and_wait("saved")
    assert mine.read_text().startswith("# saved by holorender view")
    save_and_wait("saved")  # the server's own file now: no question
    assert dialogs == [("confirm", f"{mine.resolve()} is already there (holorender view did "
                                   "not write it). Replace it?")] * 2
    page.fill("#save-path", "../mine.toml")
    page.click("#save")
    page.wait_for_function("document.getElementById('error').textContent !== ''")
    assert page.inner_text("#error").startswith("save: '../mine.toml' leads out of the folder")
    assert errors == []


class ForeignSite(http.server.BaseHTTPRequestHandler):
    """A page from another origin (``evil.example``, or another port of 127.0.0.1) that has
    learned the viewer's port and even its token: ``page`` is its HTML."""
    page = ""

    def do_GET(self):
        body = self.page.encode()
        self.send_response(200)
        self.send_header("Content-Type", "text/html")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


def test_another_site_in_the_browser_cannot_reach_the_viewer(served, browser):
    server, url = served
    port = port_of(url)
    ForeignSite.page = f"""<script>
      const ws = new WebSocket("ws://127.0.0.1:{port}/ws?token={server.token}");
      ws.onmessage = (e) => {{ document.title = "reached " + String(e.data).slice(0, 20); }};
      ws.onclose = (e) => {{ if (!document.title) document.title = "closed " + e.code; }};
    </script>"""
    site = http.server.ThreadingHTTPServer(("127.0.0.1", 0), ForeignSite)
    threading.Thread(target=site.serve_forever, daemon=True).start()
    try:
        page = browser.new_page()
        page.goto(f"http://evil.example:{site.server_port}/")  # --host-resolver-rules
        page.wait_for_function("document.title !== ''")
        assert page.title() == "closed 1006"  # refused at the handshake
        # DNS rebinding: evil.example now resolves to the viewer itself
        assert page.goto(f"http://evil.example:{port}/?token={server.token}").status == 403
        assert page.goto(url.partition("?")[0]).status == 403  # the page without the token
        assert page.goto(url).status == 200
    finally:
        site.shutdown()
    assert server.said == [
        f"holorender view: refused GET '/ws': Origin 'http://evil.example:{site.server_port}' "
        "is not this server's page",
        f"holorender view: refused GET '/': Host 'evil.example:{port}' is not 127.0.0.1:{port} "
        f"or localhost:{port} (DNS rebinding?)",
        "holorender view: refused GET '/': no token (open the URL printed at the start)"]


def test_a_page_of_another_site_cannot_make_the_viewer_write(served, browser, tmp_path):
    """All a foreign page can send, knowing the port and the token: a socket that asks to
    save as it opens, a fetch's POST, a form's POST, and the viewer's page in a frame (whose
    script would carry the viewer's own Origin). None reaches a view; nothing is written."""
    server, url = served
    port = port_of(url)
    base = f"http://127.0.0.1:{port}"
    ForeignSite.page = f"""
    <form method="post" action="{base}/ws?token={server.token}" target="sink">
      <input name="op" value="save"><input name="path" value="forged.toml"></form>
    <iframe name="sink"></iframe>
    <iframe src="{url}"></iframe>
    <script>
      const ws = new WebSocket("ws://127.0.0.1:{port}/ws?token={server.token}");
      ws.onopen = () => ws.send(JSON.stringify({{op: "save", path: "forged.toml"}}));
      ws.onclose = () => fetch("{base}/?token={server.token}", {{method: "POST",
          mode: "no-cors", body: JSON.stringify({{op: "save", path: "forged.toml"}})}})
        .finally(() => document.forms[0].submit());
    </script>"""
    site = http.server.ThreadingHTTPServer(("127.0.0.1", 0), ForeignSite)
    threading.Thread(target=site.serve_forever, daemon=True).start()
    try:
        page = browser.new_page()
        page.goto(f"http://evil.example:{site.server_port}/")
        for _ in range(300):  # the socket, the fetch and the form, each refused
            if server.refused.counts["origin"] >= 3:
                break
            page.wait_for_timeout(100)
        page.wait_for_timeout(500)  # (time for the framed page's script, were it to run)
    finally:
        site.shutdown()
    assert list(tmp_path.iterdir()) == [] and server.tabs == set()
    assert server.refused.counts == {"origin": 3}
    assert server.said == [
        f"holorender view: refused GET '/ws': Origin 'http://evil.example:{site.server_port}' "
        "is not this server's page"]


@pytest.fixture(scope="module")
def lens_viewer(pile_file):
    return Viewer(load_scene(pile_file, aperture=0.15, **SETTINGS),
                  announce=lambda message: None)


@pytest.mark.parametrize("served", ["lens_viewer"], indirect=True)
def test_the_page_turns_to_standard_views_by_key_and_focuses_on_shift_double_click(
        served, browser):
    server, url = served
    page, errors = opened(browser, url)
    keys = page.inner_text("#view-keys")
    assert keys.startswith("1: top") and "7: iso" in keys
    assert "focus     auto" in page.inner_text("#camera")

    page.keyboard.press("1")  # the top view
    page.wait_for_function(
        "document.getElementById('camera').textContent.includes('elevation 90.0')")
    wait_converged(page)
    box = page.locator("#frame").bounding_box()
    page.keyboard.down("Shift")
    page.mouse.dblclick(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.keyboard.up("Shift")
    page.wait_for_function(
        "/focus +[0-9]/.test(document.getElementById('camera').textContent)")
    (tab,) = server.tabs
    assert tab.view.focus is not None and tab.view.elevation == pytest.approx(90)
    focus = float(re.search(r"focus\s+([\d.]+)", page.inner_text("#camera"))[1])
    assert focus == pytest.approx(tab.view.camera()["focus"], abs=1e-3)
    assert tab.view.camera()["look_at"] == pytest.approx(  # focusing does not recenter
        server.viewer.new_view().camera()["look_at"])

    page.keyboard.press("3")  # the front view
    page.wait_for_function(
        "document.getElementById('camera').textContent.includes('elevation 0.0')")
    assert errors == []


@pytest.fixture(scope="module")
def film_viewer():
    return Viewer(load_scene(Path(__file__).resolve().parents[1] / "scenes" / "lj.dump",
                             **{**SETTINGS, "spp": 2}), announce=lambda message: None)


@pytest.mark.parametrize("served", ["film_viewer"], indirect=True)
def test_the_page_steps_a_films_frames_with_its_slider(served, browser, tmp_path):
    server, url = served
    page, errors = opened(browser, url, spp=2)
    assert page.inner_text("#film") == "frame 0 / 4"
    first = shown(page)
    page.locator("#film input").fill("3")  # the slider, moved
    page.wait_for_function("document.getElementById('film').textContent === 'frame 3 / 4'")
    page.wait_for_function("document.getElementById('status').dataset.spp === '1'")
    wait_converged(page, 2)
    assert server.viewer.frame == 3 and np.abs(shown(page) - first).mean() > 1
    page.fill("#save-path", "film.toml")
    page.click("#save")
    page.wait_for_function("document.getElementById('job').textContent.startsWith('saved')")
    assert "\n[atoms]\nframe = 3\n" in (tmp_path / "film.toml").read_text()
    assert errors == []


@pytest.mark.parametrize("served", ["film_viewer"], indirect=True)
def test_a_slider_moved_to_the_frame_shown_follows_another_tabs_frames(served, browser):
    # the frame asked for is the one shown already: no frame follows, and the slider must
    # not wait for one (it would never follow the film again)
    server, url = served
    page, errors = opened(browser, url, spp=2)
    other, _ = opened(browser, url, spp=2)
    page.evaluate("""() => {  // (the slider dragged away and back: frame 0 asked)
        const slider = document.querySelector('#film input');
        slider.value = '0';
        slider.dispatchEvent(new Event('input'));
    }""")
    page.wait_for_timeout(300)  # (the request done: its options come back)
    other.locator("#film input").fill("2")
    page.wait_for_function("document.getElementById('film').textContent === 'frame 2 / 4'")
    assert server.viewer.frame == 2 and page.locator("#film input").input_value() == "2"
    assert errors == []


# ----------------------------------------------------------------------------------------
# The command
# ----------------------------------------------------------------------------------------

def test_the_command_prints_the_url_serves_the_page_and_stops_on_ctrl_c(pile_file, tmp_path):
    token = "a-token-of-my-own-0123456789"
    command = [sys.executable, "-c", "import sys; from holorender.cli import main; "
               "sys.exit(main(sys.argv[1:]))", "view", str(pile_file), "--no-browser",
               "--token", token, "--out-dir", str(tmp_path / "shots"), "--quiet",
               *[f"--{k.replace('_', '-')}={v}" for k, v in SETTINGS.items()]]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    try:
        line = process.stderr.readline()
        url = re.fullmatch(r"holorender view: (http://127\.0\.0\.1:\d+/\?token=[\w-]+) "
                           r"\(Ctrl-C stops\)\n", line)[1]
        assert url.endswith("?token=" + token)
        with urllib.request.urlopen(url, timeout=30) as response:
            page = response.read().decode()
        assert "<title>holorender view</title>" in page
        assert get_status(url.partition("?")[0]) == 403

        async def script(ws):
            return await next_message(ws, "hello")
        assert talk(url, script)["folder"] == str((tmp_path / "shots").resolve())
        process.send_signal(signal.SIGINT)
        assert process.wait(30) == 0
        # --quiet, but a refusal is said: someone tried
        assert process.stderr.read() == ("holorender view: refused GET '/': no token (open "
                                         "the URL printed at the start)\n")
    finally:
        process.kill()


def test_the_command_refuses_a_bad_port_and_a_missing_source(pile_file, capsys):
    assert main(["view", str(pile_file), "--port", "70000", "--no-browser"]) == 2
    assert capsys.readouterr().err == ("holorender: error: --port: must be a port, 0 .. 65535, "
                                       "got 70000; see 'holorender view --help'\n")
    assert main(["view", "missing.scf", "--no-browser"]) == 2
    assert "missing.scf: no such file" in capsys.readouterr().err
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        assert main(["view", str(pile_file), "--port", str(port), "--no-browser"]) == 2
    assert capsys.readouterr().err.startswith(
        f"holorender: error: --port {port}: cannot listen on 127.0.0.1:{port} (")
    assert main(["view", str(pile_file), "--token", "secret", "--no-browser"]) == 2
    assert capsys.readouterr().err == (
        "holorender: error: --token: must be at least 16 letters, digits, '-' or '_' (it goes "
        "in the URL as it is); see 'holorender view --help'\n")
    assert main(["view", str(pile_file), "--out-dir", str(pile_file), "--no-browser"]) == 2
    assert capsys.readouterr().err.startswith(
        f"holorender: error: {pile_file}: cannot be the folder for saved views and stills (")


def test_the_views_help_explains_the_token_and_the_folder(capsys):
    with pytest.raises(SystemExit):
        main(["view", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--token TOKEN the secret the page's URL carries" in text
    assert "--out-dir DIR the folder the page's saved views and stills go into" in text
    assert "holorender view scenes/palm.toml --out-dir shots/" in text
    assert "--port 8800 --token palm-bookmark-0123456789" in text


@pytest.fixture(scope="module")
def molecule_viewer():
    """A viewer of an object held in memory (an ``ase.Atoms``), not of a file."""
    molecule = pytest.importorskip("ase.build").molecule
    return Viewer(molecule("H2O"), announce=lambda message: None, **SETTINGS)


@pytest.mark.parametrize("served", ["molecule_viewer"], indirect=True)
def test_a_view_of_an_object_in_memory_saves_its_spheres_and_asks_before_replacing_them(
        served, tmp_path):
    server, url = served
    spheres = tmp_path / "water.ply"
    spheres.write_bytes(b"my spheres")
    replies = ask(url, {"op": "save", "path": "water.toml"})
    assert [(r["type"], r.get("path")) for r in replies] == [("exists", str(spheres.resolve()))]
    assert spheres.read_bytes() == b"my spheres" and not (tmp_path / "water.toml").exists()
    replies = ask(url, {"op": "save", "path": "water.toml", "overwrite": True},
                  {"op": "save", "path": "water.toml"})  # its own files now: replaced unasked
    assert [r["type"] for r in replies] == ["saved", "saved"]
    assert 'source = "water.ply"' in (tmp_path / "water.toml").read_text()
    assert len(load_scene(tmp_path / "water.toml").spheres()) == 3
