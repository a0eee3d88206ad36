"""Scenario files: built-ins, signals, validation with key paths."""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from twmm_wbc.sim.experiments import run_scenario
from twmm_wbc.sim.scenario import ScenarioError, load_scenario, parse_scenario, parse_signal

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "scenarios"


@pytest.mark.parametrize("name", ["exp1", "exp2", "exp3"])
def test_builtins_are_the_example_files(name):
    shipped = (resources.files("twmm_wbc.sim") / "scenarios" / f"{name}.toml").read_text()
    assert (EXAMPLES / f"{name}.toml").read_text() == shipped
    sc = load_scenario(name)
    assert sc.name == name
    assert load_scenario(EXAMPLES / f"{name}.toml").commands.keys() == sc.commands.keys()


def test_builtin_contents():
    e1, e2, e3 = (load_scenario(n) for n in ("exp1", "exp2", "exp3"))
    assert e1.commands["x_cog"](5.5)[0] == pytest.approx(0.048)  # the half-sine's peak
    assert e2.commands["q0"](5.5)[0] == pytest.approx(math.radians(6.0))
    assert e2.controller["arm_task"] == "hold"
    assert e3.model_errors == {"l0": 0.09}
    assert e1.duration == 12.0 and e2.duration == 25.0


@pytest.mark.parametrize(
    "spec",
    [
        {"kind": "sine", "amplitude": 2.0, "frequency": 0.3, "start": 1.0, "stop": 9.0,
         "offset": 0.5},
        {"kind": "ramp", "start": 1.0, "stop": 4.0, "from": -1.0, "to": 2.0},
    ],
)  # fmt: skip
def test_signal_rates_are_derivatives(spec):
    s = parse_signal("x", spec)
    eps = 1e-6
    for t in np.linspace(1.5, 3.5, 7):
        _, dv, ddv = s(t)
        assert dv == pytest.approx((s(t + eps)[0] - s(t - eps)[0]) / (2 * eps), abs=1e-6)
        assert ddv == pytest.approx((s(t + eps)[1] - s(t - eps)[1]) / (2 * eps), abs=1e-5)


def test_step_constant_and_units():
    s = parse_signal("q0", {"kind": "step", "time": 2.0, "after": 3.0, "unit": "deg"}, angle=True)
    assert s(1.0)[0] == 0.0 and s(2.0)[0] == pytest.approx(math.radians(3.0))
    assert parse_signal("v", 0.4)(7.0) == (0.4, 0.0, 0.0)


@pytest.mark.parametrize(
    "data, match",
    [
        ({"duraton": 3.0}, r"scenario: unknown key 'duraton'; allowed: .*duration"),
        ({"duration": -1.0}, r"scenario\.duration: must be > 0"),
        ({"duration": "long"}, r"scenario\.duration: expected a number"),
        ({"dt": 0.5}, r"scenario\.dt"),
        ({"controller": {"balancr": "pd"}}, r"scenario\.controller: unknown key 'balancr'"),
        ({"controller": {"balancer": "mpc"}}, r"scenario\.controller\.balancer: 'mpc'"),
        ({"controller": {"arm_task": "juggle"}},
         r"scenario\.controller\.arm_task: 'juggle' is not a registered arm task; .*cog-qp"),
        ({"controller": {"qp_backend": "osqp"}},
         r"scenario\.controller\.qp_backend: only the arm task 'cog-qp' uses a QP solver"),
        ({"controller": {"arm_task": "hold", "qp_fast": False}},
         r"scenario\.controller\.qp_fast: only the arm task 'cog-qp'"),
        ({"controller": {"arm_task": "hold"}, "commands": {"x_cog": 0.01}},
         r"scenario\.commands\.x_cog: the arm task 'hold' does not read CoG commands"),
        ({"controller": {"arm": "cog"}}, r"scenario\.controller: unknown key 'arm'; .*arm_task"),
        ({"commands": {"q0": {"kind": "sine", "amplitude": 1.0, "frequency": 0.1}}},
         r"scenario\.commands\.q0\.unit"),
        ({"commands": {"q0": {"kind": "sine", "amplitude": "a", "unit": "deg",
                              "frequency": 0.1}}}, r"scenario\.commands\.q0\.amplitude"),
        ({"commands": {"x_cog": {"kind": "sine", "amplitude": 0.01}}},
         r"scenario\.commands\.x_cog\.frequency: required"),
        ({"commands": {"q0": 0.0, "v": 0.1}}, r"scenario\.commands: give q0"),
        ({"commands": {"x_cog": {"kind": "wiggle"}}}, r"scenario\.commands\.x_cog\.kind"),
        ({"sensors": {"q0": {"rate": -60}}}, r"scenario\.sensors\.q0\.rate"),
        ({"disturbances": [{"link": "body", "force": [1.0]}]},
         r"scenario\.disturbances\[0\]\.force"),
        ({"model_errors": {"l0": 0.0}}, r"scenario\.model_errors\.l0"),
        ({"model_errors": {"mass": 1.0}}, r"scenario\.model_errors: unknown key 'mass'"),
        ({"plant": {"payload": -0.2}}, r"scenario\.plant\.payload"),
        ({"initial": {"q_deg": [0, "x", 0]}}, r"scenario\.initial\.q_deg\[1\]"),
    ],
)  # fmt: skip
def test_bad_scenarios_name_the_key_path(data, match):
    with pytest.raises(ScenarioError, match=match):
        parse_scenario(data)


def test_unknown_scenario_name():
    with pytest.raises(ScenarioError, match="built-in"):
        load_scenario("exp9")


def test_invalid_toml(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("duration = = 3")
    with pytest.raises(ScenarioError, match="TOML"):
        load_scenario(p)


def test_runtime_checks_name_the_key_path():
    sc = parse_scenario({"duration": 0.1, "disturbances": [{"link": "tail", "force": [1, 0]}]})
    with pytest.raises(ScenarioError, match=r"disturbances\[0\]\.link"):
        run_scenario(sc)
    sc = parse_scenario({"duration": 0.1, "model_errors": {"link_masses": [1.0, 1.0]}})
    with pytest.raises(ScenarioError, match=r"model_errors\.link_masses: expected 3"):
        run_scenario(sc)


def test_a_full_scenario_runs(tmp_path):
    """Velocity mode, sensor model, push, payload and a model error in one file."""
    p = tmp_path / "push.toml"
    p.write_text(
        """
name = "push"
duration = 3.0
[initial]
q_deg = [-30.0, 88.0, 55.0]
[commands]
v = { kind = "step", time = 0.5, after = 0.2 }
[controller]
arm_task = "hold"
[model_errors]
body_mass = 7.5
[sensors.q0]
rate = 60.0
noise = 0.02
[plant]
payload = 0.1
[[disturbances]]
link = "body"
force = [8.0, 0.0]
start = 1.5
duration = 0.1
"""
    )
    res = run_scenario(load_scenario(p))
    assert not res.metrics["fallen"]
    t, dx = res.log["t"], res.log["dx"]
    assert abs(np.mean(dx[t > 2.5]) - 0.2) < 0.05
    assert res.plant_robot.total_mass == pytest.approx(11.35)  # payload is in the plant only


def test_the_readme_example_is_a_valid_scenario():
    from twmm_wbc.sim.scenario import tomllib

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    block = readme.split("### Scenario files")[1].split("```toml")[1].split("```")[0]
    sc = parse_scenario(tomllib.loads(block))
    assert sc.name == "push-while-driving" and sc.payload == pytest.approx(0.2)
    assert sc.sensors["q0"].rate == 60.0 and len(sc.disturbances) == 1
