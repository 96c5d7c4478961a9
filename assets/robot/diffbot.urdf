<?xml version="1.0"?>
<!--
  navexplain's differential-drive robot.

  A round base (radius 0.15 m) on two driven wheels (radius 0.05 m, track 0.33 m, continuous
  joints about the base's y axis, left wheel at +y) and two frictionless spherical casters
  (front and back). The base link's frame is the robot's reference: x forward, y left,
  z up, its centre of mass at the origin; wheel axles and the base's centre lie at the
  same height, 0.05 m above the floor, where the wheels and casters touch it.
-->
<robot name="diffbot">
  <material name="body"><color rgba="0.95 0.55 0.10 1"/></material>
  <material name="nose"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="tyre"><color rgba="0.10 0.10 0.10 1"/></material>
  <material name="caster"><color rgba="0.60 0.60 0.60 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <!-- solid cylinder r = 0.15, h = 0.08: Ixx = Iyy = m (3 r^2 + h^2) / 12, Izz = m r^2 / 2 -->
      <inertia ixx="0.012317" ixy="0" ixz="0" iyy="0.012317" iyz="0" izz="0.0225"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.15" length="0.06"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <!-- a dark nose on the front edge shows the heading from above -->
      <origin xyz="0.10 0 0.045" rpy="0 0 0"/>
      <geometry><box size="0.07 0.05 0.01"/></geometry>
      <material name="nose"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.15" length="0.06"/></geometry>
    </collision>
    <contact>
      <!-- a slippery bumper: touching a wall must not pull the robot sideways -->
      <lateral_friction value="0.0"/>
    </contact>
  </link>

  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <!-- disc r = 0.05, w = 0.03 about its axle (local z): Izz = m r^2 / 2 -->
      <inertia ixx="0.000140" ixy="0" ixz="0" iyy="0.000140" iyz="0" izz="0.00025"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <!-- a sphere touches the floor in one point right under the axle: clean contact -->
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.0"/>
      <rolling_friction value="0.0"/>
      <spinning_friction value="0.0"/>
    </contact>
  </link>

  <link name="right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.000140" ixy="0" ixz="0" iyy="0.000140" iyz="0" izz="0.00025"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <!-- a sphere touches the floor in one point right under the axle: clean contact -->
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.0"/>
      <rolling_friction value="0.0"/>
      <spinning_friction value="0.0"/>
    </contact>
  </link>

  <link name="front_caster">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.0000125" ixy="0" ixz="0" iyy="0.0000125" iyz="0" izz="0.0000125"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="caster"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="0.0"/>
      <rolling_friction value="0.0"/>
      <spinning_friction value="0.0"/>
    </contact>
  </link>

  <link name="back_caster">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.0000125" ixy="0" ixz="0" iyy="0.0000125" iyz="0" izz="0.0000125"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="caster"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="0.0"/>
      <rolling_friction value="0.0"/>
      <spinning_friction value="0.0"/>
    </contact>
  </link>

  <!-- wheel frames: local z (the cylinder's axis) along the base's y axis -->
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.165 0" rpy="-1.5707963 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.165 0" rpy="-1.5707963 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="front_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="front_caster"/>
    <origin xyz="0.11 0 -0.025" rpy="0 0 0"/>
  </joint>
  <joint name="back_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="back_caster"/>
    <origin xyz="-0.11 0 -0.025" rpy="0 0 0"/>
  </joint>
</robot>
