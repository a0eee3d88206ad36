"""Plain NumPy formulas the compiled kernels are checked against (test oracles only).

The package computes each quantity once, in its kernel; these are the textbook forms.
"""

from __future__ import annotations

import math

import numpy as np


def weighted_pinv(J: np.ndarray, w_inv: np.ndarray) -> np.ndarray:
    """J+ = W^-1 J^T (J W^-1 J^T)^-1 (eq. 47) of a 2 x n Jacobian, W^-1 = diag(w_inv)."""
    Winv = np.diag(w_inv)
    return Winv @ J.T @ np.linalg.inv(J @ Winv @ J.T)


def manipulability(J: np.ndarray) -> float:
    """V = sqrt(det(J J^T)) (eq. 54) [m/rad]."""
    return math.sqrt(max(np.linalg.det(J @ J.T), 0.0))


def manipulability_gradient(J: np.ndarray, H: np.ndarray) -> np.ndarray:
    """dV/dq from the CoG Hessian ``H[j, k] = d J[:, j] / d q_k`` (shape (n, n, 2)):
    dV/dq_k = V/2 tr(A^-1 dA/dq_k) with A = J J^T, i.e. V sum_j (A^-1 J)[:, j] . H[j, k]."""
    A = J @ J.T
    V = math.sqrt(np.linalg.det(A))
    return V * np.einsum("aj,jka->k", np.linalg.solve(A, J), H)
