"""The session hooks (tests/session_hooks.py; conftest.py imports them), each in a session of
its own: the tests marked ``two_workers`` are collected first, the others keep their order, and
the lines recorded as ``shown`` properties are printed after the run, from xdist's workers too."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest_plugins = ["pytester"]

HOOKS = (Path(__file__).resolve().parent / "session_hooks.py").read_text()

INNER = """
import pytest


def test_a():
    pass


@pytest.mark.two_workers
def test_b(record_property):
    record_property("shown", "figure of b: 42")


def test_c(record_property):
    record_property("other", "not shown")


@pytest.mark.two_workers
def test_d():
    pass
"""


@pytest.fixture
def inner(pytester: pytest.Pytester) -> pytest.Pytester:
    """A session folder with session_hooks.py as its conftest.py, and the four tests of INNER."""
    pytester.makeconftest(HOOKS)
    pytester.makeini("[pytest]\nmarkers =\n    two_workers: the marker of pyproject.toml\n")
    pytester.makepyfile(test_inner=INNER)
    return pytester


def test_the_two_workers_tests_are_collected_first_the_rest_in_order(inner):
    result = inner.runpytest("--collect-only", "-q")
    listed = [line.split("::")[1] for line in result.outlines if "::" in line]
    assert listed == ["test_b", "test_d", "test_a", "test_c"]


@pytest.mark.parametrize("workers", [[], ["-n", "2", "--dist", "loadgroup"]])
def test_shown_lines_are_printed_after_the_run(inner, workers):
    result = inner.runpytest_subprocess("-q", "-p", "no:cacheprovider", *workers)
    result.assert_outcomes(passed=4)
    out = result.outlines
    (head,) = [i for i, line in enumerate(out) if "figures the tests recorded" in line]
    assert out[head + 1] == "figure of b: 42"
    assert "not shown" not in result.stdout.str()  # only the "shown" properties
