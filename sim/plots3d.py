"""The figure of a 3D run: path seen from above, pitch, speed and yaw rate, ground forces; for
a controlled run the pitch command, the arm CoG against its targets and the end effector's error.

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
    """Four panels of a 3D run's log (:func:`~.runner3d.log_columns3d`), six for a
    controlled run's.

    (a) the axle midpoint's path x-y [m] seen from above (equal axes), its start and end
    marked; (b) pitch q0 [deg] (and its command q0_cmd when logged); (c) forward speed v
    [m/s] and, on a right-hand axis, the yaw rate dpsi [deg/s]; (d) the normal forces N_r,
    N_l [N] with each wheel's traction |F| / mu [N] (where a wheel slips: the traction exceeds
    mu N) when ``mu`` is given. With the controller's columns: (e) the arm CoG's x, y, z in
    the vehicle frame against their targets (dashed) [mm], and (f) with end-effector windows
    the end effector's error |p - p_ref| [mm]. The contact event (slip / lift-off) is marked
    by a vertical line in (b)-(f).

    Args:
        cols: the log's columns (SI, rad). mu: the friction coefficient (None: no traction
            lines). title: the figure's title. event: ``{"status", "t" [s], "wheel"}``.
    """
    plt = _plt()
    controlled = "x_cog_cmd" in cols
    fig, axes = plt.subplots(3 if controlled else 2, 2, figsize=(11, 10.5 if controlled else 7.5))
    (a, b), (c, d) = axes[:2]
    t = np.asarray(cols["t"])
    x, y = np.asarray(cols["x"]), np.asarray(cols["y"])
    a.plot(x, y, color="C0", lw=1.5, label="axle midpoint")
    a.plot(x[:1], y[:1], "o", color="C2", label="start")
    a.plot(x[-1:], y[-1:], "s", color="C3", label="end")
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_title("(a) path, seen from above")
    b.plot(t, np.degrees(cols["q0"]), color="C0", label="q0")
    if controlled:
        b.plot(t, np.degrees(cols["q0_cmd"]), color="C1", ls="--", lw=1.0, label="q0_cmd")
        b.legend(fontsize=8, loc="best")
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
    lower: tuple = ()
    if controlled:
        e, f = axes[2]
        for k, axis in enumerate("xyz"):
            cmd = np.asarray(cols[f"{axis}_cog_cmd"], dtype=float)
            e.plot(t, 1e3 * np.asarray(cols[f"{axis}_cog"]), color=f"C{k}", label=f"{axis}_cog")
            if np.isfinite(cmd).any():  # a row the task holds
                e.plot(t, 1e3 * cmd, color=f"C{k}", ls="--", lw=1.0, label=f"{axis} target")
        e.set_ylabel("arm CoG [mm]")
        e.set_title("(e) arm CoG in the vehicle frame and its targets")
        e.legend(fontsize=7, loc="best", ncol=2)
        if "ee_err" in cols:
            f.plot(t, 1e3 * np.asarray(cols["ee_err"]), color="C0", label="|p - p_ref|")
            f.legend(fontsize=8, loc="best")
        f.set_ylabel("end-effector error [mm]")
        f.set_title("(f) end effector" + ("" if "ee_err" in cols else " (no target)"))
        lower = (e, f)
        for ax in lower:
            ax.grid(alpha=0.3)
    for ax in (b, c, d, *lower):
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
