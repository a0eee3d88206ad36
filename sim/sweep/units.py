"""The unit of a scenario key path (``plant.payload`` -> ``kg``), for a sweep's labels.

The units come from the scenario's range table (:data:`~twmm_wbc.sim.scenario.ranges.RANGES`,
where every number of a scenario file has its interval and unit): its keys are patterns (``*``
any command or sensor, ``[i]`` / ``[k]`` any index, ``a/b`` either key), matched here against a
concrete path. A command's parameters (``commands.x_cog.to``) are in the command's unit (an
angle command's in the ``unit`` its table gives), its times in s and its frequency in Hz. A key
without a number (``controller.balancer``) or not in the table has no unit (None).
"""

from __future__ import annotations

import functools
import re

from ..scenario.ranges import RANGES

#: a command's parameters that are in the command's own unit (the rest: times, frequency)
_LEVEL_KEYS = ("value", "before", "after", "from", "to", "offset", "amplitude")
_NAME = "[A-Za-z_][A-Za-z0-9_]*"


def _segment(segment: str) -> str:
    """The regular expression of one dotted segment of a range key."""
    m = re.fullmatch(r"([A-Za-z0-9_/*]+)((?:\[[a-z0-9]\])*)", segment)
    if m is None:
        return re.escape(segment)
    names = "|".join(_NAME if n == "*" else re.escape(n) for n in m[1].split("/"))
    index = "".join(r"\[\d+\]" if c.isalpha() else rf"\[{c}\]"
                    for c in re.findall(r"\[([a-z0-9])\]", m[2]))  # fmt: skip
    return f"(?:{names}){index}"


@functools.cache
def _patterns() -> tuple[tuple[re.Pattern, str], ...]:
    """(pattern, unit) of every range key."""
    return tuple((re.compile(r"\.".join(map(_segment, key.split(".")))), rng.unit)
                 for key, rng in RANGES.items())  # fmt: skip


def _table_unit(path: str) -> str | None:
    """The unit of the range key ``path`` matches (or of its items, for a list), or None."""
    for candidate in (path, f"{path}[0]"):
        for pattern, unit in _patterns():
            if pattern.fullmatch(candidate):
                return unit
    return None


def key_unit(path: str, base: dict | None = None) -> str | None:
    """The unit of the values at a scenario key path, or None when it has none or is unknown.

    Args:
        path: a dotted key path (:mod:`.paths`), e.g. ``sensors.q0.rate``,
            ``disturbances[0].force[0]``, ``commands.x_cog.amplitude``.
        base: the scenario TOML dict the path is set in (for an angle command's ``unit``).

    Returns:
        The unit as the range table writes it (``kg``, ``N``, ``Hz``, ``N m s/rad``), or None.
    """
    m = re.fullmatch(rf"commands\.({_NAME})\.({_NAME})", path)
    if m is not None and m[2] in _LEVEL_KEYS:
        command = (base or {}).get("commands", {}).get(m[1])
        given = command.get("unit") if isinstance(command, dict) else None
        return given if isinstance(given, str) else _table_unit(f"commands.{m[1]}")
    return _table_unit(path)


def labelled(name: str, unit: str | None) -> str:
    """``name [unit]``, or ``name`` without a unit."""
    return f"{name} [{unit}]" if unit else name
