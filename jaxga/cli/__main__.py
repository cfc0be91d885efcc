"""``python -m jaxga.cli``: the ``jaxga`` command (docs/cli.md)."""

import sys

from . import main

sys.exit(main())
