"""The MJCF (MuJoCo's model file) of a 3D robot, built from its Pinocchio model.

The MuJoCo model is the same robot as :class:`~twmm_wbc.robot.robot.Robot`'s: every
joint below the planar root is walked in Pinocchio's order, and each becomes a MuJoCo body at
its joint placement, with the joint's inertia (mass, centre of mass, full inertia tensor), its
axis, its limits (the arm's ``range``, when the hard stops are on) and its effort limit (a
torque ``motor`` on the wheel and arm joints). The body (Pinocchio's ``pitch`` joint) carries
a ``freejoint``: MuJoCo's free-floating root, so the pitch, heading, roll and the axle's
height are all free and only the floor contact holds the robot up. Each wheel is one contact
geom, a sphere of the wheel radius (point contact in the wheel's mid-plane, as the exact
plant's) or a cylinder, on a floor plane; friction ``mu`` on both (MuJoCo takes the larger).

The model's names: the body ``body``, the other bodies and joints by their Pinocchio joint
names, the wheel geoms ``right_wheel_geom`` / ``left_wheel_geom``, the floor ``floor`` (a
plane; with a ramp, :mod:`.terrain`, a box, and the ramp ``ramp``), the bumps ``bump0``, ...
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.robot.robot import Robot

from .terrain import FLAT, Terrain

__all__ = ["SOLVER_DEFAULTS", "WHEEL_SHAPES", "MujocoOptions", "floor_geoms", "mjcf_of"]

#: The wheels' contact shapes: a sphere of radius R (a point contact in the wheel's plane) or
#: a cylinder of radius R and ``wheel_width``.
WHEEL_SHAPES = ("sphere", "cylinder")
#: The half extents [m] of the terrain's boxes: along the floor (x and y) and their thickness.
_FAR, _THICK = 500.0, 1.0
#: MuJoCo's integrators by their MJCF names.
INTEGRATORS = ("Euler", "implicitfast", "implicit", "RK4")

#: The smallest mass [kg] and principal inertia [kg m^2] a moving MuJoCo body may have: a
#: massless link of the Pinocchio model gets these (MuJoCo refuses a massless moving body).
_MIN_MASS, _MIN_INERTIA = 1e-6, 1e-9


@dataclass(frozen=True)
class MujocoOptions:
    """The MuJoCo simulation's settings (docs/mujoco.md, the tolerance study).

    Attributes:
        timestep: MuJoCo's step [s] (the plant's ``dt`` is a whole number of them).
        integrator: one of :data:`INTEGRATORS`.
        iterations: the constraint solver's iterations; tolerance: its tolerance.
        impratio: the ratio of frictional to normal constraint impedance (> 1 makes the
            friction cone harder, less creep).
        solref: the contacts' and the joint limits' (time constant [s], damping ratio).
        solimp: their impedance (dmin, dmax, width [m], midpoint, power).
        noslip_iterations: MuJoCo's no-slip post-solver (0: off).
        wheel_shape: one of :data:`WHEEL_SHAPES`. wheel_width: the cylinder's width [m].
    """

    timestep: float = 5e-4
    integrator: str = "implicitfast"
    iterations: int = 50
    tolerance: float = 1e-10
    impratio: float = 10.0
    solref: tuple[float, float] = (0.002, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)
    noslip_iterations: int = 0
    wheel_shape: str = "sphere"
    wheel_width: float = 0.04

    def check(self) -> MujocoOptions:
        """These options, checked.

        Raises:
            TwmmInputError: a bad field (the message names it and what is allowed).
        """
        if not (np.isfinite(self.timestep) and self.timestep > 0.0):
            raise TwmmInputError(f"timestep: must be a positive number [s], got {self.timestep!r}")
        if self.integrator not in INTEGRATORS:
            raise TwmmInputError(f"integrator: {self.integrator!r} is not one of "
                                 f"{', '.join(INTEGRATORS)}")  # fmt: skip
        if self.wheel_shape not in WHEEL_SHAPES:
            raise TwmmInputError(f"wheel_shape: {self.wheel_shape!r} is not one of "
                                 f"{', '.join(WHEEL_SHAPES)}")  # fmt: skip
        for name in ("iterations", "noslip_iterations"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 0:
                raise TwmmInputError(f"{name}: must be an integer >= 0, got {value!r}")
        for name in ("tolerance", "wheel_width"):
            if not getattr(self, name) > 0.0:
                raise TwmmInputError(f"{name}: must be positive, got {getattr(self, name)!r}")
        if not self.impratio >= 1.0:
            raise TwmmInputError(f"impratio: must be >= 1, got {self.impratio!r}")
        return self


#: The settings :class:`MujocoOptions` holds by default.
SOLVER_DEFAULTS = MujocoOptions()


def _num(values) -> str:
    """Numbers as MJCF writes them (full precision)."""
    return " ".join(repr(float(v)) for v in np.ravel(values))


def _quat(rotation: np.ndarray) -> str:
    """A rotation matrix as MJCF's quaternion (w x y z)."""
    q = pin.Quaternion(rotation)
    return _num((q.w, q.x, q.y, q.z))


def _axis(joint: pin.JointModel) -> np.ndarray:
    """A revolute joint's axis in its frame."""
    kind = joint.shortname()
    for letter, axis in (("X", (1.0, 0.0, 0.0)), ("Y", (0.0, 1.0, 0.0)), ("Z", (0.0, 0.0, 1.0))):
        if kind in (f"JointModelR{letter}", f"JointModelRUB{letter}"):
            return np.array(axis)
    return np.asarray(joint.axis, dtype=float)  # the unaligned joints


def _inertial(inertia: pin.Inertia) -> str:
    """The ``<inertial>`` element of a Pinocchio inertia (about its centre of mass)."""
    mass = max(float(inertia.mass), _MIN_MASS)
    tensor = np.array(inertia.inertia) + _MIN_INERTIA * np.eye(3) * (inertia.mass < _MIN_MASS)
    full = [tensor[i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]
    return (f'<inertial pos="{_num(inertia.lever)}" mass="{mass!r}" '
            f'fullinertia="{_num(full)}"/>')  # fmt: skip


def _wheel_geom(side: str, R: float, mu: float, opt: MujocoOptions) -> str:
    """A wheel's contact geom at its joint (the axle is the joint's y axis)."""
    common = f'name="{side}_wheel_geom" friction="{mu!r} 0 0" condim="3" rgba="0.15 0.15 0.15 1"'
    if opt.wheel_shape == "sphere":
        return f'<geom type="sphere" size="{R!r}" {common}/>'
    return (f'<geom type="cylinder" size="{R!r} {0.5 * opt.wheel_width!r}" '
            f'quat="0.7071067811865476 0.7071067811865476 0 0" {common}/>')  # fmt: skip


def _box(name: str, centre, half, mu: float, quat: str = "1 0 0 0") -> str:
    """A static box geom of the floor."""
    return (f'<geom name="{name}" type="box" pos="{_num(centre)}" size="{_num(half)}" '
            f'quat="{quat}" friction="{mu!r} 0 0" condim="3"/>')  # fmt: skip


def floor_geoms(terrain: Terrain, mu: float) -> list[str]:
    """The floor's geoms: the plane ``floor`` alone when flat; with a ramp, the flat part a
    box ``floor`` ending at ``slope_x`` and the ramp a box ``ramp`` whose top face starts
    there at the floor's height, tilted about y (so it rises along +x for a positive
    slope); the bumps boxes ``bump0``, ``bump1``, ... on the flat floor across the path.

    Args:
        terrain: the floor (checked). mu: the friction coefficient of every floor geom.

    Returns:
        The ``<geom>`` lines of the world body.
    """
    if terrain.slope_deg == 0.0:
        geoms = [f'<geom name="floor" type="plane" size="0 0 1" friction="{mu!r} 0 0" '
                 'condim="3"/>']  # fmt: skip
    else:
        a, x0 = terrain.slope, terrain.slope_x
        along = np.array([math.cos(a), 0.0, math.sin(a)])  # the ramp's direction up the path
        normal = np.array([-math.sin(a), 0.0, math.cos(a)])
        top = np.array([x0, 0.0, 0.0]) + _FAR * along  # the centre of its top face
        quat = _num((math.cos(-0.5 * a), 0.0, math.sin(-0.5 * a), 0.0))
        geoms = [_box("floor", (x0 - _FAR, 0.0, -_THICK), (_FAR, _FAR, _THICK), mu),
                 _box("ramp", top - _THICK * normal, (_FAR, _FAR, _THICK), mu, quat)]  # fmt: skip
    for i, b in enumerate(terrain.bumps):
        h, n = 0.5 * b.height, 0.5 * b.length
        geoms.append(_box(f"bump{i}", (b.x + n, 0.0, h), (n, _FAR, h), mu))
    return geoms


def mjcf_of(robot: Robot, mu: float, options: MujocoOptions = SOLVER_DEFAULTS,
            arm_damping: float = 0.0, wheel_damping: float = 0.0, limit_torques: bool = True,
            joint_stops: bool = True, terrain: Terrain = FLAT) -> str:  # fmt: skip
    """The MJCF text of ``robot`` on a floor of friction ``mu``.

    Args:
        robot: the model (its Pinocchio model's joints below the planar root).
        mu: the floor's friction coefficient. options: MuJoCo's settings.
        arm_damping, wheel_damping: viscous friction on the arm joints and on each wheel's
            body-wheel rate [N m s/rad] (MuJoCo's joint ``damping``).
        limit_torques: the motors' ``ctrlrange`` at the model's effort limits.
        joint_stops: the arm joints limited to the URDF range (MuJoCo's soft limit).
        terrain: the floor (:func:`floor_geoms`; default flat, the plane z = 0).

    Returns:
        The MJCF text (the body at the origin; the plant sets its pose).
    """
    m = robot.model
    wheels = {robot.wheel_ids[0]: "right", robot.wheel_ids[1]: "left"}
    arm = set(robot.arm_ids)
    children: dict[int, list[int]] = {}
    for j in range(3, m.njoints):
        children.setdefault(m.parents[j], []).append(j)

    def body(j: int, indent: str) -> list[str]:
        jm, place = m.joints[j], m.jointPlacements[j]
        name = "body" if j == robot.pitch_id else m.names[j]
        pos = "0 0 0" if j == robot.pitch_id else _num(place.translation)
        quat = "1 0 0 0" if j == robot.pitch_id else _quat(place.rotation)
        lines = [f'{indent}<body name="{name}" pos="{pos}" quat="{quat}">',
                 f"{indent}  {_inertial(m.inertias[j])}"]  # fmt: skip
        if j == robot.pitch_id:
            lines.append(f'{indent}  <freejoint name="root"/>')
        else:
            attrs = f'name="{m.names[j]}" type="hinge" axis="{_num(_axis(jm))}"'
            if j in wheels:
                attrs += f' damping="{wheel_damping!r}"'
            elif j in arm:
                lo, hi = m.lowerPositionLimit[jm.idx_q], m.upperPositionLimit[jm.idx_q]
                limited = "true" if joint_stops else "false"
                attrs += f' damping="{arm_damping!r}" limited="{limited}" range="{_num((lo, hi))}"'
            lines.append(f"{indent}  <joint {attrs}/>")
        if j in wheels:
            lines.append(f"{indent}  {_wheel_geom(wheels[j], robot.R, mu, options)}")
        for child in children.get(j, []):
            lines += body(child, indent + "  ")
        lines.append(f"{indent}</body>")
        return lines

    motors = []
    for j in (*robot.wheel_ids, *robot.arm_ids):
        iv = m.joints[j].idx_v
        lim = float(m.effortLimit[iv])
        ctrl = f'ctrllimited="true" ctrlrange="{-lim!r} {lim!r}"' if limit_torques else (
            'ctrllimited="false"')  # fmt: skip
        motors.append(f'    <motor name="{m.names[j]}" joint="{m.names[j]}" gear="1" {ctrl}/>')
    o = options
    return "\n".join([
        f'<mujoco model="{robot.name}">',
        '  <compiler angle="radian" autolimits="false"/>',
        f'  <option timestep="{o.timestep!r}" gravity="{_num(m.gravity.linear)}" '
        f'integrator="{o.integrator}" cone="elliptic" iterations="{o.iterations}" '
        f'tolerance="{o.tolerance!r}" impratio="{o.impratio!r}" '
        f'noslip_iterations="{o.noslip_iterations}"/>',
        f'  <default><geom solref="{_num(o.solref)}" solimp="{_num(o.solimp)}"/>'
        f'<joint solreflimit="{_num(o.solref)}" solimplimit="{_num(o.solimp)}"/></default>',
        "  <worldbody>",
        *(f"    {g}" for g in floor_geoms(terrain.check(), mu)),
        *body(robot.pitch_id, "    "),
        "  </worldbody>",
        "  <actuator>",
        *motors,
        "  </actuator>",
        "</mujoco>",
    ])  # fmt: skip
