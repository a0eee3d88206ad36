"""The experiments' metrics are pinned: a refactor must not change what the controller does.

``tests/data/pinned_metrics.json`` holds the metrics of each case as computed by the main branch
before the architecture change (commit 8289c27; exp1-3 through ``twmm run``, the others through
``run_scenario`` with the same options). Every finite metric must agree to 1e-8 relative.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import load_scenario

PINNED = json.loads((Path(__file__).parent / "data" / "pinned_metrics.json").read_text())

# the estimator off, explicitly: the behaviour before issue 14
_OFF = {"estimator": None}
CASES = {
    "exp1": ("exp1", {**_OFF}),
    "exp2": ("exp2", {**_OFF}),
    "exp3": ("exp3", {**_OFF}),
    "exp1-qp-daqp": ("exp1", {"arm_task": "cog-qp", "qp_backend": "daqp", **_OFF}),
    "exp1-arm-torque-id": ("exp1", {"arm_torque": "id", **_OFF}),
    "exp2-pd": ("exp2", {"balancer": "pd", **_OFF}),
    "exp2-lqr": ("exp2", {"balancer": "lqr", **_OFF}),
    "exp2-model-coupling": ("exp2", {"coupling": "model", **_OFF}),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_metrics_equal_the_pinned_ones(case):
    scenario, options = CASES[case]
    metrics = run_scenario(load_scenario(scenario), **options).metrics
    assert not metrics["fallen"]
    for key, want in PINNED[case].items():
        got = float(metrics[key])
        assert math.isclose(got, want, rel_tol=1e-8, abs_tol=0.0), (case, key, got, want)
