"""What the registered arm tasks declare that a scenario's checks read: the ``[controller]``
keys a task takes (its class's ``config_keys``: the QP task's ``qp_backend``, ``qp_fast``) and
the commands it reads (its ``command_fields``: the CoG tasks' ``x_cog``, ...).

The checks of a scenario file and of the command line's flags ask these, never a task's
name, so a user's registered task is taken as a shipped one of the same declarations (a
task registered as a factory function declares nothing).
"""

from __future__ import annotations

from twmm_wbc.control.registry import ARM_TASKS

__all__ = ["cog_tasks", "reads_cog", "task_config_keys", "tasks_taking"]


def _declared(task: str, attribute: str, kind: str | None) -> frozenset[str]:
    found = ARM_TASKS.get(task, kind) if kind is not None else ARM_TASKS.get(task)
    return frozenset(getattr(found, attribute, ()))


def task_config_keys(task: str, kind: str | None = None) -> frozenset[str]:
    """The ``[controller]`` keys the registered arm task ``task`` declares it reads beyond
    every task's (``config_keys``).

    Args:
        task: a registered arm task's name; kind: the robot kind it is built for
            (``"planar"`` | ``"spatial"``; None: its first).
    """
    return _declared(task, "config_keys", kind)


def tasks_taking(key: str) -> list[str]:
    """The registered arm tasks that declare the ``[controller]`` key ``key``."""
    return [n for n in ARM_TASKS if key in task_config_keys(n)]


def reads_cog(task: str, kind: str | None = "spatial") -> bool:
    """Whether the registered arm task ``task`` reads the CoG command (``x_cog`` in its
    ``command_fields``), as built for robot kind ``kind`` (default the 3D robot's)."""
    return "x_cog" in _declared(task, "command_fields", kind)


def cog_tasks() -> list[str]:
    """The registered arm tasks that read the CoG command."""
    return [n for n in ARM_TASKS if reads_cog(n, None)]
