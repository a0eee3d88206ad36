"""The figure of a 3D run: path seen from above, pitch, speed and yaw rate, ground forces.

:func:`build_figure3d` returns the matplotlib ``Figure`` (what the tests inspect);
:func:`plot_run3d` saves it as a PNG.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .plots import _plt

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def build_figure3d(cols: dict, mu: float | None = None, title: str = "",
                   event: dict | None = None) -> Figure:  # fmt: skip
    """Four panels of a 3D run's log (:func:`~.runner3d.log_columns3d`).

    (a) the axle midpoint's path x-y [m] seen from above (equal axes), its start and end
    marked; (b) pitch q0 [deg]; (c) forward speed v [m/s] and, on a right-hand axis, the yaw
    rate dpsi [deg/s]; (d) the normal forces N_r, N_l [N] with each wheel's traction
    |F| / mu [N] (where a wheel slips: the traction exceeds mu N) when ``mu`` is given.
    The contact event (slip / lift-off) is marked by a vertical line in (b)-(d).

    Args:
        cols: the log's columns (SI, rad). mu: the friction coefficient (None: no traction
            lines). title: the figure's title. event: ``{"status", "t" [s], "wheel"}``.
    """
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    (a, b), (c, d) = axes
    t = np.asarray(cols["t"])
    x, y = np.asarray(cols["x"]), np.asarray(cols["y"])
    a.plot(x, y, color="C0", lw=1.5, label="axle midpoint")
    a.plot(x[:1], y[:1], "o", color="C2", label="start")
    a.plot(x[-1:], y[-1:], "s", color="C3", label="end")
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_title("(a) path, seen from above")
    b.plot(t, np.degrees(cols["q0"]), color="C0")
    b.set_ylabel("q0 [deg]")
    b.set_title("(b) pitch")
    c.plot(t, cols["v"], color="C0", label="v")
    c.set_ylabel("v [m/s]")
    cr = c.twinx()
    cr.plot(t, np.degrees(cols["dpsi"]), color="C1", ls="--", label="dpsi")
    cr.set_ylabel("dpsi [deg/s]")
    c.set_title("(c) forward speed and yaw rate")
    lines = c.get_legend_handles_labels()
    more = cr.get_legend_handles_labels()
    c.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc="best")
    d.plot(t, cols["N_r"], color="C0", label="N_r")
    d.plot(t, cols["N_l"], color="C1", label="N_l")
    if mu is not None:
        for wheel, color in (("r", "C0"), ("l", "C1")):
            traction = np.hypot(cols[f"Fx_{wheel}"], cols[f"Fy_{wheel}"])
            d.plot(t, traction / mu, color=color, ls=":", lw=1.0,
                   label=f"|F_{wheel}| / mu")  # fmt: skip
    d.axhline(0.0, color="k", lw=0.6)
    d.set_ylabel("force [N]")
    d.set_title("(d) normal forces" + (f" (slip where |F| / mu > N, mu = {mu:g})" if mu else ""))
    for ax in (b, c, d):
        ax.set_xlabel("time [s]")
        if event is not None:
            label = f"{event['status']} ({event['wheel']})" if ax is d else None
            ax.axvline(event["t"], color="C3", lw=1.0, ls="-.", label=label)
    for ax in (a, b, d):
        ax.grid(alpha=0.3)
        if ax is not b:
            ax.legend(fontsize=8, loc="best")
    c.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_run3d(cols: dict, path: str | Path, mu: float | None = None, title: str = "",
               event: dict | None = None) -> Path:  # fmt: skip
    """Save :func:`build_figure3d` as a PNG."""
    fig = build_figure3d(cols, mu, title, event)
    path = Path(path)
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path
