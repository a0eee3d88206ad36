"""Throughput of ``twmm sweep``: points per second with 1 and 2 Dask workers, and the
per-point overhead over the bare simulation.

Runs the same points (model-errors-today.toml's draws on exp1, at exp1's full 12 s unless
``--duration``) three ways after each process has compiled numba's kernels: in this process
one after another with :func:`run_scenario` alone (the bare simulation), on a LocalCluster of
one worker, and on one of two workers. Prints the points per second of each, the 2-worker
speed-up, and the overhead of the 1-worker sweep per point over the bare run (Dask's task
round trip, parsing the point's scenario, building its row). A benchmark, not a test: the
numbers depend on the machine and on what else runs on it.

    python bench/sweep_throughput.py [--points 16] [--duration 12]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from twmm_wbc.sim.experiments import run_scenario
from twmm_wbc.sim.scenario import parse_scenario, tomllib
from twmm_wbc.sim.sweep.execute import connect, run_points, warm_up_workers
from twmm_wbc.sim.sweep.run_point import warm_up
from twmm_wbc.sim.sweep.spec import expand, parse_spec

SPEC = Path(__file__).resolve().parent.parent / "examples" / "sweeps" / "model-errors-today.toml"


def points(n: int, duration: float | None):
    data = tomllib.loads(SPEC.read_text())
    data["base"] = "exp1"
    data["samples"] = max(1, -(-n // 3))
    if duration is not None:
        data["set"] = {"duration": duration}
    return list(expand(parse_spec(data)))[:n]


def bare(pts) -> float:
    """Wall time [s] of the points run by run_scenario alone, one after another."""
    warm_up()
    t0 = time.perf_counter()
    for p in pts:
        run_scenario(parse_scenario(p.scenario))
    return time.perf_counter() - t0


def on_dask(pts, workers: int) -> float:
    """Wall time [s] of the points on a LocalCluster of ``workers`` (after its warm-up)."""
    with connect(workers=workers) as c:
        warm_up_workers(c.client)
        rows: list[dict] = []
        t0 = time.perf_counter()
        run_points(c.client, pts, rows.append, "bench", progress=None)
        took = time.perf_counter() - t0
    assert len(rows) == len(pts) and all(r["status"] != "error" for r in rows)
    return took


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=16)
    ap.add_argument("--duration", type=float, default=None, help="[s] (default: exp1's)")
    args = ap.parse_args()
    pts = points(args.points, args.duration)
    t_bare = bare(pts)
    t1 = on_dask(pts, 1)
    t2 = on_dask(pts, 2)
    n = len(pts)
    print(f"{n} points of exp1 ({pts[0].scenario['duration']:g} s simulated each)")
    print(f"bare run_scenario, in-process: {n / t_bare:6.3f} points/s ({t_bare / n:.3f} s/pt)")
    print(f"sweep, 1 worker:               {n / t1:6.3f} points/s ({t1 / n:.3f} s/pt)")
    print(f"sweep, 2 workers:              {n / t2:6.3f} points/s ({t2 / n:.3f} s/pt)")
    print(f"2 workers / 1 worker:          {t1 / t2:6.2f} x")
    print(f"overhead per point (1 worker vs bare): {100 * (t1 - t_bare) / t_bare:+.1f} %")


if __name__ == "__main__":
    main()
