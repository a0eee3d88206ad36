"""Shared fixtures: the paper's robot and its Table-4 posture."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import load_robot

TABLE4 = np.radians([-30.0, 88.0, 55.0])


@pytest.fixture(scope="session")
def robot():
    return load_robot()


@pytest.fixture
def table4():
    return TABLE4.copy()
