"""Time the controller, Plant.step and their Pinocchio floor: ``twmm bench`` as a script.

Usage: python bench/bench_plant.py [--quick] [--rounds N] [--json FILE]
(the same as ``twmm bench``, whose options and messages it has; the benchmarks are the package
twmm_wbc.sim.bench, in the repository's sim/bench/). Needs the package installed
(``pip install -e .``).
"""

import sys

from twmm_wbc.sim.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
