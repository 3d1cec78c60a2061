"""``python -m shipcrane_drake`` is the ``shipcrane`` command."""

import sys

from .cli import main

sys.exit(main())
