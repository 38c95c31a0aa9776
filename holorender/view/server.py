"""``holorender view``'s web server: the page, and a WebSocket per tab for its frames.

Bound to 127.0.0.1 only, and answering only the page it handed out (:mod:`.security`: the
``Host`` and ``Origin`` checks and the launch's token, which the URL of :meth:`ViewServer.start`
carries). Each tab that opens the page gets a :class:`~holorender.view.viewer.View` of the one
:class:`~holorender.view.viewer.Viewer` (so all tabs see the same scene, each with its own
camera) and a WebSocket: the page sends what the user does as JSON (``{"op": "orbit",
"azimuth": -3, "elevation": 1}``), the server sends each frame as a JSON line of numbers
followed by the PNG itself. Every render runs on one thread, in turn (Dr.Jit already uses
every core); a tab with nothing left to refine costs nothing, and a closed tab's view is
dropped.

The operations (``op``): ``orbit`` (``azimuth``, ``elevation`` in degrees), ``zoom``
(``factor``), ``pan`` (``right``, ``up``: fractions of the distance), ``recenter`` (``x``,
``y``: image pixels), ``focus`` (``x``, ``y``: a lens focused on the point there),
``view`` (``name``: a standard view, one of the hello's ``views``), ``reset``, ``set``
(``key``, ``value``: look, material, lighting, background), ``save`` (``path``: the name
of a .toml scene file), ``render`` (``path``: the name of a PNG or EXR still). Files go
into the server's folder by name; a file there that the
server did not write is answered ``{"type": "exists", ...}`` and replaced only when the page
sends the request again with ``"overwrite": true``. A bad request is answered ``{"type":
"error", "message": ...}``; the server goes on.

What a tab may cost is bounded: a message of at most :data:`MAX_MESSAGE` bytes (a longer one
closes that socket), :data:`MAX_TABS` tabs at once, :data:`INBOX` requests waiting per tab
(camera moves in a row merge into one; beyond that the socket is not read, and TCP makes the
sender wait), one still at a time per tab, and a tab whose page stops reading for
:data:`SEND_TIMEOUT` seconds is dropped.

    ViewServer(viewer).serve_forever(listen(0), on_ready=print)   # until Ctrl-C
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import io
import json
import math
import socket
import time
from concurrent.futures import ThreadPoolExecutor
from importlib.resources import files
from pathlib import Path

from aiohttp import WSCloseCode, WSMsgType, web

from .viewer import View, Viewer
from ..core.config import STANDARD_VIEWS
from ..errors import InputError, to_stderr
from .security import Gate, OutputFolder, Refusals, Unasked, checked_token, new_token, shown

HOST = "127.0.0.1"
PAGE = files(__package__).joinpath("page.html")
CAMERA_OPS = {"orbit": ("azimuth", "elevation"), "zoom": ("factor",), "pan": ("right", "up")}
OPS = (*CAMERA_OPS, "reset", "recenter", "focus", "view", "set", "save", "render")
MAX_MESSAGE = 1 << 12  # bytes: the page's requests are tens of bytes, a file name at most 255
MAX_TABS = 8  # open at once: each holds its samples, width x height x channels float64
INBOX = 32  # requests of a tab waiting while it does one
SEND_TIMEOUT = 10.0  # seconds a message may wait for a tab's page to read; then it is dropped
PAGE_HEADERS = {  # see .security: the token in the page's URL stays there; no page frames it
    "Referrer-Policy": "no-referrer", "Cache-Control": "no-store",
    "X-Content-Type-Options": "nosniff", "X-Frame-Options": "DENY",
    "Content-Security-Policy": "frame-ancestors 'none'; base-uri 'none'; form-action 'none'; "
                               "object-src 'none'"}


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
    """The page and the tabs' WebSockets over one :class:`Viewer`. ``folder``: where the
    page's saved views and stills go (a path or an :class:`~.security.OutputFolder`;
    default: the working folder); ``token``: the secret the page and the socket must carry
    (default: a new one, :func:`~.security.new_token`); ``announce``: the one-line notices of
    refused requests (counted, :class:`~.security.Refusals`) and of dropped tabs (default
    stderr)."""

    def __init__(self, viewer: Viewer, folder=None, token: str | None = None, announce=None):
        self.viewer = viewer
        self.folder = folder if isinstance(folder, OutputFolder) else OutputFolder(folder)
        self.token = new_token() if token is None else checked_token(token)
        self.announce = announce or to_stderr
        self.refused = Refusals(self.announce)
        self.pool = ThreadPoolExecutor(1, thread_name_prefix="holorender-view")
        self.tabs: set[Tab] = set()
        self.opening = 0  # tabs past the gate whose views are not made yet
        self.stopping = False
        self.runner = self.gate = None

    # ---------------------------------------------------------------- serving
    async def start(self, sock: socket.socket) -> str:
        """Serve on ``sock``; returns the page's URL, with the token."""
        port = sock.getsockname()[1]
        self.gate = Gate(port, self.token)
        app = web.Application(middlewares=[self.guard])
        app.router.add_get("/", self.page)
        app.router.add_get("/ws", self.socket)
        app.router.add_get("/favicon.ico", self.no_icon)
        self.runner = web.AppRunner(app, handle_signals=False, access_log=None)
        await self.runner.setup()
        await web.SockSite(self.runner, sock).start()
        return f"http://{HOST}:{port}/?token={self.token}"

    async def stop(self) -> None:
        """Close the tabs and the server; the render thread finishes its frame."""
        self.stopping = True
        await asyncio.gather(*(tab.close() for tab in list(self.tabs)))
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
    @web.middleware
    async def guard(self, request, handler):
        """Every request passes the gate (see :mod:`.security`) or is refused with a 403."""
        refusal = self.gate.refusal(request.headers.get("Host"), request.headers.get("Origin"),
                                    request.query.get("token"),
                                    needs_token=request.path in ("/", "/ws"))
        if refusal is None:
            return await handler(request)
        kind, why = refusal
        self.refused(kind, f"holorender view: refused {request.method} "
                           f"{shown(request.path)}: {why}")
        return web.Response(status=403, text=f"holorender view: refused: {why}\n")

    async def page(self, request) -> web.Response:
        return web.Response(text=PAGE.read_text(encoding="utf-8"), content_type="text/html",
                            headers=PAGE_HEADERS)

    async def no_icon(self, request) -> web.Response:
        return web.Response(status=204)

    async def socket(self, request) -> web.WebSocketResponse:
        # no compression: frames are PNGs already, and nothing to inflate past the size limit
        ws = web.WebSocketResponse(heartbeat=30, max_msg_size=MAX_MESSAGE, compress=False)
        await ws.prepare(request)
        if len(self.tabs) + self.opening >= MAX_TABS:
            self.refused("tabs", f"holorender view: refused a tab: {MAX_TABS} are open")
            await ws.close(code=WSCloseCode.TRY_AGAIN_LATER,
                           message=f"{MAX_TABS} tabs are open; close one".encode())
            return ws
        self.opening += 1
        try:
            view = await self.run(self.viewer.new_view)
        finally:
            self.opening -= 1
        tab = Tab(self, ws, view, request.transport)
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
    """One open page: its view, its WebSocket, and three loops: one reads its requests
    into its :class:`Inbox`, one does them, one sends its frames."""

    def __init__(self, server: ViewServer, ws, view: View, transport):
        self.server, self.ws, self.view, self.transport = server, ws, view, transport
        self.inbox = Inbox()
        self.wake = asyncio.Event()
        self.still = None  # the task of the still being rendered

    async def serve(self) -> None:
        await self.send({"type": "hello", **self.describe()})
        loops = [asyncio.create_task(self.frames()), asyncio.create_task(self.work())]
        try:
            async for message in self.ws:
                if message.type != WSMsgType.TEXT:
                    continue
                try:
                    request = parse(message.data)
                except Exception as exc:  # noqa: BLE001 -- a bad request: said on the page
                    await self.send({"type": "error", "message": _message(exc)})
                    continue
                await self.inbox.put(request)
        finally:
            for loop in loops:
                loop.cancel()
            await asyncio.gather(*loops, return_exceptions=True)

    @property
    def gone(self) -> bool:
        """The page closed the socket, or the tab was dropped."""
        return self.ws.closed or self.transport.is_closing()

    async def close(self) -> None:
        """Close the socket; a page that does not answer within SEND_TIMEOUT is cut off."""
        try:
            await asyncio.wait_for(self.ws.close(), SEND_TIMEOUT)
        except asyncio.TimeoutError:
            self.transport.abort()

    def describe(self) -> dict:
        viewer = self.server.viewer
        name = viewer.scene.name
        return {"source": viewer.scene.given or str(viewer.scene.source),
                "width": viewer.width, "height": viewer.height,
                "options": viewer.options(), "save": f"{name}-view.toml",
                "still": f"{name}-view.png", "folder": str(self.server.folder.path),
                "spheres": len(viewer.spheres), "views": list(STANDARD_VIEWS)}

    async def send(self, message: dict | bytes) -> None:
        """Send ``message`` (JSON, or a frame's PNG). A page that has not taken it within
        SEND_TIMEOUT seconds has stopped reading: its tab is dropped, not waited for."""
        if self.gone:
            return
        sending = (self.ws.send_bytes(message) if isinstance(message, bytes)
                   else self.ws.send_str(json.dumps(message)))
        try:
            await asyncio.wait_for(sending, SEND_TIMEOUT)
        except asyncio.TimeoutError:
            self.drop()
        except asyncio.CancelledError:
            if asyncio.current_task().cancelling():  # this loop is being stopped
                raise
            # a send that waited beside one that timed out: aiohttp's sends share one wait
            # for the socket to drain, and that timeout cancelled it
            self.drop()

    def drop(self) -> None:
        """Cut the connection of a page that stopped reading, and say so once."""
        if not self.transport.is_closing():
            self.server.announce("holorender view: dropped a tab that stopped reading")
            self.transport.abort()

    # ---------------------------------------------------------------- what the page asks
    async def work(self) -> None:
        """Do the inbox's requests in turn; a failure is said on the page."""
        while True:
            request = await self.inbox.get()
            try:
                await self.handle(request)
            except Unasked as exc:
                await self.send({"type": "exists", "op": request["op"],
                                 "name": request["path"].strip(), "path": str(exc.path)})
            except Exception as exc:  # noqa: BLE001 -- a bad request: said on the page
                await self.send({"type": "error", "message": _message(exc)})

    async def handle(self, message: dict) -> None:
        op = message["op"]
        server, viewer, view = self.server, self.server.viewer, self.view
        if op in CAMERA_OPS:
            await server.run(getattr(view, op), *(message[key] for key in CAMERA_OPS[op]))
        elif op == "reset":
            await server.run(view.reset)
        elif op == "recenter":
            if not await server.run(viewer.recenter, view, _number(message, "x"),
                                    _number(message, "y")):
                raise ValueError("nothing there to center on")
        elif op == "focus":
            if not await server.run(viewer.focus_at, view, _number(message, "x"),
                                    _number(message, "y")):
                raise ValueError("nothing there to focus on")
        elif op == "view":
            await server.run(view.standard, str(message["name"]))
        elif op == "set":
            await server.run(viewer.set_option, str(message["key"]), str(message["value"]))
            for tab in list(server.tabs):
                await tab.send({"type": "options", "options": viewer.options()})
            server.wake_all()
        elif op == "save":
            path = self.target(message)
            spheres = viewer.spheres_file(path)  # a source held in memory: its spheres too
            if spheres is not None:
                self.target({**message, "path": spheres.name})
            path = await server.run(viewer.save_view, view, path)
            server.folder.wrote(path)
            if spheres is not None:
                server.folder.wrote(spheres)
            await self.send({"type": "saved", "path": str(path)})
        elif op == "render":
            if self.still is not None and not self.still.done():
                raise ValueError("render: this tab's still is not finished yet")
            self.still = asyncio.create_task(self.render(self.target(message)))
        self.wake.set()

    def target(self, message: dict) -> Path:
        """The checked path in the server's folder of the file ``message`` names."""
        overwrite = message.get("overwrite") is True  # only the page's confirm sends it
        try:
            return self.server.folder.target(message.get("path"), overwrite)
        except ValueError as exc:
            raise ValueError(f"{message['op']}: {exc}") from None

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
        except Exception as exc:  # noqa: BLE001 -- a still that fails: said on the page
            await self.send({"type": "error", "message": f"render: {_message(exc)}"})
            return
        self.server.folder.wrote(path)
        await self.send({"type": "rendered", "path": str(path),
                         "seconds": round(time.perf_counter() - start, 2)})

    # ---------------------------------------------------------------- frames
    async def frames(self) -> None:
        """Send frames while the view has something to show; then wait to be woken."""
        viewer, view = self.server.viewer, self.view
        while not self.gone:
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
            await self.send(described)
            await self.send(png)

    def render_frame(self) -> tuple[dict, bytes]:
        """On the render thread: the next frame, described, and its PNG."""
        frame = self.server.viewer.step(self.view)
        buffer = io.BytesIO()
        frame.image.save(buffer, format="PNG", compress_level=1)
        return ({"type": "frame", "spp": frame.spp, "cap": frame.cap, "moving": frame.moving,
                 "seconds": round(frame.seconds, 4), "camera": self.view.camera()},
                buffer.getvalue())


class Inbox:
    """A tab's requests not yet done, in order. A camera move merges into a move of the same
    kind waiting before it (a burst of them is one move); at most :data:`INBOX` wait, and
    then :meth:`put` waits: the socket is not read meanwhile, so TCP holds the sender back
    and nothing piles up here."""

    def __init__(self):
        self.waiting = collections.deque()
        self.changed = asyncio.Condition()

    async def put(self, request: dict) -> None:
        async with self.changed:
            if self.waiting and _merged(self.waiting[-1], request):
                return
            await self.changed.wait_for(lambda: len(self.waiting) < INBOX)
            self.waiting.append(request)
            self.changed.notify_all()

    async def get(self) -> dict:
        async with self.changed:
            await self.changed.wait_for(lambda: self.waiting)
            request = self.waiting.popleft()
            self.changed.notify_all()
            return request


def parse(text: str) -> dict:
    """A request from the page, its shape checked: a JSON object with a known ``op``; a
    camera move's numbers finite (and a zoom's factor > 0). ValueError says what is wrong."""
    message = json.loads(text)
    if not isinstance(message, dict):
        raise ValueError("a message is a JSON object with an 'op'")
    op = message.get("op")
    if op not in OPS:
        raise ValueError(f"unknown op {op!r} (one of {', '.join(OPS)})")
    if op in CAMERA_OPS:
        message.update((key, _number(message, key)) for key in CAMERA_OPS[op])
        if op == "zoom" and not message["factor"] > 0:
            raise ValueError(f"zoom: factor must be > 0, got {message['factor']:g}")
    return message


def _merged(waiting: dict, request: dict) -> bool:
    """Fold camera move ``request`` into ``waiting``, a move of the same kind; False where
    they are not. The sums are kept finite: angles wrap, a zoom stays within 1e-12 .. 1e12
    and a pan within a million distances (past those the camera would hold infinities)."""
    op = request["op"]
    if op not in CAMERA_OPS or waiting["op"] != op:
        return False
    if op == "zoom":
        waiting["factor"] = min(max(waiting["factor"] * request["factor"], 1e-12), 1e12)
    elif op == "orbit":
        waiting["azimuth"] = (waiting["azimuth"] + request["azimuth"]) % 360.0
        waiting["elevation"] = min(max(waiting["elevation"] + request["elevation"], -180.0),
                                   180.0)
    else:
        for key in CAMERA_OPS[op]:
            waiting[key] = min(max(waiting[key] + request[key], -1e6), 1e6)
    return True


def _number(message: dict, key: str) -> float:
    value = message.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{message.get('op')}: {key} must be a finite number, got {value!r}")
    return float(value)


def _message(exc: Exception) -> str:
    if isinstance(exc, KeyError):
        return f"missing {exc.args[0]!r}"
    return str(exc)
