//! The robot config: which links of the URDF make up the two arms and their grippers.
//! The format is documented in docs/robot-config.md.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    #[serde(default)]
    pub name: Option<String>,
    /// The URDF, used when no URDF is given explicitly.
    #[serde(default)]
    pub urdf: Option<FileSource>,
    /// An SRDF whose disabled collision pairs join the allowed-collision matrix.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub srdf: Option<FileSource>,
    pub arms: BTreeMap<String, ArmConfig>,
    /// Positions of joints that belong to neither arm (a torso lift, a head), default 0.
    #[serde(default)]
    pub fixed_joints: BTreeMap<String, f64>,
    /// The collision model's defaults for this robot (a checker's own settings override them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collision: Option<CollisionConfig>,
}

/// Sphere-model accuracy for one robot: how far its spheres may reach beyond the geometry.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CollisionConfig {
    /// Arm links, in metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_error: Option<f64>,
    /// Gripper links, in metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper_max_error: Option<f64>,
}

/// A file a config names: a path relative to the config file, or a file that a pip package
/// installs (found by the Python package, which reads the installed distribution's file list).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum FileSource {
    Path(String),
    Package(PackageFile),
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PackageFile {
    /// The distribution's name, as pip installs it (`example-robot-data`).
    pub package: String,
    /// The end of the installed file's path (`robots/baxter_description/urdf/baxter.urdf`).
    pub path: String,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    pub base_link: String,
    /// The TCP as a link of the URDF...
    #[serde(default)]
    pub tcp_link: Option<String>,
    /// ...or the last link of the arm, with `tcp_offset` from it to the TCP.
    #[serde(default)]
    pub tip_link: Option<String>,
    #[serde(default)]
    pub tcp_offset: Option<PoseConfig>,
    #[serde(default)]
    pub gripper: Option<GripperConfig>,
    #[serde(default)]
    pub home: Option<Vec<f64>>,
    #[serde(default)]
    pub acceleration_limits: Option<Vec<f64>>,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct PoseConfig {
    #[serde(default)]
    pub xyz: [f64; 3],
    #[serde(default)]
    pub rpy: [f64; 3],
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct GripperConfig {
    #[serde(default)]
    pub links: Vec<String>,
    #[serde(default)]
    pub finger_joints: Vec<String>,
    /// The widest opening between the jaws [m]; derived from prismatic finger limits when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_opening: Option<f64>,
    /// The gap between the finger pads with the jaws closed [m]; measured from the fingers'
    /// primitive geometry when absent (0 where the fingers are meshes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed_width: Option<f64>,
    /// How far behind the TCP the palm sits along the approach axis [m]; derived from the palm's
    /// primitive geometry when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub palm_depth: Option<f64>,
    /// Finger joint values with the jaws open and closed; default: the limits far from and near 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub open: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed: Option<Vec<f64>>,
}

impl RobotConfig {
    pub fn from_yaml(text: &str, origin: &str) -> Result<RobotConfig> {
        serde_yaml::from_str(text).map_err(|e| {
            let location = e.location().map(|l| format!(" (line {}, column {})", l.line(), l.column())).unwrap_or_default();
            // serde_yaml prefixes the path of the offending key ("arms.left: unknown field ...").
            let message = e.to_string();
            let (field, message) = match message.split_once(": ") {
                Some((path, rest)) if !path.contains(' ') => (path.to_string(), rest.to_string()),
                _ => ("<document>".to_string(), message),
            };
            Error::Config { origin: origin.to_string(), field, message: format!("{message}{location}") }
        })
    }

    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(self).expect("a RobotConfig always serializes")
    }
}
