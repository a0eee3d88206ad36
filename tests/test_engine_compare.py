"""record_exact / replay: the sim-to-sim comparison (docs/mujoco.md)."""

from __future__ import annotations

import numpy as np
from spatial_helpers import spatial_robot

from twmm_wbc.sim.plant.exact import Plant3D
from twmm_wbc.sim.run.engine_compare import record_exact, replay, rest_posture


def test_replaying_the_exact_run_on_the_exact_plant_agrees_exactly():
    run = record_exact(spatial_robot("paper"), steps=100)
    assert len(run.torques) == len(run.states) == run.forces.shape[0] == 100
    got = replay(Plant3D(run.robot, mu=None), run, settle=0)
    assert (got.angles, got.position, got.rates, got.forces) == (0.0, 0.0, 0.0, 0.0)


def test_replay_sees_a_different_plant():
    """A plant with wheel friction the run did not have: the replay measures the difference."""
    run = record_exact(spatial_robot("paper"), steps=200)
    got = replay(Plant3D(run.robot, mu=None, wheel_damping=0.5), run)
    assert got.rates > 1e-3 and got.angles > 1e-5


def test_rest_posture_is_table4_for_the_paper_and_inside_the_limits_for_the_others():
    assert np.allclose(np.degrees(rest_posture(spatial_robot("paper"))), (-30.0, 88.0, 55.0))
    for name in ("z1", "panda"):
        r = spatial_robot(name)
        q = rest_posture(r)
        assert np.all(q >= r.lower) and np.all(q <= r.upper)
