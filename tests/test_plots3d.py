"""The figure of a 3D run (sim.view.plots, the one figure of every robot): which panels a 3D
log gets, what each draws and how its axes are scaled, read off the Figure objects."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pytest
from plot_helpers import assert_time_labelled

from twmm_wbc.sim.view.plots import MIN_HALF_SPAN, build_figure, plot_run


def _cols(n: int = 200, controlled: bool = False, ee: bool = False) -> dict:
    """A synthetic 3D log: 2 s straight at 0.3 m/s (the yaw rate 1e-16 rad/s noise); the
    controlled one holds the CoG's x and y (x at 100 mm, z at 600 mm, not held)."""
    t = np.linspace(0.0, 2.0, n)
    noise = 1e-16 * np.sin(37.0 * t)
    cols = {"t": t, "x": 0.3 * t, "y": 0.0 * t, "q0": 0.1 * np.sin(t), "v": 0.3 + 0 * t,
            "dpsi": noise, "N_r": 70 + 0 * t, "N_l": 71 + 0 * t, "Fx_r": 0 * t,
            "Fy_r": 0 * t, "Fx_l": 0 * t, "Fy_l": 0 * t}  # fmt: skip
    if controlled:
        cols.update({"v_cmd": 0.3 + 0 * t, "w_cmd": 0 * t, "q0_cmd": 0.1 * np.sin(t),
                     "x_cog": 0.1 + 1e-3 * np.sin(3 * t), "y_cog": 0 * t, "z_cog": 0.6 + 0 * t,
                     "x_cog_cmd": 0.1 + 0 * t, "y_cog_cmd": 0 * t,
                     "z_cog_cmd": np.full(n, np.nan)})  # fmt: skip
    if ee:
        cols["ee_err"] = 0.002 + 0.001 * np.sin(5 * t)
    return cols


@pytest.fixture
def figure():
    """Build the figure of one run's columns with :func:`build_figure`'s keywords; closed
    after the test."""
    made = []

    def build(cols, **kwargs):
        made.append(build_figure({"": cols}, **kwargs))
        return made[-1]

    yield build
    for fig in made:
        plt.close(fig)


def _panel(fig, title: str):
    """The one axes whose title (after its letter) starts with ``title``."""
    found = [ax for ax in fig.axes if ax.get_title().partition(") ")[2].startswith(title)]
    assert len(found) == 1, [ax.get_title() for ax in fig.axes]
    return found[0]


def _labels(ax) -> list[str]:
    return [ln.get_label() for ln in ax.get_lines()]


def test_an_open_loop_run_has_five_panels_lettered_in_order(figure):
    fig = figure(_cols(), mu=0.8, title="t")
    titles = [ax.get_title() for ax in fig.axes]
    assert [t[:3] for t in titles] == ["(a)", "(b)", "(c)", "(d)", "(e)"]
    assert [t[4:] for t in titles][1:4] == ["pitch", "forward speed", "yaw rate"]
    assert "|F_r| / mu" in _labels(_panel(fig, "normal forces"))


@pytest.mark.parametrize("ee", [False, True])
def test_every_panel_shows_something(figure, ee):
    """No panel without a line that has finite data: without end-effector windows (turn)
    there is no end-effector panel, with them there is one."""
    fig = figure(_cols(controlled=True, ee=ee))
    for ax in fig.axes:
        finite = [ln for ln in ax.get_lines() if np.isfinite(ln.get_ydata()).any()]
        assert finite, ax.get_title()
    assert any("end effector" in ax.get_title() for ax in fig.axes) is ee
    assert len(fig.axes) == 8 + int(ee)


@pytest.mark.parametrize("controlled", [False, True])
def test_every_panel_over_time_has_its_time_axis_labelled(figure, controlled):
    cols = _cols(controlled=controlled, ee=controlled)
    fig = figure(cols, mu=0.8)
    assert_time_labelled(fig, cols["t"], 8 if controlled else 4)
    assert _panel(fig, "path").get_xlabel() == "x [m]"


def test_the_commands_are_drawn_against_what_they_command(figure):
    cols = _cols(controlled=True)
    fig = figure(cols)
    speed = {ln.get_label(): ln for ln in _panel(fig, "forward speed").get_lines()}
    np.testing.assert_array_equal(speed["v_cmd"].get_ydata(), cols["v_cmd"])
    np.testing.assert_array_equal(speed["v"].get_ydata(), cols["v"])
    yaw = {ln.get_label(): ln for ln in _panel(fig, "yaw rate").get_lines()}
    np.testing.assert_array_equal(yaw["w_cmd"].get_ydata(), np.degrees(cols["w_cmd"]))
    assert "q0_cmd" in _labels(_panel(fig, "pitch"))


@pytest.mark.parametrize("controlled", [False, True])
def test_a_zero_yaw_rate_is_drawn_on_a_meaningful_span(figure, controlled):
    """1e-16 rad/s of noise does not fill the yaw-rate panel: it spans at least +-0.05 rad/s."""
    fig = figure(_cols(controlled=controlled))
    lo, hi = _panel(fig, "yaw rate").get_ylim()
    assert hi - lo >= 2.0 * math.degrees(0.05) * (1 - 1e-12)
    assert lo < 0.0 < hi
    assert MIN_HALF_SPAN["dpsi"] == pytest.approx(math.degrees(0.05))


def test_a_turning_yaw_rate_keeps_its_own_scale(figure):
    cols = _cols(controlled=True)
    cols["dpsi"] = cols["w_cmd"] = np.where(cols["t"] > 1.0, -0.333, 0.333)
    lo, hi = _panel(figure(cols), "yaw rate").get_ylim()
    assert lo < math.degrees(-0.333) and hi > math.degrees(0.333)
    assert hi - lo < 1.5 * 2 * math.degrees(0.333)


def test_each_cog_row_has_its_own_panel_and_scale(figure):
    """x at 100 mm moves by 1 mm about its target: its panel is scaled to that, not to a
    0-600 mm axis shared with z; y and x have their targets, z (NaN: not held) none."""
    cols = _cols(controlled=True)
    fig = figure(cols)
    rows = {axis: _panel(fig, f"arm CoG {axis}") for axis in "xyz"}
    for axis, ax in rows.items():
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        np.testing.assert_allclose(lines[f"{axis}_cog"].get_ydata(), 1e3 * cols[f"{axis}_cog"])
        assert (f"{axis}_cog_cmd" in lines) is (axis != "z")
        assert ax.get_ylabel() == f"{axis}_cog [mm]"
    lo, hi = rows["x"].get_ylim()
    assert 95.0 < lo < 99.0 and 101.0 < hi < 105.0
    assert "(not held)" in rows["z"].get_title() and "(not held)" not in rows["x"].get_title()
    # a flat row still spans at least +-1 mm
    lo, hi = rows["y"].get_ylim()
    assert hi - lo >= 2.0 * MIN_HALF_SPAN["cog"] * (1 - 1e-12)


def test_the_end_effector_error_and_the_contact_event(figure, tmp_path):
    cols = _cols(controlled=True, ee=True)
    fig = figure(cols, event={"status": "lift-off", "t": 1.0, "wheel": "left"})
    err = next(ln for ln in _panel(fig, "end effector").get_lines()
               if ln.get_label() == "|p - p_ref|")  # fmt: skip
    np.testing.assert_allclose(err.get_ydata(), 1e3 * cols["ee_err"])
    assert _panel(fig, "end effector").get_ylim()[0] == 0.0
    # the event: a vertical line at 1 s in every panel over time, named once
    timed = [ax for ax in fig.axes if ax.get_xlabel() == "time [s]"]
    assert len(timed) == 8
    for ax in timed:
        assert any(np.array_equal(ln.get_xdata(), [1.0, 1.0]) for ln in ax.get_lines())
    named = [ax for ax in timed if "lift-off (left)" in _labels(ax)]
    assert named == [_panel(fig, "normal forces")]
    assert plot_run(cols, tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"


def test_the_waypoints_are_drawn_in_the_path_panel(figure):
    points = [[0.2, 0.0], [0.5, 0.1], [0.6, -0.1]]
    path = _panel(figure(_cols(controlled=True), waypoints=points), "path")
    marks = {ln.get_label(): ln for ln in path.get_lines()}["waypoints"]
    np.testing.assert_array_equal(np.column_stack(marks.get_data()), points)
    assert [t.get_text() for t in path.texts] == ["0", "1", "2"]
    assert "waypoints" not in _labels(_panel(figure(_cols(controlled=True)), "path"))


def test_an_overlay_of_3d_runs_draws_each_run_in_every_panel(figure):
    """Two 3D runs overlaid (twmm compare on a 3D scenario): each run's path, pitch, speed and
    forces in its own colour, the commands once, from the first run."""
    slow = _cols(controlled=True)
    fast = slow | {"x": 0.4 * slow["t"], "v": 0.4 + 0 * slow["t"], "N_r": 65 + 0 * slow["t"]}
    runs = {"slow": slow, "fast": fast}
    fig = build_figure(runs, mu=0.8)
    try:
        assert len(fig.axes) == 8  # the same panels as one run's
        path = _labels(_panel(fig, "path"))
        assert "slow" in path and "fast" in path
        speed = {ln.get_label(): ln for ln in _panel(fig, "forward speed").get_lines()}
        np.testing.assert_array_equal(speed["fast"].get_ydata(), fast["v"])
        assert speed["slow"].get_color() != speed["fast"].get_color()
        assert _labels(_panel(fig, "forward speed")).count("v_cmd") == 1
        forces = _labels(_panel(fig, "normal forces"))
        assert {"slow: N_r", "slow: N_l", "fast: N_r", "fast: N_l"} <= set(forces)
    finally:
        plt.close(fig)


def test_the_3d_figure_names_before_0_3_warn_and_draw_the_one_figure(tmp_path):
    from twmm_wbc.sim.view import plots

    cols = _cols(controlled=True)
    with pytest.warns(DeprecationWarning, match="build_figure3d is deprecated"):
        old = plots.build_figure3d(cols, 0.8, "t")
    try:
        new = build_figure({"": cols}, "t", mu=0.8)
        assert [ax.get_title() for ax in old.axes] == [ax.get_title() for ax in new.axes]
        plt.close(new)
    finally:
        plt.close(old)
    with pytest.warns(DeprecationWarning, match="plot_run3d is deprecated"):
        png = plots.plot_run3d(cols, tmp_path / "f.png", mu=0.8)
    assert png.read_bytes()[:4] == b"\x89PNG"
