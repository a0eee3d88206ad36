"""``twmm compare SCENARIO --controller a,b --cog wpi,qp``: one scenario, several controllers.

Runs every combination of the listed balancers and CoG solvers, prints a summary line for each,
and writes ``comparison.md``, ``comparison.csv`` and ``overlay.png`` into ``--out`` (default
``runs/compare-<name>-<timestamp>``), atomically.
"""

from __future__ import annotations

import argparse
import csv
import io
import os
import shutil
from collections.abc import Sequence
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

from ..experiments import run_scenario
from ..logio import make_staging_dir
from ..scenario import load_scenario
from .common import (
    BALANCERS,
    COG_SOLVERS,
    SUMMARY_KEYS,
    ProgressBar,
    check_out,
    controller_overrides,
    default_out,
    run_label,
    summary_line,
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``twmm compare`` to its parser."""
    p.add_argument("scenario", help="exp1 | exp2 | exp3 | a scenario TOML file")
    p.add_argument("--controller", default=None, help="comma-separated balancers")
    p.add_argument("--cog", default=None, help="comma-separated CoG solvers: wpi,qp")
    p.add_argument("--backend", default=None, help="QP backend of the fast path (default daqp)")
    p.add_argument("--out", help="output folder (default runs/compare-<name>-<timestamp>)")


def _split(text: str | None, allowed: Sequence[str], what: str) -> list[str | None]:
    """The comma-separated values of option ``what`` (``[None]`` if it was not given).

    Raises:
        TwmmInputError: no value, or one that is not in ``allowed``.
    """
    if text is None:
        return [None]
    items = [s.strip() for s in text.split(",") if s.strip()]
    if not items:
        raise TwmmInputError(f"{what}: give at least one of {', '.join(allowed)}")
    for s in items:
        if s not in allowed:
            raise TwmmInputError(f"{what}: {s!r} is not one of {', '.join(allowed)}")
    return items


def _fmt(v) -> str:
    """A table cell: floats with 4 significant digits."""
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _write_comparison(out: Path, name: str, rows: list[dict], runs: dict[str, dict]) -> None:
    """Write comparison.md, comparison.csv and overlay.png into a new folder ``out``.

    The files go into a staging folder beside ``out`` that is renamed to ``out`` once all are
    written, so a failure leaves no half-written folder.

    Args:
        out: the output folder (must not exist).
        name: the scenario's name.
        rows: one dict per run: its label ("run"), metrics and mean step time [us].
        runs: the logged columns of every run, by label.
    """
    from ..plots import plot_overlay

    keys = ["run", *[k for k, *_ in SUMMARY_KEYS], "fallen", "step_us"]
    md = io.StringIO()
    md.write(f"# {name}: comparison\n\n| " + " | ".join(keys) + " |\n|"
             + "---|" * len(keys) + "\n")  # fmt: skip
    for r in rows:
        md.write("| " + " | ".join(_fmt(r[k]) for k in keys) + " |\n")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = make_staging_dir(out)
    try:
        (tmp / "comparison.md").write_text(md.getvalue())
        with open(tmp / "comparison.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)
        plot_overlay(runs, tmp / "overlay.png", title=f"{name}: comparison")
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def run(args: argparse.Namespace) -> int:
    """Run every combination, print a summary line each, write the comparison; return 0.

    Raises:
        TwmmInputError: a bad scenario or option, an existing ``--out``; nothing is written
            then.
    """
    sc = load_scenario(args.scenario)
    ctrls = _split(args.controller, BALANCERS, "--controller")
    cogs = _split(args.cog, COG_SOLVERS, "--cog")
    out = Path(args.out) if args.out else default_out(f"compare-{sc.name}")
    check_out(out)
    rows, runs = [], {}
    for c in ctrls:
        for g in cogs:
            label = run_label(sc, c, g)
            bar = ProgressBar(label)
            res = run_scenario(sc, progress=bar, **controller_overrides(c, g, args.backend))
            bar.done()
            runs[label] = res.log.columns
            rows.append({"run": label, **res.metrics,
                         "step_us": 1e6 * res.log.mean_step_time})  # fmt: skip
            print(summary_line(label, res.metrics))
    _write_comparison(out, sc.name, rows, runs)
    print(f"comparison -> {out}")
    return 0
