"""What a formulation of the plant's dynamics gives the plant and its integrator.

A formulation (:class:`PlantDynamics`) integrates the planar robot in coordinates of its own:
``y`` (configuration) and ``v`` (velocity), one entry per degree of freedom of the model it
runs Pinocchio on. It provides

- its model: the Pinocchio model and data it integrates, the indices of x, the pitch and the
  arm joints in ``v``, where the motor torques enter its torque vector and its friction matrix;
- the chart mapping between its coordinates and the full model's chart (axle x, pitch, wheel
  angles relative to the body, arm angles), in which the plant exposes its state;
- the accelerations ``acceleration(y, v, tau, t)`` under the generalized torque ``tau`` and the
  external forces active at time ``t``, which the integrator calls at every stage.

The formulations are ``"rolling"`` (:mod:`.rolling_dynamics`) and ``"constrained"``
(:mod:`.constrained_dynamics`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import pinocchio as pin

from .forces import ExternalForce
from .integrator import Acceleration
from .sagittal_model import PlanarRobot


def rolling_jacobian(robot: PlanarRobot) -> np.ndarray:
    """The rolling constraint's Jacobian ``A`` in the full model's chart, one row per wheel.

    Wheel k rolls without slip when ``x - R (q0 + phi_k) = 0``, phi_k its angle relative to the
    body, i.e. ``A v = 0`` with the row ``[1 on x, -R on the pitch, -R on phi_k]`` [1, m].
    """
    A = np.zeros((len(robot.wheel_ids), robot.model.nv))
    for i, iw in enumerate(robot.idx_wheels):
        A[i, robot.idx_x] = 1.0
        A[i, robot.idx_pitch] = -robot.R
        A[i, iw] = -robot.R
    return A


class PlantDynamics(ABC):
    """One formulation of the plant's dynamics.

    A subclass builds its model in its constructor, ``(robot, arm_damping, wheel_damping)``,
    and calls :meth:`_integrate_on` with it.

    Args:
        robot: the plant's robot (payload included).

    Attributes:
        robot: as given.
        full_model, full_data: the full model (wheels as joints) and a data of it: the chart
            the plant exposes, its energy.
        model, data: the model the formulation integrates, and its data.
        ix, ip: indices of x and of the pitch q0 in ``v``.
        arm_idx: indices of the arm joints in ``v``.
        w_idx, w_gain: the wheel motor torque tau_w [N m] enters the torque vector as
            ``tau[w_idx[k]] += w_gain[k] tau_w``.
        D: viscous friction [N m s/rad]: the torque vector is ``tau0 + D v``.
        forces: the external forces; the plant shares this list.
        free_acceleration: what to integrate while :attr:`forces` is empty, same signature
            and numbers as :meth:`acceleration`: that method itself, or a faster equivalent
            the formulation sets (the integrator calls it four times per RK4 sub-step).
    """

    model: pin.Model
    data: pin.Data
    ix: int
    ip: int
    arm_idx: np.ndarray
    w_idx: np.ndarray
    w_gain: np.ndarray
    D: np.ndarray
    free_acceleration: Acceleration

    def __init__(self, robot: PlanarRobot):
        self.robot = robot
        self.full_model = robot.model
        self.full_data = self.full_model.createData()
        self.forces: list[ExternalForce] = []

    def _integrate_on(self, model: pin.Model, data: pin.Data) -> None:
        """Set the model the formulation integrates (and the force buffers that go with it)."""
        self.model, self.data = model, data
        self._fext = [pin.Force.Zero() for _ in range(model.njoints)]
        self.free_acceleration = self.acceleration

    @property
    def nv(self) -> int:
        """Number of coordinates the formulation integrates."""
        return self.model.nv

    def angular(self) -> np.ndarray:
        """Indices of the coordinates that are angles: all but x."""
        return np.array([i for i in range(self.nv) if i != self.ix], dtype=np.int64)

    # ------------------------------------------------------------------ the chart
    @abstractmethod
    def from_full(self, full: np.ndarray, out: np.ndarray) -> None:
        """Write into ``out`` the formulation's coordinates of a full-chart vector ``full``
        (a configuration [m, rad] or a velocity [m/s, rad/s]; the map is the same) that rolls."""

    @abstractmethod
    def to_full(self, z: np.ndarray) -> np.ndarray:
        """The full-chart vector (a new array) of the formulation's configuration or velocity
        ``z``."""

    @abstractmethod
    def theta_w(self, y: np.ndarray) -> float:
        """The (left) wheel's absolute angle theta_w [rad] at the configuration ``y``."""

    # ------------------------------------------------------------------ dynamics
    @abstractmethod
    def acceleration(self, y: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float) -> np.ndarray:
        """Accelerations ``dv/dt`` [m/s^2, rad/s^2] at ``(y, v)``.

        Args:
            y, v: configuration [m, rad] and velocity [m/s, rad/s] in the formulation's
                coordinates.
            tau: the generalized torque of the motors and the friction [N, N m]; the part of an
                external force that the formulation turns into a generalized force is added to
                it in place.
            t: time [s]: which external forces act.

        Returns:
            The accelerations; possibly a view of ``data`` that the next call overwrites.
        """

    # ------------------------------------------------------------------ external forces
    def _fill_fext(self, q: np.ndarray, t: float, tau: np.ndarray) -> bool:
        """Joint-frame wrenches of the external forces active at ``t`` [s] into ``self._fext``
        at the configuration ``q`` of :attr:`model`; False (and nothing filled) if none acts.

        A force the formulation cannot apply as a wrench on a joint of its model adds its
        generalized part to ``tau`` instead (:meth:`_force_point`).
        """
        active = [f for f in self.forces if f.active(t)]
        if not active:
            return False
        m, d = self.model, self.data
        for f in self._fext:
            f.setZero()
        pin.forwardKinematics(m, d, q)
        for f in active:
            fid = m.getFrameId(f.link)
            jid = m.frames[fid].parentJoint
            point = self.robot.link_coms.get(f.link, np.zeros(3)) if f.point is None else f.point
            R = d.oMi[jid].rotation
            f_world = np.array([f.force[0], 0.0, f.force[1]])
            p_joint = self._force_point(q, f.link, fid, point, f_world, tau)
            f_local = R.T @ f_world
            self._fext[jid] += pin.Force(f_local, np.cross(p_joint, f_local))
        return True

    def _force_point(self, q: np.ndarray, link: str, fid: int, point, f_world: np.ndarray,
                     tau: np.ndarray) -> np.ndarray:  # fmt: skip
        """Where the force ``f_world`` [N] on ``link``, at ``point`` of the link frame [m], acts
        in the frame of the link's parent joint in :attr:`model` [m].

        Here: the link's frame placement. A formulation whose model moves the link's frame
        differently from the link may add part of the force to ``tau`` instead.
        """
        return self.model.frames[fid].placement.act(np.asarray(point, dtype=float))
