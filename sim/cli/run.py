"""``twmm run SCENARIO``: one scenario, with its outputs on disk.

Writes ``trajectory.csv``, ``run.json`` and ``figure.png`` into ``--out`` (default
``runs/<name>-<timestamp>``), atomically; ``--html FILE`` adds a meshcat recording,
``--meshcat`` streams the run live.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

from ..experiments import run_scenario
from ..logio import write_run
from ..scenario import load_scenario
from .common import (
    OPTIONS,
    ProgressBar,
    add_controller_arguments,
    check_out,
    controller_overrides,
    default_out,
    run_options,
    summary_line,
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``twmm run`` to its parser."""
    p.add_argument("scenario", help="exp1 | exp2 | exp3 | a scenario TOML file")
    p.add_argument("--out", help="output folder (default runs/<name>-<timestamp>)")
    add_controller_arguments(p)
    p.add_argument("--html", help="also record the run as a meshcat animation (HTML file)")
    p.add_argument("--meshcat", action="store_true", help="stream the run to a meshcat server")
    p.add_argument("--no-plot", action="store_true", help="do not write figure.png")


def _record(config) -> dict:
    """The controller settings for run.json: every field, parts by their registered name."""
    out = {f.name: getattr(config, f.name) for f in dataclasses.fields(config)}
    out.update(config.part_names())
    return {k: dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v for k, v in out.items()}


def run(args: argparse.Namespace) -> int:
    """Run the scenario, write its outputs, print its summary line; return 0.

    Raises:
        TwmmInputError: a bad scenario or option, an existing ``--out``, a missing folder of
            ``--html``; nothing is written then.
    """
    from ..plots import plot_run

    sc = load_scenario(args.scenario)
    given = {name: getattr(args, name) for name in (*OPTIONS, "qp_fast")}
    overrides = controller_overrides(sc, given)
    out = Path(args.out) if args.out else default_out(sc.name)
    check_out(out)
    html = Path(args.html) if args.html else None
    if html is not None and not html.parent.exists():
        raise TwmmInputError(f"--html: folder {html.parent} does not exist")
    on_tick = None
    if args.meshcat:
        from twmm_wbc import load_robot

        from ..viewer import LiveViewer

        live = LiveViewer(load_robot())
        print(f"meshcat: {live.url}", file=sys.stderr)
        on_tick = live.update
    bar = ProgressBar(sc.name)
    try:
        # every row in memory: write_run writes the log's columns
        res = run_scenario(sc, progress=bar, on_tick=on_tick, keep_rows=None, **overrides)
    finally:
        bar.done()
        if args.meshcat and not sys.stdin.isatty():
            live.close()
    info = {
        "scenario": sc.source | {"name": sc.name},
        "controller": _record(res.controller.config)
        if res.controller
        else run_options(sc, overrides),
        "metrics": res.metrics,
        "fallen": res.log.fallen,
        "t_end": res.log.t_end,
        "saturated_steps": res.log.saturated_steps,
        "mean_controller_step_us": 1e6 * res.log.mean_step_time,
    }

    def extra(tmp: Path) -> None:
        if not args.no_plot:
            plot_run(res.log.columns, tmp / "figure.png", title=f"{sc.name}")

    write_run(out, res.log, info, extra)
    if html is not None:
        from ..viewer import record_html

        tmp_html = html.with_name(f".{html.name}.tmp")
        record_html(res.plant_robot, res.log.columns, tmp_html)
        os.replace(tmp_html, html)
    print(summary_line(sc.name, res.metrics) + f" -> {out}")
    if args.meshcat and sys.stdin.isatty():
        input(f"meshcat: the last frame is at {live.url}; press Enter to close the viewer ")
        live.close()
    return 0
