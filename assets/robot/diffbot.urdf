<?xml version="1.0"?>
<!--
  navexplain's differential-drive robot, sized after a Kobuki base (TurtleBot 2).

  Kobuki (Yujin Robot data sheet)        this model
    diameter 0.351 m                     round base, radius 0.175 m (0.35 m across)
    wheel diameter 0.070 m               wheels radius 0.035 m
    wheel track 0.230 m                  track 0.23 m (wheel joints at y = +-0.115)
    mass about 2.35 kg                   2.4 kg: base 2.1, wheels 0.1 each, casters 0.05 each
    top speed 0.70 m/s, 180 deg/s        limits in navexplain/sim/robot.py (MAX_SPEED,
                                         MAX_TURN_RATE), not in this file

  Two driven wheels on continuous joints about the base's y axis (left wheel at +y) and two
  frictionless spherical casters, front and back. The base link's frame is the robot's
  reference: x forward, y left, z up, its centre of mass at the origin, at the height of the
  wheel axles, 0.035 m above the floor, where wheels and casters touch it.

  The base's collision cylinder is the bumper: it reaches from 0.005 m to 0.065 m above the
  axles, so it touches obstacles and walls but never the floor; its contacts are what the
  robot's bumper senses (navexplain/sim/robot.py, Robot.bumper_contact).
-->
<robot name="diffbot">
  <material name="body"><color rgba="0.95 0.55 0.10 1"/></material>
  <material name="nose"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="tyre"><color rgba="0.10 0.10 0.10 1"/></material>
  <material name="caster"><color rgba="0.60 0.60 0.60 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.1"/>
      <!-- solid cylinder r = 0.175, h = 0.06: Ixx = Iyy = m (3 r^2 + h^2) / 12, Izz = m r^2 / 2 -->
      <inertia ixx="0.016708" ixy="0" ixz="0" iyy="0.016708" iyz="0" izz="0.032156"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><cylinder radius="0.175" length="0.06"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <!-- a dark nose on the front edge shows the heading from above -->
      <origin xyz="0.12 0 0.066" rpy="0 0 0"/>
      <geometry><box size="0.08 0.06 0.004"/></geometry>
      <material name="nose"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><cylinder radius="0.175" length="0.06"/></geometry>
    </collision>
    <contact>
      <!-- a slippery bumper: touching a wall must not pull the robot sideways -->
      <lateral_friction value="0.0"/>
    </contact>
  </link>

  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <!-- disc r = 0.035, w = 0.02 about its axle (local z): Izz = m r^2 / 2 -->
      <inertia ixx="0.0000340" ixy="0" ixz="0" iyy="0.0000340" iyz="0" izz="0.0000613"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <!-- a sphere touches the floor in one point right under the axle: clean contact -->
      <geometry><sphere radius="0.035"/></geometry>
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
      <mass value="0.1"/>
      <inertia ixx="0.0000340" ixy="0" ixz="0" iyy="0.0000340" iyz="0" izz="0.0000613"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.035"/></geometry>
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
      <inertia ixx="0.0000061" ixy="0" ixz="0" iyy="0.0000061" iyz="0" izz="0.0000061"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.0175"/></geometry>
      <material name="caster"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.0175"/></geometry>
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
      <inertia ixx="0.0000061" ixy="0" ixz="0" iyy="0.0000061" iyz="0" izz="0.0000061"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.0175"/></geometry>
      <material name="caster"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.0175"/></geometry>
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
    <origin xyz="0 0.115 0" rpy="-1.5707963 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.115 0" rpy="-1.5707963 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="front_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="front_caster"/>
    <origin xyz="0.13 0 -0.0175" rpy="0 0 0"/>
  </joint>
  <joint name="back_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="back_caster"/>
    <origin xyz="-0.13 0 -0.0175" rpy="0 0 0"/>
  </joint>
</robot>
