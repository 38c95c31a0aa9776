"""How quickly ``holorender view`` and the notebook widget (``hr.show``) follow the mouse: from
a camera change to its first new frame, and quick frames per second while dragging, at 100k
and 1M spheres -- in the viewer's model, and through the two loops that show it (the
server's tab over a WebSocket, the widget over its comm); and how soon a notebook shows the
first frame of a 100k-atom file.

Run from the repository root::

    python benchmarks/bench_view.py                        # 100k and 1M, 480x360
    python benchmarks/bench_view.py --sizes 100000 --width 320 --height 240

For each size N: N random spheres in [-1, 1]^3 of radius 0.6 / cbrt(N), random colors (the
scene of ``bench_cycles.py``), the ``sun`` lighting, a floor, depth 4. A
:class:`~holorender.view.viewer.Viewer` is built and its first frame rendered (the kernels
compiled, from an empty kernel cache: *setup*); then, timed, in this process:

* **camera change -> first frame**: an orbit step and the quick frame that follows it (one
  sample in a quarter of the pixels, an image half as wide and high that the page shows
  2x2), PNG encoding included, as the server sends it; median of 20;
* **dragging**: 30 orbit steps, each followed by its quick frame: frames per second (what
  the renderer allows: the ceiling of the loops below);
* **camera change -> full frame**: the first full-resolution pass of one sample after a
  change (what the page shows once the mouse stops);
* baseline, the same run: one warm pass of one sample over every pixel through
  ``Renderer.trace`` (a still's pass), and the kernels compiled by the timed frames
  (0: a camera move compiles nothing);
* **the loops, dragging** for ``--drag`` seconds: a client sends an orbit step every 1/60 s
  (the page's one camera message per animation frame) and says it has shown each frame as
  it arrives; quick frames received per second, through ``holorender view``'s server on
  loopback (an aiohttp WebSocket client in this process) and through the widget (its comm
  played in this process, as ``tests/test_widget.py`` does; the notebook's own way to the
  browser, ZeroMQ and Jupyter's WebSocket, is not in it). Beside them, in the same run,
  the server's loop as it was before issue 33: after each quick frame it slept a fixed
  ``moving_for`` (0.15 s) before looking at the camera again, unless a camera message had
  come in while it rendered; and for each loop, the share of the drag the renderer spent
  on its frames (near 100 %: the loop does not keep it waiting).

Then the widget's **first frame**: ``hr.show`` of a LAMMPS dump of 100k atoms (that of
``bench_science.py``) in a process that has shown it once already (imports done, kernels
compiled: "after the kernel has rendered once"), from the call to the first frame sent to
the view that said hello when the call returned; the call's own part (the file read, the
spheres, the scene built) beside it. And **in a real notebook** (unless ``--no-notebook``;
where JupyterLab, Playwright and Chromium are installed): JupyterLab started headless on
loopback, a notebook in Chromium whose first cell shows the dump once; from running the
second cell (the same ``hr.show``) to its first frame on the page, and quick frames a second
on the page while the mouse drags it -- the whole way, ZeroMQ, Jupyter's WebSocket and the
browser's PNG decoding included.

Targets (printed, not asserted): camera change -> first frame <= 0.2 s at 100k, 320x240;
quick frames while dragging >= 10/s through both loops at 100k, 480x360; the widget's first
frame <= 2 s at 100k atoms. Wall-clock figures: on a shared machine, run it twice.
"""

from __future__ import annotations

import argparse
import asyncio
import io
import json
import os
import queue
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_FIRST_FRAME_S = 0.2
TARGET_DRAG_FPS = 10.0
TARGET_WIDGET_FIRST_S = 2.0
STEP_S = 1 / 60  # a drag's camera messages: one per animation frame
ATOMS = 100_000


def spheres_file(n: int, folder: Path) -> Path:
    import numpy as np

    from holorender.core.spheres import SphereSet
    from holorender.formats import save_spheres

    rng = np.random.default_rng(0)
    path = folder / f"random_{n}.ply"
    save_spheres(path, SphereSet(rng.uniform(-1, 1, (n, 3)), np.full(n, 0.6 / n ** (1 / 3)),
                                 rng.uniform(0.05, 0.95, (n, 3))))
    return path


def png(frame) -> bytes:
    buffer = io.BytesIO()
    frame.image.save(buffer, format="PNG", compress_level=1)  # as the server does
    return buffer.getvalue()


def moves(viewer, view, count: int, moving: bool) -> list[float]:
    """Seconds of ``count`` orbit steps, each with the frame that follows it (as sent)."""
    seconds = []
    for _ in range(count):
        start = time.perf_counter()
        view.orbit(3.0, 0.5)
        png(viewer.step(view, moving=moving))
        seconds.append(time.perf_counter() - start)
    return seconds


def measure(n: int, args, folder: Path) -> dict:
    import drjit as dr
    import numpy as np

    from holorender.app.scene import load_scene
    from holorender.renderer.passes import Pass
    from holorender.view.viewer import Viewer

    scene = load_scene(spheres_file(n, folder), width=args.width, height=args.height,
                       spp=args.spp, lighting="sun", max_depth=4)
    start = time.perf_counter()
    viewer = Viewer(scene, announce=lambda message: None)
    view = viewer.new_view()
    png(viewer.step(view, moving=True))
    png(viewer.step(view, moving=False))
    setup = time.perf_counter() - start

    dr.set_flag(dr.JitFlag.KernelHistory, True)
    dr.kernel_history()
    first = moves(viewer, view, 20, moving=True)
    fps = 30 / sum(moves(viewer, view, 30, moving=True))
    full = moves(viewer, view, 5, moving=False)
    compiled = sum(1 for k in dr.kernel_history()
                   if k["type"] == dr.KernelType.JIT and not k.get("cache_hit"))
    dr.set_flag(dr.JitFlag.KernelHistory, False)

    renderer = viewer.renderer
    pixels = np.arange(args.width * args.height, dtype=np.uint32)
    renderer.trace(Pass(0, 0, 1, 1, pixels))
    passes = []
    for seed in range(2, 7):
        start = time.perf_counter()
        renderer.trace(Pass(0, 0, 1, seed, pixels))
        passes.append(time.perf_counter() - start)
    loops = {"server": server_drag(viewer, args.drag),
             "before": server_drag(viewer, args.drag, fixed_sleep=True)}
    del viewer, view, renderer
    loops["widget"] = widget_drag(scene, args.drag)
    return {"n": n, "setup": setup, "first": float(np.median(first)), "fps": fps,
            "full": float(np.median(full)), "pass": float(np.median(passes)),
            "compiled": compiled, **loops}


def server_drag(viewer, seconds: float, fixed_sleep: bool = False) -> tuple[float, float]:
    """``(frames a second, busy)``: the quick frames a page dragging for ``seconds`` gets
    from ``holorender view``'s server on loopback (``fixed_sleep``: its loop as before
    issue 33), and the share of the time the renderer spent on them (the frames' own
    ``seconds``: 1 where the loop keeps it busy, whatever else runs on the machine)."""
    import aiohttp

    from holorender.view import server as view_server

    class FixedSleep(view_server.Tab):
        async def woken(self, timeout=None):
            if timeout is None:
                await super().woken()
            else:  # the loop before: a quick frame sent, it slept moving_for
                await asyncio.sleep(self.viewer.moving_for)

    server = view_server.ViewServer(viewer, folder=tempfile.mkdtemp(prefix="bench_view_"),
                                    announce=lambda message: None)
    loop = asyncio.new_event_loop()
    url = loop.run_until_complete(server.start(view_server.listen(0)))
    thread = threading.Thread(target=loop.run_forever, daemon=True)
    thread.start()
    tab = view_server.Tab
    view_server.Tab = FixedSleep if fixed_sleep else tab

    async def page():
        async with aiohttp.ClientSession() as session:
            async with session.ws_connect(url.replace("http", "ws").replace("/?", "/ws?"),
                                          max_msg_size=0) as ws:
                frames, busy, meta, stop = [], 0.0, None, None

                async def drag():
                    nonlocal stop
                    await asyncio.sleep(1.0)  # the first frames out of the way
                    stop = time.perf_counter() + seconds
                    while time.perf_counter() < stop:
                        await ws.send_str('{"op": "orbit", "azimuth": 0.5, "elevation": 0}')
                        await asyncio.sleep(STEP_S)

                dragging = asyncio.create_task(drag())
                async for message in ws:
                    if message.type == aiohttp.WSMsgType.TEXT:
                        meta = json.loads(message.data)
                        continue
                    await ws.send_str(json.dumps({"op": "shown", "frame": meta["number"]}))
                    if stop is not None and time.perf_counter() < stop and meta["moving"]:
                        frames.append(time.perf_counter())
                        busy += meta["seconds"]
                    if dragging.done():
                        break
                return len(frames) / seconds, busy / seconds

    try:
        return asyncio.run(page())
    finally:
        view_server.Tab = tab
        asyncio.run_coroutine_threadsafe(server.stop(), loop).result(60)
        loop.call_soon_threadsafe(loop.stop)
        thread.join(10)


class Frontend:
    """A view of a widget, played in this process: it says hello, shows each frame at once
    (saying so) and can drag."""

    def __init__(self, widget):
        self.widget, self.frames = widget, queue.Queue()
        widget.send = lambda content, buffers=None: self.frames.put(
            (time.perf_counter(), content)) if content.get("type") == "frame" else None
        self.say(op="hello")

    def say(self, **message) -> None:
        self.widget._received(self.widget, message, [])

    def first(self) -> float:
        """When the first frame came."""
        at, frame = self.frames.get(timeout=120)
        self.say(op="shown", frame=frame["number"])
        return at


def widget_drag(scene, seconds: float) -> tuple[float, float]:
    """``(frames a second, busy)`` (see :func:`server_drag`) of a view dragging ``hr.show``'s
    widget for ``seconds``."""
    from holorender.view.widget import ViewWidget
    from holorender.view.viewer import Viewer

    widget = ViewWidget(Viewer(scene, announce=lambda message: None))
    view = Frontend(widget)
    try:
        view.first()
        stop = time.perf_counter() + seconds
        count, busy = 0, 0.0
        while time.perf_counter() < stop:
            view.say(op="orbit", azimuth=0.5, elevation=0)
            deadline = time.perf_counter() + STEP_S
            while (left := deadline - time.perf_counter()) > 0:
                try:
                    at, frame = view.frames.get(timeout=left)
                except queue.Empty:
                    break
                view.say(op="shown", frame=frame["number"])
                if frame["moving"] and at < stop:
                    count, busy = count + 1, busy + frame["seconds"]
        return count / seconds, busy / seconds
    finally:
        widget.close()


def atoms_dump(folder: Path) -> Path:
    """bench_science's LAMMPS dump of :data:`ATOMS` atoms, made in ``folder``."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_science import make_dump
    return make_dump(folder / f"atoms_{ATOMS}.dump", ATOMS)


def widget_first_frame(folder: Path, width: int, height: int) -> tuple[float, float]:
    """``(call, first frame)`` seconds of ``hr.show`` of a 100k-atom dump, shown once
    before in this process."""
    import holorender as hr

    dump = atoms_dump(folder)
    times = []
    for _ in range(2):  # the first: "the kernel has rendered once"
        start = time.perf_counter()
        widget = hr.show(dump, width=width, height=height, announce=lambda message: None)
        called = time.perf_counter()
        view = Frontend(widget)
        times.append((called - start, view.first() - start))
        widget.close()
        time.sleep(1)  # its pass in hand done: the next call has the render thread to itself
    return times[-1]


def in_notebook(folder: Path, width: int, height: int, seconds: float) -> dict | None:
    """In a real notebook (JupyterLab headless on loopback, Chromium through Playwright, as
    ``tests/test_widget.py`` drives it): seconds from running a cell of ``hr.show`` of the
    100k-atom dump (a cell before it showed it once) to its first frame on the page, and
    quick frames a second on the page while the mouse drags it (a step every 1/60 s).
    None where JupyterLab, Playwright or Chromium is missing."""
    import shutil

    try:
        import jupyterlab  # noqa: F401
        from playwright.sync_api import sync_playwright
    except ImportError:
        return None
    chromium = shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(chromium).exists():
        return None
    sys.path.insert(0, str(ROOT / "tests"))
    from jupyter_lab import notebook, open_notebook, run_cell, running_lab

    root = folder / "notebook"
    root.mkdir()
    shutil.copy(atoms_dump(folder), root / "atoms.dump")
    show = f'hr.show("atoms.dump", width={width}, height={height})'
    # (the first converges at once: the second's frames do not wait for its passes)
    notebook(root / "bench.ipynb", f"import holorender as hr\nfirst = {show[:-1]}, spp=1)\nfirst",
             f"w = {show}\nw")
    frame = "document.querySelectorAll('.holorender-view img')[{}]"
    with running_lab(root) as (url, token), sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, headless=True,
                                             args=["--no-sandbox", "--disable-gpu"])
        page, _ = open_notebook(browser, url, token, "bench.ipynb")
        run_cell(page, 0)  # the kernel renders once
        page.wait_for_function(f"{frame.format(0)} && {frame.format(0)}.dataset.frames > 0",
                               timeout=300_000, polling="raf")
        page.wait_for_timeout(2000)
        start = time.perf_counter()
        run_cell(page, 1)
        page.wait_for_function(f"{frame.format(1)} && {frame.format(1)}.dataset.frames > 0",
                               timeout=300_000, polling="raf")
        first = time.perf_counter() - start
        image = page.locator(".holorender-view img").nth(1)
        image.scroll_into_view_if_needed()
        box = image.bounding_box()
        page.wait_for_timeout(3000)  # refined a while
        page.mouse.move(box["x"] + 10, box["y"] + box["height"] / 2)
        page.mouse.down()
        count = f"Number({frame.format(1)}.dataset.frames)"
        before, stop, x = page.evaluate(count), time.perf_counter() + seconds, 10
        while time.perf_counter() < stop:
            x = 10 + (x + 3) % (box["width"] - 20)
            page.mouse.move(box["x"] + x, box["y"] + box["height"] / 2)
            page.wait_for_timeout(1000 * STEP_S)
        frames = page.evaluate(count) - before
        page.mouse.up()
        browser.close()
    return {"first": first, "fps": frames / seconds}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--width", type=int, default=480)
    parser.add_argument("--height", type=int, default=360)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--drag", type=float, default=4.0, help="seconds of each drag")
    parser.add_argument("--no-notebook", dest="notebook", action="store_false",
                        help="leave out the measures in a real JupyterLab")
    args = parser.parse_args(argv)
    os.environ["HOME"] = tempfile.mkdtemp(prefix="bench_view_home_")  # an empty kernel cache
    sys.path.insert(0, str(ROOT))
    with tempfile.TemporaryDirectory(prefix="bench_view_") as folder:
        rows = [measure(n, args, Path(folder)) for n in args.sizes]
        call, shown = widget_first_frame(Path(folder), args.width, args.height)
        notebook = in_notebook(Path(folder), args.width, args.height, args.drag) \
            if args.notebook else None
    print(f"\nholorender view: {args.width}x{args.height}, sun, depth 4, seconds (medians)")
    print(f"{'N':>9} | {'setup':>6} {'change->frame':>13} {'drag fps':>8} "
          f"{'change->full':>12} | {'still pass (1 spp)':>18} {'compiled':>8}")
    for r in rows:
        print(f"{r['n']:>9,} | {r['setup']:6.2f} {r['first']:13.3f} {r['fps']:8.1f} "
              f"{r['full']:12.3f} | {r['pass']:18.3f} {r['compiled']:8d}")
    print(f"\nquick frames a second while dragging (camera steps at {1 / STEP_S:.0f}/s), "
          f"{args.width}x{args.height}")
    print("(and the share of the drag the renderer spent on them: 100 % where the loop keeps "
          "it busy)")
    print(f"{'N':>9} | {'renderer':>8} {'server':>12} {'widget':>12} | "
          f"{'server before (fixed sleep)':>27}")
    for r in rows:
        cells = [f"{r[k][0]:5.1f} ({r[k][1]:4.0%})" for k in ("server", "widget", "before")]
        print(f"{r['n']:>9,} | {r['fps']:8.1f} {cells[0]:>12} {cells[1]:>12} | {cells[2]:>27}")
    print(f"\nhr.show of {ATOMS:,} atoms (a LAMMPS dump), shown once before: the call "
          f"{call:.2f} s, the first frame {shown:.2f} s after the call began")
    if notebook is not None:
        print(f"in JupyterLab (Chromium): the first frame on the page {notebook['first']:.2f} "
              f"s after the cell ran; dragging, {notebook['fps']:.1f} frames/s on the page")
    elif args.notebook:
        print("in JupyterLab: not measured (JupyterLab, Playwright or Chromium is missing)")
    for r in rows:
        if r["n"] == 100_000 and (args.width, args.height) == (320, 240):
            verdict = "PASS" if r["first"] <= TARGET_FIRST_FRAME_S else "MISS"
            print(f"  [{verdict}] camera change -> first frame <= {TARGET_FIRST_FRAME_S} s at "
                  f"100k, 320x240: {r['first']:.3f} s")
        if r["n"] == 100_000 and (args.width, args.height) == (480, 360):
            for loop in ("server", "widget"):
                verdict = "PASS" if r[loop][0] >= TARGET_DRAG_FPS else "MISS"
                print(f"  [{verdict}] quick frames through the {loop} while dragging >= "
                      f"{TARGET_DRAG_FPS:g}/s at 100k, 480x360: {r[loop][0]:.1f}/s")
    first = notebook["first"] if notebook is not None else shown
    verdict = "PASS" if first <= TARGET_WIDGET_FIRST_S else "MISS"
    print(f"  [{verdict}] the widget's first frame <= {TARGET_WIDGET_FIRST_S:g} s at "
          f"{ATOMS // 1000}k atoms{' in JupyterLab' if notebook else ''}: {first:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
