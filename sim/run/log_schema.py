"""The row layouts of a run's log: which columns a row has and how one tick makes its row.

The one runner (:func:`~.runner.run`) asks a layout for each tick's row, one list of floats
(the state, the torques, the plant's truth and the driver's values, :mod:`.driver`, in fixed
positions), which its :class:`~.runner.RowStream` copies into the block of rows it hands on
(one list copied in: cheaper a row than a slice per part), and, if the layout has one, its
``complete(block)`` for each block of rows before the block goes on: the columns such a layout
writes a block at a time (``start(state, per_tick)`` chooses: per_tick, every row whole when
made). Two layouts ship,
one per log a user reads today: :class:`PlanarRows` (the planar trajectory.csv,
docs/conventions.md section 6: the commanded torques, the plant's true arm CoG, the latter a
block at a time) and :class:`SpatialRows` (the 3D one, section 9: the torques as applied and
the wheels' ground forces).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from twmm_wbc.control.command import Torques
from twmm_wbc.robot.state import State, planar_names

from ..plant.contact import LIFT_OFF, OK, SLIP, WheelContact
from ..plant.protocol import StepInfo

__all__ = ["CONTACT_CODES", "PlanarRows", "SpatialRows", "log_columns", "log_columns3d"]

#: The ``contact`` column's codes.
CONTACT_CODES = {OK: 0, SLIP: 1, LIFT_OFF: 2}


def log_columns(n_arm: int, extra: Sequence[str] = ()) -> list[str]:
    """The names of the planar log's columns, in their order (docs/conventions.md, section 6).

    Args:
        n_arm: the number of arm joints.
        extra: columns after the standard ones (:func:`~.driver.estimator_columns`).
    """
    tau = [f"tau{i}" for i in range(1, n_arm + 1)]
    return ["t", *planar_names(n_arm), "tau_w", *tau, "q0_cmd", "x_cog", "z_cog", "x_cog_cmd",
            "z_cog_cmd", "v_cmd", *extra]  # fmt: skip


def log_columns3d(n_arm: int, extras: Sequence[str] = ()) -> list[str]:
    """The columns of a 3D run's log and trajectory.csv, in their order.

    t; the chart x, y, psi, q0, theta_r, theta_l, q1..qn; the rates v, dx, dy, dpsi, dq0,
    dtheta_r, dtheta_l, dq1..dqn; the torques applied tau_r, tau_l, tau1..taun; the ground
    forces N_r, N_l, Fx_r, Fy_r, Fx_l, Fy_l (vehicle frame: x longitudinal, y lateral) and
    ``contact`` (0 ok, 1 slip, 2 lift-off; :data:`CONTACT_CODES`); then the policy's
    ``extras`` (a controlled run's: :data:`~.control_policy.CONTROL_COLUMNS`,
    :data:`~.control_policy.EE_COLUMNS`).
    """
    q = [f"q{i}" for i in range(1, n_arm + 1)]
    dq = [f"dq{i}" for i in range(1, n_arm + 1)]
    tau = [f"tau{i}" for i in range(1, n_arm + 1)]
    return ["t", "x", "y", "psi", "q0", "theta_r", "theta_l", *q, "v", "dx", "dy", "dpsi", "dq0",
            "dtheta_r", "dtheta_l", *dq, "tau_r", "tau_l", *tau, "N_r", "N_l", "Fx_r", "Fy_r",
            "Fx_l", "Fy_l", "contact", *extras]  # fmt: skip


class PlanarRows:
    """The planar log's rows: t, the planar state, the commanded tau_w and arm torques, q0_cmd,
    the plant's true arm CoG (x_cog, z_cog, payload included), the CoG commands, v_cmd and the
    estimator's columns with ``payload_true`` (the plant's payload [kg]).

    Started ``per_tick`` (a plant whose model changes during the run, a live viewer), each
    row is whole when made. Else a row is the tick's values as they come, the state, the
    torques and the driver's values in its order, and :meth:`complete` makes a block of them
    whole: the columns in the order of ``names``, the plant's true arm CoG (one pass over the
    block's configurations, a Pinocchio call a row without the per-tick Python around it),
    the CoG that a "hold" command logs (tick 0's) and the plant's payload. The numbers are
    the same either way (the CoG is
    :meth:`~twmm_wbc.sim.plant.sagittal_model.PlanarRobot.arm_cog_position`'s, bit for bit).

    Args:
        robot: the plant's robot (its true arm CoG and payload).
        driver_columns: the driver's columns: q0_cmd, x_cog_cmd, z_cog_cmd, the estimator's,
            v_cmd (:class:`~.driver.ControllerDriver`).
        hold_cog: "x_cog" and/or "z_cog": that command column logs the plant's true CoG at
            t = 0 (a "hold" command), instead of the controller's estimate.

    Attributes:
        row: ``row(t, state, tau, info, contact, values) -> list[float]``, one tick's row
            (whole or as it comes, as :meth:`start` chose).
    """

    #: the row takes the torques as the driver gave them: the plant steps after it
    applied = False

    def __init__(self, robot, driver_columns: Sequence[str], hold_cog: Sequence[str] = ()):
        n = robot.n_arm
        self.robot = robot
        self.n = n
        self.extra = tuple(driver_columns[3:-1])
        self.names = names = log_columns(n, self.extra)
        self.hold_cog = tuple(hold_cog)
        self._hold_x, self._hold_z = "x_cog" in self.hold_cog, "z_cog" in self.hold_cog
        #: the driver's values that follow v_cmd in the row: the estimator's (values[3:-2])
        self._est_stop = -2 if self.extra else 3
        self._qr = np.zeros(2 + n)
        self._hold: tuple[float, float] | None = None
        self._cog = robot.arm_cog_position
        self.row = self._whole_row
        self._per_tick = True
        #: a row as it comes: t, the state, the torques (as a whole row), the driver's values
        #: (in the driver's order) and two NaN; ``_order``: a whole row's columns from there
        first = names.index("q0_cmd")
        raw = [*names[:first], *driver_columns, "x_cog", "z_cog"]
        self._order = np.array([raw.index(name) for name in names])
        self._first = first
        #: the columns of qr = [theta_w, q0, q...] and those a block is completed in
        qr_names = ("theta_w", "q0", *(f"q{i}" for i in range(1, n + 1)))
        self._qr_cols = np.array([names.index(c) for c in qr_names])
        self._cols = {c: names.index(c) for c in ("x_cog", "z_cog", "x_cog_cmd", "z_cog_cmd")}
        self._payload_col = names.index("payload_true") if self.extra else None
        self._nan2 = (math.nan, math.nan)

    def start(self, state: State, per_tick: bool = True) -> None:
        """Forget the last run's held CoG; ``per_tick``: every row whole when made (else
        :meth:`complete` makes a block whole)."""
        self._hold = None
        self._per_tick = per_tick
        self.row = self._whole_row if per_tick else self._raw_row

    def _raw_row(self, t: float, state: State, tau: Torques, info: StepInfo | None,
                 contact: WheelContact | None, values: list[float]) -> list[float]:  # fmt: skip
        """One tick's row as it comes (see the class docstring)."""
        return [t, state.x, state.theta_w, state.q0, *state.q.tolist(), state.dx, state.dq0,
                *state.dq.tolist(), tau.tau_w, *tau.tau_arm.tolist(), *values,
                *self._nan2]  # fmt: skip

    def _whole_row(self, t: float, state: State, tau: Torques, info: StepInfo | None,
                   contact: WheelContact | None, values: list[float]) -> list[float]:  # fmt: skip
        """One tick's row, all columns in the order of ``names``."""
        qr, q = self._qr, state.q
        th, q0 = state.theta_w, state.q0
        qr[0] = th
        qr[1] = q0
        qr[2:] = q
        x_cog, z_cog = self._cog(qr)
        hold = self._hold
        if hold is None:  # tick 0: the true CoG a "hold" command keeps
            hold = self._hold = (x_cog, z_cog)
        v = values  # (ControllerDriver's: a list)
        # the estimator's values and the plant's payload only with an estimator
        tail = [*v[3 : self._est_stop], self.robot.payload_mass] if self.extra else ()
        return [t, state.x, th, q0, *q.tolist(), state.dx, state.dq0, *state.dq.tolist(),
                tau.tau_w, *tau.tau_arm.tolist(), v[0], x_cog, z_cog,
                hold[0] if self._hold_x else v[1], hold[1] if self._hold_z else v[2], v[-1],
                *tail]  # fmt: skip

    def complete(self, block: np.ndarray) -> None:
        """Make the rows of ``block`` (rows x columns, as they came) whole, in place: the
        columns in the order of ``names``, the true arm CoG, the held CoG, the payload
        (nothing to do for rows made whole: ``per_tick``)."""
        if self._per_tick or not len(block):
            return
        block[:, self._first :] = block[:, self._order[self._first :]]
        xs, zs = self.robot.arm_cog_positions(block[:, self._qr_cols])
        cols = self._cols
        block[:, cols["x_cog"]] = xs
        block[:, cols["z_cog"]] = zs
        if self._hold is None:  # the run's first block: tick 0's CoG is the one held
            self._hold = (xs[0], zs[0])
        if self._hold_x:
            block[:, cols["x_cog_cmd"]] = self._hold[0]
        if self._hold_z:
            block[:, cols["z_cog_cmd"]] = self._hold[1]
        if self._payload_col is not None:
            block[:, self._payload_col] = self.robot.payload_mass


class SpatialRows:
    """The 3D log's rows (:func:`log_columns3d`): the state at t, the torques applied from t
    (after the plant's clipping), the ground forces at t under them (NaN, and ``contact`` NaN,
    on a plant that reports none: the sagittal plant), the driver's columns.

    Args:
        robot: the plant's robot (its wheel radius and track). driver_columns: the driver's.
    """

    #: the row takes the torques as applied and the ground forces: the plant steps first
    applied = True

    def __init__(self, robot, driver_columns: Sequence[str] = ()):
        self.robot = robot
        self.n = robot.n_arm
        self._R = robot.R
        self._W = getattr(robot, "W", 0.0)  # (a sagittal robot has none: it does not turn)
        self.names = log_columns3d(self.n, tuple(driver_columns))
        self._extras = len(driver_columns)
        self._unknown = (math.nan,) * 7

    def start(self, state: State, per_tick: bool = True) -> None:
        """Nothing is kept between runs (nor deferred: ``per_tick`` is for the layouts'
        one signature)."""

    def complete(self, block: np.ndarray) -> None:
        """Nothing to write: every row is whole when made."""

    def row(self, t: float, state: State, tau: Torques, info: StepInfo,
            contact: WheelContact | None, values: np.ndarray) -> list[float]:  # fmt: skip
        """One tick's row, all columns in the order of ``names``: the state, the torques, the
        forces, the driver's values."""
        s = state
        psi, v = s.psi, s.v
        dr, dl = s.wheel_rates(self._R, self._W)
        if contact is None:  # a plant without a contact report: unknown, not 0 ("ok")
            forces = self._unknown
        else:
            (fxr, fyr), (fxl, fyl) = contact.F_r, contact.F_l
            forces = (contact.N_r, contact.N_l, fxr, fyr, fxl, fyl, CONTACT_CODES[contact.status])
        row = [t, s.x, s.y, psi, s.q0, s.theta_r, s.theta_l, *s.q.tolist(), v,
               v * math.cos(psi), v * math.sin(psi), s.dpsi, s.dq0, dr, dl, *s.dq.tolist(),
               info.tau_r, info.tau_l, *info.tau_arm.tolist(), *forces]  # fmt: skip
        if self._extras:
            row += values.tolist() if isinstance(values, np.ndarray) else values
        return row
