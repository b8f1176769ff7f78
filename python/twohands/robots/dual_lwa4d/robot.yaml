name: dual_lwa4d
urdf: dual_lwa4d.urdf
arms:
  left:
    base_link: left_arm_base_link
    tcp_link: left_tcp
    gripper:
      links: [left_gripper_palm, left_finger_1_link, left_finger_2_link]
      finger_joints: [left_finger_1_joint, left_finger_2_joint]
    home: [0.74, 0.864, -0.672, 1.737, 0.322, -0.807, -0.245]
    acceleration_limits: [1.0, 1.0, 1.0, 1.0, 1.5, 2.5, 2.5]
  right:
    base_link: right_arm_base_link
    tcp_link: right_tcp
    gripper:
      links: [right_gripper_palm, right_finger_1_link, right_finger_2_link]
      finger_joints: [right_finger_1_joint, right_finger_2_joint]
    home: [-0.74, 0.864, 0.672, 1.737, -0.322, -0.807, 0.245]
    acceleration_limits: [1.0, 1.0, 1.0, 1.0, 1.5, 2.5, 2.5]
