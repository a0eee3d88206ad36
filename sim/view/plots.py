"""The figure of a 3D run: path seen from above, pitch, speed, yaw rate, ground forces; for a
controlled run the commands, the arm CoG's rows against their targets and the end effector's
error.

:func:`build_figure3d` returns the matplotlib ``Figure`` (what the tests inspect);
:func:`plot_run3d` saves it as a PNG.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .sagittal_plots import _plt, min_span, time_axis

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: The smallest half-span of each panel's y axis, in the panel's unit: a signal flatter than
#: this (the yaw rate of a straight run, 1e-16 rad/s; a CoG row held to a micrometre) is
#: drawn flat instead of as noise blown up to fill the panel.
MIN_HALF_SPAN = {
    "q0": 0.05,  # [deg]
    "v": 0.01,  # [m/s]
    "dpsi": math.degrees(0.05),  # [deg/s]: +-0.05 rad/s
    "cog": 1.0,  # [mm]
    "ee_err": 1.0,  # [mm]
}
#: panels per row of the figure
COLUMNS = 3

_CMD = {"color": "C1", "ls": "--", "lw": 1.0}


def _has(cols: dict, name: str) -> bool:
    """Whether column ``name`` is logged with at least one finite value."""
    return name in cols and bool(np.isfinite(np.asarray(cols[name], dtype=float)).any())


def _path(ax: Axes, cols: dict, waypoints: Sequence = ()) -> None:
    """The axle midpoint's path x-y [m] seen from above, its start and end marked, and the
    ``waypoints`` [[x, y], ...] [m] numbered in their order."""
    x, y = np.asarray(cols["x"]), np.asarray(cols["y"])
    ax.plot(x, y, color="C0", lw=1.5, label="axle midpoint")
    ax.plot(x[:1], y[:1], "o", color="C2", label="start")
    ax.plot(x[-1:], y[-1:], "s", color="C3", label="end")
    if len(waypoints):
        wx, wy = np.asarray(waypoints, dtype=float).T
        ax.plot(wx, wy, "x", color="C1", ms=8, mew=2, label="waypoints")
        for i, (px, py) in enumerate(zip(wx, wy, strict=True)):
            ax.annotate(str(i), (px, py), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("path, seen from above")


Drawer = Callable[["Axes", dict], None]


def _tracked(name: str, cmd: str, scale: Callable[[np.ndarray], np.ndarray], ylabel: str,
             title: str, half: float, cmd_label: str | None = None,
             untracked: str = "") -> Drawer:  # fmt: skip
    """A panel drawer ``draw(ax, cols)``: column ``name`` against time and, dashed, its command
    ``cmd`` where the log has one, each times ``scale``; the y axis at least ``2 half`` wide.

    Args:
        name: the signal's column. cmd: its command's column.
        scale: turns the column's SI values into the axis's unit (e.g. ``np.degrees``).
        ylabel: the axis's label, with its unit. title: the panel's title.
        half: the y axis's smallest half-span, in its unit (:data:`MIN_HALF_SPAN`).
        cmd_label: the command's legend entry (default ``cmd``).
        untracked: appended to the title when the log has no command.

    Returns:
        The drawer.
    """

    def draw(ax: Axes, cols: dict) -> None:
        t = cols["t"]
        ax.plot(t, scale(np.asarray(cols[name], dtype=float)), color="C0", label=name)
        commanded = _has(cols, cmd)
        if commanded:
            ax.plot(t, scale(np.asarray(cols[cmd], dtype=float)), **_CMD,
                    label=cmd_label or cmd)  # fmt: skip
        min_span(ax, half)
        ax.set_ylabel(ylabel)
        ax.set_title(title + ("" if commanded else untracked))

    return draw


def _mm(values: np.ndarray) -> np.ndarray:
    """[m] to [mm]."""
    return 1e3 * values


_pitch = _tracked("q0", "q0_cmd", np.degrees, "q0 [deg]", "pitch", MIN_HALF_SPAN["q0"])
_speed = _tracked("v", "v_cmd", np.asarray, "v [m/s]", "forward speed", MIN_HALF_SPAN["v"])
_yaw_rate = _tracked("dpsi", "w_cmd", np.degrees, "dpsi [deg/s]", "yaw rate",
                     MIN_HALF_SPAN["dpsi"])  # fmt: skip


def _cog_row(axis: str) -> Drawer:
    """The drawer of one row of the arm CoG (vehicle frame) [mm] with its target, if the CoG
    task holds that row (a finite ``{axis}_cog_cmd``)."""
    return _tracked(f"{axis}_cog", f"{axis}_cog_cmd", _mm, f"{axis}_cog [mm]",
                    f"arm CoG {axis}, vehicle frame", MIN_HALF_SPAN["cog"], "target",
                    " (not held)")  # fmt: skip


def _forces(ax: Axes, cols: dict, mu: float | None) -> None:
    """Normal forces N_r, N_l [N], with each wheel's traction |F| / mu when ``mu`` is given."""
    t = cols["t"]
    ax.plot(t, cols["N_r"], color="C0", label="N_r")
    ax.plot(t, cols["N_l"], color="C1", label="N_l")
    if mu is not None:
        for wheel, color in (("r", "C0"), ("l", "C1")):
            traction = np.hypot(cols[f"Fx_{wheel}"], cols[f"Fy_{wheel}"])
            ax.plot(t, traction / mu, color=color, ls=":", lw=1.0,
                    label=f"|F_{wheel}| / mu")  # fmt: skip
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_ylabel("force [N]")
    ax.set_title("normal forces" + (f" (slip where |F| / mu > N, mu = {mu:g})" if mu else ""))


def _end_effector(ax: Axes, cols: dict) -> None:
    """The end effector's error |p - p_ref| [mm] (NaN outside the windows)."""
    ax.plot(cols["t"], 1e3 * np.asarray(cols["ee_err"]), color="C0", label="|p - p_ref|")
    ax.set_ylim(0.0, max(ax.get_ylim()[1], 2.0 * MIN_HALF_SPAN["ee_err"]))
    ax.set_ylabel("end-effector error [mm]")
    ax.set_title("end effector")


def _panels(cols: dict, mu: float | None, waypoints: Sequence = ()) -> list:
    """The panels a log has something to show in, in reading order, as ``(name, draw,
    over_time)`` with ``draw(ax, cols)``; None for a free place (the three CoG rows start a
    row of their own)."""
    panels = [("path", lambda ax, c: _path(ax, c, waypoints), False), ("pitch", _pitch, True),
              ("speed", _speed, True),
              ("yaw rate", _yaw_rate, True),
              ("forces", lambda ax, c: _forces(ax, c, mu), True)]  # fmt: skip
    if _has(cols, "ee_err"):
        panels.append(("end effector", _end_effector, True))
    if "x_cog_cmd" in cols:  # a controlled run
        panels += [None] * (-len(panels) % COLUMNS)
        panels += [(f"{axis}_cog", _cog_row(axis), True) for axis in "xyz"]
    return panels


def build_figure3d(cols: dict, mu: float | None = None, title: str = "",
                   event: dict | None = None, waypoints: Sequence = ()) -> Figure:  # fmt: skip
    """The panels of a 3D run's log (:func:`~twmm_wbc.sim.run.policy.log_columns3d`), three to a
    row, each lettered in reading order; a panel with nothing to show is not drawn.

    The axle midpoint's path x-y [m] seen from above (equal axes), its start and end marked
    (and the waypoints, numbered, when given);
    against time [s]: pitch q0 [deg] (with q0_cmd), forward speed v [m/s] (with v_cmd), yaw
    rate dpsi [deg/s] (with w_cmd), the normal forces N_r, N_l [N] with each wheel's traction
    |F| / mu [N] (where a wheel slips: the traction exceeds mu N) when ``mu`` is given, and
    with end-effector windows the end effector's error |p - p_ref| [mm]. A controlled run (its
    log has ``x_cog_cmd``) adds a row of three panels: the arm CoG's x, y and z in the vehicle
    frame [mm], each on its own axis, with its target (dashed) where the task holds that row.
    Commands are drawn where the log has them. Each y axis spans at least
    :data:`MIN_HALF_SPAN` either side of its middle. The contact event (slip / lift-off) is a
    vertical line in every panel over time.

    Args:
        cols: the log's columns (SI, rad).
        mu: the friction coefficient [-] (None: no traction lines).
        title: the figure's title (none when empty).
        event: the contact event, ``{"status", "t" [s], "wheel"}``, or None.
        waypoints: the base's waypoints [[x, y], ...] [m] (a scenario's ``[commands]
            waypoints``), drawn in the path panel.

    Returns:
        The figure (the caller saves and closes it).
    """
    plt = _plt()
    panels = _panels(cols, mu, waypoints)
    rows = -(-len(panels) // COLUMNS)
    fig = plt.figure(figsize=(15, 3.7 * rows + 0.5))
    grid = fig.add_gridspec(rows, COLUMNS)
    letters = iter("abcdefghijkl")
    for k, panel in enumerate(panels):
        if panel is None:
            continue
        name, draw, timed = panel
        ax = fig.add_subplot(grid[divmod(k, COLUMNS)])
        draw(ax, cols)
        ax.set_title(f"({next(letters)}) {ax.get_title()}")
        ax.grid(alpha=0.3)
        if timed:
            time_axis(ax)
        if timed and event is not None:  # the contact event, named in the forces' legend
            label = f"{event['status']} ({event['wheel']})" if name == "forces" else None
            ax.axvline(event["t"], color="C3", lw=1.0, ls="-.", label=label)
    for ax in fig.axes:
        ax.legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_run3d(cols: dict, path: str | Path, mu: float | None = None, title: str = "",
               event: dict | None = None, waypoints: Sequence = ()) -> Path:  # fmt: skip
    """Save :func:`build_figure3d` as a PNG; return its path."""
    fig = build_figure3d(cols, mu, title, event, waypoints)
    path = Path(path)
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path
