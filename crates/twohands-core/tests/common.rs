//! URDF fixtures written for these tests.

/// A three-joint arm on a torso, with fixed links in between, a prismatic joint and a continuous one.
pub const SMALL_ROBOT: &str = r#"
<robot name="small">
  <link name="world"/>
  <link name="torso"><collision><geometry><box size="0.2 0.3 1.0"/></geometry></collision></link>
  <link name="left_base"/><link name="left_1"/><link name="left_2"/><link name="left_3"/><link name="left_tool"/>
  <link name="right_base"/><link name="right_1"/><link name="right_2"/><link name="right_3"/><link name="right_tool"/>
  <joint name="torso_fixed" type="fixed"><parent link="world"/><child link="torso"/><origin xyz="0 0 0.5"/></joint>
  <joint name="left_mount" type="fixed"><parent link="torso"/><child link="left_base"/><origin xyz="0 0.2 0.5" rpy="0.3 0 0"/></joint>
  <joint name="left_j1" type="revolute"><parent link="left_base"/><child link="left_1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="10"/></joint>
  <joint name="left_j2" type="revolute"><parent link="left_1"/><child link="left_2"/><origin xyz="0 0 0.3" rpy="0.1 0.2 0.3"/><axis xyz="0 1 1"/><limit lower="-2" upper="2" velocity="1" effort="10"/></joint>
  <joint name="left_j3" type="prismatic"><parent link="left_2"/><child link="left_3"/><origin xyz="0 0 0.25"/><axis xyz="1 0 0"/><limit lower="0" upper="0.2" velocity="1" effort="10"/></joint>
  <joint name="left_tool_fixed" type="fixed"><parent link="left_3"/><child link="left_tool"/><origin xyz="0 0 0.1" rpy="0 1.5707963 0"/></joint>
  <joint name="right_mount" type="fixed"><parent link="torso"/><child link="right_base"/><origin xyz="0 -0.2 0.5" rpy="-0.3 0 0"/></joint>
  <joint name="right_j1" type="continuous"><parent link="right_base"/><child link="right_1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 -1"/><limit velocity="1" effort="10"/></joint>
  <joint name="right_j2" type="revolute"><parent link="right_1"/><child link="right_2"/><origin xyz="0 0 0.3"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" velocity="1" effort="10"/></joint>
  <joint name="right_j3" type="revolute"><parent link="right_2"/><child link="right_3"/><origin xyz="0 0 0.25"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="1" effort="10"/></joint>
  <joint name="right_tool_fixed" type="fixed"><parent link="right_3"/><child link="right_tool"/><origin xyz="0 0 0.1"/></joint>
</robot>
"#;

pub const SMALL_CONFIG: &str = r#"
arms:
  left: {base_link: left_base, tcp_link: left_tool, home: [0.1, 0.2, 0.05]}
  right: {base_link: right_base, tip_link: right_3, tcp_offset: {xyz: [0, 0, 0.1]}}
"#;
