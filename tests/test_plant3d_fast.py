"""The 3D plant's fast paths equal their references bit for bit on random states."""

from __future__ import annotations

import numpy as np
import pytest
from spatial_helpers import ROBOTS, spatial_robot

from twmm_wbc.chart import _apply, _apply_nonzeros


@pytest.mark.parametrize("name", ROBOTS)
def test_apply_nonzeros_is_the_dense_product(name):
    ch = spatial_robot(name).chart
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = rng.normal(size=ch.n) * rng.choice([0.0, 1.0, 1e-300, 1e300], size=ch.n)
        dense, sparse, py = np.empty(ch.nv), np.empty(ch.nv), np.empty(ch.nv)
        _apply(ch.S, x, dense)
        _apply_nonzeros(ch.s_idx, ch.s_val, x, sparse)
        _apply_nonzeros.py_func(ch.s_idx, ch.s_val, x, py)
        assert np.array_equal(dense, sparse) and np.array_equal(sparse, py)
        assert np.array_equal(np.signbit(dense), np.signbit(sparse))
