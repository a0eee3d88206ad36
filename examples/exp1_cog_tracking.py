"""Experiment 1 of the paper: move the arm CoG by a 48 mm half-sine while the pitch stays at 0.

Runs the pseudo-inverse CoG task and the QP (fast DAQP path), each with the paper's joint DOB
and with inverse dynamics + DOB, on the exact plant, and prints the metrics.

    python examples/exp1_cog_tracking.py
"""

from __future__ import annotations

from twmm_wbc.sim.run.experiments import exp1

CASES = [
    ("WPI, joint DOB", {"arm_task": "cog", "arm_torque": "dob"}),
    ("WPI, ID + DOB", {"arm_task": "cog", "arm_torque": "id"}),
    (
        "QP (daqp fast), joint DOB",
        {"arm_task": "cog-qp", "qp_backend": "daqp", "arm_torque": "dob"},
    ),
]


def report(run, cases) -> None:
    """Print one line of metrics per case."""
    print(f"{'case':28s} {'|q0| max':>9s} {'CoG x max':>10s} {'CoG x RMS':>10s} {'CoG z max':>10s}"
          f" {'peak tau_w':>10s}")  # fmt: skip
    print(f"{'':28s} {'[deg]':>9s} {'[mm]':>10s} {'[mm]':>10s} {'[mm]':>10s} {'[N m]':>10s}")
    for name, opts in cases:
        m = run(**opts).metrics
        print(
            f"{name:28s} {m['pitch_err_max_deg']:9.3f} {m['cog_x_err_max_mm']:10.3f} "
            f"{m['cog_x_err_rms_mm']:10.3f} {m['cog_z_err_max_mm']:10.3f} {m['tau_w_peak']:10.3f}"
            + ("  FALLEN" if m["fallen"] else "")
        )


if __name__ == "__main__":
    report(exp1, CASES)
