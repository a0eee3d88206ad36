"""The balance pitch of a robot whose arm holds its CoG: the pitch at which the whole robot's
CoM is over the axle with zero wheel torque, and its rate and acceleration while the CoG moves
(:meth:`~twmm_wbc.robot.sagittal.SagittalView.cog_equilibrium_pitch`, every robot's)."""

from __future__ import annotations

import math

__all__ = ["cog_equilibrium_pitch", "cog_equilibrium_rates"]


def cog_equilibrium_pitch(body_mass: float, body_com, arm_mass: float, x_cog: float) -> float:
    """The pitch [rad] of :meth:`SagittalView.cog_equilibrium_pitch` (every robot's) from the
    body's mass [kg] and CoM (c_x, c_z) in the body frame [m], the arm's mass [kg] and its CoG
    x in the vehicle frame [m]."""
    cx, cz = body_com
    r = math.hypot(cx, cz)
    if not r * body_mass > 0.0:
        return 0.0  # a body without a lever: no pitch moves the CoM
    # c_x cos q0 + c_z sin q0 = r sin(q0 + phi), phi = atan2(c_x, c_z)
    s = -arm_mass * x_cog / (body_mass * r)
    return math.asin(max(-1.0, min(1.0, s))) - math.atan2(cx, cz)


def cog_equilibrium_rates(body_mass: float, body_com, arm_mass: float, x_cog: float,
                          dx_cog: float, ddx_cog: float) -> tuple[float, float]:  # fmt: skip
    """The rate [rad/s] and acceleration [rad/s^2] of :func:`cog_equilibrium_pitch` while the
    arm CoG's x moves at ``dx_cog`` [m/s] with ``ddx_cog`` [m/s^2]: with
    q0* = asin(s) - phi, s = -k x, k = m_arm / (m_body |c|), dq0* = -k dx / sqrt(1 - s^2) and
    ddq0* = k^2 s dx^2 / (1 - s^2)^(3/2) - k ddx / sqrt(1 - s^2). Zero beyond the body's
    reach (where the pitch is held at +-90 deg about the CoM's direction)."""
    r = math.hypot(*body_com)
    if not r * body_mass > 0.0:
        return 0.0, 0.0
    k = arm_mass / (body_mass * r)
    s = -k * x_cog
    c2 = 1.0 - s * s
    if not c2 > 0.0:
        return 0.0, 0.0
    c = math.sqrt(c2)
    return -k * dx_cog / c, k * k * s * dx_cog * dx_cog / (c2 * c) - k * ddx_cog / c
