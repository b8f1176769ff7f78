# Willow Garage PR2, from the example-robot-data pip package (URDF, SRDF and meshes).
# 7-DOF arms with an offset shoulder (not SRS: IK is numeric) on a torso lift; mimic-joint grippers.
name: pr2
urdf: {package: example-robot-data, path: robots/pr2_description/urdf/pr2.urdf}
# MoveIt's disabled collision pairs (adjacent, never and always colliding links) join the ACM.
srdf: {package: example-robot-data, path: robots/pr2_description/srdf/pr2.srdf}
arms:
  left:
    base_link: torso_lift_link        # both arms branch from the torso lift link
    # The tool frame's x axis points out of the palm; twohands' TCP approaches along z.
    tip_link: l_gripper_tool_frame
    tcp_offset: {xyz: [0, 0, 0], rpy: [0, 1.5707963267948966, 0]}
    gripper:
      links: [l_gripper_palm_link, l_gripper_l_finger_link, l_gripper_l_finger_tip_link, l_gripper_r_finger_link, l_gripper_r_finger_tip_link]
      # The other finger joints (r_finger, the tips, the parallel links) mimic this one.
      finger_joints: [l_gripper_l_finger_joint]
      max_opening: 0.09               # the URDF's l_gripper_joint stroke: the fingers are revolute
      palm_depth: 0.054               # the palm mesh's front, 5.4 cm behind the tool frame
    # The hand out to the side at (0.3, 0.55, 0.9), pointing down (IK of that pose): clear of the
    # space in front of the torso where the hands meet, since a plan returns each arm home.
    home: [1.461, -0.262, 1.541, -1.851, 1.311, -1.527, -0.388]
  right:
    base_link: torso_lift_link
    tip_link: r_gripper_tool_frame
    tcp_offset: {xyz: [0, 0, 0], rpy: [0, 1.5707963267948966, 0]}
    gripper:
      links: [r_gripper_palm_link, r_gripper_l_finger_link, r_gripper_l_finger_tip_link, r_gripper_r_finger_link, r_gripper_r_finger_tip_link]
      finger_joints: [r_gripper_l_finger_joint]
      max_opening: 0.09
      palm_depth: 0.054
    home: [-1.457, -0.191, -1.47, -1.852, -1.359, -1.612, 0.409]
# The links are large meshes whose bounding boxes carry the sphere model: at the package's 6 mm
# a shoulder takes 14,000 spheres, at 15 mm a few hundred (the exact checks still use the meshes).
collision: {max_error: 0.015, gripper_max_error: 0.006}
fixed_joints:
  torso_lift_joint: 0.2               # m, of 0.31: the arms' shoulders 1.0 m above the floor
  head_pan_joint: 0.0
  head_tilt_joint: 0.6                # looking down at the table
  laser_tilt_mount_joint: 0.0

