"""Deprecated module (0.3.0): the 3D controller is :class:`twmm_wbc.controller.Controller`, the
one controller for every robot. The old names import from here for one release and warn."""

from .config import SPATIAL_PAYLOAD_RLS, STATION_KEEPING
from .deprecated import SpatialCommand, SpatialControllerConfig, SpatialWholeBodyController
from .sagittal import sagittal_dynamics

__all__ = [
    "SPATIAL_PAYLOAD_RLS",
    "STATION_KEEPING",
    "SpatialCommand",
    "SpatialControllerConfig",
    "SpatialWholeBodyController",
    "sagittal_dynamics",
]
