"""The inertial estimator's compiled steps: its two window gates (the pitch acceleration's
tracked noise, the arm accelerations' steadiness) and its weighted least-squares update in
information form (:class:`~twmm_wbc.control.inertial_estimation.SpatialInertialRLS`)."""

from __future__ import annotations

import math

from ..compiled.ee_kernels import cholesky, cholesky_back
from ..compiled.jit import kernel

__all__: list[str] = []


@kernel
def _track_noise(ar, ar_prev, i, var, alpha):  # pragma: no cover - compiled
    """var[0], the variance of the mean acceleration ``ar[i]`` [rad^2/s^4] (half the mean
    square change between windows), moves towards this window's by ``alpha`` (a finite
    change only)."""
    d = ar[i] - ar_prev[i]
    if math.isfinite(d):
        var[0] += alpha * (0.5 * d * d - var[0])


@kernel
def _steady(ar, ar_prev, start, change, floor, k, alpha):  # pragma: no cover - compiled
    """Whether the mean arm accelerations ``ar[start:]`` [rad/s^2] changed from the previous
    window's by at most max(floor, k change[0]); then change[0], the recent typical change,
    moves towards this one by ``alpha``."""
    d = 0.0
    for i in range(start, ar.shape[0]):
        d = max(d, abs(ar[i] - ar_prev[i]))
    ok = d <= max(floor, k * change[0])
    change[0] += alpha * (d - change[0])
    return ok


@kernel
def _rls_update(lam, b, lam0, phi, w, u, s2, y, f, theta0, hold, L, e, Ak, Lk, bk, P,
                theta):  # fmt: skip  # pragma: no cover - compiled
    """One weighted least-squares update with forgetting ``f`` in information form, in
    place: lam <- f lam + phi^T W phi + (1 - f) lam0, b <- f b + phi^T W y, with W the
    inverse of the measurement's covariance diag(1 / w) + s2 u u^T (an error along ``u`` of
    variance ``s2``: Sherman-Morrison, W = D - k D u u^T D, D = diag(w); s2 = 0: W = D);
    then P = lam^-1 and theta = P b, or, when theta[hold] < 0, the least squares with it held
    at 0 (P stays the full problem's, theta NaN when that one is not positive definite).
    Scratch: L (lam's shape), e (theta's), Ak, Lk (one row and column fewer), bk (one fewer).

    Returns:
        (the largest |y - phi theta0| [N m], whether lam was positive definite: else P and
        theta are not written).
    """
    rows, npar = phi.shape
    res = 0.0
    for r in range(rows):
        s = y[r]
        for j in range(npar):
            s -= phi[r, j] * theta0[j]
        res = max(res, abs(s))
    udu = 0.0
    udy = 0.0
    for r in range(rows):
        udu += u[r] * w[r] * u[r]
        udy += u[r] * w[r] * y[r]
    k = s2 / (1.0 + s2 * udu)
    for i in range(npar):  # e: phi^T D u
        s = 0.0
        for r in range(rows):
            s += phi[r, i] * w[r] * u[r]
        e[i] = s
    for i in range(npar):
        for j in range(npar):
            s = 0.0
            for r in range(rows):
                s += phi[r, i] * w[r] * phi[r, j]
            lam[i, j] = f * lam[i, j] + (s - k * e[i] * e[j]) + (1.0 - f) * lam0[i, j]
        s = 0.0
        for r in range(rows):
            s += phi[r, i] * w[r] * y[r]
        b[i] = f * b[i] + (s - k * e[i] * udy)
    if not cholesky(lam, L):
        return res, False
    for j in range(npar):  # P's row j: lam^-1 e_j (its column j: lam is symmetric)
        for i in range(npar):
            e[i] = 0.0
        e[j] = 1.0
        cholesky_back(L, e, P[j])
    for i in range(npar):
        s = 0.0
        for j in range(npar):
            s += P[i, j] * b[j]
        theta[i] = s
    if theta[hold] < 0.0:  # the problem without the parameter ``hold``
        for i in range(npar - 1):
            ii = i + (i >= hold)
            bk[i] = b[ii]
            for j in range(npar - 1):
                Ak[i, j] = lam[ii, j + (j >= hold)]
        if cholesky(Ak, Lk):
            cholesky_back(Lk, bk, e)
            for i in range(npar):
                theta[i] = 0.0 if i == hold else e[i - (i > hold)]
        else:
            for i in range(npar):
                theta[i] = math.nan
    return res, True
