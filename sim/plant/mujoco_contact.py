"""The two wheels' contacts on MuJoCo: ground forces, contact-point velocities and status.

:class:`MujocoWheels` reads a :class:`~.mujoco_plant.MujocoPlant`'s MuJoCo data after a step:
the floor's force on each wheel (``mj_contactForce`` of every contact of the wheel's geom,
summed), in the vehicle frame's axes as the exact plant reports them
(:class:`~.contact.WheelContact`: x along the heading, y to the left, N up), and the velocity
of the material point under each wheel's centre, whose sliding speed says ``"slip"``; a wheel
with no contact (or N <= 0) is ``"lift-off"``.
"""

from __future__ import annotations

import math

import numpy as np

from .contact import LIFT_OFF, OK, SLIP, WheelContact

__all__ = ["MujocoWheels"]

#: The wheels in the order of the contact report.
SIDES = ("right", "left")


class MujocoWheels:
    """The wheel contacts of a MuJoCo model built by :func:`.mujoco_model.mjcf_of`.

    Args:
        mujoco: the ``mujoco`` module. model, data: its MjModel and MjData.
        R: the wheel radius [m]. slip_speed: a contact point sliding faster is a slip [m/s].
        flat: the floor is the plane z = 0 alone (the contact point is then straight below
            the wheel's centre; else it is found along each contact's normal).
    """

    def __init__(self, mujoco, model, data, R: float, slip_speed: float, flat: bool = True):
        self._mj, self.model, self.data = mujoco, model, data
        self.flat = bool(flat)
        self.R, self.slip_speed = float(R), float(slip_speed)
        geom = mujoco.mjtObj.mjOBJ_GEOM
        self.geoms = [mujoco.mj_name2id(model, geom, f"{s}_wheel_geom") for s in SIDES]
        self.bodies = [int(model.geom_bodyid[g]) for g in self.geoms]
        self._body = model.body("body").id
        self._f6, self._v6 = np.zeros(6), np.zeros(6)

    def normals(self) -> list[tuple[float, float, float] | None]:
        """Each wheel's contact normal (world frame, from the floor into the wheel; the first
        contact of its geom), None without a contact."""
        d, out = self.data, [None, None]
        cons = d.contact
        for i in range(d.ncon):
            g1, g2 = int(cons.geom1[i]), int(cons.geom2[i])
            for k, g in enumerate(self.geoms):
                if out[k] is None and g in (g1, g2):
                    n = cons.frame[i][:3].tolist()  # geom1 -> geom2
                    out[k] = tuple(-c for c in n) if g == g1 else tuple(n)
        return out

    def point_velocities(self, psi: float) -> np.ndarray:
        """Each wheel's material point under its centre (on a floor that is not flat: at R
        along its contact's normal, the contact point): its velocity [m/s] in the axes of
        the vehicle frame of heading ``psi`` [rad] (x along it, y to the left, z up), rows
        (right, left); zero when the wheel rolls without slip or skid."""
        mj, m, d, R = self._mj, self.model, self.data, self.R
        cp, sp = math.cos(psi), math.sin(psi)
        out = np.empty((2, 3))
        normals = [None, None] if self.flat else self.normals()
        for k, b in enumerate(self.bodies):
            mj.mj_objectVelocity(m, d, mj.mjtObj.mjOBJ_XBODY, b, self._v6, 0)
            wx, wy, wz, vx, vy, vz = self._v6.tolist()
            n = normals[k]
            if n is None:
                vx, vy = vx - R * wy, vy + R * wx  # + omega x (0, 0, -R)
            else:  # + omega x (-R n)
                vx -= R * (wy * n[2] - wz * n[1])
                vy -= R * (wz * n[0] - wx * n[2])
                vz -= R * (wx * n[1] - wy * n[0])
            out[k] = (cp * vx + sp * vy, -sp * vx + cp * vy, vz)
        return out

    def forces(self) -> tuple[np.ndarray, list[bool]]:
        """The floor's force on each wheel [N] (world frame, rows right, left: the sum of its
        contacts of the last MuJoCo step) and whether it touches."""
        mj, m, d, f6 = self._mj, self.model, self.data, self._f6
        total = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        touching = [False, False]
        if d.ncon:
            cons = d.contact
            g1, g2 = cons.geom1.tolist(), cons.geom2.tolist()
            for i in range(d.ncon):
                for k, g in enumerate(self.geoms):
                    if g != g1[i] and g != g2[i]:
                        continue
                    mj.mj_contactForce(m, d, i, f6)
                    fn, f1, f2 = f6[:3].tolist()
                    e = cons.frame[i].tolist()  # rows: the normal, the two tangents (world)
                    sign = -1.0 if g == g1[i] else 1.0  # the force is geom1's on geom2
                    for j in range(3):
                        total[k][j] += sign * (fn * e[j] + f1 * e[3 + j] + f2 * e[6 + j])
                    touching[k] = True
        return np.array(total), touching

    def contact(self, t: float) -> WheelContact:
        """The ground forces on each wheel of the last MuJoCo step, in the axes of the
        vehicle frame of the kinematics they were found at, and the status, at time ``t``
        [s]."""
        total, touching = self.forces()
        mat = self.data.xmat[self._body]  # the body's rotation (row-major) at that instant
        psi = math.atan2(-mat[1], mat[4])
        cp, sp = math.cos(psi), math.sin(psi)
        fx = cp * total[:, 0] + sp * total[:, 1]
        fy = -sp * total[:, 0] + cp * total[:, 1]
        status, wheel = OK, None
        slide = np.hypot(*self.point_velocities(psi)[:, :2].T)
        for k, side in enumerate(SIDES):
            if not touching[k] or total[k, 2] <= 0.0:
                status, wheel = LIFT_OFF, side
                break
            if slide[k] > self.slip_speed and status == OK:
                status, wheel = SLIP, side
        return WheelContact(t, float(total[0, 2]), float(total[1, 2]),
                            (float(fx[0]), float(fy[0])), (float(fx[1]), float(fy[1])),
                            status, wheel)  # fmt: skip
