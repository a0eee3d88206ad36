"""The 3D plant's engine by name: ``[plant] engine`` in a 3D scenario and ``twmm run --engine``."""

from __future__ import annotations

import builtins
import json
import sys

import pytest
from cli_helpers import error_line

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.cli import main
from twmm_wbc.sim.plant.engines import ENGINES, check_engine, make_plant
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.scenario.parse import parse_scenario
from twmm_wbc.sim.scenario.ranges import ScenarioError

#: A short controlled 3D scenario (the Z1 standing, 50 ms).
SHORT = """robot = "z1"
duration = 0.05
[initial]
q0_deg = "equilibrium"
[commands]
v = 0.0
[plant]
mu = 0.8
"""


def _without_mujoco(monkeypatch) -> None:
    """Make ``import mujoco`` fail, as on a machine without the package."""
    monkeypatch.delitem(sys.modules, "mujoco", raising=False)
    real = builtins.__import__

    def refuse(name, *args, **kwargs):
        if name == "mujoco" or name.startswith("mujoco."):
            raise ImportError("No module named 'mujoco'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", refuse)


def test_the_default_engine_is_the_exact_plant():
    sc = parse_scenario({"robot": "paper", "duration": 0.1})
    assert sc.plant["engine"] == ENGINES[0] == "exact"
    assert isinstance(make_plant("exact", _robot(), dt=1e-3), Plant3D)


def _robot():
    from twmm_wbc.robot.loading import load_robot

    return load_robot()


def test_an_unknown_engine_names_the_key_and_the_choices():
    with pytest.raises(ScenarioError, match=r"scenario\.plant\.engine: 'bullet' is not one of "
                       "sagittal, exact, mujoco"):  # fmt: skip
        parse_scenario({"robot": "paper", "duration": 0.1, "plant": {"engine": "bullet"}})
    with pytest.raises(TwmmInputError, match="--engine: 3 is not one of"):
        check_engine(3, "--engine")


def _refused(tmp_path, capsys, scenario: str, engine: str) -> str:
    """The one error line of ``twmm run SCENARIO --engine ENGINE`` (exit 2, no output left;
    SCENARIO ``"short"``: :data:`SHORT` as a file)."""
    if scenario == "short":
        path = tmp_path / "s.toml"
        path.write_text(SHORT)
        scenario = str(path)
    out = tmp_path / "o"
    assert main(["run", scenario, "--engine", engine, "--out", str(out)]) == 2
    assert not out.exists()
    return error_line(capsys)


def test_mujoco_missing_is_an_input_error_naming_the_field(monkeypatch, tmp_path, capsys):
    _without_mujoco(monkeypatch)
    with pytest.raises(TwmmInputError, match=r"scenario\.plant\.engine: 'mujoco' needs the "
                       r"mujoco package: pip install 'twmm-wbc\[mujoco\]'"):  # fmt: skip
        parse_scenario({"robot": "paper", "duration": 0.1, "plant": {"engine": "mujoco"}})
    line = _refused(tmp_path, capsys, "short", "mujoco")
    assert "--engine: 'mujoco' needs the mujoco package" in line


def test_engine_flag_on_a_planar_scenario_is_refused(tmp_path, capsys):
    line = _refused(tmp_path, capsys, "exp1", "mujoco")
    assert "--engine: sets a 3D scenario's physics engine" in line


def test_an_unknown_engine_flag_exits_2(tmp_path, capsys):
    line = _refused(tmp_path, capsys, "short", "ode")
    assert "--engine: 'ode' is not one of exact, mujoco" in line


def test_run_on_mujoco_from_the_file_and_from_the_flag(tmp_path, capsys):
    pytest.importorskip("mujoco")
    path = tmp_path / "s.toml"
    path.write_text(SHORT.replace("mu = 0.8", 'mu = 0.8\nengine = "mujoco"'))
    records, printed = {}, {}
    for name, args in (("file", []), ("flag", ["--engine", "exact"])):
        out = tmp_path / name
        assert main(["run", str(path), "--out", str(out), "--no-plot", *args]) == 0
        records[name] = json.loads((out / "run.json").read_text())
        printed[name] = capsys.readouterr().out
    assert records["file"]["engine"] == "mujoco" and records["flag"]["engine"] == "exact"
    # the speed read follows the engine that runs: the encoders (fused) on MuJoCo, the truth
    # on the exact plant, in run.json and on the summary line
    speeds = {k: rec["metrics"]["control"]["speed_source"] for k, rec in records.items()}
    assert speeds == {"file": "encoders+imu", "flag": "truth"}
    assert "v read from encoders+imu" in printed["file"] and "v read" not in printed["flag"]
    for rec in records.values():
        assert rec["status"] == "balanced" and rec["rows"] == 51
    # the same robot standing still: the same weight on the wheels on both engines (to the
    # soft contact's first-steps transient, docs/mujoco.md)
    n = [rec["metrics"]["N_r_min"] + rec["metrics"]["N_l_min"] for rec in records.values()]
    assert n[0] == pytest.approx(n[1], rel=1e-2)


def test_the_exact_engine_refuses_a_terrain_given_by_keyword_or_by_engine_override():
    """``make_plant`` (what ``--engine exact`` on a MuJoCo scenario with a ramp reaches)
    names the key; a flat terrain passes."""
    with pytest.raises(TwmmInputError, match=r"plant\.slope_deg: the exact plant rolls on a "
                       "flat floor"):  # fmt: skip
        make_plant("exact", _robot(), dt=1e-3, slope_deg=5.0, slope_x=0.5, bumps=())
    plant = make_plant("exact", _robot(), dt=1e-3, slope_deg=0.0, slope_x=0.5, bumps=())
    assert isinstance(plant, Plant3D)


def test_engine_exact_on_a_scenario_with_a_ramp_is_refused_with_exit_2(tmp_path, capsys):
    pytest.importorskip("mujoco")
    path = tmp_path / "ramp.toml"
    path.write_text(SHORT + 'engine = "mujoco"\nslope_deg = 5.0\n')
    line = _refused(tmp_path, capsys, str(path), "exact")
    assert line == ('twmm: error: plant.slope_deg: the exact plant rolls on a flat floor; a '
                    'slope or a bump needs engine = "mujoco"')  # fmt: skip
