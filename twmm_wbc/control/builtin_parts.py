"""The built-in parts: importing this module puts each of them in its registry.

``twmm_wbc/__init__.py`` imports it before any other module of the package, so the registries
(:mod:`twmm_wbc.control.registry`) list the shipped balancers, arm tasks, pitch models and
estimators, in their order, before any user code runs. Each part registers itself, with a decorator,
when its module is first imported; :func:`register_builtins` imports the modules in the order that
fixes the registries' order of names (``cog``, ``hold``, ``cog-qp``; a name with a constructor
per robot kind: its planar one first), which ``--help`` and the error messages show. It has to
run first: the controller's modules import some of these in another order.
"""

from __future__ import annotations

import importlib

#: The modules that register the built-in parts, in registration order.
MODULES = (
    "balance",  # balancers: backstepping
    "baselines",  # pd, lqr
    "cog_task",  # arm tasks: cog
    "joint_hold",  # hold (both kinds)
    "cog_qp",  # cog-qp
    "pitch_model",  # pitch models: vdip, model
    "estimation",  # estimators: payload-rls
    "inertial_estimation",  # inertial-rls (both kinds)
)


def register_builtins() -> None:
    """Register the built-in parts: import each module of :data:`MODULES`, in order (a module
    already imported registered its parts then; a second call changes nothing)."""
    for name in MODULES:
        importlib.import_module(f"{__package__}.{name}")


register_builtins()  # on import: see the module docstring
