"""The package's public face (twmm_wbc/__init__.py): its 25 names, the deprecated names that
warn when looked up, and the built-in parts registered on import."""

from __future__ import annotations

import importlib
import subprocess
import sys
import warnings

import pytest

import twmm_wbc

FACE = [
    "ArmTask",
    "Balancer",
    "Command",
    "Controller",
    "ControllerConfig",
    "Estimator",
    "PitchModelSource",
    "PlantError",
    "ReachPlan",
    "Robot",
    "RobotDescriptionError",
    "RobotParams",
    "State",
    "Torques",
    "TwmmError",
    "TwmmInputError",
    "load_robot",
    "make_urdf",
    "mount_arm",
    "plan_reach",
    "register_arm_task",
    "register_balancer",
    "register_estimator",
    "register_pitch_model",
]

DEPRECATED = {
    "WholeBodyController": "Controller",
    "SpatialWholeBodyController": "Controller",
    "SpatialControllerConfig": "ControllerConfig",
    "SpatialCommand": "Command",
    "SpatialRobot": "Robot",
    "load_spatial_robot": "load_robot",
    "spatial_robot_from_params": "robot.loading.robot_from_params",
    "PhysicalState": "State",
    "SpatialState": "State",
}


def test_the_face_is_exactly_these_names_and_at_most_25():
    assert twmm_wbc.__all__ == FACE
    assert len(twmm_wbc.__all__) <= 25
    assert isinstance(twmm_wbc.__version__, str)


def test_every_name_of_the_face_imports():
    namespace: dict[str, object] = {}
    exec("from twmm_wbc import *", namespace)  # what a user's star import gets
    assert sorted(n for n in namespace if not n.startswith("__")) == sorted(FACE)
    for name in FACE:
        assert namespace[name] is getattr(twmm_wbc, name)


def test_names_off_the_face_come_from_their_modules():
    """Names dropped from the face are not on the package (nor hidden by a warning)."""
    for name, module in [
        ("YawGains", "twmm_wbc.control.yaw"),
        ("BALANCERS", "twmm_wbc.control.registry"),
        ("SpatialQPCoGTask", "twmm_wbc.control.cog_qp"),
        ("SpatialCoG", "twmm_wbc.robot.robot"),
        ("PlanarRobot", "twmm_wbc.sim.plant.sagittal_model"),
        ("robot_from_params", "twmm_wbc.robot.loading"),
    ]:
        with pytest.raises(AttributeError, match=name):
            getattr(twmm_wbc, name)
        assert hasattr(importlib.import_module(module), name)


def test_fall_detected_is_gone():
    """A fall is the controller's status, never an exception (the name was never raised)."""
    from twmm_wbc import errors

    assert not hasattr(twmm_wbc, "FallDetected")
    assert not hasattr(errors, "FallDetected")


@pytest.mark.parametrize("old", sorted(DEPRECATED))
def test_a_deprecated_name_warns_once_and_is_the_old_one(old):
    from twmm_wbc import deprecated

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        obj = getattr(twmm_wbc, old)
    assert obj is getattr(deprecated, old)
    if old == "PhysicalState":  # a constructor of its new name's objects, not a subclass
        with pytest.warns(DeprecationWarning):
            assert type(obj()) is twmm_wbc.State
    elif isinstance(obj, type):  # a class: a subclass of its new name's
        assert issubclass(obj, getattr(twmm_wbc, DEPRECATED[old]))
    assert len(caught) == 1
    assert caught[0].category is DeprecationWarning
    assert f"twmm_wbc.{old} is deprecated" in str(caught[0].message)
    assert f"use twmm_wbc.{DEPRECATED[old]}" in str(caught[0].message)
    assert caught[0].filename == __file__  # the warning points at the user's line


def test_deprecated_names_stay_off_the_face_and_dir():
    for old in DEPRECATED:
        assert old not in twmm_wbc.__all__
        assert old not in dir(twmm_wbc)


def test_importing_the_package_registers_the_built_in_parts():
    """In a fresh interpreter, ``import twmm_wbc`` alone fills the registries, in their order."""
    code = (
        "import twmm_wbc\n"
        "from twmm_wbc.control import registry as r\n"
        "for reg in (r.BALANCERS, r.ARM_TASKS, r.PITCH_MODELS, r.ESTIMATORS):\n"
        "    print(' '.join(f'{n}:{\"+\".join(reg.robots_of(n))}' for n in reg))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.splitlines()  # fmt: skip
    assert out == [
        "backstepping:planar+spatial pd:planar+spatial lqr:planar+spatial",
        "cog:spatial hold:planar+spatial cog-qp:spatial",
        "vdip:planar+spatial model:planar+spatial",
        "payload-rls:spatial inertial-rls:spatial",
    ]
