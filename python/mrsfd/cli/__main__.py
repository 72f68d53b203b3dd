"""``python -m mrsfd.cli``: the same as the ``mrsfd`` command."""

import sys

from mrsfd.cli import main

sys.exit(main())
