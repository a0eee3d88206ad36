"""What a planner sends the controller each tick (:class:`Command`, one for every robot) and
gets back (:class:`Torques`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Command fields that belong to an arm task (each task says which it reads).
ARM_COMMAND_FIELDS = ("q_arm", "x_cog", "z_cog", "dx_cog", "dz_cog", "ddx_cog", "ddz_cog",
                      "y_cog", "dy_cog", "ddy_cog")  # fmt: skip


@dataclass
class Command:
    """What a planner asks for in one tick. Fields left None are not commanded.

    One command for every robot (:class:`~twmm_wbc.controller.Controller`). Two modes:
    **pitch mode** (``v`` None, the paper's) takes ``q0``, ``dq0``, ``ddq0`` (None = 0);
    **velocity mode** takes ``v`` and turns it into the pitch reference itself, so the pitch
    fields must stay None. Arm fields belong to the arm task: ``q_arm`` to ``"hold"``, the CoG
    fields to ``"cog"`` / ``"cog-qp"`` (the y row to a 3-row CoG task only); a field the task
    does not read is refused, naming it.

    Attributes:
        q0 [rad], dq0 [rad/s], ddq0 [rad/s^2]: pitch reference (pitch mode).
        v: base velocity [m/s] (velocity mode).
        w: yaw rate [rad/s] (> 0 turns left); None holds the heading. A robot driven through
            its sagittal view (a planar :class:`~twmm_wbc.model.Robot`) does not turn: only
            None or 0 is accepted there.
        q_arm: arm posture to hold [rad] (task "hold"; None = the posture at reset).
        x_cog, z_cog: arm CoG target in the vehicle frame [m] (CoG tasks; None = the CoG at
            reset); dx_cog, dz_cog [m/s] and ddx_cog, ddz_cog [m/s^2] its rates (None = 0).
        y_cog [m], dy_cog [m/s], ddy_cog [m/s^2]: the CoG's y target in the vehicle frame
            (> 0 to the left; None: the CoG at reset, or the lateral-margin lean) and its
            rates (None = 0); only a 3-row CoG task reads them.
    """

    q0: float | None = None
    dq0: float | None = None
    ddq0: float | None = None
    v: float | None = None
    w: float | None = None
    q_arm: np.ndarray | None = None
    x_cog: float | None = None
    z_cog: float | None = None
    dx_cog: float | None = None
    dz_cog: float | None = None
    ddx_cog: float | None = None
    ddz_cog: float | None = None
    y_cog: float | None = None
    dy_cog: float | None = None
    ddy_cog: float | None = None


@dataclass
class Torques:
    """Controller output.

    Attributes:
        tau_w: wheel motor torque, both wheels [N m]; tau_r, tau_l: per wheel [N m];
        tau_arm: arm joint torques [N m].
    """

    tau_w: float
    tau_r: float
    tau_l: float
    tau_arm: np.ndarray
