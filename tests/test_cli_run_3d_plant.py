"""``twmm run`` (``sim/cli/run.py``, one run job for every robot) of scenarios on a 3D plant
(issue 12): outputs, statuses, exit status 2 on bad keys; the controller flags on them
(``sim/cli/common.py``: ``apply_controller_flags``). In the default suite (``test_cli_run.py``,
the sagittal plant's, is slow)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import error_line, interrupt, kept_live_view, numeric_strings

from twmm_wbc.sim.cli import main
from twmm_wbc.sim.run.logio import read_csv
from twmm_wbc.sim.run.policy import log_columns3d

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "scenarios"
#: a preset file of the user's own (the shipped Z1's)
USER_PRESET = Path(__file__).resolve().parent / "data" / "user-preset-z1.toml"


def test_the_open_loop_turn_writes_its_outputs(tmp_path, capsys):
    out, html = tmp_path / "o", tmp_path / "turn.html"
    scenario = EXAMPLES / "z1-open-loop-turn.toml"
    assert main(["run", str(scenario), "--out", str(out), "--html", str(html)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["figure.png", "run.json", "trajectory.csv"]
    assert (out / "figure.png").read_bytes()[:4] == b"\x89PNG"
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header == log_columns3d(6)
    for name in ("y", "psi", "theta_r", "theta_l", "dpsi", "tau_r", "tau_l", "N_r", "N_l",
                 "Fx_r", "Fy_l", "contact", "q6", "tau6"):  # fmt: skip
        assert name in header
    cols = read_csv(out / "trajectory.csv")
    assert all(np.all(np.isfinite(v)) for v in cols.values())
    straight = cols["t"] < 1.0  # zero wheel torques: rolling straight at constant speed
    assert np.allclose(cols["v"][straight], 0.5, atol=1e-6)
    info = json.loads((out / "run.json").read_text())
    weight = 15.220969829999998 * 9.81
    assert np.allclose((cols["N_r"] + cols["N_l"])[straight], weight, rtol=1e-6)
    assert cols["psi"][-1] > 0.5  # then it turned left
    assert info["status"] == "balanced" and info["robot"] == "z1" and info["mu"] == 0.8
    assert info["rows"] == len(cols["t"]) == 2201 and "pin" in info["versions"]
    assert info["metrics"]["path_length_m"] == pytest.approx(
        np.sum(np.hypot(np.diff(cols["x"]), np.diff(cols["y"]))), rel=1e-9)  # fmt: skip
    # the displacement along the start heading (psi = 0 here): the planar robot's meaning
    assert info["metrics"]["base_travel_m"] == pytest.approx(cols["x"][-1] - cols["x"][0])
    assert info["metrics"]["base_travel_m"] < info["metrics"]["path_length_m"]  # it turned
    text = html.read_text()
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith("z1-open-loop-turn: balanced; max |q0| ")
    assert line.endswith(f"-> {out}")


@pytest.mark.parametrize(
    ("example", "status", "head"),
    [
        ("z1-fast-turn-lift-off", "lift-off", "LIFT-OFF of the left wheel at 0."),
        ("z1-low-mu-slip", "slip", "SLIP of the left wheel at 1.000 s"),
    ],
)
def test_slip_and_lift_off_end_the_run_like_a_fall(tmp_path, capsys, example, status, head):
    out = tmp_path / "o"
    assert main(["run", str(EXAMPLES / f"{example}.toml"), "--out", str(out), "--no-plot"]) == 0
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == status and info["wheel"] == "left"
    assert info["contact_event"]["status"] == status
    assert info["contact_event"]["t"] == pytest.approx(info["t_end"])
    cols = read_csv(out / "trajectory.csv")
    assert all(np.all(np.isfinite(v)) for v in cols.values())
    assert cols["t"][-1] == pytest.approx(info["t_end"]) and cols["t"][-1] < 2.0
    assert cols["contact"][-1] == {"slip": 1, "lift-off": 2}[status]
    assert np.all(cols["contact"][:-1] == 0)
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith(f"{example}: {head}"), line


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ('robot = "r2d2"\n', "scenario.robot: 'r2d2' is not one of paper, kinova, panda, ur5, z1"),
        (
            'robot = "z1"\n[initial]\nq_deg = [0.0, 0.0]\n',
            "scenario.initial.q_deg: expected a list",
        ),
        ('robot = "z1"\n[plant]\nmu = 0.0\n', "scenario.plant.mu: must be in (0, 2] N/N"),
        ('robot = "z1"\n[commands]\ntau_x = 1.0\n', "scenario.commands: unknown key 'tau_x'"),
    ],
)
def test_bad_3d_scenarios_exit_2_and_leave_nothing(tmp_path, capsys, text, needle):
    (tmp_path / "bad.toml").write_text(text)
    out = tmp_path / "o"
    assert main(["run", str(tmp_path / "bad.toml"), "--out", str(out)]) == 2
    assert needle in error_line(capsys)
    assert [p.name for p in tmp_path.iterdir()] == ["bad.toml"]


def test_controller_flags_and_compare_refuse_an_open_loop_3d_scenario(tmp_path, capsys):
    scenario = str(EXAMPLES / "z1-low-mu-slip.toml")
    assert main(["run", scenario, "--balancer", "lqr", "--out", str(tmp_path / "o")]) == 2
    assert (
        "--balancer: sets the controller; this 3D scenario is an open-loop torque schedule"
    ) in error_line(capsys)
    assert main(["compare", scenario, "--out", str(tmp_path / "c")]) == 2
    assert "twmm compare compares controllers" in error_line(capsys)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("given", "recorded"), [(None, 30.0), (25.5, 25.5)])
def test_a_controlled_3d_run_json_records_gains_units_and_the_fall_limit(tmp_path, given, recorded):
    """A controlled 3D run's run.json: its [controller] choices and every gain of the
    configuration that ran, the fall limit in the degrees given (30.0, not the radians'
    29.999999999999996), each column's unit, numbers as numbers."""
    text = 'robot = "z1"\nduration = 0.05\n[commands]\nv = 0.0\n'
    if given is not None:
        text += f"[controller]\nfall_limit_deg = {given}\n"
    (tmp_path / "s.toml").write_text(text)
    out = tmp_path / "o"
    assert main(["run", str(tmp_path / "s.toml"), "--out", str(out), "--no-plot"]) == 0
    info = json.loads((out / "run.json").read_text())
    assert info["fall_limit_deg"] == recorded
    c = info["controller"]
    assert c["arm_task"] == "cog" and c["cog_targets"] == "hold" and c["cog_rows"] == "auto"
    assert c["balance"]["lam"] > 0 and c["cog"]["kp"] == 225.0 and c["arm_kp"] == 225.0
    assert c["fall_limit"] == pytest.approx(math.radians(recorded), rel=1e-15)
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header == info["columns"] and list(info["units"]) == header
    assert None not in info["units"].values() and info["units"]["N_r"] == "N"
    assert "command_line" in info and "numba" in info["versions"]
    assert numeric_strings(info) == []


def test_a_3d_run_says_when_numba_compiles(tmp_path, capsys, monkeypatch):
    """The 3D run goes through the compile notice with the 3D estimate: a compile seen in the
    run (numba's event, stood in for here: a cold cache takes minutes) is said once on stderr;
    with the kernels cached (the real event, none raised) nothing is said."""
    import contextlib

    from twmm_wbc.sim.cli import common

    scenario = tmp_path / "short.toml"
    scenario.write_text('name = "short"\nrobot = "z1"\nduration = 0.05\n')
    assert main(["run", str(scenario), "--out", str(tmp_path / "warm"), "--no-plot"]) == 0
    assert "compiling" not in capsys.readouterr().err

    @contextlib.contextmanager
    def one_compile(on_start, on_end):
        on_start()
        on_end()
        yield

    monkeypatch.setattr(common, "watch_compiles", one_compile)
    assert main(["run", str(scenario), "--out", str(tmp_path / "cold"), "--no-plot"]) == 0
    err = capsys.readouterr().err
    assert err.count("compiling the numba kernels") == 1, err
    assert f"short: compiling the numba kernels, {common.COMPILE_TIME_3D}" in err


def test_a_kept_live_view_shows_the_arm_in_a_real_browser(tmp_path):
    """``twmm run <z1 scenario> --meshcat --wait inf``: after the run the server is kept, and
    its page, opened in headless chromium, holds the Z1's example-robot-data meshes in its
    scene tree; Ctrl-C then ends twmm with status 0."""
    from meshcat_helpers import live_scene_names

    from twmm_wbc.sim.scenario.robots import load_robot3d
    from twmm_wbc.sim.view.arm_meshes import arm_meshes

    (tmp_path / "sc.toml").write_text('name = "sc"\nrobot = "z1"\nduration = 0.2\n')
    with kept_live_view(tmp_path, "sc.toml") as (proc, url, _):
        meshes = {m.name for m in arm_meshes(load_robot3d("z1"))}
        names = live_scene_names(url, tmp_path, meshes)
        assert len(meshes) == 9 and meshes <= names, sorted(names)
        out, err = interrupt(proc)
    assert proc.returncode == 0, err
    assert out.startswith("sc: ")


def _flags(**given) -> argparse.Namespace:
    from twmm_wbc.sim.cli.common import OPTIONS

    return argparse.Namespace(**({n: None for n in (*OPTIONS, "qp_fast")} | given))


def test_the_shared_controller_flags_set_a_3d_scenarios_controller():
    """--arm-task, --coupling, --arm-torque, --qp-backend mean for a controlled 3D scenario
    what its [controller] keys of the same name do (the file's other keys kept)."""
    from twmm_wbc.sim.cli.common import apply_controller_flags
    from twmm_wbc.sim.scenario.parse import load_scenario

    sc = load_scenario("exp1-z1")
    assert sc.control.settings["arm_task"] == "cog" and sc.control.settings["coupling"] == "vdip"
    assert apply_controller_flags(_flags(), sc) is sc
    out = apply_controller_flags(_flags(arm_task="cog-qp", coupling="model", arm_torque="dob",
                                        qp_backend="daqp"), sc)  # fmt: skip
    s = out.control.settings
    assert (s["arm_task"], s["coupling"], s["arm_torque"], s["qp_backend"]) == (
        "cog-qp", "model", "dob", "daqp")  # fmt: skip
    assert out.control.config(out.dt, out.fall_limit).arm_task == "cog-qp"
    assert out.control.cog == sc.control.cog and out.duration == sc.duration


def test_the_estimator_flag_sets_a_3d_scenarios_estimator():
    """--estimator (refused for 3D before issue 21) sets [controller] estimator: "none" gives
    a controller without one, "payload-rls" names it; the file's default is "auto"."""
    from twmm_wbc.sim.cli.common import apply_controller_flags
    from twmm_wbc.sim.scenario.parse import load_scenario

    sc = load_scenario("exp1-z1")
    assert sc.control.settings["estimator"] == "auto"
    assert sc.control.config(sc.dt, sc.fall_limit).estimator == "auto"
    off = apply_controller_flags(_flags(estimator="none"), sc)
    assert off.control.config(off.dt, off.fall_limit).estimator is None
    named = apply_controller_flags(_flags(estimator="payload-rls"), sc)
    assert named.control.config(named.dt, named.fall_limit).estimator == "payload-rls"


@pytest.mark.parametrize(
    ("scenario", "given", "needle"),
    [
        ("exp1-z1", {"coupling": "nope"}, "--coupling: 'nope' is not one of vdip, model"),
        ("exp1-z1", {"balancer": "mpc"}, "--balancer: 'mpc' is not one of backstepping, pd, lqr"),
        ("exp1-z1", {"qp_fast": False}, "--qp-fast / --no-qp-fast: sets the planar controller"),
        (
            "exp1-z1",
            {"estimator": "rls"},
            "--estimator: 'rls' is not one of auto, none, payload-rls",
        ),
        (
            str(EXAMPLES / "z1-low-mu-slip.toml"),
            {"arm_task": "cog"},
            "--arm-task: sets the controller; this 3D scenario is an open-loop torque schedule",
        ),
    ],
)
def test_a_flag_the_3d_controller_lacks_is_refused_naming_it(scenario, given, needle):
    from twmm_wbc.errors import TwmmInputError
    from twmm_wbc.sim.cli.common import apply_controller_flags
    from twmm_wbc.sim.scenario.parse import load_scenario

    with pytest.raises(TwmmInputError) as info:
        apply_controller_flags(_flags(**given), load_scenario(scenario))
    assert str(info.value).startswith(needle.split(":")[0]) and needle in str(info.value)


def test_a_bad_flag_on_a_3d_run_exits_2_before_anything_is_written(tmp_path, capsys):
    assert main(["run", "exp1-z1", "--coupling", "nope", "--out", str(tmp_path / "o")]) == 2
    assert error_line(capsys).startswith("twmm: error: --coupling: 'nope' is not one of")
    assert list(tmp_path.iterdir()) == []


def test_a_kinova_file_without_q_deg_runs_from_its_ready_posture(tmp_path, capsys):
    """Issue 21 item 6: the loader's own default posture used to be refused."""
    (tmp_path / "k.toml").write_text('robot = "kinova"\nduration = 0.2\n[commands]\nv = 0.0\n')
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "k.toml"), "--out", str(out), "--no-plot"]) == 0
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "balanced" and info["robot"] == "kinova"
    assert info["metrics"]["control"]["pitch_err_max_deg"] < 0.5  # it balances from there


EXP2_Z1_SHORT = """
name = "exp2-z1-short"
robot = "z1"
duration = 1.5
[initial]
q0_deg = "equilibrium"
q_deg = [0.0, 85.0, -82.5, 0.0, 0.0, 0.0]
[controller]
arm_task = "hold"
[commands]
q0 = { kind = "sine", amplitude = 2.0, unit = "deg", frequency = 0.5, about = "equilibrium" }
"""


@pytest.mark.parametrize("balancer", ["pd", "lqr"])
def test_balancer_flag_runs_the_3d_controller_with_that_balancer(tmp_path, capsys, balancer):
    path = tmp_path / "exp2-z1-short.toml"
    path.write_text(EXP2_Z1_SHORT)
    out = tmp_path / "o"
    assert main(["run", str(path), "--balancer", balancer, "--out", str(out)]) == 0
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "balanced" and info["controller"]["balancer"] == balancer
    assert info["metrics"]["control"]["pitch_err_max_deg"] < 3.0
    assert "exp2-z1-short: balanced" in capsys.readouterr().out


def test_balancer_key_of_a_3d_scenario_file(tmp_path, capsys):
    path = tmp_path / "exp2-z1-short.toml"
    path.write_text(
        EXP2_Z1_SHORT.replace('arm_task = "hold"', 'arm_task = "hold"\nbalancer = "lqr"')
    )
    out = tmp_path / "o"
    assert main(["run", str(path), "--out", str(out)]) == 0
    assert json.loads((out / "run.json").read_text())["controller"]["balancer"] == "lqr"


def test_arm_task_flag_is_accepted_for_panda_pick():
    """``twmm run panda-pick --arm-task cog-qp``: the scenario with the QP task (and the default
    backend), and a controller that builds it."""
    from twmm_wbc.control.cog_qp import SpatialQPCoGTask, default_qp_backend
    from twmm_wbc.control.controller import Controller
    from twmm_wbc.sim.cli.common import apply_controller_flags
    from twmm_wbc.sim.scenario.parse import load_scenario
    from twmm_wbc.sim.scenario.robots import load_robot3d

    sc = load_scenario("panda-pick")
    flagged = apply_controller_flags(_flags(arm_task="cog-qp"), sc)
    assert flagged.control.settings["arm_task"] == "cog-qp"
    assert flagged.control.settings["qp_backend"] == default_qp_backend()
    assert flagged.control.settings["cog_targets"] == "plan"  # the rest as the file says
    assert flagged.control.ee == sc.control.ee
    ctrl = Controller(load_robot3d("panda"), flagged.control.config(sc.dt, sc.fall_limit))
    assert isinstance(ctrl.arm_task, SpatialQPCoGTask)


COG_Z1 = (
    'name = "cog-z1"\nrobot = "z1"\nduration = 0.05\n[commands]\n'
    'x_cog = { kind = "constant", value = 0.01, about = "start" }\n'
)


@pytest.mark.parametrize(
    ("text", "flags", "needle"),
    [
        (EXP2_Z1_SHORT, ["--balancer", "mpc"],
         "--balancer: 'mpc' is not one of backstepping, pd, lqr"),
        (COG_Z1, ["--arm-task", "hold"],
         "scenario.commands.x_cog: the arm task 'hold' holds the joint posture"),
    ],
)  # fmt: skip
def test_bad_controller_flags_of_a_3d_scenario_exit_2(tmp_path, capsys, text, flags, needle):
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert main(["run", str(path), *flags, "--out", str(tmp_path / "o")]) == 2
    assert needle in error_line(capsys)
    assert [p.name for p in tmp_path.iterdir()] == ["s.toml"]


def test_a_controller_flag_keeps_a_preset_path_relative_to_the_file(tmp_path, monkeypatch):
    """A scenario naming its robot by a preset file next to it (``robot = "my-z1.toml"``), run
    from another folder with a controller flag: the flag's re-read of the file starts from the
    file's folder, as the first read did."""
    from twmm_wbc.sim.cli.common import apply_controller_flags
    from twmm_wbc.sim.scenario.parse import load_scenario

    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "my-z1.toml").write_text(USER_PRESET.read_text())
    path = folder / "s.toml"
    path.write_text(EXP2_Z1_SHORT.replace('robot = "z1"', 'robot = "my-z1.toml"'))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    sc = load_scenario(str(path))
    assert sc.robot == str((folder / "my-z1.toml").resolve())
    out = apply_controller_flags(_flags(balancer="pd"), sc)
    assert out.robot == sc.robot and out.controller["balancer"] == "pd"
