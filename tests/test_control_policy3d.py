"""The 3D closed loop's measured base speed ([sensors.v], sim/run/control_policy.py)."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import parse_scenario


def _run(speed: dict | None):
    ramp = {"kind": "ramp", "start": 0.0, "stop": 0.3, "from": 0.0, "to": 0.3}
    doc = {"robot": "paper", "duration": 0.3, "commands": {"v": ramp},
           "initial": {"q0_deg": "equilibrium", "q_deg": [-30.0, 88.0, 55.0]}}  # fmt: skip
    if speed is not None:
        doc["sensors"] = {"v": speed}
    return run_scenario(parse_scenario(doc))


def test_the_controller_reads_the_encoder_speed_and_it_is_logged():
    """On the exact plant (rolling) the encoder speed is the wheels' mean rate over the last
    tick: the controller reads it (v_meas = v_enc), within the tick's change of v of the true
    speed, and the run matches the true-speed one closely; no slip is flagged."""
    enc = _run({"source": "encoders"})
    c = enc.log.columns
    assert np.array_equal(c["v_meas"], c["v_enc"]) and not np.any(c["slip_flag"])
    lag = np.max(np.abs(np.diff(c["v"])))
    assert np.max(np.abs(c["v_enc"][1:] - c["v"][1:])) <= lag + 1e-12
    true = _run(None)
    assert "v_meas" not in true.log.columns
    assert enc.log.columns["v"][-1] == pytest.approx(true.log.columns["v"][-1], rel=0.01)


def test_the_run_says_what_speed_it_read_and_what_the_traction_cap_did():
    """metrics.control names the speed source (the truth without [sensors.v] on the exact
    plant), the estimator's slip ticks and the cap's limited ticks; with traction_mu the
    trajectory has the cap's columns: at rest the normal forces assumed are half the weight
    each, and a cap of 0.01 limits the ramp's first torques (a wheel limited on those
    ticks)."""
    true = _run(None)
    rec = true.metrics["control"]
    assert (rec["speed_source"], rec["slip_ticks"], rec["traction_limited_ticks"]) == (
        "truth", None, None)  # fmt: skip
    assert "traction_limited" not in true.log.columns
    fused = _run({"source": "encoders+imu"}).metrics["control"]
    assert (fused["speed_source"], fused["slip_ticks"]) == ("encoders+imu", 0)
    ramp = {"kind": "ramp", "start": 0.0, "stop": 0.3, "from": 0.0, "to": 0.3}
    doc = {"robot": "paper", "duration": 0.3, "commands": {"v": ramp},
           "controller": {"traction_mu": 0.01},
           "initial": {"q0_deg": "equilibrium", "q_deg": [-30.0, 88.0, 55.0]}}  # fmt: skip
    capped = run_scenario(parse_scenario(doc))
    c = capped.log.columns
    weight = capped.robot.total_mass * capped.robot.gravity
    assert c["n_est_r"][1] + c["n_est_l"][1] == pytest.approx(weight, rel=1e-9)
    limited = int(np.count_nonzero(c["traction_limited"]))
    assert limited > 0 and capped.metrics["control"]["traction_limited_ticks"] == limited
    cap = 0.01 * np.maximum(c["n_est_r"], c["n_est_l"]) * capped.robot.R
    assert np.all(np.abs(c["tau_r"][1:]) <= cap[1:] + 1e-12)
