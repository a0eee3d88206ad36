"""twmm_wbc.compiled.packed: named float attributes over a packed state array, and parts that
declare the arrays they keep and are handed views of a caller's buffer."""

from __future__ import annotations

import numpy as np
import pytest

from twmm_wbc.compiled.packed import KeptArrays, kept_arrays, state_field


class _Part:
    gain = state_field(1, "A gain [1/s].")

    def __init__(self):
        self.state = np.zeros(3)


def test_a_state_field_reads_and_writes_its_slot():
    part = _Part()
    part.gain = 2.5
    assert part.state.tolist() == [0.0, 2.5, 0.0]
    part.state[1] = -1.0  # a compiled tick writes the array in place
    assert part.gain == -1.0 and type(part.gain) is float
    assert _Part.gain.__doc__ == "A gain [1/s]."


class _Owned:
    def __init__(self):
        self.x = np.zeros(2)


class _Keeper(KeptArrays):
    KEPT = kept_arrays(state="state", inner="inner.x")

    def __init__(self):
        self.state = np.array([1.0, 2.0, 3.0])
        self.inner = _Owned()
        self.inner.x[:] = (4.0, 5.0)
        self.first = self.state[:1]  # derived from the array (refreshed by _bound)

    def _bound(self) -> None:
        self.first = self.state[:1]


def test_a_part_declares_its_arrays_and_keeps_the_views_it_is_handed():
    part = _Keeper()
    assert part.kept() == {"state": ((3,), np.dtype(float)), "inner": ((2,), np.dtype(float))}
    buf = np.zeros(5)
    part.bind({"state": buf[:3], "inner": buf[3:]})
    assert buf.tolist() == [1.0, 2.0, 3.0, 4.0, 5.0]  # the values moved into the buffer
    part.state[2] = -1.0  # the part's array is the buffer's
    buf[4] = 7.0  # and a compiled tick's writes are the part's
    assert buf[2] == -1.0 and part.inner.x[1] == 7.0 and part.kept_array("inner")[1] == 7.0
    buf[0] = 9.0
    assert part.first[0] == 9.0  # its derived view follows the buffer


def test_bind_names_the_array_whose_view_does_not_fit():
    part = _Keeper()
    with pytest.raises(ValueError, match=r"'inner' must be float64 of shape \(2,\)"):
        part.bind({"inner": np.zeros(3)})
    with pytest.raises(ValueError, match=r"'other' is not kept"):
        part.bind({"other": np.zeros(3)})
