"""The Pinocchio model of the full floating-pitch robot and the quantities the controller needs.

The URDF describes the physical robot with the body as its root link (origin on the wheel axle).
:func:`load_robot` adds the floating-pitch root that Pinocchio needs: a prismatic joint
``base_x`` along world x (the axle position) carrying the frame ``axle``, and on it a revolute
joint ``pitch`` about +y (the passive pitch q0) that carries the URDF's body.
The wheels are children of the body, so a wheel joint measures the angle of the wheel
*relative to the body*, phi = theta_w - q0, and the motor torque acts on that joint; Pinocchio
then accounts for the reaction on the body by itself.

Rolling without slip (x = R theta_w) removes one coordinate. The controller works in the paper's
reduced coordinates ``qr = [theta_w, q0, q1..qn]`` (eq. 1); the map ``v = S vr`` takes reduced
rates to Pinocchio's, and the reduced dynamics are ``S^T M S``, ``S^T h`` (Lagrange's equations
restricted to the constraint manifold; exact because S is constant).
"""

from __future__ import annotations

import copy
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import RobotDescriptionError
from .jit import kernel
from .state import PhysicalState
from .validation import as_vector
from .vdip import VDIPState, virtual_link

BODY_LINK = "body"
WHEEL_JOINTS = ("left_wheel_joint", "right_wheel_joint")
BASE_JOINT = "base_x"
PITCH_JOINT = "pitch"
AXLE_FRAME = "axle"
EE_FRAME = "ee"


class UpperToSymmetric:
    """Fill the strict lower triangle of a square matrix from its upper one, in place.

    Pinocchio's CRBA and computeMinverse fill only the upper triangle; precomputed indices make
    this ~10x cheaper than ``np.triu(A) + np.triu(A, 1).T``.
    """

    def __init__(self, n: int):
        self.lower = np.tril_indices(n, -1)
        self.upper = (self.lower[1], self.lower[0])

    def __call__(self, A: np.ndarray) -> np.ndarray:
        A[self.lower] = A[self.upper]
        return A


def default_urdf_path() -> Path:
    """Path of the shipped robot description ``twmm.urdf``."""
    try:
        ref = resources.files("twmm_wbc.robot") / "twmm.urdf"
        if ref.is_file():
            return Path(str(ref))
    except (ModuleNotFoundError, FileNotFoundError, TypeError):
        pass
    here = Path(__file__).resolve().parent.parent / "robot" / "twmm.urdf"
    if here.is_file():
        return here
    raise RobotDescriptionError("the shipped robot/twmm.urdf was not found in the installation")


@dataclass
class ArmCoG:
    """Arm centre of gravity in the vehicle frame (eq. 7-8) and its kinematics.

    Attributes:
        pos: (x_cog, z_cog) [m], relative to the wheel axle, world-parallel axes.
        vel: its rate [m/s].
        J: 2 x (1 + n_arm) Jacobian J_w, columns (q0, q1..qn) (eq. 46-48).
        dJdq: drift dJ_w/dt * dq [m/s^2].
        mass: arm mass m_d [kg].
    """

    pos: np.ndarray
    vel: np.ndarray
    J: np.ndarray
    dJdq: np.ndarray
    mass: float

    @property
    def H(self) -> np.ndarray:
        """Second derivatives ``H[j, k] = d^2 (x_cog, z_cog) / dq_j dq_k`` over (q0, q1..qn),
        shape (1 + n, 1 + n, 2) [m/rad^2].

        For the planar chain (every joint about +y) column j of J_w is (m_j / m) E (c_j - p_j):
        the CoM c_j of the subtree beyond joint j (mass m_j) turning about the joint's position
        p_j (index 0: the pitch, about the axle, carrying the whole arm); E rotates (x, z) to
        (z, -x). Turning joint k moves that vector by E again when k <= j, or moves only the
        part beyond k when k > j; with E^2 = -I both cases give
        H[j, k] = -(m_s / m) (c_s - p_s) = E J[:, s], s = max(j, k).
        """
        J = self.J
        n1 = J.shape[1]
        ii = np.arange(n1)
        EJ = np.empty((n1, 2))
        EJ[:, 0] = J[1]
        EJ[:, 1] = -J[0]
        return EJ[np.maximum(ii[:, None], ii[None, :])]

    def copy(self) -> ArmCoG:
        """An independent copy (the controller's own terms are refilled every tick)."""
        return ArmCoG(self.pos.copy(), self.vel.copy(), self.J.copy(), self.dJdq.copy(),
                      self.mass)  # fmt: skip


class RobotTerms:
    """Everything the controller reads from the model in one tick (reduced coordinates).

    Attributes:
        M: reduced inertia matrix S^T M S [kg m^2], n x n.
        h: reduced Coriolis + centrifugal + gravity vector S^T h [N m].
        cog: the arm CoG, its Jacobian and drift.
        qr, vr: the reduced state these terms belong to.
    """

    def __init__(self, robot: Robot, M, h, cog: ArmCoG, qr, vr):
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


@kernel
def _pin_configuration(S, qr, vr, sq, sv, cq, cv, q, v):
    """Pinocchio's q and v of the reduced state: chart y = S qr, v = S vr; joints with a
    (cos, sin) configuration get it from their chart angle."""
    nv, n = S.shape
    y = np.empty(nv)
    for i in range(nv):
        yi = 0.0
        vi = 0.0
        for a in range(n):
            yi += S[i, a] * qr[a]
            vi += S[i, a] * vr[a]
        y[i] = yi
        v[i] = vi
    for k in range(sq.shape[0]):
        q[sq[k]] = y[sv[k]]
    for k in range(cq.shape[0]):
        q[cq[k]] = math.cos(y[cv[k]])
        q[cq[k] + 1] = math.sin(y[cv[k]])


@kernel
def _reduce_dynamics(M, nle, s_row, s_col, s_val, Mr, hr):
    """Reduced dynamics ``Mr = S^T M S`` and ``hr = S^T h`` over the nonzeros (s_row, s_col,
    s_val) of S, reading only the upper triangle of M (as CRBA fills it)."""
    n = Mr.shape[0]
    for a in range(n):
        hr[a] = 0.0
        for b in range(n):
            Mr[a, b] = 0.0
    nnz = s_row.shape[0]
    for p in range(nnz):
        i = s_row[p]
        a = s_col[p]
        sa = s_val[p]
        hr[a] += sa * nle[i]
        for r in range(nnz):
            j = s_row[r]
            mij = M[i, j] if i <= j else M[j, i]
            Mr[a, s_col[r]] += sa * s_val[r] * mij


@kernel
def _cog_kinematics(Js, com, x_axle, cols, vr, J, pos, vel, drift):
    """The arm CoG in the vehicle frame from its subtree CoM and CoM Jacobian (world).

    Args:
        Js: the arm subtree's CoM Jacobian, 3 x nv; com: its CoM [m]; x_axle: axle x [m].
        cols: velocity indices of (pitch, arm joints); vr: reduced rates.
        J, pos, vel, drift: outputs J_w (2 x (1 + n_arm)), (x, z) [m], their rate [m/s] and
            dJ_w/dt dq [m/s^2].

    J_w's columns (q0, arm) leave out the axle's own motion, so J_w dq is the rate relative to
    the axle. The drift uses the planar chain's Hessian H[j, k] = E J[:, max(j, k)] (ArmCoG.H):
    sum_jk H[j, k] dq_j dq_k = E sum_s J[:, s] dq_s (dq_s + 2 sum_{j<s} dq_j).
    """
    vx = 0.0
    vz = 0.0
    ax = 0.0
    az = 0.0
    prefix = 0.0
    for s in range(cols.shape[0]):
        jx = Js[0, cols[s]]
        jz = Js[2, cols[s]]
        J[0, s] = jx
        J[1, s] = jz
        w = vr[1 + s]
        vx += jx * w
        vz += jz * w
        ws = w * (w + 2.0 * prefix)
        prefix += w
        ax += ws * jz
        az -= ws * jx
    pos[0] = com[0] - x_axle
    pos[1] = com[2]
    vel[0] = vx
    vel[1] = vz
    drift[0] = ax
    drift[1] = az


def _parse_urdf(path: Path) -> tuple[str, float, float, dict[str, np.ndarray]]:
    """Check the URDF's structure; return (xml text, wheel radius, tread, link CoMs)."""
    try:
        return _parse_urdf_unchecked(path)
    except RobotDescriptionError:
        raise
    except (AttributeError, ValueError, TypeError, IndexError) as exc:
        raise RobotDescriptionError(
            f"urdf: {path} has a malformed element or attribute ({type(exc).__name__}: {exc})"
        ) from exc


def _parse_urdf_unchecked(path: Path) -> tuple[str, float, float, dict[str, np.ndarray]]:
    try:
        text = path.read_text()
    except OSError as exc:
        raise RobotDescriptionError(f"urdf: cannot read {str(path)!r}: {exc.strerror}") from exc
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotDescriptionError(f"urdf: {path} is not valid XML ({exc})") from exc
    if root.tag != "robot":
        raise RobotDescriptionError(f"urdf: root element must be <robot>, got <{root.tag}>")
    links = {link.get("name") for link in root.findall("link")}
    if BODY_LINK not in links:
        raise RobotDescriptionError(
            f"urdf: {path} has no link named {BODY_LINK!r} (the body, origin on the wheel axle)"
        )
    joints = {j.get("name"): j for j in root.findall("joint")}
    children = {j.find("child").get("link") for j in joints.values() if j.find("child") is not None}
    if BODY_LINK in children:
        raise RobotDescriptionError(f"urdf: link {BODY_LINK!r} must be the root link")
    radii, ys = [], []
    for name in WHEEL_JOINTS:
        j = joints.get(name)
        if j is None:
            raise RobotDescriptionError(
                f"urdf: missing wheel joint {name!r}; a two-wheeled robot needs both of "
                f"{list(WHEEL_JOINTS)} (continuous, axis 0 1 0, parent {BODY_LINK!r})"
            )
        if j.find("parent") is None or j.find("parent").get("link") != BODY_LINK:
            raise RobotDescriptionError(
                f"urdf: wheel joint {name!r} must have parent {BODY_LINK!r}"
            )
        child = j.find("child").get("link")
        cyl = root.find(f"./link[@name='{child}']/collision/geometry/cylinder")
        if cyl is None:
            cyl = root.find(f"./link[@name='{child}']/visual/geometry/cylinder")
        if cyl is None or cyl.get("radius") is None:
            raise RobotDescriptionError(
                f"urdf: wheel link {child!r} needs a <cylinder radius=...> collision or visual "
                "geometry (the wheel radius is read from it)"
            )
        radii.append(float(cyl.get("radius")))
        origin = j.find("origin")
        xyz_text = None if origin is None else origin.get("xyz")
        xyz = [0.0, 0.0, 0.0] if xyz_text is None else [float(v) for v in xyz_text.split()]
        if abs(xyz[0]) > 1e-12 or abs(xyz[2]) > 1e-12:
            raise RobotDescriptionError(
                f"urdf: wheel joint {name!r} must sit on the axle (the body origin), got xyz={xyz}"
            )
        ys.append(xyz[1])
    if abs(radii[0] - radii[1]) > 1e-12 or radii[0] <= 0:
        raise RobotDescriptionError(f"urdf: wheel radii must be equal and > 0, got {radii}")
    coms = {}
    for link in root.findall("link"):
        origin = link.find("inertial/origin")
        xyz = origin.get("xyz") if origin is not None else None
        coms[link.get("name")] = np.array([float(v) for v in xyz.split()]) if xyz else np.zeros(3)
    return text, radii[0], abs(ys[0] - ys[1]), coms


class Robot:
    """A planar two-wheeled mobile manipulator on Pinocchio.

    Attributes:
        model, data: the Pinocchio model (root: x translation + pitch) and its data.
        R: wheel radius [m]. tread: wheel separation W [m].
        n_arm: number of arm joints; ``arm_joint_names`` their URDF names.
        n: reduced dimension, 2 + n_arm.
        S: nv x n map from reduced rates to Pinocchio's velocity.
        wheel_mass, body_mass, arm_mass, total_mass: [kg].
        l0: distance from the axle to arm joint 1 [m] (the VDIP's body length).
        wheel_effort: wheel motor torque limit, both wheels [N m]; arm_effort: per arm joint.
        lower, upper: arm position limits [rad]; velocity_limit: arm rate limits [rad/s].
        urdf_path: where the model came from.
        link_coms: each URDF link's CoM in its own frame [m].
    """

    def __init__(
        self,
        urdf_path: Path,
        urdf_text: str,
        R: float,
        tread: float,
        link_coms: dict[str, np.ndarray] | None = None,
    ):
        self.urdf_path = urdf_path
        self.link_coms = link_coms or {}
        self.R = R
        self.tread = tread
        # Root: a prismatic x joint carrying the axle frame, then the URDF on a pitch joint.
        # (Two joints rather than one composite: Pinocchio 4.1's computeCoriolisMatrix is wrong
        # for a composite root, see tests/test_model.py::test_reduced_dynamics_properties.)
        base = pin.Model()
        jx = base.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), BASE_JOINT)
        base.addJointFrame(jx)
        axle = base.addBodyFrame(AXLE_FRAME, jx, pin.SE3.Identity(), -1)
        try:
            arm = pin.buildModelFromXML(urdf_text, pin.JointModelRY(), PITCH_JOINT)
        except (RuntimeError, ValueError) as exc:
            raise RobotDescriptionError(f"urdf: Pinocchio cannot build {urdf_path}: {exc}") from exc
        self.model = pin.appendModel(base, arm, axle, pin.SE3.Identity())
        self.data = self.model.createData()
        m = self.model
        self.base_id = m.getJointId(BASE_JOINT)
        self.root_id = m.getJointId(PITCH_JOINT)
        self.wheel_ids = [m.getJointId(n) for n in WHEEL_JOINTS]
        self._find_arm()
        nv = m.nv
        self.n = 2 + self.n_arm
        self.idx_x = m.joints[self.base_id].idx_v
        self.idx_pitch = m.joints[self.root_id].idx_v
        self.idx_wheels = np.array([m.joints[j].idx_v for j in self.wheel_ids])
        self.idx_arm = np.array([m.joints[j].idx_v for j in self.arm_ids])
        S = np.zeros((nv, self.n))
        S[self.idx_x, 0] = R
        S[self.idx_pitch, 1] = 1.0
        S[self.idx_wheels, 0] = 1.0
        S[self.idx_wheels, 1] = -1.0
        S[self.idx_arm, 2 + np.arange(self.n_arm)] = 1.0
        self.S = S
        self._chart_setup()
        # Masses and geometry.
        self.wheel_mass = float(sum(m.inertias[j].mass for j in self.wheel_ids))
        self.body_mass = float(m.inertias[self.root_id].mass)
        self.arm_mass = float(sum(m.inertias[j].mass for j in self.arm_ids))
        self.total_mass = float(sum(inert.mass for inert in m.inertias))
        self.l0 = float(np.linalg.norm(m.jointPlacements[self.arm_ids[0]].translation))
        self.body_com_height = float(m.inertias[self.root_id].lever[2])
        eff = m.effortLimit
        self.wheel_effort = float(sum(eff[i] for i in self.idx_wheels))
        self.arm_effort = np.array([eff[i] for i in self.idx_arm])
        qidx = np.array([m.joints[j].idx_q for j in self.arm_ids])
        self.lower = np.array(m.lowerPositionLimit[qidx])
        self.upper = np.array(m.upperPositionLimit[qidx])
        self.velocity_limit = np.array(m.velocityLimit[self.idx_arm])
        self.ee_frame = m.getFrameId(EE_FRAME) if m.existFrame(EE_FRAME) else None
        self.symmetric = UpperToSymmetric(nv)
        self._cols = np.concatenate(([self.idx_pitch], self.idx_arm)).astype(np.int64)
        nz = np.nonzero(S)
        self._s_row, self._s_col = nz[0].astype(np.int64), nz[1].astype(np.int64)
        self._s_val = S[nz].astype(float)
        self._iq_x = m.joints[self.base_id].idx_q
        self._allocate()
        self.gravity = float(-m.gravity.linear[2])

    # ------------------------------------------------------------------ structure
    def _find_arm(self) -> None:
        m = self.model
        arm = [
            j
            for j in range(1, m.njoints)
            if m.parents[j] == self.root_id and j not in self.wheel_ids
        ]
        if len(arm) != 1:
            raise RobotDescriptionError(
                f"urdf: the body must carry exactly one arm joint besides the wheels, found "
                f"{[m.names[j] for j in arm]}"
            )
        chain = arm
        while True:
            kids = [j for j in range(1, m.njoints) if m.parents[j] == chain[-1]]
            if not kids:
                break
            if len(kids) > 1:
                raise RobotDescriptionError(
                    f"urdf: the arm must be a serial chain; joint {m.names[chain[-1]]!r} has "
                    f"children {[m.names[j] for j in kids]}"
                )
            chain.append(kids[0])
        for j in chain + self.wheel_ids:
            kind = m.joints[j].shortname()
            if kind not in ("JointModelRY", "JointModelRUBY"):
                raise RobotDescriptionError(
                    f"urdf: joint {m.names[j]!r} must be revolute about +y (axis 0 1 0) for the "
                    f"sagittal model, Pinocchio parsed it as {kind}"
                )
        self.arm_ids = chain
        self.n_arm = len(chain)
        self.arm_joint_names = [m.names[j] for j in chain]

    def _chart_setup(self) -> None:
        """Index maps from a flat chart y (one angle per DOF) to Pinocchio's q."""
        m = self.model
        sq, sv, cq, cv = [], [], [], []
        for j in range(1, m.njoints):
            jm = m.joints[j]
            if jm.nq == jm.nv:
                sq.extend(range(jm.idx_q, jm.idx_q + jm.nq))
                sv.extend(range(jm.idx_v, jm.idx_v + jm.nv))
            elif jm.nq == 2 and jm.nv == 1:
                cq.append(jm.idx_q)
                cv.append(jm.idx_v)
            else:
                raise RobotDescriptionError(f"urdf: unsupported joint type {jm.shortname()}")
        self._sq, self._sv = np.array(sq, dtype=np.int64), np.array(sv, dtype=np.int64)
        self._cq, self._cv = np.array(cq, dtype=np.int64), np.array(cv, dtype=np.int64)

    def _allocate(self) -> None:
        """Per-instance work arrays of the hot path (Pinocchio's q and v)."""
        self._qbuf = np.zeros(self.model.nq)
        self._vbuf = np.zeros(self.model.nv)

    # ------------------------------------------------------------------ coordinates
    def chart_to_q(self, y: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio configuration from a chart ``y`` (nv angles/positions, one per DOF)."""
        q = np.empty(self.model.nq) if out is None else out
        q[self._sq] = y[self._sv]
        ang = y[self._cv]
        q[self._cq] = np.cos(ang)
        q[self._cq + 1] = np.sin(ang)
        return q

    def chart_from_reduced(self, qr: np.ndarray) -> np.ndarray:
        """Chart y of the reduced configuration ``[theta_w, q0, q...]`` (x = R theta_w)."""
        return self.S @ qr

    def q_pin(self, qr: np.ndarray) -> np.ndarray:
        """Pinocchio configuration of the reduced configuration ``qr``."""
        return self.chart_to_q(self.S @ qr)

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

    def reduced(self, state: PhysicalState) -> tuple[np.ndarray, np.ndarray]:
        """Reduced coordinates of a physical state (checks the arm size)."""
        if state.n_arm != self.n_arm:
            raise RobotDescriptionError(
                f"state.q: the robot has {self.n_arm} arm joints, the state {state.n_arm}"
            )
        return state.reduced(self.R)

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, qr: np.ndarray) -> np.ndarray:
        """Reduced inertia matrix S^T M S [kg m^2] (CRBA)."""
        M = pin.crba(self.model, self.data, self.q_pin(qr))
        M = self.symmetric(M)
        return self.S.T @ M @ self.S

    def nonlinear_effects(self, qr: np.ndarray, vr: np.ndarray) -> np.ndarray:
        """Reduced Coriolis + centrifugal + gravity vector S^T h [N m] (RNEA)."""
        h = pin.nonLinearEffects(self.model, self.data, self.q_pin(qr), self.S @ vr)
        return self.S.T @ h

    def generalized_gravity(self, qr: np.ndarray) -> np.ndarray:
        """Reduced gravity vector S^T g [N m]."""
        return self.S.T @ pin.computeGeneralizedGravity(self.model, self.data, self.q_pin(qr))

    def coriolis_matrix(self, qr: np.ndarray, vr: np.ndarray) -> np.ndarray:
        """Reduced Coriolis matrix S^T C S (Christoffel form, so Mdot - 2C is skew)."""
        C = pin.computeCoriolisMatrix(self.model, self.data, self.q_pin(qr), self.S @ vr)
        return self.S.T @ C @ self.S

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
        out = self._new_cog() if out is None else out
        q, v = self._qbuf, self._vbuf
        _pin_configuration(self.S, qr, vr, self._sq, self._sv, self._cq, self._cv, q, v)
        self._fill_cog(q, vr, out)
        return out

    def _new_cog(self) -> ArmCoG:
        n1 = 1 + self.n_arm
        return ArmCoG(np.zeros(2), np.zeros(2), np.zeros((2, n1)), np.zeros(2), self.arm_mass)

    def _fill_cog(self, q: np.ndarray, vr: np.ndarray, out: ArmCoG) -> None:
        m, d, j1 = self.model, self.data, self.arm_ids[0]
        # with q, Pinocchio runs its own kinematics and leaves the subtree CoM in data.com
        Js = pin.jacobianSubtreeCenterOfMass(m, d, q, j1)
        _cog_kinematics(Js, d.com[j1], q[self._iq_x], self._cols, vr, out.J, out.pos, out.vel,
                        out.dJdq)  # fmt: skip

    def vdip(self, qr: np.ndarray, vr: np.ndarray, cog: ArmCoG | None = None) -> VDIPState:
        """The virtual double inverted pendulum of this configuration (eq. 7-11, errata)."""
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
        return RobotTerms(self, np.zeros((n, n)), np.zeros(n), self._new_cog(), None, None)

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
        q, v = self._qbuf, self._vbuf
        _pin_configuration(self.S, qr, vr, self._sq, self._sv, self._cq, self._cv, q, v)
        if dynamics:
            M = pin.crba(self.model, self.data, q)
            h = pin.nonLinearEffects(self.model, self.data, q, v)
            _reduce_dynamics(M, h, self._s_row, self._s_col, self._s_val, out.M, out.h)
        self._fill_cog(q, vr, out.cog)
        out.qr, out.vr = qr, vr
        return out

    def yaw_inertia(self, qr: np.ndarray) -> float:
        """Inertia of the whole robot about the vertical axis through the axle [kg m^2]."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self.q_pin(qr))
        axle = d.oMi[self.base_id].translation
        total = 0.0
        for j in range(1, m.njoints):
            inert = m.inertias[j]
            Rj = d.oMi[j].rotation
            c = d.oMi[j].act(inert.lever) - axle
            total += (Rj @ inert.inertia @ Rj.T)[2, 2] + inert.mass * (c[0] ** 2 + c[1] ** 2)
        return float(total)

    def with_payload(self, mass: float) -> Robot:
        """A copy of this robot with a point mass [kg] at the end-effector frame ``ee``."""
        if self.ee_frame is None:
            raise RobotDescriptionError("payload: the robot has no 'ee' frame to carry it")
        new = copy.copy(self)
        new.model = self.model.copy()
        frame = new.model.frames[self.ee_frame]
        j = frame.parentJoint
        point = pin.Inertia(mass, frame.placement.translation, np.zeros((3, 3)))
        new.model.inertias[j] = new.model.inertias[j] + point
        new.data = new.model.createData()
        new.total_mass = self.total_mass + mass
        new.arm_mass = self.arm_mass + mass
        new._allocate()
        return new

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

    def parameter_table(self) -> list[tuple[str, str, str]]:
        """(name, value, unit) rows describing the robot."""
        m = self.model
        rows = [
            ("wheel radius R", f"{self.R:.4g}", "m"),
            ("tread W", f"{self.tread:.4g}", "m"),
            ("wheels mass M (both)", f"{self.wheel_mass:.4g}", "kg"),
            (
                "wheel axle inertia (each)",
                f"{m.inertias[self.wheel_ids[0]].inertia[1, 1]:.4g}",
                "kg m^2",
            ),
            ("body mass m0", f"{self.body_mass:.4g}", "kg"),
            ("body CoM height", f"{self.body_com_height:.4g}", "m"),
            ("l0 (axle to joint 1)", f"{self.l0:.4g}", "m"),
        ]
        for k, j in enumerate(self.arm_ids, start=1):
            inert = m.inertias[j]
            nxt = self.arm_ids[k] if k < self.n_arm else None
            if nxt is not None:
                length = float(np.linalg.norm(m.jointPlacements[nxt].translation))
            elif self.ee_frame is not None:
                length = float(np.linalg.norm(m.frames[self.ee_frame].placement.translation))
            else:
                length = float("nan")
            lo, hi = np.degrees(self.lower[k - 1]), np.degrees(self.upper[k - 1])
            rows.append((f"link {k} mass / length", f"{inert.mass:.4g} / {length:.4g}", "kg / m"))
            rows.append(
                (
                    f"joint {k} limits",
                    f"[{lo:.0f}, {hi:.0f}] deg, {self.arm_effort[k - 1]:.3g}",
                    "N m",
                )
            )
        rows.append(("wheel torque limit", f"{self.wheel_effort:.4g}", "N m"))
        rows.append(("total mass", f"{self.total_mass:.6g}", "kg"))
        return rows


def load_robot(urdf: str | Path | None = None) -> Robot:
    """Load a robot description (default: the shipped paper robot ``robot/twmm.urdf``).

    Args:
        urdf: path to a URDF following the conventions of ``robot/README.md``.

    Raises:
        RobotDescriptionError: the file is missing or malformed, or lacks the body link, the two
            wheel joints, or a serial arm of revolute +y joints.
    """
    path = default_urdf_path() if urdf is None else Path(urdf)
    if not path.exists():
        raise RobotDescriptionError(f"urdf: no such file {str(path)!r}")
    text, R, tread, coms = _parse_urdf(path)
    return Robot(path, text, R, tread, coms)


def robot_from_params(params) -> Robot:
    """Build a robot from :class:`~twmm_wbc.params.RobotParams` (no file needed)."""
    import tempfile

    from .params import make_urdf

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{params.name}.urdf"
        path.write_text(make_urdf(params))
        return load_robot(path)
