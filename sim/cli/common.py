"""What ``twmm run`` and ``twmm compare`` share: the controller options, outputs, progress.

The command-line vocabulary of the controller is here and only here: :data:`BALANCERS`,
:data:`COG_SOLVERS`, :func:`controller_overrides` (the options ``--controller`` / ``--cog`` /
``--backend`` -> WholeBodyController options) and :func:`run_label` (the name of a run in a
comparison).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import TextIO

from twmm_wbc.errors import TwmmInputError

from ..scenario import Scenario

#: Values of ``--controller``: the balance controllers.
BALANCERS = ("backstepping", "pd", "lqr")
#: Values of ``--cog``: the CoG solvers (``qp`` is the fast QP path).
COG_SOLVERS = ("wpi", "qp")
#: QP backend of the fast path when ``--cog qp`` comes without ``--backend``.
DEFAULT_BACKEND = "daqp"

#: The metrics of the summary line and the comparison table: (key, label, unit, decimals).
SUMMARY_KEYS = (
    ("pitch_err_max_deg", "pitch max", "deg", 3),
    ("pitch_err_rms_deg", "pitch RMS", "deg", 3),
    ("cog_x_err_max_mm", "CoG x max", "mm", 2),
    ("cog_x_err_rms_mm", "CoG x RMS", "mm", 2),
    ("cog_z_err_max_mm", "CoG z max", "mm", 2),
    ("tau_w_peak", "peak tau_w", "N m", 3),
    ("base_travel_m", "travel", "m", 2),
)


def controller_overrides(controller: str | None, cog: str | None, backend: str | None) -> dict:
    """WholeBodyController options from ``--controller`` / ``--cog`` / ``--backend``.

    Args:
        controller: a balancer of :data:`BALANCERS` (None: the scenario's).
        cog: a CoG solver of :data:`COG_SOLVERS` (None: the scenario's, unless ``backend``).
        backend: the QP backend of the fast path (None: :data:`DEFAULT_BACKEND` with
            ``cog == "qp"``); alone, it selects the fast QP path with that backend.

    Returns:
        The options that override the scenario's (``balancer``, ``cog_solver``).

    Raises:
        TwmmInputError: ``controller`` or ``cog`` is not one of the known values.
    """
    out = {}
    if controller is not None:
        if controller not in BALANCERS:
            raise TwmmInputError(
                f"--controller: {controller!r} is not one of {', '.join(BALANCERS)}"
            )
        out["balancer"] = controller
    if cog is not None:
        if cog not in COG_SOLVERS:
            raise TwmmInputError(f"--cog: {cog!r} is not one of {', '.join(COG_SOLVERS)}")
        out["cog_solver"] = "wpi" if cog == "wpi" else f"qp-fast:{backend or DEFAULT_BACKEND}"
    elif backend is not None:
        out["cog_solver"] = f"qp-fast:{backend}"
    return out


def run_label(sc: Scenario, controller: str | None, cog: str | None) -> str:
    """The name of one run of a comparison, e.g. ``backstepping/wpi``.

    Args:
        sc: the scenario; its [controller] table fills in what is None.
        controller: the run's ``--controller`` value, or None.
        cog: the run's ``--cog`` value, or None.
    """
    parts = (controller or sc.controller["balancer"], cog or sc.controller["cog"])
    return "/".join(x for x in parts if x)


def default_out(name: str) -> Path:
    """The default output folder ``runs/<name>-<timestamp>``."""
    return Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"


def check_out(out: Path) -> None:
    """Refuse an output folder that exists already.

    Raises:
        TwmmInputError: ``out`` exists.
    """
    if out.exists():
        raise TwmmInputError(f"--out: {out} exists already; give a new folder")


def summary_line(name: str, m: dict) -> str:
    """One line of metrics for stdout.

    Args:
        name: the run's name.
        m: its metrics (:func:`~twmm_wbc.sim.metrics.compute_metrics`); NaN ones are left out.
    """
    parts = []
    for key, label, unit, digits in SUMMARY_KEYS:
        v = m[key]
        if v == v:  # not NaN
            parts.append(f"{label} {v:.{digits}f} {unit}")
    return f"{name}: {'FALLEN' if m['fallen'] else 'balanced'}; " + ", ".join(parts)


class ProgressBar:
    """A one-line progress bar on stderr, drawn only when stderr is a terminal.

    Args:
        label: the text before the bar.
        stream: where to draw (default: stderr).
    """

    def __init__(self, label: str, stream: TextIO | None = None):
        self.stream = stream or sys.stderr
        self.enabled = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.label = label
        self.t0 = time.perf_counter()

    def __call__(self, fraction: float) -> None:
        """Draw the bar at ``fraction`` (0 to 1) of the run, with the elapsed time [s]."""
        if not self.enabled:
            return
        n = int(30 * min(1.0, fraction))
        el = time.perf_counter() - self.t0
        self.stream.write(f"\r{self.label} [{'#' * n}{'.' * (30 - n)}] {100 * fraction:5.1f}% "
                          f"{el:5.1f} s")  # fmt: skip
        self.stream.flush()

    def done(self) -> None:
        """End the bar's line."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
