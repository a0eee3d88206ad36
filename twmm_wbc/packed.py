"""Attributes kept in a part's packed state array, so a compiled tick can update them in place
while the part's Python API (and its log) reads them by name."""

from __future__ import annotations


def state_field(index: int, doc: str) -> property:
    """A float attribute stored at ``self.state[index]``."""

    def get(self) -> float:
        return float(self.state[index])

    def set_(self, value: float) -> None:
        self.state[index] = value

    return property(get, set_, doc=doc)


__all__ = ["state_field"]
