<?xml version="1.0"?>
<!--
  dual_lwa4d: fixed torso carrying two 7-DOF Schunk LWA 4D arms with
  PG70-like parallel-jaw grippers.

  The arm kinematics follow the published Schunk LWA 4D joint layout
  (alternating roll/pitch joints, spherical shoulder and wrist; segment
  lengths 0.240 / 0.328 / 0.323 / 0.0824 m). Geometry, masses and inertias
  are simplified primitives (no meshes) chosen for planning.

  Written from scratch for the twohands project (dual-arm handover planner).
  License: Apache-2.0.

  Conventions:
    * Arm base z = J1 axis; at q = 0 each arm is straight along its base z.
    * Left base z = (0, +sin30, -cos30), right base z = (0, -sin30, -cos30),
      base x = world +x for both (right arm = mirror image of the left).
    * Fingers: q = inner-face distance from the gripper centre line
      (0 = closed), each finger moves along +/- y of the palm.
    * <side>_tcp: between the fingertips, z = approach, y = finger axis.
-->
<robot name="dual_lwa4d">
  <material name="torso_white"><color rgba="0.85 0.85 0.85 1"/></material>
  <material name="schunk_grey"><color rgba="0.6 0.6 0.62 1"/></material>
  <material name="schunk_blue"><color rgba="0.1 0.3 0.6 1"/></material>
  <material name="gripper_grey"><color rgba="0.4 0.4 0.42 1"/></material>
  <material name="finger_black"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="world"/>
  <joint name="torso_joint" type="fixed">
    <parent link="world"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="torso">
    <inertial>
      <origin xyz="-0.05 0 0.5" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="3.63333" ixy="0" ixz="0" iyy="3.54167" iyz="0" izz="0.508333"/>
    </inertial>
    <visual>
      <origin xyz="-0.05 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.4 0.5 0.03"/></geometry>
      <material name="torso_white"/>
    </visual>
    <visual>
      <origin xyz="-0.05 0 0.5" rpy="0 0 0"/>
      <geometry><box size="0.25 0.3 1"/></geometry>
      <material name="torso_white"/>
    </visual>
    <visual>
      <origin xyz="-0.02 0 1.07" rpy="0 0 0"/>
      <geometry><box size="0.14 0.22 0.16"/></geometry>
      <material name="torso_white"/>
    </visual>
    <collision>
      <origin xyz="-0.05 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.4 0.5 0.03"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.05 0 0.5" rpy="0 0 0"/>
      <geometry><box size="0.25 0.3 1"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.02 0 1.07" rpy="0 0 0"/>
      <geometry><box size="0.14 0.22 0.16"/></geometry>
    </collision>
  </link>

  <!-- ================= left arm ================= -->
  <joint name="left_arm_mount_joint" type="fixed">
    <parent link="torso"/>
    <child link="left_arm_base_link"/>
    <origin xyz="0 0.175 1.1" rpy="-2.6179938779914944 0 0"/>
  </joint>
  <link name="left_arm_base_link">
    <inertial>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00115833" ixy="0" ixz="0" iyy="0.00115833" iyz="0" izz="0.0021125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.035"/></geometry>
      <material name="schunk_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_1_joint" type="revolute">
    <parent link="left_arm_base_link"/>
    <child link="left_arm_1_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.12" upper="3.12" effort="176" velocity="0.436"/>
  </joint>
  <link name="left_arm_1_link">
    <inertial>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0091" ixy="0" ixz="0" iyy="0.0091" iyz="0" izz="0.0054"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.16"/></geometry>
      <material name="schunk_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.16"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_2_joint" type="revolute">
    <parent link="left_arm_1_link"/>
    <child link="left_arm_2_link"/>
    <origin xyz="0 0 0.24" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.12" upper="2.12" effort="176" velocity="0.436"/>
  </joint>
  <link name="left_arm_2_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0049" ixy="0" ixz="0" iyy="0.0049" iyz="0" izz="0.0049"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="schunk_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_3_joint" type="revolute">
    <parent link="left_arm_2_link"/>
    <child link="left_arm_3_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.12" upper="3.12" effort="100" velocity="0.419"/>
  </joint>
  <link name="left_arm_3_link">
    <inertial>
      <origin xyz="0 0 0.1515" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0088675" ixy="0" ixz="0" iyy="0.0088675" iyz="0" izz="0.00378125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1515" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.183"/></geometry>
      <material name="schunk_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1515" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.183"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_4_joint" type="revolute">
    <parent link="left_arm_3_link"/>
    <child link="left_arm_4_link"/>
    <origin xyz="0 0 0.328" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.16" upper="2.16" effort="100" velocity="0.419"/>
  </joint>
  <link name="left_arm_4_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.0045"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="schunk_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_5_joint" type="revolute">
    <parent link="left_arm_4_link"/>
    <child link="left_arm_5_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.12" upper="3.12" effort="33" velocity="0.436"/>
  </joint>
  <link name="left_arm_5_link">
    <inertial>
      <origin xyz="0 0 0.1715" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.00671235" ixy="0" ixz="0" iyy="0.00671235" iyz="0" izz="0.00225"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1715" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.193"/></geometry>
      <material name="schunk_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1715" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.193"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_6_joint" type="revolute">
    <parent link="left_arm_5_link"/>
    <child link="left_arm_6_link"/>
    <origin xyz="0 0 0.323" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.07" upper="2.07" effort="33" velocity="1.257"/>
  </joint>
  <link name="left_arm_6_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001452" ixy="0" ixz="0" iyy="0.001452" iyz="0" izz="0.001452"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
      <material name="schunk_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_7_joint" type="revolute">
    <parent link="left_arm_6_link"/>
    <child link="left_arm_7_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.94" upper="2.94" effort="13" velocity="1.257"/>
  </joint>
  <link name="left_arm_7_link">
    <inertial>
      <origin xyz="0 0 0.0562" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.000735063" ixy="0" ixz="0" iyy="0.000735063" iyz="0" izz="0.0010125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0562" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.0524"/></geometry>
      <material name="schunk_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0562" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.0524"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_flange_joint" type="fixed">
    <parent link="left_arm_7_link"/>
    <child link="left_arm_flange"/>
    <origin xyz="0 0 0.0824" rpy="0 0 0"/>
  </joint>
  <link name="left_arm_flange">
    <inertial>
      <origin xyz="0 0 -0.003" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.25531e-05" ixy="0" ixz="0" iyy="1.25531e-05" iyz="0" izz="2.48062e-05"/>
    </inertial>
  </link>
  <!-- left gripper (PG70-like parallel jaw) -->
  <joint name="left_gripper_palm_joint" type="fixed">
    <parent link="left_arm_flange"/>
    <child link="left_gripper_palm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_gripper_palm">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00117" ixy="0" ixz="0" iyy="0.00117" iyz="0" izz="0.00162"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.09 0.09 0.06"/></geometry>
      <material name="gripper_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.09 0.09 0.06"/></geometry>
    </collision>
  </link>
  <joint name="left_finger_1_joint" type="prismatic">
    <parent link="left_gripper_palm"/>
    <child link="left_finger_1_link"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.05" effort="100" velocity="0.1"/>
  </joint>
  <link name="left_finger_1_link">
    <inertial>
      <origin xyz="0 0.0075 0.035" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="3.41667e-05" ixy="0" ixz="0" iyy="3.53333e-05" iyz="0" izz="4.16667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0075 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
      <material name="finger_black"/>
    </visual>
    <collision>
      <origin xyz="0 0.0075 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
    </collision>
  </link>
  <joint name="left_finger_2_joint" type="prismatic">
    <parent link="left_gripper_palm"/>
    <child link="left_finger_2_link"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.05" effort="100" velocity="0.1"/>
  </joint>
  <link name="left_finger_2_link">
    <inertial>
      <origin xyz="0 -0.0075 0.035" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="3.41667e-05" ixy="0" ixz="0" iyy="3.53333e-05" iyz="0" izz="4.16667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.0075 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
      <material name="finger_black"/>
    </visual>
    <collision>
      <origin xyz="0 -0.0075 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
    </collision>
  </link>
  <joint name="left_tcp_joint" type="fixed">
    <parent link="left_gripper_palm"/>
    <child link="left_tcp"/>
    <origin xyz="0 0 0.11" rpy="0 0 0"/>
  </joint>
  <link name="left_tcp">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>

  <!-- ================= right arm ================= -->
  <joint name="right_arm_mount_joint" type="fixed">
    <parent link="torso"/>
    <child link="right_arm_base_link"/>
    <origin xyz="0 -0.175 1.1" rpy="2.6179938779914944 0 0"/>
  </joint>
  <link name="right_arm_base_link">
    <inertial>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00115833" ixy="0" ixz="0" iyy="0.00115833" iyz="0" izz="0.0021125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.035"/></geometry>
      <material name="schunk_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_1_joint" type="revolute">
    <parent link="right_arm_base_link"/>
    <child link="right_arm_1_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.12" upper="3.12" effort="176" velocity="0.436"/>
  </joint>
  <link name="right_arm_1_link">
    <inertial>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0091" ixy="0" ixz="0" iyy="0.0091" iyz="0" izz="0.0054"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.16"/></geometry>
      <material name="schunk_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.16"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_2_joint" type="revolute">
    <parent link="right_arm_1_link"/>
    <child link="right_arm_2_link"/>
    <origin xyz="0 0 0.24" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.12" upper="2.12" effort="176" velocity="0.436"/>
  </joint>
  <link name="right_arm_2_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0049" ixy="0" ixz="0" iyy="0.0049" iyz="0" izz="0.0049"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="schunk_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_3_joint" type="revolute">
    <parent link="right_arm_2_link"/>
    <child link="right_arm_3_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.12" upper="3.12" effort="100" velocity="0.419"/>
  </joint>
  <link name="right_arm_3_link">
    <inertial>
      <origin xyz="0 0 0.1515" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0088675" ixy="0" ixz="0" iyy="0.0088675" iyz="0" izz="0.00378125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1515" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.183"/></geometry>
      <material name="schunk_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1515" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.183"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_4_joint" type="revolute">
    <parent link="right_arm_3_link"/>
    <child link="right_arm_4_link"/>
    <origin xyz="0 0 0.328" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.16" upper="2.16" effort="100" velocity="0.419"/>
  </joint>
  <link name="right_arm_4_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.0045"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="schunk_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_5_joint" type="revolute">
    <parent link="right_arm_4_link"/>
    <child link="right_arm_5_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.12" upper="3.12" effort="33" velocity="0.436"/>
  </joint>
  <link name="right_arm_5_link">
    <inertial>
      <origin xyz="0 0 0.1715" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.00671235" ixy="0" ixz="0" iyy="0.00671235" iyz="0" izz="0.00225"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1715" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.193"/></geometry>
      <material name="schunk_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1715" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.193"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_6_joint" type="revolute">
    <parent link="right_arm_5_link"/>
    <child link="right_arm_6_link"/>
    <origin xyz="0 0 0.323" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.07" upper="2.07" effort="33" velocity="1.257"/>
  </joint>
  <link name="right_arm_6_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001452" ixy="0" ixz="0" iyy="0.001452" iyz="0" izz="0.001452"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
      <material name="schunk_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_7_joint" type="revolute">
    <parent link="right_arm_6_link"/>
    <child link="right_arm_7_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.94" upper="2.94" effort="13" velocity="1.257"/>
  </joint>
  <link name="right_arm_7_link">
    <inertial>
      <origin xyz="0 0 0.0562" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.000735063" ixy="0" ixz="0" iyy="0.000735063" iyz="0" izz="0.0010125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0562" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.0524"/></geometry>
      <material name="schunk_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0562" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.0524"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_flange_joint" type="fixed">
    <parent link="right_arm_7_link"/>
    <child link="right_arm_flange"/>
    <origin xyz="0 0 0.0824" rpy="0 0 0"/>
  </joint>
  <link name="right_arm_flange">
    <inertial>
      <origin xyz="0 0 -0.003" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.25531e-05" ixy="0" ixz="0" iyy="1.25531e-05" iyz="0" izz="2.48062e-05"/>
    </inertial>
  </link>
  <!-- right gripper (PG70-like parallel jaw) -->
  <joint name="right_gripper_palm_joint" type="fixed">
    <parent link="right_arm_flange"/>
    <child link="right_gripper_palm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_gripper_palm">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00117" ixy="0" ixz="0" iyy="0.00117" iyz="0" izz="0.00162"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.09 0.09 0.06"/></geometry>
      <material name="gripper_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.09 0.09 0.06"/></geometry>
    </collision>
  </link>
  <joint name="right_finger_1_joint" type="prismatic">
    <parent link="right_gripper_palm"/>
    <child link="right_finger_1_link"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.05" effort="100" velocity="0.1"/>
  </joint>
  <link name="right_finger_1_link">
    <inertial>
      <origin xyz="0 0.0075 0.035" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="3.41667e-05" ixy="0" ixz="0" iyy="3.53333e-05" iyz="0" izz="4.16667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0075 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
      <material name="finger_black"/>
    </visual>
    <collision>
      <origin xyz="0 0.0075 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
    </collision>
  </link>
  <joint name="right_finger_2_joint" type="prismatic">
    <parent link="right_gripper_palm"/>
    <child link="right_finger_2_link"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.05" effort="100" velocity="0.1"/>
  </joint>
  <link name="right_finger_2_link">
    <inertial>
      <origin xyz="0 -0.0075 0.035" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="3.41667e-05" ixy="0" ixz="0" iyy="3.53333e-05" iyz="0" izz="4.16667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.0075 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
      <material name="finger_black"/>
    </visual>
    <collision>
      <origin xyz="0 -0.0075 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
    </collision>
  </link>
  <joint name="right_tcp_joint" type="fixed">
    <parent link="right_gripper_palm"/>
    <child link="right_tcp"/>
    <origin xyz="0 0 0.11" rpy="0 0 0"/>
  </joint>
  <link name="right_tcp">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
</robot>
