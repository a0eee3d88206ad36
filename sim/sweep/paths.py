"""Dotted key paths into a scenario's TOML dict: ``plant.payload``, ``disturbances[0].force[1]``.

A path is table keys joined by dots, each optionally followed by ``[i]`` list indices. Setting
a path creates the tables it passes through (so ``sensors.q0.rate`` works on a scenario with no
[sensors]); a list index must exist in the base scenario (the sweep cannot guess the rest of a
list's items).
"""

from __future__ import annotations

import re
from typing import Any

from ..scenario.ranges import ScenarioError, show

_KEY = r"[A-Za-z_][A-Za-z0-9_]*"
PATH_PATTERN = re.compile(rf"{_KEY}(\[\d+\])*(\.{_KEY}(\[\d+\])*)*")
_TOKEN = re.compile(rf"({_KEY})|\[(\d+)\]")


def parse_path(where: str, path: Any) -> tuple[str | int, ...]:
    """The keys (str) and indices (int) of a dotted path.

    Args:
        where: the spec key the path came from, for errors; path: the text.

    Raises:
        ScenarioError: not a string, or not of the form ``key.key[i].key``.
    """
    if not isinstance(path, str) or not PATH_PATTERN.fullmatch(path):
        raise ScenarioError(
            f"{where}: {show(path)} is not a key path (table keys joined by '.', list items as "
            "[i], e.g. 'plant.payload' or 'disturbances[0].force[0]')"
        )
    return tuple(m[1] if m[1] else int(m[2]) for m in _TOKEN.finditer(path))


def get_path(data: dict, tokens: tuple[str | int, ...]) -> Any:
    """The value at ``tokens`` in ``data``; KeyError if any part of the path is missing."""
    node: Any = data
    for tok in tokens:
        if isinstance(tok, int):
            if not isinstance(node, list) or tok >= len(node):
                raise KeyError(tok)
        elif not isinstance(node, dict) or tok not in node:
            raise KeyError(tok)
        node = node[tok]
    return node


def set_path(data: dict, tokens: tuple[str | int, ...], value: Any, where: str) -> None:
    """Set the value at ``tokens`` in ``data`` (in place), creating the tables on the way.

    Args:
        data: a scenario's TOML dict; tokens: from :func:`parse_path`; value: what to put
            there; where: the spec key, for errors.

    Raises:
        ScenarioError: the path goes through a value that is not a table or a list, or names
            a list item the base scenario does not have.
    """
    node: Any = data
    shown = ""
    for k, tok in enumerate(tokens):
        last = k == len(tokens) - 1
        if isinstance(tok, int):
            if not isinstance(node, list) or tok >= len(node):
                have = f"a list of {len(node)}" if isinstance(node, list) else show(node)
                raise ScenarioError(
                    f"{where}: scenario.{shown} has no item [{tok}] in the base scenario "
                    f"(it is {have}); a sweep sets items of lists the base scenario has"
                )
            shown += f"[{tok}]"
        else:
            if not isinstance(node, dict):
                raise ScenarioError(
                    f"{where}: scenario.{shown} is {show(node)}, not a table: it has no key {tok!r}"
                )
            shown += ("." if shown else "") + tok
            if not last and tok not in node:
                node[tok] = [] if isinstance(tokens[k + 1], int) else {}
        if last:
            node[tok] = value
        else:
            node = node[tok]
