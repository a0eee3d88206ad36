"""The example scripts: run as a user runs them, outputs where they say, no raw solver noise;
and the dependency ranges the install (and so the examples) rely on."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _example(name: str, monkeypatch):
    """Import an example script as a module (it is not a package), for this test only."""
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # dataclasses look the module up
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow  # exp1 four times through the script (20-60 s)
def test_compare_qp_wpi_quick_writes_into_its_out_folder(tmp_path):
    """--quick into --out: the table with the QP status column on stdout and in the folder,
    the PNG there, nothing in the current directory, and no raw UserWarning on stderr."""
    cwd, out = tmp_path / "cwd", tmp_path / "out"
    cwd.mkdir()
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "compare_qp_wpi.py"), "--quick", "--out", str(out)],
        cwd=cwd, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "UserWarning" not in proc.stderr and "site-packages" not in proc.stderr
    header = proc.stdout.splitlines()[0]
    assert "QP status" in header and "warnings" in header
    rows = [ln for ln in proc.stdout.splitlines() if ln.startswith(("shipped", "q1 <="))]
    assert len(rows) == 4
    assert all(ln.rstrip().endswith(" -") for ln in rows if " wpi " in ln)  # no QP, no status
    qp_rows = [ln for ln in rows if " wpi " not in ln]
    assert all("optimal" in ln for ln in qp_rows)
    assert not any("nan" in ln for ln in rows)  # every run's CoG error is measured (the QP's too)
    assert sorted(p.name for p in out.iterdir()) == ["compare_qp_wpi.png", "table.txt"]
    assert (out / "compare_qp_wpi.png").read_bytes()[:4] == b"\x89PNG"
    assert "QP status" in (out / "table.txt").read_text()
    assert list(cwd.iterdir()) == []
    again = subprocess.run(
        [sys.executable, str(EXAMPLES / "compare_qp_wpi.py"), "--quick", "--out", str(out)],
        cwd=cwd, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert again.returncode == 2 and "exists already" in again.stderr


def test_solver_warnings_are_counted_not_printed(capfd, monkeypatch):
    """What OSQP says through qpsolvers (``UserWarning: OSQP exited with status ...``) is
    recorded and counted per message, every time it is raised, and not printed."""
    example = _example("compare_qp_wpi", monkeypatch)
    with example.counted_warnings() as counts:
        for _ in range(3):
            warnings.warn("OSQP exited with status 'maximum iterations reached'", stacklevel=1)
        warnings.warn("OSQP exited with status 'primal infeasible'", stacklevel=1)
    assert counts == {
        "UserWarning: OSQP exited with status 'maximum iterations reached'": 3,
        "UserWarning: OSQP exited with status 'primal infeasible'": 1,
    }
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == ""
    assert example.status_text(example.Counter(optimal=5, clipped=2)) == "optimal 5 clipped 2"
    assert example.status_text(example.Counter()) == "-"


def _requirements() -> dict:
    """pyproject.toml's [project] dependencies, name -> Requirement."""
    from packaging.requirements import Requirement

    from twmm_wbc.tomlcompat import tomllib

    project = tomllib.loads((EXAMPLES.parent / "pyproject.toml").read_text())["project"]
    reqs = [Requirement(r) for r in project["dependencies"]]
    return {r.name: r for r in reqs}


def test_lockstep_dependencies_share_one_bounded_range():
    """example-robot-data-loaders pins example-robot-data to its own version: both take the
    same range, bounded above, so pip does not fetch a newer example-robot-data (131 MB) that
    no loaders release accepts and then backtrack. Offline: the installed metadata says who
    pins whom, and the installed versions satisfy the ranges."""
    from importlib.metadata import PackageNotFoundError, distribution

    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name

    ours = {canonicalize_name(k): v for k, v in _requirements().items()}
    pairs = []
    for name, req in ours.items():
        try:
            dist = distribution(name)
        except PackageNotFoundError:
            continue
        assert req.specifier.contains(dist.version, prereleases=True), (name, dist.version)
        for text in dist.requires or []:
            dep = Requirement(text)
            pinned = [s for s in dep.specifier if s.operator == "=="]
            if canonicalize_name(dep.name) in ours and pinned and dep.marker is None:
                pairs.append((name, canonicalize_name(dep.name), pinned[0].version))
    assert any(p[:2] == ("example-robot-data-loaders", "example-robot-data") for p in pairs)
    for pinner, pinned, version in pairs:
        a, b = ours[pinner].specifier, ours[pinned].specifier
        assert a == b, f"{pinner} pins {pinned} == {version}: give both the same range"
        assert any(s.operator in ("<", "<=", "~=", "==") for s in b), f"{pinned}: no upper bound"


@pytest.mark.slow  # six runs of exp1 and the grasp scenario (40 s and more)
def test_payload_estimation_example_shows_the_estimator_off_and_on(tmp_path):
    """The example's table: every run balanced; with the estimator the CoG x RMS of exp1 with
    an unknown payload is a fraction of the one without, and it saves the two figures."""
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "payload_estimation.py"), "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    rows = [ln.split() for ln in proc.stdout.splitlines() if ln.startswith("exp1 +")]
    assert len(rows) == 4 and all(r[-1] == "balanced" for r in rows)
    rms = {(r[2], r[4]): float(r[5]) for r in rows}  # (payload, estimator) -> CoG x RMS [mm]
    for payload in ("0.50", "1.00"):
        assert rms[(payload, "auto")] < 0.1 * rms[(payload, "none")]
    grasp = [ln for ln in proc.stdout.splitlines() if ln.startswith("grasp/release")]
    assert len(grasp) == 2 and all(ln.rstrip().endswith("balanced") for ln in grasp)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "grasp-release-auto.png", "grasp-release-none.png"]  # fmt: skip


def test_gym_scripted_policy_runs_through_gymnasium_make():
    """A short episode of the scripted policy on the Z1 through gymnasium.make: it stays up,
    prints the steps it took, a negative return and the final end-effector error, which is
    below the target's 7 cm move (the end effector followed it)."""
    pytest.importorskip("gymnasium")
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "gym_scripted_policy.py"), "--seconds", "1.2"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    m = re.fullmatch(r"twmm/Z1-v0: 60 steps \(1\.20 s\), return (\S+), final EE error (\S+) mm, "
                     r"event None", proc.stdout.strip())  # fmt: skip
    assert m, proc.stdout
    assert float(m.group(1)) < 0.0
    assert 0.0 < float(m.group(2)) < 30.0
