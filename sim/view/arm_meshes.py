"""The visual meshes of a mounted arm, from example-robot-data, placed on the mounted robot.

:func:`~twmm_wbc.robot.mount.mount_arm` builds the arm's kinematics and inertias only; the viewer
draws the arm with its real meshes. :func:`arm_meshes` loads the arm's visual geometry with
example-robot-data's loader (the URDF's ``<visual>`` meshes through Pinocchio, with the
package folders the loader uses; the Z1 and the Panda ship Collada ``.dae`` files), takes each
mesh's triangles as Pinocchio loaded them (scale applied) and places each on the mounted
robot's joint that moves it. A mesh on a joint the mount locked (the Panda's fingers, the
Z1's gripper) goes on the nearest kept joint above it, where it sits at the arm's zero
posture; the arm's base link goes on the body, at the mount placement. Triangles are sent to
meshcat as one binary mesh each, a quarter of the size of the ``.dae`` text.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from twmm_wbc.robot.robot import Robot


@dataclass(frozen=True)
class ArmMesh:
    """One visual mesh of the arm, as drawn.

    Attributes:
        name: the geometry's name in the arm's visual model (e.g. ``link02_0``).
        joint: the mounted robot's joint it moves with (an index of ``robot.model``).
        placement: its 4 x 4 placement in that joint's frame [m].
        vertices: (n, 3) float32 [m] in the mesh's frame; faces: (m, 3) uint32 indices.
        color: 0xRRGGBB of the URDF's material; opacity: its alpha.
    """

    name: str
    joint: int
    placement: np.ndarray
    vertices: np.ndarray
    faces: np.ndarray
    color: int
    opacity: float


@dataclass(frozen=True)
class _Visual:
    name: str
    joint: int  # in the arm's own model
    placement: pin.SE3
    vertices: np.ndarray
    faces: np.ndarray
    rgba: tuple[float, float, float, float]


def arm_source(robot: Robot) -> str | None:
    """The example-robot-data name the robot's arm came from (None: not from there).

    :func:`~twmm_wbc.robot.mount.mount_arm` records it (``robot.arm_source``): a preset's
    ``[arm] source``, or the name the arm was mounted from.
    """
    import example_robot_data

    source = getattr(robot, "arm_source", None)
    return source if isinstance(source, str) and source in example_robot_data.ROBOTS else None


def _triangles(geometry) -> tuple[np.ndarray, np.ndarray] | None:
    """The vertices and faces of a loaded mesh (None: not a mesh)."""
    if not hasattr(geometry, "num_tris"):
        return None
    vertices = np.asarray(geometry.vertices(), dtype=np.float32)
    tri = geometry.tri_indices
    faces = np.array([(t[0], t[1], t[2]) for t in map(tri, range(geometry.num_tris))],
                     dtype=np.uint32).reshape(-1, 3)  # fmt: skip
    return vertices, faces


@functools.lru_cache(maxsize=4)
def _arm_visuals(source: str) -> tuple[pin.Model, tuple[_Visual, ...]]:
    """The arm's full model and its visual meshes (loaded once per process)."""
    import example_robot_data

    loaded = example_robot_data.load(source)
    out = []
    for g in loaded.visual_model.geometryObjects:
        tris = _triangles(g.geometry)
        if tris is None:
            continue
        rgba = tuple(float(c) for c in g.meshColor)
        out.append(_Visual(g.name, int(g.parentJoint), pin.SE3(g.placement), *tris, rgba))
    return loaded.model, tuple(out)


def _rgb(rgba: tuple[float, ...]) -> int:
    r, g, b = (min(255, max(0, round(255 * c))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def arm_meshes(robot: Robot) -> list[ArmMesh]:
    """The arm's visual meshes placed on ``robot``'s joints ([] if its arm is not from
    example-robot-data: it is drawn with rods then).

    Args:
        robot: a robot built by :func:`~twmm_wbc.robot.mount.mount_arm` (a preset or a name).

    Returns:
        One :class:`ArmMesh` per visual mesh of the arm's URDF.
    """
    source = arm_source(robot)
    if source is None:
        return []
    arm, visuals = _arm_visuals(source)
    m = robot.model
    kept = set(m.names)
    data = arm.createData()
    pin.forwardKinematics(arm, data, pin.neutral(arm))

    def kept_above(j: int) -> int:
        while j != 0 and arm.names[j] not in kept:
            j = arm.parents[j]
        return j

    firsts = [j for j in range(1, arm.njoints)
              if arm.names[j] in kept and kept_above(arm.parents[j]) == 0]  # fmt: skip
    if not firsts:
        return []
    first = firsts[0]
    mounted_first = m.getJointId(arm.names[first])
    # the arm's base (its universe) in the frame of the body joint the arm hangs from
    first_origin = data.oMi[arm.parents[first]] * arm.jointPlacements[first]
    base = m.jointPlacements[mounted_first] * first_origin.inverse()
    out = []
    for v in visuals:
        a = kept_above(v.joint)
        if a != 0:
            joint, place = m.getJointId(arm.names[a]), data.oMi[a].inverse() * data.oMi[v.joint]
        else:
            joint, place = m.parents[mounted_first], base * data.oMi[v.joint]
        out.append(ArmMesh(v.name, int(joint), (place * v.placement).homogeneous, v.vertices,
                           v.faces, _rgb(v.rgba), float(v.rgba[3])))  # fmt: skip
    return out
