# Rethink Robotics Baxter, from the example-robot-data pip package (URDF, SRDF and meshes).
# Its 7-DOF arms have offsets at the shoulder and the elbow (not SRS): IK is numeric.
name: baxter
urdf: {package: example-robot-data, path: robots/baxter_description/urdf/baxter.urdf}
# MoveIt's disabled collision pairs (398: adjacent, never and always colliding links) join the ACM.
srdf: {package: example-robot-data, path: robots/baxter_description/srdf/baxter_manipulation.srdf}
arms:
  left:
    base_link: left_arm_mount
    tcp_link: left_gripper            # the URDF's endpoint frame: z along the fingers, y across the jaws
    gripper:
      links: [left_gripper_base_link, l_gripper_l_finger, l_gripper_l_finger_tip, l_gripper_r_finger, l_gripper_r_finger_tip]
      # l_gripper_r_finger_joint mimics this joint (multiplier -1): the jaws open by twice its stroke.
      finger_joints: [l_gripper_l_finger_joint]
    # Elbow bent, the hand 0.2 m above the table in front of the torso, pointing forward and down
    # (IK of that pose; the most manipulable of 200 seeds with every joint 13% inside its range).
    home: [0.364, 0.315, -1.702, 2.257, 2.142, 1.624, -0.989]
  right:
    base_link: right_arm_mount
    tcp_link: right_gripper
    gripper:
      links: [right_gripper_base_link, r_gripper_l_finger, r_gripper_l_finger_tip, r_gripper_r_finger, r_gripper_r_finger_tip]
      finger_joints: [r_gripper_l_finger_joint]
    home: [-0.373, 0.197, 1.657, 2.254, -2.076, 1.532, 1.046]
fixed_joints:
  head_pan: 0.0
