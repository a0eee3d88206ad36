"""The 3D run's figure (sim.plots3d): four panels, six with the controller's columns."""

from __future__ import annotations

import numpy as np

from twmm_wbc.sim.plots3d import build_figure3d, plot_run3d


def _cols(n: int = 200, controlled: bool = False, ee: bool = False) -> dict:
    t = np.linspace(0.0, 2.0, n)
    cols = {"t": t, "x": 0.3 * t, "y": 0.0 * t, "q0": 0.1 * np.sin(t), "v": 0.3 + 0 * t,
            "dpsi": 0.0 * t, "N_r": 70 + 0 * t, "N_l": 71 + 0 * t, "Fx_r": 0 * t,
            "Fy_r": 0 * t, "Fx_l": 0 * t, "Fy_l": 0 * t}  # fmt: skip
    if controlled:
        cols.update({"q0_cmd": 0.1 * np.sin(t), "x_cog": 0.1 + 0 * t, "y_cog": 0 * t,
                     "z_cog": 0.6 + 0 * t, "x_cog_cmd": 0.1 + 0 * t, "y_cog_cmd": 0 * t,
                     "z_cog_cmd": np.full(n, np.nan)})  # fmt: skip
    if ee:
        cols["ee_err"] = 0.002 + 0.001 * np.sin(5 * t)
    return cols


def test_an_open_loop_run_has_four_panels():
    fig = build_figure3d(_cols(), mu=0.8, title="t")
    assert len(fig.axes) == 5  # four and the yaw rate's right-hand axis
    assert [ax.get_title()[:3] for ax in fig.axes[:4]] == ["(a)", "(b)", "(c)", "(d)"]


def test_a_controlled_run_adds_the_cog_and_the_end_effector(tmp_path):
    cols = _cols(controlled=True, ee=True)
    fig = build_figure3d(cols, event={"status": "lift-off", "t": 1.0, "wheel": "left"})
    titles = [ax.get_title() for ax in fig.axes]
    e = next(ax for ax in fig.axes if ax.get_title().startswith("(e)"))
    f = next(ax for ax in fig.axes if ax.get_title().startswith("(f)"))
    assert any(t.startswith("(b)") for t in titles)
    labels = [ln.get_label() for ln in e.get_lines()]
    # the rows the task holds have a dashed target; z (NaN: not held) has none
    assert "x target" in labels and "y target" in labels and "z target" not in labels
    err = next(ln for ln in f.get_lines() if ln.get_label() == "|p - p_ref|")
    np.testing.assert_allclose(err.get_ydata(), 1e3 * cols["ee_err"])
    assert plot_run3d(cols, tmp_path / "f.png").stat().st_size > 10_000
