"""The 3D plant's hot path: its RK4 with each stage's arithmetic in one compiled kernel.

:class:`~.nonholonomic_rk4.NonholonomicRK4` calls the dynamics as any callable, and a stage
then costs five calls of small kernels and two of Pinocchio. On arrays of a few numbers a call
of a compiled kernel costs more in passing its arrays than in its arithmetic, so
:class:`FusedRK4` keeps every array of a step in one packed buffer: a stage is CRBA, RNEA and
one kernel that solves the reduced dynamics, takes the RK4 stage, and leaves the next stage's
Pinocchio configuration, velocity and torque ready. The arithmetic is the same as
:class:`~.nonholonomic_rk4.NonholonomicRK4` with :meth:`.SpatialDynamics.free_acceleration`
(tests/test_spatial_stepper.py compares them), which stays the path with external forces.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from twmm_wbc.chart import _apply
from twmm_wbc.jit import kernel
from twmm_wbc.spatial_chart import config_rate

from .contact import free_flyer_state
from .integrator import with_friction
from .nonholonomic_rk4 import NonholonomicRK4
from .spatial_dynamics import SpatialDynamics, pin_state, solve_reduced

#: Stage kinds of :func:`_fused_stage`: the first stage, a middle one (weight 2), the last.
FIRST, MIDDLE, LAST = 0, 1, 2


@kernel
def _unpack(f, ib, o):
    """The views of the packed buffers (the layout of :meth:`FusedRK4._pack`)."""
    nc, n, nv, nq, nlin, nrot, nnz, nang = o[0], o[1], o[2], o[3], o[4], o[5], o[6], o[7]
    ffnq, ffnv = o[8], o[9]
    p = o[10:]
    c = f[p[0] : p[0] + nc]
    nu = f[p[1] : p[1] + n]
    cs = f[p[2] : p[2] + nc]
    nus = f[p[3] : p[3] + n]
    acc_c = f[p[4] : p[4] + nc]
    acc_nu = f[p[5] : p[5] + n]
    dc = f[p[6] : p[6] + nc]
    a = f[p[7] : p[7] + n]
    tau0 = f[p[8] : p[8] + n]
    tau = f[p[9] : p[9] + n]
    Mr = f[p[10] : p[10] + n * n].reshape((n, n))
    hr = f[p[11] : p[11] + n]
    D = f[p[12] : p[12] + n * n].reshape((n, n))
    T = f[p[13] : p[13] + nv * nc].reshape((nv, nc))
    S = f[p[14] : p[14] + nv * n].reshape((nv, n))
    s_val = f[p[15] : p[15] + nnz]
    y = f[p[16] : p[16] + nv]
    q = f[p[17] : p[17] + nq]
    v = f[p[18] : p[18] + nv]
    c0 = f[p[19] : p[19] + nc]
    nu0 = f[p[20] : p[20] + n]
    a0 = f[p[21] : p[21] + n]
    RW = f[p[22] : p[22] + 2]
    ap = f[p[23] : p[23] + nv]
    ffq = f[p[24] : p[24] + ffnq]
    ffv = f[p[25] : p[25] + ffnv]
    ffa = f[p[26] : p[26] + ffnv]
    lin = ib[p[27] : p[27] + 2 * nlin].reshape((2, nlin))
    rot = ib[p[28] : p[28] + 2 * nrot].reshape((2, nrot))
    s_idx = ib[p[29] : p[29] + 2 * nnz].reshape((2, nnz))
    angular = ib[p[30] : p[30] + nang]
    return (c, nu, cs, nus, acc_c, acc_nu, dc, a, tau0, tau, Mr, hr, D, T, S, s_val, y, q, v,
            c0, nu0, a0, RW, lin, rot, s_idx, angular, ap, ffq, ffv, ffa)  # fmt: skip


@kernel
def _begin(f, ib, o):
    """Ready the first stage: the torque tau0 + D nu and Pinocchio's q, v of (c, nu)."""
    u = _unpack(f, ib, o)
    c, nu, tau0, tau, D = u[0], u[1], u[8], u[9], u[12]
    T, S, y, q, v, lin, rot = u[13], u[14], u[16], u[17], u[18], u[23], u[24]
    with_friction(tau0, D, nu, tau)
    pin_state(T, S, c, nu, lin, rot, y, q, v)


@kernel
def _fused_stage(M, h, f, ib, o, kind, hs, h6, keep):
    """One RK4 stage from Pinocchio's M (upper triangle) and h of the stage state.

    Solves S^T M S a = tau - S^T h (``FIRST`` first sets tau = tau0 + D nu: the held torque
    may be new), then: ``FIRST`` starts the sums with the step's start state (kept in c0,
    nu0, a0 when ``keep``, with the free-flyer twin's q, v, a of that motion for the ground
    forces, :func:`~.contact.free_flyer_state`), ``MIDDLE`` adds with weight 2 — both move the stage
    state to (c, nu) + hs (dc, a) — and ``LAST`` adds the last stage and updates (c, nu) by
    h6 times the sums. Each leaves the next stage's torque and Pinocchio q, v in the buffer.

    Returns:
        ``LAST``: the fastest angular rate [rad/s], or NaN when the update is not finite (the
        state is then left as it was). Else 0.
    """
    (c, nu, cs, nus, acc_c, acc_nu, dc, a, tau0, tau, Mr, hr, D, T, S, s_val, y, q, v,
     c0, nu0, a0, RW, lin, rot, s_idx, angular, ap, ffq, ffv, ffa) = _unpack(f, ib, o)  # fmt: skip
    if kind == FIRST:
        with_friction(tau0, D, nu, tau)
    solve_reduced(M, h, s_idx, s_val, tau, Mr, hr, a)
    R, W = RW[0], RW[1]
    nc, n = c.shape[0], nu.shape[0]
    if kind == FIRST:
        config_rate(c, nu, R, W, dc)
        for i in range(nc):
            acc_c[i] = dc[i]
            cs[i] = c[i] + hs * dc[i]
        for i in range(n):
            acc_nu[i] = a[i]
            nus[i] = nu[i] + hs * a[i]
        if keep:
            for i in range(nc):
                c0[i] = c[i]
            for i in range(n):
                nu0[i] = nu[i]
                a0[i] = a[i]
            # q, v are still Pinocchio's of (c, nu), this stage's: the twin's motion
            _apply(S, a, ap)
            free_flyer_state(q, v, ap, c[2], ffq, ffv, ffa)
    elif kind == MIDDLE:
        config_rate(cs, nus, R, W, dc)
        for i in range(nc):
            acc_c[i] += 2.0 * dc[i]
            cs[i] = c[i] + hs * dc[i]
        for i in range(n):
            acc_nu[i] += 2.0 * a[i]
            nus[i] = nu[i] + hs * a[i]
    else:
        config_rate(cs, nus, R, W, dc)
        bad = 0.0
        for i in range(nc):
            x = c[i] + h6 * (acc_c[i] + dc[i])
            acc_c[i] = x
            bad += x - x
        for i in range(n):
            x = nu[i] + h6 * (acc_nu[i] + a[i])
            acc_nu[i] = x
            bad += x - x
        if bad != 0.0:
            return np.nan
        for i in range(nc):
            c[i] = acc_c[i]
        fastest = 0.0
        for i in range(n):
            nu[i] = acc_nu[i]
        for k in range(angular.shape[0]):
            fastest = max(fastest, abs(nu[angular[k]]))
        with_friction(tau0, D, nu, tau)  # ready for a next sub-step
        pin_state(T, S, c, nu, lin, rot, y, q, v)
        return fastest
    with_friction(tau0, D, nus, tau)
    pin_state(T, S, cs, nus, lin, rot, y, q, v)
    return 0.0


class FusedRK4(NonholonomicRK4):
    """:class:`~.nonholonomic_rk4.NonholonomicRK4` whose state lives in one packed buffer,
    with :meth:`advance_free`, the fused step without external forces.

    Args:
        dynamics: the plant's dynamics (its model, data, S, T and chart maps).
        angular, substeps, max_step_angle, max_substeps, names: as the base class.

    Attributes:
        c, nu, tau0, c_start, nu_start, first_accel: as the base class (views into the
        buffer: write into them in place).
        ff_q, ff_v, ff_a: the free-flyer twin's (:func:`~.contact.free_flyer_motion`) q, v, a
        of the motion (c_start, nu_start, first_accel) after :meth:`advance_free`.
    """

    def __init__(self, dynamics: SpatialDynamics, angular, substeps: int = 1,
                 max_step_angle: float | None = None, max_substeps: int | None = 1000,
                 names=None):  # fmt: skip
        r = dynamics.robot
        super().__init__(r.nc, dynamics.D, r.R, r.W, angular, substeps, max_step_angle,
                         max_substeps, names)  # fmt: skip
        self.model, self.data = dynamics.model, dynamics.data
        self._pack(dynamics)
        #: the buffer's Pinocchio q, v are those of (c, nu): the last advance_free left them
        #: (its last stage computes them for a next sub-step) and nothing moved the state since
        self._staged = False

    def moved(self) -> None:
        """The state was written from outside (see the base class)."""
        super().moved()
        self._staged = False

    def advance(self, accel, t: float, dt: float) -> float:
        """The base class's step (external forces; it does not keep the buffer's q, v)."""
        self._staged = False
        return super().advance(accel, t, dt)

    def _pack(self, dyn: SpatialDynamics) -> None:
        r, ch = dyn.robot, dyn.robot.chart
        nc, n, nv, nq = r.nc, r.n, r.model.nv, r.model.nq
        floats = [("c", nc), ("nu", n), ("cs", nc), ("nus", n), ("acc_c", nc),
                  ("acc_nu", n), ("dc", nc), ("a", n), ("tau0", n), ("tau", n), ("Mr", n * n),
                  ("hr", n), ("D", n * n), ("T", nv * nc), ("S", nv * n),
                  ("s_val", ch.s_val.size), ("y", nv), ("q", nq), ("v", nv), ("c0", nc),
                  ("nu0", n), ("a0", n), ("RW", 2), ("ap", nv), ("ffq", r.ff_model.nq),
                  ("ffv", r.ff_model.nv), ("ffa", r.ff_model.nv)]  # fmt: skip
        lin, rot, s_idx = ch.lin, ch.rot, ch.s_idx
        ints = [("lin", lin.size), ("rot", rot.size), ("s_idx", s_idx.size),
                ("angular", self.angular.size)]  # fmt: skip
        starts, pos = [], 0
        for _, size in floats:
            starts.append(pos)
            pos += size
        f = np.zeros(pos)
        pos = 0
        for _, size in ints:
            starts.append(pos)
            pos += size
        ib = np.zeros(pos, dtype=np.int64)
        self._o = np.array([nc, n, nv, nq, lin.shape[1], rot.shape[1], s_idx.shape[1],
                            self.angular.size, r.ff_model.nq, r.ff_model.nv, *starts],
                           dtype=np.int64)  # fmt: skip
        view = {}
        for k, (name, size) in enumerate(floats):
            view[name] = f[starts[k] : starts[k] + size]
        for k, (name, size) in enumerate(ints, start=len(floats)):
            view[name] = ib[starts[k] : starts[k] + size]
        view["D"][:] = self.D.ravel()
        view["T"][:] = ch.T.ravel()
        view["S"][:] = ch.S.ravel()
        view["s_val"][:] = ch.s_val
        view["RW"][:] = (r.R, r.W)
        view["lin"][:] = lin.ravel()
        view["rot"][:] = rot.ravel()
        view["s_idx"][:] = s_idx.ravel()
        view["angular"][:] = self.angular
        for name in ("c", "nu", "tau0"):
            view[name][:] = getattr(self, name)
            setattr(self, name, view[name])
        self.c_start, self.nu_start, self.first_accel = view["c0"], view["nu0"], view["a0"]
        self._q, self._v = view["q"], view["v"]
        self.ff_q, self.ff_v, self.ff_a = view["ffq"], view["ffv"], view["ffa"]
        self._f, self._ib = f, ib

    def advance_free(self, t: float, dt: float) -> float:
        """:meth:`advance` with the dynamics without external forces, fused; returns the new
        time [s].

        Raises:
            PlantError: as :meth:`advance`.
        """
        n_sub = self.plan(dt)
        self.last_substeps = n_sub
        h = dt / n_sub
        h2, h6 = 0.5 * h, h / 6.0
        m, d, q, v, f, ib, o = self.model, self.data, self._q, self._v, self._f, self._ib, self._o
        crba, nle, stage = pin.crba, pin.nonLinearEffects, _fused_stage
        start = (self.c.copy(), self.nu.copy(), self._fastest, t) if n_sub > 1 else None
        if not self._staged:  # else the last step's last stage left q, v of (c, nu)
            _begin(f, ib, o)
        self._staged = False  # until this step succeeds
        for k in range(n_sub):
            stage(crba(m, d, q), nle(m, d, q, v), f, ib, o, FIRST, h2, h6, k == 0)
            stage(crba(m, d, q), nle(m, d, q, v), f, ib, o, MIDDLE, h2, h6, False)
            stage(crba(m, d, q), nle(m, d, q, v), f, ib, o, MIDDLE, h, h6, False)
            fastest = stage(crba(m, d, q), nle(m, d, q, v), f, ib, o, LAST, h, h6, False)
            if fastest != fastest:
                raise self.not_finite(start, t, dt)
            self._fastest = fastest
            t += h
        self._staged = True
        return t
