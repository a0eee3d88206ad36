"""The 3D robot's coordinates: the chart c, the independent rates nu, and their maps to Pinocchio.

Configuration (the chart, ``6 + n`` values, docs/conventions.md §9):
``c = [x, y, psi, q0, theta_r, theta_l, q1..qn]`` (x, y world [m]; angles [rad]; the wheel
angles absolute, about the axle).
Independent rates (``3 + n`` values): ``nu = [v, dpsi, dq0, dq1..dqn]`` (forward speed [m/s],
yaw rate, pitch and arm rates [rad/s]). Rolling without slip and without skid leave nothing
else free: dtheta_r = (v + W dpsi / 2) / R, dtheta_l = (v - W dpsi / 2) / R (the paper's eq. 6).

Pinocchio's velocity of the planar root is (vx, vy, wz) in the vehicle frame, so the whole
velocity is ``v_pin = S nu`` with a **constant** S: vx = v, vy = 0 (no skid), wz = dpsi, the
pitch rate, each wheel's rate relative to the body dtheta - dq0, the arm rates. Pinocchio's
acceleration is the time derivative of its velocity, so ``a_pin = S dnu`` with no S-dot term,
and the constraint forces (which do no work on any S nu) drop out of ``S^T (M a + h - tau)``:
the exact motion is ``S^T M S dnu + S^T h = S^T tau`` (tests/test_spatial_chart.py compares it
with a root whose S is not constant and needs the S-dot term).

The chart's rates are ``dc = G(psi) nu`` (:func:`config_rate`): dx = v cos psi,
dy = v sin psi, the rest linear.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..compiled.jit import kernel
from ..errors import RobotDescriptionError, TwmmInputError
from .reduction import _apply, _apply_nonzeros, nonzeros


class SpatialChart:
    """The maps between (c, nu) and Pinocchio's (q, v) of an assembled 3D model.

    Args:
        model: the assembled model (planar root first, at q and v indices 0).
        R: wheel radius [m]. W: tread, distance between the wheels [m].
        pitch, wheels, arm: joint ids (wheels as (right, left)).

    Attributes:
        S: the constant nv x n map ``v_pin = S nu``; s_idx, s_val its nonzeros.
        T: the constant nv x nc map from c to Pinocchio's chart (one value per DOF: x, y, psi,
            pitch, wheel angles relative to the body, arm).
        nc, n: sizes of c and nu. n_arm: arm joints.
        iv_pitch, iv_wheels, iv_arm: Pinocchio velocity indices.
    """

    def __init__(self, model: pin.Model, R: float, W: float, pitch: int,
                 wheels: tuple[int, int], arm: list[int]):  # fmt: skip
        root = model.joints[1]
        if root.shortname() != "JointModelPlanar" or root.idx_q != 0 or root.idx_v != 0:
            raise RobotDescriptionError("model: joint 1 must be the planar root at index 0")
        self.nq, self.nv = model.nq, model.nv
        self.R, self.W = float(R), float(W)
        self.n_arm = len(arm)
        self.nc, self.n = 6 + self.n_arm, 3 + self.n_arm
        self.iv_pitch = model.joints[pitch].idx_v
        self.iv_wheels = np.array([model.joints[j].idx_v for j in wheels], dtype=np.int64)
        self.iv_arm = np.array([model.joints[j].idx_v for j in arm], dtype=np.int64)
        S = np.zeros((self.nv, self.n))
        S[0, 0] = 1.0  # vx = v
        S[2, 1] = 1.0  # wz = dpsi
        S[self.iv_pitch, 2] = 1.0
        for k, side in enumerate((1.0, -1.0)):  # right, left (eq. 6)
            S[self.iv_wheels[k], 0] = 1.0 / R
            S[self.iv_wheels[k], 1] = side * W / (2.0 * R)
            S[self.iv_wheels[k], 2] = -1.0
        S[self.iv_arm, 3 + np.arange(self.n_arm)] = 1.0
        self.S = S
        self.s_idx, self.s_val = nonzeros(S)
        T = np.zeros((self.nv, self.nc))
        T[0, 0] = T[1, 1] = T[2, 2] = 1.0
        T[self.iv_pitch, 3] = 1.0
        for k in range(2):
            T[self.iv_wheels[k], 4 + k] = 1.0
            T[self.iv_wheels[k], 3] = -1.0
        T[self.iv_arm, 6 + np.arange(self.n_arm)] = 1.0
        self.T = T
        lin, rot = [], []
        for j in range(2, model.njoints):
            jm = model.joints[j]
            if jm.nq == jm.nv == 1:
                lin.append((jm.idx_q, jm.idx_v))
            elif jm.nq == 2 and jm.nv == 1:
                rot.append((jm.idx_q, jm.idx_v))
            else:
                raise RobotDescriptionError(
                    f"model: joint {model.names[j]!r} ({jm.shortname()}) is not one angle"
                )
        self.lin, self.rot = _columns(lin), _columns(rot)
        self._y = np.zeros(self.nv)

    def check(self, c, nu=None) -> tuple[np.ndarray, np.ndarray | None]:
        """``c`` (and ``nu``) as float vectors of the right sizes; errors name them."""
        c = _vector("c", c, self.nc)
        return c, (None if nu is None else _vector("nu", nu, self.n))

    def q(self, c: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio's configuration of the chart ``c`` (into ``out`` if given)."""
        out = np.empty(self.nq) if out is None else out
        pin_configuration(self.T, c, self.lin, self.rot, self._y, out)
        return out

    def v(self, nu: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio's velocity ``S nu``."""
        out = np.empty(self.nv) if out is None else out
        _apply_nonzeros(self.s_idx, self.s_val, nu, out)
        return out

    def rate(self, c: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """The chart's rate ``dc = G(psi) nu``."""
        out = np.empty(self.nc)
        config_rate(c, nu, self.R, self.W, out)
        return out


def _vector(name: str, value, size: int) -> np.ndarray:
    """``value`` as a finite float vector of ``size``; errors name ``name``."""
    if not (type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (size,)):
        value = np.ascontiguousarray(value, dtype=np.float64)
        if value.shape != (size,):
            raise TwmmInputError(
                f"{name}: expected {size} values, got an array of shape {value.shape}"
            )
    if not np.isfinite(value).all():
        raise TwmmInputError(f"{name}: values must be finite, got {value.tolist()}")
    return value


@kernel
def pin_configuration(T, c, lin, rot, y, q):
    """Pinocchio's q of the chart c: y = T c, the planar root's (x, y, cos psi, sin psi), then
    each other joint's angle (or its cos, sin)."""
    _apply(T, c, y)
    q[0] = y[0]
    q[1] = y[1]
    q[2] = math.cos(y[2])
    q[3] = math.sin(y[2])
    _chart_to_q(y, lin, rot, q)


@kernel
def config_rate(c, nu, R, W, out):
    """dc = G(psi) nu: the chart's rate [m/s, rad/s] from the independent rates (eq. 5-6)."""
    v = nu[0]
    dpsi = nu[1]
    out[0] = v * math.cos(c[2])
    out[1] = v * math.sin(c[2])
    out[2] = dpsi
    out[3] = nu[2]
    out[4] = (v + 0.5 * W * dpsi) / R
    out[5] = (v - 0.5 * W * dpsi) / R
    for k in range(3, nu.shape[0]):
        out[3 + k] = nu[k]


def _columns(pairs: list[tuple[int, int]]) -> np.ndarray:
    """Index pairs as the columns of a contiguous (2, k) int64 array."""
    return np.ascontiguousarray(np.array(pairs, dtype=np.int64).reshape(-1, 2).T)


@kernel
def _chart_to_q(y, lin, rot, q):
    """Pinocchio's q of the chart y through the maps of :func:`index_maps`."""
    for k in range(lin.shape[1]):
        q[lin[0, k]] = y[lin[1, k]]
    for k in range(rot.shape[1]):
        q[rot[0, k]] = math.cos(y[rot[1, k]])
        q[rot[0, k] + 1] = math.sin(y[rot[1, k]])
