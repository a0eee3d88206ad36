# Long file: the 3D schema's parsers and checks; issue #20 item 4 merges it with scenario.py.
"""The tables of a scenario on a 3D plant: a robot of :mod:`.robots3d` driven by an open-loop
torque schedule or by the whole-body controller (the controlled form: :mod:`.scenario3d_control`).

A scenario runs on a 3D plant when its ``[plant] engine`` is ``"exact"`` or ``"mujoco"``, the
default of a file with a top-level ``robot = NAME`` (``paper`` | ``z1`` | ``kinova`` | ``panda``
| ``ur5`` | a preset file); :func:`~.scenario.parse_scenario` reads every file and hands these
to :func:`parse_3d`, into the one :class:`~.scenario.Scenario`. In the open-loop form the commands
are the motor torques themselves: ``tau_r``, ``tau_l`` [N m] as signals of time (the kinds of
:mod:`.scenario_signals`, but ``hold``), and the arm either ``"gravity-hold"`` (each tick the
arm's gravity torques at the current state, from the model) or one torque signal per joint.
Every key and number is checked with its key path against :data:`.scenario_ranges.RANGES`,
the robot-relative bounds (joint limits, torque limits) those of the named robot.

Schema (README.md, "3D scenarios")::

    robot = "z1"
    duration = 3.0            # [s]; dt [s] as the planar scenarios
    [initial]                 # q0_deg (or "equilibrium"), dq0_deg, x, y, psi_deg, v,
    q_deg = [0, 30, -30, 0, 0, 0]    # dpsi_deg; the arm posture, one angle per joint
                              # (default: the preset's ready posture, else 0 clipped to
                              # the limits; a CoG task's singular posture is refused)
    [commands]
    tau_r = { kind = "step", time = 1.0, before = 0.0, after = 2.0 }   # [N m]
    tau_l = 0.0
    arm = "gravity-hold"      # or [sig, sig, ...], one per arm joint [N m]
    [plant]
    mu = 0.8                  # friction coefficient (absent: no slip check, lift-off only)
    engine = "exact"          # or "mujoco" (the same robot on MuJoCo, sim/engines.py)
    slope_deg = 5.0           # mujoco only: a ramp from slope_x = 0.5 m on (sim/terrain.py)
    bumps = [{ height = 0.01, x = 0.3, length = 0.1 }]   # mujoco only: boxes across the path
    body_mass = 7.5           # the robot as built [kg]: body_mass, wheel_mass, link_masses;
    link_com_scales = [...]   # [-] one per arm link: its CoM's position in its joint frame x it
    [[plant.payloads]]        # picked up and released, as in a planar file (exact engine)
    mass = 0.5
    start = 1.0
    [model_errors]            # what the controller believes (controlled form): the masses
    link_masses = [...]       # [kg], one per arm link; body_mass, wheel_mass
    [[disturbances]]          # a world-frame push on any link: force = [fx, fy, fz] [N]
    link = "ee"
    force = [20.0, 0.0, 0.0]
    start = 1.0
    duration = 0.1
    [controller]
    fall_limit_deg = 30.0     # the run ends when |q0| exceeds it

The controlled form (``[commands] v, w, q0, x_cog, y_cog, z_cog, waypoints,
[[commands.ee]]`` and the
``[controller]`` table) is described in :mod:`.scenario3d_control`; a file is one or the other.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from twmm_wbc.deprecated import warn_renamed
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.posture import check_posture
from twmm_wbc.spatial_model import Robot
from twmm_wbc.traction import TractionConfig

from .engines import EXACT, check_engine
from .robots3d import check_robot_name, load_robot3d, nominal_masses
from .scenario import (
    MODEL_ERROR_KEYS,
    PayloadSpec,
    Scenario,
    is_3d,
    parse_disturbances,
    parse_model_errors,
    parse_payloads,
    parse_scenario,
    parse_sensors,
    sensor_seed,
)
from .scenario3d_control import CONTROLLER_KEYS, Control3D, cog_rows, parse_control
from .scenario_ranges import (
    RANGES,
    Limits,
    Range,
    ScenarioError,
    check_keys,
    check_name,
    check_timing,
    show,
)
from .scenario_signals import Signal, parse_signal
from .sensors import SPEED_SOURCES
from .terrain import FLAT, MAX_BUMPS, Bump, Terrain, refuse_on_exact

#: (``Scenario3D``, deprecated, is served by the module's ``__getattr__``)
__all__ = ["ARM_GRAVITY_HOLD", "is_3d", "parse_3d", "parse_scenario3d", "spatial_limits"]

#: ``[commands] arm``: the arm's gravity torques at the current state, every tick
ARM_GRAVITY_HOLD = "gravity-hold"
#: ``[initial] q0_deg``: the static-equilibrium pitch of the initial arm posture
EQUILIBRIUM = "equilibrium"

_TOP = {"name", "description", "robot", "duration", "dt", "initial", "commands", "plant",
        "controller", "sensors", "model_errors", "disturbances"}  # fmt: skip
_INITIAL = {"q0_deg", "dq0_deg", "x", "y", "psi_deg", "v", "dpsi_deg", "q_deg"}
_COMMANDS = {"tau_r", "tau_l", "arm"}
#: [plant] of a 3D scenario, the one declared table of its keys: the ground (mu), the
#: engine, the damping, the payload carried throughout and those picked up and released
#: ([[plant.payloads]]), the robot's masses as built (:data:`~.robots3d.MASS_KEYS`), MuJoCo's
#: terrain (slope_deg, slope_x, bumps: sim/terrain.py)
PLANT_KEYS = ("mu", "payload", "arm_damping", "wheel_damping", "engine", "slope_deg", "slope_x",
              "bumps", "payloads", *MODEL_ERROR_KEYS)  # fmt: skip
_BUMP = {"height", "x", "length"}
_CONTROLLER = {"fall_limit_deg"}
#: the commands of a controlled 3D scenario (sim/scenario3d_control.py)
_CONTROLLED_COMMANDS = {"v", "w", "q0", "x_cog", "y_cog", "z_cog", "ee", "waypoints"}


def __getattr__(name: str):
    """``Scenario3D``: the deprecated name of :class:`~.scenario.Scenario` (0.3: one scenario
    class for every robot; removed after 0.3)."""
    if name == "Scenario3D":
        warn_renamed("sim.scenario3d.Scenario3D", "sim.scenario.Scenario")
        return Scenario
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def parse_scenario3d(data: dict, name: str = "scenario", base: Path | None = None) -> Scenario:
    """Deprecated: :func:`~.scenario.parse_scenario`, which reads every scenario (removed
    after 0.3)."""
    warn_renamed("sim.scenario3d.parse_scenario3d", "sim.scenario.parse_scenario")
    return parse_scenario(data, name, base)


def spatial_limits(robot: Robot, fall_limit_deg: float = 30.0) -> Limits:
    """The :class:`~.scenario_ranges.Limits` of a 3D robot (what its relative ranges use)."""
    return Limits(
        n_arm=robot.n_arm,
        lower_deg=tuple(round(math.degrees(v), 6) for v in robot.lower),
        upper_deg=tuple(round(math.degrees(v), 6) for v in robot.upper),
        reach=math.nan,  # the CoG commands are the planar scenarios' only
        cog_reach=math.nan,
        l0=robot.l0,
        arm_mass=robot.arm_mass,
        nominal=nominal_masses(robot),  # what [model_errors] / [plant] may change
        fall_limit_deg=fall_limit_deg,
        wheel_effort=float(min(robot.wheel_effort)),
        arm_effort=tuple(float(v) for v in robot.arm_effort),
    )


def _indexed(r: Range, i: int) -> Range:
    """``r`` with its relative bounds taken at index ``i`` (for a per-joint signal)."""
    lo = (lambda lim, _: r.lo(lim, i)) if callable(r.lo) else r.lo
    hi = (lambda lim, _: r.hi(lim, i)) if callable(r.hi) else r.hi
    return dataclasses.replace(r, lo=lo, hi=hi)


def _signal(path: str, spec, level: Range, lim: Limits) -> Signal:
    """A torque signal (no ``hold``: a torque has no value to keep)."""
    return parse_signal(path, spec, level=level, limits=lim)


def _parse_initial(p: str, init, lim: Limits, robot: Robot) -> dict:
    check_keys(f"{p}.initial", init, _INITIAL)

    def get(key: str) -> float:
        return RANGES[f"initial.{key}"].check(f"{p}.initial.{key}", init.get(key, 0.0), lim)

    path = f"{p}.initial.q_deg"
    if robot.ready is not None:  # the preset's ready posture
        default = [round(math.degrees(v), 6) for v in robot.ready]
    else:  # 0 clipped to the limits as the range check has them
        default = [
            min(max(0.0, lo), hi) for lo, hi in zip(lim.lower_deg, lim.upper_deg, strict=True)
        ]
    q = init.get("q_deg", default)
    if not isinstance(q, list) or len(q) != lim.n_arm:
        raise ScenarioError(
            f"{path}: expected a list of {lim.n_arm} angles in degrees, one per joint of "
            f"{robot.name}'s arm ({', '.join(robot.arm_joint_names)}), got {show(q)}"
        )
    rng = RANGES["initial.q_deg[i]"]
    q_rad = [math.radians(rng.check(f"{path}[{i}]", v, lim, i)) for i, v in enumerate(q)]
    if init.get("q0_deg") == EQUILIBRIUM:
        q0 = robot.static_equilibrium_pitch(q_rad)
        if abs(math.degrees(q0)) >= lim.fall_limit_deg:
            raise ScenarioError(
                f"{p}.initial.q0_deg: the static-equilibrium pitch of this posture, "
                f"{math.degrees(q0):.3g} deg, is beyond the fall limit ({lim.fall_limit_deg:g} deg)"
            )
    elif isinstance(init.get("q0_deg"), str):
        raise ScenarioError(
            f"{p}.initial.q0_deg: expected a number in deg or {EQUILIBRIUM!r}, "
            f"got {show(init['q0_deg'])}"
        )
    else:
        q0 = math.radians(get("q0_deg"))
    return {"x": get("x"), "y": get("y"), "psi": math.radians(get("psi_deg")), "q0": q0,
            "dq0": math.radians(get("dq0_deg")), "v": get("v"),
            "dpsi": math.radians(get("dpsi_deg")), "q": q_rad}  # fmt: skip


def _parse_commands(p: str, cmds, lim: Limits) -> dict:
    check_keys(f"{p}.commands", cmds, _COMMANDS)
    level = RANGES["commands.tau_r/tau_l"]
    out: dict = {k: _signal(f"{p}.commands.{k}", cmds.get(k, 0.0), level, lim)
                 for k in ("tau_r", "tau_l")}  # fmt: skip
    arm = cmds.get("arm", ARM_GRAVITY_HOLD)
    path = f"{p}.commands.arm"
    if isinstance(arm, str):
        if arm != ARM_GRAVITY_HOLD:
            raise ScenarioError(
                f"{path}: {show(arm)} is not {ARM_GRAVITY_HOLD!r} or a list of {lim.n_arm} "
                "torque signals [N m], one per arm joint"
            )
        out["arm"] = ARM_GRAVITY_HOLD
    elif isinstance(arm, list) and len(arm) == lim.n_arm:
        rng = RANGES["commands.arm[i]"]
        out["arm"] = tuple(_signal(f"{path}[{i}]", s, _indexed(rng, i), lim)
                           for i, s in enumerate(arm))  # fmt: skip
    else:
        raise ScenarioError(
            f"{path}: expected {ARM_GRAVITY_HOLD!r} or a list of {lim.n_arm} torque signals "
            f"[N m], one per arm joint, got {show(arm)}"
        )
    return out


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


def _parse_plant(p: str, table, lim: Limits) -> tuple[dict, tuple[PayloadSpec, ...]]:
    """[plant] (:data:`PLANT_KEYS`): the settings with their defaults, the robot's masses as
    built (only those given) and the [[plant.payloads]]."""
    check_keys(f"{p}.plant", table, PLANT_KEYS)
    plant = {"mu": None, "payload": 0.0, "arm_damping": 0.0, "wheel_damping": 0.0,
             "engine": EXACT, "slope_deg": 0.0, "slope_x": FLAT.slope_x,
             "bumps": ()}  # fmt: skip
    masses = {k: v for k, v in table.items() if k in MODEL_ERROR_KEYS}
    plant.update(parse_model_errors(p, masses, lim, "plant"))
    for key, value in table.items():
        if key in MODEL_ERROR_KEYS or key == "payloads":
            continue
        if key == "engine":
            try:
                plant[key] = check_engine(value, f"{p}.plant.engine")
            except TwmmInputError as exc:
                raise ScenarioError(str(exc)) from None
        elif key == "bumps":
            plant[key] = _parse_bumps(f"{p}.plant.bumps", value)
        else:
            plant[key] = RANGES[f"plant.{key}"].check(f"{p}.plant.{key}", value, lim)
    try:
        terrain = Terrain(plant["slope_deg"], plant["slope_x"], plant["bumps"])
        terrain.check(f"{p}.plant")
        if plant["engine"] == EXACT:
            refuse_on_exact(terrain, f"{p}.plant")
    except TwmmInputError as exc:
        raise ScenarioError(str(exc)) from None
    payloads = parse_payloads(f"{p}.plant", table.get("payloads", []), lim)
    if payloads and plant["engine"] != EXACT:
        raise ScenarioError(
            f"{p}.plant.payloads: the {plant['engine']!r} engine carries no payload events; "
            f'use engine = "{EXACT}" or drop [[plant.payloads]]'
        )
    return plant, payloads


def _check_links(p: str, robot: Robot, disturbances: tuple) -> None:
    """Refuse a disturbance on a link the robot does not have, listing its links."""
    import pinocchio as pin

    links = [f.name for f in robot.model.frames if f.type == pin.FrameType.BODY]
    for i, d in enumerate(disturbances):
        if d.link not in links:
            raise ScenarioError(
                f"{p}.disturbances[{i}].link: {d.link!r} is not a link of {robot.name}; "
                f"links: {', '.join(links)}"
            )


def parse_3d(data: dict, name: str = "scenario", base: Path | None = None) -> Scenario:
    """Validate a scenario on a 3D plant (:func:`~.scenario.is_3d`) given as a (TOML-decoded)
    dict (:func:`~.scenario.parse_scenario` calls it).

    Args:
        data: the decoded TOML; name: the name when ``data`` has none; base: the folder a
            relative preset file (``robot = "my_robot.toml"``) starts from (None: the working
            directory).

    Raises:
        ScenarioError: the first problem found, naming its key path (an unknown robot lists
            the allowed names; a preset file's error names its key).
    """
    p = "scenario"
    check_keys(p, data, _TOP)
    try:
        robot_name = check_robot_name(data.get("robot", "paper"), f"{p}.robot", base)
        robot = load_robot3d(robot_name)
    except TwmmInputError as exc:  # a preset file's own errors name the file and its key
        message = str(exc)
        raise ScenarioError(message if message.startswith(p) else f"{p}.robot: {message}") from None
    duration, dt = check_timing(p, data)
    ctrl = data.get("controller", {})
    check_keys(f"{p}.controller", ctrl, _CONTROLLER | CONTROLLER_KEYS)
    cmds = data.get("commands", {})
    check_keys(f"{p}.commands", cmds, _COMMANDS | _CONTROLLED_COMMANDS)
    controlled = _controlled(p, cmds, ctrl)
    fall_deg = RANGES["controller.fall_limit_deg"].check(
        f"{p}.controller.fall_limit_deg", ctrl.get("fall_limit_deg", 30.0)
    )
    lim = spatial_limits(robot, fall_deg)
    initial = _parse_initial(p, data.get("initial", {}), lim, robot)
    control = None
    if controlled:
        control = parse_control(p, cmds, ctrl, lim, robot, duration, robot_name)
        _check_start_posture(p, robot, initial["q"], control)
        commands: dict = {}
    else:
        commands = _parse_commands(p, cmds, lim)
    plant, payloads = _parse_plant(p, data.get("plant", {}), lim)
    for key, given in (("payload", plant["payload"] > 0.0), ("payloads", payloads)):
        if given and robot.ee_frame is None:
            raise ScenarioError(f"{p}.plant.{key}: the robot {robot_name!r} has no end effector")
    if "model_errors" in data and not controlled:
        raise ScenarioError(
            f"{p}.model_errors: an open-loop torque schedule has no controller to be wrong; "
            "give the controller commands (e.g. [commands] v), or set the plant's own masses "
            "in [plant]"
        )
    model_errors = parse_model_errors(p, data.get("model_errors", {}), lim)
    disturbances = parse_disturbances(p, data.get("disturbances", []), axes=3)
    _check_links(p, robot, disturbances)
    sname = check_name(p, data, name)
    sens = data.get("sensors", {})
    if "sensors" in data and not controlled:
        raise ScenarioError(
            f"{p}.sensors: an open-loop torque schedule measures nothing; give the controller "
            "commands (e.g. [commands] v) for a controlled run, or drop [sensors]"
        )
    speed = _parse_speed(f"{p}.sensors.v", sens["v"]) if isinstance(sens, dict) and (
        "v" in sens) else None  # fmt: skip
    pitch = {k: v for k, v in sens.items() if k != "v"} if isinstance(sens, dict) else sens
    sensors, seed = parse_sensors(p, pitch), sensor_seed(p, sens)
    controller = {"fall_limit_deg": fall_deg, **(control.settings if control else {})}
    return Scenario(sname, duration, dt, initial, commands, controller, model_errors, sensors,
                    disturbances, plant["payload"], data, plant, payloads, seed, robot_name,
                    control, speed)  # fmt: skip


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


def _check_start_posture(p: str, robot: Robot, q: list, control: Control3D) -> None:
    """Refuse a start posture at which the controller's CoG task is singular (naming
    ``initial.q_deg``)."""
    task = control.settings["arm_task"]
    if task not in ("cog", "cog-qp"):
        return
    rows = cog_rows(robot, control.settings["cog_rows"])
    try:
        check_posture(robot, q, key=f"{p}.initial.q_deg", rows=rows)
    except TwmmInputError as exc:
        raise ScenarioError(f"{exc} (arm_task {task!r})") from None


def _controlled(p: str, cmds: dict, ctrl: dict) -> bool:
    """Whether the scenario is a controlled one (the 3D controller's commands or settings);
    refuse a mix with the open-loop torque schedule, naming the keys of both."""
    torque = sorted(k for k in cmds if k in _COMMANDS)
    control = sorted(k for k in cmds if k in _CONTROLLED_COMMANDS)
    settings = sorted(k for k in ctrl if k in CONTROLLER_KEYS)
    if torque and (control or settings):
        other = f"{p}.commands.{control[0]}" if control else f"{p}.controller.{settings[0]}"
        raise ScenarioError(
            f"{p}.commands.{torque[0]}: an open-loop torque ({', '.join(torque)}) and the 3D "
            f"controller ({other}) cannot be mixed: a 3D scenario is either torque-scheduled "
            "([commands] tau_r, tau_l, arm) or controlled ([commands] v, w, q0, x_cog, y_cog, "
            "z_cog, ee, waypoints and the [controller] table)"
        )
    return bool(control or settings)
