"""Scenario fuzzing: seeded mutations of the built-in scenarios (and the README's full example).

Every mutated document must either be refused by :func:`load_scenario` with a
:class:`ScenarioError`, or, when accepted, build and run (capped to a few ticks) raising
nothing but :class:`TwmmInputError`, within a time limit, with finite torques. The mutations:
byte flips, truncation, stray bytes, other encodings (UTF-16/32, latin-1, cp1252), deep
nesting, type swaps (list / scalar / string / table / bool), extreme values (inf, nan, 1e308,
5e-324, -0.0, huge integers), unknown and deleted keys, and whole sections (sensors with
dropouts, plant, model errors, disturbances, commands of every kind) with values of every
magnitude.
"""

from __future__ import annotations

import collections
import dataclasses
import importlib.util
import json
import math
import os
import random
import re
import signal
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from twmm_wbc.compiled.jit import watch_compiles
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.run.logio import _jsonable
from twmm_wbc.sim.scenario.parse import ScenarioError, load_scenario, tomllib
from twmm_wbc.sim.scenario.ranges import MAX_TICKS, RANGES, plant_limits

ROOT = Path(__file__).resolve().parent.parent
#: the longest simulated time a fuzzed run gets [s]
RUN_CAP = 0.05
#: wall-clock limit of one load or one capped run [s], numba's compiles left out (a hang guard)
TIME_LIMIT = 20.0

EXTREMES = (math.inf, -math.inf, math.nan, 1e308, -1e308, 5e-324, -5e-324, -0.0, 0, 0.0,
            2**63 - 1, -(2**63), 10**30, 1e30, -1e30, 10**400)  # fmt: skip
MAGNITUDES = (0.0, 1e-6, 1e-4, 1e-3, 0.01, 0.05, 0.1, 0.3, 0.5, 1.0, 2.0, 5.0, 10.0, 30.0, 60.0,
              100.0, 1000.0, 1e5, -1e-3, -0.05, -0.5, -1.0, -10.0, -100.0)  # fmt: skip
KINDS = ("constant", "step", "ramp", "sine", "hold", "wiggle")
SIGNAL_PARAMS = ("value", "time", "before", "after", "start", "stop", "from", "to",
                 "amplitude", "frequency", "offset")  # fmt: skip
KEYS = ("name", "description", "duration", "dt", "initial", "commands", "controller",
        "model_errors", "sensors", "disturbances", "plant", "q0_deg", "q_deg", "x", "dx",
        "rate", "noise", "delay", "dropouts", "payload", "l0", "link_masses", "force", "link",
        "extra", "kind", "robot", "mu", "tau_r", "tau_l", "arm", "psi_deg", "v",
        "dpsi_deg")  # fmt: skip


# ------------------------------------------------------------------------------ documents
def base_texts() -> list[str]:
    """The three built-ins and the README's full example."""
    texts = [
        (resources.files("twmm_wbc.sim") / "scenarios" / f"{n}.toml").read_text(encoding="utf-8")
        for n in ("exp1", "exp2", "exp3")
    ]
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    texts.append(readme.split("### Scenario files")[1].split("```toml")[1].split("```")[0])
    texts.append(BASE_3D.read_text(encoding="utf-8"))
    return texts


#: the 3D base document (robot = "z1"): the 3D keys of RANGES are mutated in it
BASE_3D = ROOT / "examples" / "scenarios" / "z1-open-loop-turn.toml"
#: RANGES keys of the 3D scenarios only (sim/scenario/deprecated.py)
KEYS_3D = ("initial.y", "initial.psi_deg", "initial.v", "initial.dpsi_deg",
           "commands.tau_r/tau_l", "commands.arm[i]", "plant.mu", "plant.slope_deg",
           "plant.slope_x", "plant.bumps[i].height", "plant.bumps[i].x",
           "plant.bumps[i].length")  # fmt: skip
#: the controlled 3D base document (a built-in with end-effector windows) and its RANGES keys
BASE_3D_CONTROL = "reach-while-driving"
KEYS_3D_CONTROL = ("commands.w", "commands.x_cog/y_cog/z_cog", "sensors.v.blend_s",
                   "sensors.v.slip_speed", "sensors.v.grip_s", "sensors.v.accel_noise",
                   "sensors.v.accel_bias", "controller.traction_mu", "controller.ee_kp",
                   "controller.ee_kv", "controller.k_lean", "commands.x_cog/y_cog/z_cog (origin)",
                   "commands.ee[i].ramp", "commands.ee[i].radius",
                   "commands.ee[i].point/center[k] (vehicle)",
                   "commands.ee[i].point/center[k] (world)", "commands.waypoints.points[i][k]",
                   "commands.waypoints.speed", "commands.waypoints.accel/decel",
                   "commands.waypoints.jerk", "commands.waypoints.max_yaw_rate",
                   "commands.waypoints.pass_radius/stop_radius", "plant.link_com_scales[i]",
                   "model_errors.link_com_scales[i]")  # fmt: skip


def toml_value(v) -> str:
    """A value as TOML text (inline tables and arrays; no recursion limit concerns: the
    structured mutations keep the nesting shallow)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def toml_document(data: dict) -> str:
    return "".join(f"{toml_key(k)} = {toml_value(v)}\n" for k, v in data.items())


def _tables(node, path=()):
    """Every (path, table) in a decoded document, the root first."""
    if isinstance(node, dict):
        yield path, node
        for k, v in node.items():
            yield from _tables(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _tables(v, (*path, i))


def _leaves(node, path=()):
    """Every (container, key) of a non-container value."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        if isinstance(v, (dict, list)):
            yield from _leaves(v, (*path, k))
        else:
            yield node, k


def random_number(rng: random.Random):
    return rng.choice(EXTREMES) if rng.random() < 0.3 else rng.choice(MAGNITUDES)


def random_value(rng: random.Random, depth: int = 0):
    r = rng.random()
    if r < 0.45 or depth > 2:
        return random_number(rng)
    if r < 0.6:
        return rng.choice(["", "deg", "rad", "body", "link3", "ee", "hold", "sine", "x" * 300,
                           "../../evil", "é"])  # fmt: skip
    if r < 0.7:
        return rng.random() < 0.5
    if r < 0.85:
        return [random_value(rng, depth + 1) for _ in range(rng.randrange(4))]
    return {rng.choice(KEYS + SIGNAL_PARAMS): random_value(rng, depth + 1)
            for _ in range(rng.randrange(4))}  # fmt: skip


def random_signal(rng: random.Random, angle: bool):
    kind = rng.choice(KINDS)
    sig = {"kind": kind}
    for key in rng.sample(SIGNAL_PARAMS, rng.randrange(1, 6)):
        sig[key] = random_number(rng)
    if angle and rng.random() < 0.8:
        sig["unit"] = rng.choice(["deg", "rad", "grad"])
    return sig


def random_section(rng: random.Random, data: dict) -> None:
    """Add or replace one whole section with plausible keys and values of every magnitude."""
    n = rng.choice([3, 3, 3, 2, 4])
    choice = rng.randrange(9)
    if choice == 0:
        spec = {k: random_number(rng) for k in rng.sample(["rate", "noise", "delay"], 2)}
        if rng.random() < 0.7:
            spec["dropouts"] = [
                [random_number(rng), random_number(rng)] for _ in range(rng.randrange(4))
            ]
        data.setdefault("sensors", {})[rng.choice(["q0", "dq0"])] = spec
    elif choice == 1:
        data["plant"] = {"payload": random_number(rng)}
    elif choice == 2:
        key = rng.choice(["l0", "body_mass", "wheel_mass", "wheel_radius", "link_masses",
                          "link_lengths"])  # fmt: skip
        value = [random_number(rng) for _ in range(n)] if rng.random() < 0.5 else random_number(rng)
        data["model_errors"] = {key: value}
    elif choice == 3:
        data["disturbances"] = [
            {"link": rng.choice(["body", "link1", "ee", "tail"]),
             "force": [random_number(rng), random_number(rng)],
             "start": random_number(rng), "duration": random_number(rng)}
        ]  # fmt: skip
    elif choice == 4:
        cmds = data.setdefault("commands", {})
        key = rng.choice(["x_cog", "z_cog", "q0", "v"])
        cmds.pop("v" if key == "q0" else "q0" if key == "v" else "", None)
        cmds[key] = random_signal(rng, key == "q0") if rng.random() < 0.8 else random_number(rng)
    elif choice == 5:
        data["initial"] = {"q0_deg": random_number(rng), "dq0_deg": random_number(rng),
                           "x": random_number(rng), "dx": random_number(rng),
                           "q_deg": [random_number(rng) for _ in range(n)]}  # fmt: skip
    elif choice == 6:
        data["controller"] = {
            "balancer": rng.choice(["backstepping", "pd", "lqr", "mpc"]),
            "arm_task": rng.choice(["hold", "cog", "cog-qp"]),
            "fall_limit_deg": random_number(rng),
        }
        if data["controller"]["arm_task"] == "cog-qp" and rng.random() < 0.5:
            data["controller"]["qp_backend"] = rng.choice(["daqp", "osqp", "quadprog", "nope"])
            data["controller"]["qp_fast"] = rng.random() < 0.5
        if data["controller"]["arm_task"] == "hold":
            data.get("commands", {}).pop("x_cog", None)
            data.get("commands", {}).pop("z_cog", None)
    elif choice == 7:
        data[rng.choice(["duration", "dt"])] = random_number(rng)
    else:
        data["description"] = random_value(rng)


def structured_mutation(rng: random.Random, data: dict) -> None:
    """One change to a decoded document."""
    op = rng.choices(range(6), weights=[2, 2, 1, 1, 1, 5])[0]
    leaves = list(_leaves(data))
    if op == 0 and leaves:  # extreme value
        node, key = rng.choice(leaves)
        node[key] = rng.choice(EXTREMES)
    elif op == 1 and leaves:  # type swap of a leaf
        node, key = rng.choice(leaves)
        v = node[key]
        node[key] = rng.choice([[v], str(v), {"value": v}, True, [v, v], [[v]]])
    elif op == 2:  # type swap of a table or list
        path, table = rng.choice(list(_tables(data)))
        if table and path:
            key = rng.choice(list(table))
            v = table[key]
            if isinstance(v, list) and v:
                table[key] = v[0]
            else:
                table[key] = rng.choice([1.0, "table", [v], [], {}])
    elif op == 3:  # unknown key
        _, table = rng.choice(list(_tables(data)))
        table[rng.choice(["extra", "durration", "Kind", "unit", "rate", "x"])] = random_value(rng)
    elif op == 4:  # deleted key
        _, table = rng.choice(list(_tables(data)))
        if table:
            del table[rng.choice(list(table))]
    else:
        random_section(rng, data)


def boundary_value(rng: random.Random, key: str, i: int) -> float:
    """A value at, just inside or just outside the range of ``key`` (RANGES)."""
    r = RANGES[key]
    lo, hi = r.bounds(plant_limits(), i)
    inside = [lo + (hi - lo) * f for f in (1e-9, 0.5, 1 - 1e-9)]
    inside += ([] if r.open_lo else [lo]) + ([] if r.open_hi else [hi])
    outside = [lo - abs(lo) * 1e-6 - 1e-9, hi + abs(hi) * 1e-6 + 1e-9]
    return rng.choice(inside * 3 + outside)


def _put(data: dict, path: tuple, value) -> None:
    for k in path[:-1]:
        if not isinstance(data.get(k), dict):
            data[k] = {}
        data = data[k]
    data[path[-1]] = value


def boundary_mutation_3d(rng: random.Random, data: dict, key: str) -> None:
    """Set one 3D key of RANGES, in the 3D base document, to a value at its range's edge
    (the z1's bounds: its wheel and joint torque limits)."""
    from twmm_wbc.sim.scenario.deprecated import spatial_limits
    from twmm_wbc.sim.scenario.robots import load_robot3d

    data.clear()
    if key in KEYS_3D_CONTROL:
        base = resources.files("twmm_wbc.sim") / "scenarios" / f"{BASE_3D_CONTROL}.toml"
        data.update(tomllib.loads(base.read_text(encoding="utf-8")))
    else:
        data.update(tomllib.loads(BASE_3D.read_text(encoding="utf-8")))
    lim = spatial_limits(load_robot3d("z1"))
    r = RANGES[key]
    i = rng.randrange(lim.n_arm)
    lo, hi = r.bounds(lim, i)
    inside = [lo + (hi - lo) * f for f in (1e-9, 0.5, 1 - 1e-9)]
    inside += ([] if r.open_lo else [lo]) + ([] if r.open_hi else [hi])
    b = rng.choice(inside * 3 + [lo - abs(lo) * 1e-6 - 1e-9, hi + abs(hi) * 1e-6 + 1e-9])
    if key == "commands.tau_r/tau_l":
        _put(data, ("commands", rng.choice(["tau_r", "tau_l"])), rng.choice([
            b, {"kind": "step", "time": 0.01, "after": b},
            {"kind": "sine", "amplitude": b / 2, "offset": b / 2, "frequency": 2.0}]))  # fmt: skip
    elif key == "commands.arm[i]":
        arm = [0.0] * lim.n_arm
        arm[i] = b
        _put(data, ("commands", "arm"), arm)
    elif key == "commands.w":
        _put(data, ("commands", "w"), rng.choice([b, {"kind": "step", "time": 0.01, "after": b}]))
    elif key.startswith("commands.x_cog/y_cog/z_cog"):
        _put(data, ("commands", rng.choice(["x_cog", "y_cog", "z_cog"])),
             {"kind": "ramp", "start": 0.0, "stop": 0.04, "to": b,
              "about": "origin" if key.endswith("(origin)") else "start"})  # fmt: skip
    elif key.endswith("link_com_scales[i]"):  # a 3D robot's link CoM factors
        scales = [1.0] * lim.n_arm
        scales[i] = b
        _put(data, (key.split(".")[0], "link_com_scales"), scales)
    elif key == "commands.ee[i].ramp":
        data["commands"]["ee"][0]["ramp"] = b
    elif key == "commands.ee[i].radius":
        data["commands"]["ee"][0]["circle"]["radius"] = b
    elif key.endswith("(vehicle)"):
        data["commands"]["ee"][0] = {"frame": "vehicle", "stop": 0.03,
                                     "point": [b, 0.0, 0.5][::rng.choice([1, -1])]}  # fmt: skip
    elif key.startswith("commands.waypoints."):  # the follower instead of v and w
        for k in ("v", "w"):
            data["commands"].pop(k, None)
        wp = {"points": [[0.5, 0.0], [0.5, 0.5]], "speed": 0.3}
        leaf = key.split(".")[2]
        if leaf == "points[i][k]":
            wp["points"][1][rng.randrange(2)] = b
        elif leaf == "accel/decel":
            wp.update({"accel": b} if rng.random() < 0.5 else {"accel": 2.0, "decel": b})
        elif leaf == "pass_radius/stop_radius":
            wp[rng.choice(["pass_radius", "stop_radius"])] = b
        else:
            wp[leaf] = b
        data["commands"]["waypoints"] = wp
    elif key.endswith("(world)"):
        data["commands"]["ee"][1] = {"frame": "world", "start": 6.6667,
                                     "point": [b, 0.0, 0.7]}  # fmt: skip
    elif key in ("controller.traction_mu", "controller.ee_kp", "controller.ee_kv",
                 "controller.k_lean"):  # fmt: skip
        _put(data, ("controller", key.split(".")[1]), b)
    elif key.startswith("sensors.v."):  # the fused speed, whose estimator the keys set
        data["sensors"] = {"v": {"source": "encoders+imu", key.split(".")[2]: b}}
    elif key.startswith("plant.slope") or key.startswith("plant.bumps"):
        # the terrain: on MuJoCo where it is installed (else the exact plant refuses it)
        engine = "mujoco" if importlib.util.find_spec("mujoco") else "exact"
        terrain = {"engine": engine, "slope_deg": 5.0, "slope_x": 1.0}
        if key.startswith("plant.bumps"):
            bump = {"height": 0.01, "x": 0.5, "length": 0.1} | {key.split(".")[2]: b}
            terrain = {"engine": engine, "bumps": [bump]}
        elif key == "plant.slope_deg":
            terrain["slope_deg"] = b
        else:
            terrain["slope_x"] = b
        data.setdefault("plant", {}).update(terrain)
    else:
        _put(data, tuple(key.split(".")), b)


def boundary_mutation(rng: random.Random, data: dict) -> None:
    """Set one key of RANGES to a value at its range's edge (the accepted ones must run)."""
    lim = plant_limits()
    key = rng.choice(list(RANGES))
    if key in KEYS_3D or key in KEYS_3D_CONTROL:
        boundary_mutation_3d(rng, data, key)
        return
    i = rng.randrange(lim.n_arm)
    b = boundary_value(rng, key, i)
    sensor = rng.choice(["q0", "dq0"])
    cmds = data.get("commands", {})
    if (
        key in ("duration", "dt", "controller.fall_limit_deg", "plant.payload")
        or key.startswith("initial.d")
        or key in ("initial.x", "initial.q0_deg")
    ):
        _put(data, tuple(key.split(".")), b)
    elif key == "initial.q_deg[i]":
        q = [-30.0, 88.0, 55.0]
        q[i] = b
        _put(data, ("initial", "q_deg"), q)
    elif key == "commands.q0":
        cmds.pop("v", None)
        _put(data, ("commands", "q0"), rng.choice([
            {"kind": "constant", "value": b, "unit": "deg"},
            {"kind": "sine", "amplitude": b / 2, "offset": b / 2, "frequency": 2.0, "unit": "deg"},
        ]))  # fmt: skip
    elif key == "commands.v":
        cmds.pop("q0", None)
        _put(data, ("commands", "v"), {"kind": "step", "time": 0.0, "after": b})
    elif key in ("commands.x_cog", "commands.z_cog"):
        _put(data, tuple(key.split(".")), {"kind": "ramp", "start": 0.0, "stop": 0.04, "to": b})
    elif key == "commands.*.time/start/stop":
        _put(data, ("commands", "x_cog"), {"kind": "step", "time": b, "after": 0.01})
    elif key == "commands.*.frequency":
        _put(data, ("commands", "x_cog"), {"kind": "sine", "amplitude": 0.05, "frequency": b})
    elif key.startswith("sensors."):
        name = key.split(".")[1] if key.split(".")[1] != "*" else sensor
        leaf = key.split(".")[2]
        if leaf.startswith("dropouts"):
            b = [[b, 0.02]] if leaf.endswith("[0]") else [[0.0, b]]
            leaf = "dropouts"
        _put(data, ("sensors", name, leaf), b)
    elif key.startswith("disturbances"):
        d = {"link": "body", "force": [10.0, 0.0], "start": 0.0, "duration": 0.05}
        if "force" in key:
            d["force"] = [b, -b]
        else:
            d[key.split(".")[1]] = b
        data["disturbances"] = [d]
    elif key in ("plant.arm_damping", "plant.wheel_damping"):
        _put(data, tuple(key.split(".")), b)
    elif key.startswith("plant.payloads"):
        event = {"mass": 0.2, "start": 0.5}
        if "offset" in key:
            event["offset"] = [b, 0.0, -b]
        else:
            event["start"] = b
        _put(data, ("plant", "payloads"), [event])
    else:  # model_errors.<key>, plant.<key> or their <key>[i]
        table, name = key.split(".")[0], key.split(".")[1].removesuffix("[i]")
        nominal = lim.nominal[name]
        if isinstance(nominal, tuple):
            values = list(nominal)
            values[i] = b
            b = values
        _put(data, (table, name), b)


def deep_text(rng: random.Random, base: str) -> str:
    depth = rng.choice([20, 100, 300, 1000, 3000])
    style = rng.randrange(4)
    if style == 0:
        value = "{a = " * depth + "1" + "}" * depth
    elif style == 1:
        value = "[" * depth + "1" + "]" * depth
    elif style == 2:  # dotted keys: a deep table without a deep parse
        return base + "\n[description." + ".".join(["a"] * depth) + "]\nb = 1\n"
    else:
        value = "[{a = " * depth + "1" + "}]" * depth
    key = rng.choice(["description", "x_cog_extra", "duration"])
    return f"{key} = {value}\n" + base.replace(f"{key} =", "# was:")


def mutate(rng: random.Random, bases: list[str]) -> tuple[str, bytes]:
    """One mutated document: (its mutation's name, its bytes)."""
    base = rng.choice(bases)
    kind = rng.choices(
        ["bytes", "truncate", "encoding", "nesting", "structured", "bounds"],
        weights=[2, 1, 1, 1, 8, 7],
    )[0]
    raw = base.encode("utf-8")
    if kind == "bytes":
        buf = bytearray(raw)
        for _ in range(rng.randrange(1, 5)):
            op, pos = rng.randrange(3), rng.randrange(len(buf))
            if op == 0:
                buf[pos] ^= rng.randrange(1, 256)
            elif op == 1:
                buf[pos:pos] = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 4)))
            else:
                del buf[pos : pos + rng.randrange(1, 20)]
        return kind, bytes(buf)
    if kind == "truncate":
        return kind, raw[: rng.randrange(len(raw) + 1)]
    if kind == "encoding":
        enc = rng.choice(["utf-16", "utf-16-le", "utf-16-be", "utf-32", "latin-1", "cp1252",
                          "utf-8-sig"])  # fmt: skip
        text = base.replace('"exp', '"expé', 1) + "# Größe, °, µ\n"
        return f"{kind}:{enc}", text.encode(enc, errors="replace")
    if kind == "nesting":
        return kind, deep_text(rng, base).encode("utf-8")
    data = tomllib.loads(base)
    change = structured_mutation if kind == "structured" else boundary_mutation
    for _ in range(rng.randrange(1, 4)):
        change(rng, data)
    return kind, toml_document(data).encode("utf-8")


# ------------------------------------------------------------------------------ the checks
class Hang(Exception):
    """A load or a run took longer than TIME_LIMIT."""


def _alarm(signum, frame):
    raise Hang(f"took longer than {TIME_LIMIT} s")


class _CompilePause:
    """Stops the hang alarm while numba compiles (a document's run may be the first to call a
    kernel: on a cold cache that takes seconds to minutes, and is not a hang), and gives it
    TIME_LIMIT again after the outermost compile."""

    def __init__(self) -> None:
        self.depth = 0
        self.armed = False  # an alarm is set for the document being checked

    def start(self) -> None:
        self.depth += 1
        if self.depth == 1 and self.armed:
            signal.setitimer(signal.ITIMER_REAL, 0)

    def end(self) -> None:
        self.depth -= 1
        if self.depth == 0 and self.armed:
            signal.setitimer(signal.ITIMER_REAL, TIME_LIMIT)


def check_document(raw: bytes, path: Path, run_cap: float = RUN_CAP) -> tuple[str, str]:
    """Load and run one document; return (stage, error) of a failure, ("ok", "refused") or
    ("ok", "ran")."""
    path.write_bytes(raw)
    try:
        sc = load_scenario(path)
    except ScenarioError:
        return "ok", "refused"
    except Exception as exc:  # the fuzz test counts every kind of failure
        return "load", f"{type(exc).__name__}: {str(exc)[:200]}"
    try:
        if not (math.isfinite(sc.duration) and sc.duration / sc.dt <= MAX_TICKS * (1 + 1e-9)):
            return "load", f"unbounded run: duration {sc.duration} s at dt {sc.dt} s"
        json.dumps(_jsonable(sc.source))  # what run.json writes of the scenario
        short = dataclasses.replace(sc, duration=min(sc.duration, run_cap))
        res = run_scenario(short)
    except TwmmInputError:
        return "ok", "ran"
    except Exception as exc:
        return "run", f"{type(exc).__name__}: {str(exc)[:200]}"
    # a controlled run's v_cmd (pitch mode) and end-effector columns (outside a window; the
    # orientation error also in a window without an orientation) are NaN
    nan_ok = {"v_cmd", "ee_x", "ee_y", "ee_z", "ee_x_ref", "ee_y_ref", "ee_z_ref", "ee_err",
              "ee_rot_err"}  # fmt: skip
    if sc.kind == "3d" and not all(np.all(np.isfinite(v))
                                              for k, v in res.log.columns.items()
                                              if k not in nan_ok):  # fmt: skip
        return "run", "non-finite values in a 3D log"
    taus = [c for c in res.log.columns if c.startswith("tau")]
    if not all(np.all(np.isfinite(res.log.columns[c])) for c in taus):
        return "run", "non-finite torques"
    return "ok", "ran"


def fuzz(n: int, seed: int, tmp_path: Path, run_cap: float = RUN_CAP):
    """Check ``n`` mutated documents, the accepted ones run for at most ``run_cap`` [s].

    Returns:
        (failures by stage and exception type, up to 3 examples of each, documents accepted).
    """
    rng = random.Random(seed)
    bases = base_texts()
    failures: collections.Counter = collections.Counter()
    examples: list = []
    accepted = 0
    use_alarm = hasattr(signal, "setitimer") and sys.platform != "win32"
    if use_alarm:
        previous = signal.signal(signal.SIGALRM, _alarm)
    pause = _CompilePause()
    try:
        for i in range(n):
            kind, raw = mutate(rng, bases)
            if use_alarm:
                signal.setitimer(signal.ITIMER_REAL, TIME_LIMIT)
                pause.armed = True
            try:
                with watch_compiles(pause.start, pause.end):
                    failure = check_document(raw, tmp_path / "fuzz.toml", run_cap)
            except Hang as exc:
                failure = "hang", str(exc)
            finally:
                if use_alarm:
                    pause.armed = False
                    signal.setitimer(signal.ITIMER_REAL, 0)
            stage, error = failure
            if stage == "ok":
                accepted += error == "ran"
                continue
            label = f"{stage}: {error.split(':')[0]}"
            failures[label] += 1
            if failures[label] <= 3:
                examples.append((i, kind, stage, error, raw[:300]))
    finally:
        if use_alarm:
            signal.signal(signal.SIGALRM, previous)
    return failures, examples, accepted


def _report(failures, examples) -> str:
    lines = [f"{sum(failures.values())} failures: {dict(failures)}"]
    lines += [f"  #{i} {kind} [{stage}] {error}\n      {raw!r}" for i, kind, stage, error, raw
              in examples]  # fmt: skip
    return "\n".join(lines)


def test_fuzzed_scenarios_are_refused_or_run_quick(tmp_path):
    """200 mutations of another seed, in the default run: only ScenarioError from the loader;
    accepted documents run."""
    failures, examples, accepted = fuzz(200, seed=5, tmp_path=tmp_path)
    assert not failures, _report(failures, examples)
    assert accepted > 40  # the runs are exercised, not only the refusals


@pytest.mark.slow  # a minute or more on two cores
def test_fuzzed_scenarios_are_refused_or_run(tmp_path):
    """1400 mutations: only ScenarioError from the loader; accepted documents run."""
    failures, examples, accepted = fuzz(1400, seed=11, tmp_path=tmp_path)
    assert not failures, _report(failures, examples)
    assert accepted > 300  # the runs are exercised, not only the refusals


@pytest.mark.slow
@pytest.mark.skipif(
    not os.environ.get("TWMM_FUZZ_BIG"), reason="TWMM_FUZZ_BIG=1: 3 x 4000 mutations, ~2 min"
)
def test_fuzzed_scenarios_more_seeds_longer_runs(tmp_path):
    """3 x 4000 mutations, the accepted ones run for 0.3 s."""
    for seed in (1, 2, 3):
        failures, examples, _ = fuzz(4000, seed=seed, tmp_path=tmp_path, run_cap=0.3)
        assert not failures, _report(failures, examples)
