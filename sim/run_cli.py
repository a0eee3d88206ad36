"""``twmm run`` and ``twmm compare``: scenarios from the command line, with outputs on disk.

``twmm run SCENARIO`` writes ``trajectory.csv``, ``run.json`` and ``figure.png`` into ``--out``
(default ``runs/<name>-<timestamp>``), atomically; ``--html FILE`` adds a meshcat recording,
``--meshcat`` streams the run live. ``twmm compare SCENARIO --controller a,b --cog wpi,qp`` runs
every combination and writes ``comparison.md``, ``comparison.csv`` and ``overlay.png``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import os
import shutil
import sys
import time
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

from .experiments import controller_options, run_scenario
from .logio import make_staging_dir, write_run
from .scenario import load_scenario

BALANCERS = ("backstepping", "pd", "lqr")
COG_SOLVERS = ("wpi", "qp")
SUMMARY_KEYS = (
    ("pitch_err_max_deg", "pitch max", "deg", 3),
    ("pitch_err_rms_deg", "pitch RMS", "deg", 3),
    ("cog_x_err_max_mm", "CoG x max", "mm", 2),
    ("cog_x_err_rms_mm", "CoG x RMS", "mm", 2),
    ("cog_z_err_max_mm", "CoG z max", "mm", 2),
    ("tau_w_peak", "peak tau_w", "N m", 3),
    ("base_travel_m", "travel", "m", 2),
)


class ProgressBar:
    """A one-line progress bar on stderr, drawn only when stderr is a terminal."""

    def __init__(self, label: str, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.label = label
        self.t0 = time.perf_counter()

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        n = int(30 * min(1.0, fraction))
        el = time.perf_counter() - self.t0
        self.stream.write(f"\r{self.label} [{'#' * n}{'.' * (30 - n)}] {100 * fraction:5.1f}% "
                          f"{el:5.1f} s")  # fmt: skip
        self.stream.flush()

    def done(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def _overrides(controller: str | None, cog: str | None, backend: str | None) -> dict:
    """Controller options from --controller / --cog / --backend (None = the scenario's)."""
    out = {}
    if controller is not None:
        if controller not in BALANCERS:
            raise TwmmInputError(
                f"--controller: {controller!r} is not one of {', '.join(BALANCERS)}"
            )
        out["balancer"] = controller
    if cog is not None:
        if cog not in COG_SOLVERS:
            raise TwmmInputError(f"--cog: {cog!r} is not one of {', '.join(COG_SOLVERS)}")
        out["cog_solver"] = "wpi" if cog == "wpi" else f"qp-fast:{backend or 'daqp'}"
    elif backend is not None:
        out["cog_solver"] = f"qp-fast:{backend}"
    return out


def _default_out(name: str) -> Path:
    return Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"


def _check_out(out: Path) -> None:
    if out.exists():
        raise TwmmInputError(f"--out: {out} exists already; give a new folder")


def summary_line(name: str, m: dict) -> str:
    """One line of metrics for stdout."""
    parts = []
    for key, label, unit, digits in SUMMARY_KEYS:
        v = m[key]
        if v == v:  # not NaN
            parts.append(f"{label} {v:.{digits}f} {unit}")
    return f"{name}: {'FALLEN' if m['fallen'] else 'balanced'}; " + ", ".join(parts)


# ---------------------------------------------------------------------------------- run
def add_run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="exp1 | exp2 | exp3 | a scenario TOML file")
    p.add_argument("--out", help="output folder (default runs/<name>-<timestamp>)")
    p.add_argument("--controller", help=f"balance controller: {', '.join(BALANCERS)}")
    p.add_argument("--cog", help="CoG solver: wpi | qp (fast DAQP unless --backend)")
    p.add_argument("--backend", help="QP backend of the fast path: osqp | daqp | proxqp")
    p.add_argument("--html", help="also record the run as a meshcat animation (HTML file)")
    p.add_argument("--meshcat", action="store_true", help="stream the run to a meshcat server")
    p.add_argument("--no-plot", action="store_true", help="do not write figure.png")


def run_run(args: argparse.Namespace) -> int:
    from .plots import plot_run

    sc = load_scenario(args.scenario)
    overrides = _overrides(args.controller, args.cog, args.backend)
    out = Path(args.out) if args.out else _default_out(sc.name)
    _check_out(out)
    html = Path(args.html) if args.html else None
    if html is not None and not html.parent.exists():
        raise TwmmInputError(f"--html: folder {html.parent} does not exist")
    on_tick = None
    if args.meshcat:
        from twmm_wbc import load_robot

        from .viewer import LiveViewer

        live = LiveViewer(load_robot())
        print(f"meshcat: {live.url}", file=sys.stderr)
        on_tick = live.update
    bar = ProgressBar(sc.name)
    try:
        res = run_scenario(sc, progress=bar, on_tick=on_tick, **overrides)
    finally:
        bar.done()
        if args.meshcat and not sys.stdin.isatty():
            live.close()
    options = dict(controller_options(sc), **overrides)
    info = {
        "scenario": sc.source | {"name": sc.name},
        "controller": dataclasses.asdict(res.controller.config) if res.controller else options,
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
        from .viewer import record_html

        tmp_html = html.with_name(f".{html.name}.tmp")
        record_html(res.plant_robot, res.log.columns, tmp_html)
        os.replace(tmp_html, html)
    print(summary_line(sc.name, res.metrics) + f" -> {out}")
    if args.meshcat and sys.stdin.isatty():
        input(f"meshcat: the last frame is at {live.url}; press Enter to close the viewer ")
        live.close()
    return 0


# ---------------------------------------------------------------------------------- compare
def add_compare_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="exp1 | exp2 | exp3 | a scenario TOML file")
    p.add_argument("--controller", default=None, help="comma-separated balancers")
    p.add_argument("--cog", default=None, help="comma-separated CoG solvers: wpi,qp")
    p.add_argument("--backend", default=None, help="QP backend of the fast path (default daqp)")
    p.add_argument("--out", help="output folder (default runs/compare-<name>-<timestamp>)")


def _split(text: str | None, allowed, what: str) -> list:
    if text is None:
        return [None]
    items = [s.strip() for s in text.split(",") if s.strip()]
    if not items:
        raise TwmmInputError(f"{what}: give at least one of {', '.join(allowed)}")
    for s in items:
        if s not in allowed:
            raise TwmmInputError(f"{what}: {s!r} is not one of {', '.join(allowed)}")
    return items


def run_compare(args: argparse.Namespace) -> int:
    from .plots import plot_overlay

    sc = load_scenario(args.scenario)
    ctrls = _split(args.controller, BALANCERS, "--controller")
    cogs = _split(args.cog, COG_SOLVERS, "--cog")
    out = Path(args.out) if args.out else Path("runs") / (
        f"compare-{sc.name}-{time.strftime('%Y%m%d-%H%M%S')}")  # fmt: skip
    _check_out(out)
    rows, runs = [], {}
    for c in ctrls:
        for g in cogs:
            label = "/".join(x for x in (c or sc.controller["balancer"],
                                         g or sc.controller["cog"]) if x)  # fmt: skip
            bar = ProgressBar(label)
            res = run_scenario(sc, progress=bar, **_overrides(c, g, args.backend))
            bar.done()
            runs[label] = res.log.columns
            rows.append({"run": label, **res.metrics,
                         "step_us": 1e6 * res.log.mean_step_time})  # fmt: skip
            print(summary_line(label, res.metrics))
    keys = ["run", *[k for k, *_ in SUMMARY_KEYS], "fallen", "step_us"]
    md = io.StringIO()
    md.write(f"# {sc.name}: comparison\n\n| " + " | ".join(keys) + " |\n|"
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
        plot_overlay(runs, tmp / "overlay.png", title=f"{sc.name}: comparison")
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    print(f"comparison -> {out}")
    return 0


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
