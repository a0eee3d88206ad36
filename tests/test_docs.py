"""The documentation in the repository: present, linked, self-contained, and its examples run."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import run_controller

from twmm_wbc import Controller, State, load_robot
from twmm_wbc.control.registry import ARM_TASKS, BALANCERS

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_architecture_doc_exists_and_the_readme_links_it():
    assert (DOCS / "architecture.md").is_file()
    readme = (ROOT / "README.md").read_text()
    assert "docs/architecture.md" in readme
    for name in ("conventions.md", "paper-notes.md", "experiments.md"):
        assert (DOCS / name).is_file(), name


def test_no_tracked_file_cites_the_internal_design_brief():
    """Users do not have the developers' design brief: nothing shipped may point to it."""
    brief = "DESIGN" + ".md"
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()  # fmt: skip
    citing = [f for f in files if f.endswith((".py", ".md", ".toml", ".txt", ".urdf"))
              and brief in (ROOT / f).read_text(errors="replace")]  # fmt: skip
    assert citing == []


def test_the_worked_examples_of_the_architecture_doc_run(robot, table4):
    """The balancer and the arm task of docs/architecture.md sections 7-8, as written there,
    register, build by name, and balance the robot for 1 s."""
    blocks = _python_blocks((DOCS / "architecture.md").read_text())
    examples = [b for b in blocks if "register_" in b]
    assert len(examples) == 2
    import sys
    import types

    try:
        for i, code in enumerate(examples):
            module = types.ModuleType(f"doc_example_{i}")  # dataclasses look their module up
            sys.modules[module.__name__] = module
            exec(compile(code, "docs/architecture.md", "exec"), module.__dict__)
        for options in ({"balancer": "damped-pd"}, {"arm_task": "sway"}):
            ctrl = Controller(load_robot(), sagittal=True, **options)
            st = State.planar(q0=0.01, q=table4, dq=np.zeros(3))
            plant = run_controller(robot, ctrl, st, 1000)
            assert not ctrl.fallen and abs(plant.state.q0) < 0.1, options
        assert abs(plant.state.q[0] - table4[0]) > 0.01  # the sway task moved joint 1
    finally:
        for i in range(len(examples)):
            sys.modules.pop(f"doc_example_{i}", None)
        for registry, name in ((BALANCERS, "damped-pd"), (ARM_TASKS, "sway")):
            if name in registry:
                registry.unregister(name)


@pytest.mark.parametrize("doc", ["README.md", "docs/architecture.md"])
def test_documented_part_names_are_registered(doc):
    text = (ROOT / doc).read_text()
    for name in re.findall(r'balancer="([a-z-]+)"', text):
        assert name in BALANCERS or name in ("my-pd", "damped-pd"), name
    for name in re.findall(r'arm_task="([a-z-]+)"', text):
        assert name in ARM_TASKS or name == "sway", name


def test_the_scenario_ranges_page_is_the_range_table():
    from twmm_wbc.sim.scenario.ranges import range_table

    page = (DOCS / "scenario-ranges.md").read_text()
    assert range_table().rstrip() in page
    assert "docs/scenario-ranges.md" in (ROOT / "README.md").read_text()


def test_the_readme_starts_with_two_independent_commands():
    """The main job and the tests each make their own venv, so the second is as fresh as the
    first (one did not reuse the other's)."""
    block = (ROOT / "README.md").read_text().split("```sh\n", 1)[1].split("```", 1)[0]
    commands = [line for line in block.splitlines() if line and not line.startswith("#")]
    assert len(commands) == 2
    venvs = [re.search(r"python -m venv (\S+) ", c).group(1) for c in commands]
    assert venvs[0] != venvs[1]
    assert "twmm run exp1" in commands[0] and "python -m pytest -q" in commands[1]
    for cmd, venv in zip(commands, venvs, strict=True):
        assert f". {venv}/bin/activate" in cmd
    # the main job installs only what it needs; the tests add the test extra
    assert "pip install -e . " in commands[0] and "[test]" not in commands[0]
    assert "pip install -e '.[test]'" in commands[1]
    assert "python -m pytest -q -m slow" in block  # how to run the deselected slow tests


README_BLOCKS = _python_blocks((ROOT / "README.md").read_text())


def test_the_readme_has_its_python_examples():
    """The block pattern finds the README's examples (a changed fence would test nothing)."""
    assert len(README_BLOCKS) >= 5
    assert any("register_balancer" in b for b in README_BLOCKS)


def _run_readme_block(index: int) -> dict:
    """Run the README's python block ``index`` in a module of its own; its namespace."""
    import sys
    import types

    module = types.ModuleType(f"readme_block_{index}")  # dataclasses look their module up
    sys.modules[module.__name__] = module
    try:
        exec(compile(README_BLOCKS[index], f"README.md, python block {index}", "exec"),
             module.__dict__)  # fmt: skip
    finally:
        sys.modules.pop(module.__name__, None)
    return module.__dict__


#: the planner example of "Calling it from a planner": its printed figures are checked below
PLANNER_BLOCK = next(i for i, b in enumerate(README_BLOCKS) if "reach.command(" in b)


@pytest.mark.parametrize("index", [i for i in range(len(README_BLOCKS)) if i != PLANNER_BLOCK])
def test_every_readme_python_block_runs_as_written(index, capsys):
    """Each ```python block of the README, exactly as printed, runs in a namespace of its own
    (nothing defined by an earlier block): a snippet that uses a name it does not define
    fails here. The parts a block registers are unregistered after it."""
    from twmm_wbc.control import registry

    registries = [getattr(registry, n) for n in ("ARM_TASKS", "BALANCERS", "ESTIMATORS",
                                                 "PITCH_MODELS")]  # fmt: skip
    before = [set(r.names()) for r in registries]
    try:
        _run_readme_block(index)
    finally:
        for reg, names in zip(registries, before, strict=True):
            for name in set(reg.names()) - names:
                reg.unregister(name)
    capsys.readouterr()  # what the examples print is for the reader


def test_the_planner_example_prints_what_the_readme_says(capsys):
    """ "Calling it from a planner" as written: the waypoints are driven (the last within the
    follower's stop radius), the end effector is on its target and the CoG on its planned
    target, and the line it prints is the one the README quotes."""
    ns = _run_readme_block(PLANNER_BLOCK)
    printed = capsys.readouterr().out.strip()
    assert ns["follow"].done and ns["follow"].distance < 0.01
    assert ns["ee"] < 5e-3 and ns["cog"] < 1e-3
    readme = (ROOT / "README.md").read_text()
    quoted = readme.split(README_BLOCKS[PLANNER_BLOCK], 1)[1].split("It prints `", 1)[1]
    assert printed == quoted.split("`", 1)[0]
