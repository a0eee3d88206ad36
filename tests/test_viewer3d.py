"""The meshcat view of a 3D run (sim.view.viewer, the one viewer of every robot): shapes from
the model, the floor grid, the path, the HTML file."""

from __future__ import annotations

import os
import re

import numpy as np
import pinocchio as pin
import pytest
from meshcat_helpers import animation_track, chromium, headless, recorded_commands

from twmm_wbc.sim.scenario.robots import load_robot3d
from twmm_wbc.sim.view.viewer import RobotScene, inertia_box, record_html
from twmm_wbc.sim.view.visuals import triangles


@pytest.fixture(scope="module")
def z1():
    return load_robot3d("z1")


def _scene(robot):
    import meshcat

    from twmm_wbc.sim.view.recording import RecordingWindow

    window = RecordingWindow()
    return RobotScene(robot, meshcat.Visualizer(window=window)), window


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
    T0 = scene.transforms(_row(z1))
    T1 = scene.transforms(_row(z1, x=1.0, y=2.0, psi=np.pi / 2, theta_r=1.0))
    right, left = T0["robot/right_wheel"][:3, 3], T0["robot/left_wheel"][:3, 3]
    assert right == pytest.approx([0.0, -z1.W / 2, z1.R]) and left[1] == pytest.approx(z1.W / 2)
    lx, ly = T0["robot/body"][:2, 3]  # the body box at psi = 90 deg: turned about the axle
    assert T1["robot/body"][:2, 3] == pytest.approx([1.0 - ly, 2.0 + lx])
    assert not np.allclose(T0["robot/right_wheel"][:3, :3], T1["robot/right_wheel"][:3, :3])
    lifted = scene.transforms(_row(z1, q2=1.0))  # the arm's joint 2 moves the links after it
    assert not np.allclose(lifted["robot/arm/link04_0"], T0["robot/arm/link04_0"])
    assert np.allclose(lifted["robot/arm/link02_0"][:3, 3], T0["robot/arm/link02_0"][:3, 3])
    assert np.allclose(lifted["robot/arm/link01_0"], T0["robot/arm/link01_0"])


def _paper_without_visuals(keep: tuple[str, ...] = ()):
    """The paper robot from its URDF with the <visual> elements taken out (but those of the
    links in ``keep``)."""
    from twmm_wbc import load_robot
    from twmm_wbc.robot.description import default_urdf_path

    text = default_urdf_path().read_text()

    def strip(link: re.Match) -> str:
        if link.group(1) in keep:
            return link.group(0)
        return re.sub(r"<visual>.*?</visual>", "", link.group(0), flags=re.S)

    return load_robot(re.sub(r'<link name="([^"]+)">.*?</link>', strip, text, flags=re.S))


def test_an_arm_without_visuals_is_drawn_with_rods():
    """A robot whose URDF has no visuals (the paper robot's, taken out) is drawn with the
    stand-ins: its inertia box, its wheels' cylinders, a ball per arm joint and a rod per
    link in the URDF's arm orange."""
    from twmm_wbc.sim.view import scene as scene_module

    paper = _paper_without_visuals()
    scene, _ = _scene(paper)
    paths = [p.path for p in scene.parts]
    assert scene.meshes == [] and scene.visuals == []
    assert paths[:3] == ["robot/body", "robot/right_wheel", "robot/left_wheel"]
    assert sum(p.startswith("robot/arm/joint") for p in paths) == paper.n_arm == 3
    assert sum(p.startswith("robot/arm/link") for p in paths) == 3
    assert scene_module.ARM_COLOR == 0xF28C19  # arm_orange, 0.95 0.55 0.10, truncated
    T0 = scene.transforms(_row(paper))
    lifted = scene.transforms(_row(paper, q1=1.0))
    assert not np.allclose(lifted["robot/arm/joint3"], T0["robot/arm/joint3"])


def test_a_link_without_visuals_keeps_its_stand_in():
    """Only the body and the wheels have visuals: they are drawn from the URDF, the arm
    with rods."""
    paper = _paper_without_visuals(keep=("body", "left_wheel", "right_wheel"))
    scene, _ = _scene(paper)
    paths = sorted(p.path for p in scene.parts)
    links = ["robot/links/body_0", "robot/links/left_wheel_0", "robot/links/right_wheel_0"]
    arm = [f"robot/arm/{k}{i}" for k in ("joint", "link") for i in (1, 2, 3)]
    assert paths == sorted(links + arm)


def test_an_arm_mounted_from_a_urdf_file_is_drawn_with_its_visuals(tmp_path):
    """An arm mounted from a URDF file gets its <visual>s (a cylinder along its link), on
    the mounted joint that moves it; no rod for that link."""
    from twmm_wbc.robot.mount import mount_arm

    urdf = tmp_path / "arm.urdf"
    urdf.write_text("""<robot name="arm">
  <material name="green"><color rgba="0 0.5 0 1"/></material>
  <link name="base"/>
  <link name="l1"><inertial><mass value="1.5"/><origin xyz="0 0 0.1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.03" length="0.2"/></geometry>
      <material name="green"/></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="3"/></joint>
</robot>""")
    robot = mount_arm(str(urdf))
    scene, window = _scene(robot)
    (mesh,) = scene.meshes
    assert mesh.name == "l1_0" and robot.model.names[mesh.joint] == "j1"
    assert mesh.color == 0x008000
    paths = [p.path for p in scene.parts]
    assert "robot/arm/l1_0" in paths and not any(p.startswith("robot/arm/link") for p in paths)
    import umsgpack

    objects = _objects([umsgpack.unpackb(c) for c in window.commands])
    (geometry,) = objects["/meshcat/robot/arm/l1_0"]["geometries"]
    assert geometry["type"] == "CylinderGeometry" and geometry["height"] == pytest.approx(0.2)
    T = scene.transforms(_row(robot, x=0.5, q1=0.3))["robot/arm/l1_0"]
    m = robot.model
    data = m.createData()
    pin.forwardKinematics(m, data, robot.q_pin(np.array([0.5, 0, 0, 0, 0, 0, 0.3])))
    j1 = data.oMi[m.getJointId("j1")]
    assert T[:3, 3] == pytest.approx(j1.act(np.array([0.0, 0.0, 0.1])))
    assert T[:3, 1] == pytest.approx(j1.rotation[:, 2], abs=1e-12)  # along the link's z


@pytest.mark.parametrize(
    ("name", "count", "locked"),
    [("z1", 9, {"gripperMover_0": "joint6"}),
     ("panda", 11, {"panda_leftfinger_0": "panda_joint7", "panda_hand_0": "panda_joint7"})],
)  # fmt: skip
def test_the_arm_is_drawn_with_its_example_robot_data_meshes(name, count, locked):
    """Every visual mesh of the arm's URDF is drawn, each on the mounted robot's joint that
    moves it (a locked joint's on the joint above it), and at the zero posture the meshes sit
    relative to each other as in the arm's own model; the arm's base link on the body."""
    import example_robot_data

    robot = load_robot3d(name)
    scene, _ = _scene(robot)
    meshes = {m.name: m for m in scene.meshes}
    arm = example_robot_data.load(name)
    assert sorted(meshes) == sorted(g.name for g in arm.visual_model.geometryObjects)
    assert len(meshes) == count
    for mesh_name, joint in locked.items():
        assert robot.model.names[meshes[mesh_name].joint] == joint
    base = next(g for g in arm.visual_model.geometryObjects if g.parentJoint == 0)
    assert meshes[base.name].joint == robot.pitch_id
    for m in meshes.values():
        vertices, faces = triangles(m.geometry)
        assert vertices.shape[1] == 3 and faces.shape[1] == 3 and len(faces) > 100
        assert int(faces.max()) < len(vertices)
    T = scene.transforms(_row(robot))
    data = arm.model.createData()
    pin.forwardKinematics(arm.model, data, pin.neutral(arm.model))
    own = {g.name: (data.oMi[g.parentJoint] * g.placement).homogeneous
           for g in arm.visual_model.geometryObjects}  # fmt: skip
    ref = base.name
    for g in arm.visual_model.geometryObjects:
        drawn = np.linalg.inv(T[f"robot/arm/{ref}"]) @ T[f"robot/arm/{g.name}"]
        assert drawn == pytest.approx(np.linalg.inv(own[ref]) @ own[g.name], abs=1e-9), g.name
    # the base link sits on the body's top face, where the preset mounts the arm (0.5 m)
    assert T[f"robot/arm/{ref}"][2, 3] == pytest.approx(robot.R + 0.5)


def test_the_view_follows_the_robot(z1):
    """The scene's root moves against the robot: the axle's point (at the follow height) is
    always at the origin, where the camera looks."""
    from twmm_wbc.sim.view.recording import ROOT
    from twmm_wbc.sim.view.viewer import FOLLOW_HEIGHT

    scene, _ = _scene(z1)
    for x, y in ((0.0, 0.0), (3.0, -2.0), (-7.5, 4.0)):
        T = scene.transforms(_row(z1, x=x, y=y, psi=0.7))
        assert T[ROOT][:3, :3] == pytest.approx(np.eye(3))
        assert T[ROOT][:3, 3] == pytest.approx([-x, -y, -FOLLOW_HEIGHT])
        wheel_mid = 0.5 * (T["robot/right_wheel"][:3, 3] + T["robot/left_wheel"][:3, 3])
        seen = T[ROOT] @ np.append(wheel_mid, 1.0)
        assert seen[:3] == pytest.approx([0.0, 0.0, z1.R - FOLLOW_HEIGHT])


def test_the_end_effector_target_is_drawn_where_the_command_is(z1):
    scene, _ = _scene(z1)
    assert "markers/ee_target" not in scene.transforms(_row(z1))
    scene.add_target()
    T = scene.transforms(_row(z1, x=1.0, ee_x_ref=1.3, ee_y_ref=0.1, ee_z_ref=0.7))
    assert T["markers/ee_target"][:3, 3] == pytest.approx([1.3, 0.1, 0.7])
    outside = scene.transforms(_row(z1, ee_x_ref=np.nan, ee_y_ref=np.nan, ee_z_ref=np.nan))
    assert outside["markers/ee_target"][2, 3] < -50.0  # hidden far below the floor


def _objects(commands: list[dict]) -> dict[str, dict]:
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


def test_record_html_holds_the_grid_the_path_and_the_animation(tmp_path, z1):
    from twmm_wbc.sim.view.recording import ROOT

    n = 61
    t = np.linspace(0.0, 2.0, n)
    cols = {k: np.zeros(n) for k in _row(z1)}
    cols.update(t=t, x=np.cos(t) - 1.0, y=np.sin(t), psi=t)
    path = record_html(z1, cols, tmp_path / "run.html", fps=15)
    html = path.read_text()
    assert "MeshCat.Viewer" in html and "handle_command_bytearray" in html
    assert "http://" not in html.split("<script>")[0]
    commands = recorded_commands(html)
    objects = _objects(commands)
    for name in ("floor/grid", "floor/path", "robot/body", "robot/arm/link02_0"):
        assert f"/meshcat/{name}" in objects, name
    # the Z1's nine meshes, each one binary triangle mesh
    meshes = [p for p in objects if p.startswith("/meshcat/robot/arm/")]
    assert len(meshes) == 9
    for p in meshes:
        (geometry,) = objects[p]["geometries"]
        assert geometry["type"] == "BufferGeometry" and "index" in geometry["data"]
    assert "/meshcat/markers/ee_target" not in objects  # no end-effector windows
    # the view follows: the root moves against the axle, frame by frame
    root = np.array(animation_track(commands, ROOT, ".position"))
    shown = t[::2]  # 30 Hz rows recorded at 15 fps
    assert root[:, 0] == pytest.approx(-(np.cos(shown) - 1.0), abs=1e-6)
    assert root[:, 1] == pytest.approx(-np.sin(shown), abs=1e-6)


def test_record_html_draws_the_end_effector_target_and_its_path(tmp_path, z1):
    n = 31
    t = np.linspace(0.0, 1.0, n)
    cols = {k: np.zeros(n) for k in _row(z1)}
    ref = np.where(t >= 0.5, 1.0, np.nan)  # one window from 0.5 s
    cols.update(t=t, x=0.2 * t, ee_x_ref=0.3 + 0.2 * t * ref, ee_y_ref=0.0 * ref,
                ee_z_ref=0.7 * ref)  # fmt: skip
    commands = recorded_commands(record_html(z1, cols, tmp_path / "run.html", fps=30).read_text())
    objects = _objects(commands)
    assert "/meshcat/markers/ee_target" in objects
    (line,) = objects["/meshcat/markers/ee_path"]["geometries"]
    points = np.frombuffer(line["data"]["attributes"]["position"]["array"].data, np.float32)
    inside = t >= 0.5
    assert points.reshape(-1, 3)[:, 0] == pytest.approx(0.3 + 0.2 * t[inside], abs=1e-6)
    target = np.array(animation_track(commands, "/meshcat/markers/ee_target", ".position"))
    assert target[inside] == pytest.approx(
        np.column_stack([0.3 + 0.2 * t[inside], 0 * t[inside], 0.7 + 0 * t[inside]]), abs=1e-9
    )
    assert np.all(target[~inside, 2] < -50.0)  # hidden before the window


@pytest.mark.skipif(not chromium() and not os.environ.get("CI"), reason="no chromium here")
def test_a_recorded_z1_run_shows_its_meshes_in_headless_chromium(tmp_path, z1):
    """The page of a Z1 run, opened in a real browser: the scene tree holds the arm's nine
    meshes and the target (meshcat adds a node once its object is parsed), and the picture
    has the arm's pale grey-blue and the target path's green."""
    from PIL import Image

    n = 31
    t = np.linspace(0.0, 1.0, n)
    cols = {k: np.zeros(n) for k in _row(z1)}
    posture = np.radians([0.0, 140.0, -100.0, 20.0, 0.0, 0.0])  # reach-while-driving's start
    cols.update({f"q{i + 1}": np.full(n, q) for i, q in enumerate(posture)})
    cols.update(t=t, x=0.3 * t, ee_x_ref=0.34 + 0.1 * np.sin(2 * np.pi * t),
                ee_y_ref=np.zeros(n), ee_z_ref=0.75 + 0.1 * np.cos(2 * np.pi * t))  # fmt: skip
    html = record_html(z1, cols, tmp_path / "run.html", fps=30)
    dom = headless(html, tmp_path, "--dump-dom", budget_ms=3000)
    names = set(re.findall(r'<li class="title">([^<]+)</li>', dom))
    meshes = {m.name for m in RobotScene(z1, _scene(z1)[0].vis).meshes}
    assert len(meshes) == 9 and meshes <= names, sorted(names)
    assert {"ee_target", "ee_path", "grid", "path"} <= names
    shot = tmp_path / "shot.png"
    headless(html, tmp_path, f"--screenshot={shot}")
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)[30:]  # below the controls
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    # the meshes' 0xB2C0D6, lit: pale (the sky never has red above 140) and grey-blue
    pale = (r > 165) & (g > 175) & (b > 195) & (g - r < 30) & (b - g < 40)
    assert pale.sum() > 300, pale.sum()
    green = (g > 130) & (r < 100) & (b < 120) & (g - r > 60)
    assert green.sum() > 30, green.sum()


def test_the_live_viewer_serves_the_run_on_loopback(z1):
    """--meshcat for a 3D run: a meshcat server on loopback answers, the rows are shown at
    the frame rate of simulated time and the path trace grows with them."""
    import urllib.request

    from twmm_wbc.sim.view.viewer import LiveViewer

    live = LiveViewer(z1, fps=10.0, trace_every=2)
    try:
        assert live.url.startswith("http://127.0.0.1:")
        for k in range(101):  # 0.1 s of ticks at 1 kHz: 2 frames at 10 fps (t = 0 and 0.1)
            live.update(_row(z1, t=k * 1e-3, x=0.5 * k * 1e-3, psi=0.2 * k * 1e-3))
        assert live._frames == 2 and live._xs == pytest.approx([0.0, 0.05])
        assert not live.scene.targets  # no end-effector columns: no target drawn
        for k in range(101, 201):  # a run with a target: drawn, its path growing
            live.update(_row(z1, t=k * 1e-3, ee_x_ref=1.0, ee_y_ref=0.0, ee_z_ref=0.5 + k * 1e-3))
        assert live.scene.targets and np.array(live._targets) == pytest.approx(
            np.array([[1.0, 0.0, 0.7]])
        )
        with urllib.request.urlopen(live.url, timeout=10) as resp:
            assert resp.status == 200
    finally:
        live.close()
