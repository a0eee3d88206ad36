"""Simulation side of twmm-wbc: the exact plant (and the 3D robot on MuJoCo), scenarios, runner,
logs, plots and viewers."""

from .plant.contact import WheelContact
from .plant.exact import Plant3D
from .plant.mujoco_plant import MujocoPlant
from .plant.protocol import ContactEvent, PlantBackend, StepInfo
from .plant.sagittal import ExternalForce, Plant
from .plant.wrenches import ExternalWrench

__all__ = [
    "ContactEvent",
    "ExternalForce",
    "ExternalWrench",
    "MujocoPlant",
    "Plant",
    "Plant3D",
    "PlantBackend",
    "StepInfo",
    "WheelContact",
]
