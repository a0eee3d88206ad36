"""The 3D meshcat view: shapes from the model, the floor grid, the path, the HTML file."""

from __future__ import annotations

import base64
import re

import numpy as np
import pinocchio as pin
import pytest

from twmm_wbc.sim.robots3d import load_robot3d
from twmm_wbc.sim.viewer3d import SpatialScene, inertia_box, record_html3d


@pytest.fixture(scope="module")
def z1():
    return load_robot3d("z1")


def _scene(robot):
    import meshcat

    from twmm_wbc.sim.viewer import _RecordingWindow

    window = _RecordingWindow()
    return SpatialScene(robot, meshcat.Visualizer(window=window)), window


def _row(robot, **values) -> dict:
    row = {k: 0.0 for k in ("t", "x", "y", "psi", "q0", "theta_r", "theta_l")}
    row.update({f"q{i}": 0.0 for i in range(1, robot.n_arm + 1)})
    row.update(values)
    return row


def test_inertia_box_gives_back_the_box():
    assert inertia_box(pin.Inertia.FromBox(3.0, 0.3, 0.4, 0.5)) == pytest.approx((0.3, 0.4, 0.5))


def test_the_scene_is_drawn_from_the_model_and_follows_the_state(z1):
    scene, _ = _scene(z1)
    paths = [p.path for p in scene.parts]
    assert paths[:3] == ["robot/body", "robot/right_wheel", "robot/left_wheel"]
    assert sum(p.startswith("robot/arm/joint") for p in paths) == z1.n_arm
    T0 = scene.transforms(_row(z1))
    T1 = scene.transforms(_row(z1, x=1.0, y=2.0, psi=np.pi / 2, theta_r=1.0))
    right, left = T0["robot/right_wheel"][:3, 3], T0["robot/left_wheel"][:3, 3]
    assert right == pytest.approx([0.0, -z1.W / 2, z1.R]) and left[1] == pytest.approx(z1.W / 2)
    lx, ly = T0["robot/body"][:2, 3]  # the body box at psi = 90 deg: turned about the axle
    assert T1["robot/body"][:2, 3] == pytest.approx([1.0 - ly, 2.0 + lx])
    assert not np.allclose(T0["robot/right_wheel"][:3, :3], T1["robot/right_wheel"][:3, :3])
    lifted = scene.transforms(_row(z1, q2=1.0))  # the arm's joint 2 moves the links after it
    assert not np.allclose(lifted["robot/arm/joint4"], T0["robot/arm/joint4"])
    assert np.allclose(lifted["robot/arm/joint2"][:3, 3], T0["robot/arm/joint2"][:3, 3])


def test_record_html3d_holds_the_grid_the_path_and_the_animation(tmp_path, z1):
    n = 61
    t = np.linspace(0.0, 2.0, n)
    cols = {k: np.zeros(n) for k in _row(z1)}
    cols.update(t=t, x=np.cos(t) - 1.0, y=np.sin(t), psi=t)
    path = record_html3d(z1, cols, tmp_path / "run.html", fps=15)
    html = path.read_text()
    assert "MeshCat.Viewer" in html and "handle_command_bytearray" in html
    assert "http://" not in html.split("<script>")[0]
    blobs = [base64.b64decode(b) for b in re.findall(r'^"([A-Za-z0-9+/=]+)",?$', html, re.M)]
    text = b"".join(blobs)
    for name in (b"floor/grid", b"floor/path", b"robot/body", b"robot/arm/link2"):
        assert name in text, name
    assert b"set_animation" in text and b"animations" in text


def test_the_live_viewer_serves_the_run_on_loopback(z1):
    """--meshcat for a 3D run: a meshcat server on loopback answers, the rows are shown at
    the frame rate of simulated time and the path trace grows with them."""
    import urllib.request

    from twmm_wbc.sim.viewer3d import LiveViewer3D

    live = LiveViewer3D(z1, fps=10.0, trace_every=2)
    try:
        assert live.url.startswith("http://127.0.0.1:")
        for k in range(101):  # 0.1 s of ticks at 1 kHz: 2 frames at 10 fps (t = 0 and 0.1)
            live.update(_row(z1, t=k * 1e-3, x=0.5 * k * 1e-3, psi=0.2 * k * 1e-3))
        assert live._frames == 2 and live._xs == pytest.approx([0.0, 0.05])
        with urllib.request.urlopen(live.url, timeout=10) as resp:
            assert resp.status == 200
    finally:
        live.close()
