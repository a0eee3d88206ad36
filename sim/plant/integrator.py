"""RK4 with adaptive sub-stepping for a mechanical system with an affine torque.

The system is ``y' = v``, ``v' = a(y, v, tau, t)`` with the generalized torque
``tau = tau0 + D v``: ``tau0`` is held over a step (zero-order hold of the motor torques) and
``D`` is the viscous friction, linear in v. The integrator knows nothing else of the system:
the acceleration is any callable ``accel(y, v, tau, t)``, and ``y`` / ``v`` are whatever
coordinates it works in.

The per-stage arithmetic (weighted sums, next stage state, its torque) runs in small compiled
kernels, so one RK4 stage costs one call of ``accel`` and one kernel call.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from twmm_wbc.compiled.jit import kernel
from twmm_wbc.errors import PlantError

from .joint_stops import check_step

#: ``accel(y, v, tau, t)``: accelerations [m/s^2, rad/s^2] at the configuration ``y``, the
#: velocity ``v``, the generalized torque ``tau`` [N, N m] and the time ``t`` [s]. It may write
#: into ``tau`` (the integrator refills it for every stage), and may return a view of a buffer
#: that the next call overwrites: the integrator reads it at once.
Acceleration = Callable[[np.ndarray, np.ndarray, np.ndarray, float], np.ndarray]


@kernel
def with_friction(tau0, D, v, tau):
    """tau = tau0 + D v: the torque at rate v (viscous friction is linear in v)."""
    n = tau0.shape[0]
    for i in range(n):
        t = tau0[i]
        for j in range(n):
            t += D[i, j] * v[j]
        tau[i] = t


@kernel
def _rk4_stage(y, v, ys, vs, a, w, c, acc_y, acc_v, tau0, D, tau):
    """One RK4 stage of y' = v, v' = a(y, v) in place.

    (ys, vs) is the stage state whose acceleration is ``a``: it is added to the weighted sums
    (acc_y += w vs, acc_v += w a), then replaced by the next stage state y + c vs,
    v + c a, whose torque ``tau = tau0 + D vs`` (viscous friction is linear in v) is returned
    in ``tau``.
    """
    n = y.shape[0]
    for i in range(n):
        acc_y[i] += w * vs[i]
        acc_v[i] += w * a[i]
        ys[i] = y[i] + c * vs[i]
        vs[i] = v[i] + c * a[i]
    with_friction(tau0, D, vs, tau)


@kernel
def _rk4_begin(y, v, ys, vs, acc_y, acc_v, tau0, D, tau):
    """Start an RK4 step: stage state = (y, v), zero sums, its torque tau = tau0 + D v."""
    n = y.shape[0]
    for i in range(n):
        ys[i] = y[i]
        vs[i] = v[i]
        acc_y[i] = 0.0
        acc_v[i] = 0.0
    with_friction(tau0, D, v, tau)


@kernel
def _rk4_last(y, v, vs, a, acc, h6, angular, check):
    """The last stage (weight 1) and the update y += h/6 acc_y, v += h/6 acc_v.

    ``acc`` packs the sums ``acc_y``, ``acc_v`` (rows 0 and 1) and, below them, a
    :func:`~.joint_stops.check_step` table (none when it has two rows), checked when
    ``check`` (a step's last sub-step): one array for all of it, as each array passed to a
    compiled kernel costs more than the arithmetic here.

    Returns the largest |v| over the ``angular`` indices (for the next step's sub-steps), or
    NaN when the updated state is not finite, or minus the check's code when that is not 0:
    in those cases ``y`` and ``v`` are left as they were (the new values are in rows 0 and 1
    of ``acc``, which keep them until the next step).
    """
    n = y.shape[0]
    acc_y, acc_v = acc[0], acc[1]
    nonfinite = 0.0  # stays exactly 0 while every value is finite (x - x is NaN for inf, NaN)
    for i in range(n):
        yi = y[i] + h6 * (acc_y[i] + vs[i])
        vi = v[i] + h6 * (acc_v[i] + a[i])
        acc_y[i] = yi
        acc_v[i] = vi
        nonfinite += (yi - yi) + (vi - vi)
    if nonfinite != 0.0:
        return math.nan
    if check and acc.shape[0] > 2:
        code = check_step(acc_y, acc_v, acc[2:])
        if code != 0:
            return -float(code)
    fastest = 0.0
    for i in range(n):
        y[i] = acc_y[i]
        v[i] = acc_v[i]
    for k in range(angular.shape[0]):
        fastest = max(fastest, abs(v[angular[k]]))
    return fastest


def plan_substeps(rk, rates: np.ndarray, dt: float) -> int:
    """The sub-steps of a step of ``dt`` [s] of an RK4 with the sub-step rule (:class:`RK4`,
    :class:`~.nonholonomic_rk4.NonholonomicRK4`): ``max(substeps, ceil(w dt /
    max_step_angle))``, w the fastest angular rate now (``rk._fastest``).

    Args:
        rk: the integrator (its ``substeps``, ``max_step_angle``, ``max_substeps``,
            ``angular`` and ``names``); rates: its rates now [rad/s] (to name the fastest).
        dt: the step [s].

    Raises:
        PlantError: more than ``max_substeps`` would be needed (the fastest rate named).
    """
    n_sub, msa, cap = rk.substeps, rk.max_step_angle, rk.max_substeps
    if msa is None:
        return n_sub
    need = math.ceil(rk._fastest * dt / msa)
    if need <= n_sub:
        return n_sub
    if cap is not None and need > cap:
        i = int(rk.angular[int(np.argmax(np.abs(rates[rk.angular])))])
        raise PlantError(
            f"{rk.names[i]} turns at {rates[i]:.3g} rad/s: keeping to max_step_angle = "
            f"{msa:g} rad per sub-step needs {need} RK4 sub-steps in this {dt:g} s step, more "
            f"than max_substeps = {cap}; the state is left as it was before the step"
        )
    return need


class RK4:
    """Classic fourth-order Runge-Kutta on ``(y, v)``, in place, with adaptive sub-steps.

    A step of length ``dt`` is split into ``max(substeps, ceil(w dt / max_step_angle))``
    sub-steps, ``w`` the largest rate over the ``angular`` coordinates at the start of the step
    [rad/s]: no angle turns more than ``max_step_angle`` in one sub-step. A step that would need
    more than ``max_substeps`` sub-steps, or whose state would not be finite, raises
    :class:`~twmm_wbc.errors.PlantError` and leaves ``(y, v)`` as they were before it.

    Args:
        D: viscous friction matrix [N m s/rad], ``tau = tau0 + D v``; its size is the number of
            coordinates.
        angular: indices of the coordinates that are angles (they set the sub-steps).
        substeps: minimum number of sub-steps per step.
        max_step_angle: largest angle per sub-step [rad]; None: always ``substeps`` sub-steps.
        max_substeps: most sub-steps ``max_step_angle`` may ask for in one step; None: no cap.
        names: a name per coordinate, for error messages (default ``"coordinate <i>"``).
        watch: a :func:`~.joint_stops.check_step` table to check at the end of each step
            (None: none); the integrator keeps its own copy, :attr:`watch`.

    Attributes:
        y, v: the state [m, rad] and [m/s, rad/s], updated in place by :meth:`advance`.
            Write into them in place, then call :meth:`moved`.
        tau0: the torque held over a step [N, N m]; fill it in place before :meth:`advance`.
        D, angular, substeps, max_step_angle, max_substeps, names: as given (``substeps``,
            ``max_step_angle`` and ``max_substeps`` may be changed).
        last_substeps: sub-steps the last :meth:`advance` took (0 before the first).
        watch: the table checked at the end of each step (a view of the integrator's packed
            buffer: write into it in place), or None. When it fails, :meth:`advance` leaves
            ``(y, v)`` at the step's start and sets ``flag`` to its code; the state it reached
            is ``y_end``, ``v_end`` (:meth:`commit` takes it).
        flag: the code of the last failed watch (0: none; the caller resets it).
    """

    def __init__(
        self,
        D: np.ndarray,
        angular: np.ndarray,
        substeps: int = 1,
        max_step_angle: float | None = None,
        max_substeps: int | None = 1000,
        names: Sequence[str] | None = None,
        watch: np.ndarray | None = None,
    ):
        n = D.shape[0]
        self.D = D
        self.angular = np.asarray(angular, dtype=np.int64)
        self.substeps = substeps
        self.max_step_angle = max_step_angle
        self.max_substeps = max_substeps
        self.names = list(names) if names is not None else [f"coordinate {i}" for i in range(n)]
        self.y = np.zeros(n)
        self.v = np.zeros(n)
        self.tau0 = np.zeros(n)
        self._ys = np.zeros(n)
        self._vs = np.zeros(n)
        rows, cols = (0, 0) if watch is None else watch.shape
        self._acc = np.zeros((2 + rows, max(n, cols)))  # acc_y, acc_v, the watch
        self._acc_y, self._acc_v = self._acc[0, :n], self._acc[1, :n]
        self._tau = np.zeros(n)
        self.y_end, self.v_end = self._acc_y, self._acc_v
        self.watch = None if watch is None else self._acc[2:, :cols]
        if watch is not None:
            self.watch[:] = watch
        self.flag = 0
        self._fastest = 0.0
        self.last_substeps = 0

    def moved(self) -> None:
        """Take note of a state written into ``y`` / ``v``: the next step's sub-steps follow
        its rates."""
        self._fastest = float(np.max(np.abs(self.v[self.angular]), initial=0.0))

    def plan(self, dt: float) -> int:
        """The sub-steps of a step of ``dt`` [s] (:func:`plan_substeps`)."""
        return plan_substeps(self, self.v, dt)

    def commit(self) -> None:
        """Take the state a step whose watch failed reached (``y_end``, ``v_end``)."""
        self.y[:] = self.y_end
        self.v[:] = self.v_end
        self.moved()

    def advance(self, accel: Acceleration, t: float, dt: float) -> float:
        """Advance ``(y, v)`` by ``dt`` [s] from time ``t`` [s] with ``tau0`` held.

        The stages of a sub-step of length h starting at time s are evaluated at the times
        s, s + h/2, s + h/2 and s + h; s grows by h from one sub-step to the next.

        Returns:
            The time at the end of the step [s] (the sum of the sub-steps).

        Raises:
            PlantError: the step needs more than ``max_substeps`` sub-steps (nothing is
                integrated), or its state is not finite (``y``, ``v`` are restored).
        """
        n_sub, msa = self.substeps, self.max_step_angle
        # plan's test, ceil(w dt / msa) > substeps, without its call when it does not hold
        if msa is not None and self._fastest * dt / msa > n_sub:
            n_sub = self.plan(dt)
        self.last_substeps = n_sub
        h = dt / n_sub
        h2, h6 = 0.5 * h, h / 6.0
        y, v, ys, vs = self.y, self.v, self._ys, self._vs
        acc_y, acc_v, tau0, D, tau = self._acc_y, self._acc_v, self.tau0, self.D, self._tau
        acc = self._acc
        angular, stage = self.angular, _rk4_stage
        # With one sub-step a failed update or watch leaves (y, v) untouched (_rk4_last); with
        # more, the state at the start of the step is kept to go back to.
        start = (y.copy(), v.copy(), self._fastest) if n_sub > 1 else None
        last, t0 = n_sub - 1, t
        # The one RK4 loop of the plant, whatever accel is: on the rolling model without
        # external forces (the hot path, ~14 us per plant step) a closure around pin.aba, else
        # a formulation's Python method. The closure costs ~0.05 us per stage over calling
        # pin.aba here by name (~0.3 us, ~2 %, per plant step): too little to keep a second,
        # ABA-only copy of this loop for it.
        for k in range(n_sub):
            _rk4_begin(y, v, ys, vs, acc_y, acc_v, tau0, D, tau)
            stage(y, v, ys, vs, accel(y, v, tau, t), 1.0, h2, acc_y, acc_v, tau0, D, tau)
            stage(y, v, ys, vs, accel(ys, vs, tau, t + h2), 2.0, h2, acc_y, acc_v, tau0, D, tau)
            stage(y, v, ys, vs, accel(ys, vs, tau, t + h2), 2.0, h, acc_y, acc_v, tau0, D, tau)
            a = accel(ys, vs, tau, t + h)
            fastest = _rk4_last(y, v, vs, a, acc, h6, angular, k == last)  # the end watched
            if not fastest >= 0.0:  # not finite or the watch failed: (y, v) not written
                if start is not None:
                    y[:], v[:], self._fastest = start
                if fastest < 0.0:
                    self.flag = int(-fastest)
                    return t + h
                raise PlantError(
                    f"the state is not finite after an RK4 step of {dt:g} s from t = {t0:g} s; "
                    "it is left as it was before the step"
                )
            self._fastest = fastest
            t += h
        return t
