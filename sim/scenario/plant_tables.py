"""The physical tables of a scenario, one parser each for every robot and plant.

``[plant]`` (the robot as built, its damping, the payloads, the plant itself: ``engine``; on a
3D plant the ground's ``mu`` and MuJoCo's terrain), ``[model_errors]`` (what the controller
believes differently), ``[sensors]`` and ``[[disturbances]]``; each takes the
:class:`~.tables.Target` where the plants differ (a 3D plant's keys are refused on the
sagittal one by :func:`~.tables.refuse_elsewhere`), or the robot's
:class:`~.ranges.Limits` where only the dimension differs (the arm's links).
"""

from __future__ import annotations

from dataclasses import dataclass

from twmm_wbc.control.traction import TractionConfig
from twmm_wbc.errors import TwmmInputError

from ..plant.engines import EXACT, PLANTS, check_engine
from ..plant.terrain import FLAT, MAX_BUMPS, Bump, Terrain, refuse_on_exact
from ..run.sensors import SPEED_SOURCES
from .ranges import MAX_WINDOWS, RANGES, Limits, ScenarioError, check_keys, show
from .tables import SAGITTAL, Target, refuse_elsewhere

__all__ = ["MODEL_ERROR_KEYS", "PLANT_KEYS", "Disturbance", "PayloadSpec", "SensorSpec",
           "check_links", "parse_disturbances", "parse_model_errors", "parse_payloads",
           "parse_plant", "parse_sensors", "sensor_seed"]  # fmt: skip

MODEL_ERROR_KEYS = ("l0", "body_mass", "wheel_mass", "wheel_radius", "link_masses",
                    "link_lengths", "link_com_scales")  # fmt: skip
#: [plant] keys: the robot's parameters as built (the names of [model_errors]), the joint
#: and wheel friction, the payload carried throughout and the ones picked up and released,
#: the plant (engine), the ground's friction and MuJoCo's terrain (slope_deg, slope_x, bumps)
PLANT_KEYS = (*MODEL_ERROR_KEYS, "arm_damping", "wheel_damping", "payload", "payloads", "engine",
              "mu", "slope_deg", "slope_x", "bumps")  # fmt: skip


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
    """[[plant.bumps]] as :class:`~twmm_wbc.sim.plant.terrain.Bump` s (height, x [m]; length [m],
    0.1 m absent)."""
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
    """[sensors.v]: ``source`` (:data:`~twmm_wbc.sim.run.sensors.SPEED_SOURCES`) and, with
    ``encoders+imu``, the estimator's ``blend_s`` [s], ``slip_speed`` [m/s] (false: no slip
    detection) and ``grip_s`` [s] (:class:`~twmm_wbc.control.traction.TractionConfig`), the
    accelerometer's ``accel_noise`` and ``accel_bias`` [m/s^2] (default 0: ideal)."""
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
