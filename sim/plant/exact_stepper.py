"""The 3D plant's hot path: its RK4 with each stage's arithmetic in one compiled kernel.

:class:`~.nonholonomic_rk4.NonholonomicRK4` calls the dynamics as any callable, and a stage
then costs five calls of small kernels and two of Pinocchio. On arrays of a few numbers a call
of a compiled kernel costs more in passing its arrays than in its arithmetic, so
:class:`FusedRK4` keeps every array of a step in one packed 2D buffer (each vector a row, each
matrix a block of rows: its views cost no reshape) beside one of indices, and a stage is CRBA,
RNEA and one kernel of five arguments that solves the reduced dynamics, takes the RK4 stage,
and leaves the next stage's Pinocchio configuration, velocity and torque ready. The arithmetic
is the same as :class:`~.nonholonomic_rk4.NonholonomicRK4` with
:meth:`.SpatialDynamics.free_acceleration` (tests/test_spatial_stepper.py compares them), which
stays the path with external forces.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from twmm_wbc.compiled.jit import ENABLED, kernel
from twmm_wbc.robot.chart import config_rate
from twmm_wbc.robot.reduction import _apply_nonzeros

from .contact import free_flyer_state
from .exact_dynamics import SpatialDynamics, pin_state, solve_reduced
from .integrator import with_friction
from .joint_stops import check_step
from .nonholonomic_rk4 import NonholonomicRK4


def _borrow(a: np.ndarray) -> np.ndarray:
    """``a`` itself; in a compiled kernel, ``a`` without numba's reference counting.

    Every view numba takes of an array increments and, when dropped, decrements the reference
    count of the array's memory (two atomic operations on one shared counter): the ~30 views
    of the packed buffers cost more than a stage's arithmetic. Compiled, this returns an
    array of the same data, shape and strides without a memory record, so its views count
    nothing. Only for arrays that a kernel's argument keeps alive and whose views do not
    outlive the call (the stage kernels return floats).
    """
    return a


if ENABLED:  # the compiled form of _borrow
    from numba.extending import intrinsic, overload

    @intrinsic
    def _uncounted(typingctx, arr):
        """The array ``arr`` without its memory record (see :func:`_borrow`)."""

        def codegen(context, builder, signature, args):
            aryty = signature.args[0]
            src = context.make_array(aryty)(context, builder, value=args[0])
            dst = context.make_array(aryty)(context, builder)
            context.populate_array(dst, data=src.data, shape=src.shape, strides=src.strides,
                                   itemsize=src.itemsize, meminfo=None)  # fmt: skip
            return dst._getvalue()

        return arr(arr), codegen

    @overload(_borrow, jit_options={"cache": True})
    def _borrow_compiled(a):
        return lambda a: _uncounted(a)


#: Stage kinds of :func:`_fused_stage`: the first stage of a step (keeping its start state),
#: of a later sub-step, the middle ones (half and whole step), the last, and the last of a
#: step (the last with the buffer's watch table checked).
FIRST_KEEP, FIRST, MIDDLE_HALF, MIDDLE_FULL, LAST, LAST_CHECKED = 0, 1, 2, 3, 4, 5

#: The buffer's float rows (vectors) and blocks (matrices), in the order of :func:`_unpack`.
_FLOAT_ITEMS = ("c", "nu", "cs", "nus", "acc_c", "acc_nu", "dc", "a", "tau0", "tau", "Mr",
                "hr", "D", "T", "s_val", "y", "q", "v", "c0", "nu0", "a0", "RW", "ap",
                "ffq", "ffv", "ffa", "hs", "watch")  # fmt: skip
#: The index buffer's rows: the sizes, the float rows' starts, then the index maps.
_SIZES, _STARTS, _LIN, _ROT, _SIDX, _ANGULAR = 0, 1, 2, 4, 6, 8


@kernel
def _unpack(fb, ix):
    """The views of the packed buffers (the layout of :meth:`FusedRK4._pack`): each vector
    a row of fb, each matrix a block of its rows, each index map rows of ix (a view of a row or
    block costs no reshape; none of them is reference-counted, :func:`_borrow`, so this is
    for kernels only: a compiled call from Python would hand it views it does not own)."""
    fb, ix = _borrow(fb), _borrow(ix)
    z, p = ix[_SIZES], ix[_STARTS]
    nc, n, nv, nq, nlin, nrot, nnz, nang, ffnq, ffnv = (z[0], z[1], z[2], z[3], z[4], z[5],
                                                        z[6], z[7], z[8], z[9])  # fmt: skip
    c = fb[p[0], :nc]
    nu = fb[p[1], :n]
    cs = fb[p[2], :nc]
    nus = fb[p[3], :n]
    acc_c = fb[p[4], :nc]
    acc_nu = fb[p[5], :n]
    dc = fb[p[6], :nc]
    a = fb[p[7], :n]
    tau0 = fb[p[8], :n]
    tau = fb[p[9], :n]
    Mr = fb[p[10] : p[10] + n, :n]
    hr = fb[p[11], :n]
    D = fb[p[12] : p[12] + n, :n]
    T = fb[p[13] : p[13] + nv, :nc]
    s_val = fb[p[14], :nnz]
    y = fb[p[15], :nv]
    q = fb[p[16], :nq]
    v = fb[p[17], :nv]
    c0 = fb[p[18], :nc]
    nu0 = fb[p[19], :n]
    a0 = fb[p[20], :n]
    RW = fb[p[21], :2]
    ap = fb[p[22], :nv]
    ffq = fb[p[23], :ffnq]
    ffv = fb[p[24], :ffnv]
    ffa = fb[p[25], :ffnv]
    hs = fb[p[26], :3]
    lin = ix[_LIN : _LIN + 2, :nlin]
    rot = ix[_ROT : _ROT + 2, :nrot]
    s_idx = ix[_SIDX : _SIDX + 2, :nnz]
    angular = ix[_ANGULAR, :nang]
    return (c, nu, cs, nus, acc_c, acc_nu, dc, a, tau0, tau, Mr, hr, D, T, s_val, y, q, v,
            c0, nu0, a0, RW, lin, rot, s_idx, angular, ap, ffq, ffv, ffa, hs)  # fmt: skip


@kernel
def _begin(fb, ix):
    """Ready the first stage: the torque tau0 + D nu and Pinocchio's q, v of (c, nu)."""
    u = _unpack(fb, ix)
    c, nu, tau0, tau, D = u[0], u[1], u[8], u[9], u[12]
    T, s_val, y, q, v, lin, rot, s_idx = u[13], u[14], u[15], u[16], u[17], u[22], u[23], u[24]
    with_friction(tau0, D, nu, tau)
    pin_state(T, s_idx, s_val, c, nu, lin, rot, y, q, v)


@kernel
def _fused_stage(M, h, fb, ix, kind):
    """One RK4 stage from Pinocchio's M (upper triangle) and h of the stage state.

    Solves S^T M S a = tau - S^T h (a first stage first sets tau = tau0 + D nu: the held
    torque may be new), then: a first stage starts the sums with the sub-step's start state
    (``FIRST_KEEP``, the step's first, also keeps it in c0, nu0, a0 with the free-flyer
    twin's q, v, a of that motion for the ground forces, :func:`~.contact.free_flyer_state`),
    a middle one adds with weight 2 — both move the stage state to (c, nu) + hs (dc, a), hs
    the half step (``MIDDLE_HALF`` and the first) or the whole step (``MIDDLE_FULL``) [s] of
    the buffer's row ``hs`` = (h/2, h, h/6) — and ``LAST`` adds the last stage and updates
    (c, nu) by h/6 times the sums (``LAST_CHECKED`` first checks the new state with the
    buffer's :func:`~.joint_stops.check_step` table ``watch``). Each leaves the next stage's
    torque and Pinocchio q, v in the buffer.

    Returns:
        ``LAST``: the fastest angular rate [rad/s], or NaN when the update is not finite, or
        minus the check's code when that is not 0 (the state is then left as it was, the new
        one in acc_c, acc_nu). Else 0.
    """
    (c, nu, cs, nus, acc_c, acc_nu, dc, a, tau0, tau, Mr, hr, D, T, s_val, y, q, v,
     c0, nu0, a0, RW, lin, rot, s_idx, angular, ap, ffq, ffv, ffa,
     hsteps) = _unpack(fb, ix)  # fmt: skip
    M, h = _borrow(M), _borrow(h)
    first = kind == FIRST_KEEP or kind == FIRST
    if first:
        with_friction(tau0, D, nu, tau)
    solve_reduced(M, h, s_idx, s_val, tau, Mr, hr, a)
    R, W = RW[0], RW[1]
    hs = hsteps[1] if kind == MIDDLE_FULL else hsteps[0]
    h6 = hsteps[2]
    nc, n = c.shape[0], nu.shape[0]
    if first:
        config_rate(c, nu, R, W, dc)
        for i in range(nc):
            acc_c[i] = dc[i]
            cs[i] = c[i] + hs * dc[i]
        for i in range(n):
            acc_nu[i] = a[i]
            nus[i] = nu[i] + hs * a[i]
        if kind == FIRST_KEEP:
            for i in range(nc):
                c0[i] = c[i]
            for i in range(n):
                nu0[i] = nu[i]
                a0[i] = a[i]
            # q, v are still Pinocchio's of (c, nu), this stage's: the twin's motion
            _apply_nonzeros(s_idx, s_val, a, ap)
            free_flyer_state(q, v, ap, c[2], ffq, ffv, ffa)
    elif kind < LAST:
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
        if kind == LAST_CHECKED:
            z, p = ix[_SIZES], ix[_STARTS]
            code = check_step(acc_c, acc_nu, _borrow(fb)[p[27] : p[27] + 6, : z[10]])
            if code != 0:
                return -float(code)
        for i in range(nc):
            c[i] = acc_c[i]
        fastest = 0.0
        for i in range(n):
            nu[i] = acc_nu[i]
        for k in range(angular.shape[0]):
            fastest = max(fastest, abs(nu[angular[k]]))
        with_friction(tau0, D, nu, tau)  # ready for a next sub-step
        pin_state(T, s_idx, s_val, c, nu, lin, rot, y, q, v)
        return fastest
    with_friction(tau0, D, nus, tau)
    pin_state(T, s_idx, s_val, cs, nus, lin, rot, y, q, v)
    return 0.0


class FusedRK4(NonholonomicRK4):
    """:class:`~.nonholonomic_rk4.NonholonomicRK4` whose state lives in one packed buffer,
    with :meth:`advance_free`, the fused step without external forces.

    Args:
        dynamics: the plant's dynamics (its model, data, S, T and chart maps).
        angular, substeps, max_step_angle, max_substeps, names: as the base class.
        watch: a :func:`~.joint_stops.check_step` table (6 rows) to check at the end of each
            :meth:`advance_free` (None: none); the buffer keeps its copy, :attr:`watch`.

    Attributes:
        c, nu, tau0, c_start, nu_start, first_accel: as the base class (views into the
        buffer: write into them in place).
        ff_q, ff_v, ff_a: the free-flyer twin's (:func:`~.contact.free_flyer_motion`) q, v, a
        of the motion (c_start, nu_start, first_accel) after :meth:`advance_free`.
        watch: the table checked (a view into the buffer: write into it in place).
        flag: the code of the last failed check (0: none; the caller resets it); the state
            is then the step's start, the one it reached ``c_end``, ``nu_end``
            (:meth:`commit` takes it).
    """

    def __init__(self, dynamics: SpatialDynamics, angular, substeps: int = 1,
                 max_step_angle: float | None = None, max_substeps: int | None = 1000,
                 names=None, watch: np.ndarray | None = None):  # fmt: skip
        r = dynamics.robot
        super().__init__(r.nc, dynamics.D, r.R, r.W, angular, substeps, max_step_angle,
                         max_substeps, names)  # fmt: skip
        self.model, self.data = dynamics.model, dynamics.data
        self._pack(dynamics, np.zeros((6, 3)) if watch is None else watch)
        self.flag = 0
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

    def commit(self) -> None:
        """Take the state a step whose check failed reached (``c_end``, ``nu_end``)."""
        self.c[:] = self.c_end
        self.nu[:] = self.nu_end
        self.moved()

    def _pack(self, dyn: SpatialDynamics, watch: np.ndarray) -> None:
        r, ch = dyn.robot, dyn.robot.chart
        nc, n, nv, nq = r.nc, r.n, r.model.nv, r.model.nq
        # (rows, columns) of each float item, in the order of _FLOAT_ITEMS
        shapes = {"c": (1, nc), "nu": (1, n), "cs": (1, nc), "nus": (1, n), "acc_c": (1, nc),
                  "acc_nu": (1, n), "dc": (1, nc), "a": (1, n), "tau0": (1, n), "tau": (1, n),
                  "Mr": (n, n), "hr": (1, n), "D": (n, n), "T": (nv, nc),
                  "s_val": (1, ch.s_val.size), "y": (1, nv), "q": (1, nq), "v": (1, nv),
                  "c0": (1, nc), "nu0": (1, n), "a0": (1, n), "RW": (1, 2), "ap": (1, nv),
                  "ffq": (1, r.ff_model.nq), "ffv": (1, r.ff_model.nv),
                  "ffa": (1, r.ff_model.nv), "hs": (1, 3), "watch": watch.shape}  # fmt: skip
        starts, row = [], 0
        for name in _FLOAT_ITEMS:
            starts.append(row)
            row += shapes[name][0]
        fb = np.zeros((row, max(cols for _, cols in shapes.values())))
        lin, rot, s_idx = ch.lin, ch.rot, ch.s_idx
        sizes = [nc, n, nv, nq, lin.shape[1], rot.shape[1], s_idx.shape[1], self.angular.size,
                 r.ff_model.nq, r.ff_model.nv, watch.shape[1]]  # fmt: skip
        ix = np.zeros((_ANGULAR + 1, max(len(starts), *sizes[4:8])), dtype=np.int64)
        ix[_SIZES, : len(sizes)] = sizes
        ix[_STARTS, : len(starts)] = starts
        ix[_LIN : _LIN + 2, : lin.shape[1]] = lin
        ix[_ROT : _ROT + 2, : rot.shape[1]] = rot
        ix[_SIDX : _SIDX + 2, : s_idx.shape[1]] = s_idx
        ix[_ANGULAR, : self.angular.size] = self.angular
        view = {}
        for name, first in zip(_FLOAT_ITEMS, starts, strict=True):
            rows, cols = shapes[name]
            view[name] = fb[first, :cols] if rows == 1 else fb[first : first + rows, :cols]
        view["D"][:] = self.D
        view["T"][:] = ch.T
        view["s_val"][:] = ch.s_val
        view["RW"][:] = (r.R, r.W)
        view["watch"][:] = watch
        self.watch, self.c_end, self.nu_end = view["watch"], view["acc_c"], view["acc_nu"]
        for name in ("c", "nu", "tau0"):
            view[name][:] = getattr(self, name)
            setattr(self, name, view[name])
        self.c_start, self.nu_start, self.first_accel = view["c0"], view["nu0"], view["a0"]
        self._q, self._v = view["q"], view["v"]
        self.ff_q, self.ff_v, self.ff_a = view["ffq"], view["ffv"], view["ffa"]
        self._hsteps, self._h = view["hs"], math.nan
        self._fb, self._ix = fb, ix
        #: what advance_free reads, in one attribute
        self._hot = (self.model, self.data, self._q, self._v, fb, ix, pin.crba,
                     pin.nonLinearEffects, _fused_stage)  # fmt: skip

    def advance_free(self, t: float, dt: float) -> float:
        """:meth:`advance` with the dynamics without external forces, fused; returns the new
        time [s].

        Raises:
            PlantError: as :meth:`advance`.
        """
        n_sub, msa = self.substeps, self.max_step_angle
        # plan's test, ceil(w dt / msa) > substeps, without its call when it does not hold
        if msa is not None and self._fastest * dt / msa > n_sub:
            n_sub = self.plan(dt)
        self.last_substeps = n_sub
        h = dt / n_sub
        if h != self._h:  # the stage steps the kernel reads
            self._hsteps[:] = (0.5 * h, h, h / 6.0)
            self._h = h
        m, d, q, v, fb, ix, crba, nle, stage = self._hot
        start = (self.c.copy(), self.nu.copy(), self._fastest, t) if n_sub > 1 else None
        if not self._staged:  # else the last step's last stage left q, v of (c, nu)
            _begin(fb, ix)
        self._staged = False  # until this step succeeds
        first, last = FIRST_KEEP, n_sub - 1
        for k in range(n_sub):
            stage(crba(m, d, q), nle(m, d, q, v), fb, ix, first)
            stage(crba(m, d, q), nle(m, d, q, v), fb, ix, MIDDLE_HALF)
            stage(crba(m, d, q), nle(m, d, q, v), fb, ix, MIDDLE_FULL)
            kind = LAST_CHECKED if k == last else LAST
            fastest = stage(crba(m, d, q), nle(m, d, q, v), fb, ix, kind)
            if not fastest >= 0.0:  # not finite, or the check failed: the state not written
                if fastest != fastest:
                    raise self.not_finite(start, t, dt)
                if start is not None:
                    self.c[:], self.nu[:], self._fastest, _ = start
                self.flag = int(-fastest)
                return t + h
            self._fastest = fastest
            first = FIRST
            t += h
        self._staged = True
        return t
