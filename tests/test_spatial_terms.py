"""The 3D controller's tick terms are Robot's arm CoG and reduced dynamics."""

from __future__ import annotations

import numpy as np
import pytest
from spatial_helpers import random_state, spatial_robot

from twmm_wbc.robot.terms import SpatialTerms


@pytest.mark.parametrize("name", ["paper", "z1", "panda"])
def test_terms_equal_the_robots_queries(name):
    robot = spatial_robot(name)
    terms = SpatialTerms(robot)
    rng = np.random.default_rng(7)
    for _ in range(5):
        c, nu = random_state(robot, rng)
        terms.update(c, nu, True, ee=True)
        want = robot.arm_cog(c, nu)
        for key in ("pos", "vel", "J", "dJdq"):
            np.testing.assert_allclose(getattr(terms.cog, key), getattr(want, key), atol=1e-12)
        ee = robot.ee(c, nu)
        np.testing.assert_allclose(terms.ee_pos, ee.pose.translation, atol=1e-12)
        np.testing.assert_allclose(terms.ee_rot, ee.pose.rotation, atol=1e-12)
        np.testing.assert_allclose(terms.ee_J, ee.J, atol=1e-12)
        np.testing.assert_allclose(terms.ee_dJdq, ee.dJdq, atol=1e-12)
        M, h = robot.dynamics(c, nu)
        np.testing.assert_allclose(terms.M, M, atol=1e-12)
        np.testing.assert_allclose(terms.h, h, atol=1e-12)


@pytest.mark.parametrize("name", ["paper", "z1", "panda"])
def test_the_planar_chain_terms_equal_the_robots_queries(name):
    """The terms backend chosen once at build: the paper robot's arm (the pitch and three
    joints about y, in series) is a planar chain, whose CoG terms come from the Jacobian alone
    (no centerOfMass), equal to Robot.arm_cog to rounding at random states (turned,
    moving); the Z1 and the Panda are not (their terms are centerOfMass's)."""
    robot = spatial_robot(name)
    terms = SpatialTerms(robot)
    assert terms.planar_chain is (name == "paper")
    rng = np.random.default_rng(11)
    for _ in range(5):
        c, nu = random_state(robot, rng)
        terms.update(c, nu, False)
        want = robot.arm_cog(c, nu)
        assert np.abs(want.dJdq).max() > 1e-3  # (the drift is not trivially zero)
        for key in ("pos", "vel", "J", "dJdq"):
            np.testing.assert_allclose(getattr(terms.cog, key), getattr(want, key), atol=1e-12)
