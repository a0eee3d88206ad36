"""``twmm model``: its text and JSON output, and exit status 2 on a bad URDF or posture."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from cli_helpers import error_line, numeric_strings

from twmm_wbc import load_robot, make_urdf
from twmm_wbc.sim.cli import STATIC_PITCH_LABEL, main
from twmm_wbc.sim.plant.sagittal_model import sagittal_model

TABLE4 = np.radians([-30.0, 88.0, 55.0])


def _field(out: str, label: str) -> str:
    """The text after ``label:`` on its line of the ``twmm model`` output."""
    m = re.search(rf"^{re.escape(label)}:\s*(.+)$", out, re.MULTILINE)
    assert m, f"no line {label!r} in:\n{out}"
    return m.group(1)


def test_model_prints_mass_cog_and_static_pitch(capsys):
    assert main(["model"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert _field(out, "total mass") == "11.35 kg"
    robot = sagittal_model(load_robot())
    pitch = _field(out, STATIC_PITCH_LABEL)
    m = re.fullmatch(r"(-?\d+\.\d+) deg", pitch)
    assert m, pitch
    expected = math.degrees(robot.static_equilibrium_pitch(TABLE4))
    assert float(m.group(1)) == pytest.approx(expected, abs=1e-4)
    # the parameter table: aligned rows, ending in the total mass
    assert re.search(r"^wheel radius R\s+0\.2\s+m$", out, re.MULTILINE)
    assert re.search(r"^total mass\s+11\.35\s+kg$", out, re.MULTILINE)
    # the arm CoG of the Table 4 posture is 15 mm behind joint 1
    arm = _field(out, "arm CoG (vehicle frame x_cog, z_cog)")
    x = float(re.match(r"x = (-?[\d.]+) mm", arm).group(1))
    assert x == pytest.approx(-15.0, abs=0.05)


def test_model_json(capsys):
    assert main(["model", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    robot = sagittal_model(load_robot())
    assert rep["total_mass_kg"] == pytest.approx(11.35)
    assert rep["n_arm"] == 3
    assert rep["posture"]["q_arm_deg"] == [-30.0, 88.0, 55.0]
    sp = rep["static_equilibrium_pitch"]
    assert sp["label"] == STATIC_PITCH_LABEL
    assert sp["rad"] == pytest.approx(robot.static_equilibrium_pitch(TABLE4), abs=1e-12)
    qr = np.concatenate(([0.0, 0.0], TABLE4))
    com = robot.total_com(qr)
    assert rep["com_world_mm"]["x"] == pytest.approx(1e3 * com[0])
    assert rep["com_world_mm"]["z"] == pytest.approx(1e3 * com[2])
    cog = robot.arm_cog(qr, np.zeros(robot.n)).pos
    assert rep["arm_cog_mm"]["x_cog"] == pytest.approx(1e3 * cog[0])
    assert rep["arm_cog_mm"]["z_cog"] == pytest.approx(1e3 * cog[1])
    assert {"name": "total mass", "value": pytest.approx(11.35), "unit": "kg"} in rep["parameters"]
    assert {"name": "joint 2 effort limit", "value": 6.0, "unit": "N m"} in rep["parameters"]
    assert numeric_strings(rep) == []  # numbers as numbers, everywhere


def test_model_posture_option(capsys):
    assert main(["model", "--json", "--posture", "-10,20,30"]) == 0
    rep = json.loads(capsys.readouterr().out)
    expected = sagittal_model(load_robot()).static_equilibrium_pitch(
        np.radians([-10.0, 20.0, 30.0])
    )
    assert rep["static_equilibrium_pitch"]["rad"] == pytest.approx(expected, abs=1e-12)
    assert rep["posture"]["source"] == "--posture"


def test_model_other_arm_defaults_to_zeros(tmp_path, capsys):
    from twmm_wbc import RobotParams

    path = tmp_path / "arm5.urdf"
    path.write_text(make_urdf(RobotParams.with_arm(5)))
    assert main(["model", "--json", "--urdf", str(path)]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["n_arm"] == 5
    assert rep["posture"]["q_arm_deg"] == [0.0] * 5
    assert rep["static_equilibrium_pitch"]["rad"] == pytest.approx(0.0, abs=1e-12)


def test_missing_urdf_exits_2_and_names_the_path(capsys):
    assert main(["model", "--urdf", "/nonexistent.urdf"]) == 2
    assert "/nonexistent.urdf" in error_line(capsys)


def test_malformed_urdf_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='body'>")  # truncated XML
    assert main(["model", "--urdf", str(bad)]) == 2
    assert str(bad) in error_line(capsys)


def test_urdf_without_wheels_exits_2(tmp_path, capsys):
    bad = tmp_path / "nowheels.urdf"
    bad.write_text("<robot name='x'><link name='body'/></robot>")
    assert main(["model", "--urdf", str(bad)]) == 2
    assert "left_wheel_joint" in error_line(capsys)


@pytest.mark.parametrize(
    ("posture", "needle"),
    [
        ("1,2", "3 arm joints"),
        ("1,2,3,4", "3 arm joints"),
        ("0,nan,0", "finite"),
        ("0,inf,0", "finite"),
        ("0,abc,0", "'abc'"),
        ("0,200,0", "limits"),
    ],
)
def test_bad_posture_exits_2(posture, needle, capsys):
    assert main(["model", "--posture", posture]) == 2
    assert needle in error_line(capsys)


# ------------------------------------------------------------------ twmm model --robot (3D)
ROBOTS_3D = ("paper", "z1", "kinova", "panda", "ur5")


@pytest.mark.parametrize("name", ROBOTS_3D)
def test_model_robot_prints_the_3d_table(name, capsys):
    from twmm_wbc.sim.scenario.robots import load_robot3d

    assert main(["model", "--robot", name]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    robot = load_robot3d(name)
    assert out.startswith(f"robot: {name} (")
    assert _field(out, "total mass") == f"{robot.total_mass:.4g} kg"
    assert _field(out, "wheel torque limit (each)") == f"{robot.wheel_effort[0]:g} N m"
    # one row per arm joint, with its name and effort limit
    for i, (jn, effort) in enumerate(zip(robot.arm_joint_names, robot.arm_effort, strict=True)):
        assert re.search(rf"^q{i + 1}\s+{re.escape(jn)}\s+\[.*\]\s+{effort:g}\s", out, re.M), jn
    assert re.search(r"^wheel radius R\s+" + f"{robot.R:g}" + r"\s+m$", out, re.MULTILINE)
    pitch = float(_field(out, STATIC_PITCH_LABEL).removesuffix(" deg"))
    q = np.clip(0.0, robot.lower, robot.upper)
    assert pitch == pytest.approx(math.degrees(robot.static_equilibrium_pitch(q)), abs=1e-4)


@pytest.mark.parametrize("name", ROBOTS_3D)
def test_model_robot_json(name, capsys):
    from twmm_wbc.robot.mount import lean_recovery_torque
    from twmm_wbc.robot.presets import load_preset
    from twmm_wbc.sim.scenario.robots import load_robot3d

    assert main(["model", "--robot", name, "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    robot = load_robot3d(name)
    assert rep["robot"] == name and rep["n_arm"] == robot.n_arm
    assert [j["name"] for j in rep["arm_joints"]] == robot.arm_joint_names
    assert rep["total_mass_kg"] == pytest.approx(robot.total_mass)
    lean = lean_recovery_torque(robot)
    assert rep["lean_recovery_torque_Nm"] == pytest.approx(lean)
    if name != "paper":  # the presets' limit is the sizing rule's
        assert rep["sizing_rule_applies"]
        assert rep["wheel_torque_limit_Nm"] == math.ceil(1.5 * lean) == rep[
            "sized_wheel_torque_limit_Nm"]  # fmt: skip
        assert any(p["name"] == "body box (x, y, z)" for p in rep["base"])
    else:
        assert not rep["sizing_rule_applies"] and rep["wheel_torque_limit_Nm"] == 5.0
    c = np.zeros(robot.nc)
    c[6:] = np.radians(rep["posture"]["q_arm_deg"])
    com = robot.total_com_vehicle(c)
    assert [rep["com_vehicle_mm"][k] for k in "xyz"] == pytest.approx(1e3 * com)
    assert numeric_strings(rep) == []  # numbers as numbers, everywhere
    base = {p["name"]: p["value"] for p in rep["base"]}
    assert base["wheel radius R"] == pytest.approx(robot.R)
    if name != "paper":
        assert base["body box (x, y, z)"] == list(load_preset(name).base.body_size)


def test_model_robot_posture(capsys):
    from twmm_wbc.sim.scenario.robots import load_robot3d

    posture = [10.0, 40.0, -60.0, 0.0, 20.0, 0.0]
    assert main(["model", "--robot", "z1", "--json", "--posture", ",".join(map(str, posture))]) == 0
    rep = json.loads(capsys.readouterr().out)
    expected = load_robot3d("z1").static_equilibrium_pitch(np.radians(posture))
    assert rep["static_equilibrium_pitch"]["rad"] == pytest.approx(expected, abs=1e-12)
    assert rep["posture"]["source"] == "--posture"


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--robot", "wall-e"], "--robot: 'wall-e' is not one of paper, kinova, panda, ur5, z1"),
        (["--robot", "z1", "--posture", "1,2,3"], "--posture: the robot 'z1' has 6 arm joints"),
        (["--robot", "z1", "--posture", "0,0,0,0,0,170"], "q6 = 170 deg is outside"),
        (
            ["--robot", "z1", "--urdf", "twmm_wbc/robot/data/twmm.urdf"],
            "--robot: give --robot NAME or --urdf",
        ),
    ],
)
def test_model_robot_bad_input_exits_2(argv, needle, capsys):
    assert main(["model", *argv]) == 2
    assert needle in error_line(capsys)


def test_model_robot_takes_a_preset_file_of_ones_own(tmp_path, capsys):
    """``--robot FILE.toml``: a user's preset (here the z1's with a heavier body) gets the same
    table, named after the file, with its own base."""
    from twmm_wbc.robot.presets import _presets_dir

    text = (_presets_dir() / "z1.toml").read_text().replace("body_mass = 8.0", "body_mass = 9.5")
    (tmp_path / "heavy_z1.toml").write_text(text)
    assert main(["model", "--robot", str(tmp_path / "heavy_z1.toml"), "--json"]) == 0
    mine = json.loads(capsys.readouterr().out)
    assert main(["model", "--robot", "z1", "--json"]) == 0
    shipped = json.loads(capsys.readouterr().out)
    assert mine["robot"].endswith("heavy_z1.toml") and mine["n_arm"] == shipped["n_arm"] == 6
    assert mine["base"][0] == {"name": "body mass", "value": 9.5, "unit": "kg"}
    assert shipped["base"][0]["value"] == 8.0
    assert mine["body_mass_kg"] == pytest.approx(shipped["body_mass_kg"] + 1.5)
    assert main(["model", "--robot", str(tmp_path / "none.toml")]) == 2
    assert "--robot: the preset file" in error_line(capsys)
