"""The terrain study of docs/mujoco.md: the Z1 up a ramp and over a bump at 0.3 m/s, MuJoCo.

The Z1 (arm mid-range, CoG held) is asked for 0.3 m/s (a 1 s ramp from rest) on MuJoCo, mu = 1,
for 8 s: up a ramp of each slope from x = 0.5 m, and, on the flat, over a box 0.2 m long of
each height whose leading edge is at x = 0.5 m. Prints per run whether it stays up, the
largest |pitch|, the pitch and the speed over the last 2 s (on the ramp), the peak wheel
torque and the least normal force.

    python bench/mujoco_terrain.py [--slopes 0,5,10,...] [--bumps 0.01,0.02,...]
        [--speed truth | encoders+imu] [--k-lean K]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import parse_scenario

#: The Z1's posture (exp1-z1's) [deg] and the drive: speed [m/s], ramp-up [s], run [s].
POSTURE, V, RAMP, DURATION = [0.0, 85.0, -82.5, 0.0, 0.0, 0.0], 0.3, 1.0, 8.0


def drive_over(slope_deg: float = 0.0, bump: float = 0.0, duration: float = DURATION,
               robot: str = "z1", q_deg=POSTURE, speed: str = "truth",
               k_lean: float | None = None):  # fmt: skip
    """The scenario: ``robot`` driven at :data:`V` up a ramp of ``slope_deg`` [deg] from
    x = 0.5 m, or over a bump ``bump`` [m] high (0.2 m long, leading edge at x = 0.5 m), the
    controller reading the speed from ``speed`` (``[sensors.v] source``; the table's: the
    truth, a MuJoCo run's default: "encoders+imu") and learning the lean the terrain needs
    at ``k_lean`` [1/s] (``[controller] k_lean``; None: the default, not at all)."""
    controller: dict = {"arm_task": "cog"}
    if k_lean is not None:
        controller["k_lean"] = k_lean
    plant: dict = {"engine": "mujoco", "mu": 1.0}
    if slope_deg:
        plant |= {"slope_deg": slope_deg, "slope_x": 0.5}
    if bump:
        plant["bumps"] = [{"height": bump, "x": 0.5, "length": 0.2}]
    return parse_scenario({
        "name": "terrain", "robot": robot, "duration": duration, "dt": 0.001,
        "initial": {"q0_deg": "equilibrium", "q_deg": q_deg},
        "controller": controller,
        "commands": {"v": {"kind": "ramp", "start": 0.0, "stop": RAMP, "from": 0.0, "to": V},
                     "x_cog": "hold", "z_cog": "hold"},
        "plant": plant, "sensors": {"v": {"source": speed}}})  # fmt: skip


def figures(slope_deg: float = 0.0, bump: float = 0.0, speed: str = "truth",
            k_lean: float | None = None) -> dict:  # fmt: skip
    """One run's figures (see the module's text; ``k_lean`` as :func:`drive_over`'s)."""
    res = run_scenario(drive_over(slope_deg, bump, speed=speed, k_lean=k_lean))
    col = res.log.columns
    t = col["t"]
    late = t > t[-1] - 2.0
    m = res.metrics
    return {"slope_deg": slope_deg, "bump_cm": 100 * bump, "up": not res.log.fallen,
            "t_end": float(t[-1]), "q0_max_deg": m["q0_max_abs_deg"],
            "q0_start_deg": math.degrees(col["q0"][0]),
            "q0_late_deg": math.degrees(float(np.mean(col["q0"][late]))),
            "v_late": float(np.mean(col["v"][late])), "tau_peak": m["tau_wheel_peak"],
            "N_min": min(m["N_r_min"], m["N_l_min"])}  # fmt: skip


def main() -> None:
    """Run the sweep and print its table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slopes", default="0,5,10,15,20")
    ap.add_argument("--bumps", default="0.01,0.02,0.03,0.04,0.05")
    ap.add_argument("--speed", default="truth", help="the speed read: truth | encoders+imu | ...")
    ap.add_argument(
        "--k-lean",
        type=float,
        default=None,
        help="[controller] k_lean [1/s]: the learnt lean (default: none)",
    )
    args = ap.parse_args()
    cases = [(float(s), 0.0) for s in args.slopes.split(",") if s]
    cases += [(0.0, float(b)) for b in args.bumps.split(",") if b]
    keys = ("slope_deg", "bump_cm", "up", "t_end", "q0_max_deg", "q0_start_deg", "q0_late_deg",
            "v_late", "tau_peak", "N_min")  # fmt: skip
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for slope, bump in cases:
        f = figures(slope, bump, args.speed, args.k_lean)
        print("| " + " | ".join(f"{f[k]:.3g}" if isinstance(f[k], float) else str(f[k])
                                for k in keys) + " |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
