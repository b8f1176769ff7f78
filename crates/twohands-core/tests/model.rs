mod common;

use nalgebra::Vector3;
use twohands_core::kinematics::{self, ChainData};
use twohands_core::model::{Model, Robot, RobotConfig};
use twohands_core::Error;

fn small_robot() -> Robot {
    let model = Model::from_urdf_str(common::SMALL_ROBOT, None, &[], "small.urdf").unwrap();
    let config = RobotConfig::from_yaml(common::SMALL_CONFIG, "small.yaml").unwrap();
    Robot::new(model, common::SMALL_ROBOT, config, "small.yaml").unwrap()
}

fn urdf_error(text: &str) -> String {
    match Model::from_urdf_str(text, None, &[], "bad.urdf") {
        Err(e @ Error::Urdf { .. }) => e.to_string(),
        Err(other) => panic!("expected a URDF error, got {other}"),
        Ok(_) => panic!("malformed URDF was accepted"),
    }
}

fn two_links(joint: &str) -> String {
    format!(r#"<robot name="r"><link name="a"/><link name="b"/>{joint}</robot>"#)
}

#[test]
fn chain_fk_equals_tree_fk() {
    let robot = small_robot();
    for arm in &robot.arms {
        let chain = &arm.chain;
        let mut data = ChainData::new(chain);
        let mut frames = Vec::new();
        for step in 0..20 {
            let q: Vec<f64> = (0..chain.dof())
                .map(|i| chain.sample_lower[i] + (chain.sample_upper[i] - chain.sample_lower[i]) * ((step * 7 + i * 3) % 11) as f64 / 10.0)
                .collect();
            let full = robot.full_configuration(if arm.name == "left" { Some(&q) } else { None }, if arm.name == "right" { Some(&q) } else { None }).unwrap();
            robot.model.link_poses(&full, &mut frames).unwrap();
            kinematics::forward_kinematics(chain, &mut data, &q);
            for link in &chain.links {
                let from_chain = chain.link_pose(&data, link);
                let from_tree = frames[link.link];
                assert!((from_chain.rotation - from_tree.rotation).abs().max() < 1e-12, "{}", link.name);
                assert!((from_chain.translation - from_tree.translation).norm() < 1e-12, "{}", link.name);
            }
            let tool = robot.model.link_id(&format!("{}_tool", arm.name)).unwrap();
            assert!((data.tcp.translation - frames[tool].translation).norm() < 1e-12);
        }
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    let robot = small_robot();
    for arm in &robot.arms {
        let chain = &arm.chain;
        let mut data = ChainData::new(chain);
        let q = vec![0.3, -0.4, 0.1];
        kinematics::forward_kinematics(chain, &mut data, &q);
        kinematics::jacobian(chain, &mut data);
        let (p0, r0) = (data.tcp.translation, data.tcp.rotation);
        let h = 1e-7;
        for j in 0..chain.dof() {
            let mut dq = q.clone();
            dq[j] += h;
            kinematics::forward_kinematics(chain, &mut data, &dq);
            let linear = (data.tcp.translation - p0) / h;
            // ω from the rotation difference: skew(ω) ≈ (R(q+h) − R(q)) R(q)ᵀ / h.
            let skew = (data.tcp.rotation - r0) * r0.transpose() / h;
            let angular = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
            kinematics::forward_kinematics(chain, &mut data, &q);
            kinematics::jacobian(chain, &mut data);
            let column = data.jacobian[j];
            for r in 0..3 {
                assert!((column[r] - linear[r]).abs() < 1e-5, "{} joint {j} linear {r}", arm.name);
                assert!((column[r + 3] - angular[r]).abs() < 1e-5, "{} joint {j} angular {r}", arm.name);
            }
        }
    }
}

#[test]
fn continuous_joints_sample_one_turn() {
    let robot = small_robot();
    let right = robot.arm("right").unwrap();
    assert!(right.chain.lower[0].is_infinite());
    assert_eq!(right.chain.sample_lower[0], -std::f64::consts::PI);
    assert_eq!(right.home, vec![0.0, 0.0, 0.0]);
}

#[test]
fn missing_link_is_named() {
    let e = urdf_error(&two_links(r#"<joint name="j" type="fixed"><parent link="a"/><child link="c"/></joint>"#));
    assert!(e.contains("joint 'j' child") && e.contains("'c'"), "{e}");
}

#[test]
fn two_roots_are_named() {
    let e = urdf_error(r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#);
    assert!(e.contains("2 root links (a, b)"), "{e}");
}

#[test]
fn cycle_is_detected() {
    let e = urdf_error(
        r#"<robot name="r"><link name="root"/><link name="a"/><link name="b"/>
        <joint name="j0" type="fixed"><parent link="root"/><child link="a"/></joint>
        <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#,
    );
    assert!(e.contains("two parent joints") && e.contains("j2"), "{e}");
    let e = urdf_error(
        r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#,
    );
    assert!(e.contains("cycle"), "{e}");
}

#[test]
fn unknown_joint_type_is_named() {
    let e = urdf_error(&two_links(r#"<joint name="j" type="hinge"><parent link="a"/><child link="b"/></joint>"#));
    assert!(e.contains("hinge"), "{e}");
    let e = urdf_error(&two_links(r#"<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>"#));
    assert!(e.contains("joint 'j' type") && e.contains("floating"), "{e}");
}

#[test]
fn nan_is_named() {
    let e = urdf_error(&two_links(r#"<joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 nan 0"/></joint>"#));
    assert!(e.contains("joint 'j' origin xyz[1]") && e.contains("NaN"), "{e}");
    let e = urdf_error(&two_links(
        r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><limit lower="nan" upper="1" velocity="1" effort="1"/></joint>"#,
    ));
    assert!(e.contains("limit lower"), "{e}");
}

#[test]
fn inverted_limits_are_named() {
    let e = urdf_error(&two_links(
        r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="1" upper="-1" velocity="1" effort="1"/></joint>"#,
    ));
    assert!(e.contains("joint 'j' limit: lower 1 is greater than upper -1"), "{e}");
}

#[test]
fn bad_geometry_is_named() {
    let e = urdf_error(r#"<robot name="r"><link name="a"><collision><geometry><sphere radius="-1"/></geometry></collision></link></robot>"#);
    assert!(e.contains("link 'a' collision[0]") && e.contains("radius"), "{e}");
    let e = urdf_error(r#"<robot name="r"><link name="a"><visual><geometry><mesh filename="package://nowhere/m.stl"/></geometry></visual></link></robot>"#);
    assert!(e.contains("link 'a' visual[0]") && e.contains("package://nowhere/m.stl"), "{e}");
}

fn config_error(config: &str) -> String {
    let model = Model::from_urdf_str(common::SMALL_ROBOT, None, &[], "small.urdf").unwrap();
    let result = RobotConfig::from_yaml(config, "c.yaml").and_then(|c| Robot::new(model, common::SMALL_ROBOT, c, "c.yaml"));
    match result {
        Err(e @ Error::Config { .. }) => e.to_string(),
        Err(other) => panic!("expected a config error, got {other}"),
        Ok(_) => panic!("bad config accepted"),
    }
}

#[test]
fn arm_chain_that_does_not_connect() {
    let e = config_error("arms:\n  left: {base_link: right_base, tcp_link: left_tool}\n  right: {base_link: right_base, tcp_link: right_tool}\n");
    assert!(e.contains("arms.left.tcp_link") && e.contains("does not connect"), "{e}");
}

#[test]
fn config_errors_name_the_field() {
    let e = config_error("arms:\n  left: {base_link: nowhere, tcp_link: left_tool}\n  right: {base_link: right_base, tcp_link: right_tool}\n");
    assert!(e.contains("arms.left.base_link") && e.contains("nowhere"), "{e}");
    let e = config_error("arms:\n  left: {base_link: left_base, tcp_link: left_tool, home: [1, 2]}\n  right: {base_link: right_base, tcp_link: right_tool}\n");
    assert!(e.contains("arms.left.home") && e.contains("has 2 values"), "{e}");
    let e =
        config_error("arms:\n  left: {base_link: left_base, tcp_link: left_tool, home: [0, 9, 0]}\n  right: {base_link: right_base, tcp_link: right_tool}\n");
    assert!(e.contains("arms.left.home[1]") && e.contains("9 is outside"), "{e}");
    let e = config_error("arms:\n  left: {base_link: left_base, tcp_link: left_tool, bse: 1}\n  right: {base_link: right_base, tcp_link: right_tool}\n");
    assert!(e.contains("unknown field `bse`"), "{e}");
    let e = config_error("arms:\n  left: {base_link: left_base, tcp_link: left_tool}\n");
    assert!(e.contains("'left' and 'right'"), "{e}");
    let e = config_error(
        "arms:\n  left: {base_link: left_base, tcp_link: left_tool, acceleration_limits: [1, -1, 1]}\n  right: {base_link: right_base, tcp_link: right_tool}\n",
    );
    assert!(e.contains("acceleration_limits[1]"), "{e}");
}

#[test]
fn wrong_joint_count_is_rejected() {
    let robot = small_robot();
    let e = robot.arm("left").unwrap().chain.check_configuration(&[0.0; 4]).unwrap_err().to_string();
    assert!(e.contains("expected 3 joint values"), "{e}");
    let e = robot.arm("left").unwrap().chain.check_configuration(&[0.0, f64::NAN, 0.0]).unwrap_err().to_string();
    assert!(e.contains("q[1]"), "{e}");
    assert!(robot.arm("middle").is_err());
}

#[test]
fn batch_equals_single() {
    let robot = small_robot();
    let chain = &robot.arms[0].chain;
    let rows = 2000;
    let q: Vec<f64> = (0..rows * 3).map(|i| ((i * 37 % 101) as f64 / 101.0) * 0.2).collect();
    let mut values = vec![0.0; rows];
    let mut poses = vec![0.0; rows * 16];
    for threads in [twohands_core::parallel::Threads::Count(1), twohands_core::parallel::Threads::All, twohands_core::parallel::Threads::Count(2)] {
        kinematics::manipulability_batch(chain, &q, &mut values, threads).unwrap();
        kinematics::fk_batch(chain, &q, &mut poses, threads).unwrap();
        let mut data = ChainData::new(chain);
        for r in (0..rows).step_by(97) {
            let single = kinematics::manipulability(chain, &mut data, &q[r * 3..r * 3 + 3]);
            assert_eq!(single, values[r]);
            assert_eq!(data.tcp.translation[0], poses[r * 16 + 3]);
        }
    }
    let mut bad = q.clone();
    bad[7] = f64::NAN;
    let e = kinematics::manipulability_batch(chain, &bad, &mut values, twohands_core::parallel::Threads::All).unwrap_err().to_string();
    assert!(e.contains("configurations[2, 1]"), "{e}");
}

#[test]
fn shipped_robot_gripper_from_its_geometry() {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
    let robot = Robot::from_files(None, &dir.join("robot.yaml"), &[]).unwrap();
    for arm in &robot.arms {
        let gripper = arm.gripper.as_ref().expect("the shipped arms have grippers");
        // docs/default-robot.md: two fingers of 0-0.05 m stroke each, the TCP 0.05 m beyond the palm.
        assert!((gripper.opening().unwrap() - 0.10).abs() < 1e-12, "{:?}", gripper.max_opening);
        assert!((gripper.palm_depth.unwrap() - 0.05).abs() < 1e-12, "{:?}", gripper.palm_depth);
        assert_eq!((gripper.closed.clone(), gripper.open.clone()), (vec![0.0, 0.0], vec![0.05, 0.05]));
        assert!(gripper.closed_width.abs() < 1e-12, "the fingers meet when closed: {}", gripper.closed_width);
        assert_eq!(gripper.finger_values(0.07), vec![0.035, 0.035]);
    }
    assert!(small_robot().arms.iter().all(|arm| arm.gripper.is_none()));
}

#[test]
fn gripper_config_errors_name_the_field() {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
    let text = std::fs::read_to_string(dir.join("robot.yaml")).unwrap();
    for (replacement, field) in [
        ("finger_joints: [left_finger_1_joint, left_finger_2_joint]\n      max_opening: -1", "arms.left.gripper.max_opening"),
        ("finger_joints: [left_finger_1_joint, left_finger_2_joint]\n      open: [0.05]", "arms.left.gripper.open"),
        ("finger_joints: [left_finger_1_joint, left_finger_2_joint]\n      closed: [0.0, 0.2]", "arms.left.gripper.closed[1]"),
    ] {
        let bad = text.replace("finger_joints: [left_finger_1_joint, left_finger_2_joint]", replacement);
        let config = RobotConfig::from_yaml(&bad, "robot.yaml").unwrap();
        let error = Robot::from_urdf_file_and_config(&dir.join("dual_lwa4d.urdf"), config, "robot.yaml", &[]).unwrap_err().to_string();
        assert!(error.contains(field), "{field}: {error}");
    }
}

/// The small robot with a two-finger gripper on the left arm: finger_b mimics finger_a (× −2, + 0.01).
fn small_robot_with_mimic_gripper(config_extra: &str) -> twohands_core::Result<Robot> {
    let gripper = r#"
  <link name="finger_a"/><link name="finger_b"/>
  <joint name="finger_a_joint" type="prismatic"><parent link="left_tool"/><child link="finger_a"/><origin xyz="0 0.01 0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="0.02" velocity="1" effort="1"/></joint>
  <joint name="finger_b_joint" type="prismatic"><parent link="left_tool"/><child link="finger_b"/><origin xyz="0 -0.01 0.05"/><axis xyz="0 1 0"/><limit lower="-0.05" upper="0" velocity="1" effort="1"/><mimic joint="finger_a_joint" multiplier="-2" offset="0.01"/></joint>
</robot>"#;
    let urdf = common::SMALL_ROBOT.replace("</robot>", gripper);
    let model = Model::from_urdf_str(&urdf, None, &[], "mimic.urdf")?;
    let config = format!(
        "arms:\n  left: {{base_link: left_base, tcp_link: left_tool, gripper: {{links: [finger_a, finger_b], {config_extra}}}}}\n  right: {{base_link: right_base, tcp_link: right_tool}}\n"
    );
    Robot::new(model, &urdf, RobotConfig::from_yaml(&config, "mimic.yaml")?, "mimic.yaml")
}

#[test]
fn mimic_joints_follow_their_joint_and_are_no_configuration_variable() {
    let robot = small_robot_with_mimic_gripper("finger_joints: [finger_a_joint]").unwrap();
    let model = &robot.model;
    let names: Vec<&str> = model.movable_joints.iter().map(|&j| model.joints[j].name.as_str()).collect();
    assert!(names.contains(&"finger_a_joint") && !names.contains(&"finger_b_joint"), "{names:?}");
    let a = model.joint_id("finger_a_joint").unwrap();
    let b = model.joint_id("finger_b_joint").unwrap();
    let mut frames = Vec::new();
    let mut q = robot.fixed_configuration.clone();
    // The jaws stand open: finger_a at its open limit, finger_b at −2 × 0.02 + 0.01.
    assert_eq!(q[model.joints[a].q_index.unwrap()], 0.02);
    q[model.joints[a].q_index.unwrap()] = 0.015;
    model.link_poses(&q, &mut frames).unwrap();
    let tool = frames[model.link_id("left_tool").unwrap()];
    let in_tool = |link: &str| tool.inverse().compose(&frames[model.link_id(link).unwrap()]).translation;
    assert!((in_tool("finger_a") - Vector3::new(0.0, 0.01 + 0.015, 0.05)).norm() < 1e-12);
    assert!((in_tool("finger_b") - Vector3::new(0.0, -0.01 + (-2.0 * 0.015 + 0.01), 0.05)).norm() < 1e-12);
    assert!((model.joint_value(b, &q) - (-0.02)).abs() < 1e-12);
    // The opening counts the mimic joint's stroke: 0.02 × (1 + 2).
    assert!((robot.arms[0].gripper.as_ref().unwrap().max_opening.unwrap() - 0.06).abs() < 1e-12);
}

#[test]
fn mimic_joints_are_refused_where_a_value_is_given() {
    let error = small_robot_with_mimic_gripper("finger_joints: [finger_a_joint, finger_b_joint]").unwrap_err().to_string();
    assert!(error.contains("gripper.finger_joints[1]") && error.contains("mimics 'finger_a_joint'"), "{error}");
    let chained = common::SMALL_ROBOT.replace(
        "</robot>",
        r#"<link name="x"/><link name="y"/>
  <joint name="x_joint" type="revolute"><parent link="torso"/><child link="x"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/><mimic joint="left_j1"/></joint>
  <joint name="y_joint" type="revolute"><parent link="torso"/><child link="y"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/><mimic joint="x_joint"/></joint>
</robot>"#,
    );
    let error = urdf_error(&chained);
    assert!(error.contains("joint 'y_joint' mimic") && error.contains("mimics 'left_j1' in turn"), "{error}");
    let unknown = common::SMALL_ROBOT.replace(
        "</robot>",
        r#"<link name="x"/><joint name="x_joint" type="revolute"><parent link="torso"/><child link="x"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/><mimic joint="nope"/></joint></robot>"#,
    );
    assert!(urdf_error(&unknown).contains("joint 'nope' is not defined"));
}
