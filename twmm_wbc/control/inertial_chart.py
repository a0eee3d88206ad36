"""How the inertial estimator reads the planar robot: the hooks of
:class:`~twmm_wbc.control.inertial_estimation.InertialRLS` that depend on the robot's chart
(its rates, the pitch and arm rows, the links' first-moment parameters, the payload axis, the
model's update after a write). The 3D robot's estimator overrides them
(:mod:`twmm_wbc.control.estimation`)."""

from __future__ import annotations

import numpy as np

from ..robot.planar_chart import _apply, _pin_state
from .inertial_regressor import link_axes, planar_moments
from .payload_regressor import payload_axis

__all__ = ["PlanarInertialChart"]


class PlanarInertialChart:
    """The planar robot's chart as :class:`~twmm_wbc.control.inertial_estimation.InertialRLS`
    sees it (a mixin: it reads the estimator's ``_robot``, ``_base``, ``axis`` and buffers)."""

    @staticmethod
    def _link_moments(robot, axes: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """Each link's modelled first moment along it about its joint [kg m]: its own mass
        times its CoM along it, and the mass beyond it times its length (:func:`link_axes`'s
        ``axes`` and ``lengths``)."""
        m, ids = robot.model, robot.arm_ids
        masses = np.array([m.inertias[j].mass for j in ids])
        own = np.array([m.inertias[j].mass * (m.inertias[j].lever @ u)
                        for j, u in zip(ids, axes, strict=True)])  # fmt: skip
        beyond = np.concatenate((np.cumsum(masses[::-1])[::-1][1:], [0.0]))
        return np.abs(own + beyond * lengths)

    # ------------------------------------------------------------------ the robot's chart
    # (a 3D robot's estimator overrides these: SpatialInertialRLS)
    #: the pitch rate's index in the rates the estimator is given (the planar reduced
    #: rates: theta_w, q0, arm); the arm's follow it
    _pitch_rate = 1
    #: whether the rows' covariance takes the pitch acceleration's error along its coupling
    #: (:func:`_rls_update`'s s2, u): measured on the Z1 (a 3D robot's estimator sets it);
    #: off on the planar robot, whose noisy-pitch study meets its target without it and whose
    #: estimates are pinned (tests/test_sagittal_parity.py)
    _weigh_pitch_accel = False

    def _payload_axis(self, robot) -> np.ndarray:
        """The last link's direction in the ``ee`` frame (:func:`payload_axis`)."""
        return payload_axis(robot)

    def _moment_parameters(self, base) -> tuple[list, list[str], np.ndarray, np.ndarray]:
        """The links' first-moment parameters of the planar robot: one along each link but
        the last (:func:`planar_moments`); their names, their modelled first moments about
        their joints [kg m] (the prior's and the bound's scale) and the links' lengths [m]
        (the rate's)."""
        n = base.n_arm
        axes, lengths = link_axes(base, self.axis)
        moments = self._link_moments(base, axes, lengths)[: n - 1]
        names = [f"link{k + 1}_ds" for k in range(n - 1)]
        return planar_moments(axes), names, moments, lengths[: n - 1]

    def _torque_rows(self, base) -> np.ndarray:
        """Pinocchio's velocity indices of the pitch and the arm joints."""
        return np.concatenate(([base.idx_pitch], base.idx_arm)).astype(np.int64)

    def _rates(self, meas) -> np.ndarray:
        """The rates of a measurement as :meth:`update` receives them (planar: reduced)."""
        return meas.reduced(self._robot.R)[1]

    def _gate_lever(self) -> float:
        """The base's acceleration per unit of the first rate's [m] (planar: R)."""
        return self._robot.R

    def _configure(self, qr: np.ndarray, vr: np.ndarray) -> None:
        """Pinocchio's q, v and the mean acceleration a (``self._q``, ``_v``, ``_a``) of the
        state (qr, vr) and the mean rate change ``self._ar``."""
        ch = self._base.chart
        _pin_state(ch.S, qr, vr, ch.lin, ch.rot, self._q, self._v)
        _apply(ch.S, self._ar, self._a)

    def _model_written(self) -> None:
        """Take up the inertias just written into the model (its masses)."""
        self._robot._mass_properties()
