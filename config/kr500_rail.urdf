<?xml version="1.0"?>
<!--
  RMS model: a KUKA KR 500-class robot on a 10 m linear rail carrying a cabin with a
  seated occupant. Kinematics only (no inertias, no meshes): the planner needs the joint
  tree, the joint limits and simple shapes for visualisation.

  Geometry: the public modified-DH parameters of the KR 500 R2830 (SPEC section 2):
  base height 1.045 m, A2 offset 0.500 m, upper arm 1.300 m, A3-A4 offset -0.055 m,
  forearm 1.025 m, wrist centre to flange 0.290 m. Converted to URDF joint origins in the
  ROS-Industrial layout: every link frame is parallel to the robot base frame when all
  KUKA axis angles are zero (the arm stretched horizontally along +x), x forward, z up.
  tests/test_robot_model.py checks this URDF against the DH table at random poses.

  Axis signs follow the KUKA controller convention (as ros-industrial kuka_experimental
  encodes it): A1, A4, A6 turn about the negative base/tool axes (axis="0 0 -1" and
  "-1 0 0"), A2, A3, A5 about +y. So A2 = -pi/2 is the upper arm vertical, A3 = +pi/2 with
  A2 = -pi/2 puts the forearm horizontal (KUKA home pose), A1 > 0 turns the arm clockwise
  seen from above (towards -y).

  The rail (joint_e1, q7 in the planner's JOINT_NAMES order, where it is LAST) is a
  prismatic joint along world +y; the carriage position is q7 in m, limits [-8.5, -2.5] m
  as in the thesis (Table 2.1).

  Flange frame: x out of the flange (tool axis), parallel to the base frame at zero.
  The occupant head frame (REP 103: x forward, y left, z up) is a fixed offset from the
  flange; rms_planner.robot.load_robot rewrites the origin of joint_occupant_head from
  config/robot.yaml (head_offset), so robot.yaml is the place to change it.

  Joint position/velocity limits: thesis Table 2.1 (simulation model). The acceleration
  limits live in config/limits.yaml (URDF has no field for them). effort is unused (1.0).
-->
<robot name="kr500_rail">
  <material name="rail_grey">
    <color rgba="0.35 0.35 0.38 1.0"/>
  </material>
  <material name="kuka_orange">
    <color rgba="1.0 0.45 0.0 1.0"/>
  </material>
  <material name="kuka_black">
    <color rgba="0.1 0.1 0.1 1.0"/>
  </material>
  <material name="cabin_white">
    <color rgba="0.9 0.9 0.92 0.6"/>
  </material>
  <material name="skin">
    <color rgba="0.95 0.75 0.6 1.0"/>
  </material>

  <link name="world"/>

  <link name="rail_base">
    <visual>
      <!-- 10 m rail; the carriage travels y in [-8.5, -2.5] m -->
      <origin xyz="0 -5.5 0.1" rpy="0 0 0"/>
      <geometry>
        <box size="1.0 10.0 0.2"/>
      </geometry>
      <material name="rail_grey"/>
    </visual>
  </link>
  <joint name="joint_world_rail" type="fixed">
    <parent link="world"/>
    <child link="rail_base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="rail_carriage">
    <visual>
      <origin xyz="0 0 0.35" rpy="0 0 0"/>
      <geometry>
        <box size="1.4 1.4 0.3"/>
      </geometry>
      <material name="rail_grey"/>
    </visual>
  </link>
  <joint name="joint_e1" type="prismatic">
    <parent link="rail_base"/>
    <child link="rail_carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-8.5" upper="-2.5" velocity="1.5" effort="1.0"/>
  </joint>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.45" length="0.6"/>
      </geometry>
      <material name="kuka_black"/>
    </visual>
  </link>
  <!-- robot base on top of the carriage (carriage + pedestal height 0.5 m, chosen) -->
  <joint name="joint_carriage_base" type="fixed">
    <parent link="rail_carriage"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
  </joint>

  <link name="link_1">
    <visual>
      <origin xyz="0.25 0 -0.2" rpy="0 0 0"/>
      <geometry>
        <box size="0.9 0.7 0.5"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
  </link>
  <joint name="joint_a1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 1.045" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.124" upper="3.124" velocity="1.2" effort="1.0"/>
  </joint>

  <link name="link_2">
    <visual>
      <origin xyz="0.65 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.2" length="1.5"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
  </link>
  <joint name="joint_a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.269" upper="-0.698" velocity="1.0" effort="1.0"/>
  </joint>

  <link name="link_3">
    <visual>
      <origin xyz="0.45 0 -0.03" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.15" length="1.2"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
  </link>
  <joint name="joint_a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="1.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.524" upper="1.222" velocity="1.2" effort="1.0"/>
  </joint>

  <link name="link_4">
    <visual>
      <origin xyz="-0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.12" length="0.2"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
  </link>
  <joint name="joint_a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="1.025 0 -0.055" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.124" upper="3.124" velocity="1.3" effort="1.0"/>
  </joint>

  <link name="link_5">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.12" length="0.3"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
  </link>
  <joint name="joint_a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047" upper="1.047" velocity="1.3" effort="1.0"/>
  </joint>

  <link name="link_6">
    <visual>
      <origin xyz="-0.02 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.14" length="0.04"/>
      </geometry>
      <material name="kuka_black"/>
    </visual>
  </link>
  <joint name="joint_a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.29 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.124" upper="3.124" velocity="2.0" effort="1.0"/>
  </joint>

  <link name="flange"/>
  <joint name="joint_flange" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- cabin shell, attached to the flange at its rear wall (visual only) -->
  <link name="cabin">
    <visual>
      <origin xyz="0.6 0 0.35" rpy="0 0 0"/>
      <geometry>
        <box size="1.2 1.1 1.5"/>
      </geometry>
      <material name="cabin_white"/>
    </visual>
  </link>
  <joint name="joint_cabin" type="fixed">
    <parent link="flange"/>
    <child link="cabin"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- the occupant's head (vestibular organ), REP 103 axes: x forward, y left, z up.
       Default offset from the flange; robot.yaml head_offset overrides it. -->
  <link name="occupant_head">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.11"/>
      </geometry>
      <material name="skin"/>
    </visual>
  </link>
  <joint name="joint_occupant_head" type="fixed">
    <parent link="flange"/>
    <child link="occupant_head"/>
    <origin xyz="0.4 0 0.7" rpy="0 0 0"/>
  </joint>
</robot>
