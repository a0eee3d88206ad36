"""The traction study of docs/mujoco.md: the controller reading the encoders' speed on ice.

Prints the table of :mod:`twmm_wbc.sim.run.traction_study` (the runs, the cases and the figures
are described there): per robot, case, floor (mu), speed source and traction cap ("off";
"floor": ``traction_mu`` = the floor's mu; "2x", "4x", ...: that many times it), whether the
run stays up, how far the wheels slid [m], the largest |pitch|, the speed error's RMS after
1 s, the path length, the final distance from the start, the ticks the speed estimator
flagged slip and the ticks the cap limited.

    python bench/mujoco_traction.py [--robots paper,z1] [--mus 1,0.05,0.04,0.03]
        [--sources truth,encoders,encoders+imu] [--cases drive,push] [--traction off,floor,2x]
        [--accel-noise 0.05] [--accel-bias 0.02]
"""

from __future__ import annotations

import argparse

from twmm_wbc.sim.run.traction_study import CASES, run

KEYS = ("robot", "mu", "source", "case", "traction_mu", "up", "t_end", "slid_m", "q0_max_deg",
        "v_err_rms", "path_m", "from_start_m", "slip_ticks", "limited_ticks")  # fmt: skip


def _cap(cap: str, mu: float) -> float | None:
    """The traction_mu of a ``--traction`` value on the floor ``mu``."""
    if cap == "off":
        return None
    return mu * (1.0 if cap == "floor" else float(cap.rstrip("x")))


def main() -> None:
    """Run the study and print its table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="paper,z1")
    ap.add_argument("--mus", default="1,0.05,0.04,0.03")
    ap.add_argument("--sources", default="truth,encoders,encoders+imu")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--traction", default="off", help="off,floor,2x: without / with the cap")
    ap.add_argument("--accel-noise", type=float, default=0.0, help="[m/s^2], encoders+imu")
    ap.add_argument("--accel-bias", type=float, default=0.0, help="[m/s^2], encoders+imu")
    a = ap.parse_args()
    print("| " + " | ".join(KEYS) + " |")
    print("|" + "---|" * len(KEYS))
    for robot in a.robots.split(","):
        for case in a.cases.split(","):
            for mu in (float(m) for m in a.mus.split(",")):
                if case == "push" and mu not in (1.0, 0.05):
                    continue
                for source in a.sources.split(","):
                    accel = {}
                    if source == "encoders+imu":
                        accel = {k: v for k, v in (("accel_noise", a.accel_noise),
                                                   ("accel_bias", a.accel_bias)) if v}  # fmt: skip
                    for cap in a.traction.split(","):
                        f = run(robot, mu, case, source, _cap(cap, mu), accel)
                        print("| " + " | ".join(f"{f[k]:.4g}" if isinstance(f[k], float)
                                                else str(f[k]) for k in KEYS) + " |",
                              flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
