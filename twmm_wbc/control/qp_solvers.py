"""The QP's fast path (``qp_fast``): one solver per backend, set up once and kept across ticks.

Each class solves the limited CoG task of :class:`~twmm_wbc.control.cog_qp.JointLimitQP`
(minimise 1/2 x^T P x + q^T x with the m task rows as equalities, the arm's bounds and the pitch's
symmetric bound) without qpsolvers' per-call setup: a persistent ``osqp.OSQP`` updated in place
with warm start, or DAQP / ProxQP called directly on preallocated dense arrays. ``solve``
returns the solution, or None when the backend does not report it solved (the task then takes
its documented fallback). A backend's package is imported only when its solver is built.
"""

from __future__ import annotations

import numpy as np

#: The backends that have a fast path.
FAST_BACKENDS = ("osqp", "daqp", "proxqp")
#: The value that stands for an absent bound [rad/s^2] (here and in
# :mod:`twmm_wbc.control.cog_qp`).
BIG = 1e6


class _OSQPFast:
    """A persistent OSQP problem with the sparsity of [J; I_arm] fixed at setup (m task rows)."""

    def __init__(self, P: np.ndarray, n1: int, eps: float, pitch_bound: float, m: int = 2):
        self.pitch_bound = pitch_bound
        import osqp
        from scipy import sparse

        n = n1 - 1
        self.n1 = n1
        self.m = m
        A = np.zeros((m + 1 + n, n1))
        A[:m] = 1.0  # dense J pattern (values updated every tick)
        A[m : m + n, 1:] = np.eye(n)
        A[m + n, 0] = 1.0  # the passive pitch's bound
        self.A_csc = sparse.csc_matrix(A)
        # order of the CSC data: column-major over the pattern; J entries are rows 0..m-1
        self._j_pos = []
        indptr, indices = self.A_csc.indptr, self.A_csc.indices
        for col in range(n1):
            for k in range(indptr[col], indptr[col + 1]):
                if indices[k] < m:
                    self._j_pos.append((k, indices[k], col))
        self.Ax = self.A_csc.data.copy()
        self.prob = osqp.OSQP()
        self.prob.setup(
            sparse.csc_matrix(np.triu(P)),
            np.zeros(n1),
            self.A_csc,
            -BIG * np.ones(m + 1 + n),
            BIG * np.ones(m + 1 + n),
            eps_abs=eps,
            eps_rel=eps,
            polishing=True,
            warm_starting=True,
            verbose=False,
            max_iter=20000,
        )
        self._l = np.empty(m + 1 + n)
        self._u = np.empty(m + 1 + n)

    def solve(self, q, J, b, lb, ub):
        m = self.m
        for k, r, c in self._j_pos:
            self.Ax[k] = J[r, c]
        self._l[:m] = b
        self._u[:m] = b
        self._l[m : m + len(lb)] = lb
        self._u[m : m + len(lb)] = ub
        self._l[m + len(lb) :] = -self.pitch_bound
        self._u[m + len(lb) :] = self.pitch_bound
        self.prob.update(q=q, l=self._l, u=self._u, Ax=self.Ax)
        res = self.prob.solve(raise_error=False)
        if res.info.status_val not in (1, 2):  # solved, solved inaccurate
            return None
        return res.x


class _DAQPFast:
    """DAQP called directly on preallocated dense arrays (bounds first, then the m J rows)."""

    def __init__(self, P: np.ndarray, n1: int, eps: float, pitch_bound: float, m: int = 2):
        self.pitch_bound = pitch_bound
        import daqp

        self.daqp = daqp
        self.P = np.ascontiguousarray(P)
        n = n1 - 1
        self.A = np.zeros((m, n1))
        self.bu = np.empty(n1 + m)
        self.bl = np.empty(n1 + m)
        self.sense = np.zeros(n1 + m, dtype=np.int32)
        self.sense[n1:] = 5  # the task rows are equalities
        self.n = n

    def solve(self, q, J, b, lb, ub):
        self.A[:] = J
        self.bu[0], self.bl[0] = self.pitch_bound, -self.pitch_bound
        self.bu[1 : self.n + 1] = ub
        self.bl[1 : self.n + 1] = lb
        self.bu[self.n + 1 :] = b
        self.bl[self.n + 1 :] = b
        x, _, flag, _ = self.daqp.solve(self.P, q, self.A, self.bu, self.bl, self.sense)
        return x if flag >= 1 else None


class _ProxQPFast:
    """A ProxQP dense solver with box constraints (m equality rows), initialised once and
    updated."""

    def __init__(self, P: np.ndarray, n1: int, eps: float, pitch_bound: float, m: int = 2):
        self.pitch_bound = pitch_bound
        import proxsuite

        self.qp = proxsuite.proxqp.dense.QP(n1, m, 0, True)
        self._solved = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        self.qp.settings.eps_abs = eps
        self.qp.settings.verbose = False
        self.P = P
        self.n1 = n1
        self._lb = np.empty(n1)
        self._ub = np.empty(n1)
        self._init = False

    def solve(self, q, J, b, lb, ub):
        self._lb[0], self._ub[0] = -self.pitch_bound, self.pitch_bound
        self._lb[1:], self._ub[1:] = lb, ub
        if not self._init:
            self.qp.init(self.P, q, J, b, None, None, None, self._lb, self._ub)
            self._init = True
        else:
            self.qp.update(None, q, J, b, None, None, None, self._lb, self._ub)
        self.qp.solve()
        if self.qp.results.info.status != self._solved:
            return None
        return self.qp.results.x


#: The fast solver of each backend of :data:`FAST_BACKENDS`, by name.
FAST_SOLVERS = {"osqp": _OSQPFast, "daqp": _DAQPFast, "proxqp": _ProxQPFast}
