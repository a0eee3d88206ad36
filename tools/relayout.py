"""The 0.3.0 move of the flat modules into subpackages by layer (issue #20 item 5), as a script.

Run from a checkout of the flat layout, in two steps, each one commit:

    python tools/relayout.py move      # git mv every module of twmm_wbc/old_paths.py's map
    python tools/relayout.py rewrite   # every import and dotted / file path to the new names

and, whenever the map changes, ``python tools/relayout.py table``: CHANGELOG.md's migration
table (old module -> new module) written from the map, between its two marker lines
(``tests/test_old_paths.py`` checks that the table and the map agree).

``move`` only renames (so that git follows every file's history); ``rewrite`` then edits the
sources, tests, examples, bench scripts and docs: import statements are re-resolved (a relative
import stays relative, from the module's new package), dotted names ``twmm_wbc.x.y`` and
docstring references ``:mod:`.x``` are mapped by the longest old module prefix, and paths
``sim/x.py``, ``twmm_wbc/x.py``, ``robot/twmm.urdf`` follow. CHANGELOG.md keeps its history's
names. The map is :data:`twmm_wbc.old_paths.MOVED` (and ``FOLDED``): the one list.
"""

from __future__ import annotations

import ast
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("_old_paths", ROOT / "twmm_wbc" / "old_paths.py")
_old = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_old)
#: old module -> new module, for every file that moves (spatial_controller folds by hand)
FILES = {
    **{o: n for o, n in _old.MOVED.items() if o != "twmm_wbc.spatial_controller"},
    **_old.FOLDED,
}
#: old module -> new module, for names in text
NAMES = {**_old.MOVED, **_old.FOLDED}
DATA = {  # the robot's data folder, into the robot subpackage
    "robot/twmm.urdf": "twmm_wbc/robot/data/twmm.urdf",
    "robot/README.md": "twmm_wbc/robot/data/README.md",
    "robot/presets": "twmm_wbc/robot/data/presets",
}
SKIP = {"CHANGELOG.md", "twmm_wbc/old_paths.py", "tools/relayout.py"}


def path_of(module: str) -> Path:
    """The source file of a module name (``twmm_wbc.sim.x`` lives in ``sim/x.py``)."""
    parts = module.split(".")
    if parts[:2] == ["twmm_wbc", "sim"]:
        return Path("sim", *parts[2:]).with_suffix(".py")
    return Path("twmm_wbc", *parts[1:]).with_suffix(".py")


def module_of(path: Path) -> str:
    """The module name of a source file (inverse of :func:`path_of`; packages by __init__)."""
    parts = list(path.with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    if parts[0] == "sim":
        parts = ["twmm_wbc", *parts]
    return ".".join(parts)


def git(*args: str) -> None:
    subprocess.run(["git", "-C", str(ROOT), *args], check=True)


def move() -> None:
    """git mv every module of :data:`FILES` and the robot data; new packages get __init__."""
    for old in ("twmm_wbc.sim.plant", "twmm_wbc.sim.scenario"):  # a file becomes a folder
        git("mv", str(path_of(old)), str(path_of(old)) + ".moving")
    for old, new in sorted(FILES.items()):
        src = path_of(old)
        if old in _old.FOLDED:
            src = Path(str(src) + ".moving")
        dst = path_of(new)
        (ROOT / dst.parent).mkdir(parents=True, exist_ok=True)
        git("mv", str(src), str(dst))
    for src, dst in DATA.items():
        (ROOT / dst).parent.mkdir(parents=True, exist_ok=True)
        git("mv", src, dst)


def _resolve(package: str, level: int, module: str | None) -> str:
    base = package.split(".")
    base = base[: len(base) - level + 1] if level else []
    return ".".join(base + ([module] if module else []))


def _longest(name: str, table: dict[str, str] | set[str]) -> str | None:
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        head = ".".join(parts[:k])
        if head in table:
            return head
    return None


def _relative(package: str, target: str) -> str:
    """``target`` as a relative import from ``package`` (dots and the rest)."""
    p, t = package.split("."), target.split(".")
    common = 0
    while common < min(len(p), len(t)) and p[common] == t[common]:
        common += 1
    return "." * (len(p) - common + 1) + ".".join(t[common:])


class Rewriter:
    """Rewrites one file's text from its old module name to its new one."""

    def __init__(self, old_modules: set[str]):
        self.old_modules = old_modules  # every module name of the flat layout

    def new(self, name: str) -> str:
        """A dotted name with its longest old-module prefix mapped."""
        head = _longest(name, NAMES)
        return name if head is None else NAMES[head] + name[len(head) :]

    def dotted(self, text: str) -> str:
        text = re.sub(r"\btwmm_wbc(?:\.[A-Za-z_]\w*)+", lambda m: self.new(m.group(0)), text)
        text = re.sub(
            r"(?<![\w/.])((?:twmm_wbc|sim)/[\w/]+)\.py\b",
            lambda m: self._path(m.group(1)),
            text,
        )
        for src, dst in DATA.items():
            text = re.sub(r"(?<![\w/.])" + re.escape(src), dst, text)
        return text

    def _path(self, stem: str) -> str:
        name = module_of(Path(stem + ".py"))
        new = FILES.get(name)
        return stem + ".py" if new is None else path_of(new).as_posix()

    def python(self, text: str, old_name: str, new_name: str, is_pkg: bool) -> str:
        old_pkg = old_name if is_pkg else old_name.rsplit(".", 1)[0]
        new_pkg = new_name if is_pkg else new_name.rsplit(".", 1)[0]
        moved = old_name != new_name
        tree = ast.parse(text)
        lines = text.splitlines(keepends=True)
        offsets = [0]
        for line in lines:
            offsets.append(offsets[-1] + len(line))
        edits: list[tuple[int, int, str]] = []
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                rendered = self._import(node, old_pkg, new_pkg, moved)
                if rendered is not None:
                    start = offsets[node.lineno - 1] + node.col_offset
                    end = offsets[node.end_lineno - 1] + node.end_col_offset
                    indent = " " * node.col_offset
                    edits.append((start, end, ("\n" + indent).join(rendered)))
        spans = sorted((s, e) for s, e, _ in edits)
        out, pos = [], 0
        replaced = dict(((s, e), r) for s, e, r in edits)
        for s, e in spans:
            out.append(self._prose(text[pos:s], old_pkg, new_pkg, moved))
            out.append(replaced[(s, e)])
            pos = e
        out.append(self._prose(text[pos:], old_pkg, new_pkg, moved))
        return "".join(out)

    def _prose(self, text: str, old_pkg: str, new_pkg: str, moved: bool) -> str:
        text = self.dotted(text)

        def ref(m: re.Match) -> str:
            tilde, dots, rest = m.group(1), m.group(2), m.group(3)
            full = _resolve(old_pkg, len(dots), rest)
            head = _longest(full, self.old_modules)
            if head in (None, "twmm_wbc", "twmm_wbc.sim") or (not moved and head not in NAMES):
                return m.group(0)
            new = self.new(full)
            if new.startswith(new_pkg + "."):  # a module of the same package: relative
                new = new[len(new_pkg) :]
            return f"`{tilde}{new}`"

        return re.sub(r"`(~?)(\.+)([A-Za-z_]\w*(?:\.\w+)*)`", ref, text)

    def _import(self, node, old_pkg: str, new_pkg: str, moved: bool) -> list[str] | None:
        if isinstance(node, ast.Import):
            names = []
            changed = False
            for a in node.names:
                new = self.new(a.name) if a.name.startswith("twmm_wbc") else a.name
                changed |= new != a.name
                names.append(new + (f" as {a.asname}" if a.asname else ""))
            return [f"import {', '.join(names)}"] if changed else None
        target = _resolve(old_pkg, node.level, node.module)
        if not target.startswith("twmm_wbc"):
            return None
        groups: dict[str, list[str]] = {}
        changed = moved and node.level > 0
        for a in node.names:
            full = f"{target}.{a.name}"
            if full in NAMES:  # a module imported by name
                new = NAMES[full]
                parent, leaf = new.rsplit(".", 1)
                binding = a.asname or a.name
                item = leaf if leaf == binding else f"{leaf} as {binding}"
                changed = True
            else:
                parent = self.new(target)
                item = a.name + (f" as {a.asname}" if a.asname else "")
                changed |= parent != target
            groups.setdefault(parent, []).append(item)
        if not changed:
            return None
        out = []
        for parent, items in groups.items():
            where = _relative(new_pkg, parent) if node.level else parent
            out.append(f"from {where} import {', '.join(items)}")
        return out


def rewrite() -> None:
    """Every tracked source and text file to the new names (run after :func:`move`)."""
    back = {new: old for old, new in FILES.items()}
    tracked = subprocess.run(
        ["git", "-C", str(ROOT), "ls-files"], capture_output=True, text=True, check=True
    ).stdout.split()
    old_modules = set()
    for f in tracked:
        p = Path(f)
        if p.suffix == ".py" and p.parts[0] in ("twmm_wbc", "sim"):
            name = module_of(p)
            old_modules.add(back.get(name, name))
    rw = Rewriter(old_modules)
    for f in tracked:
        p = Path(f)
        if f in SKIP or p.suffix not in (".py", ".md", ".toml", ".txt", ".cfg", ""):
            continue
        if p.suffix == "" and f != ".ci/run":
            continue
        text = (ROOT / p).read_text(encoding="utf-8")
        if p.suffix == ".py" and p.parts[0] in ("twmm_wbc", "sim"):
            name = module_of(p)
            new = rw.python(text, back.get(name, name), name, p.name == "__init__.py")
        elif p.suffix == ".py":
            new = rw.python(text, "tests.x", "tests.x", False)
        else:
            new = rw.dotted(text)
        if new != text:
            (ROOT / p).write_text(new, encoding="utf-8")


#: the lines around CHANGELOG.md's migration table (written by :func:`table`)
TABLE_START = "<!-- migration table: written by `python tools/relayout.py table` from MOVED -->"
TABLE_END = "<!-- end of the migration table -->"


def table_lines() -> list[str]:
    """The migration table, one row per old module, in the map's order (then the folded ones)."""
    rows = ["| module before 0.3.0 | module in 0.3.0 |", "|---|---|"]
    rows += [f"| `{old}` | `{new}` |" for old, new in _old.MOVED.items()]
    rows += [
        f"| `{old}` | `{new}` (`{old}` is its subpackage now: the old names still resolve there) |"
        for old, new in _old.FOLDED.items()
    ]
    rows += [f"| `{src}` (file) | `{dst}` |" for src, dst in DATA.items()]
    return rows


def table() -> None:
    """Write :func:`table_lines` into CHANGELOG.md between :data:`TABLE_START` and
    :data:`TABLE_END` (both lines must be there already)."""
    path = ROOT / "CHANGELOG.md"
    text = path.read_text(encoding="utf-8")
    start = text.index(TABLE_START) + len(TABLE_START)
    end = text.index(TABLE_END)
    path.write_text(text[:start] + "\n" + "\n".join(table_lines()) + "\n" + text[end:])


if __name__ == "__main__":
    {"move": move, "rewrite": rewrite, "table": table}[sys.argv[1]]()
