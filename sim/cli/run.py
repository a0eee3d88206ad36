"""``twmm run SCENARIO``: one scenario, of any robot, with its outputs on disk.

One run job for every scenario (:func:`job`): the controller flags set the scenario's
``[controller]`` keys (:func:`~.common.apply_controller_flags`, the error naming the flag), the
one entry point :func:`~twmm_wbc.sim.run.experiments.run_scenario` runs it on its plant, and
:func:`~.execute.execute_run` writes ``trajectory.csv``, ``run.json`` (:func:`run_record`) and
``figure.png`` into ``--out`` (default ``runs/<name>-<timestamp>``, ``-2``, ``-3``, ... when
another run took it), atomically; ``--html FILE`` adds a meshcat recording, ``--meshcat``
streams the run live. The summary line is :func:`~.common.summary_line`'s; the figure
(:func:`~twmm_wbc.sim.view.plots.plot_run`: a panel per quantity the log has) and the viewer
(:mod:`twmm_wbc.sim.view.viewer`) are one for every robot. A run that ends in ``slip``,
``lift-off``, a fall or a sensor fault is not an error (exit status 0): the summary line says
how and when it ended.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

from ..run.experiments import RunResult, run_scenario
from ..run.record import FALL_LIMIT_DECIMALS, run_record
from ..run.setup import PLANTS
from ..scenario.parse import BUILTIN, BUILTIN_3D, Scenario, load_scenario
from .common import (
    add_controller_arguments,
    apply_controller_flags,
    summary_line,
)
from .execute import RunJob, execute_run

__all__ = ["FALL_LIMIT_DECIMALS", "add_arguments", "job", "run", "run_record"]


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
        "The controller flags mean the same for every robot: --balancer, --arm-task, "
        "--coupling, --arm-torque, --qp-backend, --qp-fast / --no-qp-fast and --estimator set "
        "the scenario's [controller] keys of the same name, checked as the file's are; "
        "--qp-fast / --no-qp-fast (a choice the 3D controller does not have) is refused with "
        "a 3D scenario, as is any controller flag with an open-loop torque schedule."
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


def job(args: argparse.Namespace, sc: Scenario) -> RunJob:
    """The run of ``sc``, of any robot, with the command line's controller flags.

    Raises:
        TwmmInputError: a flag that does not fit the scenario (a value not allowed, a QP
            option without the QP arm task, a CoG command to a task that reads none, a flag
            the 3D controller has no choice for, any controller flag with an open-loop
            torque schedule), an ``--engine`` with a planar scenario, or one that is not one
            of :data:`~twmm_wbc.sim.plant.engines.ENGINES` or not installed; naming the flag.
    """
    sc = apply_controller_flags(args, sc)
    engine = getattr(args, "engine", None)
    if engine is not None and sc.kind == "planar":
        raise TwmmInputError(
            "--engine: sets a 3D scenario's physics engine (robot = ...); a planar scenario "
            "runs on the planar plant only (for MuJoCo, run its 3D twin, e.g. exp1-z1)"
        )
    if engine is not None:
        from ..plant.engines import check_engine

        sc = dataclasses.replace(sc, plant=sc.plant | {"engine": check_engine(engine, "--engine")})

    def viewer(host: str):  # (keeps meshcat's own URL lines off stdout)
        from ..scenario.robots import load_robot3d
        from ..view.viewer import LiveViewer

        return LiveViewer(load_robot3d(sc.robot), host=host)

    def plot(res: RunResult, path: Path) -> None:
        from ..view.plots import plot_run

        waypoints = sc.control.waypoints if sc.control is not None else ()
        plot_run(res.log.columns, path, title=f"{sc.name} ({sc.robot})", mu=res.mu,
                 event=res.log.event, waypoints=waypoints)  # fmt: skip

    def html(res: RunResult, path: Path) -> None:
        from ..view.viewer import record_html

        record_html(res.robot, res.log.columns, path)

    return RunJob(
        name=sc.name, duration=sc.duration, viewer=viewer,
        simulate=lambda **kw: run_scenario(sc, **kw),
        record=lambda res: run_record(sc, res), plot=plot, html=html,
        summary=lambda res: summary_line(sc.name, res.metrics),
        compile_time=PLANTS[sc.kind].compile_time,
    )  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Run the scenario, write its outputs, print its summary line; return 0.

    Raises:
        TwmmInputError: a bad scenario or option, an output that cannot be written (an
            existing ``--out``, a folder that is missing or not writable, a write that fails);
            nothing is left behind then.
    """
    return execute_run(args, job(args, load_scenario(args.scenario)))
