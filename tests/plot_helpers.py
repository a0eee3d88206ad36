"""Checks on matplotlib figures shared by the tests of sim.view.plots."""

from __future__ import annotations

import numpy as np


def time_axes(fig, t) -> list:
    """The axes of ``fig`` that draw a line against ``t`` and show their own x axis (a twin's
    is hidden: it shares its panel's).

    Args:
        fig: the matplotlib Figure.
        t: the log's time column [s].
    """
    return [ax for ax in fig.axes if ax.xaxis.get_visible()
            and any(np.array_equal(ln.get_xdata(), t) for ln in ax.get_lines())]  # fmt: skip


def assert_time_labelled(fig, t, n_panels: int) -> None:
    """Assert that ``fig`` has ``n_panels`` panels over time (:func:`time_axes`), each with
    the x label "time [s]" and visible, non-empty tick labels once drawn.

    Args:
        fig: the matplotlib Figure.
        t: the log's time column [s].
        n_panels: how many panels draw against time.
    """
    fig.canvas.draw()
    axes = time_axes(fig, t)
    assert len(axes) == n_panels
    for ax in axes:
        assert ax.get_xlabel() == "time [s]", ax.get_title()
        shown = [tk.get_text() for tk in ax.get_xticklabels() if tk.get_visible()]
        assert any(shown), f"{ax.get_title()}: no time tick labels"
