"""Time Plant.step against pin.aba and pin.computeMinverse (the code lives in sim/bench.py).

Usage: python bench/bench_plant.py [--quick] [--rounds N] [--json FILE]
(the same as ``twmm bench``). Needs the package installed (``pip install -e .``).
"""

import sys

from twmm_wbc.sim.bench import main

if __name__ == "__main__":
    sys.exit(main())
