"""The base's nominal motion a reach is planned against: the speed and yaw-rate commands
through the velocity loop's reference model (its rate limit, the lean it takes to accelerate),
integrated (:func:`nominal_base`), and the loop's lean gain with a CoG task
(:func:`plan_lean_gain`); :mod:`twmm_wbc.planning.reach` sees a world-frame window from it."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..control.velocity import LEAN, VelocityGains, VelocityLoop, lean_filter
from ..errors import TwmmInputError
from ..robot.robot import Robot
from ..robot.state import State
from .trajectory import Trajectory

__all__ = ["NOMINAL_DT", "nominal_base", "plan_lean_gain"]

#: the nominal base's sample time [s]
NOMINAL_DT = 1e-3

Command1D = Callable[[float], float]


def _signal(name: str, value) -> Command1D | None:
    """A command as t [s] -> its value: None, a number, a scalar Trajectory or a callable
    returning the value or a (value, rate, acceleration) tuple (a scenario signal)."""
    if value is None:
        return None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):
            raise TwmmInputError(f"{name}: a finite number, got {value!r}")
        const = float(value)
        return lambda t: const
    if isinstance(value, Trajectory):
        if not value.scalar:
            raise TwmmInputError(f"{name}: a scalar Trajectory, got a vector one")
        return value.position
    if callable(value):
        return lambda t: _first(value(t))
    raise TwmmInputError(f"{name}: a number, a Trajectory or t -> value, got {type(value)}")


def _first(x) -> float:
    return x[0] if isinstance(x, tuple) else x


def nominal_base(state: State, t_end: float, gains: VelocityGains, gravity: float,
                 dt: float = NOMINAL_DT, v=None, w=None, t0: float = 0.0,
                 lean_gain: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The base's nominal path as the velocity loop's reference model makes it.

    The speed command goes through the loop's own speed reference
    (:meth:`~twmm_wbc.control.velocity.VelocityLoop.reference`: within ``gains.max_accel`` [m/s^2],
    jerk limited by ``gains.max_jerk``); the lean is the one it asks, atan(lean_gain a_ref /
    g) with its lead, through the loop's lean filter (``gains.omega_f``); in pitch mode
    (``v`` None) the base stays and does not lean.

    Args:
        state: the start state. t_end: the path's length in time [s] from ``t0``.
        gains: the controller's velocity-loop gains. gravity: [m/s^2]. dt: the sample time [s].
        v: the speed command [m/s] (a number, a Trajectory or t -> value; None: pitch mode).
        w: the yaw-rate command [rad/s] (the same forms; None: 0).
        t0: the commands' time at the start [s].
        lean_gain: the loop's :attr:`~twmm_wbc.control.velocity.VelocityLoop.lean_gain` (the
            controller sets it at reset; :func:`plan_lean_gain`).

    Returns:
        The times from ``t0`` [s], (x, y, psi) per time [m, m, rad] and the lean beyond the
        equilibrium [rad].
    """
    v_of, w_of = _signal("v", v), _signal("w", w)
    t = dt * np.arange(math.ceil(t_end / dt) + 2)
    pose = np.empty((len(t), 3))
    lean = np.zeros(len(t))
    x, y, psi, speed = state.x, state.y, state.psi, state.v
    wf = float(gains.omega_f)
    loop = VelocityLoop(gains, dt, gravity)  # its speed reference alone
    loop.reset(0.0, speed, 0.0, 0.0)
    loop.lean_gain = lean_gain
    filt, out = np.zeros(8), np.zeros(3)  # the loop's lean filter (LEAN, DLEAN of its state)
    for k, tk in enumerate(t):
        pose[k] = (x, y, psi)
        lean[k] = filt[LEAN]
        target = 0.0
        if v_of is not None:
            speed, target = loop.reference(v_of(t0 + tk))
        lean_filter(wf, dt, filt, target, out)
        x += speed * math.cos(psi) * dt
        y += speed * math.sin(psi) * dt
        psi += (0.0 if w_of is None else w_of(t0 + tk)) * dt
    return t, pose, lean


def plan_lean_gain(robot: Robot, state: State) -> float:
    """The velocity loop's lean gain [-] the controller sets at reset with a CoG task from
    ``state`` (g over :meth:`~twmm_wbc.robot.sagittal.SagittalView.lean_acceleration`): the CoG
    plan is made with a CoG task."""
    view = robot.sagittal
    return robot.gravity / view.lean_acceleration(view.reduced(state)[0], cog_held=True)
