"""The test session's hooks (imported by tests/conftest.py): tests marked ``two_workers`` run
first, and the lines tests record with ``record_property("shown", line)`` (a study's figures)
are printed after the run, with pytest-xdist too."""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Move the tests marked ``two_workers`` to the front, the rest in their order.

    Such a test keeps two worker processes busy itself (the 501-point sweep on a 2-worker Dask
    LocalCluster): started first under ``-n 2``, the other tests fill in around it instead of
    one of them running alone at the end. A stable sort: serial runs keep their order otherwise.

    Args:
        config: the session's configuration (unused).
        items: the collected tests, reordered in place.
    """
    items.sort(key=lambda item: item.get_closest_marker("two_workers") is None)


def pytest_terminal_summary(terminalreporter) -> None:
    """Print the lines the tests recorded as ``shown`` properties, in a section of their own.

    A test's own prints (even with ``capsys.disabled()``) do not reach the terminal from a
    pytest-xdist worker; its recorded properties travel with its report.

    Args:
        terminalreporter: pytest's terminal reporter.
    """
    lines = [
        value
        for reports in terminalreporter.stats.values()
        for report in reports
        if getattr(report, "when", None) == "call"
        for name, value in getattr(report, "user_properties", ())
        if name == "shown"
    ]
    if lines:
        terminalreporter.section("figures the tests recorded")
        for line in lines:
            terminalreporter.write_line(line)
