"""What every ``twmm run`` shares, for every robot: the job a runner builds and its execution.

The run job (:func:`.run.job`, one for every robot) turns a loaded scenario and the command
line into a :class:`RunJob`: how to simulate it, what run.json, the figure,
the HTML and the summary line say. :func:`execute_run` does the rest the same way for every
robot: it checks every output location and makes its staging place before the simulation
starts, streams the trajectory into the staging folder as the run goes (memory stays flat
however long the run), and renames everything into place at the end; ``--meshcat`` streams the
run live (at real time; ``--fast``: as fast as it runs) from a meshcat server on 127.0.0.1
(``--meshcat-host``: another address), kept after the run until Ctrl-C when stdin is a
terminal, or ``--wait SECONDS``. A write error (a full disk, a folder that cannot be written)
is one line ``twmm: error: --out: cannot write ...``, exit status 2; Ctrl-C stops the run
(exit status 130). Either way nothing is left behind.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

from ..run.logio import Outputs, write_json, writing
from ..run.setup import config_record
from .common import Invocation, ProgressBar, check_file_out, check_out, default_out

__all__ = ["RealTimePacer", "RunJob", "check_meshcat_options", "config_record", "execute_run",
           "keep_serving", "live_tick", "meshcat_wait"]  # fmt: skip


@dataclasses.dataclass(frozen=True)
class RunJob:
    """What one ``twmm run`` does, planar or 3D, for :func:`execute_run`.

    Attributes:
        name: the scenario's name; duration: its simulated time [s] (the progress bar's).
        viewer: ``viewer(host)`` starts the live meshcat viewer listening on ``host``
            (``update(row)``, ``url``, ``alive()``, ``close()``).
        simulate: runs it: ``simulate(progress=, on_tick=, trajectory=)`` -> the result.
        record: the result's run.json; plot(result, path): its figure; html(result, path):
            its recorded meshcat animation; summary(result): its summary line.
        compile_time: how long compiling its kernels takes on a cold cache, for people
            (said when numba starts compiling them: :meth:`.common.ProgressBar.compiling`).
    """

    name: str
    duration: float
    viewer: Callable[[str], object]
    simulate: Callable[..., object]
    record: Callable[[object], dict]
    plot: Callable[[object, Path], None]
    html: Callable[[object, Path], None]
    summary: Callable[[object], str]
    compile_time: str


class RealTimePacer:
    """An ``on_tick`` that calls ``on_tick(row)`` and then waits until the wall clock has
    caught up with the row's simulated time ``row["t"]`` [s]: the run plays at real time
    (never faster; a run slower than real time is not slowed further).

    Args:
        on_tick: what to call each tick (e.g. a live viewer's update).
        clock: the wall clock [s]; sleep: how to wait [s] (replaceable in tests).
        slack: how far ahead [s] the run may get before it waits.
    """

    def __init__(self, on_tick: Callable[[dict], None],
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep, slack: float = 0.002):  # fmt: skip
        self.on_tick = on_tick
        self.clock = clock
        self.sleep = sleep
        self.slack = slack
        self._origin: float | None = None  # wall time of simulated t = 0

    def __call__(self, row: dict) -> None:
        self.on_tick(row)
        now = self.clock()
        if self._origin is None:
            self._origin = now - row["t"]
        ahead = row["t"] - (now - self._origin)
        if ahead > self.slack:
            self.sleep(ahead)


def _write_error(outs: Outputs, exc: OSError) -> TwmmInputError | None:
    """The one-line error of a write error in one of the outputs (None: not one of them)."""
    if exc.filename is None or outs.final_path(exc.filename) is None:
        return None
    return TwmmInputError(outs.describe(exc))


def live_tick(update: Callable[[dict], None], fast: bool) -> Callable[[dict], None]:
    """The run's ``on_tick`` with a live viewer: its ``update`` paced at real time by a
    :class:`RealTimePacer`, or as it is with ``fast`` (as fast as the run goes)."""
    return update if fast else RealTimePacer(update)


def check_meshcat_options(args: argparse.Namespace) -> None:
    """Refuse ``--fast``, ``--meshcat-host`` and ``--wait`` without ``--meshcat``, a bad host
    and a wait that is not a number of seconds >= 0.

    Raises:
        TwmmInputError: naming the option and what it needs.
    """
    from ..hosts import check_host

    wait, host = getattr(args, "wait", None), getattr(args, "meshcat_host", None)
    if not args.meshcat:
        needs = (
            (args.fast, "--fast: only --meshcat plays at real time"),
            (host is not None, "--meshcat-host: sets where the --meshcat server listens"),
            (wait is not None, "--wait: keeps the --meshcat server after the run"),
        )
        for given, what in needs:
            if given:
                raise TwmmInputError(f"{what}; give it with --meshcat")
        return
    if wait is not None and not wait >= 0.0:
        raise TwmmInputError(f"--wait: {wait:g} s; give seconds >= 0 (inf: until Ctrl-C)")
    if host is not None:
        check_host(host, "--meshcat-host")


def meshcat_wait(args: argparse.Namespace) -> float:
    """How long [s] the meshcat server stays after the run: ``--wait``, else until Ctrl-C
    (inf) when stdin is a terminal, else 0 (a script or a test never hangs)."""
    wait = getattr(args, "wait", None)
    if wait is not None:
        return wait
    return math.inf if sys.stdin is not None and sys.stdin.isatty() else 0.0


def keep_serving(live, seconds: float, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:  # fmt: skip
    """Keep the live viewer's server for ``seconds`` [s] (inf: until Ctrl-C), saying so on
    stderr; Ctrl-C (or SIGTERM) ends the wait, as does the server ending.

    Args:
        live: the viewer (``url``, ``alive()``). seconds: how long (0: not at all).
        clock, sleep: the clock [s] and how to wait [s] (replaceable in tests).
    """
    if not seconds > 0.0:
        return
    until = "press Ctrl-C to stop" if math.isinf(seconds) else (
        f"for {seconds:g} s (Ctrl-C stops it sooner)")  # fmt: skip
    print(f"meshcat: run done; serving {live.url} - {until}", file=sys.stderr, flush=True)
    end = clock() + seconds
    try:
        while live.alive():
            left = end - clock()
            if left <= 0.0:
                return
            sleep(min(0.5, left))
        print("meshcat: the server has ended", file=sys.stderr)
    except KeyboardInterrupt:  # the outputs are written: a stop, not an interruption
        print(file=sys.stderr)


def execute_run(args: argparse.Namespace, job: RunJob) -> int:
    """Check the outputs, run ``job`` and write trajectory.csv, run.json, the figure and the
    HTML atomically (staged, renamed at the end), with the live viewer and the progress bar;
    print the summary line; keep the live viewer's server as long as :func:`meshcat_wait`
    says; return 0.

    Raises:
        TwmmInputError: the live view's options without ``--meshcat`` or bad
            (:func:`check_meshcat_options`), an output that cannot be written (checked
            before the run; a write that fails), nothing left behind then.
    """
    from ..hosts import LOCALHOST

    check_meshcat_options(args)
    out = Path(args.out) if args.out else default_out(job.name)
    check_out(out)
    html = Path(args.html) if args.html else None
    if html is not None:
        check_file_out(html, "--html")
    started = Invocation.now(getattr(args, "command_line", None))
    live = None
    with Outputs() as outs:
        try:
            tmp = outs.folder(out, "--out", next_free=not args.out)
            html_tmp = outs.file(html, "--html") if html is not None else None
            on_tick = None
            if args.meshcat:
                live = job.viewer(getattr(args, "meshcat_host", None) or LOCALHOST)
                print(f"meshcat: {live.url}", file=sys.stderr)
                on_tick = live_tick(live.update, args.fast)
            bar = ProgressBar(job.name, job.duration)
            try:
                with bar.compiling(job.compile_time):
                    res = job.simulate(progress=bar, on_tick=on_tick,
                                       trajectory=tmp / "trajectory.csv")  # fmt: skip
            finally:
                bar.done()
            if not args.no_plot:
                with writing(tmp / "figure.png"):
                    job.plot(res, tmp / "figure.png")
            if html_tmp is not None:
                with writing(html_tmp):
                    job.html(res, html_tmp)
            write_json(tmp / "run.json", job.record(res) | started.record())  # the last one
            outs.commit()
            out = outs.final_folder(tmp)  # a default name another run took: the next free one
        except OSError as exc:
            error = _write_error(outs, exc)
            if error is None:
                raise
            raise error from None
        finally:
            if live is not None and not outs.done:
                live.close()
    print(f"{job.summary(res)} -> {out}", flush=True)
    if live is not None:
        try:
            keep_serving(live, meshcat_wait(args))
        finally:
            live.close()
    return 0
