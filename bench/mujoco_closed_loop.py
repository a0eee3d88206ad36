"""The closed-loop table of docs/mujoco.md: four shipped 3D scenarios on both engines.

Runs exp1-z1, exp2-z1, turn and reach-while-driving (sim/scenarios/) on the exact plant and on
MuJoCo (``[plant] engine``), the controller reading the true speed on both (:data:`SPEED`),
and prints one Markdown row per scenario and engine with the figures both report, then the
ratio MuJoCo / exact of each. Takes a few minutes.

    python bench/mujoco_closed_loop.py [SCENARIO ...]
"""

from __future__ import annotations

import dataclasses
import sys

from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import load_scenario

SCENARIOS = ("exp1-z1", "exp2-z1", "turn", "reach-while-driving")
#: The speed the controller reads on both engines: the true one (a MuJoCo run's default is the
#: encoders' fused with the accelerometer, docs/mujoco.md "Traction"; this table compares the
#: engines, not the speed sensors).
SPEED = {"source": "truth"}
#: (label, getter of the metrics) of each column
FIGURES = (
    ("max abs q0 [deg]", lambda m: m["q0_max_abs_deg"]),
    ("max abs(q0 - q0_cmd) [deg]", lambda m: m["control"]["pitch_err_max_deg"]),
    ("min N / static", lambda m: m["control"]["N_min_share_of_static"]),
    ("peak wheel torque [N m]", lambda m: m["tau_wheel_peak"]),
    ("path length [m]", lambda m: m["path_length_m"]),
    ("displacement [m]", lambda m: m["base_travel_m"]),
    ("w err RMS [rad/s]", lambda m: m["control"]["w_err_rms"]),
    ("v err RMS [m/s]", lambda m: m["control"]["v_err_rms"]),
    ("CoG RMS [mm]", lambda m: m["control"]["cog_err_rms_mm"]),
    (
        "EE RMS [mm]",
        lambda m: max((w["err_rms_mm"] for w in m["control"]["ee_windows"]), default=None),
    ),
)


def figures(name: str, engine: str) -> tuple[str, list]:
    """The run's status and its figures on ``engine``."""
    sc = load_scenario(name)
    sc = dataclasses.replace(sc, plant=sc.plant | {"engine": engine}, speed=sc.speed or SPEED)
    res = run_scenario(sc, keep_rows=1000)
    m = res.metrics
    return m["status"], [get(m) for _, get in FIGURES]


def _cell(v) -> str:
    return "n/a" if v is None else f"{v:.3g}"


def main(names: list[str]) -> None:
    """Print the table for ``names`` (default: :data:`SCENARIOS`)."""
    print("| scenario | engine | status | " + " | ".join(f for f, _ in FIGURES) + " |")
    print("|" + "---|" * (3 + len(FIGURES)))
    for name in names or SCENARIOS:
        rows = {e: figures(name, e) for e in ("exact", "mujoco")}
        for engine, (status, vals) in rows.items():
            print(f"| {name} | {engine} | {status} | " + " | ".join(map(_cell, vals)) + " |")
        ratio = [None if a is None or b is None or a == 0 else b / a
                 for a, b in zip(rows["exact"][1], rows["mujoco"][1], strict=True)]  # fmt: skip
        print(f"| {name} | mujoco / exact | | " + " | ".join(map(_cell, ratio)) + " |",
              flush=True)  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
