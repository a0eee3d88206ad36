"""Sensor models: sample rate (zero-order hold), white noise and delay on measured signals
(:class:`PitchSensor`), and the 3D base speed from the wheel encoders (:class:`SpeedSensor`)."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from twmm_wbc.control.traction import SpeedEstimator, TractionConfig
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.validation import as_scalar, non_negative, positive

from ..plant.engines import EXACT, MUJOCO

#: the longest delay line, in control ticks (it holds one sample a tick)
MAX_DELAY_TICKS = 10_000_000


@dataclass(frozen=True)
class SignalSpec:
    """How one signal is measured.

    Attributes:
        rate: sample rate [Hz]; None = every control tick.
        noise: white-noise standard deviation (in the signal's unit: rad or rad/s).
        delay: transport delay [s].
        dropouts: ``(start, duration)`` windows [s] in which the sensor returns NaN (fault
            injection: a glitch, a dropped message, a dead sensor).
        frozen: ``(start, duration)`` windows [s] in which the sensor repeats the sample it
            gave at the window's start (a stuck driver, a message replayed).
    """

    rate: float | None = None
    noise: float = 0.0
    delay: float = 0.0
    dropouts: tuple[tuple[float, float], ...] = ()
    frozen: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        if self.rate is not None:
            positive("rate", self.rate)
        non_negative("noise", self.noise)
        non_negative("delay", self.delay)
        for name in ("dropouts", "frozen"):
            object.__setattr__(self, name, _windows(name, getattr(self, name)))

    def dropped(self, t: float) -> bool:
        """Whether the sensor returns NaN at time ``t`` [s]."""
        return _inside(t, self.dropouts)

    def frozen_at(self, t: float) -> bool:
        """Whether the sensor repeats its last sample at time ``t`` [s] (a frozen window)."""
        return _inside(t, self.frozen)


def _inside(t: float, windows: tuple[tuple[float, float], ...]) -> bool:
    return any(s - 1e-12 <= t < s + d - 1e-12 for s, d in windows)


def _windows(name: str, value) -> tuple[tuple[float, float], ...]:
    """``value`` as ``(start, duration)`` pairs [s] (start >= 0, duration > 0)."""
    try:
        windows = [tuple(w) for w in value]
    except TypeError:
        raise TwmmInputError(
            f"{name}: expected (start, duration) pairs [s], got {value!r}"
        ) from None
    for i, window in enumerate(windows):
        if len(window) != 2:
            raise TwmmInputError(f"{name}[{i}]: expected (start, duration) [s], got {window!r}")
        non_negative(f"{name}[{i}].start", window[0])
        positive(f"{name}[{i}].duration", window[1])
    return tuple((float(s), float(d)) for s, d in windows)


class PitchSensor:
    """The pitch sensor (the paper's robot: a 60 Hz inclinometer, angle and rate).

    Encoders (wheels, arm) are exact at the control rate; q0 and dq0 go through this model:
    delayed by ``delay``, sampled at ``rate`` and held, with white noise added at each sample.

    Args:
        q0, dq0: the specs of the angle and rate channels.
        dt: control period [s]; seed: noise seed.
    """

    def __init__(self, q0: SignalSpec | None = None, dq0: SignalSpec | None = None,
                 dt: float = 1e-3, seed: int = 0):  # fmt: skip
        self.specs = {"q0": q0 or SignalSpec(), "dq0": dq0 or SignalSpec()}
        self.dt = positive("dt", dt)
        for name, spec in self.specs.items():
            if spec.delay / self.dt > MAX_DELAY_TICKS:
                raise TwmmInputError(
                    f"{name}.delay: {spec.delay:g} s is more than {MAX_DELAY_TICKS} ticks of "
                    f"{self.dt:g} s"
                )
        self.rng = np.random.default_rng(seed)
        self.reset()

    @classmethod
    def from_specs(cls, specs: dict, dt: float, seed: int = 0) -> PitchSensor:
        """The sensor of a scenario's ``[sensors]``: ``specs`` maps "q0" / "dq0" to its
        parsed tables (rate [Hz], noise [deg or deg/s], delay [s], dropouts, frozen)."""
        signals = {}
        for k, s in specs.items():
            signals[k] = SignalSpec(rate=s.rate, noise=math.radians(s.noise), delay=s.delay,
                                    dropouts=s.dropouts, frozen=s.frozen)  # fmt: skip
        return cls(q0=signals.get("q0"), dq0=signals.get("dq0"), dt=dt, seed=seed)

    @classmethod
    def of_scenario(cls, sc) -> PitchSensor | None:
        """The sensor of a scenario of any robot (its ``[sensors]``, tick and noise seed);
        None when it has no ``[sensors]`` (the controller measures the state as it is)."""
        specs = getattr(sc, "sensors", None)
        return cls.from_specs(specs, sc.dt, sc.sensor_seed) if specs else None

    @property
    def hold_ticks(self) -> int:
        """The most control ticks a sample is held (1 when every channel samples each tick):
        the measurement guard's allowance for repeats (``MeasurementGuard.expect_hold``)."""
        periods = [1.0 / (s.rate * self.dt) for s in self.specs.values() if s.rate is not None]
        return max([1, *(math.ceil(p - 1e-9) for p in periods)])

    def reset(self) -> None:
        """Forget held samples and the delay line."""
        self._held: dict[str, float | None] = {"q0": None, "dq0": None}
        self._next: dict[str, float] = {"q0": 0.0, "dq0": 0.0}
        self._last: dict[str, float] = {"q0": math.nan, "dq0": math.nan}  # (frozen windows)
        self._lines = {
            k: deque(maxlen=max(1, round(s.delay / self.dt)) + 1) for k, s in self.specs.items()
        }
        #: no channel samples, adds noise or has fault windows: only the delay lines act
        self._plain = all(
            s.rate is None and not s.noise and not s.dropouts and not s.frozen
            for s in self.specs.values()
        )
        self._q0_line, self._dq0_line = self._lines["q0"], self._lines["dq0"]

    def measure(self, t: float, state):
        """The measurement at time ``t`` [s] of the true ``state`` (a valid
        :class:`~twmm_wbc.robot.state.State`): a new state, the pitch channels measured, the
        rest the true values (the encoders are exact). A plain sensor (no sampling, noise or
        fault windows: only the delay lines act) hands on the true state's arm arrays
        themselves (a plant's state has its own each tick, and nothing writes into a
        measurement's), any other one copies."""
        if self._plain:  # the hot path of a default sensor: only the delay lines act
            q0, dq0 = self._q0_line, self._dq0_line
            q0.append(state.q0)
            dq0.append(state.dq0)
            fields = state.__dict__.copy()  # (a dict's copy: cheaper than a merged display)
            fields["q0"] = float(q0[0] + 0.0)
            fields["dq0"] = float(dq0[0] + 0.0)
            out = object.__new__(type(state))
            out.__dict__ = fields
            return out
        out = state.copy()
        for name, spec in self.specs.items():
            line = self._lines[name]
            line.append(getattr(state, name))
            value = line[0]
            if spec.rate is None:
                sample = value + (self.rng.normal(0.0, spec.noise) if spec.noise else 0.0)
            else:
                if self._held[name] is None or t >= self._next[name] - 1e-12:
                    noise = self.rng.normal(0.0, spec.noise) if spec.noise else 0.0
                    self._held[name] = value + noise
                    self._next[name] = t + 1.0 / spec.rate
                sample = self._held[name]
            if spec.frozen and spec.frozen_at(t):
                sample = self._last[name]
            self._last[name] = sample
            if spec.dropouts and spec.dropped(t):
                sample = math.nan
            setattr(out, name, float(sample))
        return out


#: The base speed's sources (``[sensors.v] source``): the true speed, the wheel encoders, the
#: encoders fused with an accelerometer (:class:`~twmm_wbc.control.traction.SpeedEstimator`).
SPEED_SOURCES = ("truth", "encoders", "encoders+imu")
#: The source of a 3D scenario without ``[sensors.v]``, by engine: on the exact plant (its
#: wheels roll without slip: the encoders read the truth) the true speed; on MuJoCo, which
#: simulates slip, the encoders fused with the accelerometer, as a real robot measures it.
DEFAULT_SPEED_SOURCE = {EXACT: "truth", MUJOCO: "encoders+imu"}


class SpeedSensor:
    """The 3D base speed the controller reads (a real robot's: not the truth).

    ``encoders``: ``R ((theta_r - theta_r') + (theta_l - theta_l')) / (2 dt)``, the absolute
    wheel angles' change over the last tick (on MuJoCo a slipping wheel's rim speed, faster
    than the base). ``encoders+imu``: that and an accelerometer (the base's forward
    acceleration over the tick, gravity removed, plus ``accel_bias`` and white noise of
    ``accel_noise`` a tick), fused by :class:`~twmm_wbc.control.traction.SpeedEstimator` (slip
    detection per its config).

    Args:
        R: the wheel radius [m]. dt: the tick [s]. source: one of :data:`SPEED_SOURCES`.
        traction: the estimator's settings (``encoders+imu``; None: its defaults).
        accel_noise: the accelerometer's noise, standard deviation a tick [m/s^2].
        accel_bias: its constant bias [m/s^2]. seed: the noise's seed.

    Raises:
        TwmmInputError: an unknown source or a bad setting (named).
    """

    def __init__(self, R: float, dt: float, source: str = "encoders",
                 traction: TractionConfig | None = None, accel_noise: float = 0.0,
                 accel_bias: float = 0.0, seed: int = 0):  # fmt: skip
        self.R, self.dt = positive("R", R), positive("dt", dt)
        if source not in SPEED_SOURCES:
            raise TwmmInputError(f"source: {source!r} is not one of {', '.join(SPEED_SOURCES)}")
        self.source = source
        self.accel_noise = non_negative("accel_noise", accel_noise)
        self.accel_bias = as_scalar("accel_bias", accel_bias)
        if (self.accel_noise or self.accel_bias) and source != "encoders+imu":
            raise TwmmInputError(f"accel_noise, accel_bias: only the source encoders+imu has an "
                                 f"accelerometer, got source {source!r}")  # fmt: skip
        self._seed = seed
        self.estimator = None
        if source == "encoders+imu":
            self.estimator = SpeedEstimator(dt, traction or TractionConfig())
        self.reset()
        self.v_enc = math.nan

    @classmethod
    def of_scenario(cls, sc, R: float) -> SpeedSensor | None:
        """The speed sensor of a 3D scenario on its engine (``sc.plant["engine"]``): its
        ``[sensors.v]`` or, without one, :data:`DEFAULT_SPEED_SOURCE`'s (None: the true
        speed, no sensor), the noise seeded by the scenario's ``[sensors] seed``; R: the
        wheel radius [m]."""
        spec = getattr(sc, "speed", None)
        if spec is None:
            source = DEFAULT_SPEED_SOURCE.get(sc.plant["engine"], "truth")
            if source == "truth":
                return None
            spec = {"source": source}
        return cls(R, sc.dt, spec["source"], spec.get("traction"),
                   spec.get("accel_noise", 0.0), spec.get("accel_bias", 0.0),
                   getattr(sc, "sensor_seed", 0))  # fmt: skip

    def reset(self) -> None:
        """Forget the last sample (the next one starts from the true speed) and restart the
        noise from its seed."""
        self._last: tuple[float, float, float] | None = None
        # a stream of its own: not the pitch sensor's samples, from the same seed
        self.rng = np.random.default_rng((self._seed, 1))

    @property
    def slipping(self) -> bool:
        """Whether the estimator distrusts the encoders now (False without one)."""
        return self.estimator is not None and self.estimator.slipping

    def measure(self, state) -> float:
        """The speed [m/s] read at the true ``state`` (a
        :class:`~twmm_wbc.robot.state.State`), one call a tick."""
        if self.source == "truth":
            self.v_enc = state.v
            return state.v
        last = self._last
        self._last = (state.theta_r, state.theta_l, state.v)
        if last is None:  # the first tick: at the known start speed
            self.v_enc = state.v
            if self.estimator is not None:
                self.estimator.reset(state.v)
            return state.v
        self.v_enc = self.R * (state.theta_r - last[0] + state.theta_l - last[1]) / (2.0 * self.dt)
        if self.estimator is None:
            return self.v_enc
        accel = (state.v - last[2]) / self.dt + self.accel_bias
        if self.accel_noise:
            accel += self.rng.normal(0.0, self.accel_noise)
        return self.estimator.update(self.v_enc, accel)
