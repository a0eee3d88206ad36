"""The figure of a run, or of several overlaid, for every robot: a panel per quantity the logs
have (:mod:`.panels`), lettered in reading order.

:func:`build_figure` returns the matplotlib ``Figure`` (what the tests inspect);
:func:`plot_run` and :func:`plot_overlay` save it as a PNG. The names of the 3D figure before
0.3 (``build_figure3d``, ``plot_run3d``) are this figure's, warning.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .panels import (
    MIN_HALF_SPAN,
    PANELS,
    PAYLOAD_MIN_HALF_SPAN,
    PAYLOAD_RESOLUTION,
    Context,
    Panel,
    carries_payload,
    min_span,
    run_style,
    time_axis,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["MIN_HALF_SPAN", "PAYLOAD_MIN_HALF_SPAN", "PAYLOAD_RESOLUTION", "build_figure",
           "carries_payload", "columns_for", "min_span", "plot_overlay", "plot_run", "run_style",
           "time_axis"]  # fmt: skip

#: A figure with more panels than this (the payload's row apart) has three panels a row,
#: else two (the paper's Fig. 8-10: pitch, wheel position, CoG x, CoG z).
TWO_COLUMNS_UP_TO = 4
#: The letters of the panels, in reading order.
LETTERS = "abcdefghijklmn"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def columns_for(n_panels: int) -> int:
    """Panels per row of a figure of ``n_panels`` (the payload's row not counted)."""
    return 2 if n_panels <= TWO_COLUMNS_UP_TO else 3


def _layout(panels: list[Panel]) -> tuple[list[Panel | None], list[Panel], int]:
    """The grid's places in reading order (None: a free place, so that a group of panels
    starts a row of its own), the panels a row wide, and the panels per row."""
    grid = [p for p in panels if p.group != "wide"]
    per_row = columns_for(len(grid))
    places: list[Panel | None] = []
    group = ""
    for p in grid:
        if p.group and p.group != group:
            places += [None] * (-len(places) % per_row)
        group = p.group
        places.append(p)
    return places, [p for p in panels if p.group == "wide"], per_row


def build_figure(runs: dict[str, dict], title: str = "", mu: float | None = None,
                 event: dict | None = None, waypoints: Sequence = ()) -> Figure:  # fmt: skip
    """The panels of one run or several overlaid (label -> a log's columns, SI, rad), each
    lettered in reading order; a panel is drawn when a run's log has its quantity.

    The panels (:data:`~.panels.PANELS`): the axle midpoint's path x-y [m] seen from above
    (a log with ``y``; its start and end marked, the ``waypoints`` numbered); against time
    [s]: pitch q0 [deg] (with q0_cmd); the wheel position x [m] (a log without ``y``: a run
    along a line; in velocity mode with ``v_cmd`` and each run's ``dx`` [m/s] on a twin axis);
    forward speed v [m/s] (with v_cmd); yaw rate dpsi [deg/s] (with w_cmd); the normal forces
    N_r, N_l [N] (a log that has them: a 3D plant's) with each wheel's traction |F| / mu [N]
    when ``mu`` is given; the end effector's error [mm] (end-effector windows); each row of
    the arm CoG in the vehicle frame [mm] the log has, with its target (dashed) where the task
    holds that row, starting a row of panels; and when a run carried or estimated a payload
    (:func:`~.panels.carries_payload`) the mass the controller's model carries [kg] with the
    plant's true payload, a row across the figure. Four panels or fewer (the paper robot's
    run on the sagittal plant: pitch, wheel position, CoG x, CoG z, the paper's Fig. 8-10) are
    two to a row, more three. The commands are drawn from the first run; each run has its own
    colour, line style and (from the second run on) markers, so that identical runs do not
    hide each other. The contact event (slip / lift-off) is a vertical line in every panel
    over time, named in the forces' legend.

    Args:
        runs: label -> columns (one unnamed run: ``{"": cols}``, its lines named by column).
        title: the figure's title (none when empty).
        mu: the friction coefficient [-] (None: no traction lines).
        event: the contact event, ``{"status", "t" [s], "wheel"}``, or None.
        waypoints: the base's waypoints [[x, y], ...] [m] (a scenario's ``[commands]
            waypoints``), drawn in the path panel.

    Returns:
        The figure (the caller saves and closes it).
    """
    plt = _plt()
    context = Context(mu=mu, waypoints=waypoints)
    panels = [p for p in PANELS if p.shows(runs)]
    places, wide, per_row = _layout(panels)
    rows = -(-len(places) // per_row)
    heights = [1.0] * rows + [0.7] * len(wide)
    fig = plt.figure(figsize=(5.5 * per_row if per_row == 2 else 5.0 * per_row,
                              3.6 * rows + 2.5 * len(wide) + 0.5))  # fmt: skip
    grid = fig.add_gridspec(len(heights), per_row, height_ratios=heights)
    spots = [(p, grid[divmod(k, per_row)]) for k, p in enumerate(places) if p is not None]
    spots += [(p, grid[rows + k, :]) for k, p in enumerate(wide)]
    named = "forces" if any(p.name == "forces" for p in panels) else "pitch"
    for letter, (panel, spot) in zip(LETTERS, spots, strict=False):
        ax = fig.add_subplot(spot)
        panel.draw(ax, runs, context)
        ax.set_title(f"({letter}) {ax.get_title()}")
        ax.grid(alpha=0.3)
        if panel.timed:
            time_axis(ax)
        if panel.timed and event is not None:
            label = f"{event['status']} ({event['wheel']})" if panel.name == named else None
            ax.axvline(event["t"], color="C3", lw=1.0, ls="-.", label=label)
        _legend(ax)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def _legend(ax) -> None:
    """``ax``'s legend with the lines of its twin axes too (the wheel position's velocities)."""
    handles, labels = ax.get_legend_handles_labels()
    for other in ax.figure.axes:
        if other is not ax and other.bbox.bounds == ax.bbox.bounds:
            more = other.get_legend_handles_labels()
            handles, labels = handles + more[0], labels + more[1]
    ax.legend(handles, labels, fontsize=8, loc="best")


def _save(fig: Figure, path: str | Path) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path


def plot_run(cols: dict, path: str | Path, title: str = "", mu: float | None = None,
             event: dict | None = None, waypoints: Sequence = ()) -> Path:  # fmt: skip
    """Save the figure of one run (a log's columns) as a PNG; see :func:`build_figure`."""
    return _save(build_figure({"": cols}, title, mu, event, waypoints), path)


def plot_overlay(runs: dict[str, dict], path: str | Path, title: str = "",
                 mu: float | None = None, waypoints: Sequence = ()) -> Path:  # fmt: skip
    """Save the figure of several runs overlaid (label -> columns) as a PNG; the commands
    come from the first run. See :func:`build_figure`."""
    return _save(build_figure(runs, title, mu, None, waypoints), path)


def _build_figure3d(cols: dict, mu: float | None = None, title: str = "",
                    event: dict | None = None, waypoints: Sequence = ()) -> Figure:  # fmt: skip
    """Deprecated: :func:`build_figure` of ``{"": cols}``."""
    return build_figure({"": cols}, title, mu, event, waypoints)


def _plot_run3d(cols: dict, path: str | Path, mu: float | None = None, title: str = "",
                event: dict | None = None, waypoints: Sequence = ()) -> Path:  # fmt: skip
    """Deprecated: :func:`plot_run` (its arguments in this order)."""
    return plot_run(cols, path, title, mu, event, waypoints)


#: the names before 0.3 -> (the function, its new name)
_RENAMED = {"build_figure3d": (_build_figure3d, "build_figure"),
            "plot_run3d": (_plot_run3d, "plot_run")}  # fmt: skip


def __getattr__(name: str):
    """The 3D figure's names before 0.3, warning (``DeprecationWarning``)."""
    if name in _RENAMED:
        from twmm_wbc.deprecated import warn_renamed

        func, new = _RENAMED[name]
        warn_renamed(f"{__name__}.{name}", f"sim.view.plots.{new}")
        return func
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
