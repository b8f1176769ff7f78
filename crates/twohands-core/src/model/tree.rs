//! The kinematic tree of a URDF, validated and in topological order.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use super::geometry::{convert_geometry, Geometry, PackageResolver};
use crate::math::Frame;
use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

impl JointKind {
    pub fn is_movable(self) -> bool {
        self != JointKind::Fixed
    }

    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

/// A joint that follows another: value = multiplier · (the other's value) + offset (URDF `<mimic>`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mimic {
    /// Model index of the joint it follows, which is itself a configuration variable.
    pub joint: usize,
    pub multiplier: f64,
    pub offset: f64,
}

#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    pub parent_link: usize,
    pub child_link: usize,
    /// Pose of the joint frame in the parent link's frame.
    pub origin: Frame,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    pub limits: Limits,
    /// Index in the full configuration vector, for movable joints that mimic none.
    pub q_index: Option<usize>,
    /// Set for a movable joint that follows another; such a joint has no `q_index`.
    pub mimic: Option<Mimic>,
}

#[derive(Clone, Debug)]
pub struct Link {
    pub name: String,
    /// The joint whose child this link is; `None` for the root.
    pub parent_joint: Option<usize>,
    pub collision: Vec<Geometry>,
    pub visual: Vec<Geometry>,
}

/// A validated kinematic tree. Joints are stored parent before child, so one
/// forward pass computes every link pose.
#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
    pub root_link: usize,
    /// Movable joints that mimic none (the configuration variables), in configuration-vector order.
    pub movable_joints: Vec<usize>,
    pub urdf_path: Option<PathBuf>,
    link_index: HashMap<String, usize>,
    joint_index: HashMap<String, usize>,
}

impl Model {
    pub fn from_urdf_file(path: &Path, package_dirs: &[PathBuf]) -> Result<Model> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
        let dir = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
        let dir = dir.map(|d| d.canonicalize().unwrap_or_else(|_| d.to_path_buf()));
        let mut model = Self::from_urdf_str(&text, dir.as_deref(), package_dirs, &path.display().to_string())?;
        model.urdf_path = Some(path.to_path_buf());
        Ok(model)
    }

    /// `urdf_dir` anchors relative mesh paths and the package search; `origin` names the source in errors.
    pub fn from_urdf_str(text: &str, urdf_dir: Option<&Path>, package_dirs: &[PathBuf], origin: &str) -> Result<Model> {
        let urdf_error = |message: String| Error::Urdf { origin: origin.to_string(), message };
        let parsed = urdf_rs::read_from_string(text).map_err(|e| urdf_error(e.to_string()))?;
        let resolver = PackageResolver::for_urdf(urdf_dir, package_dirs);

        let mut link_index = HashMap::new();
        let mut links = Vec::with_capacity(parsed.links.len());
        for urdf_link in &parsed.links {
            if link_index.insert(urdf_link.name.clone(), links.len()).is_some() {
                return Err(urdf_error(format!("link '{}' is defined twice", urdf_link.name)));
            }
            let mut collision = Vec::new();
            for (i, c) in urdf_link.collision.iter().enumerate() {
                collision.push(convert_geometry(&urdf_link.name, "collision", i, &c.name, &c.origin, &c.geometry, &resolver, urdf_dir, origin)?);
            }
            let mut visual = Vec::new();
            for (i, v) in urdf_link.visual.iter().enumerate() {
                visual.push(convert_geometry(&urdf_link.name, "visual", i, &v.name, &v.origin, &v.geometry, &resolver, urdf_dir, origin)?);
            }
            links.push(Link { name: urdf_link.name.clone(), parent_joint: None, collision, visual });
        }
        if links.is_empty() {
            return Err(urdf_error("the robot has no <link>".into()));
        }

        // Joints in file order first; sorted topologically below.
        let mut joints = Vec::with_capacity(parsed.joints.len());
        // (leader name, multiplier, offset) per joint, resolved to indices once the joints are sorted.
        let mut mimic_of: HashMap<String, (String, f64, f64)> = HashMap::new();
        let mut seen_joint_names = HashMap::new();
        for j in &parsed.joints {
            if seen_joint_names.insert(j.name.clone(), ()).is_some() {
                return Err(urdf_error(format!("joint '{}' is defined twice", j.name)));
            }
            let field = |what: &str| format!("joint '{}' {what}", j.name);
            let kind = match j.joint_type {
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                ref other => {
                    return Err(urdf_error(format!(
                        "{}: joint type '{}' is not supported (supported: revolute, continuous, prismatic, fixed)",
                        field("type"),
                        format!("{other:?}").to_lowercase()
                    )))
                }
            };
            let find_link =
                |role: &str, name: &str| link_index.get(name).copied().ok_or_else(|| urdf_error(format!("{}: link '{name}' is not defined", field(role))));
            let parent_link = find_link("parent", &j.parent.link)?;
            let child_link = find_link("child", &j.child.link)?;
            if parent_link == child_link {
                return Err(urdf_error(format!("{}: link '{}' is its own parent (a cycle)", field("child"), j.child.link)));
            }
            for (what, values) in [("origin xyz", &j.origin.xyz.0), ("origin rpy", &j.origin.rpy.0), ("axis xyz", &j.axis.xyz.0)] {
                crate::error::check_finite(&field(what), values).map_err(|e| urdf_error(e.to_string()))?;
            }
            let axis = Vector3::from(j.axis.xyz.0);
            if kind.is_movable() && axis.norm() < 1e-9 {
                return Err(urdf_error(format!("{}: must be a non-zero vector, got {:?}", field("axis xyz"), j.axis.xyz.0)));
            }
            let axis = if axis.norm() > 0.0 { axis.normalize() } else { Vector3::x() };
            let l = &j.limit;
            for (what, v) in [("limit lower", l.lower), ("limit upper", l.upper), ("limit velocity", l.velocity), ("limit effort", l.effort)] {
                if v.is_nan() {
                    return Err(urdf_error(format!("{}: must be a number, got NaN", field(what))));
                }
            }
            let limits = match kind {
                JointKind::Continuous => Limits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: l.velocity, effort: l.effort },
                JointKind::Fixed => Limits { lower: 0.0, upper: 0.0, velocity: 0.0, effort: 0.0 },
                _ => {
                    if l.lower > l.upper {
                        return Err(urdf_error(format!("{}: lower {} is greater than upper {}", field("limit"), l.lower, l.upper)));
                    }
                    if l.velocity < 0.0 || l.effort < 0.0 {
                        return Err(urdf_error(format!(
                            "{}: velocity and effort must be non-negative, got velocity {} effort {}",
                            field("limit"),
                            l.velocity,
                            l.effort
                        )));
                    }
                    Limits { lower: l.lower, upper: l.upper, velocity: l.velocity, effort: l.effort }
                }
            };
            if let Some(previous) = links[child_link].parent_joint {
                let previous: &Joint = &joints[previous];
                return Err(urdf_error(format!(
                    "link '{}' has two parent joints, '{}' and '{}' (the URDF must be a tree)",
                    j.child.link, previous.name, j.name
                )));
            }
            if let (Some(m), true) = (&j.mimic, kind.is_movable()) {
                let multiplier = m.multiplier.unwrap_or(1.0);
                let offset = m.offset.unwrap_or(0.0);
                if !(multiplier.is_finite() && offset.is_finite()) {
                    return Err(urdf_error(format!("{}: multiplier and offset must be finite, got {multiplier} and {offset}", field("mimic"))));
                }
                mimic_of.insert(j.name.clone(), (m.joint.clone(), multiplier, offset));
            }
            links[child_link].parent_joint = Some(joints.len());
            joints.push(Joint {
                name: j.name.clone(),
                kind,
                parent_link,
                child_link,
                origin: Frame::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0),
                axis,
                limits,
                q_index: None,
                mimic: None,
            });
        }

        let roots: Vec<usize> = (0..links.len()).filter(|&i| links[i].parent_joint.is_none()).collect();
        let root_link = match roots.as_slice() {
            [root] => *root,
            [] => return Err(urdf_error("no root link: every link has a parent joint, so the joints form a cycle".into())),
            many => {
                let names: Vec<&str> = many.iter().map(|&i| links[i].name.as_str()).collect();
                return Err(urdf_error(format!("{} root links ({}): every link but one must be the child of a joint", many.len(), names.join(", "))));
            }
        };

        // Breadth-first from the root: parents come before children.
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
        for (ji, j) in joints.iter().enumerate() {
            children[j.parent_link].push(ji);
        }
        let mut order = Vec::with_capacity(joints.len());
        let mut frontier = vec![root_link];
        while let Some(link) = frontier.pop() {
            for &ji in children[link].iter().rev() {
                order.push(ji);
                frontier.push(joints[ji].child_link);
            }
        }
        if order.len() != joints.len() {
            let reached: std::collections::HashSet<usize> = order.iter().copied().collect();
            let stray = (0..joints.len()).find(|i| !reached.contains(i)).unwrap();
            return Err(urdf_error(format!(
                "joint '{}' is part of a cycle: it cannot be reached from the root link '{}'",
                joints[stray].name, links[root_link].name
            )));
        }
        let mut new_index = vec![0; joints.len()];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new;
        }
        let mut sorted: Vec<Joint> = order.iter().map(|&old| joints[old].clone()).collect();
        for link in &mut links {
            link.parent_joint = link.parent_joint.map(|old| new_index[old]);
        }
        let joint_index: HashMap<String, usize> = sorted.iter().enumerate().map(|(i, j)| (j.name.clone(), i)).collect();
        for joint in sorted.iter_mut() {
            let Some((leader, multiplier, offset)) = mimic_of.get(&joint.name) else { continue };
            let field = format!("joint '{}' mimic", joint.name);
            let &leader_index = joint_index.get(leader).ok_or_else(|| urdf_error(format!("{field}: joint '{leader}' is not defined")))?;
            let leader_joint = &joints[order[leader_index]];
            if !leader_joint.kind.is_movable() {
                return Err(urdf_error(format!("{field}: joint '{leader}' is fixed, so there is nothing to follow")));
            }
            if let Some((next, _, _)) = mimic_of.get(leader) {
                return Err(urdf_error(format!("{field}: joint '{leader}' mimics '{next}' in turn; name '{next}' (with the product of the multipliers)")));
            }
            joint.mimic = Some(Mimic { joint: leader_index, multiplier: *multiplier, offset: *offset });
        }
        let mut movable_joints = Vec::new();
        for (ji, joint) in sorted.iter_mut().enumerate() {
            if joint.kind.is_movable() && joint.mimic.is_none() {
                joint.q_index = Some(movable_joints.len());
                movable_joints.push(ji);
            }
        }
        Ok(Model { name: parsed.name, links, joints: sorted, root_link, movable_joints, urdf_path: None, link_index, joint_index })
    }

    pub fn nq(&self) -> usize {
        self.movable_joints.len()
    }

    pub fn link_id(&self, name: &str) -> Option<usize> {
        self.link_index.get(name).copied()
    }

    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.joint_index.get(name).copied()
    }

    /// Joints from `ancestor` down to `link`, in order, or `None` if `ancestor` is not above `link`.
    pub fn joint_path(&self, ancestor: usize, link: usize) -> Option<Vec<usize>> {
        let mut path = Vec::new();
        let mut current = link;
        while current != ancestor {
            let joint = self.links[current].parent_joint?;
            path.push(joint);
            current = self.joints[joint].parent_link;
        }
        path.reverse();
        Some(path)
    }

    /// The value of joint `joint` in the full configuration `q`: its own entry, the mimic rule
    /// applied to the joint it follows, or 0 for a fixed joint.
    pub fn joint_value(&self, joint: usize, q: &[f64]) -> f64 {
        let j = &self.joints[joint];
        match (j.q_index, j.mimic) {
            (Some(index), _) => q[index],
            (None, Some(m)) => m.multiplier * self.joints[m.joint].q_index.map_or(0.0, |i| q[i]) + m.offset,
            (None, None) => 0.0,
        }
    }

    /// The motion of a joint at position `q`, as a transform in the joint frame.
    pub fn joint_motion(&self, joint: usize, q: f64) -> Frame {
        let j = &self.joints[joint];
        match j.kind {
            JointKind::Fixed => Frame::IDENTITY,
            JointKind::Prismatic => Frame::new(nalgebra::Matrix3::identity(), j.axis * q),
            JointKind::Revolute | JointKind::Continuous => {
                let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(j.axis), q);
                Frame::new(r.into_inner(), Vector3::zeros())
            }
        }
    }

    /// World pose (root frame) of every link for a full configuration `q` (length `nq`).
    pub fn link_poses(&self, q: &[f64], out: &mut Vec<Frame>) -> Result<()> {
        if q.len() != self.nq() {
            return Err(Error::shape("q", format!("{} values (one per movable joint)", self.nq()), q.len().to_string()));
        }
        crate::error::check_finite("q", q)?;
        out.clear();
        out.resize(self.links.len(), Frame::IDENTITY);
        for (ji, j) in self.joints.iter().enumerate() {
            let value = self.joint_value(ji, q);
            out[j.child_link] = out[j.parent_link].compose(&j.origin).compose(&self.joint_motion(ji, value));
        }
        Ok(())
    }
}
