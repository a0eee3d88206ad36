"""What ``twmm run`` and ``twmm compare`` share: the option -> controller-option mapping."""

from __future__ import annotations

import pytest
from twmm_wbc.sim.cli.common import controller_overrides, run_label, summary_line
from twmm_wbc.sim.scenario import load_scenario

from twmm_wbc.errors import TwmmInputError


@pytest.mark.parametrize(
    ("controller", "cog", "backend", "options"),
    [
        (None, None, None, {}),
        ("pd", None, None, {"balancer": "pd"}),
        (None, "wpi", None, {"cog_solver": "wpi"}),
        (None, "wpi", "osqp", {"cog_solver": "wpi"}),
        (None, "qp", None, {"cog_solver": "qp-fast:daqp"}),
        (None, "qp", "osqp", {"cog_solver": "qp-fast:osqp"}),
        (None, None, "proxqp", {"cog_solver": "qp-fast:proxqp"}),
        ("lqr", "qp", None, {"balancer": "lqr", "cog_solver": "qp-fast:daqp"}),
    ],
)
def test_controller_overrides(controller, cog, backend, options):
    assert controller_overrides(controller, cog, backend) == options


@pytest.mark.parametrize(
    ("controller", "cog", "needle"),
    [("mpc", None, "--controller: 'mpc'"), (None, "ik", "--cog: 'ik'")],
)
def test_controller_overrides_rejects_unknown_values(controller, cog, needle):
    with pytest.raises(TwmmInputError, match=needle):
        controller_overrides(controller, cog, None)


def test_run_label_fills_in_the_scenario():
    sc = load_scenario("exp1")
    assert run_label(sc, "pd", "qp") == "pd/qp"
    assert run_label(sc, None, None) == f"{sc.controller['balancer']}/{sc.controller['cog']}"


def test_summary_line_leaves_out_nan():
    m = {"pitch_err_max_deg": 0.1234, "pitch_err_rms_deg": float("nan"), "cog_x_err_max_mm": 1.0,
         "cog_x_err_rms_mm": 0.5, "cog_z_err_max_mm": 0.25, "tau_w_peak": 1.5,
         "base_travel_m": -2.0, "fallen": False}  # fmt: skip
    assert summary_line("x", m) == (
        "x: balanced; pitch max 0.123 deg, CoG x max 1.00 mm, CoG x RMS 0.50 mm, "
        "CoG z max 0.25 mm, peak tau_w 1.500 N m, travel -2.00 m"
    )
