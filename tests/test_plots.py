"""The run figure and the overlay: what is drawn on which panel, read off the Figure objects."""

from __future__ import annotations

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
import pytest
from plot_helpers import assert_time_labelled, time_axes

from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import load_scenario
from twmm_wbc.sim.view.plots import (
    PAYLOAD_MIN_HALF_SPAN,
    PAYLOAD_RESOLUTION,
    build_figure,
    carries_payload,
    min_span,
    plot_overlay,
    plot_run,
)


def _columns(velocity_mode: bool, n: int = 501) -> dict[str, np.ndarray]:
    """A synthetic log: 5 s at 10 ms, a CoG sine, and either a pitch or a velocity command."""
    t = np.linspace(0.0, 5.0, n)
    v_cmd = np.where(t >= 1.0, 0.3, 0.0)
    nan = np.full(n, np.nan)
    return {
        "t": t,
        "q0": 0.01 * np.sin(t),
        "x": np.cumsum(v_cmd) * (t[1] - t[0]) if velocity_mode else 0.1 * t,
        "dx": 0.9 * v_cmd if velocity_mode else np.full(n, 0.1),
        "x_cog": 0.02 * np.sin(t),
        "z_cog": np.full(n, 0.3),
        "q0_cmd": 0.01 * np.sin(t) if not velocity_mode else 0.008 * np.sin(t),
        "x_cog_cmd": 0.02 * np.sin(t),
        "z_cog_cmd": nan,
        "v_cmd": v_cmd if velocity_mode else nan,
    }


def _with_estimator(cols: dict, mass=0.0, true=0.0) -> dict:
    """``cols`` with the estimator's columns: the applied mass ``mass`` and the plant's
    payload ``true`` [kg] (scalars or arrays), and a raw estimate that jitters by 1 g."""
    n = len(cols["t"])
    return cols | {"payload_mass": np.broadcast_to(mass, n).astype(float),
                   "payload_estimate": 0.001 * np.sin(cols["t"]),
                   "payload_true": np.broadcast_to(true, n).astype(float)}  # fmt: skip


def _lines_by_label(ax) -> dict:
    return {line.get_label(): line for line in ax.get_lines()}


def _panel_b_axes(fig):
    """The axes that share panel (b)'s position: the panel and, in velocity mode, its twin."""
    b = fig.axes[1]
    return [ax for ax in fig.axes if ax.get_position().bounds == b.get_position().bounds]


def test_velocity_mode_draws_the_velocity_reference_in_the_wheel_panel():
    cols = _columns(velocity_mode=True)
    fig = build_figure({"": cols}, "drive")
    try:
        b_axes = _panel_b_axes(fig)
        assert len(b_axes) == 2  # x on the left, velocities on a twin axis on the right
        twin = b_axes[1]
        assert "m/s" in twin.get_ylabel()
        lines = _lines_by_label(twin)
        np.testing.assert_array_equal(lines["v_cmd"].get_ydata(), cols["v_cmd"])
        np.testing.assert_array_equal(lines["dx"].get_ydata(), cols["dx"])
        # one legend for panel (b) names the position, the velocity and its reference
        texts = [t.get_text() for t in b_axes[0].get_legend().get_texts()]
        assert texts == ["x", "dx", "v_cmd"]
        assert fig._suptitle.get_text() == "drive"
    finally:
        plt.close(fig)


def test_pitch_mode_has_no_velocity_axis():
    fig = build_figure({"": _columns(velocity_mode=False)})
    try:
        assert len(_panel_b_axes(fig)) == 1 and len(fig.axes) == 4
        assert "v_cmd" not in _lines_by_label(fig.axes[1])
        # commands drawn where the log has them, not where it is all NaN (z_cog_cmd here)
        assert "x_cog_cmd" in _lines_by_label(fig.axes[2])
        assert "z_cog_cmd" not in _lines_by_label(fig.axes[3])
    finally:
        plt.close(fig)


@pytest.mark.parametrize("n_runs", [2, 5])
def test_identical_runs_are_told_apart_by_style_and_marker(n_runs):
    """Overlaid identical runs: each has its own colour, and its own line style or marker,
    so one cannot hide another; their markers sit at different samples."""
    cols = _columns(velocity_mode=False)
    runs = {f"run{i}": cols for i in range(n_runs)}
    fig = build_figure(runs)
    try:
        for ax in fig.axes:
            lines = [ln for ln in ax.get_lines() if ln.get_label() in runs]
            assert [ln.get_label() for ln in lines] == list(runs)
            colours = {ln.get_color() for ln in lines}
            looks = {(ln.get_linestyle(), ln.get_marker()) for ln in lines}
            assert len(colours) == n_runs and len(looks) == n_runs
            marked = [ln.get_markevery() for ln in lines if ln.get_marker() not in ("None", "")]
            assert len(marked) == n_runs - 1 and len(set(marked)) == n_runs - 1
    finally:
        plt.close(fig)


def test_plot_functions_write_the_png(tmp_path):
    cols = _columns(velocity_mode=True)
    one = plot_run(cols, tmp_path / "figure.png", title="drive")
    two = plot_overlay({"a": cols, "b": cols}, tmp_path / "overlay.png")
    for path in (one, two):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("velocity_mode", [False, True])
@pytest.mark.parametrize("payload", [False, True])
@pytest.mark.parametrize("n_runs", [1, 2])
def test_every_panel_over_time_has_its_time_axis_labelled(velocity_mode, payload, n_runs):
    """Also with the payload panel below the four (the layout that hid (a)-(d)'s time axes)
    and in an overlay."""
    cols = _columns(velocity_mode)
    if payload:
        cols = _with_estimator(cols, mass=np.where(cols["t"] > 2.0, 0.4, 0.0), true=0.4)
    fig = build_figure({f"run{i}": cols for i in range(n_runs)})
    try:
        assert_time_labelled(fig, cols["t"], 5 if payload else 4)
    finally:
        plt.close(fig)


def _titles(fig) -> list[str]:
    return [ax.get_title() for ax in fig.axes if ax.get_title()]


def test_the_payload_panel_appears_only_with_a_payload():
    """An estimator that ran and estimated nothing (its raw estimate jitters below the
    resolution, the applied mass stays 0) draws no payload panel; a payload carried by the
    plant, or an applied estimate above the resolution, does."""
    cols = _columns(velocity_mode=False)
    below = 0.5 * PAYLOAD_RESOLUTION
    cases = {
        "none": (_with_estimator(cols), False),
        "below the resolution": (_with_estimator(cols, mass=below), False),
        "estimated": (_with_estimator(cols, mass=np.where(cols["t"] > 1.0, 0.3, 0.0)), True),
        "carried": (_with_estimator(cols, true=np.where(cols["t"] > 3.0, 0.5, 0.0)), True),
        "no estimator": (cols, False),
    }
    for name, (log, shown) in cases.items():
        assert carries_payload(log) is shown, name
        fig = build_figure({"": log})
        try:
            panel = [t for t in _titles(fig) if t.startswith("(e)")]
            assert len(panel) == int(shown), name
            assert len(time_axes(fig, cols["t"])) == 4 + int(shown), name
        finally:
            plt.close(fig)


def test_a_few_grams_estimated_are_drawn_on_a_span_of_grams_not_filling_the_panel():
    cols = _columns(velocity_mode=False)
    log = _with_estimator(cols, mass=np.where((cols["t"] > 3.0) & (cols["t"] < 3.5), 0.003, 0.0))
    fig = build_figure({"": log})
    try:
        e = next(ax for ax in fig.axes if ax.get_title().startswith("(e)"))
        lo, hi = e.get_ylim()
        assert hi - lo >= 2.0 * PAYLOAD_MIN_HALF_SPAN * (1 - 1e-12)
        assert lo < 0.0 and hi > 0.003
    finally:
        plt.close(fig)


def test_the_overlay_draws_the_payload_of_the_run_that_carries_it():
    cols = _columns(velocity_mode=False)
    true = np.where(cols["t"] > 3.0, 0.5, 0.0)
    fig = build_figure({"without": _with_estimator(cols),
                        "with": _with_estimator(cols, mass=0.9 * true, true=true)})  # fmt: skip
    try:
        e = next(ax for ax in fig.axes if ax.get_title().startswith("(e)"))
        lines = _lines_by_label(e)
        np.testing.assert_array_equal(lines["true payload"].get_ydata(), true)
        np.testing.assert_array_equal(lines["with"].get_ydata(), 0.9 * true)
    finally:
        plt.close(fig)


def test_min_span_widens_a_flat_axis_and_keeps_a_wide_one():
    fig, (flat, wide) = plt.subplots(1, 2)
    try:
        flat.plot([0, 1, 2], [2.0, 2.0 + 1e-9, 2.0 - 1e-9])  # autoscaled to +-1e-9
        wide.plot([0, 1, 2], [0.0, 5.0, 0.0])
        before = wide.get_ylim()
        min_span(flat, 0.05)
        min_span(wide, 0.05)
        lo, hi = flat.get_ylim()
        assert hi - lo == pytest.approx(0.1) and lo < 2.0 < hi
        assert wide.get_ylim() == before
    finally:
        plt.close(fig)


@pytest.mark.parametrize("payload", [0.0, 0.5])
def test_a_short_exp1_run_has_the_payload_panel_only_when_it_carries_one(payload):
    """The real estimator (on by default) on exp1's first 1.5 s: without a payload its
    applied mass stays within the resolution, so there is no panel; with 0.5 kg in the plant
    there is one, and every panel keeps its time axis."""
    sc = dataclasses.replace(load_scenario("exp1"), duration=1.5, payload=payload)
    cols = run_scenario(sc).log.columns
    assert "payload_mass" in cols  # the estimator ran
    fig = build_figure({"": cols}, "exp1")
    try:
        assert any(t.startswith("(e)") for t in _titles(fig)) is (payload > 0)
        assert_time_labelled(fig, cols["t"], 5 if payload > 0 else 4)
    finally:
        plt.close(fig)


def test_a_sagittal_log_gets_the_papers_panels():
    """The paper robot's run on the sagittal plant (no y: a run along a line): the panels of
    the paper's Fig. 8-10, two to a row, and none of a 3D log's (path, speed, yaw rate,
    forces)."""
    fig = build_figure({"": _columns(velocity_mode=False)})
    try:
        assert _titles(fig) == ["(a) pitch", "(b) wheel position", "(c) arm CoG x, vehicle frame",
                                "(d) arm CoG z, vehicle frame (not held)"]  # fmt: skip
        a, b, c, _ = fig.axes
        assert a.get_position().y0 == pytest.approx(b.get_position().y0)  # (a), (b) one row
        assert c.get_position().y0 < a.get_position().y0
    finally:
        plt.close(fig)


def test_the_sagittal_figure_module_before_0_3_is_the_one_figure():
    import importlib
    import sys

    from twmm_wbc.sim.view import plots

    sys.modules.pop("twmm_wbc.sim.view.sagittal_plots", None)
    with pytest.warns(DeprecationWarning, match="sagittal_plots is deprecated"):
        old = importlib.import_module("twmm_wbc.sim.view.sagittal_plots")
    assert old is plots and old.build_figure is build_figure
