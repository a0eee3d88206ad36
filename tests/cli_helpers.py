"""Helpers of the command-line tests (tests/test_cli_*.py)."""

from __future__ import annotations


def error_line(capsys) -> str:
    """The one stderr line of a failed ``twmm`` call, checked: nothing on stdout, no traceback."""
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("twmm: error: ")
    assert "Traceback" not in err
    return lines[0]
