"""``python -m jaxga``: the ``jaxga`` command (docs/cli.md)."""

import sys

from .cli import main

sys.exit(main())
