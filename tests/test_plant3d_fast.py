"""The 3D plant's fast paths equal their references bit for bit on random states."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from spatial_helpers import ROBOTS, spatial_robot

from twmm_wbc.compiled.jit import kernel
from twmm_wbc.robot.reduction import _apply, _apply_nonzeros
from twmm_wbc.sim.plant import exact_stepper as st
from twmm_wbc.sim.plant.exact_dynamics import SpatialDynamics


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


def test_borrow_is_the_same_memory():
    @kernel
    def fill(a):
        b = st._borrow(a)
        row = b[1, :2]  # a view of the borrowed array writes into a
        row[0], row[1] = 1.5, -2.5
        return b.shape[0] * 10 + b.shape[1], b[1, 1]

    a = np.zeros((3, 4))
    assert fill(a) == (34, -2.5)
    assert a[1].tolist() == [1.5, -2.5, 0.0, 0.0] and a[[0, 2]].sum() == 0.0
    assert st._borrow(a) is a  # the plain-Python path


@pytest.mark.parametrize("name", ["z1", "panda"])
def test_fused_stage_compiled_equals_python(name, monkeypatch):
    """The compiled stage kernels (views through _borrow) write the same bits as their Python
    source on the same packed buffers."""
    r = spatial_robot(name)
    dyn = SpatialDynamics(r, arm_damping=0.03, wheel_damping=0.02)
    rk = st.FusedRK4(dyn, np.arange(1, r.n), 1, 0.05)
    rng = np.random.default_rng(11)
    rk.c[:] = rng.uniform(-0.5, 0.5, r.nc)
    rk.nu[:] = rng.uniform(-1, 1, r.n)
    rk.tau0[:] = rng.uniform(-1, 1, r.n)
    rk._hsteps[:] = (5e-4, 1e-3, 1e-3 / 6)
    kinds = (st.FIRST_KEEP, st.MIDDLE_HALF, st.MIDDLE_FULL, st.LAST, st.FIRST, st.LAST)
    m, d, ix, q, v = r.model, r.data, rk._ix, rk._q, rk._v
    start = rk._fb.copy()
    # compiled: the plant's path (q, v are views of the buffer, as in advance_free)
    st._begin(rk._fb, ix)
    runs = []
    for kind in kinds:
        M, h = pin.crba(m, d, q).copy(), pin.nonLinearEffects(m, d, q, v).copy()
        runs.append((M, h, st._fused_stage(M, h, rk._fb, ix, kind), rk._fb.copy()))
    # the Python source, unpacking in Python too (the compiled views are not for Python)
    monkeypatch.setattr(st, "_unpack", getattr(st._unpack, "py_func", st._unpack))
    py = start
    getattr(st._begin, "py_func", st._begin)(py, ix)
    for kind, (M, h, out, fb) in zip(kinds, runs, strict=True):
        out_py = getattr(st._fused_stage, "py_func", st._fused_stage)(M, h, py, ix, kind)
        assert out == out_py or (out != out and out_py != out_py)
        assert np.array_equal(fb, py)


def test_trusted_state_from_kept_views_is_the_same_copy():
    from twmm_wbc.robot.state import State

    rng = np.random.default_rng(5)
    c, nu = rng.normal(size=12), rng.normal(size=9)
    a = State.trusted(c, nu)
    b = State.trusted(c, nu, c[6:], nu[3:])
    assert a.__dict__.keys() == b.__dict__.keys()
    for k, v in a.__dict__.items():
        assert np.array_equal(v, b.__dict__[k]) and type(v) is type(b.__dict__[k])
    b.q[0] += 1.0
    b.dq[0] += 1.0
    assert b.q[0] != c[6] and b.dq[0] != nu[3]  # copies, not the views
    ref = State(*c[:6], c[6:], *nu[:3], nu[3:])
    assert all(np.array_equal(getattr(ref, k), v) for k, v in a.__dict__.items())
