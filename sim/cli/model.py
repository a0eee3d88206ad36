"""``twmm model``: the robot's parameters, CoG and static-equilibrium pitch in one posture.

One entry for every robot: ``--urdf PATH`` (or neither flag) is the planar robot's report,
here; ``--robot NAME`` the 3D robot's (:mod:`.model3d`); :data:`REPORTS` holds the two.
``--posture`` and ``--json`` mean the same for both (the default posture differs: Table 4 for
the planar 3-joint arm, zeros clipped into the limits for a 3D one, as each report says).
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Sequence

import numpy as np

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.params import TABLE4_POSTURE_DEG

from ..run.logio import json_text
from . import model3d
from .tables import STATIC_PITCH_LABEL, fixed, format_table

__all__ = ["REPORTS", "STATIC_PITCH_LABEL", "add_arguments", "format_model_report",
           "join_negative_values", "model_report", "parse_posture", "run"]  # fmt: skip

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

    robot = load_robot(urdf).planar
    n = robot.n_arm
    if posture_deg is None:
        if n == len(TABLE4_POSTURE_DEG):
            posture_deg, source = list(TABLE4_POSTURE_DEG), "Table 4"
        else:
            posture_deg, source = [0.0] * n, "zeros"
    else:
        posture_deg, source = [float(v) for v in posture_deg], "--posture"
        if len(posture_deg) != n:
            raise TwmmInputError(
                f"--posture: the robot has {n} arm joints ({', '.join(robot.arm_joint_names)}), "
                f"got {len(posture_deg)} angle(s)"
            )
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


def format_model_report(rep: dict) -> str:
    """The human-readable text of ``twmm model``.

    Args:
        rep: a report of :func:`model_report`.
    """
    rows = [(p["name"], f"{p['value']:.6g}", p["unit"]) for p in rep["parameters"]]
    post = rep["posture"]
    names = ", ".join(f"q{i}" for i in range(1, rep["n_arm"] + 1))
    angles = ", ".join(f"{v:g}" for v in post["q_arm_deg"])
    com, arm, pitch = rep["com_world_mm"], rep["arm_cog_mm"], rep["static_equilibrium_pitch"]
    summary = [
        ("total mass", f"{rep['total_mass_kg']:.6g} kg"),
        (
            "whole-robot CoG (world x, z)",
            f"x = {fixed(com['x'], 3)} mm, z = {fixed(com['z'], 3)} mm",
        ),
        (
            "arm CoG (vehicle frame x_cog, z_cog)",
            f"x = {fixed(arm['x_cog'], 3)} mm, z = {fixed(arm['z_cog'], 3)} mm",
        ),
        (pitch["label"], f"{fixed(pitch['deg'], 4)} deg"),
    ]
    width = max(len(k) for k, _ in summary) + 1
    out = [
        f"robot: {rep['urdf']} ({rep['n_arm']} arm joints: {', '.join(rep['arm_joints'])})",
        "",
        format_table(rows, ("parameter", "value", "unit")),
        "",
        f"posture ({post['source']}): {names} = {angles} deg; q0 = 0, theta_w = 0",
        *(f"{(k + ':').ljust(width)} {v}" for k, v in summary),
    ]
    return "\n".join(out)


#: each robot's report: (``report(robot, posture_deg) -> dict``, ``text(report) -> str``)
REPORTS = {
    "planar": (model_report, format_model_report),
    "3d": (model3d.spatial_model_report, model3d.format_spatial_report),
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
