"""The controller's one terms object of a tick (:class:`Terms`) and its sagittal view.

:class:`Terms` holds what the controller reads from the model in one tick, into preallocated
buffers: the quantities of :meth:`~twmm_wbc.robot.robot.Robot.arm_cog` and
:meth:`~twmm_wbc.robot.robot.Robot.dynamics` (the same Pinocchio algorithms, each run
once) without their per-call allocations: the chart and rates go into Pinocchio's q and v by
the chart's kernels, the vehicle-frame rotations and the reduction by compiled kernels.
:class:`SagittalTerms` (``Terms.sagittal``) is the same tick seen by the parts that work on
the sagittal view (the balancers, the pitch models, a task on the sagittal view): its arrays
are the Terms' own kept arrays, so a compiled tick fills them in the Terms' buffer.
"""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pinocchio as pin

from ..compiled.jit import kernel
from ..compiled.packed import KeptArrays, kept_arrays
from .chart import pin_configuration
from .cog import chain_rates
from .reduction import _apply, _reduce_dynamics
from .robot import Robot, SpatialCoG


@kernel
def relative_rates(nu, iv_pitch, iv_arm, out):
    """Pinocchio's velocity with only (dq0, dq_arm): the motion relative to the vehicle."""
    for i in range(out.shape[0]):
        out[i] = 0.0
    out[iv_pitch] = nu[2]
    for k in range(iv_arm.shape[0]):
        out[iv_arm[k]] = nu[3 + k]


@kernel(inline=True)
def pin_inputs(T, S, lin, rot, y, c, nu, iv_pitch, iv_arm, dynamics, q, v, vrel):
    """Pinocchio's q of the chart ``c``, its velocity v = S nu (with ``dynamics``) and the
    velocity ``vrel`` relative to the vehicle (:func:`relative_rates`), in one call."""
    pin_configuration(T, c, lin, rot, y, q)
    if dynamics:
        _apply(S, nu, v)
    relative_rates(nu, iv_pitch, iv_arm, vrel)


@kernel
def vehicle_cog(c, R, oM, com, vcom, acom, pos, vel, drift):
    """The arm CoG's position, velocity and drift in the vehicle frame from the subtree's (in
    its joint's frame, at the placement oM in the world: a 4 x 4 homogeneous matrix, rotation
    oR and translation op)."""
    cp = math.cos(c[2])
    sp = math.sin(c[2])
    oR = oM[:3, :3]
    # the world CoM less the axle midpoint, then Rv^T = [[cp, sp, 0], [-sp, cp, 0], [0, 0, 1]]
    w0 = oR[0, 0] * com[0] + oR[0, 1] * com[1] + oR[0, 2] * com[2] + oM[0, 3] - c[0]
    w1 = oR[1, 0] * com[0] + oR[1, 1] * com[1] + oR[1, 2] * com[2] + oM[1, 3] - c[1]
    w2 = oR[2, 0] * com[0] + oR[2, 1] * com[1] + oR[2, 2] * com[2] + oM[2, 3] - R
    pos[0] = cp * w0 + sp * w1
    pos[1] = -sp * w0 + cp * w1
    pos[2] = w2
    # the rates in the joint's frame: world axes by oR, then the vehicle's by Rv^T
    for src, out in ((vcom, vel), (acom, drift)):
        u0 = oR[0, 0] * src[0] + oR[0, 1] * src[1] + oR[0, 2] * src[2]
        u1 = oR[1, 0] * src[0] + oR[1, 1] * src[1] + oR[1, 2] * src[2]
        u2 = oR[2, 0] * src[0] + oR[2, 1] * src[1] + oR[2, 2] * src[2]
        out[0] = cp * u0 + sp * u1
        out[1] = -sp * u0 + cp * u1
        out[2] = u2


@kernel
def vehicle_point(c, R, p, pos):
    """A world point ``p`` [m] in the vehicle frame (origin on the floor under the axle,
    x along the heading ``c[2]``) into ``pos``; returns (cos, sin) of the heading."""
    cp = math.cos(c[2])
    sp = math.sin(c[2])
    w0 = p[0] - c[0]
    w1 = p[1] - c[1]
    pos[0] = cp * w0 + sp * w1
    pos[1] = -sp * w0 + cp * w1
    pos[2] = p[2] - R
    return cp, sp


@kernel
def vehicle_jacobian(c, Js, cols, J):
    """The subtree CoM Jacobian's columns ``cols`` (world axes) in the vehicle frame's."""
    cp = math.cos(c[2])
    sp = math.sin(c[2])
    for k in range(cols.shape[0]):
        j = cols[k]
        J[0, k] = cp * Js[0, j] + sp * Js[1, j]
        J[1, k] = -sp * Js[0, j] + cp * Js[1, j]
        J[2, k] = Js[2, j]


@kernel(inline=True)
def chain_cog(c, R, com, Js, cols, nu, pos, vel, drift, J):
    """The arm CoG in the vehicle frame of a planar chain (the pitch and every arm joint
    revolute about the vehicle's y, in series: :func:`planar_chain`) from the subtree CoM in
    the world frame ``com`` and its Jacobian ``Js`` alone (no centerOfMass): the Jacobian
    (:func:`vehicle_jacobian`), the rate J (dq0, dq) and the drift of the x, z rows by the
    planar model's formula (:func:`~twmm_wbc.robot.cog.chain_rates`)."""
    vehicle_point(c, R, com, pos)
    vehicle_jacobian(c, Js, cols, J)
    vy = 0.0
    for s in range(cols.shape[0]):
        vy += J[1, s] * nu[2 + s]
    vel[0], vel[2], drift[0], drift[2] = chain_rates(J, 0, 2, nu[2:])
    vel[1] = vy
    drift[1] = 0.0


@kernel(inline=True)
def vehicle_terms(c, R, Mf, hf, s_idx, s_val, dynamics, chain, nu, oM, com, vcom, acom, Js, cols,
                  M, h, pos, vel, drift, J):  # fmt: skip
    """One call for the tick's terms after Pinocchio's: the reduced dynamics (with
    ``dynamics``) and the arm CoG in the vehicle frame (:func:`vehicle_cog`,
    :func:`vehicle_jacobian`; with ``chain``, :func:`chain_cog` of the world-frame ``com``
    at the rates ``nu``)."""
    if dynamics:
        _reduce_dynamics(Mf, hf, s_idx, s_val, M, h)
    if chain:
        chain_cog(c, R, com, Js, cols, nu, pos, vel, drift, J)
        return
    vehicle_cog(c, R, oM, com, vcom, acom, pos, vel, drift)
    vehicle_jacobian(c, Js, cols, J)


def planar_chain(robot: Robot) -> bool:
    """Whether the pitch and the arm joints are revolute about y in series (joint 1 on the
    pitch, each next on the last), with nothing else below the arm: the arm CoG's drift then
    follows from its Jacobian (:func:`chain_cog`)."""
    m = robot.model
    chain = [robot.pitch_id, *robot.arm_ids]
    if any(m.joints[j].shortname() != "JointModelRY" for j in chain):
        return False
    if any(m.parents[b] != a for a, b in itertools.pairwise(chain)):
        return False
    below = {j for j in range(1, m.njoints) if m.parents[j] in chain[1:]}
    return below <= set(chain[2:])


@kernel
def vehicle_ee(c, R, oR, op, Jw, acc, cols, pos, rot, J, drift):
    """The end-effector frame in the vehicle frame: its origin ``pos``, rotation ``rot``, the
    6 x (1 + n) Jacobian over (q0, arm) from Pinocchio's LOCAL_WORLD_ALIGNED one ``Jw`` and
    the drift from its classical acceleration ``acc`` (linear, angular; world axes)."""
    cp, sp = vehicle_point(c, R, op, pos)
    for j in range(3):
        rot[0, j] = cp * oR[0, j] + sp * oR[1, j]
        rot[1, j] = -sp * oR[0, j] + cp * oR[1, j]
        rot[2, j] = oR[2, j]
    for b in range(2):
        for k in range(cols.shape[0]):
            col = cols[k]
            J[3 * b, k] = cp * Jw[3 * b, col] + sp * Jw[3 * b + 1, col]
            J[3 * b + 1, k] = -sp * Jw[3 * b, col] + cp * Jw[3 * b + 1, col]
            J[3 * b + 2, k] = Jw[3 * b + 2, col]
    for b in range(2):
        drift[3 * b] = cp * acc[3 * b] + sp * acc[3 * b + 1]
        drift[3 * b + 1] = -sp * acc[3 * b] + cp * acc[3 * b + 1]
        drift[3 * b + 2] = acc[3 * b + 2]


#: the arm CoG's Pinocchio call (bound once: looked up every tick otherwise)
_subtree_jacobian = pin.jacobianSubtreeCenterOfMass

#: the end effector's Pinocchio calls and frame (bound once: looked up every tick otherwise)
_frame_placement = pin.updateFramePlacement
_frame_jacobian = pin.getFrameJacobian
_frame_acceleration = pin.getFrameClassicalAcceleration
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def joint_columns_filled(model, frame: int, j1: int) -> bool:
    """Whether jacobianSubtreeCenterOfMass at the arm's first joint ``j1`` leaves the joint
    Jacobians (``data.J``) of every joint that moves the frame ``frame``: those of its
    subtree and of its support (Pinocchio's two backward passes), so the frame's Jacobian is
    read from them (getFrameJacobian) instead of computed again."""
    joint = model.frames[frame].parentJoint
    return joint in model.subtrees[j1] or joint in model.supports[j1]


class SagittalCoG:
    """The arm CoG's sagittal (x, z) rows in the vehicle frame, as the planar
    :class:`~twmm_wbc.robot.cog.ArmCoG` names them.

    Attributes:
        pos: (x, z) [m]. vel: its rate [m/s]. J: its 2 x (1 + n) Jacobian over (q0, arm)
            [m/rad]. dJdq: the drift dJ/dt (dq0, dq) [m/s^2]. mass: the arm's mass [kg].
    """

    def __init__(self, pos: np.ndarray, vel: np.ndarray, J: np.ndarray, dJdq: np.ndarray,
                 mass: float):  # fmt: skip
        self.pos, self.vel, self.J, self.dJdq = pos, vel, J, dJdq
        self.mass = mass


class SagittalTerms:
    """A tick's terms on the sagittal view (``Terms.sagittal``): what the balancers, the pitch
    models and a task on the sagittal view read, with the planar model's
    :class:`~twmm_wbc.sim.plant.sagittal_model.RobotTerms`' names.

    Its ``cog`` arrays, ``qr`` and ``vr`` are kept arrays of the :class:`Terms` that owns it
    (its ``sag_*`` entries: in a compiled controller, views of its buffer); the controller
    fills them each tick (the CoG's x, z rows of the Terms' 3D CoG, the reduced state of the
    measurement) and M, h when a part reads them.

    Attributes:
        cog: the arm CoG's x, z rows (:class:`SagittalCoG`).
        qr: the reduced state (theta_w, q0, arm) [rad]. vr: its rates [rad/s].
        M, h: the reduced dynamics over (theta_w, q0, arm)
            (:func:`~twmm_wbc.robot.sagittal.sagittal_dynamics` of the Terms' M, h).
    """

    def __init__(self, n_arm: int, mass: float):
        n1, n2 = 1 + n_arm, 2 + n_arm
        self.cog = SagittalCoG(np.zeros(2), np.zeros(2), np.zeros((2, n1)), np.zeros(2), mass)
        self.qr = np.zeros(n2)
        self.vr = np.zeros(n2)
        self.M = np.zeros((n2, n2))
        self.h = np.zeros(n2)


class Terms(KeptArrays):
    """The tick's model terms of a :class:`Robot`, refilled in place by :meth:`update`: the
    controller's one terms object (``Controller.parts()["terms"]``).

    Attributes:
        cog: the arm CoG (:class:`~twmm_wbc.robot.robot.SpatialCoG`, its arrays reused).
        sagittal: the tick on the sagittal view (:class:`SagittalTerms`; its arrays are
            this object's kept ``sag_*`` ones).
        M, h: the reduced dynamics over nu (filled when :meth:`update` is asked for them).
        ee_pos, ee_rot, ee_J, ee_dJdq: the end-effector frame in the vehicle frame (as
            :class:`~twmm_wbc.robot.robot.EEKinematics`; filled with ``ee=True``).
        iv_pitch, iv_arm: Pinocchio's velocity indices of the pitch and the arm joints.
        cols: the columns of Pinocchio's Jacobians over (q0, arm).
        planar_chain: the arm CoG's terms without centerOfMass (:func:`planar_chain`; with
            no end-effector terms asked): chosen once, when built.
    """

    #: the arrays a compiled tick keeps in its buffer
    # (:class:`~twmm_wbc.compiled.packed.KeptArrays`): : the arm CoG terms, M and h, Pinocchio's
    # q, v, relative rates and the chart's work, the end effector's terms, and the sagittal
    # view's arrays (the CoG's x, z rows, the reduced state and rates)
    KEPT = kept_arrays(cog_pos="cog.pos", cog_vel="cog.vel", cog_J="cog.J", cog_dJdq="cog.dJdq",
                       M="M", h="h", q="_q", v="_v", vrel="_vrel", y="_y", ee_pos="ee_pos",
                       ee_rot="ee_rot", ee_J="ee_J", ee_dJdq="ee_dJdq",
                       sag_pos="sagittal.cog.pos", sag_vel="sagittal.cog.vel",
                       sag_J="sagittal.cog.J", sag_dJdq="sagittal.cog.dJdq",
                       sag_qr="sagittal.qr", sag_vr="sagittal.vr")  # fmt: skip

    def __init__(self, robot: Robot):
        self.robot = r = robot
        m = r.model
        self._q = np.zeros(m.nq)
        self._v = np.zeros(m.nv)
        self._vrel = np.zeros(m.nv)
        self._y = np.zeros(m.nv)  # the chart's work array (T c)
        self._a0 = np.zeros(m.nv)
        self.iv_pitch = int(r.chart.iv_pitch)
        self.iv_arm = np.asarray(r.chart.iv_arm, dtype=np.int64)
        self.cols = np.asarray(r._cols, dtype=np.int64)
        self._j1 = r.arm_ids[0]
        self.planar_chain = planar_chain(r)
        n1 = 1 + r.n_arm
        self.cog = SpatialCoG(np.zeros(3), np.zeros(3), np.zeros((3, n1)), np.zeros(3),
                              r.arm_mass)  # fmt: skip
        self.M = np.zeros((r.n, r.n))
        self.h = np.zeros(r.n)
        self.ee_pos = np.zeros(3)
        self.ee_rot = np.eye(3)
        self.ee_J = np.zeros((6, n1))
        self.ee_dJdq = np.zeros(6)
        self.sagittal = SagittalTerms(r.n_arm, r.arm_mass)
        self._M0, self._h0 = np.zeros((m.nv, m.nv)), np.zeros(m.nv)  # CRBA, RNEA when unread
        self._data = None  # the Pinocchio data whose entries _vecs holds
        self._vecs: tuple = ()

    def _bound(self) -> None:
        self._data = None  # the per-tick calls' arguments are bound again at the next tick

    def _bind(self, d) -> None:
        """The per-tick calls' fixed arguments for the Pinocchio data ``d``."""
        r, j1, cog = self.robot, self._j1, self.cog
        ch = r.chart
        self._data = d
        self._model = r.model
        self._oMj = d.oMi[self._j1]  # the arm's placement (a live view of d's entry)
        self._vecs = (d.com[j1], d.vcom[j1], d.acom[j1])  # live views of d's entries
        self._pin_args = (ch.T, ch.S, ch.lin, ch.rot, self._y)
        self._pin_iv = (self.iv_pitch, self.iv_arm)
        self._chart_red = (ch.s_idx, ch.s_val)
        self._out = (self.cols, self.M, self.h, cog.pos, cog.vel, cog.dJdq, cog.J)
        f = r.ee_frame
        self._ee_args = (r.model, d, f, _LWA)
        #: the end effector's rotation and origin (live views of d's entry, which
        #: updateFramePlacement or computeFrameJacobian refills)
        self._oMf = (d.oMf[f].rotation, d.oMf[f].translation) if f is not None else None
        self._ee_filled = f is not None and joint_columns_filled(r.model, f, j1)

    def pinocchio_terms(self, c: np.ndarray, nu: np.ndarray, dynamics: bool,
                        inputs: bool = True, ee: bool = False) -> tuple:  # fmt: skip
        """Pinocchio's part of :meth:`update` at the chart ``c`` and rates ``nu``: its inputs
        (unless ``inputs`` is False: the caller ran :func:`pin_inputs` into ``_q``, ``_v``,
        ``_vrel``), CRBA and RNEA (with ``dynamics``), the arm's subtree CoM and its
        Jacobian (with the CoM's rates by centerOfMass unless :attr:`planar_chain` and no
        end-effector terms, ``ee``, follow: then the CoM stays in the world frame). Returns
        :func:`vehicle_terms`' inputs from them: (Mf, hf, the arm's placement (4 x 4), Js);
        the subtree CoM terms are :attr:`com_terms` (com, vcom, acom)."""
        r = self.robot
        d = r.data
        if d is not self._data:  # bind the arguments once (d's entries are live views)
            self._bind(d)
        m, q, v = self._model, self._q, self._v
        if inputs:
            pin_inputs(*self._pin_args, c, nu, *self._pin_iv, dynamics, q, v, self._vrel)
        if dynamics:
            Mf = pin.crba(m, d, q)
            hf = pin.nonLinearEffects(m, d, q, v)
        else:
            Mf, hf = self._M0, self._h0
        # the Jacobian first: it leaves the subtree CoMs in the world frame, which
        # centerOfMass then puts back in each joint's frame, with their rates
        Js = _subtree_jacobian(m, d, q, self._j1)
        if self.planar_chain and not ee:
            return Mf, hf, self._M0, Js  # (the placement is not read)
        pin.centerOfMass(m, d, q, self._vrel, self._a0, True)
        return Mf, hf, self._oMj.homogeneous, Js

    def chain_jacobian(self) -> np.ndarray:
        """The subtree CoM Jacobian alone: :meth:`pinocchio_terms` of a :attr:`planar_chain`
        tick without M, h or the end effector (its inputs in ``_q``; the CoM: com_terms[0])."""
        d = self.robot.data
        if d is not self._data:
            self._bind(d)
        return _subtree_jacobian(self._model, d, self._q, self._j1)

    @property
    def com_terms(self) -> tuple:
        """The arm subtree's CoM, velocity and acceleration in its joint's frame: live views
        of the Pinocchio data's entries (after a :meth:`pinocchio_terms`)."""
        return self._vecs

    def update(self, c: np.ndarray, nu: np.ndarray, dynamics: bool, ee: bool = False) -> None:
        """Refill the terms at the chart ``c`` and rates ``nu`` (trusted: finite, sized);
        CRBA and RNEA only with ``dynamics``, the end effector's only with ``ee``."""
        Mf, hf, oM, Js = self.pinocchio_terms(c, nu, dynamics, ee=ee)
        r = self.robot
        vehicle_terms(c, r.R, Mf, hf, *self._chart_red, dynamics, self.planar_chain and not ee,
                      nu, oM, *self._vecs, Js, *self._out)  # fmt: skip
        self.cog.mass = r.arm_mass
        if ee:
            self.ee_terms(c)

    def ee_pinocchio(self) -> tuple:
        """Pinocchio's end-effector quantities, after :meth:`pinocchio_terms` at the tick's
        chart: the frame's rotation (3 x 3) and origin in the world, its LOCAL_WORLD_ALIGNED
        Jacobian and classical acceleration (linear, angular): :func:`vehicle_ee`'s inputs."""
        m, d, f, lwa = self._ee_args
        if self._ee_filled:  # the joints' Jacobians are jacobianSubtreeCenterOfMass's
            _frame_placement(m, d, f)
            Jw = _frame_jacobian(m, d, f, lwa)
        else:  # (computed: it also puts the frame's placement in d.oMf)
            Jw = pin.computeFrameJacobian(m, d, self._q, f, lwa)
        # the joints' velocities and accelerations at the relative rates are centerOfMass's
        # (the Jacobians after it move only the placements, at the same q)
        acc = _frame_acceleration(m, d, f, lwa)
        return *self._oMf, Jw, acc.vector

    def ee_terms(self, c: np.ndarray) -> None:
        """The end effector's terms at the chart ``c``, after :meth:`pinocchio_terms` at it
        (part of :meth:`update` with ``ee``)."""
        oR, op, Jw, acc = self.ee_pinocchio()
        vehicle_ee(c, self.robot.R, oR, op, Jw, acc, self.cols, self.ee_pos,
                   self.ee_rot, self.ee_J, self.ee_dJdq)  # fmt: skip


def __getattr__(name: str) -> object:
    """``SpatialTerms``, :class:`Terms`' name before 0.3.0, for one release: warns and is
    :class:`twmm_wbc.deprecated.SpatialTerms` (which warns when it is built)."""
    if name == "SpatialTerms":
        warnings.warn(
            "twmm_wbc.robot.terms.SpatialTerms is deprecated (removed after 0.3): use "
            "twmm_wbc.robot.terms.Terms, the controller's one terms object",
            DeprecationWarning,
            stacklevel=2,
        )
        from ..deprecated import SpatialTerms

        return SpatialTerms
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["SagittalCoG", "SagittalTerms", "Terms"]
