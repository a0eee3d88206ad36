"""The lock of a sweep's output folder (sim/sweep/lock.py): one holder at a time, the second
refused naming the holder's pid, released when its process dies however it dies."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.sweep.lock import LOCK, OutInUse, OutLock, check_free

HOLD = """
import sys, time
from twmm_wbc.sim.sweep.lock import OutLock
OutLock(sys.argv[1]).acquire()
print("locked", flush=True)
time.sleep(600)
"""


def test_a_second_lock_on_a_folder_is_refused_naming_the_holder(tmp_path):
    with OutLock(tmp_path):
        assert (tmp_path / LOCK).read_text().strip() == str(os.getpid())
        with pytest.raises(OutInUse) as err:
            OutLock(tmp_path).acquire()
        assert isinstance(err.value, TwmmInputError) and err.value.pid == os.getpid()
        assert str(err.value) == (f"--out: {tmp_path} is in use by another sweep "
                                  f"(pid {os.getpid()})")  # fmt: skip
        with pytest.raises(OutInUse):
            check_free(tmp_path)
    check_free(tmp_path)  # released: free again
    OutLock(tmp_path).acquire().release()


def test_the_lock_of_a_killed_process_is_free_at_once(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(tmp_path)], stdout=subprocess.PIPE,
                            text=True)  # fmt: skip
    try:
        assert proc.stdout.readline().strip() == "locked"
        with pytest.raises(OutInUse) as err:
            OutLock(tmp_path).acquire()
        assert err.value.pid == proc.pid
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
        proc.stdout.close()
    assert (tmp_path / LOCK).is_file()  # the file stays, the lock does not
    with OutLock(tmp_path):
        assert (tmp_path / LOCK).read_text().strip() == str(os.getpid())


def test_a_folder_without_a_lock_file_is_free(tmp_path):
    check_free(tmp_path)
    assert not (tmp_path / LOCK).exists()  # checking creates nothing
