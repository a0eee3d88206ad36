"""Physical parameters of the paper's robot (twmm_wbc/robot/data/README.md) and a URDF writer for
them.

The shipped ``twmm_wbc/robot/data/twmm.urdf`` is produced by :func:`make_urdf` with the defaults of
:class:`RobotParams`; tests and model-error scenarios build variants (other l0, other masses,
longer arms) the same way, so every robot in the project follows one set of conventions:

* the URDF's root link is the body (``body``), its origin on the wheel axle;
* two wheels (``left_wheel_joint`` / ``right_wheel_joint``, continuous, axis +y) are children of
  the body, so the motor torque acts between body and wheel;
* the arm is a serial chain of revolute +y joints starting on the body axis at height ``l0``;
  every link points along its own +z, so a joint angle of 0 is "straight along the previous link";
* a fixed joint ``ee_joint`` puts the frame ``ee`` at the tip of the last link.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import TwmmInputError
from ..validation import as_scalar, positive, positive_fields, positive_vector, replace_fields

DEG = math.pi / 180.0

#: The paper's initial arm posture (Table 4) [deg]: q1, q2, q3.
TABLE4_POSTURE_DEG: tuple[float, float, float] = (-30.0, 88.0, 55.0)


@dataclass(frozen=True)
class RobotParams:
    """Parameters of a planar two-wheeled mobile manipulator.

    Attributes:
        wheel_radius: R [m].
        tread: distance between the wheels W [m].
        wheel_mass: mass of *both* wheels together M [kg] (each wheel gets half).
        body_mass: m0 [kg].
        l0: height of the body CoM and of arm joint 1 above the axle [m].
        body_size: box (x, y, z) [m] that gives the body's inertia about its CoM.
        link_masses: m_i [kg], one per arm link.
        link_lengths: l_i [m].
        link_radius: radius of the uniform cylinder of every link [m].
        lower_limits / upper_limits: joint position limits [rad].
        velocity_limit: joint velocity limit [rad/s] (same for every joint).
        arm_effort: torque limit per arm joint [N m].
        wheel_effort: torque limit of the wheel motor, both wheels together [N m].
    """

    wheel_radius: float = 0.20
    tread: float = 0.86
    wheel_mass: float = 2.0
    body_mass: float = 7.2
    l0: float = 0.14
    body_size: tuple[float, float, float] = (0.12, 0.60, 0.12)
    link_masses: tuple[float, ...] = (1.06, 0.84, 0.25)
    link_lengths: tuple[float, ...] = (0.20, 0.20, 0.14)
    link_radius: float = 0.02
    lower_limits: tuple[float, ...] = (-120 * DEG, -150 * DEG, -150 * DEG)
    upper_limits: tuple[float, ...] = (120 * DEG, 150 * DEG, 150 * DEG)
    velocity_limit: float = 2 * math.pi
    arm_effort: tuple[float, ...] = (10.0, 6.0, 2.0)
    wheel_effort: float = 10.0
    name: str = field(default="twmm")

    def __post_init__(self) -> None:
        positive_fields(
            self, "wheel_radius", "tread", "wheel_mass", "body_mass", "l0", "link_radius"
        )
        positive("velocity_limit", self.velocity_limit)
        positive("wheel_effort", self.wheel_effort)
        positive_vector("body_size", self.body_size, 3)
        n = len(self.link_masses)
        if n < 1:
            raise TwmmInputError("link_masses: the arm needs at least one link")
        positive_vector("link_masses", self.link_masses, n)
        positive_vector("link_lengths", self.link_lengths, n)
        positive_vector("arm_effort", self.arm_effort, n)
        if not (len(self.lower_limits) == len(self.upper_limits) == n):
            raise TwmmInputError(f"lower_limits/upper_limits: expected {n} values each")
        for i in range(n):
            lo = as_scalar(f"lower_limits[{i}]", self.lower_limits[i])
            hi = as_scalar(f"upper_limits[{i}]", self.upper_limits[i])
            if lo >= hi:
                raise TwmmInputError(
                    f"lower_limits[{i}]: must be < upper_limits[{i}] ({lo} >= {hi})"
                )

    @property
    def n_arm(self) -> int:
        """Number of arm joints."""
        return len(self.link_masses)

    def replace(self, **changes) -> RobotParams:
        """Return a copy with some fields changed (validated again)."""
        return replace_fields(self, changes, "robot parameter")

    @staticmethod
    def with_arm(n: int, **changes) -> RobotParams:
        """A robot with an ``n``-link arm of the paper's total arm mass and reach (for scaling)."""
        base = RobotParams()
        total_mass = sum(base.link_masses)
        reach = sum(base.link_lengths)
        return base.replace(
            link_masses=(total_mass / n,) * n,
            link_lengths=(reach / n,) * n,
            lower_limits=(-150 * DEG,) * n,
            upper_limits=(150 * DEG,) * n,
            arm_effort=(10.0,) * n,
            **changes,
        )


def _fmt(x: float) -> str:
    return f"{x:.10g}"


def _inertial(mass: float, com_z: float, ixx: float, iyy: float, izz: float) -> str:
    return (
        f'    <inertial>\n      <origin xyz="0 0 {_fmt(com_z)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_fmt(mass)}"/>\n'
        f'      <inertia ixx="{_fmt(ixx)}" ixy="0" ixz="0" iyy="{_fmt(iyy)}" iyz="0" '
        f'izz="{_fmt(izz)}"/>\n    </inertial>\n'
    )


def make_urdf(p: RobotParams | None = None) -> str:
    """Write the URDF of a robot with parameters ``p`` (default: the paper's robot).

    Inertias: body = box ``body_size`` about its CoM; wheels = uniform disks (I_axle = m R^2 / 2);
    links = uniform cylinders of radius ``link_radius`` with the CoM at mid-length.
    """
    p = p or RobotParams()
    R, mw = p.wheel_radius, p.wheel_mass / 2.0
    bx, by, bz = p.body_size
    m0 = p.body_mass
    out = [f'<?xml version="1.0"?>\n<robot name="{p.name}">\n']
    out.append(
        '  <material name="body_blue"><color rgba="0.20 0.40 0.85 1"/></material>\n'
        '  <material name="arm_orange"><color rgba="0.95 0.55 0.10 1"/></material>\n'
        '  <material name="wheel_dark"><color rgba="0.15 0.15 0.15 1"/></material>\n'
        '  <material name="marker_white"><color rgba="0.95 0.95 0.95 1"/></material>\n'
    )
    # Body: origin on the wheel axle, CoM on the body axis at l0 (twmm_wbc/robot/data/README.md).
    out.append('  <link name="body">\n')
    out.append(
        _inertial(
            m0,
            p.l0,
            m0 * (by**2 + bz**2) / 12,
            m0 * (bx**2 + bz**2) / 12,
            m0 * (bx**2 + by**2) / 12,
        )
    )
    out.append(
        f'    <visual>\n      <origin xyz="0 0 {_fmt(p.l0)}" rpy="0 0 0"/>\n'
        f'      <geometry><box size="{_fmt(bx)} {_fmt(by)} {_fmt(bz)}"/></geometry>\n'
        '      <material name="body_blue"/>\n    </visual>\n  </link>\n'
    )
    wheel_i_axle = 0.5 * mw * R**2
    wheel_i_diam = 0.25 * mw * R**2
    for side, y in (("left", p.tread / 2), ("right", -p.tread / 2)):
        out.append(f'  <link name="{side}_wheel">\n')
        out.append(_inertial(mw, 0.0, wheel_i_diam, wheel_i_axle, wheel_i_diam))
        geom = f'<geometry><cylinder radius="{_fmt(R)}" length="0.04"/></geometry>'
        origin = '<origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>'
        out.append(
            f"    <visual>\n      {origin}\n      {geom}\n"
            '      <material name="wheel_dark"/>\n    </visual>\n'
            f"    <collision>\n      {origin}\n      {geom}\n    </collision>\n  </link>\n"
        )
        out.append(
            f'  <joint name="{side}_wheel_joint" type="continuous">\n'
            f'    <parent link="body"/>\n    <child link="{side}_wheel"/>\n'
            f'    <origin xyz="0 {_fmt(y)} 0" rpy="0 0 0"/>\n    <axis xyz="0 1 0"/>\n'
            f'    <limit effort="{_fmt(p.wheel_effort / 2)}" velocity="100"/>\n  </joint>\n'
        )
    parent, offset = "body", p.l0
    r = p.link_radius
    for i, (m, length) in enumerate(zip(p.link_masses, p.link_lengths, strict=True), start=1):
        ixx = m * (3 * r**2 + length**2) / 12
        out.append(f'  <link name="link{i}">\n')
        out.append(_inertial(m, length / 2, ixx, ixx, m * r**2 / 2))
        out.append(
            f'    <visual>\n      <origin xyz="0 0 {_fmt(length / 2)}" rpy="0 0 0"/>\n'
            f'      <geometry><cylinder radius="{_fmt(r)}" length="{_fmt(length)}"/></geometry>\n'
            '      <material name="arm_orange"/>\n    </visual>\n  </link>\n'
        )
        out.append(
            f'  <joint name="joint{i}" type="revolute">\n'
            f'    <parent link="{parent}"/>\n    <child link="link{i}"/>\n'
            f'    <origin xyz="0 0 {_fmt(offset)}" rpy="0 0 0"/>\n    <axis xyz="0 1 0"/>\n'
            f'    <limit lower="{_fmt(p.lower_limits[i - 1])}"'
            f' upper="{_fmt(p.upper_limits[i - 1])}"'
            f' effort="{_fmt(p.arm_effort[i - 1])}" velocity="{_fmt(p.velocity_limit)}"/>\n'
            "  </joint>\n"
        )
        parent, offset = f"link{i}", length
    out.append(
        '  <link name="ee">\n    <visual>\n      <geometry><sphere radius="0.025"/></geometry>\n'
        '      <material name="marker_white"/>\n    </visual>\n  </link>\n'
        f'  <joint name="ee_joint" type="fixed">\n    <parent link="{parent}"/>\n'
        f'    <child link="ee"/>\n    <origin xyz="0 0 {_fmt(offset)}" rpy="0 0 0"/>\n'
        "  </joint>\n</robot>\n"
    )
    return "".join(out)
