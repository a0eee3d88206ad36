"""The plant protocol (sim/plant/protocol.py): the sagittal, the exact 3D and the MuJoCo plant
driven through one code path, with the same Torques, their StepInfo read the same way."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc import State, load_robot
from twmm_wbc.control.command import Torques
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim import ExternalForce, ExternalWrench, Plant, Plant3D, PlantBackend, StepInfo
from twmm_wbc.sim.plant.contact import LIFT_OFF, OK, WheelContact
from twmm_wbc.sim.plant.protocol import read_torques
from twmm_wbc.sim.plant.sagittal_model import sagittal_model

TABLE4 = np.radians([-30.0, 88.0, 55.0])
#: the paper robot's start: the Table 4 posture, 0.01 rad off its static balance, moving
Q0 = sagittal_model(load_robot()).static_equilibrium_pitch(TABLE4) + 0.01
BACKENDS = ["sagittal", "exact-3d", "mujoco"]


def _backend(name: str) -> tuple[PlantBackend, object]:
    """A plant of the paper robot on backend ``name`` and its start state in its own type."""
    rates = dict(q0=Q0, q=TABLE4, dq=np.zeros(3), dq0=0.1)
    if name == "sagittal":
        return Plant(sagittal_model(load_robot())), State.planar(dx=0.2, **rates)
    if name == "mujoco":
        pytest.importorskip("mujoco")
        from twmm_wbc.sim import MujocoPlant

        return MujocoPlant(load_robot()), State(v=0.2, **rates)
    return Plant3D(load_robot()), State(v=0.2, **rates)


def _started(*names: str) -> list[PlantBackend]:
    """The plants of ``names``, each reset to its start."""
    plants = []
    for name in names:
        plant, start = _backend(name)
        plant.reset(start)
        plants.append(plant)
    return plants


def _drive(plant: PlantBackend, start, torques: Torques, steps: int) -> list[StepInfo]:
    """The one code path: reset, then ``steps`` steps with ``torques`` held."""
    plant.reset(start)
    return [plant.step(torques) for _ in range(steps)]


@pytest.mark.parametrize("name", BACKENDS)
def test_every_backend_is_a_plant_backend(name):
    plant, _ = _backend(name)
    assert isinstance(plant, PlantBackend)
    assert plant.simulates_contact is (name == "mujoco")


def test_an_object_without_the_protocol_is_not_a_backend():
    class HalfPlant:  # reset, state and step, but no contact report
        dt, t, robot = 1e-3, 0.0, None
        state = None

        def reset(self, state=None, t=0.0):
            pass

        def step(self, torques):
            pass

    assert not isinstance(HalfPlant(), PlantBackend)
    assert not isinstance(object(), PlantBackend)


@pytest.mark.parametrize("name", BACKENDS)
def test_the_same_torques_read_the_same_way_on_every_backend(name):
    """Equal wheel torques past the wheel motors' limits (10 N m together, 5 N m each) and an
    arm torque past joint 2's: every backend reports the same applied torques and the same
    saturation, field by field, and advances its time by dt."""
    plant, start = _backend(name)
    torques = Torques.sagittal(25.0, np.array([0.0, 7.0, -1.0]))
    infos = _drive(plant, start, torques, 3)
    for info in infos:
        assert isinstance(info, StepInfo)
        assert (info.tau_r, info.tau_l, info.tau_w) == (5.0, 5.0, 10.0)
        np.testing.assert_array_equal(info.tau_arm, [0.0, 6.0, -1.0])
        assert info.saturated and info.saturated_wheels == (True, True)
        np.testing.assert_array_equal(info.saturated_arm, [False, True, False])
        assert info.at_stop == ()
    assert plant.t == pytest.approx(3 * plant.dt)
    assert plant.n_saturated == 3
    # a step reports the ground forces where the backend computes them each step
    if name == "sagittal":
        assert all(info.contact is None for info in infos) and plant.contact is None
    else:
        assert all(isinstance(info.contact, WheelContact) for info in infos)
        assert plant.contact is infos[-1].contact


def test_the_backends_agree_on_the_motion_of_the_same_torques():
    """50 steps of the same torques from the same start: the sagittal plant and the exact 3D
    plant move alike to 1e-9 (and their motors put in the same power), MuJoCo (a soft contact,
    its own integrator) within 2 % of the motion."""
    robot = sagittal_model(load_robot())
    hold = robot.generalized_gravity(State.planar(q0=Q0, q=TABLE4).reduced(robot.R)[0])[2:]
    torques = Torques.sagittal(0.4, hold + np.array([0.2, -0.2, 0.1]))  # the arm held, nudged
    power = [p.motor_power(torques) for p in _started("sagittal", "exact-3d")]
    assert power[0] == pytest.approx(power[1], rel=1e-12) and abs(power[0]) > 0.1
    end = {}
    for name in BACKENDS:
        if name == "mujoco" and not _has_mujoco():
            continue
        plant, start = _backend(name)
        _drive(plant, start, torques, 50)
        s = plant.state
        end[name] = np.array([s.q0, *s.q, s.dq0, *s.dq])
    np.testing.assert_allclose(end["exact-3d"], end["sagittal"], rtol=0, atol=1e-9)
    assert abs(end["sagittal"][0] - Q0) > 1e-3  # it moved
    if "mujoco" in end:  # its soft contact and integrator: the motion to 2 %
        moved = end["sagittal"][:4] - [Q0, *TABLE4]
        off = end["mujoco"][:4] - end["sagittal"][:4]
        assert np.linalg.norm(off) < 0.02 * np.linalg.norm(moved)


def _has_mujoco() -> bool:
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.parametrize("push", [False, True])
def test_sagittal_ground_forces_equal_the_exact_3d_plant(push):
    """The sagittal plant's contact_forces (the robot's momentum balance, half on each wheel)
    equal Plant3D's (the free-flyer twin's inverse dynamics) at the same state and torques, a
    push on link 3 included; a state that needs a pull from the ground is a lift-off."""
    p2, p3 = _started("sagittal", "exact-3d")
    if push:
        p2.add_force(ExternalForce("link3", force=(30.0, -20.0), start=0.0, duration=1.0,
                                   point=(0.0, 0.0, 0.0)))  # fmt: skip
        p3.add_force(ExternalWrench("link3", force=(30.0, 0.0, -20.0), start=0.0, duration=1.0,
                                    point=(0.0, 0.0, 0.0)))  # fmt: skip
    torques = Torques.sagittal(0.6, np.array([1.0, -2.0, 0.5]))
    c2, c3 = p2.contact_forces(torques), p3.contact_forces(torques)
    assert c2.status == c3.status == OK and p2.contact is c2
    assert c2.N_r == c2.N_l and c2.F_r == c2.F_l and c2.F_r[1] == 0.0
    got = [c2.N_r, c2.N_l, c2.F_r[0], c2.F_l[0]]
    want = [c3.N_r, c3.N_l, c3.F_r[0], c3.F_l[0]]
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10)
    # a push up larger than the robot's weight: the wheels would need the ground to pull
    p2.add_force(ExternalForce("body", force=(0.0, 1e4), start=0.0, duration=1.0))
    lifted = p2.contact_forces(torques)
    assert lifted.status == LIFT_OFF and lifted.N_r < 0.0
    assert p2.contact_event is not None and p2.contact_event.status == LIFT_OFF
    p2.reset(_backend("sagittal")[1])
    assert p2.contact is None and p2.contact_event is None


def test_the_sagittal_plant_refuses_a_turn():
    plant, start = _backend("sagittal")
    plant.reset(start)
    with pytest.raises(TwmmInputError, match=r"tau_r, tau_l: 1\.0 and 0\.5 N m differ.*Plant3D"):
        plant.step(Torques.per_wheel(1.0, 0.5, np.zeros(3)))
    with pytest.raises(TwmmInputError, match="tau_l: must be finite"):
        plant.step(Torques.per_wheel(1.0, float("nan"), np.zeros(3)))
    assert plant.t == 0.0  # nothing stepped
    plant.step(Torques.per_wheel(0.5, 0.5, np.zeros(3)))  # equal wheels: the sum applies
    assert plant.t == pytest.approx(plant.dt)


@pytest.mark.parametrize("name", BACKENDS)
def test_every_backend_refuses_bad_torques_the_same_way(name):
    plant, start = _backend(name)
    plant.reset(start)
    with pytest.raises(TwmmInputError, match=r"tau_w: 2\.0 N m is not tau_r \+ tau_l = 0\.0"):
        plant.step(Torques(2.0, 0.0, 0.0, np.zeros(3)))
    with pytest.raises(TwmmInputError, match=r"torques: expected a twmm_wbc\.control\.command\."
                                             r"Torques, got tuple"):  # fmt: skip
        plant.step((0.0, 0.0, np.zeros(3)))
    with pytest.raises(TypeError):  # the 0.2 positional forms are gone
        plant.step(0.0, 0.0, np.zeros(3))
    with pytest.raises(TwmmInputError, match="tau_arm"):
        plant.saturate(Torques.per_wheel(0.0, 0.0, np.zeros(2)))
    assert plant.t == 0.0


def test_read_torques_names_the_field():
    assert read_torques(Torques.per_wheel(1.0, 2.0, [0.0]))[:2] == (1.0, 2.0)
    with pytest.raises(TwmmInputError, match="tau_r: expected a number"):
        read_torques(Torques(1.0, None, 1.0, np.zeros(3)))
    with pytest.raises(TwmmInputError, match="tau_w: must be finite"):
        read_torques(Torques(float("inf"), 1.0, 1.0, np.zeros(3)))
