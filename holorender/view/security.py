"""Whom ``holorender view``'s server answers, and where the page may write.

A server on 127.0.0.1 keeps other machines out but not other web pages: any page the user
has open may open a WebSocket to a local port (browsers do not apply the same-origin policy
to WebSockets; the server has to check), local ports are cheap to scan, and a DNS-rebinding
page makes its own host name resolve to 127.0.0.1. So every request passes :class:`Gate`:

* ``Host`` is ``127.0.0.1:PORT`` or ``localhost:PORT`` (a rebinding page's requests carry its
  own name);
* ``Origin``, where a request has one, is the server's own (a browser sends it on every
  WebSocket handshake; none at all means a client other than a browser);
* the page (``/``) and the socket (``/ws``) carry the token made for this launch
  (:func:`new_token`, or ``--token``), compared in constant time (:func:`hmac.compare_digest`).

A refusal is a 403 and a line on the terminal, counted by :class:`Refusals` so that a scan
of the port prints a few lines, not thousands.

**How the token travels.** In the URL that ``view`` prints once and opens (``/?token=...``,
as Jupyter's), and from the page onto the socket's URL (``/ws?token=...``), read from the
page's own address. Not in a cookie, even a ``SameSite=Strict`` one: cookies are not kept
apart by port, so a cookie of 127.0.0.1 goes with the requests of every page served from any
port of 127.0.0.1 (another tool's server, a dev server showing someone's HTML) -- they are
all the same *site* -- and the browser attaches it by itself, to requests the page did not
mean to make. A token on the URL is known only to a page this server handed out, and the
handshake that lacks it is refused before a view is made for it. The page goes out with
``Referrer-Policy: no-referrer`` (its URL, token and all, goes nowhere), ``Cache-Control:
no-store`` and a Content-Security-Policy that forbids framing it (no other page can put the
overwrite dialog under a user's click). The token is printed in full only in that URL;
refusals never echo a token, right or wrong. (The browser gets the URL on its command line,
which other users of a shared machine can read for a moment; Jupyter opens a redirecting
file instead, but a file in a private folder is out of reach of the sandboxed browsers
of Snap and Flatpak. On a shared machine, ``--no-browser``.)

**Where the page writes** (:class:`OutputFolder`): into one folder, by file name. A name with
a path separator, ``..``, an absolute path, a symbolic link (it would lead elsewhere or be
replaced) and a folder are refused; a file this server did not write is replaced only when
the page asks again with ``overwrite`` (the page's confirm dialog).
"""

from __future__ import annotations

import hmac
import os
import re
import secrets
from collections import Counter
from pathlib import Path

from ..errors import InputError

TOKEN = re.compile(r"[A-Za-z0-9_-]{16,}")  # URL-safe as it is, long enough not to be guessed
TOKEN_RULE = "at least 16 letters, digits, '-' or '_'"
LOCAL_NAMES = ("127.0.0.1", "localhost")


def new_token() -> str:
    """A secret for one launch: 43 URL-safe characters, 256 bits."""
    return secrets.token_urlsafe(32)


def checked_token(token: str) -> str:
    """``token`` if it is :data:`TOKEN_RULE`; else InputError (which does not repeat it)."""
    if not TOKEN.fullmatch(token):
        raise InputError(f"a token must be {TOKEN_RULE} (it goes in the URL as it is)")
    return token


def shown(text: str, limit: int = 60) -> str:
    """A header's value for the terminal: escaped (no control characters reach it), cut."""
    return ascii(text if len(text) <= limit else text[:limit] + "...")


class Gate:
    """The checks of every request to the server on ``port`` with ``token``:
    :meth:`refusal` says why one is refused, or None."""

    def __init__(self, port: int, token: str):
        self.token = checked_token(token).encode()
        ports = (f":{port}", "") if port == 80 else (f":{port}",)  # 80 is left out of URLs
        self.hosts = {name + p for name in LOCAL_NAMES for p in ports}
        self.origins = {"http://" + host for host in self.hosts}

    def refusal(self, host: str | None, origin: str | None, token: str | None,
                needs_token: bool) -> tuple[str, str] | None:
        """``(kind, why)`` where a request with these headers and ``?token=`` is refused
        (``needs_token``: for the page and the socket); None where it is let in."""
        if host is None or host.lower() not in self.hosts:
            return "host", (f"Host {shown(host or '')} is not "
                            f"{' or '.join(sorted(self.hosts))} (DNS rebinding?)")
        if origin is not None and origin.lower() not in self.origins:
            return "origin", f"Origin {shown(origin)} is not this server's page"
        if needs_token:
            if not token:
                return "token", "no token (open the URL printed at the start)"
            if not hmac.compare_digest(token.encode(), self.token):
                return "token", "a wrong token"
        return None


class Refusals:
    """Says a refusal on the terminal at the 1st, 10th, 100th, ... of each kind, with the
    count: a scan of the port or a page that keeps trying shows in a few lines, and the
    first of every kind is always seen."""

    def __init__(self, announce):
        self.announce = announce
        self.counts = Counter()

    def __call__(self, kind: str, line: str) -> None:
        self.counts[kind] += 1
        count = self.counts[kind]
        if str(count).rstrip("0") == "1":  # 1, 10, 100, ...
            self.announce(line if count == 1 else f"{line} ({count:,} of these so far)")


class Unasked(Exception):
    """A file is there that this server did not write: replaced only with ``overwrite``."""

    def __init__(self, path: Path):
        super().__init__(f"{path} exists; it is replaced only if you confirm")
        self.path = path


class OutputFolder:
    """The one folder the page's saved views and stills go into (created if missing; a
    symbolic link to a folder is taken as that folder), and the files written there."""

    def __init__(self, folder=None):
        path = Path(folder or ".")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"{path}: cannot be the folder for saved views and stills "
                             f"({exc.strerror or exc})") from None
        self.path = path.resolve()
        self.written: dict[str, tuple] = {}  # name: what the file was once this server wrote it

    def target(self, name, overwrite: bool = False) -> Path:
        """The path of ``name`` in the folder, checked (see the module docstring): ValueError
        with the reason, or :class:`Unasked` for a file there that this server did not write
        (unless ``overwrite``)."""
        if not isinstance(name, str) or not name.strip():
            raise ValueError("needs a file name")
        name = name.strip()
        if any(ord(c) < 32 or ord(c) == 127 for c in name):
            raise ValueError(f"{shown(name)}: a file name has no control characters")
        parts = re.split(r"[/\\]", name)
        if name in (".", "..") or len(parts) > 1:
            where = ("is an absolute path" if os.path.isabs(name) else
                     "leads out of the folder" if ".." in parts else "names a folder")
            raise ValueError(f"{name!r} {where}: views and stills go into {self.path}, by "
                             "file name (--out-dir chooses the folder)")
        path = self.path / name
        if path.is_symlink():
            raise ValueError(f"{path} is a symbolic link (to {os.readlink(path)}): "
                             "holorender view writes plain files only")
        if path.exists() and not path.is_file():
            raise ValueError(f"{path} is a folder")
        if path.exists() and not overwrite and self.written.get(name) != _identity(path):
            raise Unasked(path)
        return path

    def wrote(self, path: Path) -> None:
        """Remember that this server wrote ``path`` (as it is now: changed since, by anyone
        else, it is no longer the server's to replace)."""
        self.written[path.name] = _identity(path)


def _identity(path: Path) -> tuple:
    """What tells one version of a file from another: device, inode, time, size."""
    st = path.stat()
    return st.st_dev, st.st_ino, st.st_mtime_ns, st.st_size
