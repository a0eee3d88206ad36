"""The floor under a 3D robot on MuJoCo: flat, with a ramp, with bumps across the path.

:class:`Terrain` describes what :func:`.mujoco_model.mjcf_of` builds under the wheels besides
the flat floor (z = 0): a **ramp**, an inclined plane about the world y axis that starts at
``slope_x`` (the floor is flat for x < ``slope_x`` and rises, or falls, at ``slope_deg`` from
there on: a kink, not a step), and **bumps**, boxes of a height and a length lying on the flat
floor across the path (along y, as a threshold or a cable guard). The exact plant
(:class:`~.exact.Plant3D`) rolls on a flat floor only: :func:`refuse_on_exact` says so,
naming the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.validation import as_scalar, positive

__all__ = ["FLAT", "MAX_BUMPS", "MAX_SLOPE_DEG", "Bump", "Terrain", "refuse_on_exact"]

#: The steepest ramp [deg] either way (the wheels' friction on a dry floor holds ~ 40 deg).
MAX_SLOPE_DEG = 30.0
#: The most bumps on one floor.
MAX_BUMPS = 100
#: The highest bump [m] and its longest extent along x [m].
MAX_BUMP_HEIGHT, MAX_BUMP_LENGTH = 0.2, 10.0


@dataclass(frozen=True)
class Bump:
    """A box on the flat floor across the path (it spans the floor along y).

    Attributes:
        height: its height above the floor [m], in (0, 0.2].
        x: the x of its leading edge (the side the robot meets first driving forward) [m].
        length: its extent along x [m], in (0, 10] (default 0.1).
    """

    height: float
    x: float
    length: float = 0.1

    def check(self, where: str) -> Bump:
        """This bump, checked; ``where`` prefixes the field names in the errors.

        Raises:
            TwmmInputError: a field out of its range (named).
        """
        h = positive(f"{where}.height", self.height)
        if h > MAX_BUMP_HEIGHT:
            raise TwmmInputError(f"{where}.height: {h!r} m is above {MAX_BUMP_HEIGHT} m")
        x = as_scalar(f"{where}.x", self.x)
        n = positive(f"{where}.length", self.length)
        if n > MAX_BUMP_LENGTH:
            raise TwmmInputError(f"{where}.length: {n!r} m is above {MAX_BUMP_LENGTH} m")
        return Bump(h, x, n)


@dataclass(frozen=True)
class Terrain:
    """The floor: flat (z = 0), a ramp from ``slope_x`` on, bumps on the flat part.

    Attributes:
        slope_deg: the ramp's inclination about the world y axis [deg], in [-30, 30]; > 0 rises
            along +x. 0: no ramp.
        slope_x: where the ramp starts [m] (the floor is flat before it).
        bumps: the :class:`Bump` s, each on the flat floor (before ``slope_x`` with a ramp).
    """

    slope_deg: float = 0.0
    slope_x: float = 0.5
    bumps: tuple[Bump, ...] = ()

    @property
    def flat(self) -> bool:
        """Whether the floor is the flat plane alone."""
        return self.slope_deg == 0.0 and not self.bumps

    @property
    def slope(self) -> float:
        """The ramp's inclination [rad]."""
        return math.radians(self.slope_deg)

    def check(self, where: str = "") -> Terrain:
        """This terrain, checked; ``where`` (e.g. ``scenario.plant``) prefixes the field
        names in the errors.

        Raises:
            TwmmInputError: a field out of its range, or a bump on the ramp (named).
        """
        where = f"{where}." if where else ""
        deg = as_scalar(f"{where}slope_deg", self.slope_deg)
        if abs(deg) > MAX_SLOPE_DEG:
            raise TwmmInputError(f"{where}slope_deg: {deg!r} deg is outside "
                                 f"[-{MAX_SLOPE_DEG:g}, {MAX_SLOPE_DEG:g}]")  # fmt: skip
        x0 = as_scalar(f"{where}slope_x", self.slope_x)
        if len(self.bumps) > MAX_BUMPS:
            raise TwmmInputError(f"{where}bumps: more than {MAX_BUMPS} bumps")
        bumps = []
        for i, b in enumerate(self.bumps):
            if not isinstance(b, Bump):
                raise TwmmInputError(f"{where}bumps[{i}]: expected a Bump, got {b!r}")
            b = b.check(f"{where}bumps[{i}]")
            if deg != 0.0 and b.x + b.length > x0:
                raise TwmmInputError(f"{where}bumps[{i}]: ends at x = {b.x + b.length:g} m, "
                                     f"on the ramp (from slope_x = {x0:g} m); a bump lies on "
                                     "the flat floor")  # fmt: skip
            bumps.append(b)
        return Terrain(deg, x0, tuple(bumps))

    def height(self, x: float) -> float:
        """The floor's height [m] at ``x`` [m] along the path (the ramp and the bumps)."""
        z = math.tan(self.slope) * (x - self.slope_x) if x > self.slope_x else 0.0
        for b in self.bumps:
            if b.x <= x <= b.x + b.length:
                z = max(z, b.height)
        return z

    def check_footing(self, xs, R: float, where: str = "reset") -> None:
        """Refuse wheels that do not stand on the flat floor: a wheel's x within R [m] of a
        bump, or past the ramp's start (the plant starts a robot at the axle height R).

        Args:
            xs: the wheels' x [m]. R: the wheel radius [m]. where: the call, for the error.

        Raises:
            TwmmInputError: a wheel on or against a bump or on the ramp (named).
        """
        for x in xs:
            if self.slope_deg != 0.0 and x > self.slope_x:
                raise TwmmInputError(f"{where}: a wheel at x = {x:g} m is on the ramp (from "
                                     f"slope_x = {self.slope_x:g} m); start on the flat "
                                     "floor")  # fmt: skip
            for i, b in enumerate(self.bumps):
                if b.x - R < x < b.x + b.length + R:
                    raise TwmmInputError(f"{where}: a wheel at x = {x:g} m stands on or "
                                         f"against bumps[{i}] (x {b.x:g} .. "
                                         f"{b.x + b.length:g} m); start on the flat floor, "
                                         "a wheel radius away")  # fmt: skip


#: The flat floor.
FLAT = Terrain()


def refuse_on_exact(terrain: Terrain, where: str = "plant") -> None:
    """Refuse a terrain that is not flat for the exact plant.

    Raises:
        TwmmInputError: a ramp or a bump (naming ``where``'s key): the exact plant rolls on a
            flat floor; the MuJoCo engine simulates them.
    """
    key = "slope_deg" if terrain.slope_deg != 0.0 else "bumps"
    if not terrain.flat:
        raise TwmmInputError(f"{where}.{key}: the exact plant rolls on a flat floor; a slope or "
                             'a bump needs engine = "mujoco"')  # fmt: skip
