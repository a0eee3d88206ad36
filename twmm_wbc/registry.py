"""Names of the controller's interchangeable parts, mapped to their constructors.

There is one registry per kind of part: :data:`BALANCERS` (pitch balance laws),
:data:`ARM_TASKS` (what the arm does), :data:`PITCH_MODELS` (where the pitch dynamics
gamma, beta, eta of eq. 32 come from) and :data:`ESTIMATORS` (online estimators of model
parameters, e.g. the payload). The controller, the scenario loader and the ``twmm``
command line all read their choices from here, so a part registered once (from any package)
can be named in a scenario file, on the command line and in ``WholeBodyController(...)``::

    from twmm_wbc import Balancer, register_balancer

    @register_balancer("my-balancer")
    class MyBalancer(Balancer):
        ...

Parts in another installed package reach the command line through the entry-point group
``twmm_wbc.plugins``: each entry names a module that registers its parts when imported, and
``twmm`` imports them all at start (:func:`load_plugins`). In that package's pyproject.toml::

    [project.entry-points."twmm_wbc.plugins"]
    my-balancer = "my_package.my_balancer"

A constructor is called as ``factory(robot, config)`` with the controller's model
(:class:`~twmm_wbc.model.Robot`) and its :class:`~twmm_wbc.controller.ControllerConfig`; a class
registered with the decorator is built by its ``from_config`` class method.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator
from importlib import metadata
from typing import Any, Generic, TypeVar

from .errors import TwmmInputError

T = TypeVar("T")


class Registry(Generic[T]):
    """Names -> constructors of one kind of part.

    Args:
        kind: what the parts are, for messages ("balancer", "arm task", ...).
    """

    def __init__(self, kind: str):
        self.kind = kind
        self._factories: dict[str, Callable[..., T]] = {}
        self._objects: dict[str, Any] = {}
        self._docs: dict[str, str] = {}

    def register(self, name: str, factory: Callable[..., T] | None = None, *,
                 replace: bool = False) -> Any:  # fmt: skip
        """Register ``factory`` under ``name``; without a factory, a class decorator.

        Args:
            name: the name users write (scenario files, ``--flags``, keyword arguments).
            factory: ``factory(robot, config) -> part``; a class is built by its
                ``from_config(robot, config)``.
            replace: allow re-registering an existing name (default: an error).
        """
        if not isinstance(name, str) or not name or name != name.strip():
            raise TwmmInputError(f"{self.kind} name: expected a non-empty string, got {name!r}")

        def add(obj):
            if name in self._factories and not replace:
                raise TwmmInputError(
                    f"{self.kind} {name!r} is registered already; pass replace=True to override"
                )
            build = getattr(obj, "from_config", obj) if isinstance(obj, type) else obj
            if not callable(build):
                raise TwmmInputError(f"{self.kind} {name!r}: the factory is not callable")
            self._factories[name] = build
            self._objects[name] = obj
            doc = (getattr(obj, "__doc__", None) or "").strip().splitlines()
            self._docs[name] = doc[0] if doc else ""
            if isinstance(obj, type) and not obj.__dict__.get("name"):
                obj.name = name
            return obj

        return add if factory is None else add(factory)

    def unregister(self, name: str) -> None:
        """Remove ``name`` (e.g. a part registered by a test)."""
        self.check(name)
        del self._factories[name]
        del self._objects[name]
        del self._docs[name]

    def names(self) -> tuple[str, ...]:
        """The registered names, in registration order."""
        return tuple(self._factories)

    def get(self, name: str) -> Any:
        """What was registered as ``name`` (the class, or the factory function)."""
        return self._objects[self.check(name)]

    def describe(self) -> dict[str, str]:
        """``{name: first line of its docstring}``, for help texts."""
        return dict(self._docs)

    def check(self, name: str, field: str | None = None) -> str:
        """``name`` if registered; otherwise a :class:`TwmmInputError` naming ``field`` (default:
        the kind) and the registered names."""
        if isinstance(name, str) and name in self._factories:
            return name
        raise TwmmInputError(
            f"{field or self.kind}: {name!r} is not a registered {self.kind}; "
            f"registered: {', '.join(self._factories) or '(none)'}"
        )

    def create(self, name: str, *args, field: str | None = None, **kwargs) -> T:
        """Build the part registered as ``name`` (``factory(*args, **kwargs)``)."""
        return self._factories[self.check(name, field)](*args, **kwargs)

    def __contains__(self, name: object) -> bool:
        return name in self._factories

    def __iter__(self) -> Iterator[str]:
        return iter(self._factories)


#: Pitch balance laws: pitch reference + pitch model -> wheel acceleration reference.
BALANCERS: Registry = Registry("balancer")
#: What the arm does: joint accelerations over (q0, arm) from the tick's terms and the command.
ARM_TASKS: Registry = Registry("arm task")
#: Sources of the pitch model (gamma, beta, eta) of eq. 32.
PITCH_MODELS: Registry = Registry("pitch model")
#: Online estimators of model parameters (e.g. the payload the arm carries).
ESTIMATORS: Registry = Registry("estimator")


def register_balancer(name: str, factory: Callable | None = None, *, replace: bool = False):
    """Register a balancer (a :class:`~twmm_wbc.interfaces.Balancer`); see :class:`Registry`."""
    return BALANCERS.register(name, factory, replace=replace)


def register_arm_task(name: str, factory: Callable | None = None, *, replace: bool = False):
    """Register an arm task (an :class:`~twmm_wbc.interfaces.ArmTask`); see :class:`Registry`."""
    return ARM_TASKS.register(name, factory, replace=replace)


def register_pitch_model(name: str, factory: Callable | None = None, *, replace: bool = False):
    """Register a pitch-model source (a :class:`~twmm_wbc.interfaces.PitchModelSource`)."""
    return PITCH_MODELS.register(name, factory, replace=replace)


def register_estimator(name: str, factory: Callable | None = None, *, replace: bool = False):
    """Register an estimator (an :class:`~twmm_wbc.interfaces.Estimator`)."""
    return ESTIMATORS.register(name, factory, replace=replace)


#: entry-point group of modules that register parts (imported by :func:`load_plugins`)
PLUGIN_GROUP = "twmm_wbc.plugins"


def load_plugins() -> list[str]:
    """Import every module of the ``twmm_wbc.plugins`` entry-point group (each registers its
    parts on import); returns the entry names. A plugin that fails to import raises a
    :class:`TwmmInputError` naming it."""
    loaded = []
    for ep in metadata.entry_points(group=PLUGIN_GROUP):
        try:
            importlib.import_module(ep.value.split(":")[0])
        except Exception as exc:  # a broken plugin is an input error, named
            raise TwmmInputError(
                f"plugin {ep.name!r} ({ep.value}): import failed: {type(exc).__name__}: {exc}"
            ) from exc
        loaded.append(ep.name)
    return loaded
