"""The traction study of docs/mujoco.md: the controller on ice, reading the speed as a robot does.

The paper's robot and the Z1 on MuJoCo, the 3D controller reading the base speed from
``truth``, the wheel ``encoders``, or the encoders fused with an accelerometer and slip
detection (``encoders+imu``, :class:`~twmm_wbc.control.traction.SpeedEstimator`; optionally with the
accelerometer's noise and bias), with or without the traction cap
(:class:`~twmm_wbc.control.traction.TractionLimit`), in two cases:

- ``drive``: 0.3 m/s and 0.3 rad/s (both ramped up over 1 s), 6 s;
- ``push``: station keeping (v = 0), a 20 N push along the heading on the body at 1 s for
  0.1 s, 4 s.

:func:`run` gives per run whether it stays up, how far the wheels slid (the integral of the
contact points' slip speed [m]), the largest |pitch|, the speed error's RMS after 1 s, the path
length and the final distance from the start. ``bench/mujoco_traction.py`` prints the table,
``tests/test_traction_study.py`` asserts the acceptance of issue #23 on it.
"""

from __future__ import annotations

import math

import numpy as np

from ..plant.wrenches import ExternalWrench
from ..scenario.parse import Scenario, parse_scenario
from .control_policy import ControlPolicy3D
from .driver import PolicyDriver
from .plant3d_setup import build_plant, initial_state
from .runner import run as run_loop
from .sensors import SpeedSensor

__all__ = ["CASES", "FIGURES", "POSTURES", "run", "scenario"]

#: The arm postures [deg]: the paper's Table 4, the Z1's mid-range (exp1-z1's).
POSTURES = {"paper": [-30.0, 88.0, 55.0], "z1": [0.0, 85.0, -82.5, 0.0, 0.0, 0.0]}
#: The drive: speed [m/s], yaw rate [rad/s], their ramp-up [s]; the push: force [N], at [s],
#: for [s].
V, W, RAMP = 0.3, 0.3, 1.0
PUSH, PUSH_AT, PUSH_FOR = 20.0, 1.0, 0.1
#: The cases and their runs' lengths [s].
CASES = {"drive": 6.0, "push": 4.0}
#: The figures of :func:`run` that compare a run with the true-speed one on a dry floor (the
#: distance slid there is micrometres of the soft contact's creep, not a figure to compare).
FIGURES = ("q0_max_deg", "v_err_rms", "path_m", "from_start_m")


def _ramp(to: float) -> dict:
    return {"kind": "ramp", "start": 0.0, "stop": RAMP, "from": 0.0, "to": to}


def scenario(robot: str, mu: float, case: str, source: str | None = None,
             traction_mu: float | None = None, accel: dict | None = None,
             duration: float | None = None) -> Scenario:  # fmt: skip
    """The case's scenario on MuJoCo.

    Args:
        robot: "paper" or "z1". mu: the floor's friction [N/N]. case: one of :data:`CASES`.
        source: ``[sensors.v] source`` (None: not given, the engine's default).
        traction_mu: ``[controller] traction_mu`` (None: no traction cap).
        accel: ``[sensors.v] accel_noise`` / ``accel_bias`` [m/s^2] (with encoders+imu).
        duration: the run's length [s] (None: the case's, :data:`CASES`).
    """
    cmds = {"v": _ramp(V), "w": _ramp(W)} if case == "drive" else {"v": 0.0}
    data = {"name": f"traction-{case}", "robot": robot, "dt": 0.001,
            "duration": duration or CASES[case],
            "initial": {"q0_deg": "equilibrium", "q_deg": POSTURES[robot]},
            "controller": {"arm_task": "cog"},
            "commands": cmds | {"x_cog": "hold", "z_cog": "hold"},
            "plant": {"engine": "mujoco", "mu": mu}}  # fmt: skip
    if traction_mu is not None:
        data["controller"]["traction_mu"] = traction_mu
    if source is not None or accel:
        data["sensors"] = {"v": ({"source": source} if source else {}) | (accel or {})}
    return parse_scenario(data)


def run(robot: str, mu: float, case: str, source: str | None = None,
        traction_mu: float | None = None, accel: dict | None = None,
        duration: float | None = None) -> dict:  # fmt: skip
    """One run's figures (see the module's text); the arguments as :func:`scenario`'s.

    Returns:
        robot, mu, source (the one read), case, traction_mu, up, t_end [s], slid_m [m],
        q0_max_deg [deg], v_err_rms [m/s], path_m [m], from_start_m [m], slip_ticks (the
        ticks the estimator distrusted the encoders), limited_ticks (the ticks the traction
        cap limited a wheel).
    """
    sc = scenario(robot, mu, case, source, traction_mu, accel, duration)
    plant = build_plant(sc)
    if case == "push":
        plant.add_force(ExternalWrench("body", (PUSH, 0.0, 0.0), PUSH_AT, PUSH_FOR))
    speed = SpeedSensor.of_scenario(sc, plant.robot.R)
    policy = ControlPolicy3D(sc.control, plant.robot, sc.dt, sc.fall_limit, speed=speed)
    slid = [0.0]

    def measured(t, state):
        slid[0] += plant.rolling_residual() * sc.dt
        return policy(t, state)

    log = run_loop(plant, PolicyDriver(measured, sc.fall_limit), initial_state(sc), sc.duration)
    col = log.columns
    t, v = col["t"], col["v"]
    late = t > 1.0
    v_cmd = V * np.clip(t / RAMP, 0.0, 1.0) if case == "drive" else 0.0 * t
    path = float(np.sum(np.hypot(np.diff(col["x"]), np.diff(col["y"]))))
    rec = policy.traction_record()
    return {"robot": robot, "mu": mu, "source": rec["speed_source"], "case": case,
            "traction_mu": traction_mu, "up": log.status == "balanced", "t_end": float(t[-1]),
            "slid_m": slid[0], "q0_max_deg": math.degrees(float(np.max(np.abs(col["q0"])))),
            "v_err_rms": float(np.sqrt(np.mean((v - v_cmd)[late] ** 2))),
            "path_m": path, "from_start_m": math.hypot(col["x"][-1], col["y"][-1]),
            "slip_ticks": rec["slip_ticks"] or 0,
            "limited_ticks": rec["traction_limited_ticks"] or 0}  # fmt: skip
