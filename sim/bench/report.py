"""The benchmark report: the dict of the results, its text table, its JSON file.

:func:`make_report` turns the timing results into the report (the dict that ``twmm bench --json``
writes), with the ratios of medians of :data:`RATIOS` and the real-time factors of the plant and
the closed loop; :func:`format_report` prints it as a table, :func:`write_json` writes it.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from .framework import Result, machine, versions

#: (numerator, denominator) pairs of benchmark names whose median ratio is reported.
RATIOS: list[tuple[str, str]] = [
    ("plant_step", "pin_aba"),
    ("plant_step_constrained", "plant_step"),
    ("plant_step_at_stop", "plant_step"),
    ("controller_step", "pin_computeAllTerms"),
    ("controller_step_cog_wpi", "pin_computeAllTerms"),
    ("controller_step_cog_wpi", "pink_solve_ik_daqp"),
    ("controller_step_cog_qp_fast_daqp", "pink_solve_ik_daqp"),
    ("scaling_cog_wpi_7dof", "scaling_cog_wpi_3dof"),
    ("controller_step_cog_qp_fast_daqp", "controller_step_cog_wpi"),
    ("controller_step_cog_qp_fast_osqp", "controller_step_cog_wpi"),
    ("balance_step", "pin_computeAllTerms"),
    # the payload estimator's cost: this ratio less 1, of the CoG task's tick (target < 0.2)
    ("controller_step_cog_payload_rls", "controller_step_cog_wpi"),
    # issue 25: the inertial estimator's (target <= 1.3)
    ("controller_step_cog_inertial_rls", "controller_step_cog_wpi"),
    ("plant3d_step_paper", "pin_aba_3d_paper"),
    ("plant3d_step_panda", "pin_aba_3d_panda"),
    # issue 23: the MuJoCo engine's step against the exact plant's, same robot and start
    ("mujoco_step_paper", "plant3d_step_paper"),
    ("mujoco_step_z1", "plant3d_step_z1"),
    # issue 13's bench: the Z1's tick against Pink on the same model, the Panda's against it
    ("controller3d_step_z1_ee", "pink_solve_ik_daqp_z1"),
    ("controller3d_step_panda_ee", "controller3d_step_z1_ee"),
    ("controller3d_step_z1", "pink_solve_ik_daqp_z1"),
    # issue 25: the inertial estimator on the Z1, against no estimator (target <= 1.3)
    ("controller3d_step_z1_inertial_rls", "controller3d_step_z1_no_estimator"),
    # issue 20: the runners' bookkeeping (sensor, per-tick log) on their bare loop (<= 1.3)
    ("runner_exp1_tick", "closed_loop_exp1_tick"),
    ("runner3d_tick_z1", "closed_loop3d_tick_z1"),
]

#: Report key of a real-time factor -> the benchmark whose one call is one tick of dt.
_REAL_TIME_FACTORS = {
    "plant_real_time_factor": "plant_step",
    "closed_loop_real_time_factor": "closed_loop_exp1_tick",
    "runner_real_time_factor": "runner_exp1_tick",
    "closed_loop3d_real_time_factor_z1": "closed_loop3d_tick_z1",
    "runner3d_real_time_factor_z1": "runner3d_tick_z1",
}


def ratios(results: dict[str, Result]) -> dict[str, float]:
    """The ratios of medians of :data:`RATIOS` whose two benchmarks both ran.

    Args:
        results: timing results by benchmark name.

    Returns:
        ``{"a/b": median(a) / median(b)}``, in the order of :data:`RATIOS`.
    """
    return {
        f"{a}/{b}": results[a].median_us / results[b].median_us
        for a, b in RATIOS
        if a in results and b in results
    }


def make_report(
    results: dict[str, Result], quick: bool, rounds: int, skipped: dict[str, str]
) -> dict:
    """The report of a benchmark run (the dict that ``--json`` writes).

    Args:
        results: timing results by benchmark name, in report order.
        quick: whether the run was a quick one.
        rounds: timed rounds per benchmark.
        skipped: descriptions of the benchmarks not run (an optional peer not installed).

    Returns:
        The report: settings, results, ratios of medians, skipped benchmarks, versions,
        machine, and the real-time factors (simulated time / wall time) of the plant and the
        closed loop whose benchmarks ran.
    """
    report = {
        "quick": quick,
        "rounds": rounds,
        "benchmarks": {k: r.as_dict() for k, r in results.items()},
        "ratios_of_medians": ratios(results),
        "skipped": skipped,
        "versions": versions(),
        "machine": machine(),
    }
    for key, name in _REAL_TIME_FACTORS.items():
        if name in results:
            dt = results[name].extra.get("dt", 1e-3)
            report[key] = dt / (1e-6 * results[name].median_us)
    return report


def _is_controller(name: str) -> bool:
    return name.startswith(("controller_step", "scaling_"))


def _floor_of(name: str) -> str | None:
    """The Pinocchio reference a benchmark is compared with in the table: pin.aba for the
    plant, the exact plant's step for MuJoCo's, pin.computeAllTerms for the controller and
    the closed loop."""
    if name.startswith("plant_step"):
        return "pin_aba"
    if name.startswith("plant3d_step_"):  # the same robot's full model
        return "pin_aba_3d_" + name.removeprefix("plant3d_step_")
    if name.startswith("mujoco_step_"):  # the exact plant's step of the same robot
        return "plant3d_step_" + name.removeprefix("mujoco_step_")
    if _is_controller(name) or name.startswith(("closed_loop", "runner", "robot_terms")):
        return "pin_computeAllTerms"
    return None


def format_report(report: dict) -> str:
    """The report as an aligned text table, followed by the ratios and the descriptions.

    Args:
        report: a report of :func:`make_report`.

    Returns:
        The text, without a final newline.
    """
    header = ("benchmark", "median [us]", "min [us]", "x floor", "x Pink", "rounds x calls")
    benches = report["benchmarks"]

    def ratio(name: str, ref: str | None) -> str:
        if ref is None or ref not in benches or name == ref:
            return ""
        return f"{benches[name]['median_us'] / benches[ref]['median_us']:.2f}"

    rows = [
        (
            name,
            f"{b['median_us']:.2f}",
            f"{b['min_us']:.2f}",
            ratio(name, _floor_of(name)),
            ratio(name, "pink_solve_ik_daqp" if _is_controller(name) else None),
            f"{b['rounds']} x {b['calls_per_round']}",
        )
        for name, b in benches.items()
    ]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

    def line(cells):
        return "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w)
            for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    v = report["versions"]
    out = [
        f"twmm bench{' (quick)' if report['quick'] else ''}: python {v['python']}, "
        f"numpy {v['numpy']}, pinocchio {v['pinocchio']}, numba {v.get('numba', '?')}, "
        f"twmm_wbc {v['twmm_wbc']}",
        "",
        line(header),
        "  ".join("-" * w for w in widths),
        *(line(r) for r in rows),
        "",
    ]
    out.append("x floor: median / pin.aba (plant; the 3D plant: on its own model) or / "
               "pin.computeAllTerms (the rest); x Pink: "
               "median / pink_solve_ik_daqp")  # fmt: skip
    for key, value in report["ratios_of_medians"].items():
        out.append(f"ratio {key.replace('/', ' / ')} (medians): {value:.2f}")
    if "plant_real_time_factor" in report:
        ps = report["benchmarks"]["plant_step"]
        out.append(
            f"plant: {report['plant_real_time_factor']:.1f}x real time at dt = "
            f"{1e3 * ps['dt']:g} ms; max sub-steps per step {ps['max_substeps']}"
        )
    if "closed_loop_real_time_factor" in report:
        out.append(
            f"closed loop (exp1, controller + RK4 plant): "
            f"{report['closed_loop_real_time_factor']:.1f}x real time"
        )
    if "runner_real_time_factor" in report:
        out.append(
            f"the runner (exp1, with sensor and per-tick log): "
            f"{report['runner_real_time_factor']:.1f}x real time"
        )
    if "closed_loop3d_real_time_factor_z1" in report:
        out.append(
            f"closed loop 3D (z1, Controller + Plant3D): "
            f"{report['closed_loop3d_real_time_factor_z1']:.1f}x real time"
        )
    for name in report.get("skipped", {}):
        out.append(f"skipped {name}: not installed (pip install -e '.[bench]')")
    out.append("")
    out.extend(f"{name}: {b['description']}" for name, b in report["benchmarks"].items())
    return "\n".join(out)


def write_json(report: dict, path: str | os.PathLike) -> None:
    """Write ``report`` to ``path`` atomically (a temporary file, then a rename).

    Args:
        report: a report of :func:`make_report`.
        path: the JSON file; its folder must exist.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(report, fh, indent=2)
            fh.write("\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
