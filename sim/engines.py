"""The 3D plant's physics engines by name: the exact plant and MuJoCo.

One list for a 3D scenario's ``[plant] engine`` and ``twmm run --engine``: ``exact`` is
:class:`~.plant3d.Plant3D` (rolling without slip, Pinocchio, RK4; the default), ``mujoco``
:class:`~.mujoco_plant.MujocoPlant` (the same robot on MuJoCo, wheels in friction contact with
a floor; the ``mujoco`` extra). The planar plant has no engine choice.
"""

from __future__ import annotations

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.spatial_model import SpatialRobot

__all__ = ["ENGINES", "EXACT", "MUJOCO", "check_engine", "make_plant"]

#: The engines' names: the default first.
EXACT, MUJOCO = "exact", "mujoco"
ENGINES = (EXACT, MUJOCO)


def check_engine(name, where: str) -> str:
    """``name`` if it is one of :data:`ENGINES` whose package is installed.

    Args:
        name: the value given; where: the option or key path it came from.

    Raises:
        TwmmInputError: not one of :data:`ENGINES` (the message lists them), or ``mujoco``
            without the mujoco package (the message says how to install it); both name
            ``where``.
    """
    if not isinstance(name, str) or name not in ENGINES:
        raise TwmmInputError(f"{where}: {name!r} is not one of {', '.join(ENGINES)}")
    if name == MUJOCO:
        from .mujoco_plant import import_mujoco

        import_mujoco(where)
    return name


def make_plant(engine: str, robot: SpatialRobot, **options):
    """The 3D plant of ``engine`` (checked by :func:`check_engine`) for ``robot``.

    Args:
        engine: one of :data:`ENGINES`. robot: the model.
        **options: dt [s], mu, payload [kg], arm_damping, wheel_damping [N m s/rad].

    Raises:
        TwmmInputError: an unknown engine, mujoco not installed, a bad option (named).
    """
    check_engine(engine, "engine")
    if engine == EXACT:
        from .plant3d import Plant3D

        return Plant3D(robot, **options)
    from .mujoco_plant import MujocoPlant

    return MujocoPlant(robot, **options)
