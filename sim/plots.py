"""Figures like the paper's Fig. 8-10: pitch, wheel position, CoG x and CoG z with commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_run(cols: dict, path: str | Path, title: str = "") -> Path:
    """Save the four panels of a run (a log's columns) as a PNG."""
    return plot_overlay({"": cols}, path, title)


def plot_overlay(runs: dict[str, dict], path: str | Path, title: str = "") -> Path:
    """The four panels with several runs overlaid (label -> columns); commands from the first.

    Panels: (a) pitch q0 [deg] with q0_cmd, (b) wheel position x [m], (c) CoG x [mm] with
    x_cog_cmd, (d) CoG z [mm] with z_cog_cmd, against time [s].
    """
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    (a, b), (c, d) = axes
    first = next(iter(runs.values()))
    t0 = np.asarray(first["t"])
    for label, cols in runs.items():
        t = np.asarray(cols["t"])
        kw = {"label": label or "response", "lw": 1.4}
        a.plot(t, np.degrees(cols["q0"]), **kw)
        b.plot(t, cols["x"], **kw)
        c.plot(t, 1e3 * np.asarray(cols["x_cog"]), **kw)
        d.plot(t, 1e3 * np.asarray(cols["z_cog"]), **kw)
    cmd = {"color": "k", "ls": "--", "lw": 1.0, "label": "command"}
    a.plot(t0, np.degrees(first["q0_cmd"]), **cmd)
    if np.any(np.isfinite(first["x_cog_cmd"])):
        c.plot(t0, 1e3 * np.asarray(first["x_cog_cmd"]), **cmd)
    if np.any(np.isfinite(first["z_cog_cmd"])):
        d.plot(t0, 1e3 * np.asarray(first["z_cog_cmd"]), **cmd)
    a.set_title("(a) passive joint (pitch)")
    a.set_ylabel("q0 [deg]")
    b.set_title("(b) wheel position")
    b.set_ylabel("x [m]")
    c.set_title("(c) arm CoG, vehicle x")
    c.set_ylabel("x_cog [mm]")
    d.set_title("(d) arm CoG, vehicle z")
    d.set_ylabel("z_cog [mm]")
    for ax in (c, d):
        ax.set_xlabel("time [s]")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
