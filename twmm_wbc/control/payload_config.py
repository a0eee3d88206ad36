"""The settings of the payload estimator: :class:`PayloadRLSConfig` (its measurement, gate,
forgetting, prior, bounds, reset on a jump and the rate of what it writes into the model) of
:class:`~twmm_wbc.control.estimation.SpatialPayloadRLS`; the inertial estimator's extend them."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import TwmmInputError
from ..validation import positive_fields

__all__ = ["MEASUREMENTS", "PayloadRLSConfig"]

#: What an update of the payload estimator compares (:attr:`PayloadRLSConfig.measurement`):
#: the window's mean arm torque with the payload's inertial torques, or the last tick's torque
#: against the gravity regressor.
MEASUREMENTS = ("window", "tick")


@dataclass(frozen=True)
class PayloadRLSConfig:
    """Settings of :class:`~twmm_wbc.control.estimation.SpatialPayloadRLS`.

    Attributes:
        measurement: ``"window"`` (the mean of the arm torques applied over the update's
            window against the model's torques at the window's mean acceleration, the
            payload's inertial torques in the regressor) or ``"tick"`` (the last tick's torque
            against the gravity regressor alone: the paper robot's estimator as its runs are
            pinned); None: the robot's (``"window"`` on a 3D robot, ``"tick"`` on a robot
            driven through its sagittal view; :meth:`ControllerConfig.for_robot
            <twmm_wbc.control.config.ControllerConfig.for_robot>`). The inertial estimator's
            measurement is its kind's and does not read it.
        period: ticks between two updates (the payload is slow: 20 ms is plenty, and each
            update costs two Pinocchio calls).
        forgetting: lambda per update [-]; the memory is about period dt / (1 - lambda) [s].
        max_mass_factor: upper bound of the mass, times the arm's own mass [-].
        max_offset [m]: bound of |d|, the offset along the last link.
        max_rate [rad/s]: quasi-static gate on the arm joint rates and the pitch rate.
        max_joint_accel [rad/s^2]: gate on the measured pitch and arm accelerations (mean over
            the ``period`` ticks since the last update): with ``"tick"`` the torque is the last
            tick's, the acceleration a mean, which agree only while the accelerations change
            slowly.
        max_base_accel [m/s^2]: gate on the measured base acceleration (likewise).
        prior_std_mass [kg], prior_std_moment [kg m]: prior (and reset) standard deviations.
        torque_std [N m]: the measurement's noise (the dynamics the gate lets through).
        jump_torque [N m], jump_count: change detection: the prediction error above it for
            that many updates in a row resets the covariance to the prior.
        converged_std [kg]: the mass's standard deviation below which, after
            ``min_updates`` updates since the last reset, the estimate counts as converged.
        min_mass [kg]: below it the offset is not estimated (d = 0; m d is not informative).
        mass_tolerance [kg]: a mass in [-tolerance, 0) is applied as 0; below, rejected.
        max_mass_rate [kg/s]: the applied mass follows the estimate at most this fast. A jump
            of the belief makes the CoG task move the arm at once, and the arm's reaction
            tips the body: with 1 kg applied at 5 kg/s, exp1's pitch error reaches 0.53 deg
            (0.40 deg at 2 kg/s). Slower costs station keeping after a grasp: velocity mode
            leans for the payload only as fast as the model learns it.
        apply_after: updates after the estimator's ``reset`` before the first estimate is
            applied: the controller's own start (its observers settling, the balance catching
            the initial pitch) passes the quasi-static gate, and a few samples of it taught
            velocity mode a false 0.04 kg that the forgetting took 0.1 s to wash out.
        apply_mass [kg], apply_offset [m]: the model is changed only when the applied
            estimate moved more than these since the last change (each change refreshes the
            DOBs' nominal inertias and the equilibrium lean: the estimator's main cost).
    """

    period: int = 20
    forgetting: float = 0.92
    max_mass_factor: float = 3.0
    max_offset: float = 0.15
    max_rate: float = 1.5
    max_joint_accel: float = 5.0
    max_base_accel: float = 1.0
    prior_std_mass: float = 2.0
    prior_std_moment: float = 0.05
    torque_std: float = 0.02
    jump_torque: float = 0.2
    jump_count: int = 3
    converged_std: float = 0.01
    min_updates: int = 5
    min_mass: float = 0.05
    mass_tolerance: float = 0.02
    max_mass_rate: float = 2.0
    apply_after: int = 10
    apply_mass: float = 0.002
    apply_offset: float = 0.002
    measurement: str | None = None

    def __post_init__(self) -> None:
        if self.measurement is not None and self.measurement not in MEASUREMENTS:
            raise TwmmInputError(
                f"estimator.measurement: one of {', '.join(MEASUREMENTS)}, got {self.measurement!r}"
            )
        if not isinstance(self.period, int) or self.period < 1:
            raise TwmmInputError(f"estimator.period: an integer >= 1, got {self.period!r}")
        if not isinstance(self.apply_after, int) or self.apply_after < 0:
            raise TwmmInputError(
                f"estimator.apply_after: an integer >= 0, got {self.apply_after!r}"
            )
        if not isinstance(self.jump_count, int) or self.jump_count < 1:
            raise TwmmInputError(f"estimator.jump_count: an integer >= 1, got {self.jump_count!r}")
        if not 0.0 < self.forgetting <= 1.0:
            raise TwmmInputError(f"estimator.forgetting: in (0, 1], got {self.forgetting!r}")
        positive_fields(self, "max_mass_factor", "max_offset", "max_rate", "max_joint_accel",
                        "max_base_accel", "prior_std_mass",
                        "prior_std_moment", "torque_std",
                        "jump_torque", "converged_std", "min_mass", "max_mass_rate",
                        "apply_mass", "apply_offset")  # fmt: skip
