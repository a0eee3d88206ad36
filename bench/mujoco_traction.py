"""The traction study of docs/mujoco.md: the controller reading the encoders' speed on ice.

The paper's robot and the Z1 on MuJoCo, the 3D controller reading the base speed from
``truth``, the wheel ``encoders``, or the encoders fused with an accelerometer and slip
detection (``encoders+imu``, :class:`~twmm_wbc.traction.SpeedEstimator`), in two cases:

- ``drive``: 0.3 m/s and 0.3 rad/s (both ramped up over 1 s), 6 s;
- ``push``: station keeping (v = 0), a 20 N push along the heading on the body at 1 s for
  0.1 s, 4 s.

Prints per run whether it stays up, how far the wheels slid (the integral of the contact
points' slip speed [m]), the largest |pitch|, the speed error's RMS after 1 s, the path length
and the final distance from the start.

    python bench/mujoco_traction.py [--robots paper,z1] [--mus 1,0.05,0.04,0.03]
        [--sources truth,encoders,encoders+imu] [--cases drive,push]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from twmm_wbc.sim.control_policy3d import ControlPolicy3D
from twmm_wbc.sim.runner3d import build_plant, initial_state, run_policy
from twmm_wbc.sim.scenario3d import parse_scenario3d
from twmm_wbc.sim.sensors import SpeedSensor
from twmm_wbc.sim.wrenches import ExternalWrench

#: The arm postures [deg]: the paper's Table 4, the Z1's mid-range (exp1-z1's).
POSTURES = {"paper": [-30.0, 88.0, 55.0], "z1": [0.0, 85.0, -82.5, 0.0, 0.0, 0.0]}
#: The drive: speed [m/s], yaw rate [rad/s], their ramp-up [s]; the push: force [N], at [s],
#: for [s]; the runs' lengths [s].
V, W, RAMP = 0.3, 0.3, 1.0
PUSH, PUSH_AT, PUSH_FOR = 20.0, 1.0, 0.1
DURATION = {"drive": 6.0, "push": 4.0}


def _ramp(to: float) -> dict:
    return {"kind": "ramp", "start": 0.0, "stop": RAMP, "from": 0.0, "to": to}


def scenario(robot: str, mu: float, case: str):
    """The case's scenario on MuJoCo (the controller reads the true speed; see :func:`run`)."""
    cmds = {"v": _ramp(V), "w": _ramp(W)} if case == "drive" else {"v": 0.0}
    return parse_scenario3d({
        "name": f"traction-{case}", "robot": robot, "duration": DURATION[case], "dt": 0.001,
        "initial": {"q0_deg": "equilibrium", "q_deg": POSTURES[robot]},
        "controller": {"arm_task": "cog"},
        "commands": cmds | {"x_cog": "hold", "z_cog": "hold"},
        "plant": {"engine": "mujoco", "mu": mu}})  # fmt: skip


def run(robot: str, mu: float, source: str, case: str) -> dict:
    """One run's figures (see the module's text)."""
    sc = scenario(robot, mu, case)
    plant = build_plant(sc)
    if case == "push":
        plant.add_force(ExternalWrench("body", (PUSH, 0.0, 0.0), PUSH_AT, PUSH_FOR))
    speed = SpeedSensor(plant.robot.R, sc.dt, source)
    policy = ControlPolicy3D(sc.control, plant.robot, sc.dt, sc.fall_limit, speed=speed)
    slid = [0.0]

    def measured(t, state):
        slid[0] += plant.rolling_residual() * sc.dt
        return policy(t, state)

    s0 = initial_state(sc)
    log = run_policy(plant, measured, s0, sc.duration, fall_limit=sc.fall_limit)
    col = log.columns
    t, v = col["t"], col["v"]
    late = t > 1.0
    v_cmd = V * np.clip(t / RAMP, 0.0, 1.0) if case == "drive" else 0.0 * t
    path = float(np.sum(np.hypot(np.diff(col["x"]), np.diff(col["y"]))))
    return {"robot": robot, "mu": mu, "source": source, "case": case, "up": not log.fallen,
            "t_end": float(t[-1]), "slid_m": slid[0],
            "q0_max_deg": math.degrees(float(np.max(np.abs(col["q0"])))),
            "v_err_rms": float(np.sqrt(np.mean((v - v_cmd)[late] ** 2))),
            "path_m": path, "from_start_m": math.hypot(col["x"][-1], col["y"][-1]),
            "slip_ticks": (0 if speed.estimator is None
                           else speed.estimator.slip_ticks)}  # fmt: skip


KEYS = ("robot", "mu", "source", "case", "up", "t_end", "slid_m", "q0_max_deg", "v_err_rms",
        "path_m", "from_start_m", "slip_ticks")  # fmt: skip


def main() -> None:
    """Run the study and print its table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="paper,z1")
    ap.add_argument("--mus", default="1,0.05,0.04,0.03")
    ap.add_argument("--sources", default="truth,encoders,encoders+imu")
    ap.add_argument("--cases", default="drive,push")
    a = ap.parse_args()
    print("| " + " | ".join(KEYS) + " |")
    print("|" + "---|" * len(KEYS))
    for robot in a.robots.split(","):
        for case in a.cases.split(","):
            for mu in (float(m) for m in a.mus.split(",")):
                if case == "push" and mu not in (1.0, 0.05):
                    continue
                for source in a.sources.split(","):
                    f = run(robot, mu, source, case)
                    print("| " + " | ".join(f"{f[k]:.4g}" if isinstance(f[k], float)
                                            else str(f[k]) for k in KEYS) + " |",
                          flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
