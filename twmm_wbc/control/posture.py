"""Whether an arm posture is one the controller can start from: within the joint limits, and
the CoG task (and the end-effector task) solvable there.

The CoG task inverts J W^-1 J^T of the arm CoG's Jacobian over the arm's joints; at a posture
where that Jacobian loses a rank (the paper's arm straight up: no joint moves its CoG
vertically) the controller cannot start. :func:`check_posture` refuses such a posture, and one
outside the joint limits, as an input error naming the key it came from;
:func:`task_singular_values` gives the figures (the smallest singular values of the CoG and
end-effector Jacobians), with which the presets' ``ready`` postures are checked.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import TwmmInputError
from ..robot.robot import Robot
from ..robot.sagittal import SagittalView

__all__ = ["SINGULAR", "check_posture", "task_singular_values"]

#: below this smallest singular value of the CoG task's Jacobian [m/rad] a posture is refused
#: (a millimetre of CoG motion per radian of the arm's joints: the task would ask for
#: accelerations beyond any motor's; the shipped postures have 0.07 m/rad or more)
SINGULAR = 1e-3


def _chart(robot: Robot | SagittalView, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates and zero rates with the arm at ``q`` and the body upright."""
    if isinstance(robot, Robot):
        c = np.zeros(robot.nc)
        c[6:] = q
        return c, np.zeros(robot.n)
    qr = np.zeros(2 + robot.n_arm)
    qr[2:] = q
    return qr, np.zeros(2 + robot.n_arm)


def task_singular_values(
    robot: Robot | SagittalView, q, rows: Sequence[int] | None = None
) -> tuple[float, float | None]:
    """The smallest singular values of the CoG task's and the end-effector task's Jacobians
    over the arm's joints at the posture ``q``, the body upright.

    Args:
        robot: a :class:`~twmm_wbc.robot.robot.Robot`, or a planar model (its
            :class:`~twmm_wbc.robot.sagittal.SagittalView`, or the sagittal plant's
            :class:`~twmm_wbc.sim.plant.sagittal_model.PlanarRobot`: the CoG's x and z).
        q: the arm's joints [rad].
        rows: the CoG task's rows of (x, y, z) on a Robot (None: all three).

    Returns:
        (CoG [m/rad], end effector's position [m/rad], None without an end-effector frame or
        on a planar robot).
    """
    q = np.asarray(q, dtype=float)
    c, v = _chart(robot, q)
    J = robot.arm_cog(c, v).J
    if isinstance(robot, Robot):
        J = J[list((0, 1, 2) if rows is None else rows)]
    s_cog = float(np.linalg.svd(J[:, 1:], compute_uv=False).min())
    if not isinstance(robot, Robot) or robot.ee_frame is None:
        return s_cog, None
    Je = robot.ee(c, v).J[:3, 1:]
    return s_cog, float(np.linalg.svd(Je, compute_uv=False).min())


def check_posture(robot: Robot | SagittalView, q, key: str = "q_deg",
                  rows: Sequence[int] | None = None, cog_task: bool = True,
                  limits: bool = True) -> None:  # fmt: skip
    """Refuse a start posture outside the joint limits, or (with ``cog_task``) one at which the
    CoG task's Jacobian is singular.

    Args:
        robot: the robot (planar or 3D). q: the arm's joints [rad].
        key: the name of the posture in the caller's input (for the message).
        rows: the CoG task's rows on a Robot (None: all three).
        cog_task: whether a CoG task starts from it.
        limits: check the joint limits too.

    Raises:
        TwmmInputError: naming ``key`` (and the joint), the value and why.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.n_arm,) or not np.all(np.isfinite(q)):
        raise TwmmInputError(f"{key}: {robot.n_arm} finite angles, one per arm joint")
    for i, (v, lo, hi) in enumerate(zip(q, robot.lower, robot.upper, strict=True)):
        if limits and not lo - 1e-9 <= v <= hi + 1e-9:
            raise TwmmInputError(
                f"{key}[{i}]: must be in [{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] deg "
                f"(the joint limits), got {math.degrees(v):.6g}"
            )
    if not cog_task:
        return
    s_cog, _ = task_singular_values(robot, q, rows)
    if not s_cog >= SINGULAR:
        shown = ", ".join(f"{math.degrees(v):.6g}" for v in q)
        raise TwmmInputError(
            f"{key}: the CoG task is singular at [{shown}] deg (its Jacobian's smallest "
            f"singular value {s_cog:.3g} m/rad, needs >= {SINGULAR:g}): no joint moves the arm "
            "CoG in some direction (a straight arm); bend the arm"
        )
