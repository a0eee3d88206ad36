"""Exceptions raised by twmm-wbc.

Every error that comes from bad user input derives from :class:`TwmmInputError` (itself a
:class:`ValueError`), so callers can catch one type and the CLI can map it to exit status 2.
"""

from __future__ import annotations


class TwmmError(Exception):
    """Base class of all twmm-wbc errors."""


class TwmmInputError(TwmmError, ValueError):
    """Bad input: a wrong shape, a non-finite number, an out-of-range parameter, a bad file."""


class RobotDescriptionError(TwmmInputError):
    """The URDF is missing, malformed, or lacks the body / wheel / arm structure."""


class PlantError(TwmmInputError):
    """The simulated plant cannot take a step: its state would not be finite, or the rates it
    reached need more RK4 sub-steps than allowed (torques far beyond any motor's, e.g. with
    ``limit_torques=False``). The plant keeps the state it had before the step."""
