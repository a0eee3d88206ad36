# Long file: the one module that knows the buffer layout (issue #20 item 3).
"""The 3D controller's compiled tick: the one module that knows its packed buffer.

:class:`~twmm_wbc.control.controller.Controller` composes its parts (the
model terms, the lateral margin, the CoG task, the velocity and heading loops, the pitch
model, the balancer, the wheel and joint DOBs) and runs each tick one of two ways:

- the **general path**, in Python: each part's own methods, so any part works (a user's
  subclass of a part, a plugin, another arm task or pitch model);
- the **compiled tick**, when the parts are exactly the classes of one configuration of
  :data:`COMPILED_CONFIGURATIONS` (the CoG task, ``"cog"``, its QP, ``"cog-qp"``, or the
  joint hold, ``"hold"``, with the same other parts): the same parts' kernels in one call
  after Pinocchio's (:func:`spatial_tail`, or :func:`hold_tail`; with an end-effector target
  :func:`ee_tail`; with the QP two, :func:`tail_head` and :func:`tail_rest`, around the QP's
  Python step and, with a target, :func:`ee_step`), on one packed float buffer.

The buffer (:class:`TickBuffer`) holds the tick's own arrays (:class:`TickArrays`) and, for
the compiled tick, the parts' arrays (each part declares the arrays it keeps,
:class:`~twmm_wbc.compiled.packed.KeptArrays`, and is handed its views once, when the buffer is
built; its Python methods then work on the same numbers). The layout is declared once,
:data:`LAYOUT` (then the integer arrays of :data:`INDEX_ENTRIES`): :class:`Slot`, generated
from it, names an entry in the kernels, :class:`Const` a constant, and the offsets are
computed from the declared shapes. The tick's arithmetic is the parts' kernels', so both ways
give the same torques to the last bit (``tests/test_compiled_tick.py``).
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import IntEnum

import numpy as np

from ..control.balance import BacksteppingBalancer, backstepping_law
from ..control.cog_qp import SpatialQPCoGTask
from ..control.cog_task import SpatialCoGTask, hold_rows, lateral_command, select_rows, task_tick3
from ..control.ee_task import EETask
from ..control.guard_samples import screen3d
from ..control.joint_hold import JointHold, hold_reference
from ..control.lateral import DDY_CMD, DY_CMD, Y_CMD, LateralMargin, lateral_update
from ..control.observers import (
    DisturbanceObserver,
    JointDOB,
    WheelDOB,
    joint_torques,
    wheel_torques,
)
from ..control.pitch_model import VDIPPitchModel
from ..control.velocity import (
    DLEAN,
    EQ_PLAN,
    LEAN_FF,
    LEAN_PLANNED,
    PLAN,
    VelocityLoop,
    follow_equilibrium,
    velocity_reference,
)
from ..control.yaw import W_REF, YawLoop, yaw_update
from ..robot.terms import Terms, chain_cog, pin_inputs, vehicle_ee, vehicle_terms
from ..robot.vdip import vdip_pitch_model
from .ee_kernels import ee_pose_tick, ee_tick
from .jit import kernel
from .kernels import XZ, id_feedforward, load_measurement, slow_coordinates
from .packed import KeptArrays, kept_arrays

#: The constants of the tick (:attr:`TickArrays.const`): R, W [m], gravity [m/s^2], dt [s],
#: the velocity loop's lever L [m] and path length at reset s0 [m], the wheel torque limit
#: [N m], arm_torque "id" (1/0), the CoG task's posture stiffness [1/s^2] and whether it uses
#: it (1/0), the balancer's dt [s], whether the model terms include the dynamics (1/0), the
#: pitch's Pinocchio velocity index.
Const = IntEnum(
    "Const",
    "R W GRAVITY DT LEVER S0 WHEEL_LIMIT USE_ID K_POSTURE USE_POSTURE BALANCE_DT DYNAMICS IV_PITCH",
    start=0,
)


class TickArrays(KeptArrays):
    """The controller's own arrays of one tick (the first entries of the buffer).

    Args:
        robot: the :class:`~twmm_wbc.robot.robot.Robot`.

    Attributes:
        const: the constants, by :class:`Const`. c, nu: the chart and its rates.
        q: (q0, arm) [rad]. ref: the pitch reference (q0, dq0, ddq0). pm: the pitch model
            (gamma, beta, eta) of eq. 32. tau_ff: the arm's inverse-dynamics feed-forward
            [N m]; ddnu: the predicted accelerations it is at. eq_follow, eq_out: the
            equilibrium follower's lean filter state and output.
        nominal: the joint DOB's nominal inertias. (The sagittal view's arrays, the arm
            CoG's x, z rows and the reduced state and rates, are the terms' ``sag_*``.)
        T, S, s_val: copies of the chart's T, S and S's nonzero values (constant).
        frame_acc: the vehicle frame's accelerations of the last compiled tick, R ddqw
            [m/s^2] and dw [rad/s^2] (written by :func:`tail_rest`, read by :func:`ee_step`;
            0 before the first).
    """

    KEPT_NAMES = ("const", "c", "nu", "q", "ref", "pm", "tau_ff", "ddnu", "eq_follow", "eq_out",
                  "nominal", "T", "S", "s_val", "frame_acc")  # fmt: skip
    KEPT = kept_arrays(**{name: name for name in KEPT_NAMES})

    def __init__(self, robot):
        n, ch = robot.n_arm, robot.chart
        self.const = np.zeros(len(Const))
        self.c, self.nu, self.q = np.zeros(robot.nc), np.zeros(robot.n), np.zeros(1 + n)
        self.ref, self.pm = np.zeros(3), np.zeros(3)
        self.tau_ff, self.ddnu = np.zeros(n), np.zeros(robot.n)
        self.eq_follow, self.eq_out = np.zeros(8), np.zeros(3)
        self.nominal = np.zeros(n)
        self.T, self.S, self.s_val = ch.T.copy(), ch.S.copy(), ch.s_val.copy()
        self.frame_acc = np.zeros(2)


#: The buffer, declared once: per owner in the buffer's order (the tick's own arrays, then
#: the parts by their path from the controller's :meth:`parts`, a dotted path for a part's
#: part), the exact class the compiled tick needs there and the arrays of it the buffer holds,
#: in order (names the part declares, :attr:`~twmm_wbc.compiled.packed.KeptArrays.KEPT`). The
# offsets : come from the parts' declared shapes. (The table is here, not gathered from the parts'
#: classes: the kernels below read its slots as constants, and numba's on-disk cache is
#: invalidated by an edit of this file only.)
LAYOUT: tuple[tuple[str, type, tuple[str, ...]], ...] = (
    ("tick", TickArrays, TickArrays.KEPT_NAMES),
    ("terms", Terms, ("cog_pos", "cog_vel", "cog_J", "cog_dJdq", "M", "h", "q", "v", "vrel", "y",
                      "ee_pos", "ee_rot", "ee_J", "ee_dJdq", "sag_pos", "sag_vel", "sag_J",
                      "sag_dJdq", "sag_qr", "sag_vr")),
    ("lateral", LateralMargin, ("params", "state")),
    ("task", SpatialCoGTask, ("gains", "cmd", "pos", "vel", "J", "dJdq", "w_inv", "knv",
                              "posture", "work", "qn", "out", "hold", "cog3", "limits",
                              "w_nom")),
    ("task.wdob", DisturbanceObserver, ("state",)),
    ("hold", JointHold, ("gains", "posture", "out")),
    ("velocity_loop", VelocityLoop, ("gains", "state")),
    ("yaw_loop", YawLoop, ("params", "state")),
    ("pitch_model", VDIPPitchModel, ("params", "J_qd")),
    ("balancer", BacksteppingBalancer, ("gains", "state")),
    ("wheel_dob", WheelDOB, ()),
    ("wheel_dob.dob", DisturbanceObserver, ("state",)),
    ("joint_dob", JointDOB, ("effort", "state")),
    ("ee_task", EETask, ("gains", "target", "rtarget", "wtarget", "err", "err_rot", "b2", "b6",
                         "work", "work6", "out", "flags")),
)  # fmt: skip
#: The arm tasks the compiled tick runs, each with the owners of :data:`LAYOUT` it brings and
#: their exact classes (a configuration has one of them: "task" is the controller's CoG task,
#: "hold" its joint hold; "cog-qp" is the CoG task whose QP, in Python, limits the kernel's
#: pseudo-inverse solution between :func:`tail_head` and :func:`tail_rest`).
ARM_CHOICES: dict[str, dict[str, type]] = {
    "cog": {"task": SpatialCoGTask, "task.wdob": DisturbanceObserver, "ee_task": EETask},
    "cog-qp": {"task": SpatialQPCoGTask, "task.wdob": DisturbanceObserver, "ee_task": EETask},
    "hold": {"hold": JointHold},
}
#: The owners of :data:`LAYOUT` a configuration may lack (the part is None: a robot without an
#: end-effector frame has no end-effector task; its entries are then not held).
OPTIONAL_PARTS = frozenset({"ee_task"})
_ARM_OWNERS = {path for owners in ARM_CHOICES.values() for path in owners}
#: The configurations the compiled tick runs (name -> path -> exact class: the owners of
#: :data:`LAYOUT` no arm task brings, then the arm task's): a controller whose parts are
#: exactly those of one runs it, any other the general path.
COMPILED_CONFIGURATIONS: dict[str, dict[str, type]] = {
    arm: {**{path: cls for path, cls, _ in LAYOUT if path not in _ARM_OWNERS}, **owners}
    for arm, owners in ARM_CHOICES.items()
}
#: Every part a compiled configuration runs (path -> exact class, from :data:`LAYOUT`).
COMPILED_PARTS: dict[str, type] = {path: cls for path, cls, _ in LAYOUT}
#: The integer arrays the layout array holds after its (start, stop) pairs, as (owner, public
#: attribute): the task's rows, the chart's s_idx, lin, rot, the terms' Jacobian columns and
#: arm velocity indices. "chart" is the robot's.
INDEX_ENTRIES = (("task", "rows"), ("chart", "s_idx"), ("chart", "lin"), ("chart", "rot"),
                 ("terms", "cols"), ("terms", "iv_arm"))  # fmt: skip


def _check_layout() -> None:
    """Each name of :data:`LAYOUT` is an array its class declares (at import)."""
    for _, cls, names in LAYOUT:
        missing = [n for n in names if n not in getattr(cls, "KEPT", {})]
        if missing:
            raise ImportError(f"compiled_tick.LAYOUT: {cls.__name__} does not keep {missing}")


_check_layout()


def slot_name(owner: str, name: str) -> str:
    """The :class:`Slot` name of the entry ``name`` of ``owner`` ("task.wdob", "state" ->
    "TASK_WDOB_STATE")."""
    return f"{owner}_{name}".replace(".", "_").upper()


#: The buffer's entries as the kernels name them: TICK_C, TASK_CMD, ..., then CHART_S_IDX, ...
Slot = IntEnum(
    "Slot",
    [slot_name(o, n) for o, _, names in LAYOUT for n in names]
    + [slot_name(o, n) for o, n in INDEX_ENTRIES],
    start=0,
)


def resolve(parts: Mapping[str, object], path: str) -> object:
    """The part at a path of the controller's parts.

    Args:
        parts: name -> part (the controller's ``parts()``); path: "task", "wheel_dob.dob".

    Returns:
        The part (a part's part by its public attributes).
    """
    head, *rest = path.split(".")
    obj = parts[head]
    for step in rest:
        obj = getattr(obj, step)
    return obj


def compiled_configuration(parts: Mapping[str, object]) -> str | None:
    """The configuration of :data:`COMPILED_CONFIGURATIONS` the compiled tick runs these
    parts as.

    Args:
        parts: name -> part (the controller's ``parts()``).

    Returns:
        Its name ("cog", "cog-qp", "hold") if every part of it is there with exactly its class (a
        subclass is not: it runs the general path), else None.
    """
    for name, table in COMPILED_CONFIGURATIONS.items():
        if all(path == "tick" or _is_exactly(parts, path, cls) for path, cls in table.items()):
            return name
    return None


def _is_exactly(parts: Mapping[str, object], path: str, cls: type) -> bool:
    """Whether the part at ``path`` is there with exactly the class ``cls``."""
    try:
        part = resolve(parts, path)
    except (KeyError, AttributeError):
        return False
    return type(part) is cls or (part is None and path in OPTIONAL_PARTS)


class TickBuffer:
    """The controller's packed buffer ``f`` and its layout array ``lay`` (module docstring).

    Args:
        robot: the :class:`~twmm_wbc.robot.robot.Robot`.
        parts: the controller's parts (its ``parts()``): when they are a compiled
            configuration (:func:`compiled_configuration`) each of its parts of
            :data:`LAYOUT` is handed its views; else (or None) the general path runs and the
            buffer holds the tick's own arrays only.

    Attributes:
        own: the tick's :class:`TickArrays` (views of ``f``).
        configuration: the compiled configuration's name ("cog", "cog-qp", "hold"), or None.
        compiled: whether the buffer holds the parts' arrays (the compiled tick runs).
        f: the float buffer. lay: (start, stop) of each :class:`Slot` in ``f`` (or, for an
            index entry, in ``lay`` itself; (0, 0) for an entry not held), then the index
            arrays.
    """

    def __init__(self, robot, parts: Mapping[str, object] | None):
        self.own = TickArrays(robot)
        self.configuration = None if parts is None else compiled_configuration(parts)
        self.compiled = self.configuration is not None
        owners: dict[str, KeptArrays] = {"tick": self.own}
        ints: list[np.ndarray] = []
        if self.compiled:
            table = COMPILED_CONFIGURATIONS[self.configuration]
            owners.update({path: resolve(parts, path) for path, _, names in LAYOUT[1:]
                           if names and path in table
                           and resolve(parts, path) is not None})  # fmt: skip
            scope = {**parts, "chart": robot.chart}
            ints = [np.ravel(np.asarray(getattr(resolve(scope, o), n), dtype=np.int64))
                    if o == "chart" or o in table else np.zeros(0, dtype=np.int64)
                    for o, n in INDEX_ENTRIES]  # fmt: skip
        entries = [(o, n, owners[o].kept()[n]) for o, _, names in LAYOUT if o in owners
                   for n in names]  # fmt: skip
        stops = np.cumsum([int(np.prod(spec.shape)) for _, _, spec in entries], dtype=np.int64)
        istops = 2 * len(Slot) + np.cumsum([a.shape[0] for a in ints], dtype=np.int64)
        self.lay = lay = np.zeros(int(istops[-1]) if ints else 2 * len(Slot), dtype=np.int64)
        self.f = np.zeros(int(stops[-1]))
        views: dict[str, dict[str, np.ndarray]] = {o: {} for o in owners}
        for (o, n, spec), stop in zip(entries, stops, strict=True):
            start = stop - int(np.prod(spec.shape))
            s = Slot[slot_name(o, n)]
            lay[2 * s], lay[2 * s + 1] = start, stop
            views[o][n] = self.f[start:stop].reshape(spec.shape)
        for (o, n), a, stop in zip(INDEX_ENTRIES, ints, istops, strict=False):
            s = Slot[slot_name(o, n)]
            lay[2 * s], lay[2 * s + 1] = stop - a.shape[0], stop
            lay[stop - a.shape[0] : stop] = a
        for o, part in owners.items():
            part.bind(views[o])

    def set_constants(self, **values: float) -> None:
        """Set constants by name.

        Args:
            values: name -> value, the :class:`Const` names in lower case (``r=0.1``,
                ``wheel_limit=2.0``).
        """
        k = self.own.const
        for name, value in values.items():
            k[Const[name.upper()]] = value


@kernel
def _entry(F, lay, k):
    """Entry ``k`` (a :class:`Slot`) of the buffer ``F`` with the layout ``lay`` (a view)."""
    return F[lay[2 * k] : lay[2 * k + 1]]


@kernel(inline=True)
def load_inputs(x, y, psi, q0, theta_r, theta_l, q_arm, v, dpsi, dq0, dq_arm, F, lay):
    """:func:`~twmm_wbc.compiled.kernels.load_measurement`, then (if the values are finite)
    Pinocchio's inputs of the chart and rates (:func:`~twmm_wbc.robot.terms.pin_inputs`),
    in one call on the buffer ``F`` with its layout ``lay``; False if any value is not
    finite."""
    K = _entry(F, lay, Slot.TICK_CONST)
    c = _entry(F, lay, Slot.TICK_C)
    nu = _entry(F, lay, Slot.TICK_NU)
    ok = load_measurement(x, y, psi, q0, theta_r, theta_l, q_arm, v, dpsi, dq0, dq_arm, K[Const.R],
                          c, nu, _entry(F, lay, Slot.TERMS_SAG_QR),
                          _entry(F, lay, Slot.TERMS_SAG_VR),
                          _entry(F, lay, Slot.TICK_Q))  # fmt: skip
    if ok:
        vrel = _entry(F, lay, Slot.TERMS_VREL)
        nv = vrel.shape[0]
        lin = _entry(lay, lay, Slot.CHART_LIN)
        rot = _entry(lay, lay, Slot.CHART_ROT)
        pin_inputs(_entry(F, lay, Slot.TICK_T).reshape((nv, c.shape[0])),
                   _entry(F, lay, Slot.TICK_S).reshape((nv, nu.shape[0])),
                   lin.reshape((2, lin.shape[0] // 2)), rot.reshape((2, rot.shape[0] // 2)),
                   _entry(F, lay, Slot.TERMS_Y), c, nu, int(K[Const.IV_PITCH]),
                   _entry(lay, lay, Slot.TERMS_IV_ARM), K[Const.DYNAMICS] != 0.0,
                   _entry(F, lay, Slot.TERMS_Q), _entry(F, lay, Slot.TERMS_V), vrel)  # fmt: skip
    return ok


@kernel
def screen_and_load(guard_buf, x, y, psi, q0, theta_r, theta_l, q_arm, v, dpsi, dq0, dq_arm, F,
                    lay):  # fmt: skip
    """The measurement guard's screening of a 3D sample
    (:func:`~twmm_wbc.control.guard_samples.screen3d` on its buffer ``guard_buf``, through
    :meth:`~twmm_wbc.control.measurement_guard.MeasurementGuard.check_by`), then, when it accepts
    every value, :func:`load_inputs` of it, in one call. Returns the rejected bits (0: the
    sample is accepted, hence finite, and loaded; else nothing is loaded)."""
    bad = screen3d(guard_buf, x, y, psi, q0, theta_r, theta_l, q_arm, v, dpsi, dq0, dq_arm)
    if bad == 0:
        load_inputs(x, y, psi, q0, theta_r, theta_l, q_arm, v, dpsi, dq0, dq_arm, F, lay)
    return bad


@kernel(inline=True)
def margin(F, lay, body_mass, arm_mass, total_mass):
    """The lateral margin (:func:`~twmm_wbc.control.lateral.lateral_update`) at the tick's
    terms in the buffer, with the masses of the body, the arm, the robot [kg]. Returns the yaw
    rate the margin allows, w_max [rad/s]."""
    c = _entry(F, lay, Slot.TICK_C)
    nu = _entry(F, lay, Slot.TICK_NU)
    cpos = _entry(F, lay, Slot.TERMS_COG_POS)
    return lateral_update(_entry(F, lay, Slot.LATERAL_PARAMS), _entry(F, lay, Slot.LATERAL_STATE),
                          body_mass, arm_mass, total_mass, c[3], cpos[1], cpos[2], nu[0],
                          _entry(F, lay, Slot.YAW_LOOP_STATE)[W_REF])  # fmt: skip


@kernel(inline=True)
def terms_and_margin(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass, total_mass,
                     chain):  # fmt: skip
    """The model terms (:func:`~twmm_wbc.robot.terms.vehicle_terms` of Pinocchio's Mf, hf,
    oM, com, vcom, acom, Js; with ``chain`` the planar chain's, of the world-frame com and
    Js) and the lateral margin (:func:`margin`): the first step of either arm task's tick.
    Returns the yaw rate the margin allows, w_max [rad/s]."""
    c = _entry(F, lay, Slot.TICK_C)
    nu = _entry(F, lay, Slot.TICK_NU)
    K = _entry(F, lay, Slot.TICK_CONST)
    s_val = _entry(F, lay, Slot.TICK_S_VAL)
    s_idx = _entry(lay, lay, Slot.CHART_S_IDX).reshape((2, s_val.shape[0]))
    n1 = _entry(F, lay, Slot.TICK_Q).shape[0]
    nn = nu.shape[0]
    vehicle_terms(c, K[Const.R], Mf, hf, s_idx, s_val, K[Const.DYNAMICS] != 0.0, chain, nu, oM,
                  com, vcom, acom, Js, _entry(lay, lay, Slot.TERMS_COLS),
                  _entry(F, lay, Slot.TERMS_M).reshape((nn, nn)), _entry(F, lay, Slot.TERMS_H),
                  _entry(F, lay, Slot.TERMS_COG_POS), _entry(F, lay, Slot.TERMS_COG_VEL),
                  _entry(F, lay, Slot.TERMS_COG_DJDQ),
                  _entry(F, lay, Slot.TERMS_COG_J).reshape((3, n1)))  # fmt: skip
    return margin(F, lay, body_mass, arm_mass, total_mass)


@kernel(inline=True)
def chain_terms(F, lay, com, Js):
    """:func:`terms_and_margin`'s model terms of a planar chain without the dynamics (what
    :func:`~twmm_wbc.robot.terms.vehicle_terms` does then): the arm CoG terms by
    :func:`~twmm_wbc.robot.terms.chain_cog` of Pinocchio's world-frame subtree CoM ``com``
    and its Jacobian ``Js``, into the buffer."""
    c = _entry(F, lay, Slot.TICK_C)
    n1 = _entry(F, lay, Slot.TICK_Q).shape[0]
    chain_cog(c, _entry(F, lay, Slot.TICK_CONST)[Const.R], com, Js,
              _entry(lay, lay, Slot.TERMS_COLS), _entry(F, lay, Slot.TICK_NU),
              _entry(F, lay, Slot.TERMS_COG_POS), _entry(F, lay, Slot.TERMS_COG_VEL),
              _entry(F, lay, Slot.TERMS_COG_DJDQ),
              _entry(F, lay, Slot.TERMS_COG_J).reshape((3, n1)))  # fmt: skip


@kernel(inline=True)
def task_step(F, lay, hold_cmd, lean_cmd):
    """The CoG task's command (with ``hold_cmd`` the held CoG, with ``lean_cmd`` the lateral
    margin's y) and tick (:func:`~twmm_wbc.control.cog_task.task_tick3`, into the task's solution)
    at the tick's terms in the buffer. Returns (V, det)."""
    nu = _entry(F, lay, Slot.TICK_NU)
    q = _entry(F, lay, Slot.TICK_Q)
    K = _entry(F, lay, Slot.TICK_CONST)
    rows = _entry(lay, lay, Slot.TASK_ROWS)
    n1 = q.shape[0]
    m = rows.shape[0]
    lat_s = _entry(F, lay, Slot.LATERAL_STATE)
    tcmd = _entry(F, lay, Slot.TASK_CMD)
    cog3 = _entry(F, lay, Slot.TASK_COG3)
    if hold_cmd:
        hold_rows(rows, _entry(F, lay, Slot.TASK_HOLD), tcmd, cog3)
    if lean_cmd:
        lateral_command(tcmd, cog3, m, lat_s[Y_CMD], lat_s[DY_CMD], lat_s[DDY_CMD])
    return task_tick3(
        rows, _entry(F, lay, Slot.TERMS_COG_POS), _entry(F, lay, Slot.TERMS_COG_VEL),
        _entry(F, lay, Slot.TERMS_COG_J).reshape((3, n1)), _entry(F, lay, Slot.TERMS_COG_DJDQ),
        _entry(F, lay, Slot.TASK_GAINS), K[Const.K_POSTURE],
        K[Const.USE_POSTURE] != 0.0, tcmd, _entry(F, lay, Slot.TASK_POS),
        _entry(F, lay, Slot.TASK_VEL), _entry(F, lay, Slot.TASK_J).reshape((m, n1)),
        _entry(F, lay, Slot.TASK_DJDQ), q, nu[2:], _entry(F, lay, Slot.TASK_W_INV),
        _entry(F, lay, Slot.TASK_KNV), _entry(F, lay, Slot.TASK_POSTURE),
        _entry(F, lay, Slot.TASK_WDOB_STATE).reshape((8, m)),
        _entry(F, lay, Slot.TASK_WORK).reshape((3, m)), _entry(F, lay, Slot.TASK_QN),
        _entry(F, lay, Slot.TASK_OUT), _entry(F, lay, Slot.TASK_LIMITS).reshape((2, n1)),
        _entry(F, lay, Slot.TASK_W_NOM))  # fmt: skip


@kernel
def tail_head(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass, total_mass,
              chain, hold_cmd, lean_cmd):  # fmt: skip
    """The first part of :func:`spatial_tail`: :func:`terms_and_margin` (``chain``: the
    planar chain's terms), the CoG task's command and tick (:func:`task_step`, into the
    task's solution). Returns (w_max [rad/s], V, det)."""
    w_max = terms_and_margin(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass,
                             total_mass, chain)  # fmt: skip
    V, det = task_step(F, lay, hold_cmd, lean_cmd)
    return w_max, V, det


@kernel(inline=True)
def tail_rest(F, lay, qdd, arm_mass, velocity_mode, follow, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd,
              w_max, tau_arm):  # fmt: skip
    """The second part of :func:`spatial_tail`, from the arm's accelerations over (q0, arm)
    ``qdd`` [rad/s^2] and the lateral margin's w limit w_max [rad/s]: the pitch reference
    (in velocity mode with ``follow`` the equilibrium follower first: the CoG task's),
    the heading loop, the balance layer on the sagittal projection (the x, z rows of the arm
    CoG, the VDIP of eq. 33-35 into the pitch model, the balancer of eq. 36), the wheel DOB
    (eq. 5-6; dv = R ddqw and the yaw acceleration), with arm_torque "id" the inverse
    dynamics' feed-forward (:func:`~twmm_wbc.compiled.kernels.id_feedforward`) and the joint
    DOB (eq. 45, into ``tau_arm``); R ddqw and dw_ref into the tick's ``frame_acc``. Returns
    (ddqw [rad/s^2], tau_r, tau_l [N m], dw_ref [rad/s^2])."""
    c = _entry(F, lay, Slot.TICK_C)
    nu = _entry(F, lay, Slot.TICK_NU)
    K = _entry(F, lay, Slot.TICK_CONST)
    ref = _entry(F, lay, Slot.TICK_REF)
    eq_follow = _entry(F, lay, Slot.TICK_EQ_FOLLOW)
    n1 = qdd.shape[0]
    nn = nu.shape[0]
    R = K[Const.R]
    W = K[Const.W]
    if velocity_mode:
        vg = _entry(F, lay, Slot.VELOCITY_LOOP_GAINS)
        dt = K[Const.DT]
        vst = _entry(F, lay, Slot.VELOCITY_LOOP_STATE)
        if follow:
            follow_equilibrium(vg[3], dt, eq_follow, q0_eq, dq0_eq, ddq0_eq, vst[PLAN],
                               _entry(F, lay, Slot.TICK_EQ_OUT))  # fmt: skip
        lean = vst[LEAN_FF]
        if vg[LEAN_PLANNED] != 0.0:  # the equilibrium's planned motion (VelocityLoop)
            vst[EQ_PLAN] += dq0_eq * dt
            lean += vst[EQ_PLAN]
        s, v = slow_coordinates(R, K[Const.LEVER], K[Const.S0], c, nu, lean,
                                eq_follow[DLEAN])  # fmt: skip
        velocity_reference(vg, dt, K[Const.GRAVITY], q0_eq, dq0_eq, ddq0_eq,
                           vst, s, v, v_cmd, ref)  # fmt: skip
    dw = yaw_update(_entry(F, lay, Slot.YAW_LOOP_PARAMS), _entry(F, lay, Slot.YAW_LOOP_STATE),
                    c[2], nu[1], w_cmd, w_max)  # fmt: skip
    spos = _entry(F, lay, Slot.TERMS_SAG_POS)
    sJ = _entry(F, lay, Slot.TERMS_SAG_J).reshape((2, n1))
    select_rows(XZ, _entry(F, lay, Slot.TERMS_COG_POS), _entry(F, lay, Slot.TERMS_COG_VEL),
                _entry(F, lay, Slot.TERMS_COG_J).reshape((3, n1)),
                _entry(F, lay, Slot.TERMS_COG_DJDQ), spos, _entry(F, lay, Slot.TERMS_SAG_VEL), sJ,
                _entry(F, lay, Slot.TERMS_SAG_DJDQ))  # fmt: skip
    pm = _entry(F, lay, Slot.TICK_PM)
    ddq_arm = qdd[1:]
    vdip_pitch_model(_entry(F, lay, Slot.PITCH_MODEL_PARAMS), arm_mass, c[3], spos, sJ,
                     _entry(F, lay, Slot.TERMS_SAG_VR)[1:], ddq_arm,
                     _entry(F, lay, Slot.PITCH_MODEL_J_QD), pm)  # fmt: skip
    ddqw = backstepping_law(_entry(F, lay, Slot.BALANCER_GAINS), K[Const.BALANCE_DT],
                            _entry(F, lay, Slot.BALANCER_STATE), c[3], nu[2], ref,
                            pm)  # fmt: skip
    dr = (nu[0] + 0.5 * W * nu[1]) / R
    dl = (nu[0] - 0.5 * W * nu[1]) / R
    tau_r, tau_l = wheel_torques(R, W, R * ddqw, dw, dr, dl, K[Const.WHEEL_LIMIT],
                                 _entry(F, lay, Slot.WHEEL_DOB_DOB_STATE).reshape((8, 2)),
                                 True)  # fmt: skip
    tau_ff = _entry(F, lay, Slot.TICK_TAU_FF)
    if K[Const.USE_ID] != 0.0:
        ddq0 = pm[0] - pm[1] * ddqw - pm[2]  # the predicted pitch (eq. 32)
        id_feedforward(_entry(F, lay, Slot.TERMS_M).reshape((nn, nn)),
                       _entry(F, lay, Slot.TERMS_H), R * ddqw, dw, ddq0, ddq_arm,
                       _entry(F, lay, Slot.TICK_NOMINAL), _entry(F, lay, Slot.TICK_DDNU),
                       tau_ff)  # fmt: skip
    joint_torques(_entry(F, lay, Slot.JOINT_DOB_STATE).reshape((8, n1 - 1)), nu[3:], ddq_arm,
                  tau_ff, _entry(F, lay, Slot.JOINT_DOB_EFFORT), tau_arm)  # fmt: skip
    acc = _entry(F, lay, Slot.TICK_FRAME_ACC)  # the next tick's end effector reads them
    acc[0] = R * ddqw
    acc[1] = dw
    return ddqw, tau_r, tau_l, dw


@kernel
def _ee_pose_step(F, lay, g, world, c, nu, R, dv, dw, target, pos, rot, J, dJdq, err, J1, w_inv,
                  qdd1, out):  # fmt: skip
    """:func:`ee_step`'s pose task: :func:`~twmm_wbc.compiled.ee_kernels.ee_pose_tick` with the
    orientation's entries of the buffer."""
    return ee_pose_tick(g, world, c, nu, R, dv, dw, target,
                        _entry(F, lay, Slot.EE_TASK_RTARGET).reshape((3, 3)),
                        _entry(F, lay, Slot.EE_TASK_WTARGET), pos, rot, J, dJdq, nu[2:], err,
                        _entry(F, lay, Slot.EE_TASK_ERR_ROT), _entry(F, lay, Slot.EE_TASK_B6),
                        J1, w_inv, qdd1, _entry(F, lay, Slot.EE_TASK_WORK6), out)  # fmt: skip


@kernel
def ee_step(F, lay, oR, op, Jw, acc):
    """The end-effector task's tick on the buffer after the CoG task's (its solution in the
    task's ``out``): the end effector's terms in the vehicle frame
    (:func:`~twmm_wbc.robot.terms.vehicle_ee` of Pinocchio's placement, rotation ``oR`` and
    origin ``op``, its LOCAL_WORLD_ALIGNED Jacobian ``Jw`` and classical acceleration
    ``acc``), then the task's kernel (:func:`~twmm_wbc.compiled.ee_kernels.ee_tick`, with an
    orientation :func:`~twmm_wbc.compiled.ee_kernels.ee_pose_tick`) at the frame's
    accelerations of the last tick (the tick's ``frame_acc``), the target's frame and
    orientation as the task's ``flags`` say; the same calls as
    :meth:`~twmm_wbc.control.ee_task.EETask.step`'s, into the task's ``out``. Returns the
    solve's flag."""
    fa = _entry(F, lay, Slot.TICK_FRAME_ACC)
    dv = fa[0]
    dw = fa[1]
    flags = _entry(F, lay, Slot.EE_TASK_FLAGS)
    world = flags[0] != 0.0
    c = _entry(F, lay, Slot.TICK_C)
    nu = _entry(F, lay, Slot.TICK_NU)
    R = _entry(F, lay, Slot.TICK_CONST)[Const.R]
    n1 = _entry(F, lay, Slot.TICK_Q).shape[0]
    m = _entry(lay, lay, Slot.TASK_ROWS).shape[0]
    pos = _entry(F, lay, Slot.TERMS_EE_POS)
    rot = _entry(F, lay, Slot.TERMS_EE_ROT).reshape((3, 3))
    J = _entry(F, lay, Slot.TERMS_EE_J).reshape((6, n1))
    dJdq = _entry(F, lay, Slot.TERMS_EE_DJDQ)
    vehicle_ee(c, R, oR, op, Jw, acc, _entry(lay, lay, Slot.TERMS_COLS), pos, rot, J, dJdq)
    g = _entry(F, lay, Slot.EE_TASK_GAINS)
    J1 = _entry(F, lay, Slot.TASK_J).reshape((m, n1))
    w_inv = _entry(F, lay, Slot.TASK_W_INV)
    qdd1 = _entry(F, lay, Slot.TASK_OUT)
    target = _entry(F, lay, Slot.EE_TASK_TARGET)
    err = _entry(F, lay, Slot.EE_TASK_ERR)
    out = _entry(F, lay, Slot.EE_TASK_OUT)
    # oriented: the pose task (its own kernel: the position's tick, inlining it, measured 0.4 us
    # slower)
    if flags[1] != 0.0:
        return _ee_pose_step(F, lay, g, world, c, nu, R, dv, dw, target, pos, rot, J, dJdq, err,
                             J1, w_inv, qdd1, out)  # fmt: skip
    return ee_tick(g[0], g[1], world, c, nu, R, dv, dw, target, pos, J, dJdq, nu[2:], err,
                   _entry(F, lay, Slot.EE_TASK_B2), J1, w_inv, qdd1, g[5],
                   _entry(F, lay, Slot.EE_TASK_WORK), out)  # fmt: skip


@kernel
def ee_tail(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass, total_mass, hold_cmd,
            lean_cmd, oR, op, Jw, acc, velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd,
            tau_arm):  # fmt: skip
    """:func:`spatial_tail` with an end-effector target, in one call: :func:`tail_head` (the
    terms, the margin, the CoG task), :func:`ee_step` (``oR``, ``op``, ``Jw``, ``acc`` as
    its) and :func:`tail_rest` on the end effector's accelerations, the calls of the composed
    tick in its order. Returns (ddqw [rad/s^2], tau_r, tau_l [N m], dw_ref [rad/s^2], V, det,
    the end effector's solve's flag); with det not above 1e-18 it stops after the CoG task
    (the flag then False, unread)."""
    w_max, V, det = tail_head(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass,
                              total_mass, False, hold_cmd, lean_cmd)  # fmt: skip
    if not det > 1e-18:
        return 0.0, 0.0, 0.0, 0.0, V, det, False
    ok = ee_step(F, lay, oR, op, Jw, acc)
    ddqw, tau_r, tau_l, dw_ref = tail_rest(F, lay, _entry(F, lay, Slot.EE_TASK_OUT), arm_mass,
                                           velocity_mode, True, q0_eq, dq0_eq, ddq0_eq, v_cmd,
                                           w_cmd, w_max, tau_arm)  # fmt: skip
    return ddqw, tau_r, tau_l, dw_ref, V, det, ok


@kernel(inline=True)
def task_and_rest(F, lay, w_max, arm_mass, hold_cmd, lean_cmd, velocity_mode, q0_eq, dq0_eq,
                  ddq0_eq, v_cmd, w_cmd, tau_arm):  # fmt: skip
    """The CoG task's tick after the terms and the margin's w limit w_max [rad/s]
    (:func:`task_step`), then :func:`tail_rest` on its solution: the common end of
    :func:`spatial_tail` and :func:`chain_tail`, arguments and returns as theirs."""
    V, det = task_step(F, lay, hold_cmd, lean_cmd)
    if not det > 1e-18:
        return 0.0, 0.0, 0.0, 0.0, V, det
    ddqw, tau_r, tau_l, dw = tail_rest(F, lay, _entry(F, lay, Slot.TASK_OUT), arm_mass,
                                       velocity_mode, True, q0_eq, dq0_eq, ddq0_eq, v_cmd,
                                       w_cmd, w_max, tau_arm)  # fmt: skip
    return ddqw, tau_r, tau_l, dw, V, det


@kernel
def spatial_tail(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass, total_mass,
                 chain, hold_cmd, lean_cmd, velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd,
                 tau_arm):  # fmt: skip
    """The tick after Pinocchio's, in one call (:func:`tail_head`, then :func:`tail_rest` on
    the CoG task's solution): the model terms (:func:`~twmm_wbc.robot.terms.vehicle_terms`
    of Pinocchio's Mf, hf, oM, com, vcom, acom, Js; with ``chain`` the planar chain's), the
    lateral margin
    (:func:`~twmm_wbc.control.lateral.lateral_update`), the CoG task's command (with ``hold_cmd``
    the held CoG, :func:`~twmm_wbc.control.cog_task.hold_rows`; with ``lean_cmd`` the margin's y,
    :func:`~twmm_wbc.control.cog_task.lateral_command`) and tick
    (:func:`~twmm_wbc.control.cog_task.task_tick3`), with ``velocity_mode`` the equilibrium
    follower and the velocity loop (:func:`~twmm_wbc.control.velocity.velocity_reference`; else the
    pitch reference in the buffer is the command's) at the commanded speed v_cmd [m/s] about
    the equilibrium pitch q0_eq [rad] with its rates [rad/s, rad/s^2], the heading loop at the
    commanded yaw rate w_cmd [rad/s] (:func:`~twmm_wbc.control.yaw.yaw_update`) and the balance and
    actuation of :func:`tail_rest`. Returns (ddqw [rad/s^2], tau_r, tau_l [N m], dw_ref
    [rad/s^2], V, det); with det not above 1e-18 (a singular task, which the caller raises)
    it stops after the task.

    ``F``, ``lay``: the buffer and its layout; the masses of the body, the arm, the robot
    [kg]; tau_arm: out, the arm torques [N m]."""
    w_max = terms_and_margin(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass,
                             total_mass, chain)  # fmt: skip
    return task_and_rest(F, lay, w_max, arm_mass, hold_cmd, lean_cmd, velocity_mode, q0_eq,
                         dq0_eq, ddq0_eq, v_cmd, w_cmd, tau_arm)  # fmt: skip


@kernel
def chain_tail(F, lay, com, Js, body_mass, arm_mass, total_mass, hold_cmd, lean_cmd,
               velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd, tau_arm):  # fmt: skip
    """:func:`spatial_tail` of a planar chain whose tick reads no dynamics (no M, h:
    :func:`chain_terms` of Pinocchio's world-frame subtree CoM ``com`` and its Jacobian
    ``Js``, the only Pinocchio arrays it is handed), the same arithmetic in the same order.
    Arguments and returns as :func:`spatial_tail`'s."""
    chain_terms(F, lay, com, Js)
    w_max = margin(F, lay, body_mass, arm_mass, total_mass)
    return task_and_rest(F, lay, w_max, arm_mass, hold_cmd, lean_cmd, velocity_mode, q0_eq,
                         dq0_eq, ddq0_eq, v_cmd, w_cmd, tau_arm)  # fmt: skip


@kernel
def hold_tail(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass, total_mass, chain,
              q_cmd, velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd, tau_arm):  # fmt: skip
    """The tick after Pinocchio's with the joint hold, in one call: :func:`terms_and_margin`,
    the hold's accelerations towards the posture ``q_cmd`` [rad]
    (:func:`~twmm_wbc.control.joint_hold.hold_reference` on the sagittal state) and
    :func:`tail_rest` on them (the velocity loop about the equilibrium q0_eq [rad] with its
    rates, which the hold does not move: no equilibrium follower). Arguments as
    :func:`spatial_tail`'s. Returns (ddqw [rad/s^2], tau_r, tau_l [N m], dw_ref
    [rad/s^2])."""
    w_max = terms_and_margin(F, lay, Mf, hf, oM, com, vcom, acom, Js, body_mass, arm_mass,
                             total_mass, chain)  # fmt: skip
    g = _entry(F, lay, Slot.HOLD_GAINS)
    qdd = _entry(F, lay, Slot.HOLD_OUT)
    hold_reference(g[0], g[1], q_cmd, _entry(F, lay, Slot.TERMS_SAG_QR),
                   _entry(F, lay, Slot.TERMS_SAG_VR), qdd)  # fmt: skip
    return tail_rest(F, lay, qdd, arm_mass, velocity_mode, False, q0_eq, dq0_eq, ddq0_eq, v_cmd,
                     w_cmd, w_max, tau_arm)  # fmt: skip


__all__ = [
    "ARM_CHOICES",
    "COMPILED_CONFIGURATIONS",
    "COMPILED_PARTS",
    "INDEX_ENTRIES",
    "LAYOUT",
    "OPTIONAL_PARTS",
    "Const",
    "Slot",
    "TickArrays",
    "TickBuffer",
    "chain_tail",
    "chain_terms",
    "compiled_configuration",
    "ee_step",
    "ee_tail",
    "hold_tail",
    "load_inputs",
    "margin",
    "resolve",
    "screen_and_load",
    "slot_name",
    "spatial_tail",
    "tail_head",
    "tail_rest",
    "task_and_rest",
    "task_step",
    "terms_and_margin",
]
