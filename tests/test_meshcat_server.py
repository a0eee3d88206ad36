"""The meshcat server process of the live viewers: a server that never says where it listens
is ended after START_TIMEOUT and reported, instead of hanging the run."""

from __future__ import annotations

import sys

import pytest

from twmm_wbc.sim.view import meshcat_server


def test_a_server_that_never_reports_is_ended_and_reported(monkeypatch):
    monkeypatch.setattr(meshcat_server, "START_TIMEOUT", 0.5)
    silent = [sys.executable, "-c", "import time; time.sleep(600)"]
    monkeypatch.setattr(meshcat_server, "server_command", lambda host: silent)
    with pytest.raises(
        RuntimeError, match=r"before it said where it listens \(it is given 0.5 s\)"
    ):
        meshcat_server.MeshcatServer()


def test_the_server_command_names_the_host():
    cmd = meshcat_server.server_command("::1")
    assert cmd[-2:] == ["--host", "::1"] and "twmm_wbc.sim.view.meshcat_server" in cmd
