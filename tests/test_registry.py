"""The registries of controller parts, and a balancer from outside the package end to end."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import run_controller

from twmm_wbc import (
    Balancer,
    Controller,
    State,
    TwmmInputError,
    load_robot,
    register_balancer,
)
from twmm_wbc.control.registry import ARM_TASKS, BALANCERS, PITCH_MODELS, Registry
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import ScenarioError, load_scenario

TOY_SCENARIO = """
name = "toy"
duration = 1.5
[commands]
q0 = { kind = "constant", value = 0.0, unit = "deg" }
[controller]
balancer = "toy-pd"
arm_task = "hold"
"""


class ToyPD(Balancer):
    """A PD on the pitch written outside the package (the tests' toy)."""

    def __init__(self, kp: float = 120.0, kd: float = 14.0):
        self.kp, self.kd = kp, kd
        self.calls = 0

    @classmethod
    def from_config(cls, robot, config):
        return cls()

    def reset(self, terms, meas) -> None:
        self.calls = 0

    def wheel_acceleration(self, q0, dq0, ref, model) -> float:
        self.calls += 1
        return self.kp * (q0 - ref[0]) + self.kd * (dq0 - ref[1])

    def log(self):
        return {"toy_calls": float(self.calls)}


@pytest.fixture
def toy():
    register_balancer("toy-pd", ToyPD)
    yield ToyPD
    BALANCERS.unregister("toy-pd")


def test_builtin_parts_are_registered():
    assert BALANCERS.names()[:3] == ("backstepping", "pd", "lqr")
    assert set(ARM_TASKS.names()) >= {"hold", "cog", "cog-qp"}
    assert set(PITCH_MODELS.names()) >= {"vdip", "model"}
    assert all(BALANCERS.describe().values())  # each has a one-line description


def test_registry_errors_name_the_kind_and_the_names():
    reg = Registry("widget")
    reg.register("a", lambda robot, config: "built")
    assert reg.create("a", None, None) == "built"
    with pytest.raises(TwmmInputError, match=r"widget: 'b' is not a registered widget; .*: a"):
        reg.create("b")
    with pytest.raises(TwmmInputError, match="registered already"):
        reg.register("a", lambda r, c: None)
    reg.register("a", lambda r, c: "new", replace=True)
    assert reg.create("a", None, None) == "new"
    with pytest.raises(TwmmInputError, match="non-empty string"):
        reg.register(" ", lambda r, c: None)


def test_toy_balancer_runs_through_the_controller(toy, robot, table4):

    c = Controller(load_robot(), sagittal=True, balancer="toy-pd")
    assert isinstance(c.balancer, ToyPD)
    plant = run_controller(robot, c, State.planar(q0=0.02, q=table4, dq=np.zeros(3)), 1500)
    assert c.log()["toy_calls"] == 1500 and not c.fallen
    assert abs(plant.state.q0) < 0.02  # the toy PD balances the robot from 1.1 deg


def test_toy_balancer_balances_a_mounted_arm(toy):
    """A balancer registered by a user runs on the 3D controller of a mounted arm (the registry
    builds it from the robot's sagittal view), on the general path."""
    from spatial_helpers import arm_posture, spatial_robot

    from twmm_wbc import Command, Controller, State
    from twmm_wbc.sim.plant.exact import Plant3D

    robot = spatial_robot("z1")
    q = arm_posture(robot)
    q0_eq = robot.static_equilibrium_pitch(q)
    start = State(q0=q0_eq + 0.02, q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot, mu=None)
    plant.reset(start)
    c = Controller(robot, balancer="toy-pd", arm_task="hold")
    assert isinstance(c.balancer, ToyPD)
    c.reset(start)
    cmd = Command(q0=q0_eq)
    for _ in range(1500):
        tau = c.step(plant.state, cmd)
        plant.step(tau)
    assert c.log()["toy_calls"] == 1500 and not c.fallen
    assert abs(plant.state.q0 - q0_eq) < 0.005  # from 1.1 deg off the equilibrium


def test_one_name_builds_the_part_of_each_kind_of_robot():
    from twmm_wbc.control.cog_task import SpatialCoGTask
    from twmm_wbc.control.config import ControllerConfig

    # the CoG task is the 3D one (the paper robot's controller builds it on its 3D model)
    assert ARM_TASKS.robots_of("cog") == ("spatial",) and ARM_TASKS.get("cog") is SpatialCoGTask
    assert ARM_TASKS.robots_of("hold") == ("planar", "spatial")
    assert BALANCERS.names("spatial")[:3] == ("backstepping", "pd", "lqr")

    @ARM_TASKS.register("toy-sway")
    class Sway:  # an arm task of the planar robot only (the registry's default)
        pass

    try:
        assert "toy-sway" not in ARM_TASKS.names("spatial")
        # one config for every robot: the name is refused when it is built for a 3D robot
        assert ControllerConfig(arm_task="toy-sway").arm_task == "toy-sway"
        with pytest.raises(
            TwmmInputError,
            match=r"arm_task: the arm task 'toy-sway' does not "
            r"run on a spatial robot .*for a spatial robot: cog, hold, cog-qp",
        ):
            Controller(load_robot(), arm_task="toy-sway")
    finally:
        ARM_TASKS.unregister("toy-sway")


def test_a_planar_plugin_arm_task_drives_the_paper_robot(robot, table4):
    """An arm task registered for the planar kind only (the registry's default, as the
    architecture's "sway" example) runs on the paper robot driven through its sagittal view:
    built on that view (the SagittalView, as the balancers are), on the general path, its
    joint-1 sine followed by the arm; a controller built that way balances exp1's start."""
    from twmm_wbc import ArmTask
    from twmm_wbc.robot.sagittal import SagittalView
    from twmm_wbc.sim.run.sagittal_setup import controller_options
    from twmm_wbc.sim.scenario.parse import load_scenario

    built_on = []

    @ARM_TASKS.register("toy-sine")
    class Sine(ArmTask):
        command_fields = frozenset()

        def __init__(self, n_arm, dt, kp, kv):
            self.n, self.dt, self.kp, self.kv = n_arm, dt, kp, kv
            self.out = np.zeros(1 + n_arm)

        @classmethod
        def from_config(cls, robot, config):
            built_on.append(robot)
            return cls(robot.n_arm, config.dt, config.arm_kp, config.arm_kv)

        def reset(self, terms, meas):
            self.q_ref, self.t = np.array(meas.q, dtype=float), 0.0

        def accelerations(self, terms, qr, vr, cmd):
            self.t += self.dt
            target = self.q_ref.copy()
            target[0] += 0.2 * np.sin(np.pi * self.t)
            self.out[1:] = self.kp * (target - qr[2:]) - self.kv * vr[2:]
            return self.out

    try:
        ctrl = Controller(load_robot(), sagittal=True, arm_task="toy-sine", estimator=None)
        assert isinstance(ctrl.arm_task, Sine) and not ctrl.compiled
        # built on the controller's robot's sagittal view, not on a planar Pinocchio model
        assert type(built_on[-1]) is SagittalView and built_on[-1] is ctrl.robot.sagittal
        q0 = robot.static_equilibrium_pitch(table4)
        plant = run_controller(robot, ctrl, State.planar(q0=q0, q=table4, dq=np.zeros(3)), 500)
        assert not ctrl.fallen
        # at t = 0.5 s the sine is at its top, 0.2 rad: the joint is near it (a PD lag)
        assert abs(plant.state.q[0] - (table4[0] + 0.2)) < 0.05
        # exp1's controller options (the estimator "auto") with the plugin task: exp1's start
        # (its initial posture, the pitch at 0) is balanced for 2 s
        sc = load_scenario("exp1")
        exp1 = Controller(load_robot(), **{**controller_options(sc), "arm_task": "toy-sine"})
        assert type(built_on[-1]) is SagittalView and built_on[-1] is exp1.robot.sagittal
        q_start = np.array(sc.initial["q"])
        plant = run_controller(robot, exp1, State.planar(q=q_start, dq=np.zeros(3)), 2000)
        assert not exp1.fallen and abs(plant.state.q0) < 0.02  # (q0 is commanded to 0)
    finally:
        ARM_TASKS.unregister("toy-sine")


def test_a_name_takes_one_constructor_per_robot_kind():
    reg = Registry("widget")
    reg.register("a", lambda robot, config: "planar")
    reg.register("a", lambda robot, config: "spatial", robots=("spatial",))

    class Spatial:
        robot_kind = "spatial"
        sagittal = "view"

    assert reg.create("a", None, None) == "planar"
    assert reg.create("a", Spatial(), None) == "spatial"
    with pytest.raises(TwmmInputError, match=r"registered already \(for the spatial robot\)"):
        reg.register("a", lambda r, c: None, robots=("spatial",))
    with pytest.raises(TwmmInputError, match="robots: 'mars' is not a robot kind"):
        reg.register("b", lambda r, c: None, robots=("mars",))
    viewed = Registry("widget", sagittal=True)
    viewed.register("v", lambda robot, config: robot, robots=("spatial",))
    assert viewed.create("v", Spatial(), None) == "view"  # built from the sagittal view


def test_toy_balancer_runs_through_a_scenario_file(toy, tmp_path):
    path = tmp_path / "toy.toml"
    path.write_text(TOY_SCENARIO)
    res = run_scenario(load_scenario(path))
    assert isinstance(res.controller.balancer, ToyPD)
    assert not res.metrics["fallen"] and res.controller.log()["toy_calls"] >= 1500


def test_unregistered_balancer_in_a_scenario_is_named(tmp_path):
    path = tmp_path / "toy.toml"
    path.write_text(TOY_SCENARIO)
    with pytest.raises(ScenarioError, match=r"scenario\.controller\.balancer: 'toy-pd'.*pd"):
        load_scenario(path)


PLUGIN = '''
from twmm_wbc import Balancer, register_balancer


@register_balancer("toy-pd")
class ToyPD(Balancer):
    """A PD on the pitch from a package that is not twmm-wbc."""

    def wheel_acceleration(self, q0, dq0, ref, model):
        return 120.0 * (q0 - ref[0]) + 14.0 * (dq0 - ref[1])
'''


def _plugin_dir(tmp_path):
    """A package on PYTHONPATH that registers a balancer through the twmm_wbc.plugins entry
    points, the way an installed distribution does."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "toy_twmm_plugin.py").write_text(PLUGIN)
    info = site / "toy_twmm_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: toy-twmm-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[twmm_wbc.plugins]\ntoy = toy_twmm_plugin\n")
    return site


def _twmm(args, site, cwd):
    """The console script of this environment (beside its python) in a subprocess."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    script = Path(sys.executable).with_name("twmm")
    assert script.is_file(), f"no console script beside {sys.executable}"
    env = dict(os.environ, PYTHONPATH=str(site))
    return subprocess.run([str(script), *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)  # fmt: skip


def test_toy_balancer_runs_through_twmm_run(tmp_path):
    import json

    site = _plugin_dir(tmp_path)
    scenario = tmp_path / "toy.toml"
    scenario.write_text(TOY_SCENARIO.replace('balancer = "toy-pd"', 'balancer = "pd"'))
    res = _twmm(["run", str(scenario), "--balancer", "toy-pd", "--out", "o", "--no-plot"],
                site, tmp_path)  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "toy: balanced" in res.stdout
    info = json.loads((tmp_path / "o" / "run.json").read_text())
    assert info["controller"]["balancer"] == "toy-pd"
    # the scenario file names it too
    scenario.write_text(TOY_SCENARIO)
    res = _twmm(["run", str(scenario), "--out", "o2", "--no-plot"], site, tmp_path)
    assert res.returncode == 0, res.stderr
    # without the plugin the name is unknown: exit 2, one line naming the flag
    res = _twmm(["run", str(scenario), "--balancer", "toy-pd", "--out", "o3"], tmp_path, tmp_path)
    assert res.returncode == 2 and not (tmp_path / "o3").exists()
    assert res.stderr.startswith("twmm: error: scenario.controller.balancer: 'toy-pd'")


def test_a_broken_plugin_is_an_input_error(tmp_path):
    site = _plugin_dir(tmp_path)
    (site / "toy_twmm_plugin.py").write_text("raise RuntimeError('broken on purpose')\n")
    res = _twmm(["model"], site, tmp_path)
    assert res.returncode == 2
    assert "plugin 'toy'" in res.stderr and "broken on purpose" in res.stderr
