"""State fields (twmm_wbc.packed): named float attributes over a packed state array."""

from __future__ import annotations

import numpy as np

from twmm_wbc.packed import state_field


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
