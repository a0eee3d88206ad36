"""The Gymnasium environment (twmm_wbc.sim.gym_env): the API contract, the registered ids,
seeded resets, reward and termination, the end-effector target, and its import without
gymnasium."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from twmm_wbc.errors import TwmmInputError  # noqa: E402
from twmm_wbc.sim.gym_env import ENV_IDS, TwmmEnv, default_reward  # noqa: E402


@pytest.fixture(scope="module")
def z1():
    """A Z1 environment with short steps (5 ticks), shared by the module's tests."""
    return TwmmEnv("z1", control_every=5)


def _hold_action(env: TwmmEnv) -> np.ndarray:
    """At rest, the end effector held where it starts."""
    return np.concatenate(([0.0, 0.0], env.ee_start))


def _rollout(env: TwmmEnv, seed: int, steps: int) -> np.ndarray:
    """The observations of a reset with ``seed`` and ``steps`` steps of a fixed script."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for k in range(steps):
        a = _hold_action(env)
        a[0], a[1] = 0.2, 0.3 * (k % 2)
        a[2] += 0.01 * k
        out.append(env.step(a)[0])
    return np.array(out)


def test_check_env_passes_on_the_made_z1():
    """Gymnasium's own checker (spaces, reset and step signatures, seeding determinism, the
    observations inside the space) raises nothing on the registered Z1."""
    env = gym.make("twmm/Z1-v0", control_every=5).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # its advice on unbounded / unscaled boxes
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("robot", sorted(ENV_IDS))
def test_every_registered_id_makes_resets_and_steps(robot):
    """Every shipped robot's id: built by gymnasium.make, its observation named and in its
    space, the action box around the start pose; a few steps at rest keep it balanced."""
    env = gym.make(ENV_IDS[robot], control_every=10)
    core = env.unwrapped
    assert core.stack.name == robot
    obs, info = env.reset(seed=1)
    n = core.stack.robot.n_arm
    assert obs.dtype == np.float64 and obs.shape == (7 + 2 * n + 3,)
    assert core.observation_names[:4] == ("x", "y", "psi", "q0")
    assert core.observation_names[-3:] == ("ee_x", "ee_y", "ee_z")
    assert len(core.observation_names) == obs.shape[0]
    assert core.action_names == ("v", "w", "ee_x", "ee_y", "ee_z")
    box = core.action_space
    assert np.allclose(box.low[2:] + 0.1, core.ee_start) and np.allclose(
        box.high[2:] - 0.1, core.ee_start
    )
    assert np.allclose(obs[-3:], core.ee_start)  # at rest at the equilibrium: the start pose
    assert info["event"] is None and abs(info["pitch_error"]) < 1e-12
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(_hold_action(core))
        assert not terminated and not truncated
        assert np.all(np.isfinite(obs)) and core.observation_space.contains(obs)
    assert info["t"] == pytest.approx(5 * 10 * 1e-3)
    assert info["ee_error"] < 0.01 and reward < 0.0
    env.close()


def test_same_seed_same_start_and_trajectory():
    """With the reset's perturbation on, a seed fixes the first observation and, under the
    same actions, the trajectory (the same env again, or a fresh one); another seed starts
    elsewhere."""
    kw = {"control_every": 5, "init_noise": (0.02, 0.05)}
    env, other = TwmmEnv("z1", **kw), TwmmEnv("z1", **kw)
    a = _rollout(env, 7, 6)
    b = _rollout(env, 7, 6)
    c = _rollout(other, 7, 6)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    d = _rollout(env, 8, 0)
    assert not np.allclose(a[0], d[0])
    assert abs(a[0][3] - env.stack.equilibrium_pitch(a[0][4:10])) <= 0.02  # pitch draw
    assert np.max(np.abs(a[0][4:10] - env.stack.posture)) <= 0.05  # posture draw
    assert np.max(np.abs(a[-1] - a[0])) > 1e-3  # it moved (a trajectory, not a rest)


def test_without_noise_every_reset_starts_at_the_nominal_pose(z1):
    """init_noise off (the default): seeds do not change the start."""
    a, _ = z1.reset(seed=1)
    b, _ = z1.reset(seed=2)
    np.testing.assert_array_equal(a, b)
    assert a[3] == pytest.approx(z1.stack.equilibrium_pitch(z1.stack.posture))


def test_ee_target_is_reached(z1):
    """A 4 cm step of the end-effector target (forward and up) is reached within 1.5 s to a
    few millimetres (the arm CoG target moved with it); the default reward sees the error."""
    z1.reset(seed=0)
    a = _hold_action(z1)
    a[2:] += [0.04, 0.0, 0.04]
    obs, reward, *_, info = z1.step(a)
    first = info["ee_error"]
    assert first > 0.04
    assert reward == pytest.approx(-first - 0.1 * abs(info["pitch_error"]))
    for _ in range(300):  # 1.5 s
        obs, reward, terminated, _, info = z1.step(a)
        assert not terminated
    assert info["ee_error"] < 0.01
    np.testing.assert_allclose(obs[-3:], a[2:], atol=0.01)
    np.testing.assert_array_equal(info["ee_target"], a[2:])


def test_actions_are_clipped_to_the_box(z1):
    """A speed beyond the box is held at its bound (the target too)."""
    z1.reset(seed=0)
    a = _hold_action(z1)
    a[0], a[4] = 5.0, 9.0
    *_, info = z1.step(a)
    assert info["ee_target"][2] == pytest.approx(z1.action_space.high[4])
    assert z1.stack.command.v == pytest.approx(0.5)


def test_reward_fn_replaces_the_default():
    """reward_fn gets the observation, the clipped action and the info, and its value is
    the step's reward."""
    seen = []

    def reward_fn(obs, action, info):
        seen.append((obs.copy(), action.copy(), dict(info)))
        return 3.0 * obs[0] + info["ee_error"]

    env = TwmmEnv("z1", control_every=5, reward_fn=reward_fn)
    env.reset(seed=0)
    a = _hold_action(env)
    a[0] = 0.3
    obs, reward, *_ = env.step(a)
    assert reward == pytest.approx(3.0 * obs[0] + seen[0][2]["ee_error"])
    np.testing.assert_array_equal(seen[0][0], obs)
    np.testing.assert_array_equal(seen[0][1], a)


def test_a_fall_terminates_and_terminate_on_selects_events():
    """A fall limit below the Z1's equilibrium pitch: the controller latches fallen on the
    first tick, the step terminates with the event, the default reward takes the penalty;
    with terminate_on without "fallen" the episode goes on."""
    env = TwmmEnv("z1", control_every=5, controller_options={"fall_limit": 0.01})
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(_hold_action(env))
    assert terminated and not truncated and info["event"] == "fallen"
    assert info["t"] == pytest.approx(1e-3)  # it stopped at the tick that fell
    assert reward == pytest.approx(default_reward(obs, None, {**info, "event": None}) - 10.0)
    going = TwmmEnv("z1", control_every=5, terminate_on=("lift-off",),
                    controller_options={"fall_limit": 0.01})  # fmt: skip
    going.reset(seed=0)
    *_, terminated, _, info = going.step(_hold_action(going))
    assert not terminated and info["event"] is None and info["t"] == pytest.approx(5e-3)


def test_truncated_at_max_episode_steps():
    """truncated on the max_episode_steps-th step, not before."""
    env = TwmmEnv("z1", control_every=2, max_episode_steps=3)
    env.reset(seed=0)
    flags = [env.step(_hold_action(env))[3] for _ in range(3)]
    assert flags == [False, False, True]


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"robot": "r2d2"}, "robot"), ({"control_every": 0}, "control_every"),
     ({"terminate_on": ("tipped",)}, "terminate_on"), ({"render_mode": "human"}, "render_mode"),
     ({"init_noise": (-0.1, 0.0)}, "init_noise[0]"), ({"max_speed": 0.0}, "max_speed"),
     ({"posture_deg": [0.0] * 5}, "posture_deg"),
     ({"posture_deg": [0.0, 500.0, -82.5, 0.0, 0.0, 0.0]}, "posture_deg[1]"),
     ({"controller_options": {"no_such": 1}}, "no_such")],
)  # fmt: skip
def test_bad_arguments_name_the_field(kwargs, field):
    with pytest.raises(TwmmInputError, match=field.replace("[", r"\[")):
        TwmmEnv(**{"robot": "z1", **kwargs})


def test_a_bad_action_names_the_action(z1):
    z1.reset(seed=0)
    with pytest.raises(TwmmInputError, match="action: expected 5 finite values"):
        z1.step([0.0, 0.0])
    with pytest.raises(TwmmInputError, match="action"):
        z1.step([np.nan, 0.0, *z1.ee_start])


def test_import_without_gymnasium_names_the_extra():
    """Without gymnasium the module's import fails in one line that says what to install."""
    code = ("import sys; sys.modules['gymnasium'] = None\n"
            "import twmm_wbc.sim.gym_env")  # fmt: skip
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)  # fmt: skip
    assert proc.returncode == 1
    last = proc.stderr.strip().splitlines()[-1]
    assert last == ("ImportError: twmm_wbc.sim.gym_env needs gymnasium: "
                    "pip install 'twmm-wbc[gym]'")  # fmt: skip


def test_without_the_ee_task_the_action_is_the_base_command():
    """controller_options={"ee": None}: the action is (v, w) alone, the observation still has
    the end effector (the robot has the frame), its error is not counted; it drives."""
    env = TwmmEnv("z1", control_every=10, controller_options={"ee": None})
    assert env.action_names == ("v", "w") and env.action_space.shape == (2,)
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs[-3:], env.ee_start)
    for _ in range(60):  # 0.6 s
        obs, reward, terminated, _, info = env.step([0.3, 0.0])
        assert not terminated
    assert info["ee_error"] == 0.0
    assert reward == pytest.approx(-0.1 * abs(info["pitch_error"]))
    assert obs[env.observation_names.index("v")] > 0.05  # [m/s]


@pytest.mark.parametrize("robot", ["paper", "z1", "panda", "ur5", "kinova"])
def test_the_start_posture_is_the_shipped_exp1_scenarios(robot):
    from twmm_wbc.sim.gym_env import shipped_posture_deg
    from twmm_wbc.sim.scenario.parse import load_scenario

    sc = load_scenario("exp1" if robot == "paper" else f"exp1-{robot}")
    q = sc.initial["q"]  # [rad]
    np.testing.assert_allclose(np.radians(shipped_posture_deg(robot)), q, atol=1e-12)
    assert shipped_posture_deg("not-shipped") is None
