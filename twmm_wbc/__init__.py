"""twmm-wbc: whole-body control of two-wheeled mobile manipulators."""

from .errors import FallDetected, RobotDescriptionError, TwmmError, TwmmInputError
from .model import ArmCoG, Robot, RobotTerms, default_urdf_path, load_robot, robot_from_params
from .params import RobotParams, make_urdf
from .state import PhysicalState
from .vdip import VDIPState

__version__ = "0.1.0"

__all__ = [
    "ArmCoG",
    "FallDetected",
    "PhysicalState",
    "Robot",
    "RobotDescriptionError",
    "RobotParams",
    "RobotTerms",
    "TwmmError",
    "TwmmInputError",
    "VDIPState",
    "__version__",
    "default_urdf_path",
    "load_robot",
    "make_urdf",
    "robot_from_params",
]
