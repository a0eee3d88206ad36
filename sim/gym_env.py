# Long file: one API's contract: spaces, reward, episode rules and the stack it builds.
"""The 3D robots as Gymnasium environments: the whole-body controller inside, a command per step.

:class:`TwmmEnv` steps the exact plant (:class:`~.plant.exact.Plant3D`) at the controller's tick
(1 kHz by default) under :class:`~twmm_wbc.control.controller.Controller`,
``control_every`` ticks per environment step with one action held: the base's forward speed
and yaw rate (the controller's velocity mode) and the end-effector target in the vehicle frame.
An agent (or a scripted policy) plans; the controller balances, drives and reaches.

Importing the module registers one id per shipped robot (:data:`ENV_IDS`: ``twmm/Paper-v0``,
``twmm/Z1-v0``, ``twmm/Panda-v0``, ``twmm/UR5-v0``, ``twmm/Kinova-v0``), so that
``gymnasium.make("twmm/Z1-v0")`` works after ``import twmm_wbc.sim.gym_env``, and
``gymnasium.make("twmm_wbc.sim.gym_env:twmm/Z1-v0")`` imports it itself (Gymnasium 1.x has no
plugin entry points; this is its documented way).

The robot, plant and controller come from :func:`build_stack`, the one place that names the 3D
stack's classes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - the message is the point
    raise ImportError("twmm_wbc.sim.gym_env needs gymnasium: pip install 'twmm-wbc[gym]'") from exc

from twmm_wbc.control.controller import Command, Controller
from twmm_wbc.errors import PlantError, TwmmInputError
from twmm_wbc.planning.reach_plan import ReachPlan, plan_reach
from twmm_wbc.robot.robot import Robot
from twmm_wbc.robot.state import State
from twmm_wbc.validation import as_vector, non_negative, positive

from .plant.exact import Plant3D
from .scenario.robots import PAPER, check_robot_name, load_robot3d

__all__ = ["ENV_IDS", "Stack", "TwmmEnv", "build_stack", "default_reward", "shipped_posture_deg"]


def shipped_posture_deg(robot: str) -> tuple[float, ...] | None:
    """The start posture [deg] of a shipped robot's arm: its exp1 scenario's ``[initial]
    q_deg`` (``sim/scenarios/exp1.toml`` for the paper robot, ``exp1-<name>.toml`` for a
    preset), well inside the joint limits; None for a robot without one."""
    from importlib import resources

    from twmm_wbc.tomlcompat import tomllib

    name = "exp1" if robot == PAPER else f"exp1-{robot}"
    ref = resources.files("twmm_wbc.sim") / "scenarios" / f"{name}.toml"
    if not ref.is_file():
        return None
    return tuple(float(v) for v in tomllib.loads(ref.read_text())["initial"]["q_deg"])


#: The registered id of each shipped robot.
ENV_IDS: dict[str, str] = {
    PAPER: "twmm/Paper-v0",
    "z1": "twmm/Z1-v0",
    "panda": "twmm/Panda-v0",
    "ur5": "twmm/UR5-v0",
    "kinova": "twmm/Kinova-v0",
}

#: The default reward's weight of the pitch's distance from its equilibrium [m/rad]: 0.1 rad
#: of pitch costs as much as 1 cm of end-effector error.
PITCH_WEIGHT = 0.1
#: The default reward's penalty on the step that ends an episode by a fall or a contact event.
TERMINATION_PENALTY = 10.0
#: The events that can end an episode (``terminate_on``).
EVENTS = ("fallen", "lift-off", "slip")

#: ``reward_fn(observation, action, info) -> reward``.
RewardFn = Callable[[np.ndarray, np.ndarray, dict], float]


def default_reward(observation: np.ndarray, action: np.ndarray, info: dict) -> float:
    """The default reward of one step: ``- ee_error - PITCH_WEIGHT |pitch_error|``, less
    :data:`TERMINATION_PENALTY` on a terminating step.

    Args:
        observation: the step's observation (unused); action: the action held (unused).
        info: the step's info (:meth:`TwmmEnv.step`): ``ee_error`` [m], ``pitch_error``
            [rad], ``event``.

    Returns:
        The reward (<= 0).
    """
    r = -info["ee_error"] - PITCH_WEIGHT * abs(info["pitch_error"])
    return r - TERMINATION_PENALTY if info["event"] is not None else r


@dataclass
class Stack:
    """What the environment drives: the robot, its plant and controller, the start posture.

    The environment reaches the 3D stack only through these methods (the seam the one-stack
    merge, issue #20, swaps).

    Attributes:
        robot: the model (the plant's and the controller's). plant: the exact plant.
        controller: the whole-body controller. posture: the arm's start angles [rad].
        name: the robot's name. command: the command the ticks read (velocity mode).
        kinematics: a copy of the robot (its own Pinocchio data) for what the environment
            computes between ticks (the end effector's position), so that it leaves the
            plant's and the controller's data as their ticks left them.
    """

    robot: Robot
    plant: Plant3D
    controller: Controller
    posture: np.ndarray
    name: str
    command: Command = field(default_factory=lambda: Command(v=0.0, w=0.0))
    kinematics: Robot = field(init=False)

    def __post_init__(self) -> None:
        self.kinematics = self.robot.copy()

    @property
    def has_ee(self) -> bool:
        """The controller has an end-effector task."""
        return self.controller.ee_task is not None

    @property
    def cog_rows(self) -> tuple[tuple[int, str], ...]:
        """The CoG task's rows a command sets: (index, axis) of x, y, z."""
        fields = self.controller.command_fields
        return tuple((i, a) for i, a in enumerate("xyz") if f"{a}_cog" in fields)

    @property
    def t(self) -> float:
        """The plant's time [s]."""
        return self.plant.t

    def start_state(self, q0: float, posture: np.ndarray) -> State:
        """The state at rest at the origin with pitch ``q0`` [rad] and arm angles [rad]."""
        return State(q0=q0, q=posture, dq=np.zeros(self.robot.n_arm))

    def reset(self, state: State) -> None:
        """Put the plant and the controller at ``state``, the command at rest."""
        self.plant.reset(state)
        self.controller.reset(state)
        self.command.v, self.command.w = 0.0, 0.0
        for _, a in self.cog_rows:
            setattr(self.command, f"{a}_cog", None)

    def equilibrium_pitch(self, posture: np.ndarray) -> float:
        """The pitch [rad] that balances the robot with the arm at ``posture`` [rad]."""
        return self.robot.static_equilibrium_pitch(posture)

    def chart_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """The plant's chart ``[x, y, psi, q0, theta_r, theta_l, q...]`` and rates
        ``[v, dpsi, dq0, dq...]`` (copies)."""
        return self.plant.c, self.plant.nu

    def ee_position(self, c: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """The end effector's origin in the vehicle frame [m] at chart ``c``, rates ``nu``."""
        return self.kinematics.ee(c, nu).pose.translation

    def reach_plan(self, posture: np.ndarray, ee: np.ndarray) -> ReachPlan | None:
        """The reach plan at rest at ``posture`` [rad] holding the end effector at ``ee`` [m]
        (vehicle frame): its :meth:`~twmm_wbc.planning.reach_plan.ReachPlan.cog_at` gives the arm
        CoG target of a nearby end-effector target, to first order. None for an arm whose end
        effector cannot move in all three directions (the paper's planar arm: no y), whose
        plan is singular: its CoG is then held."""
        try:
            return plan_reach(self.kinematics, posture, lambda t: ee, t_end=0.01)
        except np.linalg.LinAlgError:
            return None

    def set_ee_target(self, target: np.ndarray, cog: np.ndarray | None) -> None:
        """Hold the end effector at ``target`` [m] (vehicle frame) and, unless None, the arm
        CoG at ``cog`` [m] (vehicle frame; the task's rows only)."""
        self.controller.ee_task.set_target(target, frame="vehicle")
        if cog is not None:
            for i, a in self.cog_rows:
                setattr(self.command, f"{a}_cog", float(cog[i]))

    def tick(self) -> None:
        """One controller tick on the plant's state, its torques held for one plant step.

        Raises:
            PlantError: the plant's step failed (it keeps its state).
        """
        tau = self.controller.step(self.plant.state, self.command)
        self.plant.step(tau)

    def event(self, events: tuple[str, ...]) -> str | None:
        """The first of ``events`` that happened (:data:`EVENTS`; None: none)."""
        if "fallen" in events and self.controller.fallen:
            return "fallen"
        ev = self.plant.contact_event
        if ev is not None and ev.status in events:
            return ev.status
        return None


def build_stack(robot: str, dt: float = 1e-3, mu: float | None = None,
                posture_deg=None, controller_options: dict | None = None) -> Stack:  # fmt: skip
    """The robot by name, its plant and whole-body controller (velocity mode, the CoG task
    with the end-effector task below it).

    Args:
        robot: a name of :func:`~.scenario.robots.robot_names` or a preset file (then
            ``posture_deg`` is needed). dt: the tick [s]. mu: the ground's friction
            coefficient (None: no slip check, only lift-off). posture_deg: the arm's start
            angles [deg] (None: :func:`shipped_posture_deg`). controller_options: fields of
            :class:`~twmm_wbc.control.config.ControllerConfig` to override.

    Raises:
        TwmmInputError: an unknown robot, a posture of the wrong size or outside the joint
            limits, a bad controller option (each naming the field).
    """
    key = check_robot_name(robot, "robot")
    model = load_robot3d(key)
    if posture_deg is None:
        posture_deg = shipped_posture_deg(key)
        if posture_deg is None:
            raise TwmmInputError(
                f"posture_deg: needed for the robot {robot!r} (the shipped robots take their "
                "exp1 scenario's posture)"
            )
    posture = np.radians(as_vector("posture_deg", posture_deg, model.n_arm))
    bad = (posture < model.lower) | (posture > model.upper)
    if bad.any():
        j = int(np.argmax(bad))
        raise TwmmInputError(
            f"posture_deg[{j}]: {math.degrees(posture[j]):g} deg is outside the joint's limits "
            f"[{math.degrees(model.lower[j]):g}, {math.degrees(model.upper[j]):g}] deg"
        )
    options = {"dt": dt, **(controller_options or {})}
    controller = Controller(model, **options)
    plant = Plant3D(model, dt=dt, mu=mu)
    return Stack(model, plant, controller, posture, key)


def _event_tuple(terminate_on) -> tuple[str, ...]:
    """``terminate_on`` as a tuple of :data:`EVENTS` (one name or several), checked."""
    events = (terminate_on,) if isinstance(terminate_on, str) else tuple(terminate_on)
    for e in events:
        if e not in EVENTS:
            raise TwmmInputError(f"terminate_on: {e!r} is not one of {', '.join(EVENTS)}")
    return events


class TwmmEnv(gym.Env):
    """A two-wheeled mobile manipulator under its whole-body controller, as a Gymnasium env.

    **Action** (``Box``, float64): ``[v, w, ee_x, ee_y, ee_z]``: the base's forward speed
    [m/s] in ``[-max_speed, max_speed]`` (default 0.5), its yaw rate [rad/s] in
    ``[-max_yaw_rate, max_yaw_rate]`` (default 1.0, > 0 turns left) and the end-effector
    target in the vehicle frame [m] (x ahead, y left, z up from the axle), inside the box of
    half-width ``ee_range`` (default 0.1 m) around the end effector's position at the start
    posture and equilibrium pitch. A robot without an end-effector frame (or with the
    end-effector task off, ``controller_options={"ee": None}``) has the action ``[v, w]``.
    The arm CoG target moves with the end-effector target (a reach plan's first-order
    sensitivity at the start, :meth:`Stack.reach_plan`); the paper's planar arm cannot move
    its end effector sideways, and holds its CoG. An action outside the box is clipped to it.
    The action is held for ``control_every`` controller ticks (default 20: 20 ms at 1 kHz).

    **Observation** (``Box``, float64, unbounded): the state by the 3D names
    ``x, y, psi, q0, q1..qn, v, dpsi, dq0, dq1..dqn`` (docs/conventions.md §9) then
    ``ee_x, ee_y, ee_z``, the end effector in the vehicle frame [m] (0 without an
    end-effector frame);
    :attr:`observation_names` lists them in order.

    **Reward**: ``reward_fn(observation, action, info)`` (default :func:`default_reward`:
    minus the end-effector error [m], minus 0.1 m/rad times the pitch's distance from its
    equilibrium, minus 10 on a terminating step).

    **Termination**: ``terminated`` on the first event of ``terminate_on`` (default all of
    :data:`EVENTS`: the controller latches ``fallen``, a wheel lifts off, or slips, which the
    plant reports only with a friction coefficient ``mu``), or a plant step that fails
    (``info["event"] = "plant-error"``); ``truncated`` after ``max_episode_steps`` steps
    (default 500: 10 s).

    **Reset**: the robot at rest at the origin, its arm at the start posture and its pitch at
    equilibrium, plus (with ``init_noise = (pitch, posture)`` [rad], default no noise) a
    uniform draw in ``[-pitch, pitch]`` on the pitch and in ``[-posture, posture]`` on each
    arm joint (kept inside the limits). The draw comes from the seed given to
    :meth:`reset`: the same seed gives the same first observation, and the same actions then
    the same trajectory.

    ``render_mode``: None only (the meshcat viewer, :mod:`.view.viewer`, shows saved runs).

    Args:
        robot: a name of :func:`~.scenario.robots.robot_names` (``paper``, ``z1``, ``panda``,
            ``ur5``, ``kinova``) or a preset file with ``posture_deg``.
        control_every: controller ticks per step. dt: the tick [s].
        max_episode_steps: steps before ``truncated``.
        max_speed [m/s], max_yaw_rate [rad/s], ee_range [m]: the action's bounds.
        reward_fn: the reward (default :func:`default_reward`).
        terminate_on: the events that end an episode (a subset of :data:`EVENTS`).
        init_noise: (pitch, posture) [rad]: half-widths of the reset's uniform draws.
        mu: the ground's friction coefficient (None: no slip check).
        posture_deg: the arm's start angles [deg] (None: :func:`shipped_posture_deg`).
        controller_options: fields of the controller's config to override.
        render_mode: None.

    Raises:
        TwmmInputError: a bad argument (naming it and what is allowed).
    """

    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(
        self,
        robot: str = "z1",
        control_every: int = 20,
        dt: float = 1e-3,
        max_episode_steps: int = 500,
        max_speed: float = 0.5,
        max_yaw_rate: float = 1.0,
        ee_range: float = 0.1,
        reward_fn: RewardFn | None = None,
        terminate_on=EVENTS,
        init_noise: tuple[float, float] = (0.0, 0.0),
        mu: float | None = None,
        posture_deg=None,
        controller_options: dict | None = None,
        render_mode: str | None = None,
    ):
        if render_mode is not None:
            raise TwmmInputError(f"render_mode: only None is supported, got {render_mode!r}")
        self.render_mode = None
        for name, value in (("control_every", control_every),
                            ("max_episode_steps", max_episode_steps)):  # fmt: skip
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise TwmmInputError(f"{name}: must be an integer >= 1, got {value!r}")
        self.control_every, self.max_episode_steps = control_every, max_episode_steps
        if reward_fn is not None and not callable(reward_fn):
            raise TwmmInputError("reward_fn: must be callable (observation, action, info)")
        self.reward_fn = reward_fn or default_reward
        self.terminate_on = _event_tuple(terminate_on)
        noise = as_vector("init_noise", init_noise, 2)
        self.init_noise = (non_negative("init_noise[0]", noise[0]),
                           non_negative("init_noise[1]", noise[1]))  # fmt: skip
        self.stack = s = build_stack(robot, dt, mu, posture_deg, controller_options)
        r = s.robot
        self._n = n = r.n_arm
        self._has_ee = s.has_ee  # the action has an end-effector target
        self._sees_ee = r.ee_frame is not None  # the observation has the end effector
        self.observation_names: tuple[str, ...] = (
            "x", "y", "psi", "q0", *(f"q{i}" for i in range(1, n + 1)),
            "v", "dpsi", "dq0", *(f"dq{i}" for i in range(1, n + 1)),
            "ee_x", "ee_y", "ee_z",
        )  # fmt: skip
        self.observation_space = spaces.Box(-np.inf, np.inf, (len(self.observation_names),),
                                            dtype=np.float64)  # fmt: skip
        self._chart_idx = np.r_[0:4, 6 : 6 + n]  # the chart's x, y, psi, q0, q (no wheels)
        self._obs = np.zeros(len(self.observation_names))
        q0_eq = s.equilibrium_pitch(s.posture)
        start = s.start_state(q0_eq, s.posture)
        self.ee_start = (s.ee_position(start.chart(), start.rates()).copy() if self._sees_ee
                         else np.zeros(3))  # fmt: skip
        speed = positive("max_speed", max_speed)
        yaw = positive("max_yaw_rate", max_yaw_rate)
        low, high = [-speed, -yaw], [speed, yaw]
        names = ["v", "w"]
        if self._has_ee:
            half = positive("ee_range", ee_range)
            low += list(self.ee_start - half)
            high += list(self.ee_start + half)
            names += ["ee_x", "ee_y", "ee_z"]
        self.action_names: tuple[str, ...] = tuple(names)
        self.action_space = spaces.Box(np.array(low), np.array(high), dtype=np.float64)
        self._plan: ReachPlan | None = None
        self._target = np.zeros(3)
        self._steps = 0
        self._q0_eq = q0_eq
        self._event: str | None = None

    # ------------------------------------------------------------------ helpers
    def _observe(self) -> np.ndarray:
        """Fill the observation from the plant (its chart and rates) and return a copy."""
        n, o = self._n, self._obs
        c, nu = self.stack.chart_rates()
        o[: 4 + n] = c[self._chart_idx]
        o[4 + n : 7 + 2 * n] = nu
        if self._sees_ee:
            o[7 + 2 * n :] = self.stack.ee_position(c, nu)
        return o.copy()

    def _info(self, obs: np.ndarray) -> dict:
        n = self._n
        err = float(np.linalg.norm(obs[7 + 2 * n :] - self._target)) if self._has_ee else 0.0
        return {"t": self.stack.t, "ee_error": err, "ee_target": self._target.copy(),
                "pitch_error": float(obs[3] - self._q0_eq), "q0_eq": self._q0_eq,
                "event": self._event}  # fmt: skip

    def _start(self) -> tuple[float, np.ndarray]:
        """The reset's pitch [rad] and posture [rad]: the nominal ones plus the seeded draw."""
        s, (dp, dq) = self.stack, self.init_noise
        posture = s.posture.copy()
        if dq > 0.0:
            posture += self.np_random.uniform(-dq, dq, self._n)
            np.clip(posture, s.robot.lower, s.robot.upper, out=posture)
        q0 = s.equilibrium_pitch(posture)
        if dp > 0.0:
            q0 += float(self.np_random.uniform(-dp, dp))
        return q0, posture

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode (class docstring: the start state and its seeded draw).

        Args:
            seed: seeds the environment's generator (None: keep drawing from it).
            options: unused.

        Returns:
            (observation, info).
        """
        super().reset(seed=seed)
        s = self.stack
        q0, posture = self._start()
        state = s.start_state(q0, posture)
        s.reset(state)
        self._q0_eq = s.equilibrium_pitch(posture)
        self._steps = 0
        self._event = None
        if self._has_ee:
            self._target[:] = s.ee_position(state.chart(), state.rates())
            self._plan = s.reach_plan(posture, self._target.copy())
            self._set_target()
        obs = self._observe()
        return obs, self._info(obs)

    def _set_action(self, action) -> np.ndarray:
        """Clip the action to the box and put it in the command and the end-effector task."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape or not np.all(np.isfinite(a)):
            raise TwmmInputError(
                f"action: expected {self.action_space.shape[0]} finite values "
                f"({', '.join(self.action_names)}), got {action!r}"
            )
        a = np.clip(a, self.action_space.low, self.action_space.high)
        cmd = self.stack.command
        cmd.v, cmd.w = float(a[0]), float(a[1])
        if self._has_ee:
            self._target[:] = a[2:5]
            self._set_target()
        return a

    def _set_target(self) -> None:
        """Hold the end effector at the target, and the arm CoG where the reach plan puts it
        for that target (with the CoG held, most arms cannot move their end effector)."""
        cog = None if self._plan is None else self._plan.cog_at(0.0, self._target)[0]
        self.stack.set_ee_target(self._target, cog)

    def step(self, action):
        """Hold ``action`` for ``control_every`` controller ticks on the plant.

        Args:
            action: ``[v, w, ee_x, ee_y, ee_z]`` (class docstring; clipped to the box).

        Returns:
            (observation, reward, terminated, truncated, info); info holds ``t`` [s],
            ``ee_error`` [m], ``ee_target`` [m] (vehicle frame), ``pitch_error`` [rad] (from
            the equilibrium pitch ``q0_eq``) and ``event`` (None, or what ended the episode).

        Raises:
            TwmmInputError: an action of the wrong size or not finite.
        """
        a = self._set_action(action)
        s, events = self.stack, self.terminate_on
        try:
            for _ in range(self.control_every):
                s.tick()
                self._event = s.event(events)
                if self._event is not None:
                    break
        except PlantError:
            self._event = "plant-error"
        self._steps += 1
        obs = self._observe()
        info = self._info(obs)
        reward = float(self.reward_fn(obs, a, info))
        terminated = self._event is not None
        truncated = not terminated and self._steps >= self.max_episode_steps
        return obs, reward, terminated, truncated, info


def _register() -> None:
    """Register :data:`ENV_IDS` (once per process)."""
    for robot, env_id in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=f"{__name__}:TwmmEnv", kwargs={"robot": robot})


_register()
