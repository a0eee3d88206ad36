"""RK4 for a nonholonomic mechanical system: ``dc = G(c) nu``, ``dnu = a(c, nu, tau, t)``.

The planar plant's :class:`~.integrator.RK4` integrates ``y' = v`` with as many positions as
rates. The robot in 3D has more positions than independent rates (x, y and both wheel angles
follow from v and dpsi, :func:`twmm_wbc.robot.chart.config_rate`), so this integrator advances
the chart ``c`` with its rate ``G(c) nu`` at every stage. It keeps the planar one's rules: the
torque ``tau = tau0 + D nu`` (zero-order hold plus viscous friction), the sub-steps
``max(substeps, ceil(w dt / max_step_angle))`` with ``w`` the fastest angular rate, a cap
``max_substeps``, and a non-finite step leaves the state as it was.

The constraints hold by construction: the rates are independent, and the heading's
``psi - R (theta_r - theta_l) / W`` is a linear invariant of the stage rates, which RK4 keeps to
rounding.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from twmm_wbc.compiled.jit import kernel
from twmm_wbc.errors import PlantError
from twmm_wbc.robot.chart import config_rate

from .integrator import plan_substeps, with_friction

#: ``accel(c, nu, tau, t) -> dnu``, which may return a buffer the next call overwrites; it must
#: not write into ``tau`` (the first stage may pass the held torque itself).
Acceleration = Callable[[np.ndarray, np.ndarray, np.ndarray, float], np.ndarray]


@kernel
def _nh_first(c, nu, a, h, acc_c, acc_nu, cs, nus, tau0, D, tau, R, W, dc, c0, nu0, a0):
    """The first stage, at the sub-step's start (c, nu) whose acceleration is a: start the sums
    (weight 1), move the stage state to (c + h dc, nu + h a), dc = G(c) nu, return its torque
    in tau, and keep (c, nu, a) in (c0, nu0, a0)."""
    config_rate(c, nu, R, W, dc)
    for i in range(c.shape[0]):
        acc_c[i] = dc[i]
        cs[i] = c[i] + h * dc[i]
        c0[i] = c[i]
    for i in range(nu.shape[0]):
        acc_nu[i] = a[i]
        nus[i] = nu[i] + h * a[i]
        nu0[i] = nu[i]
        a0[i] = a[i]
    with_friction(tau0, D, nus, tau)


@kernel
def _nh_stage(c, nu, cs, nus, a, w, h, acc_c, acc_nu, tau0, D, tau, R, W, dc):
    """Add the stage (cs, nus) with acceleration a to the sums with weight w, then move the
    stage state to (c + h dc, nu + h a), dc = G(cs) nus, and return its torque in tau."""
    config_rate(cs, nus, R, W, dc)
    for i in range(c.shape[0]):
        acc_c[i] += w * dc[i]
        cs[i] = c[i] + h * dc[i]
    for i in range(nu.shape[0]):
        acc_nu[i] += w * a[i]
        nus[i] = nu[i] + h * a[i]
    with_friction(tau0, D, nus, tau)


@kernel
def _nh_last(c, nu, cs, nus, a, acc_c, acc_nu, h6, angular, R, W, dc, tau0, D, tau):
    """The last stage and the update; returns the fastest angular rate and leaves in tau the
    torque of the new state (the next sub-step's first stage), or returns NaN (state kept)
    when the update is not finite."""
    config_rate(cs, nus, R, W, dc)
    bad = 0.0
    for i in range(c.shape[0]):
        x = c[i] + h6 * (acc_c[i] + dc[i])
        acc_c[i] = x
        bad += x - x
    for i in range(nu.shape[0]):
        x = nu[i] + h6 * (acc_nu[i] + a[i])
        acc_nu[i] = x
        bad += x - x
    if bad != 0.0:
        return math.nan
    for i in range(c.shape[0]):
        c[i] = acc_c[i]
    fastest = 0.0
    for i in range(nu.shape[0]):
        nu[i] = acc_nu[i]
    for k in range(angular.shape[0]):
        fastest = max(fastest, abs(nu[angular[k]]))
    with_friction(tau0, D, nu, tau)
    return fastest


class NonholonomicRK4:
    """Classic RK4 on ``(c, nu)`` in place, with the planar RK4's sub-stepping.

    Args:
        nc: size of c. D: damping, n x n (n = size of nu). R, W: wheel radius and tread [m]
            (for G). angular: indices of nu that are angular rates. substeps, max_step_angle,
            max_substeps, names: as :class:`~.integrator.RK4`.

    Attributes:
        c, nu: the state, in place. tau0: the held torque in nu coordinates.
        c_start, nu_start, first_accel: the state a step started from and its acceleration
            (the first stage's).
        last_substeps: sub-steps of the last step.
    """

    def __init__(self, nc: int, D: np.ndarray, R: float, W: float, angular, substeps: int = 1,
                 max_step_angle: float | None = None, max_substeps: int | None = 1000,
                 names: Sequence[str] | None = None):  # fmt: skip
        n = D.shape[0]
        self.D, self.R, self.W = D, float(R), float(W)
        self.angular = np.asarray(angular, dtype=np.int64)
        self.substeps, self.max_step_angle, self.max_substeps = substeps, max_step_angle, \
            max_substeps  # fmt: skip
        self.names = list(names) if names is not None else [f"rate {i}" for i in range(n)]
        self.c, self.nu, self.tau0 = np.zeros(nc), np.zeros(n), np.zeros(n)
        self._cs, self._acc_c, self._dc = np.zeros(nc), np.zeros(nc), np.zeros(nc)
        self._nus, self._acc_nu, self._tau = np.zeros(n), np.zeros(n), np.zeros(n)
        self.c_start, self.nu_start, self.first_accel = np.zeros(nc), np.zeros(n), np.zeros(n)
        self._scratch = (np.zeros(nc), np.zeros(n), np.zeros(n))
        self._damped = bool(np.any(D))
        self._fastest = 0.0
        self.last_substeps = 0

    def moved(self) -> None:
        """Take note of a state written into ``c`` / ``nu``."""
        self._fastest = float(np.max(np.abs(self.nu[self.angular]), initial=0.0))

    def plan(self, dt: float) -> int:
        """The sub-steps of a step of ``dt`` [s] (:func:`~.integrator.plan_substeps`)."""
        return plan_substeps(self, self.nu, dt)

    def restart(self) -> None:
        """Put back the state the last step started from (``c_start``, ``nu_start``)."""
        self.c[:] = self.c_start
        self.nu[:] = self.nu_start
        self.moved()

    def not_finite(self, start: tuple | None, t: float, dt: float) -> PlantError:
        """The error of a step whose state is not finite, after putting back the state it
        started from (``start`` = (c, nu, fastest, t) when it had several sub-steps; with one,
        the last stage left the state as it was)."""
        if start is not None:
            self.c[:], self.nu[:], self._fastest, t = start
        return PlantError(
            f"the state is not finite after an RK4 step of {dt:g} s from t = {t:g} s; "
            "it is left as it was before the step"
        )

    def advance(self, accel: Acceleration, t: float, dt: float) -> float:
        """Advance by ``dt`` [s] from ``t`` with ``tau0`` held; returns the new time.

        Raises:
            PlantError: more than ``max_substeps`` sub-steps needed, or a non-finite state
                (the state is left as it was).
        """
        n_sub = self.plan(dt)
        self.last_substeps = n_sub
        h = dt / n_sub
        h2, h6 = 0.5 * h, h / 6.0
        c, nu, cs, nus = self.c, self.nu, self._cs, self._nus
        acc_c, acc_nu, tau0, D, tau, dc = (self._acc_c, self._acc_nu, self.tau0, self.D,
                                           self._tau, self._dc)  # fmt: skip
        R, W, angular, stage = self.R, self.W, self.angular, _nh_stage
        start = (c.copy(), nu.copy(), self._fastest, t) if n_sub > 1 else None
        # The first stage's torque: tau0 itself without friction (accel does not write into
        # it); with friction, tau0 + D nu, which _nh_last leaves for the sub-steps after.
        if self._damped:
            with_friction(tau0, D, nu, tau)
        tau_first = tau if self._damped else tau0
        keep = (self.c_start, self.nu_start, self.first_accel)
        for _ in range(n_sub):
            a = accel(c, nu, tau_first, t)
            _nh_first(c, nu, a, h2, acc_c, acc_nu, cs, nus, tau0, D, tau, R, W, dc, *keep)
            keep = self._scratch
            a = accel(cs, nus, tau, t + h2)
            stage(c, nu, cs, nus, a, 2.0, h2, acc_c, acc_nu, tau0, D, tau, R, W, dc)
            a = accel(cs, nus, tau, t + h2)
            stage(c, nu, cs, nus, a, 2.0, h, acc_c, acc_nu, tau0, D, tau, R, W, dc)
            fastest = _nh_last(c, nu, cs, nus, accel(cs, nus, tau, t + h), acc_c, acc_nu, h6,
                               angular, R, W, dc, tau0, D, tau)  # fmt: skip
            if fastest != fastest:
                raise self.not_finite(start, t, dt)
            self._fastest = fastest
            t += h
        return t
