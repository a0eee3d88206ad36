"""The registries of controller parts, and a balancer from outside the package end to end."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import (
    ARM_TASKS,
    BALANCERS,
    PITCH_MODELS,
    Balancer,
    PhysicalState,
    Registry,
    TwmmInputError,
    WholeBodyController,
    register_balancer,
)
from twmm_wbc.sim.experiments import run_scenario
from twmm_wbc.sim.scenario import ScenarioError, load_scenario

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
    from twmm_wbc.sim import Plant

    c = WholeBodyController(robot, balancer="toy-pd")
    assert isinstance(c.balancer, ToyPD)
    plant = Plant(robot)
    st = PhysicalState(q0=0.02, q=table4, dq=np.zeros(3))
    plant.reset(st)
    c.reset(st)
    for _ in range(1500):
        tau = c.step(plant.state)
        plant.step(tau.tau_w, tau.tau_arm)
    assert c.log()["toy_calls"] == 1500 and not c.fallen
    assert abs(plant.state.q0) < 0.02  # the toy PD balances the robot from 1.1 deg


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
