<?xml version="1.0"?>
<robot name="twmm">
  <material name="body_blue"><color rgba="0.20 0.40 0.85 1"/></material>
  <material name="arm_orange"><color rgba="0.95 0.55 0.10 1"/></material>
  <material name="wheel_dark"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="marker_white"><color rgba="0.95 0.95 0.95 1"/></material>
  <link name="body">
    <inertial>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <mass value="7.2"/>
      <inertia ixx="0.22464" ixy="0" ixz="0" iyy="0.01728" iyz="0" izz="0.22464"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><box size="0.12 0.6 0.12"/></geometry>
      <material name="body_blue"/>
    </visual>
  </link>
  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.2" length="0.04"/></geometry>
      <material name="wheel_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.2" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="body"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.43 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="5" velocity="100"/>
  </joint>
  <link name="right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.2" length="0.04"/></geometry>
      <material name="wheel_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.2" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="body"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.43 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="5" velocity="100"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="1.06"/>
      <inertia ixx="0.003639333333" ixy="0" ixz="0" iyy="0.003639333333" iyz="0" izz="0.000212"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.2"/></geometry>
      <material name="arm_orange"/>
    </visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="body"/>
    <child link="link1"/>
    <origin xyz="0 0 0.14" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395102" upper="2.094395102" effort="10" velocity="6.283185307"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="0.84"/>
      <inertia ixx="0.002884" ixy="0" ixz="0" iyy="0.002884" iyz="0" izz="0.000168"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.2"/></geometry>
      <material name="arm_orange"/>
    </visual>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.617993878" upper="2.617993878" effort="6" velocity="6.283185307"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0004333333333" ixy="0" ixz="0" iyy="0.0004333333333" iyz="0" izz="5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.14"/></geometry>
      <material name="arm_orange"/>
    </visual>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.617993878" upper="2.617993878" effort="2" velocity="6.283185307"/>
  </joint>
  <link name="ee">
    <visual>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="marker_white"/>
    </visual>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="link3"/>
    <child link="ee"/>
    <origin xyz="0 0 0.14" rpy="0 0 0"/>
  </joint>
</robot>
