"""What an arm task declares decides what a scenario may set for it: its ``config_keys`` (the
QP task's ``qp_backend``, ``qp_fast``) and its ``command_fields`` (the CoG commands), so a
user's registered task is taken as the shipped one of the same declarations."""

from __future__ import annotations

import argparse

import pytest

from twmm_wbc.control.cog_qp import SpatialQPCoGTask
from twmm_wbc.control.interfaces import ArmTask
from twmm_wbc.control.registry import ARM_TASKS, register_arm_task
from twmm_wbc.sim.cli.common import OPTIONS, apply_controller_flags
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.arm_tasks import task_config_keys
from twmm_wbc.sim.scenario.overrides import with_controller
from twmm_wbc.sim.scenario.parse import ScenarioError, load_scenario, parse_scenario

CONSTANT = {"kind": "constant", "value": 0.0, "unit": "deg"}


@pytest.fixture
def my_qp():
    """A user's QP arm task: the shipped one, subclassed, under a name of its own."""

    @register_arm_task("my-qp", robots=("spatial",))
    class MyQP(SpatialQPCoGTask):
        """A user's QP CoG task."""

    yield MyQP
    ARM_TASKS.unregister("my-qp")


@pytest.fixture
def still():
    """A user's arm task that reads no command and declares no keys."""

    @register_arm_task("still", robots=("planar", "spatial"))
    class Still(ArmTask):
        """A user's task that holds nothing in particular."""

        def reset(self, terms, meas) -> None:
            pass

        def accelerations(self, terms, qr, vr, cmd):
            raise NotImplementedError

    yield Still
    ARM_TASKS.unregister("still")


def _flags(**given) -> argparse.Namespace:
    return argparse.Namespace(**({n: None for n in (*OPTIONS, "qp_fast")} | given))


def test_the_declared_keys_are_the_registered_class_s():
    assert task_config_keys("cog-qp") == {"qp_backend", "qp_fast"}
    assert task_config_keys("cog") == task_config_keys("hold") == frozenset()


def test_a_users_qp_task_takes_the_qp_keys_from_a_file_and_the_flags(my_qp):
    assert task_config_keys("my-qp", "spatial") == {"qp_backend", "qp_fast"}
    qp = {"arm_task": "my-qp", "qp_backend": "osqp", "qp_fast": False}
    data = {"duration": 0.05, "commands": {"q0": CONSTANT}, "controller": qp}
    sc = parse_scenario(data, "mine")
    assert (sc.controller["qp_backend"], sc.controller["qp_fast"]) == ("osqp", False)
    flagged = apply_controller_flags(_flags(arm_task="my-qp", qp_backend="osqp"),
                                     load_scenario("exp1"))  # fmt: skip
    assert (flagged.controller["arm_task"], flagged.controller["qp_backend"]) == ("my-qp", "osqp")
    # switching to it keeps the file's QP keys, as switching to cog-qp does
    shipped = parse_scenario(dict(data, controller={"arm_task": "cog-qp", "qp_backend": "osqp"}))
    assert with_controller(shipped, {"arm_task": "my-qp"}).controller["qp_backend"] == "osqp"
    assert "qp_backend" not in with_controller(shipped, {"arm_task": "cog"}).source["controller"]
    res = run_scenario(sc)
    assert res.controller_record["arm_task"] == "my-qp"
    assert res.controller_record["arm_task_solver"] == "qp:osqp"


def test_a_users_qp_task_on_a_3d_robot_gets_the_default_backend(my_qp):
    from twmm_wbc.control.cog_qp import default_qp_backend

    data = {"robot": "z1", "duration": 0.05, "commands": {"v": 0.0},
            "controller": {"arm_task": "my-qp"}}  # fmt: skip
    assert parse_scenario(data).control.settings["qp_backend"] == default_qp_backend()


def test_a_task_without_the_qp_keys_refuses_them_as_today(still):
    data = {"duration": 0.05, "commands": {"q0": CONSTANT},
            "controller": {"arm_task": "still", "qp_backend": "osqp"}}  # fmt: skip
    with pytest.raises(ScenarioError, match=r"^scenario\.controller\.qp_backend: only the arm "
                       r"task 'cog-qp' uses a QP solver, and arm_task is 'still'$"):  # fmt: skip
        parse_scenario(data)


def test_a_task_that_reads_no_cog_command_refuses_x_cog_as_today(still):
    x = {"kind": "constant", "value": 0.0, "about": "start"}
    data = {"duration": 0.05, "commands": {"x_cog": x}, "controller": {"arm_task": "still"}}
    with pytest.raises(ScenarioError, match=r"^scenario\.commands\.x_cog: the arm task 'still' "
                       r"does not read CoG commands \(CoG tasks: cog, cog-qp\)$"):  # fmt: skip
        parse_scenario(data)
    spatial = {"robot": "z1", "duration": 0.05, "commands": {"v": 0.0, "x_cog": x},
               "controller": {"arm_task": "still"}}  # fmt: skip
    with pytest.raises(ScenarioError, match=r"x_cog: the arm task 'still' holds the joint "
                       "posture and reads no CoG command"):  # fmt: skip
        parse_scenario(spatial)


def test_the_config_checks_a_user_qp_task_s_backend(my_qp):
    """ControllerConfig's early check of the QP backend asks the task's declarations too, so
    a user's QP task with a backend that is not installed is refused when the config is built,
    naming the field, as the shipped ``"cog-qp"`` is."""
    from twmm_wbc import ControllerConfig, TwmmInputError

    for task in ("cog-qp", "my-qp"):
        with pytest.raises(TwmmInputError, match="qp_backend: 'no-such-solver'"):
            ControllerConfig(arm_task=task, qp_backend="no-such-solver")
    ControllerConfig(arm_task="cog", qp_backend="no-such-solver")  # (a task without a QP)
