"""Helpers of the command-line tests (tests/test_cli_*.py)."""

from __future__ import annotations

import contextlib


def error_line(capsys) -> str:
    """The one stderr line of a failed ``twmm`` call, checked: nothing on stdout, no traceback."""
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("twmm: error: ")
    assert "Traceback" not in err
    return lines[0]


def numeric_strings(obj, path: str = "", skip: tuple[str, ...] = ("versions", "git_commit")):
    """The key paths of the strings in a decoded JSON document that hold a number (``"0.2"``:
    a number written as a string); the keys in ``skip`` (version strings) are not searched."""
    found = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            if k not in skip:
                found += numeric_strings(v, f"{path}.{k}", skip)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            found += numeric_strings(v, f"{path}[{i}]", skip)
    elif isinstance(obj, str) and obj not in ("inf", "-inf"):
        try:
            float(obj)
        except ValueError:
            return []
        return [f"{path} = {obj!r}"]
    return found


def read_until(stream, needle: str, timeout: float) -> str:
    """The lines of ``stream`` (a subprocess's text pipe) up to the one holding ``needle``
    ('' when nothing comes for ``timeout`` [s], a hang guard, or at its end)."""
    import select

    seen = ""
    while True:
        ready, _, _ = select.select([stream], [], [], timeout)
        line = stream.readline() if ready else ""
        if not line:
            return ""
        seen += line
        if needle in line:
            return seen


@contextlib.contextmanager
def kept_live_view(cwd, scenario: str, timeout: float = 300.0):
    """Run ``twmm run SCENARIO --meshcat --wait inf --no-plot --out o`` in ``cwd`` until the
    run is done and the server kept; yields (the process, the kept page's URL, what it said).

    The caller ends it (:func:`interrupt`); a process still running when the block ends is
    killed.
    """
    import subprocess
    import sys
    from pathlib import Path

    twmm = Path(sys.executable).with_name("twmm")
    proc = subprocess.Popen([str(twmm), "run", scenario, "--meshcat", "--wait", "inf",
                             "--no-plot", "--out", "o"], cwd=cwd, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        said = read_until(proc.stderr, "meshcat: run done; serving", timeout=timeout)
        assert said, "no 'meshcat: run done; serving' line"
        url = said.strip().splitlines()[-1].split("serving ")[1].split(" - ")[0]
        yield proc, url, said
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def interrupt(proc, timeout: float = 60.0) -> tuple[str, str]:
    """Send SIGINT (Ctrl-C) to a ``twmm`` process and return its (stdout, stderr)."""
    import signal

    proc.send_signal(signal.SIGINT)
    return proc.communicate(timeout=timeout)
