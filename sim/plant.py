"""The exact planar plant: Pinocchio's ABA with rolling without slip, integrated by RK4.

State: a flat chart ``y`` of the Pinocchio model (axle x, pitch q0, each wheel's angle relative
to the body, arm angles) and its velocity ``v``. Every wheel contributes the holonomic rolling
constraint ``x - R (q0 + phi_k) = 0``, written ``A v = 0`` with a constant ``A``. The constrained
acceleration is found from Gauss's principle on top of ABA:

    a_free = ABA(q, v, tau, f_ext),   a = a_free + M^-1 A^T lambda,
    lambda = -(A M^-1 A^T)^-1 A a_free,

with ``M^-1`` from Pinocchio's ABA-based ``computeMinverse``. Because the constraint is linear in
the chart, RK4 keeps it to rounding error; x and the wheel angles are integrated independently, so
the rolling residual ``x - R theta_w`` is a real check of the constraint force.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.model import Robot, UpperToSymmetric, load_robot
from twmm_wbc.state import PhysicalState
from twmm_wbc.validation import as_scalar, as_vector, non_negative, positive


@dataclass
class ExternalForce:
    """A world-frame force on a link over a time window.

    Attributes:
        link: URDF link name (e.g. ``"body"``, ``"link3"``).
        force: (fx, fz) [N] in the world frame.
        start: start time [s]; duration: how long it acts [s].
        point: application point in the link frame [m]; None = the link's CoM.
    """

    link: str
    force: tuple[float, float]
    start: float
    duration: float
    point: tuple[float, float, float] | None = None

    def active(self, t: float) -> bool:
        """Whether the force acts at time ``t`` [s] (window [start, start + duration))."""
        return self.start <= t < self.start + self.duration


@dataclass
class StepInfo:
    """What happened in one plant step.

    Attributes:
        tau_w: wheel torque actually applied [N m] (after saturation).
        tau_arm: arm torques actually applied [N m].
        saturated: True if any torque hit its limit this step.
        saturated_wheel / saturated_arm: which ones did.
    """

    tau_w: float
    tau_arm: np.ndarray
    saturated: bool
    saturated_wheel: bool
    saturated_arm: np.ndarray


class Plant:
    """The simulated robot.

    Args:
        robot: the plant's model (default: the shipped robot). With a payload the plant uses
            ``robot.with_payload(payload)``, so the caller's robot object is left as it was.
        dt: step [s] (default 1 ms).
        substeps: minimum number of RK4 sub-steps per :meth:`step`.
        max_step_angle: accuracy guard [rad]: a step is split into more sub-steps so that no
            joint turns more than this in one sub-step (a falling, whipping arm can reach
            hundreds of rad/s, where a single 1 ms RK4 step loses energy). None disables it;
            a balanced robot moves far slower and gets ``substeps`` sub-steps.
        payload: point mass [kg] at the end-effector frame ``ee``.
        limit_torques: saturate the motor torques at the URDF effort limits.
        arm_damping: viscous friction on the arm joints [N m s/rad] (default none).
        wheel_damping: viscous friction of the wheel motor, on the body-wheel rate [N m s/rad].
    """

    def __init__(
        self,
        robot: Robot | None = None,
        dt: float = 1e-3,
        substeps: int = 1,
        payload: float = 0.0,
        limit_torques: bool = True,
        arm_damping: float = 0.0,
        wheel_damping: float = 0.0,
        max_step_angle: float | None = 0.05,
    ):
        self.robot = robot if robot is not None else load_robot()
        self.dt = positive("dt", dt)
        if not isinstance(substeps, int) or substeps < 1:
            raise TwmmInputError(f"substeps: must be an integer >= 1, got {substeps!r}")
        self.substeps = substeps
        self.max_step_angle = (
            None if max_step_angle is None else positive("max_step_angle", max_step_angle)
        )
        self.limit_torques = bool(limit_torques)
        self.arm_damping = non_negative("arm_damping", arm_damping)
        self.wheel_damping = non_negative("wheel_damping", wheel_damping)
        self.payload = non_negative("payload", payload)
        if self.payload > 0.0:
            if self.robot.ee_frame is None:
                raise TwmmInputError("payload: the robot has no 'ee' frame to carry it")
            self.robot = self.robot.with_payload(self.payload)
        r = self.robot
        self.model = r.model
        self.data = self.model.createData()
        nv = self.model.nv
        k = len(r.wheel_ids)
        A = np.zeros((k, nv))
        for i, iw in enumerate(r.idx_wheels):
            A[i, r.idx_x] = 1.0
            A[i, r.idx_pitch] = -r.R
            A[i, iw] = -r.R
        self.A = A
        self._sym = UpperToSymmetric(nv)
        self.forces: list[ExternalForce] = []
        self._fext = [pin.Force.Zero() for _ in range(self.model.njoints)]
        self._q = np.zeros(self.model.nq)
        self._tau = np.zeros(nv)
        self.t = 0.0
        self.y = np.zeros(nv)
        self.v = np.zeros(nv)
        self.n_saturated = 0
        self.last_substeps = 0
        self._angular = np.array([i for i in range(nv) if i != r.idx_x])

    # ------------------------------------------------------------------ state
    def reset(self, state: PhysicalState | dict | None = None, t: float = 0.0) -> None:
        """Put the plant in a physical state (default: all zero) at time ``t`` [s].

        The state must roll: ``x = R theta_w`` (a dict may give either; the other follows).
        """
        r = self.robot
        if state is None:
            state = PhysicalState(q=np.zeros(r.n_arm), dq=np.zeros(r.n_arm))
        elif isinstance(state, dict):
            state = PhysicalState.from_dict(state, r.n_arm, r.R)
        elif not isinstance(state, PhysicalState):
            raise TwmmInputError(f"state: expected a PhysicalState or dict, got {type(state)}")
        if abs(state.x - r.R * state.theta_w) > 1e-9:
            raise TwmmInputError(
                f"state: x = {state.x} and theta_w = {state.theta_w} do not roll (x = R theta_w)"
            )
        qr, vr = r.reduced(state)
        self.y = r.S @ qr
        self.v = r.S @ vr
        self.t = as_scalar("t", t)
        self.n_saturated = 0

    @property
    def state(self) -> PhysicalState:
        """The current physical state (theta_w from the left wheel)."""
        r, y, v = self.robot, self.y, self.v
        iw = r.idx_wheels[0]
        return PhysicalState(
            x=y[r.idx_x],
            theta_w=y[r.idx_pitch] + y[iw],
            q0=y[r.idx_pitch],
            q=y[r.idx_arm].copy(),
            dx=v[r.idx_x],
            dq0=v[r.idx_pitch],
            dq=v[r.idx_arm].copy(),
        )

    def reduced_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Current ``(qr, vr)`` in the reduced coordinates ``[theta_w, q0, q...]``."""
        r, y, v = self.robot, self.y, self.v
        iw = r.idx_wheels[0]
        qr = np.concatenate(([y[r.idx_pitch] + y[iw], y[r.idx_pitch]], y[r.idx_arm]))
        vr = np.concatenate(([v[r.idx_x] / r.R, v[r.idx_pitch]], v[r.idx_arm]))
        return qr, vr

    def arm_cog(self):
        """The true arm CoG of the current state (payload included), see Robot.arm_cog."""
        return self.robot.arm_cog(*self.reduced_state())

    def rolling_residual(self) -> float:
        """Largest |x - R theta_w| over the wheels [m] (zero when rolling without slip)."""
        r = self.robot
        th = self.y[r.idx_pitch] + self.y[r.idx_wheels]
        return float(np.max(np.abs(self.y[r.idx_x] - r.R * th)))

    # ------------------------------------------------------------------ forces
    def add_force(self, force: ExternalForce) -> None:
        """Apply an external force on a link during its time window."""
        if not self.model.existFrame(force.link):
            links = [f.name for f in self.model.frames if f.type == pin.FrameType.BODY]
            raise TwmmInputError(f"force.link: unknown link {force.link!r}; links: {links}")
        as_vector("force.force", force.force, 2)
        non_negative("force.duration", force.duration)
        as_scalar("force.start", force.start)
        if force.point is not None:
            as_vector("force.point", force.point, 3)
        self.forces.append(force)

    def _fill_fext(self, q: np.ndarray, t: float) -> bool:
        active = [f for f in self.forces if f.active(t)]
        if not active:
            return False
        m, d = self.model, self.data
        for f in self._fext:
            f.setZero()
        pin.forwardKinematics(m, d, q)
        for f in active:
            fid = m.getFrameId(f.link)
            jid = m.frames[fid].parentJoint
            point = self.robot.link_coms.get(f.link, np.zeros(3)) if f.point is None else f.point
            p_joint = m.frames[fid].placement.act(np.asarray(point, dtype=float))
            R = d.oMi[jid].rotation
            f_local = R.T @ np.array([f.force[0], 0.0, f.force[1]])
            self._fext[jid] += pin.Force(f_local, np.cross(p_joint, f_local))
        return True

    # ------------------------------------------------------------------ dynamics
    def _torque_vector(self, tau_w: float, tau_arm: np.ndarray, v: np.ndarray) -> np.ndarray:
        r = self.robot
        tau = self._tau
        tau[:] = 0.0
        k = len(r.idx_wheels)
        tau[r.idx_wheels] = tau_w / k - self.wheel_damping / k * v[r.idx_wheels]
        tau[r.idx_arm] = tau_arm - self.arm_damping * v[r.idx_arm]
        return tau

    def _accel(self, y: np.ndarray, v: np.ndarray, tau_w: float, tau_arm: np.ndarray, t: float):
        m, d = self.model, self.data
        q = self.robot.chart_to_q(y, self._q)
        tau = self._torque_vector(tau_w, tau_arm, v)
        if self.forces and self._fill_fext(q, t):
            a = pin.aba(m, d, q, v, tau, self._fext).copy()  # fext in the joint frames
            Minv = pin.computeMinverse(m, d, q)
        else:
            # computeMinverse(model, data) reuses the factorisation of a WORLD-convention ABA
            a = pin.aba(m, d, q, v, tau, pin.Convention.WORLD).copy()
            Minv = pin.computeMinverse(m, d)
        Minv = self._sym(Minv)
        MiAt = Minv @ self.A.T
        G = self.A @ MiAt
        rhs = -(self.A @ a)
        if G.shape == (2, 2):  # closed form (the usual two wheels)
            det = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
            lam = (
                np.array([G[1, 1] * rhs[0] - G[0, 1] * rhs[1], G[0, 0] * rhs[1] - G[1, 0] * rhs[0]])
                / det
            )
        else:
            lam = np.linalg.solve(G, rhs)
        return a + MiAt @ lam

    def saturate(self, tau_w: float, tau_arm: np.ndarray) -> StepInfo:
        """Validate and clip the torques at the actuator limits."""
        r = self.robot
        tau_w = as_scalar("tau_w", tau_w)
        tau_arm = as_vector("tau_arm", tau_arm, r.n_arm)
        if not self.limit_torques:
            return StepInfo(tau_w, tau_arm, False, False, np.zeros(r.n_arm, dtype=bool))
        lim = r.wheel_effort
        sat_w = abs(tau_w) > lim
        sat_a = np.abs(tau_arm) > r.arm_effort
        if sat_w:
            tau_w = float(np.clip(tau_w, -lim, lim))
        if sat_a.any():
            tau_arm = np.clip(tau_arm, -r.arm_effort, r.arm_effort)
        return StepInfo(tau_w, tau_arm, bool(sat_w or sat_a.any()), bool(sat_w), sat_a)

    def acceleration(self, tau_w: float, tau_arm) -> np.ndarray:
        """Reduced accelerations ``[ddtheta_w, ddq0, ddq...]`` at the current state [rad/s^2]."""
        info = self.saturate(tau_w, tau_arm)
        a = self._accel(self.y, self.v, info.tau_w, info.tau_arm, self.t)
        r = self.robot
        return np.concatenate(([a[r.idx_x] / r.R, a[r.idx_pitch]], a[r.idx_arm]))

    def step(self, tau_w: float, tau_arm) -> StepInfo:
        """Advance by ``dt`` with the motor torques held constant (zero-order hold).

        Args:
            tau_w: wheel motor torque, both wheels together [N m]; it acts on the wheels and
                reacts on the body.
            tau_arm: arm joint torques [N m], one per arm joint.

        Returns:
            What was applied, and whether a torque limit clipped it.
        """
        info = self.saturate(tau_w, tau_arm)
        if info.saturated:
            self.n_saturated += 1
        n_sub = self.substeps
        if self.max_step_angle is not None:
            fastest = float(np.max(np.abs(self.v[self._angular])))
            n_sub = max(n_sub, int(np.ceil(fastest * self.dt / self.max_step_angle)))
        self.last_substeps = n_sub
        h = self.dt / n_sub
        y, v = self.y, self.v
        tw, ta = info.tau_w, info.tau_arm
        t = self.t
        for _ in range(n_sub):
            a1 = self._accel(y, v, tw, ta, t)
            y2, v2 = y + 0.5 * h * v, v + 0.5 * h * a1
            a2 = self._accel(y2, v2, tw, ta, t + 0.5 * h)
            y3, v3 = y + 0.5 * h * v2, v + 0.5 * h * a2
            a3 = self._accel(y3, v3, tw, ta, t + 0.5 * h)
            y4, v4 = y + h * v3, v + h * a3
            a4 = self._accel(y4, v4, tw, ta, t + h)
            y = y + (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4)
            v = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            t += h
        self.y, self.v, self.t = y, v, t
        return info

    # ------------------------------------------------------------------ energy
    def energy(self) -> tuple[float, float]:
        """(kinetic, potential) energy [J] of the current state."""
        q = self.robot.chart_to_q(self.y, self._q)
        ke = pin.computeKineticEnergy(self.model, self.data, q, self.v)
        pe = pin.computePotentialEnergy(self.model, self.data, q)
        return float(ke), float(pe)

    def motor_power(self, tau_w: float, tau_arm) -> float:
        """Power [W] the motors put in: tau_w (dtheta_w - dq0) + sum tau_i dq_i."""
        r, v = self.robot, self.v
        rel = v[r.idx_x] / r.R - v[r.idx_pitch]
        return float(tau_w * rel + np.dot(tau_arm, v[r.idx_arm]))
