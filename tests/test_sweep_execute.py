"""Sweeps on Dask (sim/sweep/execute.py, run_point.py, table.py): error rows, determinism
with 1 and 2 workers, a worker killed mid-sweep, Parquet parts and resume, the LocalCluster's
listening sockets (127.0.0.1 only) and its dashboard, Ctrl-C in a row's callback. Short runs
(1-2 s simulated) on LocalClusters of worker processes."""

from __future__ import annotations

import logging
import os
import signal
import urllib.request

import psutil
import pyarrow as pa
import pytest

from twmm_wbc.sim.sweep import table
from twmm_wbc.sim.sweep.execute import connect, run_points, scheduler_gone, warm_up_workers
from twmm_wbc.sim.sweep.run_point import TIMING_COLUMNS, run_point
from twmm_wbc.sim.sweep.spec import expand, parse_spec

TIMING = [name for name, _ in TIMING_COLUMNS]


@pytest.fixture(scope="module")
def cluster():
    with connect(workers=2) as c:
        warm_up_workers(c.client)
        yield c


def mc_spec(samples: int = 4, duration: float = 1.0):
    return parse_spec({"base": "exp1", "seed": 5, "samples": samples,
                       "set": {"duration": duration},
                       "axes": [{"path": "controller.balancer", "values": ["backstepping", "pd"]},
                                {"path": "model_errors.l0", "uniform": [0.65, 1.35],
                                 "relative": True},
                                {"path": "plant.payload", "uniform": [0.0, 0.5]}]})  # fmt: skip


def run_all(client, spec) -> pa.Table:
    rows: list[dict] = []
    assert run_points(client, expand(spec), rows.append, "t", progress=None) == spec.size
    return table.to_table(rows, table.schema(spec)).sort_by("point")


def without_timing(t: pa.Table) -> list[dict]:
    return t.drop_columns(TIMING).to_pylist()


def test_a_run_that_raises_is_an_error_row_naming_the_exception(cluster):
    push = {"link": "body", "force": [1.0, 0.0], "start": 0.2, "duration": 0.1}
    axis = {"path": "disturbances[0].link", "values": ["body", "no-such-link"]}
    spec = parse_spec(
        {"base": "exp1", "set": {"duration": 0.5, "disturbances": [push]}, "axes": [axis]}
    )
    rows = run_all(cluster.client, spec).to_pylist()
    assert [r["status"] for r in rows] == ["balanced", "error"]
    assert rows[1]["error"] == ("ScenarioError: scenario.disturbances[0].link: unknown link "
                                "'no-such-link'")  # fmt: skip
    assert (
        rows[1]["pitch_err_max_deg"] is None and rows[1]["disturbances[0].link"] == "no-such-link"
    )
    assert rows[0]["error"] is None and rows[0]["rows"] == 501


def test_rows_are_the_same_with_one_and_two_workers(cluster):
    spec = mc_spec()
    two = run_all(cluster.client, spec)
    with connect(workers=1) as one_worker:
        one = run_all(one_worker.client, spec)
    assert len(set(two.column("worker").to_pylist())) == 2  # both workers took points
    # numba compiled in the warm-up, not in a point (a compile takes seconds)
    assert max(two.column("controller_first_ticks_ms").to_pylist()) < 500.0
    assert without_timing(one) == without_timing(two)
    assert two.column("point").to_pylist() == list(range(8))
    # and in-process, without Dask
    here = table.to_table([run_point(p, "t") for p in expand(spec)], table.schema(spec))
    assert without_timing(here) == without_timing(two)


def test_a_worker_killed_mid_sweep_loses_no_point_and_duplicates_none(cluster):
    spec = mc_spec(samples=6, duration=3.0)
    client = cluster.client
    rows: list[dict] = []
    killed = []

    def on_row(row):
        rows.append(row)
        if len(rows) == 2:  # kill the other worker, which has points assigned and running
            pids = client.run(os.getpid)
            victim = next(a for a, p in sorted(pids.items())
                          if not row["worker"].endswith(f":{p}"))  # fmt: skip
            in_flight = client.processing()[victim]
            assert in_flight, "the victim had no point to lose"
            os.kill(pids[victim], signal.SIGKILL)
            killed.append(pids[victim])

    assert run_points(client, expand(spec), on_row, "t", progress=None) == spec.size
    points = sorted(r["point"] for r in rows)
    assert points == list(range(spec.size))  # every point exactly once
    assert all(r["status"] != "error" for r in rows), [r["error"] for r in rows]
    assert killed and not any(r["worker"].endswith(f":{killed[0]}") for r in rows[2:])
    client.wait_for_workers(2, timeout=60)  # the nanny restarted it (for the next tests)
    warm_up_workers(client)
    handlers = client.run(lambda: int(signal.getsignal(signal.SIGINT)))
    assert set(handlers.values()) == {int(signal.SIG_IGN)}  # the new worker ran the preload
    again = run_all(client, spec)
    assert without_timing(again) == without_timing(
        table.to_table(rows, table.schema(spec)).sort_by("point")
    )


def test_parts_resume_and_consolidate(cluster, tmp_path):
    spec = mc_spec(samples=3)
    sch = table.schema(spec)
    points = list(expand(spec))
    writer = table.RowWriter(tmp_path, sch, every_rows=2)
    run_points(cluster.client, points[:3], writer.add, "t", progress=None)
    writer.flush()  # as an interrupted sweep leaves it: parts only
    assert len(list((tmp_path / "parts").glob("part-*.parquet"))) == 2
    done = table.done_points(tmp_path)
    assert done == {0, 1, 2}
    writer = table.RowWriter(tmp_path, sch)
    run_points(cluster.client, [p for p in points if p.index not in done], writer.add, "t",
               progress=None)  # fmt: skip
    writer.flush()
    merged, duplicates = table.consolidate(tmp_path, sch)
    assert duplicates == []
    assert not (tmp_path / "parts").exists()
    assert merged.column("point").to_pylist() == list(range(6))
    assert table.read_rows(tmp_path).column("point").to_pylist() == list(range(6))
    assert without_timing(merged) == without_timing(run_all(cluster.client, spec))


def listening(pids) -> set[tuple[str, int]]:
    """(address, port) of every TCP socket the processes ``pids`` listen on."""
    out = set()
    for pid in pids:
        proc = psutil.Process(pid)
        sockets = getattr(proc, "net_connections", None) or proc.connections  # psutil < 6
        for c in sockets(kind="inet"):
            if c.status == psutil.CONN_LISTEN:
                out.add((c.laddr.ip, c.laddr.port))
    return out


def port(address: str) -> int:
    return int(address.rsplit(":", 1)[1])


def test_the_local_cluster_listens_on_127_0_0_1_only_and_serves_its_dashboard(cluster):
    local, client = cluster.local, cluster.client
    workers = client.run(os.getpid)  # worker address -> the worker process's pid
    ours = {port(local.scheduler.address), local.scheduler.http_server.port}
    ours |= {port(n.address) for n in local.workers.values()}  # the nannies
    ours |= {port(a) for a in workers}
    here = {s for s in listening([os.getpid()]) if s[1] in ours}  # scheduler, nannies
    sockets = here | listening(workers.values())  # and all the workers listen on
    assert ours <= {p for _, p in sockets}
    assert {ip for ip, _ in sockets} == {"127.0.0.1"}, sorted(sockets)
    # the printed address is the one bound, and it serves the dashboard's status page
    link = cluster.dashboard
    assert link == f"http://127.0.0.1:{local.scheduler.http_server.port}/status"
    with urllib.request.urlopen(link, timeout=30) as page:
        assert page.status == 200
        assert "Dask" in page.read().decode("utf-8", "replace")


def test_without_bokeh_the_dashboard_is_not_advertised(cluster, monkeypatch):
    from twmm_wbc.sim.sweep import execute

    monkeypatch.setattr(execute, "bokeh_dashboard", lambda: False)
    assert cluster.dashboard is None


def test_another_dashboard_host_moves_the_dashboard_only():
    with connect(workers=1, dashboard_host="127.0.0.2") as c:  # a loopback address too
        dash = c.local.scheduler.http_server.port
        assert c.dashboard == f"http://127.0.0.2:{dash}/status"
        assert {ip for ip, p in listening([os.getpid()]) if p == dash} == {"127.0.0.2"}
        assert c.local.scheduler.address.startswith("tcp://127.0.0.1:")
        with urllib.request.urlopen(c.dashboard, timeout=30) as page:
            assert page.status == 200


def test_the_workers_ignore_sigint_and_ctrl_c_in_a_rows_callback_propagates(cluster):
    handlers = cluster.client.run(lambda: int(signal.getsignal(signal.SIGINT)))
    assert set(handlers.values()) == {int(signal.SIG_IGN)}
    spec = mc_spec(samples=1, duration=0.2)
    taken = []

    def on_row(row):
        taken.append(row["point"])
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_points(cluster.client, expand(spec), on_row, "t", progress=None)
    assert len(taken) == 1


def test_the_workers_drop_only_the_heartbeat_report_of_a_closed_scheduler(cluster):
    """After Ctrl-C on a busy machine a worker's heartbeat can find the scheduler closed; its
    report (an ERROR with the closed stream's traceback) is dropped, any other line is kept."""

    def record(msg: str) -> logging.LogRecord:
        return logging.LogRecord("distributed.worker", logging.ERROR, __file__, 1, msg, (), None)

    assert not scheduler_gone(record("Failed to communicate with scheduler during heartbeat."))
    assert scheduler_gone(record("Compute Failed"))
    assert scheduler_gone(record("Worker stream died during communication: tcp://127.0.0.1:1"))
    installed = cluster.client.run(
        lambda: [f.__name__ for f in logging.getLogger("distributed.worker").filters]
    )
    assert all(names.count("scheduler_gone") == 1 for names in installed.values()), installed
