"""The end-effector task in 3D: its position and orientation, below the CoG task, in the CoG
task's null space.

Priority by the recursive null-space projection: with the CoG task's solution q_ddot_1 (its own
null-space term, the posture, inside it) and its W-weighted projector P1 = I - J1+ J1,

    q_ddot = q_ddot_1 + (J2 P1)+ (b2 - J2 q_ddot_1)

with (J2 P1)+ = W^-1 (J2 P1)^T (J2 P1 W^-1 (J2 P1)^T + lambda^2 I)^-1 and
b2 = a_ref - J2_dot q_dot. The correction lies in the range of P1 W^-1, so J1 q_ddot is the
CoG task's exactly: the end effector never moves the CoG off its target, and when the two
conflict (or the arm has too few joints for both) the end effector gives. The posture stays
the lowest task, the part of q_ddot_1 neither task uses. The tick's arithmetic is the kernels
of :mod:`twmm_wbc.compiled.ee_kernels`.

The target (:meth:`EETask.set_target`) is a point in the world frame or the vehicle frame (or a
:class:`~twmm_wbc.planning.trajectory.Trajectory` of points, read at the time given). A
world point is brought into the vehicle frame every tick with the frame's motion: its
velocity relative to the turning frame, -(v, 0, 0) - w x p, and its acceleration with the
frame's (dv, v w, 0), the Coriolis and centrifugal terms and dw x p.

An orientation (``set_target(..., orientation=...)``: a rotation matrix or a quaternion
(w, x, y, z), in the same frame as the point) adds the three angular rows of the end effector's
Jacobian to the same level as the position's, one damped least-squares solve of six rows in the
CoG task's null space, the angular rows scaled by sqrt(``w_rot``): where the arm has the
joints for both (a roll about the tool axis, a wrist) both are met exactly; where it has not,
``w_rot`` says how much orientation is worth against position (the default 1: 1 rad/s^2
against 1 m/s^2). The orientation error is the rotation vector log(R_target R^T) in the vehicle
frame's axes; its reference acceleration alpha_t + kv_rot (omega_t - omega) + kp_rot e. A world
orientation is seen from the vehicle frame as Rz(psi)^T R_target, its angular velocity relative
to the turning frame Rz^T Omega - w z and its acceleration Rz^T Omega_dot - w z x Rz^T Omega -
dw z. Without an orientation the task is the position's alone, the tick unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..compiled.ee_kernels import ee_pose_tick, ee_tick
from ..compiled.packed import KeptArrays, kept_arrays
from ..errors import TwmmInputError
from ..planning.trajectory import Trajectory
from ..validation import as_vector, non_negative, one_of, positive_fields
from .rotations import as_rotation

if TYPE_CHECKING:  # pragma: no cover
    from ..robot.terms import Terms

#: Frames a target can be given in.
FRAMES = ("world", "vehicle")


@dataclass(frozen=True)
class EETaskGains:
    """Parameters of the end-effector task.

    Attributes:
        kp [1/s^2], kv [1/s]: the position PD in the vehicle frame.
        damping [m/s^2]: lambda of the damped inverse (near the arm's reach, a singular
            J2 P1 gives a bounded, not an infinite, acceleration).
        kp_rot [1/s^2], kv_rot [1/s]: the orientation PD (with an orientation target).
        w_rot [m^2/rad^2]: the orientation rows' weight against the position rows' (1) in
            the one damped least-squares solve (module docstring).
    """

    kp: float = 400.0
    kv: float = 40.0
    damping: float = 0.05
    kp_rot: float = 400.0
    kv_rot: float = 40.0
    w_rot: float = 1.0

    def __post_init__(self) -> None:
        positive_fields(self, "kp", "kv", "kp_rot", "kv_rot", "w_rot")
        non_negative("damping", self.damping)


class EETask(KeptArrays):
    """The end-effector pose task: a position, and optionally an orientation (module docstring).

    Its arrays are kept (:class:`~twmm_wbc.compiled.packed.KeptArrays`): the compiled tick
    runs the task's kernels on them in place (:func:`~twmm_wbc.compiled.tick.ee_step`), with
    the same arithmetic as :meth:`step`.

    Args:
        n_arm: arm joints; m1: the CoG task's rows; gains: parameters.
    """

    #: the arrays a compiled tick keeps in its buffer: the gains (kp, kv, kp_rot, kv_rot,
    #: w_rot, damping), the target's (position, rates), rotation and angular rates, the
    #: errors, the references, the work arrays and the solution
    KEPT = kept_arrays(gains="_gains6", target="_target", rtarget="_rtarget",
                       wtarget="_wtarget", err="err", err_rot="err_rot", b2="_b2", b6="_b6",
                       work="_work", work6="_work6", out="_out",
                       flags="_flags")  # fmt: skip

    def __init__(self, n_arm: int, m1: int, gains: EETaskGains | None = None):
        self.gains = g = gains or EETaskGains()
        n1 = 1 + n_arm
        self._target = np.zeros(9)
        #: (world, oriented) as 1.0/0.0: the compiled tick reads them in the buffer
        self._flags = np.array([1.0, 0.0])
        self.active = False
        self.err = np.zeros(3)
        self._b2 = np.zeros(3)
        # the orientation: its target rotation and (angular velocity, acceleration), the error
        self._rtarget = np.eye(3)
        self._wtarget = np.zeros(6)
        self.err_rot = np.zeros(3)
        self._b6 = np.zeros(6)
        self._gains6 = np.array([g.kp, g.kv, g.kp_rot, g.kv_rot, g.w_rot, g.damping])
        # ee_pose_tick's work arrays: A1, A1inv (m1 x m1), C, D (6 x m1), J2P1 (6 x n1), A2,
        # L (6 x 6), r, y (6), then J2 (6 x n1), E (3 x 3)
        self._work6 = np.zeros(2 * m1 * m1 + 12 * m1 + 12 * n1 + 93)
        # packed_correction's work arrays (ee_tick): A1, A1inv (m1 x m1), C, D
        # (3 x m1), J2P1 (3 x n1), A2, L (3 x 3), r, y (3)
        self._work = np.zeros(2 * m1 * m1 + 6 * m1 + 3 * n1 + 24)
        self._out = np.zeros(n1)
        self.ok = True
        self._kp, self._kv, self._damping = g.kp, g.kv, g.damping

    def set_target(self, position, velocity=None, acceleration=None,
                   frame: str = "world", t: float | None = None, *, orientation=None,
                   angular_velocity=None, angular_acceleration=None) -> None:  # fmt: skip
        """Hold the end effector's origin at ``position`` [m] (with its ``velocity`` [m/s]
        and ``acceleration`` [m/s^2], None = 0) in the ``frame`` "world" or "vehicle", and
        with an ``orientation`` its frame's rotation too (None: position only, as before).

        Args:
            position: the point [m], or a 3-vector :class:`~twmm_wbc.planning.trajectory.Trajectory`
                [m] whose position, velocity and acceleration at ``t`` are the target
                (``velocity`` and ``acceleration`` then None).
            velocity, acceleration: the point's rates [m/s, m/s^2] (None = 0).
            frame: "world" or "vehicle".
            t: the time [s] at which a trajectory is read (only with a trajectory).
            orientation: the end-effector frame's rotation in ``frame``: a 3 x 3 rotation
                matrix or a unit quaternion (w, x, y, z); None = no orientation rows.
            angular_velocity, angular_acceleration: its rates [rad/s, rad/s^2] in ``frame``'s
                axes (None = 0; only with an orientation).

        Raises:
            TwmmInputError: a bad frame, vector, rotation, a trajectory without ``t`` (or with
                rates), or angular rates without an orientation.
        """
        one_of("frame", frame, FRAMES)
        if isinstance(position, Trajectory):
            if t is None or velocity is not None or acceleration is not None:
                raise TwmmInputError(
                    "t: a Trajectory target is read at the time t [s] (set_target(traj, "
                    "t=...)), and gives its own velocity and acceleration (leave them None)"
                )
            position, velocity, acceleration = position.at(t)
        elif t is not None:
            raise TwmmInputError("t: only a Trajectory target is read at a time; got a point")
        p = as_vector("position", position, 3)
        vel = 0.0 if velocity is None else as_vector("velocity", velocity, 3)
        acc = 0.0 if acceleration is None else as_vector("acceleration", acceleration, 3)
        self._set_orientation(orientation, angular_velocity, angular_acceleration)
        tgt = self._target
        tgt[0:3], tgt[3:6], tgt[6:9] = p, vel, acc
        self.world = frame == "world"
        self.active = True

    def _set_orientation(self, orientation, angular_velocity, angular_acceleration) -> None:
        """The orientation part of :meth:`set_target` (checked before anything is kept)."""
        if orientation is None:
            if angular_velocity is not None or angular_acceleration is not None:
                raise TwmmInputError("orientation: angular_velocity and angular_acceleration "
                                     "need an orientation target")  # fmt: skip
            self.oriented = False
            self.err_rot[:] = 0.0
            return
        rot = as_rotation("orientation", orientation)
        zero = np.zeros(3)
        wv = (
            zero if angular_velocity is None else as_vector("angular_velocity", angular_velocity, 3)
        )
        wa = (zero if angular_acceleration is None
              else as_vector("angular_acceleration", angular_acceleration, 3))  # fmt: skip
        self._wtarget[0:3], self._wtarget[3:6] = wv, wa
        self._rtarget[:] = rot
        self.oriented = True

    def clear_target(self) -> None:
        """Stop the task (the arm's null space goes back to the posture)."""
        self.active = False
        self.oriented = False
        self.err[:] = 0.0
        self.err_rot[:] = 0.0

    @property
    def world(self) -> bool:
        """Whether the target is in the world frame (else the vehicle frame's)."""
        return self._flags[0] != 0.0

    @world.setter
    def world(self, value: bool) -> None:
        self._flags[0] = 1.0 if value else 0.0

    @property
    def oriented(self) -> bool:
        """Whether the target has an orientation (the pose task)."""
        return self._flags[1] != 0.0

    @oriented.setter
    def oriented(self, value: bool) -> None:
        self._flags[1] = 1.0 if value else 0.0

    @property
    def target(self) -> np.ndarray:
        """(position, velocity, acceleration) of the target (a copy)."""
        return self._target.copy()

    @property
    def solution(self) -> np.ndarray:
        """The accelerations over (q0, arm) of the last tick [rad/s^2] (a view)."""
        return self._out

    @property
    def orientation(self) -> np.ndarray | None:
        """The target rotation matrix (a copy; None without an orientation target)."""
        return self._rtarget.copy() if self.oriented else None

    def step(self, terms: Terms, c, nu, dq, dv, dw, J1, w_inv, qdd1) -> np.ndarray:
        """The accelerations over (q0, arm) with the task below the CoG task's (a buffer).

        Args:
            terms: the tick's :class:`~twmm_wbc.robot.terms.Terms` (with the end
                effector); c, nu: chart and rates; dq: rates over (q0, arm); dv, dw: the
                frame's accelerations [m/s^2, rad/s^2]; J1, w_inv, qdd1: the CoG task's rows,
                weights and solution.
        """
        if self.oriented:
            self.ok = ee_pose_tick(self._gains6, self.world, c, nu, terms.robot.R, dv, dw,
                                   self._target, self._rtarget, self._wtarget, terms.ee_pos,
                                   terms.ee_rot, terms.ee_J, terms.ee_dJdq, dq, self.err,
                                   self.err_rot, self._b6, J1, w_inv, qdd1, self._work6,
                                   self._out)  # fmt: skip
            return self._out
        self.ok = ee_tick(self._kp, self._kv, self.world, c, nu, terms.robot.R, dv, dw,
                          self._target, terms.ee_pos, terms.ee_J, terms.ee_dJdq, dq, self.err,
                          self._b2, J1, w_inv, qdd1, self._damping, self._work,
                          self._out)  # fmt: skip
        return self._out

    #: :meth:`log`'s entries, in its order
    log_names = ("ee_err", "ee_ex", "ee_ey", "ee_ez", "ee_rot_err")

    def _log_values(self) -> tuple[float, ...]:
        """The values of :attr:`log_names` of the last tick."""
        e, r = self.err, self.err_rot
        return (float(math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2)), float(e[0]), float(e[1]),
                float(e[2]), float(math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)))  # fmt: skip

    def log(self) -> dict[str, float]:
        """The position error [m] and the orientation error's angle [rad] of the last tick
        (0 without a target, or without an orientation)."""
        return dict(zip(self.log_names, self._log_values(), strict=True))

    def log_into(self, out: np.ndarray | list[float], start: int = 0) -> None:
        """:meth:`log`'s values into ``out[start:start + 5]`` (an array or a list)."""
        out[start : start + 5] = self._log_values()


__all__ = ["EETask", "EETaskGains"]
