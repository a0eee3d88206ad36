"""TickLog and the controllers' log_values: chosen log entries read without the dict are the
log's own values, for the planar and the 3D robot, after a fall, with parts replaced, and for
parts that declare their names (``log_names`` / ``log_into``: no dict a tick)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.control.tick_log import TickLog, declared_names
from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.state import State
from twmm_wbc.sim import Plant


class _Part:
    def __init__(self, entries: dict[str, float]):
        self.entries = entries
        self.calls = 0

    def log(self) -> dict[str, float]:
        self.calls += 1
        return dict(self.entries)


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def test_read_gives_the_values_build_has_a_later_source_winning():
    a, b = _Part({"z1": 1.0, "q0_cmd": 5.0}), _Part({"z1": 2.0, "w": 3.0})
    own = {"q0_cmd": lambda: 0.5, "x_cog": lambda: 0.25}
    log = TickLog(own, lambda: (a, None, b))
    built = log.build()
    assert built == {"q0_cmd": 5.0, "x_cog": 0.25, "z1": 2.0, "w": 3.0}
    assert list(built) == ["q0_cmd", "x_cog", "z1", "w"]  # the own entries' order first
    names = ("w", "z1", "x_cog", "missing", "q0_cmd")
    out = np.zeros(len(names))
    a.calls = b.calls = 0
    log.read(names, out)
    assert [_same(v, built.get(n, math.nan)) for n, v in zip(names, out, strict=True)] == [True] * 5
    assert math.isnan(out[3])
    a.calls = b.calls = 0
    listed = [0.0] * len(names)  # a list works as well
    log.read(names, listed)
    assert listed[:3] == [3.0, 2.0, 0.25] and listed[4] == 5.0
    assert b.calls == 1 and a.calls == 1  # planned once: one log() of each part a read
    log.read(("x_cog",), listed)  # (planned: each part's names asked once)
    a.calls = b.calls = 0
    log.read(("x_cog",), listed)
    assert listed[0] == 0.25 and a.calls == b.calls == 0  # a part no name needs: not asked


def test_read_follows_a_part_replaced_on_the_controller():
    holder = {"part": _Part({"margin": 1.0})}
    log = TickLog({"margin": lambda: 9.0}, lambda: (holder["part"],))
    out = [0.0]
    log.read(("margin",), out)
    assert out == [1.0]
    holder["part"] = _Part({"other": 2.0})  # no longer has it: the own entry again
    log.read(("margin",), out)
    assert out == [9.0]


class _Declared(_Part):
    """A part that declares its names and writes them into a handed array."""

    log_names = ("a", "b", "c")

    def __init__(self, values: tuple[float, float, float]):
        super().__init__(dict(zip(self.log_names, values, strict=True)))
        self.values, self.writes = values, 0

    def log_into(self, out, start: int = 0) -> None:
        self.writes += 1
        out[start : start + 3] = self.values


class _LogOnly(_Declared):
    """A subclass that changed log() alone: its dict is what it logs."""

    def log(self) -> dict[str, float]:
        return {**super().log(), "d": 4.0}


def test_a_declared_part_is_read_without_its_dict():
    part = _Declared((1.0, 2.0, 3.0))
    assert declared_names(part) == ("a", "b", "c")
    log = TickLog({"x": lambda: 0.5}, lambda: (part,))
    built = log.build()
    for names in (("x", "a", "b", "c"), ("c", "x", "a"), ("b",), ("a", "b", "c", "nope")):
        out = [0.0] * len(names)
        part.calls = part.writes = 0
        log.read(names, out)
        assert [_same(v, built.get(n, math.nan)) for n, v in zip(names, out, strict=True)] == [
            True
        ] * len(names), names
        assert part.calls == 0 and part.writes == 1  # (its names declared: never planned by log())
    arr = np.zeros(3)
    log.read(("a", "b", "c"), arr)  # an array takes them as well, in place
    assert arr.tolist() == [1.0, 2.0, 3.0]


def test_a_later_source_wins_over_a_declared_part_and_log_only_subclasses_use_their_dict():
    part, later = _Declared((1.0, 2.0, 3.0)), _Part({"b": 9.0})
    log = TickLog({}, lambda: (part, later))
    out = [0.0] * 3
    log.read(("a", "b", "c"), out)
    assert out == [1.0, 9.0, 3.0] == [log.build()[n] for n in ("a", "b", "c")]
    sub = _LogOnly((1.0, 2.0, 3.0))
    assert declared_names(sub) == () and declared_names(_Part({"a": 1.0})) == ()
    log = TickLog({}, lambda: (sub,))
    out = [0.0] * 2
    log.read(("d", "a"), out)
    assert out == [4.0, 1.0] and sub.writes == 0


@pytest.mark.parametrize("estimator", ["payload-rls", "inertial-rls"])
def test_the_estimators_declare_their_log(table4, estimator):
    ctrl = Controller(load_robot(), sagittal=True, arm_task="cog", estimator=estimator)
    init = State.planar(q0=0.02, q=table4, dq=np.zeros(3))
    ctrl.reset(init)
    ctrl.step(init, Command())
    est = ctrl.estimator
    assert declared_names(est) == tuple(est.log()) == est.log_names
    out = [math.nan] * (len(est.log_names) + 2)
    est.log_into(out, 1)
    assert out[1:-1] == list(est.log().values()) and math.isnan(out[0]) and math.isnan(out[-1])


def _check(ctrl, names: tuple[str, ...]) -> None:
    out = np.full(len(names), -1.0)
    ctrl.log_values(names, out)  # before log() builds the dict
    full = ctrl.log()
    for name, value in zip(names, out, strict=True):
        assert _same(float(value), full.get(name, math.nan)), name


def test_planar_log_values_are_the_log_entries(robot, table4):
    plant = Plant(robot)
    ctrl = Controller(load_robot(), sagittal=True, arm_task="cog", estimator="payload-rls")
    init = State.planar(q0=0.02, q=table4, dq=np.zeros(3))
    plant.reset(init)
    ctrl.reset(init)
    for k in range(30):
        tau = ctrl.step(plant.state, Command(v=0.2 if k > 10 else None))
        plant.step(tau)
    names = (*ctrl.log(), "not_logged")
    ctrl.step(plant.state, Command())
    _check(ctrl, names)
    tipped = State.planar(q0=0.6, q=table4, dq=np.zeros(3))  # beyond the fall limit
    ctrl.reset(tipped)
    ctrl.step(tipped, Command())
    _check(ctrl, names)
    assert ctrl.fallen and ctrl.log() == {"fallen": 1.0}


@pytest.mark.parametrize(("ee", "traction"), [(False, None), (True, None), (False, 0.8)])
def test_3d_log_values_are_the_log_entries(ee, traction):
    from twmm_wbc.robot.mount import mount_arm
    from twmm_wbc.robot.state import State
    from twmm_wbc.sim.plant.exact import Plant3D

    r = mount_arm("z1")
    q = 0.5 * (np.maximum(r.lower, -np.pi) + np.minimum(r.upper, np.pi))
    s0 = State(q0=r.static_equilibrium_pitch(q), q=q, dq=np.zeros(r.n_arm), v=0.3)
    plant, ctrl = Plant3D(r), Controller(r, traction_mu=traction)
    plant.reset(s0)
    ctrl.reset(s0)
    if ee:
        target = r.ee(s0.chart(), s0.rates()).pose.translation + np.array([0.02, 0.0, 0.0])
        ctrl.ee_task.set_target(target, frame="vehicle")
    for _ in range(20):
        tau = ctrl.step(plant.state, Command(v=0.3, w=0.2))
        plant.step(tau)
    names = (*ctrl.log(), "not_logged")
    ctrl.step(plant.state, Command(v=0.3, w=0.2))
    _check(ctrl, names)
    for part in (
        ctrl.lateral,
        ctrl.ee_task,
        *([ctrl.traction] if traction else []),
    ):  # (they declare their names: read without a dict)
        assert declared_names(part) == tuple(part.log())


def test_the_log_has_this_ticks_cog_command(robot, table4):
    """The CoG command entries read the task's target of each tick (its buffer's view)."""
    plant = Plant(robot)
    ctrl = Controller(load_robot(), sagittal=True, arm_task="cog")
    init = State.planar(q0=0.02, q=table4, dq=np.zeros(3))
    plant.reset(init)
    ctrl.reset(init)
    for k in range(5):
        x = 0.05 + 0.001 * k
        plant.step(ctrl.step(plant.state, Command(x_cog=x, z_cog=0.3)))
        out = [0.0] * 3
        ctrl.log_values(("x_cog_cmd", "y_cog_cmd", "z_cog_cmd"), out)
        assert out[0] == x and math.isnan(out[1]) and out[2] == 0.3
        assert ctrl.log()["x_cog_cmd"] == x
