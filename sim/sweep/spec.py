# Long file: one parser per part of a sweep spec with its checks, and the expansion.
"""Sweep specs: a base scenario, axes over its keys by dotted path, an optional search.

A spec is TOML (schema: docs/sweeps.md)::

    name = "payload-x-cog"
    base = "exp1"             # a built-in scenario, or a file (relative to the spec's folder)
    seed = 7                  # of the random draws
    samples = 20              # random draws per grid point (with random axes)

    [set]                     # fixed changes to the base, by key path
    duration = 6.0

    [[axes]]                  # a grid axis
    path = "plant.payload"
    values = [0.0, 0.25, 0.5] # or linspace = [start, stop, count]

    [[axes]]                  # a random axis: uniform / normal / loguniform / choice
    path = "model_errors.l0"
    uniform = [0.65, 1.35]
    relative = true           # a factor of the base's (or the robot's nominal) value

    [[axes]]                  # a paired (zip) axis: the i-th values go together
    paths = ["sensors.q0.rate", "sensors.q0.delay"]
    values = [[100.0, 0.0], [60.0, 0.01]]
    unit = ["Hz", "s"]        # optional: the unit of each path, for the report's labels
                              # (default: the scenario key's own unit, :mod:`.units`)

:func:`load_spec` validates all of it, errors naming the key path (``sweep.axes[1].uniform``,
or the scenario's own ``scenario.plant.payload`` for a value the scenario refuses), and
:func:`expand` gives the points: the Cartesian product of the grid axes (a zip axis is one
dimension) times ``samples`` draws of the random axes. Sample ``s`` of every grid point draws
from the same seed (common random numbers: each controller of a grid axis meets the same model
errors), derived from the spec's seed and ``s`` by :class:`numpy.random.SeedSequence`. Every
point is validated with :func:`~twmm_wbc.sim.scenario.parse.parse_scenario` before anything runs.
"""

from __future__ import annotations

import copy
import itertools
import math
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from twmm_wbc.robot.presets import is_preset_file

from ..scenario.parse import (
    BUILTIN,
    BUILTIN_3D,
    NAME_PATTERN,
    PAPER,
    decode_scenario,
    is_3d,
    parse_scenario,
)
from ..scenario.ranges import (
    MAX_FILE_BYTES,
    ScenarioError,
    check_keys,
    name_of_file,
    plant_limits,
    show,
)
from .paths import get_path, parse_path, set_path
from .units import key_unit

#: the most points a spec may expand to
MAX_POINTS = 1_000_000
#: the kinds of random axis and the number of parameters each takes
RANDOM_KINDS = {"uniform": 2, "normal": 2, "loguniform": 2, "choice": None}
#: the statuses a row can have (slip and lift-off: for a plant with a wheel-contact model)
STATUSES = ("balanced", "fallen", "sensor-fault", "slip", "lift-off", "error")

_TOP = {"name", "description", "base", "seed", "samples", "set", "axes", "search"}
_AXIS = {"path", "paths", "values", "linspace", "relative", "clip", "weights", "unit",
         *RANDOM_KINDS}  # fmt: skip
_SEARCH = {"path", "low", "high", "grid", "tolerance", "survive"}
_DISTURBANCE_FORCE = re.compile(r"disturbances\[(\d+)\]\.force\[[01]\]")


@dataclass(frozen=True)
class Axis:
    """One axis of a sweep.

    Attributes:
        where: its spec key (``sweep.axes[i]``), for errors.
        paths: the scenario key paths it sets (several: a zip axis).
        kind: ``"grid"`` or one of :data:`RANDOM_KINDS`.
        values: grid: one value per grid position (a tuple of one value per path for a zip
            axis); choice: the options.
        params: uniform / loguniform: (low, high); normal: (mean, std).
        relative: the value is a factor of the base scenario's value (or the robot's nominal
            value for a [model_errors] / [plant] robot key).
        clip: normal: (low, high) the draw is clipped to, or None.
        weights: choice: the probabilities of the options (None: equal).
        units: the unit of each path's values, for labels: the spec's ``unit``, else the
            scenario key's (:func:`~.units.key_unit`); None where none is known.
    """

    where: str
    paths: tuple[str, ...]
    kind: str
    values: tuple = ()
    params: tuple[float, float] = (0.0, 0.0)
    relative: bool = False
    clip: tuple[float, float] | None = None
    weights: tuple[float, ...] | None = None
    tokens: tuple[tuple, ...] = field(default=(), repr=False)
    units: tuple[str | None, ...] = ()

    @property
    def random(self) -> bool:
        """Whether the axis is drawn at random (else a grid axis)."""
        return self.kind != "grid"


@dataclass(frozen=True)
class Search:
    """Per point: the largest value of ``path`` in [low, high] that still survives.

    Attributes:
        path: the searched scenario key; low, high: its range; grid: values scanned first
            (low to high, evenly); tolerance: the bisection's final bracket width, in the key's
            unit; survive: the statuses that count as surviving.
        impulse_duration_path: for a push force ``disturbances[i].force[k]``, the path of its
            duration (the row then also reports the impulse force x duration [N s]).
    """

    path: str
    low: float
    high: float
    grid: int
    tolerance: float
    survive: tuple[str, ...] = ("balanced",)
    impulse_duration_path: str | None = None
    tokens: tuple = field(default=(), repr=False)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep spec (see the module docstring)."""

    name: str
    base_name: str
    base: dict  # the base scenario's TOML with [set] applied
    seed: int
    samples: int
    axes: tuple[Axis, ...]
    search: Search | None
    source: dict  # the spec's TOML as given

    @property
    def grid_axes(self) -> tuple[Axis, ...]:
        """The grid axes, in the order given."""
        return tuple(a for a in self.axes if not a.random)

    @property
    def grid_shape(self) -> tuple[int, ...]:
        """The number of values of each grid axis."""
        return tuple(len(a.values) for a in self.grid_axes)

    def grid_index(self, point: int) -> tuple[int, ...]:
        """The position of point number ``point`` on each grid axis."""
        g = point // self.samples
        return (
            tuple(int(i) for i in np.unravel_index(g, self.grid_shape)) if self.grid_shape else ()
        )

    @property
    def size(self) -> int:
        """The number of points."""
        return math.prod(self.grid_shape) * self.samples


@dataclass(frozen=True)
class Point:
    """One run (or one search) of a sweep.

    Attributes:
        index: its number, 0 .. size - 1; seed: the seed its random values were drawn with;
        params: column name -> value of every key the axes set (a list value is flattened
            into ``path[i]`` columns); scenario: the complete scenario TOML dict to run;
        search: the spec's search, or None.
    """

    index: int
    seed: int
    params: dict[str, Any]
    scenario: dict
    search: Search | None = None


# ------------------------------------------------------------------------------ loading
def _number(where: str, value, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"{where}: expected a finite number, got {show(value)}")
    if positive and value <= 0:
        raise ScenarioError(f"{where}: expected a number > 0, got {show(value)}")
    return float(value)


def _integer(where: str, value, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ScenarioError(f"{where}: expected an integer in [{low}, {high}], got {show(value)}")
    return value


def _pair(where: str, value) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ScenarioError(f"{where}: expected [a, b], two numbers, got {show(value)}")
    return _number(f"{where}[0]", value[0]), _number(f"{where}[1]", value[1])


def base_toml(base, spec_dir: Path) -> dict:
    """The TOML dict of a spec's ``base``: a built-in name or a file relative to ``spec_dir``.

    A file's ``robot`` that is a relative preset path is made absolute from the file's folder
    (the scenario file's own meaning), so that every point names the same robot.

    Raises:
        ScenarioError: not a name or string, no such file, a malformed file.
    """
    where = "sweep.base"
    builtins = ", ".join(BUILTIN + BUILTIN_3D)
    if not isinstance(base, str):
        raise ScenarioError(f"{where}: expected a built-in ({builtins}) or a file")
    if base in BUILTIN or base in BUILTIN_3D:
        raw = (resources.files("twmm_wbc.sim") / "scenarios" / f"{base}.toml").read_bytes()
        return decode_scenario(raw, base)
    path = Path(base) if Path(base).is_absolute() else spec_dir / base
    if not path.is_file():
        raise ScenarioError(
            f"{where}: {base!r} is neither a built-in ({builtins}) nor a file (looked for {path})"
        )
    if path.stat().st_size > MAX_FILE_BYTES:
        raise ScenarioError(f"{where}: {path} is larger than {MAX_FILE_BYTES} bytes")
    data = decode_scenario(path.read_bytes(), str(path))
    robot = data.get("robot")
    if isinstance(robot, str) and is_preset_file(robot) and not Path(robot).is_absolute():
        # the points run wherever a worker does: the preset file as the base file names it
        data["robot"] = str((path.parent / Path(robot).expanduser()).resolve())
    return data


def nominal_value(data: dict, tokens: tuple, path: str) -> Any:
    """The value a relative axis multiplies: the scenario's, else the robot's nominal value
    of a [model_errors] / [plant] robot key (the plant's robot, e.g. ``model_errors.l0`` is
    0.14 m; a 3D scenario's robot's masses, :func:`~twmm_wbc.sim.scenario.robots.nominal_masses`),
    else KeyError (also for a key the robot's model cannot change)."""
    try:
        return get_path(data, tokens)
    except KeyError:
        pass
    if len(tokens) >= 2 and tokens[0] in ("model_errors", "plant") and isinstance(tokens[1], str):
        key = tokens[1]
        nominal = _nominal(data)
        if key in nominal:
            value = nominal[key]
            rest = tokens[2:]
            if not rest:
                return list(value) if isinstance(value, tuple) else value
            if len(rest) == 1 and isinstance(rest[0], int) and isinstance(value, tuple):
                if rest[0] < len(value):
                    return value[rest[0]]
    raise KeyError(path)


def _nominal(data: dict) -> dict:
    """The nominal value of every robot key of the scenario's robot (planar: the shipped
    robot's :data:`MODEL_ERROR_KEYS`; 3D: its masses; {} for a robot that cannot load)."""
    if not is_3d(data):
        return plant_limits().nominal
    from twmm_wbc.errors import TwmmInputError

    from ..scenario.robots import load_robot3d, nominal_masses

    try:
        return nominal_masses(load_robot3d(data.get("robot", PAPER)))
    except TwmmInputError:  # the scenario's own check names it
        return {}


def _parse_axis(i: int, raw, base: dict) -> Axis:
    where = f"sweep.axes[{i}]"
    check_keys(where, raw, _AXIS)
    if ("path" in raw) == ("paths" in raw):
        raise ScenarioError(f"{where}: give path (one key) or paths (a zip axis), not both")
    if "path" in raw:
        paths = (raw["path"],)
        tokens = (parse_path(f"{where}.path", raw["path"]),)
    else:
        if not isinstance(raw["paths"], list) or len(raw["paths"]) < 2:
            raise ScenarioError(f"{where}.paths: expected a list of 2 or more key paths")
        paths = tuple(raw["paths"])
        tokens = tuple(parse_path(f"{where}.paths[{k}]", p) for k, p in enumerate(paths))
        if len(set(paths)) != len(paths):
            raise ScenarioError(f"{where}.paths: a key path is given twice")
    kinds = [k for k in ("values", "linspace", *RANDOM_KINDS) if k in raw]
    if len(kinds) != 1:
        raise ScenarioError(
            f"{where}: give exactly one of values, linspace (a grid) or "
            f"{', '.join(RANDOM_KINDS)} (a random draw); got {', '.join(kinds) or 'none'}"
        )
    kind = kinds[0]
    relative = raw.get("relative", False)
    if not isinstance(relative, bool):
        raise ScenarioError(f"{where}.relative: expected true or false, got {show(relative)}")
    if len(paths) > 1 and kind not in ("values",):
        raise ScenarioError(f"{where}: a zip axis (paths) takes values = [[...], ...] only")
    for key in ("clip",):
        if key in raw and kind != "normal":
            raise ScenarioError(f"{where}.{key}: only a normal axis is clipped")
    if "weights" in raw and kind != "choice":
        raise ScenarioError(f"{where}.weights: only a choice axis has weights")
    values: tuple = ()
    params = (0.0, 0.0)
    clip = weights = None
    if kind == "values":
        vals = raw["values"]
        if not isinstance(vals, list) or not vals:
            raise ScenarioError(f"{where}.values: expected a non-empty list, got {show(vals)}")
        if len(paths) > 1:
            for k, v in enumerate(vals):
                if not isinstance(v, list) or len(v) != len(paths):
                    raise ScenarioError(
                        f"{where}.values[{k}]: expected a list of {len(paths)} values, one per "
                        f"path, got {show(v)}"
                    )
            values = tuple(tuple(v) for v in vals)
        else:
            values = tuple(vals)
        kind = "grid"
    elif kind == "linspace":
        ls = raw["linspace"]
        if not isinstance(ls, list) or len(ls) != 3:
            raise ScenarioError(f"{where}.linspace: expected [start, stop, count], got {show(ls)}")
        start, stop = _number(f"{where}.linspace[0]", ls[0]), _number(f"{where}.linspace[1]", ls[1])
        count = _integer(f"{where}.linspace[2]", ls[2], 1, MAX_POINTS)
        values = tuple(float(v) for v in np.linspace(start, stop, count))
        kind = "grid"
    elif kind == "choice":
        opts = raw["choice"]
        if not isinstance(opts, list) or not opts:
            raise ScenarioError(f"{where}.choice: expected a non-empty list, got {show(opts)}")
        values = tuple(opts)
        if "weights" in raw:
            w = raw["weights"]
            if not isinstance(w, list) or len(w) != len(opts):
                raise ScenarioError(
                    f"{where}.weights: expected {len(opts)} numbers, one per option"
                )
            ws = [_number(f"{where}.weights[{k}]", v) for k, v in enumerate(w)]
            if min(ws) < 0 or sum(ws) <= 0:
                raise ScenarioError(f"{where}.weights: expected numbers >= 0 with a sum > 0")
            weights = tuple(v / sum(ws) for v in ws)
    else:
        params = _pair(f"{where}.{kind}", raw[kind])
        a, b = params
        if kind == "uniform" and not a < b:
            raise ScenarioError(f"{where}.uniform: expected [low, high] with low < high")
        if kind == "loguniform" and not 0 < a < b:
            raise ScenarioError(f"{where}.loguniform: expected [low, high] with 0 < low < high")
        if kind == "normal" and not b > 0:
            raise ScenarioError(f"{where}.normal: expected [mean, std] with std > 0")
        if "clip" in raw:
            clip = _pair(f"{where}.clip", raw["clip"])
            if not clip[0] < clip[1]:
                raise ScenarioError(f"{where}.clip: expected [low, high] with low < high")
    if relative:
        if kind == "choice":
            raise ScenarioError(f"{where}.relative: a choice axis takes its options as they are")
        if kind == "grid":
            for k, v in enumerate(values):
                _number(f"{where}.values[{k}]", v)
        try:
            nominal_value(base, tokens[0], paths[0])
        except KeyError:
            raise ScenarioError(
                f"{where}.relative: the base scenario has no value at {paths[0]} and it is not "
                "a robot key of [model_errors] or [plant] with a nominal value"
            ) from None
    units = _parse_units(where, raw.get("unit"), paths, base)
    return Axis(where, paths, kind, values, params, relative, clip, weights, tokens, units)


def _parse_units(where: str, given, paths: tuple[str, ...], base: dict) -> tuple[str | None, ...]:
    """An axis's ``unit`` (a string; a list of one per path for a zip axis), else each key's
    own unit (:func:`~.units.key_unit`)."""
    if given is None:
        return tuple(key_unit(p, base) for p in paths)
    if len(paths) == 1 and isinstance(given, str) and given.strip():
        return (given.strip(),)
    if (len(paths) > 1 and isinstance(given, list) and len(given) == len(paths)
            and all(isinstance(u, str) and u.strip() for u in given)):  # fmt: skip
        return tuple(u.strip() for u in given)
    want = ("a unit text, e.g. 'kg'" if len(paths) == 1
            else f"a list of {len(paths)} unit texts, one per path")  # fmt: skip
    raise ScenarioError(f"{where}.unit: expected {want}, got {show(given)}")


def _parse_search(raw, base: dict) -> Search:
    where = "sweep.search"
    check_keys(where, raw, _SEARCH)
    for key in ("path", "low", "high"):
        if key not in raw:
            raise ScenarioError(f"{where}: missing key {key!r} (path, low, high are needed)")
    tokens = parse_path(f"{where}.path", raw["path"])
    low, high = _number(f"{where}.low", raw["low"]), _number(f"{where}.high", raw["high"])
    if not low < high:
        raise ScenarioError(f"{where}: expected low < high, got {low!r}, {high!r}")
    grid = _integer(f"{where}.grid", raw.get("grid", 9), 2, 1000)
    tol = _number(f"{where}.tolerance", raw.get("tolerance", (high - low) / 100), positive=True)
    survive = raw.get("survive", ["balanced"])
    if not isinstance(survive, list) or not survive or any(s not in STATUSES for s in survive):
        raise ScenarioError(
            f"{where}.survive: expected a list of statuses from {', '.join(STATUSES)}, "
            f"got {show(survive)}"
        )
    impulse = None
    if m := _DISTURBANCE_FORCE.fullmatch(raw["path"]):
        impulse = f"disturbances[{m[1]}].duration"
    return Search(raw["path"], low, high, grid, tol, tuple(survive), impulse, tokens)


def parse_spec(data: dict, spec_dir: Path = Path("."), name: str = "sweep") -> SweepSpec:
    """Validate a sweep spec given as a TOML dict (see the module docstring) and every point
    it expands to.

    Args:
        data: the decoded TOML; spec_dir: the folder a relative ``base`` is read from;
        name: the sweep's name when ``data`` has none.

    Raises:
        ScenarioError: the first problem, its message starting with the key path.
    """
    check_keys("sweep", data, _TOP)
    if "base" not in data:
        raise ScenarioError("sweep: missing key 'base' (a built-in scenario or a file)")
    sname = data.get("name", name)
    if not isinstance(sname, str) or not NAME_PATTERN.fullmatch(sname):
        raise ScenarioError(f"sweep.name: {show(sname)} is not a plain name (letters, digits, "
                            "'.', '-', '_'): it names the output folder")  # fmt: skip
    base = base_toml(data["base"], spec_dir)
    try:
        parse_scenario(base, data["base"])
    except ScenarioError as exc:
        raise ScenarioError(f"sweep.base ({data['base']}): {exc}") from None
    fixed = data.get("set", {})
    if not isinstance(fixed, dict):
        raise ScenarioError(f"sweep.set: expected a table of key path = value, got {show(fixed)}")
    base = copy.deepcopy(base)
    for key, value in fixed.items():
        set_path(base, parse_path(f"sweep.set.{key}", key), value, f"sweep.set.{key}")
    seed = _integer("sweep.seed", data.get("seed", 0), 0, 2**63 - 1)
    raw_axes = data.get("axes", [])
    if not isinstance(raw_axes, list):
        raise ScenarioError("sweep.axes: expected an array of tables ([[axes]])")
    axes = tuple(_parse_axis(i, a, base) for i, a in enumerate(raw_axes))
    seen: dict[str, str] = {}
    for a in axes:
        for p in a.paths:
            if p in seen:
                raise ScenarioError(f"{a.where}: {p} is set by {seen[p]} already")
            seen[p] = a.where
    search = _parse_search(data["search"], base) if "search" in data else None
    if search is not None and search.path in seen:
        raise ScenarioError(f"sweep.search.path: {search.path} is an axis ({seen[search.path]})")
    has_random = any(a.random for a in axes)
    samples = _integer("sweep.samples", data.get("samples", 1), 1, MAX_POINTS)
    if samples > 1 and not has_random:
        raise ScenarioError(
            "sweep.samples: without a random axis every sample of a grid point is the same run; "
            "give a random axis or samples = 1"
        )
    for key in ("description",):
        if key in data and not isinstance(data[key], str):
            raise ScenarioError(f"sweep.{key}: expected a string")
    spec = SweepSpec(sname, str(data["base"]), base, seed, samples, axes, search, data)
    if spec.size > MAX_POINTS:
        raise ScenarioError(f"sweep: {spec.size} points; at most {MAX_POINTS}")
    for point in expand(spec):
        check_point(point)
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec file (UTF-8 TOML; see :func:`parse_spec`).

    Raises:
        ScenarioError: no such file, malformed, or a bad value (the key path first).
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"sweep: {str(path)!r} is not a file")
    if path.stat().st_size > MAX_FILE_BYTES:
        raise ScenarioError(f"sweep: {path} is larger than {MAX_FILE_BYTES} bytes")
    data = decode_scenario(path.read_bytes(), str(path)).copy()
    return parse_spec(
        data, path.parent, path.stem if "name" in data else name_of_file(path, "sweep")
    )


# ------------------------------------------------------------------------------ points
def sample_seed(seed: int, sample: int) -> int:
    """The seed of sample ``sample`` of a spec seeded ``seed`` (a 63-bit integer)."""
    state = np.random.SeedSequence(seed, spawn_key=(sample,)).generate_state(2, np.uint32)
    return (int(state[0]) << 31) ^ int(state[1])


def _draw(axis: Axis, rng: np.random.Generator, nominal: Any) -> Any:
    """One random value of ``axis`` (a list, one draw per item, for a relative axis whose
    nominal value is a list)."""
    if axis.kind == "choice":
        k = int(rng.choice(len(axis.values), p=axis.weights))
        return copy.deepcopy(axis.values[k])
    if axis.relative and isinstance(nominal, list):
        return [_draw(axis, rng, v) for v in nominal]
    a, b = axis.params
    if axis.kind == "uniform":
        x = float(rng.uniform(a, b))
    elif axis.kind == "loguniform":
        x = float(math.exp(rng.uniform(math.log(a), math.log(b))))
    else:
        x = float(rng.normal(a, b))
        if axis.clip is not None:
            x = min(max(x, axis.clip[0]), axis.clip[1])
    return x * nominal if axis.relative else x


def _scaled(factor: Any, nominal: Any) -> Any:
    if isinstance(nominal, list):
        return [factor * v for v in nominal]
    return factor * nominal


def _record(params: dict, name: str, value: Any) -> None:
    if isinstance(value, list) and all(isinstance(v, (int, float)) for v in value):
        for k, v in enumerate(value):
            params[f"{name}[{k}]"] = v
    else:
        params[name] = value


def expand(spec: SweepSpec):
    """The points of ``spec``, in index order (a generator; deterministic).

    Point ``g * samples + s`` is grid point ``g`` (the grid axes' values in odometer order,
    the last axis fastest) with sample ``s`` of the random axes.
    """
    grid = spec.grid_axes
    for g, combo in enumerate(itertools.product(*(range(len(a.values)) for a in grid))):
        chosen = dict(zip((a.where for a in grid), combo, strict=True))
        for s in range(spec.samples):
            seed = sample_seed(spec.seed, s)
            rng = np.random.default_rng(seed)
            data = copy.deepcopy(spec.base)
            params: dict[str, Any] = {}
            for axis in spec.axes:
                if axis.random:
                    nominal = nominal_value(data, axis.tokens[0], axis.paths[0]) if (
                        axis.relative) else None  # fmt: skip
                    values = (_draw(axis, rng, nominal),)
                else:
                    v = axis.values[chosen[axis.where]]
                    if axis.relative:
                        v = _scaled(v, nominal_value(data, axis.tokens[0], axis.paths[0]))
                    values = v if len(axis.paths) > 1 else (v,)
                for path, tokens, value in zip(axis.paths, axis.tokens, values, strict=True):
                    set_path(data, tokens, copy.deepcopy(value), axis.where)
                    _record(params, path, value)
            yield Point(g * spec.samples + s, seed, params, data, spec.search)


def with_value(scenario: dict, tokens: tuple, value: Any) -> dict:
    """A copy of a scenario TOML dict with the value at ``tokens`` replaced."""
    data = copy.deepcopy(scenario)
    set_path(data, tokens, value, "sweep.search.path")
    return data


def check_point(point: Point) -> None:
    """Validate a point's scenario (at both ends of the search range, if any).

    Raises:
        ScenarioError: ``sweep: point N (params): <the scenario's error>``.
    """
    variants = [point.scenario]
    if point.search is not None:
        s = point.search
        variants = [with_value(point.scenario, s.tokens, v) for v in (s.low, s.high)]
    for data in variants:
        try:
            parse_scenario(data)
        except ScenarioError as exc:
            shown = ", ".join(f"{k} = {show(v)}" for k, v in point.params.items())
            raise ScenarioError(
                f"sweep: point {point.index} ({shown or 'the base scenario'}): {exc}"
            ) from None
