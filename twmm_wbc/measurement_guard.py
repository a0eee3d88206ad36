"""Invalid measurements: reject them, predict through them, stop the robot if they persist.

A sample is rejected when a value is not finite, or when the pitch or its rate jumps further
from the last accepted state than the dynamics allow in one tick. A rejected value is replaced
by a prediction from the last accepted state:

* wheel and arm encoders: integrated at their last rates;
* the pitch: its acceleration from the exact reduced dynamics, rows theta_w + q0 (the motor
  torque cancels there, since it reacts on the body), with the wheel and arm accelerations the
  encoders measure, then integrated: no torque and no balance law enter the prediction.

While a dropout lasts less than ``predict_time`` the controller goes on with its command; then
it makes a controlled stop (it keeps balancing and brakes the base to rest in velocity mode,
and once the samples are good again it filters the pitch reference back to the command);
beyond ``fault_time`` it latches the status ``"sensor-fault"`` (still balancing on the
prediction, never NaN) so that the caller can end the run. Each dropout is logged with its
start time, the fields and the kind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import TwmmInputError
from .jit import kernel
from .state import PhysicalState
from .validation import positive_fields

#: statuses, in order of severity (the controller's log reports the index)
STATUSES = ("ok", "predicting", "stopping", "sensor-fault")
#: bits of a rejected sample: pitch, pitch rate, wheel encoder, arm encoders
BAD_Q0, BAD_DQ0, BAD_WHEEL, BAD_ARM = 1, 2, 4, 8
_FIELDS = ((BAD_Q0, "q0"), (BAD_DQ0, "dq0"), (BAD_WHEEL, "x/theta_w/dx"), (BAD_ARM, "q/dq"))
#: the most dropouts kept in :attr:`MeasurementGuard.faults` (the count goes on)
MAX_FAULTS = 1000


@dataclass(frozen=True)
class GuardConfig:
    """Limits of the measurement guard.

    Attributes:
        max_jump_q0 [rad]: largest accepted distance of the pitch from its one-tick prediction.
        max_jump_dq0 [rad/s]: likewise for the pitch rate.
        predict_time [s]: dropouts shorter than this are bridged with the command unchanged.
        fault_time [s]: a dropout longer than this latches ``"sensor-fault"``.
    """

    max_jump_q0: float = 0.05
    max_jump_dq0: float = 2.0
    predict_time: float = 0.25
    fault_time: float = 1.0

    def __post_init__(self) -> None:
        positive_fields(self, "max_jump_q0", "max_jump_dq0", "predict_time", "fault_time")


@dataclass
class Fault:
    """One dropout: when it began [s since reset], what was rejected, why, for how long [s]."""

    t: float
    fields: str
    kind: str
    duration: float = 0.0


@kernel
def screen(last, limits, qr, vr, q, dq, x, theta_w, q0, dx, dq0):
    """Load a measurement into the reduced state (qr, vr) and return the bits of what must be
    rejected (0: all accepted, and ``last`` takes the sample).

    ``last`` = (x, theta_w, q0, dx, dq0, q.., dq..) of the last accepted state; ``limits`` =
    (R [m], dt [s], max_jump_q0 [rad], max_jump_dq0 [rad/s], length of the current dropout
    [s]); qr, vr: the controller's reduced state, filled with the measurement as it is.
    """
    n = q.shape[0]
    R, dt = limits[0], limits[1]
    tol = 1.0 + limits[4] / 0.01  # the prediction's uncertainty grows with the dropout
    tol_q0 = limits[2] * tol
    tol_dq0 = limits[3] * tol
    qr[0] = theta_w
    qr[1] = q0
    vr[0] = dx / R
    vr[1] = dq0
    bad = 0
    if not (math.isfinite(q0) and abs(q0 - (last[2] + last[4] * dt)) <= tol_q0):
        bad |= 1
    if not (math.isfinite(dq0) and abs(dq0 - last[4]) <= tol_dq0):
        bad |= 2
    if not (math.isfinite(x) and math.isfinite(theta_w) and math.isfinite(dx)):
        bad |= 4
    for i in range(n):
        qr[2 + i] = q[i]
        vr[2 + i] = dq[i]
        if not (math.isfinite(q[i]) and math.isfinite(dq[i])):
            bad |= 8
    if bad == 0:
        last[0] = x
        last[1] = theta_w
        last[2] = q0
        last[3] = dx
        last[4] = dq0
        for i in range(n):
            last[5 + i] = q[i]
            last[5 + n + i] = dq[i]
    return bad


class MeasurementGuard:
    """Screens each measurement and replaces what it rejects (see the module docstring).

    Args:
        robot: the controller's model (for the pitch prediction); config: limits;
        dt: control period [s].
    """

    def __init__(self, robot, config: GuardConfig | None = None, dt: float = 1e-3):
        self.robot = robot
        self.config = config or GuardConfig()
        self.dt = dt
        n = robot.n_arm
        self._last = np.zeros(5 + 2 * n)
        self._n = n
        self.status = "ok"
        #: whether the controller must make a controlled stop (status stopping or sensor-fault)
        self.stopping = False
        self._limits = np.array([robot.R, dt, self.config.max_jump_q0, self.config.max_jump_dq0,
                                 0.0])  # fmt: skip
        self.faults: list[Fault] = []
        self.fault_count = 0
        self.bad_time = 0.0  # length of the current dropout [s]
        self.rejected = 0  # bits of this tick's rejection
        self._t = 0.0

    def reset(self, meas: PhysicalState) -> None:
        """Start from a measurement that must be valid (the initial state)."""
        n = self._n
        values = [meas.x, meas.theta_w, meas.q0, meas.dx, meas.dq0, *meas.q, *meas.dq]
        if not all(math.isfinite(v) for v in values):
            raise TwmmInputError(
                "initial measurement: every value must be finite (the controller starts from "
                "it); give a valid first sample"
            )
        self._last[:5] = values[:5]
        self._last[5 : 5 + n] = meas.q
        self._last[5 + n :] = meas.dq
        self.status = "ok"
        self.stopping = False
        self.faults = []
        self.fault_count = 0
        self.bad_time = 0.0
        self._limits[4] = 0.0
        self.rejected = 0
        self._t = 0.0

    @property
    def severity(self) -> int:
        """Index of :attr:`status` in :data:`STATUSES`."""
        return STATUSES.index(self.status)

    @property
    def x(self) -> float:
        """The axle position [m] of the last accepted (or predicted) state."""
        return float(self._last[0])

    @property
    def dx(self) -> float:
        """The axle velocity [m/s] of the last accepted (or predicted) state."""
        return float(self._last[3])

    def load(self, meas: PhysicalState, qr: np.ndarray, vr: np.ndarray) -> int:
        """Fill the reduced state (qr, vr) from ``meas``, with predictions in place of what is
        rejected; returns the bits of the rejected fields (0 on the normal path)."""
        c, dt = self.config, self.dt
        n = self._n
        if len(meas.q) != n or len(meas.dq) != n:  # the kernel indexes without bounds checks
            raise TwmmInputError(
                f"measurement.q, .dq: expected {n} values each (one per arm joint), "
                f"got {len(meas.q)} and {len(meas.dq)}"
            )
        t = self._t
        self._t = t + dt
        try:
            bad = screen(self._last, self._limits, qr, vr, meas.q, meas.dq, meas.x,
                         meas.theta_w, meas.q0, meas.dx, meas.dq0)  # fmt: skip
        except (TypeError, ValueError):  # not even numbers of the right kind
            bad = BAD_Q0 | BAD_DQ0 | BAD_WHEEL | BAD_ARM
        self.rejected = bad
        if bad == 0:
            if self.bad_time > 0.0:
                self.bad_time = 0.0
                self._limits[4] = 0.0
                if self.status != "sensor-fault":
                    self.status = "ok"
                    self.stopping = False
            return 0
        if self.bad_time == 0.0:
            self.fault_count += 1
            if len(self.faults) < MAX_FAULTS:
                kind = "non-finite" if not _all_finite(meas) else "jump"
                fields = ", ".join(name for bit, name in _FIELDS if bad & bit)
                self.faults.append(Fault(t, fields, kind))
        self.bad_time += dt
        self._limits[4] = self.bad_time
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
        self._repair(meas, bad, qr, vr)
        return bad

    def check(self, meas: PhysicalState) -> PhysicalState:
        """The measurement with predictions in place of what is rejected (a new state)."""
        n = self._n
        qr, vr = np.zeros(2 + n), np.zeros(2 + n)
        self.load(meas, qr, vr)
        R = self.robot.R
        return PhysicalState.trusted(self.x, qr[0], qr[1], qr[2:].copy(), R * vr[0], vr[1],
                                     vr[2:].copy())  # fmt: skip

    def _repair(self, meas: PhysicalState, bad: int, qr: np.ndarray, vr: np.ndarray) -> None:
        """Accepted fields from ``meas``, predictions for the rest, into (qr, vr); the result
        becomes the last accepted state."""
        r, dt, n, last = self.robot, self.dt, self._n, self._last
        x0, th0, q00, dx0, dq00 = last[:5]
        q_last, dq_last = last[5 : 5 + n], last[5 + n :]
        if bad & BAD_WHEEL:
            dx, x, th = dx0, x0 + dx0 * dt, th0 + dx0 / r.R * dt
        else:
            dx, x, th = float(meas.dx), float(meas.x), float(meas.theta_w)
        if bad & BAD_ARM:
            dq, q = dq_last.copy(), q_last + dq_last * dt
        else:
            dq, q = np.array(meas.dq, dtype=float), np.array(meas.q, dtype=float)
        # pitch acceleration from rows theta_w + q0 of M a + h = S^T tau (the motor cancels)
        qr[0], qr[1], qr[2:] = th, q00, q
        vr[0], vr[1], vr[2:] = dx / r.R, dq00, dq
        M, h = r.mass_matrix(qr), r.nonlinear_effects(qr, vr)
        a_w = (dx - dx0) / (r.R * dt)
        a_arm = (dq - dq_last) / dt
        row = M[0] + M[1]
        a0 = -(h[0] + h[1] + row[0] * a_w + row[2:] @ a_arm) / row[1]
        dq0 = dq00 + a0 * dt if bad & BAD_DQ0 else float(meas.dq0)
        q0 = q00 + 0.5 * (dq00 + dq0) * dt if bad & BAD_Q0 else float(meas.q0)
        qr[1], vr[1] = q0, dq0
        last[:5] = (x, th, q0, dx, dq0)
        last[5 : 5 + n] = q
        last[5 + n :] = dq


def _all_finite(meas: PhysicalState) -> bool:
    try:
        values = [meas.x, meas.theta_w, meas.q0, meas.dx, meas.dq0, *meas.q, *meas.dq]
        return all(math.isfinite(float(v)) for v in values)
    except (TypeError, ValueError):
        return False
