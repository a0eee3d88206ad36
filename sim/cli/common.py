# Long file: the one home of what twmm run and compare share (flags, outputs, progress).
"""What ``twmm run`` and ``twmm compare`` share: the controller flags, the summary line,
outputs, progress.

The controller's flags are its option names (``--arm-task`` is ``arm_task``, the scenario key
``[controller] arm_task`` and the ``ControllerConfig`` field); the choices come from the
registries of :mod:`twmm_wbc.control.registry`, so a registered part is a valid value. The mapping
lives here and only here: :data:`OPTIONS`, :func:`apply_controller_flags` (the flags set the
scenario's ``[controller]`` keys, for every robot), :func:`run_label`; and the one summary line
of a run of any robot, :func:`summary_line`.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import os
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from twmm_wbc.compiled.jit import watch_compiles
from twmm_wbc.control.config import ARM_TORQUES, ESTIMATOR_AUTO
from twmm_wbc.control.registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS
from twmm_wbc.errors import TwmmInputError

from ..run.logio import free_name
from ..run.plant3d_setup import PLANT3D
from ..run.sagittal_setup import SAGITTAL
from ..scenario.overrides import with_controller
from ..scenario.parse import ESTIMATOR_OFF, Scenario


class _EstimatorChoices:
    """The values of ``--estimator``: "auto", "none" and the registered estimators (read
    when asked, so that a plugin's estimator counts)."""

    def __iter__(self):
        return iter((ESTIMATOR_AUTO, ESTIMATOR_OFF, *ESTIMATORS))


#: The controller options a flag can set: option name -> (allowed values or None, help).
#: The flag is the name with dashes (``arm_task`` -> ``--arm-task``).
OPTIONS: dict[str, tuple[object, str]] = {
    "balancer": (BALANCERS, "balance controller"),
    "arm_task": (ARM_TASKS, "arm task"),
    "coupling": (PITCH_MODELS, "pitch model of the balancer"),
    "qp_backend": (None, "QP solver of a QP arm task (cog-qp; e.g. daqp, osqp, proxqp)"),
    "arm_torque": (ARM_TORQUES, "arm torque: the joint DOB alone, or inverse dynamics + DOB"),
    "estimator": (
        _EstimatorChoices(),
        "online estimator of the payload ('none': the model as given)",
    ),
}

#: The settled metrics (after the settling window, ``settle_s`` of the metrics) of the summary
#: line and the comparison table: (key, label, unit, decimals).
SETTLED_KEYS = (
    ("pitch_err_max_deg", "pitch max", "deg", 3),
    ("pitch_err_rms_deg", "pitch RMS", "deg", 3),
    ("cog_x_err_max_mm", "CoG x max", "mm", 2),
    ("cog_x_err_rms_mm", "CoG x RMS", "mm", 2),
    ("cog_z_err_max_mm", "CoG z max", "mm", 2),
)
#: The whole-run metrics of the summary line and the comparison table.
WHOLE_RUN_KEYS = (
    ("pitch_err_max_all_deg", "pitch max", "deg", 3),
    ("cog_x_err_max_all_mm", "CoG x max", "mm", 2),
    ("cog_z_err_max_all_mm", "CoG z max", "mm", 2),
    ("tau_w_peak", "peak tau_w", "N m", 3),
    ("base_travel_m", "travel", "m", 2),
)
#: Every metric of the summary line and the comparison table, settled ones first.
SUMMARY_KEYS = SETTLED_KEYS + WHOLE_RUN_KEYS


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


#: the flags the 3D controller has no choice for, and why (refused with a 3D scenario)
REFUSED_3D = {
    "qp_fast": "its QP arm task always keeps its solver across ticks",
}


def _flag_text(name: str) -> str:
    return flag(name) if name != "qp_fast" else "--qp-fast / --no-qp-fast"


def controller_flags(args) -> dict:
    """The controller flags given on the command line: option name -> value (a
    :class:`argparse.Namespace`, or a dict of them; None values are not given)."""
    get = args.get if isinstance(args, dict) else (lambda n: getattr(args, n, None))
    given = {n: get(n) for n in (*OPTIONS, "qp_fast")}
    return {n: v for n, v in given.items() if v is not None}


def apply_controller_flags(args, sc: Scenario) -> Scenario:
    """The scenario with the command line's controller flags, for every robot: ``--balancer``,
    ``--arm-task``, ``--coupling``, ``--arm-torque``, ``--qp-backend``, ``--qp-fast`` and
    ``--estimator`` set its ``[controller]`` keys of the same name, checked as the file's are
    (the error naming the flag), by :func:`~twmm_wbc.sim.scenario.overrides.with_controller`,
    as ``run_scenario``'s controller options do; a flag that sets the arm task drops the
    file's QP keys the task does not declare (its ``config_keys``: ``cog-qp``'s, or a
    registered QP task's). A flag the 3D controller has no choice for
    (``--qp-fast``), or any with an open-loop torque schedule, is refused.

    Args:
        args: the parsed command line (or a dict of option name -> value).
        sc: the scenario.

    Returns:
        ``sc`` itself when no flag is given, else the scenario with them.

    Raises:
        TwmmInputError: naming the flag and why.
    """
    given = controller_flags(args)
    if not given:
        return sc
    for name in given:
        if name in REFUSED_3D and sc.kind == "3d":
            raise TwmmInputError(f"{_flag_text(name)}: sets the planar controller; a 3D "
                                 f"scenario's ({sc.robot!r}): {REFUSED_3D[name]}; drop "
                                 "the flag")  # fmt: skip
    try:
        return with_controller(sc, given)
    except TwmmInputError as exc:  # the file's message, by the flag where it is the flag's
        text = str(exc)
        for n in given:
            key = f"scenario.controller.{n}"
            if text.startswith(key):
                raise TwmmInputError(flag(n) + text[len(key) :]) from None
        raise


def run_label(sc: Scenario, given: dict) -> str:
    """The name of one run of a comparison, of any robot, e.g. ``backstepping/cog``: its
    balancer and arm task (the scenario's where the flags ``given`` do not set them), and its
    estimator when a flag chose it (``backstepping/cog/none``)."""
    options = dict(sc.controller, **given)
    label = f"{options['balancer']}/{options['arm_task']}"
    if "estimator" in given:  # a comparison of estimators (twmm compare --estimator)
        label += f"/{given['estimator'] or ESTIMATOR_OFF}"
    return label


def timestamp() -> str:
    """The local time of a default output folder's name, ``YYYYmmdd-HHMMSS``."""
    return time.strftime("%Y%m%d-%H%M%S")


def default_out(name: str, root: str | Path = "runs") -> Path:
    """The default output folder ``<root>/<name>-<timestamp>``, or the first free one of
    ``...-2``, ``...-3`` when it exists (runs started in the same second). The outputs take
    it with ``next_free`` (:meth:`~twmm_wbc.sim.run.logio.Outputs.folder`), which moves on to
    the next free name if another run takes it first."""
    return free_name(Path(root) / f"{name}-{timestamp()}")


@dataclass(frozen=True)
class Invocation:
    """When and how a command was started, for its record (run.json).

    Attributes:
        command_line: the command line as given (``["twmm", "run", "exp1", ...]``; None: not
            started from the command line).
        started: the start time, UTC.
        clock: :func:`time.perf_counter` at the start [s].
    """

    command_line: list[str] | None
    started: datetime.datetime
    clock: float

    @classmethod
    def now(cls, command_line: list[str] | None) -> Invocation:
        """An invocation starting now."""
        now = datetime.datetime.now(datetime.timezone.utc)
        return cls(command_line, now, time.perf_counter())

    def record(self) -> dict:
        """``command_line``, ``started_utc`` (ISO 8601, e.g. ``2026-01-01T12:00:00.000+00:00``)
        and ``wall_time_s``, the wall time from the start until now [s]."""
        return {
            "command_line": self.command_line,
            "started_utc": self.started.isoformat(timespec="milliseconds"),
            "wall_time_s": time.perf_counter() - self.clock,
        }


def _nearest_existing(path: Path) -> Path:
    """``path`` or its nearest ancestor that exists (``.`` ends a relative path)."""
    p = path if str(path) else Path(".")
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_out(out: Path, option: str = "--out") -> None:
    """Check, before anything runs, that the output folder can be created.

    Args:
        out: the folder to create (with its missing parents).
        option: the option that named it, for the message.

    Raises:
        TwmmInputError: ``out`` exists, or the nearest existing folder above it is not a
            folder or not writable.
    """
    if out.exists():
        raise TwmmInputError(f"{option}: {out} exists already; give a new folder")
    base = _nearest_existing(out.parent)
    if not base.is_dir():
        raise TwmmInputError(f"{option}: cannot create {out}: {base} is not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise TwmmInputError(f"{option}: cannot create {out}: folder {base} is not writable")


def check_file_out(path: Path, option: str) -> None:
    """Check, before anything runs, that a file can be written there (its folder exists).

    Raises:
        TwmmInputError: ``path`` is a folder, or its folder is missing or not writable.
    """
    if path.is_dir():
        raise TwmmInputError(f"{option}: {path} is a folder; give a file name")
    parent = path.parent
    if parent.exists() and not parent.is_dir():
        raise TwmmInputError(f"{option}: cannot write {path}: {parent} is not a folder")
    if not parent.is_dir():
        raise TwmmInputError(f"{option}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise TwmmInputError(f"{option}: folder {parent} is not writable")


def _values(m: dict, keys) -> list[str]:
    """``label value unit`` of the keys whose value is a number (NaN / None left out)."""
    out = []
    for key, label, unit, digits in keys:
        v = m.get(key)
        if v is not None and v == v:  # not NaN
            out.append(f"{label} {v:.{digits}f} {unit}")
    return out


def status_text(status: str, t_end: float | None, wheel: str | None = None) -> str:
    """How a run of any robot ended, for its summary line: ``balanced``, or the status in
    capitals with the wheel (a slip, a lift-off) and the time the run ended [s]."""
    if status == "balanced":
        return status
    of = "" if wheel is None else f" of the {wheel} wheel"
    return status.upper() + of + ("" if t_end is None else f" at {t_end:.3f} s")


def _fmt(value, scale: float = 1.0, digits: str = ".3g") -> str:
    return "n/a" if value is None else f"{value * scale:{digits}}"


def _tracking_text(m: dict) -> list[str]:
    """The tracking errors of a run on the sagittal plant: the settled ones and the whole
    run's."""
    settle = m.get("settle_s")
    settled = _values(m, SETTLED_KEYS)
    head = "settled" if settle is None else f"after {settle:.1f} s"
    if not settled:
        short = "shorter than the" in (m.get("metrics_note") or "")
        settled = ["none, the run is shorter" if short else "none"]
    parts = [f"{head}: " + ", ".join(settled)]
    whole = _values(m, WHOLE_RUN_KEYS)
    if whole:
        parts.append("whole run: " + ", ".join(whole))
    return parts


def _ground_text(m: dict) -> str:
    """The pitch, the wheels' normal forces and torque, the travel and the final pose of a
    run on a 3D plant."""
    pose = m["final_pose"]
    return (f"max |q0| {m['q0_max_abs_deg']:.2f} deg, min N_r {m['N_r_min']:.1f} N, min N_l "
            f"{m['N_l_min']:.1f} N, peak wheel torque {m['tau_wheel_peak']:.2f} N m, travel "
            f"{m['base_travel_m']:.2f} m (path {m['path_length_m']:.2f} m), final pose "
            f"x {pose['x']:.2f} m, y {pose['y']:.2f} m, psi {pose['psi_deg']:.1f} deg")  # fmt: skip


def control_summary(m: dict) -> str:
    """The tracking figures of a controlled 3D run (its ``metrics.control``)."""
    parts = [f"w err RMS {_fmt(m['w_err_rms'])} rad/s"]
    if m["mode"] == "velocity":
        parts.append(f"v err RMS {_fmt(m['v_err_rms'])} m/s")
    parts[-1] += f" (after {m['after_s']:g} s)"
    parts.append(f"max |q0 - q0_cmd| {m['pitch_err_max_deg']:.3g} deg")
    parts.append(f"min N {m['N_min_share_of_static']:.2f} of static")
    if m["cog_err_rms_mm"] is not None:
        parts.append(f"CoG RMS {m['cog_err_rms_mm']:.3g} mm")
    if "waypoints" in m:
        wp = m["waypoints"]
        closest = ", ".join(f"{d:.0f}" for d in wp["closest_mm"])
        parts.append(f"waypoints closest {closest} mm, final {wp['final_mm']:.0f} mm, max |q0 - "
                     f"q0_eq| {wp['pitch_dev_max_deg']:.2f} deg")  # fmt: skip
    for i, w in enumerate(m["ee_windows"]):
        rot = w.get("rot_err_rms_deg")
        turn = "" if rot is None else f" and {_fmt(rot)} deg"
        parts.append(f"EE[{i}] {w['frame']} RMS {_fmt(w['err_rms_mm'])} mm{turn} from "
                     f"{w['settled']:g} s")  # fmt: skip
    source = m.get("speed_source", "truth")
    if source != "truth":  # the speed read (the default on MuJoCo), its slip flags
        slip = m.get("slip_ticks")
        flagged = "" if slip is None else f" (encoders distrusted {slip} ticks)"
        parts.append(f"v read from {source}{flagged}")
    if m.get("traction_limited_ticks") is not None:
        parts.append(f"traction cap limited {m['traction_limited_ticks']} ticks")
    return ", ".join(parts)


def summary_line(name: str, m: dict, status: str | None = None,
                 t_end: float | None = None) -> str:  # fmt: skip
    """One line for stdout about a run of any robot: how it ended, then each part for which
    its metrics have the data, ``; ``-separated.

    For example ``exp1: balanced; after 1.0 s: pitch max 0.093 deg, ...; whole run: pitch
    max 0.127 deg, ..., travel 4.96 m`` (the sagittal plant's tracking errors) or ``v-step:
    balanced; max |q0| 1.21 deg, min N_r ...; w err RMS ...`` (a 3D plant's normal forces and
    pose, and a controlled run's tracking figures, ``metrics.control``).

    Args:
        name: the run's name.
        m: its metrics (:func:`~twmm_wbc.sim.run.metrics.compute_metrics`); NaN ones are left out.
        status: ``"balanced"``, ``"fallen"``, ``"sensor-fault"``, ``"slip"``, ``"lift-off"``
            (None: the metrics', else from ``m["fallen"]``).
        t_end: when the run ended [s], said for a run that did not balance to its end (None:
            the metrics').
    """
    if status is None:
        status = m.get("status") or ("fallen" if m["fallen"] else "balanced")
    parts = [status_text(status, m.get("t_end") if t_end is None else t_end, m.get("wheel"))]
    if "settle_s" in m or any(k in m for k, *_ in SETTLED_KEYS):
        parts += _tracking_text(m)
    if "N_r_min" in m:
        parts.append(_ground_text(m))
    if "control" in m:
        parts.append(control_summary(m["control"]))
    return f"{name}: " + "; ".join(parts)


#: How long numba takes to compile the kernels of a run on a cold cache (the first run on a
#: machine, or after an update), measured with an empty ``NUMBA_CACHE_DIR`` on the 2-core
#: development machine: the planar robot (``twmm run exp1``, ``twmm compare``) and the 3D
#: robots (the 3D plant and controller: more and larger kernels): each plant entry's
#: ``compile_time`` (:class:`~twmm_wbc.sim.run.setup.PlantSetup`).
COMPILE_TIME_PLANAR = SAGITTAL.compile_time
COMPILE_TIME_3D = PLANT3D.compile_time


def _duration_text(seconds: float) -> str:
    """A wall time for people: ``45 s``, ``4 min 30 s``, ``2 h 05 min``."""
    s = round(seconds)
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


class ProgressBar:
    """The progress of a run: a tqdm bar on stderr when it is a terminal, and a wall-time
    estimate for a long run.

    Call it with the fraction of the run done (:func:`~twmm_wbc.sim.run.runner.run`'s
    ``progress``). The bar counts simulated seconds, with the elapsed and the remaining wall
    time, and reaches 100% when the run has run its duration. Whether or not stderr is a
    terminal, once ``calibrate`` [s] of wall time has been measured the expected wall time of
    the whole run is computed, and said in one line if it is over ``announce`` [s].

    Args:
        label: the text before the bar (the run's name).
        duration: the simulated duration [s].
        stream: where to write (default: stderr).
        calibrate: the wall time [s] measured before the estimate.
        announce: the expected wall time [s] above which the estimate is said.
    """

    def __init__(self, label: str, duration: float, stream: TextIO | None = None,
                 calibrate: float = 0.5, announce: float = 60.0):  # fmt: skip
        self.stream = stream or sys.stderr
        self.enabled = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.label = label
        self.duration = duration
        self.calibrate = calibrate
        self.announce = announce
        self.estimate: float | None = None  # expected wall time of the run [s]
        self._start: tuple[float, float] | None = None  # (wall time, fraction) of the 1st call
        self._bar = None
        if self.enabled:
            from tqdm import tqdm

            try:  # a pseudo-terminal may say 0 x 0: tqdm would draw nothing
                width = os.get_terminal_size(self.stream.fileno()).columns
            except (AttributeError, OSError, ValueError):
                width = 0
            size = {"dynamic_ncols": True} if width > 0 else {"ncols": 100, "nrows": 24}
            self._bar = tqdm(total=duration, desc=label, file=self.stream, leave=True,
                             **size, bar_format=(
                                 "{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s "
                                 "simulated [{elapsed}<{remaining}]"))  # fmt: skip

    def __call__(self, fraction: float) -> None:
        """Show that ``fraction`` (0 to 1) of the run is done."""
        fraction = min(1.0, max(0.0, fraction))
        now = time.perf_counter()
        if self._start is None:
            self._start = (now, fraction)
        elif self.estimate is None and now - self._start[0] >= self.calibrate:
            self._estimate(now, fraction)
        if self._bar is not None:
            self._bar.update(fraction * self.duration - self._bar.n)

    def _estimate(self, now: float, fraction: float) -> None:
        """Estimate the wall time of the whole run; say it if it is long."""
        w0, f0 = self._start
        if fraction <= f0:
            return
        rate = (fraction - f0) / (now - w0)  # of the run per wall second
        self.estimate = (now - w0) + (1.0 - f0) / rate
        if self.estimate > self.announce:
            speed = rate * self.duration
            self.write(f"{self.label}: estimated wall time {_duration_text(self.estimate)} "
                       f"({self.duration:g} s simulated at {speed:.1f} x real time); "
                       "Ctrl-C stops it and writes nothing")  # fmt: skip

    @contextlib.contextmanager
    def compiling(self, about: str) -> Iterator[None]:
        """Within the block, say once that numba is compiling the kernels when it starts to
        (a cold cache: the first run on a machine, or after an update), and leave the compile
        time out of the wall-time estimate (it is calibrated again after each compile).

        Args:
            about: how long compiling the run's kernels takes, for people (e.g. "1-2 min").
        """
        said = False

        def start() -> None:
            nonlocal said
            if not said:
                said = True
                self.write(f"{self.label}: compiling the numba kernels, {about} (once: later "
                           "runs load them from the on-disk cache)")  # fmt: skip

        def end() -> None:
            if self.estimate is None:
                self._start = None

        with watch_compiles(start, end):
            yield

    def write(self, line: str) -> None:
        """Write a line on the stream without breaking the bar."""
        if self._bar is not None:
            self._bar.write(line, file=self.stream)
        else:
            self.stream.write(line + "\n")
            self.stream.flush()

    def done(self) -> None:
        """Close the bar (its line stays)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
