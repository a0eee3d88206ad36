"""Scenario commands: signals of time (constant, step, ramp, sine, table, hold), validated with
the key path of every error and the range of their values (:mod:`.ranges`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from twmm_wbc.planning.trajectory import INTERPOLATIONS, MAX_SAMPLES, Trajectory

from .ranges import RANGES, Limits, Range, ScenarioError, check_keys, number, show

SIGNAL_KINDS = ("constant", "step", "ramp", "sine", "table", "hold")
#: ``about``: what a target's value is measured from. ``"origin"``: the frame's zero (an
#: absolute target, what a signal without ``about`` is); ``"start"``: the quantity at t = 0
#: (the arm CoG where it starts, the initial pitch); ``"equilibrium"``: the static-equilibrium
#: pitch of the initial arm posture (``q0`` only)
ABOUT_ORIGIN, ABOUT_START, ABOUT_EQUILIBRIUM = "origin", "start", "equilibrium"
ABOUT = (ABOUT_ORIGIN, ABOUT_START, ABOUT_EQUILIBRIUM)
#: the targets that may be relative, and to what (``about``), for every robot
TARGET_REFERENCES = {"q0": (ABOUT_START, ABOUT_EQUILIBRIUM), "x_cog": (ABOUT_START,),
                     "y_cog": (ABOUT_START,), "z_cog": (ABOUT_START,)}  # fmt: skip


@dataclass(frozen=True)
class Signal:
    """A command as a function of time; ``__call__(t)`` gives (value, rate, acceleration).

    Kinds: ``constant`` (value), ``step`` (time, before, after), ``ramp`` (start, stop, from,
    to: linear between start and stop, constant outside), ``sine`` (amplitude, frequency [Hz],
    start, stop, offset: ``offset + A sin(2 pi f (t - start))`` on [start, stop), else offset),
    ``table`` (t [s], value, interpolation "linear" | "cubic": a
    :class:`~twmm_wbc.planning.trajectory.Trajectory` through the samples, the end values held
    outside them; "cubic" is the clamped cubic spline, zero rate at both ends), ``hold`` (keep the
    value at t = 0; only for the CoG commands). Angles carry ``unit``
    ("deg" or "rad"); values are converted to SI on load. A target may say what its value is
    measured from (``about``, one of :data:`ABOUT`); ``__call__`` gives the value as written,
    the command adds the reference (:meth:`offset`).
    """

    kind: str
    params: dict = field(default_factory=dict)
    #: the kind ``table``'s interpolant (None for the other kinds)
    trajectory: Trajectory | None = field(default=None, compare=False, repr=False)
    #: the ``about`` given (None: not given, an absolute target, as ``"origin"``)
    about: str | None = None

    @property
    def reference(self) -> str:
        """What the value is measured from: :data:`ABOUT_ORIGIN` unless ``about`` says."""
        return self.about or ABOUT_ORIGIN

    def offset(self, references: dict[str, float]) -> float:
        """The reference's value to add to this signal's ([rad] or [m]).

        Args:
            references: the value of ``"start"`` and / or ``"equilibrium"`` for this command.

        Raises:
            ScenarioError: the reference is not among ``references``.
        """
        if self.reference == ABOUT_ORIGIN:
            return 0.0
        if self.reference not in references:
            raise ScenarioError(f"signal: about = {self.reference!r} has no value here")
        return references[self.reference]

    def __call__(self, t: float) -> tuple[float, float, float]:
        p = self.params
        if self.trajectory is not None:
            return self.trajectory.at(t)
        if self.kind == "constant":
            return p["value"], 0.0, 0.0
        if self.kind == "step":
            return (p["after"] if t >= p["time"] else p["before"]), 0.0, 0.0
        if self.kind == "ramp":
            t0, t1, a, b = p["start"], p["stop"], p["from"], p["to"]
            if t < t0:
                return a, 0.0, 0.0
            if t >= t1:
                return b, 0.0, 0.0
            slope = (b - a) / (t1 - t0)
            return a + slope * (t - t0), slope, 0.0
        if self.kind == "sine":
            off = p["offset"]
            if p["start"] <= t < p["stop"]:
                w = 2.0 * math.pi * p["frequency"]
                s, c = math.sin(w * (t - p["start"])), math.cos(w * (t - p["start"]))
                A = p["amplitude"]
                return off + A * s, A * w * c, -A * w * w * s
            return off, 0.0, 0.0
        raise ScenarioError(f"signal: kind {self.kind!r} has no time function")  # hold


_SIGNAL_KEYS = {
    "constant": {"value": 0.0},
    "step": {"time": None, "before": 0.0, "after": None},
    "ramp": {"start": None, "stop": None, "from": 0.0, "to": None},
    "sine": {"amplitude": None, "frequency": None, "start": 0.0, "stop": math.inf,
             "offset": 0.0},
    "table": {"t": None, "value": None, "interpolation": "linear"},
    "hold": {},
}  # fmt: skip
#: the parameters that are levels of the command (in its unit), and the times [s]
_LEVEL_KEYS = ("value", "before", "after", "from", "to", "offset")
_TIME_KEYS = ("time", "start", "stop")
_ANGLE_KEYS = {*_LEVEL_KEYS, "amplitude"}


def parse_signal(path: str, spec, angle: bool = False, allow_hold: bool = False,
                 level: Range | None = None, limits: Limits | None = None,
                 about: tuple[str, ...] = ()) -> Signal:  # fmt: skip
    """Validate one command table (or a bare number = constant).

    Args:
        path: the key path, for errors; spec: the table (or number).
        angle: the values carry ``unit`` ("deg" or "rad"); they are returned in rad.
        allow_hold: the kind ``hold`` is allowed (the CoG commands).
        level: the range of the command's values (for an angle: in deg), checked for every
            level parameter and for offset +- amplitude of a sine; None: finite only (for a
            relative target, ``about``, the range of the offset).
        limits: what ``level``'s relative bounds depend on.
        about: the references the target may be measured from (``about`` key; empty: no
            ``about`` key, the value is absolute); :data:`ABOUT_ORIGIN` is always allowed.

    Raises:
        ScenarioError: the first problem, naming its key path and what is allowed.
    """
    if not isinstance(spec, dict):
        value = number(path, spec)
        if level is not None:
            level.check(path, value * (180.0 / math.pi if angle else 1.0), limits, shown=show(spec))
        spec = {"kind": "constant", "value": value}
    kind = spec.get("kind", "constant")
    if not isinstance(kind, str) or kind not in SIGNAL_KINDS or (kind == "hold" and not allow_hold):
        kinds = [k for k in SIGNAL_KINDS if k != "hold" or allow_hold]
        raise ScenarioError(f"{path}.kind: {show(kind)} is not one of {', '.join(kinds)}")
    defaults = _SIGNAL_KEYS[kind]
    allowed = {"kind", *defaults} | ({"unit"} if angle else set())
    if about and kind != "hold":
        allowed.add("about")
    check_keys(path, spec, allowed)
    ref = _about(path, spec.get("about"), about) if "about" in spec else None
    if kind == "table":
        return dataclasses.replace(
            _parse_table(path, spec, *_units(path, spec, angle), level, limits), about=ref
        )
    scale, to_level, unit = _units(path, spec, angle)
    given: dict[str, float] = {}
    for key, default in defaults.items():
        if key not in spec:
            if default is None:
                raise ScenarioError(f"{path}.{key}: required for kind {kind!r}")
            given[key] = default
            continue
        kp = f"{path}.{key}"
        v = number(kp, spec[key])
        if key in _TIME_KEYS:
            RANGES["commands.*.time/start/stop"].check(kp, v)
        elif key == "frequency":
            RANGES["commands.*.frequency"].check(kp, v)
        elif key in _LEVEL_KEYS and level is not None:
            level.check(kp, v * to_level, limits, shown=f"{show(spec[key])} {unit}".strip())
        given[key] = v
    if kind == "sine":
        if level is not None:
            off, amp = given["offset"] * to_level, abs(given["amplitude"]) * to_level
            if not (level.contains(off - amp, limits) and level.contains(off + amp, limits)):
                raise ScenarioError(
                    f"{path}.amplitude: offset +- amplitude must stay in {level.text(limits)} "
                    f"({level.why}), got offset {show(given['offset'])} and amplitude "
                    f"{show(spec['amplitude'])} {unit}".rstrip()
                )
        if given["stop"] <= given["start"]:
            raise ScenarioError(f"{path}.stop: must be > start, got {given['stop']:g}")
    if kind == "ramp" and given["stop"] <= given["start"]:
        raise ScenarioError(f"{path}.stop: must be > start, got {given['stop']:g}")
    params = {k: v * scale if k in _ANGLE_KEYS else v for k, v in given.items()}
    return Signal(kind, params, about=ref)


def _about(path: str, value, allowed: tuple[str, ...]) -> str:
    """A signal's ``about``: one of ``"origin"`` and ``allowed``."""
    names = (ABOUT_ORIGIN, *(a for a in allowed if a != ABOUT_ORIGIN))
    if not isinstance(value, str) or value not in names:
        raise ScenarioError(f"{path}.about: {show(value)} is not one of {', '.join(names)}")
    return value


def _units(path: str, spec: dict, angle: bool) -> tuple[float, float, str]:
    """(the values' factor to SI, their factor to the level range's unit, the unit given):
    an angle's ``unit`` ("deg" or "rad"; the level range is in deg), else (1, 1, "")."""
    if not angle:
        return 1.0, 1.0, ""
    unit = spec.get("unit")
    if unit not in ("deg", "rad"):
        raise ScenarioError(f"{path}.unit: angles need unit = 'deg' or 'rad', got {show(unit)}")
    return (
        (math.pi / 180.0 if unit == "deg" else 1.0),
        (1.0 if unit == "deg" else 180.0 / math.pi),
        unit,
    )


def _number_list(path: str, value, what: str) -> list[float]:
    """A list of 2 to :data:`MAX_SAMPLES` finite numbers at ``path``."""
    if not isinstance(value, list) or not 2 <= len(value) <= MAX_SAMPLES:
        raise ScenarioError(
            f"{path}: expected a list of 2 to {MAX_SAMPLES} {what}, got {show(value)}"
        )
    return [number(f"{path}[{i}]", v) for i, v in enumerate(value)]


def _parse_table(path: str, spec: dict, scale: float, to_level: float, unit: str,
                 level: Range | None, limits: Limits | None) -> Signal:  # fmt: skip
    """The kind ``table``: ``t`` [s] strictly increasing, ``value`` as many (the command's
    unit), ``interpolation``; every sample and the interpolant's extremes within ``level``.

    Args:
        path: the signal's key path; spec: its table; scale: the values' factor to SI;
            to_level: their factor to ``level``'s unit; unit: the unit given (angles).
        level, limits: as :func:`parse_signal`'s.
    """
    for key in ("t", "value"):
        if key not in spec:
            raise ScenarioError(f"{path}.{key}: required for kind 'table'")
    times = _number_list(f"{path}.t", spec["t"], "times [s]")
    values = _number_list(f"{path}.value", spec["value"], "values")
    if len(values) != len(times):
        raise ScenarioError(
            f"{path}.value: expected one value per time, {len(times)} of them, got {len(values)}"
        )
    rng = RANGES["commands.*.time/start/stop"]
    for i, v in enumerate(times):
        rng.check(f"{path}.t[{i}]", v)
        if i and v <= times[i - 1]:
            raise ScenarioError(
                f"{path}.t[{i}]: the times must be strictly increasing, got {v:g} s after "
                f"{times[i - 1]:g} s"
            )
    interp = spec.get("interpolation", "linear")
    if not isinstance(interp, str) or interp not in INTERPOLATIONS:
        raise ScenarioError(
            f"{path}.interpolation: {show(interp)} is not one of {', '.join(INTERPOLATIONS)}"
        )
    if level is not None:
        for i, v in enumerate(values):
            level.check(f"{path}.value[{i}]", v * to_level, limits,
                        shown=f"{show(spec['value'][i])} {unit}".strip())  # fmt: skip
    traj = Trajectory(times, [v * scale for v in values], interp)
    if level is not None and interp == "cubic":  # the spline overshoots between samples
        lo, hi = (float(x[0]) * to_level / scale for x in traj.extrema())
        for x in (lo, hi):
            if not level.contains(x, limits):
                raise ScenarioError(
                    f"{path}.value: the cubic spline through the values reaches {x:.4g} "
                    f"{level.unit} between the samples, outside {level.text(limits)} "
                    f"({level.why}); use interpolation = 'linear' or add samples"
                )
    params = {"t": tuple(times), "value": tuple(v * scale for v in values),
              "interpolation": interp}  # fmt: skip
    return Signal("table", params, traj)
