"""The plants a scenario runs on, by name: the sagittal plant, the exact 3D plant and MuJoCo.

One list for a scenario's ``[plant] engine`` (:data:`PLANTS`) and ``twmm run --engine``
(:data:`ENGINES`, the 3D ones): ``sagittal`` is :class:`~.sagittal.Plant`, the paper robot's fast
exact plant driving straight (the default of a file that names no ``robot``); ``exact`` is
:class:`~.exact.Plant3D` (rolling without slip, Pinocchio, RK4; the default of a file that
names one), ``mujoco`` :class:`~.mujoco_plant.MujocoPlant` (the same robot on MuJoCo, wheels in
friction contact with a floor; the ``mujoco`` extra, imported by :func:`import_mujoco`).
"""

from __future__ import annotations

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.robot import Robot

__all__ = ["ENGINES", "EXACT", "MUJOCO", "PLANTS", "SAGITTAL", "check_engine", "import_mujoco",
           "make_plant"]  # fmt: skip

#: The 3D engines' names: the default first.
EXACT, MUJOCO = "exact", "mujoco"
ENGINES = (EXACT, MUJOCO)
#: The paper robot's planar plant (the sagittal view of the 3D one, driving straight)
SAGITTAL = "sagittal"
#: Every plant a scenario's ``[plant] engine`` may name
PLANTS = (SAGITTAL, *ENGINES)


#: MuJoCo's last warning text (its warnings become the PlantError's message, not a line on
#: stdout and a MUJOCO_LOG.TXT in the working directory).
WARNINGS: list[str] = []


def _keep_warning(text: str) -> None:
    """MuJoCo's warning handler: keep the text."""
    WARNINGS[:] = [text]


def import_mujoco(where: str = "engine"):
    """The ``mujoco`` module; its warnings are kept (:data:`WARNINGS`) for the errors of
    :class:`~.mujoco_plant.MujocoPlant`, unless the process set its own handler
    (``mujoco.set_mju_user_warning``).

    Raises:
        TwmmInputError: it is not installed (the message names ``where`` and the extra).
    """
    try:
        import mujoco
    except ImportError:
        raise TwmmInputError(
            f"{where}: 'mujoco' needs the mujoco package: pip install 'twmm-wbc[mujoco]'"
        ) from None
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_keep_warning)
    return mujoco


def check_engine(name, where: str, choices: tuple[str, ...] = ENGINES) -> str:
    """``name`` if it is one of ``choices`` whose package is installed.

    Args:
        name: the value given; where: the option or key path it came from; choices: the
            names allowed there (:data:`ENGINES`, or :data:`PLANTS` in a scenario file).

    Raises:
        TwmmInputError: not one of ``choices`` (the message lists them), or ``mujoco``
            without the mujoco package (the message says how to install it); both name
            ``where``.
    """
    if not isinstance(name, str) or name not in choices:
        raise TwmmInputError(f"{where}: {name!r} is not one of {', '.join(choices)}")
    if name == MUJOCO:
        import_mujoco(where)
    return name


def make_plant(engine: str, robot: Robot, **options):
    """The 3D plant of ``engine`` (checked by :func:`check_engine`) for ``robot``.

    Args:
        engine: one of :data:`ENGINES`. robot: the model.
        **options: dt [s], mu, payload [kg], arm_damping, wheel_damping [N m s/rad]; on
            mujoco also slope_deg [deg], slope_x [m], bumps (:mod:`.terrain`).

    Raises:
        TwmmInputError: an unknown engine, mujoco not installed, a bad option (named), a
            slope or a bump on the exact plant (``plant.slope_deg`` / ``plant.bumps``).
    """
    check_engine(engine, "engine")
    if engine == EXACT:
        from .exact import Plant3D
        from .terrain import Terrain, refuse_on_exact

        terrain = {k: options.pop(k) for k in ("slope_deg", "slope_x", "bumps") if k in options}
        refuse_on_exact(Terrain(terrain.get("slope_deg", 0.0), bumps=terrain.get("bumps", ())))
        return Plant3D(robot, **options)
    from .mujoco_plant import MujocoPlant

    return MujocoPlant(robot, **options)
