"""``twmm run SCENARIO``: one scenario, for every robot, with its outputs on disk.

The entry loads the scenario and hands it to its robot's runner (:data:`RUNNERS`, by the
scenario's ``kind``: :mod:`.run_planar` for the paper's planar robot, :mod:`.run3d` for a
scenario with ``robot = NAME``); the runner gives a :class:`~.execute.RunJob`, which
:func:`~.execute.execute_run` runs and writes the same way for every robot: ``trajectory.csv``,
``run.json`` and ``figure.png`` into ``--out`` (default ``runs/<name>-<timestamp>``, ``-2``,
``-3``, ... when another run took it), atomically; ``--html FILE`` adds a meshcat recording,
``--meshcat`` streams the run live. The flags mean the same for every robot; a flag a robot's
controller lacks is refused with a message naming it (:mod:`.run3d`).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from ..scenario.parse import BUILTIN, BUILTIN_3D, load_scenario
from . import run3d, run_planar
from .common import add_controller_arguments
from .execute import RunJob, execute_run

#: The runner of each kind of scenario (``Scenario.kind``): ``job(args, scenario) -> RunJob``.
RUNNERS: dict[str, Callable[[argparse.Namespace, object], RunJob]] = {
    "planar": run_planar.job,
    "3d": run3d.job,
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``twmm run`` to its parser."""
    p.add_argument("scenario", help=(
        f"a built-in scenario (planar: {', '.join(BUILTIN)}; 3D: {', '.join(BUILTIN_3D)}) or "
        "a scenario TOML file (a file with robot = NAME runs on the 3D plant unless its "
        "[plant] engine says otherwise)"))  # fmt: skip
    p.add_argument(
        "--out",
        help="output folder (default runs/<name>-<timestamp>, or its first "
        "free -2, -3, ... when a run started in the same second took it)",
    )
    add_controller_arguments(p)
    p.epilog = (
        "The controller flags mean the same for every robot: with a controlled 3D scenario, "
        "--balancer, --arm-task, --coupling, --arm-torque, --qp-backend and --estimator set its "
        "[controller] keys of the same name; --qp-fast / --no-qp-fast (a choice the 3D "
        "controller does not have) is refused with a 3D scenario, as is any controller flag "
        "with an open-loop torque schedule."
    )
    p.add_argument("--html", help="also record the run as a meshcat animation (HTML file)")
    p.add_argument(
        "--meshcat", action="store_true", help="stream the run to a meshcat server, at real time"
    )
    p.add_argument("--fast", action="store_true", help="with --meshcat: run as fast as possible")
    p.add_argument(
        "--meshcat-host", metavar="HOST",
        help="with --meshcat: the address the meshcat server listens on (default 127.0.0.1: "
        "this machine only; 0.0.0.0: every interface)",
    )  # fmt: skip
    p.add_argument(
        "--wait", type=float, metavar="SECONDS",
        help="with --meshcat: keep the server this long after the run (inf: until Ctrl-C; 0: "
        "stop with the run). Default: until Ctrl-C when stdin is a terminal, else 0, so "
        "scripts never hang",
    )  # fmt: skip
    p.add_argument("--no-plot", action="store_true", help="do not write figure.png")
    p.add_argument(
        "--engine", metavar="ENGINE",
        help="a 3D scenario's physics engine: exact (the rolling plant, default) or mujoco "
        "(the same robot on MuJoCo, the mujoco extra; docs/mujoco.md); overrides [plant] engine",
    )  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Run the scenario by its robot's runner, write its outputs, print its summary line;
    return 0.

    Raises:
        TwmmInputError: a bad scenario or option, an output that cannot be written (an
            existing ``--out``, a folder that is missing or not writable, a write that fails);
            nothing is left behind then.
    """
    sc = load_scenario(args.scenario)
    return execute_run(args, RUNNERS[sc.kind](args, sc))
