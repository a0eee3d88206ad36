"""A regular (non-editable) install works outside the checkout and ships
twmm_wbc/robot/data/twmm.urdf.

Offline and quick: the test makes a fresh venv without pip, lets it see this interpreter's
site-packages (pinocchio, numpy, pip, setuptools, ...) through a ``.pth`` file, builds and installs
a copy of the repository into it with ``pip install --no-deps --no-build-isolation --no-index``,
then runs ``twmm model`` and imports ``twmm_wbc`` from another directory.

A ``.pth`` file only adds the directories it lists to ``sys.path``; the ``.pth`` files inside
those directories (such as setuptools' finder of this checkout's editable install) are not run,
so the new venv imports its own installed copy of twmm_wbc — checked below by its path.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent

# Left out of the copy that gets built: VCS data, virtual environments, build outputs, caches.
_SKIP = {".git", "build", "dist", "__pycache__", ".pytest_cache", ".ruff_cache", "node_modules"}


def _ignore(directory: str, names: list[str]) -> set[str]:
    skip = set()
    for name in names:
        path = Path(directory) / name
        if (
            name in _SKIP
            or name.endswith(".egg-info")
            or name.startswith(".venv")
            or (path / "pyvenv.cfg").exists()
        ):
            skip.add(name)
    return skip


def _outer_site_dirs() -> list[str]:
    """This interpreter's site-packages and the sys.path entries below them (cmeel's prefix)."""
    paths = sysconfig.get_paths()
    roots = [Path(paths["purelib"]).resolve(), Path(paths["platlib"]).resolve()]
    dirs: list[str] = []
    for root in roots:
        if str(root) not in dirs:
            dirs.append(str(root))
    for entry in sys.path:
        p = Path(entry).resolve() if entry else None
        if p is None or not p.is_dir() or str(p) in dirs:
            continue
        if any(p.is_relative_to(root) for root in roots):
            dirs.append(str(p))
    return dirs


def _run(cmd: list[str], cwd: Path, env: dict, check: bool = True) -> subprocess.CompletedProcess:
    res = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert not check or res.returncode == 0, (
        f"{cmd} failed ({res.returncode}):\n--- stdout\n{res.stdout}\n--- stderr\n{res.stderr}"
    )
    return res


def test_non_editable_install_works_from_another_directory(tmp_path):
    if importlib.util.find_spec("setuptools.command.bdist_wheel") is None:
        pytest.skip(
            "building a wheel offline needs setuptools >= 70.1 in this environment "
            "(pip install -e '.[test]')"
        )
    src = tmp_path / "src"
    shutil.copytree(REPO, src, ignore=_ignore)  # builds write build/ and *.egg-info in-tree
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    bindir = venv / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / "python"
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    Path(site, "_outer_site_packages.pth").write_text("\n".join(_outer_site_dirs()) + "\n")

    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(PYTHONNOUSERSITE="1", PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    _run(
        [
            str(python),
            "-m",
            "pip",
            "install",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "--no-cache-dir",
            "--quiet",
            str(src),
        ],
        cwd=elsewhere,
        env=env,
    )

    res = _run([str(bindir / "twmm"), "model"], cwd=elsewhere, env=env)
    assert "11.35" in res.stdout

    code = (
        "import twmm_wbc, twmm_wbc.robot.description as m; print(m.default_urdf_path()); "
        "print(twmm_wbc.__file__)"
    )
    res = _run([str(python), "-c", code], cwd=elsewhere, env=env)
    urdf, init = (Path(line) for line in res.stdout.split())
    venv_root = venv.resolve()
    assert urdf.resolve().is_relative_to(venv_root), urdf
    assert urdf.name == "twmm.urdf" and urdf.is_file()
    assert init.resolve().is_relative_to(venv_root), init
    assert urdf.resolve() != (REPO / "twmm_wbc" / "robot" / "data" / "twmm.urdf").resolve(), urdf

    # Exactly one top-level import name: sim/ installs as twmm_wbc.sim.
    code = (
        "import importlib.metadata as md\n"
        "files = md.distribution('twmm-wbc').files\n"
        "tops = {f.parts[0] for f in files if not f.parts[0].startswith('..')\n"
        "        and not f.parts[0].endswith('.dist-info')}\n"
        "print(' '.join(sorted(tops)))\n"
        "import twmm_wbc.sim, twmm_wbc.sim.cli; print(twmm_wbc.sim.__file__)"
    )
    res = _run([str(python), "-c", code], cwd=elsewhere, env=env)
    tops, sim_init = res.stdout.split("\n")[:2]
    assert tops.split() == ["twmm_wbc"], tops
    assert Path(sim_init).resolve().is_relative_to(venv_root), sim_init
    res = _run([str(python), "-c", "import sim"], cwd=elsewhere, env=env, check=False)
    assert res.returncode != 0 and "No module named 'sim'" in res.stderr, res.stderr


MAIN_JOB = r"""
import sys
blocked = set(sys.argv[2].split(","))


class _Blocker:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in blocked:
            raise ImportError(f"{name} is not installed by pip install -e .")


sys.meta_path.insert(0, _Blocker())
from twmm_wbc.sim.cli import main

status = main(["run", "exp1", "--out", sys.argv[1]])
print("loaded:", sorted(blocked & {m.split(".")[0] for m in sys.modules}))
sys.exit(status)
"""


def _extra_only_modules() -> set[str]:
    """The import names of the packages only the optional extras install (test, sweep, bench):
    pytest, ruff, dask, pyarrow, the extra QP solvers, Pink (setuptools is left out: a venv
    has it, and the main job does not import it)."""
    from importlib.metadata import packages_distributions

    from packaging.requirements import Requirement

    from twmm_wbc.tomlcompat import tomllib

    def canonical(name: str) -> str:
        return name.lower().replace("_", "-")

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    main = {canonical(Requirement(r).name) for r in project["dependencies"]}
    extra = {canonical(Requirement(r).name) for rs in project["optional-dependencies"].values()
             for r in rs} - main - {"setuptools"}  # fmt: skip
    return {mod for mod, dists in packages_distributions().items()
            if mod.isidentifier() and not mod.startswith("_")
            and any(canonical(d) in extra for d in dists)}  # fmt: skip


def test_the_main_job_imports_no_package_of_an_extra(tmp_path):
    """``twmm run exp1`` (the README's main job, installed with ``pip install -e .``) runs and
    writes its figure, CSV and JSON with every package of the extras made unimportable."""
    blocked = _extra_only_modules()
    assert {"pytest", "dask", "pyarrow", "daqp"} <= blocked  # the extras are seen
    out = tmp_path / "exp1"
    res = _run([sys.executable, "-c", MAIN_JOB, str(out), ",".join(sorted(blocked))],
               cwd=tmp_path, env=dict(os.environ))  # fmt: skip
    assert "loaded: []" in res.stdout
    assert {p.name for p in out.iterdir()} == {"figure.png", "run.json", "trajectory.csv"}
