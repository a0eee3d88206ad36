# Long file: one parser per table, kept with the decoding of the bytes they depend on.
"""Scenario files: a run described in TOML, validated with the key path of every error.

A scenario fixes the robot and the plant it runs on, the duration and step, the initial state,
the commands as functions of time, the controller, what the controller's model gets wrong, the
sensors, plant changes and disturbances. One schema and one :class:`Scenario` for every robot:
``robot`` is ``"paper"`` (the default), a preset or a preset TOML file, and ``[plant] engine``
the plant (:data:`~twmm_wbc.sim.plant.engines.PLANTS`: ``"sagittal"``, the paper robot's fast exact
plant driving straight, the default of a file without ``robot``; ``"exact"``, the 3D plant, the
default of a file with one; ``"mujoco"``). The built-ins are package data (``sim/scenarios/*.toml``;
the paper's experiments ``exp1``-``exp3`` are also in ``examples/scenarios/``). Schema: README.md,
"Scenario files". The commands are in :mod:`.signals`, the range of every number in
:mod:`.ranges`.
"""

from __future__ import annotations

import codecs
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.tomlcompat import tomllib

from ..plant.engines import EXACT, PLANTS, SAGITTAL
from .commands import parse_commands
from .plant_tables import (
    MODEL_ERROR_KEYS,
    PLANT_KEYS,
    Disturbance,
    PayloadSpec,
    SensorSpec,
    check_links,
    parse_disturbances,
    parse_model_errors,
    parse_payloads,
    parse_plant,
    parse_sensors,
    sensor_seed,
)
from .ranges import (
    MAX_FILE_BYTES,
    NAME_PATTERN,
    ScenarioError,
    check_keys,
    check_name,
    check_timing,
    name_of_file,
    show,
)
from .signals import SIGNAL_KINDS, Signal, parse_signal
from .tables import (
    ESTIMATOR_OFF,
    Target,
    check_controller_choices,
    check_start_posture,
    parse_controller,
    parse_initial,
)

if TYPE_CHECKING:
    from .controlled import Control3D

#: the names of this module; the commands' (Signal, parse_signal) come from scenario_signals,
#: the tables' parsers (parse_model_errors, ...) from scenario_plant and scenario_tables
__all__ = ["BUILTIN", "BUILTIN_3D", "ESTIMATOR_OFF", "MODEL_ERROR_KEYS", "NAME_PATTERN", "PAPER",
           "PLANT_KEYS",
           "SIGNAL_KINDS", "Disturbance", "PayloadSpec", "Scenario", "ScenarioError",
           "SensorSpec", "Signal", "check_controller_choices", "decode_scenario", "describe",
           "is_3d", "kind_of", "load_scenario", "parse_disturbances", "parse_model_errors",
           "parse_payloads", "parse_scenario", "parse_sensors", "parse_signal", "plant_of",
           "sensor_seed", "tomllib"]  # fmt: skip

#: ``robot``'s default: the paper's robot
PAPER = "paper"


def plant_of(data) -> str:
    """The plant a decoded scenario runs on (:data:`~twmm_wbc.sim.plant.engines.PLANTS`): its
    ``[plant] engine``, else ``"sagittal"`` for a file that names no ``robot`` and ``"exact"`` (the
    3D plant) for one that does. A value that is not a plant's name is refused by the parse."""
    table = data.get("plant") if isinstance(data, dict) else None
    engine = table.get("engine") if isinstance(table, dict) else None
    if isinstance(engine, str) and engine in PLANTS:
        return engine
    return EXACT if isinstance(data, dict) and "robot" in data else SAGITTAL


def is_3d(data) -> bool:
    """Whether a decoded scenario runs on a 3D plant (:func:`plant_of` is not sagittal)."""
    return plant_of(data) != SAGITTAL


def kind_of(data) -> str:
    """The :attr:`Scenario.kind` of a decoded scenario, before it is parsed: ``"planar"`` on the
    sagittal plant, ``"3d"`` on a 3D one (:func:`is_3d`)."""
    return "3d" if is_3d(data) else "planar"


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


# ------------------------------------------------------------------------------ scenario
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
            (:class:`~.signals.Signal` s), or a 3D open-loop schedule's ``tau_r``,
            ``tau_l``, ``arm``; empty for a controlled 3D run (its commands are in ``control``).
        controller: the ``[controller]`` table merged over the plant's defaults
            (``fall_limit_deg`` [deg] and the part choices).
        model_errors: what the controller's model gets wrong (SI).
        sensors: ``[sensors.q0]`` / ``[sensors.dq0]`` (:class:`SensorSpec` s);
            sensor_seed: their noise seed.
        disturbances: ``[[disturbances]]`` (:class:`Disturbance` s).
        payload: [kg] at the end effector, all along. payloads: ``[[plant.payloads]]``.
        source: the TOML as given (for run.json).
        plant: ``[plant]``: ``engine`` (:data:`~twmm_wbc.sim.plant.engines.PLANTS`), the robot's
            parameters as built (SI, tuples per link), its damping; on a 3D plant also ``mu``,
            ``payload`` and the terrain.
        robot: ``"paper"``, a preset's name or a preset file's path.
        control: the 3D controller's settings and commands
            (:class:`~.controlled.Control3D`; None: the sagittal plant's controller,
            or a 3D open-loop torque schedule).
        speed: ``[sensors.v]`` of a 3D run (None: the engine's default).
        base: the folder its relative paths start from (the file's; None: the working
            directory), for a re-read of ``source`` with changes.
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
    base: Path | None = None

    @property
    def engine(self) -> str:
        """The plant the scenario runs on (:data:`~twmm_wbc.sim.plant.engines.PLANTS`)."""
        return self.plant.get("engine", SAGITTAL)

    @property
    def kind(self) -> str:
        """The plant it runs on (:func:`twmm_wbc.sim.run.experiments.run_scenario`): ``"planar"``
        on the sagittal plant, ``"3d"`` on a 3D one."""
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


def parse_scenario(data: dict, name: str = "scenario", base: Path | None = None) -> Scenario:
    """Validate a scenario given as a (TOML-decoded) dict: every key known, every number in
    its range (:data:`~twmm_wbc.sim.scenario.ranges.RANGES`, relative bounds for the plant's
    robot), the error naming the key path and the value.

    One schema for every robot: ``robot`` (default ``"paper"``) and the plant it runs on
    (:func:`plant_of`: ``[plant] engine``) make the :class:`~.tables.Target` every
    table is read for, by one parser each (:mod:`.tables`, :mod:`.plant_tables`,
    :mod:`.commands`).

    Args:
        data: the decoded TOML; name: the name when ``data`` has none; base: the folder a
            relative path in it starts from (the file's folder; None: the working directory).

    Raises:
        ScenarioError: the first problem found.
    """
    p = "scenario"
    check_keys(p, data, _TOP)
    if not data:
        raise ScenarioError(f"{p}: no keys (an empty file, or only comments)")
    target = _target(p, data, base)
    duration, dt = check_timing(p, data)
    ctrl = data.get("controller", {})
    controller = parse_controller(p, ctrl, target)
    lim = target.limits(controller["fall_limit_deg"])
    initial = parse_initial(p, data.get("initial", {}), lim, target)
    commands, control = parse_commands(p, data.get("commands", {}), ctrl, controller, lim,
                                       target, duration)  # fmt: skip
    open_loop = not target.sagittal and control is None
    if target.sagittal:
        check_controller_choices(controller, {k: f"{p}.controller.{k}" for k in ctrl}, commands,
                                 initial)  # fmt: skip
    elif control is not None:
        check_start_posture(p, target.model, initial["q"], control)
    else:  # a torque schedule: the fall limit is its only setting
        controller = {"fall_limit_deg": controller["fall_limit_deg"]}
    plant, payload, payloads = parse_plant(p, data.get("plant", {}), lim, target)
    for key, given in (("payload", payload > 0.0), ("payloads", payloads)):
        if given and not target.sagittal and target.model.ee_frame is None:
            raise ScenarioError(f"{p}.plant.{key}: the robot {target.robot!r} has no end effector")
    if open_loop and "model_errors" in data:
        raise ScenarioError(
            f"{p}.model_errors: an open-loop torque schedule has no controller to be wrong; "
            "give the controller commands (e.g. [commands] v), or set the plant's own masses "
            "in [plant]"
        )
    model_errors = parse_model_errors(p, data.get("model_errors", {}), lim)
    disturbances = parse_disturbances(p, data.get("disturbances", []), 2 if target.sagittal else 3)
    if not target.sagittal:
        check_links(p, target.model, disturbances)
    sname = check_name(p, data, name)
    if open_loop and "sensors" in data:
        raise ScenarioError(
            f"{p}.sensors: an open-loop torque schedule measures nothing; give the controller "
            "commands (e.g. [commands] v) for a controlled run, or drop [sensors]"
        )
    sensors, speed = parse_sensors(p, data.get("sensors", {}), target)
    seed = sensor_seed(p, data.get("sensors", {}))
    return Scenario(sname, duration, dt, initial, commands, controller, model_errors, sensors,
                    disturbances, payload, data, plant, payloads, seed, target.robot, control,
                    speed, base)  # fmt: skip


def _target(p: str, data: dict, base: Path | None) -> Target:
    """The robot (``robot``, default ``"paper"``; a preset file's path from ``base``) and the
    plant (:func:`plant_of`) the scenario's tables are read for.

    Raises:
        ScenarioError: a robot that is not known, or that the plant cannot carry.
    """
    engine = plant_of(data)
    if engine == SAGITTAL:
        if data.get("robot", PAPER) != PAPER:
            raise ScenarioError(
                f"{p}.robot: the sagittal plant ([plant] engine = {SAGITTAL!r}) is the paper "
                f"robot's; {show(data['robot'])} runs on engine = {EXACT!r} (the default with a "
                "robot) or 'mujoco'"
            )
        return Target(PAPER, engine)
    from .robots import check_robot_name

    try:
        target = Target(check_robot_name(data.get("robot", PAPER), f"{p}.robot", base), engine)
        target.model  # noqa: B018 (loaded here: a preset file's errors name its key)
    except TwmmInputError as exc:  # a preset file's own errors name the file and its key
        message = str(exc)
        raise ScenarioError(message if message.startswith(p) else f"{p}.robot: {message}") from None
    return target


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
