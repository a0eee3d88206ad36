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


class _Travel:
    """The axle midpoint's displacement along the start heading and its path length, fed
    block by block: a planar log (no ``y``, ``psi``: it drives along x) measures along x."""

    def __init__(self, index: dict[str, int]):
        self.ix, self.iy, self.ipsi = index["x"], index.get("y"), index.get("psi")
        self.start: tuple[float, float, float] | None = None  # x, y, psi of the first row
        self.end = (math.nan, math.nan)  # x, y of the last row
        self.path = 0.0  # [m]

    def add(self, block: np.ndarray) -> None:
        x = block[:, self.ix]
        if self.iy is None:  # along x: the sum of |dx|, the block's first step included
            if self.start is None:
                self.start = (float(x[0]), 0.0, 0.0)
            else:
                self.path += abs(float(x[0]) - self.end[0])
            self.path += float(np.sum(np.abs(np.diff(x))))
            self.end = (float(x[-1]), 0.0)
            return
        xy = block[:, [self.ix, self.iy]]
        if self.start is None:
            self.start = (float(xy[0, 0]), float(xy[0, 1]), float(block[0, self.ipsi]))
        else:
            xy = np.vstack([self.end, xy])
        self.path += float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
        self.end = (float(xy[-1, 0]), float(xy[-1, 1]))

    def displacement(self) -> float:
        """From the first row to the last along the first row's heading [m] (NaN without
        rows; a planar log's: x(end) - x(start))."""
        if self.start is None:
            return math.nan
        (x0, y0, psi), (x1, y1) = self.start, self.end
        if self.iy is None:
            return x1 - x0
        return float((x1 - x0) * math.cos(psi) + (y1 - y0) * math.sin(psi))


class MetricsAccumulator:
    """The metrics of a run of any robot, fed its trajectory block by block: one record, each
    figure where the log has its columns (see :meth:`result`).

    Args:
        names: the column names of the blocks (:func:`~twmm_wbc.sim.run.log_schema.log_columns`,
            :func:`~twmm_wbc.sim.run.log_schema.log_columns3d`).
        settle: the settling window of the error metrics [s].
        fall_limit_deg: |q0| beyond it counts as fallen [deg].
        tracking: report the tracking errors of q0, x_cog, z_cog against their commands (a
            planar log, whose x_cog, z_cog are the plant's true CoG; a 3D run's tracking
            figures are its controller's, ``metrics["control"]``). None: when the log has
            ``x_cog_cmd`` and the planar wheel column ``tau_w``.
    """

    def __init__(self, names: list[str], settle: float = SETTLE, fall_limit_deg: float = 30.0,
                 tracking: bool | None = None):  # fmt: skip
        self.index = col = {n: i for i, n in enumerate(names)}
        self.tracking = ("x_cog_cmd" in col and "tau_w" in col) if tracking is None else tracking
        self.settle = settle
        self.cog_x_late = _Error()  # the CoG x error after LATE
        self.fall_limit = math.radians(fall_limit_deg)
        self.errors = [_Error() for _ in _ERRORS]
        self.travel = _Travel(col)
        #: the columns of each peak the log has: |q0|, the planar wheel motor's torque, the
        #: larger wheel torque of a 3D log, the yaw rate
        want = {"q0": ["q0"], "tau_w": ["tau_w"], "tau_wheel": ["tau_r", "tau_l"],
                "dpsi": ["dpsi"]}  # fmt: skip
        self._peak_cols = {k: [col[n] for n in v] for k, v in want.items()
                           if all(n in col for n in v)}  # fmt: skip
        self.peaks = dict.fromkeys(self._peak_cols, 0.0)
        self.n_min = [math.inf, math.inf]  # the smallest normal force of each wheel [N]
        self.last: np.ndarray | None = None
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
        if self.tracking:
            self._track(block, t)
        for key, cols in self._peak_cols.items():
            self.peaks[key] = max(self.peaks[key], float(np.max(np.abs(block[:, cols]))))
        for i, name in enumerate(("N_r", "N_l") if "N_r" in col else ()):
            low = float(np.min(block[:, col[name]]))  # NaN: a plant that reports no forces
            if low < self.n_min[i] or low != low:  # (NaN, once seen, stays: unknown)
                self.n_min[i] = low
        self.travel.add(block)
        self.last = block[-1].copy()
        self.t_last = float(t[-1])
        self.rows += len(block)
        q0 = block[:, col["q0"]]
        self.fallen = self.fallen or bool(np.any(np.abs(q0) > self.fall_limit))

    def _track(self, block: np.ndarray, t: np.ndarray) -> None:
        """Add a block's tracking errors."""
        col = self.index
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

    def result(self, log=None, weight: float | None = None) -> dict:
        """The metrics so far (see :func:`compute_metrics`).

        Args:
            log: the run's :class:`~.runner.RunLog`: its status, t_end [s] and wheel lead the
                record (None: left out).
            weight: the robot's weight [N], for ``N_min_share_of_weight`` (a log with the
                normal forces; None: NaN).
        """
        out: dict = {}
        if log is not None:
            out.update(status=log.status, t_end=log.t_end, wheel=log.wheel)
        if self.tracking:
            out.update(self._tracking())
        col, peaks, none = self.index, self.peaks, math.nan
        out["q0_max_abs_deg"] = math.degrees(peaks["q0"]) if self.rows else none
        if "N_r" in col:
            out["N_r_min"], out["N_l_min"] = self.n_min
            out["N_min_share_of_weight"] = none if weight is None else min(self.n_min) / weight
        for key, name in (("tau_w", "tau_w_peak"), ("tau_wheel", "tau_wheel_peak")):
            if key in peaks:
                out[name] = peaks[key] if self.rows else none
        if "dpsi" in peaks:
            out["dpsi_max_abs_deg_s"] = math.degrees(peaks["dpsi"])
        out["base_travel_m"] = self.travel.displacement()
        out["path_length_m"] = self.travel.path
        out["final_pose"] = self._final_pose()
        out["fallen"] = self.fallen
        note = self._note()
        if note:
            out["metrics_note"] = note
        return out

    def _tracking(self) -> dict:
        """The tracking errors: after the window, after LATE, over the whole run."""
        out: dict = {"settle_s": self.settle}
        for (prefix, unit, _), err in zip(_ERRORS, self.errors, strict=True):
            out[f"{prefix}_err_max_{unit}"], out[f"{prefix}_err_rms_{unit}"] = err.settled()
        out["cog_x_err_rms_after3_mm"] = self.cog_x_late.settled()[1]
        for (prefix, unit, _), err in zip(_ERRORS, self.errors, strict=True):
            out[f"{prefix}_err_max_all_{unit}"] = err.whole_run()
        return out

    def _final_pose(self) -> dict:
        """x, y [m] and psi [deg] of the last row (a planar log's y and psi: 0)."""
        last, col = self.last, self.index
        if last is None:
            return {"x": math.nan, "y": math.nan, "psi_deg": math.nan}
        return {"x": float(last[col["x"]]), "y": float(last[col["y"]]) if "y" in col else 0.0,
                "psi_deg": math.degrees(last[col["psi"]]) if "psi" in col else 0.0}  # fmt: skip

    def _note(self) -> str:
        """Why tracking metrics are NaN ("" when none is, or without tracking)."""
        if not self.tracking:
            return ""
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
        return "; ".join(notes)


def compute_metrics(log: RunLog | dict, settle: float = SETTLE, fall_limit_deg: float = 30.0):
    """The metrics of a logged trajectory.

    Args:
        log: a run's log or its columns (the full trajectory: of a run that kept a decimated
            copy, pass the columns read back from its trajectory.csv).
        settle: the settling window of the error metrics [s].
        fall_limit_deg: |q0| beyond it counts as fallen [deg].

    Returns:
        One record for every robot (:class:`MetricsAccumulator`), each figure where the log
        has its columns: status, t_end [s], wheel (given a log); the tracking errors (a
        planar log): ``settle_s`` [s]; after the window (t >= settle): pitch_err_max_deg,
        pitch_err_rms_deg, cog_x_err_max_mm, cog_x_err_rms_mm, cog_z_err_max_mm,
        cog_z_err_rms_mm; after 3 s (t >= LATE): cog_x_err_rms_after3_mm; over the whole run:
        pitch_err_max_all_deg, cog_x_err_max_all_mm, cog_z_err_max_all_mm; then
        q0_max_abs_deg [deg]; the smallest normal force of each wheel N_r_min, N_l_min [N]
        and N_min_share_of_weight (a 3D log); tau_w_peak (the planar wheel motor) or
        tau_wheel_peak (the larger of the two wheels) [N m]; dpsi_max_abs_deg_s [deg/s] (a 3D
        log); base_travel_m (the axle's displacement along the start heading, signed: a
        planar log's x(end) - x(start)) [m]; path_length_m (the distance driven) [m];
        final_pose (x, y [m], psi_deg [deg]); fallen. NaN where there is nothing to measure,
        with ``metrics_note`` saying why.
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
            picked up and released (:class:`~twmm_wbc.sim.plant.payloads.PayloadEvent`).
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
            from ..plant.payloads import carried_load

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
