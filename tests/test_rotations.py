"""Rotations: the input forms, the log map against Pinocchio's, and slerp's rates."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from twmm_wbc.control.rotations import (
    as_rotation,
    exp_map,
    quaternion_matrix,
    rotation_log,
    rpy_matrix,
    slerp,
)
from twmm_wbc.errors import TwmmInputError


def test_the_log_map_is_pinocchios_up_to_pi():
    rng = np.random.default_rng(3)
    out = np.empty(3)
    for angle in (0.0, 1e-9, 1e-4, 0.5, 2.0, 3.0, math.pi - 1e-3, math.pi - 1e-7):
        for _ in range(5):
            u = rng.normal(size=3)
            phi = angle * u / np.linalg.norm(u)
            R = pin.exp3(phi)
            rotation_log(R, out)
            np.testing.assert_allclose(out, pin.log3(R), atol=1e-6)
            np.testing.assert_allclose(exp_map(out), R, atol=1e-9)


def test_quaternions_are_w_x_y_z_and_rpy_is_z_y_x():
    q = (math.cos(0.3), math.sin(0.3), 0.0, 0.0)  # 0.6 rad about x
    np.testing.assert_allclose(quaternion_matrix(q), pin.exp3(np.array([0.6, 0, 0])), atol=1e-12)
    rng = np.random.default_rng(4)
    for _ in range(10):
        R = pin.exp3(rng.normal(size=3))
        quat = pin.Quaternion(R)  # Pinocchio's coeffs() are (x, y, z, w)
        wxyz = np.roll(quat.coeffs(), 1)
        np.testing.assert_allclose(quaternion_matrix(wxyz), R, atol=1e-12)
        np.testing.assert_allclose(quaternion_matrix(3.0 * wxyz), R, atol=1e-12)  # normalized
    r, p, y = 0.2, -0.4, 1.1
    np.testing.assert_allclose(rpy_matrix(r, p, y), pin.rpy.rpyToMatrix(r, p, y), atol=1e-12)


def test_as_rotation_names_the_field():
    np.testing.assert_allclose(as_rotation("o", (2.0, 0, 0, 0)), np.eye(3))  # normalized
    for bad, needle in (((1, 2, 3), "quaternion"), (np.ones((3, 3)), "not a rotation"),
                        (-np.eye(3), "not a rotation"), ((0, 0, 0, 0), "zero"),
                        ((math.nan, 0, 0, 1), "finite"), ("x", "expected")):  # fmt: skip
        with pytest.raises(TwmmInputError, match=rf"^o: .*{needle}"):
            as_rotation("o", bad)


def test_slerp_blends_the_short_way_with_its_rates():
    R0 = pin.exp3(np.array([0.1, 0.2, -0.3]))
    R1 = pin.exp3(np.array([0.0, 0.0, 0.8])) @ R0
    R, w, a = slerp(R0, R1, 0.0, 2.0, 3.0)
    np.testing.assert_allclose(R, R0, atol=1e-12)
    np.testing.assert_allclose(w, (0.0, 0.0, 1.6), atol=1e-12)
    np.testing.assert_allclose(a, (0.0, 0.0, 2.4), atol=1e-12)
    R, _, _ = slerp(R0, R1, 0.5)
    np.testing.assert_allclose(R, pin.exp3(np.array([0.0, 0.0, 0.4])) @ R0, atol=1e-12)
    np.testing.assert_allclose(slerp(R0, R1, 1.0)[0], R1, atol=1e-12)
