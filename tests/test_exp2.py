"""End-to-end: experiment 2 and velocity mode on the exact plant (issue 3 acceptance)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc import State
from twmm_wbc.control.controller import Command
from twmm_wbc.sim.run.experiments import (
    TABLE4_POSTURE,
    exp2,
    pitch_sensor,
    run_experiment,
    velocity_step_command,
)

pytestmark = pytest.mark.slow


def test_exp2_backstepping_dob_1khz():
    res = exp2()
    m = res.metrics
    assert not m["fallen"] and not res.log.fallen
    assert res.log.t_end == pytest.approx(25.0)
    assert m["pitch_err_max_deg"] < 0.3
    assert m["pitch_err_rms_deg"] < 0.15
    assert m["tau_w_peak"] < 3.0
    # the command really was tracked: the pitch swung through +-6 deg
    assert np.degrees(res.log["q0"].max()) > 5.5
    assert np.degrees(res.log["q0"].min()) < -5.5


def test_exp2_with_60hz_noisy_pitch_sensor():
    res = exp2(sensor=pitch_sensor(60.0, 0.02, seed=1))
    m = res.metrics
    assert not m["fallen"]
    assert m["pitch_err_max_deg"] < 0.5


@pytest.mark.parametrize("balancer", ["pd", "lqr"])
def test_exp2_baselines_run(balancer):
    res = exp2(balancer=balancer)
    m = res.metrics
    assert not m["fallen"]
    assert m["pitch_err_max_deg"] < 6.0  # they balance; how well is for the comparison table


def test_velocity_mode_tracks_and_stops():
    res = run_experiment(velocity_step_command(0.5, 1.0, 6.0), 12.0)
    t, dx = res.log["t"], res.log["dx"]
    cruise = (t >= 4.0) & (t <= 6.0)
    assert np.max(np.abs(dx[cruise] - 0.5)) < 0.05
    assert np.max(np.abs(dx[t >= 9.0])) < 0.02
    assert not res.metrics["fallen"]


def test_station_keeping_with_off_balance_posture():
    """v_cmd = 0 with the Table-4 posture (not in equilibrium at q0 = 0): no drift."""
    res = run_experiment(lambda t: Command(v=0.0), 20.0)
    assert np.max(np.abs(res.log["x"])) < 0.2
    # the paper's pitch mode, by contrast, drifts away (docs/paper-notes.md, eq. 36)
    drift = run_experiment(lambda t: Command(), 20.0)
    assert abs(drift.log["x"][-1]) > 0.2


def test_start_beyond_fall_limit_ends_fallen_with_zero_torque():
    init = State.planar(q0=math.radians(40.0), q=TABLE4_POSTURE.copy(), dq=np.zeros(3))
    res = run_experiment(lambda t: Command(), 2.0, initial=init)
    assert res.log.fallen and res.metrics["fallen"]
    assert np.all(res.log["tau_w"] == 0.0)
    for i in (1, 2, 3):
        assert np.all(res.log[f"tau{i}"] == 0.0)
