"""The paper robot's run on the sagittal plant in the one viewer of every robot (sim.view.viewer):
the scene of its model, the HTML file, a real-browser screenshot, the live server."""

from __future__ import annotations

import contextlib
import os
import socket

import numpy as np
import pytest
from meshcat_helpers import animation_track, chromium, headless, recorded_commands

from twmm_wbc import load_robot
from twmm_wbc.sim.plant.sagittal_model import sagittal_model
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.scenario.parse import parse_scenario
from twmm_wbc.sim.view.recording import ROOT, RecordingWindow
from twmm_wbc.sim.view.viewer import FOLLOW_HEIGHT, LiveViewer, RobotScene, record_html


@pytest.fixture(scope="module")
def short_run():
    sine = {"kind": "sine", "amplitude": 0.02, "frequency": 0.5, "start": 0.2, "stop": 1.0}
    sc = parse_scenario({"duration": 1.0, "commands": {"x_cog": sine}})
    return run_scenario(sc)


def _scene(robot) -> RobotScene:
    import meshcat

    return RobotScene(robot, meshcat.Visualizer(window=RecordingWindow()))


#: twmm.urdf's materials as drawn (0xRRGGBB of their rgba, rounded)
BLUE, URDF_ORANGE, DARK, WHITE = 0x3366D9, 0xF28C1A, 0x262626, 0xF2F2F2


def objects_of(scene: RobotScene) -> dict[str, dict]:
    """The meshcat objects a scene drew (on a recording window), by path below the root."""
    import umsgpack

    commands = map(umsgpack.unpackb, scene.vis.window.commands)
    return {c["path"].removeprefix(ROOT + "/"): c["object"] for c in commands
            if c["type"] == "set_object"}  # fmt: skip


def test_the_paper_robot_is_drawn_from_its_urdf_visuals(robot):
    """The planar model (the sagittal plant's) is drawn as its 3D model, each link with its
    URDF's visual and material: the body's blue box, the wheels' dark cylinders across the
    axle, the arm's orange cylinders along its links and the end effector's white ball, no
    stand-in (inertia box, rod, ball); its arm CoG and the CoG's target are markers in the
    vehicle frame (origin at the axle, height R)."""
    scene = _scene(robot)
    names = ("body_0", "link1_0", "link2_0", "link3_0", "ee_0", "left_wheel_0", "right_wheel_0")
    assert sorted(p.path for p in scene.parts) == sorted(f"robot/links/{n}" for n in names)
    objects = objects_of(scene)

    def drawn(name: str) -> tuple[dict, int]:
        (geometry,) = objects[f"robot/links/{name}"]["geometries"]
        (material,) = objects[f"robot/links/{name}"]["materials"]
        return geometry, material["color"]

    box, color = drawn("body_0")
    assert box["type"] == "BoxGeometry" and color == BLUE
    assert (box["width"], box["height"], box["depth"]) == pytest.approx((0.12, 0.6, 0.12))
    for link, length in (("link1_0", 0.2), ("link2_0", 0.2), ("link3_0", 0.14)):
        rod, color = drawn(link)
        assert rod["type"] == "CylinderGeometry" and color == URDF_ORANGE
        assert (rod["height"], rod["radiusTop"]) == pytest.approx((length, 0.02))
    for wheel in ("left_wheel_0", "right_wheel_0"):
        disc, color = drawn(wheel)
        assert disc["type"] == "CylinderGeometry" and color == DARK
        assert (disc["height"], disc["radiusTop"]) == pytest.approx((0.04, 0.2))
    ball, color = drawn("ee_0")
    assert ball["type"] == "SphereGeometry" and ball["radius"] == pytest.approx(0.025)
    assert color == WHITE
    # placed by the forward kinematics, the arm upright at q = 0: meshcat's cylinder axis
    # (its y) along each link (world z), across the axle (world y) for the wheels
    R = scene.robot.R
    T = scene.transforms(_row(0.0) | {"x": 1.0, "q1": 0.0, "q2": 0.0, "q3": 0.0})
    assert T["robot/links/body_0"][:3, 3] == pytest.approx([1.0, 0.0, R + 0.14])
    for link, centre in (("link1_0", 0.24), ("link2_0", 0.44), ("link3_0", 0.61)):
        assert T[f"robot/links/{link}"][:3, 1] == pytest.approx([0.0, 0.0, 1.0], abs=1e-12)
        assert T[f"robot/links/{link}"][:3, 3] == pytest.approx([1.0, 0.0, R + centre])
    for wheel, side in (("left_wheel_0", 1.0), ("right_wheel_0", -1.0)):
        assert np.abs(T[f"robot/links/{wheel}"][:3, 1]) == pytest.approx([0.0, 1.0, 0.0])
        assert T[f"robot/links/{wheel}"][:3, 3] == pytest.approx([1.0, side * 0.43, R])
    assert T["robot/links/ee_0"][:3, 3] == pytest.approx([1.0, 0.0, R + 0.68])
    bent = scene.transforms(_row(0.0) | {"q1": 0.0, "q2": np.pi / 2, "q3": 0.0})
    assert bent["robot/links/link2_0"][:3, 1] == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)
    scene.add_cog()
    T = scene.transforms(_row(0.0) | {"x": 1.0, "x_cog": 0.05, "z_cog": 0.3,
                                      "x_cog_cmd": 0.04, "z_cog_cmd": np.nan})  # fmt: skip
    assert T["markers/cog"][:3, 3] == pytest.approx([1.05, 0.0, scene.robot.R + 0.3])
    assert T["markers/cog_cmd"][2, 3] < -50.0  # z not held: the target is hidden
    T = scene.transforms(_row(0.0) | {"x_cog_cmd": 0.04, "z_cog_cmd": 0.31})
    assert T["markers/cog_cmd"][:3, 3] == pytest.approx([0.04, 0.0, scene.robot.R + 0.31])


def test_the_camera_frames_the_paper_robot_close(robot):
    """The camera stands 2.1 robot sizes from the point the view follows (the paper robot:
    0.88 m tall, its end effector at the zero posture): 1.85 m, as the sagittal viewer's
    1.87 m before 0.3, to the robot's right (meshcat's +z is the world's -y)."""
    from twmm_wbc.sim.view.scene import camera_position, robot_size

    r = _scene(robot).robot
    assert robot_size(r) == pytest.approx(0.88)
    camera = camera_position(r)
    assert np.linalg.norm(camera) == pytest.approx(2.1 * 0.88)
    assert camera[2] > 1.5 and 0.0 < camera[1] < 1.0


def test_record_html_is_self_contained(tmp_path, short_run):
    path = record_html(
        sagittal_model(load_robot()), short_run.log.columns, tmp_path / "run.html", fps=20
    )
    html = path.read_text()
    assert "MeshCat.Viewer" in html and "handle_command_bytearray" in html
    assert "http://" not in html.split("<script>")[0]  # no external resources in the head
    assert html.count('"') > 40  # many recorded commands (objects, animation frames)


def test_wheels_turn_in_the_scene(robot):
    scene = _scene(robot)
    row = {"t": 0.0, "x": 0.0, "theta_w": 0.0, "q0": 0.0, "q1": -0.5, "q2": 1.5, "q3": 0.9,
           "x_cog": 0.0, "z_cog": 0.3}  # fmt: skip
    wheel = next(p for p in scene.transforms(row) if "left_wheel" in p)
    T0 = scene.transforms(row)[wheel]
    row.update(theta_w=1.0, x=0.2)
    T1 = scene.transforms(row)[wheel]
    assert not np.allclose(T0[:3, :3], T1[:3, :3])  # the wheel turned
    assert T1[0, 3] - T0[0, 3] == pytest.approx(0.2)  # and rolled 0.2 m


def test_the_planar_view_follows_the_robot(robot, tmp_path):
    """The scene's root moves against the axle (the point FOLLOW_HEIGHT above the floor
    under it stays at the origin, where the camera looks), live and in the recording; the
    floor's grid covers the run."""
    scene = _scene(robot)
    for x in (0.0, 2.5, -8.0):
        T = scene.transforms(_row(0.0) | {"x": x})
        assert T[ROOT][:3, 3] == pytest.approx([-x, 0.0, -FOLLOW_HEIGHT])
    n = 41
    t = np.linspace(0.0, 4.0, n)
    cols = {k: np.full(n, v) for k, v in _row(0.0).items()}
    cols.update(t=t, x=1.5 * t)  # 6 m: beyond the old 6 m ground centred on 0
    html = record_html(robot, cols, tmp_path / "run.html", fps=10).read_text()
    commands = recorded_commands(html)
    grid = next(
        c for c in commands if c["type"] == "set_object" and c["path"] == "/meshcat/floor/grid"
    )
    (lines,) = grid["object"]["geometries"]
    points = np.frombuffer(lines["data"]["attributes"]["position"]["array"].data, np.float32)
    xs = points.reshape(-1, 3)[:, 0]
    assert xs.min() <= -1.0 and xs.max() >= 6.0 + 1.0  # the run's 6 m and a margin each side
    xs = [p[0] for p in animation_track(commands, ROOT, ".position")]
    assert xs == pytest.approx(list(-1.5 * t))


@pytest.mark.skipif(not chromium() and not os.environ.get("CI"), reason="no chromium here")
def test_recorded_html_renders_the_robot_in_headless_chromium(tmp_path, short_run):
    from PIL import Image

    html = record_html(
        sagittal_model(load_robot()), short_run.log.columns, tmp_path / "run.html", fps=20
    )
    shot = tmp_path / "shot.png"
    headless(html, tmp_path, f"--screenshot={shot}")
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.shape[0] > 100 and img.std() > 10.0  # not blank
    # the orange arm: pixels close to its colour (Lambert shading darkens it a little)
    hue = (img[..., 0] > 150) & (img[..., 1] > 60) & (img[..., 1] < 170) & (img[..., 2] < 90)
    assert hue.sum() > 50
    # the dark wheels: near-black grey pixels (the background has no such colour)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    dark = (r < 70) & (np.abs(r - g) < 12) & (np.abs(g - b) < 12)
    assert dark.sum() > 500
    # the URDF's blue body (0x3366D9, lit: about 1 : 2 : 4.3); the sky's gradient from
    # (135, 206, 250) to navy has green below 1.5 red, the grid and the floor are grey
    blue = (b > 120) & (g > 1.7 * r) & (b > 3.5 * r) & (b > 1.6 * g)
    assert blue.sum() > 300, blue.sum()


def test_live_viewer_serves_on_loopback(robot):
    import urllib.request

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
    live = LiveViewer(robot)
    try:
        out = capsys.readouterr().out
        assert "You can open" not in out and live.url not in out
        assert out == ""
    finally:
        live.close()


def test_live_viewer_paced_at_simulated_time(robot, monkeypatch):
    """The CLI's RealTimePacer around the viewer: on its clock, 0.4 s of simulated ticks wait
    0.4 s, and the viewer draws one frame per 1/fps of simulated time (11 at 25 fps) however
    fast the rows come; a time that goes back starts a new run."""
    from twmm_wbc.sim.cli.execute import RealTimePacer

    live = LiveViewer(robot, fps=25.0)
    shown = []
    monkeypatch.setattr(live.scene, "show", lambda row: shown.append(row["t"]))
    try:
        now = [0.0]
        paced_update = RealTimePacer(live.update, clock=lambda: now[0],
                                     sleep=lambda s: now.__setitem__(0, now[0] + s))  # fmt: skip
        ticks = [k * 1e-3 for k in range(401)]
        for t in ticks:
            paced_update(_row(t))
        assert 0.4 - paced_update.slack <= now[0] <= 0.4 + 1e-9
        assert shown == pytest.approx([k * 0.04 for k in range(11)])
        shown.clear()
        for t in ticks:  # time back at 0: a new run, drawn from its start
            live.update(_row(t))
        assert len(shown) == 11 and shown[0] == 0.0
    finally:
        live.close()


def listening_addresses(pid: int) -> list[tuple[str, int]]:
    """The (address, port) of every TCP socket process ``pid`` listens on (from /proc)."""
    import ipaddress

    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        with contextlib.suppress(OSError):
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
            if link.startswith("socket:["):
                inodes.add(link[8:-1])
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with contextlib.suppress(FileNotFoundError), open(table) as f:
            for line in f.readlines()[1:]:
                cols = line.split()
                if cols[3] != "0A" or cols[9] not in inodes:  # 0A: LISTEN
                    continue
                hex_addr, hex_port = cols[1].split(":")
                raw = bytes.fromhex(hex_addr)  # 32-bit words in host (little-endian) order
                raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
                found.append((str(ipaddress.ip_address(raw)), int(hex_port, 16)))
    return found


@pytest.mark.parametrize("host", [None, "::1"])
def test_the_meshcat_server_listens_on_the_host_only(robot, host):
    """Every socket the meshcat server listens on (its web page and its ZMQ port) is on
    loopback by default; --meshcat-host ::1 moves the page there, the ZMQ port stays on
    127.0.0.1; the URL names the address the page is bound to."""
    if host == "::1" and not socket.has_ipv6:
        pytest.skip("no IPv6 here")
    live = LiveViewer(robot) if host is None else LiveViewer(robot, host=host)
    try:
        found = listening_addresses(live.server.proc.pid)
        web = int(live.url.rsplit(":", 1)[1].split("/")[0])
        zmq = int(live.server.zmq_url.rsplit(":", 1)[1])
        assert {port for _, port in found} == {web, zmq}, found
        expected_web = "127.0.0.1" if host is None else "::1"
        assert {a for a, p in found if p == web} == {expected_web}
        assert {a for a, p in found if p == zmq} == {"127.0.0.1"}
        bracketed = "127.0.0.1" if host is None else "[::1]"
        assert live.url == f"http://{bracketed}:{web}/static/"
    finally:
        live.close()


def test_a_robot_built_from_text_is_drawn():
    """The scene reads the robot's URDF text, so a robot with no file (urdf_path None) draws."""
    from twmm_wbc import RobotParams
    from twmm_wbc.sim.plant.sagittal_model import PlanarRobot

    r = PlanarRobot.from_params(RobotParams())
    assert r.urdf_path is None
    scene = _scene(r)
    assert any("left_wheel" in p for p in scene.transforms(_row(0.0)))


def test_the_viewer_names_before_0_3_warn_and_are_the_one_viewer(robot, tmp_path):
    """The sagittal viewer's module path is the one viewer's (its record_html takes the
    planar model as before); the 3D viewer's names warn and are the one viewer's."""
    import importlib
    import sys

    from twmm_wbc.sim.view import viewer

    sys.modules.pop("twmm_wbc.sim.view.sagittal_viewer", None)
    with pytest.warns(DeprecationWarning, match="sagittal_viewer is deprecated"):
        old = importlib.import_module("twmm_wbc.sim.view.sagittal_viewer")
    assert old is viewer
    for name, new in (("SpatialScene", RobotScene), ("record_html3d", record_html),
                      ("LiveViewer3D", LiveViewer)):  # fmt: skip
        with pytest.warns(DeprecationWarning, match=f"{name} is deprecated"):
            assert getattr(viewer, name) is new
    cols = {k: np.full(3, v) for k, v in _row(0.0).items()} | {"t": np.array([0.0, 0.1, 0.2])}
    assert old.record_html(robot, cols, tmp_path / "old.html").read_text().count('"') > 40
