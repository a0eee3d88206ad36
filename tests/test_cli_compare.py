"""``twmm compare`` end to end (issue 5 acceptance): table, plot, exit status 2."""

from __future__ import annotations

import pytest

from twmm_wbc.sim.cli import main

pytestmark = pytest.mark.slow


def test_bad_options_exit_2(tmp_path):
    assert main(["compare", "exp1", "--arm-task", "cog,mpc", "--out", str(tmp_path / "c")]) == 2
    assert main(["compare", "exp1", "--balancer", "pd,", "--qp-backend", "osqp",
                 "--out", str(tmp_path / "c")]) == 2  # fmt: skip
    assert not (tmp_path / "c").exists()


def test_compare_writes_table_and_plot(tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", "exp1", "--arm-task", "cog,cog-qp", "--out", str(out)]) == 0
    md = (out / "comparison.md").read_text()
    assert "backstepping/cog " in md and "backstepping/cog-qp" in md
    rows = (out / "comparison.csv").read_text().strip().splitlines()
    assert len(rows) == 3 and rows[0].startswith("run,")
    assert (out / "overlay.png").stat().st_size > 10_000
