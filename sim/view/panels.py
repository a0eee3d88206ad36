"""The panels of a run's figure, each drawn when the runs' logs have its quantity.

One catalogue (:data:`PANELS`) for every robot, in reading order: the path seen from above
(a log with ``y``), the pitch, the wheel position (a log without ``y``: a run along a line),
the forward speed, the yaw rate, the ground forces, the end-effector error, the arm CoG's rows
and the payload the controller's model carries. A panel draws every run of an overlay (label
-> a log's columns, docs/conventions.md sections 6 and 9) in the run's own style
(:func:`run_style`) and the commands, dashed black, from the first run. The figure that lays
them out is :mod:`.plots`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from twmm_wbc.control.payload_config import PayloadRLSConfig

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: The line styles and markers that tell overlaid runs apart even where they coincide: run i
#: gets ``RUN_STYLES[i % len]`` and, from the second run on, a marker of ``RUN_MARKERS``.
RUN_STYLES = ("-", "--", "-.", ":")
RUN_MARKERS = ("o", "s", "^", "D", "v", "P", "X")
#: Markers per line and panel (spread along the line, shifted from one run to the next).
MARKERS_PER_LINE = 12
#: The payload panel's threshold [kg]: the estimator changes the model's mass only by steps
#: larger than this (its ``apply_mass``), so an applied mass within it of zero is no estimate.
PAYLOAD_RESOLUTION = PayloadRLSConfig.apply_mass
#: The payload panel's smallest half-span [kg], so that a few grams (a false estimate of a
#: run that carries nothing) read as a few grams, not as a step across the panel.
PAYLOAD_MIN_HALF_SPAN = 0.025
#: The smallest half-span of a panel's y axis, in the panel's unit: a signal flatter than
#: this (the yaw rate of a straight run, 1e-16 rad/s; a CoG row held to a micrometre) is
#: drawn flat instead of as noise blown up to fill the panel.
MIN_HALF_SPAN = {
    "q0": 0.05,  # [deg]
    "v": 0.01,  # [m/s]
    "dpsi": math.degrees(0.05),  # [deg/s]: +-0.05 rad/s
    "cog": 1.0,  # [mm]
    "ee_err": 1.0,  # [mm]
    "payload": PAYLOAD_MIN_HALF_SPAN,  # [kg]
}
#: how the commands are drawn (from the first run)
COMMAND = {"color": "k", "ls": "--", "lw": 1.0}

Runs = dict[str, dict]


def run_style(i: int, n_runs: int, n_points: int) -> dict:
    """Matplotlib keywords that set run ``i`` of ``n_runs`` apart: colour, line style and a
    marker (none for the first run), the markers of successive runs at shifted places so
    that identical runs stay visible.

    Args:
        i: index of the run (0 first).
        n_runs: how many runs the figure overlays.
        n_points: samples in the run's columns (sets the spacing of the markers).
    """
    style = {"color": f"C{i % 10}", "ls": RUN_STYLES[i % len(RUN_STYLES)], "lw": 1.4}
    if i > 0:
        every = max(1, n_points // MARKERS_PER_LINE)
        offset = (i * every) // max(1, n_runs)
        style |= {"marker": RUN_MARKERS[(i - 1) % len(RUN_MARKERS)], "ms": 4.0,
                  "markevery": (offset, every)}  # fmt: skip
    return style


def has(cols: dict, name: str) -> bool:
    """Whether column ``name`` is logged with at least one finite value."""
    return name in cols and bool(np.isfinite(np.asarray(cols[name], dtype=float)).any())


def _peak(values) -> float:
    """The largest finite |value| (0 when there is none)."""
    a = np.abs(np.asarray(values, dtype=float))
    a = a[np.isfinite(a)]
    return float(a.max()) if a.size else 0.0


def carries_payload(cols: dict, resolution: float = PAYLOAD_RESOLUTION) -> bool:
    """Whether a log has a payload to show: the plant carried one at some time
    (``payload_true`` > 0), or the mass the estimator applied to the controller's model
    (``payload_mass``) ever differed from zero by more than ``resolution``.

    Args:
        cols: a log's columns.
        resolution: [kg] the smallest applied mass that counts as an estimate.

    Returns:
        False also for a log without the estimator's columns.
    """
    return _peak(cols.get("payload_true", ())) > 0.0 or _peak(
        cols.get("payload_mass", ())) > resolution  # fmt: skip


def time_axis(ax: Axes) -> None:
    """Label ``ax``'s x axis as time [s] and show its tick labels (also on an axis that
    shares x with the panel below it, where matplotlib hides them)."""
    ax.set_xlabel("time [s]")
    ax.tick_params(axis="x", labelbottom=True)


def min_span(ax: Axes, half: float) -> None:
    """Widen ``ax``'s y range to at least ``2 half`` around its middle, so that noise on a
    flat signal (a zero yaw rate: 1e-16 rad/s) is drawn flat, not blown up to fill the panel.

    Args:
        ax: the axes, after its lines are drawn (autoscaled).
        half: the smallest half-span, in the axis's unit.
    """
    lo, hi = ax.get_ylim()
    if hi - lo < 2.0 * half:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - half, mid + half)


@dataclass(frozen=True)
class Context:
    """What a figure knows beyond the logs: the friction coefficient ``mu`` [-] (None: no
    traction lines) and the base's ``waypoints`` [[x, y], ...] [m]."""

    mu: float | None = None
    waypoints: Sequence = ()


@dataclass(frozen=True)
class Panel:
    """One panel: its name, whether the runs have something for it, how it draws them.

    Attributes:
        name: what the panel shows (the contact event is named in the ``forces`` panel).
        shows: ``shows(runs)``: the runs' logs have its quantity.
        draw: ``draw(ax, runs, context)``: the runs' lines, its labels and title.
        timed: drawn against time [s] (the path is not).
        group: panels of one group start a row of their own (the CoG rows); "wide": a row
            across the figure (the payload).
    """

    name: str
    shows: Callable[[Runs], bool]
    draw: Callable[[Axes, Runs, Context], None]
    timed: bool = True
    group: str = field(default="")


def _styled(runs: Runs):
    """(label, cols, style) of each run; a single unnamed run's label is ``""``."""
    for i, (label, cols) in enumerate(runs.items()):
        yield label, cols, run_style(i, len(runs), len(cols["t"]))


def _first(runs: Runs) -> dict:
    return next(iter(runs.values()))


def _any(name: str) -> Callable[[Runs], bool]:
    return lambda runs: any(has(cols, name) for cols in runs.values())


def tracked(name: str, cmd: str, scale: Callable, ylabel: str, title: str, half: float,
            untracked: str = "") -> Callable[[Axes, Runs, Context], None]:  # fmt: skip
    """A panel's drawer: column ``name`` of each run against time and, dashed black, the
    first run's command ``cmd`` where it has one, each times ``scale``.

    Args:
        name: the signal's column (a single unnamed run's legend entry). cmd: its command's
            column (the command's legend entry).
        scale: turns the column's SI values into the axis's unit (e.g. ``np.degrees``).
        ylabel: the axis's label, with its unit. title: the panel's title.
        half: the y axis's smallest half-span, in its unit (:data:`MIN_HALF_SPAN`).
        untracked: appended to the title when the first run has no command.
    """

    def draw(ax: Axes, runs: Runs, context: Context) -> None:
        for label, cols, style in _styled(runs):
            if name in cols:
                ax.plot(cols["t"], scale(np.asarray(cols[name], dtype=float)),
                        **style, label=label or name)  # fmt: skip
        first = _first(runs)
        commanded = has(first, cmd)
        if commanded:
            ax.plot(first["t"], scale(np.asarray(first[cmd], dtype=float)), **COMMAND,
                    label=cmd)  # fmt: skip
        min_span(ax, half)
        ax.set_ylabel(ylabel)
        ax.set_title(title + ("" if commanded else untracked))

    return draw


def _mm(values: np.ndarray) -> np.ndarray:
    """[m] to [mm]."""
    return 1e3 * values


def _path(ax: Axes, runs: Runs, context: Context) -> None:
    """The axle midpoint's path x-y [m] seen from above, its start and end marked, and the
    waypoints [[x, y], ...] [m] numbered in their order."""
    single = len(runs) == 1
    for i, (label, cols, style) in enumerate(_styled(runs)):
        x, y = np.asarray(cols["x"]), np.asarray(cols["y"])
        line = {k: v for k, v in style.items() if k in ("color", "ls", "lw")}
        ax.plot(x, y, **line, label="axle midpoint" if single else label)
        if i == 0:
            ax.plot(x[:1], y[:1], "o", color="C2", label="start")
        ax.plot(x[-1:], y[-1:], "s", color="C3" if single else style["color"],
                label="end" if i == 0 else None)  # fmt: skip
    if len(context.waypoints):
        wx, wy = np.asarray(context.waypoints, dtype=float).T
        ax.plot(wx, wy, "x", color="C1", ms=8, mew=2, label="waypoints")
        for i, (px, py) in enumerate(zip(wx, wy, strict=True)):
            ax.annotate(str(i), (px, py), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("path, seen from above")


def _position(ax: Axes, runs: Runs, context: Context) -> None:
    """The wheel position x [m] of each run; in velocity mode (a finite ``v_cmd`` in the
    first run) a twin axis on the right with the velocity reference ``v_cmd`` [m/s] and
    each run's base velocity ``dx`` [m/s] (thin, the run's colour and style; the figure's
    legend of the panel names both axes' lines)."""
    first = _first(runs)
    twin = ax.twinx() if has(first, "v_cmd") else None
    for label, cols, style in _styled(runs):
        ax.plot(cols["t"], cols["x"], **style, label=label or "x")
        if twin is not None and "dx" in cols:
            thin = style | {"lw": 0.8, "alpha": 0.6, "label": f"{label}: dx" if label else "dx"}
            twin.plot(cols["t"], cols["dx"], **thin)
    ax.set_ylabel("x [m]")
    ax.set_title("wheel position" + (" and velocity" if twin is not None else ""))
    if twin is not None:
        twin.plot(first["t"], first["v_cmd"], **(COMMAND | {"ls": (0, (6, 2, 1, 2))}),
                  label="v_cmd")  # fmt: skip
        twin.set_ylabel("dx, v_cmd [m/s]")


def _forces(ax: Axes, runs: Runs, context: Context) -> None:
    """Normal forces N_r, N_l [N] of each run, with each wheel's traction |F| / mu when the
    context has mu."""
    mu, single = context.mu, len(runs) == 1
    for label, cols, style in _styled(runs):
        if not has(cols, "N_r"):
            continue
        for wheel, own in (("r", "C0"), ("l", "C1")):
            color = own if single else style["color"]
            name = f"N_{wheel}" if single else f"{label}: N_{wheel}"
            ls = style["ls"] if wheel == "r" else ":"
            ax.plot(cols["t"], cols[f"N_{wheel}"], color=color, ls="-" if single else ls,
                    lw=1.4 if wheel == "r" or single else 1.0, label=name)  # fmt: skip
            if mu is not None and f"Fx_{wheel}" in cols:
                traction = np.hypot(cols[f"Fx_{wheel}"], cols[f"Fy_{wheel}"])
                ax.plot(cols["t"], traction / mu, color=color, ls=":", lw=1.0,
                        label=f"|F_{wheel}| / mu" if single else None)  # fmt: skip
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_ylabel("force [N]")
    ax.set_title("normal forces" + (f" (slip where |F| / mu > N, mu = {mu:g})" if mu else ""))


def _end_effector(ax: Axes, runs: Runs, context: Context) -> None:
    """The end effector's error |p - p_ref| [mm] of each run (NaN outside the windows)."""
    for label, cols, style in _styled(runs):
        if "ee_err" in cols:
            ax.plot(cols["t"], 1e3 * np.asarray(cols["ee_err"]), **style,
                    label=label or "|p - p_ref|")  # fmt: skip
    ax.set_ylim(0.0, max(ax.get_ylim()[1], 2.0 * MIN_HALF_SPAN["ee_err"]))
    ax.set_ylabel("end-effector error [mm]")
    ax.set_title("end effector")


def _payload(ax: Axes, runs: Runs, context: Context) -> None:
    """The mass the controller's model carries [kg] of each run, with the plant's true
    payload (``payload_true``, dashed) of the first run that carried one."""
    for label, cols, style in _styled(runs):
        if "payload_mass" in cols:
            ax.plot(cols["t"], cols["payload_mass"], **style, label=label or "payload_mass")
    logged = [cols for cols in runs.values() if "payload_true" in cols]
    carried = [cols for cols in logged if _peak(cols["payload_true"]) > 0.0]
    truth = (carried or logged or [None])[0]
    if truth is not None:
        ax.plot(truth["t"], truth["payload_true"], **COMMAND, label="true payload")
    ax.set_title("payload the controller's model carries (estimated)")
    ax.set_ylabel("mass [kg]")
    min_span(ax, MIN_HALF_SPAN["payload"])


def _cog_row(axis: str) -> Panel:
    """The panel of one row of the arm CoG (vehicle frame) [mm] with its target, if the CoG
    task holds that row (a finite ``{axis}_cog_cmd``)."""
    draw = tracked(f"{axis}_cog", f"{axis}_cog_cmd", _mm, f"{axis}_cog [mm]",
                   f"arm CoG {axis}, vehicle frame", MIN_HALF_SPAN["cog"],
                   " (not held)")  # fmt: skip
    name = f"{axis}_cog"
    return Panel(name, lambda runs: any(name in c for c in runs.values()), draw, group="cog")


def _turns(runs: Runs) -> bool:
    """Whether the logs have the base's y (a 3D log): its path is drawn from above."""
    return any("y" in cols for cols in runs.values())


_pitch = tracked("q0", "q0_cmd", np.degrees, "q0 [deg]", "pitch", MIN_HALF_SPAN["q0"])
_speed = tracked("v", "v_cmd", np.asarray, "v [m/s]", "forward speed", MIN_HALF_SPAN["v"])
_yaw_rate = tracked("dpsi", "w_cmd", np.degrees, "dpsi [deg/s]", "yaw rate", MIN_HALF_SPAN["dpsi"])


def _carried(runs: Runs) -> bool:
    return any(carries_payload(cols) for cols in runs.values())


def _along_a_line(runs: Runs) -> bool:
    """Whether the logs have the base's x but no y (a sagittal log)."""
    return _any("x")(runs) and not _turns(runs)


#: Every panel, in reading order (the figure draws those the runs have something for).
PANELS: tuple[Panel, ...] = (
    Panel("path", _turns, _path, timed=False),
    Panel("pitch", _any("q0"), _pitch),
    Panel("position", _along_a_line, _position),
    Panel("speed", _any("v"), _speed),
    Panel("yaw rate", _any("dpsi"), _yaw_rate),
    Panel("forces", _any("N_r"), _forces),
    Panel("end effector", _any("ee_err"), _end_effector),
    *(_cog_row(axis) for axis in "xyz"),
    Panel("payload", _carried, _payload, group="wide"),
)
