# Long file: one parser per table of the controlled 3D schema, each key checked.
"""The controlled form of a 3D scenario: the 3D whole-body controller's settings and commands.

A 3D scenario (``robot = NAME``) is controlled when its ``[commands]`` has any of ``v``, ``w``,
``q0``, ``x_cog``, ``y_cog``, ``z_cog``, ``ee`` or its ``[controller]`` any key but
``fall_limit_deg``; it is then run by :class:`~twmm_wbc.Controller`
(:mod:`twmm_wbc.sim.run.control_policy`). Schema (README.md, "3D scenarios")::

    [controller]
    balancer = "backstepping" # "backstepping" (the paper's) | "pd" | "lqr" | a plugin's
    arm_task = "cog"          # "cog" (the 3D CoG task) | "cog-qp" (the same as a QP with the
                              # joint limits) | "hold" (the joint posture)
    qp_backend = "daqp"       # "cog-qp"'s solver: "daqp" | "osqp" | "proxqp" (installed ones)
    coupling = "vdip"         # "vdip" | "model": the pitch model's source
    arm_torque = "id"         # "id" (inverse dynamics + joint DOB) | "dob" (the paper's)
    estimator = "auto"        # "auto" (the payload estimator on a robot with an ee frame) |
                              # "none" | a registered estimator ("payload-rls", "inertial-rls")
    cog_rows = "auto"         # "auto" | "xz" | "xyz" | "xy": the CoG task's rows
    cog_targets = "hold"      # "hold": the [commands] x_cog, y_cog, z_cog | "plan": planned
                              # from the end-effector windows (twmm_wbc.planning.reach_plan)
    fall_limit_deg = 30.0
    [commands]
    v = 0.5                   # [m/s] signal: velocity mode (the default, v = 0: keep station)
    q0 = { kind = "sine", amplitude = 6.0, frequency = 0.1, unit = "deg", about = "equilibrium" }
                              # or pitch mode: the pitch (never with v), about the static
                              # equilibrium of the initial posture; "equilibrium": that pitch
    w = 0.0                   # [rad/s] signal: the yaw rate (> 0 turns left; 0 holds heading)
    waypoints = { points = [[1.0, 0.0], [1.6, 0.6]], speed = 0.3 }
                              # or a path for the base instead of v and w: world frame [m],
                              # cruise speed [m/s]; optional accel (0.15), decel
                              # (accel / 2) [m/s^2], jerk (0.2) [m/s^3], max_yaw_rate
                              # (0.8) [rad/s], pass_radius (0.05), stop_radius (0.01) [m]
                              # (twmm_wbc.planning.waypoints.WaypointFollower turns it into v, w)
    x_cog = "hold"            # [m] signals: the arm CoG in the vehicle frame, about = "start"
    y_cog = "hold"            # (from where it is at t = 0) or "origin" (absolute; about is
    z_cog = "hold"            # required in 3D files this release); "hold" (the default): the
                              # controller's own (the CoG at t = 0; for y the lateral-margin
                              # lean into a turn)
    [[commands.ee]]           # end-effector windows, in time order, not overlapping
    start = 0.0               # [s]
    stop = 6.0                # [s] (default: the run's end)
    frame = "vehicle"         # "vehicle" | "world" (x, y on the ground, z up from it)
    ramp = 0.5                # [s]: blend from where the end effector is at start
    circle = { center = "start", radius = 0.1, frequency = 0.5, plane = "yz" }
    # or: point = [2.35, 0.0, 0.5]   (or "start": hold where it is at start)
    rpy_deg = [0.0, 90.0, 45.0]  # optional: the end effector's orientation in the window's
                              # frame, R = Rz(yaw) Ry(pitch) Rx(roll) [deg]; or quat = [w, x,
                              # y, z]; turned to from the start's by slerp over the ramp

The signals are those of :mod:`.signals` (constant, step, ramp, sine, table; their rates
and accelerations are the controller's feed-forward). ``center = "start"``: the circle passes
through the end effector's position at the window's start, its centre ``radius`` along minus
the plane's first axis from it (the circle starts there, moving along the second axis). Without
``rpy_deg`` or ``quat`` a window holds the position alone (the end effector's orientation free).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from twmm_wbc.control.cog_task import TASK_ROWS, task_rows
from twmm_wbc.control.config import ARM_TORQUES, ESTIMATOR_AUTO, STATION_KEEPING
from twmm_wbc.control.registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS
from twmm_wbc.control.rotations import quaternion_matrix, rpy_matrix
from twmm_wbc.planning.ee_windows import EEWindow, smoothstep
from twmm_wbc.planning.reach import PLAN_SPAN_MAX
from twmm_wbc.planning.waypoints import MAX_WAYPOINTS, WaypointGains
from twmm_wbc.robot.robot import Robot

from .arm_tasks import reads_cog
from .ranges import RANGES, Limits, ScenarioError, check_keys, show
from .signals import (
    ABOUT_EQUILIBRIUM,
    ABOUT_ORIGIN,
    ABOUT_START,
    TARGET_REFERENCES,
    Signal,
    parse_signal,
)
from .tables import ESTIMATOR_OFF

__all__ = [
    "CONTROLLER_KEYS",
    "Control3D",
    "EEWindow",
    "choices3d",
    "cog_rows",
    "parse_control",
    "reads_cog",
    "refuse_old_form",
    "smoothstep",
]

#: the ``[controller]`` keys that make a 3D scenario a controlled one (beside
#: ``fall_limit_deg``, which a torque schedule has too); the table is read by
#: :func:`~.tables.parse_controller`
CONTROLLER_KEYS = {"balancer", "arm_task", "coupling", "arm_torque", "cog_rows", "cog_targets",
                   "qp_backend", "estimator", "traction_mu", "ee_kp", "ee_kv",
                   "k_lean"}  # fmt: skip
#: the parts' registries, whose names for a 3D robot are the keys' values
_REGISTRIES = {"balancer": BALANCERS, "arm_task": ARM_TASKS, "coupling": PITCH_MODELS}
#: the planes a circle may lie in, as the (first, second) axes of the frame
PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2), "yx": (1, 0), "zx": (2, 0), "zy": (2, 1)}
FRAMES = ("vehicle", "world")
START = "start"
HOLD = "hold"
_EE_KEYS = {"start", "stop", "frame", "ramp", "circle", "point", "rpy_deg", "quat"}
_CIRCLE_KEYS = {"center", "radius", "frequency", "plane"}
#: ``[commands] waypoints``' keys: the required ones, then the optional gains
_WAYPOINT_KEYS = {"points", "speed", "accel", "decel", "jerk", "max_yaw_rate", "pass_radius",
                  "stop_radius"}  # fmt: skip


@dataclass(frozen=True)
class Control3D:
    """The controlled form of a 3D scenario (SI, angles in rad).

    Attributes:
        settings: the ``[controller]`` choices (balancer, arm_task, coupling, arm_torque,
            cog_rows, cog_targets, qp_backend, estimator), traction_mu (None: no cap),
            ee_kp [1/s^2], ee_kv [1/s] (the end-effector task's PD; None: its default) and
            k_lean [1/s] (the velocity loop's learnt equilibrium lean; None: the 3D loop's
            default, none).
        v: the speed command (velocity mode) or None (pitch mode). q0: the pitch (pitch
            mode; its ``about`` says from what) or None. w: the yaw rate.
        cog: ``x``, ``y``, ``z`` -> the CoG target [m] (its ``about`` says from what), or
            None (held).
        ee: the end-effector windows, in time order.
        waypoints: the base's path [[x, y], ...] in the world frame [m] (empty: none; then
            v and w come from :class:`~twmm_wbc.planning.waypoints.WaypointFollower`).
        waypoint_gains: the follower's parameters (None without waypoints).
    """

    settings: dict
    v: Signal | None
    q0: Signal | None
    w: Signal
    cog: dict
    ee: tuple[EEWindow, ...]
    waypoints: tuple[tuple[float, float], ...] = ()
    waypoint_gains: WaypointGains | None = None

    @property
    def mode(self) -> str:
        """``"velocity"`` or ``"pitch"``."""
        return "velocity" if self.v is not None else "pitch"

    def config(self, dt: float, fall_limit: float):
        """The :class:`~twmm_wbc.ControllerConfig` of these settings."""
        from twmm_wbc.control.cog_kernels import CoGGains
        from twmm_wbc.control.config import ControllerConfig
        from twmm_wbc.control.ee_task import EETaskGains

        s = self.settings
        ee = EETaskGains()
        gains = {k: s[f"ee_{k}"] for k in ("kp", "kv") if s.get(f"ee_{k}") is not None}
        k_lean = s.get("k_lean")
        velocity = None if k_lean is None else replace(STATION_KEEPING, k_lean=k_lean)
        return ControllerConfig(balancer=s["balancer"], arm_task=s["arm_task"],
                                       coupling=s["coupling"], ee=replace(ee, **gains),
                                       velocity=velocity,
                                       arm_torque=s["arm_torque"], dt=dt,
                                       cog=CoGGains(rows=s["cog_rows"]),
                                       fall_limit=fall_limit,
                                       traction_mu=s.get("traction_mu"),
                                       estimator=(None if s["estimator"] == ESTIMATOR_OFF
                                                  else s["estimator"]),
                                       **({"qp_backend": s["qp_backend"]} if "qp_backend" in s
                                          else {}))  # fmt: skip


def choices3d(key: str) -> tuple[str, ...]:
    """The values ``[controller] key`` of a controlled 3D scenario may take: the names the
    registries have for a 3D robot (balancer, arm_task, coupling), the installed fast QP
    backends (qp_backend), or the settings' own (arm_torque, cog_rows, cog_targets; "auto",
    "none" and the 3D robot's registered estimators for estimator)."""
    if key in _REGISTRIES:
        return _REGISTRIES[key].names("spatial")
    if key == "estimator":
        return (ESTIMATOR_AUTO, ESTIMATOR_OFF, *ESTIMATORS.names("spatial"))
    if key == "qp_backend":  # the installed fast-path solvers (qpsolvers imported here)
        from twmm_wbc.control.cog_qp import SpatialQPCoGTask

        return tuple(SpatialQPCoGTask.backends(True))
    if key == "arm_torque":
        return ARM_TORQUES
    if key == "cog_rows":
        return ("auto", *TASK_ROWS)
    return (HOLD, "plan")  # cog_targets


def _choice(path: str, value, allowed: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise ScenarioError(f"{path}: {show(value)} is not one of {', '.join(allowed)}")
    return value


def cog_rows(robot: Robot, choice: str) -> tuple[int, ...]:
    """The rows the controller's CoG task will have on ``robot`` for ``cog_rows``."""
    return task_rows(robot, choice)


def _vector(path: str, value, rng_key: str, axes: str = "xyz") -> tuple[float, ...]:
    """A point [m] with one number per letter of ``axes``, each in ``RANGES[rng_key]``."""
    if not isinstance(value, list) or len(value) != len(axes):
        raise ScenarioError(f"{path}: expected [{', '.join(axes)}] in metres, got {show(value)}")
    r = RANGES[rng_key]
    return tuple(r.check(f"{path}[{k}]", v) for k, v in enumerate(value))


def _orientation(path: str, spec: dict) -> tuple[float, ...] | None:
    """A window's ``rpy_deg = [roll, pitch, yaw]`` [deg] or ``quat = [w, x, y, z]`` as the
    rotation matrix's entries row by row (None without either)."""
    has = [k for k in ("rpy_deg", "quat") if k in spec]
    if not has:
        return None
    if len(has) > 1:
        raise ScenarioError(f"{path}: give one of rpy_deg = [roll, pitch, yaw] and quat = "
                            "[w, x, y, z], not both")  # fmt: skip
    key = has[0]
    value, n = spec[key], 3 if key == "rpy_deg" else 4
    shape = "[roll, pitch, yaw] in degrees" if n == 3 else "[w, x, y, z]"
    if (not isinstance(value, list) or len(value) != n
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       and math.isfinite(v) for v in value)):  # fmt: skip
        raise ScenarioError(f"{path}.{key}: expected {shape} (finite numbers), got {show(value)}")
    if n == 3:
        if max(abs(v) for v in value) > 360.0:
            raise ScenarioError(f"{path}.rpy_deg: angles within [-360, 360] deg, got {show(value)}")
        rot = rpy_matrix(*np.radians(value))
    else:
        if not math.hypot(*value) > 1e-6:
            raise ScenarioError(f"{path}.quat: a quaternion [w, x, y, z] must not be zero")
        rot = quaternion_matrix(value)
    return tuple(float(x) for x in rot.ravel())


def _parse_window(path: str, spec, duration: float) -> EEWindow:
    check_keys(path, spec, _EE_KEYS)
    times = RANGES["commands.*.time/start/stop"]
    start = times.check(f"{path}.start", spec.get("start", 0.0))
    stop = times.check(f"{path}.stop", spec.get("stop", duration))
    if stop <= start:
        raise ScenarioError(f"{path}.stop: must be > start ({start:g} s), got {stop:g}")
    frame = _choice(f"{path}.frame", spec.get("frame", "vehicle"), FRAMES)
    ramp = RANGES["commands.ee[i].ramp"].check(f"{path}.ramp", spec.get("ramp", 0.0))
    if ramp > stop - start:
        raise ScenarioError(
            f"{path}.ramp: must be at most the window's length ({stop - start:g} s), got {ramp:g}"
        )
    key = f"commands.ee[i].point/center[k] ({frame})"
    has = [k for k in ("point", "circle") if k in spec]
    if len(has) != 1:
        raise ScenarioError(
            f'{path}: give exactly one of point = [x, y, z] (or "start") and circle = '
            f"{{ center, radius, frequency, plane }}, got {', '.join(has) or 'neither'}"
        )
    common = dict(start=start, stop=stop, frame=frame, ramp=ramp,
                  orientation=_orientation(path, spec))  # fmt: skip
    if "point" in spec:
        if spec["point"] == START:
            return EEWindow(**common, hold_start=True)
        return EEWindow(**common, point=_vector(f"{path}.point", spec["point"], key))
    cp = f"{path}.circle"
    circle = spec["circle"]
    check_keys(cp, circle, _CIRCLE_KEYS)
    for k in ("radius", "frequency", "plane"):
        if k not in circle:
            raise ScenarioError(f"{cp}.{k}: required for a circle")
    center = circle.get("center", START)
    c = None if center == START else _vector(f"{cp}.center", center, key)
    radius = RANGES["commands.ee[i].radius"].check(f"{cp}.radius", circle["radius"])
    freq = RANGES["commands.*.frequency"].check(f"{cp}.frequency", circle["frequency"])
    plane = _choice(f"{cp}.plane", circle["plane"], tuple(PLANES))
    return EEWindow(**common, center=c, radius=radius, frequency=freq, axes=PLANES[plane])


def _parse_waypoints(path: str, spec) -> tuple[tuple[tuple[float, float], ...], WaypointGains]:
    """``[commands] waypoints``: the points [m] and the follower's gains."""
    check_keys(path, spec, _WAYPOINT_KEYS)
    for key in ("points", "speed"):
        if key not in spec:
            raise ScenarioError(f"{path}.{key}: required for waypoints")
    pts = spec["points"]
    if not isinstance(pts, list) or not 1 <= len(pts) <= MAX_WAYPOINTS:
        raise ScenarioError(f"{path}.points: expected 1 to {MAX_WAYPOINTS} points "
                            f"[[x, y], ...] in metres, got {show(pts)}")  # fmt: skip
    key = "commands.waypoints.points[i][k]"
    points = [_vector(f"{path}.points[{i}]", pt, key, "xy") for i, pt in enumerate(pts)]
    gains = {"speed": RANGES["commands.waypoints.speed"].check(f"{path}.speed", spec["speed"])}
    for key in ("accel", "decel", "jerk", "max_yaw_rate", "pass_radius", "stop_radius"):
        if key in spec:
            rk = {"accel": "accel/decel", "decel": "accel/decel",
                  "pass_radius": "pass_radius/stop_radius",
                  "stop_radius": "pass_radius/stop_radius"}.get(key, key)  # fmt: skip
            gains[key] = RANGES[f"commands.waypoints.{rk}"].check(f"{path}.{key}", spec[key])
    if "accel" in gains and "decel" not in gains:
        gains["decel"] = 0.5 * gains["accel"]  # the default's margin for the base's lag
    g = WaypointGains(**gains)
    if g.decel > g.accel:
        raise ScenarioError(f"{path}.decel: must be at most accel ({g.accel:g} m/s^2: the "
                            f"speed command's rate limit), got {g.decel:g}")  # fmt: skip
    return tuple(points), g  # type: ignore[return-value]


def _cog_signal(path: str, spec, axis: str) -> Signal | None:
    if spec == HOLD or (isinstance(spec, dict) and spec.get("kind") == HOLD):
        if isinstance(spec, dict):
            check_keys(path, spec, {"kind"})
        return None
    if isinstance(spec, str):
        raise ScenarioError(f"{path}: expected a signal [m] or {HOLD!r}, got {show(spec)}")
    absolute = isinstance(spec, dict) and spec.get("about") == ABOUT_ORIGIN
    key = "commands.x_cog/y_cog/z_cog" + (" (origin)" if absolute else "")
    return parse_signal(path, spec, level=RANGES[key], about=TARGET_REFERENCES[f"{axis}_cog"])


#: what a target without ``about`` meant in a 3D file before 0.3 (:func:`refuse_old_form`)
_OLD_MEANING = {"q0": ("the pitch about the static equilibrium of the initial arm posture",
                       ABOUT_EQUILIBRIUM, '{ kind = "constant", value = 2.0, unit = "deg", '
                       'about = "equilibrium" }'),
                "cog": ("an offset from where the arm CoG is at t = 0 (vehicle frame)",
                        ABOUT_START,
                        '{ kind = "constant", value = 0.01, about = "start" }')}  # fmt: skip


def refuse_old_form(path: str, key: str, sig: Signal | None) -> None:
    """Refuse a 3D target that does not say ``about``: before 0.3 such a value was an offset
    in a 3D file and absolute in a planar one; a value is now absolute everywhere, and for
    this release a 3D file writes ``about`` on every such target so that an old file is
    not silently read with the new meaning.

    Args:
        path: the key path; key: ``"q0"`` or ``"x_cog"`` / ``"y_cog"`` / ``"z_cog"``;
            sig: the parsed target (None: held, nothing to check).

    Raises:
        ScenarioError: ``sig`` has no ``about``; the message says how to write the old
            meaning and the absolute one.
    """
    if sig is None or sig.about is not None:
        return
    meaning, ref, example = _OLD_MEANING["q0" if key == "q0" else "cog"]
    raise ScenarioError(
        f"{path}: in a 3D scenario this used to be {meaning}; a target is now absolute unless "
        f"it says what it is measured from: write about = {ref!r} in its table for that "
        f'meaning (e.g. {key} = {example}), or about = "origin" for an absolute target'
    )


def parse_control(p: str, cmds: dict, settings: dict, lim: Limits, robot: Robot,
                  duration: float, robot_name: str = "") -> Control3D:  # fmt: skip
    """Validate the controlled form's ``[commands]`` (key paths below ``p``) for the
    ``[controller]`` settings (:func:`~.tables.parse_controller`'s, without
    ``fall_limit_deg``); ``lim``: the robot's limits, ``duration``: the run's [s] (the
    windows' default stop), ``robot_name``: the scenario's name of the robot (for errors).

    Raises:
        ScenarioError: the first problem, naming its key path and what is allowed.
    """
    shown = robot_name or robot.name
    c = f"{p}.commands"
    if "v" in cmds and "q0" in cmds:
        raise ScenarioError(
            f"{c}.q0: pitch mode (q0) and velocity mode (v) cannot be mixed: give one of them"
        )
    waypoints, wp_gains = (), None
    if "waypoints" in cmds:
        given_motion = [k for k in ("v", "w", "q0") if k in cmds]
        if given_motion:
            raise ScenarioError(
                f"{c}.waypoints: the waypoint follower sets the speed and the yaw rate; "
                f"{c}.waypoints and {c}.{given_motion[0]} cannot be given together: drop one"
            )
        waypoints, wp_gains = _parse_waypoints(f"{c}.waypoints", cmds["waypoints"])
    q0 = None
    if "q0" in cmds:
        spec = cmds["q0"]
        if spec == ABOUT_EQUILIBRIUM:  # the static-equilibrium pitch itself
            spec = {"kind": "constant", "value": 0.0, "unit": "rad", "about": ABOUT_EQUILIBRIUM}
        q0 = parse_signal(f"{c}.q0", spec, angle=True, level=RANGES["commands.q0"], limits=lim,
                          about=TARGET_REFERENCES["q0"])  # fmt: skip
    v = None
    if q0 is None:
        v = parse_signal(f"{c}.v", cmds.get("v", 0.0), level=RANGES["commands.v"])
    w = parse_signal(f"{c}.w", cmds.get("w", 0.0), level=RANGES["commands.w"])
    cog: dict = {a: _cog_signal(f"{c}.{a}_cog", cmds.get(f"{a}_cog", HOLD), a) for a in "xyz"}
    given = [a for a in "xyz" if cog[a] is not None]
    if given and not reads_cog(settings["arm_task"]):
        raise ScenarioError(
            f"{c}.{given[0]}_cog: the arm task {settings['arm_task']!r} holds the joint posture "
            'and reads no CoG command; set [controller] arm_task = "cog" or drop it'
        )
    if cog["y"] is not None and 1 not in cog_rows(robot, settings["cog_rows"]):
        raise ScenarioError(
            f"{c}.y_cog: the CoG task of {shown!r} has the rows x, z only (its arm cannot "
            'move its CoG sideways, or cog_rows = "xz"); drop y_cog'
        )
    ee_spec = cmds.get("ee", [])
    if isinstance(ee_spec, dict):
        ee_spec = [ee_spec]
    if not isinstance(ee_spec, list):
        raise ScenarioError(f"{c}.ee: expected [[commands.ee]] tables, got {show(ee_spec)}")
    if len(ee_spec) > 100:
        raise ScenarioError(f"{c}.ee: at most 100 windows, got {len(ee_spec)}")
    windows = tuple(_parse_window(f"{c}.ee[{i}]", s, duration) for i, s in enumerate(ee_spec))
    if windows and robot.ee_frame is None:
        raise ScenarioError(f"{c}.ee: the robot {shown!r} has no end-effector frame")
    if windows and not reads_cog(settings["arm_task"]):
        raise ScenarioError(
            f"{c}.ee: the end-effector task lies in the CoG task's null space; it needs "
            '[controller] arm_task = "cog"'
        )
    if settings["cog_targets"] == "plan":
        where = f"{p}.controller.cog_targets"
        if not windows:
            raise ScenarioError(f'{where}: "plan" plans the CoG along [[commands.ee]] windows; '
                                "the scenario has none")  # fmt: skip
        if given:
            raise ScenarioError(f'{c}.{given[0]}_cog: with cog_targets = "plan" the CoG targets '
                                "come from the plan; drop it")  # fmt: skip
        last = len(windows) - 1
        if windows[last].stop > PLAN_SPAN_MAX:
            raise ScenarioError(
                f'{c}.ee[{last}].stop: with cog_targets = "plan" the CoG is planned over the '
                f"windows before the run, at most {PLAN_SPAN_MAX:g} s; the last window ends at "
                f"{windows[last].stop:g} s (a window without a stop ends with the run)"
            )
    for i in range(1, len(windows)):
        if windows[i].start < windows[i - 1].stop:
            raise ScenarioError(
                f"{c}.ee[{i}].start: the windows must be in time order and not overlap: "
                f"{windows[i].start:g} s is before the previous window's stop "
                f"({windows[i - 1].stop:g} s)"
            )
    refuse_old_form(f"{c}.q0", "q0", q0)
    for a in "xyz":
        refuse_old_form(f"{c}.{a}_cog", f"{a}_cog", cog[a])
    return Control3D(settings, v, q0, w, cog, windows, waypoints, wp_gains)
