# Long file: one plant class: reset, step, contact report, external forces, step checks.
"""The exact plant of the robot in 3D: rolling without slip or skid, integrated by RK4.

The dynamics are :mod:`.exact_dynamics` (the full Pinocchio model restricted to the
admissible velocities ``S nu``), the integrator :mod:`.nonholonomic_rk4` (the planar plant's
sub-stepping; without external forces its fused form, :mod:`.exact_stepper`), the ground
forces :mod:`.contact`. Each :meth:`Plant3D.step` holds the two
wheel motor torques and the arm torques over ``dt`` (clipped at their limits, like the planar
plant) and reports the wheels' ground forces at the state the step started from, with the
status ``"ok"``, ``"slip"`` (a wheel needs more traction than ``mu N``) or ``"lift-off"`` (a
wheel's N <= 0). The plant does not stop then: it keeps assuming both wheels grip, and the
first such event stays in :attr:`Plant3D.contact_event` for the caller to end the run.

The arm joints have hard stops at the URDF limits (``joint_stops=True``, the default): exact
inelastic stops (:mod:`.joint_stops`), on the dynamics restricted to the admissible velocities
(the impulse and the holding torque keep the wheels rolling). The fused step stays the path of
every step no stop concerns (its last stage checks the limits and rates); a step with a joint
at a stop, or one that crossed a stop (integrated again from its start), takes the stopped
path.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from twmm_wbc.compiled.jit import kernel
from twmm_wbc.control.command import Torques
from twmm_wbc.errors import PlantError, TwmmInputError
from twmm_wbc.robot.chart import config_rate
from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State
from twmm_wbc.validation import as_scalar, as_vector, non_negative, positive

from .contact import ContactSolver, WheelContact
from .exact_dynamics import SpatialDynamics
from .exact_stepper import FusedRK4
from .joint_stops import JointStops, check_step, rate_limit, reset_state3d
from .payloads import PayloadEvent, carried_load, check_event
from .protocol import ContactEvent, StepInfo, read_torques, record_contact
from .wrenches import ExternalWrench, check_wrench, joint_forces

__all__ = ["ContactEvent", "Plant3D", "StepInfo"]


@kernel
def _hold(tau_r, tau_l, tau_arm, wheel_limit, arm_limit, limit, R, W, out_arm, sat_arm,
          tau0, tau_pin, iv):  # fmt: skip
    """Clip the torques (when ``limit``), fill the held torque in nu (S^T tau, the motors'
    reaction on the body included) and per Pinocchio velocity (``iv``: the right and left
    wheels' then the arm joints' velocity indices). Returns (tau_r, tau_l, right clipped,
    left clipped, all finite, any torque clipped)."""
    finite = math.isfinite(tau_r) and math.isfinite(tau_l)
    sr = limit and abs(tau_r) > wheel_limit[0]
    sl = limit and abs(tau_l) > wheel_limit[1]
    if sr:
        tau_r = wheel_limit[0] if tau_r > 0 else -wheel_limit[0]
    if sl:
        tau_l = wheel_limit[1] if tau_l > 0 else -wheel_limit[1]
    for i in range(tau_pin.shape[0]):
        tau_pin[i] = 0.0
    tau_pin[iv[0]] = tau_r
    tau_pin[iv[1]] = tau_l
    tau0[0] = (tau_r + tau_l) / R
    tau0[1] = 0.5 * W * (tau_r - tau_l) / R
    tau0[2] = -(tau_r + tau_l)
    any_sat = sr or sl
    for i in range(tau_arm.shape[0]):
        t = tau_arm[i]
        finite = finite and math.isfinite(t)
        s = limit and abs(t) > arm_limit[i]
        sat_arm[i] = s
        any_sat = any_sat or s
        if s:
            t = arm_limit[i] if t > 0 else -arm_limit[i]
        out_arm[i] = t
        tau0[3 + i] = t
        tau_pin[iv[2 + i]] = t
    return tau_r, tau_l, sr, sl, finite, any_sat


class Plant3D:
    """The simulated robot in 3D, a :class:`~.protocol.PlantBackend`.

    Args:
        robot: the model (default: the paper's robot, :func:`load_robot`); the plant
            works on its own copy when it carries a payload.
        dt: step [s]. substeps, max_step_angle, max_substeps: the RK4 sub-stepping, as
            :class:`~.sagittal.Plant` (the angular rates are dpsi, dq0 and the arm's; a step that
            ends with one of them, or the wheels' rolling v / R, beyond what the sub-step rule
            allows, :func:`.joint_stops.rate_limit`, raises
            :class:`~twmm_wbc.errors.PlantError`).
        payload: point mass [kg] at the end-effector frame ``ee``.
        payloads: loads picked up and released at given times (:class:`~.payloads.PayloadEvent`).
        limit_torques: clip the motor torques at the model's effort limits.
        arm_damping, wheel_damping: viscous friction [N m s/rad] on the arm joints and on each
            wheel's body-wheel rate.
        mu: the ground's friction coefficient (None: no slip check, only lift-off).
        joint_stops: hard stops at the arm's URDF limits (``robot.lower`` / ``robot.upper``),
            exact inelastic stops (:mod:`.joint_stops`); :meth:`reset` then refuses a posture
            outside them. False: the joints turn freely, as before.
    """

    #: The plant only reports slip and lift-off (it goes on rolling): a run ends on them.
    simulates_contact = False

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
        max_substeps: int | None = 1000,
        mu: float | None = None,
        payloads: list[PayloadEvent] | tuple[PayloadEvent, ...] = (),
        joint_stops: bool = True,
    ):
        robot = load_robot() if robot is None else robot
        self._dt = positive("dt", dt)
        self.joint_stops = bool(joint_stops)
        if not isinstance(substeps, int) or substeps < 1:
            raise TwmmInputError(f"substeps: must be an integer >= 1, got {substeps!r}")
        if max_substeps is not None and (not isinstance(max_substeps, int) or max_substeps < 1):
            raise TwmmInputError(
                f"max_substeps: must be an integer >= 1 or None, got {max_substeps!r}"
            )
        max_step_angle = (
            None if max_step_angle is None else positive("max_step_angle", max_step_angle)
        )
        self.mu = None if mu is None else positive("mu", mu)
        self.limit_torques = bool(limit_torques)
        self.payload = non_negative("payload", payload)
        self.payloads = tuple(check_event(i, e) for i, e in enumerate(payloads))
        if self.payload > 0.0 or self.payloads:
            if robot.ee_frame is None:
                raise TwmmInputError("payload: the robot has no end-effector frame to carry it")
            robot = robot.copy()
            robot.set_payload(self.payload)
        self.robot = robot
        self._carried: tuple[bool, ...] = (False,) * len(self.payloads)
        self.dynamics = SpatialDynamics(robot, non_negative("arm_damping", arm_damping),
                                        non_negative("wheel_damping", wheel_damping))  # fmt: skip
        self.contact_solver = ContactSolver(robot)
        self._damped = bool(self.dynamics.B.any())
        self.model, self.data = robot.model, robot.data
        ch = robot.chart
        names = ["v", "dpsi", "dq0", *(f"dq{i}" for i in range(1, robot.n_arm + 1))]
        arm = np.arange(robot.n_arm)
        bounded = (np.arange(robot.n), np.append(1.0 / robot.R, np.ones(robot.n - 1)))
        self._stops = JointStops(robot.lower, robot.upper, 6 + arm, 3 + arm,
                                 robot.arm_joint_names, bounded, self.joint_stops)  # fmt: skip
        self._rk4 = FusedRK4(self.dynamics, np.arange(1, robot.n), substeps, max_step_angle,
                             max_substeps, names, self._stops.table)  # fmt: skip
        self._stops.table = self._table = self._rk4.watch  # the fused step checks it
        self._c, self._nu, self._tau0 = self._rk4.c, self._rk4.nu, self._rk4.tau0
        self._tau_pin = np.zeros(robot.model.nv)
        self._iv_wheels, self._iv_arm = ch.iv_wheels, ch.iv_arm
        self._iv_held = np.concatenate((ch.iv_wheels, ch.iv_arm))
        self._n_arm = robot.n_arm
        self._q_arm, self._dq_arm = self._c[6:], self._nu[3:]  # views, for state
        self._at_stop: tuple[int, ...] = ()
        self._stops.set_rate_limit(rate_limit(self._dt, max_step_angle, max_substeps))
        self.t = 0.0
        self.n_saturated = 0
        self.contact: WheelContact | None = None
        self.contact_event: ContactEvent | None = None
        self._heading0 = 0.0

    # ------------------------------------------------------------------ options
    @property
    def dt(self) -> float:
        """The step [s]."""
        return self._dt

    @dt.setter
    def dt(self, value: float) -> None:
        self._dt = positive("dt", value)
        rk4 = self._rk4
        self._stops.set_rate_limit(rate_limit(self._dt, rk4.max_step_angle, rk4.max_substeps))

    @property
    def substeps(self) -> int:
        """Minimum RK4 sub-steps per step."""
        return self._rk4.substeps

    @property
    def last_substeps(self) -> int:
        """Sub-steps the last step took."""
        return self._rk4.last_substeps

    @property
    def forces(self) -> list[ExternalWrench]:
        """The external wrenches (:meth:`add_force` checks and appends one)."""
        return self.dynamics.forces

    # ------------------------------------------------------------------ state
    def reset(self, state: State | dict | None = None, t: float = 0.0) -> None:
        """Put the plant in a state (default: all zero) at time ``t`` [s]; clears the contact
        event.

        Raises:
            TwmmInputError: the state is not finite, has the wrong number of arm joints, or
                (with ``joint_stops``) puts a joint outside its limits; the message names the
                field. A state built with ``State.trusted`` is checked all the same.
        """
        state = reset_state3d(state, self.robot.n_arm)
        self._stops.check_posture(state.q)
        self.t = as_scalar("t", t)
        self._c[:] = state.chart()
        self._nu[:] = state.rates()
        self._rk4.moved()
        self._at_stop = self._stops.at_stop(self._c)
        self.n_saturated = 0
        self.contact, self.contact_event = None, None
        self._heading0 = self._heading_offset()
        if self.payloads:
            self._apply_payloads(self.t + 1e-6 * self._dt)

    @property
    def state(self) -> State:
        """The current state (a copy)."""
        # the state is finite: reset checks it and a step that would not be keeps the old one
        return State.trusted(self._c, self._nu, self._q_arm, self._dq_arm)

    def state_dict(self) -> dict[str, float]:
        """The current state by every name of docs/conventions.md §9."""
        return self.state.as_dict(self.robot.R, self.robot.W)

    @property
    def c(self) -> np.ndarray:
        """The chart ``[x, y, psi, q0, theta_r, theta_l, q...]`` (a copy)."""
        return self._c.copy()

    @property
    def nu(self) -> np.ndarray:
        """The rates ``[v, dpsi, dq0, dq...]`` (a copy)."""
        return self._nu.copy()

    def q_pin(self) -> np.ndarray:
        """Pinocchio's configuration of the current state."""
        return self.robot.chart.q(self._c)

    def v_pin(self) -> np.ndarray:
        """Pinocchio's velocity of the current state."""
        return self.robot.chart.v(self._nu)

    # ------------------------------------------------------------------ payloads, forces
    def _apply_payloads(self, t: float) -> None:
        """Put on the robot's copy the loads carried at time ``t`` [s] (the state is kept)."""
        carried = tuple(e.active(t) for e in self.payloads)
        if carried == self._carried:
            return
        self.robot.set_payload(*carried_load(self.robot, self.payload, self.payloads, carried))
        self._carried = carried

    def add_force(self, force: ExternalWrench) -> None:
        """Apply an external wrench on a link during its window.

        Raises:
            TwmmInputError: unknown link (the message lists them), or a bad field.
        """
        self.forces.append(check_wrench(self.model, force))

    # ------------------------------------------------------------------ stepping
    def _hold(self, torques: Torques) -> tuple:
        """Validate and clip the torques into the held torque (kernel :func:`_hold`)."""
        r, n_arm = self.robot, self._n_arm
        tau_r, tau_l, tau_arm = read_torques(torques)
        if not (type(tau_arm) is np.ndarray and tau_arm.dtype == np.float64
                and tau_arm.shape == (n_arm,)):  # fmt: skip
            tau_arm = as_vector("tau_arm", tau_arm, n_arm)
        out = np.empty(n_arm)
        sat = np.empty(n_arm, dtype=np.bool_)
        res = _hold(float(tau_r), float(tau_l), tau_arm, r.wheel_effort, r.arm_effort,
                    self.limit_torques, r.R, r.W, out, sat, self._tau0, self._tau_pin,
                    self._iv_held)  # fmt: skip
        if not res[4]:
            as_scalar("tau_r", tau_r)
            as_scalar("tau_l", tau_l)
            as_vector("tau_arm", tau_arm, r.n_arm)
        return res, out, sat

    def saturate(self, torques: Torques) -> StepInfo:
        """Validate the torques and clip them at the motors' limits, as :meth:`step` would.

        Args:
            torques: the motor torques (:class:`~twmm_wbc.control.command.Torques`).

        Returns:
            What a step would apply (no ground forces: ``contact`` None).

        Raises:
            TwmmInputError: a torque is not finite, ``tau_arm`` has the wrong size, or
                ``tau_w`` is not ``tau_r + tau_l``.
        """
        (tr, tl, sr, sl, _, saturated), out, sat = self._hold(torques)
        return StepInfo(tr, tl, out, saturated, (sr, sl), sat)

    def step(self, torques: Torques) -> StepInfo:
        """Advance by ``dt`` with the torques held.

        Args:
            torques: the motor torques (:class:`~twmm_wbc.control.command.Torques`): ``tau_r``,
                ``tau_l``, the right and left wheel motor torques [N m], each between the body
                and its wheel (> 0 drives the wheel forward, reacting on the body); ``tau_arm``,
                the arm joint torques [N m].

        Returns:
            What was applied, the ground forces at the step's start and the joints at a stop.

        Raises:
            TwmmInputError: a torque is not finite, ``tau_arm`` has the wrong size, or
                ``tau_w`` is not ``tau_r + tau_l``.
            PlantError: the step's state would not be finite, or not physical: the rates it
                starts from need more than ``max_substeps`` sub-steps, or those it ends with
                would (e.g. 1e6 N m with ``limit_torques=False``). The plant keeps its state
                and time.
        """
        if self.payloads:
            self._apply_payloads(self.t + 1e-6 * self._dt)
        (tr, tl, sr, sl, _, saturated), out, sat = self._hold(torques)
        dyn = self.dynamics
        t0 = self.t
        rk4 = self._rk4
        forces = bool(dyn.forces)
        try:
            if self._at_stop:
                return self._stopped_step(tr, tl, out, saturated, (sr, sl), sat)
            if forces:
                t = rk4.advance(dyn.acceleration, t0, self._dt)
                rk4.flag = check_step(self._c, self._nu, self._table)  # (the fused step's own)
                if rk4.flag:
                    rk4.c_end[:], rk4.nu_end[:] = self._c, self._nu
                    rk4.restart()
            else:
                t = rk4.advance_free(t0, self._dt)
            if rk4.flag:  # maybe too fast, or a stop crossed: the state is the step's start
                code, rk4.flag = rk4.flag, 0
                code, err = self._stops.verdict(rk4.c_end, rk4.nu_end, code, self._dt, rk4)
                if err is not None:
                    raise err
                if code:  # again, with the stops
                    return self._stopped_step(tr, tl, out, saturated, (sr, sl), sat)
                rk4.commit()  # within the step's own rate limit
            self.t = t
        except PlantError as exc:
            raise PlantError(f"Plant3D.step at t = {t0:g} s (tau_r = {tr:.3g}, tau_l = "
                             f"{tl:.3g} N m): {exc}") from None  # fmt: skip
        if forces:
            contact = self._contact(rk4.c_start, rk4.nu_start, rk4.first_accel, t0)
        else:  # the fused step left the free-flyer twin's motion of the step's start
            tau = self._held_torque(rk4.nu_start) if self._damped else self._tau_pin
            contact = record_contact(
                self, self.contact_solver.solve_twin(rk4.ff_q, rk4.ff_v, rk4.ff_a, tau, t0, self.mu)
            )
        if saturated:
            self.n_saturated += 1
        return StepInfo(tr, tl, out, saturated, (sr, sl), sat, contact)

    def _stopped_step(self, tr: float, tl: float, out: np.ndarray, saturated: bool,
                      sat_wheels: tuple[bool, bool], sat: np.ndarray) -> StepInfo:  # fmt: skip
        """The step from the current state with the hard stops acting (:mod:`.joint_stops`),
        the torques already held; the ground forces are those at its start (after an impact
        there), with the stops' torques.

        Raises:
            PlantError: the state it ends with is not finite or too fast (the state is put
                back as it was).
        """
        t0 = self.t
        tau0, D, R, W = self._tau0, self.dynamics.D, self.robot.R, self.robot.W

        def rate(p: np.ndarray, w: np.ndarray) -> np.ndarray:
            dc = np.empty(p.size)
            config_rate(p, w, R, W, dc)
            return dc

        res = self._stops.step(self._c, self._nu, rate, self.dynamics.acceleration,
                               lambda w: tau0 + D @ w, t0, self._dt, self._rk4)  # fmt: skip
        self._at_stop = res.held
        self.t = res.t
        contact = self._contact(res.p0, res.w0, res.a0, t0, res.lam0)
        if saturated:
            self.n_saturated += 1
        return StepInfo(tr, tl, out, saturated, sat_wheels, sat, contact, res.held)

    def _contact(self, c: np.ndarray, nu: np.ndarray, dnu: np.ndarray, t: float,
                 stop_torque: np.ndarray | None = None) -> WheelContact:  # fmt: skip
        """The ground forces of the motion (c, nu, dnu) under the held torques (and the hard
        stops' torques on the arm joints [N m]); records the first contact event."""
        fext = self.dynamics.fext(c, t) if self.dynamics.forces else None
        tau = self._held_torque(nu)
        if stop_torque is not None:
            tau = tau.copy()
            tau[self._iv_arm] += stop_torque
        return record_contact(self, self.contact_solver.solve(c, nu, dnu, tau, t, self.mu, fext))

    def _held_torque(self, nu: np.ndarray) -> np.ndarray:
        """The motor torques per Pinocchio velocity with the viscous friction at rates nu."""
        if self._damped:
            return self._tau_pin - self.dynamics.B * self.robot.chart.v(nu)
        return self._tau_pin

    def acceleration(self, torques: Torques) -> np.ndarray:
        """dnu = [dv, ddpsi, ddq0, ddq...] at the current state under ``torques`` (clipped as
        by :meth:`saturate`) [m/s^2, rad/s^2]."""
        self._hold(torques)
        tau = self._tau0 + self.dynamics.D @ self._nu
        return np.array(self.dynamics.acceleration(self._c, self._nu, tau, self.t))

    def contact_forces(self, torques: Torques) -> WheelContact:
        """The ground forces at the current state under ``torques`` (no step)."""
        dnu = self.acceleration(torques)
        contact = self._contact(self._c.copy(), self._nu.copy(), dnu, self.t)
        return contact

    # ------------------------------------------------------------------ energy, residuals
    def energy(self) -> tuple[float, float]:
        """(kinetic, potential) energy [J] on the full model (ground at z = 0)."""
        q, v = self.q_pin(), self.v_pin()
        ke = pin.computeKineticEnergy(self.model, self.data, q, v)
        pe = pin.computePotentialEnergy(self.model, self.data, q)
        return float(ke), float(pe)

    def motor_power(self, torques: Torques) -> float:
        """Power [W] the motors put in under ``torques`` (as given, not clipped):
        tau_r (dtheta_r - dq0) + tau_l (dtheta_l - dq0) + sum tau_i dq_i.

        Raises:
            TwmmInputError: not a Torques, or bad wheel torques (:func:`.read_torques`).
        """
        tau_r, tau_l, tau_arm = read_torques(torques)
        v = self.v_pin()
        iw = self._iv_wheels
        return float(tau_r * v[iw[0]] + tau_l * v[iw[1]] + np.dot(tau_arm, v[self._iv_arm]))

    def external_power(self) -> float:
        """Power [W] of the external wrenches active now."""
        active = [f for f in self.forces if f.active(self.t)]
        if not active:
            return 0.0
        q, v = self.q_pin(), self.v_pin()
        fext = joint_forces(self.model, self.data, q, active)
        pin.forwardKinematics(self.model, self.data, q, v)
        return float(sum(self.data.v[j].dot(fext[j]) for j in range(1, self.model.njoints)))

    def contact_point_velocities(self) -> np.ndarray:
        """Each wheel's contact material point's velocity [m/s] in the vehicle frame's axes,
        rows (right, left), from Pinocchio's kinematics (zero when rolling without slip or
        skid)."""
        m, d, r = self.model, self.data, self.robot
        pin.forwardKinematics(m, d, self.q_pin(), self.v_pin())
        cp, sp = math.cos(self._c[2]), math.sin(self._c[2])
        Rv = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
        out = np.empty((2, 3))
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for k, j in enumerate(r.wheel_ids):
            vel = pin.getVelocity(m, d, j, lwa)
            out[k] = Rv.T @ (vel.linear + np.cross(vel.angular, [0.0, 0.0, -r.R]))
        return out

    def rolling_residual(self) -> float:
        """Largest longitudinal velocity of a wheel's contact point [m/s]."""
        return float(np.max(np.abs(self.contact_point_velocities()[:, 0])))

    def no_skid_residual(self) -> float:
        """Largest sideways velocity of a wheel's contact point [m/s]."""
        return float(np.max(np.abs(self.contact_point_velocities()[:, 1])))

    def _heading_offset(self) -> float:
        c, r = self._c, self.robot
        return float(c[2] - r.R * (c[4] - c[5]) / r.W)

    def heading_residual(self) -> float:
        """|psi - R (theta_r - theta_l) / W - const| [rad], the constant from :meth:`reset`."""
        return abs(self._heading_offset() - self._heading0)
