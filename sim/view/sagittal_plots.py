"""Figures like the paper's Fig. 8-10: pitch, wheel position, CoG x and CoG z with commands.

:func:`build_figure` draws the panels and returns the matplotlib ``Figure`` (what the tests
inspect); :func:`plot_run` and :func:`plot_overlay` save it as a PNG. :func:`time_axis` and
:func:`min_span` are the axis helpers the 3D figure (:mod:`.plots`) shares.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from twmm_wbc.control.planar_estimation import PayloadRLSConfig

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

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


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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


def _finite(values) -> bool:
    return bool(np.any(np.isfinite(np.asarray(values, dtype=float))))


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


def build_figure(runs: dict[str, dict], title: str = "") -> Figure:
    """The four panels with several runs overlaid (label -> a log's columns); the commands
    are drawn from the first run.

    Panels, against time [s]: (a) pitch q0 [deg] with q0_cmd; (b) wheel position x [m], and
    in velocity mode (a finite ``v_cmd`` in the first run) a twin axis on the right with the
    velocity reference ``v_cmd`` [m/s] and each run's base velocity ``dx`` [m/s] (thin, the
    run's colour and style) — the log has the velocity command, not the position reference
    the velocity loop integrates from it; (c) CoG x [mm] with x_cog_cmd; (d) CoG z [mm] with
    z_cog_cmd; and when a run carried or estimated a payload (:func:`carries_payload`), (e)
    below, the mass the controller's model carries [kg] with the plant's true payload
    (``payload_true``, dashed). Every panel has its time tick labels and "time [s]". Each run
    has its own colour, line style and (from the second run on) markers, so that identical
    runs do not hide each other.

    Args:
        runs: label -> columns (``t``, ``q0``, ``x``, ``dx``, ``x_cog``, ``z_cog`` and the
            commands ``q0_cmd``, ``x_cog_cmd``, ``z_cog_cmd``, ``v_cmd``; SI units, rad).
        title: the figure's title (none when empty).

    Returns:
        The figure (the caller saves and closes it).
    """
    plt = _plt()
    first = next(iter(runs.values()))
    estimated = any(carries_payload(cols) for cols in runs.values())
    if estimated:
        fig, ax = plt.subplot_mosaic([["a", "b"], ["c", "d"], ["e", "e"]], figsize=(11, 9.5),
                                     sharex=True, height_ratios=[1, 1, 0.7])  # fmt: skip
        a, b, c, d, e = (ax[k] for k in "abcde")
    else:
        fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
        (a, b), (c, d) = axes
    t0 = np.asarray(first["t"])
    velocity_mode = "v_cmd" in first and _finite(first["v_cmd"])
    bv = b.twinx() if velocity_mode else None
    for i, (label, cols) in enumerate(runs.items()):
        t = np.asarray(cols["t"])
        kw = run_style(i, len(runs), len(t)) | {"label": label or "response"}
        a.plot(t, np.degrees(cols["q0"]), **kw)
        b.plot(t, cols["x"], **kw)
        c.plot(t, 1e3 * np.asarray(cols["x_cog"]), **kw)
        d.plot(t, 1e3 * np.asarray(cols["z_cog"]), **kw)
        if estimated and "payload_mass" in cols:
            e.plot(t, cols["payload_mass"], **kw)
        if bv is not None and "dx" in cols:
            vel = kw | {"lw": 0.8, "alpha": 0.6, "label": f"{label or 'response'}: dx"}
            bv.plot(t, cols["dx"], **vel)
    cmd = {"color": "k", "ls": "--", "lw": 1.0, "label": "command"}
    a.plot(t0, np.degrees(first["q0_cmd"]), **cmd)
    if _finite(first["x_cog_cmd"]):
        c.plot(t0, 1e3 * np.asarray(first["x_cog_cmd"]), **cmd)
    if _finite(first["z_cog_cmd"]):
        d.plot(t0, 1e3 * np.asarray(first["z_cog_cmd"]), **cmd)
    if bv is not None:
        bv.plot(t0, first["v_cmd"], **(cmd | {"ls": (0, (6, 2, 1, 2)), "label": "v_cmd"}))
        bv.set_ylabel("dx, v_cmd [m/s]")
    a.set_title("(a) passive joint (pitch)")
    a.set_ylabel("q0 [deg]")
    b.set_title("(b) wheel position" + (" and velocity" if bv is not None else ""))
    b.set_ylabel("x [m]")
    c.set_title("(c) arm CoG, vehicle x")
    c.set_ylabel("x_cog [mm]")
    d.set_title("(d) arm CoG, vehicle z")
    d.set_ylabel("z_cog [mm]")
    panels = [a, c, d]
    if estimated:
        logged = [cols for cols in runs.values() if "payload_true" in cols]
        # the first run whose plant carried a payload (runs of one scenario share it)
        carried = [cols for cols in logged if _peak(cols["payload_true"]) > 0.0]
        truth = (carried or logged or [None])[0]
        if truth is not None:
            e.plot(truth["t"], truth["payload_true"], **(cmd | {"label": "true payload"}))
        e.set_title("(e) payload the controller's model carries (estimated)")
        e.set_ylabel("mass [kg]")
        min_span(e, PAYLOAD_MIN_HALF_SPAN)
        panels.append(e)
    for ax in (b, *panels):
        time_axis(ax)
    for ax in panels:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    b.grid(alpha=0.3)
    handles, labels = b.get_legend_handles_labels()
    if bv is not None:  # one legend for both axes of panel (b)
        more = bv.get_legend_handles_labels()
        handles, labels = handles + more[0], labels + more[1]
    b.legend(handles, labels, fontsize=8, loc="best")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def _save(fig: Figure, path: str | Path) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path


def plot_run(cols: dict, path: str | Path, title: str = "") -> Path:
    """Save the four panels of a run (a log's columns) as a PNG; see :func:`build_figure`."""
    return _save(build_figure({"": cols}, title), path)


def plot_overlay(runs: dict[str, dict], path: str | Path, title: str = "") -> Path:
    """Save the four panels with several runs overlaid (label -> columns) as a PNG; the
    commands come from the first run. See :func:`build_figure`."""
    return _save(build_figure(runs, title), path)
