"""Metrics of a run (docs/experiments.md, section 3), computed from its trajectory."""

from __future__ import annotations

import math

import numpy as np

from .runner import RunLog


def _stats(err: np.ndarray) -> tuple[float, float]:
    err = err[np.isfinite(err)]
    if err.size == 0:
        return math.nan, math.nan
    return float(np.max(np.abs(err))), float(np.sqrt(np.mean(err**2)))


def compute_metrics(log: RunLog | dict, settle: float = 1.0, fall_limit_deg: float = 30.0):
    """Metrics after a settling window ``settle`` [s].

    Returns a dict: pitch_err_max_deg, pitch_err_rms_deg, cog_x_err_max_mm, cog_x_err_rms_mm,
    cog_z_err_max_mm, cog_z_err_rms_mm, tau_w_peak, base_travel_m, fallen.
    """
    cols = log.columns if isinstance(log, RunLog) else log
    t = np.asarray(cols["t"])
    m = t >= settle
    pe = np.degrees(np.asarray(cols["q0"]) - np.asarray(cols["q0_cmd"]))[m]
    xe = 1e3 * (np.asarray(cols["x_cog"]) - np.asarray(cols["x_cog_cmd"]))[m]
    ze = 1e3 * (np.asarray(cols["z_cog"]) - np.asarray(cols["z_cog_cmd"]))[m]
    out = {}
    out["pitch_err_max_deg"], out["pitch_err_rms_deg"] = _stats(pe)
    out["cog_x_err_max_mm"], out["cog_x_err_rms_mm"] = _stats(xe)
    out["cog_z_err_max_mm"], out["cog_z_err_rms_mm"] = _stats(ze)
    out["tau_w_peak"] = float(np.max(np.abs(cols["tau_w"])))
    x = np.asarray(cols["x"])
    out["base_travel_m"] = float(x[-1] - x[0])
    out["fallen"] = bool(np.any(np.abs(cols["q0"]) > math.radians(fall_limit_deg)))
    return out
