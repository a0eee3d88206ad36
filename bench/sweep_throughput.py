"""Throughput of ``twmm sweep``: points per second with 1 and 2 Dask workers, and the
per-point overhead over the bare simulation.

Runs the same points (model-errors.toml's draws on exp1, at exp1's full 12 s unless
``--duration``) three ways after each process has compiled numba's kernels: in this process
one after another with :func:`run_scenario` alone (the bare simulation), on a LocalCluster of
one worker, and on one of two workers. Prints the points per second of each, the 2-worker
speed-up, and two overheads of the 1-worker sweep per point: over the bare run in this
process, and over the point's own time inside the worker (its ``run_time_s``: what is left
is Dask's task round trip and the row's way back). A benchmark, not a test: the numbers depend
on the machine and on what else runs on it (on a shared 2-core host, a lot).

    python bench/sweep_throughput.py [--points 16] [--duration 12]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import parse_scenario, tomllib
from twmm_wbc.sim.sweep.execute import connect, run_points, warm_up_workers
from twmm_wbc.sim.sweep.run_point import KEEP_ROWS, warm_up
from twmm_wbc.sim.sweep.spec import expand, parse_spec

SPEC = Path(__file__).resolve().parent.parent / "examples" / "sweeps" / "model-errors.toml"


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
        run_scenario(parse_scenario(p.scenario), keep_rows=KEEP_ROWS)
    return time.perf_counter() - t0


def on_dask(pts, workers: int) -> tuple[float, float]:
    """Wall time [s] of the points on a LocalCluster of ``workers`` (after its warm-up), and
    the sum of the points' times inside the workers [s]."""
    with connect(workers=workers) as c:
        warm_up_workers(c.client)
        rows: list[dict] = []
        t0 = time.perf_counter()
        run_points(c.client, pts, rows.append, "bench", progress=None)
        took = time.perf_counter() - t0
    assert len(rows) == len(pts) and all(r["status"] != "error" for r in rows)
    return took, sum(r["run_time_s"] for r in rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=16)
    ap.add_argument("--duration", type=float, default=None, help="[s] (default: exp1's)")
    args = ap.parse_args()
    pts = points(args.points, args.duration)
    t_bare = bare(pts)
    t1, inside = on_dask(pts, 1)
    t2, _ = on_dask(pts, 2)
    n = len(pts)
    print(f"{n} points of exp1 ({pts[0].scenario['duration']:g} s simulated each)")
    print(f"bare run_scenario, in-process: {n / t_bare:6.3f} points/s ({t_bare / n:.3f} s/pt)")
    print(f"sweep, 1 worker:               {n / t1:6.3f} points/s ({t1 / n:.3f} s/pt)")
    print(f"sweep, 2 workers:              {n / t2:6.3f} points/s ({t2 / n:.3f} s/pt)")
    print(f"2 workers / 1 worker:          {t1 / t2:6.2f} x")
    print(f"overhead per point, 1 worker vs bare in-process: {100 * (t1 - t_bare) / t_bare:+.1f} %")
    print(
        f"overhead per point beyond its run in the worker:  {100 * (t1 - inside) / inside:+.1f} %"
        f" ({1e3 * (t1 - inside) / n:.1f} ms/pt)"
    )


if __name__ == "__main__":
    main()
