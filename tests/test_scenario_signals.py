"""The scenario signal kind ``table`` (sim/scenario/signals.py): derivative-consistent, every
error naming its key path, every command of the planar and the 3D scenarios, runs, sweeps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc.sim.plant.sagittal_model import sagittal_model
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import ScenarioError, parse_scenario, parse_signal
from twmm_wbc.sim.scenario.ranges import RANGES
from twmm_wbc.sim.sweep.spec import expand, parse_spec

TABLE = {"kind": "table", "t": [0.0, 1.0, 2.5, 4.0], "value": [0.0, 0.3, -0.2, 0.1]}


@pytest.mark.parametrize("interp", ["linear", "cubic"])
def test_a_table_signals_rates_are_its_derivatives(interp):
    s = parse_signal("commands.v", {**TABLE, "interpolation": interp})
    eps = 1e-6
    for t in np.linspace(0.05, 3.95, 27):
        if interp == "linear" and any(abs(t - k) < 1e-3 for k in TABLE["t"]):
            continue
        _, dv, ddv = s(t)
        assert dv == pytest.approx((s(t + eps)[0] - s(t - eps)[0]) / (2 * eps), abs=1e-6)
        assert ddv == pytest.approx((s(t + eps)[1] - s(t - eps)[1]) / (2 * eps), abs=1e-5)
    assert s(-1.0) == (0.0, 0.0, 0.0) and s(9.0) == (0.1, 0.0, 0.0)  # the ends held


def test_a_table_angle_is_converted_to_rad():
    s = parse_signal("commands.q0", {"kind": "table", "t": [0.0, 2.0], "value": [0.0, 4.0],
                                     "unit": "deg"}, angle=True)  # fmt: skip
    assert s(1.0) == pytest.approx((math.radians(2.0), math.radians(2.0), 0.0))
    same = parse_signal("commands.q0", {"kind": "table", "t": [0.0, 2.0],
                                        "value": [0.0, math.radians(4.0)], "unit": "rad"},
                        angle=True)  # fmt: skip
    assert same(1.0) == pytest.approx(s(1.0))


@pytest.mark.parametrize(("change", "match"), [
    ({"t": [0.0, 1.0, 1.0, 4.0]}, r"commands\.w\.t\[2\]: the times must be strictly increasing"),
    ({"t": [0.0, 1.0, 2.0]}, r"commands\.w\.value: expected one value per time, 3"),
    ({"t": [0.0], "value": [0.0]}, r"commands\.w\.t: expected a list of 2 to"),
    ({"t": [0.0, 1.0, "2", 4.0]}, r"commands\.w\.t\[2\]: expected a number"),
    ({"value": [0.0, 0.3, float("nan"), 0.1]}, r"commands\.w\.value\[2\]: must be finite"),
    ({"value": [0.0, 7.0, 0.0, 0.1]}, r"commands\.w\.value\[1\]: must be in \[-6\.283"),
    ({"t": [0.0, 1.0, 2.5, 1e9]}, r"commands\.w\.t\[3\]: must be in \[0, 1\.44e\+04\] s"),
    ({"interpolation": "spline"}, r"commands\.w\.interpolation: 'spline' is not one of linear"),
    ({"t": None}, r"commands\.w\.t: expected a list"),
    ({"unit": "deg"}, r"commands\.w: unknown key 'unit'"),
])  # fmt: skip
def test_table_errors_name_their_key(change, match):
    spec = {**TABLE, **change}
    with pytest.raises(ScenarioError, match=match):
        parse_signal("commands.w", spec, level=RANGES["commands.w"])


def test_a_table_needs_t_and_value():
    with pytest.raises(ScenarioError, match=r"commands\.v\.value: required for kind 'table'"):
        parse_signal("commands.v", {"kind": "table", "t": [0.0, 1.0]})


def test_the_cubic_between_the_samples_is_held_to_the_range():
    """Two samples at 6.2 rad/s (inside [-2 pi, 2 pi]) with a clamped spline that overshoots
    above 2 pi between them: refused, naming the values."""
    spec = {"kind": "table", "t": [0.0, 1.0, 2.0, 3.0], "value": [0.0, 6.2, 6.2, 0.0]}
    parse_signal("commands.w", spec, level=RANGES["commands.w"])  # linear: within the range
    with pytest.raises(ScenarioError, match=r"commands\.w\.value: the cubic spline .* reaches"):
        parse_signal("commands.w", {**spec, "interpolation": "cubic"}, level=RANGES["commands.w"])


COG = {**TABLE, "value": [0.0, 0.02, -0.01, 0.0]}


@pytest.mark.parametrize(("data", "key", "at_1s"), [
    ({"commands": {"v": TABLE}}, "v", 0.3),
    ({"commands": {"q0": {**TABLE, "unit": "deg"}}}, "q0", math.radians(0.3)),
    ({"controller": {"arm_task": "cog"}, "commands": {"x_cog": COG, "z_cog": COG}}, "x_cog", 0.02),
    ({"controller": {"arm_task": "cog"}, "commands": {"x_cog": COG, "z_cog": COG}}, "z_cog", 0.02),
])  # fmt: skip
def test_every_planar_command_takes_a_table(data, key, at_1s):
    sc = parse_scenario(data)
    assert sc.commands[key].kind == "table"
    assert sc.commands[key](1.0)[0] == pytest.approx(at_1s)


def test_every_3d_command_takes_a_table():
    cog = {**TABLE, "value": [0.0, 0.01, 0.0, 0.0], "about": "start"}
    ctrl = parse_scenario({"robot": "z1", "controller": {"arm_task": "cog"}, "commands": {
        "v": TABLE, "w": TABLE, "x_cog": cog, "y_cog": cog, "z_cog": cog}}).control  # fmt: skip
    assert ctrl.v(1.0)[0] == ctrl.w(1.0)[0] == pytest.approx(0.3)
    assert all(ctrl.cog[a](1.0)[0] == pytest.approx(0.01) for a in "xyz")
    assert all(ctrl.cog[a].about == "start" for a in "xyz")
    pitch = parse_scenario({"robot": "z1", "commands": {
        "q0": {**TABLE, "unit": "deg", "about": "equilibrium"}}})  # fmt: skip
    assert pitch.control.q0(1.0)[0] == pytest.approx(math.radians(0.3))
    torques = parse_scenario({"robot": "z1", "commands": {
        "tau_r": TABLE, "tau_l": TABLE, "arm": [TABLE] * 6}})  # fmt: skip
    assert torques.commands["tau_r"](1.0)[0] == torques.commands["arm"][5](1.0)[0] == 0.3
    with pytest.raises(ScenarioError, match=r"scenario\.commands\.arm\[2\]\.value\[1\]"):
        parse_scenario({"robot": "z1", "commands": {
            "arm": [0, 0, {**TABLE, "value": [0, 1e3, 0, 0]}, 0, 0, 0]}})  # fmt: skip


def test_a_sweep_sets_a_tables_value_by_key_path(tmp_path):
    """sim/sweep/paths.py addresses list items, so a sweep axis ``commands.w.value[1]`` sets
    one sample of a table; every point is validated as a scenario, naming the sample."""
    base = tmp_path / "base.toml"
    base.write_text('robot = "z1"\n[commands]\nw = { kind = "table", t = [0.0, 1.0, 2.0], '
                    "value = [0.0, 0.3, 0.0] }\n")  # fmt: skip
    axis = {"path": "commands.w.value[1]", "values": [0.1, 0.5]}
    spec = parse_spec({"base": "base.toml", "axes": [axis]}, tmp_path)
    points = list(expand(spec))
    assert [parse_scenario(p.scenario).control.w(1.0)[0] for p in points] == [0.1, 0.5]
    with pytest.raises(ScenarioError, match=r"commands\.w\.value\[1\]: must be in \[-6\.283"):
        parse_spec({"base": "base.toml", "axes": [{**axis, "values": [0.1, 9.0]}]}, tmp_path)


def test_a_3d_run_turns_by_a_table_w():
    """The z1 keeps station and turns by a linear table w: the heading rate follows the
    table and the heading ends at its integral."""
    table = {"kind": "table", "t": [0.5, 1.5, 2.5, 3.0], "value": [0.0, 0.6, 0.6, 0.0]}
    sc = parse_scenario({"robot": "z1", "duration": 4.0, "initial": {"q0_deg": "equilibrium",
                         "q_deg": [0.0, 85.0, -82.5, 0.0, 0.0, 0.0]},
                         "controller": {"arm_task": "hold"}, "commands": {"w": table}})  # fmt: skip
    res = run_scenario(sc)
    assert res.log.status == "balanced"
    c = res.log.columns
    expected = np.interp(c["t"], table["t"], table["value"])
    assert np.max(np.abs(c["w_cmd"] - expected)) < 1e-9
    assert np.max(np.abs(c["dpsi"] - expected)) < 0.02  # measured: 0.0019 rad/s
    integral = 0.5 * 0.6 + 0.6 + 0.5 * 0.5 * 0.6  # [rad]
    assert c["psi"][-1] == pytest.approx(integral, abs=1e-3)  # measured: 1.2e-5 rad off


def test_a_planar_run_follows_a_table_pitch():
    q0 = {"kind": "table", "t": [0.5, 1.5, 2.5], "value": [0.0, 2.0, 0.0], "unit": "deg",
          "interpolation": "cubic"}  # fmt: skip
    sc = parse_scenario({"duration": 3.0, "controller": {"arm_task": "hold"},
                         "commands": {"q0": q0}})  # fmt: skip
    res = run_scenario(sc)
    c = res.log.columns
    sig = sc.commands["q0"]
    ref = np.array([sig(t)[0] for t in c["t"]])
    assert np.max(np.abs(ref)) == pytest.approx(math.radians(2.0), rel=1e-6)
    assert np.max(np.abs(c["q0"] - ref)) < math.radians(0.5)  # measured: 0.13 deg


# ------------------------------------------------------------- absolute and relative targets
def test_a_target_says_what_it_is_measured_from():
    """``about`` is kept on the signal; without it a target is absolute (``"origin"``); a
    reference the command does not have is refused, naming the key and the allowed ones."""
    s = parse_signal("commands.x_cog", {"kind": "constant", "value": 0.01, "about": "start"},
                     about=("start",))  # fmt: skip
    assert s.about == s.reference == "start" and s(0.0)[0] == 0.01
    assert s.offset({"start": 0.25}) == 0.25
    bare = parse_signal("commands.x_cog", 0.01, about=("start",))
    assert bare.about is None and bare.reference == "origin" and bare.offset({}) == 0.0
    with pytest.raises(ScenarioError, match=r"^commands\.x_cog\.about: 'equilibrium' is not one "
                       r"of origin, start$"):  # fmt: skip
        parse_signal("commands.x_cog", {"kind": "constant", "value": 0.0,
                                        "about": "equilibrium"}, about=("start",))  # fmt: skip
    with pytest.raises(ScenarioError, match=r"commands\.v: unknown key 'about'"):
        parse_signal("commands.v", {"kind": "constant", "value": 0.0, "about": "start"})


@pytest.mark.parametrize(
    ("key", "spec", "needle"),
    [
        ("x_cog", 0.01, "an offset from where the arm CoG is at t = 0.*about = 'start'"),
        (
            "z_cog",
            {"kind": "step", "time": 1.0, "after": 0.01},
            "an offset from where the arm CoG is at t = 0",
        ),
        (
            "q0",
            {"kind": "sine", "amplitude": 6.0, "frequency": 0.1, "unit": "deg"},
            "the pitch about the static equilibrium.*about = 'equilibrium'",
        ),
    ],
)
def test_the_old_3d_offset_form_is_refused_naming_the_key(key, spec, needle):
    """A 3D target without ``about`` was an offset before 0.3; it is refused, not re-read."""
    data = {"robot": "z1", "controller": {"arm_task": "cog"}, "commands": {key: spec}}
    pattern = (
        rf"^scenario\.commands\.{key}: in a 3D scenario this used to be {needle}.*"
        r'about = "origin" for an absolute'
    )
    with pytest.raises(ScenarioError, match=pattern):
        parse_scenario(data)
    rel = {
        **(spec if isinstance(spec, dict) else {"value": spec}),
        "about": "equilibrium" if key == "q0" else "start",
    }
    assert parse_scenario({**data, "commands": {key: rel}}).control is not None


def test_planar_relative_targets_add_their_reference():
    """Planar ``about = "start"`` / ``"equilibrium"``: the command is the value plus the CoG at
    t = 0 or the static-equilibrium pitch of the initial posture; without about, the value."""
    from twmm_wbc.robot.loading import load_robot
    from twmm_wbc.robot.state import State
    from twmm_wbc.sim.run.experiments import command_references, scenario_command

    robot = sagittal_model(load_robot())
    init = State.planar(q0=0.01, q=np.radians([-30.0, 88.0, 55.0]), dq=np.zeros(3))
    refs = command_references(robot, init)
    cog = robot.arm_cog(*init.reduced(robot.R)).pos
    sine = {"kind": "sine", "amplitude": 0.02, "frequency": 0.1}
    for about, x0 in ((None, 0.0), ("start", float(cog[0]))):
        extra = {} if about is None else {"about": about}
        sc = parse_scenario({"commands": {"q0": {"kind": "constant", "value": 1.0, "unit": "deg",
                                                 "about": "equilibrium"},
                                          "x_cog": {**sine, **extra},
                                          "z_cog": {"kind": "constant", "value": 0.0,
                                                    "about": "start"}}})  # fmt: skip
        cmd = scenario_command(sc, refs)(2.5)
        assert cmd.x_cog == pytest.approx(x0 + 0.02, abs=1e-15)
        assert cmd.dx_cog == pytest.approx(0.0, abs=1e-12)
        assert cmd.z_cog == float(cog[1])
        assert cmd.q0 == pytest.approx(robot.static_equilibrium_pitch(init.q) + math.radians(1))
    assert refs["q0"]["start"] == 0.01
    with pytest.raises(ScenarioError, match=r"about = '(equilibrium|start)' has no value here"):
        scenario_command(sc)  # a relative target needs the run's references
