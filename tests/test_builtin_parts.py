"""The built-in parts' registration (twmm_wbc/control/builtin_parts.py)."""

from __future__ import annotations

from twmm_wbc.control import builtin_parts
from twmm_wbc.control.registry import ARM_TASKS, BALANCERS, ESTIMATORS, PITCH_MODELS


def test_register_builtins_twice_changes_nothing():
    before = [tuple((n, reg.robots_of(n)) for n in reg)
              for reg in (BALANCERS, ARM_TASKS, PITCH_MODELS, ESTIMATORS)]  # fmt: skip
    builtin_parts.register_builtins()
    after = [tuple((n, reg.robots_of(n)) for n in reg)
             for reg in (BALANCERS, ARM_TASKS, PITCH_MODELS, ESTIMATORS)]  # fmt: skip
    assert after == before


def test_the_listed_modules_are_those_that_register_the_shipped_parts():
    """Each module of MODULES registers a part, and every shipped part comes from one."""
    registered = {
        reg.get(name, robot).__module__
        for reg in (BALANCERS, ARM_TASKS, PITCH_MODELS, ESTIMATORS)
        for name in reg
        for robot in reg.robots_of(name)
    }
    shipped = {m.removeprefix("twmm_wbc.control.") for m in registered if m.startswith("twmm_wbc.")}
    assert shipped == set(builtin_parts.MODULES)
    assert len(builtin_parts.MODULES) == len(set(builtin_parts.MODULES))
