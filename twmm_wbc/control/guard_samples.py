"""The measurement guard's screening kernels and its view of each robot's sample.

:mod:`twmm_wbc.control.measurement_guard` screens every sample with :func:`screen_sample` (through
:func:`screen` for a planar sample, :func:`screen3d` for a 3D one) and repairs what it rejects
with a view (:class:`PlanarView`, :class:`SpatialView`): a sample's fields as (pitch, base,
arm), the base's motion at its rates, and the pitch's and the whole body's accelerations
from the robot's reduced dynamics.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled.jit import kernel
from ..robot.robot import Robot
from ..robot.state import State

#: the limits at the head of the guard's buffer: dt [s], max_jump_q0 [rad], max_jump_dq0
#: [rad/s], the current dropout's length [s], stale_ticks (with a sensor's hold), stale_rate
#: [rad/s], max_jump_q [rad], max_jump_dq [rad/s]
N_LIMITS = 8


@kernel
def screen_sample(buf, q0, dq0, pos, rates, q, dq):
    """Screen one sample; return the bits of what must be rejected (0: all accepted, and the
    last accepted state takes the sample).

    ``buf``: the guard's state, one array (its views in :class:`MeasurementGuard`): the limits
    (:data:`N_LIMITS` of them), ``last`` = (q0, dq0, pos.., rates.., q.., dq..) of the last
    accepted state, ``prev``: the previous raw sample in the same order, ``reps``: how many
    ticks in a row q0, dq0, the base, each arm angle and each arm rate have come unchanged
    (updated here), ``arm_bad``: 1.0 for each rejected arm joint (filled here). ``pos``, ``rates``:
    the base's positions and rates (tuples of floats).
    """
    n = q.shape[0]
    nb = len(pos)
    nr = len(rates)
    a = 2 + nb + nr  # the arm's first entry in last and prev
    m = a + 2 * n
    limits = buf[:N_LIMITS]
    last = buf[N_LIMITS : N_LIMITS + m]
    prev = buf[N_LIMITS + m : N_LIMITS + 2 * m]
    reps = buf[N_LIMITS + 2 * m : N_LIMITS + 2 * m + 3 + 2 * n]
    arm_bad = buf[N_LIMITS + 2 * m + 3 + 2 * n :]
    dt = limits[0]
    tol = 1.0 + limits[3] / 0.01  # the prediction's uncertainty grows with the dropout
    stale_n = limits[4]
    still = limits[5]
    bad = 0
    # the pitch pair
    if not (math.isfinite(q0) and abs(q0 - (last[0] + last[1] * dt)) <= limits[1] * tol):
        bad |= 1
    if not (math.isfinite(dq0) and abs(dq0 - last[1]) <= limits[2] * tol):
        bad |= 2
    # a value that comes again while the rate says the pitch moves (each field alone: the
    # angle and the rate may come from channels of their own)
    reps[0] = reps[0] + 1.0 if q0 == prev[0] else 0.0
    reps[1] = reps[1] + 1.0 if dq0 == prev[1] else 0.0
    if abs(dq0) > still:
        if reps[0] >= stale_n:
            bad |= 1 | 16
        if reps[1] >= stale_n:
            bad |= 2 | 16
    prev[0] = q0
    prev[1] = dq0
    # the base: finite, and not frozen while it moves
    same = True
    moving = False
    for i in range(nb):
        if not math.isfinite(pos[i]):
            bad |= 4
        same = same and pos[i] == prev[2 + i]
        prev[2 + i] = pos[i]
    for i in range(nr):
        if not math.isfinite(rates[i]):
            bad |= 4
        same = same and rates[i] == prev[2 + nb + i]
        moving = moving or abs(rates[i]) > still
        prev[2 + nb + i] = rates[i]
    reps[2] = reps[2] + 1.0 if same else 0.0
    if reps[2] >= stale_n and moving:
        bad |= 4 | 16
    # each arm joint
    for i in range(n):
        qi, dqi = q[i], dq[i]
        ok = (math.isfinite(qi) and math.isfinite(dqi)
              and abs(qi - (last[a + i] + last[a + n + i] * dt)) <= limits[6] * tol
              and abs(dqi - last[a + n + i]) <= limits[7] * tol)  # fmt: skip
        reps[3 + i] = reps[3 + i] + 1.0 if qi == prev[a + i] else 0.0
        reps[3 + n + i] = reps[3 + n + i] + 1.0 if dqi == prev[a + n + i] else 0.0
        if abs(dqi) > still and (reps[3 + i] >= stale_n or reps[3 + n + i] >= stale_n):
            ok = False
            bad |= 16
        arm_bad[i] = 0.0 if ok else 1.0
        if not ok:
            bad |= 8
        prev[a + i] = qi
        prev[a + n + i] = dqi
    if bad == 0:
        last[0] = q0
        last[1] = dq0
        for i in range(nb):
            last[2 + i] = pos[i]
        for i in range(nr):
            last[2 + nb + i] = rates[i]
        for i in range(n):
            last[a + i] = q[i]
            last[a + n + i] = dq[i]
    return bad


@kernel
def screen(buf, qr, vr, q, dq, x, theta_w, q0, dx, dq0, R):
    """:func:`screen_sample` of a planar sample, which also loads it into the planar reduced
    state (qr, vr) as it is (R: the wheel radius [m])."""
    n = q.shape[0]
    qr[0] = theta_w
    qr[1] = q0
    vr[0] = dx / R
    vr[1] = dq0
    for i in range(n):
        qr[2 + i] = q[i]
        vr[2 + i] = dq[i]
    return screen_sample(buf, q0, dq0, (x, theta_w), (dx,), q, dq)


@kernel(inline=True)
def screen3d(buf, x, y, psi, q0, theta_r, theta_l, q, v, dpsi, dq0, dq):
    """:func:`screen_sample` of a 3D sample (scalars: a call with tuples costs more)."""
    return screen_sample(buf, q0, dq0, (x, y, psi, theta_r, theta_l), (v, dpsi), q, dq)


class PlanarView:
    """The planar sample's base pair (x, theta_w; dx) and its pitch dynamics."""

    base_fields = "x/theta_w/dx"
    n_pos, n_rate = 2, 1

    def screen(self, buf: np.ndarray, meas: State, q, dq) -> int:
        """:func:`screen_sample` of ``meas`` (arm angles and rates ``q``, ``dq``)."""
        return screen_sample(buf, meas.q0, meas.dq0, (meas.x, meas.theta_w), (meas.dx,), q, dq)

    def __init__(self, robot) -> None:
        self.robot = robot

    @staticmethod
    def split(meas: State):
        """(q0, dq0, base positions, base rates, q, dq) of ``meas``."""
        return meas.q0, meas.dq0, (meas.x, meas.theta_w), (meas.dx,), meas.q, meas.dq

    def advance(self, pos, rates, dt: float) -> tuple[list[float], list[float]]:
        """The base one tick ``dt`` [s] on at its rates."""
        x, th = pos
        (dx,) = rates
        return [x + dx * dt, th + dx / self.robot.R * dt], [dx]

    def _dynamics(self, q0, dq0, pos, rates, q, dq) -> tuple[np.ndarray, np.ndarray]:
        r = self.robot
        qr = np.concatenate(([pos[1], q0], q))
        vr = np.concatenate(([rates[0] / r.R, dq0], dq))
        return r.mass_matrix(qr), r.nonlinear_effects(qr, vr)

    def pitch_acceleration(self, q0, dq0, pos, rates, q, dq, a_rates, a_arm) -> float:
        """The pitch acceleration [rad/s^2] of rows theta_w + q0 of M a + h = S^T tau."""
        M, h = self._dynamics(q0, dq0, pos, rates, q, dq)
        row = M[0] + M[1]
        return -(h[0] + h[1] + row[0] * a_rates[0] / self.robot.R + row[2:] @ a_arm) / row[1]

    def forward(self, q0, dq0, pos, rates, q, dq, tau) -> tuple[list[float], float, np.ndarray]:
        """(base rates', pitch'', arm'') [m/s^2, rad/s^2] of the motors' ``tau``
        (:class:`~twmm_wbc.control.command.Torques`) at this state: M a = S^T tau - h."""
        r = self.robot
        M, h = self._dynamics(q0, dq0, pos, rates, q, dq)
        a = np.linalg.solve(M, r.generalized_torque(tau.tau_w, tau.tau_arm) - h)
        return [r.R * float(a[0])], float(a[1]), a[2:]

    @staticmethod
    def build(q0, dq0, pos, rates, q, dq) -> State:
        """The state of these values."""
        return State.trusted_planar(pos[0], pos[1], q0, q, rates[0], dq0, dq)


class SpatialView:
    """The 3D sample's base (x, y, psi, theta_r, theta_l; v, dpsi) and its pitch dynamics."""

    base_fields = "x/y/psi/theta_r/theta_l/v/dpsi"
    n_pos, n_rate = 5, 2

    @staticmethod
    def screen(buf: np.ndarray, meas: State, q, dq) -> int:
        """:func:`screen3d` of ``meas`` (arm angles and rates ``q``, ``dq``)."""
        return screen3d(buf, meas.x, meas.y, meas.psi, meas.q0, meas.theta_r, meas.theta_l, q,
                        meas.v, meas.dpsi, meas.dq0, dq)  # fmt: skip

    def __init__(self, robot: Robot) -> None:
        self.robot = robot

    @staticmethod
    def split(meas: State):
        """(q0, dq0, base positions, base rates, q, dq) of ``meas``."""
        pos = (meas.x, meas.y, meas.psi, meas.theta_r, meas.theta_l)
        return meas.q0, meas.dq0, pos, (meas.v, meas.dpsi), meas.q, meas.dq

    def advance(self, pos, rates, dt: float) -> tuple[list[float], list[float]]:
        """The base one tick ``dt`` [s] on at its rates (rolling without slip, eq. 5-6)."""
        r = self.robot
        x, y, psi, th_r, th_l = pos
        v, dpsi = rates
        half = 0.5 * r.W * dpsi
        return [x + v * math.cos(psi) * dt, y + v * math.sin(psi) * dt, psi + dpsi * dt,
                th_r + (v + half) / r.R * dt, th_l + (v - half) / r.R * dt], [v, dpsi]  # fmt: skip

    def pitch_acceleration(self, q0, dq0, pos, rates, q, dq, a_rates, a_arm) -> float:
        """The pitch acceleration [rad/s^2] of rows R v + q0 of the reduced dynamics over
        nu = (v, dpsi, dq0, dq_arm), where the wheel motors' torque cancels."""
        r = self.robot
        c = np.concatenate((pos[:3], [q0], pos[3:], q))
        nu = np.concatenate((rates, [dq0], dq))
        M, h = r.dynamics(c, nu)
        row = r.R * M[0] + M[2]
        hc = r.R * h[0] + h[2]
        return -(hc + row[0] * a_rates[0] + row[1] * a_rates[1] + row[3:] @ a_arm) / row[2]

    def forward(self, q0, dq0, pos, rates, q, dq, tau) -> tuple[list[float], float, np.ndarray]:
        """(base rates', pitch'', arm'') [m/s^2, rad/s^2] of the motors' ``tau``
        (:class:`~twmm_wbc.control.command.Torques`) at this state: M a = S^T tau - h."""
        r = self.robot
        c = np.concatenate((pos[:3], [q0], pos[3:], q))
        M, h = r.dynamics(c, np.concatenate((rates, [dq0], dq)))
        a = np.linalg.solve(M, r.generalized_torque(tau.tau_r, tau.tau_l, tau.tau_arm) - h)
        return a[:2].tolist(), float(a[2]), a[3:]

    @staticmethod
    def build(q0, dq0, pos, rates, q, dq) -> State:
        """The state of these values."""
        c = np.concatenate((pos[:3], [q0], pos[3:], q))
        nu = np.concatenate((rates, [dq0], dq))
        return State.trusted(c, nu)


def view_of(robot):
    """The view of ``robot``'s samples: a :class:`SpatialView` of a
    :class:`~twmm_wbc.robot.robot.Robot`, else a :class:`PlanarView`."""
    return SpatialView(robot) if isinstance(robot, Robot) else PlanarView(robot)
