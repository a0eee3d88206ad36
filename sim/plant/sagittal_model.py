# Long file: one class, PlanarRobot, whose methods are the model's queries (each a few lines).
"""The sagittal plant's model: the (x, pitch)-root Pinocchio model of a robot whose arm moves in
its sagittal plane (:class:`PlanarRobot`), and :func:`sagittal_model`, a
:class:`~twmm_wbc.robot.robot.Robot`'s.

A :class:`PlanarRobot` is ``sagittal_model(robot)`` (``sagittal_model(load_robot())``), or
:meth:`PlanarRobot.from_urdf` / :meth:`PlanarRobot.from_params`: it reads and checks a URDF
(:mod:`twmm_wbc.robot.description`), assembles its Pinocchio model on the floating-pitch root and
sets up the reduced coordinates ``qr = [theta_w, q0, q1..qn]`` (eq. 1,
:mod:`twmm_wbc.sim.plant.sagittal_assembly`). It then gives the reduced dynamics, the arm CoG
(:mod:`twmm_wbc.robot.cog`), the VDIP, a payload, the static equilibrium and a parameter table:
the sagittal plant's model (:class:`~twmm_wbc.sim.plant.sagittal.Plant`) and the NumPy oracles'
that the sagittal view (:class:`~twmm_wbc.robot.sagittal.SagittalView`) is tested against.
"""

from __future__ import annotations

import math
import warnings
import weakref
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from twmm_wbc.errors import RobotDescriptionError
from twmm_wbc.robot.cog import ArmCoG, _cog_kinematics
from twmm_wbc.robot.description import (
    BODY_LINK,
    EE_FRAME,
    WHEEL_JOINTS,
    default_urdf_path,
    is_urdf_text,
    parse_urdf,
    read_urdf,
)
from twmm_wbc.robot.equilibrium import cog_equilibrium_pitch, cog_equilibrium_rates  # noqa: F401
from twmm_wbc.robot.reduction import _reduce_dynamics
from twmm_wbc.robot.robot import independent_copy
from twmm_wbc.robot.sagittal import check_sagittal
from twmm_wbc.robot.state import State
from twmm_wbc.robot.vdip import VDIPState, virtual_link
from twmm_wbc.validation import as_vector

from .sagittal_assembly import (
    AXLE_FRAME,
    BASE_JOINT,
    PITCH_JOINT,
    Chart,
    UpperToSymmetric,
    _pin_configuration,
    _pin_configurations,
    _pin_state,
    assemble,
)

if TYPE_CHECKING:
    from twmm_wbc.robot.robot import Robot

__all__ = [
    "AXLE_FRAME",
    "BASE_JOINT",
    "BODY_LINK",
    "EE_FRAME",
    "PITCH_JOINT",
    "WHEEL_JOINTS",
    "ArmCoG",
    "PlanarRobot",
    "RobotTerms",
    "UpperToSymmetric",
    "default_urdf_path",
    "sagittal_model",
]


class RobotTerms:
    """Everything the controller reads from the model in one tick (reduced coordinates).

    Attributes:
        M: reduced inertia matrix S^T M S [kg m^2], n x n.
        h: reduced Coriolis + centrifugal + gravity vector S^T h [N m].
        cog: the arm CoG, its Jacobian and drift.
        qr, vr: the reduced state these terms belong to.
    """

    def __init__(self, robot: PlanarRobot, M, h, cog: ArmCoG, qr, vr):
        self._robot = robot
        self.M, self.h, self.cog, self.qr, self.vr = M, h, cog, qr, vr

    @property
    def vdip(self) -> VDIPState:
        """The virtual double inverted pendulum of this configuration (eq. 7-11)."""
        return self._robot._vdip(self.qr, self.vr, self.cog)

    def copy(self) -> RobotTerms:
        """An independent copy."""
        qr, vr = np.array(self.qr, dtype=float), np.array(self.vr, dtype=float)
        return RobotTerms(self._robot, self.M.copy(), self.h.copy(), self.cog.copy(), qr, vr)


class PlanarRobot:
    """A two-wheeled mobile manipulator whose arm moves in its sagittal plane, on Pinocchio's
    planar (x translation + pitch) root: the model of the sagittal plant and the planar paths.

    Attributes:
        model, data: the Pinocchio model (root: x translation + pitch) and its data.
        base_id, pitch_id: the x translation's and the pitch's joint ids (``root_id``:
            deprecated, the pitch's).
        R: wheel radius [m]. tread: wheel separation W [m].
        n_arm: number of arm joints; ``arm_joint_names`` their URDF names.
        n: reduced dimension, 2 + n_arm.
        S: nv x n map from reduced rates to Pinocchio's velocity.
        chart: the reduced coordinates' maps to Pinocchio's q, v and dynamics (S among them).
        wheel_mass, body_mass, arm_mass, total_mass: [kg].
        l0: distance from the axle to arm joint 1 [m] (the VDIP's body length).
        wheel_effort: wheel motor torque limit, both wheels together (the limit of tau_w; a
            :class:`~twmm_wbc.robot.robot.Robot`'s is per wheel) [N m]; arm_effort: per arm joint.
        lower, upper: arm position limits [rad]; velocity_limit: arm rate limits [rad/s].
        urdf_path: where the model came from (None when built from text alone).
        urdf_text: the URDF it was built from.
        link_coms: each URDF link's CoM in its own frame [m].
    """

    #: the kind of robot (:mod:`twmm_wbc.control.registry`: which parts build for it)
    robot_kind = "planar"

    def __init__(
        self,
        urdf_path: Path | None,
        urdf_text: str,
        R: float,
        tread: float,
        link_coms: dict[str, np.ndarray] | None = None,
    ):
        self.urdf_path = urdf_path
        self.urdf_text = urdf_text
        self.link_coms = link_coms or {}
        self.R = R
        self.tread = tread
        source = "the URDF text" if urdf_path is None else str(urdf_path)
        self.model, joints = assemble(urdf_text, source)
        self.data = self.model.createData()
        m = self.model
        self.base_id, self.pitch_id = joints.base, joints.pitch
        self.wheel_ids, self.arm_ids = joints.wheels, joints.arm
        self.n_arm = len(self.arm_ids)
        self.arm_joint_names = [m.names[j] for j in self.arm_ids]
        self.n = 2 + self.n_arm
        self.idx_x = m.joints[self.base_id].idx_v
        self.idx_pitch = m.joints[self.pitch_id].idx_v
        self.idx_wheels = np.array([m.joints[j].idx_v for j in self.wheel_ids])
        self.idx_arm = np.array([m.joints[j].idx_v for j in self.arm_ids])
        self.chart = Chart(m, R, self.idx_x, self.idx_pitch, self.idx_wheels, self.idx_arm)
        self.S = self.chart.S
        self._cols = np.concatenate(([self.idx_pitch], self.idx_arm)).astype(np.int64)
        self._iq_x = m.joints[self.base_id].idx_q
        # Masses, geometry and limits.
        self._mass_properties()
        self.l0 = float(np.linalg.norm(m.jointPlacements[self.arm_ids[0]].translation))
        self.body_com_height = float(m.inertias[self.pitch_id].lever[2])
        eff = m.effortLimit
        self.wheel_effort = float(sum(eff[i] for i in self.idx_wheels))
        self.arm_effort = np.array([eff[i] for i in self.idx_arm])
        qidx = np.array([m.joints[j].idx_q for j in self.arm_ids])
        self.lower = np.array(m.lowerPositionLimit[qidx])
        self.upper = np.array(m.upperPositionLimit[qidx])
        self.velocity_limit = np.array(m.velocityLimit[self.idx_arm])
        self.ee_frame = m.getFrameId(EE_FRAME) if m.existFrame(EE_FRAME) else None
        self.gravity = float(-m.gravity.linear[2])
        #: the point payload set in place by :meth:`set_payload` (mass [kg], offset [m] in the
        #: ``ee`` frame); zero for the robot as described
        self.payload_mass = 0.0
        self.payload_offset = np.zeros(3)
        self._payload_base: tuple | None = None  # (joint, inertia, arm mass, total mass)
        self._allocate()

    @classmethod
    def from_urdf(cls, urdf: str | Path | None = None) -> PlanarRobot:
        """The planar robot of a URDF (default: the shipped paper robot
        ``twmm_wbc/robot/data/twmm.urdf``); ``sagittal_model(load_robot(urdf))`` is the same
        model, reached through the one robot.

        Args:
            urdf: a URDF following the conventions of ``twmm_wbc/robot/data/README.md``: a path to
                the file, or the XML text itself (a ``str`` that starts with ``<`` after blanks, or
                contains ``<robot``; leading blanks are dropped, and ``urdf_path`` is None).

        Raises:
            RobotDescriptionError: the file is missing or unreadable, the XML is malformed, or
                it lacks the body link, the two wheel joints, or a serial arm of revolute +y
                joints.
        """
        if urdf is not None and is_urdf_text(urdf):
            facts = parse_urdf(urdf.lstrip(), "the URDF text")
            return cls(None, facts.text, facts.R, facts.tread, facts.link_coms)
        path = default_urdf_path() if urdf is None else Path(urdf)
        facts = read_urdf(path)
        return cls(path, facts.text, facts.R, facts.tread, facts.link_coms)

    @classmethod
    def from_params(cls, params) -> PlanarRobot:
        """The planar robot of :class:`~twmm_wbc.robot.params.RobotParams` (no file needed): its
        ``urdf_path`` is None, its ``urdf_text`` is ``make_urdf(params)``."""
        from twmm_wbc.robot.params import make_urdf

        facts = parse_urdf(make_urdf(params), f"make_urdf(RobotParams {params.name!r})")
        return cls(None, facts.text, facts.R, facts.tread, facts.link_coms)

    def _mass_properties(self) -> None:
        """The masses [kg] of the wheels, body, arm and whole robot, from the model."""
        m = self.model
        self.wheel_mass = float(sum(m.inertias[j].mass for j in self.wheel_ids))
        self.body_mass = float(m.inertias[self.pitch_id].mass)
        lever = m.inertias[self.pitch_id].lever
        #: the body's CoM (x, z) in the body frame [m] (the paper's body: (0, l_body))
        self.body_com = (float(lever[0]), float(lever[2]))
        self.arm_mass = float(sum(m.inertias[j].mass for j in self.arm_ids))
        self.total_mass = float(sum(inert.mass for inert in m.inertias))

    def _allocate(self) -> None:
        """Per-instance work arrays of the hot path (Pinocchio's q and v)."""
        self._qbuf = np.zeros(self.model.nq)
        self._vbuf = np.zeros(self.model.nv)
        self._com_data = None  # the data whose arm subtree CoM _com views (bound on first use)
        self._com = np.zeros(3)

    # ------------------------------------------------------------------ coordinates
    def chart_to_q(self, y: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio configuration from a chart ``y`` (nv angles/positions, one per DOF).

        Args:
            y: the chart [m, rad].
            out: a float array of size nq to fill instead of a new one.
        """
        return self.chart.to_q(y, out)

    @property
    def root_id(self) -> int:
        """Deprecated: the pitch joint's id, :attr:`pitch_id` (a
        :class:`~twmm_wbc.robot.robot.Robot`'s ``root_id`` is its planar root joint (x, y, psi),
        a different joint)."""
        warnings.warn("PlanarRobot.root_id is the pitch joint: use PlanarRobot.pitch_id (root_id "
                      "goes in 0.4)", DeprecationWarning, stacklevel=2)  # fmt: skip
        return self.pitch_id

    def q_pin(self, qr: np.ndarray) -> np.ndarray:
        """Pinocchio configuration of the reduced configuration ``qr`` = [theta_w, q0, q...]
        (a :class:`~twmm_wbc.robot.robot.Robot`'s ``q_pin`` takes its chart
        c = (x, y, psi, q0, theta_r, theta_l, q...))."""
        return self.chart.q(qr)

    def check_reduced(self, qr, vr=None) -> tuple[np.ndarray, np.ndarray | None]:
        """Validate reduced coordinates (shape n, finite); errors name ``qr`` / ``vr``."""
        qr = as_vector("qr", qr, self.n)
        if vr is not None:
            vr = as_vector("vr", vr, self.n)
        return qr, vr

    def _coerce(self, qr, vr) -> tuple[np.ndarray, np.ndarray]:
        """qr, vr as float vectors of size n: a type check on the hot path, a full one (naming
        the field) when that fails (the compiled kernels need exact shapes)."""
        n = self.n
        if not (type(qr) is np.ndarray and qr.dtype == np.float64 and qr.shape == (n,)):
            qr = as_vector("qr", qr, n)
        if not (type(vr) is np.ndarray and vr.dtype == np.float64 and vr.shape == (n,)):
            vr = as_vector("vr", vr, n)
        return qr, vr

    def reduced(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """Reduced coordinates of a physical state (checks the arm size)."""
        if state.n_arm != self.n_arm:
            raise RobotDescriptionError(
                f"state.q: the robot has {self.n_arm} arm joints, the state {state.n_arm}"
            )
        return state.reduced(self.R)

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, qr: np.ndarray) -> np.ndarray:
        """Reduced inertia matrix S^T M S [kg m^2] (CRBA)."""
        c = self.chart
        return c.congruence(pin.crba(self.model, self.data, c.q(qr)), upper=True)

    def nonlinear_effects(self, qr: np.ndarray, vr: np.ndarray) -> np.ndarray:
        """Reduced Coriolis + centrifugal + gravity vector S^T h [N m] (RNEA)."""
        c = self.chart
        return c.project(pin.nonLinearEffects(self.model, self.data, *c.qv(qr, vr)))

    def generalized_gravity(self, qr: np.ndarray) -> np.ndarray:
        """Reduced gravity vector S^T g [N m]."""
        c = self.chart
        return c.project(pin.computeGeneralizedGravity(self.model, self.data, c.q(qr)))

    def coriolis_matrix(self, qr: np.ndarray, vr: np.ndarray) -> np.ndarray:
        """Reduced Coriolis matrix S^T C S (Christoffel form, so Mdot - 2C is skew)."""
        c = self.chart
        C = pin.computeCoriolisMatrix(self.model, self.data, *c.qv(qr, vr))
        return c.congruence(C, upper=False)

    def gravity_jacobian(self, qr: np.ndarray) -> np.ndarray:
        """d g_r / d qr, the reduced gravity's Jacobian S^T (d g / d q) S [N m / rad]
        (Pinocchio's ``computeGeneralizedGravityDerivatives``; the LQR's linearisation)."""
        dg = pin.computeGeneralizedGravityDerivatives(self.model, self.data, self.q_pin(qr))
        return self.S.T @ dg @ self.S

    @property
    def sagittal(self) -> PlanarRobot:
        """The robot's planar model: the planar robot is its own sagittal view (a 3D robot's
        is a :class:`~twmm_wbc.robot.sagittal.SagittalView` with the same queries)."""
        return self

    def generalized_torque(self, tau_w: float, tau_arm: np.ndarray) -> np.ndarray:
        """Reduced generalized force of the motors: [tau_w, -tau_w, tau_arm] (motor reaction)."""
        return np.concatenate(([tau_w, -tau_w], tau_arm))

    def total_com(self, qr: np.ndarray) -> np.ndarray:
        """Centre of mass of the whole robot in the world frame [m]."""
        return pin.centerOfMass(self.model, self.data, self.q_pin(qr), False).copy()

    # ------------------------------------------------------------------ arm CoG, VDIP
    def arm_cog(self, qr: np.ndarray, vr: np.ndarray, out: ArmCoG | None = None) -> ArmCoG:
        """Arm CoG in the vehicle frame with Jacobian and drift (eq. 7-8, 46).

        Args:
            qr, vr: reduced state (trusted: see :meth:`check_reduced`).
            out: an ArmCoG to refill in place instead of a new one.
        """
        qr, vr = self._coerce(qr, vr)
        out = ArmCoG.zeros(self.n_arm, self.arm_mass) if out is None else out
        q, v, c = self._qbuf, self._vbuf, self.chart
        _pin_state(c.S, qr, vr, c.lin, c.rot, q, v)
        self._fill_cog(q, vr, out)
        return out

    def arm_cog_position(self, qr: np.ndarray) -> tuple[float, float]:
        """The arm CoG ``(x_cog, z_cog)`` in the vehicle frame [m]: :meth:`arm_cog`'s ``pos``
        alone, the same numbers without its Jacobian, rates and drift (a run's log column).

        Args:
            qr: reduced configuration (trusted: see :meth:`check_reduced`).
        """
        q, c = self._qbuf, self.chart
        _pin_configuration(c.S, qr, c.lin, c.rot, q)
        return self._subtree_cog(q)

    def arm_cog_positions(self, qr: np.ndarray) -> tuple[list[float], list[float]]:
        """:meth:`arm_cog_position` of each row of ``qr`` (k x (2 + n), trusted), the same
        numbers bit for bit: Pinocchio's configurations made in one compiled pass (a run's log
        completes its arm CoG column a block of rows at a time).

        Returns:
            The x_cog and the z_cog [m] of each row.
        """
        c = self.chart
        q = np.empty((len(qr), self.model.nq))
        _pin_configurations(c.S, qr, c.lin, c.rot, q)
        xs, zs = [], []
        if not len(q):
            return xs, zs
        x, z = self._subtree_cog(q[0])  # (binds the live view self._com of the subtree CoM)
        xs.append(x)
        zs.append(z)
        # the rest as _subtree_cog does it, without a method call a row
        m, d, j1, com = self.model, self.data, self.arm_ids[0], self._com
        subtree = pin.jacobianSubtreeCenterOfMass
        for qi, base_x in zip(q[1:], q[1:, self._iq_x].tolist(), strict=True):
            subtree(m, d, qi, j1)
            xs.append(com.item(0) - base_x)
            zs.append(com.item(2))
        return xs, zs

    def _subtree_cog(self, q: np.ndarray) -> tuple[float, float]:
        """The arm CoG (x, z) [m] of Pinocchio's configuration ``q``: the first arm joint's
        subtree CoM less the base's x."""
        d, j1 = self.data, self.arm_ids[0]
        if d is not self._com_data:  # a live view of data.com[j1], bound once per data
            self._com_data, self._com = d, d.com[j1]
        # (as in _fill_cog: Pinocchio's kinematics leave the subtree CoM in data.com)
        pin.jacobianSubtreeCenterOfMass(self.model, d, q, j1)
        com = self._com
        return com.item(0) - q.item(self._iq_x), com.item(2)

    def _fill_cog(self, q: np.ndarray, vr: np.ndarray, out: ArmCoG) -> None:
        """Refill ``out`` from Pinocchio's q and the reduced rates vr (the hot path's part)."""
        m, d, j1 = self.model, self.data, self.arm_ids[0]
        # with q, Pinocchio runs its own kinematics and leaves the subtree CoM in data.com
        Js = pin.jacobianSubtreeCenterOfMass(m, d, q, j1)
        _cog_kinematics(Js, d.com[j1], q[self._iq_x], self._cols, vr, out.J, out.pos, out.vel,
                        out.dJdq)  # fmt: skip

    def vdip(self, qr: np.ndarray, vr: np.ndarray, cog: ArmCoG | None = None) -> VDIPState:
        """The virtual double inverted pendulum of this configuration (eq. 7-11, with the
        corrections of docs/paper-notes.md)."""
        if cog is None:
            cog = self.arm_cog(qr, vr)
        return self._vdip(qr, vr, cog)

    def _vdip(self, qr: np.ndarray, vr: np.ndarray, cog: ArmCoG) -> VDIPState:
        q0 = float(qr[1])
        J_qd = np.empty(1 + self.n_arm)
        l_d, q_d, dq_d = virtual_link(self.l0, q0, cog.pos, cog.J, vr[1:], J_qd)
        return VDIPState(
            wheel_mass=self.wheel_mass,
            body_mass=self.body_mass,
            l0=self.l0,
            R=self.R,
            g=self.gravity,
            m_d=cog.mass,
            l_d=l_d,
            q_d=q_d,
            dq_d=dq_d,
            J_qd=J_qd,
            q0=q0,
            dq0=float(vr[1]),
        )

    def new_terms(self) -> RobotTerms:
        """Zeroed buffers for :meth:`terms` ``(..., out=)``."""
        n = self.n
        cog = ArmCoG.zeros(self.n_arm, self.arm_mass)
        return RobotTerms(self, np.zeros((n, n)), np.zeros(n), cog, None, None)

    def terms(self, qr: np.ndarray, vr: np.ndarray, out: RobotTerms | None = None) -> RobotTerms:
        """All per-tick model quantities: CRBA, RNEA and the subtree CoM Jacobian, once each.

        Args:
            qr, vr: reduced state (trusted: see :meth:`check_reduced`); kept by reference.
            out: buffers from :meth:`new_terms` to refill in place (the controller's hot path:
                no allocation); None returns new ones.
        """
        qr, vr = self._coerce(qr, vr)
        return self._terms_into(qr, vr, self.new_terms() if out is None else out)

    def _terms_into(
        self, qr: np.ndarray, vr: np.ndarray, out: RobotTerms, dynamics: bool = True
    ) -> RobotTerms:
        """:meth:`terms` without the input checks (float vectors of size n, by contract).
        With ``dynamics=False`` only the arm CoG is refilled (out.M and out.h are left as they
        were): for a tick that reads nothing else."""
        q, v, c = self._qbuf, self._vbuf, self.chart
        _pin_state(c.S, qr, vr, c.lin, c.rot, q, v)
        if dynamics:
            M = pin.crba(self.model, self.data, q)
            h = pin.nonLinearEffects(self.model, self.data, q, v)
            _reduce_dynamics(M, h, c.s_idx, c.s_val, out.M, out.h)
        self._fill_cog(q, vr, out.cog)
        out.qr, out.vr = qr, vr
        return out

    def with_payload(self, mass: float) -> PlanarRobot:
        """A copy of this robot with a point mass [kg] at the end-effector frame ``ee``."""
        if self.ee_frame is None:
            raise RobotDescriptionError("payload: the robot has no 'ee' frame to carry it")
        new = self.copy()
        frame = new.model.frames[self.ee_frame]
        j = frame.parentJoint
        point = pin.Inertia(mass, frame.placement.translation, np.zeros((3, 3)))
        new.model.inertias[j] = new.model.inertias[j] + point
        new._mass_properties()
        return new

    def copy(self) -> PlanarRobot:
        """An independent copy: its own Pinocchio model and data (a payload set in place on
        the copy leaves this robot as it is)."""
        return independent_copy(self)

    def payload_point(self, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Where a payload at ``offset`` [m] from the ``ee`` frame (in that frame) sits in the
        frame of the ee's parent joint [m]."""
        if self.ee_frame is None:
            raise RobotDescriptionError("payload: the robot has no 'ee' frame to carry it")
        return self.model.frames[self.ee_frame].placement.act(np.asarray(offset, dtype=float))

    def set_payload(self, mass: float, offset=(0.0, 0.0, 0.0)) -> None:
        """Put a point mass ``mass`` [kg] at ``offset`` [m] from the ``ee`` frame (in that
        frame), in place, replacing the one set before (``mass = 0`` removes it).

        The inertia of the ee frame's parent body changes in the model itself, so every
        algorithm run on :attr:`model` afterwards sees it: the arm CoG (:meth:`arm_cog`,
        ``terms.cog``), M, h and the gravity torques, the VDIP's m_d, the static equilibrium.
        :attr:`arm_mass` and :attr:`total_mass` follow; an :class:`ArmCoG` made before keeps
        its own ``mass`` (the controller refreshes its terms' one). Values are trusted (the
        estimator checks them); the hot path's cost is one inertia sum.
        """
        if self.ee_frame is None:
            raise RobotDescriptionError("payload: the robot has no 'ee' frame to carry it")
        m = self.model
        if self._payload_base is None:
            j = m.frames[self.ee_frame].parentJoint
            self._payload_base = (j, m.inertias[j].copy(), self.arm_mass, self.total_mass)
        j, base, arm0, total0 = self._payload_base
        point = self.payload_point(offset)
        m.inertias[j] = base + pin.Inertia(float(mass), point, np.zeros((3, 3)))
        self.payload_mass = float(mass)
        self.payload_offset[:] = offset
        self.total_mass = total0 + float(mass)
        self.arm_mass = arm0 + float(mass) if j in self.arm_ids else arm0

    # ------------------------------------------------------------------ statics
    def static_equilibrium_pitch(self, q_arm) -> float:
        """Pitch [rad] at which the robot balances with zero wheel torque and the arm held.

        With the arm held, body and arm pitch as one rigid body about the axle, and the reduced
        gravity torque on the pitch vanishes when their joint CoM is straight above the axle:
        q0* = -atan2(x_c, z_c) with (x_c, z_c) that CoM at q0 = 0.
        """
        q_arm = as_vector("q_arm", q_arm, self.n_arm)
        com = self.total_com(np.concatenate(([0.0, 0.0], q_arm)))
        # The wheels' CoMs lie on the axle (the origin here), so they only rescale the CoM.
        return -math.atan2(com[0], com[2])

    def cog_equilibrium_pitch(self, x_cog: float) -> float:
        """Pitch [rad] at which the robot balances with zero wheel torque while the arm holds
        its CoG at ``x_cog`` [m] in the vehicle frame (as a CoG task does while the body
        pitches).

        The wheels' CoMs lie on the axle, so the whole robot's CoM is over the axle when
        m_body x_body(q0) + m_arm x_cog = 0, with x_body(q0) = c_x cos q0 + c_z sin q0 the
        body's CoM (c_x, c_z in the body frame, :attr:`body_com`) in the vehicle frame and
        m_arm the arm's mass with any payload (:attr:`arm_mass`). Beyond the body's reach
        (|m_arm x_cog| > m_body |c|) the pitch that comes closest, +-90 deg about the CoM's
        direction.
        """
        return cog_equilibrium_pitch(self.body_mass, self.body_com, self.arm_mass, x_cog)

    def parameter_table(self) -> list[tuple[str, float, str]]:
        """(name, value, unit) rows describing the robot; each value a number [in its unit]
        (a link's length is NaN when it has no next joint and no end-effector frame)."""
        m = self.model
        rows = [
            ("wheel radius R", self.R, "m"),
            ("tread W", self.tread, "m"),
            ("wheels mass M (both)", self.wheel_mass, "kg"),
            ("wheel axle inertia (each)", m.inertias[self.wheel_ids[0]].inertia[1, 1], "kg m^2"),
            ("body mass m0", self.body_mass, "kg"),
            ("body CoM height", self.body_com_height, "m"),
            ("l0 (axle to joint 1)", self.l0, "m"),
        ]
        for k, j in enumerate(self.arm_ids, start=1):
            nxt = self.arm_ids[k] if k < self.n_arm else None
            if nxt is not None:
                length = np.linalg.norm(m.jointPlacements[nxt].translation)
            elif self.ee_frame is not None:
                length = np.linalg.norm(m.frames[self.ee_frame].placement.translation)
            else:
                length = math.nan
            rows += [
                (f"link {k} mass", m.inertias[j].mass, "kg"),
                (f"link {k} length", length, "m"),
                (f"joint {k} lower limit", np.degrees(self.lower[k - 1]), "deg"),
                (f"joint {k} upper limit", np.degrees(self.upper[k - 1]), "deg"),
                (f"joint {k} effort limit", self.arm_effort[k - 1], "N m"),
            ]
        rows.append(("wheel torque limit", self.wheel_effort, "N m"))
        rows.append(("total mass", self.total_mass, "kg"))
        return [(name, float(value), unit) for name, value, unit in rows]


#: each Robot's planar model, built once (a copy of the Robot is another key: its own model)
_MODELS: weakref.WeakKeyDictionary[Robot, PlanarRobot] = weakref.WeakKeyDictionary()


def sagittal_model(robot: Robot) -> PlanarRobot:
    """The sagittal plant's model of ``robot``: its :class:`PlanarRobot`, built once per Robot
    from the same URDF text, as described (a payload put on by the robot's ``set_payload`` or an
    inertia changed later is not carried over: :class:`~twmm_wbc.sim.plant.sagittal.Plant`
    puts the payload on its own copy; ``robot.copy()`` gets a model of its own).

    Raises:
        RobotDescriptionError: an arm joint turns out of the sagittal plane (named), or the
            robot was built from a Pinocchio model (a mounted arm), not from a URDF.
    """
    model = _MODELS.get(robot)
    if model is None:
        model = _MODELS[robot] = _planar_model(robot)
    return model


def _planar_model(robot: Robot) -> PlanarRobot:
    """:func:`sagittal_model`'s model, built from the robot's URDF text, or the reason it cannot
    be (raised)."""
    check_sagittal(robot, "sagittal_model")
    if robot.urdf_text is None:
        raise RobotDescriptionError(
            f"sagittal_model ({robot.name}): the robot was built from a Pinocchio model "
            "(mount_arm), not from a URDF, and the planar model is built from the URDF: load "
            "it with load_robot(<URDF path>)"
        )
    return PlanarRobot(robot.urdf_path, robot.urdf_text, robot.R, robot.tread, robot.link_coms)
