"""The fused RK4 of the 3D plant's hot path is the generic nonholonomic RK4 on the same
dynamics: same states (to rounding) with friction, several sub-steps and every arm."""

from __future__ import annotations

import numpy as np
import pytest
from spatial_helpers import ROBOTS, arm_posture, spatial_robot

from twmm_wbc.errors import PlantError
from twmm_wbc.sim.plant.exact_dynamics import SpatialDynamics
from twmm_wbc.sim.plant.exact_stepper import FusedRK4
from twmm_wbc.sim.plant.nonholonomic_rk4 import NonholonomicRK4


def _pair(name: str, substeps: int):
    r = spatial_robot(name)
    dyn = SpatialDynamics(r, arm_damping=0.03, wheel_damping=0.02)
    angular = np.arange(1, r.n)
    fused = FusedRK4(dyn, angular, substeps, 0.05)
    plain = NonholonomicRK4(r.nc, dyn.D, r.R, r.W, angular, substeps, 0.05)
    rng = np.random.default_rng(6)
    c = np.concatenate(([0.1, -0.2, 0.5, 0.05, 0.3, -0.2], arm_posture(r)))
    nu = rng.uniform(-1, 1, r.n)
    for rk in (fused, plain):
        rk.c[:], rk.nu[:] = c, nu
        rk.moved()
    return r, dyn, fused, plain, rng


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("substeps", [1, 3])
def test_fused_equals_generic(name, substeps):
    r, dyn, fused, plain, rng = _pair(name, substeps)
    nu_start = fused.nu.copy()
    t_f = t_p = 0.0
    for _ in range(100):
        tau0 = rng.uniform(-1, 1, r.n)
        fused.tau0[:] = tau0
        plain.tau0[:] = tau0
        t_f = fused.advance_free(t_f, 1e-3)
        t_p = plain.advance(dyn.free_acceleration, t_p, 1e-3)
        assert fused.last_substeps == plain.last_substeps
    assert t_f == t_p
    assert fused.c == pytest.approx(plain.c, abs=1e-12)
    assert fused.nu == pytest.approx(plain.nu, abs=1e-12)
    assert fused.c_start == pytest.approx(plain.c_start, abs=1e-12)
    assert fused.first_accel == pytest.approx(plain.first_accel, abs=1e-10)
    assert np.abs(fused.nu - nu_start).max() > 1e-3  # it moved


def test_fused_step_that_is_not_finite_keeps_the_state():
    fused = _pair("paper", 2)[2]
    c, nu = fused.c.copy(), fused.nu.copy()
    fused.tau0[:] = 1e308
    with pytest.raises(PlantError, match="not finite"):
        fused.advance_free(0.0, 1e-3)
    assert np.array_equal(fused.c, c) and np.array_equal(fused.nu, nu)


def _same_step(a: FusedRK4, tau0: np.ndarray) -> None:
    """A step of ``a`` is a fresh stepper's from a's state."""
    b = _pair("z1", 1)[2]
    b.c[:], b.nu[:] = a.c, a.nu
    b.moved()
    a.tau0[:] = b.tau0[:] = tau0
    a.advance_free(0.0, 1e-3)
    b.advance_free(0.0, 1e-3)
    assert np.array_equal(a.c, b.c) and np.array_equal(a.nu, b.nu)


def test_a_step_after_the_state_moved_or_failed_starts_from_the_new_state():
    """A step reuses the Pinocchio q, v its previous step's last stage left only when nothing
    moved the state since: after a write (moved), a failed step or a step by the generic path
    it gives what a fresh stepper gives."""
    r, dyn, fused, _, rng = _pair("z1", 1)
    tau0 = rng.uniform(-1, 1, r.n)
    fused.tau0[:] = tau0
    fused.advance_free(0.0, 1e-3)
    _same_step(fused, tau0)  # reused q, v = recomputed ones
    fused.c[3] += 0.01  # moved from outside
    fused.moved()
    _same_step(fused, tau0)
    c, nu = fused.c.copy(), fused.nu.copy()
    fused.tau0[:] = 1e308
    with pytest.raises(PlantError, match="not finite"):
        fused.advance_free(0.0, 1e-3)
    assert np.array_equal(fused.c, c) and np.array_equal(fused.nu, nu)
    _same_step(fused, tau0)  # after the failure: from the kept state
    fused.tau0[:] = tau0
    fused.advance(dyn.free_acceleration, 0.0, 1e-3)
    _same_step(fused, tau0)
