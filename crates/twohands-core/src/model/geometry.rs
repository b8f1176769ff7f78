//! Collision and visual geometry attached to links.

use std::path::{Path, PathBuf};

use crate::math::Frame;
use crate::{Error, Result};

#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Box {
        size: [f64; 3],
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// A mesh file, already resolved to an absolute path that exists.
    Mesh {
        path: PathBuf,
        scale: [f64; 3],
    },
}

/// A shape placed in its link's frame.
#[derive(Clone, Debug)]
pub struct Geometry {
    pub name: Option<String>,
    pub origin: Frame,
    pub shape: Shape,
}

/// Where `package://name/...` references are looked up.
#[derive(Clone, Debug, Default)]
pub struct PackageResolver {
    /// Directories searched, in order: each may be the package itself or hold it.
    pub search_dirs: Vec<PathBuf>,
}

impl PackageResolver {
    /// The URDF's own folder and its ancestors, then `ROS_PACKAGE_PATH`, so that
    /// the usual layouts (`pkg/urdf/robot.urdf` with `pkg/meshes/`) work without set-up.
    pub fn for_urdf(urdf_dir: Option<&Path>, extra: &[PathBuf]) -> Self {
        let mut search_dirs: Vec<PathBuf> = extra.to_vec();
        if let Some(dir) = urdf_dir {
            search_dirs.extend(dir.ancestors().map(Path::to_path_buf));
        }
        if let Ok(paths) = std::env::var("ROS_PACKAGE_PATH") {
            search_dirs.extend(std::env::split_paths(&paths));
        }
        Self { search_dirs }
    }

    pub fn resolve(&self, reference: &str, urdf_dir: Option<&Path>) -> Option<PathBuf> {
        if let Some(rest) = reference.strip_prefix("package://") {
            let (package, relative) = rest.split_once('/')?;
            for dir in &self.search_dirs {
                let as_package = dir.file_name().is_some_and(|n| n == package);
                let candidates = [as_package.then(|| dir.join(relative)), Some(dir.join(package).join(relative))];
                if let Some(found) = candidates.into_iter().flatten().find(|p| p.is_file()) {
                    return Some(found);
                }
            }
            None
        } else {
            let path = reference.strip_prefix("file://").unwrap_or(reference);
            let path = Path::new(path);
            let path = if path.is_absolute() { path.to_path_buf() } else { urdf_dir.map(|d| d.join(path)).unwrap_or_else(|| path.to_path_buf()) };
            path.is_file().then_some(path)
        }
    }
}

/// A mesh scale: each factor finite and nonzero. A negative factor mirrors the mesh (URDFs often
/// give the right arm the left arm's meshes so); a zero one would flatten it.
pub fn check_mesh_scale(field: &str, scale: [f64; 3]) -> Result<()> {
    for (axis, v) in ["x", "y", "z"].iter().zip(scale) {
        if !(v.is_finite() && v != 0.0) {
            return Err(Error::invalid(format!("{field} {axis}"), format!("must be nonzero and finite, got {v}")));
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)] // one URDF geometry element's fields, named at the call
pub(crate) fn convert_geometry(
    link: &str,
    kind: &str,
    index: usize,
    name: &Option<String>,
    origin: &urdf_rs::Pose,
    geometry: &urdf_rs::Geometry,
    resolver: &PackageResolver,
    urdf_dir: Option<&Path>,
    origin_label: &str,
) -> Result<Geometry> {
    let field = format!("link '{link}' {kind}[{index}]");
    let bad = |message: String| Error::Urdf { origin: origin_label.to_string(), message: format!("{field}: {message}") };
    let positive = |what: &str, v: f64| -> Result<()> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(bad(format!("{what} must be positive and finite, got {v}")))
        }
    };
    crate::error::check_finite(&format!("{field} origin xyz"), &origin.xyz.0).map_err(|e| bad(e.to_string()))?;
    crate::error::check_finite(&format!("{field} origin rpy"), &origin.rpy.0).map_err(|e| bad(e.to_string()))?;
    let shape = match geometry {
        urdf_rs::Geometry::Box { size } => {
            for (axis, v) in ["x", "y", "z"].iter().zip(size.0) {
                positive(&format!("box size {axis}"), v)?;
            }
            Shape::Box { size: size.0 }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            positive("cylinder radius", *radius)?;
            positive("cylinder length", *length)?;
            Shape::Cylinder { radius: *radius, length: *length }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            positive("capsule radius", *radius)?;
            positive("capsule length", *length)?;
            Shape::Capsule { radius: *radius, length: *length }
        }
        urdf_rs::Geometry::Sphere { radius } => {
            positive("sphere radius", *radius)?;
            Shape::Sphere { radius: *radius }
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.as_ref().map(|s| s.0).unwrap_or([1.0; 3]);
            check_mesh_scale("mesh scale", scale).map_err(|e| bad(e.to_string()))?;
            let path = resolver.resolve(filename, urdf_dir).ok_or_else(|| {
                bad(format!(
                    "mesh '{filename}' not found (looked relative to the URDF and for package:// in {} folders: the URDF's folder and its parents, ROS_PACKAGE_PATH and the given package_dirs)",
                    resolver.search_dirs.len()
                ))
            })?;
            Shape::Mesh { path, scale }
        }
    };
    Ok(Geometry { name: name.clone(), origin: Frame::from_xyz_rpy(origin.xyz.0, origin.rpy.0), shape })
}
