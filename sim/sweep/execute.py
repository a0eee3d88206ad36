"""Running a sweep's points on Dask: a LocalCluster of worker processes, or a scheduler's.

Each point is one Dask task calling :func:`~.run_point.run_point` in the worker's own process
(no subprocess per run); each worker first runs :func:`~.run_point.warm_up`, so numba compiles
its kernels once per worker, not in a timed point. Rows arrive in the order points finish
(:func:`distributed.as_completed`) and go to ``on_row`` at once. A worker that dies mid-point
loses only its running tasks: Dask reschedules them on another worker, and a row is written
only when its point finished, so each point gives exactly one row. A task Dask gives up on
(``KilledWorker`` after repeated worker deaths) is an ``error`` row like any other failure.

A LocalCluster listens on 127.0.0.1 only: its scheduler, nannies and workers, and the
dashboard unless another host is asked for. Its worker processes ignore SIGINT (a preload,
:func:`dask_setup`): Ctrl-C in a terminal reaches the whole process group, and only the
process that runs the sweep is to act on it (it closes the cluster, quietly, see
:meth:`Cluster.__exit__`).
"""

from __future__ import annotations

import contextlib
import logging
import signal
import sys
import uuid
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any, TextIO

from ..hosts import LOCALHOST
from .run_point import error_text, run_point, warm_up
from .spec import Point

#: Dask settings of the LocalCluster's workers: the worker's statistical profiler off, its event
#: loop's tick and system monitor slowed, and the nanny's MALLOC_TRIM_THRESHOLD_ (glibc returning
#: memory at almost every free) unset, since each takes the GIL or time from a sweep's long
#: single-threaded task (docs/sweeps.md: what they cost, and the same settings for workers
#: started with ``dask worker``).
WORKER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
}
#: Dask settings of the LocalCluster's workers only: the preload that makes them ignore SIGINT
#: (:func:`dask_setup`; a worker the nanny restarts runs it too).
LOCAL_WORKER_CONFIG = {"distributed.worker.preload": [__name__]}
#: Where a LocalCluster's scheduler, nannies and workers listen, and its dashboard by default.


def scheduler_gone(record: logging.LogRecord) -> bool:
    """A log filter of a LocalCluster's worker: False (drop) for the worker's report that its
    heartbeat found no scheduler, with the traceback of the closed stream.

    After Ctrl-C the sweep's process closes the cluster; on a busy machine a worker's
    heartbeat can run after the scheduler has closed and before the worker is told to stop.
    The sweep's process sees a scheduler that dies for any other reason (its client loses the
    connection), so the workers' report of it says nothing new.
    """
    return not record.getMessage().startswith("Failed to communicate with scheduler")


def dask_setup(worker) -> None:
    """The preload of a LocalCluster's worker: ignore SIGINT (Ctrl-C), and leave out of its log
    the heartbeat's report of a closed scheduler (:func:`scheduler_gone`).

    Dask runs it in the worker process's main thread as the worker starts. Ctrl-C in a
    terminal signals the whole process group; the process that runs the sweep stops the
    workers, which otherwise would each print a KeyboardInterrupt traceback.

    Args:
        worker: the :class:`distributed.Worker` (unused).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    log = logging.getLogger("distributed.worker")
    if scheduler_gone not in log.filters:
        log.addFilter(scheduler_gone)


def bokeh_dashboard() -> bool:
    """Whether this process's Dask can serve the dashboard's pages (bokeh is installed, in a
    version Dask takes)."""
    try:
        import distributed.dashboard.scheduler  # noqa: F401  (imports bokeh, checks its version)
    except ImportError:
        return False
    return True


@contextlib.contextmanager
def _quiet_logs() -> Iterator[None]:
    """While inside, Dask's loggers in this process (scheduler, nannies) say nothing."""
    log = logging.getLogger("distributed")
    level = log.level
    log.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        log.setLevel(level)


@dataclass
class Cluster:
    """A Dask client and the LocalCluster it owns (None: an outside scheduler's).

    A context manager: leaving it closes the client and the LocalCluster.
    """

    client: Any
    local: Any = None

    @property
    def dashboard(self) -> str | None:
        """The Dask dashboard's address: for a LocalCluster the address its HTTP server is
        bound to (None when bokeh is missing: its pages would not be served); for an outside
        scheduler the link Dask gives (None when it serves no dashboard)."""
        from distributed.utils import format_dashboard_link

        if self.local is not None:
            server = self.local.scheduler.http_server
            if not bokeh_dashboard():
                return None
            host = server.address
            return format_dashboard_link(f"[{host}]" if ":" in host else host, server.port)
        try:
            services = self.client.scheduler_info().get("services", {})
        except Exception:  # an address is a courtesy, not a result
            return None
        return self.client.dashboard_link if "dashboard" in services else None

    def close(self, quiet: bool = False) -> None:
        """Close the client and the LocalCluster.

        Args:
            quiet: say nothing while closing (after Ctrl-C: the nannies would log the workers'
                running tasks being cut off).
        """
        with _quiet_logs() if quiet else contextlib.nullcontext():
            self.client.close()
            if self.local is not None:
                self.local.close()

    def __enter__(self) -> Cluster:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(quiet=exc_type is not None and issubclass(exc_type, KeyboardInterrupt))


def connect(scheduler: str | None = None, workers: int = 2, timeout: float = 30.0,
            dashboard_host: str = LOCALHOST) -> Cluster:  # fmt: skip
    """A client of the scheduler at ``scheduler``, or of a new LocalCluster of ``workers``
    processes with one thread each, :data:`WORKER_CONFIG` and :data:`LOCAL_WORKER_CONFIG`.

    Args:
        scheduler: an outside scheduler's address (None: a LocalCluster).
        workers: the LocalCluster's worker processes.
        timeout: how long to try to reach ``scheduler`` [s].
        dashboard_host: the interface the LocalCluster's dashboard listens on, on a free port
            (its scheduler and workers listen on :data:`~twmm_wbc.sim.hosts.LOCALHOST`
            whatever it is).

    Raises:
        OSError: the scheduler cannot be reached within ``timeout`` [s], or the dashboard
            cannot listen on ``dashboard_host``.
    """
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        return Cluster(Client(scheduler, timeout=timeout))
    with dask.config.set({**WORKER_CONFIG, **LOCAL_WORKER_CONFIG}):
        try:
            local = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                 host=LOCALHOST, dashboard_address=[(dashboard_host, 0)],
                                 silence_logs=40)  # fmt: skip
        except OSError:
            raise
        except Exception as exc:  # Dask wraps a failed listen in "Cluster failed to start"
            cause = exc.__cause__ or exc.__context__
            if isinstance(cause, OSError):
                raise cause from None
            raise
    try:
        return Cluster(Client(local), local)
    except BaseException:
        local.close()
        raise


def warm_up_workers(client) -> dict[str, float]:
    """Run :func:`warm_up` once on every worker now connected; worker -> its time [s]."""
    addresses = list(client.scheduler_info()["workers"])
    futures = {a: client.submit(warm_up, pure=False, workers=[a], allow_other_workers=False,
                                key=f"twmm-warm-up-{uuid.uuid4().hex}")
               for a in addresses}  # fmt: skip
    return {a: f.result() for a, f in futures.items()}


def error_row(point: Point, exc: BaseException) -> dict:
    """The row of a point whose task failed outside :func:`run_point` (a worker killed too
    often, a result that could not be sent)."""
    return {"point": point.index, "seed": point.seed, **point.params, "status": "error",
            "error": error_text(exc)}  # fmt: skip


def run_points(client, points: Iterable[Point], on_row: Callable[[dict], None], name: str,
               progress: TextIO | None = sys.stderr) -> int:  # fmt: skip
    """Run the points on ``client``'s workers; call ``on_row(row)`` as each finishes.

    Args:
        client: a :class:`distributed.Client`.
        points: the points to run; on_row: takes each row once, in the order they finish.
        name: the scenarios' name; progress: where tqdm's bar (with the time left) goes
            (None: no bar; a stream that is not a terminal shows none either).

    Returns:
        The number of rows given to ``on_row``.
    """
    from distributed import as_completed
    from tqdm import tqdm

    points = list(points)
    if not points:
        return 0
    token = uuid.uuid4().hex[:12]
    by_key = {f"twmm-point-{token}-{p.index}": p for p in points}
    futures = client.map(run_point, points, name=name, key=list(by_key), pure=False)
    bar = tqdm(total=len(points), desc=name, unit="pt", file=progress, smoothing=0.1,
               disable=progress is None or None)  # fmt: skip
    done = 0
    try:
        for future in as_completed(futures):
            point = by_key[future.key]
            if future.status == "finished":
                row = future.result()
            else:
                row = error_row(point, future.exception())
            on_row(row)
            done += 1
            bar.update(1)
            future.release()
    finally:
        bar.close()
        for f in futures:
            f.release()
    return done
