# Long file: one parser per table, kept with the decoding of the bytes they depend on.
"""Scenario files: a run described in TOML, validated with the key path of every error.

A scenario fixes the robot and the plant it runs on, the duration and step, the initial state,
the commands as functions of time, the controller, what the controller's model gets wrong, the
sensors, plant changes and disturbances. One schema and one :class:`Scenario` for every robot:
``robot`` is ``"paper"`` (the default), a preset or a preset TOML file, and ``[plant] engine``
the plant (:data:`~.engines.PLANTS`: ``"sagittal"``, the paper robot's fast exact plant driving
straight, the default of a file without ``robot``; ``"exact"``, the 3D plant, the default of a
file with one; ``"mujoco"``). The built-ins are package data (``sim/scenarios/*.toml``; the
paper's experiments ``exp1``-``exp3`` are also in ``examples/scenarios/``). Schema: README.md,
"Scenario files". The commands are in :mod:`.scenario_signals`, the range of every number in
:mod:`.scenario_ranges`.
"""

from __future__ import annotations

import codecs
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from twmm_wbc.config import ARM_TORQUES, ESTIMATOR_AUTO
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.estimation import PayloadRLSConfig
from twmm_wbc.registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS
from twmm_wbc.tomlcompat import tomllib

from .engines import EXACT, PLANTS, SAGITTAL, check_engine
from .scenario_ranges import (
    MAX_FILE_BYTES,
    MAX_WINDOWS,
    NAME_PATTERN,
    RANGES,
    Limits,
    ScenarioError,
    check_keys,
    check_name,
    check_timing,
    name_of_file,
    number,
    plant_limits,
    show,
    with_fall_limit,
)
from .scenario_signals import SIGNAL_KINDS, TARGET_REFERENCES, Signal, parse_signal

if TYPE_CHECKING:
    from .scenario3d_control import Control3D

#: the names of this module; the commands' (Signal, parse_signal) come from scenario_signals
__all__ = ["BUILTIN", "BUILTIN_3D", "MODEL_ERROR_KEYS", "NAME_PATTERN", "PAPER", "PLANT_KEYS",
           "SIGNAL_KINDS", "Disturbance", "PayloadSpec", "Scenario", "ScenarioError",
           "SensorSpec", "Signal", "check_controller_choices", "decode_scenario", "describe",
           "is_3d", "load_scenario", "parse_disturbances", "parse_model_errors",
           "parse_payloads", "parse_scenario", "parse_signal", "plant_of",
           "tomllib"]  # fmt: skip

#: ``robot``'s default: the paper's robot
PAPER = "paper"


def plant_of(data) -> str:
    """The plant a decoded scenario runs on (:data:`~.engines.PLANTS`): its ``[plant] engine``,
    else ``"sagittal"`` for a file that names no ``robot`` and ``"exact"`` (the 3D plant) for
    one that does. A value that is not a plant's name is refused by the parse."""
    table = data.get("plant") if isinstance(data, dict) else None
    engine = table.get("engine") if isinstance(table, dict) else None
    if isinstance(engine, str) and engine in PLANTS:
        return engine
    return EXACT if isinstance(data, dict) and "robot" in data else SAGITTAL


def is_3d(data) -> bool:
    """Whether a decoded scenario runs on a 3D plant (:func:`plant_of` is not sagittal)."""
    return plant_of(data) != SAGITTAL


def _shipped_scenarios() -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The built-in scenarios, read from what the package ships (``sim/scenarios/*.toml``).

    Returns:
        (the names on the sagittal plant, those on a 3D plant: :func:`is_3d`), each sorted.
    """
    planar, spatial = [], []
    folder = resources.files("twmm_wbc.sim") / "scenarios"
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            (spatial if is_3d(data) else planar).append(entry.name.removesuffix(".toml"))
    return tuple(planar), tuple(spatial)


#: the built-in scenarios by name: on the sagittal plant (exp1-3) and on the 3D plant
BUILTIN, BUILTIN_3D = _shipped_scenarios()
MODEL_ERROR_KEYS = ("l0", "body_mass", "wheel_mass", "wheel_radius", "link_masses",
                    "link_lengths", "link_com_scales")  # fmt: skip
#: [plant] keys: the robot's parameters as built (the names of [model_errors]), the joint
#: and wheel friction, the payload carried throughout and the ones picked up and released
PLANT_KEYS = (*MODEL_ERROR_KEYS, "arm_damping", "wheel_damping", "payload", "payloads", "engine")


# ------------------------------------------------------------------------------ scenario
@dataclass(frozen=True)
class SensorSpec:
    """rate [Hz] (None = every tick), noise std (deg or deg/s), delay [s], dropouts:
    ``(start, duration)`` windows [s] of NaN samples, frozen: windows [s] in which the sample
    at the window's start repeats."""

    rate: float | None = None
    noise: float = 0.0
    delay: float = 0.0
    dropouts: tuple[tuple[float, float], ...] = ()
    frozen: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Disturbance:
    """A world-frame force [N] on ``link`` from ``start`` for ``duration`` [s]: (fx, fz) on
    the planar robot, (fx, fy, fz) on a 3D one."""

    link: str
    force: tuple[float, ...]
    start: float
    duration: float


@dataclass(frozen=True)
class PayloadSpec:
    """A ``[[plant.payloads]]`` entry: ``mass`` [kg] at ``offset`` (x, y, z) [m] in the
    end-effector frame, carried from ``start`` to ``stop`` [s] (None: to the end)."""

    mass: float
    offset: tuple[float, float, float]
    start: float
    stop: float | None


@dataclass(frozen=True)
class Scenario:
    """A validated scenario, for every robot and plant (SI units inside; see
    :func:`parse_scenario`).

    Attributes:
        name: the run's name. duration, dt: [s].
        initial: the start state: ``x`` [m], ``q0``, ``dq0`` [rad, rad/s], ``q`` [rad] (a
            list); on the sagittal plant ``dx`` [m/s], on a 3D plant ``y`` [m], ``psi``
            [rad], ``v`` [m/s], ``dpsi`` [rad/s].
        commands: the sagittal plant's ``q0``, ``v``, ``x_cog``, ``z_cog``
            (:class:`~.scenario_signals.Signal` s), or a 3D open-loop schedule's ``tau_r``,
            ``tau_l``, ``arm``; empty for a controlled 3D run (its commands are in ``control``).
        controller: the ``[controller]`` table merged over the plant's defaults
            (``fall_limit_deg`` [deg] and the part choices).
        model_errors: what the controller's model gets wrong (SI).
        sensors: ``[sensors.q0]`` / ``[sensors.dq0]`` (:class:`SensorSpec` s);
            sensor_seed: their noise seed.
        disturbances: ``[[disturbances]]`` (:class:`Disturbance` s).
        payload: [kg] at the end effector, all along. payloads: ``[[plant.payloads]]``.
        source: the TOML as given (for run.json).
        plant: ``[plant]``: ``engine`` (:data:`~.engines.PLANTS`), the robot's parameters as
            built (SI, tuples per link), its damping; on a 3D plant also ``mu``, ``payload``
            and the terrain.
        robot: ``"paper"``, a preset's name or a preset file's path.
        control: the 3D controller's settings and commands
            (:class:`~.scenario3d_control.Control3D`; None: the sagittal plant's controller,
            or a 3D open-loop torque schedule).
        speed: ``[sensors.v]`` of a 3D run (None: the engine's default).
    """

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
    source: dict
    plant: dict = field(default_factory=dict)
    payloads: tuple[PayloadSpec, ...] = ()
    sensor_seed: int = 0
    robot: str = PAPER
    control: Control3D | None = None
    speed: dict | None = None

    @property
    def engine(self) -> str:
        """The plant the scenario runs on (:data:`~.engines.PLANTS`)."""
        return self.plant.get("engine", SAGITTAL)

    @property
    def kind(self) -> str:
        """The runner (:data:`twmm_wbc.sim.cli.run.RUNNERS`): ``"planar"`` on the sagittal
        plant, ``"3d"`` on a 3D one."""
        return "planar" if self.engine == SAGITTAL else "3d"

    @property
    def controlled(self) -> bool:
        """Whether the controller drives the run (else a 3D open-loop torque schedule)."""
        return self.kind == "planar" or self.control is not None

    @property
    def fall_limit(self) -> float:
        """|q0| beyond which the robot has fallen [rad]."""
        return math.radians(self.controller["fall_limit_deg"])


_TOP = {"name", "description", "robot", "duration", "dt", "initial", "commands", "controller",
        "model_errors", "sensors", "disturbances", "plant"}  # fmt: skip
_INITIAL = {"q0_deg", "q_deg", "x", "dx", "dq0_deg"}
_COMMANDS = {"q0", "v", "x_cog", "z_cog"}
_CONTROLLER = {"balancer", "coupling", "arm_task", "qp_backend", "qp_fast", "arm_torque",
               "fall_limit_deg", "estimator", "payload_rls"}  # fmt: skip
#: [controller] estimator: a registered estimator, "auto" or "none"
ESTIMATOR_OFF = "none"
#: the part choices: the registries (a registered part is accepted by name) and the options
_REGISTRIES = {"balancer": BALANCERS, "coupling": PITCH_MODELS, "arm_task": ARM_TASKS}
_CHOICES = {"arm_torque": ARM_TORQUES}
#: keys of [controller] that configure the QP arm task only
_QP_KEYS = ("qp_backend", "qp_fast")


def check_controller_choices(controller: dict, given: dict[str, str], commands: dict,
                             initial: dict | None = None) -> None:  # fmt: skip
    """Refuse combinations that would silently not do what they say: QP options without the
    QP arm task, CoG commands to an arm task that reads none, a CoG task started at a
    posture where it is singular.

    Args:
        controller: the merged [controller] table; given: the keys set explicitly, each with
            the name to report it by (a key path or a command-line flag); commands: the
            scenario's parsed commands; initial: its parsed [initial] (None: not checked).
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
    if initial is not None and "x_cog" in reads:
        from twmm_wbc.posture import check_posture
        from twmm_wbc.robot_loading import load_robot

        try:
            check_posture(load_robot().planar, initial["q"], key="scenario.initial.q_deg")
        except TwmmInputError as exc:
            raise ScenarioError(f"{exc} (arm_task {task!r})") from None


def _cog_tasks() -> list[str]:
    return [n for n in ARM_TASKS if "x_cog" in getattr(ARM_TASKS.get(n), "command_fields", ())]


def _parse_controller(p: str, ctrl) -> dict:
    """[controller] merged over the defaults; the part names checked against the registries."""
    check_keys(f"{p}.controller", ctrl, _CONTROLLER)
    controller = {"balancer": "backstepping", "coupling": "vdip", "arm_task": "cog",
                  "qp_backend": "daqp", "qp_fast": True, "arm_torque": "dob",
                  "fall_limit_deg": 30.0}  # fmt: skip
    for key, value in ctrl.items():
        path = f"{p}.controller.{key}"
        if key in _REGISTRIES:
            if not isinstance(value, str):
                raise ScenarioError(f"{path}: expected a name, got {show(value)}")
            try:
                _REGISTRIES[key].check(value, path)
            except TwmmInputError as exc:
                raise ScenarioError(str(exc)) from None
        elif key in _CHOICES:
            if not isinstance(value, str) or value not in _CHOICES[key]:
                raise ScenarioError(
                    f"{path}: {show(value)} is not one of {', '.join(_CHOICES[key])}"
                )
        elif key == "qp_fast":
            if not isinstance(value, bool):
                raise ScenarioError(f"{path}: expected true or false, got {show(value)}")
        elif key == "fall_limit_deg":
            value = RANGES["controller.fall_limit_deg"].check(path, value)
        elif key == "qp_backend" and not isinstance(value, str):
            raise ScenarioError(f"{path}: expected a solver name, got {show(value)}")
        elif key == "estimator":
            value = _parse_estimator(path, value)
        elif key == "payload_rls":
            value = _parse_payload_rls(path, value)
        controller[key] = value
    return controller


def _parse_estimator(path: str, value) -> str | None:
    """[controller] estimator: "auto", "none" (None) or a registered estimator."""
    names = [ESTIMATOR_AUTO, ESTIMATOR_OFF, *ESTIMATORS]
    if not isinstance(value, str) or value not in names:
        raise ScenarioError(f"{path}: {show(value)} is not one of {', '.join(names)}")
    return None if value == ESTIMATOR_OFF else value


def _parse_payload_rls(path: str, table) -> PayloadRLSConfig:
    """[controller.payload_rls]: fields of :class:`~twmm_wbc.estimation.PayloadRLSConfig`."""
    fields = PayloadRLSConfig.__dataclass_fields__
    check_keys(path, table, fields)
    values = {}
    for key, value in table.items():
        integer = fields[key].type in (int, "int")
        if integer and (isinstance(value, bool) or not isinstance(value, int)):
            raise ScenarioError(f"{path}.{key}: expected an integer, got {show(value)}")
        values[key] = value if integer else number(f"{path}.{key}", value)
    try:
        return PayloadRLSConfig(**values)
    except TwmmInputError as exc:  # its messages name "estimator.<field>"
        raise ScenarioError(f"{path}.{str(exc).removeprefix('estimator.')}") from None


def _parse_initial(p: str, init, lim: Limits) -> dict:
    """[initial] in SI (rad, m, rad/s, m/s); the arm angles within the plant's joint limits."""
    check_keys(f"{p}.initial", init, _INITIAL)

    def get(key: str) -> float:
        return RANGES[f"initial.{key}"].check(f"{p}.initial.{key}", init.get(key, 0.0), lim)

    initial = {"q0": math.radians(get("q0_deg")), "dq0": math.radians(get("dq0_deg")),
               "x": get("x"), "dx": get("dx")}  # fmt: skip
    path = f"{p}.initial.q_deg"
    q = init.get("q_deg", [-30.0, 88.0, 55.0])
    if not isinstance(q, list) or len(q) != lim.n_arm:
        raise ScenarioError(
            f"{path}: expected a list of {lim.n_arm} angles in degrees, one per arm joint, "
            f"got {show(q)}"
        )
    rng = RANGES["initial.q_deg[i]"]
    initial["q"] = [math.radians(rng.check(f"{path}[{i}]", v, lim, i)) for i, v in enumerate(q)]
    return initial


def _parse_commands(p: str, cmds, lim: Limits) -> dict:
    """[commands] as :class:`Signal` s, their values within the ranges of RANGES."""
    check_keys(f"{p}.commands", cmds, _COMMANDS)
    commands = {}
    if "q0" in cmds and "v" in cmds:
        raise ScenarioError(f"{p}.commands: give q0 (pitch mode) or v (velocity mode), not both")
    for key in ("q0", "v", "x_cog", "z_cog"):
        if key in cmds:
            commands[key] = parse_signal(
                f"{p}.commands.{key}", cmds[key], angle=key == "q0",
                allow_hold=key in ("x_cog", "z_cog"), level=RANGES[f"commands.{key}"], limits=lim,
                about=TARGET_REFERENCES.get(key, ()),
            )  # fmt: skip
    return commands


def parse_model_errors(p: str, errs, lim: Limits, table: str = "model_errors") -> dict:
    """[model_errors] (or the same keys of [plant]): numbers, or tuples of one per link, near
    the robot's values. One parser for every robot: a key the robot's model cannot change
    (``lim.nominal`` has the robot's keys: those of :data:`MODEL_ERROR_KEYS` but
    ``link_com_scales`` for the planar robot, the masses and ``link_com_scales`` for a 3D
    one) is refused naming it.

    Args:
        p: the key path of the scenario; errs: the table; lim: the robot's limits (its
            nominal values); table: ``"model_errors"`` or ``"plant"``.

    Raises:
        ScenarioError: an unknown key, one this robot does not take, a value out of range.
    """
    check_keys(f"{p}.{table}", errs, MODEL_ERROR_KEYS)
    model_errors = {}
    for key, value in errs.items():
        path = f"{p}.{table}.{key}"
        if key not in lim.nominal:
            raise ScenarioError(
                f"{path}: this robot's model cannot change {key} (a 3D robot's geometry is its "
                f"description's; the planar robot's CoMs follow its links); keys for it: "
                f"{', '.join(lim.nominal)}"
            )
        if isinstance(lim.nominal[key], tuple):
            if not isinstance(value, list) or len(value) != lim.n_arm:
                raise ScenarioError(
                    f"{path}: expected a list of {lim.n_arm} values, one per link, "
                    f"got {show(value)}"
                )
            rng = RANGES[f"{table}.{key}[i]"]
            model_errors[key] = tuple(
                rng.check(f"{path}[{i}]", v, lim, i) for i, v in enumerate(value)
            )
        else:
            model_errors[key] = RANGES[f"{table}.{key}"].check(path, value, lim)
    return model_errors


def _parse_plant(root: str, table: dict, lim: Limits) -> tuple[dict, float, tuple]:
    """[plant]: the robot as built (the [model_errors] keys), its damping, the payload
    carried throughout and the [[plant.payloads]] picked up and released."""
    p = f"{root}.plant"
    params = {k: v for k, v in table.items() if k in MODEL_ERROR_KEYS}
    plant = parse_model_errors(root, params, lim, "plant") if params else {}
    if "engine" in table:
        try:
            check_engine(table["engine"], f"{p}.engine", PLANTS)
        except TwmmInputError as exc:
            raise ScenarioError(str(exc)) from None
    plant["engine"] = SAGITTAL
    for key in ("arm_damping", "wheel_damping"):
        if key in table:
            plant[key] = RANGES[f"plant.{key}"].check(f"{p}.{key}", table[key])
    payload = RANGES["plant.payload"].check(f"{p}.payload", table.get("payload", 0.0), lim)
    return plant, payload, parse_payloads(p, table.get("payloads", []), lim)


def parse_payloads(p: str, events, lim: Limits) -> tuple[PayloadSpec, ...]:
    """[[plant.payloads]] (below the key path ``p``, the [plant] table's) as
    :class:`PayloadSpec` s, for every robot."""
    if not isinstance(events, list) or len(events) > MAX_WINDOWS:
        raise ScenarioError(
            f"{p}.payloads: expected an array of at most {MAX_WINDOWS} tables ([[plant.payloads]])"
        )
    payloads = []
    for i, e in enumerate(events):
        path = f"{p}.payloads[{i}]"
        check_keys(path, e, {"mass", "offset", "start", "stop"})
        if "mass" not in e:
            raise ScenarioError(f"{path}.mass: missing; the payload's mass in kg")
        mass = RANGES["plant.payload"].check(f"{path}.mass", e["mass"], lim)
        offset = e.get("offset", [0.0, 0.0, 0.0])
        if not isinstance(offset, list) or len(offset) != 3:
            raise ScenarioError(
                f"{path}.offset: expected [x, y, z] in m in the end-effector frame, "
                f"got {show(offset)}"
            )
        rng = RANGES["plant.payloads[i].offset[k]"]
        off = tuple(rng.check(f"{path}.offset[{k}]", v) for k, v in enumerate(offset))
        start = RANGES["plant.payloads[i].start/stop"].check(f"{path}.start", e.get("start", 0.0))
        stop = e.get("stop")
        if stop is not None:
            stop = RANGES["plant.payloads[i].start/stop"].check(f"{path}.stop", stop)
            if stop <= start:
                raise ScenarioError(f"{path}.stop: must be after start ({start:g} s), got {stop:g}")
        payloads.append(PayloadSpec(mass, off, start, stop))
    return tuple(payloads)


def _windows(path: str, value, key: str) -> tuple[tuple[float, float], ...]:
    """``[[start, duration], ...]`` -> a tuple of pairs [s]."""
    if not isinstance(value, list) or len(value) > MAX_WINDOWS:
        raise ScenarioError(
            f"{path}: expected a list of at most {MAX_WINDOWS} [start, duration] pairs in s, "
            f"got {show(value)}"
        )
    out = []
    for i, pair in enumerate(value):
        if not isinstance(pair, list) or len(pair) != 2:
            raise ScenarioError(f"{path}[{i}]: expected [start, duration] in s, got {show(pair)}")
        start = RANGES[f"{key}[i][0]"].check(f"{path}[{i}][0]", pair[0])
        out.append((start, RANGES[f"{key}[i][1]"].check(f"{path}[{i}][1]", pair[1])))
    return tuple(out)


#: the noise seed's range: numpy's generators take any integer >= 0; 2**32 keeps it portable
MAX_SEED = 2**32 - 1


def sensor_seed(p: str, sens) -> int:
    """[sensors] seed: an integer in [0, 2**32 - 1] (default 0)."""
    seed = sens.get("seed", 0) if isinstance(sens, dict) else 0
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ScenarioError(
            f"{p}.sensors.seed: expected an integer in [0, {MAX_SEED}] (the noise seed), "
            f"got {show(seed)}"
        )
    return seed


def parse_sensors(p: str, sens) -> dict:
    """[sensors.q0] / [sensors.dq0] as :class:`SensorSpec` s (noise still in deg, deg/s); the
    ``seed`` key is read by :func:`sensor_seed`."""
    check_keys(f"{p}.sensors", sens, {"q0", "dq0", "seed"})
    sensors = {}
    for key, spec in sens.items():
        if key == "seed":
            continue
        path = f"{p}.sensors.{key}"
        check_keys(path, spec, {"rate", "noise", "delay", "dropouts", "frozen"})
        rate = spec.get("rate")
        if rate is not None:
            rate = RANGES["sensors.*.rate"].check(f"{path}.rate", rate)
        noise = RANGES[f"sensors.{key}.noise"].check(f"{path}.noise", spec.get("noise", 0.0))
        delay = RANGES["sensors.*.delay"].check(f"{path}.delay", spec.get("delay", 0.0))
        dropouts = _windows(f"{path}.dropouts", spec.get("dropouts", []), "sensors.*.dropouts")
        frozen = _windows(f"{path}.frozen", spec.get("frozen", []), "sensors.*.frozen")
        sensors[key] = SensorSpec(rate, noise, delay, dropouts, frozen)
    return sensors


#: a disturbance's force components: the planar robot's (x, z) plane, or 3D
FORCE_AXES = {2: "[fx, fz]", 3: "[fx, fy, fz]"}


def parse_disturbances(p: str, dist, axes: int = 2) -> tuple[Disturbance, ...]:
    """[[disturbances]] as :class:`Disturbance` s, for every robot (the link is checked
    against the robot's model by the caller).

    Args:
        p: the key path of the scenario; dist: the array of tables; axes: the force's
            components, 2 (planar: fx, fz) or 3 (3D: fx, fy, fz) [N, world frame].

    Raises:
        ScenarioError: a bad table, naming its key path.
    """
    if not isinstance(dist, list) or len(dist) > MAX_WINDOWS:
        raise ScenarioError(
            f"{p}.disturbances: expected an array of at most {MAX_WINDOWS} tables "
            "([[disturbances]])"
        )
    out = []
    for i, d in enumerate(dist):
        path = f"{p}.disturbances[{i}]"
        check_keys(path, d, {"link", "force", "start", "duration"})
        if not isinstance(d.get("link"), str):
            raise ScenarioError(f"{path}.link: expected a link name, got {show(d.get('link'))}")
        force = d.get("force")
        if not isinstance(force, list) or len(force) != axes:
            raise ScenarioError(
                f"{path}.force: expected {FORCE_AXES[axes]} in N, got {show(force)}"
            )
        rng = RANGES["disturbances[i].force[k]"]
        components = tuple(rng.check(f"{path}.force[{k}]", v) for k, v in enumerate(force))
        start = RANGES["disturbances[i].start"].check(f"{path}.start", d.get("start", 0.0))
        dur = RANGES["disturbances[i].duration"].check(f"{path}.duration", d.get("duration", 0.1))
        out.append(Disturbance(d["link"], components, start, dur))
    return tuple(out)


def parse_scenario(data: dict, name: str = "scenario", base: Path | None = None) -> Scenario:
    """Validate a scenario given as a (TOML-decoded) dict: every key known, every number in
    its range (:data:`~twmm_wbc.sim.scenario_ranges.RANGES`, relative bounds for the plant's
    robot), the error naming the key path and the value.

    One schema for every robot: ``robot`` (default ``"paper"``) and the plant it runs on,
    :func:`plant_of` (``[plant] engine``); the 3D plant's tables are read by
    :mod:`.scenario3d`.

    Args:
        data: the decoded TOML; name: the name when ``data`` has none; base: the folder a
            relative path in it starts from (the file's folder; None: the working directory).

    Raises:
        ScenarioError: the first problem found.
    """
    if is_3d(data):
        from .scenario3d import parse_3d

        return parse_3d(data, name, base)
    p = "scenario"
    check_keys(p, data, _TOP)
    if not data:
        raise ScenarioError(f"{p}: no keys (an empty file, or only comments)")
    if data.get("robot", PAPER) != PAPER:
        raise ScenarioError(
            f"{p}.robot: the sagittal plant ([plant] engine = {SAGITTAL!r}) is the paper "
            f"robot's; {show(data['robot'])} runs on engine = {EXACT!r} (the default with a "
            "robot) or 'mujoco'"
        )
    duration, dt = check_timing(p, data)
    controller = _parse_controller(p, data.get("controller", {}))
    lim = with_fall_limit(plant_limits(), controller["fall_limit_deg"])
    initial = _parse_initial(p, data.get("initial", {}), lim)
    commands = _parse_commands(p, data.get("commands", {}), lim)
    given = {k: f"{p}.controller.{k}" for k in data.get("controller", {})}
    check_controller_choices(controller, given, commands, initial)
    model_errors = parse_model_errors(p, data.get("model_errors", {}), lim)
    sensors = parse_sensors(p, data.get("sensors", {}))
    seed = sensor_seed(p, data.get("sensors", {}))
    disturbances = parse_disturbances(p, data.get("disturbances", []))
    plant_table = data.get("plant", {})
    check_keys(f"{p}.plant", plant_table, PLANT_KEYS)
    plant, payload, payloads = _parse_plant(p, plant_table, lim)
    sname = check_name(p, data, name)
    return Scenario(sname, duration, dt, initial, commands, controller, model_errors,
                    sensors, disturbances, payload, data, plant, payloads, seed)  # fmt: skip


_BOMS = ((codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
         (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16"))  # fmt: skip


def decode_scenario(raw: bytes, source: str) -> dict:
    """The TOML document of a scenario file's bytes.

    UTF-8 only (the TOML standard), a UTF-8 byte-order mark allowed; UTF-16 and UTF-32 files
    are refused with a hint to save them as UTF-8, not decoded.

    Args:
        raw: the file's content; source: what to call the file in errors.

    Raises:
        ScenarioError: too large, not UTF-8, not TOML, nested too deeply, no keys.
    """
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(
            f"scenario: {source} is {len(raw)} bytes; a scenario file is at most "
            f"{MAX_FILE_BYTES} bytes"
        )
    for bom, encoding in _BOMS:
        if raw.startswith(bom):
            raise ScenarioError(
                f"scenario: {source} is {encoding} (it starts with a {encoding} byte-order "
                "mark); a scenario must be UTF-8 TOML: save it as UTF-8"
            )
    if raw.startswith(codecs.BOM_UTF8):
        raw = raw[len(codecs.BOM_UTF8) :]
    if b"\0" in raw:
        raise ScenarioError(
            f"scenario: {source} contains NUL bytes (binary, or UTF-16/32 without a "
            "byte-order mark); a scenario must be UTF-8 TOML"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ScenarioError(
            f"scenario: {source} is not UTF-8 (byte 0x{raw[exc.start]:02x} on line {line}); "
            "a scenario must be UTF-8 TOML"
        ) from None
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise ScenarioError(f"scenario: {source} nests tables or arrays too deeply") from None
    except ValueError as exc:  # TOMLDecodeError, or an integer of more than 4300 digits
        raise ScenarioError(f"scenario: {source} is not valid TOML ({exc})") from None
    if not data:
        raise ScenarioError(f"scenario: {source} has no keys (it is empty or only comments)")
    return data


def load_scenario(spec: str | Path) -> Scenario:
    """A built-in name (:data:`BUILTIN`: exp1-3; :data:`BUILTIN_3D`) or the path of a
    UTF-8 TOML file (:func:`parse_scenario`).

    Raises:
        ScenarioError: no such file, an unreadable or malformed file, a bad value (see
            :func:`decode_scenario`, :func:`parse_scenario`).
    """
    text_name = str(spec)
    if text_name in BUILTIN or text_name in BUILTIN_3D:
        raw = (resources.files("twmm_wbc.sim") / "scenarios" / f"{text_name}.toml").read_bytes()
        return parse_scenario(decode_scenario(raw, text_name), text_name)
    path = Path(spec)
    if not path.is_file():
        raise ScenarioError(
            f"scenario: {text_name!r} is neither a built-in ({', '.join(BUILTIN + BUILTIN_3D)}) "
            "nor a file"
        )
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise ScenarioError(
                f"scenario: {path} is {path.stat().st_size} bytes; a scenario file is at most "
                f"{MAX_FILE_BYTES} bytes"
            )
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"scenario: cannot read {path} ({exc.strerror or exc})") from None
    data = decode_scenario(raw, str(path))
    return parse_scenario(data, path.stem if "name" in data else name_of_file(path), path.parent)


def describe(sc: Scenario) -> dict[str, Any]:
    """A JSON-friendly summary of the validated scenario (for run.json)."""
    return {"name": sc.name, "duration": sc.duration, "dt": sc.dt, "source": sc.source}
