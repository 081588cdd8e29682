"""``python -m rlbook.check strip solutions exercises``: write the exercises from the solutions."""

import sys

from . import _main

sys.exit(_main())
