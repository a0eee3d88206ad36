"""The reduction by a constant map S (``v = S x``): S by its nonzeros, ``S x``, the congruence
``S^T A S`` of a matrix, the projection ``S^T b`` of a vector, and the reduced dynamics.

With S constant, Lagrange's equations restricted to the rolling constraints are exactly
``S^T M S dx + S^T h = S^T tau``: the reduced dynamics of a robot
(:class:`~twmm_wbc.robot.robot.Robot`'s ``S``, its :class:`~twmm_wbc.robot.chart.SpatialChart`'s)
are the congruence of Pinocchio's matrices and the projection of its vectors. Each map is one
kernel (:mod:`twmm_wbc.compiled.jit`), so that the controller's hot path and a public method
compute it in one place.
"""

from __future__ import annotations

import numpy as np

from ..compiled.jit import kernel


def nonzeros(S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """S by its nonzeros: ``(idx, val)``, idx of shape (2, nnz) (rows, columns), val (nnz,)."""
    rows, cols = np.nonzero(S)
    return np.array([rows, cols], dtype=np.int64), S[rows, cols].astype(float)


@kernel
def _apply(S, x, out):
    """``out = S x`` (dense: S is a few columns wide)."""
    nv, n = S.shape
    for i in range(nv):
        acc = 0.0
        for a in range(n):
            acc += S[i, a] * x[a]
        out[i] = acc


@kernel
def _apply_nonzeros(s_idx, s_val, x, out):
    """``out = S x`` over the nonzeros (s_idx, s_val) of S (:func:`nonzeros`, row-major).

    Each row sums the same products in the same order as :func:`_apply` does (its zero
    products add nothing to a finite sum), so both give the same bits on finite values; this
    one costs the nonzeros, not the whole S.
    """
    for i in range(out.shape[0]):
        out[i] = 0.0
    for p in range(s_idx.shape[1]):
        out[s_idx[0, p]] += s_val[p] * x[s_idx[1, p]]


@kernel
def _congruence(A, s_idx, s_val, upper, out):
    """``out = S^T A S`` over the nonzeros (s_idx, s_val) of S.

    With ``upper`` only A's upper triangle is read (A symmetric, as Pinocchio's CRBA fills it).
    """
    n = out.shape[0]
    for a in range(n):
        for b in range(n):
            out[a, b] = 0.0
    nnz = s_idx.shape[1]
    for p in range(nnz):
        i = s_idx[0, p]
        a = s_idx[1, p]
        sa = s_val[p]
        for r in range(nnz):
            j = s_idx[0, r]
            aij = A[j, i] if upper and i > j else A[i, j]
            out[a, s_idx[1, r]] += sa * s_val[r] * aij


@kernel
def _project(b, s_idx, s_val, out):
    """``out = S^T b`` over the nonzeros (s_idx, s_val) of S."""
    for a in range(out.shape[0]):
        out[a] = 0.0
    for p in range(s_idx.shape[1]):
        out[s_idx[1, p]] += s_val[p] * b[s_idx[0, p]]


@kernel
def _reduce_dynamics(M, h, s_idx, s_val, Mr, hr):
    """The reduced dynamics ``Mr = S^T M S`` (M's upper triangle, as CRBA fills it) and
    ``hr = S^T h``."""
    _congruence(M, s_idx, s_val, True, Mr)
    _project(h, s_idx, s_val, hr)
