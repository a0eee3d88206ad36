"""Scenario files: built-ins, signals, validation with key paths."""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from twmm_wbc.sim.plant.sagittal_model import sagittal_model
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import ScenarioError, load_scenario, parse_scenario, parse_signal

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
        ({"duration": -1.0}, r"scenario\.duration: must be in \(0, 1.44e\+04\] s .*got -1\.0"),
        ({"duration": "long"}, r"scenario\.duration: expected a number"),
        ({"dt": 0.5}, r"scenario\.dt"),
        ({"controller": {"balancr": "pd"}}, r"scenario\.controller: unknown key 'balancr'"),
        ({"controller": {"balancer": "mpc"}}, r"scenario\.controller\.balancer: 'mpc'"),
        ({"controller": {"arm_task": "juggle"}},
         r"scenario\.controller\.arm_task: 'juggle' is not one of cog, hold, cog-qp"),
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
        ({"plant": {"l0": 0.0}}, r"scenario\.plant\.l0: must be in \[0\.014, 1\.4\] m"),
        ({"plant": {"link_masses": [1.0, 1.0]}},
         r"scenario\.plant\.link_masses: expected a list of 3 values"),
        ({"plant": {"friction": 0.5}}, r"scenario\.plant: unknown key 'friction'"),
        ({"plant": {"arm_damping": -1.0}}, r"scenario\.plant\.arm_damping"),
        ({"plant": {"payloads": {"mass": 1.0}}}, r"scenario\.plant\.payloads: expected an array"),
        ({"plant": {"payloads": [{"start": 1.0}]}}, r"scenario\.plant\.payloads\[0\]\.mass"),
        ({"plant": {"payloads": [{"mass": 0.5, "offset": [0.0, 0.1]}]}},
         r"scenario\.plant\.payloads\[0\]\.offset: expected \[x, y, z\]"),
        ({"plant": {"payloads": [{"mass": 0.5, "start": 2.0, "stop": 1.0}]}},
         r"scenario\.plant\.payloads\[0\]\.stop: must be after start"),
        ({"plant": {"payloads": [{"mass": 0.5, "grip": 1}]}},
         r"scenario\.plant\.payloads\[0\]: unknown key 'grip'"),
        ({"sensors": {"seed": -1}}, r"scenario\.sensors\.seed: expected an integer in \[0, "),
        ({"sensors": {"seed": 1.5}}, r"scenario\.sensors\.seed: expected an integer"),
        ({"controller": {"estimator": "kalman"}},
         r"scenario\.controller\.estimator: 'kalman' is not one of auto, none, payload-rls"),
        ({"controller": {"payload_rls": {"period": 0}}},
         r"scenario\.controller\.payload_rls\.period: an integer >= 1"),
        ({"controller": {"payload_rls": {"period": 2.5}}},
         r"scenario\.controller\.payload_rls\.period: expected an integer"),
        ({"controller": {"payload_rls": {"forgetting": "x"}}},
         r"scenario\.controller\.payload_rls\.forgetting: expected a number"),
        ({"controller": {"payload_rls": {"lambda": 0.9}}},
         r"scenario\.controller\.payload_rls: unknown key 'lambda'"),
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
    with pytest.raises(ScenarioError, match=r"model_errors\.link_masses: expected a list of 3"):
        parse_scenario({"duration": 0.1, "model_errors": {"link_masses": [1.0, 1.0]}})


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
    assert res.robot.total_mass == pytest.approx(11.35)  # payload is in the plant only


def test_the_readme_example_is_a_valid_scenario():
    from twmm_wbc.sim.scenario.parse import tomllib

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    block = readme.split("### Scenario files")[1].split("```toml")[1].split("```")[0]
    sc = parse_scenario(tomllib.loads(block))
    assert sc.name == "push-while-driving" and sc.payload == pytest.approx(0.2)
    assert sc.sensors["q0"].rate == 60.0 and len(sc.disturbances) == 1


# ------------------------------------------------------------------------------ issue 11
def _write(tmp_path: Path, content: bytes | str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    if isinstance(content, str):
        p.write_text(content, encoding="utf-8")
    else:
        p.write_bytes(content)
    return p


@pytest.mark.parametrize(
    "content, match",
    [
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe", r"NUL bytes .*must be UTF-8 TOML"),
        (b"duration = 1\n# \xc3\x28\n", r"is not UTF-8 \(byte 0xc3 on line 2\); .*UTF-8 TOML"),
        ('name = "expé"\nduration = 1.0\n'.encode("latin-1"),
         r"is not UTF-8 \(byte 0xe9 on line 1\)"),
        ("duration = 1.0\n".encode("utf-16"), r"is UTF-16 .*save it as UTF-8"),
        ("duration = 1.0\n".encode("utf-16-le"), r"NUL bytes .*UTF-16/32 without a byte-order"),
        ("duration = 1.0\n".encode("utf-32"), r"is UTF-32"),
        (b"", r"has no keys"),
        (b"\n  \n", r"has no keys"),
        (b"# only a comment\n# and another\n", r"has no keys"),
        (b"description = " + b"[" * 2000 + b"]" * 2000, r"nests tables or arrays too deeply"),
        (b"x = {" * 1000 + b"}" * 1000, r"nests tables or arrays too deeply"),
        (b"duration = 1" + b"0" * 5000, r"is not valid TOML \(Exceeds the limit"),
    ],
)  # fmt: skip
def test_files_that_are_not_utf8_toml_are_refused(tmp_path, content, match):
    p = _write(tmp_path, content)
    with pytest.raises(ScenarioError, match=match) as info:
        load_scenario(p)
    assert str(p) in str(info.value)


def test_a_utf8_bom_is_accepted_and_a_large_file_refused(tmp_path):
    assert load_scenario(_write(tmp_path, b"\xef\xbb\xbfduration = 1.0\n")).duration == 1.0
    with pytest.raises(ScenarioError, match=r"is 1048577 bytes; .*at most 1048576"):
        load_scenario(_write(tmp_path, b"#" * (1 << 20) + b"\n"))
    with pytest.raises(ScenarioError, match=r"scenario: no keys"):
        parse_scenario({})


def test_a_bad_file_is_one_error_line_of_the_cli(tmp_path, capsys):
    from cli_helpers import error_line

    from twmm_wbc.sim.cli import main

    p = _write(tmp_path, "duration = 1.0\n".encode("utf-16"))
    assert main(["run", str(p), "--out", str(tmp_path / "o")]) == 2
    assert "UTF-16" in error_line(capsys)
    assert not (tmp_path / "o").exists()
    assert main(["run", str(_write(tmp_path, b"", "e.toml")), "--out", str(tmp_path / "o")]) == 2
    assert "no keys" in error_line(capsys)


def _signal_docs():
    """(command, table) with every parameter of every kind, all valid."""
    yield "x_cog", {"kind": "constant", "value": 0.01}
    yield "x_cog", {"kind": "step", "time": 1.0, "before": 0.0, "after": 0.02}
    yield "x_cog", {"kind": "ramp", "start": 1.0, "stop": 2.0, "from": 0.0, "to": 0.02}
    yield "x_cog", {"kind": "sine", "amplitude": 0.02, "frequency": 0.1, "start": 1.0,
                    "stop": 5.0, "offset": 0.01}  # fmt: skip
    yield "q0", {"kind": "sine", "amplitude": 2.0, "frequency": 0.1, "start": 1.0, "stop": 5.0,
                 "offset": 1.0, "unit": "deg"}  # fmt: skip
    yield "v", {"kind": "ramp", "start": 1.0, "stop": 2.0, "from": 0.0, "to": 0.2}


@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan])
def test_every_signal_parameter_is_named_with_its_value(bad):
    checked = 0
    for command, table in _signal_docs():
        parse_scenario({"commands": {command: table}})  # valid as given
        for key in table:
            if key in ("kind", "unit"):
                continue
            doc = {"commands": {command: dict(table, **{key: bad})}}
            with pytest.raises(ScenarioError) as info:
                parse_scenario(doc)
            msg = str(info.value)
            assert msg.startswith(f"scenario.commands.{command}.{key}: must be finite"), msg
            assert msg.endswith(f"got {bad!r}"), msg
            checked += 1
    assert checked == 22


def test_the_issue_example_names_amplitude_and_inf(tmp_path):
    p = _write(
        tmp_path, "[commands]\nx_cog = { kind = 'sine', amplitude = inf, frequency = 0.1 }\n"
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario(p)
    assert str(info.value) == "scenario.commands.x_cog.amplitude: must be finite, got inf"


@pytest.mark.parametrize(
    "data, match",
    [
        # values the robot cannot have
        ({"initial": {"q_deg": [-300, 88, 55]}},
         r"^scenario\.initial\.q_deg\[0\]: must be in \[-120, 120\] deg \(the plant's joint "
         r"limits\), got -300$"),
        ({"initial": {"q_deg": [-30, 151.5, 55]}}, r"q_deg\[1\]: must be in \[-150, 150\] deg"),
        ({"initial": {"q_deg": [-30, 88]}}, r"q_deg: expected a list of 3 angles"),
        ({"initial": {"q0_deg": 31.0}}, r"initial\.q0_deg: must be in \(-30, 30\) deg"),
        ({"initial": {"q0_deg": 35.0}, "controller": {"fall_limit_deg": 40.0}}, None),
        ({"duration": math.inf}, r"^scenario\.duration: must be finite, got inf$"),
        ({"duration": 14401}, r"scenario\.duration: must be in \(0, 1.44e\+04\] s .*got 14401$"),
        ({"duration": 14400}, None),
        ({"duration": 200.0, "dt": 1e-5}, r"scenario\.duration: 200 s at dt = 1e-05 s is 2e\+07 "
                                           r"ticks; at most 14400000"),
        # what fuzzing found
        ({"model_errors": {"link_masses": 1.0}},
         r"model_errors\.link_masses: expected a list of 3 values, one per link, got 1\.0"),
        ({"model_errors": {"l0": [0.1]}}, r"model_errors\.l0: must be in .*got \[0\.1\]|number"),
        ({"dt": 1e-300}, r"^scenario\.dt: must be in \[1e-05, 0\.01\] s .*got 1e-300$"),
        ({"duration": 1e30}, r"^scenario\.duration: must be in .*got 1e\+30$"),
        ({"commands": {"x_cog": {"kind": "sine", "amplitude": 0.01, "frequency": 0.1,
                                 "start": -math.inf}}},
         r"^scenario\.commands\.x_cog\.start: must be finite, got -inf$"),
        ({"plant": {"payload": 1e308}},
         r"^scenario\.plant\.payload: must be in \[0, 4\.3\] kg .*got 1e\+308$"),
        ({"sensors": {"q0": {"delay": 1e308}}}, r"^scenario\.sensors\.q0\.delay: .*got 1e\+308$"),
        ({"model_errors": {"l0": 5e-324}},
         r"^scenario\.model_errors\.l0: must be in \[0\.014, 1\.4\] m .*got 5e-324$"),
        ({"commands": {"x_cog": 1e308}}, r"^scenario\.commands\.x_cog: must be in \[-0\.3612, "
                                         r"0\.3612\] m .*got 1e\+308$"),
        ({"model_errors": {"wheel_radius": 1e9}},
         r"^scenario\.model_errors\.wheel_radius: must be in \[0\.02, 2\] m .*got 1000000000\.0$"),
        ({"initial": {"x": 10**400}}, r"initial\.x: must be finite, got an integer of about 401"),
        ({"initial": {"x": True}}, r"initial\.x: expected a number, got true"),
        ({"description": {"a": {"a": {"a": {"a": {"a": {"a": {"a": {"a": {"a": 1}}}}}}}}}},
         r"^scenario\.description: nested deeper than 8 levels$"),
        ({"description": list(range(1001))}, r"description: more than 1000 values"),
        ({"description": "x" * 100_001}, r"description: more than 100000 characters"),
        ({"description": {"what": "a push", "tags": ["a", "b"], "n": 1}}, None),
        # signal values in range
        ({"commands": {"q0": {"kind": "constant", "value": 0.6, "unit": "rad"}}},
         r"commands\.q0\.value: must be in \(-30, 30\) deg .*got 0\.6 rad$"),
        ({"commands": {"q0": {"kind": "sine", "amplitude": 20, "offset": 15, "frequency": 0.1,
                              "unit": "deg"}}},
         r"commands\.q0\.amplitude: offset \+- amplitude must stay in \(-30, 30\) deg"),
        ({"commands": {"v": {"kind": "step", "time": 1, "after": 6.0}}},
         r"commands\.v\.after: must be in \[-5, 5\] m/s"),
        ({"commands": {"z_cog": {"kind": "ramp", "start": 1, "stop": 2, "to": 0.5}}},
         r"commands\.z_cog\.to: must be in \[-0\.2212, 0\.3612\] m"),
        ({"commands": {"x_cog": {"kind": "sine", "amplitude": 0.01, "frequency": 50}}},
         r"commands\.x_cog\.frequency: must be in \[0\.001, 10\] Hz"),
        ({"commands": {"x_cog": {"kind": "step", "time": 14500, "after": 0.01}}},
         r"commands\.x_cog\.time: must be in \[0, 1.44e\+04\] s"),
        ({"commands": {"x_cog": {"kind": "sine", "amplitude": 0.01, "frequency": 0.1,
                                 "stop": math.inf}}}, r"commands\.x_cog\.stop: must be finite"),
        ({"commands": {"x_cog": {"kind": {"deep": [1, 2]}}}},
         r"commands\.x_cog\.kind: \{'deep': \[1, 2\]\} is not one of"),
        ({"sensors": {"q0": {"rate": 0.5}}}, r"sensors\.q0\.rate: must be in \[1, 1e\+05\] Hz"),
        ({"sensors": {"dq0": {"noise": 200}}}, r"sensors\.dq0\.noise: must be in \[0, 100\] deg/s"),
        ({"disturbances": [{"link": "body", "force": [1e4, 0.0]}]},
         r"disturbances\[0\]\.force\[0\]: must be in \[-1000, 1000\] N"),
        ({"disturbances": [{"link": "body", "force": [1, 0]}] * 101},
         r"disturbances: expected an array of at most 100"),
        ({"controller": {"fall_limit_deg": 90}}, r"fall_limit_deg: must be in \(0, 90\) deg"),
        ({"controller": {"arm_torque": ["dob"]}}, r"arm_torque: \['dob'\] is not one of dob"),
    ],
)  # fmt: skip
def test_every_number_has_a_physical_range(data, match):
    if match is None:
        parse_scenario(data)
        return
    with pytest.raises(ScenarioError, match=match):
        parse_scenario(data)


@pytest.mark.parametrize(
    "name, ok",
    [("push-while-driving", True), ("exp1", True), ("run_2.v3", True), ("A", True),
     ("../../evil", False), ("a/b", False), ("a\\b", False), ("..", False), (".", False),
     (".hidden", False), ("", False), ("with space", False), ("x" * 101, False), (3, False),
     ("né", False)],
)  # fmt: skip
def test_the_name_is_a_plain_name(name, ok):
    if ok:
        assert parse_scenario({"name": name}).name == name
        return
    with pytest.raises(ScenarioError, match=r"^scenario\.name: .* is not a plain name"):
        parse_scenario({"name": name})


def test_the_range_table():
    from twmm_wbc.sim.scenario.ranges import RANGES, plant_limits, range_table

    lim = plant_limits()
    assert lim.n_arm == 3 and lim.lower_deg == (-120.0, -150.0, -150.0)
    assert lim.reach == pytest.approx(0.54) and lim.arm_mass == pytest.approx(2.15)
    # the arm stretched: (1.06 * 0.1 + 0.84 * 0.3 + 0.25 * 0.47) / 2.15
    assert lim.cog_reach == pytest.approx(0.4755 / 2.15)
    for key, r in RANGES.items():
        for i in range(lim.n_arm):
            lo, hi = r.bounds(lim, i)
            assert lo < hi, key
        assert r.unit and r.why, key
    table = range_table()
    assert table.count("\n") == len(RANGES) + 1
    assert "| `plant.payload` | [0, 4.3] kg |" in table


def test_the_builtins_sit_inside_the_ranges():
    """The built-in scenarios and the README's example load unchanged (also checked above)."""
    e1 = load_scenario("exp1")
    assert e1.initial["q"] == pytest.approx(np.radians([-30.0, 88.0, 55.0]).tolist())
    assert load_scenario("exp2").duration == 25.0


def test_build_robots_guards_a_scenario_built_by_hand():
    import dataclasses

    from twmm_wbc.sim.run.experiments import build_robots

    sc = parse_scenario({"duration": 0.1})
    for errors, match in [({"link_masses": 1.0}, r"link_masses: expected 3 values"),
                          ({"l0": (0.1, 0.1, 0.1)}, r"model_errors\.l0: expected one number"),
                          ({"l0": -1.0}, r"scenario\.model_errors: l0: must be > 0")]:  # fmt: skip
        with pytest.raises(ScenarioError, match=match):
            build_robots(dataclasses.replace(sc, model_errors=errors))


def test_plant_parameters_build_the_plant_and_the_controller_believes_the_shipped_robot():
    from twmm_wbc.robot.loading import load_robot
    from twmm_wbc.sim.run.experiments import build_robots

    shipped = sagittal_model(load_robot())
    sc = parse_scenario({"plant": {"l0": 0.12, "link_masses": [1.0, 0.9, 0.3]}})
    plant, ctrl = build_robots(sc)
    assert plant.l0 == pytest.approx(0.12) and ctrl.l0 == pytest.approx(shipped.l0)
    assert plant.arm_mass == pytest.approx(2.2) and ctrl.arm_mass == pytest.approx(shipped.arm_mass)
    # [model_errors] alone: the plant is the shipped robot, the controller believes otherwise
    plant, ctrl = build_robots(parse_scenario({"model_errors": {"l0": 0.09}}))
    assert plant.l0 == pytest.approx(shipped.l0) and ctrl.l0 == pytest.approx(0.09)


def test_plant_damping_and_payload_events_reach_the_plant():
    """A scenario's [plant] damping and [[plant.payloads]] act on the plant: the trajectory's
    true payload column follows the events; damping changes the run."""
    base = {"duration": 1.0, "commands": {"v": 0.0}, "controller": {"arm_task": "hold"}}
    events = [{"mass": 0.3, "offset": [0.0, 0.0, 0.02], "start": 0.2, "stop": 0.6}]
    res = run_scenario(parse_scenario(dict(base, plant={"payloads": events})))
    t, true = res.log["t"], res.log["payload_true"]
    assert np.all(true[(t >= 0.21) & (t < 0.6)] == pytest.approx(0.3))
    assert np.all(true[(t < 0.2) | (t >= 0.61)] == 0.0)
    plain = run_scenario(parse_scenario(base))
    damped = run_scenario(parse_scenario(dict(base, plant={"arm_damping": 2.0})))
    assert np.max(np.abs(damped.log["q1"] - plain.log["q1"])) > 1e-6


def test_estimator_keys_reach_the_controller(tmp_path):
    """[controller] estimator and [controller.payload_rls] configure it; its estimate,
    covariance and converged flag are columns of the log and of trajectory.csv."""
    import csv

    from twmm_wbc.control.estimation import SpatialPayloadRLS

    sc = parse_scenario(
        {
            "duration": 0.05,
            "controller": {
                "estimator": "payload-rls",
                "payload_rls": {"period": 5, "max_mass_rate": 1.0},
            },
        }
    )
    res = run_scenario(sc, trajectory=tmp_path / "trajectory.csv")
    with open(tmp_path / "trajectory.csv") as f:
        header = next(csv.reader(f))
    for key in ("payload_mass", "payload_var_mass", "payload_converged", "payload_true"):
        assert key in header and key in res.log.columns
    est = res.controller.estimator
    assert isinstance(est, SpatialPayloadRLS)
    assert est.config.period == 5 and est.config.max_mass_rate == 1.0
    off = run_scenario(parse_scenario({"duration": 0.05, "controller": {"estimator": "none"}}))
    assert off.controller.estimator is None and "payload_mass" not in off.log.columns
    # the default: "auto" (on with the CoG task)
    assert isinstance(run_scenario(parse_scenario({"duration": 0.05})).controller.estimator,
                      SpatialPayloadRLS)  # fmt: skip


def test_the_sensor_seed_draws_the_noise():
    """[sensors] seed: the same seed gives the same noisy run, another seed another one."""
    base = {"duration": 0.3, "sensors": {"q0": {"rate": 60.0, "noise": 0.1}}}
    runs = [run_scenario(parse_scenario(dict(base, sensors=dict(base["sensors"], seed=k))))
            for k in (7, 7, 8)]  # fmt: skip
    assert parse_scenario(base).sensor_seed == 0
    np.testing.assert_array_equal(runs[0].log["tau_w"], runs[1].log["tau_w"])
    assert np.max(np.abs(runs[0].log["tau_w"] - runs[2].log["tau_w"])) > 0.0


# ------------------------------------------------------------------------------ dropouts
def test_sensor_dropouts_are_parsed(tmp_path):
    p = _write(tmp_path, "[sensors.q0]\nrate = 60.0\ndropouts = [[1.0, 0.2], [3, 0.5]]\n")
    sc = load_scenario(p)
    assert sc.sensors["q0"].dropouts == ((1.0, 0.2), (3.0, 0.5))
    assert sc.sensors["q0"].rate == 60.0


@pytest.mark.parametrize(
    "dropouts, match",
    [
        ([1.0, 0.2], r"sensors\.q0\.dropouts\[0\]: expected \[start, duration\] in s, got 1\.0"),
        ([[1.0]], r"dropouts\[0\]: expected \[start, duration\]"),
        ([[1.0, 0.2, 3.0]], r"dropouts\[0\]: expected \[start, duration\]"),
        ([[0.0, 0.2]], r"dropouts\[0\]\[0\]: must be in \[1e-06, 1.44e\+04\] s .*after t = 0"),
        ([[1.0, 0.0]], r"dropouts\[0\]\[1\]: must be in \(0, 1.44e\+04\] s"),
        ([[1.0, math.inf]], r"dropouts\[0\]\[1\]: must be finite, got inf"),
        ([[1.0, 0.1], [math.nan, 0.1]], r"dropouts\[1\]\[0\]: must be finite, got nan"),
        ([[1.0, "0.1"]], r"dropouts\[0\]\[1\]: expected a number, got '0\.1'"),
        ([[1.0, 0.01]] * 101, r"dropouts: expected a list of at most 100"),
        ({"start": 1.0}, r"dropouts: expected a list"),
    ],
)  # fmt: skip
def test_bad_dropouts_name_the_key_path(dropouts, match):
    with pytest.raises(ScenarioError, match=match):
        parse_scenario({"sensors": {"q0": {"dropouts": dropouts}}})


def test_a_dropout_reaches_the_controller():
    sc = parse_scenario({"duration": 0.5, "commands": {"q0": {"kind": "constant",
                         "unit": "deg"}}, "controller": {"arm_task": "hold"},
                         "sensors": {"q0": {"dropouts": [[0.2, 0.05]]}}})  # fmt: skip
    res = run_scenario(sc)
    assert not res.metrics["fallen"]
    faults = res.controller.guard.faults
    assert len(faults) == 1 and faults[0].t == pytest.approx(0.2, abs=1e-9)
    assert faults[0].duration == pytest.approx(0.05, abs=2e-3)


# ------------------------------------------------------------------ one schema, every robot
def test_the_plant_is_stated_by_plant_engine_and_defaults_by_the_robot_key():
    from twmm_wbc.sim.scenario.parse import Scenario

    doc = {"duration": 1.0, "commands": {"x_cog": {"kind": "hold"}}}
    default = parse_scenario(doc)
    named = parse_scenario({**doc, "robot": "paper", "plant": {"engine": "sagittal"}})
    assert type(default) is type(named) is Scenario
    assert default.robot == named.robot == "paper"
    assert default.engine == named.engine == "sagittal" and default.kind == "planar"
    assert default.initial == named.initial and default.controller == named.controller
    spatial = parse_scenario({"duration": 1.0, "robot": "paper"})  # a robot named: the 3D plant
    assert spatial.engine == "exact" and spatial.kind == "3d" and not spatial.controlled
    # no robot named but the 3D plant asked for: the paper robot on it
    on_3d = parse_scenario({"duration": 1.0, "plant": {"engine": "exact"}})
    assert on_3d.robot == "paper" and on_3d.kind == "3d"
    assert on_3d.initial["q"] == spatial.initial["q"]


@pytest.mark.parametrize(
    ("doc", "match"),
    [
        ({"robot": "z1", "plant": {"engine": "sagittal"}},
         r"^scenario\.robot: the sagittal plant .* is the paper robot's; 'z1' runs on"),
        ({"plant": {"engine": "planar"}},
         r"^scenario\.plant\.engine: 'planar' is not one of sagittal, exact, mujoco"),
    ],
)  # fmt: skip
def test_a_plant_that_cannot_carry_the_robot_is_refused(doc, match):
    with pytest.raises(ScenarioError, match=match):
        parse_scenario(doc)


def test_the_3d_names_are_deprecated_aliases_of_the_one_scenario():
    import twmm_wbc.sim.scenario.deprecated as scenario3d
    from twmm_wbc.sim.scenario.parse import Scenario

    renamed = r"Scenario3D is deprecated.*sim\.scenario\.parse\.Scenario"
    with pytest.warns(DeprecationWarning, match=renamed):
        assert scenario3d.Scenario3D is Scenario
    with pytest.warns(DeprecationWarning, match="parse_scenario3d is deprecated"):
        sc = scenario3d.parse_scenario3d({"robot": "z1", "duration": 0.5})
    assert isinstance(sc, Scenario) and sc.robot == "z1" and sc.kind == "3d"
    with pytest.raises(AttributeError, match="no attribute 'Scenario4D'"):
        scenario3d.Scenario4D  # noqa: B018
