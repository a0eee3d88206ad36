"""The slip figure of docs/mujoco.md: the controller asked for 1 m/s on ice, on MuJoCo.

The paper's robot and the Z1 balance on a floor of mu = 0.025 (and, for reference, mu = 1);
at 0.5 s the 3D controller is asked for v = 1 m/s (a step). Its speed reference accelerates
at up to 0.3 m/s^2, which a floor of mu ~0.03 carries: on mu = 0.05 the step no longer
slips. The figure shows per robot the base speed v and the wheels' rim speed R dtheta (mean
of the two), the contact points' slip speed, and the pitch. Writes
docs/figures/mujoco-slip.png (or the path given) and prints the figures the docs quote.

    python bench/mujoco_slip_figure.py [PATH]
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from twmm_wbc.robot.loading import load_robot
from twmm_wbc.sim.plant.mujoco_plant import MujocoPlant
from twmm_wbc.sim.run.engine_compare import speed_step

DURATION, STEP_AT, V_CMD = 7.0, 0.5, 1.0
#: the ice's friction coefficient (below the 0.3 m/s^2 reference's ~0.03)
MU_ICE = 0.025


def drive(name: str, mu: float) -> dict:
    """One run on MuJoCo: :func:`~twmm_wbc.sim.run.engine_compare.speed_step`'s columns, q0 in
    degrees."""
    robot = load_robot(name)
    cols = speed_step(MujocoPlant(robot, mu=mu), V_CMD, STEP_AT, DURATION)
    cols["q0"] = np.degrees(cols["q0"])
    return cols


def main(path: Path) -> None:
    """Run, print the figures, write the figure to ``path``."""
    robots = ("paper", "z1")
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for j, name in enumerate(robots):
        for mu, style in ((MU_ICE, "-"), (1.0, ":")):
            r = drive(name, mu)
            sliding = r["t"][r["slip"] > 0.01]
            span = (sliding.min(), sliding.max()) if sliding.size else (math.nan, math.nan)
            print(f"{name} mu={mu}: fallen={r['fallen']}, max slip {r['slip'].max():.3f} m/s, "
                  f"max rim - v {np.max(r['rim'] - r['v']):.3f} m/s, slipping (> 0.01 m/s) "
                  f"{span[0]:.2f}-{span[1]:.2f} s, max |q0| {np.max(np.abs(r['q0'])):.1f} deg, "
                  f"final v {r['v'][-1]:.2f} m/s")  # fmt: skip
            ax = axes[:, j]
            ax[0].plot(r["t"], r["v"], style, color="C0", label=f"base v, mu = {mu:g}")
            ax[0].plot(r["t"], r["rim"], style, color="C1", label=f"rim R dtheta, mu = {mu:g}")
            ax[1].plot(r["t"], r["slip"], style, color="C3", label=f"mu = {mu:g}")
            ax[2].plot(r["t"], r["q0"], style, color="C2", label=f"mu = {mu:g}")
        axes[0, j].set_title(f"{name}: v command 0 -> {V_CMD:g} m/s at {STEP_AT:g} s (MuJoCo)")
        axes[0, j].set_ylabel("speed [m/s]")
        axes[1, j].set_ylabel("contact point slip [m/s]")
        axes[2, j].set_ylabel("pitch q0 [deg]")
        axes[2, j].set_xlabel("t [s]")
        for ax in axes[:, j]:
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/figures/mujoco-slip.png"))
