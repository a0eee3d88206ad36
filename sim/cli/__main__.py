"""``python -m twmm_wbc.sim.cli``: the ``twmm`` command."""

import sys

from .app import main

sys.exit(main())
