"""twmm_wbc.planning.waypoints: the follower drives an ideal unicycle through its waypoints and
stops on the last, within its rate limits; bad input names its field; the 3D scenarios' [commands]
waypoints is validated with key paths (the shipped run: tests/test_scenarios3d_controlled.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc import TwmmInputError
from twmm_wbc.planning.waypoints import WaypointFollower, WaypointGains, closest_approach
from twmm_wbc.sim.scenario.parse import ScenarioError, parse_scenario

PATH = [[1.0, 0.0], [1.6, 0.6], [2.4, 0.6], [3.0, 0.0]]


def _drive(follower: WaypointFollower, duration: float, pose=(0.0, 0.0, 0.0)) -> np.ndarray:
    """An ideal unicycle that does what it is told: rows (t, x, y, psi, v, w)."""
    x, y, psi = pose
    dt = follower.dt
    rows = []
    for k in range(int(duration / dt)):
        v, w = follower.update(x, y, psi)
        rows.append((k * dt, x, y, psi, v, w))
        x += v * math.cos(psi) * dt
        y += v * math.sin(psi) * dt
        psi += w * dt
    return np.array(rows)


def test_an_ideal_base_passes_every_waypoint_and_stops_on_the_last():
    f = WaypointFollower(PATH, 0.01)
    r = _drive(f, 40.0)
    closest = closest_approach(PATH, r[:, 1], r[:, 2])
    assert np.all(closest[:-1] < f.gains.pass_radius), closest
    assert f.done and math.hypot(r[-1, 1] - 3.0, r[-1, 2]) < f.gains.stop_radius
    assert abs(r[-1, 4]) < 1e-9 and abs(r[-1, 5]) < 1e-9  # stopped: the commands at 0
    assert np.any(r[:, 5] > 0.3) and np.any(r[:, 5] < -0.3)  # turned both ways


def test_the_commands_keep_their_limits():
    g = WaypointGains(speed=0.4)
    f = WaypointFollower(PATH, 0.01, g)
    r = _drive(f, 30.0)
    v, w = r[:, 4], r[:, 5]
    assert np.max(v) <= g.speed + 1e-9 and np.max(np.abs(w)) <= g.max_yaw_rate + 1e-9
    acc = np.diff(v) / f.dt
    assert np.max(np.abs(acc)) <= g.accel + 1e-9
    assert np.max(np.abs(np.diff(acc))) / f.dt <= g.jerk + 1e-6
    assert np.max(np.abs(np.diff(w))) / f.dt <= g.yaw_accel + 1e-9


def test_it_slows_for_a_turn():
    """At a sharp waypoint the speed falls towards its corner speed, on a straight one not."""
    at_corner = {}
    for name, second in (("sharp", [1.0, 1.0]), ("straight", [2.0, 0.0])):
        r = _drive(WaypointFollower([[1.0, 0.0], second], 0.01), 12.0)
        near = np.hypot(r[:, 1] - 1.0, r[:, 2]) < 0.1
        at_corner[name] = float(np.min(r[near, 4]))
    assert at_corner["sharp"] < 0.5 * at_corner["straight"], at_corner


def test_it_backs_onto_the_last_point_after_an_overshoot():
    f = WaypointFollower([[1.0, 0.0]], 0.01)
    r = _drive(f, 20.0, pose=(1.1, 0.0, 0.0))  # past it, facing away
    assert np.min(r[:, 4]) < 0.0 and f.done


@pytest.mark.parametrize("pose", [(0.9, -0.04, 0.0), (1.1, 0.04, 0.0), (0.95, 0.03, 0.5)])
def test_near_the_last_point_it_steers_onto_it_not_beside_it(pose):
    """Within hold_radius of the last point, off its line (4 cm beside it ahead, behind; or
    heading 30 deg away): the base follows the arc through the point and stops on it. A held
    heading would stall beside it, the lateral offset never removed."""
    f = WaypointFollower([[1.0, 0.0]], 0.01)
    assert math.hypot(1.0 - pose[0], pose[1]) < f.gains.hold_radius
    r = _drive(f, 30.0, pose=pose)
    assert f.done and math.hypot(r[-1, 1] - 1.0, r[-1, 2]) < f.gains.stop_radius
    assert np.max(np.abs(r[:, 5])) <= f.gains.max_yaw_rate + 1e-9


@pytest.mark.parametrize(("args", "match"), [
    (([[1.0]], 0.01), "points: expected 1 to"),
    (([], 0.01), "points: expected 1 to"),
    (([[1.0, float("nan")]], 0.01), "points: must be finite"),
    (([[1.0, 0.0]], 0.0), "dt: must be a number > 0"),
])  # fmt: skip
def test_bad_input_names_its_field(args, match):
    with pytest.raises(TwmmInputError, match=match):
        WaypointFollower(*args)
    with pytest.raises(TwmmInputError, match="speed"):
        WaypointGains(speed=-1.0)


def _scenario(waypoints, **commands) -> dict:
    return {"robot": "z1", "commands": {"waypoints": waypoints, **commands}}


def test_a_scenario_takes_waypoints_and_optional_gains():
    ctrl = parse_scenario(_scenario({"points": PATH, "speed": 0.25, "accel": 0.2,
                                     "stop_radius": 0.02})).control  # fmt: skip
    assert ctrl.waypoints == tuple(tuple(p) for p in PATH) and ctrl.mode == "velocity"
    g = ctrl.waypoint_gains
    assert (g.speed, g.accel, g.decel, g.stop_radius) == (0.25, 0.2, 0.1, 0.02)


@pytest.mark.parametrize(("data", "match"), [
    (_scenario({"points": PATH, "speed": 0.3}, v=0.2),
     r"commands\.waypoints and scenario\.commands\.v cannot be given together"),
    (_scenario({"points": PATH, "speed": 0.3}, w=0.1),
     r"commands\.waypoints and scenario\.commands\.w cannot be given together"),
    (_scenario({"points": PATH, "speed": 0.3}, q0=0.0),
     r"commands\.waypoints and scenario\.commands\.q0 cannot be given together"),
    (_scenario({"points": PATH}), r"commands\.waypoints\.speed: required"),
    (_scenario({"speed": 0.3}), r"commands\.waypoints\.points: required"),
    (_scenario({"points": [[1.0, 0.0], [2.0]], "speed": 0.3}),
     r"commands\.waypoints\.points\[1\]: expected \[x, y\]"),
    (_scenario({"points": [[1.0, 0.0], [2.0, 1e6]], "speed": 0.3}),
     r"commands\.waypoints\.points\[1\]\[1\]: must be in \[-1000, 1000\] m"),
    (_scenario({"points": PATH, "speed": 3.0}), r"commands\.waypoints\.speed: must be in"),
    (_scenario({"points": PATH, "speed": 0.3, "accel": 0.0}),
     r"commands\.waypoints\.accel: must be in \(0, 2\]"),
    (_scenario({"points": PATH, "speed": 0.3, "accel": 0.1, "decel": 0.2}),
     r"commands\.waypoints\.decel: must be at most accel"),
    (_scenario({"points": PATH, "speed": 0.3, "radius": 1.0}),
     r"commands\.waypoints: unknown key 'radius'"),
    (_scenario([[1.0, 0.0]]), r"commands\.waypoints: expected a table"),
])  # fmt: skip
def test_scenario_waypoint_errors_name_their_key(data, match):
    with pytest.raises(ScenarioError, match=match):
        parse_scenario(data)
