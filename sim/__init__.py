"""Simulation side of twmm-wbc: the exact plant, scenarios, runner, logs, plots and viewers."""

from .contact import WheelContact
from .plant import ExternalForce, Plant, StepInfo
from .plant3d import ContactEvent, Plant3D, StepInfo3D
from .wrenches import ExternalWrench

__all__ = [
    "ContactEvent",
    "ExternalForce",
    "ExternalWrench",
    "Plant",
    "Plant3D",
    "StepInfo",
    "StepInfo3D",
    "WheelContact",
]
