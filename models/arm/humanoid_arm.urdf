<?xml version="1.0"?>
<!--
  Humanoid torso (welded to the world by the code, at X_WR, or carried by its stepping axes)
  with a seven-DoF right arm holding a table-tennis paddle. The pelvis (legs), the torso (trunk
  and head) and the shoulder girdle that carries the arm are joined by the two lean joints
  (waist_pitch, shoulder_girdle); the code welds them at zero unless a scenario turns the lean
  on (robot.stepping.lean_range_deg, pingpong.robot.SteppingParams).
  The paddle is the project's (models/paddle/paddle.urdf), welded by the code to the hand at
  X_FH (pingpong.robot.humanoid_spec; the shakehand grip of the hand's box).

  Frames:
    base  = R, the robot base frame: x forward (toward the opponent), y to the robot's left,
            z up. Its origin lies 0.45 m to the robot's right of the torso mid-plane, 0.1 m
            behind the torso, at the torso's waist height (see pingpong/robot/_model.py for X_WR).
    paddle = P: origin at the blade centre, +z the normal of the forehand (red) face, +x from
            the handle toward the blade tip, y = z cross x.
  At q = 0 the arm hangs straight down, the forehand face looks to the robot's right (-y of R)
  and the handle is tilted 45 deg forward (+x of R), in the blade plane.

  Link lengths: shoulder to elbow 0.30 m, elbow to wrist 0.28 m, wrist centre to blade centre
  0.20 m (hand 0.1 m, handle 0.1 m, blade radius 0.075 m). Masses and inertias are those of
  solid cylinders, spheres and boxes of the drawn sizes (a 165 cm, 58 kg humanoid).
-->
<robot name="humanoid_arm" xmlns:drake="http://drake.mit.edu">
  <material name="body_grey"><color rgba="0.72 0.72 0.75 1"/></material>
  <material name="arm_white"><color rgba="0.88 0.88 0.88 1"/></material>
  <material name="joint_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="skin"><color rgba="0.85 0.74 0.62 1"/></material>
  <material name="wood"><color rgba="0.80 0.64 0.40 1"/></material>
  <material name="rubber_red"><color rgba="0.85 0.05 0.05 1"/></material>
  <material name="rubber_black"><color rgba="0.02 0.02 0.02 1"/></material>

  <link name="base">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>

  <!-- Pelvis: the legs, on the mid-plane, its frame at waist height. -->
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 -0.305"/>
      <mass value="16.0"/>
      <inertia ixx="0.616" ixy="0" ixz="0" iyy="0.530" iyz="0" izz="0.154"/>
    </inertial>
    <visual name="legs">
      <origin xyz="0 0 -0.305"/>
      <geometry><box size="0.16 0.30 0.61"/></geometry>
      <material name="body_grey"/>
    </visual>
    <collision name="legs">
      <origin xyz="0 0 -0.305"/>
      <geometry><box size="0.16 0.30 0.61"/></geometry>
    </collision>
  </link>
  <joint name="base_to_pelvis" type="fixed">
    <parent link="base"/>
    <child link="pelvis"/>
    <origin xyz="0.10 0.45 0" rpy="0 0 0"/>
  </joint>

  <!-- Torso frame: on the mid-plane, at waist height; the trunk and head above it. -->
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.32"/>
      <mass value="23.0"/>
      <inertia ixx="0.866" ixy="0" ixz="0" iyy="0.721" iyz="0" izz="0.298"/>
    </inertial>
    <visual name="trunk">
      <origin xyz="0 0 0.29"/>
      <geometry><box size="0.20 0.34 0.58"/></geometry>
      <material name="body_grey"/>
    </visual>
    <collision name="trunk">
      <origin xyz="0 0 0.29"/>
      <geometry><box size="0.20 0.34 0.58"/></geometry>
    </collision>
    <visual name="head">
      <origin xyz="0 0 0.72"/>
      <geometry><sphere radius="0.10"/></geometry>
      <material name="body_grey"/>
    </visual>
    <collision name="head">
      <origin xyz="0 0 0.72"/>
      <geometry><sphere radius="0.10"/></geometry>
    </collision>
    <visual name="left_shoulder">
      <origin xyz="0 0.22 0.58"/>
      <geometry><sphere radius="0.055"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>
  <!-- The lean (robot.stepping.lean_range_deg; welded at zero unless a scenario enables it):
       the trunk pitches forward at the waist, and the shoulder girdle pitches back by as much,
       so that the arm's mount stays level and moves forward by h sin(theta) and down by
       h (1 - cos(theta)), h = 0.58 m. -->
  <joint name="waist_pitch" type="revolute">
    <parent link="pelvis"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="0.6" velocity="4.0" effort="400.0"/>
  </joint>
  <link name="girdle">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.005"/>
    </inertial>
    <visual name="yoke">
      <origin xyz="0 -0.11 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="0.22"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>
  <joint name="shoulder_girdle" type="revolute">
    <parent link="torso"/>
    <child link="girdle"/>
    <origin xyz="0 0 0.58" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.1" velocity="4.0" effort="200.0"/>
  </joint>

  <!-- Shoulder: pitch (y), roll (x), yaw (z) about one point. -->
  <link name="shoulder_pitch_link">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.055"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="girdle"/>
    <child link="shoulder_pitch_link"/>
    <origin xyz="0 -0.22 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="1.0" velocity="12.0" effort="160.0"/>
    <dynamics damping="0.1"/>
  </joint>

  <link name="shoulder_roll_link">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="shoulder_roll" type="revolute">
    <parent link="shoulder_pitch_link"/>
    <child link="shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.2" upper="1.2" velocity="12.0" effort="160.0"/>
    <dynamics damping="0.1"/>
  </joint>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 -0.15"/>
      <mass value="2.0"/>
      <inertia ixx="0.01601" ixy="0" ixz="0" iyy="0.01601" iyz="0" izz="0.002025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15"/>
      <geometry><cylinder radius="0.045" length="0.30"/></geometry>
      <material name="arm_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15"/>
      <geometry><cylinder radius="0.045" length="0.22"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 -0.30"/>
      <geometry><sphere radius="0.045"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="shoulder_roll_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" velocity="12.0" effort="60.0"/>
    <dynamics damping="0.1"/>
  </joint>

  <!-- Elbow (y): negative angles flex the forearm forward. -->
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 -0.14"/>
      <mass value="1.2"/>
      <inertia ixx="0.00832" ixy="0" ixz="0" iyy="0.00832" iyz="0" izz="0.00096"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.14"/>
      <geometry><cylinder radius="0.04" length="0.28"/></geometry>
      <material name="arm_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.14"/>
      <geometry><cylinder radius="0.04" length="0.20"/></geometry>
    </collision>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="0.1" velocity="15.0" effort="80.0"/>
    <dynamics damping="0.05"/>
  </joint>

  <!-- Spherical wrist: yaw (z, forearm rotation), pitch (y), roll (x). -->
  <link name="wrist_yaw_link">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.000098" ixy="0" ixz="0" iyy="0.000098" iyz="0" izz="0.000098"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>
  <joint name="wrist_yaw" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_yaw_link"/>
    <!-- Zero of the forearm rotation: palm (forehand face) turned outward, so that forehand and
         backhand strokes both sit inside the joint range. -->
    <origin xyz="0 0 -0.28" rpy="0 0 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" velocity="20.0" effort="20.0"/>
    <dynamics damping="0.02"/>
  </joint>

  <link name="wrist_pitch_link">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.000098" ixy="0" ixz="0" iyy="0.000098" iyz="0" izz="0.000098"/>
    </inertial>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist_yaw_link"/>
    <child link="wrist_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" velocity="20.0" effort="15.0"/>
    <dynamics damping="0.02"/>
  </joint>

  <!-- The hand (a 0.05 x 0.08 x 0.10 m box) wraps the paddle handle, so it is tilted 45 deg
       about x with the grip; its inertia is the box's, rotated by Rx(45 deg). -->
  <link name="hand">
    <inertial>
      <origin xyz="0 0.049497 -0.049497"/>
      <mass value="0.35"/>
      <inertia ixx="0.000478" ixy="0" ixz="0" iyy="0.0003125" iyz="0.0000525" izz="0.0003125"/>
    </inertial>
    <visual>
      <origin xyz="0 0.049497 -0.049497" rpy="0.7853981633974483 0 0"/>
      <geometry><box size="0.05 0.08 0.10"/></geometry>
      <material name="skin"/>
    </visual>
  </link>
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_pitch_link"/>
    <child link="hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.6" upper="1.6" velocity="20.0" effort="15.0"/>
    <dynamics damping="0.02"/>
  </joint>


  <transmission type="SimpleTransmission" name="shoulder_pitch_trans">
    <actuator name="shoulder_pitch_motor"/>
    <joint name="shoulder_pitch"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="shoulder_roll_trans">
    <actuator name="shoulder_roll_motor"/>
    <joint name="shoulder_roll"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="shoulder_yaw_trans">
    <actuator name="shoulder_yaw_motor"/>
    <joint name="shoulder_yaw"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="elbow_trans">
    <actuator name="elbow_motor"/>
    <joint name="elbow"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="wrist_yaw_trans">
    <actuator name="wrist_yaw_motor"/>
    <joint name="wrist_yaw"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="wrist_pitch_trans">
    <actuator name="wrist_pitch_motor"/>
    <joint name="wrist_pitch"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="wrist_roll_trans">
    <actuator name="wrist_roll_motor"/>
    <joint name="wrist_roll"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>

  <!-- Collisions: the arm never checks against itself, and the shoulder and upper arm (which
       start inside the trunk's outline) never against the torso. The forearm and hand (and the
       paddle, filtered by the code) do check against the torso, so IK keeps the stroke clear of
       the robot's own body. -->
  <drake:collision_filter_group name="arm">
    <drake:member link="shoulder_pitch_link"/>
    <drake:member link="shoulder_roll_link"/>
    <drake:member link="upper_arm"/>
    <drake:member link="forearm"/>
    <drake:member link="wrist_yaw_link"/>
    <drake:member link="wrist_pitch_link"/>
    <drake:member link="hand"/>
    <drake:ignored_collision_filter_group name="arm"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="body">
    <drake:member link="base"/>
    <drake:member link="pelvis"/>
    <drake:member link="torso"/>
    <drake:member link="girdle"/>
    <drake:ignored_collision_filter_group name="body"/>
    <drake:ignored_collision_filter_group name="upper"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="upper">
    <drake:member link="shoulder_pitch_link"/>
    <drake:member link="shoulder_roll_link"/>
    <drake:member link="upper_arm"/>
  </drake:collision_filter_group>
</robot>
