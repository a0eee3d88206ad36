"""The tables of a scenario file, one parser each, for every robot and plant: the target.

:class:`Target` is the robot and the plant a file runs on; :data:`ONLY_ON` declares the keys
of the schema that apply on one plant only, and :func:`refuse_elsewhere` refuses one on the
other naming the key and why, so that a key means the same in every file. ``[initial]`` and
``[controller]`` are read here; ``[plant]``, ``[model_errors]``, ``[sensors]`` and
``[[disturbances]]`` in :mod:`.plant_tables`, ``[commands]`` in :mod:`.commands`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from twmm_wbc.control.config import ARM_TORQUES, ESTIMATOR_AUTO
from twmm_wbc.control.payload_config import PayloadRLSConfig
from twmm_wbc.control.registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS
from twmm_wbc.errors import TwmmInputError

from ..plant.engines import SAGITTAL
from ..plant.sagittal_model import sagittal_model
from .arm_tasks import cog_tasks, reads_cog, task_config_keys, tasks_taking
from .ranges import (
    RANGES,
    Limits,
    ScenarioError,
    check_keys,
    number,
    plant_limits,
    show,
    with_fall_limit,
)

__all__ = ["CONTROLLER_TABLE", "ESTIMATOR_OFF", "ONLY_ON", "SAGITTAL", "SPATIAL", "Target",
           "check_controller_choices", "check_start_posture", "controller_choices",
           "parse_controller", "parse_initial", "refuse_elsewhere", "spatial_limits"]  # fmt: skip

#: the 3D plants (:data:`~twmm_wbc.sim.plant.engines.ENGINES`) as one side of :data:`ONLY_ON`
SPATIAL = "3d"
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
        "ee_kp": (SPATIAL, "the end-effector task runs on a 3D plant"),
        "ee_kv": (SPATIAL, "the end-effector task runs on a 3D plant"),
        "k_lean": (SPATIAL, "the sagittal controller has no velocity loop"),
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
        engine: the plant (:data:`~twmm_wbc.sim.plant.engines.PLANTS`).
    """

    robot: str
    engine: str

    @property
    def sagittal(self) -> bool:
        """Whether the plant is the paper robot's sagittal one."""
        return self.engine == SAGITTAL

    @property
    def side(self) -> str:
        """:data:`~twmm_wbc.sim.plant.engines.SAGITTAL` or :data:`SPATIAL` (the sides of
        :data:`ONLY_ON`)."""
        return SAGITTAL if self.sagittal else SPATIAL

    @property
    def registry_kind(self) -> str | None:
        """The robot kind of the parts a scenario may name: ``"spatial"`` on a 3D plant, None
        (any kind: a planar-only part runs on the planar robot) on the sagittal plant."""
        return None if self.sagittal else "spatial"

    @cached_property
    def model(self):
        """The 3D plant's robot model (:class:`~twmm_wbc.robot.robot.Robot`; loaded once)."""
        from .robots import load_robot3d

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
            from twmm_wbc.robot.loading import load_robot

            q0 = sagittal_model(load_robot()).static_equilibrium_pitch(q)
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
CONTROLLER_TABLE = frozenset({"balancer", "coupling", "arm_task", "qp_backend", "arm_torque",
                              "fall_limit_deg", "estimator", *ONLY_ON["controller"]})  # fmt: skip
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
              "estimator": ESTIMATOR_AUTO, "traction_mu": None, "ee_kp": None,
              "ee_kv": None, "k_lean": None},
}  # fmt: skip
#: keys of [controller] that take a number [their units in :data:`.ranges.RANGES`]
_NUMBER_KEYS = ("traction_mu", "ee_kp", "ee_kv", "k_lean")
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
    from .controlled import choices3d

    return choices3d(key)


def parse_controller(p: str, ctrl, target: Target) -> dict:
    """[controller] merged over the plant's defaults (:data:`_DEFAULTS`); the part names
    checked against the registries for the robot kind, ``fall_limit_deg`` [deg] against its
    range.

    Raises:
        ScenarioError: an unknown key, one that does not apply on the plant, a value not
            allowed (naming the key and the values allowed).
    """
    check_keys(f"{p}.controller", ctrl, CONTROLLER_TABLE)
    refuse_elsewhere(f"{p}.controller", "controller", ctrl, target)
    controller = dict(_DEFAULTS[target.side])
    for key, value in ctrl.items():
        path = f"{p}.controller.{key}"
        if key == "qp_fast":
            if not isinstance(value, bool):
                raise ScenarioError(f"{path}: expected true or false, got {show(value)}")
        elif key in ("fall_limit_deg", *_NUMBER_KEYS):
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
    reads_backend = "qp_backend" in task_config_keys(controller["arm_task"], target.registry_kind)
    if not target.sagittal and reads_backend and "qp_backend" not in ctrl:
        from twmm_wbc.control.cog_qp import default_qp_backend

        controller["qp_backend"] = default_qp_backend()
    return controller


def _parse_payload_rls(path: str, table) -> PayloadRLSConfig:
    """[controller.payload_rls]: the fields of :class:`PayloadRLSConfig` (payload_config)."""
    fields = PayloadRLSConfig.__dataclass_fields__
    check_keys(path, table, fields)
    values = {}
    for key, value in table.items():
        integer = fields[key].type in (int, "int")
        if integer and (isinstance(value, bool) or not isinstance(value, int)):
            raise ScenarioError(f"{path}.{key}: expected an integer, got {show(value)}")
        values[key] = value if integer or key == "measurement" else number(f"{path}.{key}", value)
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
    keys = task_config_keys(task)
    for key in _QP_KEYS:
        if key in given and key not in keys:
            users = [repr(n) for n in tasks_taking(key)]
            who = f"the arm task {users[0]} uses" if len(users) == 1 else (
                f"the arm tasks {', '.join(users)} use")  # fmt: skip
            raise ScenarioError(f"{given[key]}: only {who} a QP solver, and arm_task is {task!r}")
    reads = getattr(ARM_TASKS.get(task), "command_fields", frozenset())
    for key in ("x_cog", "z_cog"):
        if key in commands and key not in reads:
            raise ScenarioError(
                f"scenario.commands.{key}: the arm task {task!r} does not read CoG commands "
                f"(CoG tasks: {', '.join(cog_tasks())})"
            )
    if initial is not None and "x_cog" in reads:
        from twmm_wbc.control.posture import check_posture
        from twmm_wbc.robot.loading import load_robot

        try:
            check_posture(sagittal_model(load_robot()), initial["q"], key="scenario.initial.q_deg")
        except TwmmInputError as exc:
            raise ScenarioError(f"{exc} (arm_task {task!r})") from None


# ----------------------------------------------------------------- a 3D robot's own checks
def spatial_limits(robot, fall_limit_deg: float = 30.0) -> Limits:
    """The :class:`~.ranges.Limits` of a 3D robot
    (:class:`~twmm_wbc.robot.robot.Robot`: what its relative ranges use)."""
    from .robots import nominal_masses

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


def check_start_posture(p: str, robot, q: list, control) -> None:
    """Refuse a start posture at which the 3D controller's CoG task is singular (naming
    ``initial.q_deg``), for an arm task that reads the CoG command (its ``command_fields``);
    ``control``: the :class:`~.controlled.Control3D`."""
    from twmm_wbc.control.posture import check_posture

    from .controlled import cog_rows

    task = control.settings["arm_task"]
    if not reads_cog(task):
        return
    try:
        check_posture(
            robot, q, key=f"{p}.initial.q_deg", rows=cog_rows(robot, control.settings["cog_rows"])
        )
    except TwmmInputError as exc:
        raise ScenarioError(f"{exc} (arm_task {task!r})") from None
