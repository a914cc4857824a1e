<?xml version="1.0"?>
<!--
  Regulation table-tennis table (ITTF): 2.74 m long (along y of W), 1.525 m wide (along x of W),
  playing surface at z = 0 of W (the table frame T coincides with W), 0.76 m above the floor, so
  the legs reach down to z = -0.76. Net: 1.83 m long, 0.1525 m high, in the plane y = 0.
  Welded to the world; the table top and net carry collision geometry.
-->
<robot name="table" xmlns:drake="http://drake.mit.edu">
  <material name="table_blue"><color rgba="0.05 0.25 0.55 1"/></material>
  <material name="line_white"><color rgba="0.95 0.95 0.95 1"/></material>
  <material name="leg_grey"><color rgba="0.3 0.3 0.3 1"/></material>
  <material name="net_white"><color rgba="0.9 0.9 0.85 0.8"/></material>

  <link name="table">
    <inertial>
      <origin xyz="0 0 -0.015"/>
      <mass value="100"/>
      <inertia ixx="62.6" ixy="0" ixz="0" iyy="19.4" iyz="0" izz="81.9"/>
    </inertial>
    <!-- Top: 0.03 m thick, its upper face at z = 0. -->
    <visual name="top">
      <origin xyz="0 0 -0.015"/>
      <geometry><box size="1.525 2.74 0.03"/></geometry>
      <material name="table_blue"/>
    </visual>
    <collision name="top">
      <origin xyz="0 0 -0.015"/>
      <geometry><box size="1.525 2.74 0.03"/></geometry>
    </collision>
    <!-- White centre line and side lines (visual only, 1 mm proud of the surface). -->
    <visual name="centre_line">
      <origin xyz="0 0 0.0005"/>
      <geometry><box size="0.003 2.74 0.001"/></geometry>
      <material name="line_white"/>
    </visual>
    <visual name="side_line_left">
      <origin xyz="-0.7525 0 0.0005"/>
      <geometry><box size="0.02 2.74 0.001"/></geometry>
      <material name="line_white"/>
    </visual>
    <visual name="side_line_right">
      <origin xyz="0.7525 0 0.0005"/>
      <geometry><box size="0.02 2.74 0.001"/></geometry>
      <material name="line_white"/>
    </visual>
    <visual name="end_line_robot">
      <origin xyz="0 -1.36 0.0005"/>
      <geometry><box size="1.525 0.02 0.001"/></geometry>
      <material name="line_white"/>
    </visual>
    <visual name="end_line_opponent">
      <origin xyz="0 1.36 0.0005"/>
      <geometry><box size="1.525 0.02 0.001"/></geometry>
      <material name="line_white"/>
    </visual>
    <!-- Legs: from the underside of the top (z = -0.03) to the floor (z = -0.76). -->
    <visual name="leg_1">
      <origin xyz="0.65 1.2 -0.395"/>
      <geometry><box size="0.05 0.05 0.73"/></geometry>
      <material name="leg_grey"/>
    </visual>
    <visual name="leg_2">
      <origin xyz="-0.65 1.2 -0.395"/>
      <geometry><box size="0.05 0.05 0.73"/></geometry>
      <material name="leg_grey"/>
    </visual>
    <visual name="leg_3">
      <origin xyz="0.65 -1.2 -0.395"/>
      <geometry><box size="0.05 0.05 0.73"/></geometry>
      <material name="leg_grey"/>
    </visual>
    <visual name="leg_4">
      <origin xyz="-0.65 -1.2 -0.395"/>
      <geometry><box size="0.05 0.05 0.73"/></geometry>
      <material name="leg_grey"/>
    </visual>
    <!-- Net: 1.83 m long (x), 0.1525 m high, 5 mm thick, at y = 0. -->
    <visual name="net">
      <origin xyz="0 0 0.07625"/>
      <geometry><box size="1.83 0.005 0.1525"/></geometry>
      <material name="net_white"/>
    </visual>
    <collision name="net">
      <origin xyz="0 0 0.07625"/>
      <geometry><box size="1.83 0.005 0.1525"/></geometry>
    </collision>
  </link>
  <joint name="table_weld" type="fixed">
    <parent link="world"/>
    <child link="table"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
