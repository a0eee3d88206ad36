"""The drivers of the one runner: the controller with its sensor and command, a 3D policy; the
same loop over the sagittal and the 3D plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from spatial_helpers import TABLE4, spatial_robot

from twmm_wbc.control.command import Command, Torques
from twmm_wbc.control.controller import Controller
from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.state import State
from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.plant.sagittal import Plant
from twmm_wbc.sim.plant.sagittal_model import sagittal_model
from twmm_wbc.sim.run.driver import ControllerDriver, Driver, PolicyDriver, estimator_columns
from twmm_wbc.sim.run.log_schema import log_columns, log_columns3d
from twmm_wbc.sim.run.policy import RunLog3D, run_policy
from twmm_wbc.sim.run.runner import RunLog, run, run_closed_loop
from twmm_wbc.sim.run.sensors import PitchSensor, SignalSpec


def _command(t: float) -> Command:
    return Command(x_cog=0.1 + 0.02 * math.sin(3.0 * t))


def test_the_controller_driver_is_the_controller_on_its_sensors_measurement(robot, table4):
    """Tick by tick, the driver's torques are those of a twin controller stepped on a twin
    sensor's measurement, and its values are that controller's q0_cmd, x_cog_cmd, z_cog_cmd
    and its estimator's log, then payload_true (left to the rows: the plant's) and the
    command's v (NaN: a CoG command)."""
    sensor = PitchSensor(q0=SignalSpec(noise=1e-3), seed=3)
    twin_sensor = PitchSensor(q0=SignalSpec(noise=1e-3), seed=3)
    driver = ControllerDriver(
        Controller(load_robot(), sagittal=True, arm_task="cog"), _command, sensor
    )
    twin = Controller(load_robot(), sagittal=True, arm_task="cog")
    assert isinstance(driver, Driver)
    assert driver.columns[:3] == ("q0_cmd", "x_cog_cmd", "z_cog_cmd")
    assert driver.columns[3:-1] == estimator_columns(twin) and driver.columns[-1] == "v_cmd"
    plant = Plant(robot)
    init = State.planar(q=table4, dq=np.zeros(3))
    plant.reset(init)
    driver.reset(init)
    twin_sensor.reset()
    meas0 = twin_sensor.measure(0.0, init)  # (tick 0 takes the reset's measurement)
    twin.reset(meas0)
    for k in range(30):
        t = k * 1e-3
        state = plant.state
        tau = driver.step(t, state)
        meas = meas0 if k == 0 else twin_sensor.measure(t, state)
        want = twin.step(meas, _command(t))
        assert tau.tau_w == want.tau_w and np.array_equal(tau.tau_arm, want.tau_arm)
        log = twin.log()
        assert driver.values[:3] == [log["q0_cmd"], log["x_cog_cmd"], log["z_cog_cmd"]]
        assert driver.values[3:-2] == [log[n] for n in driver.columns[3:-2]]
        assert math.isnan(driver.values[-2])  # payload_true: the plant's, in the rows
        assert math.isnan(driver.values[-1])  # v_cmd: a CoG command
        plant.step(tau)
    assert driver.calls == 30 and driver.controller_time > 0.0
    assert not driver.stop and not driver.fallen


def test_the_controller_driver_stops_on_the_controllers_fall(robot, table4):
    """A start beyond the fall limit: the driver says fallen and stops the run at once."""
    ctrl = Controller(load_robot(), sagittal=True, arm_task="cog")
    driver = ControllerDriver(ctrl, _command)
    init = State.planar(q0=2.0 * ctrl.config.fall_limit, q=table4, dq=np.zeros(3))
    log = run(Plant(robot), driver, init, 1.0)
    assert isinstance(log, RunLog)
    assert driver.stop and driver.fallen
    assert log.status == "fallen" and log.rows == 1 and log.t_end == 0.0


def test_the_one_loop_is_the_old_run_closed_loop_bit_for_bit(robot, table4):
    """run with a ControllerDriver gives the columns, status and counts run_closed_loop gave
    (which now warns and calls it)."""
    init = State.planar(q=table4, dq=np.zeros(3))
    ctrl = Controller(load_robot(), sagittal=True, arm_task="cog")
    new = run(Plant(robot), ControllerDriver(ctrl, _command), init, 0.3)
    with pytest.warns(DeprecationWarning, match="run_closed_loop"):
        old = run_closed_loop(
            Plant(robot),
            Controller(load_robot(), sagittal=True, arm_task="cog"),
            init,
            0.3,
            _command,
        )
    assert list(new.columns) == log_columns(3, estimator_columns(ctrl)) == list(old.columns)
    for name in new.columns:
        np.testing.assert_array_equal(new.columns[name], old.columns[name], err_msg=name)
    assert (new.status, new.rows, new.controller_calls) == ("balanced", 301, 301)
    assert (old.status, old.rows, old.controller_calls) == ("balanced", 301, 301)


class _Balance:
    """A smooth balancing law of the state (both plants' own): equal wheel torques on the
    pitch, the arm held about Table 4 with a slow sway; one logged column."""

    extra_columns = ("tau_w_law",)

    def __init__(self, q0_eq: float):
        self.q0_eq = q0_eq
        self.values = np.full(1, math.nan)

    def __call__(self, t: float, s: State) -> tuple[float, float, np.ndarray]:
        tau_w = 40.0 * (s.q0 - self.q0_eq) + 6.0 * s.dq0
        self.values[0] = tau_w
        arm = 8.0 * (TABLE4 + 0.2 * np.sin(2.0 * t) - s.q) - 1.0 * s.dq
        return 0.5 * tau_w, 0.5 * tau_w, arm


def test_a_policy_driver_gives_the_policys_torques():
    """The policy's (tau_r, tau_l, tau_arm) as Torques, tau_w their sum; its extra columns
    and values are the driver's."""
    policy = _Balance(0.0)
    driver = PolicyDriver(policy, fall_limit=0.4)
    assert isinstance(driver, Driver)
    s = State(q0=0.1, q=TABLE4.copy(), dq=np.zeros(3))
    tau = driver.step(0.0, s)
    assert isinstance(tau, Torques)
    assert tau.tau_r == tau.tau_l == 2.0 and tau.tau_w == 4.0
    assert driver.columns == ("tau_w_law",) and driver.values[0] == 4.0
    assert driver.fall_limit == 0.4 and not driver.stop


def test_one_policy_on_the_sagittal_and_the_3d_plant_gives_the_same_rows():
    """The same driver on the sagittal plant and on Plant3D (paper robot, straight): the
    shared columns agree to 1e-9 over 1 s; the sagittal plant reports no contact, so its
    contact columns are NaN (not 0, which would claim "ok"), the 3D plant's are forces."""
    r3 = spatial_robot("paper")
    q0_eq = sagittal_model(r3).static_equilibrium_pitch(TABLE4)
    s2 = State.planar(q0=q0_eq + 0.02, q=TABLE4.copy(), dq=np.zeros(3), dx=0.3)
    s3 = State(q0=q0_eq + 0.02, q=TABLE4.copy(), dq=np.zeros(3), v=0.3)
    sag = run(Plant(sagittal_model(r3)), PolicyDriver(_Balance(q0_eq)), s2, 1.0, keep_rows=None)
    full = run(Plant3D(r3), PolicyDriver(_Balance(q0_eq)), s3, 1.0, keep_rows=None)
    assert isinstance(sag, RunLog3D) and sag.status == full.status == "balanced"
    assert list(sag.columns) == list(full.columns) == log_columns3d(3, ("tau_w_law",))
    contact = ("N_r", "N_l", "Fx_r", "Fy_r", "Fx_l", "Fy_l", "contact")
    for name in sag.columns:
        if name in contact:
            assert np.isnan(sag.columns[name]).all(), name
            assert np.isfinite(full.columns[name]).all(), name
        else:
            np.testing.assert_allclose(sag.columns[name], full.columns[name], rtol=0,
                                       atol=1e-9, err_msg=name)  # fmt: skip
    assert abs(full.columns["q0"][-1] - q0_eq) < 0.05  # it balanced: a real motion
    assert np.ptp(full.columns["x"]) > 0.05


def test_run_policy_warns_and_is_the_one_loop():
    """run_policy warns and gives what run gives with a PolicyDriver."""
    r3 = spatial_robot("paper")
    q0_eq = sagittal_model(r3).static_equilibrium_pitch(TABLE4)
    s3 = State(q0=q0_eq + 0.02, q=TABLE4.copy(), dq=np.zeros(3))
    new = run(Plant3D(r3), PolicyDriver(_Balance(q0_eq)), s3, 0.1)
    with pytest.warns(DeprecationWarning, match="run_policy"):
        old = run_policy(Plant3D(r3), _Balance(q0_eq), s3, 0.1)
    for name in new.columns:
        np.testing.assert_array_equal(new.columns[name], old.columns[name], err_msg=name)
    assert (new.status, new.rows) == (old.status, old.rows) == ("balanced", 101)
