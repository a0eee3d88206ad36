"""Small helpers several test files share."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import RobotDescriptionError, State
from twmm_wbc.sim.plant.sagittal_model import PlanarRobot


def random_state(rng: np.random.Generator, robot, scale: float = 1.0):
    """A reduced state (qr, vr) with angles uniform in +-scale [rad] and rates normal with
    standard deviation ``scale`` [rad/s]."""
    qr = rng.uniform(-1.0, 1.0, robot.n) * scale
    vr = rng.normal(size=robot.n) * scale
    return qr, vr


def assert_copy_has_its_own_limits(robot) -> None:
    """Limits written in place on ``robot.copy()`` (a tightened stop) leave ``robot``'s
    ``lower``, ``upper`` and ``velocity_limit`` as they were."""
    before = [a.copy() for a in (robot.lower, robot.upper, robot.velocity_limit)]
    new = robot.copy()
    new.lower[0], new.upper[-1], new.velocity_limit[0] = -0.1, 0.1, 0.5
    for a, b in zip((robot.lower, robot.upper, robot.velocity_limit), before, strict=True):
        np.testing.assert_array_equal(a, b)
    assert (new.lower[0], new.upper[-1], new.velocity_limit[0]) == (-0.1, 0.1, 0.5)


def run_controller(robot, ctrl, state: State, ticks: int):
    """Reset a plant and ``ctrl`` at ``state`` and run ``ticks`` closed-loop ticks with the
    default command; returns the plant."""
    from twmm_wbc.sim import Plant

    plant = Plant(robot)
    plant.reset(state)
    ctrl.reset(state)
    for _ in range(ticks):
        tau = ctrl.step(plant.state)
        plant.step(tau)
    return plant


def assert_urdf_refused(tmp_path, text: str, match: str) -> None:
    """Loading URDF ``text`` from a file raises a RobotDescriptionError matching ``match``."""
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError, match=match):
        PlanarRobot.from_urdf(path)


def assert_matches_recorded_log(columns: dict, name: str) -> None:
    """``columns`` (a run's in-memory log, every row) against the recorded
    ``tests/data/<name>.npz`` (its column names, and every 10th row and the last): the same
    names in the same order, NaN in the same places, the values to 1e-9 relative."""
    from pathlib import Path

    rec = np.load(Path(__file__).parent / "data" / f"{name}.npz")
    assert list(columns) == rec["names"].tolist()
    got = np.column_stack([columns[n] for n in columns])[rec["rows"]]
    want = rec["data"]
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
