"""The controlled 3D scenarios (issue 13, deliverable 5): the shipped built-ins run end to end
through ``twmm run NAME --html``, the figure-eight and the reach meet the issue's figures, and
bad keys of the controlled form exit 2 naming their key path."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import error_line

from twmm_wbc.sim.cli import main
from twmm_wbc.sim.run.control_policy import CONTROL_COLUMNS, EE_COLUMNS
from twmm_wbc.sim.run.logio import read_csv
from twmm_wbc.sim.scenario.controlled import EEWindow
from twmm_wbc.sim.scenario.parse import BUILTIN_3D, load_scenario
from twmm_wbc.sim.scenario.robots import load_robot3d

FAST = ("panda-pick", "v-step", "exp1-z1", "exp1-panda", "exp1-kinova", "exp1-ur5")
SLOW = (
    "turn",
    "reach-while-driving",
    "exp2-z1",
    "exp2-panda",
    "exp2-kinova",
    "exp2-ur5",
    "waypoints",
    "z1-turn-gripper",
)


def _run(tmp_path: Path, name: str) -> tuple[dict, dict, str]:
    out, html = tmp_path / "o", tmp_path / f"{name}.html"
    assert main(["run", name, "--out", str(out), "--html", str(html), "--no-plot"]) == 0
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "balanced", info["status"]
    assert info["policy"] == "3D whole-body controller"
    text = html.read_text()
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    cols = read_csv(out / "trajectory.csv")
    assert list(cols)[-len(CONTROL_COLUMNS) - (len(EE_COLUMNS) if "ee_err" in cols else 0):][
        : len(CONTROL_COLUMNS)] == list(CONTROL_COLUMNS)  # fmt: skip
    return info, cols, out.name


def _summary(capsys) -> str:
    return capsys.readouterr().out.strip().splitlines()[-1]


def test_the_builtins_are_listed_and_load():
    assert set(FAST + SLOW) == set(BUILTIN_3D)
    for name in BUILTIN_3D:
        sc = load_scenario(name)
        assert sc.kind == "3d" and sc.controlled, name


@pytest.mark.slow  # the shipped acceptance runs: 12 s simulated each, with the HTML
@pytest.mark.parametrize("name", FAST)
def test_a_shipped_scenario_runs_with_html(tmp_path, capsys, name):
    info, cols, _ = _run(tmp_path, name)
    m = info["metrics"]["control"]
    line = _summary(capsys)
    assert line.startswith(f"{name}: balanced;") and "max |q0 - q0_cmd|" in line
    # measured: exp1-z1 0.174 deg, 0.54 mm; exp1-panda 0.072 deg, 0.37 mm; exp1-kinova
    # 0.036 deg, 0.27 mm; exp1-ur5 0.073 deg, 0.28 mm (the issue's exp1 acceptance in 3D:
    # pitch within 1 deg, CoG within 3 mm RMS, every mounted arm)
    if name.startswith("exp1"):
        assert m["mode"] == "pitch" and m["pitch_err_max_deg"] < 1.0
        assert m["cog_err_rms_mm"] < 3.0
        assert np.ptp(cols["x_cog_cmd"]) == pytest.approx(0.048, rel=1e-3)
    elif name == "v-step":  # issue 21: from rest to 0.4 m/s, a speed that means speed
        # measured: peak 0.4006 m/s (0.2 %), within 5 % from 2.59 s (the step at 0.5 s), the
        # wheels' dip -0.129 m/s at 0.53 s
        v, t = cols["v"], cols["t"]
        assert v.max() < 1.1 * 0.4 and -0.15 < v.min() < 0.0, (v.max(), v.min())
        assert np.all(np.abs(v[t >= 3.5] - 0.4) < 0.05 * 0.4)
    else:  # panda-pick: down to the point and back, the CoG targets planned with the reach
        # measured: 1.69 mm and 0.53 mm RMS on the two points, CoG 0.52 mm, N 0.79 of static
        down, back = m["ee_windows"]
        assert down["err_rms_mm"] < 10.0 and back["err_rms_mm"] < 10.0, m
        assert m["cog_err_rms_mm"] < 3.0 and m["N_min_share_of_static"] > 0.2, m
        assert np.ptp(cols["x_cog_cmd"]) > 0.01  # the plan moved the CoG with the reach
        # issue 21: it ends settled (measured over the last second: |v| < 0.0061 m/s, the
        # pitch 0.053 deg off its equilibrium)
        robot = load_robot3d("panda")
        q_end = np.array([cols[f"q{i}"][-1] for i in range(1, robot.n_arm + 1)])
        q0_eq = robot.static_equilibrium_pitch(q_end)
        last = cols["t"] >= cols["t"][-1] - 1.0
        assert np.all(np.abs(cols["v"][last]) < 0.02), np.abs(cols["v"][last]).max()
        assert np.all(np.abs(cols["q0"][last] - q0_eq) < np.radians(0.3))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["exp2-z1", "exp2-panda", "exp2-kinova", "exp2-ur5"])
def test_exp2_on_the_mounted_arms(tmp_path, capsys, name):
    info, cols, _ = _run(tmp_path, name)
    m = info["metrics"]["control"]
    # measured: 0.176 deg (z1), 0.094 deg (panda), 0.107 deg (kinova), 0.101 deg (ur5)
    assert m["pitch_err_max_deg"] < 0.5
    assert np.ptp(cols["q0_cmd"]) == pytest.approx(np.radians(12.0), rel=1e-3)


@pytest.mark.slow
def test_turn_meets_the_figure_eight_figures(tmp_path, capsys):
    """Issue 13: heading-rate and speed error RMS < 0.05 after the first second, max
    |q0 - q0_cmd| < 1 deg, both normal forces above 20 % of static; the eight closes."""
    info, cols, _ = _run(tmp_path, "turn")
    m = info["metrics"]["control"]
    # measured: 0.0165 rad/s, 3.5e-5 m/s, 0.134 deg, 0.98 of static, CoG 0.084 mm RMS
    assert m["w_err_rms"] < 0.05, m
    assert m["v_err_rms"] < 0.05, m
    assert m["pitch_err_max_deg"] < 1.0, m
    assert m["N_min_share_of_static"] > 0.2, m
    assert m["cog_err_rms_mm"] < 3.0, m
    assert np.any(cols["w_cmd"] > 0.3) and np.any(cols["w_cmd"] < -0.3)  # both circles
    pose = info["metrics"]["final_pose"]
    assert abs(pose["x"]) < 0.1 and abs(pose["y"]) < 0.1  # back at the crossing
    assert "w err RMS" in _summary(capsys)


@pytest.mark.slow
def test_reach_while_driving_meets_the_issue_figures(tmp_path, capsys):
    """Issue 13: end effector < 2 cm RMS on the circle while driving, < 5 mm RMS on the
    world point from 1 s after the stop, the CoG task's targets held to < 3 mm RMS."""
    info, cols, _ = _run(tmp_path, "reach-while-driving")
    m = info["metrics"]["control"]
    circle, point = m["ee_windows"]
    assert circle["frame"] == "vehicle" and point["frame"] == "world"
    stop = 7.6667  # the speed command reaches 0
    assert point["settled"] == pytest.approx(stop + 1.0)
    # measured: CoG 2.58 mm, circle 5.6 mm, world point 3.48 mm RMS (ee_kp 2500, ee_kv 100)
    assert m["cog_err_rms_mm"] < 3.0, m
    assert circle["err_rms_mm"] < 20.0, m
    assert point["err_rms_mm"] < 5.0, m
    # the plan moves the CoG with the reach (the arm CoG cannot stay put): its targets span
    # centimetres
    assert np.ptp(cols["x_cog_cmd"]) > 0.05 and np.ptp(cols["z_cog_cmd"]) > 0.05
    pose = info["metrics"]["final_pose"]
    assert abs(pose["x"] - 2.0) < 0.02  # kept its station


@pytest.mark.slow
def test_waypoints_meets_the_issue_figures(tmp_path, capsys):
    """Issue 22: the z1 drives 4 waypoints with turns both ways, passes each within 0.1 m,
    stops within 0.05 m of the last, its pitch within 3 deg of equilibrium throughout."""
    info, cols, _ = _run(tmp_path, "waypoints")
    wp = info["metrics"]["control"]["waypoints"]
    # measured: 0.4, 3.1, 6.8, 7.2 mm; final 7.2 mm; 1.63 deg (at the start)
    assert len(wp["closest_mm"]) == 4 and max(wp["closest_mm"]) < 100.0, wp
    assert wp["final_mm"] < 50.0, wp
    assert wp["pitch_dev_max_deg"] < 3.0, wp
    assert np.any(cols["w_cmd"] > 0.3) and np.any(cols["w_cmd"] < -0.3)  # turned both ways
    assert abs(cols["v_cmd"][-1]) < 1e-4  # stopped (measured: 2.3e-6 m/s)
    assert "waypoints closest" in _summary(capsys)


@pytest.mark.slow
def test_z1_turn_gripper_meets_the_issue_figures(tmp_path, capsys):
    """Issue 22: the world point held to < 5 mm RMS and the gripper's orientation to < 2 deg
    RMS once each turn (45 deg, then 90 deg back) is over, the CoG to < 3 mm RMS; run.json,
    the CSV and the summary line report the orientation error."""
    info, cols, _ = _run(tmp_path, "z1-turn-gripper")
    m = info["metrics"]["control"]
    # measured: CoG 0.31 mm; 2.28 mm, 0.042 deg; 1.14 mm, 0.021 deg
    assert m["cog_err_rms_mm"] < 3.0, m
    for w in m["ee_windows"]:
        assert w["frame"] == "world"
        assert w["err_rms_mm"] < 5.0, w
        assert w["rot_err_rms_deg"] < 2.0 and w["rot_err_max_deg"] >= w["rot_err_rms_deg"], w
    # the CSV column, through the turns too (measured max 0.17 deg; that the gripper does
    # turn, from the plant's state: test_ee_task.py's acceptance)
    assert np.nanmax(cols["ee_rot_err"]) < np.radians(2.0)
    assert "deg from 2.5 s" in _summary(capsys)


def test_an_ee_window_slerps_its_orientation_with_the_positions_blend():
    """A window's orientation starts at the end effector's and turns to the window's by
    slerp with the position's smoothstep; its rates are the rotation's (finite differences)."""
    from twmm_wbc.control.rotations import exp_map, rotation_log, rpy_matrix

    goal = rpy_matrix(0.0, 1.5, 0.8)
    w = EEWindow(start=1.0, stop=5.0, frame="world", ramp=2.0, hold_start=True,
                 orientation=tuple(goal.ravel()))  # fmt: skip
    r0 = exp_map(np.array([0.0, 1.4, 0.1]))
    R, om, al = w.rotation(1.0, r0)
    np.testing.assert_allclose(R, r0, atol=1e-12)
    np.testing.assert_allclose(om, 0.0, atol=1e-12)
    np.testing.assert_allclose(w.rotation(3.0, r0)[0], goal, atol=1e-12)
    np.testing.assert_allclose(w.rotation(4.0, r0)[1], 0.0, atol=1e-12)
    h, t = 1e-5, 1.7
    Rm, R0, Rp = (w.rotation(t + d, r0)[0] for d in (-h, 0.0, h))
    wm, wp = np.empty(3), np.empty(3)
    rotation_log(R0 @ Rm.T, wm)
    rotation_log(Rp @ R0.T, wp)
    _, om, al = w.rotation(t, r0)
    np.testing.assert_allclose((wm + wp) / (2 * h), om, atol=1e-6)
    np.testing.assert_allclose((wp - wm) / h**2, al, atol=1e-3)


def test_an_ee_window_blends_in_and_traces_its_circle():
    """The target starts where the end effector is, with its velocity blended from 0, and is
    on the circle (through the start point) once the ramp is over."""
    w = EEWindow(start=1.0, stop=5.0, frame="vehicle", ramp=0.5, radius=0.1, frequency=0.5,
                 axes=(0, 2))  # fmt: skip
    p0 = np.array([0.3, 0.0, 0.5])
    p, v, _ = w.target(1.0, p0)
    assert np.allclose(p, p0) and np.allclose(v, 0.0)
    center = p0 - np.array([0.1, 0.0, 0.0])
    for t in (1.6, 2.3, 4.9):
        p, v, a = w.target(t, p0)
        assert np.linalg.norm(p - center) == pytest.approx(0.1)
        assert np.linalg.norm(v) == pytest.approx(0.1 * np.pi)
        assert np.allclose(a, -(np.pi**2) * (p - center))
    # derivatives of the blend, by finite differences
    h = 1e-6
    p1, v1, a1 = w.target(1.2, p0)
    p2, v2, _ = w.target(1.2 + h, p0)
    assert np.allclose((p2 - p1) / h, v1, atol=1e-5) and np.allclose((v2 - v1) / h, a1, atol=1e-4)


CONTROLLED = """robot = "{robot}"
duration = 0.05
[controller]
arm_task = "cog"
[commands]
v = 0.1
"""


@pytest.mark.parametrize(
    ("robot", "extra", "needle"),
    [
        (
            "z1",
            "tau_r = 0.5\n",
            "scenario.commands.tau_r: an open-loop torque (tau_r) and the "
            "3D controller (scenario.commands.v) cannot be mixed",
        ),
        ("z1", "q0 = 0.0\n", "scenario.commands.q0: pitch mode (q0) and velocity mode (v)"),
        ("z1", "w = 9.0\n", "scenario.commands.w: must be in [-6.283, 6.283] rad/s"),
        (
            "z1",
            'x_cog = { kind = "ramp", start = 0.0, stop = 1.0, to = 0.9 }\n',
            "scenario.commands.x_cog.to: must be in [-0.5, 0.5] m",
        ),
        (
            "paper",
            "y_cog = 0.01\n",
            "scenario.commands.y_cog: the CoG task of 'paper' has the rows x, z only",
        ),
        (
            "z1",
            '[[commands.ee]]\nframe = "robot"\npoint = [0.3, 0.0, 0.5]\n',
            "scenario.commands.ee[0].frame: 'robot' is not one of vehicle, world",
        ),
        (
            "z1",
            "[[commands.ee]]\npoint = [0.3, 0.0, 5.0]\n",
            "scenario.commands.ee[0].point[2]: must be in [-2, 2] m",
        ),
        (
            "z1",
            '[[commands.ee]]\ncircle = { radius = 0.0, frequency = 0.5, plane = "xz" }\n',
            "scenario.commands.ee[0].circle.radius: must be in (0, 0.5] m",
        ),
        (
            "z1",
            '[[commands.ee]]\ncircle = { radius = 0.1, frequency = 0.5, plane = "ab" }\n',
            "scenario.commands.ee[0].circle.plane: 'ab' is not one of",
        ),
        (
            "z1",
            '[[commands.ee]]\nstop = 0.03\npoint = "start"\n[[commands.ee]]\nstart = 0.02\n'
            'point = "start"\n',
            "scenario.commands.ee[1].start: the windows must be in time order and not overlap",
        ),
        (
            "z1",
            '[[commands.ee]]\npoint = "start"\nrpy_deg = [0, 90, 0]\nquat = [1, 0, 0, 0]\n',
            "scenario.commands.ee[0]: give one of rpy_deg = [roll, pitch, yaw] and quat",
        ),
        (
            "z1",
            '[[commands.ee]]\npoint = "start"\nrpy_deg = [0, 90]\n',
            "scenario.commands.ee[0].rpy_deg: expected [roll, pitch, yaw] in degrees",
        ),
        (
            "z1",
            '[[commands.ee]]\npoint = "start"\nquat = [0, 0, 0, 0]\n',
            "scenario.commands.ee[0].quat: a quaternion [w, x, y, z] must not be zero",
        ),
        (
            "z1",
            "[[commands.ee]]\npoint = [0.3, 0.0, 0.5]\nhold = 1\n",
            "scenario.commands.ee[0]: unknown key 'hold'",
        ),
    ],
)
def test_bad_keys_of_the_controlled_form_exit_2(tmp_path, capsys, robot, extra, needle):
    (tmp_path / "bad.toml").write_text(CONTROLLED.format(robot=robot) + extra)
    assert main(["run", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "o")]) == 2
    assert needle in error_line(capsys)
    assert [p.name for p in tmp_path.iterdir()] == ["bad.toml"]


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("arm_task", '"qp"', "scenario.controller.arm_task: 'qp' is not one of cog, hold, cog-qp"),
        (
            "balancer",
            '"mpc"',
            "scenario.controller.balancer: 'mpc' is not one of backstepping, pd, lqr",
        ),
        ("coupling", "1", "scenario.controller.coupling: 1 is not one of vdip, model"),
        (
            "qp_backend",
            '"gurobi"',
            "scenario.controller.qp_backend: 'gurobi' is not one of osqp, daqp, proxqp",
        ),
        ("gains", "1", "scenario.controller: unknown key 'gains'; allowed: arm_task, arm_torque"),
    ],
)
def test_bad_controller_keys_exit_2(tmp_path, capsys, key, value, needle):
    text = f'robot = "z1"\nduration = 0.05\n[controller]\n{key} = {value}\n'
    (tmp_path / "bad.toml").write_text(text)
    assert main(["run", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "o")]) == 2
    assert needle in error_line(capsys)
    assert [p.name for p in tmp_path.iterdir()] == ["bad.toml"]


PLANNED = """robot = "z1"
duration = 0.05
[initial]
q_deg = [0.0, 140.0, -100.0, 20.0, 0.0, 0.0]
[controller]
cog_targets = "plan"
[commands]
v = 0.0
"""


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (
            "",
            'scenario.controller.cog_targets: "plan" plans the CoG along [[commands.ee]] '
            "windows; the scenario has none",
        ),
        (
            'x_cog = 0.01\n[[commands.ee]]\npoint = "start"\n',
            'scenario.commands.x_cog: with cog_targets = "plan" the CoG targets come from the '
            "plan; drop it",
        ),
        (
            '[[commands.ee]]\nframe = "vehicle"\npoint = [0.35, 0.0, 0.3]\n',
            "plan_reach: at t = 0.000 s the end effector cannot reach [0.35, 0.0, 0.3] m while "
            "balanced",
        ),
    ],
)
def test_a_plan_that_cannot_be_made_exits_2(tmp_path, capsys, extra, needle):
    """cog_targets = "plan" needs end-effector windows and no CoG commands, and a target
    the arm cannot reach while balanced is refused before the run, leaving no output."""
    (tmp_path / "bad.toml").write_text(PLANNED + extra)
    assert main(["run", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "o")]) == 2
    assert needle in error_line(capsys)
    assert [p.name for p in tmp_path.iterdir()] == ["bad.toml"]


def test_a_window_after_a_moving_one_starts_as_smoothly_as_it_moves():
    """The seam between a circle and the next window: position, velocity and acceleration
    continue (the circle's motion faded out over the new window's ramp)."""
    circle = EEWindow(start=0.0, stop=1.3, frame="vehicle", ramp=0.5, radius=0.1,
                      frequency=0.5, axes=(0, 2))  # fmt: skip
    point = EEWindow(start=1.3, stop=5.0, frame="vehicle", ramp=1.0, point=(0.3, 0.0, 0.4))
    p0 = np.array([0.35, 0.0, 0.6])
    end = circle.target(1.3, p0)
    got = point.target(1.3, end[0], end[1], end[2])
    for a, b in zip(end, got, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)
    h = 1e-6  # and the blend's derivatives are its own
    p1, v1, a1 = point.target(1.6, *end)
    p2, v2, _ = point.target(1.6 + h, *end)
    assert np.allclose((p2 - p1) / h, v1, atol=1e-5) and np.allclose((v2 - v1) / h, a1, atol=1e-4)
    np.testing.assert_allclose(point.target(2.3, *end)[0], (0.3, 0.0, 0.4))  # arrived


def test_a_3d_target_is_measured_from_what_its_about_says():
    """ControlPolicy3D: about = "start" adds the CoG at t = 0 (the old 3D meaning, the same
    floats), "origin" is the value itself, q0 about = "equilibrium" / "start" adds the
    initial posture's static-equilibrium pitch / the initial pitch."""
    import math

    from twmm_wbc.robot.state import State
    from twmm_wbc.sim.run.control_policy import ControlPolicy3D
    from twmm_wbc.sim.scenario.parse import parse_scenario

    def command(cmds: dict, t: float = 1.0):
        sc = parse_scenario(
            {
                "robot": "z1",
                "controller": {"arm_task": "cog"},
                "commands": cmds,
                "initial": {"q0_deg": 1.0, "q_deg": [0.0, 85.0, -82.5, 0, 0, 0]},
            }
        )
        robot = load_robot3d("z1")
        pol = ControlPolicy3D(sc.control, robot, sc.dt, sc.fall_limit)
        init = sc.initial
        state = State(q0=init["q0"], q=np.array(init["q"]), dq=np.zeros(robot.n_arm))
        pol._reset(state)
        return pol._command(t), pol

    x = {"kind": "constant", "value": 0.01}
    cmd, pol = command(
        {
            "q0": {**x, "unit": "deg", "about": "equilibrium"},
            "x_cog": {**x, "about": "start"},
            "z_cog": {**x, "about": "origin"},
        }
    )
    assert cmd.x_cog == float(0.01 + pol.cog0[0])  # bit for bit the pre-0.3 offset form
    assert cmd.z_cog == 0.01
    assert cmd.q0 == math.radians(0.01) + pol.q0_eq
    cmd, pol = command({"q0": {**x, "unit": "deg", "about": "start"}})
    assert cmd.q0 == math.radians(0.01) + math.radians(1.0)
