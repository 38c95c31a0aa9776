"""Write a file so that readers see either the old contents or the complete new ones, and a
failed write says so in one line (:class:`~holorender.errors.OutputError`)."""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path

from ..errors import OutputError


@contextlib.contextmanager
def atomic_path(path, suffix: str = ""):
    """Yield a temporary path next to ``path`` (ending in ``suffix``, for writers that tell
    the format by the name); on success move the file written there onto ``path``.

    The temporary file is in the target's folder so that :func:`os.replace` is a rename on one
    file system. On an exception it is removed and ``path`` is left as it was; an
    :class:`OSError` (a full disk, the folder gone) becomes an :class:`OutputError` naming
    ``path`` and the cause.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp{suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException as e:
        tmp.unlink(missing_ok=True)
        if isinstance(e, OSError) and not isinstance(e, OutputError):
            raise OutputError(f"{path}: cannot write: {e.strerror or e}") from None
        raise


@contextlib.contextmanager
def atomic_write(path, mode="wb"):
    """Yield a file object for a temporary file next to ``path``; on success move it onto
    ``path`` (see :func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        # os.open with 0o666 gives the usual umask-derived permissions (mkstemp would give 0600)
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        with os.fdopen(fd, mode) as f:
            yield f
