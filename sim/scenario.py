"""Scenario files: a run described in TOML, validated with the key path of every error.

A scenario fixes the duration and step, the initial state, the commands as functions of time,
the controller, what the controller's model gets wrong, the sensors, plant changes and
disturbances. The paper's experiments are built in (``exp1``, ``exp2``, ``exp3``; package data
``sim/scenarios/*.toml``, the same files as ``examples/scenarios/``). Schema: README.md,
"Scenario files".
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from twmm_wbc.controller import ARM_TORQUES
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.registry import ARM_TASKS, BALANCERS, PITCH_MODELS

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

BUILTIN = ("exp1", "exp2", "exp3")
SIGNAL_KINDS = ("constant", "step", "ramp", "sine", "hold")
MODEL_ERROR_KEYS = ("l0", "body_mass", "wheel_mass", "wheel_radius", "link_masses",
                    "link_lengths")  # fmt: skip


class ScenarioError(TwmmInputError):
    """A scenario file is malformed; the message starts with the key path."""


# ------------------------------------------------------------------------------ signals
@dataclass(frozen=True)
class Signal:
    """A command as a function of time; ``__call__(t)`` gives (value, rate, acceleration).

    Kinds: ``constant`` (value), ``step`` (time, before, after), ``ramp`` (start, stop, from,
    to: linear between start and stop, constant outside), ``sine`` (amplitude, frequency [Hz],
    start, stop, offset: ``offset + A sin(2 pi f (t - start))`` on [start, stop), else offset),
    ``hold`` (keep the value at t = 0; only for the CoG commands). Angles carry ``unit``
    ("deg" or "rad"); values are converted to SI on load.
    """

    kind: str
    params: dict = field(default_factory=dict)

    def __call__(self, t: float) -> tuple[float, float, float]:
        p = self.params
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
    "hold": {},
}  # fmt: skip
_ANGLE_KEYS = {"value", "before", "after", "from", "to", "amplitude", "offset"}


def _number(path: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{path}: expected a number, got {value!r}")
    out = float(value)
    if math.isnan(out):
        raise ScenarioError(f"{path}: must not be NaN")
    return out


def _check_keys(path: str, table: dict, allowed) -> None:
    if not isinstance(table, dict):
        raise ScenarioError(f"{path}: expected a table, got {table!r}")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ScenarioError(
            f"{path}: unknown key {unknown[0]!r}; allowed: {', '.join(sorted(allowed))}"
        )


def parse_signal(path: str, spec, angle: bool = False, allow_hold: bool = False) -> Signal:
    """Validate one command table (or a bare number = constant)."""
    if not isinstance(spec, dict):
        spec = {"kind": "constant", "value": _number(path, spec)}
    kind = spec.get("kind", "constant")
    if kind not in SIGNAL_KINDS or (kind == "hold" and not allow_hold):
        kinds = [k for k in SIGNAL_KINDS if k != "hold" or allow_hold]
        raise ScenarioError(f"{path}.kind: {kind!r} is not one of {', '.join(kinds)}")
    defaults = _SIGNAL_KEYS[kind]
    allowed = {"kind", *defaults} | ({"unit"} if angle else set())
    _check_keys(path, spec, allowed)
    scale = 1.0
    if angle:
        unit = spec.get("unit")
        if unit not in ("deg", "rad"):
            raise ScenarioError(f"{path}.unit: angles need unit = 'deg' or 'rad', got {unit!r}")
        scale = math.pi / 180.0 if unit == "deg" else 1.0
    params = {}
    for key, default in defaults.items():
        if key not in spec:
            if default is None:
                raise ScenarioError(f"{path}.{key}: required for kind {kind!r}")
            params[key] = default
            continue
        v = _number(f"{path}.{key}", spec[key])
        params[key] = v * scale if key in _ANGLE_KEYS else v
    if kind == "sine":
        if params["frequency"] <= 0:
            raise ScenarioError(f"{path}.frequency: must be > 0, got {params['frequency']}")
        if params["stop"] <= params["start"]:
            raise ScenarioError(f"{path}.stop: must be > start")
    if kind == "ramp" and params["stop"] <= params["start"]:
        raise ScenarioError(f"{path}.stop: must be > start")
    return Signal(kind, params)


# ------------------------------------------------------------------------------ scenario
@dataclass(frozen=True)
class SensorSpec:
    """rate [Hz] (None = every tick), noise std (deg or deg/s), delay [s]."""

    rate: float | None = None
    noise: float = 0.0
    delay: float = 0.0


@dataclass(frozen=True)
class Disturbance:
    """A world-frame force (fx, fz) [N] on ``link`` from ``start`` for ``duration`` [s]."""

    link: str
    force: tuple[float, float]
    start: float
    duration: float


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (SI units inside; see :func:`parse_scenario`)."""

    name: str
    duration: float
    dt: float
    initial: dict
    commands: dict
    controller: dict
    model_errors: dict
    sensors: dict
    disturbances: tuple
    payload: float
    source: dict  # the TOML as given, for run.json


_TOP = {"name", "description", "duration", "dt", "initial", "commands", "controller",
        "model_errors", "sensors", "disturbances", "plant"}  # fmt: skip
_INITIAL = {"q0_deg", "q_deg", "x", "dx", "dq0_deg"}
_COMMANDS = {"q0", "v", "x_cog", "z_cog"}
_CONTROLLER = {"balancer", "coupling", "arm_task", "qp_backend", "qp_fast", "arm_torque",
               "fall_limit_deg"}  # fmt: skip
#: the part choices: the registries (a registered part is accepted by name) and the options
_REGISTRIES = {"balancer": BALANCERS, "coupling": PITCH_MODELS, "arm_task": ARM_TASKS}
_CHOICES = {"arm_torque": ARM_TORQUES}
#: keys of [controller] that configure the QP arm task only
_QP_KEYS = ("qp_backend", "qp_fast")


def check_controller_choices(controller: dict, given: dict[str, str], commands: dict) -> None:
    """Refuse combinations that would silently not do what they say: QP options without the
    QP arm task, CoG commands to an arm task that reads none.

    Args:
        controller: the merged [controller] table; given: the keys set explicitly, each with
            the name to report it by (a key path or a command-line flag); commands: the
            scenario's parsed commands.
    """
    task = controller["arm_task"]
    if task != "cog-qp":
        for key in _QP_KEYS:
            if key in given:
                raise ScenarioError(
                    f"{given[key]}: only the arm task 'cog-qp' uses a QP solver, "
                    f"and arm_task is {task!r}"
                )
    reads = getattr(ARM_TASKS.get(task), "command_fields", frozenset())
    for key in ("x_cog", "z_cog"):
        if key in commands and key not in reads:
            raise ScenarioError(
                f"scenario.commands.{key}: the arm task {task!r} does not read CoG commands "
                f"(CoG tasks: {', '.join(_cog_tasks())})"
            )


def _cog_tasks() -> list[str]:
    return [n for n in ARM_TASKS if "x_cog" in getattr(ARM_TASKS.get(n), "command_fields", ())]


def parse_scenario(data: dict, name: str = "scenario") -> Scenario:
    """Validate a scenario given as a (TOML-decoded) dict."""
    p = "scenario"
    _check_keys(p, data, _TOP)
    duration = _number(f"{p}.duration", data.get("duration", 10.0))
    if duration <= 0:
        raise ScenarioError(f"{p}.duration: must be > 0, got {duration}")
    dt = _number(f"{p}.dt", data.get("dt", 1e-3))
    if not 0 < dt <= 0.01:
        raise ScenarioError(f"{p}.dt: must be in (0, 0.01] s, got {dt}")
    init = data.get("initial", {})
    _check_keys(f"{p}.initial", init, _INITIAL)
    initial = {"q0": math.radians(_number(f"{p}.initial.q0_deg", init.get("q0_deg", 0.0))),
               "dq0": math.radians(_number(f"{p}.initial.dq0_deg", init.get("dq0_deg", 0.0))),
               "x": _number(f"{p}.initial.x", init.get("x", 0.0)),
               "dx": _number(f"{p}.initial.dx", init.get("dx", 0.0))}  # fmt: skip
    q = init.get("q_deg", [-30.0, 88.0, 55.0])
    if not isinstance(q, list) or not q:
        raise ScenarioError(f"{p}.initial.q_deg: expected a list of angles in degrees")
    initial["q"] = [math.radians(_number(f"{p}.initial.q_deg[{i}]", v)) for i, v in enumerate(q)]

    cmds = data.get("commands", {})
    _check_keys(f"{p}.commands", cmds, _COMMANDS)
    commands = {}
    if "q0" in cmds and "v" in cmds:
        raise ScenarioError(f"{p}.commands: give q0 (pitch mode) or v (velocity mode), not both")
    if "q0" in cmds:
        commands["q0"] = parse_signal(f"{p}.commands.q0", cmds["q0"], angle=True)
    if "v" in cmds:
        commands["v"] = parse_signal(f"{p}.commands.v", cmds["v"])
    for key in ("x_cog", "z_cog"):
        if key in cmds:
            commands[key] = parse_signal(f"{p}.commands.{key}", cmds[key], allow_hold=True)

    ctrl = data.get("controller", {})
    _check_keys(f"{p}.controller", ctrl, _CONTROLLER)
    controller = {"balancer": "backstepping", "coupling": "vdip", "arm_task": "cog",
                  "qp_backend": "daqp", "qp_fast": True, "arm_torque": "dob",
                  "fall_limit_deg": 30.0}  # fmt: skip
    for key, value in ctrl.items():
        path = f"{p}.controller.{key}"
        if key in _REGISTRIES:
            if not isinstance(value, str):
                raise ScenarioError(f"{path}: expected a name, got {value!r}")
            try:
                _REGISTRIES[key].check(value, path)
            except TwmmInputError as exc:
                raise ScenarioError(str(exc)) from None
        elif key in _CHOICES:
            if value not in _CHOICES[key]:
                raise ScenarioError(f"{path}: {value!r} is not one of {', '.join(_CHOICES[key])}")
        elif key == "qp_fast":
            if not isinstance(value, bool):
                raise ScenarioError(f"{path}: expected true or false, got {value!r}")
        elif key == "fall_limit_deg":
            value = _number(path, value)
            if not 0 < value < 90:
                raise ScenarioError(f"{path}: must be in (0, 90) deg, got {value}")
        elif key == "qp_backend" and not isinstance(value, str):
            raise ScenarioError(f"{path}: expected a solver name, got {value!r}")
        controller[key] = value
    check_controller_choices(controller, {k: f"{p}.controller.{k}" for k in ctrl}, commands)

    errs = data.get("model_errors", {})
    _check_keys(f"{p}.model_errors", errs, MODEL_ERROR_KEYS)
    model_errors = {}
    for key, value in errs.items():
        path = f"{p}.model_errors.{key}"
        if isinstance(value, list):
            vals = [_number(f"{path}[{i}]", v) for i, v in enumerate(value)]
            if any(v <= 0 for v in vals):
                raise ScenarioError(f"{path}: values must be > 0")
            model_errors[key] = tuple(vals)
        else:
            v = _number(path, value)
            if v <= 0:
                raise ScenarioError(f"{path}: must be > 0, got {v}")
            model_errors[key] = v

    sens = data.get("sensors", {})
    _check_keys(f"{p}.sensors", sens, {"q0", "dq0"})
    sensors = {}
    for key, spec in sens.items():
        path = f"{p}.sensors.{key}"
        _check_keys(path, spec, {"rate", "noise", "delay"})
        rate = spec.get("rate")
        if rate is not None:
            rate = _number(f"{path}.rate", rate)
            if rate <= 0:
                raise ScenarioError(f"{path}.rate: must be > 0 Hz, got {rate}")
        noise = _number(f"{path}.noise", spec.get("noise", 0.0))
        delay = _number(f"{path}.delay", spec.get("delay", 0.0))
        if noise < 0 or delay < 0:
            raise ScenarioError(f"{path}: noise and delay must be >= 0")
        sensors[key] = SensorSpec(rate, noise, delay)

    dist = data.get("disturbances", [])
    if not isinstance(dist, list):
        raise ScenarioError(f"{p}.disturbances: expected an array of tables ([[disturbances]])")
    disturbances = []
    for i, d in enumerate(dist):
        path = f"{p}.disturbances[{i}]"
        _check_keys(path, d, {"link", "force", "start", "duration"})
        if not isinstance(d.get("link"), str):
            raise ScenarioError(f"{path}.link: expected a link name")
        force = d.get("force")
        if not isinstance(force, list) or len(force) != 2:
            raise ScenarioError(f"{path}.force: expected [fx, fz] in N")
        fx, fz = (_number(f"{path}.force[{k}]", v) for k, v in enumerate(force))
        start = _number(f"{path}.start", d.get("start", 0.0))
        dur = _number(f"{path}.duration", d.get("duration", 0.1))
        if dur <= 0:
            raise ScenarioError(f"{path}.duration: must be > 0, got {dur}")
        disturbances.append(Disturbance(d["link"], (fx, fz), start, dur))

    plant = data.get("plant", {})
    _check_keys(f"{p}.plant", plant, {"payload"})
    payload = _number(f"{p}.plant.payload", plant.get("payload", 0.0))
    if payload < 0:
        raise ScenarioError(f"{p}.plant.payload: must be >= 0 kg, got {payload}")
    sname = data.get("name", name)
    if not isinstance(sname, str):
        raise ScenarioError(f"{p}.name: expected a string")
    return Scenario(sname, duration, dt, initial, commands, controller, model_errors,
                    sensors, tuple(disturbances), payload, data)  # fmt: skip


def load_scenario(spec: str | Path) -> Scenario:
    """A built-in name (exp1, exp2, exp3) or the path of a TOML file."""
    text_name = str(spec)
    if text_name in BUILTIN:
        text = (resources.files("twmm_wbc.sim") / "scenarios" / f"{text_name}.toml").read_text()
        return parse_scenario(tomllib.loads(text), text_name)
    path = Path(spec)
    if not path.is_file():
        raise ScenarioError(
            f"scenario: {text_name!r} is neither a built-in ({', '.join(BUILTIN)}) nor a file"
        )
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"scenario: {path} is not valid TOML ({exc})") from exc
    return parse_scenario(data, path.stem)


def describe(sc: Scenario) -> dict[str, Any]:
    """A JSON-friendly summary of the validated scenario (for run.json)."""
    return {"name": sc.name, "duration": sc.duration, "dt": sc.dt, "source": sc.source}
