"""``twmm run`` end to end (issue 5 acceptance): outputs, metrics, exit status 2."""

from __future__ import annotations

import json

import pytest

from twmm_wbc.sim.cli import main
from twmm_wbc.sim.logio import read_csv
from twmm_wbc.sim.metrics import compute_metrics

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("name", ["exp1", "exp2", "exp3"])
def test_run_builtin_writes_outputs_and_metrics_match(tmp_path, capsys, name):
    out = tmp_path / name
    html = tmp_path / f"{name}.html"
    extra = ["--html", str(html)] if name == "exp1" else []
    assert main(["run", name, "--out", str(out), *extra]) == 0
    for f in ("trajectory.csv", "run.json", "figure.png"):
        assert (out / f).stat().st_size > 0
    if extra:
        assert "MeshCat.Viewer" in html.read_text()
    info = json.loads((out / "run.json").read_text())
    again = compute_metrics(read_csv(out / "trajectory.csv"))
    assert info["metrics"].keys() == again.keys()
    for key, value in again.items():
        if isinstance(value, float) and value != value:
            assert info["metrics"][key] is None, key  # null, never the string "nan"
        elif isinstance(value, float):
            assert info["metrics"][key] == pytest.approx(value, rel=1e-12), key
        else:
            assert info["metrics"][key] == value, key
    assert info["scenario"]["name"] == name and "pin" in info["versions"]
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith(f"{name}: balanced;") and "pitch max" in line


@pytest.mark.parametrize(
    "text, path",
    [
        ('duration = 5\n[controller]\nbalancr = "pd"\n', "scenario.controller"),
        ("duration = -5\n", "scenario.duration"),
        ('duration = 5\n[commands]\nq0 = { kind = "sine", amplitude = "big", unit = "deg", '
         "frequency = 0.1 }\n", "scenario.commands.q0.amplitude"),
    ],
)  # fmt: skip
def test_bad_scenario_exits_2_and_writes_nothing(tmp_path, capsys, text, path):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("twmm: error: ") and path in err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_bad_options_exit_2(tmp_path):
    assert main(["run", "exp1", "--balancer", "mpc", "--out", str(tmp_path / "o")]) == 2
    # a QP option without the QP arm task would silently do nothing: refused
    assert main(["run", "exp1", "--qp-backend", "osqp", "--out", str(tmp_path / "o")]) == 2
    assert main(["run", "exp2", "--no-qp-fast", "--out", str(tmp_path / "o")]) == 2
    (tmp_path / "taken").mkdir()
    assert main(["run", "exp1", "--out", str(tmp_path / "taken")]) == 2
    assert not (tmp_path / "o").exists()
