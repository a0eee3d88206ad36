"""The 3D closed loop's measured base speed ([sensors.v], sim/control_policy3d.py)."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc.sim.runner3d import run_scenario3d
from twmm_wbc.sim.scenario import parse_scenario


def _run(speed: dict | None):
    ramp = {"kind": "ramp", "start": 0.0, "stop": 0.3, "from": 0.0, "to": 0.3}
    doc = {"robot": "paper", "duration": 0.3, "commands": {"v": ramp},
           "initial": {"q0_deg": "equilibrium", "q_deg": [-30.0, 88.0, 55.0]}}  # fmt: skip
    if speed is not None:
        doc["sensors"] = {"v": speed}
    return run_scenario3d(parse_scenario(doc))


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
