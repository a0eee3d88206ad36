# Long file: the one Plant object, its state accessors and its checks.
"""The exact planar plant: Pinocchio's ABA with rolling without slip, integrated by RK4.

Two formulations of the same dynamics (``Plant(method=...)``, :data:`FORMULATIONS`):

``"rolling"`` (default, fast; :mod:`.rolling_dynamics`): the rolling constraint is built into
the model: the wheels are locked onto the body and their axial inertia becomes an armature on
x, so one ABA per RK4 stage gives the constrained motion. Exact when every wheel's CoM lies on
its axis (checked at construction).

``"constrained"`` (the reference; :mod:`.constrained_dynamics`): the full model, with each
wheel's angle relative to the body as its own coordinate, and the rolling constraint enforced
by its constraint force (Gauss's principle on top of ABA). x and the wheel angles are
integrated independently, so the rolling residual ``x - R theta_w`` checks the constraint force.

The two agree to rounding (tests/test_rolling_dynamics.py); either way the state is exposed in
the full model's chart ``y`` / ``v`` (axle x, pitch, wheel angles relative to the body, arm
angles). The plant holds the motor torques over a step and integrates with :class:`.RK4`.

The arm joints have hard stops at the URDF limits (``joint_stops=True``, the default): exact
inelastic stops (:mod:`.joint_stops`: a plastic impulse at the impact, the joint held by a
constraint torque while pressed into the stop). A step that no stop concerns is the fast path
above, whose RK4 checks the limits and rates in its last stage (:attr:`.RK4.watch`); a step
with a joint at a stop, or one that crossed a stop (integrated again from its start), takes
the stopped path.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from twmm_wbc.control.command import Torques
from twmm_wbc.errors import PlantError, TwmmInputError
from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State
from twmm_wbc.validation import as_scalar, as_vector, non_negative, one_of, positive

from .actuators import saturate
from .constrained_dynamics import ConstrainedDynamics
from .contact import WheelContact, sagittal_contact
from .dynamics import PlantDynamics, rolling_jacobian
from .forces import ExternalForce
from .integrator import RK4, with_friction
from .joint_stops import JointStops, rate_limit, reset_state3d
from .payloads import PayloadEvent, carried_load, check_event
from .protocol import ContactEvent, StepInfo, read_torques, record_contact
from .rolling_dynamics import RollingDynamics
from .sagittal_model import PlanarRobot, sagittal_model

#: The formulations of the dynamics, by the name ``Plant(method=...)`` takes.
FORMULATIONS: dict[str, type[PlantDynamics]] = {
    "rolling": RollingDynamics,
    "constrained": ConstrainedDynamics,
}
METHODS = tuple(FORMULATIONS)

__all__ = ["FORMULATIONS", "METHODS", "ExternalForce", "PayloadEvent", "Plant", "StepInfo"]


def _reduced_model(robot: Robot) -> PlanarRobot:
    """The sagittal plant's model of ``robot``: its planar model, on a copy with the payload of
    the robot's ``set_payload`` (:func:`~.sagittal_model.sagittal_model` is built as
    described)."""
    planar = sagittal_model(robot)
    if robot.payload_mass:
        planar = planar.copy()
        planar.set_payload(robot.payload_mass, robot.payload_offset)
    return planar


class Plant:
    """The simulated robot in its sagittal plane (it does not turn), a
    :class:`~.protocol.PlantBackend`.

    Args:
        robot: the simulated robot, a :class:`~twmm_wbc.robot.robot.Robot` whose arm moves in
            its sagittal plane (default: the shipped robot); the plant's model,
            :attr:`robot`, is its reduced planar model (``sagittal_model(robot)``, carrying the
            payload the robot's ``set_payload`` put on it; a
            :class:`~twmm_wbc.sim.plant.sagittal_model.PlanarRobot`
            given is that model). With a payload
            the plant works on its own copy (``robot.copy()`` with ``set_payload``), so the
            caller's robot object is left as it was and ``plant.robot.payload_mass`` is the
            load carried.
        dt: step [s] (default 1 ms).
        substeps: minimum number of RK4 sub-steps per :meth:`step`.
        max_step_angle: accuracy guard [rad]: a step is split into more sub-steps so that no
            joint turns more than this in one sub-step (a falling, whipping arm can reach
            hundreds of rad/s, where a single 1 ms RK4 step loses energy). None disables it
            (and the rate check of :meth:`step`); a balanced robot moves far slower and gets
            ``substeps`` sub-steps.
        payload: point mass [kg] at the end-effector frame ``ee``.
        limit_torques: saturate the motor torques at the URDF effort limits.
        arm_damping: viscous friction on the arm joints [N m s/rad] (default none).
        wheel_damping: viscous friction of the wheel motor, on the body-wheel rate [N m s/rad].
        method: ``"rolling"`` (one ABA per RK4 stage on the model with the rolling constraint
            built in) or ``"constrained"`` (the full model with the constraint force); see the
            module docstring. Both are exact; ``"rolling"`` is the faster (``twmm bench``).
        max_substeps: most sub-steps ``max_step_angle`` may ask for in one :meth:`step`
            (1000 at dt = 1 ms: a joint at 50000 rad/s); a step that needs more, or that ends
            with a joint (or the wheels) turning faster than the next step could integrate,
            raises :class:`~twmm_wbc.errors.PlantError`. None: no cap.
        payloads: loads picked up and released at given times (:class:`PayloadEvent`), on
            top of ``payload``; the plant then works on its own copy of the robot, whose
            model (``plant.robot.model``) changes in place at each event, so the true arm CoG
            (:meth:`arm_cog`) and the energy see the load.
        joint_stops: hard stops at the arm's URDF limits (``robot.lower`` / ``robot.upper``),
            exact inelastic stops (:mod:`.joint_stops`); :meth:`reset` then refuses a posture
            outside them. False: the joints turn freely, as before.
    """

    #: The plant computes no ground forces in its steps (:meth:`contact_forces` on demand).
    simulates_contact = False
    #: Its steps report no contact (``StepInfo.contact`` is None): a run's contact columns are
    #: NaN (:class:`~twmm_wbc.sim.run.log_schema.SpatialRows`), not the forces of its last row
    # alone.
    reports_contact = False

    def __init__(
        self,
        robot: Robot | PlanarRobot | None = None,
        dt: float = 1e-3,
        substeps: int = 1,
        payload: float = 0.0,
        limit_torques: bool = True,
        arm_damping: float = 0.0,
        wheel_damping: float = 0.0,
        max_step_angle: float | None = 0.05,
        method: str = "rolling",
        max_substeps: int | None = 1000,
        payloads: list[PayloadEvent] | tuple[PayloadEvent, ...] = (),
        joint_stops: bool = True,
    ):
        if robot is None:
            robot = load_robot()
        #: the plant's model: the robot's reduced planar model
        self.robot: PlanarRobot = _reduced_model(robot) if isinstance(robot, Robot) else robot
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
        self.limit_torques = bool(limit_torques)
        self.arm_damping = non_negative("arm_damping", arm_damping)
        self.wheel_damping = non_negative("wheel_damping", wheel_damping)
        self.payload = non_negative("payload", payload)
        self.method = one_of("method", method, METHODS)
        self.payloads = tuple(check_event(i, e) for i, e in enumerate(payloads))
        if self.payload > 0.0 or self.payloads:
            if self.robot.ee_frame is None:
                raise TwmmInputError("payload: the robot has no 'ee' frame to carry it")
            self.robot = self.robot.copy()  # the caller's robot is left as it was
            self.robot.set_payload(self.payload)
        self._carried: tuple[bool, ...] = (False,) * len(self.payloads)
        self.t = 0.0
        self._rk4 = None
        self._build(substeps, max_step_angle, max_substeps)
        self.n_saturated = 0
        self.contact: WheelContact | None = None  # the last contact_forces (no step sets it)
        self.contact_event: ContactEvent | None = None

    def _build(self, substeps: int, max_step_angle: float | None,
               max_substeps: int | None) -> None:  # fmt: skip
        """The dynamics and the integrator on the robot's model as it is now."""
        r = self.robot
        forces = self._dynamics.forces if self._rk4 is not None else []
        dyn = FORMULATIONS[self.method](r, self.arm_damping, self.wheel_damping)
        dyn.forces = forces
        self._dynamics = dyn
        #: the full model (wheels as joints): energy, the chart y / v, the viewer
        self.model, self.data = dyn.full_model, dyn.full_data
        #: the rolling constraint's Jacobian in the full chart, A v = 0
        self.A = rolling_jacobian(r)
        self._q = np.zeros(self.model.nq)
        # the integrated model and the indices into its coordinates
        self._model, self._data = dyn.model, dyn.data
        self._ix, self._ip, self._arm_idx = dyn.ix, dyn.ip, dyn.arm_idx
        self._w_idx, self._w_gain, self._D = dyn.w_idx, dyn.w_gain, dyn.D
        arm = self._arm_idx  # arm rates in the integrated model; a slice when contiguous
        contiguous = len(arm) and np.array_equal(arm, np.arange(arm[0], arm[0] + len(arm)))
        self._arm_slice = slice(arm[0], arm[0] + len(arm)) if contiguous else arm
        self._theta_w = dyn.theta_w
        names = _coordinate_names(dyn.model)
        angular = dyn.angular()
        # the step check bounds the angular rates and the wheels' rolling rate dx / R
        bounded = (np.append(angular, dyn.ix), np.append(np.ones(angular.size), 1.0 / r.R))
        self._stops = JointStops(r.lower, r.upper, arm, arm, r.arm_joint_names, bounded,
                                 self.joint_stops)  # fmt: skip
        self._rk4 = RK4(dyn.D, angular, substeps, max_step_angle, max_substeps, names,
                        self._stops.table)  # fmt: skip
        self._stops.table = self._rk4.watch  # checked in the RK4's last stage
        self._y, self._v, self._tau0 = self._rk4.y, self._rk4.v, self._rk4.tau0
        self._at_stop: tuple[int, ...] = ()
        self._update_rate_limit()

    def _update_rate_limit(self) -> None:
        """The rate check's bound for the current dt and sub-step rule."""
        self._stops.set_rate_limit(rate_limit(self._dt, self.max_step_angle, self.max_substeps))

    def _apply_payloads(self, t: float) -> None:
        """Put on the model the loads carried at time ``t`` [s], keeping the state."""
        carried = tuple(e.active(t) for e in self.payloads)
        if carried == self._carried:
            return
        y, v = self.y, self.v
        rk4 = self._rk4
        r = self.robot
        r.set_payload(*carried_load(r, self.payload, self.payloads, carried))
        self._build(rk4.substeps, rk4.max_step_angle, rk4.max_substeps)
        self._set_chart(y, v)
        self._carried = carried

    # ------------------------------------------------------------------ options kept by RK4
    @property
    def dt(self) -> float:
        """The step [s]."""
        return self._dt

    @dt.setter
    def dt(self, value: float) -> None:
        self._dt = positive("dt", value)
        self._update_rate_limit()

    @property
    def substeps(self) -> int:
        """Minimum number of RK4 sub-steps per :meth:`step`."""
        return self._rk4.substeps

    @substeps.setter
    def substeps(self, value: int) -> None:
        self._rk4.substeps = value

    @property
    def max_step_angle(self) -> float | None:
        """Largest angle a joint may turn in one sub-step [rad]; None: no such guard."""
        return self._rk4.max_step_angle

    @max_step_angle.setter
    def max_step_angle(self, value: float | None) -> None:
        self._rk4.max_step_angle = value
        self._update_rate_limit()

    @property
    def max_substeps(self) -> int | None:
        """Most sub-steps ``max_step_angle`` may ask for in one step; None: no cap."""
        return self._rk4.max_substeps

    @max_substeps.setter
    def max_substeps(self, value: int | None) -> None:
        self._rk4.max_substeps = value
        self._update_rate_limit()

    @property
    def last_substeps(self) -> int:
        """Sub-steps the last :meth:`step` took (0 before the first)."""
        return self._rk4.last_substeps

    @property
    def forces(self) -> list[ExternalForce]:
        """The external forces (:meth:`add_force` checks and appends one)."""
        return self._dynamics.forces

    @forces.setter
    def forces(self, value: list[ExternalForce]) -> None:
        self._dynamics.forces = value

    # ------------------------------------------------------------------ state
    def reset(self, state: State | dict | None = None, t: float = 0.0) -> None:
        """Put the plant in a state (default: all zero) at time ``t`` [s].

        The state drives straight in the x-z plane (y = psi = dpsi = 0, theta_l = theta_r:
        :meth:`State.planar <twmm_wbc.robot.state.State.planar>`) and rolls: ``x = R theta_w`` (a
        dict, by the planar names, may give either; the other follows).

        Raises:
            TwmmInputError: the state is not finite, has the wrong number of arm joints,
                leaves the x-z plane, does not roll, or (with ``joint_stops``) puts a joint
                outside its limits; the message names the field. A state built with
                ``State.trusted_planar`` is checked all the same.
        """
        r = self.robot
        if isinstance(state, dict):
            state = State.from_planar_dict(state, r.n_arm, r.R)
        state = reset_state3d(state, r.n_arm)
        off = state.off_sagittal()
        if off is not None:
            raise TwmmInputError(
                f"state.{off}: the sagittal plant drives straight in the x-z plane "
                "(State.planar); a state that turns or leaves it needs the 3D plant (Plant3D)"
            )
        self._stops.check_posture(state.q)
        if abs(state.x - r.R * state.theta_w) > 1e-9:
            raise TwmmInputError(
                f"state: x = {state.x} and theta_w = {state.theta_w} do not roll (x = R theta_w)"
            )
        qr, vr = r.reduced(state)
        self.t = as_scalar("t", t)
        if self.payloads:
            self._apply_payloads(self.t + 1e-6 * self._dt)
        self._set_chart(r.S @ qr, r.S @ vr)
        self.n_saturated = 0
        self.contact, self.contact_event = None, None

    def _set_chart(self, y: np.ndarray, v: np.ndarray) -> None:
        self._dynamics.from_full(y, self._y)
        self._dynamics.from_full(v, self._v)
        self._rk4.moved()
        self._at_stop = self._stops.at_stop(self._y)

    @property
    def y(self) -> np.ndarray:
        """Configuration in the full model's chart (x, pitch, wheels relative to the body, arm)
        [m, rad]; a copy. Assigning a rolling chart moves the plant there."""
        return self._dynamics.to_full(self._y)

    @y.setter
    def y(self, value) -> None:
        y = as_vector("y", value, self.model.nv)
        self._stops.check_posture(y[self.robot.idx_arm], "y[arm]")
        self._set_chart(y, self.v)

    @property
    def v(self) -> np.ndarray:
        """Velocity in the full model's chart [m/s, rad/s]; a copy (assignable, as ``y``)."""
        return self._dynamics.to_full(self._v)

    @v.setter
    def v(self, value) -> None:
        self._set_chart(self.y, as_vector("v", value, self.model.nv))

    @property
    def state(self) -> State:
        """The current state, driving straight (:meth:`State.trusted_planar
        <twmm_wbc.robot.state.State.trusted_planar>`: both wheels at theta_w, from the left
        wheel)."""
        y, v = self._y, self._v
        ix, ip, arm = self._ix, self._ip, self._arm_slice
        return State.trusted_planar(
            float(y[ix]), self._theta_w(y), float(y[ip]), y[arm].copy(), float(v[ix]),
            float(v[ip]), v[arm].copy(),
        )  # fmt: skip

    def reduced_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Current ``(qr, vr)`` in the reduced coordinates ``[theta_w, q0, q...]``."""
        st = self.state
        return st.reduced(self.robot.R)

    def arm_cog(self, out=None):
        """The true arm CoG of the current state (payload included), see PlanarRobot.arm_cog."""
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

    # ------------------------------------------------------------------ dynamics
    def saturate(self, torques: Torques) -> StepInfo:
        """Validate the torques and clip them at the actuator limits, as :meth:`step` would.

        Args:
            torques: the motor torques (:class:`~twmm_wbc.control.command.Torques`, equal wheels).

        Returns:
            What a step would apply (``tau_r = tau_l``: half the clipped wheel torque; no
            ground forces).

        Raises:
            TwmmInputError: a torque is not a finite number, ``tau_arm`` has the wrong size, or
                the wheel torques differ (a turn this plant cannot make).
        """
        r = self.robot
        tr, tl, tau_arm = read_torques(torques)
        if tr != tl:
            _refuse_turn(tr, tl)
        tau_w = tr + tl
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
        tw, sat_w, any_a, finite = saturate(tau_w, tau_arm, r.wheel_effort, r.arm_effort,
                                            self.limit_torques, out, sat_a, self._w_idx,
                                            self._w_gain, self._arm_idx, self._tau0)  # fmt: skip
        if not finite:  # the full checks name the field
            as_scalar("tau_w", tau_w)
            as_vector("tau_arm", tau_arm, r.n_arm)
        half = 0.5 * tw
        return StepInfo(half, half, out, sat_w or any_a, (sat_w, sat_w), sat_a)

    def acceleration(self, torques: Torques) -> np.ndarray:
        """Reduced accelerations ``[ddtheta_w, ddq0, ddq...]`` at the current state [rad/s^2]
        under ``torques`` (clipped as by :meth:`saturate`)."""
        self.saturate(torques)  # validates, clips and fills tau0
        tau = np.empty(self._model.nv)
        with_friction(self._tau0, self._D, self._v, tau)
        a = np.array(self._dynamics.acceleration(self._y, self._v, tau, self.t))
        return np.concatenate(([a[self._ix] / self.robot.R, a[self._ip]], a[self._arm_idx]))

    def contact_forces(self, torques: Torques) -> WheelContact:
        """The wheels' ground forces at the current state under ``torques`` (no step).

        The sagittal plant's ground force is the one that makes the robot's centre of mass
        accelerate as it does: ``m a_com - m g - sum of the external forces`` (longitudinal
        traction and normal force), carried half by each wheel (no lateral force; a wheel
        whose normal force is <= 0 is ``"lift-off"``; no friction limit, so never
        ``"slip"``). Equal to :class:`~.exact.Plant3D`'s for the same robot at psi = 0
        with equal wheel torques.

        Args:
            torques: the motor torques (as :meth:`step` takes them).

        Returns:
            The ground forces (:class:`~.contact.WheelContact`, ``residual`` 0); also kept
            as :attr:`contact`.

        Raises:
            TwmmInputError: bad torques, as :meth:`saturate`.
        """
        r = self.robot
        a = r.S @ self.acceleration(torques)  # the full chart's acceleration
        q = r.chart_to_q(self.y, self._q)
        push = np.zeros(2)
        for f in self.forces:
            if f.active(self.t):
                push += f.force
        contact = sagittal_contact(self.model, self.data, q, self.v, a, push, self.t)
        return record_contact(self, contact)

    def step(self, torques: Torques) -> StepInfo:
        """Advance by ``dt`` with the motor torques held constant (zero-order hold).

        Args:
            torques: the motor torques (:class:`~twmm_wbc.control.command.Torques`): the wheel motor
                (both wheels together) applies ``tau_r + tau_l`` [N m], on the wheels and
                reacting on the body, and the wheel torques must be equal (this plant does not
                turn; ``Torques.sagittal(tau_w, tau_arm)`` builds them); ``tau_arm``: arm
                joint torques [N m], one per arm joint.

        Returns:
            What was applied, whether a torque limit clipped it, and the joints at a stop
            (``contact`` None: see :meth:`contact_forces`).

        Raises:
            TwmmInputError: a torque is not a finite number, ``tau_arm`` has the wrong size,
                or the wheel torques differ.
            PlantError: the state after the step would not be finite (torques too large for the
                dynamics, e.g. ``1e308`` with ``limit_torques=False``), or not physical: the
                rates it started from need more than ``max_substeps`` sub-steps, or those it
                ends with (a joint's, or the wheels' rolling dx / R) would, or turn more than
                20 x ``max_step_angle`` in one of its own sub-steps
                (:func:`.joint_stops.rate_limit`; e.g. 1e6 N m). The plant keeps its state and
                time.
        """
        if self.payloads:
            self._apply_payloads(self.t + 1e-6 * self._dt)
        info = self.saturate(torques)  # fills the held torque tau0
        dyn = self._dynamics
        try:
            if self._at_stop:
                self.t = self._stopped_step()
            else:
                accel = dyn.acceleration if dyn.forces else dyn.free_acceleration
                rk4 = self._rk4
                t = rk4.advance(accel, self.t, self._dt)
                if rk4.flag:  # maybe too fast, or a stop crossed: the state is the start's
                    t = self._flagged(t)
                self.t = t
        except PlantError as exc:
            raise self._step_error(info, exc) from None
        if info.saturated:
            self.n_saturated += 1
        if self._at_stop:
            info.at_stop = self._at_stop
        return info

    def _flagged(self, t: float) -> float:
        """After a step whose check failed (the state is still the step's start): take the
        state it reached if its own rate limit allows it (and no stop was crossed), else raise
        or step again with the stops; returns the time at the step's end [s]."""
        rk4 = self._rk4
        code, rk4.flag = rk4.flag, 0
        code, err = self._stops.verdict(rk4.y_end, rk4.v_end, code, self._dt, rk4)
        if err is not None:
            raise err
        if code == 0:
            rk4.commit()
            return t
        return self._stopped_step()

    def _stopped_step(self) -> float:
        """The step from the current state with the hard stops acting (:mod:`.joint_stops`);
        returns the time at its end [s].

        Raises:
            PlantError: the state it ends with is not finite or too fast (the state is put
                back as it was).
        """
        tau0, D = self._tau0, self._D
        res = self._stops.step(self._y, self._v, _same_rate, self._dynamics.acceleration,
                               lambda w: tau0 + D @ w, self.t, self._dt, self._rk4)  # fmt: skip
        self._at_stop = res.held
        return res.t

    def _step_error(self, info: StepInfo, exc: PlantError) -> PlantError:
        """``exc`` (from the integrator) with the step's torques and what they mean."""
        r = self.robot
        names = ["tau_w", *(f"tau{i + 1}" for i in range(r.n_arm))]
        values = [info.tau_w, *map(float, info.tau_arm)]
        limits = [r.wheel_effort, *map(float, r.arm_effort)]
        k = max(range(len(values)), key=lambda i: abs(values[i]) / limits[i])
        arm = ", ".join(f"{v:.3g}" for v in info.tau_arm)
        return PlantError(
            f"Plant.step at t = {self.t:g} s: {exc}. This step's torques: tau_w = "
            f"{info.tau_w:.3g} N m, tau_arm = [{arm}] N m (limit_torques={self.limit_torques}; "
            f"the largest against its motor's limit: {names[k]} = {values[k]:.3g} N m, limit "
            f"{limits[k]:g} N m). Torques far beyond the motors' limits, in this step or "
            "earlier ones, drive the plant out of the range it can integrate."
        )

    # ------------------------------------------------------------------ energy
    def energy(self) -> tuple[float, float]:
        """(kinetic, potential) energy [J] of the current state, on the full model."""
        q = self.robot.chart_to_q(self.y, self._q)
        ke = pin.computeKineticEnergy(self.model, self.data, q, self.v)
        pe = pin.computePotentialEnergy(self.model, self.data, q)
        return float(ke), float(pe)

    def motor_power(self, torques: Torques) -> float:
        """Power [W] the motors put in under ``torques`` (as given, not clipped):
        tau_w (dtheta_w - dq0) + sum tau_i dq_i, with tau_w = tau_r + tau_l.

        Raises:
            TwmmInputError: bad wheel torques, as :meth:`saturate`.
        """
        tr, tl, tau_arm = read_torques(torques)
        if tr != tl:
            _refuse_turn(tr, tl)
        r, v = self.robot, self.v
        rel = v[r.idx_x] / r.R - v[r.idx_pitch]
        return float((tr + tl) * rel + np.dot(tau_arm, v[r.idx_arm]))


def _refuse_turn(tau_r, tau_l) -> None:
    """Raise the error of unequal wheel torques given to the sagittal plant.

    Raises:
        TwmmInputError: always; a wheel torque that is not a finite number is named first.
    """
    as_scalar("tau_r", tau_r)
    as_scalar("tau_l", tau_l)
    raise TwmmInputError(
        f"tau_r, tau_l: {tau_r!r} and {tau_l!r} N m differ, a turn the sagittal Plant cannot "
        "make (it has one wheel motor, tau_w = tau_r + tau_l); give equal wheel torques "
        "(Torques.sagittal(tau_w, tau_arm)) or use Plant3D"
    )


def _same_rate(y: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The rate of the planar plant's positions: its velocities (y' = v)."""
    return v.copy()


def _coordinate_names(model: pin.Model) -> list[str]:
    """A name per velocity coordinate of a Pinocchio model, for messages ("joint 'joint3'")."""
    names = [""] * model.nv
    for j in range(1, model.njoints):
        jm = model.joints[j]
        for k in range(jm.nv):
            suffix = f"[{k}]" if jm.nv > 1 else ""
            names[jm.idx_v + k] = f"joint {model.names[j]!r}{suffix}"
    return names
