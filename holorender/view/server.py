"""``holorender view``'s web server: the page, and a WebSocket per tab for its frames.

Bound to 127.0.0.1 only. Each tab that opens the page gets a
:class:`~holorender.app.view.View` of the one :class:`~holorender.app.view.Viewer` (so all
tabs see the same scene, each with its own camera) and a WebSocket: the page sends what the
user does as JSON (``{"op": "orbit", "azimuth": -3, "elevation": 1}``), the server sends
each frame as a JSON line of numbers followed by the PNG itself. Every render runs on one
thread, in turn (Dr.Jit already uses every core); a tab with nothing left to refine costs
nothing, and a closed tab's view is dropped.

The operations (``op``): ``orbit`` (``azimuth``, ``elevation`` in degrees), ``zoom``
(``factor``), ``pan`` (``right``, ``up``: fractions of the distance), ``recenter`` (``x``,
``y``: image pixels), ``reset``, ``set`` (``key``, ``value``: look, material, lighting,
background), ``save`` (``path`` of a .toml scene file), ``render`` (``path`` of a PNG or EXR
still). A bad one is answered ``{"type": "error", "message": ...}``; the server goes on.

    ViewServer(viewer).serve_forever(listen(0), on_ready=print)   # until Ctrl-C
"""

from __future__ import annotations

import asyncio
import contextlib
import io
import json
import math
import socket
import time
from concurrent.futures import ThreadPoolExecutor
from importlib.resources import files
from pathlib import Path

from aiohttp import WSMsgType, web

from ..app.view import View, Viewer
from ..errors import InputError

HOST = "127.0.0.1"
PAGE = files(__package__).joinpath("page.html")
CAMERA_OPS = {"orbit": ("azimuth", "elevation"), "zoom": ("factor",), "pan": ("right", "up")}
OPS = (*CAMERA_OPS, "reset", "recenter", "set", "save", "render")


def listen(port: int = 0) -> socket.socket:
    """A socket bound to 127.0.0.1 at ``port`` (0: a free one); InputError if it is taken."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        sock.bind((HOST, port))
    except OSError as exc:
        sock.close()
        raise InputError(f"--port {port}: cannot listen on {HOST}:{port} "
                         f"({exc.strerror or exc})") from None
    return sock


class StillStopped(Exception):
    """The server stopped during a still."""


class ViewServer:
    """The page and the tabs' WebSockets over one :class:`Viewer`. ``folder``: where
    relative paths of saved views and stills go (default: the working folder)."""

    def __init__(self, viewer: Viewer, folder=None):
        self.viewer = viewer
        self.folder = Path(folder or ".")
        self.pool = ThreadPoolExecutor(1, thread_name_prefix="holorender-view")
        self.tabs: set[Tab] = set()
        self.stopping = False
        self.runner = None

    # ---------------------------------------------------------------- serving
    async def start(self, sock: socket.socket) -> str:
        """Serve on ``sock``; returns the page's URL."""
        app = web.Application()
        app.router.add_get("/", self.page)
        app.router.add_get("/ws", self.socket)
        app.router.add_get("/favicon.ico", self.no_icon)
        self.runner = web.AppRunner(app, handle_signals=False, access_log=None)
        await self.runner.setup()
        await web.SockSite(self.runner, sock).start()
        return f"http://{HOST}:{sock.getsockname()[1]}/"

    async def stop(self) -> None:
        """Close the tabs and the server; the render thread finishes its frame."""
        self.stopping = True
        for tab in list(self.tabs):
            await tab.ws.close()
        if self.runner is not None:
            await self.runner.cleanup()
        self.pool.shutdown(wait=True, cancel_futures=True)

    def serve_forever(self, sock: socket.socket, on_ready=None) -> None:
        """Serve on ``sock`` (see :func:`listen`) until Ctrl-C; ``on_ready(url)`` once the
        page can be opened."""
        async def main():
            url = await self.start(sock)
            if on_ready is not None:
                on_ready(url)
            try:
                await asyncio.Event().wait()
            finally:
                await self.stop()

        with contextlib.suppress(KeyboardInterrupt):
            asyncio.run(main())

    # ---------------------------------------------------------------- handlers
    async def page(self, request) -> web.Response:
        return web.Response(text=PAGE.read_text(encoding="utf-8"), content_type="text/html")

    async def no_icon(self, request) -> web.Response:
        return web.Response(status=204)

    async def socket(self, request) -> web.WebSocketResponse:
        ws = web.WebSocketResponse(heartbeat=30, max_msg_size=1 << 16)
        await ws.prepare(request)
        tab = Tab(self, ws, await self.run(self.viewer.new_view))
        self.tabs.add(tab)
        try:
            await tab.serve()
        finally:
            self.tabs.discard(tab)
        return ws

    async def run(self, function, *args):
        """``function(*args)`` on the render thread."""
        return await asyncio.get_running_loop().run_in_executor(self.pool, function, *args)

    def wake_all(self) -> None:
        for tab in self.tabs:
            tab.wake.set()


class Tab:
    """One open page: its view, its WebSocket, the loop that sends its frames."""

    def __init__(self, server: ViewServer, ws, view: View):
        self.server, self.ws, self.view = server, ws, view
        self.wake = asyncio.Event()
        self.sent_at = 0.0

    async def serve(self) -> None:
        await self.send({"type": "hello", **self.describe()})
        frames = asyncio.create_task(self.frames())
        try:
            async for message in self.ws:
                if message.type != WSMsgType.TEXT:
                    continue
                try:
                    await self.handle(json.loads(message.data))
                except Exception as exc:  # noqa: BLE001 -- a bad request: said on the page
                    await self.send({"type": "error", "message": _message(exc)})
        finally:
            frames.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await frames

    def describe(self) -> dict:
        viewer = self.server.viewer
        name = viewer.scene.name
        return {"source": viewer.scene.given or str(viewer.scene.source),
                "width": viewer.width, "height": viewer.height,
                "options": viewer.options(), "save": f"{name}-view.toml",
                "still": f"{name}-view.png", "spheres": len(viewer.spheres)}

    async def send(self, message: dict) -> None:
        if not self.ws.closed:
            await self.ws.send_str(json.dumps(message))

    # ---------------------------------------------------------------- what the page asks
    async def handle(self, message: dict) -> None:
        if not isinstance(message, dict):
            raise ValueError("a message is a JSON object with an 'op'")
        op = message.get("op")
        server, viewer, view = self.server, self.server.viewer, self.view
        if op in CAMERA_OPS:
            values = [_number(message, key) for key in CAMERA_OPS[op]]
            if op == "zoom" and not values[0] > 0:
                raise ValueError(f"zoom: factor must be > 0, got {values[0]:g}")
            await server.run(getattr(view, op), *values)
        elif op == "reset":
            await server.run(view.reset)
        elif op == "recenter":
            if not await server.run(viewer.recenter, view, _number(message, "x"),
                                    _number(message, "y")):
                raise ValueError("nothing there to center on")
        elif op == "set":
            await server.run(viewer.set_option, str(message["key"]), str(message["value"]))
            for tab in list(server.tabs):
                await tab.send({"type": "options", "options": viewer.options()})
            server.wake_all()
        elif op == "save":
            path = await server.run(viewer.save_view, view, self.path(message))
            await self.send({"type": "saved", "path": str(path)})
        elif op == "render":
            await self.render(self.path(message))
        else:
            raise ValueError(f"unknown op {op!r} (one of {', '.join(OPS)})")
        self.wake.set()

    def path(self, message: dict) -> Path:
        path = Path(str(message.get("path") or "").strip())
        if not str(path) or str(path) == ".":
            raise ValueError(f"{message.get('op')}: needs a file name")
        return path if path.is_absolute() else self.server.folder / path

    async def render(self, path: Path) -> None:
        """A still of the view into ``path``, its passes reported as they finish; the
        frames of every tab wait meanwhile."""
        loop = asyncio.get_running_loop()
        spp = self.server.viewer.settings.spp
        done = [0]

        def on_pass(count):
            if self.server.stopping:
                raise StillStopped
            done[0] += count
            asyncio.run_coroutine_threadsafe(self.send(
                {"type": "rendering", "path": str(path), "spp": done[0], "of": spp}), loop)

        await self.send({"type": "rendering", "path": str(path), "spp": 0, "of": spp})
        start = time.perf_counter()
        try:
            await self.server.run(self.server.viewer.render_still, self.view, path, on_pass)
        except StillStopped:
            return
        await self.send({"type": "rendered", "path": str(path),
                         "seconds": round(time.perf_counter() - start, 2)})

    # ---------------------------------------------------------------- frames
    async def frames(self) -> None:
        """Send frames while the view has something to show; then wait to be woken."""
        viewer, view = self.server.viewer, self.view
        while not self.ws.closed:
            if viewer.moving(view) and not view.dirty:  # this camera's quick frame is sent
                await asyncio.sleep(viewer.moving_for)
                continue
            if not viewer.needs_work(view):
                self.wake.clear()
                await self.wake.wait()
                continue
            try:
                described, png = await self.server.run(self.render_frame)
            except Exception as exc:  # noqa: BLE001 -- said on the page; the next change retries
                await self.send({"type": "error", "message": f"rendering failed: {exc}"})
                self.wake.clear()
                await self.wake.wait()
                continue
            if self.ws.closed:
                break
            await self.send(described)
            await self.ws.send_bytes(png)

    def render_frame(self) -> tuple[dict, bytes]:
        """On the render thread: the next frame, described, and its PNG."""
        frame = self.server.viewer.step(self.view)
        buffer = io.BytesIO()
        frame.image.save(buffer, format="PNG", compress_level=1)
        return ({"type": "frame", "spp": frame.spp, "cap": frame.cap, "moving": frame.moving,
                 "seconds": round(frame.seconds, 4), "camera": self.view.camera()},
                buffer.getvalue())


def _number(message: dict, key: str) -> float:
    value = message.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{message.get('op')}: {key} must be a finite number, got {value!r}")
    return float(value)


def _message(exc: Exception) -> str:
    if isinstance(exc, KeyError):
        return f"missing {exc.args[0]!r}"
    return str(exc)
