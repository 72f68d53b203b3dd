"""``python -m mrsfd``: the same as the ``mrsfd`` command."""

import sys

from mrsfd.cli import main

sys.exit(main())
