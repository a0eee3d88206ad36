"""A scenario with some ``[controller]`` keys set: the one way the command line's controller
flags (:func:`twmm_wbc.sim.cli.common.apply_controller_flags`) and ``run_scenario``'s controller
options (:func:`twmm_wbc.sim.run.experiments.run_scenario`) change a scenario's controller, for
every robot and plant.
"""

from __future__ import annotations

import dataclasses

from twmm_wbc.control.registry import ARM_TASKS
from twmm_wbc.errors import TwmmInputError

from .arm_tasks import task_config_keys
from .parse import Scenario, parse_scenario
from .tables import ESTIMATOR_OFF

__all__ = ["QP_KEYS", "with_controller"]

#: the [controller] keys written for a QP arm task: setting an arm task that does not declare
#: them (its ``config_keys``) drops the scenario's (the keys replace the task they were
#: written for)
QP_KEYS = ("qp_backend", "qp_fast")


def _toml_value(key: str, value):
    """A key's value as the scenario file has it: ``None`` is ``estimator``'s ``"none"`` (the
    controller option's None: no estimator); None of any other key is its default (the key
    is dropped: ``...``)."""
    if value is None:
        return ESTIMATOR_OFF if key == "estimator" else ...
    if dataclasses.is_dataclass(value) and not isinstance(value, type):  # payload_rls's
        return dataclasses.asdict(value)
    return value


def with_controller(sc: Scenario, keys: dict) -> Scenario:
    """``sc`` with ``keys`` set in its ``[controller]`` table, checked as the file's are.

    The scenario's source is parsed again with the keys (the errors those of a file with
    them: ``scenario.controller.<key>: ...``, which a caller may rename, as the command line
    does to its flags); the result is ``sc`` with the controller's fields of the new parse
    (``controller``, ``control``, ``source``), so a scenario changed by hand
    (``dataclasses.replace(sc, duration=...)``) keeps its other changes. Setting the arm task
    drops the scenario's QP keys (:data:`QP_KEYS`) that the new task does not declare it
    reads (its class's ``config_keys``: :func:`~.arm_tasks.task_config_keys`).

    Args:
        sc: the scenario. keys: ``[controller]`` key -> value (the file's values: the part
            names, ``"none"``; Python's None is ``estimator = "none"`` and any other key's
            default; a table's, ``payload_rls``, may be its dataclass).

    Returns:
        ``sc`` itself when ``keys`` is empty, else the scenario with them.

    Raises:
        TwmmInputError: an open-loop torque schedule (it has no controller), a key or value
            the scenario's plant refuses (naming ``scenario.controller.<key>``).
    """
    if not keys:
        return sc
    if not sc.controlled:
        raise TwmmInputError(
            f"scenario.controller.{next(iter(keys))}: sets the controller; this 3D scenario "
            "is an open-loop torque schedule ([commands] tau_r, tau_l, arm), it has none"
        )
    given = {k: _toml_value(k, v) for k, v in keys.items()}
    data = dict(sc.source)
    table = dict(data.get("controller", {}))
    if "arm_task" in given:  # the keys of the task they were written for
        kind = None if sc.kind == "planar" else "spatial"
        keeps = task_config_keys(given["arm_task"], kind) if isinstance(
            given["arm_task"], str) and given["arm_task"] in ARM_TASKS else frozenset()  # fmt: skip
        table = {k: v for k, v in table.items() if k not in QP_KEYS or k in keeps}
    table.update(given)
    data["controller"] = {k: v for k, v in table.items() if v is not ...}
    new = parse_scenario(data, sc.name, sc.base)
    return dataclasses.replace(sc, controller=new.controller, control=new.control,
                               source=new.source)  # fmt: skip
