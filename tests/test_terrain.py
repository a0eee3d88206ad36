"""The floor's description (sim/plant/terrain.py): ramp and bumps, checked, and refused on the exact
plant."""

from __future__ import annotations

import math

import pytest

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.plant.terrain import FLAT, Bump, Terrain, refuse_on_exact


def test_the_floor_height_follows_the_ramp_and_the_bumps():
    ramp = Terrain(slope_deg=5.0, slope_x=0.5, bumps=(Bump(0.01, -1.0, 0.2),)).check()
    assert ramp.height(0.4) == 0.0 and ramp.height(-0.9) == 0.01
    assert ramp.height(1.5) == pytest.approx(math.tan(math.radians(5.0)), rel=1e-12)
    down = Terrain(slope_deg=-10.0, slope_x=0.0).check()
    assert down.height(2.0) == pytest.approx(-2.0 * math.tan(math.radians(10.0)), rel=1e-12)
    assert FLAT.flat and not ramp.flat and not Terrain(bumps=(Bump(0.01, 1.0),)).flat


@pytest.mark.parametrize(
    "terrain, needle",
    [
        (Terrain(slope_deg=35.0), "plant.slope_deg: 35.0 deg is outside [-30, 30]"),
        (Terrain(slope_deg=math.nan), "plant.slope_deg"),
        (Terrain(bumps=(Bump(0.0, 1.0),)), "plant.bumps[0].height"),
        (Terrain(bumps=(Bump(0.3, 1.0),)), "plant.bumps[0].height: 0.3 m is above 0.2 m"),
        (Terrain(bumps=(Bump(0.01, 1.0, -0.1),)), "plant.bumps[0].length"),
        (Terrain(slope_deg=5.0, slope_x=1.0, bumps=(Bump(0.01, 0.95),)),
         "plant.bumps[0]: ends at x = 1.05 m, on the ramp"),
        (Terrain(bumps=({"height": 0.01},)), "plant.bumps[0]: expected a Bump"),
    ],
)  # fmt: skip
def test_a_bad_terrain_names_its_field(terrain, needle):
    with pytest.raises(TwmmInputError) as exc:
        terrain.check("plant")
    assert needle in str(exc.value)


def test_the_exact_plant_refuses_a_slope_or_a_bump_naming_the_key():
    refuse_on_exact(FLAT, "scenario.plant")  # the flat floor is fine
    needle = (
        r"scenario\.plant\.slope_deg: the exact plant rolls on a flat floor; a slope or a bump "
    )
    with pytest.raises(TwmmInputError, match=needle + 'needs engine = "mujoco"'):
        refuse_on_exact(Terrain(slope_deg=5.0), "scenario.plant")
    with pytest.raises(TwmmInputError, match=r"plant\.bumps: the exact plant"):
        refuse_on_exact(Terrain(bumps=(Bump(0.01, 1.0),)))
