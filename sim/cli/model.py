"""``twmm model``: the robot's parameters, CoG and static-equilibrium pitch in one posture.

One module for every robot: ``--urdf PATH`` (or neither flag) is the planar robot's report
(:func:`model_report`), ``--robot NAME`` the 3D robot's (:func:`spatial_model_report`: base,
arm joints, masses, CoG, pitch, the wheel-torque sizing of the presets); :data:`REPORTS` holds
the two, their text is :mod:`.tables`'. ``--posture`` and ``--json`` mean the same for both
(the default posture differs: Table 4 for the planar 3-joint arm, zeros clipped into the
limits for a 3D one, as each report says). The 3D names are those of
:func:`twmm_wbc.sim.scenario.robots.robot_names` (``paper`` and the shipped presets, or a
preset file's path); the base parameters come from the preset
(``twmm_wbc/robot/data/presets/<name>.toml``), the rest from the assembled
:class:`~twmm_wbc.robot.robot.Robot`.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Sequence

import numpy as np

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.mount import lean_recovery_torque
from twmm_wbc.robot.params import TABLE4_POSTURE_DEG
from twmm_wbc.robot.presets import load_preset

from ..run.logio import json_text
from ..scenario.robots import PAPER, load_robot3d
from .tables import STATIC_PITCH_LABEL, format_model_report, format_spatial_report

__all__ = ["REPORTS", "SIZING_FACTOR", "SIZING_RULE", "STATIC_PITCH_LABEL", "add_arguments",
           "format_model_report", "format_spatial_report", "join_negative_values",
           "model_report", "parse_posture", "run", "spatial_model_report"]  # fmt: skip

#: Options whose value may start with a minus sign (``--posture -30,88,55``); argparse would
#: otherwise take such a value for an option.
NEGATIVE_VALUE_OPTIONS = frozenset({"--posture"})
_NEGATIVE_VALUE = re.compile(r"^-\.?\d")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``twmm model`` to its parser."""
    p.add_argument(
        "--urdf",
        metavar="PATH",
        help="robot description (default: the shipped twmm_wbc/robot/data/twmm.urdf)",
    )
    p.add_argument(
        "--posture",
        metavar="DEG,DEG,...",
        help="arm joint angles q1..qn in degrees, comma-separated, one per arm joint, e.g. "
        "--posture -30,88,55 (default: Table 4, -30,88,55, for a 3-joint arm, zeros otherwise)",
    )
    p.add_argument(
        "--robot",
        metavar="NAME",
        help="the 3D robot instead: paper | z1 | kinova | panda | ur5 (the shipped presets), "
        "or the path of a preset file of your own (*.toml); --posture then defaults to zeros",
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def join_negative_values(argv: Sequence[str]) -> list[str]:
    """Rewrite ``--posture -30,88,55`` as ``--posture=-30,88,55`` so argparse accepts it.

    The entry point applies this to the whole command line before parsing it.

    Args:
        argv: the command-line arguments; everything after ``--`` is left as it is.

    Returns:
        The arguments with every option of :data:`NEGATIVE_VALUE_OPTIONS` joined to a value
        that starts with a minus sign.
    """
    out: list[str] = []
    it = iter(argv)
    for a in it:
        if a == "--":
            out.append(a)
            out.extend(it)
            break
        nxt = next(it, None) if a in NEGATIVE_VALUE_OPTIONS else None
        if nxt is not None and _NEGATIVE_VALUE.match(nxt):
            out.append(f"{a}={nxt}")
        else:
            out.extend([a] if nxt is None else [a, nxt])
    return out


def parse_posture(text: str) -> list[float]:
    """Parse ``--posture``: comma-separated finite angles.

    Args:
        text: the option's value, e.g. "-30,88,55" [deg].

    Returns:
        The angles [deg].

    Raises:
        TwmmInputError: a value is not a number or not finite.
    """
    parts = [p.strip() for p in text.split(",")]
    values = []
    for p in parts:
        try:
            v = float(p)
        except ValueError:
            raise TwmmInputError(
                f"--posture: {p!r} is not a number; expected comma-separated angles in degrees, "
                "e.g. --posture=-30,88,55"
            ) from None
        if not math.isfinite(v):
            raise TwmmInputError(f"--posture: angles must be finite, got {p!r}")
        values.append(v)
    return values


def _given_posture(posture_deg: Sequence[float], robot, which: str) -> list[float]:
    """``--posture`` as floats [deg], one per arm joint of ``robot`` (``which`` names it in
    the error).

    Raises:
        TwmmInputError: the wrong number of angles.
    """
    given = [float(v) for v in posture_deg]
    if len(given) != robot.n_arm:
        raise TwmmInputError(
            f"--posture: {which} has {robot.n_arm} arm joints "
            f"({', '.join(robot.arm_joint_names)}), got {len(given)} angle(s)"
        )
    return given


def model_report(urdf: str | None = None, posture_deg: Sequence[float] | None = None) -> dict:
    """Everything ``twmm model`` prints, as a JSON-ready dict.

    Args:
        urdf: robot description path (None: the shipped robot).
        posture_deg: arm angles [deg] (None: Table 4 for 3 joints, zeros otherwise).

    Returns:
        The robot's parameter table (values as numbers), total mass [kg], the posture, the
        whole-robot CoG in the world [mm], the arm CoG in the vehicle frame [mm] and the
        static-equilibrium pitch [deg and rad], at wheel angle 0 and pitch 0.

    Raises:
        TwmmInputError: bad URDF, wrong posture length, non-finite or out-of-limit angles.
    """
    from twmm_wbc.robot.loading import load_robot

    from ..plant.sagittal_model import sagittal_model

    robot = sagittal_model(load_robot(urdf))
    n = robot.n_arm
    if posture_deg is None:
        if n == len(TABLE4_POSTURE_DEG):
            posture_deg, source = list(TABLE4_POSTURE_DEG), "Table 4"
        else:
            posture_deg, source = [0.0] * n, "zeros"
    else:
        posture_deg, source = _given_posture(posture_deg, robot, "the robot"), "--posture"
        if not all(math.isfinite(v) for v in posture_deg):
            raise TwmmInputError(f"--posture: angles must be finite, got {posture_deg}")
    q_arm = np.radians(posture_deg)
    for k in range(n):
        lo, hi = robot.lower[k], robot.upper[k]
        if np.isfinite(lo) and np.isfinite(hi) and lo < hi and not lo <= q_arm[k] <= hi:
            raise TwmmInputError(
                f"--posture: q{k + 1} = {posture_deg[k]:g} deg is outside the joint limits "
                f"[{math.degrees(lo):g}, {math.degrees(hi):g}] deg"
            )
    qr = np.concatenate(([0.0, 0.0], q_arm))  # theta_w = 0, q0 = 0
    vr = np.zeros(robot.n)
    com = robot.total_com(qr)
    arm = robot.arm_cog(qr, vr).pos
    pitch = robot.static_equilibrium_pitch(q_arm)
    return {
        "urdf": str(robot.urdf_path),
        "n_arm": n,
        "arm_joints": list(robot.arm_joint_names),
        "parameters": [
            {"name": name, "value": value, "unit": unit}
            for name, value, unit in robot.parameter_table()
        ],
        "total_mass_kg": robot.total_mass,
        "posture": {
            "source": source,
            "theta_w_rad": 0.0,
            "q0_deg": 0.0,
            "q_arm_deg": posture_deg,
        },
        "com_world_mm": {"x": 1e3 * float(com[0]), "z": 1e3 * float(com[2])},
        "arm_cog_mm": {"x_cog": 1e3 * float(arm[0]), "z_cog": 1e3 * float(arm[1])},
        "static_equilibrium_pitch": {
            "label": STATIC_PITCH_LABEL,
            "deg": math.degrees(pitch),
            "rad": pitch,
        },
    }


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
        posture_deg, source = _given_posture(posture_deg, robot, f"the robot {name!r}"), "--posture"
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


#: each robot's report: (``report(robot, posture_deg) -> dict``, ``text(report) -> str``)
REPORTS = {
    "planar": (model_report, format_model_report),
    "3d": (spatial_model_report, format_spatial_report),
}


def run(args: argparse.Namespace) -> int:
    """Print the model report (text, or JSON with ``--json``); return 0.

    Raises:
        TwmmInputError: bad URDF, robot name or posture; both --robot and --urdf.
    """
    posture = None if args.posture is None else parse_posture(args.posture)
    robot = getattr(args, "robot", None)
    if robot is not None and args.urdf is not None:
        raise TwmmInputError("--robot: give --robot NAME or --urdf PATH, not both")
    report, text = REPORTS["planar" if robot is None else "3d"]
    rep = report(args.urdf if robot is None else robot, posture)
    print(json_text(rep) if args.json else text(rep))
    return 0
