"""``twmm run`` for a planar scenario (the paper's robot, exp1-3 and files without ``robot``).

:func:`job` is this robot's runner (:data:`.run.RUNNERS`): the controller flags override the
scenario's ``[controller]`` table (:func:`~.common.controller_overrides`); the outputs are
``trajectory.csv`` (the columns of :func:`~twmm_wbc.sim.run.runner.log_columns`), ``run.json``
(:func:`run_record`), ``figure.png`` and ``--html``, written by :func:`.execute.execute_run`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

from ..run.experiments import RunResult, run_scenario
from ..run.logio import column_units
from ..scenario.parse import Scenario
from .common import COMPILE_TIME_PLANAR, OPTIONS, controller_overrides, run_options, summary_line
from .execute import RunJob, config_record

__all__ = ["job", "run_record"]


def run_record(sc: Scenario, overrides: dict, res: RunResult) -> dict:
    """What run.json says about a run (the package versions are added when it is written).

    Args:
        sc: the scenario; overrides: the controller options the flags set; res: the result.

    Returns:
        scenario, controller (the configuration that ran, and ``arm_task_solver``: the QP
        solver the arm task used, or None), status ("balanced" | "fallen" | "sensor-fault"),
        metrics, fallen, t_end [s], rows (of trajectory.csv), figure_stride (1: the figure and
        the HTML show every tick), saturated_steps, mean_controller_step_us (steady state,
        without the first ticks), controller_first_ticks and controller_first_ticks_ms (their
        count and wall time: numba compiles the kernels there on a cold cache),
        sensor_fault_count and sensor_faults (the measurement guard's dropouts: t [s], fields,
        kind, duration [s]), units (trajectory.csv's column -> unit).
    """
    log = res.log
    if res.controller is not None:
        controller = config_record(res.controller.config)
        controller["arm_task_solver"] = getattr(res.controller.arm_task, "solver", None)
    else:
        controller = run_options(sc, overrides)
    return {
        "scenario": sc.source | {"name": sc.name},
        "controller": controller,
        "status": log.status,
        "metrics": res.metrics,
        "fallen": log.fallen,
        "t_end": log.t_end,
        "rows": log.rows,
        "figure_stride": log.stride,
        "saturated_steps": log.saturated_steps,
        "mean_controller_step_us": 1e6 * log.mean_step_time,
        "controller_first_ticks": log.first_ticks,
        "controller_first_ticks_ms": 1e3 * log.first_ticks_time,
        "sensor_fault_count": log.fault_count,
        "sensor_faults": log.faults,
        "units": column_units(log.columns),
    }


def job(args: argparse.Namespace, sc: Scenario) -> RunJob:
    """The planar run of ``sc`` with the command line's controller flags.

    Raises:
        TwmmInputError: a flag that does not fit the scenario (a QP option without the QP arm
            task, a CoG command to a task that reads none, ``--engine``), naming the flag.
    """
    if getattr(args, "engine", None) is not None:
        raise TwmmInputError(
            "--engine: sets a 3D scenario's physics engine (robot = ...); a planar scenario "
            "runs on the planar plant only (for MuJoCo, run its 3D twin, e.g. exp1-z1)"
        )
    given = {name: getattr(args, name) for name in (*OPTIONS, "qp_fast")}
    overrides = controller_overrides(sc, given)

    def viewer(host: str):
        from twmm_wbc import load_robot

        from ..view.sagittal_viewer import LiveViewer

        # (keeps meshcat's own URL lines off stdout)
        return LiveViewer(load_robot().planar, host=host)

    def plot(res: RunResult, path: Path) -> None:
        from ..view.sagittal_plots import plot_run

        plot_run(res.log.columns, path, title=f"{sc.name}")

    def html(res: RunResult, path: Path) -> None:
        from ..view.sagittal_viewer import record_html

        record_html(res.plant_robot, res.log.columns, path)

    return RunJob(
        name=sc.name, duration=sc.duration, viewer=viewer,
        simulate=lambda **kw: run_scenario(sc, **kw, **overrides),
        record=lambda res: run_record(sc, overrides, res), plot=plot, html=html,
        summary=lambda res: summary_line(sc.name, res.metrics, res.log.status, res.log.t_end),
        compile_time=COMPILE_TIME_PLANAR,
    )  # fmt: skip
