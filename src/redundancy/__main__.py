"""``python -m redundancy``: the same as the ``redundancy`` command."""

import sys

from .cli import main

sys.exit(main())
