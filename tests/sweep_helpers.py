"""Helpers of the sweep tests: a sweep without Dask (the points run in the test's process)."""

from __future__ import annotations

from collections.abc import Callable


class FakeCluster:
    """What :func:`~twmm_wbc.sim.sweep.session.run_sweep` uses of a Cluster, without Dask: no
    client, no dashboard."""

    client = None
    dashboard = None

    def __enter__(self) -> FakeCluster:
        return self

    def __exit__(self, *exc) -> None:
        pass


def without_dask(monkeypatch, run_points: Callable) -> None:
    """Make ``run_sweep`` use a :class:`FakeCluster`, no warm-up, and ``run_points(client,
    points, on_row, name, progress=None)`` in place of Dask's."""
    from twmm_wbc.sim.sweep import session

    monkeypatch.setattr(session, "connect", lambda *a, **k: FakeCluster())
    monkeypatch.setattr(session, "warm_up_workers", lambda client: {})
    monkeypatch.setattr(session, "run_points", run_points)
