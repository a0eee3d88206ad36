"""twmm_wbc.planning.trajectory: the interpolants' rates are their derivatives, the cubic is the
clamped spline through the samples, the ends are held, bad samples are refused naming the field, and
trajectories fill commands and the end-effector target."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import Command, TwmmInputError
from twmm_wbc.control.ee_task import EETask
from twmm_wbc.planning.trajectory import Trajectory, fill_command

T = [0.0, 0.7, 1.5, 2.0, 3.2]
Y = [0.1, -0.4, 0.3, 0.35, -0.2]


def _fd(traj: Trajectory, t: float, h: float = 1e-6) -> tuple:
    """Central differences of the value and of the rate at t."""
    (p1, v1, _), (p0, v0, _) = traj.at(t + h), traj.at(t - h)
    return (np.subtract(p1, p0) / (2 * h), np.subtract(v1, v0) / (2 * h))


@pytest.mark.parametrize("interp", ["linear", "cubic"])
def test_the_rate_and_acceleration_are_the_derivatives(interp):
    traj = Trajectory(T, Y, interp)
    for t in np.linspace(0.01, 3.19, 41):
        if any(abs(t - k) < 1e-4 for k in T):  # the linear rate jumps at the samples
            continue
        _, v, a = traj.at(t)
        dp, dv = _fd(traj, t)
        assert dp == pytest.approx(v, abs=1e-6)
        assert dv == pytest.approx(a, abs=1e-5)


def test_the_cubic_passes_the_samples_and_is_c2_with_zero_end_rates():
    traj = Trajectory(T, Y, "cubic")
    for tk, yk in zip(T, Y, strict=True):
        assert traj.position(tk) == pytest.approx(yk, abs=1e-12)
    for tk in T[1:-1]:  # value, rate and acceleration continuous across an inner sample
        left, right = traj.at(tk - 1e-9), traj.at(tk + 1e-9)
        assert left == pytest.approx(right, abs=1e-6)
    assert traj.velocity(T[0]) == pytest.approx(0.0, abs=1e-12)
    assert traj.velocity(T[-1] - 1e-9) == pytest.approx(0.0, abs=1e-7)
    # the cubic overshoots the samples between them, and extrema() says by how much
    lo, hi = traj.extrema()
    dense = [traj.position(t) for t in np.linspace(T[0], T[-1], 20001)]
    assert lo[0] == pytest.approx(min(dense), abs=1e-6) and lo[0] < min(Y)
    assert hi[0] == pytest.approx(max(dense), abs=1e-6)


@pytest.mark.parametrize("interp", ["linear", "cubic"])
def test_outside_the_samples_the_end_values_are_held_with_zero_rates(interp):
    traj = Trajectory(T, Y, interp)
    assert traj.at(-5.0) == (Y[0], 0.0, 0.0)
    assert traj.at(T[-1]) == (Y[-1], 0.0, 0.0)
    assert traj.at(100.0) == (Y[-1], 0.0, 0.0)


def test_linear_is_the_segments_slope():
    traj = Trajectory([0.0, 2.0], [1.0, 2.0])
    assert traj.at(0.5) == pytest.approx((1.25, 0.5, 0.0))


def test_a_vector_trajectory_interpolates_each_component():
    pts = np.array([[0.3, 0.0, 0.5], [0.4, 0.1, 0.5], [0.3, 0.2, 0.6]])
    traj = Trajectory([0.0, 1.0, 2.0], pts, "cubic")
    p, v, a = traj.at(1.3)
    assert p.shape == v.shape == a.shape == (3,)
    for k in range(3):
        one = Trajectory([0.0, 1.0, 2.0], pts[:, k], "cubic")
        assert one.at(1.3) == pytest.approx((p[k], v[k], a[k]))


@pytest.mark.parametrize(("t", "values", "interp", "field"), [
    ([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], "linear", "t[2]"),
    ([0.0, 2.0, 1.0], [0.0, 1.0, 2.0], "linear", "t[2]"),
    ([0.0], [0.0], "linear", "t:"),
    ([0.0, 1.0], [0.0, 1.0, 2.0], "linear", "values:"),
    ([0.0, float("nan")], [0.0, 1.0], "linear", "t[1]"),
    ([0.0, 1.0], [0.0, float("inf")], "linear", "values[1]"),
    ([0.0, 1.0], [0.0, 1.0], "quintic", "interpolation:"),
])  # fmt: skip
def test_bad_samples_are_refused_naming_the_field(t, values, interp, field):
    with pytest.raises(TwmmInputError, match=field.replace("[", r"\[")):
        Trajectory(t, values, interp)


def test_fill_command_writes_value_rate_and_acceleration():
    x = Trajectory([0.0, 2.0], [0.0, 0.04], "cubic")
    w = Trajectory([0.0, 1.0, 3.0], [0.0, 0.5, -0.5])
    cmd = fill_command(Command(), 1.0, {"x_cog": x, "w": w, "v": Trajectory(T, Y)})
    assert (cmd.x_cog, cmd.dx_cog, cmd.ddx_cog) == pytest.approx(x.at(1.0))
    assert cmd.w == pytest.approx(0.5) and cmd.v == pytest.approx(Trajectory(T, Y).position(1.0))
    q0 = Trajectory([0.0, 1.0], [0.0, 0.1], "cubic")
    planar = fill_command(Command(), 0.4, {"q0": q0})
    assert (planar.q0, planar.dq0, planar.ddq0) == pytest.approx(q0.at(0.4))


def test_fill_command_refuses_a_field_the_command_lacks():
    with pytest.raises(TwmmInputError, match="'a_cog' is not a command field of Command"):
        fill_command(Command(), 0.0, {"a_cog": Trajectory([0.0, 1.0], [0.0, 1.0])})
    with pytest.raises(TwmmInputError, match=r"trajectories\['v'\]: expected a scalar"):
        fill_command(Command(), 0.0, {"v": Trajectory([0.0, 1.0], [[0.0, 1.0], [1.0, 2.0]])})


def test_the_end_effector_target_reads_a_trajectory_at_t():
    task = EETask(6, 2)
    path = Trajectory([0.0, 1.0, 2.0], [[0.3, 0.0, 0.5], [0.4, 0.1, 0.5], [0.3, 0.2, 0.6]],
                      "cubic")  # fmt: skip
    task.set_target(path, frame="vehicle", t=0.8)
    p, v, a = path.at(0.8)
    assert task.target == pytest.approx(np.concatenate([p, v, a]))
    assert task.active and not task.world
    with pytest.raises(TwmmInputError, match="t: a Trajectory target"):
        task.set_target(path)
    with pytest.raises(TwmmInputError, match="t: only a Trajectory"):
        task.set_target([0.3, 0.0, 0.5], t=1.0)
