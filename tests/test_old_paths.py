"""The module paths before 0.3.0 (twmm_wbc/old_paths.py): each imports as the new module, the
same object, and warns once naming the new path; pickles by either path load the same class."""

from __future__ import annotations

import importlib
import pickle
import sys
import warnings
from pathlib import Path

import pytest

import twmm_wbc
from twmm_wbc.old_paths import FOLDED, MOVED, OldPathFinder

ROOT = Path(__file__).resolve().parent.parent


def _source(module: str) -> Path:
    """The file a module name of the package lives in (``twmm_wbc.sim.x``: ``sim/x.py``)."""
    parts = module.split(".")
    folder = ROOT / "sim" if parts[:2] == ["twmm_wbc", "sim"] else ROOT / "twmm_wbc"
    rest = parts[2:] if folder.name == "sim" else parts[1:]
    return folder.joinpath(*rest).with_suffix(".py")


def _fresh_import(old: str) -> tuple[object, list[warnings.WarningMessage]]:
    """Import ``old`` as if for the first time (its old name dropped from sys.modules)."""
    sys.modules.pop(old, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(old)
    return module, [w for w in caught if issubclass(w.category, DeprecationWarning)]


def test_the_finder_is_installed_once_by_the_package():
    assert sum(isinstance(f, OldPathFinder) for f in sys.meta_path) == 1
    twmm_wbc.old_paths.install()
    assert sum(isinstance(f, OldPathFinder) for f in sys.meta_path) == 1


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_path_is_the_new_module_and_warns_naming_it(old):
    new = MOVED[old]
    module, caught = _fresh_import(old)
    assert module is importlib.import_module(new)
    assert module.__name__ == new and module.__spec__.name == new  # the new module untouched
    assert len(caught) == 1, [str(w.message) for w in caught]
    message = str(caught[0].message)
    assert message.startswith(f"{old} is deprecated") and f"import {new}" in message
    assert caught[0].filename == __file__  # the line that imported the old path


@pytest.mark.parametrize("old", sorted(set(MOVED) - {"twmm_wbc.spatial_controller"}))
def test_every_old_module_file_is_gone_and_its_new_one_is_there(old):
    assert not _source(old).exists(), f"{old} is in the map but its file is still there"
    assert _source(MOVED[old]).is_file(), MOVED[old]


def test_the_old_path_warns_only_on_its_first_import():
    _fresh_import("twmm_wbc.sim.plant3d")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        import twmm_wbc.sim.plant3d as again
        from twmm_wbc.sim import plant3d
    from twmm_wbc.sim.plant import exact

    assert plant3d is exact and again is exact


def test_a_name_from_an_old_path_is_the_new_class():
    _fresh_import("twmm_wbc.spatial_model")
    from twmm_wbc.robot.robot import Robot
    from twmm_wbc.spatial_model import Robot as Old

    assert Old is Robot is twmm_wbc.Robot


def test_the_old_controller_module_keeps_its_names():
    module, _ = _fresh_import("twmm_wbc.spatial_controller")
    from twmm_wbc.control.config import SPATIAL_PAYLOAD_RLS, STATION_KEEPING
    from twmm_wbc.robot.sagittal import sagittal_dynamics

    assert module.SPATIAL_PAYLOAD_RLS is SPATIAL_PAYLOAD_RLS
    assert module.STATION_KEEPING is STATION_KEEPING
    assert module.sagittal_dynamics is sagittal_dynamics
    assert module.SpatialWholeBodyController.__name__ == "SpatialWholeBodyController"


def test_a_pickle_by_the_old_path_loads_the_new_class_and_pickles_by_the_new_path():
    from twmm_wbc.sim.plant.exact import Plant3D

    old = b"ctwmm_wbc.sim.plant3d\nPlant3D\n."  # protocol 0: a global by module and name
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        assert pickle.loads(old) is Plant3D
    assert b"twmm_wbc.sim.plant.exact" in pickle.dumps(Plant3D, protocol=0)
    assert b"plant3d" not in pickle.dumps(Plant3D, protocol=0)


@pytest.mark.parametrize("package", sorted(FOLDED))
def test_a_subpackage_named_as_an_old_module_serves_its_names_warning(package):
    new = importlib.import_module(FOLDED[package])
    names = [n for n in getattr(new, "__all__", dir(new)) if not n.startswith("_")]
    assert names
    pkg = importlib.import_module(package)
    for name in names:
        with pytest.warns(DeprecationWarning, match=rf"{package}\.{name} is deprecated"):
            value = getattr(pkg, name)
        assert value is getattr(new, name)
    with pytest.raises(AttributeError, match="no_such_name"):
        pkg.no_such_name  # noqa: B018


def test_a_folded_name_by_from_import_warns_at_the_importing_line():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        from twmm_wbc.sim.plant import Plant
    from twmm_wbc.sim.plant.sagittal import Plant as New

    assert Plant is New
    (w,) = caught
    assert str(w.message).startswith("twmm_wbc.sim.plant.Plant is deprecated")
    assert "import twmm_wbc.sim.plant.sagittal.Plant" in str(w.message)
    assert w.category is DeprecationWarning and w.filename == __file__


def test_a_submodule_of_a_folded_package_is_not_taken_for_an_old_name():
    """``from twmm_wbc.sim.plant import exact`` imports the submodule: the fallback must not
    answer a submodule's name from the old module (it would hide the submodule)."""
    pkg = importlib.import_module("twmm_wbc.sim.scenario")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        from twmm_wbc.sim.scenario import ranges

    assert ranges is importlib.import_module("twmm_wbc.sim.scenario.ranges")
    assert pkg.ranges is ranges


def test_the_changelog_table_is_the_map():
    """CHANGELOG.md's migration table is MOVED and FOLDED, row for row (tools/relayout.py
    table writes it; rerun it when the map changes)."""
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    start = text.index("<!-- migration table:")
    block = text[start : text.index("<!-- end of the migration table -->", start)]
    rows = [
        tuple(line.split("`")[1::2][:2])
        for line in block.splitlines()
        if line.startswith("| `") and "(file)" not in line  # the data files' rows follow
    ]
    assert rows == [*MOVED.items(), *FOLDED.items()]
