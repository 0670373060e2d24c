"""``python -m bladestrike``: the command line."""

import sys

from .commands.cli import main

sys.exit(main())
