"""3D scenarios (robot = NAME): parsed with the named robot's ranges, every error a key path."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from twmm_wbc.sim.scenario.deprecated import ARM_GRAVITY_HOLD
from twmm_wbc.sim.scenario.parse import Scenario, ScenarioError, load_scenario, parse_scenario

EXAMPLES = __import__("pathlib").Path(__file__).resolve().parent.parent / "examples" / "scenarios"


def test_a_robot_key_makes_a_3d_scenario_and_none_keeps_the_planar_one():
    sc = parse_scenario({"robot": "z1", "duration": 1.0, "initial": {"v": 0.5, "psi_deg": 90},
                         "commands": {"tau_r": 1.0}, "plant": {"mu": 0.8}})  # fmt: skip
    assert isinstance(sc, Scenario) and sc.kind == "3d" and sc.robot == "z1"
    assert sc.initial["v"] == 0.5 and sc.initial["psi"] == pytest.approx(math.pi / 2)
    assert sc.commands["tau_r"](0.3)[0] == 1.0 and sc.commands["tau_l"](0.3)[0] == 0.0
    assert sc.commands["arm"] == ARM_GRAVITY_HOLD and sc.plant["mu"] == 0.8
    assert sc.fall_limit == pytest.approx(math.radians(30.0))
    assert parse_scenario({"duration": 1.0}).kind == "planar"


def test_equilibrium_pitch_and_per_joint_arm_signals():
    from twmm_wbc.sim.scenario.robots import load_robot3d

    q = [0.0, 30.0, -30.0, 0.0, 0.0, 0.0]
    arm = [0.0, {"kind": "ramp", "start": 0.0, "stop": 1.0, "to": 5.0}, 0.0, 0.0, 0.0, 0.0]
    sc = parse_scenario({"robot": "z1", "initial": {"q0_deg": "equilibrium", "q_deg": q},
                         "commands": {"arm": arm}})  # fmt: skip
    expected = load_robot3d("z1").static_equilibrium_pitch([math.radians(v) for v in q])
    assert sc.initial["q0"] == pytest.approx(expected, abs=1e-12)
    assert sc.commands["arm"][1](0.5)[0] == pytest.approx(2.5)


def test_the_panda_defaults_to_its_zero_posture_within_its_limits():
    sc = parse_scenario({"robot": "panda"})
    assert sc.initial["q"][3] < 0.0  # joint 4 excludes 0: the nearest limit


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("z1-*.toml")), ids=lambda p: p.stem)
def test_the_shipped_3d_examples_load(path):
    sc = load_scenario(path)
    assert isinstance(sc, Scenario) and sc.name == path.stem


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ({"robot": "r2d2"}, "scenario.robot: 'r2d2' is not one of paper, kinova, panda, ur5, z1"),
        ({"robot": 3}, "scenario.robot: 3 (not a name) is not one of paper"),
        ({"robot": "z1", "initial": {"q_deg": [0.0, 0.0, 0.0]}},
         "scenario.initial.q_deg: expected a list of 6 angles in degrees, one per joint"),
        ({"robot": "z1", "initial": {"q_deg": [0.0, 0.0, 0.0, 0.0, 0.0, 170.0]}},
         "scenario.initial.q_deg[5]: must be in [-160, 160] deg"),
        ({"robot": "z1", "plant": {"mu": 0.0}}, "scenario.plant.mu: must be in (0, 2] N/N"),
        ({"robot": "z1", "plant": {"mu": -0.3}}, "scenario.plant.mu: must be in (0, 2] N/N"),
        ({"robot": "z1", "plant": {"friction": 0.8}}, "scenario.plant: unknown key 'friction'"),
        ({"robot": "z1", "speed": 1.0}, "scenario: unknown key 'speed'"),
        ({"robot": "z1", "initial": {"dx": 1.0}},
         "scenario.initial.dx: applies on the sagittal plant only, and this scenario runs on "
         "'exact': a 3D plant starts from its forward speed along the heading: write v"),
        ({"robot": "z1", "commands": {"speed": 1.0}}, "scenario.commands: unknown key 'speed'"),
        ({"robot": "z1", "commands": {"tau_r": 25.0}},
         "scenario.commands.tau_r: must be in [-20, 20] N m"),
        ({"robot": "z1", "commands": {"tau_l": {"kind": "hold"}}},
         "scenario.commands.tau_l.kind: 'hold' is not one of constant, step, ramp, sine"),
        ({"robot": "z1", "commands": {"arm": "limp"}}, "scenario.commands.arm: 'limp' is not"),
        ({"robot": "z1", "commands": {"arm": [0.0, 0.0]}},
         "scenario.commands.arm: expected 'gravity-hold' or a list of 6 torque signals"),
        ({"robot": "z1", "commands": {"arm": [0.0, 61.0, 0.0, 0.0, 0.0, 0.0]}},
         "scenario.commands.arm[1]: must be in [-60, 60] N m"),
        ({"robot": "z1", "controller": {"estimator": "rls"}},
         "scenario.controller.estimator: 'rls' is not one of auto, none, payload-rls"),
        ({"robot": "z1", "controller": {"balancer": "mpc"}},
         "scenario.controller.balancer: 'mpc' is not one of backstepping, pd, lqr"),
        ({"robot": "z1", "initial": {"q0_deg": "upright"}},
         "scenario.initial.q0_deg: expected a number in deg or 'equilibrium'"),
        ({"robot": "z1", "initial": {"v": 9.0}}, "scenario.initial.v: must be in [-5, 5] m/s"),
        ({"robot": "z1", "initial": {"psi_deg": math.inf}}, "scenario.initial.psi_deg: must be"),
        ({"robot": "z1", "duration": 0.0}, "scenario.duration: must be in (0, "),
    ],
)  # fmt: skip
def test_bad_3d_keys_name_their_path(doc, needle):
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(doc)
    assert needle in str(exc.value)


def test_a_scenario_names_a_preset_file_from_its_own_folder(tmp_path, monkeypatch):
    """``robot = "robots/mine.toml"``: a user's preset file, found from the scenario file's
    folder whatever the working directory; a missing or bad one is refused naming the key."""
    from twmm_wbc.robot.presets import _presets_dir

    (tmp_path / "robots").mkdir()
    text = (_presets_dir() / "z1.toml").read_text().replace("body_mass = 8.0", "body_mass = 9.0")
    (tmp_path / "robots" / "mine.toml").write_text(text)
    (tmp_path / "sc.toml").write_text('robot = "robots/mine.toml"\nduration = 0.05\n')
    monkeypatch.chdir("/")
    sc = load_scenario(tmp_path / "sc.toml")
    assert sc.robot == str((tmp_path / "robots" / "mine.toml").resolve())
    from twmm_wbc.robot.mount import mount_arm
    from twmm_wbc.sim.run.experiments import run_scenario

    res = run_scenario(sc)  # an open-loop run of 50 ms on the user's robot
    assert (
        res.robot.name == "mine"
        and res.log.t_end == pytest.approx(0.05)
        and res.log.status == "balanced"
    )
    assert res.robot.body_mass == pytest.approx(mount_arm("z1").body_mass + 1.0, abs=1e-12)
    (tmp_path / "gone.toml").write_text('robot = "robots/gone.toml"\nduration = 0.05\n')
    with pytest.raises(ScenarioError, match=r"scenario\.robot: the preset file 'robots/gone"):
        load_scenario(tmp_path / "gone.toml")
    (tmp_path / "robots" / "bad.toml").write_text(text.replace("tip =", "tipp ="))
    (tmp_path / "bad.toml").write_text('robot = "robots/bad.toml"\nduration = 0.05\n')
    with pytest.raises(ScenarioError, match=r"scenario\.robot: preset .*unknown key arm\.tipp"):
        load_scenario(tmp_path / "bad.toml")


@pytest.mark.parametrize("name", ["kinova", "panda", "ur5", "z1"])
def test_a_preset_without_q_deg_starts_at_its_ready_posture(name):
    """The default start posture is the preset's ready one (the Kinova's clipped zero posture
    used to be refused by its own range check, 46.99999999998 < 47 deg)."""
    from twmm_wbc.sim.scenario.robots import load_robot3d

    sc = parse_scenario({"robot": name, "commands": {"v": 0.0}})
    expected = load_robot3d(name).ready
    assert sc.initial["q"] == pytest.approx(list(expected), abs=1e-9)


def test_a_singular_start_posture_is_refused_naming_q_deg():
    with pytest.raises(ScenarioError, match=r"scenario\.initial\.q_deg: the CoG task is singular"):
        parse_scenario({"robot": "paper", "commands": {"v": 0.0}})
    held = {"robot": "paper", "commands": {"v": 0.0}, "controller": {"arm_task": "hold"}}
    assert parse_scenario(held).initial["q"] == [0.0, 0.0, 0.0]  # no CoG task: allowed
    with pytest.raises(ScenarioError, match=r"scenario\.initial\.q_deg: the CoG task is singular"):
        parse_scenario({"initial": {"q_deg": [0.0, 0.0, 0.0]}, "controller": {"arm_task": "cog"}})


def test_a_preset_file_without_a_ready_posture_starts_at_zero_clipped_to_its_limits(tmp_path):
    from twmm_wbc.robot.presets import _presets_dir

    text = (_presets_dir() / "kinova.toml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("ready_deg")]
    (tmp_path / "my_kinova.toml").write_text("\n".join(lines))
    sc = parse_scenario({"robot": str(tmp_path / "my_kinova.toml")})  # the limits' own values
    assert sc.initial["q"][1] == pytest.approx(math.radians(47.0), abs=1e-12)


def test_a_controlled_3d_scenario_takes_the_planar_sensors_table():
    doc = {"robot": "z1", "commands": {"v": 0.0},
           "sensors": {"seed": 3, "q0": {"rate": 200.0, "dropouts": [[0.5, 0.1]]},
                       "dq0": {"frozen": [[1.0, 0.1]]}}}  # fmt: skip
    sc = parse_scenario(doc)
    assert sc.sensors["q0"].rate == 200.0 and sc.sensors["q0"].dropouts == ((0.5, 0.1),)
    assert sc.sensors["dq0"].frozen == ((1.0, 0.1),) and sc.sensor_seed == 3


@pytest.mark.parametrize(
    "doc, needle",
    [
        ({"robot": "z1", "sensors": {"q0": {"rate": 100.0}}},
         "scenario.sensors: an open-loop torque schedule measures nothing"),
        ({"robot": "z1", "commands": {"v": 0.0}, "sensors": {"q0": {"frozen": [[0.5]]}}},
         "scenario.sensors.q0.frozen[0]: expected [start, duration]"),
        ({"robot": "z1", "commands": {"v": 0.0}, "sensors": {"q": {}}},
         "scenario.sensors: unknown key 'q'"),
    ],
)  # fmt: skip
def test_bad_3d_sensors_name_their_key(doc, needle):
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(doc)
    assert needle in str(exc.value)


def test_the_terrain_and_the_speed_source_parse():
    doc = {"robot": "z1", "commands": {"v": 0.3},
           "plant": {"engine": "mujoco", "slope_deg": 5.0, "slope_x": 1.0,
                     "bumps": [{"height": 0.01, "x": 0.3}]},
           "sensors": {"v": {"source": "encoders+imu", "blend_s": 0.5,
                             "slip_speed": False}}}  # fmt: skip
    pytest.importorskip("mujoco")
    sc = parse_scenario(doc)
    assert sc.plant["slope_deg"] == 5.0 and sc.plant["slope_x"] == 1.0
    assert sc.plant["bumps"][0].height == 0.01 and sc.plant["bumps"][0].length == 0.1
    assert sc.speed["source"] == "encoders+imu" and sc.speed["traction"].blend == 0.5
    assert sc.speed["traction"].slip_speed is None and sc.sensors == {}
    flat = parse_scenario({"robot": "z1", "commands": {"v": 0.3}})
    assert flat.speed is None and flat.plant["slope_deg"] == 0.0 and flat.plant["bumps"] == ()


def test_the_traction_cap_and_the_accelerometer_parse():
    """[controller] traction_mu reaches the controller's config (absent: no cap); the
    accelerometer's noise and bias are kept with the fused source."""
    doc = {"robot": "z1", "commands": {"v": 0.3}, "controller": {"traction_mu": 0.05},
           "sensors": {"v": {"source": "encoders+imu", "accel_noise": 0.05,
                             "accel_bias": 0.02}}}  # fmt: skip
    sc = parse_scenario(doc)
    assert sc.control.config(sc.dt, sc.fall_limit).traction_mu == 0.05
    assert (sc.speed["accel_noise"], sc.speed["accel_bias"]) == (0.05, 0.02)
    plain = parse_scenario({"robot": "z1", "commands": {"v": 0.3}})
    assert plain.control.config(plain.dt, plain.fall_limit).traction_mu is None


def test_the_end_effector_gains_parse():
    """[controller] ee_kp, ee_kv reach the end-effector task's gains (absent: its defaults,
    each key on its own)."""
    from twmm_wbc.control.ee_task import EETaskGains

    doc = {"robot": "z1", "commands": {"v": 0.3}, "controller": {"ee_kp": 2500.0, "ee_kv": 100.0}}
    sc = parse_scenario(doc)
    ee = sc.control.config(sc.dt, sc.fall_limit).ee
    assert (ee.kp, ee.kv) == (2500.0, 100.0) and ee.damping == EETaskGains().damping
    half = parse_scenario(doc | {"controller": {"ee_kv": 60.0}})
    ee = half.control.config(half.dt, half.fall_limit).ee
    assert (ee.kp, ee.kv) == (EETaskGains().kp, 60.0)
    plain = parse_scenario({"robot": "z1", "commands": {"v": 0.3}})
    assert plain.control.config(plain.dt, plain.fall_limit).ee == EETaskGains()


def test_the_learnt_lean_reaches_the_velocity_loop():
    """[controller] k_lean sets the 3D velocity loop's learnt-lean rate and nothing else of
    its gains; absent, the loop is the default one, which learns none."""
    from spatial_helpers import spatial_robot

    from twmm_wbc.control.config import STATION_KEEPING
    from twmm_wbc.control.controller import Controller

    sc = parse_scenario({"robot": "z1", "commands": {"v": 0.3}, "controller": {"k_lean": 1.5}})
    config = sc.control.config(sc.dt, sc.fall_limit)
    assert config.velocity == replace(STATION_KEEPING, k_lean=1.5)
    robot = spatial_robot("z1")
    assert Controller(robot, config).velocity_loop.gains.k_lean == 1.5
    plain = parse_scenario({"robot": "z1", "commands": {"v": 0.3}})
    config = plain.control.config(plain.dt, plain.fall_limit)
    assert config.velocity is None
    assert Controller(robot, config).velocity_loop.gains == STATION_KEEPING


@pytest.mark.parametrize(
    "extra, needle",
    [
        ({"plant": {"slope_deg": 5.0}},
         'scenario.plant.slope_deg: the exact plant rolls on a flat floor; a slope or a bump '
         'needs engine = "mujoco"'),
        ({"plant": {"bumps": [{"height": 0.01, "x": 1.0}]}}, "scenario.plant.bumps: the exact"),
        ({"plant": {"slope_deg": 31.0}}, "scenario.plant.slope_deg: must be in [-30, 30] deg"),
        ({"plant": {"bumps": [{"height": 0.01}]}}, "scenario.plant.bumps[0].x: missing"),
        ({"plant": {"bumps": [{"height": 0.5, "x": 0.0}]}},
         "scenario.plant.bumps[0].height: must be in (0, 0.2] m"),
        ({"plant": {"bumps": [{"height": 0.01, "x": 0.0, "width": 1.0}]}},
         "scenario.plant.bumps[0]: unknown key 'width'"),
        ({"plant": {"bumps": {"height": 0.01, "x": 0.0}}},
         "scenario.plant.bumps: expected an array of at most 100 tables"),
        ({"sensors": {"v": {"source": "gps"}}},
         "scenario.sensors.v.source: 'gps' is not one of truth, encoders, encoders+imu"),
        ({"sensors": {"v": {"source": "encoders", "blend_s": 0.1}}},
         "scenario.sensors.v.blend_s: only the fused source"),
        ({"sensors": {"v": {"source": "encoders+imu", "slip_speed": 0.0}}},
         "scenario.sensors.v.slip_speed: must be in (0, 5] m/s"),
        ({"sensors": {"v": {"source": "encoders", "accel_noise": 0.05}}},
         "scenario.sensors.v.accel_noise: only the fused source"),
        ({"sensors": {"v": {"source": "encoders+imu", "accel_bias": 6.0}}},
         "scenario.sensors.v.accel_bias: must be in [-5, 5] m/s^2"),
        ({"sensors": {"v": {"source": "encoders+imu", "accel_noise": -0.1}}},
         "scenario.sensors.v.accel_noise: must be in [0, 10] m/s^2"),
        ({"controller": {"traction_mu": 0.0}},
         "scenario.controller.traction_mu: must be in (0, 2] N/N"),
        ({"controller": {"traction_mu": "wet"}}, "scenario.controller.traction_mu: "),
        ({"controller": {"ee_kp": 0.0}}, "scenario.controller.ee_kp: must be in (0, 5000] 1/s^2"),
        ({"controller": {"ee_kv": 300.0}}, "scenario.controller.ee_kv: must be in (0, 200] 1/s"),
        ({"controller": {"k_lean": -0.5}}, "scenario.controller.k_lean: must be in [0, 10] 1/s"),
        ({"controller": {"k_lean": "fast"}}, "scenario.controller.k_lean: "),
    ],
)  # fmt: skip
def test_bad_terrain_and_speed_keys_name_their_path(extra, needle):
    doc = {"robot": "z1", "commands": {"v": 0.3}} | extra
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(doc)
    assert needle in str(exc.value)


# ---------------------------------------------------------------- the planar tables in 3D
def _z1_held(**over) -> dict:
    doc = {"robot": "z1", "duration": 0.5, "commands": {"v": 0.0},
           "initial": {"q0_deg": "equilibrium", "q_deg": [0, 85.0, -82.5, 0, 0, 0]}}  # fmt: skip
    doc.update(over)
    return doc


def test_the_planar_tables_parse_for_the_z1():
    from twmm_wbc.sim.scenario.robots import load_robot3d, nominal_masses

    masses = list(nominal_masses(load_robot3d("z1"))["link_masses"])
    masses[5] *= 1.2
    sc = parse_scenario(_z1_held(
        model_errors={"link_masses": masses, "body_mass": 8.0},
        plant={"wheel_mass": 2.2, "payloads": [{"mass": 0.5, "start": 0.2, "stop": 0.4}]},
        disturbances=[{"link": "ee", "force": [10.0, -5.0, 0.0], "start": 0.1, "duration": 0.1}],
    ))  # fmt: skip
    assert sc.model_errors["link_masses"][5] == pytest.approx(masses[5])
    assert sc.model_errors["body_mass"] == 8.0 and sc.plant["wheel_mass"] == 2.2
    assert sc.payloads[0].mass == 0.5 and sc.payloads[0].stop == 0.4
    assert sc.disturbances[0].link == "ee" and sc.disturbances[0].force == (10.0, -5.0, 0.0)


@pytest.mark.parametrize(("over", "message"), [
    ({"model_errors": {"l0": 0.2}}, r"scenario\.model_errors\.l0: this robot's model cannot "
                                    r"change l0.*body_mass, wheel_mass, link_masses"),
    ({"plant": {"link_lengths": [0.1] * 6}}, r"scenario\.plant\.link_lengths: this robot's"),
    ({"model_errors": {"bogus": 1.0}}, r"scenario\.model_errors: unknown key 'bogus'"),
    ({"model_errors": {"body_mass": 800.0}}, r"scenario\.model_errors\.body_mass: must be in"),
    ({"model_errors": {"link_masses": [1.0, 1.0]}},
     r"scenario\.model_errors\.link_masses: expected a list of 6 values"),
    ({"disturbances": [{"link": "nowhere", "force": [1.0, 0.0, 0.0]}]},
     r"scenario\.disturbances\[0\]\.link: 'nowhere' is not a link of z1; links: .*\bee\b"),
    ({"disturbances": [{"link": "body", "force": [1.0, 0.0]}]},
     r"scenario\.disturbances\[0\]\.force: expected \[fx, fy, fz\] in N"),
    ({"plant": {"payloads": [{"start": 0.1}]}}, r"scenario\.plant\.payloads\[0\]\.mass: missing"),
    ({"plant": {"slope": 1.0}}, r"scenario\.plant: unknown key 'slope'"),
])  # fmt: skip
def test_a_bad_key_of_the_planar_tables_is_named_for_the_z1(over, message):
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(_z1_held(**over))


def test_model_errors_need_a_controller_and_payload_events_the_exact_engine():
    torque = {"robot": "z1", "duration": 0.5, "commands": {"tau_r": 0.0}}
    with pytest.raises(ScenarioError, match=r"scenario\.model_errors: an open-loop torque"):
        parse_scenario(dict(torque, model_errors={"body_mass": 8.0}))
    pushed = parse_scenario(dict(torque, disturbances=[{"link": "body", "force": [5.0, 0, 0]}]))
    assert len(pushed.disturbances) == 1  # a push on a torque schedule is fine
    pytest.importorskip("mujoco")
    with pytest.raises(ScenarioError, match=r"scenario\.plant\.payloads: the 'mujoco' engine"):
        parse_scenario(_z1_held(plant={"engine": "mujoco", "payloads": [{"mass": 0.5}]}))


def test_a_planned_cog_beyond_the_plan_span_is_refused_naming_the_window_stop():
    """With cog_targets = "plan" the CoG is planned over the windows before the run; an open
    window of a long run (its stop defaults to the duration) is refused at load, naming the
    key, and the same window with a stop inside the limit loads."""
    window = {"start": 0.0, "frame": "vehicle", "ramp": 1.0, "point": [0.3, 0.0, 0.5]}
    doc = {"robot": "z1", "duration": 600.0, "initial": {"v": 0.0},
           "controller": {"arm_task": "cog", "cog_targets": "plan"},
           "commands": {"v": 0.0, "ee": [window]}}  # fmt: skip
    with pytest.raises(ScenarioError, match=r"commands\.ee\[0\]\.stop: .* at most 120 s"):
        parse_scenario(doc)
    doc["commands"]["ee"] = [{**window, "stop": 10.0}]
    assert parse_scenario(doc).duration == 600.0
