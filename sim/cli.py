"""The ``twmm`` command line.

Each subcommand is a :class:`Command`: a name, a one-line help, a function that adds its
arguments to an :mod:`argparse` sub-parser, and a function that runs it and returns the exit
status. New subcommands (``twmm run``, ``twmm compare``, ...) are added to :data:`COMMANDS`.

Exit status: 0 on success, 2 for a usage error or bad input (any
:class:`~twmm_wbc.errors.TwmmInputError`, e.g. a missing or malformed URDF). Such errors print
one line ``twmm: error: ...`` on stderr and no traceback. Every command computes its whole
result before it prints or writes anything, so a failure leaves no half-written output.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.params import TABLE4_POSTURE_DEG

PROG = "twmm"

#: Initial arm posture of the paper (Table 4), degrees, for the 3-joint arm.

STATIC_PITCH_LABEL = "static-equilibrium pitch (wheel torque 0, arm held)"

#: Options whose value may start with a minus sign (``--posture -30,88,55``); argparse would
#: otherwise take such a value for an option.
NEGATIVE_VALUE_OPTIONS = frozenset({"--posture"})
_NEGATIVE_VALUE = re.compile(r"^-\.?\d")


class UsageError(Exception):
    """A command-line usage error (raised by the parser instead of exiting)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that raises :class:`UsageError` instead of printing usage and exiting."""

    def error(self, message: str):
        raise UsageError(f"{message} (see '{self.prog} --help')")


@dataclass(frozen=True)
class Command:
    """One ``twmm`` subcommand.

    Attributes:
        name: the subcommand's name.
        help: one-line description shown by ``twmm --help``.
        add_arguments: adds the subcommand's options to its parser.
        run: executes it with the parsed arguments; returns the exit status.
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


# ---------------------------------------------------------------------------------- twmm model
def parse_posture(text: str) -> list[float]:
    """Parse ``--posture``: comma-separated finite angles in degrees."""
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


def _model_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--urdf",
        metavar="PATH",
        help="robot description (default: the shipped robot/twmm.urdf)",
    )
    p.add_argument(
        "--posture",
        metavar="DEG,DEG,...",
        help="arm joint angles q1..qn in degrees, comma-separated, one per arm joint, e.g. "
        "--posture -30,88,55 (default: Table 4, -30,88,55, for a 3-joint arm, zeros otherwise)",
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def model_report(urdf: str | None = None, posture_deg: Sequence[float] | None = None) -> dict:
    """Everything ``twmm model`` prints, as a JSON-ready dict.

    Args:
        urdf: robot description path (None: the shipped robot).
        posture_deg: arm angles in degrees (None: Table 4 for 3 joints, zeros otherwise).

    Raises:
        TwmmInputError: bad URDF, wrong posture length, non-finite or out-of-limit angles.
    """
    from twmm_wbc.model import load_robot

    robot = load_robot(urdf)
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


def format_table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> str:
    """Rows of strings as aligned columns under a header and a rule."""
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]

    def line(cells):
        return "  ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True)).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([line(header), rule, *(line(r) for r in rows)])


def _fixed(x: float, digits: int) -> str:
    """``x`` with ``digits`` decimals, without a "-0.000" for values that round to zero."""
    return f"{round(x, digits) + 0.0:.{digits}f}"


def format_model_report(rep: dict) -> str:
    """The human-readable text of ``twmm model``."""
    rows = [(p["name"], p["value"], p["unit"]) for p in rep["parameters"]]
    post = rep["posture"]
    names = ", ".join(f"q{i}" for i in range(1, rep["n_arm"] + 1))
    angles = ", ".join(f"{v:g}" for v in post["q_arm_deg"])
    com, arm, pitch = rep["com_world_mm"], rep["arm_cog_mm"], rep["static_equilibrium_pitch"]
    summary = [
        ("total mass", f"{rep['total_mass_kg']:.6g} kg"),
        (
            "whole-robot CoG (world x, z)",
            f"x = {_fixed(com['x'], 3)} mm, z = {_fixed(com['z'], 3)} mm",
        ),
        (
            "arm CoG (vehicle frame x_cog, z_cog)",
            f"x = {_fixed(arm['x_cog'], 3)} mm, z = {_fixed(arm['z_cog'], 3)} mm",
        ),
        (pitch["label"], f"{_fixed(pitch['deg'], 4)} deg"),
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


def run_model(args: argparse.Namespace) -> int:
    posture = None if args.posture is None else parse_posture(args.posture)
    rep = model_report(args.urdf, posture)
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        print(format_model_report(rep))
    return 0


# ---------------------------------------------------------------------------------- twmm bench
def _bench_arguments(p: argparse.ArgumentParser) -> None:
    from twmm_wbc.sim import bench

    bench.add_arguments(p)


def run_bench(args: argparse.Namespace) -> int:
    from twmm_wbc.sim import bench

    return bench.run_args(args)


# ---------------------------------------------------------------------------------- main
def _run_arguments(p: argparse.ArgumentParser) -> None:
    from .run_cli import add_run_arguments

    add_run_arguments(p)


def _run_run(args: argparse.Namespace) -> int:
    from .run_cli import run_run

    return run_run(args)


def _compare_arguments(p: argparse.ArgumentParser) -> None:
    from .run_cli import add_compare_arguments

    add_compare_arguments(p)


def _run_compare(args: argparse.Namespace) -> int:
    from .run_cli import run_compare

    return run_compare(args)


COMMANDS: list[Command] = [
    Command(
        "model",
        "print the robot's parameters, CoG and static-equilibrium pitch",
        _model_arguments,
        run_model,
    ),
    Command(
        "run",
        "run a scenario (exp1 | exp2 | exp3 | FILE.toml): CSV, JSON, figure",
        _run_arguments,
        _run_run,
    ),
    Command(
        "compare",
        "run a scenario with several controllers / CoG solvers; table and overlay plot",
        _compare_arguments,
        _run_compare,
    ),
    Command(
        "bench",
        "time the controller, the plant and their Pinocchio floor",
        _bench_arguments,
        run_bench,
    ),
]


def build_parser() -> argparse.ArgumentParser:
    """The ``twmm`` argument parser with one sub-parser per entry of :data:`COMMANDS`."""
    from twmm_wbc import __version__

    parser = _Parser(
        prog=PROG,
        description="twmm-wbc: whole-body control of a two-wheeled mobile manipulator.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for cmd in COMMANDS:
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.help)
        cmd.add_arguments(p)
        p.set_defaults(_run=cmd.run)
    return parser


def _join_negative_values(argv: Sequence[str]) -> list[str]:
    """Rewrite ``--posture -30,88,55`` as ``--posture=-30,88,55`` so argparse accepts it."""
    out: list[str] = []
    it = iter(argv)
    for a in it:
        if a == "--":
            out.append(a)
            out.extend(it)
            break
        if a in NEGATIVE_VALUE_OPTIONS:
            nxt = next(it, None)
            if nxt is not None and _NEGATIVE_VALUE.match(nxt):
                out.append(f"{a}={nxt}")
                continue
            out.append(a)
            if nxt is not None:
                out.append(nxt)
            continue
        out.append(a)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``twmm`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    argv = _join_negative_values(sys.argv[1:] if argv is None else list(argv))
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            names = ", ".join(c.name for c in COMMANDS)
            raise UsageError(f"missing command; choose one of: {names} (see 'twmm --help')")
        return int(args._run(args))
    except SystemExit as exc:  # --help / --version
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 2)
    except (UsageError, TwmmInputError) as exc:
        msg = " ".join(str(exc).split())  # one line
        print(f"{PROG}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
