"""The whole-body controller: one ``step(measurement, command) -> torques`` per control tick.

Composition (DESIGN.md section 1): the model terms once per tick; the balance layer turns the
pitch command into a wheel acceleration reference; the wheel DOB makes it real; the arm is
acceleration-controlled by a joint-space DOB. Arm mode ``"hold"`` keeps a joint posture (the
paper's experiment 2). A velocity mode turns a base velocity command into the pitch command so
the base tracks it and keeps station instead of drifting (the paper has no such loop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .balance import BacksteppingBalancer, BalanceGains, PitchModel, backstepping_law
from .baselines import LQRBalancer, LQRWeights, PDBalancer, PDGains
from .cog_task import CoGGains, CoGTask
from .jit import kernel
from .model import Robot
from .observers import (
    D_HAT,
    NOMINAL,
    TAU_PREV,
    DisturbanceObserver,
    WheelDOB,
    dob_update,
    wheel_nominal_inertia,
    wheel_torques,
)
from .state import PhysicalState
from .validation import (
    as_scalar,
    as_vector,
    one_of,
    positive_fields,
    positive_vector,
    replace_fields,
)
from .vdip import vdip_pitch_model

BALANCERS = ("backstepping", "pd", "lqr")
ARM_MODES = ("hold", "cog")


@dataclass
class Command:
    """What a planner asks for in one tick.

    Attributes:
        q0, dq0, ddq0: pitch command [rad, rad/s, rad/s^2] (ignored in velocity mode).
        v: base velocity command [m/s]; None = pitch mode (the paper's).
        w: yaw-rate command [rad/s] (0 on the planar plant).
        q_arm: arm posture to hold [rad] in arm mode "hold" (None = the posture at reset).
        x_cog, z_cog: arm CoG command in the vehicle frame [m] in arm mode "cog" (None = the
            CoG at reset); dx_cog, dz_cog [m/s] and ddx_cog, ddz_cog [m/s^2] their rates.
    """

    q0: float = 0.0
    dq0: float = 0.0
    ddq0: float = 0.0
    v: float | None = None
    w: float = 0.0
    q_arm: np.ndarray | None = None
    x_cog: float | None = None
    z_cog: float | None = None
    dx_cog: float = 0.0
    dz_cog: float = 0.0
    ddx_cog: float = 0.0
    ddz_cog: float = 0.0


@dataclass
class Torques:
    """Controller output.

    Attributes:
        tau_w: wheel motor torque, both wheels [N m]; tau_r, tau_l: per wheel [N m];
        tau_arm: arm joint torques [N m].
    """

    tau_w: float
    tau_r: float
    tau_l: float
    tau_arm: np.ndarray


@dataclass(frozen=True)
class VelocityGains:
    """Outer loop of velocity mode.

    A reference model moves v_ref towards v_cmd with at most ``max_accel`` and integrates
    x_ref; the desired base acceleration
    ``a_des = a_ref + kv (v_ref - dx) + kx (x_ref - x) + ki * integral(x_ref - x)``
    becomes a lean ``q0_cmd = q0_eq + atan(a_des / g)``, smoothed by a critically damped
    second-order filter of bandwidth ``omega_f`` that also gives the command's rate and
    acceleration.

    Attributes:
        kx [1/s^2], kv [1/s], ki [1/s^3], omega_f [rad/s], max_lean [rad],
        max_accel [m/s^2].
    """

    kx: float = 0.3
    kv: float = 4.0
    ki: float = 0.02
    omega_f: float = 15.0
    max_lean: float = math.radians(12.0)
    max_accel: float = 0.6

    def __post_init__(self) -> None:
        positive_fields(self, "kx", "kv", "ki", "omega_f", "max_lean", "max_accel")


@dataclass(frozen=True)
class ControllerConfig:
    """Settings of the whole-body controller (defaults: Table 4).

    Attributes:
        balancer: "backstepping" | "pd" | "lqr".
        arm_mode: "hold" (joint-space posture hold) or "cog" (the CoG task, section 3.2).
        cog: CoG-task gains (arm mode "cog").
        cog_solver: "wpi" (weighted pseudo-inverse) or "qp:<backend>" / "qp-fast:<backend>".
        joint_lower, joint_upper: position limits [rad] the QP enforces instead of the URDF's
            (e.g. a tightened limit); the pseudo-inverse has no limits.
        limit_horizon [s]: braking horizon of the QP's position bounds.
        arm_torque: "dob" (the paper: tau = Mn qdd_ref + d_hat, Mn the diagonal of the arm's
            inertia) or "id" (Pinocchio inverse dynamics of the whole reduced model, with the
            predicted pitch and wheel accelerations, plus a DOB on the residual).
        dt: control period [s].
        balance: backstepping gains; pd: PD gains; lqr: LQR weights.
        arm_kp [1/s^2], arm_kv [1/s]: joint-space PD of the posture hold.
        cutoff_joint [rad/s]: joint-space DOB (Table 4: 80).
        cutoff_translational, cutoff_rotational [rad/s]: wheel DOBs (Table 4: 400, 400).
        wheel_nominal: "model" (effective inertia from Pinocchio) or "paper" ((M+m0+m_d) R^2).
        velocity: outer-loop gains of velocity mode.
        fall_limit [rad]: |q0| beyond it marks the controller fallen (zero torque from then on).
    """

    balancer: str = "backstepping"
    arm_mode: str = "hold"
    dt: float = 1e-3
    balance: BalanceGains = field(default_factory=BalanceGains)
    pd: PDGains = field(default_factory=PDGains)
    lqr: LQRWeights = field(default_factory=LQRWeights)
    cog: CoGGains = field(default_factory=CoGGains)
    cog_solver: str = "wpi"
    joint_lower: tuple[float, ...] | None = None
    joint_upper: tuple[float, ...] | None = None
    limit_horizon: float = 0.1
    arm_torque: str = "dob"
    arm_kp: float = 225.0
    arm_kv: float = 30.0
    cutoff_joint: float = 80.0
    cutoff_translational: float = 400.0
    cutoff_rotational: float = 400.0
    wheel_nominal: str = "model"
    velocity: VelocityGains = field(default_factory=VelocityGains)
    fall_limit: float = math.radians(30.0)

    def __post_init__(self) -> None:
        one_of("balancer", self.balancer, BALANCERS)
        one_of("arm_mode", self.arm_mode, ARM_MODES)
        kind, _, _ = self.cog_solver.partition(":")
        one_of("cog_solver", kind, ("wpi", "qp", "qp-fast"))
        one_of("wheel_nominal", self.wheel_nominal, ("model", "paper"))
        one_of("arm_torque", self.arm_torque, ("dob", "id"))
        positive_fields(
            self,
            "dt",
            "arm_kp",
            "arm_kv",
            "cutoff_joint",
            "cutoff_translational",
            "cutoff_rotational",
            "fall_limit",
            "limit_horizon",
        )


def _command_values(cmd: Command, names: tuple[str, ...]) -> list[float]:
    """The named command fields as floats; one finiteness check per call on the hot path,
    and the field-by-field check (naming the bad field) only when something is wrong."""
    try:
        values = [float(getattr(cmd, n)) for n in names]
        if math.isfinite(sum(values)):
            return values
    except (TypeError, ValueError):
        pass
    return [as_scalar(f"command.{n}", getattr(cmd, n)) for n in names]


@kernel
def _arm_torques(S, dq, ddq_arm, tau_ff, effort, out):
    """Joint-space DOB torque (eq. 45, state ``S``) plus a feed-forward, clipped at the effort
    limits: ``out = clip(Mn ddq_arm + d_hat + tau_ff)``; the DOB is told ``out - tau_ff``."""
    dob_update(S, dq)
    for i in range(out.shape[0]):
        t = S[NOMINAL, i] * ddq_arm[i] + S[D_HAT, i] + tau_ff[i]
        lim = effort[i]
        t = lim if t > lim else (-lim if t < -lim else t)
        out[i] = t
        S[TAU_PREV, i] = t - tau_ff[i]


@kernel
def _paper_balance_tick(l0, body_mass, g, R, m_d, pos, J, dq, ddq_arm, J_qd, lam, c1, c2, K,
                        phi, dt, bstate, q0, dq0, q0c, dq0c, ddq0c, tread, dtheta, wheel_limit,
                        wheel_S, arm_S, dq_arm, tau_ff, effort, tau_arm):  # fmt: skip
    """The paper's balance and actuation in one call, for the usual configuration
    (backstepping on the VDIP, joint DOB): eq. 33-35, eq. 36 / 44, the wheel DOB (eq. 5-6,
    clipped) and the joint DOB (clipped into ``tau_arm``). The same kernels as the modular
    path, composed. Returns (tau_r, tau_l, wheel acceleration, gamma, beta, eta)."""
    gamma, beta, eta = vdip_pitch_model(l0, body_mass, g, R, m_d, q0, pos, J, dq, ddq_arm, J_qd)
    u = backstepping_law(lam, c1, c2, K, phi, dt, bstate, q0, dq0, q0c, dq0c, ddq0c, gamma,
                         beta, eta)  # fmt: skip
    tr, tl = wheel_torques(R, tread, R * u, 0.0, dtheta, dtheta, wheel_limit, wheel_S, True)
    _arm_torques(arm_S, dq_arm, ddq_arm, tau_ff, effort, tau_arm)
    return tr, tl, u, gamma, beta, eta


class WholeBodyController:
    """Balance + arm control of a two-wheeled mobile manipulator.

    Args:
        robot: the controller's model of the robot (may differ from the plant's).
        config: settings; keyword arguments override its fields.

    Call :meth:`reset` with the initial measurement, then :meth:`step` every ``dt``.
    """

    def __init__(self, robot: Robot, config: ControllerConfig | None = None, **overrides):
        base = config or ControllerConfig()
        if overrides:
            base = replace_fields(base, overrides, "controller option")
        self.robot = robot
        self.config = base
        self.dt = base.dt
        self.fallen = False
        self._log: dict[str, float] | None = {}

    # ------------------------------------------------------------------ setup
    def reset(self, meas: PhysicalState, q_arm_hold=None) -> None:
        """Initialise observers and integrators at the measured state."""
        r, c = self.robot, self.config
        qr, vr = r.reduced(meas)
        self.q_hold = (
            meas.q.copy() if q_arm_hold is None else as_vector("q_arm_hold", q_arm_hold, r.n_arm)
        )
        M = r.mass_matrix(qr)
        if c.balancer == "backstepping":
            self.balancer = BacksteppingBalancer(c.balance, c.dt)
        elif c.balancer == "pd":
            self.balancer = PDBalancer(c.pd, c.dt)
        else:
            self.balancer = LQRBalancer(r, self.q_hold, c.lqr, c.dt)
        j_eff, self.beta_true = wheel_nominal_inertia(M)
        if c.wheel_nominal == "paper":
            j_eff = (r.wheel_mass + r.body_mass + r.arm_mass) * r.R**2
        self.wheel_nominal_inertia = j_eff
        rot = (
            2.0 * r.model.inertias[r.wheel_ids[0]].inertia[1, 1]
            + r.yaw_inertia(qr) * (2.0 * r.R / r.tread) ** 2
        )
        self.wheel_dob = WheelDOB(
            r.R, r.tread, j_eff, rot, c.cutoff_translational, c.cutoff_rotational, c.dt
        )
        self.wheel_dob.reset(vr[0], 0.0)
        self.arm_nominal = positive_vector("arm nominal inertia", np.diag(M)[2:].copy())
        self.arm_dob = DisturbanceObserver(self.arm_nominal, c.cutoff_joint, c.dt)
        self.arm_dob.reset(vr[2:])
        self.fallen = False
        self.q0_eq = r.static_equilibrium_pitch(self.q_hold)
        cog = r.arm_cog(qr, vr)
        self.cog_hold = cog.pos.copy()
        self._x_hold, self._z_hold = float(cog.pos[0]), float(cog.pos[1])
        self._no_cog_cmd = np.full(2, np.nan)
        self._ddq_full = np.zeros(r.n)
        self.cog_task = self._make_cog_task() if c.arm_mode == "cog" else None
        if self.cog_task is not None:
            self.cog_task.reset(cog)
            if hasattr(self.cog_task, "use_torque_model"):
                # torque limits through the joint DOB's model tau = Mn a + d_hat (d_hat is
                # updated in place, so the task reads the current estimate every tick)
                self.cog_task.use_torque_model(self.arm_dob.d_hat, self.arm_nominal,
                                               r.arm_effort)  # fmt: skip
        # per-tick buffers (the hot path allocates only its outputs)
        self._qr = np.zeros(r.n)
        self._vr = np.zeros(r.n)
        self._dq_view = self._vr[1:]  # rates over (q0, arm)
        self._terms = r.new_terms()
        # M and h are read only by the exact coupling and the inverse-dynamics arm torque;
        # otherwise the tick skips CRBA and RNEA
        self._need_dynamics = c.balance.coupling == "model" or c.arm_torque == "id"
        # the paper's configuration runs its balance and actuation as one compiled call
        self._paper_path = (
            c.balancer == "backstepping" and c.balance.coupling == "vdip" and c.arm_torque == "dob"
        )
        self._J_qd = np.zeros(1 + r.n_arm)
        self._cog_cmd = self._no_cog_cmd
        self._cog_buf = np.zeros(6)  # CoG command: (x, z), rates, accelerations
        self._cog_views = (self._cog_buf[0:2], self._cog_buf[2:4], self._cog_buf[4:6])
        self._tau_ff = np.zeros(r.n_arm)
        self._hold_ref = np.zeros(1 + r.n_arm)
        self._default_cmd = Command()
        # velocity mode state
        self._x_ref = meas.x
        self._v_ref = meas.dx
        self._v_int = 0.0
        self._lean = np.array([meas.q0, 0.0])  # filtered lean and its rate

    # ------------------------------------------------------------------ per tick
    def _pitch_command(self, meas: PhysicalState, cmd: Command) -> tuple[float, float, float]:
        if cmd.v is None:
            q0, dq0, ddq0 = cmd.q0, cmd.dq0, cmd.ddq0
            try:
                if math.isfinite(q0 + dq0 + ddq0):
                    return q0, dq0, ddq0
            except TypeError:
                pass
            return _command_values(cmd, ("q0", "dq0", "ddq0"))  # names the bad field
        g = self.config.velocity
        v_cmd = as_scalar("command.v", cmd.v)
        dv = v_cmd - self._v_ref
        step = g.max_accel * self.dt
        a_ref = (max(-step, min(step, dv))) / self.dt
        self._v_ref += a_ref * self.dt
        self._x_ref += self._v_ref * self.dt
        ex = self._x_ref - meas.x
        self._v_int += ex * self.dt
        a_des = a_ref + g.kx * ex + g.kv * (self._v_ref - meas.dx) + g.ki * self._v_int
        target = self.q0_eq + max(
            -g.max_lean, min(g.max_lean, math.atan(a_des / self.robot.gravity))
        )
        w = g.omega_f
        lean, dlean = self._lean
        ddlean = w * w * (target - lean) - 2.0 * w * dlean
        dlean_new = dlean + ddlean * self.dt
        lean_new = lean + dlean_new * self.dt
        self._lean[:] = (lean_new, dlean_new)
        return lean_new, dlean_new, ddlean

    def _reduced(self, meas: PhysicalState) -> tuple[np.ndarray, np.ndarray]:
        """The measurement in reduced coordinates, in the controller's own buffers."""
        r = self.robot
        if meas.q.shape[0] != r.n_arm:
            r.reduced(meas)  # raises, naming the mismatch
        qr, vr = self._qr, self._vr
        qr[0] = meas.theta_w
        qr[1] = meas.q0
        qr[2:] = meas.q
        vr[0] = meas.dx / r.R
        vr[1] = meas.dq0
        vr[2:] = meas.dq
        return qr, vr

    def step(self, meas: PhysicalState, cmd: Command | None = None) -> Torques:
        """Torques for one tick from the measured state and the command."""
        r, c = self.robot, self.config
        if cmd is None:
            cmd = self._default_cmd
        if self.fallen or abs(meas.q0) > c.fall_limit:
            self.fallen = True
            self._log = {"fallen": 1.0}
            return Torques(0.0, 0.0, 0.0, np.zeros(r.n_arm))
        qr, vr = self._reduced(meas)
        terms = r._terms_into(qr, vr, self._terms, self._need_dynamics)
        # arm: acceleration reference over (q0, arm); the q0 entry is what the arm's solution
        # implies for the passive pitch (~0 with w11 large), used only in eta
        ddq_ref = self._arm_reference(terms, meas, cmd)
        ddq_arm = ddq_ref[1:]
        # balance layer
        q0c, dq0c, ddq0c = self._pitch_command(meas, cmd)
        if self._paper_path:
            return self._paper_tick(terms, meas, ddq_arm, q0c, dq0c, ddq0c)
        pm = self._pitch_model(terms, ddq_arm, meas.q0)
        ddqw = self.balancer.wheel_acceleration(meas.q0, meas.dq0, q0c, dq0c, ddq0c, pm)
        # wheel DOB: (dv, dw) -> per-wheel torques
        dth = meas.dx / r.R
        tau_r, tau_l = self.wheel_dob.clipped_torques(r.R * ddqw, 0.0, dth, dth,
                                                      0.5 * r.wheel_effort)  # fmt: skip
        # arm joint-space DOB, alone (the paper) or on the residual of inverse dynamics
        tau_ff = self._tau_ff
        if c.arm_torque == "id":
            ddq_full = self._ddq_full
            ddq_full[0] = ddqw
            ddq_full[1] = pm.gamma - pm.beta * ddqw - pm.eta  # predicted pitch (eq. 32)
            ddq_full[2:] = ddq_arm
            tau_ff[:] = terms.M[2:] @ ddq_full + terms.h[2:] - self.arm_nominal * ddq_arm
        tau_arm = np.empty(r.n_arm)
        _arm_torques(self.arm_dob.state, meas.dq, ddq_arm, tau_ff, r.arm_effort, tau_arm)
        self._last = (q0c, ddqw, pm.gamma, pm.beta, pm.eta, terms.cog.pos, self._cog_cmd)
        self._log = None  # log() builds the dict from _last
        return Torques(tau_r + tau_l, tau_r, tau_l, tau_arm)

    def _paper_tick(self, terms, meas: PhysicalState, ddq_arm, q0c, dq0c, ddq0c) -> Torques:
        """The balance layer, wheel and joint DOBs of the paper's configuration in one call."""
        r, cog, bal = self.robot, terms.cog, self.balancer
        g = bal.gains
        tau_arm = np.empty(r.n_arm)
        tau_r, tau_l, ddqw, gamma, beta, eta = _paper_balance_tick(
            r.l0, r.body_mass, r.gravity, r.R, cog.mass, cog.pos, cog.J, self._dq_view, ddq_arm,
            self._J_qd, g.lam, g.c1, g.c2, g.K, g.phi, bal.dt, bal.state, meas.q0, meas.dq0,
            q0c, dq0c, ddq0c, r.tread, meas.dx / r.R, 0.5 * r.wheel_effort,
            self.wheel_dob.dob.state, self.arm_dob.state, meas.dq, self._tau_ff, r.arm_effort,
            tau_arm,
        )  # fmt: skip
        self._last = (q0c, ddqw, gamma, beta, eta, cog.pos, self._cog_cmd)
        self._log = None
        return Torques(tau_r + tau_l, tau_r, tau_l, tau_arm)

    def _make_cog_task(self):
        c = self.config
        if c.cog_solver == "wpi":
            return CoGTask(self.robot.n_arm, c.cog, c.dt)
        from .qp import QPCoGTask

        kind, _, backend = c.cog_solver.partition(":")
        return QPCoGTask(
            self.robot,
            c.cog,
            c.dt,
            backend=backend or "osqp",
            fast=kind == "qp-fast",
            lower=c.joint_lower,
            upper=c.joint_upper,
            limit_horizon=c.limit_horizon,
        )

    def _arm_reference(self, terms, meas: PhysicalState, cmd: Command) -> np.ndarray:
        """Joint acceleration reference over (q0, arm) [rad/s^2]."""
        c, n = self.config, self.robot.n_arm
        if self.cog_task is None:
            q_cmd = self.q_hold if cmd.q_arm is None else as_vector("command.q_arm", cmd.q_arm, n)
            self._cog_cmd = self._no_cog_cmd
            out = self._hold_ref
            out[1:] = c.arm_kp * (q_cmd - meas.q) - c.arm_kv * meas.dq
            return out
        x, z = cmd.x_cog, cmd.z_cog
        x = self._x_hold if x is None else x
        z = self._z_hold if z is None else z
        rates = (cmd.dx_cog, cmd.dz_cog, cmd.ddx_cog, cmd.ddz_cog)
        try:
            ok = math.isfinite(x + z + sum(rates))
        except TypeError:
            ok = False
        if not ok:  # the field-by-field check names the bad one
            _command_values(
                cmd, tuple(n for n in ("x_cog", "z_cog") if getattr(cmd, n) is not None)
            )
            _command_values(cmd, ("dx_cog", "dz_cog", "ddx_cog", "ddz_cog"))
        buf = self._cog_buf
        buf[0] = x
        buf[1] = z
        buf[2:] = rates
        xc, dxc, ddxc = self._cog_views
        self._cog_cmd = xc
        return self.cog_task.step(terms.cog, self._qr, self._vr, xc, dxc, ddxc)

    def _pitch_model(self, terms, ddq_arm: np.ndarray, q0: float) -> PitchModel:
        """gamma, beta, eta of eq. 32 from the VDIP (paper) or the exact model."""
        if self.config.balance.coupling == "vdip":
            r, cog = self.robot, terms.cog
            # eta from the arm's commanded accelerations (errata); the pitch is not commanded
            return PitchModel(*vdip_pitch_model(r.l0, r.body_mass, r.gravity, r.R, cog.mass,
                                                q0, cog.pos, cog.J, self._dq_view,
                                                ddq_arm, self._J_qd))  # fmt: skip
        M, h = terms.M, terms.h
        # Sum of rows theta_w and q0: the motor torque cancels (it reacts on the body).
        _, beta = wheel_nominal_inertia(M)
        denom = M[0, 1] + M[1, 1]
        gamma = -(h[0] + h[1]) / denom
        eta = float((M[0, 2:] + M[1, 2:]) @ ddq_arm) / denom
        return PitchModel(gamma, beta, eta)

    def log(self) -> dict[str, float]:
        """Internals of the last tick (pitch command, model terms, z1, sigma, V2, arm CoG)."""
        if self._log is None:
            q0c, ddqw, gamma, beta, eta, cog, cog_cmd = self._last
            self._log = {
                "q0_cmd": q0c,
                "ddqw_ref": ddqw,
                "gamma": gamma,
                "beta": beta,
                "eta": eta,
                "x_cog": float(cog[0]),
                "z_cog": float(cog[1]),
                "x_cog_cmd": float(cog_cmd[0]),
                "z_cog_cmd": float(cog_cmd[1]),
                "fallen": 0.0,
                **self.balancer.log(),
                **(self.cog_task.log() if self.cog_task is not None else {}),
            }
        return dict(self._log)
