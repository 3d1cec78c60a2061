"""``python -m shipcrane_drake`` is the ``shipcrane`` command."""

import sys

from shipcrane_drake.cli.main import main

sys.exit(main())
