"""A small TOML writer for scenario dicts (tables, arrays of tables, inline tables, scalars).

Enough for what a scenario file holds; :func:`dumps` checks that its text reads back to the
same dict, so a worst case written with it replays with the very same numbers (floats as
Python's shortest round-trip ``repr``).
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

from twmm_wbc.tomlcompat import tomllib

_BARE = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    return k if _BARE.fullmatch(k) else json.dumps(k)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def dumps(data: dict, header: str = "") -> str:
    """TOML text of ``data`` (after ``header``, comment lines), checked to read back equal.

    Raises:
        TypeError: a value TOML cannot hold; ValueError: the text does not read back equal.
    """
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    tables = []
    for k, v in data.items():
        if isinstance(v, dict) or _is_table_array(v):
            tables.append((k, v))
        else:
            lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in tables:
        blocks = [v] if isinstance(v, dict) else v
        for block in blocks:
            lines.append("")
            lines.append(f"[{_key(k)}]" if isinstance(v, dict) else f"[[{_key(k)}]]")
            lines.extend(f"{_key(kk)} = {_value(vv)}" for kk, vv in block.items())
    text = "\n".join(lines) + "\n"
    if not _same(tomllib.loads(text), data):
        raise ValueError("the TOML written does not read back as the same data")
    return text


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b
