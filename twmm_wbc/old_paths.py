"""The module paths before 0.3.0 and the one mechanism that keeps them importing for a release.

0.3.0 put the flat modules into subpackages by layer (docs/architecture.md; CHANGELOG.md has
the table): ``twmm_wbc.spatial_model`` is ``twmm_wbc.robot.robot``, ``twmm_wbc.sim.plant3d`` is
``twmm_wbc.sim.plant.exact``, and so on. :data:`MOVED` maps every old module name to its new
one, and is the only list of them. :class:`OldPathFinder`, put first on ``sys.meta_path`` when
this module is imported (``twmm_wbc`` imports it first), answers an old name with the new
module itself (the same module object, so its classes, its compiled kernels' on-disk cache and
what pickles them by module path are those of the new name) and warns once, a
``DeprecationWarning`` naming the new path.

Three old modules have the name of a new subpackage (``twmm_wbc.sim.plant``,
``twmm_wbc.sim.scenario``; ``twmm_wbc.robot`` was the URDF's data folder): the package's
``__getattr__`` (:func:`package_getattr`) hands out the old module's names from where they
are now (:data:`FOLDED`), warning as well.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import types
import warnings
from collections.abc import Callable, Sequence

#: Old module name -> new module name (0.3.0; removed after 0.3).
MOVED: dict[str, str] = {
    # the robot: models, loading, presets, mounting, description, state
    "twmm_wbc.assembly": "twmm_wbc.sim.plant.sagittal_assembly",
    "twmm_wbc.chart": "twmm_wbc.sim.plant.sagittal_assembly",
    "twmm_wbc.cog": "twmm_wbc.robot.cog",
    "twmm_wbc.description": "twmm_wbc.robot.description",
    "twmm_wbc.model": "twmm_wbc.sim.plant.sagittal_model",
    "twmm_wbc.mount": "twmm_wbc.robot.mount",
    "twmm_wbc.params": "twmm_wbc.robot.params",
    "twmm_wbc.presets": "twmm_wbc.robot.presets",
    "twmm_wbc.robot_loading": "twmm_wbc.robot.loading",
    "twmm_wbc.sagittal": "twmm_wbc.robot.sagittal",
    "twmm_wbc.spatial_assembly": "twmm_wbc.robot.assembly",
    "twmm_wbc.spatial_chart": "twmm_wbc.robot.chart",
    "twmm_wbc.spatial_model": "twmm_wbc.robot.robot",
    "twmm_wbc.spatial_terms": "twmm_wbc.robot.terms",
    "twmm_wbc.state": "twmm_wbc.robot.state",
    "twmm_wbc.vdip": "twmm_wbc.robot.vdip",
    # the controller and its parts
    "twmm_wbc.balance": "twmm_wbc.control.balance",
    "twmm_wbc.baselines": "twmm_wbc.control.baselines",
    "twmm_wbc.builtin_parts": "twmm_wbc.control.builtin_parts",
    "twmm_wbc.cog_qp3d": "twmm_wbc.control.cog_qp",
    "twmm_wbc.cog_task": "twmm_wbc.control.cog_kernels",
    "twmm_wbc.cog_task3d": "twmm_wbc.control.cog_task",
    "twmm_wbc.command": "twmm_wbc.control.command",
    "twmm_wbc.config": "twmm_wbc.control.config",
    "twmm_wbc.controller": "twmm_wbc.control.controller",
    "twmm_wbc.controller_parts": "twmm_wbc.control.controller_parts",
    "twmm_wbc.controller_reset": "twmm_wbc.control.controller_reset",
    "twmm_wbc.ee_task": "twmm_wbc.control.ee_task",
    "twmm_wbc.estimation": "twmm_wbc.control.estimation",
    "twmm_wbc.guard_samples": "twmm_wbc.control.guard_samples",
    "twmm_wbc.inertial_estimation": "twmm_wbc.control.inertial_estimation",
    "twmm_wbc.interfaces": "twmm_wbc.control.interfaces",
    "twmm_wbc.joint_hold": "twmm_wbc.control.joint_hold",
    "twmm_wbc.lateral": "twmm_wbc.control.lateral",
    "twmm_wbc.measurement_guard": "twmm_wbc.control.measurement_guard",
    "twmm_wbc.observers": "twmm_wbc.control.observers",
    "twmm_wbc.pitch_model": "twmm_wbc.control.pitch_model",
    "twmm_wbc.pitch_reference": "twmm_wbc.control.pitch_reference",
    "twmm_wbc.posture": "twmm_wbc.control.posture",
    "twmm_wbc.qp": "twmm_wbc.control.cog_qp",
    "twmm_wbc.qp_solvers": "twmm_wbc.control.qp_solvers",
    "twmm_wbc.registry": "twmm_wbc.control.registry",
    "twmm_wbc.rotations": "twmm_wbc.control.rotations",
    "twmm_wbc.spatial_estimation": "twmm_wbc.control.estimation",
    "twmm_wbc.tick_log": "twmm_wbc.control.tick_log",
    "twmm_wbc.tick_paths": "twmm_wbc.control.tick_paths",
    "twmm_wbc.traction": "twmm_wbc.control.traction",
    "twmm_wbc.velocity": "twmm_wbc.control.velocity",
    "twmm_wbc.yaw": "twmm_wbc.control.yaw",
    # the planar twins of the one controller's parts (the 0.3 layout's planar_* modules):
    # their kernels and machinery where the one part has them
    "twmm_wbc.control.planar_cog_task": "twmm_wbc.control.cog_kernels",
    "twmm_wbc.control.planar_cog_qp": "twmm_wbc.control.cog_qp",
    "twmm_wbc.control.planar_estimation": "twmm_wbc.control.estimation",
    # the compiled tick's machinery
    "twmm_wbc.compiled_tick": "twmm_wbc.compiled.tick",
    "twmm_wbc.ee_kernels": "twmm_wbc.compiled.ee_kernels",
    "twmm_wbc.jit": "twmm_wbc.compiled.jit",
    "twmm_wbc.packed": "twmm_wbc.compiled.packed",
    "twmm_wbc.spatial_kernels": "twmm_wbc.compiled.kernels",
    # targets and plans
    "twmm_wbc.ee_windows": "twmm_wbc.planning.ee_windows",
    "twmm_wbc.reach": "twmm_wbc.planning.reach",
    "twmm_wbc.reach_plan": "twmm_wbc.planning.reach_plan",
    "twmm_wbc.trajectory": "twmm_wbc.planning.trajectory",
    "twmm_wbc.waypoints": "twmm_wbc.planning.waypoints",
    # the deprecated names of the 3D controller's module live with the other old names
    "twmm_wbc.spatial_controller": "twmm_wbc.deprecated",
    # the plants
    "twmm_wbc.sim.actuators": "twmm_wbc.sim.plant.actuators",
    "twmm_wbc.sim.constrained_dynamics": "twmm_wbc.sim.plant.constrained_dynamics",
    "twmm_wbc.sim.contact": "twmm_wbc.sim.plant.contact",
    "twmm_wbc.sim.dynamics": "twmm_wbc.sim.plant.dynamics",
    "twmm_wbc.sim.engines": "twmm_wbc.sim.plant.engines",
    "twmm_wbc.sim.forces": "twmm_wbc.sim.plant.forces",
    "twmm_wbc.sim.integrator": "twmm_wbc.sim.plant.integrator",
    "twmm_wbc.sim.joint_stops": "twmm_wbc.sim.plant.joint_stops",
    "twmm_wbc.sim.mujoco_contact": "twmm_wbc.sim.plant.mujoco_contact",
    "twmm_wbc.sim.mujoco_model": "twmm_wbc.sim.plant.mujoco_model",
    "twmm_wbc.sim.mujoco_plant": "twmm_wbc.sim.plant.mujoco_plant",
    "twmm_wbc.sim.nonholonomic_rk4": "twmm_wbc.sim.plant.nonholonomic_rk4",
    "twmm_wbc.sim.payloads": "twmm_wbc.sim.plant.payloads",
    "twmm_wbc.sim.plant3d": "twmm_wbc.sim.plant.exact",
    "twmm_wbc.sim.plant_protocol": "twmm_wbc.sim.plant.protocol",
    "twmm_wbc.sim.rolling_dynamics": "twmm_wbc.sim.plant.rolling_dynamics",
    "twmm_wbc.sim.spatial_dynamics": "twmm_wbc.sim.plant.exact_dynamics",
    "twmm_wbc.sim.spatial_stepper": "twmm_wbc.sim.plant.exact_stepper",
    "twmm_wbc.sim.terrain": "twmm_wbc.sim.plant.terrain",
    "twmm_wbc.sim.wrenches": "twmm_wbc.sim.plant.wrenches",
    # the planar model is the sagittal plant's, out of the robot layer (0.3.0, issue #20 item 1)
    "twmm_wbc.robot.planar": "twmm_wbc.sim.plant.sagittal_model",
    "twmm_wbc.robot.planar_assembly": "twmm_wbc.sim.plant.sagittal_assembly",
    "twmm_wbc.robot.planar_chart": "twmm_wbc.sim.plant.sagittal_assembly",
    "twmm_wbc.robot.planar_model": "twmm_wbc.sim.plant.sagittal_model",
    # the scenario files
    "twmm_wbc.sim.robots3d": "twmm_wbc.sim.scenario.robots",
    "twmm_wbc.sim.scenario3d": "twmm_wbc.sim.scenario.deprecated",
    "twmm_wbc.sim.scenario3d_control": "twmm_wbc.sim.scenario.controlled",
    "twmm_wbc.sim.scenario_commands": "twmm_wbc.sim.scenario.commands",
    "twmm_wbc.sim.scenario_plant": "twmm_wbc.sim.scenario.plant_tables",
    "twmm_wbc.sim.scenario_ranges": "twmm_wbc.sim.scenario.ranges",
    "twmm_wbc.sim.scenario_signals": "twmm_wbc.sim.scenario.signals",
    "twmm_wbc.sim.scenario_tables": "twmm_wbc.sim.scenario.tables",
    # the runs: drivers, the runner, logs, metrics, the studies
    "twmm_wbc.sim.control_policy3d": "twmm_wbc.sim.run.control_policy",
    "twmm_wbc.sim.driver": "twmm_wbc.sim.run.driver",
    "twmm_wbc.sim.engine_compare": "twmm_wbc.sim.run.engine_compare",
    "twmm_wbc.sim.experiments": "twmm_wbc.sim.run.experiments",
    "twmm_wbc.sim.log_schema": "twmm_wbc.sim.run.log_schema",
    "twmm_wbc.sim.logio": "twmm_wbc.sim.run.logio",
    "twmm_wbc.sim.metrics": "twmm_wbc.sim.run.metrics",
    "twmm_wbc.sim.reach_path": "twmm_wbc.sim.run.reach_path",
    "twmm_wbc.sim.runner": "twmm_wbc.sim.run.runner",
    "twmm_wbc.sim.runner3d": "twmm_wbc.sim.run.policy",
    "twmm_wbc.sim.sensors": "twmm_wbc.sim.run.sensors",
    "twmm_wbc.sim.traction_study": "twmm_wbc.sim.run.traction_study",
    # figures and viewers
    "twmm_wbc.sim.arm_meshes": "twmm_wbc.sim.view.arm_meshes",
    "twmm_wbc.sim.meshcat_server": "twmm_wbc.sim.view.meshcat_server",
    "twmm_wbc.sim.plots": "twmm_wbc.sim.view.plots",
    "twmm_wbc.sim.plots3d": "twmm_wbc.sim.view.plots",
    "twmm_wbc.sim.viewer": "twmm_wbc.sim.view.viewer",
    "twmm_wbc.sim.viewer3d": "twmm_wbc.sim.view.viewer",
    # one figure and one viewer for every robot (0.3.0, issue #20 item 4)
    "twmm_wbc.sim.view.sagittal_plots": "twmm_wbc.sim.view.plots",
    "twmm_wbc.sim.view.sagittal_viewer": "twmm_wbc.sim.view.viewer",
    # the bench's cases, one module per layer for every robot (0.3.0, issue #20 item 5)
    "twmm_wbc.sim.bench.cases_controller3d": "twmm_wbc.sim.bench.cases_controller",
}

#: An old module whose name is a new subpackage's -> the module that has its names now.
FOLDED: dict[str, str] = {
    "twmm_wbc.sim.plant": "twmm_wbc.sim.plant.sagittal",
    "twmm_wbc.sim.scenario": "twmm_wbc.sim.scenario.parse",
}


#: Every module name of the new layout that an old one maps to.
_NEW_NAMES = frozenset(MOVED.values()) | frozenset(FOLDED.values())


#: importlib's own folder (``importlib.import_module`` is a frame of it)
_IMPORTLIB = importlib.__file__.rsplit("__init__", 1)[0]


def _skipped_by_warnings(frame: types.FrameType) -> bool:
    """Whether ``warnings.warn`` passes over this frame without counting it in ``stacklevel``
    (its own rule: the frames of ``importlib._bootstrap`` and ``_bootstrap_external``)."""
    name = frame.f_code.co_filename
    return "importlib" in name and "_bootstrap" in name


def _caller_level() -> int:
    """The ``stacklevel`` of the first frame outside the import machinery and this module, so
    that the warning names the line that imported the old path (counted as ``warnings.warn``
    counts: the frames it passes over are not counted)."""
    level, frame = 1, sys._getframe(2)  # 1: warn_moved, the function that calls warn
    while frame is not None:
        if not _skipped_by_warnings(frame):
            level += 1
        name = frame.f_code.co_filename
        if not (name.startswith(("<frozen importlib", _IMPORTLIB)) or name == __file__):
            break
        frame = frame.f_back
    return level


def warn_moved(old: str, new: str) -> None:
    """Warn that the module path ``old`` is deprecated and ``new`` is its name now.

    Args:
        old: the module (or module attribute) path before 0.3.0.
        new: the path that replaces it.
    """
    warnings.warn(
        f"{old} is deprecated (removed after 0.3): import {new}",
        DeprecationWarning,
        stacklevel=_caller_level(),
    )


class _Alias(importlib.abc.Loader):
    """Loads an old module name as the new module: the same object under both names."""

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        """A placeholder: :meth:`exec_module` puts the real module in its place.

        Args:
            spec: the old name's spec.

        Returns:
            An empty module (the import system returns ``sys.modules[spec.name]``, the new
            module, once :meth:`exec_module` has run).
        """
        return types.ModuleType(spec.name)

    def exec_module(self, module: types.ModuleType) -> None:
        """Import the new module and register it under the old name, warning once.

        Args:
            module: the placeholder of :meth:`create_module`.
        """
        old = module.__name__
        new = MOVED[old]
        real = importlib.import_module(new)
        warn_moved(old, new)
        sys.modules[old] = real


class OldPathFinder(importlib.abc.MetaPathFinder):
    """Finds the module names of :data:`MOVED` (the names before 0.3.0), nothing else."""

    _loader = _Alias()

    def find_spec(
        self,
        fullname: str,
        path: Sequence[str] | None = None,
        target: types.ModuleType | None = None,
    ) -> importlib.machinery.ModuleSpec | None:
        """The spec of an old module name, loaded by :class:`_Alias`.

        Args:
            fullname: the dotted module name being imported.
            path: the parent package's ``__path__`` (unused).
            target: the module being reloaded (unused).

        Returns:
            A spec for an old name of :data:`MOVED`; None for any other name.
        """
        if fullname not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self._loader)


def install() -> None:
    """Put one :class:`OldPathFinder` first on ``sys.meta_path`` (a second call adds none)."""
    if not any(isinstance(f, OldPathFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, OldPathFinder())


def package_getattr(package: str) -> Callable[[str], object]:
    """The ``__getattr__`` of a subpackage named as an old module (:data:`FOLDED`).

    Args:
        package: the subpackage's name (``__name__``).

    Returns:
        A function that gives an attribute of the old module from the module that has it now,
        warning that the old path is deprecated, and raises ``AttributeError`` for any name
        the old module did not have (a submodule of the package among them).
    """
    new = FOLDED[package]

    def __getattr__(name: str) -> object:
        if name.startswith("__") or f"{package}.{name}" in _NEW_NAMES:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = importlib.import_module(new)
        try:
            value = getattr(module, name)
        except AttributeError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        # ``from package import name`` asks twice: the import system's hasattr (its
        # _handle_fromlist) and then the statement itself; the warning is the statement's
        if sys._getframe(1).f_code.co_name != "_handle_fromlist":
            warn_moved(f"{package}.{name}", f"{new}.{name}")
        return value

    return __getattr__


install()  # on import (``twmm_wbc/__init__.py`` imports this module first)
