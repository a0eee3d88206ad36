"""Experiment 2 of the paper: track a 6 deg sine on the passive pitch with the arm held.

Runs the backstepping balancer (paper's VDIP coupling), the same with the exact model coupling,
the linear PD and the LQR baselines on the exact plant, and prints their metrics side by side.

    python examples/exp2_pitch_tracking.py [--sensor-60hz]
"""

from __future__ import annotations

import argparse

from twmm_wbc.sim.run.experiments import exp2, pitch_sensor

CASES = [
    ("backstepping (VDIP)", {"balancer": "backstepping"}),
    ("backstepping (model coupling)", {"balancer": "backstepping", "coupling": "model"}),
    ("linear PD", {"balancer": "pd"}),
    ("LQR", {"balancer": "lqr"}),
]  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sensor-60hz", action="store_true", help="60 Hz pitch, 0.02 deg noise")
    args = ap.parse_args()
    head = f"{'controller':32s} {'max err':>9s} {'RMS err':>9s} {'peak tau_w':>10s} {'travel':>8s}"
    print(head)
    print(f"{'':32s} {'[deg]':>9s} {'[deg]':>9s} {'[N m]':>10s} {'[m]':>8s}")
    for name, opts in CASES:
        sensor = pitch_sensor(60.0, 0.02, seed=1) if args.sensor_60hz else None
        res = exp2(sensor=sensor, **opts)
        m = res.metrics
        fell = "  FALLEN" if m["fallen"] else ""
        print(
            f"{name:32s} {m['pitch_err_max_deg']:9.3f} {m['pitch_err_rms_deg']:9.3f} "
            f"{m['tau_w_peak']:10.3f} {m['base_travel_m']:8.2f}{fell}"
        )


if __name__ == "__main__":
    main()
