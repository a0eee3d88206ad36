# Long file: one PlantBackend: MuJoCo's state to the exact plant's chart, contacts, forces.
"""The 3D robot on MuJoCo: a free-floating body on two wheels in contact with a floor.

:class:`MujocoPlant` is a :class:`~.protocol.PlantBackend` as :class:`~.exact.Plant3D`
is (``reset(state)``, ``step(torques) -> StepInfo``, ``state``, ``dt``, ``contact``,
``contact_event``, ``saturate``, ``contact_forces``, ``add_force``), so the 3D runner and the
controller run on it unchanged; the model is :func:`.mujoco_model.mjcf_of` of the same robot.
Unlike the exact plant, nothing holds the wheels rolling: MuJoCo's friction does, so a wheel
slips, and lifts, when the floor cannot hold it (:attr:`MujocoPlant.simulates_contact`: the
runner goes on then). The state out is the exact plant's chart: x, y (the axle midpoint), the
heading psi (the axle's direction, unwrapped), the pitch q0 about the axle, the absolute wheel
angles (the hinge's angle plus q0) and the arm; the rates v (the axle midpoint's velocity along
the heading), dpsi, dq0, dq. The wheels' own rates, which rolling no longer ties to v and dpsi,
are :meth:`MujocoPlant.wheel_rates`.

Each step holds the torques over ``dt`` (``dt / timestep`` MuJoCo steps) and reports the
ground forces (``mj_contactForce``) of the first MuJoCo step, i.e. at the step's start as the
exact plant does; a wheel's status is ``"slip"`` when its contact point slides faster than
``slip_speed`` and ``"lift-off"`` when it has no contact.
"""

from __future__ import annotations

import math

import numpy as np

from twmm_wbc.control.command import Torques
from twmm_wbc.errors import PlantError, TwmmInputError
from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State
from twmm_wbc.validation import as_scalar, as_vector, non_negative, positive

from .contact import WheelContact
from .engines import WARNINGS, import_mujoco
from .joint_stops import check_posture, reset_state3d
from .mujoco_contact import MujocoWheels
from .mujoco_model import SOLVER_DEFAULTS, MujocoOptions, mjcf_of
from .protocol import ContactEvent, StepInfo, read_torques, record_contact
from .terrain import Bump, Terrain
from .wrenches import ExternalWrench, check_wrench

__all__ = ["MujocoPlant"]


def _wrap(a: float) -> float:
    """An angle in [-pi, pi) [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _info(tau: np.ndarray, sat: np.ndarray, contact: WheelContact | None,
          at_stop: tuple[int, ...]) -> StepInfo:  # fmt: skip
    """The step's report of the applied torques ``tau`` (right, left, arm...) [N m], which
    were clipped (``sat``), the ground forces and the joints at a stop."""
    return StepInfo(float(tau[0]), float(tau[1]), tau[2:].copy(), bool(sat.any()),
                    (bool(sat[0]), bool(sat[1])), sat[2:].copy(), contact, at_stop)  # fmt: skip


def _bumps(bumps) -> tuple[Bump, ...]:
    """``bumps`` as :class:`~.terrain.Bump` s (tables by their field names).

    Raises:
        TwmmInputError: not a list of bumps or tables, or a table with other keys (named).
    """
    if isinstance(bumps, (dict, str)) or not hasattr(bumps, "__iter__"):
        raise TwmmInputError(f"bumps: expected a list of bumps, got {bumps!r}")
    out = []
    for i, b in enumerate(bumps):
        if isinstance(b, dict):
            unknown = sorted(set(b) - {"height", "x", "length"})
            if unknown or not {"height", "x"} <= set(b):
                raise TwmmInputError(f"bumps[{i}]: expected height [m], x [m] and optionally "
                                     f"length [m], got {b!r}")  # fmt: skip
            b = Bump(**b)
        out.append(b)
    return tuple(out)


class MujocoPlant:
    """The simulated robot in 3D on MuJoCo.

    Args:
        robot: the model (default: the paper's robot).
        dt: the plant's step [s], a whole number of ``options.timestep``.
        mu: the floor's friction coefficient (None: 1.0, a floor that grips).
        payload: point mass [kg] at the end-effector frame ``ee`` (on the plant's copy of the
            robot, as :class:`~.exact.Plant3D`).
        limit_torques: clip the motor torques at the model's effort limits.
        arm_damping, wheel_damping: viscous friction [N m s/rad], as :class:`~.exact.Plant3D`.
        joint_stops: the arm limited at its URDF range (MuJoCo's soft joint limit).
        options: MuJoCo's settings (:class:`~.mujoco_model.MujocoOptions`).
        slip_speed: a contact point sliding faster than this [m/s] is a ``"slip"``.
        slope_deg, slope_x: a ramp about the world y axis from ``slope_x`` [m] on, at
            ``slope_deg`` [deg] (> 0 rises along +x; 0: the flat floor), :mod:`.terrain`.
        bumps: boxes across the path on the flat floor (:class:`~.terrain.Bump` s or tables
            ``{"height": [m], "x": [m], "length": [m]}``).

    Raises:
        TwmmInputError: a bad argument (named), or mujoco is not installed.
    """

    #: The plant simulates slip and lift-off (the runner does not end a run on them).
    simulates_contact = True

    def __init__(self, robot: Robot | None = None, dt: float = 1e-3,
                 mu: float | None = None, payload: float = 0.0, limit_torques: bool = True,
                 arm_damping: float = 0.0, wheel_damping: float = 0.0, joint_stops: bool = True,
                 options: MujocoOptions = SOLVER_DEFAULTS, slip_speed: float = 0.01,
                 slope_deg: float = 0.0, slope_x: float = 0.5, bumps=()):  # fmt: skip
        mujoco = import_mujoco("engine")
        self._mj = mujoco
        robot = load_robot() if robot is None else robot
        self.payload = non_negative("payload", payload)
        if self.payload > 0.0:
            if robot.ee_frame is None:
                raise TwmmInputError("payload: the robot has no end-effector frame to carry it")
            robot = robot.copy()
            robot.set_payload(self.payload)
        self.robot = robot
        self._dt = positive("dt", dt)
        self.options = options.check()
        n_sub = self._dt / options.timestep
        if abs(n_sub - round(n_sub)) > 1e-9 * n_sub:
            raise TwmmInputError(f"dt: {dt!r} s is not a whole number of MuJoCo steps "
                                 f"(timestep {options.timestep!r} s)")  # fmt: skip
        self._n_sub = round(n_sub)
        self.mu = None if mu is None else positive("mu", mu)
        self.limit_torques = bool(limit_torques)
        self.joint_stops = bool(joint_stops)
        self.slip_speed = positive("slip_speed", slip_speed)
        self.terrain = Terrain(slope_deg, slope_x, _bumps(bumps)).check()
        self.xml = mjcf_of(self.robot, 1.0 if mu is None else self.mu, options,
                           non_negative("arm_damping", arm_damping),
                           non_negative("wheel_damping", wheel_damping), self.limit_torques,
                           self.joint_stops, self.terrain)  # fmt: skip
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self._index()
        self.wheels = MujocoWheels(mujoco, self.model, self.data, self.robot.R, self.slip_speed,
                                   self.terrain.flat)  # fmt: skip
        self.forces: list[ExternalWrench] = []
        self.t = 0.0
        self.n_saturated = 0
        self.contact: WheelContact | None = None
        self.contact_event: ContactEvent | None = None
        self._psi = self._q0 = 0.0
        r = self.robot  # standing on the floor, at rest, the arm at zero (within its limits)
        self._footing = False  # (the default start is not checked against the terrain)
        self.reset(State(q=np.clip(0.0, r.lower, r.upper), dq=np.zeros(r.n_arm)))
        self._footing = True

    def _index(self) -> None:
        """The MuJoCo addresses of the robot's joints and motors' limits."""
        m, r, mj = self.model, self.robot, self._mj
        names = r.model.names
        wheels = [names[j] for j in r.wheel_ids]
        self._qw = np.array([m.jnt_qposadr[m.joint(n).id] for n in wheels])
        self._vw = np.array([m.jnt_dofadr[m.joint(n).id] for n in wheels])
        arm = r.arm_joint_names
        self._qa = np.array([m.jnt_qposadr[m.joint(n).id] for n in arm], dtype=int)
        self._va = np.array([m.jnt_dofadr[m.joint(n).id] for n in arm], dtype=int)
        self._limit = np.concatenate((r.wheel_effort, r.arm_effort))
        self._tau = np.zeros(2 + r.n_arm)
        w = mj.mjtWarning
        bad = (w.mjWARN_BADQPOS, w.mjWARN_BADQVEL, w.mjWARN_BADQACC, w.mjWARN_BADCTRL)
        self._unstable = np.array([int(k) for k in bad])

    # ------------------------------------------------------------------ options
    @property
    def dt(self) -> float:
        """The step [s]."""
        return self._dt

    @property
    def n_substeps(self) -> int:
        """MuJoCo steps per plant step."""
        return self._n_sub

    # ------------------------------------------------------------------ state
    def reset(self, state: State | dict | None = None, t: float = 0.0) -> None:
        """Put the robot in a state (default: all zero), rolling (the wheel rates of v and
        dpsi), at time ``t`` [s]; clears the contact event.

        Raises:
            TwmmInputError: the state is not finite, has the wrong number of arm joints,
                (with ``joint_stops``) puts a joint outside its limits, or puts a wheel on the
                ramp or on or against a bump; the message names the field.
        """
        r = self.robot
        state = reset_state3d(state, r.n_arm)
        if self.joint_stops:
            check_posture(state.q, r.lower, r.upper, r.arm_joint_names)
        if not self.terrain.flat and self._footing:
            half = 0.5 * r.W * math.sin(state.psi)  # the wheels' x about the axle midpoint's
            self.terrain.check_footing((state.x + half, state.x - half), r.R)
        mj, d = self._mj, self.data
        mj.mj_resetData(self.model, d)
        cp, sp = math.cos(state.psi), math.sin(state.psi)
        c0, s0 = math.cos(state.q0), math.sin(state.q0)
        rot = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]]) @ np.array(
            [[c0, 0.0, s0], [0.0, 1.0, 0.0], [-s0, 0.0, c0]])  # fmt: skip
        d.qpos[0:3] = (state.x, state.y, r.R)
        mj.mju_mat2Quat(d.qpos[3:7], rot.ravel())
        d.qpos[self._qw] = (state.theta_r - state.q0, state.theta_l - state.q0)
        d.qpos[self._qa] = state.q
        omega = np.array([0.0, 0.0, state.dpsi]) + state.dq0 * rot[:, 1]
        d.qvel[0:3] = (state.v * cp, state.v * sp, 0.0)
        d.qvel[3:6] = rot.T @ omega  # the free joint's angular velocity is in the body frame
        dr, dl = state.wheel_rates(r.R, r.W)
        d.qvel[self._vw] = (dr - state.dq0, dl - state.dq0)
        d.qvel[self._va] = state.dq
        self.t = d.time = as_scalar("t", t)
        self._psi, self._q0 = state.psi, state.q0
        self._settle(state.chart())
        self.n_saturated = 0
        self.contact, self.contact_event = None, None

    def _settle(self, c: np.ndarray) -> None:
        """Lower the robot onto the floor: the axle height (within R / 100 below R) at which
        MuJoCo's soft contacts hold the axle's height still (vertical acceleration zero, as
        rolling gives) under the arm's gravity torques at the chart ``c``; bisection, to
        1e-12 m. Leaves the controls zero and ``mj_forward`` done."""
        mj, m, d, r = self._mj, self.model, self.data, self.robot
        d.ctrl[:] = 0.0
        d.ctrl[2:] = r.generalized_gravity(c)[3:]
        lo, hi = r.R * 0.99, r.R
        while hi - lo > 1e-12:
            d.qpos[2] = 0.5 * (lo + hi)
            mj.mj_forward(m, d)
            lo, hi = (lo, d.qpos[2]) if d.qacc[2] < 0.0 else (d.qpos[2], hi)
        d.qpos[2] = 0.5 * (lo + hi)
        d.ctrl[:] = 0.0
        mj.mj_forward(m, d)

    def _pose(self) -> tuple[float, float, tuple[float, float, float], tuple]:
        """The heading psi (the axle's direction, unwrapped from the last one) and the pitch
        q0 about the axle [rad], the axle's direction and the body's rotation (rows), from
        the free joint's quaternion."""
        w, x, y, z = self.data.qpos[3:7].tolist()
        rot = (
            (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
            (2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
            (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)),
        )
        axle = (rot[0][1], rot[1][1], rot[2][1])
        psi = self._psi + _wrap(math.atan2(-axle[0], axle[1]) - self._psi)
        cp, sp = math.cos(psi), math.sin(psi)
        # the body's x axis seen from the vehicle frame (heading, roll): its pitch
        q0 = math.atan2(cp * rot[0][2] + sp * rot[1][2], cp * rot[0][0] + sp * rot[1][0])
        return psi, self._q0 + _wrap(q0 - self._q0), axle, rot

    def _chart(self) -> tuple[np.ndarray, np.ndarray]:
        """The chart c and rates nu of the current MuJoCo state."""
        d = self.data
        psi, q0, a, rot = self._pose()
        wl = d.qvel[3:6].tolist()  # the free joint's angular velocity, in the body frame
        om = [rot[i][0] * wl[0] + rot[i][1] * wl[1] + rot[i][2] * wl[2] for i in range(3)]
        da = (om[1] * a[2] - om[2] * a[1], om[2] * a[0] - om[0] * a[2])  # omega x axle (x, y)
        dpsi = (a[0] * da[1] - a[1] * da[0]) / (a[0] * a[0] + a[1] * a[1])
        dq0 = om[0] * a[0] + om[1] * a[1] + om[2] * a[2] - dpsi * a[2]
        v = d.qvel[0] * math.cos(psi) + d.qvel[1] * math.sin(psi)
        c = np.concatenate(((d.qpos[0], d.qpos[1], psi, q0), d.qpos[self._qw] + q0,
                            d.qpos[self._qa]))  # fmt: skip
        nu = np.concatenate(((v, dpsi, dq0), d.qvel[self._va]))
        return c, nu

    @property
    def state(self) -> State:
        """The current state (a copy) in the exact plant's chart."""
        c, nu = self._chart()
        return State.from_arrays(c, nu)

    @property
    def c(self) -> np.ndarray:
        """The chart ``[x, y, psi, q0, theta_r, theta_l, q...]`` (a copy)."""
        return self._chart()[0]

    @property
    def nu(self) -> np.ndarray:
        """The rates ``[v, dpsi, dq0, dq...]`` (a copy)."""
        return self._chart()[1]

    def state_dict(self) -> dict[str, float]:
        """The current state by every name of docs/conventions.md §9 (the wheel rates there
        are rolling's, of v and dpsi; the wheels' own are :meth:`wheel_rates`)."""
        return self.state.as_dict(self.robot.R, self.robot.W)

    def wheel_rates(self) -> np.ndarray:
        """The wheels' absolute spin rates (dtheta_r, dtheta_l) [rad/s]."""
        return self.data.qvel[self._vw] + self._chart()[1][2]

    def contact_point_velocities(self) -> np.ndarray:
        """Each wheel's material point under its centre: its velocity [m/s] in the vehicle
        frame's axes (x along the heading, y to the left, z up), rows (right, left); zero
        when the wheel rolls without slip or skid."""
        return self.wheels.point_velocities(self._pose()[0])

    def rolling_residual(self) -> float:
        """Largest longitudinal velocity of a wheel's contact point [m/s] (the slip)."""
        return float(np.max(np.abs(self.contact_point_velocities()[:, 0])))

    def no_skid_residual(self) -> float:
        """Largest sideways velocity of a wheel's contact point [m/s] (the skid)."""
        return float(np.max(np.abs(self.contact_point_velocities()[:, 1])))

    # ------------------------------------------------------------------ forces
    def add_force(self, force: ExternalWrench) -> None:
        """Apply an external wrench on a link during its window (as :class:`~.exact.Plant3D`).

        Raises:
            TwmmInputError: unknown link (the message lists them), or a bad field.
        """
        self.forces.append(check_wrench(self.robot.model, force))

    def _apply_forces(self, t: float) -> None:
        """Fill MuJoCo's ``xfrc_applied`` (force and torque at each body's centre of mass,
        world frame) with the wrenches active at ``t`` [s]."""
        d, pm, m = self.data, self.robot.model, self.model
        d.xfrc_applied[:] = 0.0
        for w in self.forces:
            if not w.active(t):
                continue
            frame = pm.frames[pm.getFrameId(w.link)]
            j = frame.parentJoint
            b = m.body("body" if j == self.robot.pitch_id else pm.names[j]).id
            local = frame.placement.act(np.zeros(3) if w.point is None else np.asarray(w.point))
            point = d.xpos[b] + d.xmat[b].reshape(3, 3) @ local
            f = np.asarray(w.force, dtype=float)
            d.xfrc_applied[b, :3] += f
            d.xfrc_applied[b, 3:] += np.asarray(w.torque, dtype=float) + np.cross(
                point - d.xipos[b], f)  # fmt: skip

    # ------------------------------------------------------------------ stepping
    def _hold(self, torques: Torques) -> tuple:
        """The torques checked and clipped: (all, saturated per motor)."""
        n = self.robot.n_arm
        tau_r, tau_l, tau_arm = read_torques(torques)
        if not (type(tau_arm) is np.ndarray and tau_arm.dtype == np.float64
                and tau_arm.shape == (n,)):  # fmt: skip
            tau_arm = as_vector("tau_arm", tau_arm, n)
        tau = self._tau
        tau[0], tau[1] = as_scalar("tau_r", tau_r), as_scalar("tau_l", tau_l)
        tau[2:] = tau_arm
        total = float(tau.sum())
        if total - total != 0.0:
            as_vector("tau_arm", tau_arm, n)  # names the one that is not finite
        if not self.limit_torques:
            return tau.copy(), np.zeros(tau.size, dtype=np.bool_)
        sat = np.abs(tau) > self._limit
        return np.clip(tau, -self._limit, self._limit), sat

    def saturate(self, torques: Torques) -> StepInfo:
        """What :meth:`step` would apply of ``torques`` (checked and clipped, ``contact``
        None), as :meth:`.Plant3D.saturate`.

        Raises:
            TwmmInputError: a bad torque, named (as :meth:`step`).
        """
        tau, sat = self._hold(torques)
        return _info(tau, sat, None, ())

    def step(self, torques: Torques) -> StepInfo:
        """Advance by ``dt`` with the torques held (``dt / timestep`` MuJoCo steps).

        Args:
            torques: the motor torques (:class:`~twmm_wbc.control.command.Torques`): ``tau_r``,
                ``tau_l``, the wheel motor torques [N m], each between the body and its wheel;
                ``tau_arm``, the arm joint torques [N m].

        Returns:
            What was applied, the ground forces at the step's start and the arm joints at
            a stop at its end.

        Raises:
            TwmmInputError: a torque is not finite, ``tau_arm`` has the wrong size, or
                ``tau_w`` is not ``tau_r + tau_l``.
            PlantError: MuJoCo's state is not finite after the step, or MuJoCo found the
                simulation unstable (non-finite or huge controls, positions, velocities or
                accelerations); the plant keeps its state and time.
        """
        tau, sat = self._hold(torques)
        mj, m, d = self._mj, self.model, self.data
        saved = (d.qpos.copy(), d.qvel.copy(), d.act.copy())
        warned = d.warning.number[self._unstable].tolist()
        t0 = self.t
        d.ctrl[:] = tau
        if self.forces:
            for k in range(self._n_sub):
                self._apply_forces(t0 + k * self.options.timestep)
                mj.mj_step(m, d)
                if k == 0:
                    contact = self.wheels.contact(t0)
        else:
            mj.mj_step(m, d)
            contact = self.wheels.contact(t0)
            if self._n_sub > 1:
                mj.mj_step(m, d, self._n_sub - 1)
        unstable = d.warning.number[self._unstable].tolist() != warned
        total = float(d.qpos.sum() + d.qvel.sum())
        if unstable or total - total != 0.0:  # (an overflow of the sum is not physical either)
            d.qpos[:], d.qvel[:], d.act[:] = saved  # (MuJoCo resets its data when unstable)
            d.time = t0
            mj.mj_forward(m, d)
            said = f": {WARNINGS[-1]}" if unstable and WARNINGS else ""
            raise PlantError(f"MujocoPlant.step at t = {t0:g} s (tau_r = {tau[0]:.3g}, tau_l = "
                             f"{tau[1]:.3g} N m): the simulation is unstable, MuJoCo's state "
                             f"not finite{said}")  # fmt: skip
        self.t = t0 + self._dt
        d.time = self.t
        self._psi, self._q0 = self._pose()[:2]  # (the unwrapping's reference)
        record_contact(self, contact)
        info = _info(tau, sat, contact, self._at_stop())
        self.n_saturated += int(info.saturated)
        return info

    def _at_stop(self) -> tuple[int, ...]:
        """The arm joints (indices into ``q``) at or beyond a limit (MuJoCo's soft limit lets
        a joint pressed into it past by a little); empty without the stops."""
        if not self.joint_stops:
            return ()
        q, r = self.data.qpos[self._qa], self.robot
        return tuple(int(i) for i in np.flatnonzero((q <= r.lower) | (q >= r.upper)))

    def contact_forces(self, torques: Torques) -> WheelContact:
        """The ground forces at the current state under ``torques`` (no step)."""
        tau, _ = self._hold(torques)
        self.data.ctrl[:] = tau
        self._apply_forces(self.t)
        self._mj.mj_forward(self.model, self.data)
        return record_contact(self, self.wheels.contact(self.t))
