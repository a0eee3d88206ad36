"""Experiment 3 of the paper: the controller believes l0 = 0.09 m (the robot has 0.14 m).

A 35 mm CoG half-sine with the pitch held at 0; metrics against the true plant. The controller
misplaces arm joint 1 by 50 mm, so its CoG estimate is off; the z command "hold" keeps the CoG
where it started, and the z error says how far the real CoG moved.

    python examples/exp3_model_error.py
"""

from __future__ import annotations

from exp1_cog_tracking import CASES, report

from twmm_wbc.sim.run.experiments import exp3

if __name__ == "__main__":
    report(exp3, CASES)
