"""What the payload estimator buys: the paper's experiment 1 with a payload the controller is
not told about, and station keeping through a grasp and a release, each with the estimator
off (``estimator="none"``, the paper's controller) and on (``"auto"``, the default).

    python examples/payload_estimation.py [--out DIR]

Prints one line per run; with ``--out`` also saves the grasp-and-release run's figure (the
estimated payload in its panel (e)).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import load_scenario
from twmm_wbc.sim.view.plots import plot_run

HERE = Path(__file__).resolve().parent
GRASP = HERE / "scenarios" / "grasp-release.toml"


def exp1_row(payload: float, estimator: str | None) -> str:
    """exp1 with an unknown payload [kg]: CoG x RMS from 3 s, pitch max, learned mass."""
    sc = dataclasses.replace(load_scenario("exp1"), payload=payload)
    res = run_scenario(sc, estimator=estimator)
    log, t = res.log, res.log["t"]
    k = t >= 3.0
    rms = 1e3 * float(np.sqrt(np.mean((log["x_cog"][k] - log["x_cog_cmd"][k]) ** 2)))
    est = res.controller.estimator
    mass = f"{est.mass:8.3f}" if est is not None else "       -"
    return (f"exp1 + {payload:.2f} kg   {estimator or 'none':5s} {rms:9.2f} "
            f"{res.metrics['pitch_err_max_deg']:10.3f} {mass}   {res.log.status}")  # fmt: skip


def grasp_row(estimator: str | None, out: Path | None) -> str:
    """Station keeping through the grasp (4 s) and the release (10 s): the largest |x| and
    |dx| from 2 s after each event, and when the estimate came within 5 % of the truth."""
    sc = load_scenario(GRASP)
    res = run_scenario(sc, estimator=estimator)
    log, t = res.log, res.log["t"]
    cells = []
    for ev, end, truth in ((4.0, 10.0, 0.5), (10.0, 16.0, 0.0)):
        w = (t >= ev + 2.0) & (t < end)
        cells.append(f"{np.max(np.abs(log['x'][w])):6.3f} {np.max(np.abs(log['dx'][w])):7.4f}")
        if "payload_mass" in log.columns:
            seg = (t >= ev) & (t < end)
            off = np.nonzero(np.abs(log["payload_mass"][seg] - truth) > 0.05 * 0.5)[0]
            # from when on the estimate stays within 5 % of the 0.5 kg until the next event
            settle = t[seg][off[-1] + 1] - ev if len(off) and off[-1] + 1 < seg.sum() else 0.0
            cells.append(f"{settle:5.2f}" if not len(off) or off[-1] + 1 < seg.sum() else "never")
        else:
            cells.append("  -  ")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        plot_run(log.columns, out / f"grasp-release-{estimator or 'none'}.png",
                 title=f"grasp and release, estimator {estimator or 'none'}")  # fmt: skip
    return f"grasp/release   {estimator or 'none':5s} " + "   ".join(cells) + f"   {res.log.status}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="folder for the grasp-and-release figures")
    args = parser.parse_args()
    print(f"{'run':16s} {'est.':5s} {'CoG x RMS':>9s} {'pitch max':>10s} {'mass':>8s}")
    print(f"{'':16s} {'':5s} {'[mm]':>9s} {'[deg]':>10s} {'[kg]':>8s}")
    for payload in (0.5, 1.0):
        for estimator in (None, "auto"):
            print(exp1_row(payload, estimator))
    print()
    print(
        f"{'run':16s} {'est.':5s} grasp: |x| [m] |dx| [m/s] 5% [s]   "
        "release: |x| [m] |dx| [m/s] 5% [s]"
    )
    for estimator in (None, "auto"):
        print(grasp_row(estimator, args.out))


if __name__ == "__main__":
    main()
