"""The exact planar plant: Pinocchio's ABA with rolling without slip, integrated by RK4.

Two formulations of the same dynamics (``Plant(method=...)``):

``"rolling"`` (default, fast): the rolling constraint is built into the model. Each wheel's
angle is tied to the axle, theta_w = x / R, so a wheel contributes its mass to the axle's
translation and its axial inertia I_w to x as the armature I_w / R^2; the rest of the wheel's
inertia tensor plays no part in planar motion (its angular velocity stays along y, about which
I_yy is invariant). The wheels are locked onto the body with Pinocchio's ``buildReducedModel``
and their rotational inertia moved from the body to that armature. One ABA per RK4 stage then
gives the constrained motion; the motor torque tau_m acts on theta_w - q0 and so enters as the
generalized forces (tau_m / R on x, -tau_m on q0). This is exact when every wheel's CoM lies on
its axis (checked at construction).

``"constrained"`` (the reference): the full model, with each wheel's angle relative to the body
as its own coordinate, and every wheel's holonomic rolling constraint ``x - R (q0 + phi_k) = 0``,
``A v = 0``, enforced by Gauss's principle on top of ABA:

    a_free = ABA(q, v, tau, f_ext),   a = a_free + M^-1 A^T lambda,
    lambda = -(A M^-1 A^T)^-1 A a_free,

with ``M^-1`` from Pinocchio's ABA-based ``computeMinverse``. x and the wheel angles are
integrated independently, so the rolling residual ``x - R theta_w`` checks the constraint force.

The two agree to rounding (tests/test_plant.py); either way the state is exposed in the full
model's chart ``y`` / ``v`` (axle x, pitch, wheel angles relative to the body, arm angles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from twmm_wbc.errors import RobotDescriptionError, TwmmInputError
from twmm_wbc.jit import kernel
from twmm_wbc.model import Robot, UpperToSymmetric, load_robot
from twmm_wbc.state import PhysicalState
from twmm_wbc.validation import as_scalar, as_vector, non_negative, one_of, positive

METHODS = ("rolling", "constrained")


@kernel
def _with_friction(tau0, D, v, tau):
    """tau = tau0 + D v: the torque at rate v (viscous friction is linear in v)."""
    n = tau0.shape[0]
    for i in range(n):
        t = tau0[i]
        for j in range(n):
            t += D[i, j] * v[j]
        tau[i] = t


@kernel
def _rk4_stage(y, v, ys, vs, a, w, c, acc_y, acc_v, tau0, D, tau):
    """One RK4 stage of y' = v, v' = a(y, v) in place.

    (ys, vs) is the stage state whose acceleration is ``a``: it is added to the weighted sums
    (acc_y += w vs, acc_v += w a), then replaced by the next stage state y + c vs,
    v + c a, whose torque ``tau = tau0 + D vs`` (viscous friction is linear in v) is returned
    in ``tau``.
    """
    n = y.shape[0]
    for i in range(n):
        acc_y[i] += w * vs[i]
        acc_v[i] += w * a[i]
        ys[i] = y[i] + c * vs[i]
        vs[i] = v[i] + c * a[i]
    _with_friction(tau0, D, vs, tau)


@kernel
def _rk4_begin(y, v, ys, vs, acc_y, acc_v, tau0, D, tau):
    """Start an RK4 step: stage state = (y, v), zero sums, its torque tau = tau0 + D v."""
    n = y.shape[0]
    for i in range(n):
        ys[i] = y[i]
        vs[i] = v[i]
        acc_y[i] = 0.0
        acc_v[i] = 0.0
    _with_friction(tau0, D, v, tau)


@kernel
def _rk4_last(y, v, vs, a, acc_y, acc_v, h6, angular):
    """The last stage (weight 1) and the update y += h/6 acc_y, v += h/6 acc_v; returns the
    largest |v| over the ``angular`` indices (for the next step's sub-steps)."""
    for i in range(y.shape[0]):
        y[i] += h6 * (acc_y[i] + vs[i])
        v[i] += h6 * (acc_v[i] + a[i])
    fastest = 0.0
    for k in range(angular.shape[0]):
        fastest = max(fastest, abs(v[angular[k]]))
    return fastest


@kernel
def _torque0(tau_w, tau_arm, w_idx, w_gain, arm_idx, tau0):
    """The torque vector without friction: tau0[w_idx[k]] = w_gain[k] tau_w, tau0[arm] = tau_arm."""
    for i in range(tau0.shape[0]):
        tau0[i] = 0.0
    for k in range(w_idx.shape[0]):
        tau0[w_idx[k]] += w_gain[k] * tau_w
    for k in range(arm_idx.shape[0]):
        tau0[arm_idx[k]] = tau_arm[k]


@kernel
def _saturate(tau_w, tau_arm, wheel_limit, arm_effort, limit, out_arm, sat_arm, w_idx, w_gain,
              arm_idx, tau0):  # fmt: skip
    """Clip the torques at the actuator limits (when ``limit``) and fill the plant's torque
    vector without friction (:func:`_torque0`); returns (tau_w applied, wheel clipped,
    any arm clipped, all finite)."""
    finite = math.isfinite(tau_w)
    any_arm = False
    for i in range(tau_arm.shape[0]):
        t = tau_arm[i]
        finite = finite and math.isfinite(t)
        lim = arm_effort[i]
        s = limit and abs(t) > lim
        sat_arm[i] = s
        any_arm = any_arm or s
        out_arm[i] = (lim if t > 0 else -lim) if s else t
    sat_w = limit and abs(tau_w) > wheel_limit
    if sat_w:
        tau_w = wheel_limit if tau_w > 0 else -wheel_limit
    _torque0(tau_w, out_arm, w_idx, w_gain, arm_idx, tau0)
    return tau_w, sat_w, any_arm, finite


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
        method: ``"rolling"`` (one ABA per RK4 stage on the model with the rolling constraint
            built in) or ``"constrained"`` (the full model with the constraint force); see the
            module docstring. Both are exact; ``"rolling"`` is about 5x faster.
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
        method: str = "rolling",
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
        self.method = one_of("method", method, METHODS)
        if self.payload > 0.0:
            if self.robot.ee_frame is None:
                raise TwmmInputError("payload: the robot has no 'ee' frame to carry it")
            self.robot = self.robot.with_payload(self.payload)
        r = self.robot
        #: the full model (wheels as joints): energy, the chart y / v, the viewer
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
        self._q = np.zeros(self.model.nq)
        if self.method == "rolling":
            self._setup_rolling()
        else:
            self._setup_constrained()
        arm = self._arm_idx  # arm rates in the integrated model; a slice when contiguous
        contiguous = len(arm) and np.array_equal(arm, np.arange(arm[0], arm[0] + len(arm)))
        self._arm_slice = slice(arm[0], arm[0] + len(arm)) if contiguous else arm
        self._fext = [pin.Force.Zero() for _ in range(self._model.njoints)]
        n = self._model.nv
        self._y = np.zeros(n)
        self._v = np.zeros(n)
        self._ys = np.zeros(n)
        self._vs = np.zeros(n)
        self._acc_y = np.zeros(n)
        self._acc_v = np.zeros(n)
        self._tau0 = np.zeros(n)
        self._tau = np.zeros(n)
        self._angular = np.array([i for i in range(n) if i != self._ix], dtype=np.int64)
        self._fastest = 0.0
        self.t = 0.0
        self.n_saturated = 0
        self.last_substeps = 0

    # ------------------------------------------------------------------ the two formulations
    def _setup_constrained(self) -> None:
        r = self.robot
        self._model, self._data = self.model, self.data
        nv = self.model.nv
        self._ix, self._ip = r.idx_x, r.idx_pitch
        # tau = tau0 + D v: the motor torque split over the wheels, the friction on their rates
        k = len(r.idx_wheels)
        self._w_idx = np.asarray(r.idx_wheels, dtype=np.int64)
        self._w_gain = np.full(k, 1.0 / k)
        self._arm_idx = np.asarray(r.idx_arm, dtype=np.int64)
        D = np.zeros((nv, nv))
        for iw in r.idx_wheels:
            D[iw, iw] = -self.wheel_damping / k
        for ia in r.idx_arm:
            D[ia, ia] = -self.arm_damping
        self._D = D
        self._accel = self._accel_constrained

    def _setup_rolling(self) -> None:
        r, m = self.robot, self.model
        for j in r.wheel_ids:
            c = m.inertias[j].lever
            if np.linalg.norm(c) > 1e-12:
                raise RobotDescriptionError(
                    f"urdf: wheel {m.names[j]!r} has its CoM off its axis ({c.tolist()} m); "
                    "use Plant(method='constrained')"
                )
        red = pin.buildReducedModel(m, list(r.wheel_ids), pin.neutral(m))
        if red.nq != red.nv:
            raise RobotDescriptionError(
                "urdf: Plant(method='rolling') needs one configuration per arm joint (revolute "
                "joints); use Plant(method='constrained')"
            )
        pitch = red.getJointId("pitch")
        # buildReducedModel merged each wheel, inertia and all, into the body: keep its mass on
        # the axle and move its axial inertia to the armature of x (theta_w = x / R).
        params = red.inertias[pitch].toDynamicParameters()
        armature = 0.0
        for j in r.wheel_ids:
            wheel = m.jointPlacements[j].act(m.inertias[j])
            point = pin.Inertia(wheel.mass, wheel.lever, np.zeros((3, 3)))
            params = params - wheel.toDynamicParameters() + point.toDynamicParameters()
            armature += m.inertias[j].inertia[1, 1] / r.R**2
        red.inertias[pitch] = pin.Inertia.FromDynamicParameters(params)
        ix = red.joints[red.getJointId("base_x")].idx_v
        ip = red.joints[pitch].idx_v
        red.armature[ix] += armature
        self._model, self._data = red, red.createData()
        self._ix, self._ip = ix, ip
        self._arm_idx = np.array([red.joints[red.getJointId(n)].idx_v for n in r.arm_joint_names],
                                 dtype=np.int64)  # fmt: skip
        # motor torque tau_m on theta_w - q0 = x / R - q0: (tau_m / R) on x, -tau_m on q0;
        # tau_m = tau_w - c (dx / R - dq0)
        self._w_idx = np.array([ix, ip], dtype=np.int64)
        self._w_gain = np.array([1.0 / r.R, -1.0])
        n = red.nv
        D = np.zeros((n, n))
        rel = np.zeros(n)
        rel[ix], rel[ip] = 1.0 / r.R, -1.0
        D[:] = -self.wheel_damping * np.outer(rel, rel)
        for ia in self._arm_idx:
            D[ia, ia] = -self.arm_damping
        self._D = D
        self._accel = self._accel_rolling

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
        self._set_chart(r.S @ qr, r.S @ vr)
        self.t = as_scalar("t", t)
        self.n_saturated = 0

    def _set_chart(self, y: np.ndarray, v: np.ndarray) -> None:
        r = self.robot
        if self.method == "constrained":
            self._y[:] = y
            self._v[:] = v
        else:
            for src, dst in ((y, self._y), (v, self._v)):
                dst[self._ix] = src[r.idx_x]
                dst[self._ip] = src[r.idx_pitch]
                dst[self._arm_idx] = src[r.idx_arm]
        self._fastest = float(np.max(np.abs(self._v[self._angular]), initial=0.0))

    def _full_chart(self, z: np.ndarray, wheels: np.ndarray) -> np.ndarray:
        r = self.robot
        out = np.empty(self.model.nv)
        out[r.idx_x] = z[self._ix]
        out[r.idx_pitch] = z[self._ip]
        out[r.idx_wheels] = wheels
        out[r.idx_arm] = z[self._arm_idx]
        return out

    @property
    def y(self) -> np.ndarray:
        """Configuration in the full model's chart (x, pitch, wheels relative to the body, arm)
        [m, rad]; a copy. Assigning a rolling chart moves the plant there."""
        if self.method == "constrained":
            return self._y.copy()
        z = self._y
        return self._full_chart(z, z[self._ix] / self.robot.R - z[self._ip])

    @y.setter
    def y(self, value) -> None:
        self._set_chart(as_vector("y", value, self.model.nv), self.v)

    @property
    def v(self) -> np.ndarray:
        """Velocity in the full model's chart [m/s, rad/s]; a copy (assignable, as ``y``)."""
        if self.method == "constrained":
            return self._v.copy()
        z = self._v
        return self._full_chart(z, z[self._ix] / self.robot.R - z[self._ip])

    @v.setter
    def v(self, value) -> None:
        self._set_chart(self.y, as_vector("v", value, self.model.nv))

    @property
    def state(self) -> PhysicalState:
        """The current physical state (theta_w from the left wheel)."""
        r, y, v = self.robot, self._y, self._v
        ix, ip, arm = self._ix, self._ip, self._arm_slice
        if self.method == "constrained":
            theta_w = y[ip] + y[r.idx_wheels[0]]
        else:
            theta_w = y[ix] / r.R
        return PhysicalState.trusted(
            float(y[ix]), float(theta_w), float(y[ip]), y[arm].copy(), float(v[ix]),
            float(v[ip]), v[arm].copy(),
        )  # fmt: skip

    def reduced_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Current ``(qr, vr)`` in the reduced coordinates ``[theta_w, q0, q...]``."""
        st = self.state
        return st.reduced(self.robot.R)

    def arm_cog(self, out=None):
        """The true arm CoG of the current state (payload included), see Robot.arm_cog."""
        return self.robot.arm_cog(*self.reduced_state(), out=out)

    def rolling_residual(self) -> float:
        """Largest |x - R theta_w| over the wheels [m] (zero when rolling without slip)."""
        r, y = self.robot, self.y
        th = y[r.idx_pitch] + y[r.idx_wheels]
        return float(np.max(np.abs(y[r.idx_x] - r.R * th)))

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

    def _fill_fext(self, q: np.ndarray, t: float, tau: np.ndarray) -> bool:
        """Joint-frame forces of the active external forces into self._fext (and, on the
        rolling model, the part of a force on a wheel that turns the wheel into ``tau``)."""
        active = [f for f in self.forces if f.active(t)]
        if not active:
            return False
        m, d = self._model, self._data
        for f in self._fext:
            f.setZero()
        pin.forwardKinematics(m, d, q)
        wheel_links = self._wheel_links()
        for f in active:
            fid = m.getFrameId(f.link)
            jid = m.frames[fid].parentJoint
            point = self.robot.link_coms.get(f.link, np.zeros(3)) if f.point is None else f.point
            p_joint = m.frames[fid].placement.act(np.asarray(point, dtype=float))
            R = d.oMi[jid].rotation
            f_world = np.array([f.force[0], 0.0, f.force[1]])
            if self.method == "rolling" and f.link in wheel_links:
                # The wheel turns with theta_w = x / R: the moment of the force about the axle
                # is a generalized force on x of moment / R, and the force itself acts at the
                # axle. The point turns with the wheel: find it on the full model.
                p_axle, lever = self._wheel_lever(q, f.link, point)
                moment = lever[2] * f_world[0] - lever[0] * f_world[2]
                tau[self._ix] += moment / self.robot.R
                p_joint = p_axle
            f_local = R.T @ f_world
            self._fext[jid] += pin.Force(f_local, np.cross(p_joint, f_local))
        return True

    def _wheel_lever(self, y: np.ndarray, link: str, point) -> tuple[np.ndarray, np.ndarray]:
        """For a point on a wheel link at the rolling model's configuration ``y``: the wheel's
        axle point in the body's joint frame, and the world vector from the axle to the point."""
        m, d, r = self.model, self.data, self.robot
        full = self._full_chart(y, y[self._ix] / r.R - y[self._ip])
        pin.forwardKinematics(m, d, r.chart_to_q(full, self._q))
        fid = m.getFrameId(link)
        jw = m.frames[fid].parentJoint
        oMf = pin.updateFramePlacement(m, d, fid)
        lever = oMf.act(np.asarray(point, dtype=float)) - d.oMi[jw].translation
        return m.jointPlacements[jw].translation.copy(), lever

    def _wheel_links(self) -> set[str]:
        m, wheels = self.model, set(self.robot.wheel_ids)
        return {f.name for f in m.frames if f.parentJoint in wheels}

    # ------------------------------------------------------------------ dynamics
    def _accel_rolling(self, y: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float):
        m, d = self._model, self._data
        if self.forces and self._fill_fext(y, t, tau):
            return pin.aba(m, d, y, v, tau, self._fext)
        return pin.aba(m, d, y, v, tau)

    def _accel_constrained(self, y: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float):
        m, d = self.model, self.data
        q = self.robot.chart_to_q(y, self._q)
        if self.forces and self._fill_fext(q, t, tau):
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
        if type(tau_w) is not float:
            tau_w = as_scalar("tau_w", tau_w)
        if not (
            type(tau_arm) is np.ndarray
            and tau_arm.dtype == np.float64
            and tau_arm.shape == (r.n_arm,)
        ):
            tau_arm = as_vector("tau_arm", tau_arm, r.n_arm)
        out = np.empty(r.n_arm)
        sat_a = np.empty(r.n_arm, dtype=np.bool_)
        tw, sat_w, any_a, finite = _saturate(tau_w, tau_arm, r.wheel_effort, r.arm_effort,
                                             self.limit_torques, out, sat_a, self._w_idx,
                                             self._w_gain, self._arm_idx, self._tau0)  # fmt: skip
        if not finite:  # the full checks name the field
            as_scalar("tau_w", tau_w)
            as_vector("tau_arm", tau_arm, r.n_arm)
        return StepInfo(tw, out, sat_w or any_a, sat_w, sat_a)

    def acceleration(self, tau_w: float, tau_arm) -> np.ndarray:
        """Reduced accelerations ``[ddtheta_w, ddq0, ddq...]`` at the current state [rad/s^2]."""
        self.saturate(tau_w, tau_arm)  # validates, clips and fills tau0
        tau = np.empty(self._model.nv)
        _with_friction(self._tau0, self._D, self._v, tau)
        a = np.array(self._accel(self._y, self._v, tau, self.t))
        return np.concatenate(([a[self._ix] / self.robot.R, a[self._ip]], a[self._arm_idx]))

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
            n_sub = max(n_sub, math.ceil(self._fastest * self.dt / self.max_step_angle))
        self.last_substeps = n_sub
        h = self.dt / n_sub
        y, v, ys, vs = self._y, self._v, self._ys, self._vs
        acc_y, acc_v, tau0, D, tau = self._acc_y, self._acc_v, self._tau0, self._D, self._tau
        accel = self._accel
        t = self.t  # (saturate filled tau0)
        h2, h6, angular = 0.5 * h, h / 6.0, self._angular
        if self.method == "rolling" and not self.forces:
            # the hot path: ABA itself, straight on the rolling model
            m, d, aba = self._model, self._data, pin.aba
            for _ in range(n_sub):
                _rk4_begin(y, v, ys, vs, acc_y, acc_v, tau0, D, tau)
                _rk4_stage(y, v, ys, vs, aba(m, d, y, v, tau), 1.0, h2, acc_y, acc_v, tau0, D, tau)
                _rk4_stage(y, v, ys, vs, aba(m, d, ys, vs, tau), 2.0, h2, acc_y, acc_v, tau0, D,
                           tau)  # fmt: skip
                _rk4_stage(y, v, ys, vs, aba(m, d, ys, vs, tau), 2.0, h, acc_y, acc_v, tau0, D, tau)
                self._fastest = _rk4_last(y, v, vs, aba(m, d, ys, vs, tau), acc_y, acc_v, h6,
                                          angular)  # fmt: skip
            self.t = t + self.dt
            return info
        for _ in range(n_sub):
            _rk4_begin(y, v, ys, vs, acc_y, acc_v, tau0, D, tau)
            a = accel(y, v, tau, t)
            _rk4_stage(y, v, ys, vs, a, 1.0, h2, acc_y, acc_v, tau0, D, tau)
            a = accel(ys, vs, tau, t + h2)
            _rk4_stage(y, v, ys, vs, a, 2.0, h2, acc_y, acc_v, tau0, D, tau)
            a = accel(ys, vs, tau, t + h2)
            _rk4_stage(y, v, ys, vs, a, 2.0, h, acc_y, acc_v, tau0, D, tau)
            a = accel(ys, vs, tau, t + h)
            self._fastest = _rk4_last(y, v, vs, a, acc_y, acc_v, h6, angular)
            t += h
        self.t = t
        return info

    # ------------------------------------------------------------------ energy
    def energy(self) -> tuple[float, float]:
        """(kinetic, potential) energy [J] of the current state, on the full model."""
        q = self.robot.chart_to_q(self.y, self._q)
        ke = pin.computeKineticEnergy(self.model, self.data, q, self.v)
        pe = pin.computePotentialEnergy(self.model, self.data, q)
        return float(ke), float(pe)

    def motor_power(self, tau_w: float, tau_arm) -> float:
        """Power [W] the motors put in: tau_w (dtheta_w - dq0) + sum tau_i dq_i."""
        r, v = self.robot, self.v
        rel = v[r.idx_x] / r.R - v[r.idx_pitch]
        return float(tau_w * rel + np.dot(tau_arm, v[r.idx_arm]))
