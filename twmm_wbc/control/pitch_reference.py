"""The pitch reference of a :class:`~twmm_wbc.control.controller.Controller`'s tick.

:class:`PitchReference` is a base class of the controller, not used alone. In pitch mode the
reference is the command's (q0, dq0, ddq0); in velocity mode the
:class:`~twmm_wbc.control.velocity.VelocityLoop` makes it from the path length and speed of the
point a lever above the axle (the balance's slow coordinate) about the equilibrium pitch of the
arm's command; while the measurement guard asks for it, a controlled stop (velocity mode at rest),
then a hand-back to the command.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from ..compiled.kernels import slow_coordinates
from ..robot.equilibrium import cog_equilibrium_pitch, cog_equilibrium_rates
from ..robot.state import State
from ..validation import as_scalar
from .command import Command
from .velocity import DLEAN, EQ_PLAN, LEAN_FF, PLAN, follow_equilibrium

__all__ = ["PitchReference"]


class PitchReference:
    """The controller's pitch reference: pitch mode, velocity mode, the controlled stop (a
    base of :class:`~twmm_wbc.control.controller.Controller`; it reads the loop, the task and the
    buffers the controller's ``__init__`` and ``reset`` set)."""

    def _equilibrium_pitch(self, x: float | None = None) -> float:
        """The pitch that balances with zero wheel torque at the arm's current command (its
        CoG x [m] ``x``, default the task's of this tick)."""
        r = self.robot
        if self._task is None:
            return r.static_equilibrium_pitch(self._posture)
        key = (float(self._task.cog3[0]) if x is None else x, r.body_mass, r.arm_mass)
        if key != self._eq_key:  # the x command or a payload moved: recompute
            self._eq_key = key
            self._eq_pitch = cog_equilibrium_pitch(key[1], self._body_com, key[2], key[0])
        return self._eq_pitch

    def _slow(self, c: Sequence[float], nu: Sequence[float]) -> tuple[float, float]:
        """The path length and speed the velocity loop feeds back [m, m/s]: those of the point
        a lever L = R / beta above the axle, s + L (q0 - lean) and v + L (dq0 - dq0_p), whose
        acceleration by eq. 32 does not depend on the wheel acceleration (docs/robot-3d.md,
        "Velocity mode on a tall robot"); lean is the planned pitch (:meth:`_planned_pitch`:
        the equilibrium's planned motion and what the speed reference asks for its
        acceleration) and dq0_p the pitch reference's rate from the equilibrium's motion and
        that lean alone (:func:`~twmm_wbc.control.velocity.follow_equilibrium`): planned leaning the
        loop must neither damp nor take for a drive. ``c``, ``nu``: the chart and rates
        (arrays, or the tick's lists of floats)."""
        return slow_coordinates(self.robot.R, self.lever, self._s0, c, nu,
                                self._planned_pitch(), float(self._eq_follow[DLEAN]))  # fmt: skip

    def _planned_pitch(self) -> float:
        """The pitch [rad] the lever point is measured about: with a planned lean
        (:attr:`~twmm_wbc.control.velocity.VelocityLoop.lean_planned`) the equilibrium's planned
        pitch (state[EQ_PLAN]: its commanded rate integrated) and the speed reference's lean, else
        that lean alone (0 when nothing is planned; :mod:`twmm_wbc.control.velocity`)."""
        st = self.velocity_loop.state
        if self.velocity_loop.lean_planned:
            return float(st[EQ_PLAN] + st[LEAN_FF])
        return float(st[LEAN_FF])

    def _equilibrium_rates(self) -> tuple[float, float]:
        """The rate and acceleration of the equilibrium pitch [rad/s, rad/s^2] from the CoG
        task's x command (zero when it has no rate: a held or stepped target)."""
        task = self._task
        dx, ddx = task.x_rates()
        if (dx == 0.0 and ddx == 0.0) or self.sagittal:  # (sagittal: the planar loop's lean)
            return 0.0, 0.0
        r = self.robot
        return cog_equilibrium_rates(r.body_mass, self._body_com, r.arm_mass,
                                     float(task.cog3[0]), dx, ddx)  # fmt: skip

    def _pitch_reference(self, cmd: Command, c, nu) -> None:
        """The pitch reference of this tick into ``_ref``: the command's (pitch mode) or the
        velocity loop's on :meth:`_slow` of the chart ``c`` and rates ``nu``."""
        ref = self._ref
        if cmd.v is None:
            q0, dq0, ddq0 = cmd.q0, cmd.dq0, cmd.ddq0
            q0 = 0.0 if q0 is None else q0
            dq0 = 0.0 if dq0 is None else dq0
            ddq0 = 0.0 if ddq0 is None else ddq0
            if not (isinstance(q0, float) and isinstance(dq0, float)
                    and isinstance(ddq0, float) and math.isfinite(q0 + dq0 + ddq0)):  # fmt: skip
                q0 = as_scalar("command.q0", q0)  # (checked one by one, naming a bad one)
                dq0 = as_scalar("command.dq0", dq0)
                ddq0 = as_scalar("command.ddq0", ddq0)
            if self._handover:  # back from a controlled stop: smoothly to the command
                self._handover = not self.velocity_loop.follow(q0, ref)
                return
            mv = self._ref_mv  # (the reference's memory: a memoryview's item write is cheaper)
            mv[0], mv[1], mv[2] = q0, dq0, ddq0
            return
        loop = self.velocity_loop
        if self._task is not None:
            self.q0_eq = loop.q0_eq = self._equilibrium_pitch()
            loop.dq0_eq, loop.ddq0_eq = self._equilibrium_rates()
            follow_equilibrium(float(loop.gains.omega_f), self.dt, self._eq_follow, loop.q0_eq,
                               loop.dq0_eq, loop.ddq0_eq, float(loop.state[PLAN]),
                               self._eq_out)  # fmt: skip
        if loop.lean_planned:  # the equilibrium's planned motion (VelocityLoop)
            loop.state[EQ_PLAN] += loop.dq0_eq * self.dt
        s, v = self._slow(self._c, self._nu)
        loop.pitch_reference(s, v, self._speed_command(cmd.v), ref)

    @staticmethod
    def _speed_command(v: object) -> float:
        """The command's speed v [m/s], checked finite."""
        if isinstance(v, float) and math.isfinite(v):
            return v
        return as_scalar("command.v", v)

    def _stop_command(self, meas: State, cmd: Command) -> Command:
        """The command of a controlled stop while the guard says so (velocity mode at rest,
        the heading held, the arm's command kept); after it, ``cmd`` with a hand-back."""
        if not self.guard.stopping:  # the samples are good again: hand back to the command
            self._stopping = False
            self._handover = cmd.v is None
            return cmd
        if not self._stopping and cmd.v is None:  # the loop starts from pitch mode
            st = self.velocity_loop.state
            st[LEAN_FF] = 0.0  # the loop restarts: no lean planned, about this equilibrium
            st[EQ_PLAN] = self.q0_eq
            s, v = self._slow(meas.chart(), meas.rates())
            self.velocity_loop.reset(s, v, float(self._ref[0]), self.q0_eq)
        self._stopping = True
        names = {f.name for f in dataclasses.fields(cmd)}
        stop = {"v": 0.0, "q0": None, "dq0": None, "ddq0": None}
        if "w" in names:
            stop["w"] = None
        return dataclasses.replace(cmd, **stop)
