"""The source layout (issue #20 item 5): every module says what it is, and a long one why."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: A module longer than this [lines] says why on its first line (``# Long file: ...``).
LONG = 400
SOURCES = sorted(
    p.relative_to(ROOT).as_posix()
    for folder in ("twmm_wbc", "sim")
    for p in (ROOT / folder).rglob("*.py")
)


def test_the_sources_are_found():
    assert "twmm_wbc/control/controller.py" in SOURCES and "sim/plant/sagittal.py" in SOURCES


@pytest.mark.parametrize("path", SOURCES)
def test_every_module_has_a_docstring(path):
    doc = ast.get_docstring(ast.parse((ROOT / path).read_text(encoding="utf-8")))
    assert doc and doc.strip(), f"{path}: no module docstring saying what the module is"


@pytest.mark.parametrize("path", SOURCES)
def test_a_long_module_says_why_on_its_first_line(path):
    lines = (ROOT / path).read_text(encoding="utf-8").splitlines()
    if len(lines) <= LONG:
        return
    first = lines[0]
    assert first.startswith("# Long file: ") and len(first) > len("# Long file: ") + 10, (
        f"{path}: {len(lines)} lines; split it along its seams or say why on line 1"
    )


def test_the_controller_is_split():
    assert len((ROOT / "twmm_wbc/control/controller.py").read_text().splitlines()) <= LONG


def test_no_module_is_a_spatial_or_3d_twin():
    """The library and the simulation name a module by what it is, the CLI and the bench
    included (no ``spatial_*`` or ``*3d`` module anywhere under twmm_wbc/ or sim/)."""
    twins = [
        p.relative_to(ROOT).as_posix()
        for folder in ("twmm_wbc", "sim")
        for p in (ROOT / folder).rglob("*.py")
        if p.stem.startswith("spatial_") or p.stem.endswith("3d")
    ]
    assert twins == []


def test_the_architecture_lists_every_module_once():
    """docs/architecture.md §2 has one row per module of twmm_wbc/ and sim/, and no other."""
    text = (ROOT / "docs/architecture.md").read_text(encoding="utf-8")
    layout = text[text.index("## 2. The layout") : text.index("## 3. ")]
    rows = [line.split("`")[1] for line in layout.splitlines() if line.startswith("| `")]
    assert sorted(rows) == SOURCES
    assert len(rows) == len(set(rows))
