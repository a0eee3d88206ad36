"""Simulation side of twmm-wbc: the exact plant (and the 3D robot on MuJoCo), scenarios, runner,
logs, plots and viewers."""

from .contact import WheelContact
from .mujoco_plant import MujocoPlant
from .plant import ExternalForce, Plant
from .plant3d import Plant3D
from .plant_protocol import ContactEvent, PlantBackend, StepInfo
from .wrenches import ExternalWrench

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
