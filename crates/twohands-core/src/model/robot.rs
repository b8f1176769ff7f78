//! A dual-arm robot: the URDF model, and the two arms that the config names.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::config::{ArmConfig, FileSource, RobotConfig};
use super::gripper::{build_gripper, Gripper, GripperOfArm};
use super::layout::{ArmId, DualLayout};
use super::tree::{JointKind, Model};
use crate::math::Frame;
use crate::model::ArmChain;
use crate::{Error, Result};

/// The two arms every config must name, in this order.
pub const ARM_NAMES: [&str; 2] = ["left", "right"];

/// One arm: its serial chain, its gripper and its home.
#[derive(Clone, Debug)]
pub struct Arm {
    pub name: String,
    pub chain: ArmChain,
    pub base_link: String,
    /// The link the TCP is given in (the config's tcp_link, or its tip_link).
    pub tcp_link: String,
    /// The TCP in `tcp_link`'s frame: the config's tcp_offset (identity for a tcp_link).
    pub tcp_in_link: Frame,
    pub gripper_links: Vec<usize>,
    pub finger_joints: Vec<usize>,
    /// The gripper as grasp planning sees it (`None` without finger joints).
    pub gripper: Option<Gripper>,
    pub home: Vec<f64>,
    pub acceleration_limits: Option<Vec<f64>>,
}

#[derive(Clone, Debug)]
pub struct Robot {
    pub model: Model,
    pub config: RobotConfig,
    pub arms: [Arm; 2],
    /// Values of the joints that no arm moves, indexed like the full configuration: the config's
    /// `fixed_joints`, the fingers open, 0 for the rest.
    pub fixed_configuration: Vec<f64>,
    /// SHA-256 of the URDF text, the canonical config and the collision meshes' contents; keys
    /// every cache built from this robot.
    pub hash: String,
}

/// SHA-256 of what a robot's models are built from: the URDF text, the canonical config, and the
/// content of each collision mesh file the URDF names (once per file, in order of first use), so
/// that a mesh edited in place voids every cache. Visual meshes build no model and are left out.
fn robot_hash(model: &Model, urdf_text: &str, config: &RobotConfig) -> Result<String> {
    let mut hasher = Sha256::new();
    hasher.update(b"twohands-robot-v2\0");
    hasher.update(urdf_text.as_bytes());
    hasher.update(b"\0");
    hasher.update(config.to_yaml().as_bytes());
    let mut seen = std::collections::HashSet::new();
    for geometry in model.links.iter().flat_map(|link| &link.collision) {
        if let super::Shape::Mesh { path, .. } = &geometry.shape {
            if seen.insert(path) {
                let content = std::fs::read(path).map_err(|source| Error::Io { path: path.clone(), source })?;
                hasher.update(b"\0mesh\0");
                hasher.update((content.len() as u64).to_le_bytes());
                hasher.update(&content);
            }
        }
    }
    Ok(hasher.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

impl Robot {
    /// Loads a URDF file and a config file. The config's `urdf` key is used when `urdf` is `None`.
    pub fn from_files(urdf: Option<&Path>, config_path: &Path, package_dirs: &[PathBuf]) -> Result<Robot> {
        let config_text = std::fs::read_to_string(config_path).map_err(|source| Error::Io { path: config_path.to_path_buf(), source })?;
        let origin = config_path.display().to_string();
        let config = RobotConfig::from_yaml(&config_text, &origin)?;
        let urdf_path = match (urdf, &config.urdf) {
            (Some(p), _) => p.to_path_buf(),
            (None, Some(FileSource::Path(relative))) => config_path.parent().unwrap_or(Path::new(".")).join(relative),
            (None, Some(FileSource::Package(file))) => {
                let message = format!(
                    "names a file of the pip package '{}'; load the robot through Python (twohands.Robot.from_config), which finds it, or give the URDF path",
                    file.package
                );
                return Err(Error::Config { origin, field: "urdf".into(), message });
            }
            (None, None) => return Err(Error::Config { origin, field: "urdf".into(), message: "no URDF given and the config has no 'urdf' key".into() }),
        };
        Self::from_urdf_file_and_config(&urdf_path, config, &origin, package_dirs)
    }

    pub fn from_urdf_file_and_config(urdf_path: &Path, config: RobotConfig, config_origin: &str, package_dirs: &[PathBuf]) -> Result<Robot> {
        let text = std::fs::read_to_string(urdf_path).map_err(|source| Error::Io { path: urdf_path.to_path_buf(), source })?;
        let mut model = Model::from_urdf_file(urdf_path, package_dirs)?;
        model.urdf_path = Some(urdf_path.to_path_buf());
        Self::new(model, &text, config, config_origin)
    }

    /// Builds the robot from a parsed model; `urdf_text` only feeds the hash.
    pub fn new(model: Model, urdf_text: &str, config: RobotConfig, config_origin: &str) -> Result<Robot> {
        let config_error = |field: String, message: String| Error::Config { origin: config_origin.to_string(), field, message };
        let names: Vec<&str> = config.arms.keys().map(String::as_str).collect();
        if names != ["left", "right"] {
            return Err(config_error("arms".into(), format!("must name exactly the arms 'left' and 'right', got {names:?}")));
        }
        if let Some(collision) = &config.collision {
            for (field, value) in [("collision.max_error", collision.max_error), ("collision.gripper_max_error", collision.gripper_max_error)] {
                if let Some(value) = value.filter(|v| !(v.is_finite() && *v > 0.0 && *v <= 0.1)) {
                    return Err(config_error(field.into(), format!("must be a distance in metres in (0, 0.1], got {value}")));
                }
            }
        }
        let mut fixed_configuration = vec![0.0; model.nq()];
        for (name, value) in &config.fixed_joints {
            let field = format!("fixed_joints.{name}");
            let joint = model.joint_id(name).ok_or_else(|| config_error(field.clone(), format!("joint '{name}' is not in the URDF")))?;
            let j = &model.joints[joint];
            let q_index = j.q_index.ok_or_else(|| match j.mimic {
                Some(m) => {
                    config_error(field.clone(), format!("joint '{name}' mimics '{}' in the URDF, so it follows that joint's value", model.joints[m.joint].name))
                }
                None => config_error(field.clone(), format!("joint '{name}' is fixed in the URDF; only movable joints take a value")),
            })?;
            if !value.is_finite() || *value < j.limits.lower || *value > j.limits.upper {
                return Err(config_error(field, format!("{value} is outside the joint's limits [{}, {}]", j.limits.lower, j.limits.upper)));
            }
            fixed_configuration[q_index] = *value;
        }
        let left = build_arm(&model, "left", &config.arms["left"], &fixed_configuration, &config_error)?;
        let right = build_arm(&model, "right", &config.arms["right"], &fixed_configuration, &config_error)?;
        let shared: Vec<&String> = left.chain.joint_names.iter().filter(|n| right.chain.joint_names.contains(n)).collect();
        if !shared.is_empty() {
            return Err(config_error("arms".into(), format!("the two arm chains share joints {shared:?}; each joint may belong to one arm only")));
        }
        for arm in [&left, &right] {
            if let Some(name) = arm.chain.joint_names.iter().find(|n| config.fixed_joints.contains_key(*n)) {
                return Err(config_error(format!("fixed_joints.{name}"), format!("joint '{name}' belongs to the {} arm and cannot be fixed", arm.name)));
            }
        }
        // The jaws stand open: the widest the hands get, and how a plan moves them (it closes
        // them only on the object, whose place they then share).
        for arm in [&left, &right] {
            if let Some(gripper) = &arm.gripper {
                for (&joint, &value) in arm.finger_joints.iter().zip(&gripper.open) {
                    if let Some(index) = model.joints[joint].q_index {
                        fixed_configuration[index] = value;
                    }
                }
            }
        }
        let hash = robot_hash(&model, urdf_text, &config)?;
        Ok(Robot { model, config, arms: [left, right], fixed_configuration, hash })
    }

    /// Where each arm's joints sit in a dual configuration (left arm first).
    pub fn layout(&self) -> DualLayout {
        DualLayout::new(self.arms[0].chain.dof(), self.arms[1].chain.dof())
    }

    pub fn arm_by_id(&self, arm: ArmId) -> &Arm {
        &self.arms[arm.index()]
    }

    pub fn arm(&self, name: &str) -> Result<&Arm> {
        self.arms.iter().find(|a| a.name == name).ok_or_else(|| Error::Unknown {
            what: "arm",
            name: name.to_string(),
            hint: " (the arms are 'left' and 'right')".into(),
        })
    }

    /// The full configuration with both arms at the given joint values (or home).
    pub fn full_configuration(&self, left: Option<&[f64]>, right: Option<&[f64]>) -> Result<Vec<f64>> {
        let mut q = self.fixed_configuration.clone();
        for (arm, values) in self.arms.iter().zip([left, right]) {
            let values = values.unwrap_or(&arm.home);
            arm.chain.check_configuration(values)?;
            for (&index, &v) in arm.chain.model_q_indices.iter().zip(values) {
                q[index] = v;
            }
        }
        Ok(q)
    }
}

fn build_arm(model: &Model, name: &str, config: &ArmConfig, fixed_configuration: &[f64], config_error: &dyn Fn(String, String) -> Error) -> Result<Arm> {
    let field = |what: &str| format!("arms.{name}.{what}");
    let find_link = |what: &str, link: &str| model.link_id(link).ok_or_else(|| config_error(field(what), format!("link '{link}' is not in the URDF")));
    let base = find_link("base_link", &config.base_link)?;
    let (tip_name, tip_field, tcp_offset) = match (&config.tcp_link, &config.tip_link) {
        (Some(tcp), None) => {
            if config.tcp_offset.is_some() {
                return Err(config_error(field("tcp_offset"), "is only allowed with 'tip_link'; with 'tcp_link' the TCP is that link's origin".into()));
            }
            (tcp.clone(), "tcp_link", Frame::IDENTITY)
        }
        (None, Some(tip)) => {
            let offset = config.tcp_offset.clone().unwrap_or_default();
            crate::error::check_finite(&field("tcp_offset.xyz"), &offset.xyz).map_err(|e| config_error(field("tcp_offset.xyz"), e.to_string()))?;
            crate::error::check_finite(&field("tcp_offset.rpy"), &offset.rpy).map_err(|e| config_error(field("tcp_offset.rpy"), e.to_string()))?;
            (tip.clone(), "tip_link", Frame::from_xyz_rpy(offset.xyz, offset.rpy))
        }
        (Some(_), Some(_)) => return Err(config_error(field("tcp_link"), "give either 'tcp_link' or 'tip_link' (with 'tcp_offset'), not both".into())),
        (None, None) => return Err(config_error(field("tcp_link"), "missing: give 'tcp_link', or 'tip_link' with 'tcp_offset'".into())),
    };
    let tip = find_link(tip_field, &tip_name)?;
    let path = model.joint_path(base, tip).unwrap_or_default();
    if let Some(&mimic) = path.iter().find(|&&j| model.joints[j].mimic.is_some()) {
        return Err(config_error(
            field(tip_field),
            format!(
                "the chain from '{}' to '{tip_name}' holds joint '{}', which mimics another joint; an arm joint must be actuated",
                config.base_link, model.joints[mimic].name
            ),
        ));
    }
    let chain = ArmChain::new(model, base, tip, tcp_offset, fixed_configuration).ok_or_else(|| {
        config_error(
            field(tip_field),
            format!("link '{tip_name}' is not below base link '{}' in the URDF tree, so the arm chain does not connect", config.base_link),
        )
    })?;
    if chain.dof() == 0 {
        return Err(config_error(field(tip_field), format!("the chain from '{}' to '{tip_name}' has no movable joint", config.base_link)));
    }
    let n = chain.dof();
    let home = match &config.home {
        None => (0..n).map(|i| 0.0f64.clamp(chain.lower[i], chain.upper[i])).collect(),
        Some(home) => {
            if home.len() != n {
                return Err(config_error(field("home"), format!("has {} values, but the arm has {n} joints {:?}", home.len(), chain.joint_names)));
            }
            for (i, &v) in home.iter().enumerate() {
                if !v.is_finite() || v < chain.lower[i] || v > chain.upper[i] {
                    return Err(config_error(
                        format!("{}[{i}]", field("home")),
                        format!("{v} is outside the limits [{}, {}] of joint '{}'", chain.lower[i], chain.upper[i], chain.joint_names[i]),
                    ));
                }
            }
            home.clone()
        }
    };
    if let Some(acc) = &config.acceleration_limits {
        if acc.len() != n {
            return Err(config_error(field("acceleration_limits"), format!("has {} values, but the arm has {n} joints", acc.len())));
        }
        if let Some(i) = acc.iter().position(|a| !a.is_finite() || *a <= 0.0) {
            return Err(config_error(format!("{}[{i}]", field("acceleration_limits")), format!("must be positive and finite, got {}", acc[i])));
        }
    }
    let mut gripper_links = Vec::new();
    let mut finger_joints = Vec::new();
    if let Some(gripper) = &config.gripper {
        for (i, link) in gripper.links.iter().enumerate() {
            gripper_links.push(find_link(&format!("gripper.links[{i}]"), link)?);
        }
        for (i, joint_name) in gripper.finger_joints.iter().enumerate() {
            let f = field(&format!("gripper.finger_joints[{i}]"));
            let joint = model.joint_id(joint_name).ok_or_else(|| config_error(f.clone(), format!("joint '{joint_name}' is not in the URDF")))?;
            if !matches!(model.joints[joint].kind, JointKind::Prismatic | JointKind::Revolute) {
                return Err(config_error(
                    f,
                    format!("joint '{joint_name}' is {}, a finger joint must be prismatic or revolute", model.joints[joint].kind.name()),
                ));
            }
            if let Some(m) = model.joints[joint].mimic {
                let leader = &model.joints[m.joint].name;
                return Err(config_error(
                    f,
                    format!("joint '{joint_name}' mimics '{leader}' in the URDF: name '{leader}' only (the joints that mimic it follow)"),
                ));
            }
            finger_joints.push(joint);
        }
    }
    let of_arm = GripperOfArm { links: &gripper_links, finger_joints: &finger_joints, tip_link: tip, tcp_offset, reference: fixed_configuration };
    let gripper = build_gripper(model, config.gripper.as_ref(), &of_arm, &field("gripper"), config_error)?;
    Ok(Arm {
        name: name.to_string(),
        gripper,
        chain,
        base_link: config.base_link.clone(),
        tcp_link: tip_name,
        tcp_in_link: tcp_offset,
        gripper_links,
        finger_joints,
        home,
        acceleration_limits: config.acceleration_limits.clone(),
    })
}
