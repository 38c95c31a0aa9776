"""``hr.show``: the path-traced viewer in a notebook, as a widget that orbits and refines.

``show(source, **options)`` loads any source ``render`` takes and returns a
:class:`ViewWidget` (an `anywidget <https://anywidget.dev>`_ widget: JupyterLab, Notebook 7,
VS Code and Colab show it without a server extension). It is ``holorender view`` inside the
notebook: the same :class:`~.viewer.Viewer` and the same loop (:class:`~.session.Session`:
quick frames while the camera moves, refining passes up to ``spp`` when it stops), the same
camera and input code in the browser (``controls.js``, bundled into the widget's ``_esm``).
Its requests and frames (each a PNG, as a binary buffer) go over the widget's own comm, the
kernel's channel to the notebook: no port is opened, so it works wherever the kernel runs
(JupyterHub, a cluster node, a remote VS Code), and nothing but the notebook's page reaches
it. It writes only where Python asks (``still``, ``scene``): the page cannot write files.

Python and the view talk both ways::

    w = hr.show("scenes/palm.toml")          # the widget: drag, wheel, shift-drag...
    w.camera                                 # where the view looks now (data units)
    w.camera = {"azimuth": 60}               # ...and moves it (or a standard view: "top")
    w.settings.update(look="paper", spp=128) # any setting: re-rendered
    w.still("palm.png", spp=256)             # this view as a still, into a file
    print(w.scene())                         # a scene file that renders it
    w.frame = 10                             # a film's frame (a slider in the view too)
    w.reset()                                # the scene's own camera again

The renders of every widget of the kernel run on one thread, in turn, driven by an event
loop of their own on another (:class:`Host`), so the kernel stays free for the cells.
Calls from Python wait for their request (a still: for its passes; the view shows them).
"""

from __future__ import annotations

import asyncio
import atexit
import concurrent.futures
import contextlib
import functools
import re
import threading
from collections.abc import MutableMapping
from importlib.resources import files

import anywidget

from ..app.scene import Scene, load_scene
from ..core.config import RenderSettings
from ..core.spheres import SphereSet
from ..errors import InputError
from ..sources.objects import SpherizeOptions
from ..sources.pointcloud import CloudOptions
from .session import OPS, Session
from .viewer import Viewer

DISPLAY = (480, 360)  # pixels a view fits in unless its size is given: quick frames at 10/s+
CALL_TIMEOUT = 600.0  # seconds a call from Python waits for the view (a still waits longer)


def bundle() -> str:
    """The widget's ES module: ``controls.js`` (the page's camera and input code, as it
    is) in place of ``widget.js``'s import of it, then ``widget.js``."""
    folder = files(__package__)
    controls = folder.joinpath("controls.js").read_text(encoding="utf-8")
    widget = folder.joinpath("widget.js").read_text(encoding="utf-8")
    imports = re.compile(r'^import \{[^}]*\} from "\./controls\.js";\n', re.M)
    if len(imports.findall(widget)) != 1:
        raise RuntimeError("widget.js must import controls.js once")
    return imports.sub(lambda m: controls, widget)


def display_size(settings: RenderSettings) -> dict:
    """``width`` and ``height`` of ``settings`` scaled down (the aspect kept) to fit
    :data:`DISPLAY`."""
    scale = min(1.0, DISPLAY[0] / settings.width, DISPLAY[1] / settings.height)
    return {"width": max(1, round(settings.width * scale)),
            "height": max(1, round(settings.height * scale))}


def show(source, settings: RenderSettings | None = None, *, announce=None,
         **options) -> "ViewWidget":
    """A notebook widget of ``source``, path-traced, that orbits and refines (see the
    module docstring): any source :func:`~holorender.app.stills.render` takes -- a file (a
    ``.toml`` scene file too), atoms held in memory (an ``ase.Atoms`` or a list of them, an
    MDAnalysis ``Universe``, a ``gemmi.Structure``, an OVITO pipeline: several frames are a
    film), a :class:`~holorender.app.scene.Scene`, a
    :class:`~holorender.core.spheres.SphereSet` (with ``settings``) -- loaded with
    ``options`` (render settings, atom, spherize and cloud options, as ``load_scene``
    takes them). The view is the scene's size fitted into 480x360 unless ``width`` or
    ``height`` is given. ``announce``: one-line notices (default stderr). InputError for a
    bad source or setting, as ``render`` says it."""
    spheres = None
    if isinstance(source, SphereSet):
        if settings is None:
            settings = RenderSettings().replace(**display_size(RenderSettings()))
        spheres = source
        scene = Scene(None, settings.replace(**options), SpherizeOptions(), CloudOptions(),
                      given="spheres")
    elif isinstance(source, Scene):
        scene = source.replace(**options) if options else source
    else:
        scene = load_scene(source, options, profile=display_size)
    return ViewWidget(Viewer(scene, announce, spheres=spheres))


class Host:
    """The kernel's one event loop (on a thread of its own) and one render thread, shared by
    every widget: what :class:`~.session.Session` calls its host."""

    def __init__(self):
        self.loop = asyncio.new_event_loop()
        self.pool = concurrent.futures.ThreadPoolExecutor(
            1, thread_name_prefix="holorender-render")
        self.stopping = False
        self.thread = threading.Thread(target=self.loop.run_forever, name="holorender-widgets",
                                       daemon=True)
        self.thread.start()
        atexit.register(self.shutdown)

    def shutdown(self) -> None:
        """Stop every widget's loops, then the loop itself (the kernel is ending): a still
        stops after its pass."""
        self.stopping = True

        async def cancelled():
            tasks = [t for t in asyncio.all_tasks() if t is not asyncio.current_task()]
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)

        if self.loop.is_running():
            with contextlib.suppress(concurrent.futures.TimeoutError):
                asyncio.run_coroutine_threadsafe(cancelled(), self.loop).result(10)
            self.loop.call_soon_threadsafe(self.loop.stop)
            self.thread.join(10)

    async def run(self, function, *args):
        """``function(*args)`` on the render thread."""
        return await self.loop.run_in_executor(self.pool, function, *args)

    def call(self, coroutine, timeout: float | None = CALL_TIMEOUT):
        """Run ``coroutine`` on the loop, from another thread; its result (or error)."""
        return asyncio.run_coroutine_threadsafe(coroutine, self.loop).result(timeout)


@functools.cache
def host() -> Host:
    return Host()


class WidgetSession(Session):
    """A widget's view: the viewer's loop with the comm for its transport. It sends
    :data:`~.session.AHEAD` frames and then waits for a view in the notebook to show them
    (none may be on screen yet; a widget out of sight costs nothing); a view's ``hello``
    (each time one is put on the page) is answered with the hello and the last frame."""

    OPS = (*OPS, "hello")

    def __init__(self, host: Host, viewer: Viewer, widget: "ViewWidget"):
        super().__init__(host, viewer, viewer.new_view())
        self.widget = widget
        self.shown = 0  # frames shown: the first ones wait for a view
        self.last = None  # the last frame sent, described, and its PNG

    @property
    def gone(self) -> bool:
        return self.widget.comm is None  # closed

    async def send(self, message: dict, png: bytes | None = None) -> None:
        if message.get("type") == "frame":
            self.last = (message, png)
        if not self.gone:
            self.widget.send(message, [png] if png is not None else None)

    async def handle(self, message: dict) -> None:
        if message["op"] == "hello":
            self.shown = self.sent - 1 if self.sent else 0  # this view shows the last frame
            await self.send(self.describe())
            if self.last is not None:
                await self.send(*self.last)
            self.wake.set()
        else:
            await super().handle(message)

    # ---------------------------------------------------------------- for Python
    async def camera(self) -> dict:
        await self.inbox.settled()
        return await self.host.run(self.view.camera)

    async def place(self, camera) -> None:
        """Move the view to ``camera``: a dict (:meth:`~.viewer.View.place`), the name of a
        standard view, or None (the scene's own camera)."""
        await self.inbox.settled()
        view = self.view
        if camera is None:
            await self.host.run(view.reset)
        else:
            await self.host.run(view.standard if isinstance(camera, str) else view.place,
                                camera)
        self.wake.set()

    async def apply(self, function, *args):
        """``function(*args)`` on the render thread, after the view's requests; every
        view of the viewer told and woken."""
        await self.inbox.settled()
        result = await self.host.run(function, *args)
        await self.changed_all()
        return result


class Settings(MutableMapping):
    """A widget's settings, by key (render settings, then the atom, spherize or cloud
    options of its source): ``w.settings["look"]``, ``w.settings.update(look="paper",
    spp=128)``. Each change is checked (an InputError names a bad one) and re-renders."""

    def __init__(self, widget: "ViewWidget"):
        self._widget = widget

    def _values(self) -> dict:
        return self._widget._open().values()

    def __getitem__(self, key):
        return self._values()[key]

    def __setitem__(self, key, value):
        self.update({key: value})

    def __delitem__(self, key):
        raise InputError(f"settings: {key} cannot be removed, only changed")

    def __iter__(self):
        return iter(self._values())

    def __len__(self) -> int:
        return len(self._values())

    def update(self, values=(), **more) -> None:
        """Change these settings at once (one rebuild)."""
        values = {**dict(values), **more}
        self._widget._apply(self._widget._open().update, **values)

    def __repr__(self) -> str:
        return f"Settings({self._values()!r})"


class ViewWidget(anywidget.AnyWidget):
    """The widget :func:`show` returns: the viewer in a notebook cell (see the module
    docstring). ``camera``, ``settings`` and ``frame`` read and change the view;
    :meth:`still` and :meth:`scene` turn it into a still or a scene file; :meth:`close`
    frees its scene."""

    _esm = bundle()
    _css = files(__package__).joinpath("widget.css").read_text(encoding="utf-8")

    def __init__(self, viewer: Viewer, **kwargs):
        super().__init__(**kwargs)
        self._viewer = viewer
        self._host = host()
        self._session = WidgetSession(self._host, viewer, self)
        self._host.call(self._started())
        self.on_msg(self._received)

    async def _started(self) -> None:
        self._session.start()

    def _received(self, widget, content, buffers) -> None:
        """A message from a view of the widget (on the kernel's thread): to the loop."""
        if self._session is not None:
            asyncio.run_coroutine_threadsafe(self._session.receive(content), self._host.loop)

    def _open(self) -> Viewer:
        """The viewer; InputError once the widget is closed."""
        if self._viewer is None:
            raise InputError("the widget is closed")
        return self._viewer

    def _call(self, name: str, *args, timeout: float | None = CALL_TIMEOUT, **values):
        """The session's coroutine ``name(*args, **values)``, run on the loop: its result."""
        if self._session is None:
            raise InputError("the widget is closed")
        return self._host.call(getattr(self._session, name)(*args, **values), timeout)

    def _apply(self, function, *args, **values):
        return self._call("apply", functools.partial(function, *args, **values))

    # ---------------------------------------------------------------- the view
    @property
    def camera(self) -> dict:
        """The camera now, in the data's units and axes (``look_from``, ``look_at``,
        ``distance``, ``azimuth``, ``elevation``, ``fov``, ``projection``,
        ``view_height``, ``aperture``, ``focus``), after every move the view has sent."""
        return self._call("camera")

    @camera.setter
    def camera(self, camera) -> None:
        """Move the view: a dict of any of ``look_from``, ``look_at``, ``azimuth``,
        ``elevation``, ``distance``, ``view_height``, ``focus`` (another widget's
        ``camera`` too), or the name of a standard view (``"top"``, ``"iso"``...)."""
        self._call("place", camera)

    @property
    def settings(self) -> Settings:
        """The settings, by key; changing one re-renders (see :class:`Settings`)."""
        return Settings(self)

    @settings.setter
    def settings(self, values) -> None:
        """Change the settings given (a mapping; the others stay)."""
        Settings(self).update(values)

    @property
    def frames(self) -> int:
        """How many frames the source has (1 unless it is a film)."""
        return len(self._open().frames or [0])

    @property
    def frame(self) -> int:
        """The film's frame shown (0 for a source of one frame)."""
        return self._open().frame

    @frame.setter
    def frame(self, index: int) -> None:
        self._apply(self._open().show_frame, index)

    def reset(self) -> None:
        """Back to the scene's own camera."""
        self._call("place", None)

    # ---------------------------------------------------------------- stills and scenes
    def still(self, path, spp: int | None = None, **settings):
        """Render this view as a still into ``path`` (PNG or EXR, written atomically) and
        return the :class:`~holorender.renderer.passes.RenderResult` (a notebook shows it):
        of the view's settings and ``spp`` samples (default the settings'), on the scene
        built for the view; other render ``settings`` (``width=1920, height=1080``) build
        one for the still. The view shows its passes; an interrupt of the kernel stops it
        after the current pass."""
        session = self._session
        try:
            return self._call("render", path, spp, timeout=None, **settings)
        except KeyboardInterrupt:
            session.cancel_still = True
            raise

    def scene(self, path=None):
        """A scene file (TOML) that renders this view, as ``holorender view``'s *Save view*
        writes it: the source, every setting, the exact camera. Its text, or with ``path``
        (a ``.toml``) the file written, its path returned (the source relative to it; a
        source held in memory, not a file, is written beside it as the spheres shown,
        ``NAME.ply``)."""
        viewer, view = self._open(), self._session.view
        if path is None:
            return self._apply(viewer.scene_text, view)
        return self._apply(viewer.save_view, view, path)

    def close(self) -> None:
        """Close the widget (its views in the notebook go blank) and free its scene."""
        if self._viewer is not None:
            session, self._viewer, self._session = self._session, None, None
            if self._host.loop.is_running():  # (not once the kernel is ending)
                asyncio.run_coroutine_threadsafe(session.stop(), self._host.loop)
        super().close()
