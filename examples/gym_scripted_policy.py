"""A scripted policy through the Gymnasium environment: drive forward, turn, move the end effector.

    python examples/gym_scripted_policy.py              # the Z1, 6 s
    python examples/gym_scripted_policy.py --env twmm/Panda-v0 --seconds 3

The policy ramps the forward speed up to 0.3 m/s and down to rest at 60 % of the episode,
turns left at 0.5 rad/s while cruising, and moves the end-effector target 5 cm forward and
5 cm up in the vehicle frame (the action's box is 10 cm around the start pose). It prints the
episode's return and the final end-effector error. Needs ``pip install 'twmm-wbc[gym]'``.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import twmm_wbc.sim.gym_env  # noqa: F401  (registers twmm/Z1-v0, ...)


def policy(t: float, duration: float, ee_start: np.ndarray, has_ee: bool) -> np.ndarray:
    """The scripted action at t [s] of an episode of ``duration`` [s] (``ee_start``: the end
    effector's start position in the vehicle frame [m])."""
    u = t / duration
    v = 0.3 * max(0.0, min(1.0, u / 0.2, (0.6 - u) / 0.2))  # 0.3 m/s, at rest from 60 %
    w = 0.5 if 0.3 <= u < 0.45 else 0.0  # turn left while cruising
    if not has_ee:
        return np.array([v, w])
    ee = ee_start + np.array([0.05, 0.0, 0.05]) * min(1.0, 2.0 * u)  # over the first half
    return np.concatenate(([v, w], ee))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="twmm/Z1-v0", help="a registered id (default twmm/Z1-v0)")
    ap.add_argument("--seconds", type=float, default=6.0, help="episode length [s]")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    env = gym.make(args.env)
    core = env.unwrapped
    step_time = core.control_every * core.stack.controller.dt  # [s] per action
    steps = max(1, round(args.seconds / step_time))
    _, info = env.reset(seed=args.seed)
    has_ee = len(core.action_names) == 5
    ret = 0.0
    for k in range(steps):
        action = policy(k * step_time, steps * step_time, core.ee_start, has_ee)
        _, reward, terminated, truncated, info = env.step(action)
        ret += reward
        if terminated or truncated:
            break
    env.close()
    print(f"{args.env}: {k + 1} steps ({info['t']:.2f} s), return {ret:.3f}, "
          f"final EE error {1e3 * info['ee_error']:.1f} mm, event {info['event']}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
