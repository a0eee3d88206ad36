"""External forces: the time window."""

from __future__ import annotations

from twmm_wbc.sim import ExternalForce


def test_window_is_half_open():
    """A force acts on [start, start + duration)."""
    f = ExternalForce("body", (1.0, 0.0), start=0.5, duration=0.25)
    assert not f.active(0.4999)
    assert f.active(0.5) and f.active(0.7)
    assert not f.active(0.75)
    assert not ExternalForce("body", (1.0, 0.0), start=0.5, duration=0.0).active(0.5)
