"""The settings of the inertial estimator: :class:`InertialRLSConfig`, those of
:class:`~twmm_wbc.control.payload_config.PayloadRLSConfig` and the link masses' and first
moments', the body's and the further gates of
:class:`~twmm_wbc.control.inertial_estimation.SpatialInertialRLS`."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import TwmmInputError
from ..validation import positive_fields
from .payload_config import PayloadRLSConfig

__all__ = ["FIRST_MOMENTS", "InertialRLSConfig"]

#: The links' first-moment parameters the inertial estimator learns
#: (:attr:`InertialRLSConfig.first_moments`): two per link across its joint's axis, or one
#: along each link but the last (a planar chain's).
FIRST_MOMENTS = ("across-axes", "along-links")


@dataclass(frozen=True)
class InertialRLSConfig(PayloadRLSConfig):
    """Settings of :class:`~twmm_wbc.control.inertial_estimation.SpatialInertialRLS`: those of
    :class:`PayloadRLSConfig` (gate, forgetting, the payload's prior, bounds and rate) and, for
    the link masses and the body:

    Attributes:
        measurement: ``"window"`` (the window's mean pitch and arm torques against the
            model's at the window's mean chart and rates) or ``"tick"`` (the last tick's
            torques at the tick's chart and rates: the paper robot's estimator as its runs
            are pinned); both with the window's mean acceleration. None: the robot's
            (``"tick"`` on a robot driven through its sagittal view, else ``"window"``;
            :meth:`ControllerConfig.for_robot
            <twmm_wbc.control.config.ControllerConfig.for_robot>`, as the three below).
        weigh_pitch_accel: whether the rows' covariance takes the error of the window's mean
            pitch acceleration (tracked, less ``pitch_noise_floor``) along the rows' coupling
            to it; None: the robot's (False driven through the sagittal view, else True).
        first_moments: the links' first-moment parameters, one of ``FIRST_MOMENTS``:
            ``"across-axes"`` (two per link across its joint's axis) or ``"along-links"``
            (one along each link but the last, a planar chain's); None: the robot's
            (``"along-links"`` driven through the sagittal view, else ``"across-axes"``).
        period: ticks between two updates (50: the errors it learns are constant, and an
            update, its regressor and the (2 n + 3)-square solve, is what it costs).
        forgetting: lambda per update [-] (0.97: a memory of about 1.7 s; a shorter one lets
            the pitch row's body moment follow the pitch's sway: exp3's controller, whose l0 is
            wrong, then moved its model by 6 g m back and forth).
        prior_link_factor [-]: prior standard deviation of each link mass correction, as a
            fraction of the link's modelled mass.
        prior_moment_factor [-]: prior standard deviation of each link's first-moment
            correction along it (links 1..n-1), as a fraction of its modelled first moment
            about its joint (its own and what it carries).
        apply_moment [kg m]: resolution of a change of the payload's first moment written
            into the model.
        max_link_factor [-]: bound of |dm_k| as a fraction of the link's modelled mass, and of
            a link's first-moment correction as a fraction of its modelled moment.
        max_link_rate [kg/s]: the applied link masses follow the estimate at most this fast
            (their first moments at this times the link's length [kg m/s]).
        apply_link [kg]: resolution of a link mass change written into the model (3 g: the
            nominal exp1 and exp2 move link 1's estimate by up to 2.1 g, and 3 g at link 1's
            CoM moves the arm CoG by at most 0.14 mm).
        prior_std_body [kg m]: prior standard deviation of each body first-moment component.
        max_body_moment [kg m]: bound of each body first-moment correction.
        max_body_rate [kg m/s]: the applied body moment follows the estimate at most this fast.
        apply_body [kg m]: resolution of a body moment change written into the model.
        pitch_torque_std [N m]: the pitch row's noise (the body's dynamics the gate lets by).
        max_accel_change [rad/s^2]: a further gate: the mean arm accelerations may differ
            from the previous update's by at most the larger of this and ``accel_change_k``
            times the recent typical change (an average over ``accel_change_memory``
            windows). A command's start or stop (exp1's sine) taught a nominal robot 7 g on
            link 1 without it; a 60 Hz noisy pitch changes the mean arm accelerations by
            about 1.7 rad/s^2 in every window, which a fixed bound would all refuse.
        accel_change_k [-], accel_change_memory [-]: see ``max_accel_change``.
        pitch_noise_floor [rad^2/s^4]: on a 3D robot, the tracked variance of the windows' mean
            pitch acceleration less this is the variance of its error that the rows'
            covariance takes (0.1: below it the changes are the pitch's own; the nominal Z1's
            exp1 reaches 0.09 at most, a 60 Hz noisy pitch 1-4).
        learn_after: the windows after
            :meth:`~twmm_wbc.control.inertial_estimation.SpatialInertialRLS.reset` that pass the
            gates and are still left out of the least squares (10: the controller's own start; not
            applying them, as ``apply_after`` does, is not enough: exp3's first window taught link 1
            23 g, which the forgetting had brought down to only 4.2 g when the first estimate
            was applied, and the CoG x RMS after 1 s went 0.093 -> 0.110 mm).
    """

    period: int = 50
    forgetting: float = 0.97
    prior_link_factor: float = 0.15
    prior_moment_factor: float = 0.05
    apply_moment: float = 0.0005
    max_link_factor: float = 0.5
    max_link_rate: float = 1.0
    apply_link: float = 0.003
    prior_std_body: float = 0.05
    max_body_moment: float = 0.2
    max_body_rate: float = 0.1
    apply_body: float = 0.003
    pitch_torque_std: float = 0.2
    max_accel_change: float = 0.05
    accel_change_k: float = 3.0
    accel_change_memory: float = 10.0
    pitch_noise_floor: float = 0.1
    learn_after: int = 10
    weigh_pitch_accel: bool | None = None
    first_moments: str | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.first_moments is not None and self.first_moments not in FIRST_MOMENTS:
            raise TwmmInputError(
                f"estimator.first_moments: one of {', '.join(FIRST_MOMENTS)}, got "
                f"{self.first_moments!r}"
            )
        if self.weigh_pitch_accel is not None and not isinstance(self.weigh_pitch_accel, bool):
            raise TwmmInputError(
                f"estimator.weigh_pitch_accel: true or false, got {self.weigh_pitch_accel!r}"
            )
        if not (isinstance(self.pitch_noise_floor, (int, float))
                and self.pitch_noise_floor >= 0.0):  # fmt: skip
            raise TwmmInputError(
                f"estimator.pitch_noise_floor: a number >= 0 [rad^2/s^4], got "
                f"{self.pitch_noise_floor!r}"
            )
        if not isinstance(self.learn_after, int) or self.learn_after < 0:
            raise TwmmInputError(
                f"estimator.learn_after: an integer >= 0, got {self.learn_after!r}"
            )
        positive_fields(self, "prior_link_factor", "prior_moment_factor", "apply_moment",
                        "max_link_factor", "max_link_rate",
                        "apply_link", "prior_std_body", "max_body_moment", "max_body_rate",
                        "apply_body", "pitch_torque_std", "max_accel_change",
                        "accel_change_k", "accel_change_memory")  # fmt: skip
