"""``twmm compare SCENARIO --balancer a,b --arm-task cog,cog-qp --estimator none,auto``: one
scenario, several controllers, for every robot: each run takes the flags as ``twmm run`` does
(:func:`~.common.apply_controller_flags`) and runs by the one entry point
(:func:`~twmm_wbc.sim.run.experiments.run_scenario`).

Runs every combination of the listed balancers, arm tasks and estimators, prints a summary line
for each, and writes ``comparison.md``, ``comparison.csv`` and ``overlay.png`` into ``--out``
(default ``runs/compare-<name>-<timestamp>``), atomically: the folder is checked and staged
before the first run, a write error is one line ``twmm: error: --out: ...`` (exit status 2)
and Ctrl-C stops it (exit status 130), with nothing left behind either way.
"""

from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

from ..run.experiments import run_scenario
from ..run.logio import Outputs, writing
from ..run.setup import PLANTS
from ..scenario.parse import BUILTIN, BUILTIN_3D, load_scenario
from .common import (
    OPTIONS,
    SUMMARY_KEYS,
    ProgressBar,
    add_controller_arguments,
    apply_controller_flags,
    check_out,
    check_value,
    controller_flags,
    default_out,
    flag,
    run_label,
    summary_line,
)

#: the options compare takes as comma-separated lists (every combination runs)
AXES = ("balancer", "arm_task", "estimator")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``twmm compare`` to its parser."""
    p.add_argument("scenario", help=f"{' | '.join(BUILTIN + BUILTIN_3D)} | a scenario TOML "
                   "file (a 3D one: a controlled scenario)")  # fmt: skip
    add_controller_arguments(p, lists=AXES)
    p.add_argument(
        "--out",
        help="output folder (default runs/compare-<name>-<timestamp>, or "
        "its first free -2, -3, ...)",
    )


def _split(name: str, text: str | None) -> list[str | None]:
    """The comma-separated values of option ``name`` (``[None]`` if it was not given).

    Raises:
        TwmmInputError: no value, or one that is not allowed.
    """
    if text is None:
        return [None]
    items = [s.strip() for s in text.split(",") if s.strip()]
    if not items:
        raise TwmmInputError(f"{flag(name)}: give at least one value")
    return [check_value(name, s) for s in items]


def _fmt(v) -> str:
    """A table cell: floats with 4 significant digits."""
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


#: The columns of every comparison's table, for every robot: the run, how it ended, the
#: tracking errors of the summary line (:data:`~.common.SUMMARY_KEYS`), the ground's and a
#: controlled 3D run's figures (flattened from ``metrics.control``), the controller's mean
#: step time [us] (steady state, as run.json's ``mean_controller_step_us``).
#: A metric a run does not have is "-" in comparison.md and empty in comparison.csv.
COLUMNS = tuple(dict.fromkeys([
    "run", "status", *(k for k, *_ in SUMMARY_KEYS), "q0_max_abs_deg", "v_err_rms",
    "w_err_rms", "cog_err_rms_mm", "N_min_share_of_weight", "tau_wheel_peak", "fallen", "t_end",
    "step_us"]))  # fmt: skip
#: what a table shows for a metric the run does not have
MISSING = "-"


def _write_comparison(folder: Path, name: str, rows: list[dict], runs: dict[str, dict],
                      mu: float | None = None, waypoints=()) -> None:  # fmt: skip
    """Write comparison.md, comparison.csv and overlay.png into ``folder``.

    Args:
        folder: where to write (the staging folder of ``--out``).
        name: the scenario's name.
        rows: one dict per run: its label ("run"), metrics, status and mean step time [us].
        runs: the logged columns of every run, by label.
        mu: the ground's friction coefficient [-] (the overlay's traction lines; None: none).
        waypoints: the scenario's waypoints [[x, y], ...] [m], drawn in the overlay's path.

    Raises:
        OSError: a file cannot be written (its ``filename`` says which).
    """
    from ..view import plots

    keys = list(COLUMNS)
    md = io.StringIO()
    md.write(f"# {name}: comparison\n\n| " + " | ".join(keys) + " |\n|"
             + "---|" * len(keys) + "\n")  # fmt: skip
    for r in rows:
        md.write("| " + " | ".join(_fmt(r[k]) if r.get(k) is not None else MISSING
                                   for k in keys) + " |\n")  # fmt: skip
    path = folder / "comparison.md"
    with writing(path), open(path, "w") as f:
        f.write(md.getvalue())
    path = folder / "comparison.csv"
    with writing(path), open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore", restval="")
        w.writeheader()
        w.writerows([{k: v for k, v in r.items() if v is not None} for r in rows])
    path = folder / "overlay.png"
    with writing(path):
        plots.plot_overlay(runs, path, title=f"{name}: comparison", mu=mu, waypoints=waypoints)


def run(args: argparse.Namespace) -> int:
    """Run every combination, print a summary line each, write the comparison; return 0.

    The output folder is checked and staged before the first run; the files appear in it
    together at the end.

    Raises:
        TwmmInputError: a bad scenario or option, an output folder that exists or cannot be
            written (checked before anything runs), a write that fails; nothing is left
            behind then.
    """
    sc = load_scenario(args.scenario)
    fixed = {name: getattr(args, name) for name in (*OPTIONS, "qp_fast") if name not in AXES}
    grid = [{}]
    for axis in AXES:
        grid = [dict(g, **{axis: v}) for g in grid for v in _split(axis, getattr(args, axis))]
    # every combination is checked before the first one runs (a flag on an open-loop
    # schedule is refused naming the flag)
    givens = [controller_flags(dict(fixed, **g)) for g in grid]
    flagged = [apply_controller_flags(given, sc) for given in givens]
    if not sc.controlled:
        raise TwmmInputError(
            f"{args.scenario}: twmm compare compares controllers; this 3D scenario is an "
            "open-loop torque schedule (give it controller commands, e.g. [commands] v)"
        )
    runs = [(run_label(sc, given), f) for given, f in zip(givens, flagged, strict=True)]
    out = Path(args.out) if args.out else default_out(f"compare-{sc.name}")
    check_out(out)
    with Outputs() as outs:
        try:
            tmp = outs.folder(out, "--out", next_free=not args.out)
            _compare(tmp, sc, runs)
            outs.commit()
            out = outs.final_folder(tmp)
        except OSError as exc:
            if exc.filename is None or outs.final_path(exc.filename) is None:
                raise
            raise TwmmInputError(outs.describe(exc)) from None
    print(f"comparison -> {out}")
    return 0


def _compare(folder: Path, sc, runs: list[tuple[str, object]]) -> None:
    """Run each (label, scenario) of a comparison, print its summary line, write the
    comparison into ``folder`` (the table's columns: :data:`COLUMNS`, for every robot; the
    overlay: the one figure of every robot's runs)."""
    rows, logs, mu = [], {}, None
    for label, flagged in runs:
        bar = ProgressBar(label, flagged.duration)
        try:
            with bar.compiling(PLANTS[flagged.kind].compile_time):
                res = run_scenario(flagged, progress=bar)
        finally:
            bar.done()
        logs[label] = res.log.columns
        mu = res.mu if mu is None else mu
        control = {k: v for k, v in res.metrics.get("control", {}).items()
                   if not isinstance(v, (list, dict))}  # fmt: skip
        # the controller's step as every run times it (an open-loop schedule has none: "-")
        timed = res.log.controller_calls > 0
        rows.append({"run": label, **res.metrics, **control, "status": res.log.status,
                     "t_end": res.log.t_end,
                     "step_us": 1e6 * res.log.mean_step_time if timed else None})  # fmt: skip
        print(summary_line(label, res.metrics))
    waypoints = sc.control.waypoints if sc.control is not None else ()
    _write_comparison(folder, sc.name, rows, logs, mu=mu, waypoints=waypoints)
