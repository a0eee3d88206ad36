"""How a part keeps its arrays so that a compiled tick can work on them in place.

Two pieces, in the manner of Pinocchio's Model/Data: a part **declares** the arrays it keeps
(:class:`KeptArrays`: its names, shapes and dtypes) and is **handed views** of a caller's
buffer once, when the caller builds it (:meth:`KeptArrays.bind`); from then on the part's own
attributes are those views, so its Python methods and a compiled tick that reads the buffer
see the same numbers. :func:`state_field` names one float of such an array.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import ClassVar, NamedTuple

import numpy as np


def state_field(index: int, doc: str) -> property:
    """A float attribute stored at ``self.state[index]``."""

    def get(self) -> float:
        return float(self.state[index])

    def set_(self, value: float) -> None:
        self.state[index] = value

    return property(get, set_, doc=doc)


class ArraySpec(NamedTuple):
    """The shape and dtype of one array a part keeps."""

    shape: tuple[int, ...]
    dtype: np.dtype


def kept_arrays(**attributes: str) -> Mapping[str, str]:
    """A part's :attr:`KeptArrays.KEPT`: the buffer's name of each array -> the part's
    attribute (path) holding it, in order (read-only)."""
    return MappingProxyType(attributes)


class KeptArrays:
    """A part whose arrays a caller's buffer may hold (mixin).

    A subclass names its arrays in :attr:`KEPT` (the buffer's name -> the attribute that
    holds it, a dotted path for an array of an object the part owns); the arrays exist when
    the part is built, with their values. :meth:`kept` declares them, :meth:`bind` moves them
    into the caller's views and :meth:`_bound` refreshes what the part derives from them.
    """

    #: the buffer's name of each kept array -> the part's attribute (path) holding it
    KEPT: ClassVar[Mapping[str, str]] = MappingProxyType({})

    def kept_array(self, name: str) -> np.ndarray:
        """The kept array ``name`` (the part's current one: after :meth:`bind`, a view)."""
        owner, attr = self._owner(name)
        return getattr(owner, attr)

    def _owner(self, name: str) -> tuple[object, str]:
        *path, attr = self.KEPT[name].split(".")
        owner: object = self
        for step in path:
            owner = getattr(owner, step)
        return owner, attr

    def kept(self) -> dict[str, ArraySpec]:
        """The arrays this part keeps: name -> (shape, dtype), in :attr:`KEPT`'s order."""
        out = {}
        for name in self.KEPT:
            a = self.kept_array(name)
            out[name] = ArraySpec(tuple(a.shape), a.dtype)
        return out

    def bind(self, views: Mapping[str, np.ndarray]) -> None:
        """Keep the arrays in the caller's ``views`` (name -> an array of the declared shape
        and dtype, e.g. a view of a packed buffer): their current values are copied in, and
        the part's attributes are the views from now on.

        Raises:
            ValueError: a view's name is not kept or its shape or dtype is not the declared.
        """
        specs = self.kept()
        for name, view in views.items():
            if name not in specs:
                raise ValueError(f"{type(self).__name__}.bind: {name!r} is not kept")
            spec = specs[name]
            if tuple(view.shape) != spec.shape or view.dtype != spec.dtype:
                raise ValueError(
                    f"{type(self).__name__}.bind: {name!r} must be {spec.dtype} of shape "
                    f"{spec.shape}, got {view.dtype} of shape {tuple(view.shape)}"
                )
            owner, attr = self._owner(name)
            view[...] = getattr(owner, attr)
            setattr(owner, attr, view)
        self._bound()

    def _bound(self) -> None:
        """Refresh what the part derives from its arrays (views of them) after :meth:`bind`."""


__all__ = ["ArraySpec", "KeptArrays", "kept_arrays", "state_field"]
