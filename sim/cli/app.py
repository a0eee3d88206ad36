"""The ``twmm`` entry point: the parser with one sub-parser per :data:`COMMANDS` entry.

Exit status: 0 on success, 2 for a usage error or bad input (any
:class:`~twmm_wbc.errors.TwmmInputError`, e.g. a missing or malformed URDF, an output that
cannot be written, a write that fails on a full disk, stdout among them), 130 when interrupted
(Ctrl-C), 128 + the signal's number when stopped by SIGTERM or SIGHUP, 141 (128 + SIGPIPE, what
a shell reports for a program a pipe stopped) when the reader of stdout or stderr goes away
(``twmm model --json | head -1``), without a message. The other errors print one line
``twmm: error: ...`` (``twmm: interrupted; ...``) on stderr and no traceback. Every command
checks its outputs before it starts and writes them atomically, so a failure, an interruption
or a stop leaves no half-written output (SIGKILL cannot be caught: it may leave a hidden
staging folder ``.<out>.XXXX``).
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import os
import select
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

from twmm_wbc.control.registry import load_plugins
from twmm_wbc.errors import TwmmInputError

from ..run.logio import write_reason, writing
from . import bench, compare, model, run, sweep

PROG = "twmm"

#: The exit status when the reader of stdout (or stderr) has gone: 128 + SIGPIPE, as a shell
#: reports a program that SIGPIPE stopped (``yes | head -1``).
EXIT_BROKEN_PIPE = 128 + 13

#: The errors of a write that found no room or no writable disk: one line, exit status 2.
DISK_ERRORS = frozenset(
    getattr(errno, name) for name in ("ENOSPC", "EDQUOT", "EROFS", "EFBIG") if hasattr(errno, name)
)


class UsageError(Exception):
    """A command-line usage error (raised by the parser instead of exiting)."""


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised like Ctrl-C so that what was begun is removed.

    Args:
        signum: the signal's number.
    """

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_stopped(signum: int, frame) -> None:
    raise Stopped(signum)


@contextlib.contextmanager
def _stop_signals_raise() -> Iterator[None]:
    """While inside, SIGTERM and SIGHUP raise :class:`Stopped` (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    names = [n for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n)]
    old = {n: signal.signal(getattr(signal, n), _raise_stopped) for n in names}
    try:
        yield
    finally:
        for n, handler in old.items():
            signal.signal(getattr(signal, n), handler)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that raises :class:`UsageError` instead of printing usage and exiting."""

    def error(self, message: str):
        raise UsageError(f"{message} (see '{self.prog} --help')")


@dataclass(frozen=True)
class Command:
    """One ``twmm`` subcommand: its name, one-line help (``twmm --help``), a function that adds
    its options to its parser and one that runs it and returns the exit status."""

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


#: The subcommands, one module of this package each; add one by appending here.
COMMANDS: list[Command] = [
    Command("model", "print the robot's parameters, CoG and static-equilibrium pitch",
            model.add_arguments, model.run),
    Command("run", "run a scenario (a built-in, listed by its --help, or FILE.toml): CSV, JSON, "
            "figure",
            run.add_arguments, run.run),
    Command("compare",
            "run a scenario with several controllers / CoG solvers; table and overlay plot",
            compare.add_arguments, compare.run),
    Command("bench", "time the controller, the plant and their Pinocchio floor",
            bench.add_arguments, bench.run),
    Command("sweep", "run a scenario over a grid / Monte Carlo of its keys on Dask: "
            "Parquet rows, report", sweep.add_arguments, sweep.run),
]  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The ``twmm`` argument parser with one sub-parser per entry of :data:`COMMANDS`."""
    from twmm_wbc import __version__

    parser = _Parser(
        prog=PROG,
        description="twmm-wbc: whole-body control of a two-wheeled mobile manipulator.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for cmd in COMMANDS:
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.help)
        cmd.add_arguments(p)
        p.set_defaults(_run=cmd.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``twmm``: parse the arguments, run the subcommand, report an input error.

    Args:
        argv: the arguments after the program name (None: ``sys.argv[1:]``).

    Returns:
        The exit status: the subcommand's (0 on success), 0 for ``--help`` / ``--version``, 2
        for a usage error or a :class:`~twmm_wbc.errors.TwmmInputError` (a write error of an
        output among them), reported as one line ``twmm: error: ...`` on stderr, 130 for
        Ctrl-C (one line ``twmm: interrupted; ...``), 128 + its number for SIGTERM / SIGHUP.
    """
    given = sys.argv[1:] if argv is None else list(argv)
    with _stop_signals_raise(), _named_streams():
        try:
            return _main(given)
        except BrokenPipeError:
            if not _reader_gone():
                raise  # a socket's, not the reader's of our output
            _silence(sys.stdout, sys.stderr)
            return EXIT_BROKEN_PIPE


class _NamedStream:
    """``sys.stdout`` / ``sys.stderr`` whose write errors name the stream (``<stdout>``), so
    that a full disk behind a redirection is reported like any output file."""

    def __init__(self, stream, name: str):
        self._stream = stream
        self._name = name

    def write(self, text: str) -> int:
        with writing(self._name):
            return self._stream.write(text)

    def flush(self) -> None:
        with writing(self._name):
            self._stream.flush()

    def __getattr__(self, attr: str):
        return getattr(self._stream, attr)


@contextlib.contextmanager
def _named_streams() -> Iterator[None]:
    """While inside, the write errors of stdout and stderr name them (:class:`_NamedStream`)."""
    old = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = _NamedStream(old[0], "<stdout>"), _NamedStream(old[1], "<stderr>")
    try:
        yield
    finally:
        sys.stdout, sys.stderr = old


def _fd(stream) -> int | None:
    """The file descriptor of ``stream`` (None: it has none, e.g. a test's capture in
    memory)."""
    try:
        return stream.fileno()
    except (AttributeError, OSError, ValueError):
        return None


def _reader_gone() -> bool:
    """Whether stdout or stderr is a pipe (or socket) whose reading end has been closed."""
    poll = select.poll()
    fds = {fd for fd in (_fd(sys.stdout), _fd(sys.stderr)) if fd is not None}
    for fd in fds:
        poll.register(fd, select.POLLOUT)
    return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poll.poll(0))


def _silence(*streams) -> None:
    """Point the file descriptors of ``streams`` at the null device: the interpreter's flush
    at exit, and any later write, then have nowhere to fail."""
    null = os.open(os.devnull, os.O_WRONLY)
    for stream in streams:
        fd = _fd(stream)
        if fd is not None:
            os.dup2(null, fd)
    os.close(null)


def _error(message: str) -> None:
    """Print ``twmm: error: <message>`` on one line of stderr (if stderr can take it)."""
    msg = " ".join(message.split())  # one line
    try:
        print(f"{PROG}: error: {msg}", file=sys.stderr, flush=True)
    except OSError:  # stderr itself is full or gone: the exit status still says it
        _silence(sys.stderr)


def _main(given: list[str]) -> int:
    """:func:`main` once the signals and streams are set up: the command, its errors."""
    try:
        status = _run_command(given)
        sys.stdout.flush()  # a write error of the last lines is reported here, not at exit
        return status
    except (UsageError, TwmmInputError) as exc:
        _error(str(exc))
        return 2
    except BrokenPipeError:
        raise  # main: the reader of stdout may have gone
    except OSError as exc:  # a full disk under a file that names no option, or under stdout
        if exc.errno not in DISK_ERRORS or exc.filename is None:
            raise
        if exc.filename == "<stdout>":
            _silence(sys.stdout)
        _error(f"cannot write {exc.filename}: {write_reason(exc)}")
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C, or Stopped: the command has removed what it
        return _interrupted(exc)  # had begun to write (or its detail() says what it kept)


def _run_command(given: list[str]) -> int:
    """Parse the arguments ``given`` and run their subcommand; the exit status (``--help``:
    0). The subcommand finds the command line as given in ``args.command_line`` (run.json
    records it)."""
    try:
        load_plugins()  # parts other packages register (entry points twmm_wbc.plugins)
        parser = build_parser()
        args = parser.parse_args(model.join_negative_values(given))
        if args.command is None:
            names = ", ".join(c.name for c in COMMANDS)
            raise UsageError(f"missing command; choose one of: {names} (see 'twmm --help')")
        args.command_line = [PROG, *given]
        return int(args._run(args))
    except SystemExit as exc:  # --help / --version
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 2)


def _interrupted(exc: KeyboardInterrupt) -> int:
    """Say on one line that Ctrl-C (or SIGTERM / SIGHUP: a ``signum`` attribute) ended the
    command, and what it left (an exception's ``detail()``; else nothing); the exit status."""
    signum = getattr(exc, "signum", None)
    what = "interrupted" if signum is None else f"stopped by {signal.Signals(signum).name}"
    detail = exc.detail() if callable(getattr(exc, "detail", None)) else "nothing was written"
    print(f"{PROG}: {what}; {detail}", file=sys.stderr)
    return 130 if signum is None else 128 + signum
