"""Invalid measurements: reject them, predict through them, stop the robot if they persist.

One guard for the planar robot and the 3D robot (a :class:`~twmm_wbc.robot.state.State` each; the
planar robot's drives straight and is read by its planar names). A sample's fields form pairs
(an angle and its rate): the pitch (q0, dq0), the base (planar: x, theta_w, dx; 3D: x, y, psi,
theta_r, theta_l, v, dpsi) and each arm joint (q_i, dq_i). A pair is rejected when

* a value is not finite;
* it jumps: the pitch or an arm joint lies further from its one-tick prediction than the
  dynamics allow (the bound grows with the time predicted, so that the first good sample
  after a dropout is accepted against the prediction, not against a stale value);
* it is stale: a value (the pitch, its rate, an arm angle or rate; the base as a whole)
  comes again bit for bit ``stale_ticks`` times in a row while its pair's rate says it moves
  (a frozen sensor: a moving body's angle changes every tick, and a rate that stays exactly
  constant means an exactly zero acceleration, which a driven body never has). A pair at
  rest (rate below ``stale_rate``) may repeat: a noise-free robot holding a joint still
  does. A sensor that holds each sample for k ticks (a lower sample rate) repeats it k - 1
  times legitimately (:meth:`MeasurementGuard.expect_hold`).

A rejected value is replaced by a prediction from the last accepted state:

* base and arm: integrated at their last rates;
* the pitch: its acceleration from the exact reduced dynamics, in the combination of rows
  where the wheel motors' torque cancels (it reacts on the body: planar rows theta_w + q0,
  3D rows R v + q0), with the wheel and arm accelerations the encoders measure, then
  integrated: no torque and no balance law enter the prediction.

While a dropout lasts less than ``predict_time`` the controller goes on with its command; then
it makes a controlled stop (it keeps balancing and brakes the base to rest in velocity mode,
and once the samples are good again it filters the pitch reference back to the command);
beyond ``fault_time`` it latches the status ``"sensor-fault"`` (still balancing on the
prediction, never NaN) so that the caller can end the run. Each dropout is logged with its
start time, the fields and the kind ("non-finite", "stale" or "jump").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..compiled.jit import ENABLED
from ..errors import TwmmInputError
from ..robot.state import State
from ..validation import positive_fields
from .guard_samples import N_LIMITS, screen, view_of

#: statuses, in order of severity (the controller's log reports the index)
STATUSES = ("ok", "predicting", "stopping", "sensor-fault")
#: bits of a rejected sample: pitch, pitch rate, base (wheel encoders), arm encoders; and
#: STALE: a pair was rejected as a frozen repeat
BAD_Q0, BAD_DQ0, BAD_WHEEL, BAD_ARM, STALE = 1, 2, 4, 8, 16
_ALL_BAD = BAD_Q0 | BAD_DQ0 | BAD_WHEEL | BAD_ARM
#: the most dropouts kept in :attr:`MeasurementGuard.faults` (the count goes on)
MAX_FAULTS = 1000
# entries of MeasurementGuard._limits (the screening kernel's parameters)
_DT, _JUMP_Q0, _JUMP_DQ0, _BAD_TIME, _STALE_N, _STALE_RATE, _JUMP_Q, _JUMP_DQ = range(N_LIMITS)

_KERNEL_ERRORS: tuple[type[Exception], ...] = (TypeError, ValueError)
if ENABLED:  # a value of the wrong kind fails numba's typing, not Python's
    from numba.core.errors import TypingError

    _KERNEL_ERRORS += (TypingError,)


@dataclass(frozen=True)
class GuardConfig:
    """Limits of the measurement guard.

    Attributes:
        max_jump_q0 [rad]: largest accepted distance of the pitch from its one-tick prediction.
        max_jump_dq0 [rad/s]: likewise for the pitch rate.
        max_jump_q [rad], max_jump_dq [rad/s]: likewise for each arm joint's angle and rate.
        predict_time [s]: dropouts shorter than this are bridged with the command unchanged.
        fault_time [s]: a dropout longer than this latches ``"sensor-fault"``.
        stale_ticks: a pair that comes again unchanged this many ticks in a row, while its
            rate is above ``stale_rate``, is a frozen sensor (an integer >= 1).
        stale_rate [rad/s or m/s]: a pair whose rate is at most this is at rest and may repeat.
    """

    max_jump_q0: float = 0.05
    max_jump_dq0: float = 2.0
    predict_time: float = 0.25
    fault_time: float = 1.0
    stale_ticks: int = 5
    stale_rate: float = 1e-6
    max_jump_q: float = 0.1
    max_jump_dq: float = 10.0

    def __post_init__(self) -> None:
        positive_fields(self, "max_jump_q0", "max_jump_dq0", "predict_time", "fault_time",
                        "stale_rate", "max_jump_q", "max_jump_dq")  # fmt: skip
        n = self.stale_ticks
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise TwmmInputError(f"stale_ticks: expected an integer >= 1 (ticks), got {n!r}")


@dataclass
class Fault:
    """One dropout: when it began [s since reset], what was rejected, why, for how long [s]."""

    t: float
    fields: str
    kind: str
    duration: float = 0.0


class MeasurementGuard:
    """Screens each measurement and replaces what it rejects (see the module docstring).

    Args:
        robot: the controller's model (for the pitch prediction), a
            :class:`~twmm_wbc.robot.robot.Robot`.
        config: limits.
        dt: control period [s].
    """

    def __init__(self, robot, config: GuardConfig | None = None, dt: float = 1e-3):
        self.robot = robot
        self.config = c = config or GuardConfig()
        self.dt = dt
        self._view = view_of(robot)
        n = robot.n_arm
        self._n = n
        nb, nr = self._view.n_pos, self._view.n_rate
        self._nb, self._nr = nb, nr
        self._a = 2 + nb + nr  # where the arm's angles start in _last
        m = self._a + 2 * n
        #: the screening kernel's state: limits, last, prev, reps, arm_bad (views below)
        self._buf = np.zeros(N_LIMITS + 2 * m + 3 + 3 * n)
        b = self._buf
        self._limits, self._last = b[:N_LIMITS], b[N_LIMITS : N_LIMITS + m]
        self._prev = b[N_LIMITS + m : N_LIMITS + 2 * m]
        self._reps = b[N_LIMITS + 2 * m : N_LIMITS + 2 * m + 3 + 2 * n]
        self._arm_bad = b[N_LIMITS + 2 * m + 3 + 2 * n :]
        self.status = "ok"
        #: whether the controller must make a controlled stop (status stopping or sensor-fault)
        self.stopping = False
        self._limits[:] = (dt, c.max_jump_q0, c.max_jump_dq0, 0.0, c.stale_ticks, c.stale_rate,
                           c.max_jump_q, c.max_jump_dq)  # fmt: skip
        self.faults: list[Fault] = []
        self.fault_count = 0
        self.bad_time = 0.0  # length of the current dropout [s]
        self.rejected = 0  # bits of this tick's rejection
        self._t = 0.0
        self._tau = None  # the last torques the controller applied (see applied)

    def applied(self, tau):
        """Note the motor torques the controller returns this tick (a
        :class:`~twmm_wbc.control.command.Torques`): when the encoders are rejected too, the
        prediction integrates the forward dynamics under them. Returns ``tau``."""
        self._tau = tau
        return tau

    def expect_hold(self, ticks: int) -> None:
        """Accept that a sensor holds each sample for ``ticks`` control ticks (a lower sample
        rate, a zero-order hold): a pair is then stale only after ``stale_ticks`` repeats
        beyond the hold's ``ticks - 1``."""
        self._limits[_STALE_N] = self.config.stale_ticks + max(int(ticks), 1) - 1

    def reset(self, meas) -> None:
        """Start from a measurement that must be valid (the initial state).

        Raises:
            TwmmInputError: a value is not finite.
        """
        q0, dq0, pos, rates, q, dq = self._view.split(meas)
        values = [q0, dq0, *pos, *rates, *q, *dq]
        if not all(math.isfinite(v) for v in values):
            raise TwmmInputError(
                "initial measurement: every value must be finite (the controller starts from "
                "it); give a valid first sample"
            )
        self._last[:] = values
        self._prev[:] = values
        self._reps[:] = 0
        self.status = "ok"
        self.stopping = False
        self.faults = []
        self.fault_count = 0
        self.bad_time = 0.0
        self._limits[_BAD_TIME] = 0.0
        self.rejected = 0
        self._t = 0.0
        self._tau = None

    @property
    def severity(self) -> int:
        """Index of :attr:`status` in :data:`STATUSES`."""
        return STATUSES.index(self.status)

    @property
    def x(self) -> float:
        """The axle position x [m] of the last accepted (or predicted) state."""
        return float(self._last[2])

    @property
    def dx(self) -> float:
        """The planar axle velocity [m/s] of the last accepted (or predicted) state (3D: the
        forward speed v)."""
        return float(self._last[2 + self._nb])

    def load(self, meas: State, qr: np.ndarray, vr: np.ndarray) -> int:
        """Fill the planar reduced state (qr, vr) from ``meas``, with predictions in place of
        what is rejected; returns the bits of the rejected fields (0 on the normal path).

        Raises:
            TwmmInputError: ``meas.q``, ``meas.dq`` are not one value per arm joint.
        """
        self._check_arm(meas.q, meas.dq)
        bad = self._screen(screen, (qr, vr, meas.q, meas.dq, meas.x, meas.theta_w, meas.q0,
                                    meas.dx, meas.dq0, self.robot.R))  # fmt: skip
        if bad == 0:
            return 0
        state = self._reject(meas, bad)
        qr[0], qr[1], qr[2:] = state.theta_w, state.q0, state.q
        vr[0], vr[1], vr[2:] = state.dx / self.robot.R, state.dq0, state.dq
        return bad

    def check(self, meas, q: np.ndarray | None = None, dq: np.ndarray | None = None):
        """The measurement itself when every value is accepted, else a new state with
        predictions in place of what is rejected.

        Args:
            meas: a :class:`~twmm_wbc.robot.state.State` of this robot.
            q, dq: its arm angles and rates as float arrays of the arm's size, if the caller
                has them checked.

        Raises:
            TwmmInputError: the arm's angles or rates are not one value per joint.
        """
        if q is None or dq is None:  # (else the caller checked them)
            q, dq = meas.q, meas.dq
            self._check_arm(q, dq)
        return self.check_by(self._view.screen, meas, (meas, q, dq))

    def check_by(self, kernel, meas, args: tuple):
        """:meth:`check` of ``meas`` screened by ``kernel(buf, *args)``: a kernel that
        screens the sample's values as this guard's view does (the view's ``screen``, or a
        kernel that calls :func:`~twmm_wbc.control.guard_samples.screen3d` on them and does more
        with an accepted sample, as the compiled tick's
        :func:`~twmm_wbc.compiled.tick.screen_and_load`) and returns the rejected bits.

        Args:
            kernel: the screening kernel; meas: the measurement; args: the kernel's
                arguments after the guard's buffer, a tuple (arm arrays checked by the
                caller).

        Returns:
            ``meas`` itself when every value is accepted, else a new state with predictions
            in place of what is rejected.
        """
        if self._screen(kernel, args) == 0:
            return meas
        return self._reject(meas, self.rejected)

    def _screen(self, kernel, args: tuple) -> int:
        """One tick of ``kernel(buf, *args)``: the bits it rejects (all, for values that are
        not numbers of the right kind); a clean sample ends a dropout."""
        self._t += self.dt
        try:
            bad = kernel(self._buf, *args)
        except _KERNEL_ERRORS:  # not even numbers of the right kind
            bad = _ALL_BAD
            self._arm_bad[:] = 1.0
        self.rejected = bad
        if bad == 0 and self.bad_time > 0.0:
            self._recovered()
        return bad

    def _check_arm(self, q, dq) -> None:
        n = self._n
        if len(q) != n or len(dq) != n:  # the kernel indexes without bounds checks
            raise TwmmInputError(
                f"measurement.q, .dq: expected {n} values each (one per arm joint), "
                f"got {len(q)} and {len(dq)}"
            )

    def _recovered(self) -> None:
        """A good sample after a dropout: the dropout ends (a latched fault stays)."""
        self.bad_time = 0.0
        self._limits[_BAD_TIME] = 0.0
        if self.status != "sensor-fault":
            self.status = "ok"
            self.stopping = False

    def _reject(self, meas, bad: int):
        """Log the rejection, advance the status, and return the repaired state."""
        c = self.config
        if self.bad_time == 0.0:
            self.fault_count += 1
            if len(self.faults) < MAX_FAULTS:
                self.faults.append(Fault(self._t - self.dt, self._field_names(bad),
                                         _kind(meas, bad)))  # fmt: skip
        self.bad_time += self.dt
        self._limits[_BAD_TIME] = self.bad_time
        if self.faults:
            self.faults[-1].duration = self.bad_time
        if self.status != "sensor-fault":
            if self.bad_time > c.fault_time:
                self.status = "sensor-fault"
            elif self.bad_time > c.predict_time:
                self.status = "stopping"
            else:
                self.status = "predicting"
        self.stopping = self.status in ("stopping", "sensor-fault")
        return self._repair(meas, bad)

    def _field_names(self, bad: int) -> str:
        pairs = ((BAD_Q0, "q0"), (BAD_DQ0, "dq0"), (BAD_WHEEL, self._view.base_fields))
        names = [name for bit, name in pairs if bad & bit]
        if bad & BAD_ARM:
            names.append("q/dq")
        return ", ".join(names)

    def _repair(self, meas, bad: int):
        """Accepted fields from ``meas``, predictions for the rest; the result becomes the
        last accepted state and is returned as a state of the measurement's kind."""
        view, dt, n, last = self._view, self.dt, self._n, self._last
        nb, a = self._nb, self._a
        q00, dq00 = float(last[0]), float(last[1])
        pos0, rates0 = last[2 : 2 + nb].tolist(), last[2 + nb : a].tolist()
        q_last, dq_last = last[a : a + n], last[a + n :]
        tau = self._tau
        # encoders rejected too: the forward dynamics under the applied torques
        fwd = None
        if bad & (BAD_WHEEL | BAD_ARM) and tau is not None:
            fwd = view.forward(q00, dq00, pos0, rates0, q_last, dq_last, tau)
        if bad & BAD_WHEEL:
            if fwd is None:
                pos, rates = view.advance(pos0, rates0, dt)
            else:
                rates = [v + a * dt for v, a in zip(rates0, fwd[0], strict=True)]
                mid = [0.5 * (v0 + v1) for v0, v1 in zip(rates0, rates, strict=True)]
                pos = view.advance(pos0, mid, dt)[0]
        else:
            _, _, pos, rates, _, _ = view.split(meas)
            pos, rates = [float(v) for v in pos], [float(v) for v in rates]
        if bad & BAD_ARM:
            keep = self._arm_bad == 0.0
            dq_pred = dq_last if fwd is None else dq_last + fwd[2] * dt
            dq = np.where(keep, _floats(meas.dq, n), dq_pred)
            q = np.where(keep, _floats(meas.q, n), q_last + 0.5 * (dq_last + dq_pred) * dt)
        else:
            dq, q = np.array(meas.dq, dtype=float), np.array(meas.q, dtype=float)
        if fwd is None:
            a_rates = [(v1 - v0) / dt for v1, v0 in zip(rates, rates0, strict=True)]
            a0 = view.pitch_acceleration(q00, dq00, pos, rates, q, dq, a_rates,
                                         (dq - dq_last) / dt)  # fmt: skip
        else:
            a0 = fwd[1]
        dq0 = dq00 + a0 * dt if bad & BAD_DQ0 else float(meas.dq0)
        q0 = q00 + 0.5 * (dq00 + dq0) * dt if bad & BAD_Q0 else float(meas.q0)
        last[0], last[1] = q0, dq0
        last[2 : 2 + nb], last[2 + nb : a] = pos, rates
        last[a : a + n], last[a + n :] = q, dq
        return view.build(q0, dq0, pos, rates, q, dq)


def _floats(values, n: int) -> np.ndarray:
    """``values`` as n floats; NaN where they are not numbers of the right kind."""
    try:
        out = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        return np.full(n, math.nan)
    return out if out.shape == (n,) else np.full(n, math.nan)


def _kind(meas, bad: int) -> str:
    """Why a sample was rejected: "non-finite", "stale" or "jump"."""
    try:
        values = [meas.q0, meas.dq0, *meas.q, *meas.dq]
        base = ("x", "theta_w", "dx", "y", "psi", "theta_r", "theta_l", "v", "dpsi")
        values += [getattr(meas, k) for k in base if k in vars(meas)]
        if not all(math.isfinite(float(v)) for v in values):
            return "non-finite"
    except (TypeError, ValueError):
        return "non-finite"
    return "stale" if bad & STALE else "jump"
