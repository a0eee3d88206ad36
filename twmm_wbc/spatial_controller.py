"""The whole-body controller in 3D: balance, drive, turn and hold the arm CoG (issue 13).

One ``step(measurement, command) -> torques`` per tick on a
:class:`~twmm_wbc.spatial_model.SpatialRobot`, built from the planar controller's parts:

- the arm task: :class:`~twmm_wbc.cog_task3d.SpatialCoGTask` (the CoG x, y, z; x, z for an arm
  that cannot move it sideways) or the planar joint hold (``"hold"``);
- the balance layer, unchanged: the pitch model of the **sagittal projection** (the VDIP of
  the x, z rows of the arm CoG, eq. 33-35, or ``coupling="model"``: the exact rows of the 3D
  reduced dynamics with the yaw column dropped) and the backstepping balancer (eq. 14-36, 44);
- the pitch reference: the command's (pitch mode) or the planar :class:`VelocityLoop` on the
  path length s = R theta_w and the forward speed v (velocity mode);
- the heading: :class:`~twmm_wbc.yaw.YawLoop`, w or a held heading;
- the wheel DOB of eq. 5-6 with both channels: (R qw_ddot, dw_ref) -> (tau_r, tau_l), clipped
  at the per-wheel limit, and the joint DOB of eq. 45 (optionally on the residual of the 3D
  inverse dynamics, ``arm_torque="id"``).

The planar controller is untouched; this class reuses its parts through their interfaces.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .balance import BacksteppingBalancer, BalanceGains, backstepping_law
from .cog_qp3d import SpatialQPCoGTask, default_qp_backend
from .cog_task import REF, check_solvable
from .cog_task3d import (
    TASK_ROWS,
    SpatialCoGGains,
    SpatialCoGTask,
    hold_rows,
    lateral_command,
    lateral_row_moves,
    select_rows,
    task_tick3,
)
from .command import Command, Torques
from .config import ARM_TORQUES
from .ee_task import EETask, EETaskGains
from .errors import TwmmError, TwmmInputError
from .jit import kernel
from .joint_hold import hold_reference
from .lateral import DDY_CMD, DY_CMD, Y_CMD, LateralGains, LateralMargin, lateral_update
from .model import cog_equilibrium_pitch, cog_equilibrium_rates
from .observers import (
    DisturbanceObserver,
    JointDOB,
    WheelDOB,
    joint_torques,
    wheel_nominal_inertia,
    wheel_torques,
)
from .pitch_model import ExactPitchModel, VDIPPitchModel
from .posture import check_posture
from .spatial_model import SpatialRobot
from .spatial_state import SpatialState
from .spatial_terms import SpatialTerms, pin_inputs, vehicle_terms
from .validation import as_scalar, as_vector, one_of, positive_fields, replace_fields
from .vdip import vdip_pitch_model
from .velocity import (
    DLEAN,
    LEAN,
    VelocityGains,
    VelocityLoop,
    follow_equilibrium,
    velocity_reference,
)
from .yaw import W_REF, YawGains, YawLoop, yaw_update

__all__ = [
    "SpatialCommand",
    "SpatialControllerConfig",
    "SpatialWholeBodyController",
    "sagittal_dynamics",
]

#: Arm tasks of the 3D controller.
SPATIAL_ARM_TASKS = ("cog", "cog-qp", "hold")
#: Pitch-model sources of the 3D controller (the planar registry's names).
SPATIAL_COUPLINGS = ("vdip", "model")


#: The velocity loop's gains in 3D: the planar loop's with a stiffer position term (the planar
#: kx = 0.3 1/s^2 with kv = 4 1/s has a 13 s pole: a push of 20 N for 0.2 s left the Z1 12 cm
#: off its spot 7 s later); kx = 4, kv = 6, ki = 0.5 bring it back to 1 cm in 10 s.
STATION_KEEPING = VelocityGains(kx=4.0, kv=6.0, ki=0.5)


@dataclass
class SpatialCommand(Command):
    """A :class:`~twmm_wbc.command.Command` with the arm CoG's lateral row.

    Attributes:
        y_cog [m], dy_cog [m/s], ddy_cog [m/s^2]: the CoG's y target in the vehicle frame
            (> 0 to the left; None: the CoG at reset, or the lateral-margin lean with
            ``lateral`` on) and its rates (None = 0). Only a 3-row CoG task reads them.
        w: yaw rate [rad/s] (> 0 turns left); None holds the heading.
    """

    y_cog: float | None = None
    dy_cog: float | None = None
    ddy_cog: float | None = None


@dataclass(frozen=True)
class SpatialControllerConfig:
    """Settings of the 3D controller (the planar defaults of Table 4 where they exist).

    Attributes:
        arm_task: "cog" (:class:`~twmm_wbc.cog_task3d.SpatialCoGTask`), "cog-qp" (the same
            task as a QP with the joint limits, :class:`~twmm_wbc.cog_qp3d.SpatialQPCoGTask`)
            or "hold".
        qp_backend: the QP solver of "cog-qp" (an installed qpsolvers name; with ``qp_fast``
            one of osqp, daqp, proxqp; default daqp if installed, else osqp); qp_fast: keep
            one solver across ticks instead of calling qpsolvers.
        limit_horizon [s]: braking horizon of the QP's position bounds.
        joint_lower, joint_upper [rad]: position limits the QP enforces instead of the
            URDF's (e.g. a tightened limit); None: the URDF's.
        coupling: "vdip" (the paper's, on the sagittal projection) or "model" (exact).
        arm_torque: "id" (3D inverse dynamics of the whole reduced model with the predicted
            pitch, wheel and yaw accelerations, plus the joint DOB on the residual; the
            default) or "dob" (the paper: the diagonal DOB alone). The diagonal DOB does not
            hold the 6- and 7-joint arms (their joint inertias are coupled: the Panda's first
            joint's diagonal is 38 times its effective inertia; the Z1 and the Panda lift a
            wheel within a second of a speed step).
        dt [s]; balance, cog, velocity, yaw, lateral: the parts' gains.
        ee: the end-effector task's gains (:mod:`twmm_wbc.ee_task`; with the CoG task on a
            robot with an ``ee`` frame it is :attr:`SpatialWholeBodyController.ee_task`,
            idle until its ``set_target``); None: no end-effector task.
        arm_kp [1/s^2], arm_kv [1/s]: the posture hold's PD.
        cutoff_joint [rad/s]: the joint DOB (None: 80, Table 4, with "dob"; 1 on the
            inverse dynamics' residual with "id", as the planar scaling case).
        cutoff_translational, cutoff_rotational [rad/s]: the wheel DOBs (Table 4: 400).
        fall_limit [rad]: |q0| beyond it the controller is fallen (zero torque).
    """

    arm_task: str = "cog"
    coupling: str = "vdip"
    arm_torque: str = "id"
    dt: float = 1e-3
    balance: BalanceGains = field(default_factory=BalanceGains)
    cog: SpatialCoGGains = field(default_factory=SpatialCoGGains)
    velocity: VelocityGains = field(default_factory=lambda: STATION_KEEPING)
    yaw: YawGains = field(default_factory=YawGains)
    lateral: LateralGains = field(default_factory=LateralGains)
    ee: EETaskGains | None = field(default_factory=EETaskGains)
    arm_kp: float = 225.0
    arm_kv: float = 30.0
    cutoff_joint: float | None = None
    cutoff_translational: float = 400.0
    cutoff_rotational: float = 400.0
    fall_limit: float = math.radians(30.0)
    qp_backend: str = field(default_factory=default_qp_backend)
    qp_fast: bool = True
    limit_horizon: float = 0.1
    joint_lower: tuple[float, ...] | None = None
    joint_upper: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        one_of("arm_task", self.arm_task, SPATIAL_ARM_TASKS)
        if not isinstance(self.qp_fast, bool):
            raise TwmmInputError(f"qp_fast: expected true or false, got {self.qp_fast!r}")
        positive_fields(self, "limit_horizon")
        if self.arm_task == "cog-qp":  # (qpsolvers is imported only for the QP)
            allowed = SpatialQPCoGTask.backends(self.qp_fast)
            if self.qp_backend not in allowed:
                raise TwmmInputError(
                    f"qp_backend: {self.qp_backend!r} is not an installed QP backend"
                    f"{' of the fast path (qp_fast)' if self.qp_fast else ''}; allowed: {allowed}"
                )
        one_of("coupling", self.coupling, SPATIAL_COUPLINGS)
        one_of("arm_torque", self.arm_torque, ARM_TORQUES)
        positive_fields(self, "dt", "arm_kp", "arm_kv", "cutoff_translational",
                        "cutoff_rotational", "fall_limit")  # fmt: skip
        if self.cutoff_joint is not None:
            positive_fields(self, "cutoff_joint")

    @property
    def joint_cutoff(self) -> float:
        """The joint DOB's cut-off [rad/s] (see ``cutoff_joint``)."""
        if self.cutoff_joint is not None:
            return self.cutoff_joint
        return 1.0 if self.arm_torque == "id" else 80.0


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


@kernel
def load_planar(c, nu, R, qr, vr, q):
    """The sagittal (planar) reduced state (theta_w, q0, arm) and rates, and the task's
    angles (q0, arm), from the chart and rates; False if any value is not finite."""
    ok = True
    for i in range(c.shape[0]):
        ok = ok and math.isfinite(c[i])
    for i in range(nu.shape[0]):
        ok = ok and math.isfinite(nu[i])
    qr[0] = 0.5 * (c[4] + c[5])
    qr[1] = c[3]
    vr[0] = nu[0] / R
    vr[1] = nu[2]
    q[0] = c[3]
    for k in range(c.shape[0] - 6):
        qr[2 + k] = c[6 + k]
        vr[2 + k] = nu[3 + k]
        q[1 + k] = c[6 + k]
    return ok


@kernel
def load_measurement(x, y, psi, q0, theta_r, theta_l, q_arm, v, dpsi, dq0, dq_arm, R, c, nu, qr,
                     vr, q):  # fmt: skip
    """The chart c and rates nu of a measurement's fields, then :func:`load_planar` (the
    sagittal state and the task's angles); False if any value is not finite."""
    c[0] = x
    c[1] = y
    c[2] = psi
    c[3] = q0
    c[4] = theta_r
    c[5] = theta_l
    nu[0] = v
    nu[1] = dpsi
    nu[2] = dq0
    for k in range(q_arm.shape[0]):
        c[6 + k] = q_arm[k]
        nu[3 + k] = dq_arm[k]
    return load_planar(c, nu, R, qr, vr, q)


@kernel
def load_inputs(x, y, psi, q0, theta_r, theta_l, q_arm, v, dpsi, dq0, dq_arm, F, lay):
    """:func:`load_measurement`, then (if the values are finite) Pinocchio's inputs of the
    chart and rates (:func:`~twmm_wbc.spatial_terms.pin_inputs`), in one call, on the
    controller's packed buffer ``F`` with its layout ``lay`` (see :func:`spatial_tail`);
    False if any value is not finite."""
    K = _entry(F, lay, F_CONST)
    c = _entry(F, lay, F_C)
    nu = _entry(F, lay, F_NU)
    ok = load_measurement(x, y, psi, q0, theta_r, theta_l, q_arm, v, dpsi, dq0, dq_arm, K[K_R],
                          c, nu, _entry(F, lay, F_QR), _entry(F, lay, F_SVR),
                          _entry(F, lay, F_Q))  # fmt: skip
    if ok:
        vrel = _entry(F, lay, A_PVREL)
        nv = vrel.shape[0]
        lin = _entry(lay, lay, I_LIN)
        rot = _entry(lay, lay, I_ROT)
        pin_inputs(_entry(F, lay, F_T).reshape((nv, c.shape[0])),
                   _entry(F, lay, F_S).reshape((nv, nu.shape[0])),
                   lin.reshape((2, lin.shape[0] // 2)), rot.reshape((2, rot.shape[0] // 2)),
                   _entry(F, lay, A_PY), c, nu, int(K[K_IV_PITCH]), _entry(lay, lay, I_IVARM),
                   K[K_DYN] != 0.0, _entry(F, lay, A_PQ), _entry(F, lay, A_PV), vrel)  # fmt: skip
    return ok


@kernel
def id_feedforward(M, h, dv, dw, ddq0, ddq_arm, nominal, ddnu, out):
    """The arm rows of the 3D inverse dynamics at the predicted accelerations
    ddnu = (dv, dw, ddq0, ddq_arm), less the joint DOB's nominal part: the feed-forward the
    DOB then corrects [N m]."""
    ddnu[0] = dv
    ddnu[1] = dw
    ddnu[2] = ddq0
    n = ddq_arm.shape[0]
    for k in range(n):
        ddnu[3 + k] = ddq_arm[k]
    for i in range(n):
        acc = h[3 + i] - nominal[i] * ddq_arm[i]
        for j in range(ddnu.shape[0]):
            acc += M[3 + i, j] * ddnu[j]
        out[i] = acc


@kernel
def vdip_tail(rows, cpos, cvel, cJ, cdJdq, spos, svel, sJ, sdJdq, vparams, m_d, q0, dq0, sdq,
              ddq_arm, J_qd, pm, bgains, dt, bstate, ref, R, W, dw, v, dpsi, limit, wS, use_id,
              M, h, nominal, ddnu, tau_ff, jS, dq_arm, effort, tau_arm):  # fmt: skip
    """The tick after the arm task with the VDIP pitch model, in one call of the parts'
    kernels: the x, z rows of the arm CoG (:func:`select_rows`), the pitch model (eq. 33-35,
    into ``pm``), the balancer (eq. 36), the wheel DOB (eq. 5-6; dv = R ddqw and the yaw
    acceleration ``dw``), with ``use_id`` the inverse dynamics' feed-forward
    (:func:`id_feedforward`) and the joint DOB (eq. 45, into ``tau_arm``). Returns
    (ddqw [rad/s^2], tau_r, tau_l [N m])."""
    select_rows(rows, cpos, cvel, cJ, cdJdq, spos, svel, sJ, sdJdq)
    vdip_pitch_model(vparams, m_d, q0, spos, sJ, sdq, ddq_arm, J_qd, pm)
    ddqw = backstepping_law(bgains, dt, bstate, q0, dq0, ref, pm)
    dr = (v + 0.5 * W * dpsi) / R
    dl = (v - 0.5 * W * dpsi) / R
    tau_r, tau_l = wheel_torques(R, W, R * ddqw, dw, dr, dl, limit, wS, True)
    if use_id:
        ddq0 = pm[0] - pm[1] * ddqw - pm[2]  # the predicted pitch (eq. 32)
        id_feedforward(M, h, R * ddqw, dw, ddq0, ddq_arm, nominal, ddnu, tau_ff)
    joint_torques(jS, dq_arm, ddq_arm, tau_ff, effort, tau_arm)
    return ddqw, tau_r, tau_l


@kernel
def slow_coordinates(R, L, s0, c, nu, dlean):
    """The velocity loop's path length and speed [m, m/s] (see
    :meth:`SpatialWholeBodyController._slow`) from the chart ``c``, rates ``nu``, the lever
    L [m], the path length at reset s0 [m] and the equilibrium follower's rate dlean
    [rad/s]."""
    s = R * 0.5 * (c[4] + c[5]) + L * c[3] - s0
    return s, nu[0] + L * (nu[2] - dlean)


#: Entries of the controller's packed buffer (:attr:`SpatialWholeBodyController._f`), whose
#: (start, stop) pairs its layout array holds: the constants (indices K_*), the chart, the
#: rates, (q0, arm), the pitch reference and model, the ID's feed-forward and accelerations,
#: the equilibrium follower, the sagittal CoG terms and rates, the joint DOB's nominal, the
#: sagittal angles, copies of the chart's T, S and S's nonzero values; then (with the fused
#: tick) the parts' arrays the buffer holds for them (their attributes are views of it): the arm
#: CoG terms and M, h (SpatialTerms), the lateral margin's parameters and state, the CoG
#: task's gains, command, row buffers, weights, damping, posture, work rows, null-space term,
#: solution, held CoG and (x, y, z) command, the velocity loop's gains and state, the heading
#: loop's, the VDIP's parameters and J_qd, the balancer's gains and state, the arm's effort,
#: the states of the workspace, wheel and joint DOBs, SpatialTerms' Pinocchio q, v, relative
#: rates and chart work array. Then the integer entries, which the layout array itself holds
#: after the pairs: the task's rows, copies of the chart's s_idx, lin, rot, and SpatialTerms'
#: CoG columns and arm velocity indices.
(F_CONST, F_C, F_NU, F_Q, F_REF, F_PM, F_TAU_FF, F_DDNU, F_EQ_FOLLOW, F_EQ_OUT, F_SPOS, F_SVEL,
 F_SJ, F_SDJDQ, F_SVR, F_NOMINAL, F_QR, F_T, F_S, F_SVAL, A_CPOS, A_CVEL, A_CJ, A_CDJDQ, A_M, A_H,
 A_LATP, A_LATS, A_TGAINS, A_TCMD, A_TPOS, A_TVEL, A_TJ, A_TDJDQ, A_WINV, A_KNV, A_POSTURE,
 A_WORK, A_QN, A_QOUT, A_HOLD, A_COG3, A_VG, A_VST, A_YG, A_YST, A_VPARAMS, A_JQD, A_BGAINS,
 A_BSTATE, A_EFFORT, A_WS, A_WHEEL_S, A_JS, A_PQ, A_PV, A_PVREL, A_PY, I_ROWS, I_SIDX, I_LIN,
 I_ROT, I_COLS, I_IVARM) = range(64)  # fmt: skip
#: the number of float entries without the fused tick's (F_*), and of all entries
_N_OWN, _N_ENTRIES = A_CPOS, I_IVARM + 1
#: The constants of the packed buffer: R, W, gravity [m/s^2], dt [s], the lever L [m], s0 [m],
#: the wheel torque limit [N m], arm_torque "id" (1/0), the CoG task's posture stiffness
#: [1/s^2] and whether it uses it (1/0), the task has the y row (1/0), the balancer's dt [s],
#: the model terms need the dynamics (1/0), the pitch's Pinocchio velocity index.
(K_R, K_W, K_GRAV, K_DT, K_LEVER, K_S0, K_WLIM, K_USE_ID, K_POST, K_USE_POST, K_Y_ROW, K_BDT,
 K_DYN, K_IV_PITCH) = range(14)  # fmt: skip


@kernel
def _entry(F, lay, k):
    """Entry ``k`` of a packed buffer ``F`` with the layout ``lay`` (a view)."""
    return F[lay[2 * k] : lay[2 * k + 1]]


@kernel
def tail_head(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass, total_mass,
              hold_cmd, lean_cmd):  # fmt: skip
    """The first part of :func:`spatial_tail`: the model terms, the lateral margin, the CoG
    task's command and tick (into the task's solution). Returns (w_max [rad/s], V, det)."""
    c = _entry(F, lay, F_C)
    nu = _entry(F, lay, F_NU)
    q = _entry(F, lay, F_Q)
    K = _entry(F, lay, F_CONST)
    rows = _entry(lay, lay, I_ROWS)
    s_val = _entry(F, lay, F_SVAL)
    s_idx = _entry(lay, lay, I_SIDX).reshape((2, s_val.shape[0]))
    n1 = q.shape[0]
    m = rows.shape[0]
    nn = nu.shape[0]
    cpos = _entry(F, lay, A_CPOS)
    cvel = _entry(F, lay, A_CVEL)
    cJ = _entry(F, lay, A_CJ).reshape((3, n1))
    cdJdq = _entry(F, lay, A_CDJDQ)
    lat_s = _entry(F, lay, A_LATS)
    tcmd = _entry(F, lay, A_TCMD)
    cog3 = _entry(F, lay, A_COG3)
    vehicle_terms(c, K[K_R], Mf, hf, s_idx, s_val, K[K_DYN] != 0.0, oM, com, vcom, acom, Js,
                  _entry(lay, lay, I_COLS), _entry(F, lay, A_M).reshape((nn, nn)),
                  _entry(F, lay, A_H), cpos, cvel, cdJdq, cJ)  # fmt: skip
    w_max = lateral_update(_entry(F, lay, A_LATP), lat_s, body_mass, arm_mass, total_mass, c[3],
                           cpos[1], cpos[2], nu[0], _entry(F, lay, A_YST)[W_REF])  # fmt: skip
    if hold_cmd:
        hold_rows(rows, _entry(F, lay, A_HOLD), tcmd, cog3)
    if lean_cmd:
        lateral_command(tcmd, cog3, m, lat_s[Y_CMD], lat_s[DY_CMD], lat_s[DDY_CMD])
    V, det = task_tick3(
        rows, cpos, cvel, cJ, cdJdq, _entry(F, lay, A_TGAINS), K[K_POST], K[K_USE_POST] != 0.0,
        tcmd, _entry(F, lay, A_TPOS), _entry(F, lay, A_TVEL),
        _entry(F, lay, A_TJ).reshape((m, n1)), _entry(F, lay, A_TDJDQ), q, nu[2:],
        _entry(F, lay, A_WINV), _entry(F, lay, A_KNV), _entry(F, lay, A_POSTURE),
        _entry(F, lay, A_WS).reshape((8, m)), _entry(F, lay, A_WORK).reshape((3, m)),
        _entry(F, lay, A_QN), _entry(F, lay, A_QOUT))  # fmt: skip
    return w_max, V, det


@kernel
def tail_rest(F, lay, qdd, arm_mass, velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd, w_max,
              tau_arm):  # fmt: skip
    """The second part of :func:`spatial_tail`, from the arm's accelerations over (q0, arm)
    ``qdd`` [rad/s^2] and the lateral margin's w limit w_max [rad/s]: the pitch reference,
    the heading loop and :func:`vdip_tail`. Returns (ddqw [rad/s^2], tau_r, tau_l [N m],
    dw_ref [rad/s^2])."""
    c = _entry(F, lay, F_C)
    nu = _entry(F, lay, F_NU)
    K = _entry(F, lay, F_CONST)
    ref = _entry(F, lay, F_REF)
    eq_follow = _entry(F, lay, F_EQ_FOLLOW)
    n1 = qdd.shape[0]
    nn = nu.shape[0]
    R = K[K_R]
    if velocity_mode:
        vg = _entry(F, lay, A_VG)
        dt = K[K_DT]
        follow_equilibrium(vg[3], dt, eq_follow, q0_eq, dq0_eq, ddq0_eq, _entry(F, lay, F_EQ_OUT))
        s, v = slow_coordinates(R, K[K_LEVER], K[K_S0], c, nu, eq_follow[DLEAN])
        velocity_reference(vg, dt, K[K_GRAV], q0_eq, dq0_eq, ddq0_eq, _entry(F, lay, A_VST), s,
                           v, v_cmd, ref)  # fmt: skip
    dw = yaw_update(_entry(F, lay, A_YG), _entry(F, lay, A_YST), c[2], nu[1], w_cmd, w_max)
    ddqw, tau_r, tau_l = vdip_tail(
        _XZ, _entry(F, lay, A_CPOS), _entry(F, lay, A_CVEL),
        _entry(F, lay, A_CJ).reshape((3, n1)), _entry(F, lay, A_CDJDQ), _entry(F, lay, F_SPOS),
        _entry(F, lay, F_SVEL), _entry(F, lay, F_SJ).reshape((2, n1)), _entry(F, lay, F_SDJDQ),
        _entry(F, lay, A_VPARAMS), arm_mass, c[3], nu[2], _entry(F, lay, F_SVR)[1:], qdd[1:],
        _entry(F, lay, A_JQD), _entry(F, lay, F_PM), _entry(F, lay, A_BGAINS), K[K_BDT],
        _entry(F, lay, A_BSTATE), ref, R, K[K_W], dw, nu[0], nu[1], K[K_WLIM],
        _entry(F, lay, A_WHEEL_S).reshape((8, 2)), K[K_USE_ID] != 0.0,
        _entry(F, lay, A_M).reshape((nn, nn)), _entry(F, lay, A_H), _entry(F, lay, F_NOMINAL),
        _entry(F, lay, F_DDNU), _entry(F, lay, F_TAU_FF), _entry(F, lay, A_JS).reshape((8, n1 - 1)),
        nu[3:], _entry(F, lay, A_EFFORT), tau_arm)  # fmt: skip
    return ddqw, tau_r, tau_l, dw


@kernel
def spatial_tail(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass, total_mass,
                 hold_cmd, lean_cmd, velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd,
                 tau_arm):  # fmt: skip
    """The common tick of the controller after Pinocchio's, in one call (:func:`tail_head`,
    then :func:`tail_rest` on the CoG task's solution): the model terms
    (:func:`~twmm_wbc.spatial_terms.vehicle_terms` of Pinocchio's Mf, hf, oM, com, vcom,
    acom, Js, as :meth:`~twmm_wbc.spatial_terms.SpatialTerms.update`), the lateral
    margin (:func:`~twmm_wbc.lateral.lateral_update`), the CoG task's command (with
    ``hold_cmd`` the held CoG, :func:`~twmm_wbc.cog_task3d.hold_rows`; with ``lean_cmd`` the
    margin's y, :func:`~twmm_wbc.cog_task3d.lateral_command`) and tick
    (:func:`~twmm_wbc.cog_task3d.task_tick3`), with ``velocity_mode`` the equilibrium
    follower and the velocity loop (:func:`~twmm_wbc.velocity.velocity_reference`; else the
    pitch reference in the buffer is the command's) at the commanded speed v_cmd [m/s]
    about the equilibrium pitch q0_eq [rad] with its rates [rad/s, rad/s^2], the heading loop
    at the commanded yaw rate w_cmd [rad/s]
    (:func:`~twmm_wbc.yaw.yaw_update`) and :func:`vdip_tail`. Returns (ddqw [rad/s^2],
    tau_r, tau_l [N m], dw_ref [rad/s^2], V, det); with det not above 1e-18 (a singular
    task, which the caller raises) it stops after the task.

    ``F``, ``lay``: the packed buffer and its layout (entries F_*, A_*, I_*);
    the masses of the body, the arm, the robot [kg]; tau_arm: out, the arm torques [N m]."""
    w_max, V, det = tail_head(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass,
                              total_mass, hold_cmd, lean_cmd)  # fmt: skip
    if not det > 1e-18:
        return 0.0, 0.0, 0.0, 0.0, V, det
    ddqw, tau_r, tau_l, dw = tail_rest(F, lay, _entry(F, lay, A_QOUT), arm_mass, velocity_mode,
                                       q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd, w_max,
                                       tau_arm)  # fmt: skip
    return ddqw, tau_r, tau_l, dw, V, det


class _SagittalTerms:
    """The planar pitch-model sources' view of a 3D tick: ``cog`` (pos, J, mass of the x, z
    rows), ``vr`` (theta_w rate, dq0, dq), and M, h over (theta_w, q0, arm)."""

    class _CoG:
        def __init__(self, mass: float, pos, vel, J, dJdq):
            self.pos, self.vel, self.J, self.dJdq = pos, vel, J, dJdq
            self.mass = mass

    def __init__(self, n_arm: int, mass: float, pos, vel, J, dJdq, vr, qr):
        self.cog = self._CoG(mass, pos, vel, J, dJdq)
        self.vr = vr
        self.qr = qr
        self.M = np.zeros((2 + n_arm, 2 + n_arm))
        self.h = np.zeros(2 + n_arm)


_XZ = np.array([0, 2], dtype=np.int64)
#: the float64 dtype (the fast path of the measurement's check compares it by identity)
_F64 = np.dtype(np.float64)


class SpatialWholeBodyController:
    """Balance, drive, turn and arm control of a two-wheeled mobile manipulator in 3D.

    Args:
        robot: the controller's model of the robot.
        config: settings; keyword arguments override its fields.

    Call :meth:`reset` with the initial measurement (a
    :class:`~twmm_wbc.spatial_state.SpatialState`), then :meth:`step` every ``dt``.
    """

    def __init__(self, robot: SpatialRobot, config: SpatialControllerConfig | None = None,
                 **overrides):  # fmt: skip
        base = config or SpatialControllerConfig()
        if overrides:
            base = replace_fields(base, overrides, "controller option")
        self.config = c = base
        self.robot = r = robot
        self.dt = c.dt
        n = r.n_arm
        self.n_arm = n
        self._task: SpatialCoGTask | None = None
        #: "cog-qp": the CoG task's (prioritized) solution through the QP with the limits
        self._qp = c.arm_task == "cog-qp"
        if c.arm_task in ("cog", "cog-qp"):
            rows = self._task_rows(c.cog.rows)
            if self._qp:
                self._task = SpatialQPCoGTask(r, rows, c.cog, c.dt, backend=c.qp_backend,
                                              fast=c.qp_fast, limit_horizon=c.limit_horizon,
                                              lower=c.joint_lower, upper=c.joint_upper)  # fmt: skip
            else:
                self._task = SpatialCoGTask(n, rows, c.cog, c.dt)
            self.command_fields = self._task.command_fields
        else:
            self.command_fields = frozenset({"q_arm"})
        self._arm_fields = (*(f"{p}{a}_cog" for a in "xyz" for p in ("", "d", "dd")), "q_arm")
        #: the arm fields this robot's task does not read (a command that sets one raises)
        self._unread = tuple(f for f in self._arm_fields if f not in self.command_fields)
        #: the task has the y row, which the lateral margin's lean drives
        self._y_row = self._task is not None and 1 in self._task.rows
        #: the end-effector task below the CoG task (None: none); idle until set_target
        self.ee_task: EETask | None = None
        if self._task is not None and c.ee is not None and r.ee_frame is not None:
            self.ee_task = EETask(n, self._task.m, c.ee)
        self.balancer = BacksteppingBalancer(c.balance, c.dt)
        self.pitch_model = ExactPitchModel() if c.coupling == "model" else VDIPPitchModel(r)
        self._need_dynamics = c.coupling == "model" or c.arm_torque == "id"
        self.wheel_dob = WheelDOB(r.R, r.W, 1.0, 1.0, c.cutoff_translational,
                                  c.cutoff_rotational, c.dt)  # fmt: skip
        self.joint_dob = JointDOB(np.ones(n), c.joint_cutoff, r.arm_effort, c.dt)
        self.velocity_loop = VelocityLoop(c.velocity, c.dt, r.gravity)
        self.yaw_loop = YawLoop(c.yaw, c.dt)
        self.lateral = LateralMargin(r, c.lateral, c.dt)
        self._wheel_limit = float(np.min(r.wheel_effort))
        lever = r.model.inertias[r.pitch_id].lever
        self._body_com = (float(lever[0]), float(lever[2]))
        self._eq_key: tuple[float, float, float] | None = None  # _equilibrium_pitch's inputs
        # the pitch reference's response to the equilibrium alone: a lean filter's state
        self._eq_pitch = 0.0
        #: the common tick is one call (spatial_tail): the "cog" task, the VDIP, backstepping
        self._fused = (type(self._task) is SpatialCoGTask and type(self.pitch_model) is
                       VDIPPitchModel and type(self.balancer) is BacksteppingBalancer)  # fmt: skip
        self._terms = SpatialTerms(r)
        # per-tick buffers: one packed array (entries F_*, A_*, see spatial_tail) and its views
        ch = r.chart
        shapes = [(14,), (r.nc,), (r.n,), (1 + n,), (3,), (3,), (n,), (r.n,), (8,), (3,), (2,),
                  (2,), (2, 1 + n), (2,), (2 + n,), (n,), (2 + n,), ch.T.shape, ch.S.shape,
                  ch.s_val.shape]  # fmt: skip
        adopted = self._adopted() if self._fused else []
        shapes += [getattr(obj, name).shape for obj, name in adopted]
        sizes = [int(np.prod(sh)) for sh in shapes]
        stops = np.cumsum(sizes)
        # the layout: (start, stop) per entry, then the integer entries' values
        rows = self._task.rows if self._task is not None else np.zeros(0, dtype=np.int64)
        ints = [np.ravel(a) for a in (rows, ch.s_idx, ch.lin, ch.rot, self._terms._cols,
                                      self._terms._iv_arm)]  # fmt: skip
        isizes = [a.shape[0] for a in ints]
        istops = 2 * _N_ENTRIES + np.cumsum(isizes)
        lay = np.zeros(int(istops[-1]), dtype=np.int64)
        lay[0 : 2 * len(shapes) : 2] = stops - sizes
        lay[1 : 2 * len(shapes) : 2] = stops
        for j, a in enumerate(ints):
            k = I_ROWS + j
            lay[2 * k], lay[2 * k + 1] = istops[j] - isizes[j], istops[j]
            lay[istops[j] - isizes[j] : istops[j]] = a
        self._lay = lay
        self._f = np.zeros(int(stops[-1]))
        v = [self._f[stops[k] - sizes[k] : stops[k]].reshape(shapes[k]) for k in range(len(sizes))]
        v[F_T][...], v[F_S][...], v[F_SVAL][...] = ch.T, ch.S, ch.s_val  # (constant copies)
        for k, (obj, name) in enumerate(adopted, start=len(shapes) - len(adopted)):
            v[k][...] = getattr(obj, name)  # the part's array, now a view of the buffer
            if isinstance(obj, DisturbanceObserver) and name == "state":
                obj.bind_state(v[k])
            else:
                setattr(obj, name, v[k])
        if self._fused:
            self._task.x_ddot_ref = self._task._work[REF]  # (a view of the adopted rows)
            self._terms._data = None  # (it binds the adopted arrays at its next update)
        self._const = v[F_CONST]
        self._sag = _SagittalTerms(n, r.arm_mass, v[F_SPOS], v[F_SVEL], v[F_SJ], v[F_SDJDQ],
                                   v[F_SVR], v[F_QR])  # fmt: skip
        self._q = v[F_Q]  # (q0, arm)
        self._ref = v[F_REF]
        self._pm = v[F_PM]
        self._tau_ff = v[F_TAU_FF]
        self._ddnu = v[F_DDNU]
        self.arm_nominal = v[F_NOMINAL]
        self._posture = np.zeros(n)
        self._hold_out = np.zeros(1 + n)
        self._default_cmd = SpatialCommand()
        self._ready = False
        self.fallen = False
        self.q0_eq = 0.0
        self._log: dict[str, float] | None = {}
        self._ddqw = 0.0
        self._dw = 0.0
        self._w_cmd = 0.0
        self._c, self._nu = v[F_C], v[F_NU]
        self._arm_shape = (n,)
        #: load_measurement's trailing arguments: R, then the chart, rates and planar buffers
        self._load_out = (r.R, self._c, self._nu, self._sag.qr, self._sag.vr, self._q)
        self._eq_follow, self._eq_out = v[F_EQ_FOLLOW], v[F_EQ_OUT]
        self._nu_task, self._nu_arm = self._nu[2:], self._nu[3:]  # views: (dq0, dq), dq
        self._sag_dq = self._sag.vr[1:]  # the VDIP's rates (dq0, dq), a view
        self._use_id = c.arm_torque == "id"
        if self._qp:  # torque bounds by the joint DOB's model, with the ID's feed-forward
            self._task.attach_joint_observer(self.joint_dob, r.arm_effort,
                                             self._tau_ff if self._use_id else None)  # fmt: skip

    def _adopted(self) -> list[tuple[object, str]]:
        """The parts' arrays :func:`spatial_tail` reads from the packed buffer (entries
        A_CPOS ... A_EFFORT, in order), as (owner, attribute)."""
        cog, t = self._terms.cog, self._task
        return [(cog, "pos"), (cog, "vel"), (cog, "J"), (cog, "dJdq"), (self._terms, "M"),
                (self._terms, "h"), (self.lateral, "params"), (self.lateral, "state"),
                (t, "_gains"), (t, "_cmd"), (t, "_pos"), (t, "_vel"), (t, "_J"), (t, "_dJdq"),
                (t, "w_inv"), (t, "knv"), (t, "posture"), (t, "_work"), (t, "_qn"), (t, "_out"),
                (t, "hold"), (t, "cog3"), (self.velocity_loop, "_g"),
                (self.velocity_loop, "state"), (self.yaw_loop, "params"),
                (self.yaw_loop, "state"), (self.pitch_model, "_params"),
                (self.pitch_model, "_J_qd"), (self.balancer, "_gains"),
                (self.balancer, "state"), (self.joint_dob, "effort"), (t.wdob, "state"),
                (self.wheel_dob.dob, "state"), (self.joint_dob, "state"), (self._terms, "_q"),
                (self._terms, "_v"), (self._terms, "_vrel"), (self._terms, "_y")]  # fmt: skip

    def _task_rows(self, choice: str) -> tuple[int, ...]:
        """The CoG task's rows: (0, 2) or (0, 1, 2), "auto" from the arm's y row."""
        if choice in TASK_ROWS:
            return TASK_ROWS[choice]
        r = self.robot
        c = np.zeros(r.nc)
        c[6:] = np.clip(0.0, r.lower, r.upper) + 0.1 * (r.upper - r.lower) * 0.37
        return (0, 1, 2) if lateral_row_moves(r.arm_cog(c, np.zeros(r.n)).J) else (0, 2)

    # ------------------------------------------------------------------ setup
    def _load(self, meas: SpatialState) -> tuple[np.ndarray, np.ndarray]:
        q, dq = self._arm_arrays(meas)
        if not load_measurement(meas.x, meas.y, meas.psi, meas.q0, meas.theta_r, meas.theta_l,
                                q, meas.v, meas.dpsi, meas.dq0, dq, *self._load_out):  # fmt: skip
            raise TwmmInputError("measurement: values must be finite")
        return self._c, self._nu

    def _arm_arrays(self, meas: SpatialState) -> tuple[np.ndarray, np.ndarray]:
        """The measurement's arm angles and rates as float arrays of the arm's size (checked:
        a SpatialState of this robot)."""
        if not isinstance(meas, SpatialState):
            raise TwmmInputError(f"measurement: expected a SpatialState, got {type(meas)}")
        q, dq = meas.q, meas.dq
        shape = self._arm_shape
        if not (type(q) is np.ndarray and type(dq) is np.ndarray and q.dtype is _F64
                and dq.dtype is _F64 and q.shape == shape and dq.shape == shape):  # fmt: skip
            if meas.n_arm != self.n_arm:
                raise TwmmInputError(
                    f"measurement.q: the robot has {self.n_arm} arm joints, got {meas.n_arm}"
                )
            q = as_vector("measurement.q", q, self.n_arm)
            dq = as_vector("measurement.dq", dq, self.n_arm)
        return q, dq

    def reset(self, meas: SpatialState) -> None:
        """Put every part at the measured state: observers, integrators, the CoG and posture
        the arm holds, the DOBs' nominal inertias at this posture."""
        r = self.robot
        c, nu = self._load(meas)
        if self._task is not None:  # a singular start posture is refused, not a LinAlgError
            check_posture(r, c[6:], key="measurement.q", rows=self._task.rows, limits=False)
        M, h = r.dynamics(c, nu)
        Ms, hs = self._sag.M, self._sag.h
        sagittal_dynamics(M, h, r.R, Ms, hs)
        j_eff, beta = wheel_nominal_inertia(Ms)
        #: the lever [m] that makes s + L q0 the balance's slow coordinate (see _pitch_reference)
        self.lever = r.R / beta
        rot = M[1, 1] * (2.0 * r.R / r.W) ** 2
        self.wheel_dob.dob.set_nominal([j_eff, rot])
        self.wheel_nominal = (j_eff, rot)
        self.arm_nominal[:] = np.diag(M)[3:]
        self.joint_dob.set_nominal(self.arm_nominal)
        dr, dl = meas.wheel_rates(r.R, r.W)
        self.wheel_dob.dob.reset([0.5 * (dr + dl), 0.5 * (dr - dl)])
        self.joint_dob.reset(nu[3:])
        self.balancer.reset()
        cog = r.arm_cog(c, nu)
        self._bumpless_start(cog, c, nu, M, h)
        self._posture[:] = c[6:]
        if self._task is not None:
            self._task.reset(cog, c[6:])
        self.q0_eq = self._equilibrium_pitch()
        self._eq_follow[:] = 0.0
        self._eq_follow[LEAN] = self.q0_eq
        self._s0 = self.lever * c[3]
        s_c, v_c = self._slow(c, nu)
        self.velocity_loop.reset(s_c, v_c, c[3], self.q0_eq)
        self.yaw_loop.reset(c[2], nu[1])
        can_lean = self._task is not None and 1 in self._task.rows
        self.lateral.reset(cog, can_lean, c[3], nu[0], nu[1])
        if can_lean:  # the CoG task holds the y the lean starts from
            self._task.hold[1] = self.lateral.y_hold
        k = self._const
        k[K_R], k[K_W], k[K_GRAV], k[K_DT] = r.R, r.W, r.gravity, self.dt
        k[K_LEVER], k[K_S0], k[K_WLIM] = self.lever, self._s0, self._wheel_limit
        k[K_USE_ID] = float(self._use_id)
        if self._task is not None:
            k[K_POST] = self._task.gains.k_posture
            k[K_USE_POST] = float(self._task._use_posture)
        if self._fused:
            k[K_BDT], k[K_DYN] = self.balancer.dt, float(self._need_dynamics)
            k[K_IV_PITCH] = self._terms._iv_pitch
        self.fallen = False
        self._ready = True
        self._log = {}

    def _bumpless_start(self, cog, c: np.ndarray, nu: np.ndarray, M: np.ndarray,
                        h: np.ndarray) -> None:  # fmt: skip
        """Start the balancer's integral xi (eq. 16) where eq. 36 asks no wheel acceleration at
        the measured state with the pitch at its reference and at rest: the pitch model's
        (gamma - eta) there is then the model's error (the VDIP puts the body's mass at the
        arm's mount, l0, which for the mounted arms is twice the body CoM's height) and not
        a kick. With z1 = dz1 = 0 and sigma = lambda xi, eq. 36 is zero for
        c2 lambda xi + K sat(lambda xi / phi) = -(gamma - eta)."""
        sag = self._sag
        select_rows(_XZ, cog.pos, cog.vel, cog.J, cog.dJdq, sag.cog.pos, sag.cog.vel,
                    sag.cog.J, sag.cog.dJdq)  # fmt: skip
        sag.cog.mass = self.robot.arm_mass
        pm = self._pm
        self.pitch_model.compute(sag, c[3], np.zeros(self.n_arm), pm)
        g = self.config.balance
        g0 = pm[0] - pm[2]
        xi = -g0 / (g.lam * (g.c2 + g.K / g.phi))
        if abs(g.lam * xi) > g.phi:
            xi = (-g0 - math.copysign(g.K, -g0)) / (g.c2 * g.lam)
        self.balancer.xi = xi

    def _equilibrium_pitch(self, x: float | None = None) -> float:
        """The pitch that balances with zero wheel torque at the arm's current command (its
        CoG x [m] ``x``, default the task's of this tick)."""
        r = self.robot
        if self._task is None:
            return r.static_equilibrium_pitch(self._posture)
        key = (float(self._task.cog3[0]) if x is None else x, r.body_mass, r.arm_mass)
        if key != self._eq_key:  # the x command or a payload moved: recompute
            self._eq_key = key
            self._eq_pitch = cog_equilibrium_pitch(key[1], self._body_com, key[2], key[0])
        return self._eq_pitch

    # ------------------------------------------------------------------ per tick
    def _check_command(self, cmd: Command) -> None:
        if cmd.v is not None and (cmd.q0 is not None or cmd.dq0 is not None
                                  or cmd.ddq0 is not None):  # fmt: skip
            set_ = [n for n in ("q0", "dq0", "ddq0") if getattr(cmd, n) is not None]
            raise TwmmInputError(
                f"command.{set_[0]}: velocity mode (command.v set) makes its own pitch "
                f"reference; leave {', '.join(set_)} unset or drop v for pitch mode"
            )
        for name in self._unread:
            if getattr(cmd, name, None) is not None:
                reads = ", ".join(sorted(self.command_fields))
                raise TwmmInputError(
                    f"command.{name}: the arm task {self.config.arm_task!r} of this robot does "
                    f"not read it (it reads: {reads})"
                )

    def _slow(self, c: Sequence[float], nu: Sequence[float]) -> tuple[float, float]:
        """The path length and speed the velocity loop feeds back [m, m/s]: those of the point
        a lever L = R / beta above the axle, s + L q0 and v + L dq0 (beta of eq. 32 from the
        exact model at reset). By eq. 32 their acceleration does not depend on the wheel
        acceleration: the base speed's fast, non-minimum-phase part (the wheels run back to
        lean the body forward) is not fed back. The planar loop feeds back v itself, which
        is fine for the paper's robot (L = 0.17 m) and unstable for the tall mounted arms
        (L = 0.6-0.8 m, a 3 Hz oscillation that grows within a second).

        When the equilibrium pitch moves (a planned CoG target moving in x), the speed fed
        back is v + L (dq0 - dq0_e), dq0_e the rate at which the pitch reference follows the
        equilibrium alone (:func:`~twmm_wbc.velocity.follow_equilibrium`): the planned
        re-leaning is not a motion of the base for the loop to damp (fed back, it doubled
        the Z1's end-effector error on the reach-while-driving circle).

        ``c``, ``nu``: the chart and rates (arrays, or the tick's lists of floats)."""
        return slow_coordinates(self.robot.R, self.lever, self._s0, c, nu,
                                float(self._eq_follow[DLEAN]))  # fmt: skip

    def _equilibrium_rates(self) -> tuple[float, float]:
        """The rate and acceleration of the equilibrium pitch [rad/s, rad/s^2] from the CoG
        task's x command (zero when it has no rate: a held or stepped target)."""
        task = self._task
        m = task.m
        dx, ddx = task._cmd[m], task._cmd[2 * m]
        if dx == 0.0 and ddx == 0.0:
            return 0.0, 0.0
        r = self.robot
        return cog_equilibrium_rates(r.body_mass, self._body_com, r.arm_mass,
                                     float(task.cog3[0]), float(dx), float(ddx))  # fmt: skip

    def _pitch_reference(self, cmd: Command, c, nu) -> None:
        """The pitch reference of this tick into ``_ref``: the command's (pitch mode) or the
        velocity loop's on :meth:`_slow` of the chart ``c`` and rates ``nu``."""
        ref = self._ref
        if cmd.v is None:
            q0 = 0.0 if cmd.q0 is None else as_scalar("command.q0", cmd.q0)
            dq0 = 0.0 if cmd.dq0 is None else as_scalar("command.dq0", cmd.dq0)
            ddq0 = 0.0 if cmd.ddq0 is None else as_scalar("command.ddq0", cmd.ddq0)
            ref[0], ref[1], ref[2] = q0, dq0, ddq0
            return
        loop = self.velocity_loop
        if self._task is not None:
            self.q0_eq = loop.q0_eq = self._equilibrium_pitch()
            loop.dq0_eq, loop.ddq0_eq = self._equilibrium_rates()
            follow_equilibrium(float(loop.gains.omega_f), self.dt, self._eq_follow, loop.q0_eq,
                               loop.dq0_eq, loop.ddq0_eq, self._eq_out)  # fmt: skip
        v_cmd = cmd.v
        if not (type(v_cmd) is float and math.isfinite(v_cmd)):
            v_cmd = as_scalar("command.v", v_cmd)
        s, v = self._slow(self._c, self._nu)
        loop.pitch_reference(s, v, v_cmd, ref)

    def step(self, meas: SpatialState, cmd: Command | None = None) -> Torques:
        """Torques for one tick from the measured state and the command (a
        :class:`SpatialCommand`, or a planar :class:`~twmm_wbc.command.Command`)."""
        if not self._ready:
            raise TwmmError(
                "SpatialWholeBodyController.step: call reset(measurement) first; it puts the "
                "observers, integrators and the arm task at the initial state"
            )
        r, cfg = self.robot, self.config
        if cmd is None:
            cmd = self._default_cmd
        else:
            self._check_command(cmd)
        ee = self.ee_task
        with_ee = ee is not None and ee.active
        fused = self._fused
        if fused:  # the measurement and Pinocchio's inputs in one call
            q, dq = self._arm_arrays(meas)
            if not load_inputs(meas.x, meas.y, meas.psi, meas.q0, meas.theta_r, meas.theta_l, q,
                               meas.v, meas.dpsi, meas.dq0, dq, self._f, self._lay):  # fmt: skip
                raise TwmmInputError("measurement: values must be finite")
            c, nu = self._c, self._nu
        else:
            c, nu = self._load(meas)
        q0 = c.item(3)
        if self.fallen or abs(q0) > cfg.fall_limit:
            self.fallen = True
            self._log = {"fallen": 1.0}
            return Torques(0.0, 0.0, 0.0, np.zeros(self.n_arm))
        if fused:
            return self._fused_step(cmd, c, nu, r, with_ee)
        cl, nl = c.tolist(), nu.tolist()  # the scalars as Python floats (faster arithmetic)
        dq0 = nl[2]
        sag = self._sag
        terms = self._terms
        terms.update(c, nu, self._need_dynamics, with_ee)
        cog, M, h = terms.cog, terms.M, terms.h
        if self._need_dynamics and type(self.pitch_model) is not VDIPPitchModel:
            sagittal_dynamics(M, h, r.R, sag.M, sag.h)  # the exact pitch model's terms
        # heading and lateral margin: the yaw rate the margin allows, the CoG lean it asks
        w_cmd = cmd.w
        if w_cmd is None:
            w_cmd = 0.0
        elif not (type(w_cmd) is float and math.isfinite(w_cmd)):
            w_cmd = as_scalar("command.w", w_cmd)
        self._w_cmd = w_cmd
        v_now = nl[0]
        w_max = self.lateral.update(cog, q0, v_now, self.yaw_loop.w_ref)
        # arm: accelerations over (q0, arm)
        if self._task is not None:
            task = self._task
            task.set_command(cmd)
            if self._y_row and getattr(cmd, "y_cog", None) is None:
                lat = self.lateral
                task.set_lateral(lat.y_cog_cmd, lat.dy_cog_cmd, lat.ddy_cog_cmd)
            # "cog-qp" with the end effector: the QP limits the prioritized solution
            limit = with_ee and self._qp
            qdd = (task.target if limit else task.step)(cog, self._q, self._nu_task)
            if with_ee:  # below the CoG task, in its null space
                qdd = ee.step(terms, c, nu, self._nu_task, r.R * self._ddqw, self._dw, task._J,
                              task.w_inv, qdd)  # fmt: skip
            if limit:
                qdd = task.limit(self._q, self._nu_task, qdd)
        else:
            q_cmd = self._posture if cmd.q_arm is None else np.asarray(cmd.q_arm, dtype=float)
            if q_cmd.shape != (self.n_arm,) or not np.isfinite(q_cmd).all():
                raise TwmmInputError(f"command.q_arm: expected {self.n_arm} finite values")
            hold_reference(cfg.arm_kp, cfg.arm_kv, q_cmd, sag.qr, sag.vr, self._hold_out)
            qdd = self._hold_out
        ddq_arm = qdd[1:]
        # balance layer on the sagittal projection (eq. 32-36)
        self._pitch_reference(cmd, cl, nl)
        # heading loop (for the wheel DOB's rotational channel)
        dw = self.yaw_loop.yaw_acceleration(cl[2], nl[1], w_cmd, w_max)
        tau_arm = np.empty(self.n_arm)
        pm, model, bal = self._pm, self.pitch_model, self.balancer
        if type(model) is VDIPPitchModel and type(bal) is BacksteppingBalancer:
            scog, wdob, jdob = sag.cog, self.wheel_dob, self.joint_dob
            scog.mass = m_d = r.arm_mass
            ddqw, tau_r, tau_l = vdip_tail(
                _XZ, cog.pos, cog.vel, cog.J, cog.dJdq, scog.pos, scog.vel, scog.J, scog.dJdq,
                model._params, m_d, q0, dq0, self._sag_dq, ddq_arm, model._J_qd, pm,
                bal._gains, bal.dt, bal.state, self._ref, r.R, r.W, dw, nl[0], nl[1],
                self._wheel_limit, wdob.dob.state, self._use_id, M, h, self.arm_nominal,
                self._ddnu, self._tau_ff, jdob.state, self._nu_arm, jdob.effort,
                tau_arm)  # fmt: skip
            self._ddqw, self._dw = ddqw, dw
            self._cog_pos = cog.pos
            self._log = None
            return Torques(tau_r + tau_l, tau_r, tau_l, tau_arm)
        select_rows(_XZ, cog.pos, cog.vel, cog.J, cog.dJdq, sag.cog.pos, sag.cog.vel,
                    sag.cog.J, sag.cog.dJdq)  # fmt: skip
        sag.cog.mass = r.arm_mass
        model.compute(sag, q0, ddq_arm, pm)
        ddqw = bal.wheel_acceleration(q0, dq0, self._ref, pm)
        # the wheel DOB's two channels (eq. 5-6)
        dr = (nl[0] + 0.5 * r.W * nl[1]) / r.R
        dl = (nl[0] - 0.5 * r.W * nl[1]) / r.R
        tau_r, tau_l = self.wheel_dob.clipped_torques(r.R * ddqw, dw, dr, dl, self._wheel_limit)
        # arm joint DOB (eq. 45), alone or on the residual of the 3D inverse dynamics
        tau_ff = self._tau_ff
        if cfg.arm_torque == "id":
            ddq0 = pm[0] - pm[1] * ddqw - pm[2]  # the predicted pitch (eq. 32)
            id_feedforward(M, h, r.R * ddqw, dw, ddq0, ddq_arm, self.arm_nominal, self._ddnu,
                           tau_ff)  # fmt: skip
        self.joint_dob.torques(self._nu_arm, ddq_arm, tau_ff, tau_arm)
        self._ddqw, self._dw = ddqw, dw
        self._cog_pos = cog.pos
        self._log = None
        return Torques(tau_r + tau_l, tau_r, tau_l, tau_arm)

    def _fused_step(self, cmd: Command, c: np.ndarray, nu: np.ndarray, r: SpatialRobot,
                    with_ee: bool) -> Torques:  # fmt: skip
        """The common tick (the "cog" task, the VDIP and the backstepping balancer): the model
        terms, the command's checks, then one :func:`spatial_tail` call; ``with_ee`` (an
        active end-effector task): :func:`tail_head`, the end effector's terms and task,
        then :func:`tail_rest` on its accelerations."""
        terms = self._terms
        Mf, hf, oM, Js = terms.pinocchio_terms(c, nu, self._need_dynamics, False)
        w_cmd = cmd.w
        if w_cmd is None:
            w_cmd = 0.0
        elif not (type(w_cmd) is float and math.isfinite(w_cmd)):
            w_cmd = as_scalar("command.w", w_cmd)
        task = self._task
        hold_cmd = task.unset(cmd)
        if not hold_cmd:
            task.set_command(cmd)
        lean_cmd = self._y_row and getattr(cmd, "y_cog", None) is None
        v_cmd = cmd.v
        velocity_mode = v_cmd is not None
        if velocity_mode:
            if not (type(v_cmd) is float and math.isfinite(v_cmd)):
                v_cmd = as_scalar("command.v", v_cmd)
            loop = self.velocity_loop
            if hold_cmd:  # the held CoG, at rest
                q0_eq = self._equilibrium_pitch(task.hold.item(0))
                dq0_eq = ddq0_eq = 0.0
            else:
                q0_eq = self._equilibrium_pitch()
                dq0_eq, ddq0_eq = self._equilibrium_rates()
            self.q0_eq = loop.q0_eq = q0_eq
            loop.dq0_eq, loop.ddq0_eq = dq0_eq, ddq0_eq
        else:
            self._pitch_reference(cmd, c, nu)
            v_cmd = q0_eq = dq0_eq = ddq0_eq = 0.0
        tau_arm = np.empty(self.n_arm)
        arm_mass = r.arm_mass
        if with_ee:  # the CoG task, then the end effector's in its null space
            w_max, V, det = tail_head(self._f, self._lay, Mf, hf, oM, *terms.com_terms, Js,
                                      r.body_mass, arm_mass, r.total_mass, hold_cmd,
                                      lean_cmd)  # fmt: skip
            task.V = V
            if not det > 1e-18:
                check_solvable(det)
            terms.ee_terms(c)
            qdd = self.ee_task.step(terms, c, nu, self._nu_task, r.R * self._ddqw, self._dw,
                                    task._J, task.w_inv, task._out)  # fmt: skip
            ddqw, tau_r, tau_l, dw = tail_rest(self._f, self._lay, qdd, arm_mass, velocity_mode,
                                               q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd, w_max,
                                               tau_arm)  # fmt: skip
        else:
            ddqw, tau_r, tau_l, dw, V, det = spatial_tail(
                self._f, self._lay, Mf, hf, oM, *terms.com_terms, Js, r.body_mass, arm_mass,
                r.total_mass, hold_cmd, lean_cmd, velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd,
                w_cmd, tau_arm)  # fmt: skip
            task.V = V
            if not det > 1e-18:
                check_solvable(det)
        self._w_cmd = w_cmd
        self._sag.cog.mass = terms.cog.mass = arm_mass
        self._ddqw, self._dw = ddqw, dw
        self._cog_pos = self._terms.cog.pos
        self._log = None
        return Torques(tau_r + tau_l, tau_r, tau_l, tau_arm)

    @property
    def status(self) -> str:
        """``"ok"`` or ``"fallen"``."""
        return "fallen" if self.fallen else "ok"

    def log(self) -> dict[str, float]:
        """Internals of the last tick: pitch command and model, balancer, heading loop, arm
        CoG and its command, the lateral margin."""
        if self._log is None:
            pm, y = self._pm, self.yaw_loop
            cog = self._cog_pos
            cmd = np.full(3, np.nan)  # NaN for a row the task does not hold
            if self._task is not None:
                cmd[self._task.rows] = self._task.cog3[self._task.rows]
            self._log = {
                "q0_cmd": float(self._ref[0]),
                "ddqw_ref": float(self._ddqw),
                "gamma": float(pm[0]),
                "beta": float(pm[1]),
                "eta": float(pm[2]),
                "w_cmd": float(self._w_cmd),
                "w_ref": float(y.w_ref),
                "psi_ref": float(y.psi_ref),
                "dw_ref": float(self._dw),
                "x_cog": float(cog[0]),
                "y_cog": float(cog[1]),
                "z_cog": float(cog[2]),
                "x_cog_cmd": float(cmd[0]),
                "y_cog_cmd": float(cmd[1]),
                "z_cog_cmd": float(cmd[2]),
                "fallen": 0.0,
                **self.balancer.log(),
                **self.lateral.log(),
                **(self._task.log() if self._task is not None else {}),
                **(self.ee_task.log() if self.ee_task is not None else {}),
            }
        return dict(self._log)
