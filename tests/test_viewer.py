"""meshcat recording: the scene from the URDF, the HTML file, and a real-browser screenshot."""

from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np
import pytest

from twmm_wbc import load_robot
from twmm_wbc.sim.experiments import run_scenario
from twmm_wbc.sim.scenario import parse_scenario
from twmm_wbc.sim.viewer import record_html, urdf_visuals

ORANGE = np.array([242, 140, 25])  # arm_orange in robot/twmm.urdf, before shading


@pytest.fixture(scope="module")
def short_run():
    sine = {"kind": "sine", "amplitude": 0.02, "frequency": 0.5, "start": 0.2, "stop": 1.0}
    sc = parse_scenario({"duration": 1.0, "commands": {"x_cog": sine}})
    return run_scenario(sc)


def test_visuals_come_from_the_urdf(robot):
    vis = urdf_visuals(robot.urdf_path.read_text())
    shapes = {(v.link, v.shape) for v in vis}
    assert ("body", "box") in shapes and ("left_wheel", "cylinder") in shapes
    assert {("link1", "cylinder"), ("link2", "cylinder"), ("link3", "cylinder")} <= shapes
    arm = next(v for v in vis if v.link == "link1")
    assert arm.color == (242 << 16) | (140 << 8) | 25


def test_record_html_is_self_contained(tmp_path, short_run):
    path = record_html(load_robot(), short_run.log.columns, tmp_path / "run.html", fps=20)
    html = path.read_text()
    assert "MeshCat.Viewer" in html and "handle_command_bytearray" in html
    assert "http://" not in html.split("<script>")[0]  # no external resources in the head
    assert html.count('"') > 40  # many recorded commands (objects, animation frames)


def test_wheels_turn_in_the_scene(robot):
    import meshcat

    from twmm_wbc.sim.viewer import RobotScene, _RecordingWindow

    scene = RobotScene(robot, meshcat.Visualizer(window=_RecordingWindow()))
    row = {"t": 0.0, "x": 0.0, "theta_w": 0.0, "q0": 0.0, "q1": -0.5, "q2": 1.5, "q3": 0.9,
           "x_cog": 0.0, "z_cog": 0.3}  # fmt: skip
    wheel = next(p for p in scene.transforms(row) if "left_wheel" in p)
    T0 = scene.transforms(row)[wheel]
    row.update(theta_w=1.0, x=0.2)
    T1 = scene.transforms(row)[wheel]
    assert not np.allclose(T0[:3, :3], T1[:3, :3])  # the wheel turned
    assert T1[0, 3] - T0[0, 3] == pytest.approx(0.2)  # and rolled 0.2 m


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(not _chromium() and not os.environ.get("CI"), reason="no chromium here")
def test_recorded_html_renders_the_robot_in_headless_chromium(tmp_path, short_run):
    from PIL import Image

    exe = _chromium()
    assert exe, "CI must install Debian's chromium (.ci/run does)"
    html = record_html(load_robot(), short_run.log.columns, tmp_path / "run.html", fps=20)
    shot = tmp_path / "shot.png"
    cmd = [
        exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}", "--window-size=900,650",
        "--virtual-time-budget=4000", f"--screenshot={shot}", html.resolve().as_uri(),
    ]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True, timeout=120)
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.shape[0] > 100 and img.std() > 10.0  # not blank
    # the orange arm: pixels close to its colour (Lambert shading darkens it a little)
    hue = (img[..., 0] > 150) & (img[..., 1] > 60) & (img[..., 1] < 170) & (img[..., 2] < 90)
    assert hue.sum() > 50
    # the dark wheels: near-black grey pixels (the background has no such colour)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    dark = (r < 70) & (np.abs(r - g) < 12) & (np.abs(g - b) < 12)
    assert dark.sum() > 500


def test_live_viewer_serves_on_loopback(robot):
    import urllib.request

    from twmm_wbc.sim.viewer import LiveViewer

    live = LiveViewer(robot)
    try:
        assert live.url.startswith("http://127.0.0.1:")
        row = {"t": 0.0, "x": 0.0, "theta_w": 0.0, "q0": 0.0, "q1": -0.5, "q2": 1.5, "q3": 0.9,
               "x_cog": 0.0, "z_cog": 0.3}  # fmt: skip
        live.update(row)
        with urllib.request.urlopen(live.url, timeout=10) as resp:
            assert resp.status == 200
    finally:
        live.close()


def _row(t: float) -> dict:
    return {"t": t, "x": 0.1 * t, "theta_w": 0.5 * t, "q0": 0.0, "q1": -0.5, "q2": 1.5,
            "q3": 0.9, "x_cog": 0.0, "z_cog": 0.3}  # fmt: skip


def test_live_viewer_leaves_the_url_to_the_caller(robot, capsys):
    """meshcat's own "You can open the visualizer..." lines do not reach stdout: the CLI
    prints the URL once, itself."""
    from twmm_wbc.sim.viewer import LiveViewer

    live = LiveViewer(robot)
    try:
        out = capsys.readouterr().out
        assert "You can open" not in out and live.url not in out
        assert out == ""
    finally:
        live.close()


def test_live_viewer_paced_at_simulated_time(robot, monkeypatch):
    """The CLI's RealTimePacer around the viewer (on a clock the test drives): 0.4 s of
    simulated ticks wait until 0.4 s of that clock has passed, with a frame every 1/25 s of
    simulated time; the viewer alone sends the same frames and never waits."""
    import time

    from twmm_wbc.sim.cli.run import RealTimePacer
    from twmm_wbc.sim.viewer import LiveViewer

    live = LiveViewer(robot, fps=25.0)
    try:
        shown = []
        show = live.scene.show
        monkeypatch.setattr(live.scene, "show", lambda row: (shown.append(row["t"]), show(row)))
        now = [50.0]  # the wall clock [s]: it moves only when the pacer sleeps

        def sleep(dt: float) -> None:
            now[0] += dt

        ticks = [k * 1e-3 for k in range(401)]
        paced_update = RealTimePacer(live.update, clock=lambda: now[0], sleep=sleep)
        for t in ticks:
            paced_update(_row(t))
        assert 50.4 - paced_update.slack <= now[0] <= 50.4  # played at simulated time
        assert len(shown) == 11 and shown[-1] == ticks[-1]  # 0, 0.04, ..., 0.4 s
        shown.clear()

        def no_sleep(dt: float) -> None:
            raise AssertionError(f"the viewer waited {dt} s")

        with monkeypatch.context() as patched:
            patched.setattr(time, "sleep", no_sleep)
            live.update(_row(0.0))  # time back at 0: a new run
            for t in ticks[1:]:
                live.update(_row(t))
        assert len(shown) == 11  # the same frames, as fast as the rows come
    finally:
        live.close()


def test_a_robot_built_from_text_is_drawn():
    """The scene reads the robot's URDF text, so a robot with no file (urdf_path None) draws."""
    import meshcat

    from twmm_wbc import RobotParams, robot_from_params
    from twmm_wbc.sim.viewer import RobotScene, _RecordingWindow

    r = robot_from_params(RobotParams())
    assert r.urdf_path is None
    scene = RobotScene(r, meshcat.Visualizer(window=_RecordingWindow()))
    assert any("left_wheel" in p for p in scene.transforms(_row(0.0)))
