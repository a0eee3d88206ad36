"""What ``twmm run`` and ``twmm compare`` share: the option -> controller-option mapping."""

from __future__ import annotations

import re

import pytest

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.cli.common import controller_overrides, run_label, summary_line
from twmm_wbc.sim.scenario import load_scenario


@pytest.mark.parametrize(
    ("scenario", "given", "options"),
    [
        ("exp1", {}, {}),
        ("exp1", {"balancer": "pd", "arm_task": None}, {"balancer": "pd"}),
        ("exp1", {"arm_task": "cog-qp"}, {"arm_task": "cog-qp"}),
        ("exp1", {"arm_task": "cog-qp", "qp_backend": "osqp", "qp_fast": False},
         {"arm_task": "cog-qp", "qp_backend": "osqp", "qp_fast": False}),
        ("exp2", {"balancer": "lqr", "coupling": "model"},
         {"balancer": "lqr", "coupling": "model"}),
        ("exp2", {"arm_task": "cog-qp"}, {"arm_task": "cog-qp"}),  # applied, and recorded
    ],
)  # fmt: skip
def test_controller_overrides(scenario, given, options):
    assert controller_overrides(load_scenario(scenario), given) == options


@pytest.mark.parametrize(
    ("given", "needle"),
    [
        ({"balancer": "mpc"}, "--balancer: 'mpc' is not one of backstepping, pd, lqr"),
        ({"arm_task": "ik"}, "--arm-task: 'ik'"),
        ({"coupling": "guess"}, "--coupling: 'guess'"),
        ({"arm_torque": "pid"}, "--arm-torque: 'pid'"),
        ({"qp_backend": "osqp"}, "--qp-backend: only the arm task 'cog-qp' uses a QP solver"),
        ({"arm_task": "hold"}, "scenario.commands.x_cog: the arm task 'hold' does not read"),
    ],
)
def test_controller_overrides_rejects_what_would_not_run_as_asked(given, needle):
    with pytest.raises(TwmmInputError, match=re.escape(needle)):
        controller_overrides(load_scenario("exp1"), given)


def test_run_label_fills_in_the_scenario():
    sc = load_scenario("exp1")
    assert run_label(sc, {"balancer": "pd", "arm_task": "cog-qp"}) == "pd/cog-qp"
    assert run_label(sc, {}) == f"{sc.controller['balancer']}/{sc.controller['arm_task']}"


def test_summary_line_leaves_out_nan():
    m = {"pitch_err_max_deg": 0.1234, "pitch_err_rms_deg": float("nan"), "cog_x_err_max_mm": 1.0,
         "cog_x_err_rms_mm": 0.5, "cog_z_err_max_mm": 0.25, "tau_w_peak": 1.5,
         "base_travel_m": -2.0, "fallen": False}  # fmt: skip
    assert summary_line("x", m) == (
        "x: balanced; pitch max 0.123 deg, CoG x max 1.00 mm, CoG x RMS 0.50 mm, "
        "CoG z max 0.25 mm, peak tau_w 1.500 N m, travel -2.00 m"
    )
