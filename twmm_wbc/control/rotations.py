"""Rotations for the end-effector task: input forms, the log map and slerp.

The conversions are Pinocchio's (``Quaternion``, ``rpy.rpyToMatrix``, ``exp3``); the log map is
a compiled kernel because the task calls it every tick (tests check it against ``pin.log3``).

Quaternions are (w, x, y, z) throughout (scalar first, as Pinocchio's ``Quaternion``
constructor takes them); roll-pitch-yaw angles are R = Rz(yaw) Ry(pitch) Rx(roll).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..compiled.jit import kernel
from ..errors import TwmmInputError
from ..validation import as_vector


def quaternion_matrix(quat) -> np.ndarray:
    """The rotation matrix of the quaternion ``quat`` = (w, x, y, z) (normalized here)."""
    w, x, y, z = np.asarray(quat, dtype=float)
    return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) of the angles [rad] (Pinocchio's ``rpyToMatrix``)."""
    return pin.rpy.rpyToMatrix(float(roll), float(pitch), float(yaw))


def yaw_matrix(psi: float) -> np.ndarray:
    """Rz(psi) of the heading ``psi`` [rad]: the vehicle frame's axes in the world's."""
    return rpy_matrix(0.0, 0.0, psi)


def as_rotation(name: str, value) -> np.ndarray:
    """A rotation matrix from ``value``: a 3 x 3 rotation matrix or a quaternion (w, x, y, z).

    Raises:
        TwmmInputError: naming ``name`` for another shape, non-finite values, a zero
            quaternion or a matrix that is not a rotation (R^T R = I, det 1, to 1e-6).
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TwmmInputError(f"{name}: expected a 3 x 3 rotation matrix or a quaternion "
                             f"(w, x, y, z), got {value!r}") from exc  # fmt: skip
    if arr.shape == (4,):
        q = as_vector(name, arr, 4)
        if not np.linalg.norm(q) > 1e-9:
            raise TwmmInputError(f"{name}: a quaternion (w, x, y, z) must not be zero")
        return quaternion_matrix(q)
    if arr.shape != (3, 3):
        raise TwmmInputError(f"{name}: expected a 3 x 3 rotation matrix or a quaternion "
                             f"(w, x, y, z), got an array of shape {arr.shape}")  # fmt: skip
    if not np.all(np.isfinite(arr)):
        raise TwmmInputError(f"{name}: values must be finite")
    if not (np.allclose(arr.T @ arr, np.eye(3), atol=1e-6) and np.linalg.det(arr) > 0.0):
        raise TwmmInputError(f"{name}: not a rotation matrix (R^T R = I and det R = 1)")
    return arr.copy()


@kernel
def rotation_log(E, out):
    """The rotation vector ``out`` [rad] of the rotation matrix ``E`` (its log map:
    angle in [0, pi] times the unit axis)."""
    a0 = 0.5 * (E[2, 1] - E[1, 2])
    a1 = 0.5 * (E[0, 2] - E[2, 0])
    a2 = 0.5 * (E[1, 0] - E[0, 1])
    s = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)  # sin(angle)
    c = 0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0)  # cos(angle)
    th = math.atan2(s, c)
    if c > -0.99:  # away from pi: angle / sin(angle) (its series near 0)
        f = th / s if s > 1e-8 else 1.0 + th * th / 6.0
        out[0], out[1], out[2] = f * a0, f * a1, f * a2
        return
    # near pi: the axis from the diagonal, E = c I + (1 - c) u u^T + s [u]x
    d = 1.0 - c
    u0 = math.sqrt(max((E[0, 0] - c) / d, 0.0))
    u1 = math.sqrt(max((E[1, 1] - c) / d, 0.0))
    u2 = math.sqrt(max((E[2, 2] - c) / d, 0.0))
    if u0 >= u1 and u0 >= u2:  # signs from the symmetric part, the largest entry positive
        u1 = math.copysign(u1, E[0, 1] + E[1, 0])
        u2 = math.copysign(u2, E[0, 2] + E[2, 0])
        sg = a0
        lead = u0
    elif u1 >= u2:
        u0 = math.copysign(u0, E[0, 1] + E[1, 0])
        u2 = math.copysign(u2, E[1, 2] + E[2, 1])
        sg = a1
        lead = u1
    else:
        u0 = math.copysign(u0, E[0, 2] + E[2, 0])
        u1 = math.copysign(u1, E[1, 2] + E[2, 1])
        sg = a2
        lead = u2
    if sg < 0.0 and lead > 0.0:  # the skew part's sign picks the axis against -axis
        u0, u1, u2 = -u0, -u1, -u2
    n = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    out[0], out[1], out[2] = th * u0 / n, th * u1 / n, th * u2 / n


def slerp(q0: np.ndarray, q1: np.ndarray, k: float, dk: float = 0.0,
          ddk: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Spherical interpolation from the rotation matrix ``q0`` to ``q1`` by the blend ``k``
    (with its rates ``dk`` [1/s], ``ddk`` [1/s^2]), the short way round.

    Returns:
        The rotation matrix, its angular velocity [rad/s] and acceleration [rad/s^2] (in the
        frame both are given in): R = exp(k phi) q0 with phi = log(q1 q0^T), so
        omega = dk phi and alpha = ddk phi.
    """
    phi = np.empty(3)
    rotation_log(q1 @ q0.T, phi)
    return exp_map(k * phi) @ q0, dk * phi, ddk * phi


def exp_map(phi: np.ndarray) -> np.ndarray:
    """The rotation matrix of the rotation vector ``phi`` [rad] (Pinocchio's ``exp3``)."""
    return pin.exp3(np.asarray(phi, dtype=float))


__all__ = ["as_rotation", "exp_map", "quaternion_matrix", "rotation_log", "rpy_matrix", "slerp",
           "yaw_matrix"]  # fmt: skip
