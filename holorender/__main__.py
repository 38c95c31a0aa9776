"""``python -m holorender``: the same as the ``holorender`` command."""

import sys

from .cli import main

sys.exit(main())
