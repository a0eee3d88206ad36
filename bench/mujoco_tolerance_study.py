"""The tolerance study of docs/mujoco.md: MuJoCo's settings against the exact plant.

The exact plant (Plant3D, rolling without slip) runs the 3D controller for 0.5 s on the paper's
robot and the Z1 (driving 0.3 m/s and turning 0.2 rad/s from a pitch 1 deg off equilibrium);
its torques are replayed open loop on MujocoPlant (mu = 5: no slip) with each setting, and the
largest differences over the run are printed as a Markdown table: the chart's angles (psi, q0,
wheels, arm) [rad], the axle's position [m], the rates [rad/s, m/s], the normal forces [N]
(from the 5th step, after the soft contact settles), and MuJoCo's step time [us].

    python bench/mujoco_tolerance_study.py
"""

from __future__ import annotations

import math
import time

import numpy as np

from twmm_wbc.mount import mount_arm
from twmm_wbc.params import TABLE4_POSTURE_DEG
from twmm_wbc.sim.mujoco_model import MujocoOptions
from twmm_wbc.sim.mujoco_plant import MujocoPlant
from twmm_wbc.sim.plant3d import Plant3D
from twmm_wbc.spatial_controller import SpatialCommand, SpatialWholeBodyController
from twmm_wbc.spatial_model import load_spatial_robot
from twmm_wbc.spatial_state import SpatialState

#: The settings compared, each a change from MujocoOptions' defaults.
SETTINGS = (
    {},
    {"timestep": 1e-3},
    {"timestep": 2.5e-4},
    {"timestep": 1.25e-4},
    {"integrator": "RK4"},
    {"integrator": "Euler"},
    {"iterations": 10, "tolerance": 1e-6},
    {"impratio": 1.0},
    {"noslip_iterations": 10},
    {"solref": (0.005, 1.0)},
    {"solref": (0.001, 1.0), "timestep": 2.5e-4},
    {"solimp": (0.9, 0.95, 0.001, 0.5, 2.0)},
    {"wheel_shape": "cylinder"},
)
SETTLE = 5


def exact_run(name: str, steps: int = 500):
    """The exact plant's closed-loop run: robot, start, torques, states, normal forces."""
    robot = load_spatial_robot() if name == "paper" else mount_arm(name)
    if name == "paper":
        q = np.radians(TABLE4_POSTURE_DEG)
    else:
        q = 0.5 * (np.maximum(robot.lower, -np.pi) + np.minimum(robot.upper, np.pi))
    q0 = robot.static_equilibrium_pitch(q) + math.radians(1.0)
    s0 = SpatialState(q0=q0, q=q, dq=np.zeros(robot.n_arm), v=0.3, dpsi=0.2)
    plant = Plant3D(robot, mu=None)
    plant.reset(s0)
    ctrl = SpatialWholeBodyController(robot)
    ctrl.reset(s0)
    torques, states, forces = [], [], []
    for _ in range(steps):
        tau = ctrl.step(plant.state, SpatialCommand(v=0.3, w=0.2))
        torques.append((tau.tau_r, tau.tau_l, np.array(tau.tau_arm)))
        info = plant.step(*torques[-1])
        states.append(plant.state)
        forces.append((info.contact.N_r, info.contact.N_l))
    return robot, s0, torques, states, np.array(forces)


def replay(run, options: MujocoOptions) -> list[float]:
    """The largest differences of the replay on MuJoCo and its step time [us]."""
    robot, s0, torques, states, forces = run
    plant = MujocoPlant(robot, mu=5.0, options=options)
    plant.reset(s0)
    worst = np.zeros(4)
    start = time.perf_counter()
    for k, tau in enumerate(torques):
        info = plant.step(*tau)
        got, want = plant.state, states[k]
        n = np.abs(np.array([info.contact.N_r, info.contact.N_l]) - forces[k])
        worst = np.maximum(worst, [np.max(np.abs(got.chart()[2:] - want.chart()[2:])),
                                   math.hypot(got.x - want.x, got.y - want.y),
                                   np.max(np.abs(got.rates() - want.rates())),
                                   np.max(n) if k >= SETTLE else 0.0])  # fmt: skip
    return [*worst, 1e6 * (time.perf_counter() - start) / len(torques)]


def main() -> None:
    """Print the table."""
    runs = {name: exact_run(name) for name in ("paper", "z1")}
    print("| setting (change from the defaults) | robot | angles [rad] | position [m] | "
          "rates [rad/s, m/s] | N [N] | step [us] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for change in SETTINGS:
        label = ", ".join(f"{k} = {v}" for k, v in change.items()) or "defaults"
        for name, run in runs.items():
            vals = replay(run, MujocoOptions(**change))
            print(f"| {label} | {name} | " + " | ".join(f"{v:.2g}" for v in vals[:4])
                  + f" | {vals[4]:.0f} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
