# Long file: one parser per table of the scenario schema, for every robot and plant.
"""The tables of a scenario file, one parser each, for every robot and plant.

``[initial]``, ``[controller]``, ``[plant]`` (with ``[[plant.payloads]]``), ``[model_errors]``,
``[sensors]`` and ``[[disturbances]]`` are read here for every scenario (``[commands]`` in
:mod:`.scenario_commands`). Each parser takes the :class:`Target` (the robot and the plant the
file runs on): where the plants differ in dimension (the arm's joints, the force's 2 or 3
axes) the target says how many, and a key of the schema that does not apply to the target is
refused naming the key and why (:data:`ONLY_ON`), so that a key means the same in every file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from twmm_wbc.config import ARM_TORQUES, ESTIMATOR_AUTO
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.estimation import PayloadRLSConfig
from twmm_wbc.registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS
from twmm_wbc.traction import TractionConfig

from .engines import EXACT, PLANTS, SAGITTAL, check_engine
from .scenario_ranges import (
    MAX_WINDOWS,
    RANGES,
    Limits,
    ScenarioError,
    check_keys,
    number,
    plant_limits,
    show,
    with_fall_limit,
)
from .sensors import SPEED_SOURCES
from .terrain import FLAT, MAX_BUMPS, Bump, Terrain, refuse_on_exact

__all__ = ["ESTIMATOR_OFF", "MODEL_ERROR_KEYS", "ONLY_ON", "PLANT_KEYS", "SPATIAL", "Disturbance",
           "PayloadSpec", "SensorSpec", "Target", "check_controller_choices", "check_links",
           "check_start_posture", "parse_controller", "parse_disturbances", "parse_initial",
           "parse_model_errors", "parse_payloads", "parse_plant", "parse_sensors",
           "refuse_elsewhere", "sensor_seed", "spatial_limits"]  # fmt: skip

#: the 3D plants (:data:`~.engines.ENGINES`) as one side of :data:`ONLY_ON`
SPATIAL = "3d"
MODEL_ERROR_KEYS = ("l0", "body_mass", "wheel_mass", "wheel_radius", "link_masses",
                    "link_lengths", "link_com_scales")  # fmt: skip
#: [plant] keys: the robot's parameters as built (the names of [model_errors]), the joint
#: and wheel friction, the payload carried throughout and the ones picked up and released,
#: the plant (engine), the ground's friction and MuJoCo's terrain (slope_deg, slope_x, bumps)
PLANT_KEYS = (*MODEL_ERROR_KEYS, "arm_damping", "wheel_damping", "payload", "payloads", "engine",
              "mu", "slope_deg", "slope_x", "bumps")  # fmt: skip
#: [controller] estimator: a registered estimator, "auto" or "none"
ESTIMATOR_OFF = "none"

#: the keys of the schema that apply on one side only (the sagittal plant, or a 3D one), by
#: table, each with why it does not apply on the other
ONLY_ON: dict[str, dict[str, tuple[str, str]]] = {
    "initial": {
        "dx": (SAGITTAL, "a 3D plant starts from its forward speed along the heading: write v"),
        "y": (SPATIAL, "the sagittal plant drives straight along x"),
        "psi_deg": (SPATIAL, "the sagittal plant drives straight along x (heading 0)"),
        "dpsi_deg": (SPATIAL, "the sagittal plant drives straight along x (it does not turn)"),
    },
    "controller": {
        "qp_fast": (SAGITTAL, "the 3D QP arm task always keeps its solver across ticks"),
        "payload_rls": (SAGITTAL, "a 3D run's estimator takes its defaults"),
        "cog_rows": (SPATIAL, "the sagittal CoG task has the rows x and z"),
        "cog_targets": (SPATIAL, "the CoG is planned along [[commands.ee]] windows, which run "
                                 "on a 3D plant"),
        "traction_mu": (SPATIAL, "the sagittal plant's wheels never slip"),
    },
    "plant": {
        "mu": (SPATIAL, "the sagittal plant's wheels roll without slip or lift-off"),
        "slope_deg": (SPATIAL, "terrain is MuJoCo's (engine = \"mujoco\")"),
        "slope_x": (SPATIAL, "terrain is MuJoCo's (engine = \"mujoco\")"),
        "bumps": (SPATIAL, "terrain is MuJoCo's (engine = \"mujoco\")"),
    },
    "sensors": {
        "v": (SPATIAL, "the sagittal plant's controller reads the true speed"),
    },
    "commands": {
        "w": (SPATIAL, "the sagittal plant drives straight: it has no yaw rate"),
        "y_cog": (SPATIAL, "the sagittal view moves the arm CoG in x and z only"),
        "ee": (SPATIAL, "the end-effector task runs on a 3D plant"),
        "waypoints": (SPATIAL, "a path in the plane needs a plant that turns"),
        **{k: (SPATIAL, "an open-loop torque schedule runs on a 3D plant; the sagittal "
                        "plant's runs are controlled") for k in ("tau_r", "tau_l", "arm")},
    },
}  # fmt: skip


@dataclass(frozen=True)
class Target:
    """The robot and plant a scenario's tables are read for.

    Attributes:
        robot: the scenario's name of the robot (``"paper"``, a preset, a preset file's path).
        engine: the plant (:data:`~.engines.PLANTS`).
    """

    robot: str
    engine: str

    @property
    def sagittal(self) -> bool:
        """Whether the plant is the paper robot's sagittal one."""
        return self.engine == SAGITTAL

    @property
    def side(self) -> str:
        """:data:`~.engines.SAGITTAL` or :data:`SPATIAL` (the sides of :data:`ONLY_ON`)."""
        return SAGITTAL if self.sagittal else SPATIAL

    @property
    def registry_kind(self) -> str:
        """The robot kind the part registries build for (``"planar"`` / ``"spatial"``)."""
        return "planar" if self.sagittal else "spatial"

    @cached_property
    def model(self):
        """The 3D plant's robot model (:class:`~twmm_wbc.spatial_model.Robot`; loaded once)."""
        from .robots3d import load_robot3d

        return load_robot3d(self.robot)

    def limits(self, fall_limit_deg: float) -> Limits:
        """What the relative ranges of this robot use, with the scenario's fall limit."""
        if self.sagittal:
            return with_fall_limit(plant_limits(), fall_limit_deg)
        return spatial_limits(self.model, fall_limit_deg)


def refuse_elsewhere(path: str, table: str, given, target: Target) -> None:
    """Refuse a key of ``table`` (:data:`ONLY_ON`) that does not apply on ``target``'s plant,
    naming the key, the plants it applies on and why.

    Args:
        path: the table's key path; table: its name in :data:`ONLY_ON`; given: its keys.
        target: the robot and plant.

    Raises:
        ScenarioError: the first such key.
    """
    only = ONLY_ON.get(table, {})
    for key in sorted(given):
        if key in only and only[key][0] != target.side:
            side, why = only[key]
            where = f"the {SAGITTAL} plant" if side == SAGITTAL else "a 3D plant (exact, mujoco)"
            raise ScenarioError(
                f"{path}.{key}: applies on {where} only, and this scenario runs on "
                f"{target.engine!r}: {why}"
            )


# ------------------------------------------------------------------------------ [initial]
_INITIAL = {"q0_deg", "dq0_deg", "x", "q_deg", "v", *ONLY_ON["initial"]}
#: ``[initial] q0_deg``: the static-equilibrium pitch of the initial arm posture
EQUILIBRIUM = "equilibrium"
#: the sagittal plant's default arm posture [deg] (the paper's Table 4)
TABLE4_Q_DEG = [-30.0, 88.0, 55.0]


def parse_initial(p: str, init, lim: Limits, target: Target) -> dict:
    """[initial] in SI (rad, m, rad/s, m/s), for every plant: ``q0_deg`` (a number or
    ``"equilibrium"``), ``dq0_deg``, ``x``, ``q_deg`` (one per arm joint, within the joint
    limits); the start speed ``v`` (on the sagittal plant also ``dx``, the same: it drives
    along x); on a 3D plant ``y``, ``psi_deg``, ``dpsi_deg``.

    Returns:
        ``q0``, ``dq0``, ``x``, ``q`` and, sagittal, ``dx``; 3D, ``y``, ``psi``, ``v``, ``dpsi``.

    Raises:
        ScenarioError: a key that does not apply, a value out of range (naming the key).
    """
    check_keys(f"{p}.initial", init, _INITIAL)
    refuse_elsewhere(f"{p}.initial", "initial", init, target)
    if "dx" in init and "v" in init:
        raise ScenarioError(f"{p}.initial.v: the sagittal plant's start speed is dx (along x, "
                            "its heading); give dx or v, not both")  # fmt: skip

    def get(key: str) -> float:
        return RANGES[f"initial.{key}"].check(f"{p}.initial.{key}", init.get(key, 0.0), lim)

    q = _posture(p, init, lim, target)
    q0 = _pitch(p, init, q, lim, target)
    out = {"q0": q0, "dq0": math.radians(get("dq0_deg")), "x": get("x")}
    if target.sagittal:
        return {**out, "dx": get("v" if "v" in init else "dx"), "q": q}
    return {"x": out["x"], "y": get("y"), "psi": math.radians(get("psi_deg")), "q0": q0,
            "dq0": out["dq0"], "v": get("v"), "dpsi": math.radians(get("dpsi_deg")),
            "q": q}  # fmt: skip


def _posture(p: str, init: dict, lim: Limits, target: Target) -> list[float]:
    """``q_deg`` [rad]; default: the sagittal plant's Table 4, a 3D preset's ready posture,
    else 0 clipped to the limits."""
    path = f"{p}.initial.q_deg"
    if target.sagittal:
        default, joints = TABLE4_Q_DEG, "arm joint"
    else:
        robot = target.model
        joints = f"joint of {robot.name}'s arm ({', '.join(robot.arm_joint_names)})"
        if robot.ready is not None:
            default = [round(math.degrees(v), 6) for v in robot.ready]
        else:
            default = [min(max(0.0, lo), hi)
                       for lo, hi in zip(lim.lower_deg, lim.upper_deg, strict=True)]  # fmt: skip
    q = init.get("q_deg", default)
    if not isinstance(q, list) or len(q) != lim.n_arm:
        raise ScenarioError(
            f"{path}: expected a list of {lim.n_arm} angles in degrees, one per {joints}, "
            f"got {show(q)}"
        )
    rng = RANGES["initial.q_deg[i]"]
    return [math.radians(rng.check(f"{path}[{i}]", v, lim, i)) for i, v in enumerate(q)]


def _pitch(p: str, init: dict, q: list[float], lim: Limits, target: Target) -> float:
    """``q0_deg`` [rad]: a number [deg] or the static-equilibrium pitch of the posture ``q``."""
    value = init.get("q0_deg", 0.0)
    if value == EQUILIBRIUM:
        if target.sagittal:
            from twmm_wbc.robot_loading import load_robot

            q0 = load_robot().planar.static_equilibrium_pitch(q)
        else:
            q0 = target.model.static_equilibrium_pitch(q)
        if abs(math.degrees(q0)) >= lim.fall_limit_deg:
            raise ScenarioError(
                f"{p}.initial.q0_deg: the static-equilibrium pitch of this posture, "
                f"{math.degrees(q0):.3g} deg, is beyond the fall limit ({lim.fall_limit_deg:g} deg)"
            )
        return float(q0)
    if isinstance(value, str):
        raise ScenarioError(
            f"{p}.initial.q0_deg: expected a number in deg or {EQUILIBRIUM!r}, got {show(value)}"
        )
    return math.radians(RANGES["initial.q0_deg"].check(f"{p}.initial.q0_deg", value, lim))


# --------------------------------------------------------------------------- [controller]
_CONTROLLER = {"balancer", "coupling", "arm_task", "qp_backend", "arm_torque", "fall_limit_deg",
               "estimator", *ONLY_ON["controller"]}  # fmt: skip
#: the part choices: the registries (a registered part is accepted by name)
_REGISTRIES = {"balancer": BALANCERS, "coupling": PITCH_MODELS, "arm_task": ARM_TASKS}
#: [controller]'s defaults on each side: the same parts, the arm torque the paper's (dob) on
#: its sagittal plant and inverse dynamics (id) on a 3D one
_DEFAULTS = {
    SAGITTAL: {"balancer": "backstepping", "coupling": "vdip", "arm_task": "cog",
               "qp_backend": "daqp", "qp_fast": True, "arm_torque": "dob",
               "fall_limit_deg": 30.0},
    SPATIAL: {"fall_limit_deg": 30.0, "balancer": "backstepping", "arm_task": "cog",
              "coupling": "vdip", "arm_torque": "id", "cog_rows": "auto", "cog_targets": "hold",
              "estimator": ESTIMATOR_AUTO, "traction_mu": None},
}  # fmt: skip
#: keys of [controller] that configure the QP arm task only
_QP_KEYS = ("qp_backend", "qp_fast")


def controller_choices(key: str, target: Target) -> tuple[str, ...] | None:
    """The names ``[controller] key`` may take on ``target`` (None: any string, checked when
    the controller is built: the sagittal plant's ``qp_backend``): the registries' names for
    the robot kind, ``"auto"``, ``"none"`` and the estimators, the arm torques, on a 3D plant
    the installed fast QP backends and the CoG task's rows and targets."""
    if key in _REGISTRIES:
        return _REGISTRIES[key].names(target.registry_kind)
    if key == "estimator":
        return (ESTIMATOR_AUTO, ESTIMATOR_OFF, *ESTIMATORS.names(target.registry_kind))
    if key == "arm_torque":
        return ARM_TORQUES
    if target.sagittal:
        return None
    from .scenario3d_control import choices3d

    return choices3d(key)


def parse_controller(p: str, ctrl, target: Target) -> dict:
    """[controller] merged over the plant's defaults (:data:`_DEFAULTS`); the part names
    checked against the registries for the robot kind, ``fall_limit_deg`` [deg] against its
    range.

    Raises:
        ScenarioError: an unknown key, one that does not apply on the plant, a value not
            allowed (naming the key and the values allowed).
    """
    check_keys(f"{p}.controller", ctrl, _CONTROLLER)
    refuse_elsewhere(f"{p}.controller", "controller", ctrl, target)
    controller = dict(_DEFAULTS[target.side])
    for key, value in ctrl.items():
        path = f"{p}.controller.{key}"
        if key == "qp_fast":
            if not isinstance(value, bool):
                raise ScenarioError(f"{path}: expected true or false, got {show(value)}")
        elif key in ("fall_limit_deg", "traction_mu"):
            value = RANGES[f"controller.{key}"].check(path, value)
        elif key == "payload_rls":
            value = _parse_payload_rls(path, value)
        else:
            allowed = controller_choices(key, target)
            if allowed is None and not isinstance(value, str):
                raise ScenarioError(f"{path}: expected a solver name, got {show(value)}")
            if allowed is not None and (not isinstance(value, str) or value not in allowed):
                raise ScenarioError(f"{path}: {show(value)} is not one of {', '.join(allowed)}")
        controller[key] = value
    if not target.sagittal and controller["arm_task"] == "cog-qp" and "qp_backend" not in ctrl:
        from twmm_wbc.cog_qp3d import default_qp_backend

        controller["qp_backend"] = default_qp_backend()
    return controller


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


def check_controller_choices(controller: dict, given: dict[str, str], commands: dict,
                             initial: dict | None = None) -> None:  # fmt: skip
    """Refuse combinations on the sagittal plant that would silently not do what they say:
    QP options without the QP arm task, CoG commands to an arm task that reads none, a CoG
    task started at a posture where it is singular.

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


# ------------------------------------------------------------- [model_errors] and [plant]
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


@dataclass(frozen=True)
class PayloadSpec:
    """A ``[[plant.payloads]]`` entry: ``mass`` [kg] at ``offset`` (x, y, z) [m] in the
    end-effector frame, carried from ``start`` to ``stop`` [s] (None: to the end)."""

    mass: float
    offset: tuple[float, float, float]
    start: float
    stop: float | None


def parse_plant(p: str, table, lim: Limits, target: Target) -> tuple[dict, float, tuple]:
    """[plant] (:data:`PLANT_KEYS`) for every plant: the robot as built (the [model_errors]
    keys), its damping, the payload carried throughout, the [[plant.payloads]] picked up and
    released and ``engine``; on a 3D plant ``mu`` and MuJoCo's terrain.

    Returns:
        (the table: ``engine``, the robot's parameters given and the damping given, and on
        a 3D plant every setting with its default; the payload [kg]; the payloads).

    Raises:
        ScenarioError: an unknown key, one that does not apply, a value out of range.
    """
    path = f"{p}.plant"
    check_keys(path, table, PLANT_KEYS)
    refuse_elsewhere(path, "plant", table, target)
    if "engine" in table:
        try:
            check_engine(table["engine"], f"{path}.engine", PLANTS)
        except TwmmInputError as exc:
            raise ScenarioError(str(exc)) from None
    masses = {k: v for k, v in table.items() if k in MODEL_ERROR_KEYS}
    plant = {} if target.sagittal else {"mu": None, "payload": 0.0, "arm_damping": 0.0,
                                        "wheel_damping": 0.0, "engine": target.engine,
                                        "slope_deg": 0.0, "slope_x": FLAT.slope_x,
                                        "bumps": ()}  # fmt: skip
    plant.update(parse_model_errors(p, masses, lim, "plant") if masses else {})
    for key, value in table.items():
        if key in (*MODEL_ERROR_KEYS, "payloads", "engine"):
            continue
        if key == "bumps":
            plant[key] = _parse_bumps(f"{path}.bumps", value)
        else:
            plant[key] = RANGES[f"plant.{key}"].check(f"{path}.{key}", value, lim)
    plant["engine"] = target.engine
    payload = plant.pop("payload", 0.0) if target.sagittal else plant["payload"]
    payloads = parse_payloads(path, table.get("payloads", []), lim)
    if not target.sagittal:
        _check_terrain(path, plant, payloads)
    return plant, payload, payloads


def _check_terrain(path: str, plant: dict, payloads: tuple) -> None:
    """Refuse terrain on the exact plant and payload events on MuJoCo's."""
    try:
        terrain = Terrain(plant["slope_deg"], plant["slope_x"], plant["bumps"])
        terrain.check(path)
        if plant["engine"] == EXACT:
            refuse_on_exact(terrain, path)
    except TwmmInputError as exc:
        raise ScenarioError(str(exc)) from None
    if payloads and plant["engine"] != EXACT:
        raise ScenarioError(
            f"{path}.payloads: the {plant['engine']!r} engine carries no payload events; "
            f'use engine = "{EXACT}" or drop [[plant.payloads]]'
        )


_BUMP = {"height", "x", "length"}


def _parse_bumps(path: str, bumps) -> tuple[Bump, ...]:
    """[[plant.bumps]] as :class:`~.terrain.Bump` s (height, x [m]; length [m], 0.1 m absent)."""
    if not isinstance(bumps, list) or len(bumps) > MAX_BUMPS:
        raise ScenarioError(f"{path}: expected an array of at most {MAX_BUMPS} tables "
                            "([[plant.bumps]]: height, x, length)")  # fmt: skip
    out = []
    for i, b in enumerate(bumps):
        where = f"{path}[{i}]"
        check_keys(where, b, _BUMP)
        for key in ("height", "x"):
            if key not in b:
                raise ScenarioError(f"{where}.{key}: missing (height, x [m] are needed)")
        val = {k: RANGES[f"plant.bumps[i].{k}"].check(f"{where}.{k}", v) for k, v in b.items()}
        out.append(Bump(**val))
    return tuple(out)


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


# ------------------------------------------------------------------------------ [sensors]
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


def parse_sensors(p: str, sens, target: Target | None = None) -> tuple[dict, dict | None]:
    """[sensors]: ``q0`` / ``dq0`` as :class:`SensorSpec` s (noise still in deg, deg/s) and,
    on a 3D plant, ``v`` (:func:`_parse_speed`); the ``seed`` key is read by
    :func:`sensor_seed`.

    Args:
        p: the scenario's key path; sens: the table; target: the robot and plant (None: the
            sagittal plant's keys).

    Returns:
        (the pitch sensors by key, the speed sensor's settings or None when not given).
    """
    check_keys(f"{p}.sensors", sens, {"q0", "dq0", "seed", "v"})
    refuse_elsewhere(f"{p}.sensors", "sensors", sens, target or Target("paper", SAGITTAL))
    sensors = {}
    for key, spec in sens.items():
        if key in ("seed", "v"):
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
    speed = _parse_speed(f"{p}.sensors.v", sens["v"]) if "v" in sens else None
    return sensors, speed


def _parse_speed(path: str, spec) -> dict:
    """[sensors.v]: ``source`` (:data:`~.sensors.SPEED_SOURCES`) and, with ``encoders+imu``,
    the estimator's ``blend_s`` [s], ``slip_speed`` [m/s] (false: no slip detection) and
    ``grip_s`` [s] (:class:`~twmm_wbc.traction.TractionConfig`), the accelerometer's
    ``accel_noise`` and ``accel_bias`` [m/s^2] (default 0: ideal)."""
    check_keys(path, spec, {"source", "blend_s", "slip_speed", "grip_s", "accel_noise",
                            "accel_bias"})  # fmt: skip
    source = spec.get("source", "encoders")
    if not isinstance(source, str) or source not in SPEED_SOURCES:
        raise ScenarioError(f"{path}.source: {show(source)} is not one of "
                            f"{', '.join(SPEED_SOURCES)}")  # fmt: skip
    tuning = sorted(set(spec) - {"source"})
    if tuning and source != "encoders+imu":
        raise ScenarioError(f"{path}.{tuning[0]}: only the fused source (source = "
                            f'"encoders+imu") has an estimator to set')  # fmt: skip
    base = TractionConfig()
    slip = spec.get("slip_speed", base.slip_speed)
    if slip is not False:
        slip = RANGES["sensors.v.slip_speed"].check(f"{path}.slip_speed", slip)
    traction = TractionConfig(
        blend=RANGES["sensors.v.blend_s"].check(f"{path}.blend_s", spec.get("blend_s", base.blend)),
        slip_speed=None if slip is False else slip,
        grip_time=RANGES["sensors.v.grip_s"].check(f"{path}.grip_s",
                                                   spec.get("grip_s", base.grip_time)),
    )  # fmt: skip
    accel = {k: RANGES[f"sensors.v.{k}"].check(f"{path}.{k}", spec[k])
             for k in ("accel_noise", "accel_bias") if k in spec}  # fmt: skip
    return {"source": source, "traction": traction, **accel}


# ------------------------------------------------------------------------ [[disturbances]]
@dataclass(frozen=True)
class Disturbance:
    """A world-frame force [N] on ``link`` from ``start`` for ``duration`` [s]: (fx, fz) on
    the sagittal plant, (fx, fy, fz) on a 3D one."""

    link: str
    force: tuple[float, ...]
    start: float
    duration: float


#: a disturbance's force components: the sagittal plant's (x, z) plane, or 3D
FORCE_AXES = {2: "[fx, fz]", 3: "[fx, fy, fz]"}


def parse_disturbances(p: str, dist, axes: int = 2) -> tuple[Disturbance, ...]:
    """[[disturbances]] as :class:`Disturbance` s, for every robot (the link is checked
    against the robot's model by the caller).

    Args:
        p: the key path of the scenario; dist: the array of tables; axes: the force's
            components, 2 (the sagittal plant: fx, fz) or 3 (3D: fx, fy, fz) [N, world frame].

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


# ----------------------------------------------------------------- a 3D robot's own checks
def spatial_limits(robot, fall_limit_deg: float = 30.0) -> Limits:
    """The :class:`~.scenario_ranges.Limits` of a 3D robot
    (:class:`~twmm_wbc.spatial_model.Robot`: what its relative ranges use)."""
    from .robots3d import nominal_masses

    return Limits(
        n_arm=robot.n_arm,
        lower_deg=tuple(round(math.degrees(v), 6) for v in robot.lower),
        upper_deg=tuple(round(math.degrees(v), 6) for v in robot.upper),
        reach=math.nan,  # the CoG commands' bounds on a 3D plant do not use it
        cog_reach=math.nan,
        l0=robot.l0,
        arm_mass=robot.arm_mass,
        nominal=nominal_masses(robot),  # what [model_errors] / [plant] may change
        fall_limit_deg=fall_limit_deg,
        wheel_effort=float(min(robot.wheel_effort)),
        arm_effort=tuple(float(v) for v in robot.arm_effort),
    )


def check_links(p: str, robot, disturbances: tuple) -> None:
    """Refuse a disturbance on a link the 3D robot does not have, listing its links."""
    import pinocchio as pin

    links = [f.name for f in robot.model.frames if f.type == pin.FrameType.BODY]
    for i, d in enumerate(disturbances):
        if d.link not in links:
            raise ScenarioError(
                f"{p}.disturbances[{i}].link: {d.link!r} is not a link of {robot.name}; "
                f"links: {', '.join(links)}"
            )


def check_start_posture(p: str, robot, q: list, control) -> None:
    """Refuse a start posture at which the 3D controller's CoG task is singular (naming
    ``initial.q_deg``); ``control``: the :class:`~.scenario3d_control.Control3D`."""
    from twmm_wbc.posture import check_posture

    from .scenario3d_control import cog_rows

    task = control.settings["arm_task"]
    if task not in ("cog", "cog-qp"):
        return
    try:
        check_posture(
            robot, q, key=f"{p}.initial.q_deg", rows=cog_rows(robot, control.settings["cog_rows"])
        )
    except TwmmInputError as exc:
        raise ScenarioError(f"{exc} (arm_task {task!r})") from None
