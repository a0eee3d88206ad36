"""The bench's cases (sim/bench/cases*.py, one module per layer for every robot): the names and
the calls of every case are those the issue's ratios are compared by across runs."""

from __future__ import annotations

import importlib
import sys
import warnings

import numpy as np

#: Every case of main's ``twmm bench --quick --json`` before the cases were one module per
#: layer (issue #20 item 5), in report order, with its calls per quick round.
MAIN_CASES = (
    ("balance_step", 200),
    ("robot_terms", 100),
    ("controller_step", 50),
    ("controller_step_cog_wpi", 50),
    ("controller_step_cog_qp_fast_osqp", 50),
    ("controller_step_cog_qp_fast_daqp", 50),
    ("controller_step_cog_qp_fast_proxqp", 50),
    ("controller_step_cog_qp_daqp", 50),
    ("controller_step_cog_qp_osqp", 50),
    ("controller_step_cog_qp_proxqp", 50),
    ("controller_step_cog_qp_quadprog", 50),
    ("controller_step_cog_payload_rls", 50),
    ("controller_step_cog_inertial_rls", 50),
    ("scaling_cog_wpi_3dof", 50),
    ("scaling_cog_wpi_7dof", 50),
    ("pink_solve_ik_daqp", 50),
    ("closed_loop_exp1_tick", 100),
    ("runner_exp1_tick", 201),
    ("pin_computeAllTerms", 200),
    ("plant_step", 50),
    ("plant_step_at_stop", 20),
    ("plant_step_constrained", 50),
    ("pin_aba", 200),
    ("pin_aba_full", 200),
    ("pin_computeMinverse", 200),
    ("plant3d_step_paper", 50),
    ("pin_aba_3d_paper", 200),
    ("plant3d_step_panda", 50),
    ("pin_aba_3d_panda", 200),
    ("plant3d_step_z1", 50),
    ("pin_aba_3d_z1", 200),
    ("mujoco_step_paper", 50),
    ("mujoco_step_z1", 50),
    ("controller3d_step_paper", 50),
    ("controller3d_step_z1", 50),
    ("controller3d_step_panda", 50),
    ("controller3d_step_z1_ee", 50),
    ("controller3d_step_panda_ee", 50),
    ("controller3d_step_z1_no_estimator", 50),
    ("controller3d_step_z1_inertial_rls", 50),
    ("pink_solve_ik_daqp_z1", 50),
    ("closed_loop3d_tick_z1", 50),
    ("runner3d_tick_z1", 201),
)
#: the cases one per CoG QP backend installed (qpsolvers' extras differ between machines)
QP = "controller_step_cog_qp_"


def _names_here() -> list[str]:
    from twmm_wbc.sim.bench.cases import BENCHMARKS

    return [b.name for b in BENCHMARKS]


def test_every_case_keeps_its_name_and_place():
    names = _names_here()
    main = [n for n, _ in MAIN_CASES]
    assert [n for n in names if not n.startswith(QP)] == [n for n in main if not n.startswith(QP)]
    qp_here = [n for n in names if n.startswith(QP)]
    assert [n for n in qp_here if n in main] == [n for n in main if n in qp_here]


def test_the_qp_cases_are_the_installed_backends():
    from twmm_wbc.control.cog_qp import cog_solver_variants

    names = _names_here()
    want = [
        "controller_step_cog_" + s.replace(":", "_").replace("-", "_")
        for s in cog_solver_variants()
    ]
    assert [n for n in names if n.startswith("controller_step_cog_") and n in want] == want


def test_every_case_makes_the_calls_it_made():
    """Each quick case (the optional peers skipped when not installed) makes main's number of
    calls per round."""
    from twmm_wbc.sim.bench.cases import BENCHMARKS
    from twmm_wbc.sim.bench.framework import BenchContext

    main = dict(MAIN_CASES)
    ctx = BenchContext.default()
    calls = {}
    for b in BENCHMARKS:
        case = b.make(ctx, True)
        if case is not None:
            calls[b.name] = case.calls
    assert calls == {n: main[n] for n in calls}
    assert {"plant3d_step_panda", "controller3d_step_panda_ee", "runner3d_tick_z1"} <= set(calls)


def test_the_3d_setup_keeps_its_postures():
    """The 3D controller cases start from Table 4 (paper), mid-range, the Panda's elbow at
    -1.5 rad (the start tests/replay3d.py records from)."""
    from twmm_wbc.robot.params import TABLE4_POSTURE_DEG
    from twmm_wbc.sim.bench.cases_controller import _setup

    r, q, state0 = _setup("paper")
    assert np.array_equal(q, np.radians(TABLE4_POSTURE_DEG))
    for name in ("z1", "panda"):
        r, q, state0 = _setup(name)
        mid = 0.5 * (np.maximum(r.lower, -np.pi) + np.minimum(r.upper, np.pi))
        if name == "panda":
            mid[3] = -1.5
        assert np.array_equal(q, mid) and np.array_equal(state0.q, mid), name
        assert (state0.v, state0.dpsi) == (0.5, 0.5 / 1.5)


def test_the_old_3d_controller_cases_path_serves_the_replays_names():
    old = "twmm_wbc.sim.bench.cases_controller3d"
    sys.modules.pop(old, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(old)
    from twmm_wbc.sim.bench import cases_controller

    assert module is cases_controller
    assert any("cases_controller3d is deprecated" in str(w.message) for w in caught)
    for name in ("V", "W", "_controller", "_reset", "_setup"):  # tests/replay3d.py's import
        assert hasattr(module, name), name
