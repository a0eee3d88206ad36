"""Experiment 3 of the paper: the controller believes l0 = 0.09 m (the robot has 0.14 m).

A 35 mm CoG half-sine with the pitch held at 0; metrics against the true plant. The CoG z error
is the model error itself: the controller holds its own estimate of the arm CoG height, which
is off by the 50 mm it misplaces joint 1.

    python examples/exp3_model_error.py
"""

from __future__ import annotations

from exp1_cog_tracking import CASES, report

from sim.experiments import exp3

if __name__ == "__main__":
    report(exp3, CASES)
