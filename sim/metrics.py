"""Metrics of a run (docs/experiments.md, section 3), computed from its trajectory.

:class:`MetricsAccumulator` takes the trajectory block by block as the run goes (no copy of
the whole run is needed); :func:`compute_metrics` gives the same from logged columns.

The tracking errors are reported twice: after a settling window (``settle`` [s], 1 s by
default: the start-up transient of the observers and of the CoG's first move is left out),
under the historical keys, and over the whole run (``*_max_all_*``). A run that ends before the
window (or a metric without a command, e.g. the CoG without a CoG command) gives NaN, which
run.json writes as ``null``; ``metrics_note`` then says why. The CoG x RMS is also reported
after a later window (:data:`LATE`, 3 s: ``cog_x_err_rms_after3_mm``), the window of issue 25's
acceptance (the model-errors study), which leaves the estimators' first seconds out as well.
"""

from __future__ import annotations

import math

import numpy as np

from .runner import RunLog

#: the settling window of the error metrics [s]
SETTLE = 1.0
#: the later window of ``cog_x_err_rms_after3_mm`` (issue 25's acceptance metric) [s]
LATE = 3.0

#: (prefix, unit, scale) of the three tracking errors: pitch [deg], CoG x and z [mm]
_ERRORS = (("pitch", "deg", math.degrees(1.0)), ("cog_x", "mm", 1e3), ("cog_z", "mm", 1e3))
#: (signal, command) column of each error
_ERROR_COLUMNS = (("q0", "q0_cmd"), ("x_cog", "x_cog_cmd"), ("z_cog", "z_cog_cmd"))


def _seconds(x: float) -> str:
    """A time [s] for a message: up to 3 decimals, at least one (0.5, 1.0, 0.523)."""
    text = f"{x:.3f}".rstrip("0")
    return text + "0" if text.endswith(".") else text


class _Error:
    """Running max |e| and sum of e^2 of one error, over the settled ticks and the whole run."""

    def __init__(self) -> None:
        self.max_settled = -math.inf
        self.sum_sq = 0.0
        self.count = 0
        self.max_all = -math.inf

    def add(self, err: np.ndarray, settled: np.ndarray) -> None:
        finite = np.isfinite(err)
        e_all = err[finite]
        if e_all.size:
            self.max_all = max(self.max_all, float(np.max(np.abs(e_all))))
        e = err[settled & finite]
        if e.size:
            self.max_settled = max(self.max_settled, float(np.max(np.abs(e))))
            self.sum_sq += float(np.sum(e**2))
            self.count += e.size

    def settled(self) -> tuple[float, float]:
        if self.count == 0:
            return math.nan, math.nan
        return self.max_settled, math.sqrt(self.sum_sq / self.count)

    def whole_run(self) -> float:
        return self.max_all if self.max_all > -math.inf else math.nan


class MetricsAccumulator:
    """The metrics of a run, fed its trajectory block by block.

    Args:
        names: the column names of the blocks (:func:`~twmm_wbc.sim.runner.log_columns`).
        settle: the settling window of the error metrics [s].
        fall_limit_deg: |q0| beyond it counts as fallen [deg].
    """

    def __init__(self, names: list[str], settle: float = SETTLE, fall_limit_deg: float = 30.0):
        self.index = {n: i for i, n in enumerate(names)}
        self.settle = settle
        self.cog_x_late = _Error()  # the CoG x error after LATE
        self.fall_limit = math.radians(fall_limit_deg)
        self.errors = [_Error() for _ in _ERRORS]
        self.tau_w_peak = 0.0
        self.x_first = math.nan
        self.x_last = math.nan
        self.path = 0.0  # the axle's path length so far [m]
        self.t_last = math.nan
        self.rows = 0
        self.fallen = False
        self.cmd_seen = [False, False, False]  # any finite command of each error

    def __call__(self, block: np.ndarray) -> None:
        """Add a block of rows (rows x columns, in the order of ``names``)."""
        if len(block) == 0:
            return
        col = self.index
        t = block[:, col["t"]]
        settled = t >= self.settle
        for i, ((signal, command), (_, _, scale)) in enumerate(
            zip(_ERROR_COLUMNS, _ERRORS, strict=True)
        ):
            cmd = block[:, col[command]]
            self.cmd_seen[i] = self.cmd_seen[i] or bool(np.any(np.isfinite(cmd)))
            err = block[:, col[signal]] - cmd
            err = np.degrees(err) if signal == "q0" else scale * err
            self.errors[i].add(err, settled)
            if signal == "x_cog":
                self.cog_x_late.add(err, t >= LATE)
        self.tau_w_peak = max(self.tau_w_peak, float(np.max(np.abs(block[:, col["tau_w"]]))))
        x = block[:, col["x"]]
        if self.rows == 0:
            self.x_first = float(x[0])
        else:
            self.path += abs(float(x[0]) - self.x_last)
        self.path += float(np.sum(np.abs(np.diff(x))))
        self.x_last = float(x[-1])
        self.t_last = float(t[-1])
        self.rows += len(block)
        q0 = block[:, col["q0"]]
        self.fallen = self.fallen or bool(np.any(np.abs(q0) > self.fall_limit))

    def result(self) -> dict:
        """The metrics so far (see :func:`compute_metrics`)."""
        out: dict = {"settle_s": self.settle}
        for (prefix, unit, _), err in zip(_ERRORS, self.errors, strict=True):
            out[f"{prefix}_err_max_{unit}"], out[f"{prefix}_err_rms_{unit}"] = err.settled()
        out["cog_x_err_rms_after3_mm"] = self.cog_x_late.settled()[1]
        for (prefix, unit, _), err in zip(_ERRORS, self.errors, strict=True):
            out[f"{prefix}_err_max_all_{unit}"] = err.whole_run()
        out["tau_w_peak"] = self.tau_w_peak if self.rows else math.nan
        out["base_travel_m"] = self.x_last - self.x_first
        out["path_length_m"] = self.path
        out["fallen"] = self.fallen
        notes = []
        if self.rows and not self.t_last >= self.settle:
            run, window = _seconds(self.t_last), _seconds(self.settle)
            notes.append(f"the run ({run} s) is shorter than the {window} s settling window: "
                         "no settled metrics")  # fmt: skip
        missing = [c for (_, c), seen in zip(_ERROR_COLUMNS, self.cmd_seen, strict=True)
                   if not seen]  # fmt: skip
        if missing:
            notes.append(
                f"no command in {', '.join(missing)}: no metrics of "
                + ("that error" if len(missing) == 1 else "those errors")
            )
        if notes:
            out["metrics_note"] = "; ".join(notes)
        return out


def compute_metrics(log: RunLog | dict, settle: float = SETTLE, fall_limit_deg: float = 30.0):
    """The metrics of a logged trajectory.

    Args:
        log: a run's log or its columns (the full trajectory: of a run that kept a decimated
            copy, pass the columns read back from its trajectory.csv).
        settle: the settling window of the error metrics [s].
        fall_limit_deg: |q0| beyond it counts as fallen [deg].

    Returns:
        A dict: ``settle_s`` [s]; after the window (t >= settle): pitch_err_max_deg,
        pitch_err_rms_deg, cog_x_err_max_mm, cog_x_err_rms_mm, cog_z_err_max_mm,
        cog_z_err_rms_mm; after 3 s (t >= LATE): cog_x_err_rms_after3_mm; over the whole run:
        pitch_err_max_all_deg, cog_x_err_max_all_mm, cog_z_err_max_all_mm, tau_w_peak [N m],
        base_travel_m (the displacement x(end) - x(start), signed) [m], path_length_m (the
        axle's path, sum of |dx|) [m], fallen. NaN where there is nothing to measure, with
        ``metrics_note`` saying why.
    """
    cols = log.columns if isinstance(log, RunLog) else log
    names = list(cols)
    acc = MetricsAccumulator(names, settle, fall_limit_deg)
    acc(np.column_stack([np.asarray(cols[n], dtype=float) for n in names]))
    return acc.result()


class TrueCoG3D:
    """A sink of a controlled 3D run's *true* arm-CoG x error, as its rows stream by: the
    plant's arm CoG (the robot as built, with the loads it carries at each row's time) in
    the vehicle frame against the command ``x_cog_cmd``, after :data:`SETTLE` and after
    :data:`LATE` (the planar runs' ``cog_x_err_rms_mm`` and ``cog_x_err_rms_after3_mm``; the
    controller's own ``x_cog`` column is its model's belief).

    Args:
        names: the log's columns. robot: the plant's robot as built, without its loads (a
            copy is kept). payload: the load it carries throughout [kg]; events: the loads
            picked up and released (:class:`~.payloads.PayloadEvent`).
    """

    def __init__(self, names, robot, payload: float = 0.0, events=()):
        self.col = {n: i for i, n in enumerate(names)}
        self.robot = robot.copy()
        self.payload, self.events = payload, tuple(events)
        self._carried: tuple[bool, ...] | None = None
        self._chart = np.zeros(robot.nc)
        self._rates = np.zeros(robot.n)
        self._cols = [self.col[k] for k in ("x", "y", "psi", "q0", "theta_r", "theta_l")]
        self._cols += [self.col[f"q{i}"] for i in range(1, robot.n_arm + 1)]
        self.errors = (_Error(), _Error())  # after SETTLE, after LATE

    def _load(self, t: float) -> None:
        """The loads carried at ``t`` [s] on the robot's copy (changed only when they change)."""
        carried = tuple(e.active(t) for e in self.events)
        if carried != self._carried:
            from .payloads import carried_load

            self._carried = carried
            self.robot.set_payload(*carried_load(self.robot, self.payload, self.events, carried))

    def __call__(self, block: np.ndarray) -> None:
        """Add a block of rows."""
        c = self.col
        t, cmd = block[:, c["t"]], block[:, c["x_cog_cmd"]]
        err = np.full(len(block), math.nan)
        for i in np.flatnonzero(np.isfinite(cmd)):
            self._load(float(t[i]))
            self._chart[:] = block[i, self._cols]
            err[i] = 1e3 * (self.robot.arm_cog(self._chart, self._rates).pos[0] - cmd[i])
        self.errors[0].add(err, t >= SETTLE)
        self.errors[1].add(err, t >= LATE)

    def result(self) -> dict:
        """cog_x_err_rms_mm (after SETTLE), cog_x_err_max_mm, cog_x_err_rms_after3_mm [mm]
        (NaN without an x_cog command)."""
        peak, rms = self.errors[0].settled()
        return {"cog_x_err_rms_mm": rms, "cog_x_err_max_mm": peak,
                "cog_x_err_rms_after3_mm": self.errors[1].settled()[1]}  # fmt: skip
