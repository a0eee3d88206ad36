"""Experiment 1 through the weighted pseudo-inverse and through the QP, with every backend.

Two cases: the shipped joint limits, and a tightened limit that the pseudo-inverse violates
(q1 <= -15 deg; q1 travels from -30 to about -7 deg in exp1). Prints a table (CoG error,
largest limit violation, pitch error, mean controller step, the QP's status over the ticks,
the solver warnings) and writes it, with an overlay plot, into the output folder.

The QP's status (optimal | soft | clipped, see ``twmm_wbc.control.cog_qp``) is counted tick
by tick: the QP arm task is built here, from the same options the controller would build it from,
and passed to the controller as an object, so the per-tick hook of the run can read it. The
solvers' warnings (OSQP through qpsolvers warns when it does not converge and the task falls
back) are recorded and counted instead of printed.

    python examples/compare_qp_wpi.py [--out DIR] [--quick]

``--out`` defaults to ``runs/compare_qp_wpi-<timestamp>``; it must not exist yet.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import sys
import time
import warnings
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from twmm_wbc.control.cog_qp import cog_solver_variants
from twmm_wbc.control.registry import ARM_TASKS
from twmm_wbc.sim.run.experiments import RunResult, build_robots, run_scenario
from twmm_wbc.sim.run.setup import scenario_config
from twmm_wbc.sim.scenario.overrides import with_controller
from twmm_wbc.sim.scenario.parse import load_scenario

TIGHT_UPPER = (math.radians(-15.0), math.radians(150.0), math.radians(150.0))
#: The statuses of the QP arm task, in the order the table shows them.
QP_STATUSES = ("optimal", "soft", "clipped")
PLOT_NAME = "compare_qp_wpi.png"
TABLE_NAME = "table.txt"


def solvers(quick: bool) -> dict[str, dict]:
    """The CoG solvers to compare (label -> controller options): the pseudo-inverse, the QP
    per backend and fast path; with ``quick`` the pseudo-inverse and one QP."""
    variants = cog_solver_variants()
    if quick:
        fast = "qp-fast:daqp" if "qp-fast:daqp" in variants else "qp:osqp"
        return {k: variants[k] for k in ("wpi", fast)}
    return variants


def violation(log, lower, upper) -> float:
    """Largest excursion beyond the position limits [rad]."""
    worst = 0.0
    for i, (lo, hi) in enumerate(zip(lower, upper, strict=True), start=1):
        q = log[f"q{i}"]
        worst = max(worst, float(np.max(q - hi)), float(np.max(lo - q)))
    return max(worst, 0.0)


@dataclass
class Case:
    """One run of the comparison and what was counted during it.

    Attributes:
        result: the run (log, metrics, controller).
        statuses: QP status -> ticks (empty for the pseudo-inverse, which has none).
        warnings: "<category>: <message>" -> how many times a solver warned it.
    """

    result: RunResult
    statuses: Counter = field(default_factory=Counter)
    warnings: Counter = field(default_factory=Counter)


@contextlib.contextmanager
def counted_warnings() -> Iterator[Counter]:
    """Record the warnings raised in the ``with`` block instead of printing them; the counter
    it gives is filled, on leaving, with ``"<category>: <message>" -> count`` (no file names:
    the warning's text is the news). Every ``UserWarning`` counts (the solvers' statuses),
    not only the first of each place; the other categories keep their filters (OSQP's
    PendingDeprecationWarning stays ignored)."""
    counts: Counter = Counter()
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always", UserWarning)
        try:
            yield counts
        finally:
            counts.update(f"{w.category.__name__}: {w.message}" for w in seen)


def run_case(scenario, options: dict, upper) -> Case:
    """Run ``scenario`` with the CoG solver ``options`` (its ``[controller]`` keys) and the
    position limit ``upper`` [rad] (None: the URDF's), counting the QP's status per tick and
    the solver warnings."""
    scenario = with_controller(scenario, options)  # the solver's [controller] keys
    config = dataclasses.replace(scenario_config(scenario), joint_upper=upper)
    counts: Counter = Counter()
    on_tick = None
    if options.get("arm_task") == "cog-qp":
        _, ctrl_robot = build_robots(scenario)  # the robot the controller drives, the task's
        task = ARM_TASKS.create("cog-qp", ctrl_robot, config, field="arm_task")
        config = dataclasses.replace(config, arm_task=task)  # the controller uses this object

        def on_tick(row: dict) -> None:
            counts[task.status] += 1

    with counted_warnings() as warned:
        result = run_scenario(scenario, on_tick=on_tick, config=config)
    return Case(result, counts, warned)


def status_text(statuses: Counter) -> str:
    """``optimal 11890 soft 111`` (the non-zero counts, in QP_STATUSES order); ``-`` if none."""
    parts = [f"{s} {statuses[s]}" for s in QP_STATUSES if statuses[s]]
    parts += [f"{s} {n}" for s, n in statuses.items() if s not in QP_STATUSES and n]
    return " ".join(parts) or "-"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="output folder (default runs/compare_qp_wpi-<timestamp>)")
    ap.add_argument("--quick", action="store_true", help="only the WPI and one QP")
    args = ap.parse_args(argv)
    out = Path(args.out or f"runs/compare_qp_wpi-{time.strftime('%Y%m%d-%H%M%S')}")
    if out.exists():
        ap.error(f"--out: {out} exists already; give a new folder")
    scenario = load_scenario("exp1")
    robot = build_robots(scenario)[0]
    cases = [("shipped limits", None), ("q1 <= -15 deg", TIGHT_UPPER)]
    lines = [
        f"{'limits':16s} {'solver':16s} {'CoG x max':>9s} {'CoG x RMS':>9s} {'limit viol':>10s}"
        f" {'pitch max':>9s} {'step':>8s} {'warnings':>8s}  QP status [ticks]",
        f"{'':16s} {'':16s} {'[mm]':>9s} {'[mm]':>9s} {'[mrad]':>10s} {'[deg]':>9s} {'[us]':>8s}",
    ]
    print(*lines, sep="\n", flush=True)
    runs: dict[tuple[str, str], Case] = {}
    for label, upper in cases:
        for solver, options in solvers(args.quick).items():
            case = run_case(scenario, options, upper)
            res, m = case.result, case.result.metrics
            up = robot.upper if upper is None else np.asarray(upper)
            viol = violation(res.log, robot.lower, up)
            runs[(label, solver)] = case
            lines.append(
                f"{label:16s} {solver:16s} {m['cog_x_err_max_mm']:9.3f} "
                f"{m['cog_x_err_rms_mm']:9.3f} {1e3 * viol:10.3f} "
                f"{m['pitch_err_max_deg']:9.3f} {1e6 * res.log.mean_step_time:8.1f} "
                f"{sum(case.warnings.values()):8d}  {status_text(case.statuses)}"
            )
            print(lines[-1], flush=True)
    summary = [
        f"  {label}, {solver}: {n} x {text}"
        for (label, solver), case in runs.items()
        for text, n in case.warnings.most_common()
    ]
    if summary:
        summary.insert(0, "solver warnings (recorded during the runs, not printed as they came):")
        print(*summary, sep="\n")
        lines += ["", *summary]
    out.mkdir(parents=True)
    (out / TABLE_NAME).write_text("\n".join(lines) + "\n")
    plot(runs, out / PLOT_NAME)
    print(f"table, plot: {out / TABLE_NAME}, {out / PLOT_NAME}")
    return 0


def plot(runs: dict[tuple[str, str], Case], path: Path) -> None:
    """CoG x and q1 against time for every run, one column per limit case; each solver its
    own colour, line style and markers (the QPs coincide where no bound is active)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from twmm_wbc.sim.view.plots import run_style

    labels = sorted({k[0] for k in runs}, key=lambda s: s != "shipped limits")
    fig, axes = plt.subplots(2, len(labels), figsize=(6 * len(labels), 6), sharex=True)
    for col, label in enumerate(labels):
        ax_x, ax_q = axes[0, col], axes[1, col]
        mine = [(solver, case.result) for (lab, solver), case in runs.items() if lab == label]
        for i, (solver, res) in enumerate(mine):
            t = res.log["t"]
            style = run_style(i, len(mine), len(t)) | {"label": solver}
            ax_x.plot(t, 1e3 * res.log["x_cog"], **style)
            ax_q.plot(t, np.degrees(res.log["q1"]), **style)
        first = mine[0][1]
        ax_x.plot(first.log["t"], 1e3 * first.log["x_cog_cmd"], "k:", label="command")
        if label != "shipped limits":
            ax_q.axhline(math.degrees(TIGHT_UPPER[0]), color="r", lw=1, label="limit")
        ax_x.set_title(f"exp1, {label}")
        ax_x.set_ylabel("CoG x [mm]")
        ax_q.set_ylabel("q1 [deg]")
        ax_q.set_xlabel("time [s]")
        ax_x.legend(fontsize=7)
        ax_q.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
