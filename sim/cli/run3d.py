"""``twmm run SCENARIO`` for a 3D scenario (a top-level ``robot = NAME``): its runner, :func:`job`.

The same outputs and rules as a planar run (:mod:`.execute`): ``trajectory.csv`` (the columns of
:func:`~twmm_wbc.sim.run.policy.log_columns3d`), ``run.json``, ``figure.png`` (path from above,
pitch, speed and yaw rate, normal forces with the mu lines), ``--html`` and ``--meshcat``,
every output checked and staged before the run, written atomically, nothing left behind on
an error or Ctrl-C. A run that ends in ``slip``, ``lift-off`` or a fall is not an error (exit
status 0): the summary line says how and when it ended.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

from ..run.logio import column_units
from ..scenario.parse import Scenario, parse_scenario
from .common import COMPILE_TIME_3D, OPTIONS, flag, status_text
from .execute import RunJob, config_record

#: the flags of the planar controller that set the same choice of the 3D controller (its
#: ``[controller]`` key of a controlled 3D scenario, the same name)
SHARED_FLAGS = ("balancer", "arm_task", "coupling", "arm_torque", "qp_backend", "estimator")
#: the flags the 3D controller has no choice for, and why (refused with a 3D scenario)
REFUSED_FLAGS = {
    "qp_fast": "its QP arm task always keeps its solver across ticks",
}


def _flag_text(name: str) -> str:
    return flag(name) if name != "qp_fast" else "--qp-fast / --no-qp-fast"


def apply_controller_flags(args: argparse.Namespace, sc: Scenario) -> Scenario:
    """The 3D scenario with the command line's controller flags: ``--balancer``,
    ``--arm-task``, ``--coupling``, ``--arm-torque``, ``--qp-backend``, ``--estimator`` set its
    ``[controller]`` keys of the same name (checked as the file's are, the error naming the
    flag); a flag the 3D
    controller has no choice for, or any with an open-loop torque schedule, is refused.

    Raises:
        TwmmInputError: naming the flag and why.
    """
    given = {n: getattr(args, n, None) for n in (*OPTIONS, "qp_fast")}
    given = {n: v for n, v in given.items() if v is not None}
    if not given:
        return sc
    for name in given:
        if name in REFUSED_FLAGS:
            raise TwmmInputError(f"{_flag_text(name)}: sets the planar controller; a 3D "
                                 f"scenario's ({sc.robot!r}): {REFUSED_FLAGS[name]}; drop "
                                 "the flag")  # fmt: skip
    if not sc.controlled:
        raise TwmmInputError(
            f"{_flag_text(next(iter(given)))}: sets the controller; this 3D scenario is an "
            "open-loop torque schedule ([commands] tau_r, tau_l, arm), it has none"
        )
    data = dict(sc.source)
    data["controller"] = {**data.get("controller", {}), **given}
    try:
        return parse_scenario(data, sc.name, sc.base)
    except TwmmInputError as exc:  # the file's message, by the flag where it is the flag's
        text = str(exc)
        for n in given:
            key = f"scenario.controller.{n}"
            if text.startswith(key):
                raise TwmmInputError(flag(n) + text[len(key) :]) from None
        raise


def _fmt(value, scale: float = 1.0, digits: str = ".3g") -> str:
    return "n/a" if value is None else f"{value * scale:{digits}}"


def control_summary(m: dict) -> str:
    """The tracking figures of a controlled run, for the summary line."""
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


def summary_line3d(name: str, res) -> str:
    """One line: how the run ended (:func:`~.common.status_text`: ``balanced``, ``FALLEN
    at t``, ``SLIP of the left wheel at t``, ``LIFT-OFF of ...``) and its metrics."""
    log, m = res.log, res.metrics
    head = status_text(log.status, log.t_end, log.wheel)
    pose = m["final_pose"]
    return (f"{name}: {head}; max |q0| {m['q0_max_abs_deg']:.2f} deg, min N_r "
            f"{m['N_r_min']:.1f} N, min N_l {m['N_l_min']:.1f} N, peak wheel torque "
            f"{m['tau_wheel_peak']:.2f} N m, travel {m['base_travel_m']:.2f} m (path "
            f"{m['path_length_m']:.2f} m), final pose "
            f"x {pose['x']:.2f} m, y {pose['y']:.2f} m, psi {pose['psi_deg']:.1f} deg"
            + (f"; {control_summary(m['control'])}" if "control" in m else ""))  # fmt: skip


#: The decimals of run.json's ``fall_limit_deg``: the scenario's degrees, back from the
#: radians the run used (30 deg is 30.0, not 29.999999999999996).
FALL_LIMIT_DECIMALS = 9


def controller_record3d(sc: Scenario) -> dict:
    """A controlled 3D scenario's controller for run.json: the scenario's ``[controller]``
    choices (with ``cog_targets``) and the configuration that ran, every gain with it."""
    return sc.control.settings | config_record(sc.control.config(sc.dt, sc.fall_limit))


def run_record3d(sc: Scenario, res) -> dict:
    """What run.json says about a 3D run (the package versions are added when written):
    scenario, robot, status ("balanced" | "fallen" | "slip" | "lift-off"), t_end [s], wheel,
    contact_event (the plant's first: status, t, wheel), metrics (a controlled run's tracking
    figures in metrics.control), controller (a controlled run's settings and gains, else
    None), fall_limit_deg [deg], rows, figure_stride, saturated_steps, mu, engine (the
    plant's, :mod:`twmm_wbc.sim.plant.engines`), the trajectory's columns and their units."""
    from ..run.policy import log_columns3d

    log = res.log
    controlled = getattr(sc, "control", None) is not None
    columns = res.columns or log_columns3d(res.robot.n_arm)
    return {
        "scenario": sc.source | {"name": sc.name},
        "kind": "3d",
        "robot": sc.robot,
        "policy": "3D whole-body controller" if controlled else "open-loop torque schedule",
        "controller": controller_record3d(sc) if controlled else None,
        "status": log.status,
        "t_end": log.t_end,
        "wheel": log.wheel,
        "contact_event": log.event,
        "metrics": res.metrics,
        "mu": res.mu,
        "engine": sc.plant["engine"],
        "fall_limit_deg": round(math.degrees(sc.fall_limit), FALL_LIMIT_DECIMALS),
        "rows": log.rows,
        "figure_stride": log.stride,
        "saturated_steps": log.saturated_steps,
        "columns": columns,
        "units": column_units(columns),
    }


def job(args: argparse.Namespace, sc: Scenario) -> RunJob:
    """The 3D run of ``sc`` with the command line's controller flags
    (:func:`apply_controller_flags`).

    Raises:
        TwmmInputError: a controller flag the scenario cannot take, or an ``--engine`` that is
            not one of :data:`~twmm_wbc.sim.plant.engines.ENGINES` or not installed, naming it.
    """
    from ..run.experiments import run_scenario

    sc = apply_controller_flags(args, sc)
    engine = getattr(args, "engine", None)
    if engine is not None:
        from ..plant.engines import check_engine

        sc = dataclasses.replace(sc, plant=sc.plant | {"engine": check_engine(engine, "--engine")})

    def viewer(host: str):
        from ..scenario.robots import load_robot3d
        from ..view.viewer import LiveViewer3D

        return LiveViewer3D(load_robot3d(sc.robot), host=host)

    def plot(res, path: Path) -> None:
        from ..view.plots import plot_run3d

        waypoints = sc.control.waypoints if sc.control is not None else ()
        plot_run3d(res.log.columns, path, mu=res.mu, title=f"{sc.name} ({sc.robot})",
                   event=res.log.event, waypoints=waypoints)  # fmt: skip

    def html(res, path: Path) -> None:
        from ..view.viewer import record_html3d

        record_html3d(res.robot, res.log.columns, path)

    return RunJob(
        name=sc.name, duration=sc.duration, viewer=viewer,
        simulate=lambda **kw: run_scenario(sc, **kw),
        record=lambda res: run_record3d(sc, res), plot=plot, html=html,
        summary=lambda res: summary_line3d(sc.name, res),
        compile_time=COMPILE_TIME_3D,
    )  # fmt: skip
