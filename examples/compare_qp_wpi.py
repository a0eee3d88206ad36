"""Experiment 1 through the weighted pseudo-inverse and through the QP, with every backend.

Two cases: the shipped joint limits, and a tightened limit that the pseudo-inverse violates
(q1 <= -15 deg; q1 travels from -30 to about -7 deg in exp1). Prints a table (CoG error,
largest limit violation, pitch error, mean controller step) and saves an overlay plot.

    python examples/compare_qp_wpi.py [--out compare_qp_wpi.png] [--quick]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from twmm_wbc import load_robot
from twmm_wbc.qp import cog_solver_variants
from twmm_wbc.sim.experiments import exp1

TIGHT_UPPER = (math.radians(-15.0), math.radians(150.0), math.radians(150.0))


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="compare_qp_wpi.png", help="overlay plot (PNG)")
    ap.add_argument("--quick", action="store_true", help="only the WPI and one QP")
    args = ap.parse_args()
    robot = load_robot()
    cases = [("shipped limits", None), ("q1 <= -15 deg", TIGHT_UPPER)]
    head = (
        f"{'limits':16s} {'solver':16s} {'CoG x max':>9s} {'CoG x RMS':>9s} {'limit viol':>10s}"
        f" {'pitch max':>9s} {'step':>8s}"
    )
    print(head)
    print(f"{'':16s} {'':16s} {'[mm]':>9s} {'[mm]':>9s} {'[mrad]':>10s} {'[deg]':>9s} {'[us]':>8s}")
    runs = {}
    for label, upper in cases:
        for solver, options in solvers(args.quick).items():
            res = exp1(joint_upper=upper, **options)
            up = robot.upper if upper is None else np.asarray(upper)
            m = res.metrics
            viol = violation(res.log, robot.lower, up)
            runs[(label, solver)] = res
            print(
                f"{label:16s} {solver:16s} {m['cog_x_err_max_mm']:9.3f} "
                f"{m['cog_x_err_rms_mm']:9.3f} {1e3 * viol:10.3f} "
                f"{m['pitch_err_max_deg']:9.3f} {1e6 * res.log.mean_step_time:8.1f}"
            )
    plot(runs, args.out)
    print(f"plot: {args.out}")


def plot(runs, path: str) -> None:
    """CoG x and q1 against time for every run, one column per limit case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = sorted({k[0] for k in runs}, key=lambda s: s != "shipped limits")
    fig, axes = plt.subplots(2, len(labels), figsize=(6 * len(labels), 6), sharex=True)
    for col, label in enumerate(labels):
        ax_x, ax_q = axes[0, col], axes[1, col]
        for (lab, solver), res in runs.items():
            if lab != label:
                continue
            t = res.log["t"]
            style = "-" if solver == "wpi" else "--"
            ax_x.plot(t, 1e3 * res.log["x_cog"], style, label=solver)
            ax_q.plot(t, np.degrees(res.log["q1"]), style, label=solver)
        first = next(r for (lab, _), r in runs.items() if lab == label)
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
    main()
