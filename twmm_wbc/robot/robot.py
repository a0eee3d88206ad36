"""The robot on Pinocchio (:class:`Robot`, every robot's one class): reduced dynamics, arm CoG,
end effector, VDIP, total CoG, and its sagittal view.

:class:`Robot` wraps a model assembled by :mod:`twmm_wbc.robot.assembly` (planar
root, pitch, two wheels, a serial arm) in the coordinates of :mod:`twmm_wbc.robot.chart`:
the chart ``c = [x, y, psi, q0, theta_r, theta_l, q...]`` and the independent rates
``nu = [v, dpsi, dq0, dq...]``. :func:`twmm_wbc.robot.loading.load_robot` builds one from a
name (``"paper"``, ``twmm_wbc/robot/data/twmm.urdf``; a preset), a preset file, a URDF path or text;
an arm from example-robot-data or a URDF goes on a body with :func:`twmm_wbc.robot.mount.mount_arm`.

Kinematic quantities are in the **vehicle frame** (axle midpoint, x along the heading, z up,
not pitching) and their Jacobians have the columns (q0, q1..qn): those coordinates move them in
that frame; x, y, psi move the frame itself.
"""

from __future__ import annotations

import copy
import math
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import RobotDescriptionError
from ..validation import as_vector
from .assembly import (
    SpatialJoints,
    assemble_spatial,
    body_model_from_urdf,
    copy_inertias,
    free_flyer_twin,
)
from .chart import SpatialChart
from .description import EE_FRAME, WHEEL_JOINTS, parse_urdf
from .quantities import EEKinematics, SpatialCoG
from .reduction import _reduce_dynamics
from .sagittal import SagittalView
from .vdip import VDIPState, virtual_link

__all__ = ["EEKinematics", "Robot", "SpatialCoG", "spatial_robot_of"]


class Robot:
    """A two-wheeled mobile manipulator on Pinocchio, in 3D (every robot's one class).

    Args:
        model: the assembled model (:func:`~twmm_wbc.robot.assembly.assemble_spatial`).
        joints: its joint ids.
        R: wheel radius [m]. W: tread [m].
        name: what to call it. ee_frame: the end-effector frame's name (None: none).
        arm_source: where the arm came from, for :func:`~twmm_wbc.robot.mount.mount_arm`'s robots
            (an example-robot-data name or a URDF path; None: not mounted).
        ready: a preset's ready posture of the arm [rad], well conditioned for the CoG and
            end-effector tasks (None: none; a 3D scenario without ``q_deg`` starts there).
        urdf_text: the URDF it was built from (None: built from a Pinocchio model, a mounted
            arm). urdf_path: where that URDF came from (None: from text).
        link_coms: each URDF link's CoM in its own frame [m] (empty without a URDF).

    Attributes:
        model, data: the Pinocchio model (planar root) and its data.
        ff_model, ff_data: the same robot on a free-flyer root (contact forces).
        chart: the coordinates' maps (:class:`~twmm_wbc.robot.chart.SpatialChart`); S.
        root_id, pitch_id: the planar root's (x, y, psi) and the pitch's joint ids.
        R, W (also ``tread``): [m]. n_arm; n = 3 + n_arm (size of nu); nc = 6 + n_arm.
        arm_joint_names: the arm's joints from the body outwards.
        wheel_effort: (right, left) motor torque limits [N m]; arm_effort [N m].
        lower, upper [rad]; velocity_limit [rad/s]: the arm's limits.
        wheel_mass (both), body_mass, arm_mass, total_mass [kg]; gravity g [m/s^2].
        l0: distance from the axle to the arm's first joint in the body's sagittal (x, z) plane
            [m] (the VDIP's body length).
    """

    #: the kind of robot (:mod:`twmm_wbc.control.registry`: which parts build for it)
    robot_kind = "spatial"

    def __init__(self, model: pin.Model, joints: SpatialJoints, R: float, W: float,
                 name: str = "robot", ee_frame: str | None = EE_FRAME,
                 arm_source: str | None = None, ready=None, urdf_text: str | None = None,
                 urdf_path: Path | None = None, link_coms: dict | None = None):  # fmt: skip
        self.name = name
        self.urdf_text, self.urdf_path = urdf_text, urdf_path
        self.link_coms = link_coms or {}
        self.arm_source = arm_source
        #: the arm's ready posture [rad] (None: none)
        self.ready = None if ready is None else np.array(ready, dtype=float)
        self.model = model
        self.data = model.createData()
        self.joints = joints
        self.R, self.W = float(R), float(W)
        self.tread = self.W
        self.root_id, self.pitch_id = joints.root, joints.pitch
        self.wheel_ids, self.arm_ids = joints.wheels, joints.arm
        self.n_arm = len(self.arm_ids)
        self.arm_joint_names = [model.names[j] for j in self.arm_ids]
        self.chart = SpatialChart(model, R, W, self.pitch_id, self.wheel_ids, self.arm_ids)
        self.S = self.chart.S
        self.n, self.nc = self.chart.n, self.chart.nc
        self.ff_model = free_flyer_twin(model, self.R)
        self.ff_data = self.ff_model.createData()
        self._cols = np.concatenate(([self.chart.iv_pitch], self.chart.iv_arm)).astype(int)
        m = model
        self.wheel_effort = np.array([m.effortLimit[i] for i in self.chart.iv_wheels])
        self.arm_effort = np.array([m.effortLimit[i] for i in self.chart.iv_arm])
        qidx = np.array([m.joints[j].idx_q for j in self.arm_ids], dtype=int)
        self.lower = np.array(m.lowerPositionLimit[qidx])
        self.upper = np.array(m.upperPositionLimit[qidx])
        self.velocity_limit = np.array(m.velocityLimit[self.chart.iv_arm])
        self.ee_frame = m.getFrameId(ee_frame) if ee_frame and m.existFrame(ee_frame) else None
        self.gravity = float(-m.gravity.linear[2])
        t = m.jointPlacements[self.arm_ids[0]].translation
        self.l0 = float(math.hypot(t[0], t[2]))
        self.payload_mass = 0.0
        self.payload_offset = np.zeros(3)
        self._payload_base: tuple | None = None
        self._mass_properties()
        self._allocate()

    def _mass_properties(self) -> None:
        m = self.model
        self.wheel_mass = float(sum(m.inertias[j].mass for j in self.wheel_ids))
        self.body_mass = float(m.inertias[self.pitch_id].mass)
        self.arm_mass = float(sum(m.inertias[j].mass for j in self.arm_ids))
        self.total_mass = float(sum(inert.mass for inert in m.inertias))

    def inertias_changed(self) -> None:
        """Take up a change of ``model.inertias`` (a model error, a link's mass scaled):
        the free-flyer twin gets the same inertias, the masses are recomputed."""
        copy_inertias(self.model, self.ff_model)
        self._mass_properties()

    def _allocate(self) -> None:
        self._q = np.zeros(self.model.nq)
        self._v = np.zeros(self.model.nv)
        self._vrel = np.zeros(self.model.nv)
        self._a0 = np.zeros(self.model.nv)

    def take_inertias(self, model, replace: tuple | None = None) -> None:
        """Take each joint's inertia of the Pinocchio ``model`` (a planar model of the same
        URDF) as it is now into the joint of the same name, and take up the change
        (:meth:`inertias_changed`).

        Args:
            model: the source model; replace: (joint id of ``model``, the inertia to take
                for it instead), or None.
        """
        m3 = self.model
        for j in range(1, model.njoints):
            name = model.names[j]
            if m3.existJointName(name):
                inertia = replace[1] if replace is not None and j == replace[0] else (
                    model.inertias[j])  # fmt: skip
                m3.inertias[m3.getJointId(name)] = inertia.copy()
        self.inertias_changed()

    def copy(self) -> Robot:
        """An independent copy (its own models and data; its own sagittal plant's model,
        :func:`~twmm_wbc.sim.plant.sagittal_model.sagittal_model`, when asked)."""
        return independent_copy(self, ("model", "ff_model"))

    @property
    def sagittal(self) -> SagittalView:
        """The planar view of this robot (:class:`~twmm_wbc.robot.sagittal.SagittalView`): the
        paper's reduced coordinates (theta_w, q0, arm) and quantities, in the vehicle frame."""
        view = self.__dict__.get("_sagittal")
        if view is None or view.robot is not self:  # (a copy gets its own)
            view = self._sagittal = SagittalView(self)
        return view

    @property
    def planar(self):
        """Deprecated (removed after 0.3): the sagittal plant's model of this robot,
        ``twmm_wbc.sim.plant.sagittal_model.sagittal_model(robot)`` (the same object); the
        paper's planar quantities are :attr:`sagittal`, and ``Controller(robot,
        sagittal=True)`` drives the robot through them."""
        warnings.warn(
            "Robot.planar is deprecated (removed after 0.3): the sagittal plant's model is "
            "twmm_wbc.sim.plant.sagittal_model.sagittal_model(robot); the planar quantities "
            "are robot.sagittal",
            DeprecationWarning,
            stacklevel=2,
        )
        from ..sim.plant.sagittal_model import sagittal_model  # (a shim: sim imports the robot)

        return sagittal_model(self)

    # ------------------------------------------------------------------ coordinates
    def q_pin(self, c) -> np.ndarray:
        """Pinocchio's configuration of the chart ``c`` (a new array)."""
        c, _ = self.chart.check(c)
        return self.chart.q(c)

    def v_pin(self, nu) -> np.ndarray:
        """Pinocchio's velocity ``S nu`` (a new array)."""
        _, nu = self.chart.check(np.zeros(self.nc), nu)
        return self.chart.v(nu)

    def _state(self, c, nu) -> tuple[np.ndarray, np.ndarray]:
        c, nu = self.chart.check(c, nu)
        self.chart.q(c, self._q)
        self.chart.v(nu, self._v)
        return c, nu

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, c) -> np.ndarray:
        """Reduced inertia matrix S^T M S over nu [kg, kg m, kg m^2] (CRBA)."""
        return self.dynamics(c, np.zeros(self.n))[0]

    def nonlinear_effects(self, c, nu) -> np.ndarray:
        """Reduced Coriolis, centrifugal and gravity vector S^T h [N, N m] (RNEA)."""
        return self.dynamics(c, nu)[1]

    def dynamics(self, c, nu) -> tuple[np.ndarray, np.ndarray]:
        """(S^T M S, S^T h): the exact motion is S^T M S dnu + S^T h = S^T tau."""
        self._state(c, nu)
        M = pin.crba(self.model, self.data, self._q)
        h = pin.nonLinearEffects(self.model, self.data, self._q, self._v)
        Mr, hr = np.empty((self.n, self.n)), np.empty(self.n)
        _reduce_dynamics(M, h, self.chart.s_idx, self.chart.s_val, Mr, hr)
        return Mr, hr

    def generalized_gravity(self, c) -> np.ndarray:
        """Reduced gravity vector S^T g [N, N m]."""
        c, _ = self.chart.check(c)
        g = pin.computeGeneralizedGravity(self.model, self.data, self.chart.q(c, self._q))
        return self.S.T @ g

    def generalized_torque(self, tau_r: float, tau_l: float, tau_arm) -> np.ndarray:
        """Reduced generalized force S^T tau of the motors [N, N m]: each wheel motor acts
        between the body and its wheel (its reaction on the body included)."""
        tau = np.zeros(self.model.nv)
        tau[self.chart.iv_wheels] = (tau_r, tau_l)
        tau[self.chart.iv_arm] = as_vector("tau_arm", tau_arm, self.n_arm)
        return self.S.T @ tau

    # ------------------------------------------------------------------ kinematics
    def _vehicle_rotation(self, c: np.ndarray) -> np.ndarray:
        cp, sp = math.cos(c[2]), math.sin(c[2])
        return np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])

    def _relative_rates(self, nu: np.ndarray) -> np.ndarray:
        """Pinocchio's velocity with only (dq0, dq_arm): the motion relative to the vehicle."""
        v = self._vrel
        v[:] = 0.0
        v[self.chart.iv_pitch] = nu[2]
        v[self.chart.iv_arm] = nu[3:]
        return v

    def arm_cog(self, c, nu) -> SpatialCoG:
        """The arm CoG (x, y, z) in the vehicle frame with its 3 x (1 + n) Jacobian over
        (q0, q1..qn) and drift (the planar eq. 7-8 and 46 in 3D)."""
        c, nu = self._state(c, nu)
        m, d, j1 = self.model, self.data, self.arm_ids[0]
        # Pinocchio leaves each subtree's CoM, its velocity and acceleration in the frame of
        # the subtree's joint; the rates relative to the vehicle give J dq and the drift.
        pin.centerOfMass(m, d, self._q, self._relative_rates(nu), self._a0, True)
        oMj = d.oMi[j1]
        Rv = self._vehicle_rotation(c)
        Rvj = Rv.T @ oMj.rotation
        axle = np.array([c[0], c[1], self.R])
        pos = Rv.T @ (oMj.act(d.com[j1]) - axle)
        vel, drift = Rvj @ d.vcom[j1], Rvj @ d.acom[j1]
        Js = pin.jacobianSubtreeCenterOfMass(m, d, self._q, j1)
        J = Rv.T @ Js[:, self._cols]
        return SpatialCoG(pos, vel, J, drift, self.arm_mass)

    def ee(self, c, nu) -> EEKinematics:
        """The end-effector frame in the vehicle frame, its 6 x (1 + n) Jacobian and drift
        (conventions: :class:`EEKinematics`)."""
        if self.ee_frame is None:
            raise RobotDescriptionError(f"{self.name}: the robot has no end-effector frame")
        c, nu = self._state(c, nu)
        m, d, f = self.model, self.data, self.ee_frame
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        Jw = pin.computeFrameJacobian(m, d, self._q, f, lwa)
        pin.forwardKinematics(m, d, self._q, self._relative_rates(nu), self._a0)
        acc = pin.getFrameClassicalAcceleration(m, d, f, lwa)
        oMf = pin.updateFramePlacement(m, d, f)
        Rv = self._vehicle_rotation(c)
        oMv = pin.SE3(Rv, np.array([c[0], c[1], self.R]))
        J = np.empty((6, 1 + self.n_arm))
        J[:3] = Rv.T @ Jw[:3, self._cols]
        J[3:] = Rv.T @ Jw[3:, self._cols]
        drift = np.concatenate((Rv.T @ acc.linear, Rv.T @ acc.angular))
        return EEKinematics(oMv.actInv(oMf), J, drift)

    def vdip(self, c, nu, cog: SpatialCoG | None = None) -> VDIPState:
        """The VDIP of the sagittal projection (x, z rows of the arm CoG; eq. 7-11 with the
        errata of docs/paper-notes.md). It assumes, as the paper, the arm's first joint on the
        body axis at :attr:`l0`; the lateral offset y_cog is dropped."""
        c, nu = self.chart.check(c, nu)
        cog = self.arm_cog(c, nu) if cog is None else cog
        q0 = float(c[3])
        J_qd = np.empty(1 + self.n_arm)
        pos2 = np.ascontiguousarray(cog.pos[[0, 2]])
        J2 = np.ascontiguousarray(cog.J[[0, 2]])
        l_d, q_d, dq_d = virtual_link(self.l0, q0, pos2, J2, np.ascontiguousarray(nu[2:]), J_qd)
        return VDIPState(
            wheel_mass=self.wheel_mass, body_mass=self.body_mass, l0=self.l0, R=self.R,
            g=self.gravity, m_d=cog.mass, l_d=l_d, q_d=q_d, dq_d=dq_d, J_qd=J_qd, q0=q0,
            dq0=float(nu[2]),
        )  # fmt: skip

    def total_com(self, c) -> np.ndarray:
        """The whole robot's centre of mass in the world frame [m] (ground at z = 0)."""
        c, _ = self.chart.check(c)
        return pin.centerOfMass(self.model, self.data, self.chart.q(c, self._q), False).copy()

    def total_com_vehicle(self, c) -> np.ndarray:
        """The whole robot's centre of mass in the vehicle frame [m]."""
        c, _ = self.chart.check(c)
        com = self.total_com(c)
        return self._vehicle_rotation(c).T @ (com - np.array([c[0], c[1], self.R]))

    def static_equilibrium_pitch(self, q_arm) -> float:
        """Pitch [rad] at which the robot balances with zero wheel torques and the arm held:
        the CoM straight above the axle, q0* = -atan2(x_c, z_c) with (x_c, z_c) the CoM in the
        vehicle frame at q0 = 0 (a pitch turns it about +y; y_c stays)."""
        c = np.zeros(self.nc)
        c[6:] = as_vector("q_arm", q_arm, self.n_arm)
        com = self.total_com_vehicle(c)
        return -math.atan2(com[0], com[2])

    # ------------------------------------------------------------------ payload
    def payload_point(self, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
        """A point at ``offset`` [m] from the ee frame (in it), in the ee's parent joint frame."""
        if self.ee_frame is None:
            raise RobotDescriptionError(f"{self.name}: the robot has no end-effector frame")
        return self.model.frames[self.ee_frame].placement.act(np.asarray(offset, dtype=float))

    def set_payload(self, mass: float, offset=(0.0, 0.0, 0.0)) -> None:
        """Put a point mass [kg] at ``offset`` [m] from the ee frame, in place; ``mass = 0``
        removes it. Both of its models (``model``, ``ff_model``) see it."""
        point = self.payload_point(offset)
        m = self.model
        j = m.frames[self.ee_frame].parentJoint
        if self._payload_base is None:
            self._payload_base = (j, m.inertias[j].copy(), self.arm_mass, self.total_mass)
        j, base, arm0, total0 = self._payload_base
        m.inertias[j] = base + pin.Inertia(float(mass), point, np.zeros((3, 3)))
        copy_inertias(m, self.ff_model)
        self.payload_mass = float(mass)
        self.payload_offset[:] = offset
        self.total_mass = total0 + float(mass)
        self.arm_mass = arm0 + float(mass) if j in self.arm_ids else arm0


def independent_copy(robot, models: tuple[str, ...] = ("model",)):
    """A copy of a robot model (a :class:`Robot`, the sagittal plant's ``PlanarRobot``) that
    shares nothing it changes: its own copy of each Pinocchio model in ``models`` with new data
    (``model`` -> ``data``, ``ff_model`` -> ``ff_data``), of its limits, payload offset and
    payload base, and its own scratch arrays (``_allocate``)."""
    new = copy.copy(robot)
    for name in models:
        model = getattr(robot, name).copy()
        setattr(new, name, model)
        setattr(new, name.replace("model", "data"), model.createData())
    new.payload_offset = robot.payload_offset.copy()
    new.lower, new.upper = robot.lower.copy(), robot.upper.copy()
    new.velocity_limit = robot.velocity_limit.copy()
    if robot._payload_base is not None:
        j, inert, arm, total = robot._payload_base
        new._payload_base = (j, inert.copy(), arm, total)
    new._allocate()
    return new


def spatial_robot_of(robot) -> Robot:
    """The 3D model of a planar model (the sagittal plant's,
    :class:`~twmm_wbc.sim.plant.sagittal_model.PlanarRobot`): the same URDF text, with the
    planar model's link inertias as they are now (each joint's by name: a payload added by
    ``with_payload``, a model changed in place) and the payload it carries by ``set_payload``
    (``payload_mass`` at ``payload_offset``, still removable on the 3D model)."""
    source = "the URDF text" if robot.urdf_path is None else str(robot.urdf_path)
    out = _from_facts(parse_urdf(robot.urdf_text, source), source, robot.urdf_path)
    base = robot._payload_base  # (joint, its inertia without the set_payload one, ...)
    out.take_inertias(robot.model, None if base is None else (base[0], base[1]))
    if robot.payload_mass:
        out.set_payload(robot.payload_mass, robot.payload_offset)
    return out


def _from_facts(facts, source: str, path: Path | None = None) -> Robot:
    """The robot of a read URDF (``facts``: :func:`~twmm_wbc.robot.description.parse_urdf`'s),
    named ``source``, read from ``path`` (None: from text)."""
    body = body_model_from_urdf(facts.text, source)
    model, joints = assemble_spatial(body, facts.R, (WHEEL_JOINTS[1], WHEEL_JOINTS[0]))
    return Robot(model, joints, facts.R, facts.tread, name=source, urdf_text=facts.text,
                 urdf_path=path, link_coms=facts.link_coms)  # fmt: skip
