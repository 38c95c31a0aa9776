"""Errors that holorender reports to the user as one line -- bad input (exit status 2 on the
command line) and a file that could not be written (status 1) -- and the default place for
one-line notices."""

import sys


class InputError(ValueError):
    """Bad input: a malformed or missing file, a value out of range, a wrong setting.

    The message is one line that names the file and the place, for example
    ``palm.scf:12: radius must be > 0, got -0.5``. The command line prints it after
    ``holorender: error:`` and exits with status 2; the Python API lets it propagate.
    """


class OutputError(OSError):
    """A file could not be written (a full disk, a folder removed): one line naming the file
    and the cause, for example ``out.png: cannot write: No space left on device``. Nothing
    partial is left behind (see :func:`holorender.core.atomic.atomic_write`). The command line
    exits with status 1."""


def located(path, line, message):
    """Return an :class:`InputError` whose message reads ``path:line: message``."""
    where = f"{path}:{line}" if line is not None else f"{path}"
    return InputError(f"{where}: {message}")


def to_stderr(message: str) -> None:
    """The default ``announce``: a one-line notice on stderr."""
    print(message, file=sys.stderr)
