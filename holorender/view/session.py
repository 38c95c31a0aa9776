"""The viewer's loop, one for every client: requests in, frames out.

A :class:`Session` is one :class:`~.viewer.View` of a :class:`~.viewer.Viewer` shown to one
client: a tab of ``holorender view``'s page (:class:`~.server.Tab`, over a WebSocket) or a
notebook widget (:mod:`.widget`, over the widget's comm). Both run the one script of the
page's camera and input (``controls.js``), so both send the same requests -- JSON objects
such as ``{"op": "orbit", "azimuth": -3, "elevation": 1}`` -- and get the same replies: a
session does the requests in turn (:meth:`Session.work`) and renders the view's frames
(:meth:`Session.frames`): a quick one for each new camera while it moves, as soon as the
renderer has it, then passes that refine it once it stops; each frame goes out described
(``{"type": "frame", "spp": ..., "camera": ...}``) with its PNG.

The requests (``op``): ``orbit`` (``azimuth``, ``elevation`` in degrees), ``zoom``
(``factor``), ``pan`` (``right``, ``up``: fractions of the distance), ``recenter`` (``x``,
``y``: image pixels), ``focus`` (``x``, ``y``: a lens focused on the point there),
``view`` (``name``: a standard view, one of the hello's ``views``), ``reset``, ``set``
(``key``, ``value``: look, material, lighting, background), ``frame`` (``index``: a film's
frame), and ``shown`` (``frame``: the number of the frame the client has put on screen).
The transports add their own (the server's ``save`` and ``render``, the widget's
``hello``). A bad request is answered ``{"type": "error", "message": ...}``; the session
goes on.

What a client may cost is bounded here: :data:`INBOX` requests wait (camera moves in a row
merge into one; beyond that :meth:`Inbox.put` waits, and the transport reads nothing more
meanwhile), one still at a time, and a client that says which frames it has shown (the
page and the widget do, by ``shown``) is sent at most :data:`AHEAD` frames it has not shown
yet, so that frames never queue up between the renderer and the screen: while dragging, the
frame on screen is never more than one behind the camera. Every render runs on the host's
one render thread, in turn (Dr.Jit already uses every core).

The host (:class:`~.server.ViewServer`, or the widget's) gives the sessions
``run(function, *args)`` (a coroutine: the call on the render thread) and ``stopping``; a
session's :meth:`~Session.peers` are those of its viewer, each told when a picker changes it.
"""

from __future__ import annotations

import abc
import asyncio
import collections
import contextlib
import io
import json
import math
import time

from .viewer import View, Viewer
from ..core.config import STANDARD_VIEWS

CAMERA_OPS = {"orbit": ("azimuth", "elevation"), "zoom": ("factor",), "pan": ("right", "up")}
OPS = (*CAMERA_OPS, "reset", "recenter", "focus", "view", "set", "frame", "shown")
INBOX = 32  # requests waiting while one is done
AHEAD = 2   # frames sent that the client has not shown yet, at most (once it says so)


class StillStopped(Exception):
    """The host stopped during a still, or the still was cancelled."""


class Session(abc.ABC):
    """One view of ``viewer`` shown to one client, through ``host`` (see the module
    docstring). A transport subclasses it with :meth:`send` and :attr:`gone` (abstract: a
    subclass that lacks one cannot be made, rather than its loops dying unseen in their
    tasks), feeds the client's messages to :meth:`receive` and calls :meth:`start`;
    :attr:`OPS` are the requests it takes."""

    OPS = OPS

    def __init__(self, host, viewer: Viewer, view: View):
        self.host, self.viewer, self.view = host, viewer, view
        self.inbox = Inbox()
        self.wake = asyncio.Event()
        self.cancel_still = False
        self.sent = 0       # frames sent
        self.shown = None   # the last frame the client said it shows (None: it does not say)
        self.loops = []

    # ---------------------------------------------------------------- the transport's
    @property
    @abc.abstractmethod
    def gone(self) -> bool:
        """The client has gone: no more frames."""

    @abc.abstractmethod
    async def send(self, message: dict, png: bytes | None = None) -> None:
        """Send ``message`` (and a frame's PNG with it) to the client."""

    # ---------------------------------------------------------------- the loops
    def start(self) -> None:
        """Start the loops that do the requests and send the frames."""
        self.loops = [asyncio.create_task(self.frames()), asyncio.create_task(self.work())]

    async def stop(self) -> None:
        """Stop the loops (a still goes on to its end)."""
        loops, self.loops = self.loops, []  # (no cycle through them keeps the view alive)
        for loop in loops:
            loop.cancel()
        await asyncio.gather(*loops, return_exceptions=True)

    def describe(self) -> dict:
        """The hello: what the client shows before the first frame."""
        viewer = self.viewer
        scene = viewer.scene
        return {"type": "hello", "source": scene.given or str(scene.source),
                "width": viewer.width, "height": viewer.height,
                "options": viewer.options(), "spheres": len(viewer.shown_spheres),
                "views": list(STANDARD_VIEWS), "frames": len(viewer.frames or [0]),
                "frame": viewer.frame}

    async def receive(self, message: str | dict) -> None:
        """A message from the client (JSON text, or its object): checked, then queued (a
        ``shown`` is taken at once); a bad one is answered with an error."""
        try:
            request = parse(message, self.OPS)
        except Exception as exc:  # noqa: BLE001 -- a bad request: said on the page
            await self.send({"type": "error", "message": error_message(exc)})
            return
        if request["op"] == "shown":
            self.shown = max(self.shown or 0, request["frame"])
            self.wake.set()
            return
        await self.inbox.put(request)

    async def work(self) -> None:
        """Do the inbox's requests in turn; a failure is said on the page."""
        while True:
            request = await self.inbox.get()
            try:
                await self.handle(request)
            except Exception as exc:  # noqa: BLE001 -- a bad request: said on the page
                await self.failed(request, exc)
            finally:
                await self.inbox.done()

    async def failed(self, request: dict, exc: Exception) -> None:
        await self.send({"type": "error", "message": error_message(exc)})

    async def handle(self, message: dict) -> None:
        op = message["op"]
        run, viewer, view = self.host.run, self.viewer, self.view
        if op in CAMERA_OPS:
            await run(getattr(view, op), *(message[key] for key in CAMERA_OPS[op]))
        elif op == "reset":
            await run(view.reset)
        elif op == "recenter":
            if not await run(viewer.recenter, view, _number(message, "x"),
                             _number(message, "y")):
                raise ValueError("nothing there to center on")
        elif op == "focus":
            if not await run(viewer.focus_at, view, _number(message, "x"),
                             _number(message, "y")):
                raise ValueError("nothing there to focus on")
        elif op == "view":
            await run(view.standard, str(message["name"]))
        elif op == "set":
            await run(viewer.set_option, str(message["key"]), str(message["value"]))
            await self.changed_all()
        elif op == "frame":
            await run(viewer.show_frame, message.get("index"))
            await self.changed_all()
        self.wake.set()

    async def changed_all(self) -> None:
        """The viewer changed for every session of it: each is told and woken."""
        for session in list(self.peers()):
            await session.send({"type": "options", "options": self.viewer.options(),
                                "frame": self.viewer.frame})
            session.wake.set()

    def peers(self):
        """The sessions of this one's viewer (this one among them): this one alone, unless
        the transport shows one viewer to several clients."""
        return (self,)

    async def render(self, path, spp: int | None = None, **settings):
        """A still of the view into ``path`` (see :meth:`Viewer.render_still`), its passes
        reported as they finish; the frames of every session wait meanwhile. Returns the
        result (None where the host stopped or the still was cancelled)."""
        loop = asyncio.get_running_loop()
        viewer = self.viewer
        total = spp or viewer.settings.spp
        done = [0]
        self.cancel_still = False

        def on_pass(count):
            if self.host.stopping or self.cancel_still:
                raise StillStopped
            done[0] += count
            asyncio.run_coroutine_threadsafe(self.send(
                {"type": "rendering", "path": str(path), "spp": done[0], "of": total}), loop)

        await self.send({"type": "rendering", "path": str(path), "spp": 0, "of": total})
        start = time.perf_counter()
        try:
            result = await self.host.run(
                lambda: viewer.render_still(self.view, path, on_pass, spp, **settings))
        except StillStopped:
            await self.send({"type": "error", "message": f"render: {path}: stopped"})
            return None
        await self.send({"type": "rendered", "path": str(path),
                         "seconds": round(time.perf_counter() - start, 2)})
        return result

    # ---------------------------------------------------------------- frames
    async def frames(self) -> None:
        """Send frames while the view has something to show and the client keeps up; then
        wait to be woken (by a request, or the client showing a frame)."""
        viewer, view = self.viewer, self.view
        while not self.gone:
            if self.shown is not None and self.sent - self.shown >= AHEAD:
                await self.woken()  # the client has not caught up
            elif viewer.moving(view) and not view.dirty:  # this camera's quick frame is sent
                await self.woken(viewer.moving_left(view))  # (or the next camera's)
            elif not viewer.needs_work(view):
                await self.woken()
            else:
                try:
                    described, png = await self.host.run(self.render_frame)
                except Exception as exc:  # noqa: BLE001 -- said; the next change retries
                    await self.send({"type": "error", "message": f"rendering failed: {exc}"})
                    await self.woken()
                    continue
                await self.send(described, png)

    async def woken(self, timeout: float | None = None) -> None:
        """Wait until woken, or ``timeout`` seconds."""
        self.wake.clear()
        with contextlib.suppress(asyncio.TimeoutError):
            await asyncio.wait_for(self.wake.wait(), timeout)

    def render_frame(self) -> tuple[dict, bytes]:
        """On the render thread: the next frame, described, and its PNG."""
        frame = self.viewer.step(self.view)
        buffer = io.BytesIO()
        frame.image.save(buffer, format="PNG", compress_level=1)
        self.sent += 1
        return ({"type": "frame", "number": self.sent, "spp": frame.spp, "cap": frame.cap,
                 "moving": frame.moving, "seconds": round(frame.seconds, 4),
                 "frame": self.viewer.frame, "camera": self.view.camera()},
                buffer.getvalue())


class Inbox:
    """A session's requests not yet done, in order. A camera move merges into a move of the
    same kind waiting before it (a burst of them is one move, a slider's run of frames
    the last one); at most :data:`INBOX` wait, and then :meth:`put` waits: the transport
    reads nothing meanwhile (for a WebSocket, TCP then holds the sender back), so nothing
    piles up here. :meth:`settled` waits until every request is done."""

    def __init__(self):
        self.waiting = collections.deque()
        self.doing = 0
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
            self.doing += 1
            self.changed.notify_all()
            return request

    async def done(self) -> None:
        """The request :meth:`get` gave is done."""
        async with self.changed:
            self.doing -= 1
            self.changed.notify_all()

    async def settled(self) -> None:
        """Wait until no request waits or is being done."""
        async with self.changed:
            await self.changed.wait_for(lambda: not self.waiting and not self.doing)


def parse(message: str | dict, ops=OPS) -> dict:
    """A request from the page (JSON text, or its object), its shape checked: a JSON
    object with an ``op`` of ``ops``; a camera move's numbers finite (and a zoom's factor >
    0), a ``shown`` frame's a whole number. ValueError says what is wrong."""
    message = json.loads(message) if isinstance(message, str) else dict(message)
    if not isinstance(message, dict):
        raise ValueError("a message is a JSON object with an 'op'")
    op = message.get("op")
    if op not in ops:
        raise ValueError(f"unknown op {op!r} (one of {', '.join(ops)})")
    if op in CAMERA_OPS:
        message.update((key, _number(message, key)) for key in CAMERA_OPS[op])
        if op == "zoom" and not message["factor"] > 0:
            raise ValueError(f"zoom: factor must be > 0, got {message['factor']:g}")
    if op == "shown" and (isinstance(message.get("frame"), bool)
                          or not isinstance(message.get("frame"), int)):
        raise ValueError(f"shown: frame must be a whole number, got {message.get('frame')!r}")
    return message


def _merged(waiting: dict, request: dict) -> bool:
    """Fold camera move ``request`` into ``waiting``, a move of the same kind (a film's
    frame into the frame asked for before it); False where they are not. The sums are kept
    finite: angles wrap, a zoom stays within 1e-12 .. 1e12 and a pan within a million
    distances (past those the camera would hold infinities)."""
    op = request["op"]
    if op == "frame" and waiting["op"] == op:  # a film's slider: the last frame asked for
        waiting["index"] = request.get("index")
        return True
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


def error_message(exc: Exception) -> str:
    """The one line a failed request is answered with."""
    if isinstance(exc, KeyError):
        return f"missing {exc.args[0]!r}"
    return str(exc)
