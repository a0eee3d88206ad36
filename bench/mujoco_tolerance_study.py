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

import dataclasses
import time

from twmm_wbc.robot.loading import load_robot
from twmm_wbc.sim.plant.mujoco_model import MujocoOptions
from twmm_wbc.sim.plant.mujoco_plant import MujocoPlant
from twmm_wbc.sim.run.engine_compare import record_exact, replay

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


def measure(run, options: MujocoOptions) -> list[float]:
    """The largest differences of the replay on MuJoCo with ``options`` and its step time
    [us]."""
    plant = MujocoPlant(run.robot, mu=5.0, options=options)
    start = time.perf_counter()
    agreement = replay(plant, run)
    per_step = 1e6 * (time.perf_counter() - start) / len(run.torques)
    return [*dataclasses.astuple(agreement), per_step]


def main() -> None:
    """Print the table."""
    runs = {name: record_exact(load_robot(name))
            for name in ("paper", "z1")}  # fmt: skip
    print("| setting (change from the defaults) | robot | angles [rad] | position [m] | "
          "rates [rad/s, m/s] | N [N] | step [us] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for change in SETTINGS:
        label = ", ".join(f"{k} = {v}" for k, v in change.items()) or "defaults"
        for name, run in runs.items():
            vals = measure(run, MujocoOptions(**change))
            print(f"| {label} | {name} | " + " | ".join(f"{v:.2g}" for v in vals[:4])
                  + f" | {vals[4]:.0f} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
