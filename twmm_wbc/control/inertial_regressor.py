"""The inertial estimator's regressor: the gravity torques per unit of each parameter it learns.

Every parameter of :class:`~twmm_wbc.control.inertial_estimation.SpatialInertialRLS` (a mass per arm
link at its modelled CoM, the payload's mass and first moment, the body's first moment, a first
moment along each link) enters the gravity torques linearly. A mass dm at a point p of link k
adds dm g J_p,z(q) to the generalized gravity (Pinocchio's sign, tau = M a + h); a first moment
ds (a vector in the frame of joint j) adds g (J_omega,j x R_j ds)_z. Both are Pinocchio's joint
torque regressor at rest times a constant map (:func:`regressor_map`), for the planar robot and
the 3D one alike.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = [
    "Moments",
    "inertial_regressor",
    "link_axes",
    "link_moments",
    "mapped_regressor",
    "planar_moments",
    "regressor_map",
]


def link_axes(robot, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each arm link's direction and length: from its joint to the next (the last link: to
    the ``ee`` frame), in the link's joint frame.

    Args:
        robot: a :class:`~twmm_wbc.Robot`; axis: the last link's direction in the ``ee``
            frame (:func:`~twmm_wbc.control.payload_regressor.spatial_link_axis`).

    Returns:
        (n_arm x 3 unit vectors, n_arm lengths [m]).
    """
    m, ids = robot.model, robot.arm_ids
    ee = m.frames[robot.ee_frame].placement
    vecs = [np.array(m.jointPlacements[j].translation) for j in ids[1:]]
    vecs.append(np.linalg.norm(ee.translation) * (ee.rotation @ axis))
    lengths = np.array([np.linalg.norm(v) for v in vecs])
    return np.array([v / n for v, n in zip(vecs, lengths, strict=True)]), lengths


def link_moments(robot, axes: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Each link's modelled first moment along it about its joint [kg m]: its own mass times
    its CoM along it, and the mass beyond it times its length (:func:`link_axes`'s ``axes``
    and ``lengths``)."""
    m, ids = robot.model, robot.arm_ids
    masses = np.array([m.inertias[j].mass for j in ids])
    own = np.array([m.inertias[j].mass * (m.inertias[j].lever @ u)
                    for j, u in zip(ids, axes, strict=True)])  # fmt: skip
    beyond = np.concatenate((np.cumsum(masses[::-1])[::-1][1:], [0.0]))
    return np.abs(own + beyond * lengths)


def planar_moments(axes: np.ndarray) -> list:
    """The planar robot's link first moments: one along each link but the last (whose own
    is the payload's moment), as (link index, direction in its joint frame)."""
    return [(k, axes[k]) for k in range(len(axes) - 1)]


#: the links' first-moment parameters: (link index, unit vector in its joint frame) each
Moments = list[tuple[int, np.ndarray]]


def regressor_map(robot, axis: np.ndarray, moments: Moments) -> np.ndarray:
    """C: each parameter of :func:`inertial_regressor` as a combination of Pinocchio's inertial
    parameters (10 per joint, in its frame: m, m c, the rotational inertia), so that the
    parameters' gravity torques are Y(q, 0, 0) C, Y Pinocchio's joint torque regressor. The
    map is constant: a mass at a link's modelled CoM is (1, c), a first moment e of a joint's
    frame is (0, e), the payload's mass sits at the ``ee`` frame and its moment is along
    ``axis``, the body's along the pitch joint's x and z.

    Args:
        robot: the nominal 3D robot (a :class:`~twmm_wbc.Robot`); axis: the payload
            offset's direction in the ``ee``
            frame (unit vector); moments: the links' first-moment parameters, (link index,
            unit vector in its joint frame) each.

    Returns:
        The (10 (njoints - 1)) x (n_arm + 4 + len(moments)) map.
    """
    m, n, ids = robot.model, robot.n_arm, robot.arm_ids
    C = np.zeros((10 * (m.njoints - 1), n + 4 + len(moments)))

    def at(j: int, col: int, mass: float, moment: np.ndarray) -> None:
        i = 10 * (j - 1)
        C[i, col] = mass
        C[i + 1 : i + 4, col] = moment

    for k, j in enumerate(ids):  # a point mass at the link's modelled CoM
        at(j, k, 1.0, m.inertias[j].lever)
    ee = m.frames[robot.ee_frame]
    at(ee.parentJoint, n, 1.0, ee.placement.translation)  # the payload's mass at the ee frame
    at(ee.parentJoint, n + 1, 0.0, ee.placement.rotation @ axis)  # its first moment along u
    at(robot.pitch_id, n + 2, 0.0, np.array([1.0, 0.0, 0.0]))  # the body's along its x
    at(robot.pitch_id, n + 3, 0.0, np.array([0.0, 0.0, 1.0]))  # and its z
    for i, (k, e) in enumerate(moments):
        at(ids[k], n + 4 + i, 0.0, e)
    return C


def mapped_regressor(robot, q: np.ndarray, C: np.ndarray, rows: np.ndarray,
                     out: np.ndarray) -> np.ndarray:  # fmt: skip
    """Phi(q) = Y(q, 0, 0)[rows] C (:func:`regressor_map`'s ``C``): one Pinocchio pass.

    Args:
        robot: the nominal robot (its data's kinematics are overwritten); q: its Pinocchio
            configuration; C: the map; rows: the velocity indices of the rows; out: the
            result (len(rows) x C's columns).

    Returns:
        ``out``.
    """
    m = robot.model
    zero = np.zeros(m.nv)
    Y = pin.computeJointTorqueRegressor(m, robot.data, q, zero, zero)
    return np.dot(Y[rows], C, out=out)


def inertial_regressor(robot, q: np.ndarray, axis: np.ndarray, axes: np.ndarray | None,
                       out: np.ndarray, rows: np.ndarray | None = None,
                       moments: Moments | None = None) -> np.ndarray:  # fmt: skip
    """Phi(q): the reduced gravity torques on the pitch and the arm joints [N m] per unit of
    each parameter (dm_1..dm_n [kg], m [kg], m d [kg m], ds_x, ds_z [kg m], then the links'
    first moments [kg m], one column per (link, direction) of ``moments``).

    A mass dm at a point p of link k adds dm g J_p,z(q) to the generalized gravity; a first
    moment ds (a vector in the frame of joint j) adds g (J_omega,j x R_j ds)_z. Both are
    Pinocchio's joint torque regressor at rest times :func:`regressor_map`.

    Args:
        robot: the nominal 3D robot (a :class:`~twmm_wbc.Robot`; its data's kinematics are
            overwritten); q: its Pinocchio configuration.
        axis: the payload offset's direction in the ``ee`` frame (unit vector).
        axes: the links' directions in their joint frames (:func:`link_axes`; used when
            ``moments`` is None).
        out: the (1 + n_arm) x (n_arm + 4 + len(moments)) result; rows pitch, q1..qn.
        rows: the velocity indices of those rows (None: the chart's pitch and arm).
        moments: the links' first-moment parameters, (link index, unit vector in its joint
            frame) each (None: :func:`planar_moments` of ``axes``).

    Returns:
        ``out``.
    """
    if rows is None:
        rows = np.concatenate(([robot.chart.iv_pitch], robot.chart.iv_arm))
    if moments is None:
        moments = planar_moments(axes)
    return mapped_regressor(robot, q, regressor_map(robot, axis, moments), rows, out)
