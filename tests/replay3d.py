"""A recorded closed-loop 3D run: the 3D controller and Plant3D, every tick's torques,
state, ground forces and controller log, for the equivalence test of the optimised tick.

``record(robot, ee)`` runs ``TICKS`` ticks (driving at 0.5 m/s, turning at 0.33 rad/s; with
``ee`` an end-effector target 3 cm ahead of the start, vehicle frame) and returns arrays;
``python tests/replay3d.py`` rewrites ``tests/data/replay3d.npz`` (only from a reviewed
reference revision: the file is what the optimised code is compared with).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

#: the recorded runs: (robot, with the end-effector task)
RUNS = (("z1", True), ("z1", False), ("panda", True), ("paper", False))
TICKS = 300
#: the controller log's entries compared
LOG_KEYS = ("q0_cmd", "ddqw_ref", "gamma", "beta", "eta", "w_ref", "psi_ref", "dw_ref",
            "x_cog", "y_cog", "z_cog", "y_cog_cmd", "margin", "w_max", "ee_err")  # fmt: skip
DATA = Path(__file__).parent / "data" / "replay3d.npz"


def record(robot: str, ee: bool) -> dict[str, np.ndarray]:
    """The run's arrays: tau (ticks x (2 + n_arm)), c, nu (state after each step),
    contact (N_r, N_l, Fx_r, Fy_r, Fx_l, Fy_l), log (LOG_KEYS)."""
    from twmm_wbc.control.controller import Command
    from twmm_wbc.sim.bench.cases_controller3d import V, W, _controller, _reset, _setup
    from twmm_wbc.sim.plant.exact import Plant3D

    r, _, state0 = _setup(robot)
    plant = Plant3D(r)
    ctrl, target = _controller(robot, ee)
    plant.reset(state0)
    _reset(ctrl, target, state0)
    cmd = Command(v=V, w=W)
    taus, cs, nus, contacts, logs = [], [], [], [], []
    for _ in range(TICKS):
        tau = ctrl.step(plant.state, cmd)
        info = plant.step(tau)
        k = info.contact
        taus.append([tau.tau_r, tau.tau_l, *tau.tau_arm])
        cs.append(plant.c)
        nus.append(plant.nu)
        contacts.append([k.N_r, k.N_l, *k.F_r, *k.F_l])
        log = ctrl.log()
        logs.append([log.get(key, np.nan) for key in LOG_KEYS])
    return {"tau": np.array(taus), "c": np.array(cs), "nu": np.array(nus),
            "contact": np.array(contacts), "log": np.array(logs)}  # fmt: skip


def key(robot: str, ee: bool) -> str:
    """The run's prefix in the data file."""
    return f"{robot}{'_ee' if ee else ''}"


def main() -> None:
    out = {}
    for robot, ee in RUNS:
        for name, arr in record(robot, ee).items():
            out[f"{key(robot, ee)}/{name}"] = arr
    np.savez_compressed(DATA, **out)
    print(f"wrote {DATA}", file=sys.stderr)


if __name__ == "__main__":
    main()
