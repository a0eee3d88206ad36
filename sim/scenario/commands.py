"""A scenario's ``[commands]``, one parser for every robot and plant.

The keys mean the same in every file: ``q0`` the pitch, ``v`` the speed, ``x_cog``, ``y_cog``,
``z_cog`` the arm CoG in the vehicle frame, each absolute unless its table says ``about``
(:data:`~.signals.TARGET_REFERENCES`); ``w`` the yaw rate, ``waypoints`` and
``[[commands.ee]]`` (:mod:`.controlled`) and the open-loop torques ``tau_r``,
``tau_l``, ``arm`` apply on a 3D plant only and are refused on the sagittal one, naming the key
and why (:data:`~.tables.ONLY_ON`). On a 3D plant a file is either torque-scheduled
or controlled (:func:`controlled`).
"""

from __future__ import annotations

import dataclasses

from .controlled import CONTROLLER_KEYS, Control3D, parse_control
from .ranges import RANGES, Limits, Range, ScenarioError, check_keys, show
from .signals import TARGET_REFERENCES, Signal, parse_signal
from .tables import Target, refuse_elsewhere

__all__ = ["ARM_GRAVITY_HOLD", "COMMAND_KEYS", "TORQUE_KEYS", "controlled", "parse_commands"]

#: ``[commands] arm``: the arm's gravity torques at the current state, every tick
ARM_GRAVITY_HOLD = "gravity-hold"
#: the open-loop torque schedule's commands (a 3D plant's)
TORQUE_KEYS = ("tau_r", "tau_l", "arm")
#: the controller's commands (the sagittal plant's: q0, v, x_cog, z_cog)
_CONTROLLED = ("v", "w", "q0", "x_cog", "y_cog", "z_cog", "ee", "waypoints")
_SAGITTAL = ("q0", "v", "x_cog", "z_cog")
#: every key of ``[commands]``
COMMAND_KEYS = (*_CONTROLLED, *TORQUE_KEYS)


def parse_commands(p: str, cmds, ctrl_given: dict, controller: dict, lim: Limits,
                   target: Target, duration: float) -> tuple[dict, Control3D | None]:  # fmt: skip
    """[commands] for ``target``'s plant.

    Args:
        p: the scenario's key path; cmds: the table; ctrl_given: the ``[controller]`` table as
            written; controller: it parsed (:func:`~.tables.parse_controller`);
            lim: the robot's limits; target: the robot and plant; duration: the run's [s].

    Returns:
        (the signals by key: the sagittal plant's or a torque schedule's; the 3D controller's
        settings and commands, or None).

    Raises:
        ScenarioError: an unknown key, one that does not apply on the plant, a mix of the
            torque schedule and the controller, a bad signal (naming the key path).
    """
    check_keys(f"{p}.commands", cmds, COMMAND_KEYS)
    refuse_elsewhere(f"{p}.commands", "commands", cmds, target)
    if target.sagittal:
        return _sagittal(p, cmds, lim), None
    if not controlled(p, cmds, ctrl_given):
        return _torques(p, cmds, lim), None
    settings = {k: v for k, v in controller.items() if k != "fall_limit_deg"}
    return {}, parse_control(p, cmds, settings, lim, target.model, duration, target.robot)


def _sagittal(p: str, cmds: dict, lim: Limits) -> dict:
    """The sagittal plant's commands as :class:`Signal` s, their values within RANGES."""
    if "q0" in cmds and "v" in cmds:
        raise ScenarioError(f"{p}.commands: give q0 (pitch mode) or v (velocity mode), not both")
    commands = {}
    for key in _SAGITTAL:
        if key in cmds:
            commands[key] = parse_signal(
                f"{p}.commands.{key}", cmds[key], angle=key == "q0",
                allow_hold=key in ("x_cog", "z_cog"), level=RANGES[f"commands.{key}"], limits=lim,
                about=TARGET_REFERENCES.get(key, ()),
            )  # fmt: skip
    return commands


def controlled(p: str, cmds: dict, ctrl: dict) -> bool:
    """Whether a scenario on a 3D plant is a controlled one (the controller's commands or
    settings); refuse a mix with the open-loop torque schedule, naming the keys of both."""
    torque = sorted(k for k in cmds if k in TORQUE_KEYS)
    control = sorted(k for k in cmds if k in _CONTROLLED)
    settings = sorted(k for k in ctrl if k in CONTROLLER_KEYS)
    if torque and (control or settings):
        other = f"{p}.commands.{control[0]}" if control else f"{p}.controller.{settings[0]}"
        raise ScenarioError(
            f"{p}.commands.{torque[0]}: an open-loop torque ({', '.join(torque)}) and the 3D "
            f"controller ({other}) cannot be mixed: a 3D scenario is either torque-scheduled "
            "([commands] tau_r, tau_l, arm) or controlled ([commands] v, w, q0, x_cog, y_cog, "
            "z_cog, ee, waypoints and the [controller] table)"
        )
    return bool(control or settings)


def _indexed(r: Range, i: int) -> Range:
    """``r`` with its relative bounds taken at index ``i`` (for a per-joint signal)."""
    lo = (lambda lim, _: r.lo(lim, i)) if callable(r.lo) else r.lo
    hi = (lambda lim, _: r.hi(lim, i)) if callable(r.hi) else r.hi
    return dataclasses.replace(r, lo=lo, hi=hi)


def _torque(path: str, spec, level: Range, lim: Limits) -> Signal:
    """A torque signal (no ``hold``: a torque has no value to keep)."""
    return parse_signal(path, spec, level=level, limits=lim)


def _torques(p: str, cmds: dict, lim: Limits) -> dict:
    """The open-loop schedule: ``tau_r``, ``tau_l`` [N m] and ``arm`` (:data:`ARM_GRAVITY_HOLD`
    or one torque signal per joint)."""
    level = RANGES["commands.tau_r/tau_l"]
    out: dict = {k: _torque(f"{p}.commands.{k}", cmds.get(k, 0.0), level, lim)
                 for k in ("tau_r", "tau_l")}  # fmt: skip
    arm = cmds.get("arm", ARM_GRAVITY_HOLD)
    path = f"{p}.commands.arm"
    if isinstance(arm, str):
        if arm != ARM_GRAVITY_HOLD:
            raise ScenarioError(
                f"{path}: {show(arm)} is not {ARM_GRAVITY_HOLD!r} or a list of {lim.n_arm} "
                "torque signals [N m], one per arm joint"
            )
        out["arm"] = ARM_GRAVITY_HOLD
    elif isinstance(arm, list) and len(arm) == lim.n_arm:
        rng = RANGES["commands.arm[i]"]
        out["arm"] = tuple(_torque(f"{path}[{i}]", s, _indexed(rng, i), lim)
                           for i, s in enumerate(arm))  # fmt: skip
    else:
        raise ScenarioError(
            f"{path}: expected {ARM_GRAVITY_HOLD!r} or a list of {lim.n_arm} torque signals "
            f"[N m], one per arm joint, got {show(arm)}"
        )
    return out
