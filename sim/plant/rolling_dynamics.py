"""The default formulation: the rolling constraint built into the model.

Each wheel's angle is tied to the axle, theta_w = x / R, so a wheel contributes its mass to the
axle's translation and its axial inertia I_w to x as the armature I_w / R^2; the rest of the
wheel's inertia tensor plays no part in planar motion (its angular velocity stays along y,
about which I_yy is invariant). The wheels are locked onto the body with Pinocchio's
``buildReducedModel`` and their rotational inertia moved from the body to that armature. One
ABA then gives the constrained motion; the motor torque tau_m acts on theta_w - q0 and so
enters as the generalized forces (tau_m / R on x, -tau_m on q0). This is exact when every
wheel's CoM lies on its axis (checked at construction).

Its coordinates are x, the pitch and the arm angles (no wheel angle: it follows from x).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from twmm_wbc.errors import RobotDescriptionError

from .dynamics import PlantDynamics
from .integrator import Acceleration
from .sagittal_model import PlanarRobot


def rolling_model(robot: PlanarRobot) -> pin.Model:
    """The robot's model with the wheels locked onto the body and their axial inertia moved to
    the armature of x (theta_w = x / R).

    Raises:
        RobotDescriptionError: a wheel's CoM is off its axis, or an arm joint has more than one
            configuration variable.
    """
    m = robot.model
    for j in robot.wheel_ids:
        c = m.inertias[j].lever
        if np.linalg.norm(c) > 1e-12:
            raise RobotDescriptionError(
                f"urdf: wheel {m.names[j]!r} has its CoM off its axis ({c.tolist()} m); "
                "use Plant(method='constrained')"
            )
    red = pin.buildReducedModel(m, list(robot.wheel_ids), pin.neutral(m))
    if red.nq != red.nv:
        raise RobotDescriptionError(
            "urdf: Plant(method='rolling') needs one configuration per arm joint (revolute "
            "joints); use Plant(method='constrained')"
        )
    pitch = red.getJointId("pitch")
    # buildReducedModel merged each wheel, inertia and all, into the body: keep its mass on
    # the axle and move its axial inertia to the armature of x (theta_w = x / R).
    params = red.inertias[pitch].toDynamicParameters()
    armature = 0.0
    for j in robot.wheel_ids:
        wheel = m.jointPlacements[j].act(m.inertias[j])
        point = pin.Inertia(wheel.mass, wheel.lever, np.zeros((3, 3)))
        params = params - wheel.toDynamicParameters() + point.toDynamicParameters()
        armature += m.inertias[j].inertia[1, 1] / robot.R**2
    red.inertias[pitch] = pin.Inertia.FromDynamicParameters(params)
    red.armature[red.joints[red.getJointId("base_x")].idx_v] += armature
    return red


def _aba_on(model: pin.Model, data: pin.Data) -> Acceleration:
    """``accel(y, v, tau, t)`` = ABA on ``model`` without external forces: the plant's hot path
    (a closure, without attribute look-ups per call)."""
    aba = pin.aba

    def accel(y: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float) -> np.ndarray:
        return aba(model, data, y, v, tau)

    return accel


class RollingDynamics(PlantDynamics):
    """ABA on the model with the rolling constraint built in (:func:`rolling_model`).

    Args:
        robot: the plant's robot (payload included).
        arm_damping: viscous friction on the arm joints [N m s/rad].
        wheel_damping: viscous friction of the wheel motor, on the body-wheel rate [N m s/rad].

    Raises:
        RobotDescriptionError: the robot cannot be modelled so (:func:`rolling_model`).
    """

    def __init__(self, robot: PlanarRobot, arm_damping: float = 0.0, wheel_damping: float = 0.0):
        super().__init__(robot)
        red = rolling_model(robot)
        self._integrate_on(red, red.createData())
        self.free_acceleration = _aba_on(red, self.data)
        ix = red.joints[red.getJointId("base_x")].idx_v
        ip = red.joints[red.getJointId("pitch")].idx_v
        self.ix, self.ip = ix, ip
        self.arm_idx = np.array(
            [red.joints[red.getJointId(n)].idx_v for n in robot.arm_joint_names], dtype=np.int64
        )
        # motor torque tau_m on theta_w - q0 = x / R - q0: (tau_m / R) on x, -tau_m on q0;
        # tau_m = tau_w - c (dx / R - dq0)
        self.w_idx = np.array([ix, ip], dtype=np.int64)
        self.w_gain = np.array([1.0 / robot.R, -1.0])
        n = red.nv
        rel = np.zeros(n)
        rel[ix], rel[ip] = 1.0 / robot.R, -1.0
        D = -wheel_damping * np.outer(rel, rel)
        for ia in self.arm_idx:
            D[ia, ia] = -arm_damping
        self.D = D
        m = self.full_model
        wheels = set(robot.wheel_ids)
        self._wheel_links = {f.name for f in m.frames if f.parentJoint in wheels}
        self._q = np.zeros(m.nq)

    # ------------------------------------------------------------------ the chart
    def from_full(self, full: np.ndarray, out: np.ndarray) -> None:
        r = self.robot
        out[self.ix] = full[r.idx_x]
        out[self.ip] = full[r.idx_pitch]
        out[self.arm_idx] = full[r.idx_arm]

    def to_full(self, z: np.ndarray) -> np.ndarray:
        r = self.robot
        out = np.empty(self.full_model.nv)
        out[r.idx_x] = z[self.ix]
        out[r.idx_pitch] = z[self.ip]
        out[r.idx_wheels] = z[self.ix] / r.R - z[self.ip]
        out[r.idx_arm] = z[self.arm_idx]
        return out

    def theta_w(self, y: np.ndarray) -> float:
        return float(y[self.ix] / self.robot.R)

    # ------------------------------------------------------------------ dynamics
    def acceleration(self, y: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float) -> np.ndarray:
        m, d = self.model, self.data
        if self.forces and self._fill_fext(y, t, tau):
            return pin.aba(m, d, y, v, tau, self._fext)
        return pin.aba(m, d, y, v, tau)

    def _force_point(self, q: np.ndarray, link: str, fid: int, point, f_world: np.ndarray,
                     tau: np.ndarray) -> np.ndarray:  # fmt: skip
        """On a wheel link: the wheel turns with theta_w = x / R, so the moment of the force
        about the axle is a generalized force on x of moment / R (added to ``tau``), and the
        force itself acts at the axle. The point turns with the wheel: it is found on the full
        model."""
        if link not in self._wheel_links:
            return super()._force_point(q, link, fid, point, f_world, tau)
        p_axle, lever = self._wheel_lever(q, link, point)
        moment = lever[2] * f_world[0] - lever[0] * f_world[2]
        tau[self.ix] += moment / self.robot.R
        return p_axle

    def _wheel_lever(self, y: np.ndarray, link: str, point) -> tuple[np.ndarray, np.ndarray]:
        """For a point on a wheel link [m, link frame] at the configuration ``y``: the wheel's
        axle point in the body's joint frame, and the world vector from the axle to the point
        [m]."""
        m, d, r = self.full_model, self.full_data, self.robot
        pin.forwardKinematics(m, d, r.chart_to_q(self.to_full(y), self._q))
        fid = m.getFrameId(link)
        jw = m.frames[fid].parentJoint
        oMf = pin.updateFramePlacement(m, d, fid)
        lever = oMf.act(np.asarray(point, dtype=float)) - d.oMi[jw].translation
        return m.jointPlacements[jw].translation.copy(), lever
