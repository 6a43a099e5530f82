"""``python -m onewheel_mj.cli``: the ``onewheel`` command."""

import sys

from onewheel_mj.cli import main

sys.exit(main())
