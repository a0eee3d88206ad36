"""What ``twmm run`` and ``twmm compare`` share: the controller options, outputs, progress.

The controller's flags are its option names (``--arm-task`` is ``arm_task``, the scenario key
``[controller] arm_task`` and the ``ControllerConfig`` field); the choices come from the
registries of :mod:`twmm_wbc.registry`, so a registered part is a valid value. The mapping
lives here and only here: :data:`OPTIONS`, :func:`controller_overrides`, :func:`run_label`.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TextIO

from twmm_wbc.controller import ARM_TORQUES
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.registry import ARM_TASKS, BALANCERS, PITCH_MODELS

from ..experiments import controller_options
from ..scenario import Scenario, check_controller_choices

#: The controller options a flag can set: option name -> (allowed values or None, help).
#: The flag is the name with dashes (``arm_task`` -> ``--arm-task``).
OPTIONS: dict[str, tuple[object, str]] = {
    "balancer": (BALANCERS, "balance controller"),
    "arm_task": (ARM_TASKS, "arm task"),
    "coupling": (PITCH_MODELS, "pitch model of the balancer"),
    "qp_backend": (None, "QP solver of arm task cog-qp (e.g. daqp, osqp, proxqp)"),
    "arm_torque": (ARM_TORQUES, "arm torque: the joint DOB alone, or inverse dynamics + DOB"),
}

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


def flag(name: str) -> str:
    """The command-line flag of controller option ``name``."""
    return "--" + name.replace("_", "-")


def choices(name: str) -> tuple[str, ...] | None:
    """The allowed values of controller option ``name`` (None: any solver name)."""
    allowed = OPTIONS[name][0]
    return None if allowed is None else tuple(allowed)


def add_controller_arguments(p: argparse.ArgumentParser, lists: tuple[str, ...] = ()) -> None:
    """Add one flag per controller option; those in ``lists`` take comma-separated values."""
    for name, (allowed, text) in OPTIONS.items():
        shown = f": {', '.join(allowed)}" if allowed is not None else ""
        many = " (comma-separated)" if name in lists else ""
        p.add_argument(flag(name), dest=name, default=None, help=f"{text}{shown}{many}")
    p.add_argument(
        "--qp-fast",
        dest="qp_fast",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="cog-qp: keep one solver across ticks (default: yes)",
    )


def check_value(name: str, value: str) -> str:
    """``value`` if allowed for option ``name``; else an error naming the flag."""
    allowed = choices(name)
    if allowed is not None and value not in allowed:
        raise TwmmInputError(f"{flag(name)}: {value!r} is not one of {', '.join(allowed)}")
    return value


def controller_overrides(sc: Scenario, given: dict) -> dict:
    """WholeBodyController options from the flags, checked against the scenario.

    Args:
        sc: the scenario the options override.
        given: option name -> value of the flags given (None values are ignored).

    Returns:
        The options that override the scenario's [controller] table.

    Raises:
        TwmmInputError: a value that is not allowed, or a combination that would not do what
            it says (a QP option without the QP arm task, CoG commands to a task without CoG).
    """
    out = {k: v for k, v in given.items() if v is not None}
    for name, value in out.items():
        if name != "qp_fast":
            check_value(name, value)
    merged = dict(sc.controller, **out)
    # which explicit settings to check: the flags, and the scenario's own keys unless the
    # flags replace the arm task they were written for
    named = {k: f"scenario.controller.{k}" for k in sc.source.get("controller", {})}
    if "arm_task" in out:
        named = {k: v for k, v in named.items() if k not in ("qp_backend", "qp_fast")}
    named.update({k: flag(k) for k in out})
    check_controller_choices(merged, named, sc.commands)
    return out


def run_options(sc: Scenario, overrides: dict) -> dict:
    """The options a run of ``sc`` with ``overrides`` uses (for its record)."""
    return dict(controller_options(sc), **overrides)


def run_label(sc: Scenario, overrides: dict) -> str:
    """The name of one run of a comparison, e.g. ``backstepping/cog``: its balancer and arm
    task (the scenario's where the run does not override them)."""
    options = dict(sc.controller, **overrides)
    return f"{options['balancer']}/{options['arm_task']}"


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
