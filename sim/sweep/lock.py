"""An exclusive lock on a sweep's output folder, so that two sweeps never write into one.

The lock is :func:`fcntl.flock` on the file ``sweep.lock`` in the folder, which holds the pid of
the sweep that has it. The kernel releases it when the process ends, however it ends (a crash,
SIGKILL), so a lock left by a dead process is no lock: there is nothing stale to remove. The file
stays in the folder. A second sweep on the folder does not wait: it is refused at once
(:class:`OutInUse`).
"""

from __future__ import annotations

import os
from pathlib import Path

from twmm_wbc.errors import TwmmInputError

#: the lock file's name in a sweep's output folder
LOCK = "sweep.lock"


class OutInUse(TwmmInputError):
    """Another process holds the lock of the output folder.

    Args:
        folder: the output folder; pid: the holder's pid (None: it has not written it yet).
        option: the option that named the folder, for the message.
    """

    def __init__(self, folder: Path, pid: int | None, option: str = "--out"):
        who = f"pid {pid}" if pid is not None else "pid unknown"
        super().__init__(f"{option}: {folder} is in use by another sweep ({who})")
        self.folder, self.pid = folder, pid


def _pid(path: Path) -> int | None:
    """The pid written in the lock file (None if it has none yet or cannot be read)."""
    try:
        text = path.read_text(encoding="ascii", errors="replace").strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _try_lock(path: Path) -> int | None:
    """Open and lock ``path`` (created if missing); the open descriptor, or None when another
    process holds the lock. The descriptor is checked to be the file at ``path`` once locked:
    a lock taken on a file that was removed meanwhile is retried."""
    import fcntl

    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return None
        except BaseException:
            os.close(fd)
            raise
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)


def check_free(folder: Path, option: str = "--out") -> None:
    """Check that no sweep holds the lock of ``folder`` now (a folder without a lock file is
    free).

    Raises:
        OutInUse: another process holds it.
    """
    path = Path(folder) / LOCK
    if not path.is_file():
        return
    fd = _try_lock(path)
    if fd is None:
        raise OutInUse(Path(folder), _pid(path), option)
    os.close(fd)


class OutLock:
    """The lock of a sweep's output folder, held from :meth:`acquire` to :meth:`release`
    (also a context manager).

    Args:
        folder: the output folder (it must exist).
        option: the option that named it, for the message.
    """

    def __init__(self, folder: Path, option: str = "--out"):
        self.folder = Path(folder)
        self.option = option
        self._fd: int | None = None

    def acquire(self) -> OutLock:
        """Take the lock and write this process's pid into the lock file.

        Raises:
            OutInUse: another process holds it.
            OSError: the lock file cannot be created or written.
        """
        path = self.folder / LOCK
        fd = _try_lock(path)
        if fd is None:
            raise OutInUse(self.folder, _pid(path), self.option)
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        except BaseException:
            os.close(fd)
            raise
        self._fd = fd
        return self

    def release(self) -> None:
        """Release the lock (the file stays)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> OutLock:
        return self.acquire() if self._fd is None else self

    def __exit__(self, *exc) -> None:
        self.release()
