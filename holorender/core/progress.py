"""Progress bars (a render's passes, a turntable's frames) and stopping cleanly on Ctrl-C."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time

from tqdm import tqdm


class PassProgress:
    """A progress bar on stderr: samples per pixel done of ``total_spp``, M paths/s, time left.

    Use as a context manager and call :meth:`update` after each pass. ``enabled=None`` shows
    the bar only when stderr is a terminal; ``enabled=False`` (``--quiet``) prints nothing.
    The rate is that of the latest pass (paths = spp * width * height), so the first pass's
    kernel compilation does not drag it down for the rest of the render.
    """

    def __init__(self, total_spp: int, width: int, height: int, enabled: bool | None = None,
                 desc: str = "render"):
        if enabled is None:
            enabled = sys.stderr is not None and sys.stderr.isatty()
        self.total_spp = total_spp
        self.pixels = width * height
        self.enabled = enabled
        self.desc = desc
        self._bar = None
        self._last = None

    def __enter__(self) -> "PassProgress":
        self._bar = tqdm(
            total=self.total_spp, desc=self.desc, unit="spp", file=sys.stderr,
            disable=not self.enabled, dynamic_ncols=True,
            # passes are seconds apart: draw every update rather than rate-limiting redraws
            mininterval=0, miniters=1,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} spp "
                       "[{elapsed}<{remaining}{postfix}]")
        self._last = time.perf_counter()
        return self

    def update(self, spp: int, pixels: int | None = None, converged: float | None = None) -> None:
        """Record a finished pass of ``spp`` samples per pixel in ``pixels`` of the image's
        pixels (default: all); ``converged``: the share of pixels done (adaptive sampling)."""
        now = time.perf_counter()
        seconds, self._last = now - self._last, now
        parts = []
        if converged is not None:
            parts.append(f"{100 * converged:.0f} % converged")
        if seconds > 0:
            paths = spp * (self.pixels if pixels is None else pixels)
            parts.append(f"{paths / seconds / 1e6:.2f} M paths/s")
        self._bar.set_postfix_str(", ".join(parts), refresh=False)
        self._bar.update(spp)

    def __exit__(self, *exc) -> None:
        self._bar.close()


class FrameProgress:
    """A bar over the frames on stderr -- frame i of N, time per frame, time left -- with the
    current frame's samples per pixel folded in as its postfix. ``enabled=None``: only on a
    terminal; ``False``: nothing. ``desc``: what the frames are of."""

    def __init__(self, total: int, spp: int, enabled: bool | None = None,
                 desc: str = "turntable"):
        if enabled is None:
            enabled = sys.stderr is not None and sys.stderr.isatty()
        self.spp, self.done_spp, self.frame = spp, 0, None
        self._bar = tqdm(total=total, desc=desc, unit="frame", file=sys.stderr,
                         disable=not enabled, dynamic_ncols=True, mininterval=0, miniters=1,
                         smoothing=0.3,
                         bar_format="{desc}: frame {n_fmt}/{total_fmt} |{bar}| "
                                    "[{elapsed}<{remaining}, {rate_inv_fmt}{postfix}]")

    def start(self, name: str) -> None:
        self.frame, self.done_spp = name, 0
        self._bar.set_postfix_str(f"{name}: 0/{self.spp} spp", refresh=True)

    def on_pass(self, spp: int) -> None:
        self.done_spp += spp
        self._bar.set_postfix_str(f"{self.frame}: {self.done_spp}/{self.spp} spp", refresh=True)

    def finish(self) -> None:
        self._bar.update(1)

    def close(self) -> None:
        self._bar.close()


class StopRequest:
    """Set by :func:`stop_after_pass`: ``requested`` turns true on the first Ctrl-C."""

    def __init__(self):
        self.requested = False


STOP_NOTICE = "stopping after this pass (Ctrl-C again to quit now)"
STOP_FRAME_NOTICE = "stopping after this frame (Ctrl-C again to abandon it)"


@contextlib.contextmanager
def stop_after_pass(notice: str | None = STOP_NOTICE):
    """Turn the first Ctrl-C into a request to stop after the current pass; yield a StopRequest.

    The render loop checks ``.requested`` between passes and saves what it has. A second
    Ctrl-C raises KeyboardInterrupt at once (Python runs signal handlers between bytecodes,
    so "at once" means as soon as the running kernel call returns). ``notice`` is written to
    stderr on the first Ctrl-C; ``None`` writes nothing. The previous handler is restored on
    exit. Outside the main thread, or when SIGINT is ignored (``nohup``), nothing is installed
    because Python allows signal handlers only in the main thread and an ignored signal should
    stay ignored.
    """
    stop = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous == signal.SIG_IGN:
        yield stop
        return

    def on_sigint(signum, frame):
        if stop.requested:
            raise KeyboardInterrupt
        stop.requested = True
        if notice:
            # os.write, not print: a handler that runs while sys.stderr is mid-write (the
            # progress bar) must not re-enter its buffer
            os.write(2, f"\nholorender: {notice}\n".encode())

    signal.signal(signal.SIGINT, on_sigint)
    try:
        yield stop
    finally:
        # None: the previous handler was not installed from Python; SIG_DFL is the closest
        signal.signal(signal.SIGINT, previous if previous is not None else signal.SIG_DFL)
