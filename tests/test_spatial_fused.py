"""The 3D controller's one-call common tick (``spatial_tail``) against its general path, and
the parts' compiled ticks against their kernels."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control3d_helpers import robot_and_posture

from twmm_wbc import SpatialState
from twmm_wbc.cog_task3d import hold_rows, lateral_command
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.lateral import lateral_tick, lateral_update
from twmm_wbc.sim.plant3d import Plant3D
from twmm_wbc.spatial_controller import (
    SpatialCommand,
    SpatialWholeBodyController,
    slow_coordinates,
)
from twmm_wbc.velocity import velocity_reference, velocity_tick
from twmm_wbc.yaw import yaw_tick, yaw_update


def _commands(rng: np.random.Generator, ticks: int, rows: int) -> list[SpatialCommand]:
    """Random commands: velocity mode (mostly), pitch mode, and CoG fields set on some ticks."""
    out = []
    for k in range(ticks):
        phase = (k // 40) % 4
        if phase == 0:  # velocity mode, the CoG held (the common case)
            cmd = SpatialCommand(v=float(rng.uniform(-0.3, 0.3)), w=float(rng.uniform(-0.5, 0.5)))
        elif phase == 1:  # velocity mode, the CoG moving in x (and y for 3 rows)
            cmd = SpatialCommand(v=0.2, w=None, x_cog=None, dx_cog=float(rng.uniform(-0.05, 0.05)),
                                 ddx_cog=float(rng.uniform(-0.1, 0.1)))  # fmt: skip
            if rows == 3:
                cmd.dy_cog = float(rng.uniform(-0.02, 0.02))
        elif phase == 2:  # pitch mode
            cmd = SpatialCommand(q0=float(rng.uniform(-0.02, 0.02)), dq0=0.0, w=0.2)
        else:  # no command at all
            cmd = None
        out.append(cmd)
    return out


@pytest.mark.parametrize(("name", "ee"), [("paper", False), ("z1", False), ("z1", True)])
def test_fused_tick_equals_the_general_path(name, ee):
    """Two controllers on one recorded closed loop, one forced onto the general path: every
    tick's torques, log and the parts' states agree to the last bit (with ``ee``, an
    end-effector target 2 cm ahead below the CoG task)."""
    robot, q = robot_and_posture(name)
    state0 = SpatialState(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm),
                          v=0.2, dpsi=0.1)  # fmt: skip
    fused = SpatialWholeBodyController(robot)
    general = SpatialWholeBodyController(robot)
    assert fused._fused
    general._fused = False
    plant = Plant3D(robot)
    plant.reset(state0)
    fused.reset(state0)
    general.reset(state0)
    if ee:
        target = robot.ee(state0.chart(), state0.rates()).pose.translation + np.array(
            [0.02, 0.0, 0.0]
        )
        for ctrl in (fused, general):
            ctrl.ee_task.set_target(target, frame="vehicle")
        assert fused.ee_task.active
    cmds = _commands(np.random.default_rng(3), 400, len(fused._task.rows))
    for cmd in cmds:
        s = plant.state
        a = fused.step(s, cmd)
        b = general.step(s, cmd)
        assert (a.tau_w, a.tau_r, a.tau_l) == (b.tau_w, b.tau_r, b.tau_l)
        np.testing.assert_array_equal(a.tau_arm, b.tau_arm)
        np.testing.assert_equal(fused.log(), general.log())  # (NaN for a row not held)
        assert fused.q0_eq == general.q0_eq
        assert fused.velocity_loop.dq0_eq == general.velocity_loop.dq0_eq
        np.testing.assert_array_equal(fused._eq_follow, general._eq_follow)
        np.testing.assert_array_equal(fused.velocity_loop.state, general.velocity_loop.state)
        np.testing.assert_array_equal(fused._task._cmd, general._task._cmd)
        plant.step(a.tau_r, a.tau_l, a.tau_arm)
    assert not fused.fallen


@pytest.mark.parametrize(
    ("cmd", "field"),
    [
        (SpatialCommand(v=0.1, w=float("nan")), "w"),
        (SpatialCommand(v=float("inf")), "v"),
        (SpatialCommand(v=0.1, x_cog=float("nan")), "x_cog"),
        (SpatialCommand(v=0.1, dy_cog="a"), "dy_cog"),
        (SpatialCommand(q0=0.0, ddz_cog=float("inf")), "ddz_cog"),
        (SpatialCommand(dq0=float("nan")), "dq0"),
        (SpatialCommand(v=0.1, q0=0.0), "q0"),
    ],
)
def test_fused_tick_names_a_bad_field(cmd, field):
    robot, q = robot_and_posture("z1")
    meas = SpatialState(q0=robot.static_equilibrium_pitch(q), q=q, dq=np.zeros(robot.n_arm))
    ctrl = SpatialWholeBodyController(robot)
    ctrl.reset(meas)
    assert ctrl._fused
    with pytest.raises(TwmmInputError, match=rf"command\.{field}"):
        ctrl.step(meas, cmd)
    ctrl.step(meas, SpatialCommand(v=0.0))  # still usable


def test_unset_sees_every_cog_field():
    robot, _ = robot_and_posture("z1")
    task = SpatialWholeBodyController(robot)._task
    assert task.unset(SpatialCommand(v=0.3, w=0.1))
    for name in ("x_cog", "dx_cog", "ddx_cog", "y_cog", "dy_cog", "ddy_cog", "z_cog", "dz_cog",
                 "ddz_cog"):  # fmt: skip
        assert not task.unset(SpatialCommand(**{name: 0.0}))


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
    vg = np.array([4.0, 6.0, 0.5, 15.0, 0.2, 0.6, 0.0, 10.0, 0.14])
    s1, s2 = np.zeros(8), np.zeros(8)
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
    assert slow_coordinates(0.1, 0.5, 0.01, c, nu, 0.05) == (
        0.1 * 0.5 * (2.0 + 3.0) + 0.5 * 0.1 - 0.01,
        0.4 + 0.5 * (0.2 - 0.05),
    )
