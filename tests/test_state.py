"""The one state (twmm_wbc/robot/state.py): the planar view of a State driving straight is the old
planar state (PhysicalState, before 0.3.0) value for value, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.state import State, planar_names
from twmm_wbc.sim.run.runner import log_columns

RNG = np.random.default_rng(20)
R = 0.2  # the paper robot's wheel radius [m]


def _old_reduced(x, theta_w, q0, q, dx, dq0, dq, wheel_radius):
    """PhysicalState.reduced as it was (the oracle)."""
    del x
    return (np.concatenate(([theta_w, q0], q)),
            np.concatenate(([dx / wheel_radius, dq0], dq)))  # fmt: skip


def _old_as_dict(x, theta_w, q0, q, dx, dq0, dq):
    """PhysicalState.as_dict as it was (the oracle)."""
    out = {"x": x, "theta_w": theta_w, "q0": q0}
    out.update({f"q{i}": float(v) for i, v in enumerate(q, start=1)})
    out.update({"dx": dx, "dq0": dq0})
    out.update({f"dq{i}": float(v) for i, v in enumerate(dq, start=1)})
    return out


def _random_planar(n_arm: int = 3) -> dict:
    """Planar values over several magnitudes (rounding would show in the derived names)."""
    scale = 10.0 ** RNG.uniform(-6, 3, size=5)
    x, th, q0, dx, dq0 = RNG.uniform(-1, 1, size=5) * scale
    return dict(x=float(x), theta_w=float(th), q0=float(q0), q=RNG.uniform(-2, 2, n_arm),
                dx=float(dx), dq0=float(dq0), dq=RNG.uniform(-5, 5, n_arm))  # fmt: skip


def test_the_planar_state_drives_straight_and_reads_its_names_back_exactly():
    for _ in range(200):
        v = _random_planar()
        st = State.planar(**v)
        assert (st.y, st.psi, st.dpsi) == (0.0, 0.0, 0.0)
        assert st.theta_r == st.theta_l == v["theta_w"] and st.v == v["dx"]
        # the derived names are the given values to the bit (cos 0 = 1, (a + a) / 2 = a)
        assert st.theta_w == v["theta_w"] and st.dx == v["dx"] and st.dy == 0.0
        assert st.off_sagittal() is None


def test_reduced_and_from_reduced_are_the_old_planar_formulas():
    for n_arm in (0, 3, 7):
        for _ in range(50):
            v = _random_planar(n_arm)
            st = State.planar(**v)
            qr, vr = st.reduced(R)
            old_qr, old_vr = _old_reduced(**v, wheel_radius=R)
            assert np.array_equal(qr, old_qr) and np.array_equal(vr, old_vr)
            back = State.from_reduced(qr, vr, R)
            # the old from_reduced: x = R theta_w, dx = R dtheta_w
            assert back.planar_dict() == _old_as_dict(
                R * qr[0], qr[0], qr[1], qr[2:], R * vr[0], vr[1], vr[2:])  # fmt: skip
            b_qr, b_vr = back.reduced(R)
            assert np.array_equal(b_qr, qr) and np.allclose(b_vr, vr, rtol=1e-15, atol=0)
            assert back.q is not qr[2:] and back.n_arm == n_arm


def test_planar_names_and_dict_are_the_planar_logs_state_columns():
    v = _random_planar()
    st = State.planar(**v)
    names = ["x", "theta_w", "q0", "q1", "q2", "q3", "dx", "dq0", "dq1", "dq2", "dq3"]
    assert st.planar_names() == planar_names(3) == names
    assert list(st.planar_dict()) == names == log_columns(3)[1:12]
    assert st.planar_dict() == _old_as_dict(**v)
    assert planar_names(0) == ["x", "theta_w", "q0", "dx", "dq0"]


def test_trusted_planar_is_the_checked_constructor_without_the_checks():
    v = _random_planar()
    checked = State.planar(**v)
    q, dq = v["q"].copy(), v["dq"].copy()
    fast = State.trusted_planar(v["x"], v["theta_w"], v["q0"], q, v["dx"], v["dq0"], dq)
    assert type(fast) is State and fast.q is q and fast.dq is dq  # (taken, not copied)
    assert fast.__dict__.keys() == checked.__dict__.keys()
    assert np.array_equal(fast.chart(), checked.chart())
    assert np.array_equal(fast.rates(), checked.rates())


def test_from_planar_dict_rolls_and_names_what_is_unknown():
    st = State.from_planar_dict({"x": 0.4, "q2": 0.1}, 3, R)
    assert st.theta_w == 0.4 / R and list(st.q) == [0.0, 0.1, 0.0]
    st = State.from_planar_dict({"theta_w": 2.0, "dx": 0.3}, 3, R)
    assert st.x == R * 2.0 and st.v == 0.3
    assert State.from_planar_dict({}, 2, R).planar_dict() == dict.fromkeys(planar_names(2), 0.0)
    with pytest.raises(TwmmInputError, match=r"unknown state name\(s\) \['q4', 'y'\]; allowed"):
        State.from_planar_dict({"q4": 1.0, "y": 0.0}, 3, R)


@pytest.mark.parametrize(
    "field, value",
    [("theta_w", math.nan), ("dx", math.inf), ("x", "a"), ("q0", math.nan)],
)
def test_a_bad_planar_value_is_named_by_its_planar_name(field, value):
    with pytest.raises(TwmmInputError, match=rf"^{field}\b"):
        State.planar(**{field: value})


def test_a_state_off_the_sagittal_plane_names_its_field():
    base = State.planar(theta_w=1.0, q=np.zeros(3), dq=np.zeros(3))
    for name, expected in [("y", "y = 0.1 (must be 0)"), ("psi", "psi = 0.1 (must be 0)"),
                           ("dpsi", "dpsi = 0.1 (must be 0)")]:  # fmt: skip
        st = base.copy()
        setattr(st, name, 0.1)
        assert st.off_sagittal() == expected
    st = base.copy()
    st.theta_l = 1.0 + 1e-12
    assert st.off_sagittal().startswith("theta_l = 1.000000000001 (must equal theta_r = 1.0)")


def test_copy_owns_its_arm_arrays():
    st = State(x=1.0, y=2.0, psi=0.3, q=[0.1, 0.2], dq=[0.0, 1.0], v=0.5)
    c = st.copy()
    assert type(c) is State and c.q is not st.q and c.dq is not st.dq
    c.q[0] = 9.0
    assert st.q[0] == 0.1
    assert np.array_equal(c.rates(), st.rates()) and (c.x, c.y, c.psi) == (1.0, 2.0, 0.3)


def test_a_planar_arm_without_rates_is_at_rest():
    st = State.planar(q0=0.1, q=[0.1, 0.2, 0.3])
    assert st.dq.dtype == np.float64 and list(st.dq) == [0.0, 0.0, 0.0]
    assert State.planar().n_arm == 0 and State.planar().dq.shape == (0,)
    with pytest.raises(TwmmInputError, match="dq"):
        State.planar(q=[0.1, 0.2], dq=[0.0])
