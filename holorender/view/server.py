"""``holorender view``'s web server: the page, its script, and a WebSocket per tab.

Bound to 127.0.0.1 only, and answering only the page it handed out (:mod:`.security`: the
``Host`` and ``Origin`` checks and the launch's token, which the URL of :meth:`ViewServer.start`
carries). Each tab that opens the page gets a :class:`~holorender.view.viewer.View` of the one
:class:`~holorender.view.viewer.Viewer` (so all tabs see the same scene, each with its own
camera) and a WebSocket, over which a :class:`Tab` -- the viewer's one loop,
:class:`~.session.Session`, with a WebSocket for its transport -- takes the page's requests
as JSON (``{"op": "orbit", "azimuth": -3, "elevation": 1}``; see :mod:`.session` for all of
them) and sends each frame as a JSON line of numbers followed by the PNG itself. The page's
camera and input code is ``controls.js``, served at ``/controls.js`` (the notebook widget
bundles the same file). Every render runs on one thread, in turn (Dr.Jit already uses every
core); a tab with nothing left to refine costs nothing, and a closed tab's view is dropped.

The server's own requests: ``save`` (``path``: the name of a .toml scene file), ``render``
(``path``: the name of a PNG or EXR still). Files go into the server's folder by name; a
file there that the server did not write is answered ``{"type": "exists", ...}`` and
replaced only when the page sends the request again with ``"overwrite": true``.

What a tab may cost is bounded: a message of at most :data:`MAX_MESSAGE` bytes (a longer one
closes that socket), :data:`MAX_TABS` tabs at once, :data:`~.session.INBOX` requests waiting
per tab (camera moves in a row merge into one; beyond that the socket is not read, and TCP
makes the sender wait), one still at a time per tab, and a tab whose page stops reading for
:data:`SEND_TIMEOUT` seconds is dropped.

    ViewServer(viewer).serve_forever(listen(0), on_ready=print)   # until Ctrl-C
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import socket
from concurrent.futures import ThreadPoolExecutor
from importlib.resources import files
from pathlib import Path

from aiohttp import WSCloseCode, WSMsgType, web

from .session import OPS, Session, error_message
from .viewer import View, Viewer
from ..errors import InputError, to_stderr
from .security import Gate, OutputFolder, Refusals, Unasked, checked_token, new_token, shown

HOST = "127.0.0.1"
PAGE = files(__package__).joinpath("page.html")
SCRIPT = files(__package__).joinpath("controls.js")  # the page's camera and input (shared)
MAX_MESSAGE = 1 << 12  # bytes: the page's requests are tens of bytes, a file name at most 255
MAX_TABS = 8  # open at once: each holds its samples, width x height x channels float64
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
        app.router.add_get("/controls.js", self.script)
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

    async def script(self, request) -> web.Response:
        """The page's camera and input code (the same for every launch: it asks no token)."""
        return web.Response(text=SCRIPT.read_text(encoding="utf-8"),
                            content_type="text/javascript",
                            headers={"Cache-Control": "no-store",
                                     "X-Content-Type-Options": "nosniff"})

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


class Tab(Session):
    """One open page: its view and its WebSocket, the transport of the viewer's loop
    (:class:`~.session.Session`), with the server's own requests (``save``, ``render``)."""

    OPS = (*OPS, "save", "render")

    def __init__(self, server: ViewServer, ws, view: View, transport):
        super().__init__(server, server.viewer, view)
        self.server, self.ws, self.transport = server, ws, transport
        self.still = None  # the task of the still being rendered

    def peers(self):
        """Every tab: they show the server's one viewer."""
        return self.server.tabs

    async def serve(self) -> None:
        await self.send(self.describe())
        self.start()
        try:
            async for message in self.ws:
                if message.type == WSMsgType.TEXT:
                    await self.receive(message.data)
        finally:
            await self.stop()

    def describe(self) -> dict:
        name = self.viewer.scene.name
        return {**super().describe(), "save": f"{name}-view.toml", "still": f"{name}-view.png",
                "folder": str(self.server.folder.path)}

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

    async def send(self, message: dict, png: bytes | None = None) -> None:
        """Send ``message`` as JSON, then a frame's PNG. A page that has not taken them
        within SEND_TIMEOUT seconds has stopped reading: its tab is dropped, not waited for."""
        for part in (json.dumps(message), png):
            if part is None or self.gone:
                return
            sending = self.ws.send_bytes(part) if isinstance(part, bytes) else \
                self.ws.send_str(part)
            try:
                await asyncio.wait_for(sending, SEND_TIMEOUT)
            except asyncio.TimeoutError:
                self.drop()
            except asyncio.CancelledError:
                if asyncio.current_task().cancelling():  # this loop is being stopped
                    raise
                # a send that waited beside one that timed out: aiohttp's sends share one
                # wait for the socket to drain, and that timeout cancelled it
                self.drop()

    def drop(self) -> None:
        """Cut the connection of a page that stopped reading, and say so once."""
        if not self.transport.is_closing():
            self.server.announce("holorender view: dropped a tab that stopped reading")
            self.transport.abort()

    # ---------------------------------------------------------------- what the page asks
    async def failed(self, request: dict, exc: Exception) -> None:
        if isinstance(exc, Unasked):
            await self.send({"type": "exists", "op": request["op"],
                             "name": request["path"].strip(), "path": str(exc.path)})
        else:
            await super().failed(request, exc)

    async def handle(self, message: dict) -> None:
        op = message["op"]
        if op == "save":
            server, viewer = self.server, self.viewer
            path = self.target(message)
            spheres = viewer.spheres_file(path)  # a source held in memory: its spheres too
            if spheres is not None:
                self.target({**message, "path": spheres.name})
            path = await server.run(viewer.save_view, self.view, path)
            server.folder.wrote(path)
            if spheres is not None:
                server.folder.wrote(spheres)
            await self.send({"type": "saved", "path": str(path)})
        elif op == "render":
            if self.still is not None and not self.still.done():
                raise ValueError("render: this tab's still is not finished yet")
            self.still = asyncio.create_task(self.render_into(self.target(message)))
        else:
            await super().handle(message)

    def target(self, message: dict) -> Path:
        """The checked path in the server's folder of the file ``message`` names."""
        overwrite = message.get("overwrite") is True  # only the page's confirm sends it
        try:
            return self.server.folder.target(message.get("path"), overwrite)
        except ValueError as exc:
            raise ValueError(f"{message['op']}: {exc}") from None

    async def render_into(self, path: Path) -> None:
        """A still of the view into ``path`` in the server's folder (see
        :meth:`~.session.Session.render`); a still that fails is said on the page."""
        try:
            result = await self.render(path)
        except Exception as exc:  # noqa: BLE001 -- a still that fails: said on the page
            await self.send({"type": "error", "message": f"render: {error_message(exc)}"})
            return
        if result is not None:
            self.server.folder.wrote(path)
