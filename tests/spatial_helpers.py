"""Shared pieces of the 3D tests: the robots (built once per session) and random states."""

from __future__ import annotations

import functools

import numpy as np

from twmm_wbc.robot.loading import load_robot
from twmm_wbc.robot.robot import Robot

#: The robots every 3D acceptance test runs on: the paper's, and each shipped arm preset.
ROBOTS = ("paper", "z1", "kinova", "panda", "ur5")
TABLE4 = np.radians([-30.0, 88.0, 55.0])


@functools.cache
def spatial_robot(name: str) -> Robot:
    """The robot ``name`` (shared: tests that change a model work on ``.copy()``)."""
    return load_robot(name)


def arm_posture(robot: Robot) -> np.ndarray:
    """A posture inside the limits: Table 4 for the paper's arm, else mid-range."""
    if robot.n_arm == 3 and robot.name.endswith("twmm.urdf"):
        return TABLE4.copy()
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    return 0.5 * (lo + hi)


def random_state(robot: Robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A random chart c (arm inside its limits) and rates nu."""
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    c = np.concatenate(
        (rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(-0.5, 0.5, 1),
         rng.uniform(-3, 3, 2), rng.uniform(lo, hi))
    )  # fmt: skip
    nu = rng.uniform(-1.0, 1.0, robot.n)
    return c, nu


def preset_file(tmp_path, name: str = "my_z1.toml", **replace) -> str:
    """A copy of the shipped z1 preset as a user's file, lines replaced by ``replace``."""
    from twmm_wbc.robot.presets import _presets_dir

    text = (_presets_dir() / "z1.toml").read_text()
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return str(path)
