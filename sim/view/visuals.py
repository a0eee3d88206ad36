"""A robot's visual geometry as the viewer draws it: one :class:`Visual` per geometry object
(a URDF's ``<visual>`` element, or a mounted arm's mesh), and the one way such an object
becomes meshcat geometry (:func:`meshcat_shape`).

:func:`urdf_visuals` has Pinocchio build the visuals of the robot's own URDF on the robot's
model (``pin.buildGeomFromUrdfString``, geometry type ``VISUAL``): each box, cylinder,
sphere or mesh with its material's colour, on the joint that moves its link, placed in that
joint's frame. A mounted arm's meshes come from :mod:`.arm_meshes` as the same objects.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["Visual", "drawable", "meshcat_shape", "rgb", "triangles", "urdf_visuals", "visual_of"]

#: meshcat's cylinder is along its y axis, a URDF's (coal's) along z: the rotation taking
#: meshcat's y to z (+90 deg about x)
_Y_TO_Z = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0],
                    [0.0, 0.0, 0.0, 1.0]])  # fmt: skip


#: the coal primitives meshcat draws (besides triangle meshes)
_PRIMITIVES = ("Box", "Cylinder", "Sphere")


@dataclass(frozen=True)
class Visual:
    """One geometry object of a robot, as drawn.

    Attributes:
        name: its name in the visual model (Pinocchio's: the link's name and ``_0``, ...).
        joint: the robot's joint it moves with (an index of ``robot.model``).
        placement: its 4 x 4 placement in that joint's frame [m].
        geometry: the shape (coal's ``Box``, ``Cylinder``, ``Sphere`` or a triangle mesh,
            its scale applied), in its own frame [m].
        color: 0xRRGGBB of its material; opacity: its alpha.
    """

    name: str
    joint: int
    placement: np.ndarray
    geometry: object
    color: int
    opacity: float


def rgb(rgba) -> int:
    """0xRRGGBB of an (r, g, b[, a]) colour with components in [0, 1]."""
    r, g, b = (min(255, max(0, round(255 * float(c)))) for c in list(rgba)[:3])
    return (r << 16) | (g << 8) | b


def triangles(geometry) -> tuple[np.ndarray, np.ndarray] | None:
    """The (n, 3) float32 vertices [m] and (m, 3) uint32 faces of a loaded mesh (None: not a
    mesh)."""
    if not hasattr(geometry, "num_tris"):
        return None
    vertices = np.asarray(geometry.vertices(), dtype=np.float32)
    tri = geometry.tri_indices
    faces = np.array([(t[0], t[1], t[2]) for t in map(tri, range(geometry.num_tris))],
                     dtype=np.uint32).reshape(-1, 3)  # fmt: skip
    return vertices, faces


def meshcat_shape(geometry):
    """The meshcat geometry of a coal shape, and the 4 x 4 transform from the meshcat
    object's frame to the shape's (identity but for a cylinder: meshcat's is along y).

    Returns:
        (geometry, transform), or None for a shape meshcat has no geometry for (a capsule, a
        cone, a height field, ...).
    """
    import meshcat.geometry as g

    if not drawable(geometry):
        return None
    kind = type(geometry).__name__
    if kind == "Box":
        return g.Box([2.0 * float(h) for h in geometry.halfSide]), np.eye(4)
    if kind == "Cylinder":
        return g.Cylinder(2.0 * float(geometry.halfLength), float(geometry.radius)), _Y_TO_Z
    if kind == "Sphere":
        return g.Sphere(float(geometry.radius)), np.eye(4)
    return g.TriangularMeshGeometry(*triangles(geometry)), np.eye(4)


def drawable(geometry) -> bool:
    """Whether :func:`meshcat_shape` draws this coal shape (a box, cylinder, sphere or
    triangle mesh)."""
    return type(geometry).__name__ in _PRIMITIVES or hasattr(geometry, "num_tris")


def visual_of(obj, joint: int, placement: pin.SE3) -> Visual:
    """The :class:`Visual` of a Pinocchio geometry object drawn on ``joint`` at
    ``placement`` (in that joint's frame)."""
    alpha = float(obj.meshColor[3])
    return Visual(obj.name, int(joint), placement.homogeneous, obj.geometry, rgb(obj.meshColor),
                  alpha if math.isfinite(alpha) else 1.0)  # fmt: skip


def urdf_visuals(robot) -> list[Visual]:
    """The visuals of the robot's own URDF (``robot.urdf_text``), on ``robot.model``'s
    joints ([] without a URDF; a URDF whose visuals cannot be loaded, a missing mesh file,
    warns and gives []).

    Args:
        robot: a :class:`~twmm_wbc.robot.robot.Robot` (built from a URDF: the paper robot, a
            URDF file or text; a mounted arm's robot has none).

    Returns:
        One :class:`Visual` per ``<visual>`` meshcat can draw (:func:`meshcat_shape`).
    """
    text = getattr(robot, "urdf_text", None)
    if not text:
        return []
    path = getattr(robot, "urdf_path", None)
    dirs = [str(path.parent)] if path is not None else []
    try:
        model = pin.buildGeomFromUrdfString(robot.model, text, pin.GeometryType.VISUAL,
                                            package_dirs=dirs)  # fmt: skip
    except (RuntimeError, ValueError, OSError) as exc:
        warnings.warn(f"{robot.name}: its URDF's visuals cannot be loaded ({exc}); it is drawn "
                      "from its inertias", stacklevel=2)  # fmt: skip
        return []
    return [visual_of(g, g.parentJoint, g.placement) for g in model.geometryObjects
            if drawable(g.geometry)]  # fmt: skip
