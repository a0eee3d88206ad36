"""twmm-wbc: whole-body control of two-wheeled mobile manipulators.

The controller (:class:`Controller`, one for every robot) composes parts behind small interfaces
(:class:`Balancer`, :class:`ArmTask`, :class:`PitchModelSource`) chosen by name from the
registries (:data:`BALANCERS`, :data:`ARM_TASKS`, :data:`PITCH_MODELS`); the simulation lives
in :mod:`twmm_wbc.sim`. See ``docs/architecture.md``.
"""

# importing the controller registers the built-in parts
from .cog_task3d import SpatialCoGGains, SpatialCoGTask
from .controller import Command, Controller, ControllerConfig, Torques
from .deprecated import (
    PhysicalState,
    SpatialCommand,
    SpatialControllerConfig,
    SpatialRobot,
    SpatialState,
    SpatialWholeBodyController,
    WholeBodyController,
    load_spatial_robot,
    spatial_robot_from_params,
)
from .ee_task import EETask, EETaskGains
from .errors import FallDetected, PlantError, RobotDescriptionError, TwmmError, TwmmInputError
from .estimation import PayloadRLS, PayloadRLSConfig
from .interfaces import ArmTask, Balancer, Estimator, EstimatorInput, PitchModelSource
from .lateral import LateralGains, LateralMargin
from .model import ArmCoG, RobotTerms, default_urdf_path
from .mount import BaseParams, load_preset, mount_arm
from .params import RobotParams, make_urdf
from .reach_plan import ReachPlan, plan_reach
from .registry import (
    ARM_TASKS,
    BALANCERS,
    ESTIMATORS,
    PITCH_MODELS,
    Registry,
    register_arm_task,
    register_balancer,
    register_estimator,
    register_pitch_model,
)
from .robot_loading import load_robot, robot_from_params
from .spatial_model import EEKinematics, Robot, SpatialCoG
from .state import State
from .vdip import VDIPState
from .yaw import YawGains, YawLoop

# isort: split
from .cog_qp3d import SpatialQPCoGTask  # after the controllers: the registry keeps its order

__version__ = "0.2.0"

__all__ = [
    "ARM_TASKS",
    "BALANCERS",
    "ESTIMATORS",
    "PITCH_MODELS",
    "ArmCoG",
    "ArmTask",
    "Balancer",
    "BaseParams",
    "Command",
    "Controller",
    "ControllerConfig",
    "EEKinematics",
    "EETask",
    "EETaskGains",
    "Estimator",
    "EstimatorInput",
    "FallDetected",
    "LateralGains",
    "LateralMargin",
    "PayloadRLS",
    "PayloadRLSConfig",
    "PhysicalState",
    "PitchModelSource",
    "PlantError",
    "ReachPlan",
    "Registry",
    "Robot",
    "RobotDescriptionError",
    "RobotParams",
    "RobotTerms",
    "SpatialCoG",
    "SpatialCoGGains",
    "SpatialCoGTask",
    "SpatialCommand",
    "SpatialControllerConfig",
    "SpatialQPCoGTask",
    "SpatialRobot",
    "SpatialState",
    "SpatialWholeBodyController",
    "State",
    "Torques",
    "TwmmError",
    "TwmmInputError",
    "VDIPState",
    "WholeBodyController",
    "YawGains",
    "YawLoop",
    "__version__",
    "default_urdf_path",
    "load_preset",
    "load_robot",
    "load_spatial_robot",
    "make_urdf",
    "mount_arm",
    "plan_reach",
    "register_arm_task",
    "register_balancer",
    "register_estimator",
    "register_pitch_model",
    "robot_from_params",
    "spatial_robot_from_params",
]
