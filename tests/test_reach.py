"""Reaching as a library call (twmm_wbc.planning.reach): the Reach object's targets per tick, its
replanning, and closed loops on the mounted Panda (a reach with the CoG held fails, with the
planned CoG it is reached; a target moved mid-reach is reached)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc import Command, Controller, State
from twmm_wbc.control.config import STATION_KEEPING
from twmm_wbc.control.velocity import VelocityLoop
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.planning.ee_windows import to_vehicle, to_world
from twmm_wbc.planning.reach import PLAN_SPAN_MAX, EEWindow, Reach, nominal_base
from twmm_wbc.planning.trajectory import Trajectory
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.scenario.robots import load_robot3d

#: the Panda's posture of the end-effector tests (tests/control3d_helpers.py PANDA_DOWN)
Q_PANDA = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.82, 0.785])


@pytest.fixture(scope="module")
def panda():
    return load_robot3d("panda")


def _rest(robot, q) -> State:
    return State(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))


def _ee(robot, s: State, frame: str) -> np.ndarray:
    p = robot.ee(s.chart(), s.rates()).pose.translation
    return to_world((s.x, s.y, s.psi), robot.R, p) if frame == "world" else p.copy()


def _closed_loop(robot, windows, t_end: float, plan: bool, moved=None) -> np.ndarray:
    """Station keeping while the end effector follows ``windows``; ``moved``: (t, windows)
    replanned at t. Returns rows (t, |EE - target|) [s, m] inside the windows."""
    q = Q_PANDA
    s0 = _rest(robot, q)
    plant, ctrl = Plant3D(robot.copy()), Controller(robot)
    plant.reset(s0)
    ctrl.reset(s0)
    reach = Reach(robot, ctrl.config.velocity)
    reach.plan(windows, s0, v=0.0, cog=plan)
    dt, rows = ctrl.config.dt, []
    for k in range(round(t_end / dt)):
        t, s = k * dt, plant.state
        if moved is not None and k == round(moved[0] / dt):
            reach.replan(t, s, moved[1])
        cmd = Command(v=0.0)
        target = reach.command(t, s)
        target.apply(cmd, ctrl)
        tau = ctrl.step(s, cmd)
        plant.step(tau)
        if target.window >= 0:
            err = _ee(robot, plant.state, target.frame) - target.position
            rows.append((t, float(np.linalg.norm(err))))
    assert not ctrl.fallen
    return np.array(rows)


def _rms_after(rows: np.ndarray, t0: float) -> float:
    e = rows[rows[:, 0] >= t0, 1]
    return math.sqrt(float(np.mean(e * e)))


def test_the_panda_reaches_with_the_planned_cog_and_not_with_it_held(panda):
    """The issue's case: the Panda's end effector to (0.3, 0, 0.3) m in the vehicle frame.
    With the CoG held it stays about 0.6 m off (measured 624 mm RMS); with the Reach's
    planned CoG it is there (3.4 mm RMS over the last 2 s, measured)."""
    win = EEWindow(start=0.5, stop=8.0, frame="vehicle", ramp=2.0, point=(0.3, 0.0, 0.3))
    planned = _closed_loop(panda, win, 8.0, plan=True)
    held = _closed_loop(panda, win, 8.0, plan=False)
    assert _rms_after(planned, 6.0) < 6e-3
    assert _rms_after(held, 6.0) > 0.3


def test_a_target_moved_mid_reach_is_reached(panda):
    """A world point, moved 0.12 m at 3 s (replan): the end effector follows to the new one
    (7.0 mm RMS over the last 2 s, measured; the old one is 0.12 m away)."""
    first = EEWindow(start=0.5, stop=8.0, frame="world", ramp=2.0, point=(0.3, 0.0, 0.55))
    new = (0.35, 0.1, 0.6)
    moved = EEWindow(start=3.0, stop=8.0, frame="world", ramp=1.5, point=new)
    rows = _closed_loop(panda, first, 8.0, plan=True, moved=(3.0, moved))
    assert np.linalg.norm(np.subtract(new, first.point)) > 0.1
    assert _rms_after(rows, 6.0) < 12e-3


def test_replan_ends_the_current_window_and_blends_on_from_the_end_effector(panda):
    """After a replan at t the window t was in ends at t and the new one starts from where the
    end effector is, moving on at the old target's velocity (the windows' seam rule)."""
    s = _rest(panda, Q_PANDA)
    reach = Reach(panda)
    first = EEWindow(start=0.0, stop=4.0, frame="vehicle", ramp=2.0, point=(0.3, 0.0, 0.3))
    reach.plan(first, s, cog=False)
    before = reach.command(0.999, s)
    assert before.cog is None and np.linalg.norm(before.velocity) > 1e-3
    new = EEWindow(start=1.0, stop=4.0, frame="vehicle", ramp=1.0, point=(0.35, 0.1, 0.35))
    assert reach.replan(1.0, s, new) is None
    assert [w.stop for w in reach.windows] == [1.0, 4.0]
    after = reach.command(1.0, s)
    assert after.window == 1
    np.testing.assert_allclose(after.position, _ee(panda, s, "vehicle"), atol=1e-12)
    np.testing.assert_allclose(after.velocity, before.velocity, rtol=0.01)
    end = reach.command(3.5, s)
    np.testing.assert_allclose(end.position, new.point, atol=1e-12)


def test_a_world_target_is_seen_from_the_measured_base_and_the_plan_follows(panda):
    """The tick's vehicle-frame target is the world point seen from the measured base, and
    the planned CoG target with it; apply() writes the CoG rows the controller reads."""
    s = _rest(panda, Q_PANDA)
    reach = Reach(panda)
    p_world = (0.3, 0.05, 0.6)
    plan = reach.plan(EEWindow(start=0.0, stop=3.0, frame="world", ramp=1.0, point=p_world), s)
    assert plan is not None and plan.residual < 1e-8
    target = reach.command(2.0, s)
    np.testing.assert_allclose(target.position, p_world, atol=1e-12)
    np.testing.assert_allclose(target.vehicle, to_vehicle((0, 0, 0), panda.R, p_world))
    np.testing.assert_allclose(target.cog, plan.cog_at(2.0)[0], atol=1e-9)
    ctrl = Controller(panda)
    cmd = Command(v=0.0)
    target.apply(cmd, ctrl)
    assert (cmd.x_cog, cmd.y_cog, cmd.z_cog) == tuple(float(c) for c in target.cog)
    assert ctrl.ee_task.active


def test_a_trajectory_window_follows_its_trajectory():
    traj = Trajectory([0.0, 1.0, 2.0], [[0.3, 0.0, 0.3], [0.35, 0.0, 0.3], [0.35, 0.05, 0.3]])
    w = EEWindow(start=0.0, stop=2.0, frame="vehicle", ramp=0.0, trajectory=traj)
    p, v, a = w.target(1.5, np.zeros(3))
    np.testing.assert_allclose(p, (0.35, 0.025, 0.3))
    np.testing.assert_allclose(v, (0.0, 0.05, 0.0))
    np.testing.assert_allclose(a, np.zeros(3))  # linear: piecewise constant rates


def test_the_nominal_base_takes_numbers_and_trajectories():
    s = State(q0=0.0, q=np.zeros(1), dq=np.zeros(1))
    t, pose, _ = nominal_base(s, 4.0, STATION_KEEPING, 9.81, v=0.2, w=0.0)
    speed = np.diff(pose[:, 0]) / np.diff(t)  # the loop's own speed reference
    loop = VelocityLoop(STATION_KEEPING, t[1] - t[0], 9.81)
    loop.reset(0.0, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(speed, [loop.reference(0.2)[0] for _ in speed], atol=1e-12)
    assert speed[-1] == pytest.approx(0.2, abs=1e-3)
    assert np.max(np.diff(speed) / np.diff(t[1:])) <= STATION_KEEPING.max_accel + 1e-9
    _, pose_t, _ = nominal_base(s, 4.0, STATION_KEEPING, 9.81,
                                v=Trajectory([0.0, 10.0], [0.2, 0.2]))  # fmt: skip
    np.testing.assert_allclose(pose_t, pose, atol=1e-12)
    _, still, lean = nominal_base(s, 4.0, STATION_KEEPING, 9.81)  # pitch mode: the base stays
    assert np.all(still == 0.0) and np.all(lean == 0.0)


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"frame": "base"}, "frame: 'base' is not one of vehicle, world"),
        ({"stop": 0.5}, "stop: must be > start"),
        ({"ramp": -1.0}, "ramp: a duration >= 0"),
        ({"point": None}, "point: give exactly one of point, hold_start"),
        ({"hold_start": True}, "point: give exactly one of point, hold_start"),
    ],
)
def test_a_bad_window_is_refused_naming_the_field(kwargs, needle):
    spec = {"start": 1.0, "stop": 2.0, "frame": "world", "ramp": 0.5, "point": (0.3, 0, 0.5)}
    with pytest.raises(TwmmInputError, match=needle.replace("(", r"\(")):
        EEWindow(**{**spec, **kwargs})


def test_overlapping_windows_are_refused(panda):
    s = _rest(panda, Q_PANDA)
    a = EEWindow(start=0.0, stop=2.0, frame="world", ramp=0.5, point=(0.3, 0.0, 0.5))
    b = EEWindow(start=1.0, stop=3.0, frame="world", ramp=0.5, point=(0.3, 0.0, 0.5))
    with pytest.raises(TwmmInputError, match=r"windows\[1\].start: in time order"):
        Reach(panda).plan([a, b], s)
    with pytest.raises(TwmmInputError, match=r"windows\[0\].start: at or after 1.5 s"):
        Reach(panda).replan(1.5, s, a)


def test_a_cog_plan_longer_than_its_limit_is_refused_before_planning(panda):
    """The CoG plan is computed before the run, sample by sample: a span beyond PLAN_SPAN_MAX
    (a 4 h hold of a world point took minutes to plan) is an input error naming the windows;
    the end-effector targets alone (cog=False) are not planned ahead and are accepted."""
    s = _rest(panda, Q_PANDA)
    reach = Reach(panda)
    win = EEWindow(start=0.5, stop=PLAN_SPAN_MAX + 1.0, frame="vehicle", ramp=2.0,
                   point=(0.3, 0.0, 0.3))  # fmt: skip
    with pytest.raises(TwmmInputError, match=r"^windows: .* at most 120 s"):
        reach.plan(win, s)
    assert reach.plan(win, s, cog=False) is None
