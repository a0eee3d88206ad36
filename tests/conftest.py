"""Shared fixtures: the paper's robot and its Table-4 posture; the session's hooks are in
session_hooks.py."""

from __future__ import annotations

import numpy as np
import pytest
from session_hooks import pytest_collection_modifyitems, pytest_terminal_summary  # noqa: F401

from twmm_wbc import load_robot
from twmm_wbc.sim.plant.sagittal_model import sagittal_model

TABLE4 = np.radians([-30.0, 88.0, 55.0])


@pytest.fixture(scope="session")
def robot():
    return sagittal_model(load_robot())


@pytest.fixture
def table4():
    return TABLE4.copy()
