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


#: The planar model's modules (the sagittal plant's model) and their old paths.
PLANAR_MODEL = ("twmm_wbc.sim.plant.sagittal_model", "twmm_wbc.sim.plant.sagittal_assembly",
                "twmm_wbc.robot.planar", "twmm_wbc.robot.planar_assembly",
                "twmm_wbc.robot.planar_chart", "twmm_wbc.robot.planar_model", "twmm_wbc.model",
                "twmm_wbc.assembly", "twmm_wbc.chart")  # fmt: skip
#: Where twmm_wbc/ may import it: the deprecation shims (module, function; None: anywhere).
PLANAR_SHIMS = {("twmm_wbc/old_paths.py", None), ("twmm_wbc/deprecated.py", None),
                ("twmm_wbc/robot/robot.py", "planar")}  # fmt: skip


def _imports(path: str) -> list[tuple[str, str | None]]:
    """Every module ``path`` imports (relative imports resolved), with the function the import
    statement is in (None: at module level)."""
    package = path.removesuffix(".py").replace("/", ".").split(".")[:-1]
    if path.endswith("__init__.py"):
        package = path.removesuffix("/__init__.py").replace("/", ".").split(".")
    found: list[tuple[str, str | None]] = []

    def visit(node: ast.AST, func: str | None) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                visit(child, child.name)
                continue
            if isinstance(child, ast.Import):
                found.extend((a.name, func) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = package[: len(package) - child.level + 1] if child.level else []
                module = ".".join([*base, *([child.module] if child.module else [])])
                found.append((module, func))
                found.extend((f"{module}.{a.name}", func) for a in child.names)
            visit(child, func)

    visit(ast.parse((ROOT / path).read_text(encoding="utf-8")), None)
    return found


def test_imports_are_resolved():
    mods = dict(_imports("twmm_wbc/robot/robot.py"))
    assert "twmm_wbc.robot.sagittal" in mods and "twmm_wbc.validation" in mods
    assert mods["twmm_wbc.sim.plant.sagittal_model"] == "planar"


def test_the_library_does_not_import_the_planar_model():
    """The planar model is the sagittal plant's (twmm_wbc/sim): no module of twmm_wbc/ imports
    it, or its old paths, but the deprecation shims (issue #20 item 1)."""
    bad = [
        (path, module)
        for path in SOURCES
        if path.startswith("twmm_wbc/")
        for module, func in _imports(path)
        if any(module == m or module.startswith(f"{m}.") for m in PLANAR_MODEL)
        and (path, None) not in PLANAR_SHIMS
        and (path, func) not in PLANAR_SHIMS
    ]
    assert bad == []
