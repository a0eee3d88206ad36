"""Simulation side of twmm-wbc: the exact plant, scenarios, runner, logs, plots and viewers."""

from .plant import ExternalForce, Plant, StepInfo

__all__ = ["ExternalForce", "Plant", "StepInfo"]
