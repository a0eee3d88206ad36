"""The parts a :class:`~twmm_wbc.control.controller.Controller` is made of, built from its config.

:class:`ControllerParts` is a base class of the controller, not used alone: it builds the
balancer, the pitch model and the arm task from the registries (:mod:`twmm_wbc.control.registry`; or
the part objects the config gives), the end-effector task, the DOBs, the velocity and heading
loops, the lateral margin, the measurement guard, the model terms and the estimator, and lists
them by name (:meth:`ControllerParts.parts`, which the compiled tick's buffer is laid out
from). A subclass of the controller overrides :meth:`ControllerParts._build_parts` to use its
own parts (its tick then runs on the general path).
"""

from __future__ import annotations

import numpy as np

from ..robot.terms import Terms
from .cog_qp import SpatialQPCoGTask
from .cog_task import SpatialCoGTask
from .config import AUTO_ESTIMATOR, ESTIMATOR_AUTO
from .ee_task import EETask
from .interfaces import ArmTask, Balancer, Estimator, PitchModelSource
from .joint_hold import JointHold
from .lateral import LateralMargin
from .measurement_guard import MeasurementGuard
from .observers import JointDOB, WheelDOB
from .registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS
from .velocity import VelocityLoop
from .yaw import YawLoop

__all__ = ["ControllerParts"]


class ControllerParts:
    """The controller's parts, built from its ``config`` for its ``robot`` (a base of
    :class:`~twmm_wbc.control.controller.Controller`, whose ``__init__`` sets both and calls
    :meth:`_build_parts`)."""

    def _build_parts(self) -> None:
        """Build the parts from the config: the balancer, the pitch model and the arm task
        from the registries (or the objects the config gives; the balancer and the pitch
        model built from the robot's sagittal view, the arm task the 3D CoG task or a task on
        the sagittal view's reduced state, such as the joint hold; a part that does not run
        on a 3D robot is refused naming its field), the end effector's task below the CoG
        task, the DOBs, the velocity and heading loops, the lateral margin, the measurement
        guard and the model terms (:meth:`parts`)."""
        c, r, n = self.config, self.robot, self.robot.n_arm
        self.balancer: Balancer = BALANCERS.build(c.balancer, r, c, field="balancer")
        self.pitch_model: PitchModelSource = PITCH_MODELS.build(c.coupling, r, c,
                                                                field="coupling")  # fmt: skip
        self.arm_task = self._build_arm_task()
        #: the 3D CoG task (None: the arm task works on the sagittal view)
        self._task: SpatialCoGTask | None = (
            self.arm_task if isinstance(self.arm_task, SpatialCoGTask) else None
        )
        #: "cog-qp": the CoG task's (prioritized) solution through the QP with the limits
        #: the joint hold (None: another arm task)
        self._hold: JointHold | None = (
            self.arm_task if isinstance(self.arm_task, JointHold) else None
        )
        #: the rows (0 x, 1 y, 2 z) the CoG task holds (the log's commands)
        self._task_rows = frozenset(() if self._task is None else self._task.rows.tolist())
        self._qp = isinstance(self.arm_task, SpatialQPCoGTask)
        #: the end-effector task below the CoG task (None: none); idle until set_target
        self.ee_task: EETask | None = None
        if self._task is not None and c.ee is not None and r.ee_frame is not None:
            self.ee_task = EETask(n, self._task.m, c.ee)
        self.wheel_dob = WheelDOB(r.R, r.W, 1.0, 1.0, c.cutoff_translational,
                                  c.cutoff_rotational, c.dt)  # fmt: skip
        self.joint_dob = JointDOB(np.ones(n), c.joint_cutoff, r.arm_effort, c.dt)
        self.velocity_loop = VelocityLoop(c.velocity, c.dt, r.gravity)
        self.yaw_loop = YawLoop(c.yaw, c.dt)
        self.lateral = LateralMargin(r, c.lateral, c.dt)
        self.guard = MeasurementGuard(r, c.guard, c.dt)
        self._terms = Terms(r)
        #: the estimator (None: none), bound to the controller's (3D) model
        self.estimator: Estimator | None = None
        est = self._estimator_name()
        if est is not None:
            self.estimator = ESTIMATORS.build(est, r, c, field="estimator")
            self.estimator.bind(r)

    def _build_arm_task(self) -> ArmTask:
        """The arm task of the config: built for the 3D robot, or, driving the robot through
        its sagittal view, a task registered for the planar kind only (a plugin's) built on
        that view (the robot's ``sagittal``, as the balancers are; it runs on the view's
        terms)."""
        c = self.config
        name = c.arm_task
        if self.sagittal and isinstance(name, str) and name in ARM_TASKS:
            if "spatial" not in ARM_TASKS.robots_of(name):
                return ARM_TASKS.build(name, self.robot.sagittal, c, field="arm_task",
                                       kind="planar")  # fmt: skip
        return ARM_TASKS.build(name, self.robot, c, field="arm_task")

    def _estimator_name(self) -> str | Estimator | None:
        """The estimator the config asks for on this robot ("auto": ``"payload-rls"`` on a
        robot with an ``ee`` frame), or None."""
        est = self.config.estimator
        if est == ESTIMATOR_AUTO:
            return AUTO_ESTIMATOR if self._nominal_robot.ee_frame is not None else None
        return est

    def parts(self) -> dict[str, object]:
        """The parts by name: terms, lateral, arm_task, task (the arm task if it is the 3D
        CoG task, else None), hold (the arm task if it is the joint hold, else None),
        velocity_loop, yaw_loop, pitch_model, balancer, wheel_dob, joint_dob, ee_task (or
        None), guard, estimator (or None)."""
        return {"terms": self._terms, "lateral": self.lateral, "arm_task": self.arm_task,
                "task": self._task, "hold": self._hold, "velocity_loop": self.velocity_loop,
                "yaw_loop": self.yaw_loop, "pitch_model": self.pitch_model,
                "balancer": self.balancer, "wheel_dob": self.wheel_dob,
                "joint_dob": self.joint_dob, "ee_task": self.ee_task,
                "guard": self.guard, "estimator": self.estimator}  # fmt: skip

    @property
    def compiled(self) -> bool:
        """Whether a tick is the compiled one (:mod:`twmm_wbc.compiled.tick`; the parts are
        exactly one of its COMPILED_CONFIGURATIONS) or each part's own methods (the general
        path)."""
        return self._buf.compiled
