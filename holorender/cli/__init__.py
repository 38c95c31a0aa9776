"""The ``holorender`` command: parses flags (:mod:`.parser`), calls the Python API
(:mod:`.commands`) and prints. Nothing imports it.

Exit status: 0 done; 1 a file could not be written (a full disk, a folder removed) or a
golden check failed; 2 bad input or a bad command line (one line each, no traceback);
130 interrupted (Ctrl-C; what was rendered is saved).
"""

from __future__ import annotations

import sys

from ..errors import InputError, OutputError
from . import commands
from .parser import UsageError, build_parser, usage_message


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        args.argv = argv  # for the turntable's resume hint
        return getattr(commands, args.run)(args)
    except UsageError as exc:
        print(f"holorender: error: {usage_message(parser, argv, *exc.args)}", file=sys.stderr)
        return 2
    except InputError as exc:
        print(f"holorender: error: {exc}", file=sys.stderr)
        return 2
    except OutputError as exc:
        print(f"holorender: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("holorender: interrupted", file=sys.stderr)
        return 130
