"""The sagittal view of a 3D robot: the paper's planar quantities, read off the 3D model.

A :class:`SagittalView` (``Robot.sagittal``) gives a
:class:`~twmm_wbc.robot.robot.Robot` the paper's planar
coordinates and queries: the reduced coordinates ``qr = [theta_w, q0, q1..qn]``,
``vr = [dtheta_w, dq0, dq1..dqn]`` (theta_w the mean of the two wheel angles, ``v = R
dtheta_w``), the reduced M and h over (theta_w, q0, arm), the gravity and its Jacobian, the
arm CoG (x, z) with its Jacobian over (q0, arm), the VDIP and the static equilibria. Everything
is in the vehicle frame, so the view at any heading psi gives the same numbers; on the paper's
robot they are the sagittal plant's planar model's (tests/test_sagittal.py). The parts that
work in the planar coordinates (the balancers, the pitch models, the joint hold, a plugin's
planar-only arm task) are built from it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..compiled.jit import kernel
from ..errors import RobotDescriptionError
from ..validation import as_scalar, as_vector
from .cog import ArmCoG
from .equilibrium import cog_equilibrium_pitch
from .vdip import VDIPState

if TYPE_CHECKING:
    from .robot import Robot

__all__ = ["SagittalView", "check_sagittal", "sagittal_dynamics"]


@kernel
def sagittal_dynamics(M, h, R, Ms, hs):
    """The 3D reduced dynamics over nu = (v, dpsi, dq0, dq) in the planar coordinates
    (theta_w, q0, arm), into ``Ms``, ``hs``: v = R dtheta_w, the yaw row and column dropped
    (its acceleration's coupling is left to the DOBs; h keeps the yaw rate's terms)."""
    n = Ms.shape[0]
    for a in range(n):
        ia = 0 if a == 0 else a + 1
        sa = R if a == 0 else 1.0
        hs[a] = sa * h[ia]
        for b in range(n):
            ib = 0 if b == 0 else b + 1
            sb = R if b == 0 else 1.0
            Ms[a, b] = sa * sb * M[ia, ib]


class SagittalView:
    """A 3D robot seen in its sagittal plane, with the planar robot's names and queries.

    Args:
        robot: the :class:`~twmm_wbc.robot.robot.Robot`.
        psi: the heading [rad] the planar state is placed at in the world (the quantities are
            in the vehicle frame and do not depend on it). dpsi: the yaw rate [rad/s] the
            rates carry (0: driving straight; h then keeps the yaw rate's terms).

    Attributes:
        robot, psi, dpsi; R, tread [m]; n_arm; n = 2 + n_arm (size of qr, vr); l0 [m];
        gravity [m/s^2]; lower, upper [rad], velocity_limit [rad/s], arm_effort [N m]: the
        arm's limits; wheel_effort: both wheel motors together [N m]; body_com: the body's
        CoM (x, z) in the body frame [m]; wheel_mass, body_mass, arm_mass, total_mass [kg]
        (the robot's, a payload included); ee_frame; name.
    """

    #: the kind of robot the parts built from this view run on (:mod:`twmm_wbc.control.registry`)
    robot_kind = "spatial"

    def __init__(self, robot, psi: float = 0.0, dpsi: float = 0.0):
        self.robot = robot
        self.psi = as_scalar("psi", psi)
        self.dpsi = as_scalar("dpsi", dpsi)
        self.name = robot.name
        self.R, self.tread = robot.R, robot.W
        self.n_arm = robot.n_arm
        self.n = 2 + robot.n_arm
        self.l0 = robot.l0
        self.gravity = robot.gravity
        self.lower, self.upper = robot.lower, robot.upper
        self.velocity_limit = robot.velocity_limit
        self.arm_effort = robot.arm_effort
        self.wheel_effort = float(np.sum(robot.wheel_effort))
        self.ee_frame = robot.ee_frame
        lever = robot.model.inertias[robot.pitch_id].lever
        self.body_com = (float(lever[0]), float(lever[2]))
        # the reduced rates (dtheta_w, dq0, dq) -> nu = (v, dpsi, dq0, dq) at dpsi = 0
        P = np.zeros((robot.n, self.n))
        P[0, 0] = robot.R
        P[2:, 1:] = np.eye(1 + self.n_arm)
        self._P = P

    # the masses follow the robot's (a payload set in place changes them)
    @property
    def wheel_mass(self) -> float:
        """Both wheels [kg]."""
        return self.robot.wheel_mass

    @property
    def body_mass(self) -> float:
        """The body [kg]."""
        return self.robot.body_mass

    @property
    def arm_mass(self) -> float:
        """The arm, a payload included [kg]."""
        return self.robot.arm_mass

    @property
    def total_mass(self) -> float:
        """The whole robot [kg]."""
        return self.robot.total_mass

    def at_heading(self, psi: float, dpsi: float = 0.0) -> SagittalView:
        """The same view with the state placed at heading ``psi`` [rad], yaw rate ``dpsi``."""
        return SagittalView(self.robot, psi, dpsi)

    # ------------------------------------------------------------------ coordinates
    def chart(self, qr, vr=None) -> tuple[np.ndarray, np.ndarray]:
        """The 3D chart c and rates nu of the planar state (equal wheels, at the view's
        heading: the axle at R theta_w along it from the origin).

        Args:
            qr: [theta_w, q0, q1..qn] [rad]; vr: its rates [rad/s] (None: zero).
        """
        qr = as_vector("qr", qr, self.n)
        vr = np.zeros(self.n) if vr is None else as_vector("vr", vr, self.n)
        s = self.R * qr[0]
        c = np.concatenate(([s * math.cos(self.psi), s * math.sin(self.psi), self.psi, qr[1],
                             qr[0], qr[0]], qr[2:]))  # fmt: skip
        nu = self._P @ vr
        nu[1] = self.dpsi
        return c, nu

    def reduced(self, state) -> tuple[np.ndarray, np.ndarray]:
        """The planar state (qr, vr) of a :class:`~twmm_wbc.robot.state.State` (:meth:`chart`'s
        inverse driving straight; :meth:`from_chart`)."""
        if state.n_arm != self.n_arm:
            raise RobotDescriptionError(
                f"state.q: the robot has {self.n_arm} arm joints, the state {state.n_arm}"
            )
        return self.from_chart(state.chart(), state.rates())

    def from_chart(self, c, nu) -> tuple[np.ndarray, np.ndarray]:
        """The planar state (qr, vr) of a chart and rates: theta_w the mean wheel angle,
        dtheta_w = v / R (the yaw rate is dropped)."""
        c, nu = self.robot.chart.check(c, nu)
        qr = np.concatenate(([0.5 * (c[4] + c[5]), c[3]], c[6:]))
        vr = np.concatenate(([nu[0] / self.R, nu[2]], nu[3:]))
        return qr, vr

    # ------------------------------------------------------------------ dynamics
    def _rows(self, g: np.ndarray) -> np.ndarray:
        """A reduced 3D generalized force over nu in the planar rows (theta_w, q0, arm)."""
        return np.concatenate(([self.R * g[0]], g[2:]))

    def dynamics(self, qr, vr) -> tuple[np.ndarray, np.ndarray]:
        """(M, h) over (theta_w, q0, arm) [kg m^2, N m] (:func:`sagittal_dynamics` of the 3D
        reduced dynamics at :meth:`chart`)."""
        M3, h3 = self.robot.dynamics(*self.chart(qr, vr))
        M, h = np.empty((self.n, self.n)), np.empty(self.n)
        sagittal_dynamics(M3, h3, self.R, M, h)
        return M, h

    def mass_matrix(self, qr) -> np.ndarray:
        """Reduced inertia matrix over (theta_w, q0, arm) [kg m^2]."""
        return self.dynamics(qr, None)[0]

    def nonlinear_effects(self, qr, vr) -> np.ndarray:
        """Reduced Coriolis, centrifugal and gravity vector over (theta_w, q0, arm) [N m]."""
        return self.dynamics(qr, vr)[1]

    def generalized_gravity(self, qr) -> np.ndarray:
        """Reduced gravity vector over (theta_w, q0, arm) [N m]."""
        return self._rows(self.robot.generalized_gravity(self.chart(qr)[0]))

    def gravity_jacobian(self, qr) -> np.ndarray:
        """d g_r / d qr, the reduced gravity's Jacobian over (theta_w, q0, arm) [N m / rad]
        (Pinocchio's ``computeGeneralizedGravityDerivatives``; the LQR's linearisation)."""
        r = self.robot
        q = r.q_pin(self.chart(qr)[0])
        dg = pin.computeGeneralizedGravityDerivatives(r.model, r.data, q)
        SP = r.S @ self._P
        return SP.T @ dg @ SP

    def generalized_torque(self, tau_w: float, tau_arm) -> np.ndarray:
        """The motors' reduced generalized force over (theta_w, q0, arm) [N m], both wheel
        motors at tau_w / 2 (their reaction on the body included)."""
        half = 0.5 * as_scalar("tau_w", tau_w)
        return self._rows(self.robot.generalized_torque(half, half, tau_arm))

    # ------------------------------------------------------------------ arm CoG, VDIP
    def arm_cog(self, qr, vr) -> ArmCoG:
        """The arm CoG (x, z) in the vehicle frame with its 2 x (1 + n) Jacobian over
        (q0, arm), rate and drift (the x, z rows of the 3D one; eq. 7-8, 46)."""
        cog = self.robot.arm_cog(*self.chart(qr, vr))
        return ArmCoG(cog.pos[[0, 2]], cog.vel[[0, 2]], cog.J[[0, 2]], cog.dJdq[[0, 2]],
                      cog.mass)  # fmt: skip

    def vdip(self, qr, vr) -> VDIPState:
        """The virtual double inverted pendulum of the sagittal plane (eq. 7-11)."""
        return self.robot.vdip(*self.chart(qr, vr))

    # ------------------------------------------------------------------ statics
    def static_equilibrium_pitch(self, q_arm) -> float:
        """Pitch [rad] that balances with zero wheel torque and the arm held at ``q_arm``."""
        return self.robot.static_equilibrium_pitch(q_arm)

    def cog_equilibrium_pitch(self, x_cog: float) -> float:
        """Pitch [rad] that balances while the arm holds its CoG at ``x_cog`` [m] in the
        vehicle frame (:func:`~twmm_wbc.robot.equilibrium.cog_equilibrium_pitch`)."""
        return cog_equilibrium_pitch(self.body_mass, self.body_com, self.arm_mass, x_cog)

    def lean_acceleration(self, qr, cog_held: bool) -> float:
        """The base's steady acceleration per unit tan(lean) beyond the equilibrium [m/s^2]:
        what velocity mode's lean buys (docs/robot-3d.md, "Speed or position").

        Accelerating at a with a constant lean, the lever point L = R / beta of eq. 32 moves
        with the base and a = L gamma(q0): to first order in the lean delta, a = g R Z delta /
        (M_ww + M_w0), Z the mass moment [kg m] above the axle of what leans with the body,
        (M_ww, M_w0) the wheel row of the reduced inertia. A rigid robot (the arm held) leans
        whole, Z = M_w0 / R and about g; a CoG task holds the arm's CoG in the vehicle frame,
        so only the body leans and a lean buys 3-4 times less on a mounted arm.

        Args:
            qr: the reduced state [theta_w, q0, q1..qn] [rad] the inertia is taken at.
            cog_held: a CoG task holds the arm's CoG (False: the arm leans with the body).

        Returns:
            g R Z / (M_ww + M_w0) [m/s^2] at the equilibrium pitch, or the gravity if that is
            not a positive number (nothing above the axle).
        """
        qr = as_vector("qr", qr, self.n)
        M = self.mass_matrix(qr)
        cx, cz = self.body_com
        if cog_held:
            x_cog = float(self.arm_cog(qr, None).pos[0])
            q0 = self.cog_equilibrium_pitch(x_cog)
        else:
            q0 = self.static_equilibrium_pitch(qr[2:])
        z = self.body_mass * (cz * math.cos(q0) - cx * math.sin(q0))
        if not cog_held:
            at_eq = np.concatenate(([qr[0], q0], qr[2:]))
            z += self.arm_mass * float(self.arm_cog(at_eq, None).pos[1])
        accel = self.gravity * self.R * z / (M[0, 0] + M[0, 1])
        return accel if accel > 0.0 and math.isfinite(accel) else self.gravity


def check_sagittal(robot: Robot, what: str = "sagittal") -> None:
    """Raise unless ``robot`` can be driven through its sagittal view (every arm joint revolute
    about the body's y axis); ``what`` names the asker in the message.

    Raises:
        RobotDescriptionError: naming the joints that turn out of the sagittal plane.
    """
    off = _out_of_plane_joints(robot)
    if off:
        raise RobotDescriptionError(
            f"{what} ({robot.name}): driving a robot through its sagittal view needs every "
            f"arm joint revolute about the body's y axis; {', '.join(map(repr, off))} turn(s) "
            "out of the sagittal plane: drive this robot in 3D (sagittal=False)"
        )


def _out_of_plane_joints(robot: Robot) -> list[str]:
    """The arm joints of ``robot`` that are not revolute about the body's +y axis at the zero
    posture (the sagittal plane's rule)."""
    m = robot.model
    d = m.createData()
    q = pin.neutral(m)
    pin.forwardKinematics(m, d, q)
    body = d.oMi[robot.pitch_id].rotation
    out = []
    for j in robot.arm_ids:
        if m.joints[j].nv != 1:
            out.append(m.names[j])
            continue
        iv = m.joints[j].idx_v
        # the joint's motion subspace in its own frame: a revolute joint's axis is the angular part
        motion = pin.computeJointJacobian(m, d, q, j)[:, iv]
        axis = body.T @ d.oMi[j].rotation @ motion[3:]
        if not (np.allclose(motion[:3], 0.0) and np.allclose(axis, (0.0, 1.0, 0.0))):
            out.append(m.names[j])
    return out
