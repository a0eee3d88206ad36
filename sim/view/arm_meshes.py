"""The visuals of a mounted arm, from example-robot-data or the arm's URDF file, placed on
the mounted robot.

:func:`~twmm_wbc.robot.mount.mount_arm` builds the arm's kinematics and inertias only; the viewer
draws the arm with its real visuals. :func:`arm_meshes` loads the arm's visual geometry with
example-robot-data's loader (the URDF's ``<visual>`` meshes through Pinocchio, with the
package folders the loader uses; the Z1 and the Panda ship Collada ``.dae`` files), or with
Pinocchio from the URDF file the arm was mounted from (its folder as the package folder), and
places each object, as :mod:`.visuals` draws it, on the mounted robot's joint that moves it. A
visual on a joint the mount locked (the Panda's fingers, the Z1's gripper) goes on the nearest
kept joint above it, where it sits at the arm's zero posture; the arm's base link goes on the
body, at the mount placement. A mesh is sent to meshcat as one binary triangle mesh, a quarter
of the size of the ``.dae`` text."""

from __future__ import annotations

import functools
from pathlib import Path

import pinocchio as pin

from twmm_wbc.robot.robot import Robot

from .visuals import Visual, drawable, visual_of


def arm_source(robot: Robot) -> str | None:
    """Where the robot's arm came from, if its visuals can be loaded from there: an
    example-robot-data name, or a URDF file's path (None: neither).

    :func:`~twmm_wbc.robot.mount.mount_arm` records it (``robot.arm_source``): a preset's
    ``[arm] source``, or the name or URDF the arm was mounted from.
    """
    import example_robot_data

    source = getattr(robot, "arm_source", None)
    if not isinstance(source, str):
        return None
    if source in example_robot_data.ROBOTS or (source.endswith(".urdf") and Path(source).is_file()):
        return source
    return None


@functools.lru_cache(maxsize=4)
def _arm_visuals(source: str) -> tuple[pin.Model, tuple]:
    """The arm's full model and its drawable visual objects (loaded once per process)."""
    if source.endswith(".urdf"):
        model = pin.buildModelFromUrdf(source)
        try:
            visual = pin.buildGeomFromUrdf(model, source, pin.GeometryType.VISUAL,
                                           package_dirs=[str(Path(source).parent)])  # fmt: skip
        except (RuntimeError, ValueError, OSError):
            return model, ()
    else:
        import example_robot_data

        loaded = example_robot_data.load(source)
        model, visual = loaded.model, loaded.visual_model
    return model, tuple(g for g in visual.geometryObjects if drawable(g.geometry))


def arm_meshes(robot: Robot) -> list[Visual]:
    """The arm's visuals placed on ``robot``'s joints ([] if its arm is neither from
    example-robot-data nor from a URDF file with visuals: it is drawn with rods then).

    Args:
        robot: a robot built by :func:`~twmm_wbc.robot.mount.mount_arm` (a preset or a name).

    Returns:
        One :class:`~.visuals.Visual` per drawable visual of the arm's URDF.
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
        a = kept_above(v.parentJoint)
        if a != 0:
            joint = m.getJointId(arm.names[a])
            place = data.oMi[a].inverse() * data.oMi[v.parentJoint]
        else:
            joint, place = m.parents[mounted_first], base * data.oMi[v.parentJoint]
        out.append(visual_of(v, joint, place * v.placement))
    return out
