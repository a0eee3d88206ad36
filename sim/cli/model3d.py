"""``twmm model --robot NAME``: the 3D robot's table (base, arm joints, mass, CoG, pitch).

The names are those of :func:`twmm_wbc.sim.scenario.robots.robot_names` (``paper`` and the shipped
presets); the base parameters come from the preset (``twmm_wbc/robot/data/presets/<name>.toml``),
the rest from the assembled :class:`~twmm_wbc.robot.robot.Robot`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.mount import lean_recovery_torque
from twmm_wbc.robot.presets import load_preset

from ..scenario.robots import PAPER, load_robot3d
from .tables import STATIC_PITCH_LABEL, fixed, format_table

#: The wheel torque limit of a preset: this factor times the lean-recovery torque, rounded up
#: to the next N m (twmm_wbc.robot.mount's sizing rule).
SIZING_FACTOR = 1.5
SIZING_RULE = (
    "1.5 x the lean-recovery torque (per wheel, holding the robot leaning 30 deg with the arm "
    "at its zero posture), rounded up to the next N m"
)


def _base_rows(name: str, robot) -> list[tuple[str, float | list[float], str]]:
    """The base's parameter rows (values as numbers; the body box: its three sizes): the
    preset's fields, or the paper robot's values."""
    if name == PAPER:
        return [
            ("body mass", float(robot.body_mass), "kg"),
            ("wheel mass (each)", float(robot.wheel_mass / 2), "kg"),
            ("wheel radius R", float(robot.R), "m"),
            ("tread W", float(robot.W), "m"),
            ("arm joint 1 above the axle l0", float(robot.l0), "m"),
        ]
    b = load_preset(name).base
    return [
        ("body mass", float(b.body_mass), "kg"),
        ("body box (x, y, z)", [float(v) for v in b.body_size], "m"),
        ("body centre above the axle", float(b.body_com_height), "m"),
        ("wheel mass (each)", float(b.wheel_mass), "kg"),
        ("wheel radius R", float(b.wheel_radius), "m"),
        ("tread W", float(b.tread), "m"),
        ("wheel width", float(b.wheel_width), "m"),
        ("wheel rate limit", float(b.wheel_velocity), "rad/s"),
    ]


def _value_text(value: float | list[float]) -> str:
    """A base parameter's value for people: ``0.2``, or ``0.3 x 0.4 x 0.5`` for sizes."""
    if isinstance(value, list):
        return " x ".join(f"{v:g}" for v in value)
    return f"{value:g}"


def spatial_model_report(name: str, posture_deg: Sequence[float] | None = None) -> dict:
    """Everything ``twmm model --robot NAME`` prints, as a JSON-ready dict.

    Args:
        name: a 3D robot's name (``paper`` or a preset), or a preset file's path.
        posture_deg: arm angles [deg], one per arm joint (None: the zero posture).

    Returns:
        name, source, the base's parameter rows, the arm joints (name, limits [deg], effort
        [N m], rate limit [rad/s]), masses [kg], the posture, the whole robot's CoG in the
        vehicle frame [mm] at q0 = 0, the static-equilibrium pitch [deg, rad], the wheel
        torque limit per wheel [N m], the lean-recovery torque [N m] and the sizing rule.

    Raises:
        TwmmInputError: an unknown name, a posture of the wrong length, non-finite or
            outside the joint limits.
    """
    robot = load_robot3d(name, "--robot")
    n = robot.n_arm
    if posture_deg is None:  # zero, or the nearest limit (the Panda's joint 4 excludes 0)
        zero = np.clip(0.0, robot.lower, robot.upper)
        posture_deg = [float(np.degrees(v)) for v in zero]
        source = "zeros" if not zero.any() else "zeros, clipped into the joint limits"
    else:
        posture_deg, source = [float(v) for v in posture_deg], "--posture"
        if len(posture_deg) != n:
            raise TwmmInputError(
                f"--posture: the robot {name!r} has {n} arm joints "
                f"({', '.join(robot.arm_joint_names)}), got {len(posture_deg)} angle(s)"
            )
    q = np.radians(posture_deg)
    for k in range(n):
        if not robot.lower[k] <= q[k] <= robot.upper[k]:
            raise TwmmInputError(
                f"--posture: q{k + 1} = {posture_deg[k]:g} deg is outside the joint limits "
                f"[{math.degrees(robot.lower[k]):g}, {math.degrees(robot.upper[k]):g}] deg"
            )
    c = np.zeros(robot.nc)
    c[6:] = q
    com = robot.total_com_vehicle(c)
    pitch = robot.static_equilibrium_pitch(q)
    lean = lean_recovery_torque(robot)
    limit = float(robot.wheel_effort[0])
    joints = [
        {"name": jn, "lower_deg": math.degrees(lo), "upper_deg": math.degrees(hi),
         "effort_Nm": float(e), "velocity_rad_s": float(v)}
        for jn, lo, hi, e, v in zip(robot.arm_joint_names, robot.lower, robot.upper,
                                    robot.arm_effort, robot.velocity_limit, strict=True)
    ]  # fmt: skip
    sized = math.ceil(SIZING_FACTOR * lean - 1e-9)
    return {
        "robot": name,
        "source": "twmm_wbc/robot/data/twmm.urdf"
        if name == PAPER
        else f"twmm_wbc/robot/data/presets/{name}.toml",
        "n_arm": n,
        "base": [{"name": k, "value": v, "unit": u} for k, v, u in _base_rows(name, robot)],
        "arm_joints": joints,
        "body_mass_kg": robot.body_mass,
        "wheel_mass_kg": robot.wheel_mass,
        "arm_mass_kg": robot.arm_mass,
        "total_mass_kg": robot.total_mass,
        "posture": {"source": source, "q0_deg": 0.0, "q_arm_deg": posture_deg},
        "com_vehicle_mm": {"x": 1e3 * com[0], "y": 1e3 * com[1], "z": 1e3 * com[2]},
        "static_equilibrium_pitch": {
            "label": STATIC_PITCH_LABEL,
            "deg": math.degrees(pitch),
            "rad": pitch,
        },
        "wheel_torque_limit_Nm": limit,
        "lean_recovery_torque_Nm": lean,
        "sizing_rule": SIZING_RULE,
        "sizing_rule_applies": name != PAPER,
        "sized_wheel_torque_limit_Nm": sized,
    }


def format_spatial_report(rep: dict) -> str:
    """The human-readable text of ``twmm model --robot NAME``."""
    base = [(p["name"], _value_text(p["value"]), p["unit"]) for p in rep["base"]]
    joints = [
        (f"q{i}", j["name"], f"[{fixed(j['lower_deg'], 1)}, {fixed(j['upper_deg'], 1)}]",
         f"{j['effort_Nm']:g}", f"{j['velocity_rad_s']:g}")
        for i, j in enumerate(rep["arm_joints"], start=1)
    ]  # fmt: skip
    com, pitch = rep["com_vehicle_mm"], rep["static_equilibrium_pitch"]
    angles = ", ".join(f"{v:g}" for v in rep["posture"]["q_arm_deg"])
    rule = (f"1.5 x {rep['lean_recovery_torque_Nm']:.2f} N m rounded up = "
            f"{rep['sized_wheel_torque_limit_Nm']} N m")  # fmt: skip
    if not rep["sizing_rule_applies"]:
        rule = f"not applied (the URDF's own limit); it would give {rule}"
    summary = [
        ("body (with the arm's base link), wheels, arm mass",
         f"{rep['body_mass_kg']:.4g}, {rep['wheel_mass_kg']:.4g}, {rep['arm_mass_kg']:.4g} kg"),
        ("total mass", f"{rep['total_mass_kg']:.4g} kg"),
        ("whole-robot CoG (vehicle frame, q0 = 0)",
         f"x = {fixed(com['x'], 2)} mm, y = {fixed(com['y'], 2)} mm, "
         f"z = {fixed(com['z'], 2)} mm"),
        (pitch["label"], f"{fixed(pitch['deg'], 4)} deg"),
        ("wheel torque limit (each)", f"{rep['wheel_torque_limit_Nm']:g} N m"),
        ("lean-recovery torque (each, 30 deg)", f"{rep['lean_recovery_torque_Nm']:.2f} N m"),
        ("sizing rule", rule),
    ]  # fmt: skip
    note = f"sizing rule of the presets: {rep['sizing_rule']}"
    width = max(len(k) for k, _ in summary) + 1
    return "\n".join([
        f"robot: {rep['robot']} ({rep['source']}; {rep['n_arm']} arm joints)",
        "",
        format_table(base, ("base parameter", "value", "unit")),
        "",
        format_table(joints, ("joint", "name", "limits [deg]", "effort [N m]", "rate [rad/s]")),
        "",
        f"posture ({rep['posture']['source']}): q1..q{rep['n_arm']} = {angles} deg; q0 = 0",
        *(f"{(k + ':').ljust(width)} {v}" for k, v in summary),
        note,
    ])  # fmt: skip
