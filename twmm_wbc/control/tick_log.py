"""A controller's per-tick log, as a dict or read by name.

A controller's ``log()`` is its own entries (pitch command, pitch model, arm CoG, ...) followed
by its parts' ``log()`` dicts in a fixed order, a later source's entry replacing an earlier one
of the same name. :class:`TickLog` holds that definition once and gives it two ways: the whole
dict (:meth:`TickLog.build`, what ``log()`` returns) and chosen entries written into an array
(:meth:`TickLog.read`), which a runner logging a few columns every tick calls instead: only
the getters and parts its names need run, and no dict is built.

A part may declare its log's names once (:func:`declared_names`: a ``log_names`` tuple, in
``log()``'s order, and ``log_into(out, start)``, which writes those values into
``out[start:start + len(log_names)]``): :meth:`TickLog.read` then takes its values that way,
without the part building its dict. A part with ``log()`` alone is read from its dict.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from functools import partial

import numpy as np

#: an entry's getter: the value of this tick [the entry's unit]
Getter = Callable[[], float]
#: the parts whose ``log()`` follow the own entries, in order (None: a part the controller
#: has not)
Parts = Callable[[], tuple[object | None, ...]]


def pitch_entries(ref: np.ndarray, pm: np.ndarray, ddqw: Getter) -> dict[str, Getter]:
    """The first entries of every controller's log: the pitch command ``q0_cmd`` (``ref[0]``
    [rad]), the wheel acceleration reference ``ddqw_ref`` [rad/s^2] and the pitch model
    ``gamma``, ``beta``, ``eta`` (``pm``, eq. 32).

    Args:
        ref, pm: the controller's pitch reference and pitch model buffers (read each tick).
        ddqw: the getter of the last wheel acceleration reference.
    """
    # (the arrays' own item: a C call a tick, the value float() of the element gives)
    return {
        "q0_cmd": partial(ref.item, 0),
        "ddqw_ref": ddqw,
        "gamma": partial(pm.item, 0),
        "beta": partial(pm.item, 1),
        "eta": partial(pm.item, 2),
    }


def _defining(cls: type, attr: str) -> type | None:
    """The class of ``cls``'s MRO that defines ``attr`` (None: none)."""
    return next((k for k in cls.__mro__ if attr in k.__dict__), None)


def declared_names(part: object) -> tuple[str, ...]:
    """The names ``part`` declares its log has (its ``log_names``), when it declares them and
    writes them with ``log_into``; () otherwise, and for a part whose ``log`` is overridden
    below the class that gives its ``log_into`` (a subclass that changed ``log()`` alone: its
    dict is what it logs)."""
    names = getattr(part, "log_names", ())
    if not names:
        return ()
    cls = type(part)
    into, log = _defining(cls, "log_into"), _defining(cls, "log")
    if into is None or (log is not None and not issubclass(into, log)):
        return ()
    return tuple(names)


class TickLog:
    """The definition of a controller's log.

    Args:
        own: name -> getter of the controller's own entries, in the log's order.
        parts: returns the parts whose ``log()`` follow, in order (called every tick: a part
            replaced on the controller is read from then on).
    """

    def __init__(self, own: dict[str, Getter], parts: Parts):
        self.own = own
        self.parts = parts
        #: names -> (parts, own entries, declared parts' writes, dict parts' reads, missing):
        #: where each name is read
        self._plans: dict[tuple[str, ...], tuple] = {}
        self._last: tuple = (None, None)  # (names, *plan) of the last read

    def build(self) -> dict[str, float]:
        """The whole log of this tick: the own entries, then each part's."""
        out = {name: get() for name, get in self.own.items()}
        for part in self.parts():
            if part is not None:
                out.update(part.log())
        return out

    def read(self, names: tuple[str, ...], out: np.ndarray | list[float],
             built: dict[str, float] | None = None) -> None:  # fmt: skip
        """Write the entries ``names`` of this tick into ``out`` (one per name, NaN for a name
        the log has not): the values :meth:`build` has for them. ``out`` is an array or a
        list of as many floats.

        A part's entries are those it declares (:func:`declared_names`), else those its
        ``log()`` had when these names were first read with these parts (a part's log has
        the same names every tick).

        Args:
            names: the entries; out: where they go.
            built: the controller's log of this tick when it has one already (built, or
                the one of a fallen tick): read from it; None: from the getters and parts.
        """
        if built is not None:
            for i, name in enumerate(names):
                out[i] = built.get(name, math.nan)
            return
        parts = self.parts()
        plan = self._last
        if plan[0] is not names or plan[1] != parts:  # (a runner passes the same names)
            found = self._plans.get(names)
            if found is None or found[0] != parts:
                found = self._plans[names] = (parts, *self._resolve(names, parts))
            plan = self._last = (names, *found)
        _, _, own, declared, by_part, missing = plan
        for col, get in own:
            out[col] = get()
        for source, start, scratch, picks in declared:
            if scratch is None:  # all its names, in its order, from column start: in place
                parts[source].log_into(out, start)
                continue
            parts[source].log_into(scratch, 0)
            for col, i in picks:
                out[col] = scratch[i]
        for source, start, stop, take, entries in by_part:
            log = parts[source].log()
            if take is not None:  # the part's names in consecutive columns: one slice
                try:
                    out[start:stop] = take(log)
                    continue
                except KeyError:  # (a part whose log lost a name: NaN for it, below)
                    pass
            for col, name in entries:
                out[col] = log.get(name, math.nan)
        for col in missing:
            out[col] = math.nan

    def _resolve(self, names: tuple[str, ...], parts: tuple) -> tuple[list, list, list, list]:
        """Where each name comes from, as in :meth:`build`: the last part whose log has it,
        else the own entries; returns (column, getter) of the own entries, (part index,
        first column, a scratch list or None, [(column, index in the part's names), ...]) of
        the parts that declare their names (None: the part's names are the columns from the
        first one on, in its order: it writes them in place), (part index, first column, end
        column, a getter of the names' values as a tuple when their columns are consecutive
        (else None), [(column, name), ...]) of the other parts, and the columns no source
        has."""
        declared = [declared_names(p) if p is not None else () for p in parts]
        keys = [
            set(d) if d else (set(p.log()) if p is not None else set())
            for p, d in zip(parts, declared, strict=True)
        ]
        own, missing = [], []
        by_part: dict[int, list[tuple[int, str]]] = {}
        for col, name in enumerate(names):
            source = next((i for i in reversed(range(len(parts))) if name in keys[i]), None)
            if source is not None:
                by_part.setdefault(source, []).append((col, name))
            elif name in self.own:
                own.append((col, self.own[name]))
            else:
                missing.append(col)
        writes, grouped = [], []
        for source, entries in sorted(by_part.items()):
            cols = [c for c, _ in entries]
            start, stop = cols[0], cols[-1] + 1
            if declared[source]:
                order = declared[source]
                whole = cols == list(range(start, stop)) and tuple(n for _, n in entries) == order
                scratch = None if whole else [math.nan] * len(order)
                writes.append((source, start, scratch, [(c, order.index(n)) for c, n in entries]))
                continue
            take = None
            if len(cols) > 1 and cols == list(range(start, stop)):
                take = operator.itemgetter(*(n for _, n in entries))
            grouped.append((source, start, stop, take, entries))
        return own, writes, grouped, missing


__all__ = ["TickLog", "declared_names", "pitch_entries"]
