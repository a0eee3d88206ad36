"""What a planner sends the controller each tick (:class:`Command`, one for every robot) and
gets back (:class:`Torques`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import as_scalar


@dataclass
class Command:
    """What a planner asks for in one tick. Fields left None are not commanded.

    One command for every robot (:class:`~twmm_wbc.control.controller.Controller`). Two modes:
    **pitch mode** (``v`` None, the paper's) takes ``q0``, ``dq0``, ``ddq0`` (None = 0);
    **velocity mode** takes ``v`` and turns it into the pitch reference itself, so the pitch
    fields must stay None. Arm fields belong to the arm task: ``q_arm`` to ``"hold"``, the CoG
    fields to ``"cog"`` / ``"cog-qp"`` (the y row to a 3-row CoG task only); a field the task
    does not read is refused, naming it.

    Attributes:
        q0 [rad], dq0 [rad/s], ddq0 [rad/s^2]: pitch reference (pitch mode).
        v: base velocity [m/s] (velocity mode).
        w: yaw rate [rad/s] (> 0 turns left); None holds the heading. A robot driven through
            its sagittal view (``sagittal=True``) does not turn: only None or 0 is accepted
            there.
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
    """Controller output, and what every simulated plant's ``step`` takes.

    A plant reads ``tau_r``, ``tau_l`` and ``tau_arm`` and refuses a ``tau_w`` that is not
    ``tau_r + tau_l``; the sagittal plant (one wheel motor) applies the sum and refuses
    ``tau_r != tau_l``. Build open-loop torques with :meth:`per_wheel` or :meth:`sagittal`.

    Attributes:
        tau_w: wheel motor torque, both wheels [N m]; tau_r, tau_l: per wheel [N m];
        tau_arm: arm joint torques [N m].
    """

    tau_w: float
    tau_r: float
    tau_l: float
    tau_arm: np.ndarray

    @classmethod
    def per_wheel(cls, tau_r: float, tau_l: float, tau_arm) -> Torques:
        """The torques of two wheel motors and the arm (``tau_w`` their sum).

        Args:
            tau_r, tau_l: right and left wheel motor torques [N m].
            tau_arm: arm joint torques [N m].

        Returns:
            The torques.
        """
        return cls(tau_r + tau_l, tau_r, tau_l, tau_arm)

    @classmethod
    def sagittal(cls, tau_w: float, tau_arm) -> Torques:
        """The torques of a robot that does not turn: ``tau_w`` split evenly on the wheels.

        Args:
            tau_w: wheel motor torque, both wheels together [N m].
            tau_arm: arm joint torques [N m].

        Returns:
            The torques (``tau_r = tau_l = tau_w / 2``).

        Raises:
            TwmmInputError: ``tau_w`` is not a finite number.
        """
        half = 0.5 * as_scalar("tau_w", tau_w)
        return cls(half + half, half, half, tau_arm)  # (= tau_w, but for a subnormal one)
