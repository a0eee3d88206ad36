"""The run figure and the overlay: what is drawn on which panel, read off the Figure objects."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from twmm_wbc.sim.plots import build_figure, plot_overlay, plot_run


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
        np.testing.assert_array_equal(lines["response: dx"].get_ydata(), cols["dx"])
        # one legend for panel (b) names the position, the velocity and its reference
        texts = [t.get_text() for t in b_axes[0].get_legend().get_texts()]
        assert texts == ["response", "response: dx", "v_cmd"]
        assert fig._suptitle.get_text() == "drive"
    finally:
        plt.close(fig)


def test_pitch_mode_has_no_velocity_axis():
    fig = build_figure({"": _columns(velocity_mode=False)})
    try:
        assert len(_panel_b_axes(fig)) == 1 and len(fig.axes) == 4
        assert "v_cmd" not in _lines_by_label(fig.axes[1])
        # commands drawn where the log has them, not where it is all NaN (z_cog_cmd here)
        assert "command" in _lines_by_label(fig.axes[2])
        assert "command" not in _lines_by_label(fig.axes[3])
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
