"""The planar model's Pinocchio model and its reduced coordinates (the sagittal plant's model).

The URDF describes the physical robot with the body as its root link (origin on the wheel axle).
Pinocchio needs a root joint, so :func:`assemble` adds a floating-pitch root: a prismatic joint
``base_x`` along world x (the axle position) carrying the frame ``axle``, and on it a revolute
joint ``pitch`` about +y (the passive pitch q0) that carries the URDF's body. The wheels are
children of the body, so a wheel joint measures the angle of the wheel *relative to the body*,
phi = theta_w - q0, and the motor torque acts on that joint; Pinocchio then accounts for the
reaction on the body by itself. :func:`find_arm` then checks, on the model Pinocchio built, the
rules only the kinematic tree can tell: the body carries one serial arm besides the wheels, and
every joint of the sagittal model turns about +y.

Rolling without slip (x = R theta_w) removes one coordinate of the floating-pitch model: the
reduced coordinates are the paper's ``qr = [theta_w, q0, q1..qn]`` (eq. 1). The constant
nv x n matrix S (:class:`Chart`) takes them to the model's chart ``y = S qr`` (one angle or
position per degree of freedom: axle x, pitch, wheel angles relative to the body, arm angles)
and the rates ``v = S vr``; the reduced dynamics are the congruence ``S^T M S`` and the
projection ``S^T h`` (:mod:`twmm_wbc.robot.reduction`). Each map is one kernel
(:mod:`twmm_wbc.compiled.jit`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from twmm_wbc.compiled.jit import kernel
from twmm_wbc.errors import RobotDescriptionError, TwmmInputError
from twmm_wbc.robot.assembly import serial_chain
from twmm_wbc.robot.chart import _chart_to_q, _columns
from twmm_wbc.robot.description import WHEEL_JOINTS
from twmm_wbc.robot.reduction import _apply, _congruence, _project, nonzeros

#: The root's prismatic joint along world x (the axle position x).
BASE_JOINT = "base_x"
#: The root's revolute joint about +y (the passive pitch q0), parent of the URDF's body.
PITCH_JOINT = "pitch"
#: The frame on ``base_x`` that the URDF's body hangs from (the vehicle frame's origin).
AXLE_FRAME = "axle"

#: Pinocchio's names of a revolute joint about +y (plain, and continuous: unbounded).
_REVOLUTE_Y = ("JointModelRY", "JointModelRUBY")


@dataclass
class Joints:
    """The joint ids of the assembled model that the reduced coordinates are made of.

    Attributes:
        base: the ``base_x`` joint. pitch: the ``pitch`` joint (it carries the body).
        wheels: the two wheel joints, in the order of ``WHEEL_JOINTS``.
        arm: the arm's joints from the body outwards.
    """

    base: int
    pitch: int
    wheels: list[int]
    arm: list[int]


def assemble(urdf_text: str, source: str) -> tuple[pin.Model, Joints]:
    """Build the Pinocchio model of a checked URDF on the floating-pitch root.

    Args:
        urdf_text: the URDF, already checked by :mod:`twmm_wbc.robot.description`.
        source: what to call it in error messages.

    Returns:
        The model and its joint ids.

    Raises:
        RobotDescriptionError: Pinocchio cannot read the URDF, or the arm breaks a rule of
            :func:`find_arm`.
    """
    # Two joints rather than one composite: Pinocchio 4.1's computeCoriolisMatrix is wrong for
    # a composite root (tests/test_model.py::test_reduced_dynamics_properties checks Mdot - 2C).
    base = pin.Model()
    jx = base.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), BASE_JOINT)
    base.addJointFrame(jx)
    axle = base.addBodyFrame(AXLE_FRAME, jx, pin.SE3.Identity(), -1)
    try:
        body = pin.buildModelFromXML(urdf_text, pin.JointModelRY(), PITCH_JOINT)
    except (RuntimeError, ValueError) as exc:
        raise RobotDescriptionError(f"urdf: Pinocchio cannot build {source}: {exc}") from exc
    model = pin.appendModel(base, body, axle, pin.SE3.Identity())
    pitch = model.getJointId(PITCH_JOINT)
    wheels = [model.getJointId(n) for n in WHEEL_JOINTS]
    arm = find_arm(model, pitch, wheels)
    return model, Joints(model.getJointId(BASE_JOINT), pitch, wheels, arm)


def find_arm(model: pin.Model, body: int, wheels: list[int]) -> list[int]:
    """The arm's joint ids from the body outwards, checking the arm's rules.

    Args:
        model: the assembled model.
        body: the joint carrying the body (``pitch``).
        wheels: the wheel joints.

    Raises:
        RobotDescriptionError: the body carries no or several joints besides the wheels, a joint
            of the arm has several children, or a wheel or arm joint is not revolute about +y.
    """
    m = model
    chain = serial_chain(m, body, wheels, "urdf")
    for j in chain + wheels:
        kind = m.joints[j].shortname()
        if kind not in _REVOLUTE_Y:
            raise RobotDescriptionError(
                f"urdf: joint {m.names[j]!r} must be revolute about +y (axis 0 1 0) for the "
                f"sagittal model, Pinocchio parsed it as {kind}"
            )
    return chain


class Chart:
    """The reduced coordinates of an assembled model: S, the chart's index maps, and the maps
    they give (each through its kernel).

    Attributes:
        S: the nv x n map ``v = S vr`` (:func:`reduced_map`).
        nq, nv, n: Pinocchio's configuration and velocity sizes, the reduced size.
        lin, rot: the chart's index maps (:func:`index_maps`).
        s_idx, s_val: S by its nonzeros (:func:`nonzeros`).
    """

    def __init__(
        self,
        model: pin.Model,
        R: float,
        idx_x: int,
        idx_pitch: int,
        idx_wheels: np.ndarray,
        idx_arm: np.ndarray,
    ):
        self.nq, self.nv = model.nq, model.nv
        self.S = reduced_map(model.nv, R, idx_x, idx_pitch, idx_wheels, idx_arm)
        self.n = self.S.shape[1]
        self.lin, self.rot = index_maps(model)
        self.s_idx, self.s_val = nonzeros(self.S)

    def to_q(self, y: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio's q of a chart ``y`` [m, rad] (nv values), into ``out`` (nq) if given."""
        q = np.empty(self.nq) if out is None else out
        if q.shape != (self.nq,) or q.dtype != np.float64:
            raise TwmmInputError(f"out: expected {self.nq} floats, got {q.dtype} {q.shape}")
        _chart_to_q(float_vector("y", y, self.nv), self.lin, self.rot, q)
        return q

    def q(self, qr: np.ndarray) -> np.ndarray:
        """Pinocchio's q of a reduced configuration."""
        q = np.empty(self.nq)
        _pin_configuration(self.S, float_vector("qr", qr, self.n), self.lin, self.rot, q)
        return q

    def qv(self, qr: np.ndarray, vr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio's q and v = S vr of a reduced state."""
        q, v = np.empty(self.nq), np.empty(self.nv)
        qr, vr = float_vector("qr", qr, self.n), float_vector("vr", vr, self.n)
        _pin_state(self.S, qr, vr, self.lin, self.rot, q, v)
        return q, v

    def congruence(self, A: np.ndarray, upper: bool) -> np.ndarray:
        """``S^T A S`` of an nv x nv matrix; with ``upper`` only its upper triangle is read."""
        if A.shape != (self.nv, self.nv):
            raise TwmmInputError(f"A: expected {self.nv} x {self.nv}, got shape {A.shape}")
        out = np.empty((self.n, self.n))
        _congruence(A, self.s_idx, self.s_val, upper, out)
        return out

    def project(self, b: np.ndarray) -> np.ndarray:
        """``S^T b`` of an nv vector."""
        out = np.empty(self.n)
        _project(float_vector("b", b, self.nv), self.s_idx, self.s_val, out)
        return out


def float_vector(name: str, value, size: int) -> np.ndarray:
    """``value`` as a contiguous float vector of ``size`` (the kernels need exact shapes).

    Unlike :func:`~twmm_wbc.validation.as_vector` this lets NaN through (a logged fall, say).

    Raises:
        TwmmInputError: naming ``name`` when the shape is wrong.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (size,):
        return value
    arr = np.ascontiguousarray(value, dtype=np.float64)
    if arr.shape != (size,):
        raise TwmmInputError(f"{name}: expected {size} values, got an array of shape {arr.shape}")
    return arr


def reduced_map(
    nv: int,
    R: float,
    idx_x: int,
    idx_pitch: int,
    idx_wheels: np.ndarray,
    idx_arm: np.ndarray,
) -> np.ndarray:
    """The nv x n matrix S with ``v = S vr`` (eq. 1 with x = R theta_w).

    Args:
        nv: Pinocchio's velocity dimension.
        R: wheel radius [m].
        idx_x, idx_pitch, idx_wheels, idx_arm: velocity indices of the axle x, the pitch, the
            wheel joints (relative to the body: phi = theta_w - q0) and the arm joints.
    """
    n_arm = len(idx_arm)
    S = np.zeros((nv, 2 + n_arm))
    S[idx_x, 0] = R
    S[idx_pitch, 1] = 1.0
    S[idx_wheels, 0] = 1.0
    S[idx_wheels, 1] = -1.0
    S[idx_arm, 2 + np.arange(n_arm)] = 1.0
    return S


def index_maps(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    """Index maps from a chart y (one angle or position per DOF) to Pinocchio's q.

    Returns:
        ``(lin, rot)``, each of shape (2, k): ``lin[:, k] = (i_q, i_v)`` for a joint whose q is
        its chart value (nq == nv); ``rot[:, k] = (i_q, i_v)`` for a joint whose q is the pair
        (cos, sin) of its chart angle at ``q[i_q], q[i_q + 1]`` (a continuous joint).

    Raises:
        RobotDescriptionError: a joint is neither.
    """
    lin, rot = [], []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nq == jm.nv:
            lin += [(jm.idx_q + k, jm.idx_v + k) for k in range(jm.nq)]
        elif jm.nq == 2 and jm.nv == 1:
            rot.append((jm.idx_q, jm.idx_v))
        else:
            raise RobotDescriptionError(f"urdf: unsupported joint type {jm.shortname()}")
    return _columns(lin), _columns(rot)


class UpperToSymmetric:
    """Fill the strict lower triangle of a square matrix from its upper one, in place.

    Pinocchio's CRBA and computeMinverse fill only the upper triangle; precomputed indices make
    this ~10x cheaper than ``np.triu(A) + np.triu(A, 1).T``. (The planar model's reductions
    read the upper triangle directly; this fills the full model's.)
    """

    def __init__(self, n: int):
        self.lower = np.tril_indices(n, -1)
        self.upper = (self.lower[1], self.lower[0])

    def __call__(self, A: np.ndarray) -> np.ndarray:
        A[self.lower] = A[self.upper]
        return A


# ---------------------------------------------------------------------- kernels
@kernel
def _pin_configuration(S, qr, lin, rot, q):
    """Pinocchio's q of the reduced configuration: the chart y = S qr, then its q."""
    y = np.empty(S.shape[0])
    _apply(S, qr, y)
    _chart_to_q(y, lin, rot, q)


@kernel
def _pin_configurations(S, qr, lin, rot, q):  # pragma: no cover - compiled
    """Pinocchio's q of each reduced configuration (rows of ``qr``) into the rows of ``q``."""
    for i in range(qr.shape[0]):
        _pin_configuration(S, qr[i], lin, rot, q[i])


@kernel
def _pin_state(S, qr, vr, lin, rot, q, v):
    """Pinocchio's q and v = S vr of the reduced state."""
    _pin_configuration(S, qr, lin, rot, q)
    _apply(S, vr, v)
