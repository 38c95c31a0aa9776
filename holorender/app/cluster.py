"""Frames and stills rendered across machines: a Dask distributed cluster does the work.

``holorender turntable ... --scheduler tcp://host:8786``, ``holorender render a.scf b.scf
--out-dir D --scheduler tcp://host:8786`` (each still on a worker) and ``holorender render
big.toml --scheduler tcp://host:8786`` (one still, its passes shared out over the workers)
come here (through :mod:`holorender.app`); Dask is imported only when a scheduler is named
(``pip install -e ".[cluster]"``).

The design:

- **Work, not Mitsuba objects, travels.** A job is a picklable :class:`TurntableJob` (the
  spheres as NumPy arrays, the :class:`~holorender.core.config.RenderSettings`, frames, degrees,
  spin). It goes to the cluster once, as the result of a task of its own keyed by the job's
  content hash, and each frame is a task ``(job, index)`` depending on it. A worker fetches
  the job once, builds its :class:`~holorender.anim.orbit.Turntable` once (kept in
  :data:`_BUILT` by job key) and renders whole frames with it; frame tasks return NumPy
  arrays only (rgb, alpha, AOVs, variance).
- **Only the client writes the user's files**, each frame atomically
  as it arrives (``as_completed``), exactly once (a set of written indices), then the video
  (the caller, as for the local path). Stills come back to the caller
  (:func:`render_stills`), which writes them.
- **Faults**: the tasks are pure (their keys name the job and the frame; a frame's image is
  a function of the two), so when a worker dies the scheduler computes its frames again
  elsewhere -- the job task too, whose input the scheduler holds -- and the client still
  writes each frame once. ``--resume`` skips frames already complete on disk, as locally.
- **Determinism**: a worker renders frame ``i`` with :meth:`Turntable.render_frame`, the
  same call and the same seed derivation as the local path, so the files are the same.
- **One still, split** (:func:`render_split`): the client runs the render loop of
  :class:`~holorender.renderer.passes.Renderer` -- passes, the film and its variance,
  adaptive sampling, the progress bar, the time limit, Ctrl-C -- and a
  :class:`SplitTracer` has the workers trace each pass: the fast path's pixels in chunks
  (a pixel's sums depend on the pixel, its samples and the seed alone), the reference path's
  passes whole, one per worker. Passes whose pixels are known before the current one ends
  (all of them without adaptive sampling) are queued ahead, so the workers do not wait for
  the client. The image is the local render's, bit for bit.
- **The same holorender everywhere**: every task carries the client's :func:`code_digest`
  and a worker whose own differs (another version installed there) fails it with a
  one-line message that names the worker, instead of rendering other images.
- **Who may send work**: a scheduler on plain ``tcp://`` runs the pickled work of anyone
  who can reach its port, so ``tls://`` is offered: :class:`TLS` names the cluster's CA and
  this client's certificate and key (``--tls-ca-file``, ``--tls-cert``, ``--tls-key``, as
  for ``dask scheduler``), checked here before any work (:func:`check_scheduler`) and given
  to Dask as a :class:`distributed.security.Security` that requires encryption.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import os
import re
import ssl
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..anim.frames import plan_run, turntable_record
from ..anim.orbit import Turntable
from ..core.progress import STOP_FRAME_NOTICE, FrameProgress, stop_after_pass
from ..core.spheres import SphereSet
from ..errors import InputError, to_stderr
from ..renderer.passes import Pass, Renderer, RenderResult, render

CONNECT_TIMEOUT = 5.0  # seconds to reach the scheduler before giving up
KEEP_BUILT = 2  # built scenes a worker keeps (by job key), the newest ones
CHUNKS_PER_WORKER = 2  # a split still's pass: chunks of pixels per worker, for balance
MIN_CHUNK_PIXELS = 256

# on a worker: job key -> Turntable or Renderer, so a scene is built once for all its work
_BUILT: dict[str, object] = {}
_LOCK = threading.Lock()  # one render at a time in a worker process (Dr.Jit uses every core)


class ClusterError(InputError):
    """The cluster could not be reached or could not do the work (a one-line message)."""


# --------------------------------------------------------------------------- connecting
TLS_FLAGS = "--tls-ca-file, --tls-cert, --tls-key"


class _Passphrase(Exception):
    """A key file asked for a passphrase (Dask has no way to give one)."""


def _no_passphrase():
    raise _Passphrase


@dataclass(frozen=True)
class TLS:
    """The files a client shows a ``tls://`` scheduler (PEM paths, as ``dask scheduler
    --tls-ca-file --tls-cert --tls-key`` takes them): ``ca_file`` the cluster's CA, which
    must have signed the scheduler's certificate; ``cert`` and ``key`` this client's
    certificate, signed by the same CA (Dask's TLS is mutual: the scheduler refuses a client
    without one), and its unencrypted private key (``key`` may be left out when the
    ``cert`` file holds it).

    Dask does not check host names, only the CA's signature: the CA must be the cluster's
    own, so that every certificate it signed belongs to someone trusted to send work."""
    ca_file: str | os.PathLike | None = None
    cert: str | os.PathLike | None = None
    key: str | os.PathLike | None = None

    def check(self) -> None:
        """InputError, one line naming the flag and the file, unless the CA and the
        certificate are given, and the files are there, readable, a CA certificate, and a
        certificate and its key. The key is read as Dask will: a passphrase is refused,
        never asked for."""
        missing = [flag for flag, path in (("--tls-ca-file", self.ca_file),
                                           ("--tls-cert", self.cert)) if path is None]
        if missing:
            raise InputError(f"a tls:// scheduler needs {' and '.join(missing)} too")
        for flag, path in (("--tls-ca-file", self.ca_file), ("--tls-cert", self.cert),
                           ("--tls-key", self.key)):
            if path is None:
                continue
            try:
                Path(path).read_bytes()
            except FileNotFoundError:
                raise InputError(f"{flag} {path}: no such file") from None
            except IsADirectoryError:
                raise InputError(f"{flag} {path}: is a folder, not a PEM file") from None
            except OSError as exc:
                raise InputError(f"{flag} {path}: cannot read ({exc.strerror})") from None
        try:
            context = ssl.create_default_context(cafile=os.fspath(self.ca_file))
        except ssl.SSLError as exc:
            raise InputError(f"--tls-ca-file {self.ca_file}: not a PEM CA certificate "
                             f"({_ssl_reason(exc)})") from None
        pair = f"--tls-cert {self.cert}" + (f" and --tls-key {self.key}"
                                            if self.key is not None else "")
        try:
            context.load_cert_chain(os.fspath(self.cert),
                                    os.fspath(self.key) if self.key is not None else None,
                                    password=_no_passphrase)  # never a prompt on the terminal
        except _Passphrase:
            raise InputError(f"{pair}: the key is encrypted with a passphrase; Dask reads "
                             "only unencrypted keys") from None
        except ssl.SSLError as exc:
            held = "" if self.key is not None else \
                "; give the key with --tls-key if it is in a file of its own"
            raise InputError(f"{pair}: not a PEM certificate and its private key "
                             f"({_ssl_reason(exc)}{held})") from None

    def security(self):
        """The :class:`distributed.security.Security` of a client with these files; it
        also refuses any connection that is not encrypted."""
        from distributed.security import Security

        return Security(tls_ca_file=os.fspath(self.ca_file),
                        tls_client_cert=os.fspath(self.cert),
                        tls_client_key=os.fspath(self.key) if self.key is not None else None,
                        require_encryption=True)


def _ssl_reason(exc: ssl.SSLError) -> str:
    """Why a PEM file was not loaded, in words."""
    text = _said(exc)
    if text in ("PEM lib", "SSLError"):  # OpenSSL's words for "no PEM block of the kind wanted"
        return "no PEM certificate or key found"
    return text


def _scheme(address: str) -> str:
    return address.split("://", 1)[0].lower() if "://" in address else "tcp"  # Dask's default


def check_scheduler(scheduler: str | None, tls: TLS | None = None) -> str | None:
    """The scheduler address to use, stripped (None or "": render here), once it fits
    ``tls``: a ``tls://`` address needs a :class:`TLS` whose files are in order
    (:meth:`TLS.check`), and TLS files need a ``tls://`` address. InputError otherwise,
    one line; nothing of Dask is imported."""
    if tls is not None and not isinstance(tls, TLS):
        raise InputError(f"tls: a holorender.app.cluster.TLS(ca_file, cert, key), got "
                         f"{type(tls).__name__}")
    address = str(scheduler).strip() if scheduler is not None else scheduler
    if not address:
        if tls is not None:
            raise InputError(f"{TLS_FLAGS} are for a cluster: give --scheduler "
                             "tls://HOST:PORT too")
        return address
    if _scheme(address) == "tls":
        if tls is None:
            raise InputError(f"--scheduler {address}: a tls:// scheduler needs --tls-ca-file "
                             "and --tls-cert (the cluster's CA certificate, this client's "
                             "certificate signed by it) and --tls-key unless that file holds "
                             "the key")
        tls.check()
    elif tls is not None:
        raise InputError(f"{TLS_FLAGS}: need a tls:// scheduler address, not --scheduler "
                         f"{address} (plain {_scheme(address)}:// is not encrypted)")
    return address


def connect(address: str, timeout: float | None = None, tls: TLS | None = None):
    """A :class:`distributed.Client` on the scheduler at ``address`` (``tcp://host:port``,
    ``host:port``, or ``tls://host:port`` with ``tls``); ClusterError within ``timeout``
    seconds if it cannot be reached or the TLS handshake fails, InputError if ``address``
    and ``tls`` do not fit (:func:`check_scheduler`)."""
    address = check_scheduler(address, tls)
    if not address:
        raise ClusterError("--scheduler needs an address: tcp://HOST:PORT")
    timeout = CONNECT_TIMEOUT if timeout is None else timeout
    import dask
    from distributed import Client

    try:
        with dask.config.set({"distributed.comm.timeouts.connect": f"{timeout}s"}):
            return Client(address, timeout=timeout, set_as_default=False,
                          security=tls.security() if tls is not None else None)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ClusterError(_connect_failure(address, tls, exc, timeout)) from None


def _connect_failure(address: str, tls: TLS | None, exc: BaseException, timeout: float) -> str:
    """The one line that says why the client could not connect to ``address``."""
    from distributed.comm.core import CommClosedError

    causes = []
    while exc is not None and exc not in causes:
        causes.append(exc)
        exc = exc.__cause__ or exc.__context__
    unsigned = next((e for e in causes if isinstance(e, ssl.SSLCertVerificationError)), None)
    closed = isinstance(causes[0], CommClosedError)  # something listens there, and hung up
    if tls is not None and (closed or any(isinstance(e, ssl.SSLError) for e in causes)):
        if unsigned is not None:
            who = (f"the scheduler's certificate is not signed by the CA in --tls-ca-file "
                   f"{tls.ca_file}")
        else:
            who = (f"the scheduler refused this client's certificate (--tls-cert "
                   f"{tls.cert}), or does not speak TLS")
        reason = _said(unsigned if unsigned is not None else causes[0])
        return f"--scheduler {address}: the TLS handshake failed: {who} ({reason[:160]})"
    if closed:
        return (f"--scheduler {address}: the other end hung up ({_said(causes[0])[:160]}); a "
                f"scheduler that requires TLS does so to plain {_scheme(address)}:// clients: "
                f"give its tls:// address and {TLS_FLAGS}")
    return (f"--scheduler {address}: cannot reach a Dask scheduler there within {timeout:g} s "
            f"({_said(causes[0])[:160]})")


def _said(exc: BaseException) -> str:
    """An error's first line without what the user cannot act on: the connection Dask
    names first (``in <TCP ...>: ``), OpenSSL's codes (``[SSL: X]``) and source place."""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    text = re.sub(r"^in <[^>]*>: ", "", text)
    return re.sub(r"\[[A-Z0-9_]+(: [A-Z0-9_]+)?\]\s*|\s*\(_ssl\.c:\d+\)", "", text).strip()


def _workers_of(client) -> int:
    return len(client.scheduler_info().get("workers", {}))


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """A short hash of holorender's own source files: the same on two machines exactly when
    they run the same holorender."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:12]


def _check_code(expected: str) -> None:
    """On a worker: fail the task unless it runs the client's holorender."""
    if code_digest() != expected:
        raise ClusterError(f"worker {_worker_name()} runs another holorender (code "
                           f"{code_digest()}, the client's {expected}): install the same "
                           "holorender on every worker")


# --------------------------------------------------------------------------- jobs
def _spheres_digest(h, spheres: SphereSet) -> None:
    for f in dataclasses.fields(spheres):
        a = getattr(spheres, f.name)
        if a is None:
            continue
        h.update(f.name.encode())
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())


def _settings_text(settings) -> str:
    return json.dumps(dataclasses.asdict(settings), sort_keys=True, default=repr)


@dataclass(frozen=True)
class TurntableJob:
    """Everything a worker needs to render any frame of a turntable."""
    spheres: SphereSet
    settings: object
    frames: int
    degrees: float
    spin: bool
    aovs: bool
    code: str  # the client's code_digest()
    overlays: object = None  # the Overlays drawn over the frames (on the worker), or None

    @classmethod
    def of(cls, spheres, settings, frames, degrees, spin, aovs=False,
           overlays=None) -> "TurntableJob":
        return cls(spheres, settings, int(frames), float(degrees), bool(spin), bool(aovs),
                   code_digest(), overlays)

    @property
    def key(self) -> str:
        h = hashlib.sha1()
        _spheres_digest(h, self.spheres)
        h.update(_settings_text(self.settings).encode())
        h.update(repr((self.frames, self.degrees, self.spin, self.aovs)).encode())
        if self.overlays is not None:
            h.update(repr((self.overlays.options, self.overlays.info)).encode())
        return h.hexdigest()[:20]

    def build(self) -> Turntable:
        """On a worker: the scene every frame of the job is rendered with."""
        return Turntable(self.spheres, self.settings, self.frames, self.degrees, self.spin,
                         announce=lambda message: None, overlays=self.overlays)


def _job_task(job: TurntableJob) -> TurntableJob:
    """The job as a task's result: fetched by each worker once, recomputable if lost."""
    return job


def _result_arrays(result: RenderResult) -> dict:
    return {"rgb": result.rgb, "alpha": result.alpha, "aovs": dict(result.aovs),
            "variance": result.variance, "spp": result.spp, "backend": result.backend,
            "seconds": result.seconds, "interrupted": result.interrupted,
            "samples": result.samples, "time_limited": result.time_limited,
            "view": result.view, "overlay": result.overlay}


def _worker_name() -> str:
    try:
        from distributed import get_worker
        return get_worker().address
    except Exception:  # noqa: BLE001 -- not on a worker (tests call the task functions)
        return f"pid {os.getpid()}"


def _built(key: str, build):
    """On a worker, holding ``_LOCK``: ``(scene, new)``, the scene (Turntable, Renderer)
    of job ``key``, built by ``build()`` the first time and kept in ``_BUILT``."""
    scene = _BUILT.pop(key, None)
    new = scene is None
    if new:
        scene = build()
    _BUILT[key] = scene  # the newest last, for the eviction
    while len(_BUILT) > KEEP_BUILT:
        _BUILT.pop(next(iter(_BUILT)))
    return scene, new


def render_frame_task(job, key: str, index: int) -> dict:
    """On a worker: frame ``index`` of ``job`` (a :class:`TurntableJob`, a film's
    :class:`~holorender.app.film.FilmJob`: anything with ``code`` and ``build()``)
    as arrays. The scene is built on the first frame of a job and kept (``_BUILT``) for the
    next ones."""
    _check_code(job.code)
    with _LOCK:
        began = time.perf_counter()
        table, built = _built(key, job.build)
        result = table.render_frame(index, aovs=job.aovs)
        out = _result_arrays(result)
        out.update(index=index, built=built, setup_seconds=table.setup_seconds if built else 0.0,
                   frame_seconds=time.perf_counter() - began, worker=_worker_name(),
                   pid=os.getpid())
        return out


def render_still_task(spheres: SphereSet, settings, aovs: bool, code: str) -> dict:
    """On a worker: one still, as arrays (``code``: the client's :func:`code_digest`)."""
    _check_code(code)
    with _LOCK:
        result = render(spheres, settings, progress=False, aovs=aovs,
                        announce=lambda message: None)
        out = _result_arrays(result)
        out.update(worker=_worker_name(), pid=os.getpid())
        return out


def _result(out: dict, settings) -> RenderResult:
    """A worker's arrays as the :class:`RenderResult` a local render gives."""
    return RenderResult(out["rgb"], out["alpha"], out["aovs"], out["variance"], out["spp"],
                        out["interrupted"], out["backend"], out["seconds"], settings.exposure,
                        out["samples"], out["time_limited"], out["view"], out["overlay"])


def _save(path: Path, out: dict, settings) -> None:
    _result(out, settings).save(path)


def _failure(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


# --------------------------------------------------------------------------- turntables
def render_turntable_cluster(spheres, settings, out_dir, frames: int, degrees: float = 360.0,
                             spin: bool = False, fmt: str = "png", resume: bool = False,
                             frames_range=None, progress: bool | None = None, announce=None,
                             scheduler: str | None = None, tls: TLS | None = None, client=None,
                             on_frame=None, overlays=None):
    """:func:`~holorender.anim.frames.render_turntable` with the frames rendered by the Dask
    cluster at ``scheduler`` (``tls``: the :class:`TLS` files of a ``tls://`` one), or on
    ``client``, which is left open. Returns the same
    :class:`~holorender.anim.frames.TurntableRun`; ``frame_seconds`` are the workers' times,
    ``setup_seconds`` the longest scene build on a worker. ``on_frame(index, out)`` is
    called after each frame is written (``out``: the worker's arrays and ``worker``);
    ``overlays``: drawn over each frame by its worker.

    Ctrl-C: the first stops taking new frames (the frames that arrived are on disk,
    ``interrupted`` set), a second abandons at once; the cluster's work is cancelled.
    """
    run, todo = plan_run(settings, out_dir, frames, fmt, resume, frames_range,
                         turntable_record(degrees, spin, overlays))
    return render_job_cluster(
        lambda: TurntableJob.of(spheres, settings, frames, degrees, spin, aovs=fmt == "exr",
                                overlays=overlays),
        run, todo, progress, announce, scheduler, tls, client, on_frame)


def render_job_cluster(make_job, run, todo: list[int], progress: bool | None = None,
                       announce=None, scheduler: str | None = None, tls: TLS | None = None,
                       client=None, on_frame=None):
    """Render the frames ``todo`` of ``run`` (from
    :func:`~holorender.anim.frames.plan_run`) on the cluster, one task a frame, the job
    ``make_job()`` makes (asked for only if a frame is left): see
    :func:`render_turntable_cluster`."""
    settings = run.settings
    own = client is None
    if own:
        client = connect(scheduler, tls=tls)
    try:
        if not todo:
            return run
        if _workers_of(client) == 0:
            (announce or to_stderr)(f"holorender: the scheduler at {client.scheduler.address} "
                                     f"has no workers yet; waiting for some")
        _frames_on_cluster(client, make_job(), run, todo, settings, progress, on_frame)
    finally:
        if own:
            client.close()
    return run


def _frames_on_cluster(client, job, run, todo, settings, progress, on_frame) -> None:
    from distributed import as_completed

    key = job.key
    job_future = client.submit(_job_task, job, key=f"holorender-job-{key}", pure=True)
    futures = {client.submit(render_frame_task, job_future, key, index, pure=True,
                             key=f"holorender-frame-{key}-{index}"): index
               for index in todo}
    written: set[int] = set()
    setups = []
    bar = FrameProgress(len(todo), settings.spp, progress, run.kind)
    pending = as_completed(list(futures), loop=client.loop)
    try:
        with stop_after_pass(notice=None if progress is False else STOP_FRAME_NOTICE) as stop:
            for future in pending:
                index = futures[future]
                try:
                    out = future.result()
                except Exception as exc:  # noqa: BLE001 -- the task failed on the cluster
                    if isinstance(exc, InputError):
                        raise
                    raise ClusterError(f"frame {index} failed on the cluster: "
                                       f"{_failure(exc)}") from None
                future.release()
                if index not in written:  # a frame computed twice is written once
                    path = run.path(index)
                    bar.start(path.name)
                    _save(path, out, settings)
                    written.add(index)
                    run.rendered.append(index)
                    run.frame_seconds.append(out["frame_seconds"])
                    run.backend = out["backend"]
                    if out["built"]:
                        setups.append(out["setup_seconds"])
                    bar.finish()
                    if on_frame is not None:
                        on_frame(index, out)
                if stop.requested:
                    break
            run.interrupted = stop.requested and len(written) < len(todo)
    finally:
        bar.close()
        left = [f for f in futures if not f.done()]
        if left:
            client.cancel(left)
        job_future.release()
        run.setup_seconds = max(setups, default=0.0)


# --------------------------------------------------------------------------- stills
def render_stills(stills, scheduler: str | None = None, tls: TLS | None = None, client=None):
    """Render stills on the cluster at ``scheduler`` (``tls``: the :class:`TLS` files of a
    ``tls://`` one), or on ``client``, left open, each by a worker: ``stills`` is a list of
    ``(spheres, settings, aovs)``. Yields ``(i, outcome, worker)`` as the stills arrive,
    in any order: ``i`` the still's place in the list, ``outcome`` its
    :class:`RenderResult` or the error it failed with (an :class:`InputError`; a
    :class:`ClusterError` for anything that failed on the cluster). Work still queued when
    the caller stops (or on Ctrl-C) is cancelled."""
    from distributed import as_completed

    own = client is None
    if own:
        client = connect(scheduler, tls=tls)
    futures = {}
    try:
        for i, (spheres, settings, aovs) in enumerate(stills):
            future = client.submit(render_still_task, spheres, settings, aovs, code_digest(),
                                   pure=True,
                                   key=f"holorender-still-{_still_key(spheres, settings, i)}")
            futures[future] = i
        for future in as_completed(list(futures), loop=client.loop):
            i = futures[future]
            settings = stills[i][1]
            try:
                out = future.result()
            except Exception as exc:  # noqa: BLE001 -- the task failed on the cluster
                yield i, (exc if isinstance(exc, InputError) else
                          ClusterError(f"failed on the cluster: {_failure(exc)}")), None
                continue
            future.release()
            yield i, _result(out, settings), out["worker"]
    finally:
        left = [f for f in futures if not f.done()]
        if left:
            client.cancel(left)
        if own:
            client.close()


def _still_key(spheres, settings, index: int) -> str:
    h = hashlib.sha1()
    _spheres_digest(h, spheres)
    h.update(_settings_text(settings).encode())
    h.update(str(index).encode())
    return h.hexdigest()[:20]


# --------------------------------------------------------------------------- one still, split
@dataclass(frozen=True)
class StillJob:
    """Everything a worker needs to trace any pass of one still."""
    spheres: SphereSet
    settings: object  # with the backend the client resolved
    aovs: bool
    code: str  # the client's code_digest()

    @property
    def key(self) -> str:
        h = hashlib.sha1()
        _spheres_digest(h, self.spheres)
        h.update(_settings_text(self.settings).encode())
        h.update(repr(self.aovs).encode())
        return h.hexdigest()[:20]


def trace_task(job: StillJob, key: str, work: Pass) -> np.ndarray:
    """On a worker: the sums of ``work`` (a pass, or a chunk of its pixels) of ``job``.
    The scene is built for the job's first task here and kept (``_BUILT``)."""
    _check_code(job.code)
    with _LOCK:
        renderer, _ = _built(key, lambda: Renderer(job.spheres, job.settings,
                                                   announce=lambda message: None))
        return renderer.trace(work, job.aovs)


class SplitTracer:
    """A :class:`~holorender.renderer.passes.Renderer`'s tracer that has the cluster's
    workers trace the passes: ``tracer(work)`` returns the pass's sums, as
    :meth:`Renderer.trace` does; ``tracer.ahead(works)`` queues the passes that follow.
    Tasks are pure and keyed by the job, seed, pass and chunk, so the work of a lost worker
    is done again elsewhere. :meth:`close` cancels what is still queued.

    ``on_pass(work, futures)``, if given, is called once a pass's chunks are queued.
    """

    def __init__(self, client, job: StillJob, workers: int, on_pass=None):
        self.client, self.key, self.on_pass = client, job.key, on_pass
        self.job = client.submit(_job_task, job, key=f"holorender-job-{self.key}", pure=True)
        fast = job.settings.backend == "fast"
        self.chunks = max(1, CHUNKS_PER_WORKER * workers) if fast else 1
        self.window = 1 if fast else max(1, workers)  # passes queued ahead
        self.queued: dict[int, list] = {}  # pass index -> its chunks' futures

    def ahead(self, works) -> None:
        """Queue ``works`` (the pass about to be traced, then those after it) up to the
        window."""
        for work in itertools.islice(works, 1 + self.window):
            self._submit(work)

    def __call__(self, work: Pass) -> np.ndarray:
        futures = self._submit(work)
        try:
            parts = self.client.gather(futures)
        except InputError:
            raise
        except Exception as exc:  # noqa: BLE001 -- the task failed on the cluster
            raise ClusterError(f"failed on the cluster: {_failure(exc)}") from None
        del self.queued[work.index]
        for future in futures:  # the sums are here
            future.release()
        return np.concatenate(parts)

    def _submit(self, work: Pass) -> list:
        if work.index not in self.queued:
            count = min(self.chunks, max(1, len(work.pixels) // MIN_CHUNK_PIXELS))
            self.queued[work.index] = [
                self.client.submit(trace_task, self.job, self.key, work.of_pixels(part),
                                   pure=True, key=f"holorender-trace-{self.key}-{work.seed}-"
                                                  f"{work.index}-{i}-of-{count}")
                for i, part in enumerate(np.array_split(np.arange(len(work.pixels)), count))]
            if self.on_pass is not None:
                self.on_pass(work, self.queued[work.index])
        return self.queued[work.index]

    def close(self) -> None:
        left = [f for futures in self.queued.values() for f in futures]
        if left:
            self.client.cancel(left)
        self.queued.clear()
        self.job.release()


def render_split(spheres, settings, aovs: bool = False, progress: bool | None = None,
                 announce=None, scheduler: str | None = None, tls: TLS | None = None,
                 client=None, on_pass=None):
    """One still, its passes traced by the workers of the cluster at ``scheduler`` (``tls``:
    the :class:`TLS` files of a ``tls://`` one), or of ``client``, left open. Returns
    ``(result, workers)``: the :class:`RenderResult` that a local
    :func:`~holorender.renderer.passes.render` of the same settings gives, and how many
    workers there were. The scene is built here too (the client needs its channels
    and backdrop), and once on each worker. ``on_pass``: see :class:`SplitTracer`."""
    start = time.perf_counter()
    own = client is None
    if own:
        client = connect(scheduler, tls=tls)
    try:
        renderer = Renderer(spheres, settings, announce)
        if _workers_of(client) == 0:
            (announce or to_stderr)(f"holorender: the scheduler at {client.scheduler.address} "
                                    f"has no workers yet; waiting for some")
            client.wait_for_workers(1)
        workers = _workers_of(client)
        job = StillJob(spheres, settings.replace(backend=renderer.backend), bool(aovs),
                       code_digest())
        tracer = SplitTracer(client, job, workers, on_pass)
        try:
            result = renderer.render(progress=progress, aovs=aovs, announce=announce,
                                     tracer=tracer)
        finally:
            tracer.close()
    finally:
        if own:
            client.close()
    result.seconds = time.perf_counter() - start
    return result, workers
