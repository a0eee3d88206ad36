"""A target as a function of time: :class:`Trajectory`, built from samples, and
:func:`fill_command`, which writes trajectories at t into a controller command.

Two interpolations, named as such:

- ``"linear"``: piecewise linear between the samples; the rate is the segment's slope, the
  acceleration zero (the derivative of the piecewise constant rate between the samples).
- ``"cubic"``: the **clamped cubic spline** through the samples with zero rate at both ends:
  one cubic per segment, value, rate and acceleration continuous at every inner sample (C2),
  and the rate zero at the first and the last sample, so that the held end values outside
  the samples join it with a continuous rate (the acceleration steps there).

Outside ``[t[0], t[-1]]`` the end value is held with zero rate and acceleration. Value, rate
and acceleration are those of one polynomial per segment, so each is the time derivative of
the one before it. The scenario files' ``kind = "table"`` signal
(:mod:`twmm_wbc.sim.scenario.signals`) is a :class:`Trajectory`.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping

import numpy as np

from ..errors import TwmmInputError

__all__ = ["COMMAND_RATES", "INTERPOLATIONS", "Trajectory", "fill_command"]

#: the interpolations a :class:`Trajectory` knows
INTERPOLATIONS = ("linear", "cubic")
#: the most samples of one trajectory (the cubic's solve is linear in them)
MAX_SAMPLES = 100_000


def _samples(t, values) -> tuple[np.ndarray, np.ndarray]:
    """The sample times [s] and values (N x d) after checking them.

    Raises:
        TwmmInputError: naming ``t`` or ``values`` and the offending index.
    """
    try:
        ts = np.asarray(t, dtype=float)
        ys = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TwmmInputError(f"t, values: expected numbers, got {t!r} and {values!r}") from exc
    if ts.ndim != 1 or not 2 <= ts.size <= MAX_SAMPLES:
        raise TwmmInputError(
            f"t: expected a list of 2 to {MAX_SAMPLES} times, got shape {ts.shape}"
        )
    if ys.ndim not in (1, 2) or ys.shape[0] != ts.size:
        raise TwmmInputError(
            f"values: expected one value (or vector) per time, {ts.size} of them, got an array "
            f"of shape {ys.shape}"
        )
    for name, arr in (("t", ts), ("values", ys)):
        bad = np.flatnonzero(~np.isfinite(arr.reshape(arr.shape[0], -1)).all(axis=1))
        if bad.size:
            raise TwmmInputError(f"{name}[{bad[0]}]: must be finite, got {arr[bad[0]]}")
    steps = np.flatnonzero(np.diff(ts) <= 0.0)
    if steps.size:
        i = int(steps[0]) + 1
        raise TwmmInputError(
            f"t[{i}]: the times must be strictly increasing, got {ts[i]:g} s after {ts[i - 1]:g} s"
        )
    return ts, ys.reshape(ts.size, -1)


def _clamped_second_derivatives(h: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The clamped spline's second derivatives at the samples (zero end rates).

    Args:
        h: the segments' lengths [s] (N - 1); d: the segments' slopes (N - 1 x dim).

    Returns:
        M: the second derivatives at the N samples (N x dim), by the tridiagonal (Thomas)
        solve of h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1})
        with the ends' 2 h_0 M_0 + h_0 M_1 = 6 d_0 and h M_{N-2} + 2 h M_{N-1} = -6 d_{N-2}.
    """
    n = h.size + 1
    lower = np.zeros(n)
    diag = np.zeros(n)
    upper = np.zeros(n)
    rhs = np.zeros((n, d.shape[1]))
    diag[0], upper[0], rhs[0] = 2.0 * h[0], h[0], 6.0 * d[0]
    diag[-1], lower[-1], rhs[-1] = 2.0 * h[-1], h[-1], -6.0 * d[-1]
    lower[1:-1], upper[1:-1] = h[:-1], h[1:]
    diag[1:-1] = 2.0 * (h[:-1] + h[1:])
    rhs[1:-1] = 6.0 * (d[1:] - d[:-1])
    for i in range(1, n):  # forward elimination (diagonally dominant: no pivoting)
        f = lower[i] / diag[i - 1]
        diag[i] -= f * upper[i - 1]
        rhs[i] -= f * rhs[i - 1]
    m = np.zeros_like(rhs)
    m[-1] = rhs[-1] / diag[-1]
    for i in range(n - 2, -1, -1):
        m[i] = (rhs[i] - upper[i] * m[i + 1]) / diag[i]
    return m


class Trajectory:
    """A scalar or vector target through samples, with its rate and acceleration (module
    docstring).

    Args:
        t: the sample times [s], strictly increasing, at least 2.
        values: one value (scalar trajectory) or one vector (vector trajectory) per time, in
            the target's unit.
        interpolation: ``"linear"`` or ``"cubic"`` (the clamped cubic spline).

    Raises:
        TwmmInputError: naming ``t``, ``values`` or ``interpolation``.
    """

    def __init__(self, t, values, interpolation: str = "linear"):
        if interpolation not in INTERPOLATIONS:
            raise TwmmInputError(
                f"interpolation: {interpolation!r} is not one of {', '.join(INTERPOLATIONS)}"
            )
        self.scalar = np.ndim(values) == 1
        ts, ys = _samples(t, values)
        self.interpolation = interpolation
        self.t = ts
        self.values = ys[:, 0].copy() if self.scalar else ys
        h = np.diff(ts)[:, None]
        d = np.diff(ys, axis=0) / h
        coef = np.zeros((ts.size - 1, 4, ys.shape[1]))  # a + b u + c u^2 + e u^3, u = t - t_i
        coef[:, 0] = ys[:-1]
        if interpolation == "linear":
            coef[:, 1] = d
        else:
            m = _clamped_second_derivatives(h[:, 0], d)
            coef[:, 1] = d - h * (2.0 * m[:-1] + m[1:]) / 6.0
            coef[:, 2] = 0.5 * m[:-1]
            coef[:, 3] = (m[1:] - m[:-1]) / (6.0 * h)
        self._coef = coef
        self._times = ts.tolist()  # bisect on a list: the per-tick lookup without numpy
        # a scalar trajectory's coefficients as floats: its at() does no array arithmetic
        self._rows = [tuple(r) for r in coef[:, :, 0].tolist()] if self.scalar else []
        self._first, self._last = ys[0].copy(), ys[-1].copy()

    @property
    def start(self) -> float:
        """The first sample's time [s]."""
        return self._times[0]

    @property
    def stop(self) -> float:
        """The last sample's time [s]."""
        return self._times[-1]

    def at(self, t: float):
        """(value, rate, acceleration) at ``t`` [s]: floats for a scalar trajectory, arrays
        (new ones each call) for a vector one; the end values with zero rates outside the
        samples."""
        times = self._times
        if t < times[0] or t >= times[-1]:
            end = self._first if t < times[0] else self._last
            if self.scalar:
                return float(end[0]), 0.0, 0.0
            return end.copy(), np.zeros_like(end), np.zeros_like(end)
        i = bisect.bisect_right(times, t) - 1
        u = t - times[i]
        if self.scalar:
            a, b, c, e = self._rows[i]
            return (
                a + u * (b + u * (c + u * e)),
                b + u * (2.0 * c + 3.0 * u * e),
                2.0 * c + 6.0 * u * e,
            )
        a, b, c, e = self._coef[i]
        return a + u * (b + u * (c + u * e)), b + u * (2.0 * c + 3.0 * u * e), 2.0 * c + 6.0 * u * e

    __call__ = at

    def position(self, t: float):
        """The value at ``t`` [s]."""
        return self.at(t)[0]

    def velocity(self, t: float):
        """The rate at ``t`` [s] (the value's unit per second)."""
        return self.at(t)[1]

    def acceleration(self, t: float):
        """The acceleration at ``t`` [s] (the value's unit per second squared)."""
        return self.at(t)[2]

    def extrema(self) -> tuple[np.ndarray, np.ndarray]:
        """The smallest and largest value the trajectory takes, per component (with the
        cubic's overshoot between the samples): two arrays of the values' width."""
        coef = self._coef
        h = np.diff(self.t)
        lo, hi = self.values.reshape(self.t.size, -1).min(0), self.values.reshape(
            self.t.size, -1).max(0)  # fmt: skip
        if self.interpolation == "linear":
            return lo, hi
        for k in range(coef.shape[2]):  # the roots of b + 2 c u + 3 e u^2 inside each segment
            for i in range(coef.shape[0]):
                a, b, c, e = coef[i, :, k]
                for u in _roots(3.0 * e, 2.0 * c, b):
                    if 0.0 < u < h[i]:
                        y = a + u * (b + u * (c + u * e))
                        lo[k], hi[k] = min(lo[k], y), max(hi[k], y)
        return lo, hi


def _roots(a: float, b: float, c: float) -> tuple[float, ...]:
    """The real roots of a u^2 + b u + c (all of a line's; none of a constant)."""
    if abs(a) < 1e-300:
        return () if abs(b) < 1e-300 else (-c / b,)
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return ()
    s = math.sqrt(disc)
    return ((-b - s) / (2.0 * a), (-b + s) / (2.0 * a))


#: the command fields a trajectory fills: name -> (value, rate, acceleration) fields (None:
#: the command has no such field)
COMMAND_RATES = {
    "q0": ("q0", "dq0", "ddq0"),
    "v": ("v", None, None),
    "w": ("w", None, None),
    "x_cog": ("x_cog", "dx_cog", "ddx_cog"),
    "y_cog": ("y_cog", "dy_cog", "ddy_cog"),
    "z_cog": ("z_cog", "dz_cog", "ddz_cog"),
}


def fill_command(cmd, t: float, trajectories: Mapping[str, Trajectory]):
    """Write each scalar trajectory's value at ``t`` [s], and its rate and acceleration where
    the command has fields for them, into ``cmd`` (a :class:`~twmm_wbc.Command` or
    :class:`~twmm_wbc.Command`).

    Args:
        cmd: the command, changed in place; t: the time [s].
        trajectories: command field (a key of :data:`COMMAND_RATES`: ``q0`` [rad], ``v``
            [m/s], ``w`` [rad/s], ``x_cog``, ``y_cog``, ``z_cog`` [m]) -> its trajectory.

    Returns:
        ``cmd``.

    Raises:
        TwmmInputError: a name that is not a field of ``cmd``'s, or a vector trajectory.
    """
    for name, traj in trajectories.items():
        fields = COMMAND_RATES.get(name)
        if fields is None or not hasattr(cmd, fields[0]):
            allowed = [k for k, f in COMMAND_RATES.items() if hasattr(cmd, f[0])]
            raise TwmmInputError(
                f"trajectories: {name!r} is not a command field of {type(cmd).__name__}; "
                f"allowed: {', '.join(allowed)}"
            )
        if not isinstance(traj, Trajectory) or not traj.scalar:
            raise TwmmInputError(f"trajectories[{name!r}]: expected a scalar Trajectory")
        for field, x in zip(fields, traj.at(t), strict=True):
            if field is not None:
                setattr(cmd, field, x)
    return cmd
