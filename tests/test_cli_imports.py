"""The ``twmm`` command line's modules import in one direction: no module of ``sim/cli``
imports (at the top or inside a function) a module that imports it back, directly or
through others (issue 20: ``run.py <-> run3d.py`` and ``model.py <-> model3d.py`` went away with
``run3d.py`` and ``model3d.py``: one run job and one ``twmm model`` for every robot)."""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

SIM = Path(__file__).resolve().parent.parent / "sim"
PACKAGE = "twmm_wbc.sim"


def _module_name(path: Path) -> str:
    parts = path.relative_to(SIM).with_suffix("").parts
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join((PACKAGE, *parts))


def _is_module(name: str) -> bool:
    rel = Path(*name.split(".")[2:]) if name != PACKAGE else Path()
    return (SIM / rel).with_suffix(".py").is_file() or (SIM / rel / "__init__.py").is_file()


def imports_of(path: Path) -> set[str]:
    """The modules of ``twmm_wbc.sim`` that the file at ``path`` imports, anywhere in it
    (relative imports resolved; ``from . import x`` is the module x when there is one)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith(PACKAGE))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith(PACKAGE):
                continue
            subs = [f"{target}.{a.name}" for a in node.names if _is_module(f"{target}.{a.name}")]
            found.update(subs or [target])
    found.discard(name)
    return {m for m in found if _is_module(m)}


@functools.cache
def import_graph() -> dict[str, set[str]]:
    """Every module of ``sim/`` -> the modules of ``sim/`` it imports."""
    return {_module_name(p): imports_of(p) for p in sorted(SIM.rglob("*.py"))}


def reaches(graph: dict[str, set[str]], start: str, goal: str) -> list[str] | None:
    """A chain of imports from ``start`` to ``goal`` (None: there is none)."""
    seen, stack = {start}, [[start]]
    while stack:
        chain = stack.pop()
        for nxt in sorted(graph.get(chain[-1], ())):
            if nxt == goal:
                return [*chain, nxt]
            if nxt not in seen:
                seen.add(nxt)
                stack.append([*chain, nxt])
    return None


def test_the_graph_sees_the_imports_it_must():
    """The walker finds top-level and function-level, absolute and relative imports (a
    check that could not see them would pass on any code)."""
    g = import_graph()
    assert f"{PACKAGE}.cli.compare" in g[f"{PACKAGE}.cli.app"]  # from . import bench, compare, ...
    assert f"{PACKAGE}.scenario.parse" in g[f"{PACKAGE}.cli.run"]  # from ..scenario.parse import
    assert f"{PACKAGE}.view.viewer" in g[f"{PACKAGE}.cli.run"]  # inside job()
    assert reaches(g, f"{PACKAGE}.cli.app", f"{PACKAGE}.cli.execute") is not None


@pytest.mark.parametrize("module", sorted(m for m in import_graph() if ".cli" in m))
def test_no_cli_module_is_imported_back(module):
    g = import_graph()
    back = [chain for dep in sorted(g[module]) if (chain := reaches(g, dep, module))]
    assert not back, f"{module} imports {back[0][0]}, which imports it back: {' -> '.join(back[0])}"
