"""The acceptance of issue #23's traction item on MuJoCo (sim/run/traction_study.py):
the paper's robot and the Z1 reading the speed from the encoders fused with the accelerometer
(the MuJoCo default) stay up on ice, and on a dry floor fly as with the true speed.

The runs are the study's (bench/mujoco_traction.py, the table in docs/mujoco.md), shortened:
the drive to 3 s (the 1 s ramp-up and 2 s at 0.3 m/s and 0.3 rad/s), the push to 2.5 s (1.4 s
after it); the encoder-speed runs that fall in the study fall within these (by 1.35 s).
"""

from __future__ import annotations

import pytest

pytest.importorskip("mujoco")

from twmm_wbc.sim.run.traction_study import FIGURES, run

pytestmark = pytest.mark.slow

#: the runs' lengths [s] here (see the module's text)
SHORT = {"drive": 3.0, "push": 2.5}
#: (robot, case, mu) of the icy runs: the drive on three floors, the push on one
ICE = [(robot, case, mu) for robot in ("paper", "z1")
       for case, mus in (("drive", (0.05, 0.04, 0.03)), ("push", (0.05,)))
       for mu in mus]  # fmt: skip


@pytest.mark.parametrize(("robot", "case", "mu"), ICE)
def test_on_ice_the_robot_reading_the_encoders_stays_up(robot, case, mu):
    """Driving 0.3 m/s and turning 0.3 rad/s on mu = 0.05, 0.04, 0.03, and a 0.1 s 20 N
    push at station keeping on mu = 0.05: with the default speed of a MuJoCo run (the
    encoders fused with the accelerometer) the robot runs its whole duration up."""
    f = run(robot, mu, case, duration=SHORT[case])
    assert f["source"] == "encoders+imu"
    assert f["up"] and f["t_end"] == pytest.approx(SHORT[case], abs=2e-3)


def test_on_ice_the_encoders_alone_throw_the_robot():
    """The same push with the encoders' speed alone (no accelerometer, no slip detection)
    throws the paper's robot within 0.1 s of it: the positive feedback the fusion breaks."""
    f = run("paper", 0.05, "push", "encoders", duration=SHORT["push"])
    assert not f["up"] and f["t_end"] < 1.3


@pytest.mark.parametrize("case", ["drive", "push"])
@pytest.mark.parametrize("robot", ["paper", "z1"])
def test_on_a_dry_floor_the_encoder_speed_flies_as_the_true_speed(robot, case):
    """mu = 1: the default speed read (encoders+imu) gives the true-speed run's figures
    (largest |pitch|, speed error RMS, path length, distance from the start) within 5 %,
    and flags no slip."""
    true = run(robot, 1.0, case, "truth", duration=SHORT[case])
    read = run(robot, 1.0, case, duration=SHORT[case])
    assert read["source"] == "encoders+imu" and read["slip_ticks"] == 0
    assert true["up"] and read["up"]
    for key in FIGURES:
        assert read[key] == pytest.approx(true[key], rel=0.05), key
