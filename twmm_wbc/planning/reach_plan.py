"""A reach plan: the arm CoG targets that let the end effector follow its path while balanced.

Why a plan: the CoG task holds the arm's CoG and the end-effector task works in its null
space, so the end effector can only go where the arm reaches *without moving its CoG*. For
most arms that is a thin set. On the Z1, joints 3 and 4 move the arm CoG by about half of
what they move the end effector (the wrist's mass sits at the end effector), so in the
sagittal plane CoG_x - EE_x / 2 depends on the shoulder angle nearly alone and spans a few
centimetres: a
0.1 m end-effector circle with the CoG held is out of reach of every posture. The CoG has to
move with the end effector, and balance has to know it in advance (the body leans to keep
the whole robot's CoM over the axle).

:func:`plan_reach` solves that before the run. Along the end effector's path p(t) (vehicle
frame) it follows the posture z = (q0, q_arm) that

* puts the end effector at p(t): EE(z) = p(t) (3 rows),
* leans as the controller will: q0 = q0_eq(x_cog(z)) + lean(t), q0_eq the static
  equilibrium of the arm CoG's x (m_body x_body(q0_eq) + m_arm x_cog = 0, the whole CoM over
  the axle) and lean(t) what the velocity mode adds to accelerate the base (1 row),

by Newton steps from the previous sample's posture (the step A+ r, A+ = A^T (A A^T)^-1 of
the 4 x (1 + n) Jacobian), with the remaining freedom pulled towards the start posture
((I - A+ A) k (z_0 - z)). The arm CoG at each sample is the CoG task's target; its rates
and accelerations are the plan's central differences.

For a target that differs from the planned one at run time (a world-fixed point seen from a
base that stopped a few centimetres off), :meth:`ReachPlan.cog_at` shifts the CoG target
and its rate to first order, by the plan's sensitivity S = J_cog A+[:, :3] (3 x 3) at that
sample.

What the plan cannot know is the lean the velocity loop adds to bring the base back to its
spot: the CoG task holds the arm CoG in the vehicle frame as the body pitches, so the Z1's
end effector then moves by about (h_ee - 2 h_cog) = -0.67 m per radian of unplanned lean,
in the direction it cannot move in with the CoG held (about 1 cm per degree; the alternatives
tried are in docs/robot-3d.md, "Reaching"). Planning runs once, outside the tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import TwmmInputError
from ..robot.equilibrium import cog_equilibrium_pitch, cog_equilibrium_rates
from ..robot.robot import Robot
from ..validation import as_vector, positive

__all__ = ["ReachPlan", "plan_reach"]


@dataclass(frozen=True)
class ReachPlan:
    """The planned postures and arm CoG targets at the sample times.

    Attributes:
        t: sample times [s], uniformly spaced.
        ee, dee: the end-effector path (N x 3) [m] in the vehicle frame and its rate [m/s].
        q0: the pitch (N) [rad]; q: the arm's joints (N x n) [rad].
        cog, dcog, ddcog: the arm CoG (N x 3) in the vehicle frame [m], its rate [m/s] and
            acceleration [m/s^2].
        lean: the planned lean beyond the equilibrium (N) [rad].
        sensitivity: d CoG / d EE at each sample (N x 3 x 3) [-], the lean kept.
        residual: the largest end-effector and balance residual over the samples [m].
    """

    t: np.ndarray
    ee: np.ndarray
    dee: np.ndarray
    q0: np.ndarray
    q: np.ndarray
    lean: np.ndarray
    cog: np.ndarray
    dcog: np.ndarray
    ddcog: np.ndarray
    sensitivity: np.ndarray
    residual: float

    def _index(self, t: float) -> tuple[int, float]:
        t0, h = self.t[0], self.t[1] - self.t[0]
        u = (t - t0) / h
        k = math.floor(u)
        if k < 0:
            return 0, 0.0
        if k >= len(self.t) - 1:
            return len(self.t) - 2, 1.0
        return k, u - k

    def cog_at(self, t: float, ee_target: np.ndarray | None = None,
               ee_rate: np.ndarray | None = None):  # fmt: skip
        """The CoG target at t [s]: position [m], rate [m/s], acceleration [m/s^2], linear
        between samples (held beyond the plan's ends). With ``ee_target`` and ``ee_rate``
        (the run's end-effector target at t in the vehicle frame [m] and its rate [m/s]) the
        position and rate are shifted by the sensitivity times their differences from the
        plan's."""
        k, a = self._index(t)
        b = 1.0 - a
        pos = b * self.cog[k] + a * self.cog[k + 1]
        vel = b * self.dcog[k] + a * self.dcog[k + 1]
        acc = b * self.ddcog[k] + a * self.ddcog[k + 1]
        if ee_target is not None:
            S = self.sensitivity[k if a < 0.5 else k + 1]
            pos = pos + S @ (ee_target - (b * self.ee[k] + a * self.ee[k + 1]))
            if ee_rate is not None:
                vel = vel + S @ (ee_rate - (b * self.dee[k] + a * self.dee[k + 1]))
        return pos, vel, acc


def _lean_row(robot: Robot, body_com, z, lean: float, cog_pos, Jc):
    """The pitch residual q0_eq(x_cog) + lean - q0 [rad] and its gradient over z [rad/rad]."""
    mb, ma = robot.body_mass, robot.arm_mass
    x = float(cog_pos[0])
    res = cog_equilibrium_pitch(mb, body_com, ma, x) + lean - z[0]
    slope = cog_equilibrium_rates(mb, body_com, ma, x, 1.0, 0.0)[0]  # dq0_eq / dx
    grad = slope * Jc[0]
    grad[0] -= 1.0
    return res, grad


def plan_reach(robot: Robot, q_arm, ee_path: Callable[[float], np.ndarray],
               t_end: float, lean: Callable[[float], float] | None = None, dt: float = 0.01,
               pull: float = 0.05, tol: float = 1e-9, max_iter: int = 30) -> ReachPlan:  # fmt: skip
    """Plan the arm CoG along an end-effector path (module docstring).

    Args:
        robot: the controller's model (with an end-effector frame).
        q_arm: the arm's joints at t = 0 [rad]; the plan starts at its static balance.
        ee_path: t [s] -> the end effector's position [m] in the vehicle frame.
        t_end: the plan's end [s].
        lean: t [s] -> the pitch beyond the static equilibrium [rad] (the velocity mode's
            lean to accelerate the base; None: 0).
        dt: the plan's sample time [s].
        pull: the null-space pull towards the start posture per Newton step [-] (0..1).
        tol: the residual at which a sample is solved [m]; max_iter: Newton steps per sample.

    Raises:
        TwmmInputError: bad arguments (named), or a sample the arm cannot reach while
            balanced (the message gives the time, the target and the residual).
    """
    if robot.ee_frame is None:
        raise TwmmInputError(f"robot: {robot.name} has no end-effector frame to plan for")
    q_arm = as_vector("q_arm", q_arm, robot.n_arm)
    positive("t_end", t_end)
    positive("dt", dt)
    positive("tol", tol)
    if not 0.0 <= pull <= 1.0:
        raise TwmmInputError(f"pull: between 0 and 1, got {pull!r}")
    lever = robot.model.inertias[robot.pitch_id].lever
    body_com = (float(lever[0]), float(lever[2]))
    steps = max(2, math.ceil(t_end / dt) + 1)
    t = dt * np.arange(steps)
    targets = np.array([as_vector(f"ee_path({tk:.3f})", ee_path(float(tk)), 3) for tk in t])
    leans = np.array([0.0 if lean is None else float(lean(float(tk))) for tk in t])
    n = robot.n_arm
    c = np.zeros(robot.nc)
    nu = np.zeros(robot.n)
    c[6:] = q_arm
    z = np.concatenate(([robot.static_equilibrium_pitch(q_arm)], q_arm))
    z_rest = z.copy()
    ee = np.empty((steps, 3))
    q0 = np.empty(steps)
    q = np.empty((steps, n))
    cog = np.empty((steps, 3))
    sens = np.empty((steps, 3, 3))
    worst = 0.0
    lower = np.concatenate(([-math.pi / 2], robot.lower))
    upper = np.concatenate(([math.pi / 2], robot.upper))
    for k, tk in enumerate(t):
        target, extra = targets[k], float(leans[k])
        for _ in range(max_iter):
            c[3], c[6:] = z[0], z[1:]
            kin = robot.ee(c, nu)
            arm = robot.arm_cog(c, nu)
            bal, grad = _lean_row(robot, body_com, z, extra, arm.pos, arm.J)
            r = np.concatenate((target - kin.pose.translation, [-bal]))
            A = np.vstack((kin.J[:3], grad))
            err = float(np.max(np.abs(r)))
            if err < tol:
                break
            AAt = A @ A.T
            null = pull * (z_rest - z)
            null[0] = 0.0
            step = A.T @ np.linalg.solve(AAt, r)
            step += null - A.T @ np.linalg.solve(AAt, A @ null)
            z = np.clip(z + step, lower, upper)
        if not err < 1e3 * tol:
            raise TwmmInputError(
                f"plan_reach: at t = {tk:.3f} s the end effector cannot reach "
                f"{np.round(target, 4).tolist()} m while balanced (residual {err:.3g} m)"
            )
        worst = max(worst, err)
        # the posture the residual, CoG and Jacobians were evaluated at (z itself once
        # converged; the next sample starts from z)
        ee[k], q0[k], q[k], cog[k] = target, c[3], c[6:], arm.pos
        Ainv = A.T @ np.linalg.inv(A @ A.T)  # planning only, not the tick
        sens[k] = arm.J @ Ainv[:, :3]
    dcog = np.gradient(cog, dt, axis=0)
    ddcog = np.gradient(dcog, dt, axis=0)
    dee = np.gradient(ee, dt, axis=0)
    return ReachPlan(t, ee, dee, q0, q, leans, cog, dcog, ddcog, sens, worst)
