"""Names of the controller's interchangeable parts, mapped to their constructors.

There is one registry per kind of part: :data:`BALANCERS` (pitch balance laws),
:data:`ARM_TASKS` (what the arm does), :data:`PITCH_MODELS` (where the pitch dynamics
gamma, beta, eta of eq. 32 come from) and :data:`ESTIMATORS` (online estimators of model
parameters, e.g. the payload). The controller, the scenario loader and the ``twmm``
command line all read their choices from here, so a part registered once (from any package)
can be named in a scenario file, on the command line and in ``Controller(...)``::

    from twmm_wbc import Balancer, register_balancer

    @register_balancer("my-balancer")
    class MyBalancer(Balancer):
        ...

Parts in another installed package reach the command line through the entry-point group
``twmm_wbc.plugins``: each entry names a module that registers its parts when imported, and
``twmm`` imports them all at start (:func:`load_plugins`). In that package's pyproject.toml::

    [project.entry-points."twmm_wbc.plugins"]
    my-balancer = "my_package.my_balancer"

A constructor is called as ``factory(robot, config)`` with the controller's model and its
configuration (:class:`~twmm_wbc.control.controller.ControllerConfig`, or the 3D controller's
:class:`~twmm_wbc.control.config.ControllerConfig`); a class registered with the
decorator is built by its ``from_config`` class method.

Every robot has a kind, its ``robot_kind``: ``"spatial"`` (:class:`~twmm_wbc.robot.robot.Robot`,
and its sagittal view) or ``"planar"`` (a part of that kind works in the paper's planar
coordinates; the sagittal plant's reduced model, :mod:`twmm_wbc.sim.plant.sagittal_model`, is of
that kind). An entry says which kinds it builds for (``robots=``, else its class's ``robots``
attribute, else the registry's default), and one name may have one constructor per kind. The
shipped arm tasks ``"cog"`` and ``"cog-qp"`` build for the 3D robot (the paper robot's controller
builds them on its 3D model), ``"hold"`` for both; a user's task registered for the planar kind
only runs on a robot driven through its sagittal view and is built on that view, the robot's
``sagittal`` (a :class:`~twmm_wbc.robot.sagittal.SagittalView`: the planar names R, n_arm, l0,
the limits and masses, and the planar queries ``reduced``, ``dynamics``, ``arm_cog``, ``vdip``,
the equilibria; no planar Pinocchio model). The balancers and the pitch models work in the
paper's planar coordinates on every robot: their registries hand the constructor the robot's
``sagittal`` view too, so a registered balancer runs on a mounted arm as well.
A name asked for on a kind it does not build for is a :class:`TwmmInputError` naming the field.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator
from importlib import metadata
from typing import Any, Generic, TypeVar

from ..errors import TwmmInputError

T = TypeVar("T")


#: The kinds of robot (``robot_kind``): the planar robot and the 3D one.
ROBOT_KINDS = ("planar", "spatial")


def robot_kind(robot: Any) -> str:
    """The kind of ``robot`` (its ``robot_kind``; ``"planar"`` for an object without one)."""
    return getattr(robot, "robot_kind", "planar")


class Registry(Generic[T]):
    """Names -> constructors of one kind of part, one constructor per kind of robot.

    Args:
        kind: what the parts are, for messages ("balancer", "arm task", ...).
        robots: the robot kinds an entry builds for unless it says otherwise.
        sagittal: hand the constructors the robot's ``sagittal`` view (the planar model of
            any robot) instead of the robot itself.
    """

    def __init__(self, kind: str, robots: tuple[str, ...] = ("planar",),
                 sagittal: bool = False):  # fmt: skip
        self.kind = kind
        self.robots = _check_kinds(robots)
        self.sagittal = sagittal
        #: name -> robot kind -> (constructor, what was registered)
        self._entries: dict[str, dict[str, tuple[Callable[..., T], Any]]] = {}
        self._docs: dict[str, str] = {}

    def register(self, name: str, factory: Callable[..., T] | None = None, *,
                 replace: bool = False, robots: tuple[str, ...] | None = None) -> Any:  # fmt: skip
        """Register ``factory`` under ``name``; without a factory, a class decorator.

        Args:
            name: the name users write (scenario files, ``--flags``, keyword arguments).
            factory: ``factory(robot, config) -> part``; a class is built by its
                ``from_config(robot, config)``.
            replace: allow re-registering an existing name for a robot kind it has already.
            robots: the robot kinds it builds for (default: the class's ``robots``
                attribute, else the registry's :attr:`robots`). A name registered for other
                kinds before keeps those: one name, one constructor per kind.
        """
        if not isinstance(name, str) or not name or name != name.strip():
            raise TwmmInputError(f"{self.kind} name: expected a non-empty string, got {name!r}")

        def add(obj):
            kinds = _check_kinds(robots or getattr(obj, "robots", None) or self.robots)
            entry = self._entries.get(name, {})
            taken = [k for k in kinds if k in entry]
            if taken and not replace:
                raise TwmmInputError(
                    f"{self.kind} {name!r} is registered already (for the {taken[0]} robot); "
                    "pass replace=True to override"
                )
            build = getattr(obj, "from_config", obj) if isinstance(obj, type) else obj
            if not callable(build):
                raise TwmmInputError(f"{self.kind} {name!r}: the factory is not callable")
            for k in kinds:
                entry[k] = (build, obj)
            self._entries[name] = entry
            doc = (getattr(obj, "__doc__", None) or "").strip().splitlines()
            if doc or name not in self._docs:
                self._docs[name] = doc[0] if doc else ""
            if isinstance(obj, type) and not obj.__dict__.get("name"):
                obj.name = name
            return obj

        return add if factory is None else add(factory)

    def unregister(self, name: str) -> None:
        """Remove ``name`` for every robot kind (e.g. a part registered by a test)."""
        self.check(name)
        del self._entries[name]
        del self._docs[name]

    def names(self, robot: str | None = None) -> tuple[str, ...]:
        """The registered names, in registration order (``robot``: those that build for
        that robot kind)."""
        return tuple(n for n, e in self._entries.items() if robot is None or robot in e)

    def robots_of(self, name: str) -> tuple[str, ...]:
        """The robot kinds ``name`` builds for."""
        return tuple(self._entries[self.check(name)])

    def get(self, name: str, robot: str = "planar") -> Any:
        """What was registered as ``name`` (the class, or the factory function) for the robot
        kind ``robot`` (if it has none: its first)."""
        entry = self._entries[self.check(name)]
        return entry.get(robot, next(iter(entry.values())))[1]

    def describe(self) -> dict[str, str]:
        """``{name: first line of its docstring}``, for help texts."""
        return dict(self._docs)

    def check(self, name: str, field: str | None = None, robot: str | None = None) -> str:
        """``name`` if registered (for the robot kind ``robot``, if given); otherwise a
        :class:`TwmmInputError` naming ``field`` (default: the kind) and the names allowed."""
        if not (isinstance(name, str) and name in self._entries):
            raise TwmmInputError(
                f"{field or self.kind}: {name!r} is not a registered {self.kind}; "
                f"registered: {', '.join(self.names(robot)) or '(none)'}"
            )
        if robot is not None and robot not in self._entries[name]:
            raise TwmmInputError(
                f"{field or self.kind}: the {self.kind} {name!r} does not run on a {robot} "
                f"robot (it is built for: {', '.join(self._entries[name])}); for a {robot} "
                f"robot: {', '.join(self.names(robot)) or '(none)'}"
            )
        return name

    def create(self, name: str, *args, field: str | None = None, kind: str | None = None,
               **kwargs) -> T:  # fmt: skip
        """Build the part registered as ``name`` for the robot ``args[0]`` (its kind picks
        the constructor, or ``kind`` if given): ``factory(robot, *rest, **kwargs)``, the
        robot's ``sagittal`` view in its place with a sagittal registry.

        Raises:
            TwmmInputError: ``name`` is not registered, or not for this kind of robot.
        """
        robot = args[0] if args else None
        kind = robot_kind(robot) if kind is None else kind
        build = self._entries[self.check(name, field, kind)][kind][0]
        if self.sagittal and robot is not None:
            args = (getattr(robot, "sagittal", robot), *args[1:])
        return build(*args, **kwargs)

    def build(self, value: Any, *args, field: str | None = None, kind: str | None = None) -> T:
        """A part from ``value``: a registered name (built by :meth:`create` for the robot
        ``args[0]``, as the robot kind ``kind`` if given) or the part object itself."""
        if isinstance(value, str):
            return self.create(value, *args, field=field, kind=kind)
        return value

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)


def _check_kinds(robots) -> tuple[str, ...]:
    """``robots`` as a tuple of robot kinds; an unknown kind is an input error."""
    kinds = (robots,) if isinstance(robots, str) else tuple(robots)
    bad = [k for k in kinds if k not in ROBOT_KINDS]
    if not kinds or bad:
        raise TwmmInputError(
            f"robots: {bad[0] if bad else kinds!r} is not a robot kind; allowed: "
            f"{', '.join(ROBOT_KINDS)}"
        )
    return kinds


#: Pitch balance laws: pitch reference + pitch model -> wheel acceleration reference.
BALANCERS: Registry = Registry("balancer", ROBOT_KINDS, sagittal=True)
#: What the arm does: joint accelerations over (q0, arm) from the tick's terms and the command.
ARM_TASKS: Registry = Registry("arm task")
#: Sources of the pitch model (gamma, beta, eta) of eq. 32.
PITCH_MODELS: Registry = Registry("pitch model", ROBOT_KINDS, sagittal=True)
#: Online estimators of model parameters (e.g. the payload the arm carries).
ESTIMATORS: Registry = Registry("estimator")


def register_balancer(
    name: str,
    factory: Callable | None = None,
    *,
    replace: bool = False,
    robots: tuple[str, ...] | None = None,
):
    """Register a balancer (a :class:`~twmm_wbc.control.interfaces.Balancer`); see
    :class:`Registry`."""
    return BALANCERS.register(name, factory, replace=replace, robots=robots)


def register_arm_task(
    name: str,
    factory: Callable | None = None,
    *,
    replace: bool = False,
    robots: tuple[str, ...] | None = None,
):
    """Register an arm task (an :class:`~twmm_wbc.control.interfaces.ArmTask`); see
    :class:`Registry`."""
    return ARM_TASKS.register(name, factory, replace=replace, robots=robots)


def register_pitch_model(
    name: str,
    factory: Callable | None = None,
    *,
    replace: bool = False,
    robots: tuple[str, ...] | None = None,
):
    """Register a pitch-model source (a :class:`~twmm_wbc.control.interfaces.PitchModelSource`)."""
    return PITCH_MODELS.register(name, factory, replace=replace, robots=robots)


def register_estimator(
    name: str,
    factory: Callable | None = None,
    *,
    replace: bool = False,
    robots: tuple[str, ...] | None = None,
):
    """Register an estimator (an :class:`~twmm_wbc.control.interfaces.Estimator`)."""
    return ESTIMATORS.register(name, factory, replace=replace, robots=robots)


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
