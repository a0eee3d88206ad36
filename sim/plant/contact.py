"""The wheels' ground forces of a motion of the 3D plant, and when a wheel would slip or lift.

The plant's motion (c, nu, dnu) satisfies the rolling and no-skid constraints; the ground
forces that make it happen follow from the same robot on a **free-flyer** root
(:func:`twmm_wbc.robot.assembly.free_flyer_twin`): its inverse dynamics of that motion,
minus the motor, friction and external forces, is ``J_c^T F``, the generalized force of the two
ground forces F_r, F_l at the contact points (0, -+W/2, -R) of the vehicle frame:

- each wheel's joint row is -R F_x of its own wheel (the spin equation with its motor torque):
  the longitudinal traction of each wheel;
- the root's vertical force and roll moment give N_r + N_l and N_l - N_r;
- the root's lateral force gives the sum of the lateral forces only: rigid-body statics does
  not split it. **Rule**: it is split in proportion to the normal forces, as Coulomb friction
  at a common slip ratio would (all on one wheel when the other's N is negative, equally if
  their sum is not positive);
- the other rows (the root's x force, pitch and yaw moments, the pitch and arm joints) hold
  identically for an exact motion: ``WheelContact.residual`` reports their largest mismatch.

Forces are the ground's on the robot, in the vehicle frame's axes: x along the heading
(longitudinal), y to the left (lateral), N up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from twmm_wbc.compiled.jit import kernel
from twmm_wbc.robot.chart import pin_configuration
from twmm_wbc.robot.reduction import _apply_nonzeros
from twmm_wbc.robot.robot import Robot

#: Contact statuses: both wheels grip; a wheel needs more than mu N; a wheel's N <= 0.
OK, SLIP, LIFT_OFF = "ok", "slip", "lift-off"


@dataclass
class WheelContact:
    """The ground forces on the wheels at one instant.

    Attributes:
        t: time [s]. N_r, N_l: normal forces [N].
        F_r, F_l: (longitudinal, lateral) traction of each wheel [N].
        status: ``"ok"``, ``"slip"`` or ``"lift-off"``. wheel: ``"right"``/``"left"`` (the one
            that slips or lifts; None when ok).
        residual: largest mismatch of the rows the two contacts cannot change [N, N m]
            (zero for an exact motion).
    """

    t: float
    N_r: float
    N_l: float
    F_r: tuple[float, float]
    F_l: tuple[float, float]
    status: str = OK
    wheel: str | None = None
    residual: float = 0.0

    def ground_force(self, psi: float) -> np.ndarray:
        """The sum of the two ground forces in the world frame [N]."""
        fx, fy = self.F_r[0] + self.F_l[0], self.F_r[1] + self.F_l[1]
        c, s = math.cos(psi), math.sin(psi)
        return np.array([c * fx - s * fy, s * fx + c * fy, self.N_r + self.N_l])


@kernel
def free_flyer_motion(T, s_idx, s_val, lin, rot, c, nu, dnu, y, qp, vp, ap, q, v, a):
    """The free-flyer twin's q, v, a of the motion (c, nu, dnu) (through the planar model's;
    S by its nonzeros s_idx, s_val)."""
    pin_configuration(T, c, lin, rot, y, qp)
    _apply_nonzeros(s_idx, s_val, nu, vp)
    _apply_nonzeros(s_idx, s_val, dnu, ap)
    free_flyer_state(qp, vp, ap, c[2], q, v, a)


@kernel
def free_flyer_state(qp, vp, ap, psi, q, v, a):
    """The free-flyer twin's q, v, a from the planar model's: the root's (x, y, psi) and
    (vx, vy, wz) become a pose at the same height and a twist with no roll, pitch or heave."""
    q[0] = qp[0]
    q[1] = qp[1]
    q[2] = 0.0
    q[3] = 0.0
    q[4] = 0.0
    q[5] = math.sin(0.5 * psi)
    q[6] = math.cos(0.5 * psi)
    for i in range(4, qp.shape[0]):
        q[i + 3] = qp[i]
    _twist(vp, v)
    _twist(ap, a)


@kernel
def _twist(xp, x):
    """A planar-root velocity (vx, vy, wz, joints) as the free flyer's (v, 0, 0, 0, w, joints)."""
    x[0] = xp[0]
    x[1] = xp[1]
    x[2] = 0.0
    x[3] = 0.0
    x[4] = 0.0
    x[5] = xp[2]
    for i in range(3, xp.shape[0]):
        x[i + 3] = xp[i]


@kernel
def distribute(rows, tau_pin, iv_wheels, iv_pitch, R, W, out):
    """The wheels' ground forces from the twin's inverse dynamics ``rows`` (module docstring).

    Args:
        rows: the free flyer's RNEA of the motion [N, N m]. tau_pin: the joint torques per
            planar velocity index (motors, friction; the root's ignored).
        iv_wheels: (right, left) planar velocity indices; iv_pitch: the pitch's.
        out: receives (N_r, N_l, Fx_r, Fy_r, Fx_l, Fy_l, residual).
    """
    fx_r = -(rows[iv_wheels[0] + 3] - tau_pin[iv_wheels[0]]) / R
    fx_l = -(rows[iv_wheels[1] + 3] - tau_pin[iv_wheels[1]]) / R
    fy = rows[1]
    fz = rows[2]
    diff = 2.0 * (rows[3] - R * fy) / W  # N_l - N_r, from the roll moment
    n_r = 0.5 * (fz - diff)
    n_l = 0.5 * (fz + diff)
    total = n_r + n_l
    # the lateral force in proportion to N, all on the grounded wheel when the other lifts
    share = min(max(n_r / total, 0.0), 1.0) if total > 0.0 else 0.5
    fx = fx_r + fx_l
    res = max(abs(rows[0] - fx), abs(rows[4] + R * fx), abs(rows[5] - 0.5 * W * (fx_r - fx_l)))
    for i in range(3, tau_pin.shape[0]):
        if i == iv_wheels[0] or i == iv_wheels[1]:
            continue
        r = rows[i + 3] - tau_pin[i]
        if i == iv_pitch:
            r += R * fx
        res = max(res, abs(r))
    out[0] = n_r
    out[1] = n_l
    out[2] = fx_r
    out[3] = share * fy
    out[4] = fx_l
    out[5] = (1.0 - share) * fy
    out[6] = res


class ContactSolver:
    """The ground forces of a motion of a :class:`~twmm_wbc.robot.robot.Robot`.

    Args:
        robot: the robot (its free-flyer twin ``ff_model`` is used).
    """

    def __init__(self, robot: Robot):
        self.robot = robot
        m = robot.ff_model
        self.q, self.v, self.a = np.zeros(m.nq), np.zeros(m.nv), np.zeros(m.nv)
        self._qp = np.zeros(robot.model.nq)
        self._vp = np.zeros(robot.model.nv)
        self._ap = np.zeros(robot.model.nv)
        self._y = np.zeros(robot.model.nv)
        self._out = np.zeros(7)
        ch = robot.chart
        #: what solve_twin reads (the twin's model and data are the robot's, updated in place)
        self._twin = (m, robot.ff_data, ch.iv_wheels, ch.iv_pitch, robot.R, robot.W, self._out)

    def solve(self, c: np.ndarray, nu: np.ndarray, dnu: np.ndarray, tau_pin: np.ndarray,
              t: float = 0.0, mu: float | None = None, fext: list | None = None
              ) -> WheelContact:  # fmt: skip
        """The ground forces of the motion (c, nu, dnu) under the joint torques ``tau_pin``.

        Args:
            c, nu, dnu: the state and its acceleration (:mod:`twmm_wbc.robot.chart`).
            tau_pin: the motor and friction torques per Pinocchio velocity of the planar model
                (root rows ignored) [N m].
            t: the time to report [s]. mu: friction coefficient (None: no slip check).
            fext: Pinocchio's per-joint external forces (planar model's joint ids), or None.
        """
        ch = self.robot.chart
        q, v, a = self.q, self.v, self.a
        free_flyer_motion(ch.T, ch.s_idx, ch.s_val, ch.lin, ch.rot, c, nu, dnu, self._y,
                          self._qp, self._vp, self._ap, q, v, a)  # fmt: skip
        return self.solve_twin(q, v, a, tau_pin, t, mu, fext)

    def solve_twin(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, tau_pin: np.ndarray,
                   t: float = 0.0, mu: float | None = None, fext: list | None = None
                   ) -> WheelContact:  # fmt: skip
        """:meth:`solve` from the free-flyer twin's q, v, a of the motion
        (:func:`free_flyer_motion`; the plant's stepper leaves them); the other arguments as
        :meth:`solve`."""
        m, d, iv_wheels, iv_pitch, R, W, o = self._twin
        rows = pin.rnea(m, d, q, v, a) if fext is None else pin.rnea(m, d, q, v, a, fext)
        distribute(rows, tau_pin, iv_wheels, iv_pitch, R, W, o)
        n_r, n_l, fx_r, fy_r, fx_l, fy_l, res = o.tolist()
        out = WheelContact(t, n_r, n_l, (fx_r, fy_r), (fx_l, fy_l), OK, None, res)
        classify(out, mu)
        return out


def sagittal_contact(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray,
                     a: np.ndarray, push: np.ndarray, t: float) -> WheelContact:  # fmt: skip
    """The ground forces on a robot that does not turn, from its momentum balance: the ground
    force is ``m a_com - m g - push``, carried half by each wheel (no lateral force).

    Args:
        model, data: the robot's Pinocchio model (in the x-z plane) and its data.
        q, v, a: its configuration, velocity and acceleration.
        push: the external forces acting (fx, fz) [N], world frame.
        t: the time [s].

    Returns:
        The ground forces, ``"lift-off"`` when the normal force is <= 0 (no friction limit:
        never ``"slip"``), residual 0.
    """
    pin.centerOfMass(model, data, q, v, a)
    mass = pin.computeTotalMass(model)
    acc, g = data.acom[0], model.gravity.linear
    fx = 0.5 * float(mass * (acc[0] - g[0]) - push[0])  # per wheel
    n = 0.5 * float(mass * (acc[2] - g[2]) - push[1])
    contact = WheelContact(t, n, n, (fx, 0.0), (fx, 0.0))
    classify(contact, None)
    return contact


def classify(contact: WheelContact, mu: float | None) -> None:
    """Set ``status`` and ``wheel``: lift-off when a normal force is <= 0 (the lower one),
    else slip when a wheel's traction exceeds mu N (the one with the larger ratio)."""
    n_r, n_l = contact.N_r, contact.N_l
    if n_r <= 0.0 or n_l <= 0.0:
        contact.status, contact.wheel = LIFT_OFF, "right" if n_r <= n_l else "left"
        return
    if mu is None:
        return
    ratio_r = math.hypot(contact.F_r[0], contact.F_r[1]) / n_r
    ratio_l = math.hypot(contact.F_l[0], contact.F_l[1]) / n_l
    if max(ratio_r, ratio_l) > mu:
        contact.status, contact.wheel = SLIP, "right" if ratio_r >= ratio_l else "left"
