# Long file: one table, RANGES, of every number a scenario holds, and its checks.
"""The physical range of every number in a scenario file, checked when it is loaded.

One table, :data:`RANGES`: for each key (its path below ``scenario.``; ``*`` stands for any
command or sensor, ``[i]`` for an index) the interval it must lie in, its unit and why. A bound
that depends on the robot or on another key is a function of :class:`Limits` (the facts of the
plant's robot and the scenario's fall limit) and of the index. A scenario that loads is then
one the simulation can run: every number finite, the run bounded in time and memory, and the
robot asked to be and do only what it physically can.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import reprlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from twmm_wbc.errors import TwmmInputError


class ScenarioError(TwmmInputError):
    """A scenario file is malformed; the message starts with the key path."""


#: the longest run [s]: the paper's runs are 12-25 s; the log streams to disk at ~0.4 kB per
#: tick with memory flat, and a tick costs ~0.05 ms of wall time, so 4 h at 1 ms is ~6 GB of
#: trajectory.csv and roughly 15 min to 1 h of wall time
MAX_DURATION = 4 * 3600.0
#: the most ticks of one run (duration / dt): 4 h at 1 ms; it bounds the output's size
MAX_TICKS = 14_400_000
#: the largest scenario file [bytes]; the built-ins are ~0.6 kB
MAX_FILE_BYTES = 1 << 20
#: the most dropout windows per sensor, and the most disturbances (each is checked every tick)
MAX_WINDOWS = 100
#: how deep and how large a free-form table (``description``) may be: run.json copies it
MAX_FREE_DEPTH = 8
MAX_FREE_ITEMS = 1000
MAX_FREE_CHARS = 100_000
#: a model error's value is within these factors of the plant's value
MODEL_FACTOR = (0.1, 10.0)


@dataclass(frozen=True)
class Limits:
    """What the relative bounds depend on.

    Attributes:
        n_arm: arm joints of the plant's robot.
        lower_deg, upper_deg: its joint limits [deg].
        reach: arm length from joint 1 to the end effector, stretched [m].
        cog_reach: the farthest the arm CoG gets from joint 1 (arm stretched) [m].
        l0: height of arm joint 1 above the axle [m].
        arm_mass: mass of the arm links [kg].
        nominal: the plant's value of every ``[model_errors]`` key (SI; tuples per link).
        fall_limit_deg: the scenario's fall limit [deg].
        wheel_effort: each wheel motor's torque limit [N m].
        arm_effort: each arm joint's torque limit [N m].
    """

    n_arm: int
    lower_deg: tuple[float, ...]
    upper_deg: tuple[float, ...]
    reach: float
    cog_reach: float
    l0: float
    arm_mass: float
    nominal: dict
    fall_limit_deg: float = 30.0
    wheel_effort: float = math.inf
    arm_effort: tuple[float, ...] = ()


@functools.lru_cache(maxsize=1)
def plant_limits() -> Limits:
    """The :class:`Limits` of the shipped robot, the plant of every scenario run."""
    import numpy as np

    from twmm_wbc.robot.loading import load_robot

    from ..plant.sagittal_model import sagittal_model

    r = sagittal_model(load_robot())
    m = r.model
    masses = tuple(float(m.inertias[j].mass) for j in r.arm_ids)
    lengths = [float(np.linalg.norm(m.jointPlacements[j].translation)) for j in r.arm_ids[1:]]
    if r.ee_frame is not None:
        lengths.append(float(np.linalg.norm(m.frames[r.ee_frame].placement.translation)))
    # the arm stretched out: link i's CoM lies the links before it plus its own lever away
    starts = np.concatenate(([0.0], np.cumsum(lengths)[:-1]))
    levers = [float(np.linalg.norm(m.inertias[j].lever)) for j in r.arm_ids]
    cog_reach = float(np.dot(masses, starts + levers) / sum(masses))
    nominal = {"l0": r.l0, "body_mass": r.body_mass, "wheel_mass": r.wheel_mass,
               "wheel_radius": r.R, "link_masses": masses,
               "link_lengths": tuple(lengths)}  # fmt: skip
    return Limits(
        n_arm=r.n_arm,
        # to a millionth of a degree: the URDF writes the limits with 10 digits in rad
        lower_deg=tuple(round(math.degrees(v), 6) for v in r.lower),
        upper_deg=tuple(round(math.degrees(v), 6) for v in r.upper),
        reach=sum(lengths),
        cog_reach=cog_reach,
        l0=r.l0,
        arm_mass=r.arm_mass,
        nominal=nominal,
        wheel_effort=r.wheel_effort / 2.0,  # both wheels together in the planar model
        arm_effort=tuple(float(v) for v in r.arm_effort),
    )


Bound = float | Callable[[Limits, int], float]


@dataclass(frozen=True)
class Range:
    """An interval ``[lo, hi]`` (``open_lo`` / ``open_hi``: the bound itself excluded).

    Attributes:
        lo, hi: the bounds, numbers or functions ``(limits, index) -> number``.
        unit: the unit of the values and bounds.
        why: the reason for the range, in one line.
    """

    lo: Bound
    hi: Bound
    unit: str
    why: str
    open_lo: bool = False
    open_hi: bool = False

    def bounds(self, lim: Limits | None = None, i: int = 0) -> tuple[float, float]:
        """(lo, hi) for the given limits and index."""
        lo = self.lo(lim, i) if callable(self.lo) else self.lo
        hi = self.hi(lim, i) if callable(self.hi) else self.hi
        return lo, hi

    def contains(self, value: float, lim: Limits | None = None, i: int = 0) -> bool:
        """Whether ``value`` lies in the range."""
        lo, hi = self.bounds(lim, i)
        above = value > lo if self.open_lo else value >= lo
        below = value < hi if self.open_hi else value <= hi
        return above and below

    def text(self, lim: Limits | None = None, i: int = 0) -> str:
        """The range as text, e.g. ``(0, 600] s``."""
        lo, hi = self.bounds(lim, i)
        return (f"{'(' if self.open_lo else '['}{lo:.4g}, {hi:.4g}{')' if self.open_hi else ']'}"
                f" {self.unit}")  # fmt: skip

    def check(self, path: str, value, lim: Limits | None = None, i: int = 0,
              shown: str | None = None) -> float:  # fmt: skip
        """``value`` as a float, or a :class:`ScenarioError` naming ``path``, the value and
        the range.

        Args:
            path: the key path; value: the number (in :attr:`unit`); lim, i: what relative
            bounds depend on; shown: the value as the file gave it (default: ``value``).
        """
        v = number(path, value)
        if not self.contains(v, lim, i):
            raise ScenarioError(
                f"{path}: must be in {self.text(lim, i)} ({self.why}), got {shown or show(value)}"
            )
        return v


def _factor(key: str, unit: str, why: str | None = None) -> Range:
    lo, hi = MODEL_FACTOR

    def nominal(lim: Limits, i: int) -> float:
        value = lim.nominal[key]
        return value[i] if isinstance(value, tuple) else value

    why = why or (f"within {lo:g} to {hi:g} times the plant's value: a model error, not "
                  "another robot")  # fmt: skip
    return Range(lambda lim, i: lo * nominal(lim, i), lambda lim, i: hi * nominal(lim, i), unit,
                 why)  # fmt: skip


#: [plant]'s robot parameters: the [model_errors] keys, about the shipped robot's values
_PARAMS = {
    (f"{k}[i]" if k.startswith("link_") else k): _factor(
        k, unit, f"within {MODEL_FACTOR[0]:g} to {MODEL_FACTOR[1]:g} times the shipped robot's "
        "value: the same robot built otherwise, not another robot")
    for k, unit in (("l0", "m"), ("body_mass", "kg"), ("wheel_mass", "kg"),
                    ("wheel_radius", "m"), ("link_masses", "kg"), ("link_lengths", "m"))
}  # fmt: skip
#: a 3D link's CoM scale (``link_com_scales``: 1 as described, on every robot)
_COM_SCALE = Range(
    MODEL_FACTOR[0],
    MODEL_FACTOR[1],
    "-",
    "3D: a factor on the link's CoM "
    "position in its joint frame (1: as described); the same link built otherwise",
)


_FALL = "within the fall limit (controller.fall_limit_deg): beyond it the robot has fallen"
_TIME = "a time within the longest run"
_COG = (
    "the arm CoG is within its reach (arm stretched) of joint 1, and joint 1 within l0 of the axle"
)
#: every number of a scenario: key path below ``scenario.`` -> its range
RANGES: dict[str, Range] = {
    "duration": Range(0.0, MAX_DURATION, "s", "the paper's runs are 12-25 s; hours-long runs "
                      "stream their log to disk (and duration / dt <= 14400000 ticks, ~6 GB of "
                      "trajectory.csv)", open_lo=True),
    "dt": Range(1e-5, 0.01, "s", "100 kHz to 100 Hz: a balance loop slower than 100 Hz "
                "cannot hold the pitch; faster than 100 kHz only costs time"),
    "initial.q0_deg": Range(lambda lim, i: -lim.fall_limit_deg, lambda lim, i: lim.fall_limit_deg,
                            "deg", _FALL, open_lo=True, open_hi=True),
    "initial.dq0_deg": Range(-360.0, 360.0, "deg/s", "one turn a second; a balancing robot's "
                             "pitch rate is tens of deg/s"),
    "initial.x": Range(-1000.0, 1000.0, "m", "a kilometre of track either way"),
    "initial.dx": Range(-5.0, 5.0, "m/s", "18 km/h; the paper's robot drives below 1 m/s"),
    "initial.q_deg[i]": Range(lambda lim, i: lim.lower_deg[i], lambda lim, i: lim.upper_deg[i],
                              "deg", "the plant's joint limits"),
    "commands.q0": Range(lambda lim, i: -lim.fall_limit_deg, lambda lim, i: lim.fall_limit_deg,
                         "deg", _FALL, open_lo=True, open_hi=True),
    "commands.v": Range(-5.0, 5.0, "m/s", "as initial.dx"),
    "commands.x_cog": Range(lambda lim, i: -lim.l0 - lim.cog_reach,
                            lambda lim, i: lim.l0 + lim.cog_reach, "m", _COG),
    "commands.z_cog": Range(lambda lim, i: -lim.cog_reach, lambda lim, i: lim.l0 + lim.cog_reach,
                            "m", _COG),
    "commands.*.time/start/stop": Range(0.0, MAX_DURATION, "s", _TIME),
    "commands.*.frequency": Range(1e-3, 10.0, "Hz", "periods from 1000 s (longer than any "
                                  "run) to 0.1 s (ten times the balance loop's ~1 Hz)"),
    "sensors.*.rate": Range(1.0, 1e5, "Hz", "below 1 Hz a fall (~0.5 s) goes unseen; 100 kHz is "
                            "every tick at the smallest dt"),
    "sensors.q0.noise": Range(0.0, 10.0, "deg", "a third of the default fall limit; noisier "
                              "is no inclinometer"),
    "sensors.dq0.noise": Range(0.0, 100.0, "deg/s", "ten times the angle's bound per second"),
    "sensors.*.delay": Range(0.0, 1.0, "s", "no balance survives a second of delay; the "
                             "delay line keeps delay / dt samples"),
    "sensors.*.dropouts[i][0]": Range(1e-6, MAX_DURATION, "s", "a window's start: after "
                                      "t = 0, as the controller starts from one good sample, "
                                      "and within the longest run"),
    "sensors.*.dropouts[i][1]": Range(0.0, MAX_DURATION, "s", "a window's length: " + _TIME,
                                      open_lo=True),
    "sensors.*.frozen[i][0]": Range(1e-6, MAX_DURATION, "s", "as a dropout's start"),
    "sensors.*.frozen[i][1]": Range(0.0, MAX_DURATION, "s", "as a dropout's length",
                                    open_lo=True),
    "disturbances[i].force[k]": Range(-1000.0, 1000.0, "N", "nine times the robot's weight "
                                      "(11.35 kg): a blow, not a crash"),
    "disturbances[i].start": Range(0.0, MAX_DURATION, "s", _TIME),
    "disturbances[i].duration": Range(0.0, MAX_DURATION, "s", _TIME, open_lo=True),
    "plant.payload": Range(0.0, lambda lim, i: 2.0 * lim.arm_mass, "kg", "twice the arm's own "
                           "mass; its wrist (2 N m) holds ~1.5 kg stretched out"),
    "plant.payloads[i].offset[k]": Range(-1.0, 1.0, "m", "a load held within a metre of the "
                                         "end effector"),
    "plant.payloads[i].start/stop": Range(0.0, MAX_DURATION, "s", _TIME),
    "plant.arm_damping": Range(0.0, 10.0, "N m s/rad", "viscous joint friction; at 10 the "
                               "paper's motors (<= 10 N m) stall at 1 rad/s"),
    "plant.wheel_damping": Range(0.0, 10.0, "N m s/rad", "likewise, on the body-wheel rate"),
    **{f"plant.{k}": v for k, v in _PARAMS.items()},
    "plant.link_com_scales[i]": _COM_SCALE,
    "model_errors.l0": _factor("l0", "m"),
    "model_errors.body_mass": _factor("body_mass", "kg"),
    "model_errors.wheel_mass": _factor("wheel_mass", "kg"),
    "model_errors.wheel_radius": _factor("wheel_radius", "m"),
    "model_errors.link_masses[i]": _factor("link_masses", "kg"),
    "model_errors.link_lengths[i]": _factor("link_lengths", "m"),
    "model_errors.link_com_scales[i]": _COM_SCALE,
    "controller.fall_limit_deg": Range(0.0, 90.0, "deg", "beyond 90 deg the body lies on the "
                                       "ground", open_lo=True, open_hi=True),
    # 3D scenarios (robot = NAME; sim/scenario/deprecated.py): the bounds shown are the paper's
    # robot's
    "initial.y": Range(-1000.0, 1000.0, "m", "3D: as initial.x, along world y"),
    "initial.psi_deg": Range(-360.0, 360.0, "deg", "3D: the heading, a turn either way"),
    "initial.v": Range(-5.0, 5.0, "m/s", "3D: the forward speed, as initial.dx"),
    "initial.dpsi_deg": Range(-360.0, 360.0, "deg/s", "3D: the yaw rate, one turn a second"),
    "commands.tau_r/tau_l": Range(lambda lim, i: -lim.wheel_effort,
                                  lambda lim, i: lim.wheel_effort, "N m", "3D: the robot's wheel "
                                  "torque limit, per wheel (twmm model --robot NAME); beyond it "
                                  "the plant would clip"),
    "commands.arm[i]": Range(lambda lim, i: -lim.arm_effort[i], lambda lim, i: lim.arm_effort[i],
                             "N m", "3D: the arm joint's torque limit; beyond it the plant "
                             "would clip"),
    "plant.mu": Range(0.0, 2.0, "N/N", "3D: the ground's friction coefficient; rubber on dry "
                      "asphalt is ~0.8-1, above 2 no real ground", open_lo=True),
    "sensors.v.blend_s": Range(0.0, 10.0, "s", "3D: how slowly the encoder speed corrects the "
                               "integrated acceleration (twmm_wbc/control/traction.py)",
                               open_lo=True),
    "sensors.v.slip_speed": Range(0.0, 5.0, "m/s", "3D: the encoder-vs-accelerometer "
                                  "disagreement that says a wheel slips", open_lo=True),
    "sensors.v.grip_s": Range(0.0, 1.0, "s", "3D: how long they must agree again"),
    "sensors.v.accel_noise": Range(0.0, 10.0, "m/s^2", "3D: the accelerometer's white noise, "
                                   "one sample a tick (an IMU's is ~0.01-0.1)"),
    "sensors.v.accel_bias": Range(-5.0, 5.0, "m/s^2", "3D: the accelerometer's constant bias "
                                  "(an IMU's is ~0.005-0.05)"),
    "controller.traction_mu": Range(0.0, 2.0, "N/N", "3D: the floor's friction the controller "
                                    "assumes (each wheel's torque <= traction_mu N R), as "
                                    "plant.mu", open_lo=True),
    "controller.ee_kp": Range(0.0, 5000.0, "1/s^2", "3D: the end-effector task's position "
                              "gain (default 400; with ee_kv 40 a 20 rad/s task)", open_lo=True),
    "controller.ee_kv": Range(0.0, 200.0, "1/s", "3D: its rate gain (default 40; 2 sqrt(ee_kp) "
                              "is critically damped)", open_lo=True),
    "controller.k_lean": Range(0.0, 10.0, "1/s", "3D: the rate at which the velocity loop "
                               "learns the lean its flat-floor model lacks (a ramp, a wrong "
                               "payload); default 0, none"),
    "plant.slope_deg": Range(-30.0, 30.0, "deg", "3D, MuJoCo: a ramp about world y (> 0 rises "
                             "along +x); a wheel grips ~40 deg at mu = 0.8"),
    "plant.slope_x": Range(-1000.0, 1000.0, "m", "3D, MuJoCo: where the ramp starts, as "
                           "initial.x"),
    "plant.bumps[i].height": Range(0.0, 0.2, "m", "3D, MuJoCo: a box across the path; above "
                                   "a wheel's radius it is a wall", open_lo=True),
    "plant.bumps[i].x": Range(-1000.0, 1000.0, "m", "3D, MuJoCo: its leading edge, as "
                              "initial.x"),
    "plant.bumps[i].length": Range(0.0, 10.0, "m", "3D, MuJoCo: its extent along x",
                                   open_lo=True),
    # the controlled form of the 3D scenarios (sim/scenario/controlled.py)
    "commands.w": Range(-2.0 * math.pi, 2.0 * math.pi, "rad/s", "3D: the yaw rate, a turn a "
                        "second either way; the lateral margin limits it further at speed"),
    "commands.x_cog/y_cog/z_cog": Range(-0.5, 0.5, "m", "3D, about = \"start\": the arm CoG's "
                                        "offset from where it is at t = 0, vehicle frame; the "
                                        "arms' CoG lies within 0.5 m of their mount"),
    "commands.x_cog/y_cog/z_cog (origin)": Range(-2.0, 2.0, "m", "3D, about = \"origin\": the "
                                                 "arm CoG in the vehicle frame, from the axle; "
                                                 "as the end-effector points"),
    "commands.ee[i].ramp": Range(0.0, 60.0, "s", "3D: the blend into an end-effector target; "
                                 "a minute is slower than any reach"),
    "commands.ee[i].radius": Range(0.0, 0.5, "m", "3D: an end-effector circle within the arm's "
                                   "reach (the arms reach 0.5-0.9 m)", open_lo=True),
    "commands.ee[i].point/center[k] (vehicle)": Range(-2.0, 2.0, "m", "3D: a point in the "
                                                      "vehicle frame (origin at the axle): "
                                                      "the arms reach less than 1 m from it"),
    "commands.ee[i].point/center[k] (world)": Range(-1000.0, 1000.0, "m", "3D: a point in the "
                                                    "world frame: the track of initial.x"),
    "commands.waypoints.points[i][k]": Range(-1000.0, 1000.0, "m", "3D: a waypoint in the "
                                             "world frame: the track of initial.x"),
    "commands.waypoints.speed": Range(0.0, 2.0, "m/s", "3D: the cruise speed along the "
                                      "waypoints; the balancing bases drive below 1 m/s",
                                      open_lo=True),
    "commands.waypoints.accel/decel": Range(0.0, 2.0, "m/s^2", "3D: the speed command's largest "
                                            "acceleration and the braking planned with: the "
                                            "pitch leans about atan(a / g), 11 deg at 2 m/s^2",
                                            open_lo=True),
    "commands.waypoints.jerk": Range(0.0, 10.0, "m/s^3", "3D: how fast the speed command's "
                                     "acceleration may change (the lean's rate)", open_lo=True),
    "commands.waypoints.max_yaw_rate": Range(0.0, 2.0 * math.pi, "rad/s", "3D: as commands.w",
                                             open_lo=True),
    "commands.waypoints.pass_radius/stop_radius": Range(0.0, 10.0, "m", "3D: a waypoint counts "
                                                        "as passed (the last one as reached) "
                                                        "within it", open_lo=True),
}  # fmt: skip


def with_fall_limit(lim: Limits, fall_limit_deg: float) -> Limits:
    """``lim`` with the scenario's fall limit [deg]."""
    return dataclasses.replace(lim, fall_limit_deg=fall_limit_deg)


_SHORT = reprlib.Repr()
_SHORT.maxstring = _SHORT.maxother = 60
_SHORT.maxlevel = 3


def show(value) -> str:
    """A value for an error message: short, whatever its size or depth (floats as Python
    writes them: ``inf``, ``nan``, ``1e+308``, ``-0.0``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        if abs(value) < 10**30:
            return str(value)
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    return _SHORT.repr(value)


def number(path: str, value) -> float:
    """``value`` as a finite float, or a :class:`ScenarioError` naming ``path`` and the value
    as given."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{path}: expected a number, got {show(value)}")
    try:
        out = float(value)
    except OverflowError:
        out = math.inf
    if not math.isfinite(out):
        raise ScenarioError(f"{path}: must be finite, got {show(value)}")
    return out


def check_keys(path: str, table, allowed) -> None:
    """Refuse a value at ``path`` that is not a table, or a table with a key not in
    ``allowed``."""
    if not isinstance(table, dict):
        raise ScenarioError(f"{path}: expected a table, got {show(table)}")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ScenarioError(
            f"{path}: unknown key {show(unknown[0])}; allowed: {', '.join(sorted(allowed))}"
        )


def check_free_form(path: str, value) -> None:
    """Refuse a free-form value (``description``) nested deeper than :data:`MAX_FREE_DEPTH`
    or larger than :data:`MAX_FREE_ITEMS` values / :data:`MAX_FREE_CHARS` characters (it is
    copied into run.json). Iterative, so any depth is safe to look at."""
    stack = [(value, 0)]
    items = chars = 0
    while stack:
        v, depth = stack.pop()
        items += 1
        if items > MAX_FREE_ITEMS:
            raise ScenarioError(f"{path}: more than {MAX_FREE_ITEMS} values")
        if isinstance(v, (dict, list)):
            if depth >= MAX_FREE_DEPTH:
                raise ScenarioError(f"{path}: nested deeper than {MAX_FREE_DEPTH} levels")
            children = list(v.values()) if isinstance(v, dict) else v
            chars += sum(len(k) for k in v) if isinstance(v, dict) else 0
            stack.extend((c, depth + 1) for c in children)
        elif isinstance(v, str):
            chars += len(v)
        if chars > MAX_FREE_CHARS:
            raise ScenarioError(f"{path}: more than {MAX_FREE_CHARS} characters")


#: a scenario's name becomes its output folder runs/<name>-<time>: a plain name, no path
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")
#: what :data:`NAME_PATTERN` allows, for the messages
PLAIN_NAME = ("a plain name (letters, digits, '.', '-', '_', starting with a letter or digit, "
              "at most 100 characters)")  # fmt: skip


def is_plain_name(name: object) -> bool:
    """Whether ``name`` is a string that :data:`NAME_PATTERN` allows."""
    return isinstance(name, str) and NAME_PATTERN.fullmatch(name) is not None


def name_of_file(path: Path, what: str = "scenario") -> str:
    """The name of a file that sets none: its stem, checked like a ``name`` (it names the
    output folder and starts the summary line).

    Args:
        path: the file; what: what it holds (``scenario``, ``sweep``), for the message.

    Raises:
        ScenarioError: the stem is not a plain name.
    """
    if not is_plain_name(path.stem):
        raise ScenarioError(
            f"{what}: the file name {path.name!r} (used as the {what}'s name) is not "
            f'{PLAIN_NAME}: rename the file or set name = "..." in it'
        )
    return path.stem


def check_timing(p: str, data: dict) -> tuple[float, float]:
    """A scenario's ``duration`` and ``dt`` [s] (defaults 10 s and 1 ms), within their ranges
    and :data:`MAX_TICKS` ticks."""
    duration = RANGES["duration"].check(f"{p}.duration", data.get("duration", 10.0))
    dt = RANGES["dt"].check(f"{p}.dt", data.get("dt", 1e-3))
    if duration / dt > MAX_TICKS:
        raise ScenarioError(
            f"{p}.duration: {duration:g} s at dt = {dt:g} s is {duration / dt:.4g} ticks; at most "
            f"{MAX_TICKS} (each tick is a row of trajectory.csv): shorten the run or raise dt"
        )
    return duration, dt


def check_name(p: str, data: dict, name: str) -> str:
    """A scenario's ``name`` (``name`` when it has none) after checking it and its free-form
    ``description``."""
    if "description" in data:
        check_free_form(f"{p}.description", data["description"])
    sname = data.get("name", name)
    if "name" in data and not is_plain_name(sname):
        raise ScenarioError(
            f"{p}.name: {show(sname)} is not {PLAIN_NAME}: it names the output folder "
            "runs/<name>-<time>"
        )
    return sname


def range_table() -> str:
    """:data:`RANGES` as a Markdown table, bounds of the shipped robot (for the README)."""
    lim = plant_limits()
    rows = ["| key | range | why |", "|---|---|---|"]
    for key, r in RANGES.items():
        text = "; ".join(dict.fromkeys(r.text(lim, i) for i in range(lim.n_arm)))
        rows.append(f"| `{key}` | {text} | {r.why} |")
    return "\n".join(rows)
