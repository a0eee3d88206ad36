"""Small input checks shared by the library; each error names the offending field."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from .errors import TwmmInputError


def as_vector(name: str, value, size: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite 1-D float array, optionally of length ``size``.

    Raises:
        TwmmInputError: naming ``name`` when the value is not 1-D, has the wrong length or holds
            NaN / inf.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TwmmInputError(f"{name}: expected a vector of numbers, got {value!r}") from exc
    if arr.ndim == 0 and size == 1:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise TwmmInputError(f"{name}: expected a 1-D vector, got an array of shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise TwmmInputError(f"{name}: expected {size} values, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise TwmmInputError(f"{name}: values must be finite, got {arr.tolist()}")
    return arr


def as_scalar(name: str, value) -> float:
    """Return ``value`` as a finite float, or raise an error naming ``name``."""
    if isinstance(value, bool):
        raise TwmmInputError(f"{name}: expected a number, got a bool")
    try:
        out = float(value)
    except (TypeError, ValueError) as exc:
        raise TwmmInputError(f"{name}: expected a number, got {value!r}") from exc
    if not math.isfinite(out):
        raise TwmmInputError(f"{name}: must be finite, got {out}")
    return out


def positive(name: str, value) -> float:
    """Return ``value`` as a finite float > 0, or raise an error naming ``name``."""
    out = as_scalar(name, value)
    if out <= 0.0:
        raise TwmmInputError(f"{name}: must be > 0, got {out}")
    return out


def non_negative(name: str, value) -> float:
    """Return ``value`` as a finite float >= 0, or raise an error naming ``name``."""
    out = as_scalar(name, value)
    if out < 0.0:
        raise TwmmInputError(f"{name}: must be >= 0, got {out}")
    return out


def positive_vector(name: str, value, size: int | None = None) -> np.ndarray:
    """Return a finite vector whose entries are all > 0."""
    arr = as_vector(name, value, size)
    bad = np.flatnonzero(arr <= 0.0)
    if bad.size:
        raise TwmmInputError(f"{name}[{int(bad[0])}]: must be > 0, got {arr[bad[0]]}")
    return arr


def one_of(name: str, value: str, allowed: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``allowed``, else raise an error listing them."""
    if value not in allowed:
        raise TwmmInputError(f"{name}: {value!r} is not one of {', '.join(map(repr, allowed))}")
    return value


def positive_fields(obj, *names: str) -> None:
    """Check that each named attribute of ``obj`` is a finite number > 0."""
    for name in names:
        positive(name, getattr(obj, name))


def replace_fields(obj, changes: dict, what: str):
    """A copy of the dataclass ``obj`` with ``changes`` applied (its checks run again).

    Raises:
        TwmmInputError: listing the allowed names when ``changes`` has an unknown one; ``what``
            names the kind of thing (e.g. "robot parameter").
    """
    known = set(obj.__dataclass_fields__)
    unknown = sorted(set(changes) - known)
    if unknown:
        raise TwmmInputError(f"unknown {what}(s) {unknown}; allowed: {sorted(known)}")
    return dataclasses.replace(obj, **changes)
