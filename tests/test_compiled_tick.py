"""The 3D controller's compiled tick (twmm_wbc.compiled.tick) against its general path: the
parts' exact classes decide which runs, every compiled configuration gives the general path's
torques to the last bit, a user's subclass of any part runs the general path and the layout
holds every part's arrays; and the parts' compiled ticks against their kernels."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from control3d_helpers import robot_and_posture

from twmm_wbc import PhysicalState, SpatialState, load_robot
from twmm_wbc.compiled.kernels import slow_coordinates
from twmm_wbc.compiled.tick import (
    COMPILED_CONFIGURATIONS,
    COMPILED_PARTS,
    INDEX_ENTRIES,
    LAYOUT,
    Slot,
    resolve,
    slot_name,
)
from twmm_wbc.control.cog_task import hold_rows, lateral_command
from twmm_wbc.control.controller import Command, Controller, spatial_measurement
from twmm_wbc.control.lateral import lateral_tick, lateral_update
from twmm_wbc.control.velocity import VelocityGains, gain_array, velocity_reference, velocity_tick
from twmm_wbc.control.yaw import yaw_tick, yaw_update
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.state import State
from twmm_wbc.sim import Plant
from twmm_wbc.sim.plant.exact import Plant3D

#: the parts of the compiled tick with the CoG task (their paths from Controller.parts)
PARTS = [path for path in COMPILED_CONFIGURATIONS["cog"] if path != "tick"]
#: the Command fields of the CoG task
COG_FIELDS = tuple(f"{p}{a}_cog" for a in "xyz" for p in ("", "d", "dd"))


def _user_controller(path: str) -> type[Controller]:
    """A controller whose part at ``path`` is of a user's subclass of its class (adding
    nothing: it must give the same torques, on the general path)."""

    class UserParts(Controller):
        def _build_parts(self) -> None:
            super()._build_parts()
            part = resolve(self.parts(), path)
            part.__class__ = type(f"User{type(part).__name__}", (type(part),), {})

    return UserParts


def _commands(rng: np.random.Generator, ticks: int, rows: int) -> list[Command]:
    """Random commands: velocity mode (mostly), pitch mode, and CoG fields set on some ticks."""
    out = []
    for k in range(ticks):
        phase = (k // 40) % 4
        if phase == 0:  # velocity mode, the CoG held (the common case)
            cmd = Command(v=float(rng.uniform(-0.3, 0.3)), w=float(rng.uniform(-0.5, 0.5)))
        elif phase == 1:  # velocity mode, the CoG moving in x (and y for 3 rows)
            cmd = Command(v=0.2, w=None, x_cog=None, dx_cog=float(rng.uniform(-0.05, 0.05)),
                                 ddx_cog=float(rng.uniform(-0.1, 0.1)))  # fmt: skip
            if rows == 3:
                cmd.dy_cog = float(rng.uniform(-0.02, 0.02))
        elif phase == 2:  # pitch mode
            cmd = Command(q0=float(rng.uniform(-0.02, 0.02)), dq0=0.0, w=0.2)
        else:  # no command at all
            cmd = None
        out.append(cmd)
    return out


def _mode_commands(mode: str, ticks: int, dt: float, rows: int) -> list:
    """The commands of one closed loop: "velocity" (speed and yaw-rate sines), "pitch" (a
    pitch sine, turning), "mixed" (:func:`_commands`: both modes, CoG fields, none)."""
    if mode == "mixed":
        return _commands(np.random.default_rng(3), ticks, rows)
    t = dt * np.arange(ticks)
    if mode == "velocity":
        return [Command(v=float(0.3 * math.sin(2.0 * tk)), w=float(0.4 * math.cos(tk)))
                for tk in t]  # fmt: skip
    return [Command(q0=float(0.02 * math.sin(3.0 * tk)),
                           dq0=float(0.06 * math.cos(3.0 * tk)), w=0.2) for tk in t]  # fmt: skip


def _pair(name: str, ee: bool, ticks: int, mode: str, user: str, check_parts: bool,
          **options) -> Controller:  # fmt: skip
    """Run the compiled controller and one with a user's part (``user``) on one closed loop
    of ``ticks`` ticks (the plant driven by the compiled one's torques), both with the
    controller ``options``: every tick's torques agree to the last bit, and
    (``check_parts``) the log and the parts' states. Returns the compiled one."""
    robot, q = robot_and_posture(name)
    state0 = SpatialState(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm),
                          v=0.2, dpsi=0.1)  # fmt: skip
    compiled = Controller(robot, **options)
    general = _user_controller(user)(robot, **options)
    assert compiled.compiled and not general.compiled
    plant = Plant3D(robot)
    plant.reset(state0)
    compiled.reset(state0)
    general.reset(state0)
    if ee:
        target = robot.ee(state0.chart(), state0.rates()).pose.translation + np.array(
            [0.02, 0.0, 0.0]
        )
        for ctrl in (compiled, general):
            ctrl.ee_task.set_target(target, frame="vehicle")
        assert compiled.ee_task.active
    rows = len(compiled.parts()["task"].rows)
    for cmd in _mode_commands(mode, ticks, compiled.dt, rows):
        s = plant.state
        a = compiled.step(s, cmd)
        b = general.step(s, cmd)
        assert (a.tau_w, a.tau_r, a.tau_l) == (b.tau_w, b.tau_r, b.tau_l)
        np.testing.assert_array_equal(a.tau_arm, b.tau_arm)
        if check_parts:
            np.testing.assert_equal(compiled.log(), general.log())  # (NaN for a row not held)
            assert compiled.q0_eq == general.q0_eq
            assert compiled.velocity_loop.dq0_eq == general.velocity_loop.dq0_eq
            for path in ("velocity_loop", "yaw_loop", "lateral", "balancer", "task"):
                pa, pb = compiled.parts()[path], general.parts()[path]
                for key in pa.KEPT:
                    np.testing.assert_array_equal(pa.kept_array(key), pb.kept_array(key))
        plant.step(a)
    assert not compiled.fallen
    return compiled


@pytest.mark.parametrize("mode", ["velocity", "pitch", "mixed"])
@pytest.mark.parametrize(("name", "ee"), [("paper", False), ("z1", False), ("z1", True)])
def test_compiled_tick_equals_the_general_path(name, ee, mode):
    """1.5 s of closed loop on the paper robot in 3D and the mounted Z1 (with and without an
    end-effector target 2 cm ahead below the CoG task), in velocity mode, pitch mode and
    both mixed with CoG commands: the compiled tick's torques, log and parts' states are the
    general path's, bit for bit."""
    _pair(name, ee, 1500, mode, "balancer", check_parts=True)


def _sagittal_commands(mode: str, ticks: int, dt: float) -> list:
    """:func:`_mode_commands` for a robot that does not turn (w left unset)."""
    return [None if c is None else dataclasses.replace(c, w=None)
            for c in _mode_commands(mode, ticks, dt, 2)]  # fmt: skip


def _hold_commands(commands: list, q: np.ndarray) -> list:
    """``commands`` for the joint hold: without the CoG fields, and on every third tick of
    the second half a posture 0.05 rad off ``q`` (``q_arm``)."""
    out = []
    for k, c in enumerate(commands):
        if c is not None:
            c = dataclasses.replace(c, **dict.fromkeys(COG_FIELDS))
            if 2 * k > len(commands) and k % 3 == 0:
                c.q_arm = q + 0.05
        out.append(c)
    return out


@pytest.mark.parametrize(
    ("arm_task", "ee"),
    [("cog", False), ("cog", True), ("cog-qp", False), ("cog-qp", True), ("hold", False)],
)
@pytest.mark.parametrize("arm_torque", ["dob", "id"])
@pytest.mark.parametrize("robot_name", ["paper (sagittal)", "z1"])
def test_every_compiled_configuration_equals_the_general_path(robot_name, arm_torque, arm_task,
                                                              ee):  # fmt: skip
    """Every configuration the compiled tick runs (the CoG task, its QP or the joint hold, the
    VDIP, backstepping, with either arm torque; the CoG tasks with and without an end-effector
    target 2 cm ahead), on the paper robot driven through its sagittal view (its PlanarRobot on
    the planar plant) and on the mounted Z1 (on the 3D plant): 0.8 s of velocity mode then 0.8 s
    of both modes mixed with CoG commands (the hold: posture commands), the compiled tick's
    torques and log are the general path's (a user's subclass of the balancer; of the hold
    itself for the hold) bit for bit."""
    options = {"arm_task": arm_task, "arm_torque": arm_torque}
    if robot_name == "z1":
        robot, q = robot_and_posture("z1")
        state0 = SpatialState(q0=robot.static_equilibrium_pitch(q), q=q,
                              dq=np.zeros(robot.n_arm), v=0.2)  # fmt: skip
        plant = Plant3D(robot)
        commands = _mode_commands("velocity", 800, 1e-3, 3) + _mode_commands("mixed", 800,
                                                                               1e-3, 3)  # fmt: skip
    else:
        robot = load_robot().planar
        q = np.radians([-30.0, 88.0, 55.0])
        state0 = PhysicalState(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(3))
        plant = Plant(robot)
        commands = _sagittal_commands("velocity", 800, 1e-3) + _sagittal_commands("mixed", 800,
                                                                                  1e-3)  # fmt: skip
    if arm_task == "hold":
        commands = _hold_commands(commands, q)
    compiled = Controller(robot, **options)
    general = _user_controller("hold" if arm_task == "hold" else "balancer")(robot, **options)
    assert compiled.compiled and not general.compiled
    assert compiled._buf.configuration == arm_task
    assert compiled.sagittal == general.sagittal == (robot_name != "z1")
    plant.reset(state0)
    compiled.reset(state0)
    general.reset(state0)
    if ee:
        s0 = spatial_measurement(state0) if compiled.sagittal else state0
        target = compiled.robot.ee(s0.chart(), s0.rates()).pose.translation
        for ctrl in (compiled, general):
            ctrl.ee_task.set_target(target + np.array([0.02, 0.0, 0.0]), frame="vehicle")
        assert compiled.ee_task.active
    for cmd in commands:
        s = plant.state
        a = compiled.step(s, cmd)
        b = general.step(s, cmd)
        assert (a.tau_w, a.tau_r, a.tau_l) == (b.tau_w, b.tau_r, b.tau_l)
        np.testing.assert_array_equal(a.tau_arm, b.tau_arm)
        np.testing.assert_equal(compiled.log(), general.log())
        assert a.tau_r == a.tau_l or not compiled.sagittal  # straight: no yaw torque
        plant.step(a)
    assert not compiled.fallen and compiled.status == general.status


@pytest.mark.parametrize(("name", "mu"), [("paper", 0.12), ("z1", 0.6)])
def test_the_traction_cap_is_alike_on_both_paths(name, mu):
    """With the traction cap on (traction_mu: it limits a wheel at the start's transient of
    the speed and yaw-rate sines, 39 ticks on the paper's robot, 4 on the Z1, and the robot
    stays up; a lower one throws either; the Z1's jerk-limited speed reference leaves 0.7
    unreached), the compiled tick's torques, log and parts' states
    are the general path's, bit for bit (the cap runs after either, and feeds the wheel
    DOB)."""
    ctrl = _pair(name, False, 1500, "velocity", "balancer", check_parts=True, traction_mu=mu)
    assert ctrl.traction.limited_ticks > 0


def test_the_guard_predicts_alike_on_both_paths():
    """The measurement guard (on by default) through bad samples on the Z1 in velocity mode:
    two NaN pitch samples, then a +10 deg pitch spike. The guard rejects them on both paths,
    and the compiled tick's torques stay the general path's bit for bit through its
    predictions."""
    robot, q = robot_and_posture("z1")
    state0 = SpatialState(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm),
                          v=0.2)  # fmt: skip
    compiled = Controller(robot)
    general = _user_controller("balancer")(robot)
    assert compiled.compiled and not general.compiled
    plant = Plant3D(robot)
    plant.reset(state0)
    compiled.reset(state0)
    general.reset(state0)
    bad = {200: math.nan, 201: math.nan, 400: math.radians(10.0)}  # tick -> pitch error
    rejected = []
    cmd = Command(v=0.2, w=0.1)
    for k in range(600):
        s = plant.state
        meas = s
        if k in bad:  # (past SpatialState's own check, as a sensor's sample would be)
            meas = dataclasses.replace(s)
            meas.__dict__["q0"] = s.q0 + bad[k]
        a = compiled.step(meas, cmd)
        b = general.step(meas, cmd)
        assert (a.tau_w, a.tau_r, a.tau_l) == (b.tau_w, b.tau_r, b.tau_l)
        np.testing.assert_array_equal(a.tau_arm, b.tau_arm)
        assert compiled.guard.rejected == general.guard.rejected
        if compiled.guard.rejected:
            rejected.append(k)
        plant.step(a)
    assert rejected == sorted(bad)
    assert not compiled.fallen and compiled.status == general.status == "ok"


@pytest.mark.parametrize("path", PARTS)
def test_a_users_subclass_of_each_part_runs_the_general_path(path):
    """A subclass of any part of the compiled tick (a plugin that changes nothing) leaves
    the compiled tick and gives its torques, bit for bit (the Z1 with an end-effector
    target, velocity mode)."""
    _pair("z1", True, 300, "velocity", path, check_parts=False)


@pytest.mark.parametrize(
    ("options", "compiled"),
    [
        ({}, True),
        ({"arm_task": "hold"}, True),
        ({"arm_task": "cog-qp"}, True),
        ({"coupling": "model"}, False),
        ({"arm_torque": "dob"}, True),
    ],
)
def test_the_parts_exact_classes_choose_the_tick(options, compiled):
    """Only the parts of a compiled configuration run the compiled tick; another arm task or pitch
    model runs the general path (and works: a second of closed loop stays up)."""
    robot, q = robot_and_posture("z1")
    ctrl = Controller(robot, **options)
    assert ctrl.compiled is compiled
    state0 = SpatialState(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot)
    plant.reset(state0)
    ctrl.reset(state0)
    for _ in range(1000):
        t = ctrl.step(plant.state, Command(v=0.2, w=0.2))
        plant.step(t)
    assert not ctrl.fallen and abs(plant.state.v - 0.2) < 0.1


@pytest.mark.parametrize("balancer", ["pd", "lqr"])
def test_a_registered_balancer_runs_the_general_path(balancer):
    """A balancer from the registry other than backstepping (built from the robot's
    sagittal view) leaves the compiled tick with every other part compiled-ready, and
    balances the Z1 under the CoG task: a second of pitch mode at the static equilibrium,
    turning at 0.2 rad/s, stays within 0.1 deg of it and turns at the commanded rate."""
    robot, q = robot_and_posture("z1")
    ctrl = Controller(robot, balancer=balancer)
    assert not ctrl.compiled
    assert type(ctrl.parts()["task"]) is COMPILED_PARTS["task"]
    assert type(ctrl.parts()["balancer"]) is not COMPILED_PARTS["balancer"]
    q0 = robot.static_equilibrium_pitch(q)
    state0 = SpatialState(q0=q0, q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot)
    plant.reset(state0)
    ctrl.reset(state0)
    for _ in range(1000):
        t = ctrl.step(plant.state, Command(q0=q0, w=0.2))
        plant.step(t)
    s = plant.state
    assert not ctrl.fallen and ctrl.status == "ok"
    assert abs(math.degrees(s.q0 - q0)) < 0.1  # measured 0.09 (pd), 0.005 (lqr) deg
    assert abs(s.dpsi - 0.2) < 1e-3


@pytest.mark.parametrize("arm_task", ["cog", "cog-qp", "hold"])
def test_the_buffer_holds_every_declared_array(arm_task):
    """The compiled controller's buffer (the CoG task's, its QP's, the joint hold's):
    each of its parts' declared arrays are views of it, the entries tile it without overlap,
    the other arm task's entries are empty, and the index entries hold the parts' integer
    arrays."""
    robot, _ = robot_and_posture("z1")
    ctrl = Controller(robot, arm_task=arm_task)
    buf = ctrl._buf
    assert buf.configuration == arm_task
    table = COMPILED_CONFIGURATIONS[arm_task]
    parts = {**ctrl.parts(), "tick": buf.own}
    spans = []
    for path, cls, names in LAYOUT:
        if path not in table:  # the other arm tasks': not held
            for key in names:
                s = Slot[slot_name(path, key)]
                assert buf.lay[2 * s] == buf.lay[2 * s + 1] == 0
            continue
        part = resolve(parts, path)
        assert type(part) is table[path] and issubclass(table[path], cls)
        for key in names:
            a, spec = part.kept_array(key), part.kept()[key]
            assert a.shape == spec.shape and np.shares_memory(a, buf.f)
            s = Slot[slot_name(path, key)]
            start, stop = buf.lay[2 * s], buf.lay[2 * s + 1]
            assert stop - start == a.size
            assert np.shares_memory(a, buf.f[start:stop])
            spans.append((start, stop))
    spans.sort()
    assert spans[0][0] == 0 and spans[-1][1] == buf.f.size
    assert all(a[1] == b[0] for a, b in itertools.pairwise(spans))
    scope = {**ctrl.parts(), "chart": robot.chart}
    for owner, attr in INDEX_ENTRIES:
        s = Slot[slot_name(owner, attr)]
        got = buf.lay[buf.lay[2 * s] : buf.lay[2 * s + 1]]
        held = owner == "chart" or owner in table
        want = np.ravel(getattr(resolve(scope, owner), attr)) if held else []
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize(
    ("cmd", "field"),
    [
        (Command(v=0.1, w=float("nan")), "w"),
        (Command(v=float("inf")), "v"),
        (Command(v=0.1, x_cog=float("nan")), "x_cog"),
        (Command(v=0.1, dy_cog="a"), "dy_cog"),
        (Command(q0=0.0, ddz_cog=float("inf")), "ddz_cog"),
        (Command(dq0=float("nan")), "dq0"),
        (Command(v=0.1, q0=0.0), "q0"),
    ],
)
def test_compiled_tick_names_a_bad_field(cmd, field):
    robot, q = robot_and_posture("z1")
    meas = SpatialState(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    ctrl = Controller(robot)
    ctrl.reset(meas)
    assert ctrl.compiled
    with pytest.raises(TwmmInputError, match=rf"command\.{field}"):
        ctrl.step(meas, cmd)
    ctrl.step(meas, Command(v=0.0))  # still usable


def test_unset_sees_every_cog_field():
    robot, _ = robot_and_posture("z1")
    task = Controller(robot)._task
    assert task.unset(Command(v=0.3, w=0.1))
    for name in ("x_cog", "dx_cog", "ddx_cog", "y_cog", "dy_cog", "ddy_cog", "z_cog", "dz_cog",
                 "ddz_cog"):  # fmt: skip
        assert not task.unset(Command(**{name: 0.0}))


def test_part_kernels_equal_their_ticks():
    """lateral_update, yaw_update, velocity_reference, hold_rows, lateral_command and
    slow_coordinates against the kernels and arithmetic they wrap."""
    rng = np.random.default_rng(7)
    p = np.array([0.1, 9.81, 0.4, 0.02, 0.1, 0.08, 8.0, 1e-3, 0.5, 1.0, 1.0])
    st = np.array([1.0, 0.01, 0.02, 0.0, 0.0, math.inf, 0.003])
    y_lean, dy, w_max = st[1], st[2], st[5]
    for _ in range(20):
        q0, y, z, v, w = rng.uniform(-0.3, 0.3, 5)
        ref = lateral_tick(0.1, 9.81, 0.4, 8.0, 0.02, 0.1, 3.0, 14.0, q0, y, z, v, w, True, 0.08,
                           8.0, 1e-3, 0.5, True, y_lean, dy, w_max)  # fmt: skip
        got = lateral_update(p, st, 8.0, 3.0, 14.0, q0, y, z, v, w)
        _, y_lean, dy, ddy, w_max = ref
        assert got == w_max
        assert tuple(st[:6]) == (ref[0], y_lean, dy, ddy, 0.003 + y_lean, w_max)
    g = np.array([20.0, 100.0, 50.0, 10.0, 1e-3])
    ys = np.array([0.1, 0.2, 0.0, 0.01])
    w_ref, psi_ref, integral = 0.1, 0.2, 0.01
    for _ in range(20):
        psi, dpsi, w_cmd = rng.uniform(-1, 1, 3)
        w_ref, psi_ref, dw_model, integral, out = yaw_tick(20.0, 100.0, 50.0, 10.0, 1e-3, w_ref,
                                                           psi_ref, integral, psi, dpsi, w_cmd,
                                                           0.4)  # fmt: skip
        assert yaw_update(g, ys, psi, dpsi, w_cmd, 0.4) == out
        assert tuple(ys) == (w_ref, psi_ref, dw_model, integral)
    vg = gain_array(VelocityGains(kx=4.0, kv=6.0, ki=0.5, max_lean=0.2, max_accel=0.6,
                                  max_lean_bias=0.14))  # fmt: skip
    s1, s2 = np.zeros(13), np.zeros(13)
    o1, o2 = np.zeros(3), np.zeros(3)
    for dq, ddq in ((0.0, 0.0), (0.1, -0.2)):
        ff = 2.0 * dq / 15.0 + ddq / (15.0 * 15.0) if (dq or ddq) else 0.0
        velocity_tick(vg, 1e-3, 9.81, 0.05, ff, s1, 0.01, 0.2, 0.3, o1)
        velocity_reference(vg, 1e-3, 9.81, 0.05, dq, ddq, s2, 0.01, 0.2, 0.3, o2)
        np.testing.assert_array_equal(s1, s2)
        np.testing.assert_array_equal(o1, o2)
    rows = np.array([0, 1, 2], dtype=np.int64)
    hold, cmd, cog3 = np.array([0.1, 0.2, 0.3]), np.ones(9), np.zeros(3)
    hold_rows(rows, hold, cmd, cog3)
    np.testing.assert_array_equal(cmd, [0.1, 0.2, 0.3] + [0.0] * 6)
    np.testing.assert_array_equal(cog3, hold)
    lateral_command(cmd, cog3, 3, 0.5, 0.6, 0.7)
    np.testing.assert_array_equal(cmd, [0.1, 0.5, 0.3, 0.0, 0.6, 0.0, 0.0, 0.7, 0.0])
    assert cog3[1] == 0.5
    c = np.array([0.0, 0.0, 0.0, 0.1, 2.0, 3.0])
    nu = np.array([0.4, 0.0, 0.2])
    assert slow_coordinates(0.1, 0.5, 0.01, c, nu, 0.02, 0.05) == (
        0.1 * 0.5 * (2.0 + 3.0) + 0.5 * (0.1 - 0.02) - 0.01,
        0.4 + 0.5 * (0.2 - 0.05),
    )


def test_a_layout_entry_no_part_declares_is_refused(monkeypatch):
    """LAYOUT names only arrays the classes declare: a name a part does not keep stops the
    import, naming the class and the name."""
    from twmm_wbc.compiled import tick as compiled_tick
    from twmm_wbc.control.yaw import YawLoop

    monkeypatch.setattr(compiled_tick, "LAYOUT", (("yaw_loop", YawLoop, ("state", "gains")),))
    with pytest.raises(ImportError, match=r"YawLoop does not keep \['gains'\]"):
        compiled_tick._check_layout()


def test_the_screen_and_load_tick_repairs_bad_samples_as_the_general_path():
    """The compiled tick screens a measurement and loads an accepted one in one call
    (``screen_and_load``; the paper robot's CoG tick on its sagittal view also runs
    ``chain_tail``): fed the same samples with a NaN pitch for a few ticks, an arm angle that
    jumps, a frozen sample and a value that is not a number, its torques, log and guard are
    the general path's (a user's balancer) bit for bit; a user's subclass of the guard keeps
    its own check (the compiled tick then loads the sample apart)."""
    robot = load_robot().planar
    q = np.radians([-30.0, 88.0, 55.0])
    state0 = State.planar(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(3))
    plant = Plant(robot)
    compiled = Controller(robot, arm_task="cog")
    general = _user_controller("balancer")(robot, arm_task="cog")
    assert compiled._screen_loads and compiled._chain_tail and not general._screen_loads
    plant.reset(state0)
    compiled.reset(state0)
    general.reset(state0)
    cmd = Command(v=0.1)
    last = None
    rejected = set()
    for k in range(400):
        s = plant.state
        if 100 <= k < 104:  # the pitch drops out
            s = dataclasses.replace(s)
            s.q0 = math.nan
        elif k == 200:  # an arm angle jumps
            s = dataclasses.replace(s, q=s.q + np.array([0.0, 0.5, 0.0]))
        elif 250 <= k < 260:  # a frozen sample while the robot moves
            s = last
        elif k == 300:  # not a number at all
            s = dataclasses.replace(s)
            s.x = "x"
        a = compiled.step(s, cmd)
        b = general.step(s, cmd)
        assert (a.tau_w, a.tau_r, a.tau_l) == (b.tau_w, b.tau_r, b.tau_l)
        np.testing.assert_array_equal(a.tau_arm, b.tau_arm)
        np.testing.assert_equal(compiled.log(), general.log())
        assert (compiled.status, compiled.guard.rejected) == (general.status,
                                                               general.guard.rejected)  # fmt: skip
        rejected.add(compiled.guard.rejected != 0)
        if last is None or not 250 <= k < 260:
            last = plant.state
        plant.step(a)
    assert rejected == {True, False} and compiled.guard.fault_count >= 3
    assert not compiled.fallen

    class UserGuard(type(compiled.guard)):
        pass

    class UserGuardController(Controller):
        def _build_parts(self) -> None:
            super()._build_parts()
            self.guard.__class__ = UserGuard

    user = UserGuardController(robot, arm_task="cog")
    assert user.compiled and not user._screen_loads


@pytest.mark.parametrize("arm_task", ["cog", "cog-qp"])
def test_a_shipped_arm_task_object_goes_where_its_name_does(arm_task):
    """The shipped 3D CoG tasks are ArmTasks: ``Controller(arm_task=<the task object>)`` is the
    controller of its name (the compiled tick chosen, the same torques bit for bit)."""
    from twmm_wbc.control.interfaces import ArmTask

    robot, q = robot_and_posture("z1")
    by_name = Controller(robot, arm_task=arm_task)
    task = type(by_name.arm_task).from_config(by_name.robot, by_name.config)
    assert isinstance(task, ArmTask) and task.name == arm_task
    by_obj = Controller(robot, arm_task=task)
    assert by_obj.arm_task is task and by_obj.compiled and by_name.compiled
    state0 = SpatialState(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    plant = Plant3D(robot)
    plant.reset(state0)
    by_name.reset(state0)
    by_obj.reset(state0)
    for k in range(500):
        cmd = Command(v=0.2, w=0.2, dx_cog=0.02 * math.sin(0.01 * k))
        a, b = by_name.step(plant.state, cmd), by_obj.step(plant.state, cmd)
        assert (a.tau_r, a.tau_l, *a.tau_arm) == (b.tau_r, b.tau_l, *b.tau_arm)
        plant.step(a)
    assert not by_name.fallen
