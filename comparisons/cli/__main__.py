"""``python -m comparisons.cli``: the multiring command without its installed script."""

import sys

from . import main

sys.exit(main())
