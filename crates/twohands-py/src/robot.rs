//! `Robot` and `Arm` handles over the core's immutable robot model.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use twohands_core::kinematics::{self, ChainData};
use twohands_core::model::ArmChain;
use twohands_core::model::{Robot, RobotConfig};
use twohands_core::Error;

use crate::arrays::{frame_array, matrix, vector};
use crate::errors::{detached, guarded, to_py};
use twohands_py_boundary::boundary;

#[pyclass(name = "Robot", module = "twohands._core", frozen)]
pub struct PyRobot {
    pub inner: Arc<Robot>,
}

#[boundary]
#[pymethods]
impl PyRobot {
    /// Loads `urdf_path` with a config given as YAML text; `config_origin` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (urdf_path, config_yaml, config_origin, package_dirs = Vec::new()))]
    fn load(py: Python<'_>, urdf_path: PathBuf, config_yaml: String, config_origin: String, package_dirs: Vec<PathBuf>) -> PyResult<Self> {
        let robot = detached(py, move || {
            let config = RobotConfig::from_yaml(&config_yaml, &config_origin)?;
            Robot::from_urdf_file_and_config(&urdf_path, config, &config_origin, &package_dirs)
        })?;
        Ok(Self { inner: Arc::new(robot) })
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.model.name.clone()
    }

    #[getter]
    fn hash(&self) -> String {
        self.inner.hash.clone()
    }

    #[getter]
    fn urdf_path(&self) -> Option<PathBuf> {
        self.inner.model.urdf_path.clone()
    }

    #[getter]
    fn config_yaml(&self) -> String {
        self.inner.config.to_yaml()
    }

    /// The config's collision defaults: (max_error, gripper_max_error), each None where unset.
    #[getter]
    fn collision_defaults(&self) -> (Option<f64>, Option<f64>) {
        let collision = self.inner.config.collision.unwrap_or(twohands_core::model::CollisionConfig { max_error: None, gripper_max_error: None });
        (collision.max_error, collision.gripper_max_error)
    }

    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.inner.model.links.iter().map(|l| l.name.clone()).collect()
    }

    /// Movable joints, in the order of the full configuration vector.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        let model = &self.inner.model;
        model.movable_joints.iter().map(|&j| model.joints[j].name.clone()).collect()
    }

    #[getter]
    fn fixed_configuration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.fixed_configuration.clone().into_pyarray(py)
    }

    fn arm(&self, name: &str) -> PyResult<PyArm> {
        let index = guarded(|| self.inner.arm(name).map(|_| ())).map(|_| self.inner.arms.iter().position(|a| a.name == name).expect("found above"))?;
        Ok(PyArm { robot: self.inner.clone(), index })
    }

    /// World pose of every link (L, 4, 4), in `link_names` order, for a full configuration.
    fn link_poses<'py>(&self, py: Python<'py>, q: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let model = &self.inner.model;
        let q = vector(&q, "q", model.nq())?;
        let mut frames = Vec::new();
        guarded(|| model.link_poses(q, &mut frames))?;
        let mut out = Array3::zeros((frames.len(), 4, 4));
        let flat = out.as_slice_mut().expect("contiguous");
        for (i, f) in frames.iter().enumerate() {
            f.to_matrix_row_major(&mut flat[i * 16..(i + 1) * 16]);
        }
        Ok(out.into_pyarray(py))
    }

    /// Link collision or visual geometry (`kind`), each shape with its origin in the link frame.
    fn link_geometry(&self, py: Python<'_>, link: &str, kind: &str) -> PyResult<Vec<PyLinkGeometry>> {
        use twohands_core::model::Shape;
        let model = &self.inner.model;
        let id = model.link_id(link).ok_or_else(|| pyo3::exceptions::PyValueError::new_err(format!("link: unknown link '{link}'")))?;
        let geometries = match kind {
            "collision" => &model.links[id].collision,
            "visual" => &model.links[id].visual,
            other => return Err(pyo3::exceptions::PyValueError::new_err(format!("kind: expected 'collision' or 'visual', got '{other}'"))),
        };
        Ok(geometries
            .iter()
            .map(|g| {
                let mut geometry =
                    PyLinkGeometry { kind: "", origin: frame_array(py, &g.origin).unbind(), size: None, radius: None, length: None, path: None, scale: None };
                match &g.shape {
                    Shape::Box { size } => (geometry.kind, geometry.size) = ("box", Some(*size)),
                    Shape::Cylinder { radius, length } => (geometry.kind, geometry.radius, geometry.length) = ("cylinder", Some(*radius), Some(*length)),
                    Shape::Capsule { radius, length } => (geometry.kind, geometry.radius, geometry.length) = ("capsule", Some(*radius), Some(*length)),
                    Shape::Sphere { radius } => (geometry.kind, geometry.radius) = ("sphere", Some(*radius)),
                    Shape::Mesh { path, scale } => (geometry.kind, geometry.path, geometry.scale) = ("mesh", Some(path.clone()), Some(*scale)),
                }
                geometry
            })
            .collect())
    }
}

/// One shape of a link (`Robot.link_geometry`): its type, its origin in the link frame, and the
/// fields of that type (the others are None).
#[pyclass(name = "LinkGeometry", module = "twohands._core", frozen, get_all)]
pub struct PyLinkGeometry {
    /// "box", "cylinder", "capsule", "sphere" or "mesh".
    #[pyo3(name = "type")]
    kind: &'static str,
    /// The shape's pose in the link frame (4x4).
    origin: Py<PyArray2<f64>>,
    /// A box's full sizes along x, y, z.
    size: Option<[f64; 3]>,
    /// A cylinder's, capsule's or sphere's radius.
    radius: Option<f64>,
    /// A cylinder's or capsule's length along z.
    length: Option<f64>,
    /// A mesh's file, resolved.
    path: Option<PathBuf>,
    /// A mesh's scale per axis.
    scale: Option<[f64; 3]>,
}

#[boundary]
#[pymethods]
impl PyLinkGeometry {
    fn __repr__(&self) -> String {
        let fields = [
            self.size.map(|v| format!("size={v:?}")),
            self.radius.map(|v| format!("radius={v}")),
            self.length.map(|v| format!("length={v}")),
            self.path.as_ref().map(|v| format!("path='{}'", v.display())),
            self.scale.map(|v| format!("scale={v:?}")),
        ];
        let fields: Vec<String> = fields.into_iter().flatten().collect();
        format!("LinkGeometry(type='{}', {})", self.kind, fields.join(", "))
    }
}

/// One arm of a robot: kinematics on its own joint vector.
#[pyclass(name = "Arm", module = "twohands._core", frozen)]
pub struct PyArm {
    robot: Arc<Robot>,
    index: usize,
}

impl PyArm {
    fn chain(&self) -> &ArmChain {
        &self.robot.arms[self.index].chain
    }
}

#[boundary]
#[pymethods]
impl PyArm {
    #[getter]
    fn name(&self) -> String {
        self.robot.arms[self.index].name.clone()
    }

    #[getter]
    fn dof(&self) -> usize {
        self.chain().dof()
    }

    /// Static facts about the arm: names, limits, home, links.
    fn info(&self, py: Python<'_>) -> PyArmInfo {
        let arm = &self.robot.arms[self.index];
        let chain = &arm.chain;
        let model = &self.robot.model;
        let array = |values: &Vec<f64>| values.clone().into_pyarray(py).unbind();
        PyArmInfo {
            joint_names: chain.joint_names.clone(),
            lower: array(&chain.lower),
            upper: array(&chain.upper),
            velocity_limits: array(&chain.velocity),
            effort_limits: array(&chain.effort),
            acceleration_limits: arm.acceleration_limits.as_ref().map(array),
            home: array(&arm.home),
            base_link: arm.base_link.clone(),
            tcp_link: arm.tcp_link.clone(),
            base_pose: frame_array(py, &chain.base_pose).unbind(),
            link_names: chain.links.iter().map(|l| l.name.clone()).collect(),
            gripper_links: arm.gripper_links.iter().map(|&l| model.links[l].name.clone()).collect(),
            finger_joints: arm.finger_joints.iter().map(|&j| model.joints[j].name.clone()).collect(),
            model_q_indices: chain.model_q_indices.clone(),
            gripper: arm.gripper.as_ref().map(|gripper| PyGripperInfo {
                closed: gripper.closed.clone(),
                open: gripper.open.clone(),
                max_opening: gripper.max_opening,
                closed_width: gripper.closed_width,
                palm_depth: gripper.palm_depth,
            }),
        }
    }

    /// The finger joint values (one per finger joint) that put the pads `width` apart.
    fn finger_values(&self, width: f64) -> PyResult<Vec<f64>> {
        let arm = &self.robot.arms[self.index];
        let gripper = arm.gripper.as_ref().ok_or_else(|| {
            to_py(Error::invalid(format!("arms.{}.gripper", arm.name), "the arm has no gripper (links and finger_joints) in the robot config"))
        })?;
        if !width.is_finite() || width < 0.0 {
            return Err(to_py(Error::invalid("width", format!("must be non-negative and finite, got {width}"))));
        }
        Ok(gripper.finger_values(width))
    }

    fn fk<'py>(&self, py: Python<'py>, q: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let chain = self.chain();
        let q = vector(&q, "q", chain.dof())?;
        let tcp = guarded(|| {
            chain.check_configuration(q)?;
            let mut data = ChainData::new(chain);
            kinematics::forward_kinematics(chain, &mut data, q);
            Ok(data.tcp)
        })?;
        Ok(frame_array(py, &tcp))
    }

    fn jacobian<'py>(&self, py: Python<'py>, q: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let chain = self.chain();
        let q = vector(&q, "q", chain.dof())?;
        let columns = guarded(|| {
            chain.check_configuration(q)?;
            let mut data = ChainData::new(chain);
            kinematics::forward_kinematics(chain, &mut data, q);
            kinematics::jacobian(chain, &mut data);
            Ok(data.jacobian)
        })?;
        Ok(Array2::from_shape_fn((6, chain.dof()), |(r, c)| columns[c][r]).into_pyarray(py))
    }

    fn manipulability(&self, q: PyReadonlyArray1<'_, f64>) -> PyResult<f64> {
        let chain = self.chain();
        let q = vector(&q, "q", chain.dof())?;
        guarded(|| {
            chain.check_configuration(q)?;
            let mut data = ChainData::new(chain);
            Ok(kinematics::manipulability(chain, &mut data, q))
        })
    }

    /// World poses (L, 4, 4) of the links this arm carries, base first.
    fn link_poses<'py>(&self, py: Python<'py>, q: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let chain = self.chain();
        let q = vector(&q, "q", chain.dof())?;
        let frames = guarded(|| {
            chain.check_configuration(q)?;
            let mut data = ChainData::new(chain);
            kinematics::forward_kinematics(chain, &mut data, q);
            Ok(chain.links.iter().map(|l| chain.link_pose(&data, l)).collect::<Vec<_>>())
        })?;
        let mut out = Array3::zeros((frames.len(), 4, 4));
        let flat = out.as_slice_mut().expect("contiguous");
        for (i, f) in frames.iter().enumerate() {
            f.to_matrix_row_major(&mut flat[i * 16..(i + 1) * 16]);
        }
        Ok(out.into_pyarray(py))
    }

    #[pyo3(signature = (configurations, threads = 0))]
    fn fk_batch<'py>(&self, py: Python<'py>, configurations: PyReadonlyArray2<'py, f64>, threads: i128) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let threads = crate::counts::threads(threads)?;
        let chain = self.chain();
        let (q, rows) = matrix(&configurations, "configurations", chain.dof())?;
        let out = PyArray3::<f64>::zeros(py, [rows, 4, 4], false);
        {
            let mut write = out.readwrite();
            let poses = write.as_slice_mut().expect("fresh arrays are contiguous");
            detached(py, || kinematics::fk_batch(chain, q, poses, threads))?;
        }
        Ok(out)
    }

    #[pyo3(signature = (configurations, threads = 0))]
    fn jacobian_batch<'py>(&self, py: Python<'py>, configurations: PyReadonlyArray2<'py, f64>, threads: i128) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let threads = crate::counts::threads(threads)?;
        let chain = self.chain();
        let (q, rows) = matrix(&configurations, "configurations", chain.dof())?;
        let out = PyArray3::<f64>::zeros(py, [rows, 6, chain.dof()], false);
        {
            let mut write = out.readwrite();
            let jacobians = write.as_slice_mut().expect("fresh arrays are contiguous");
            detached(py, || kinematics::jacobian_batch(chain, q, jacobians, threads))?;
        }
        Ok(out)
    }

    #[pyo3(signature = (configurations, threads = 0))]
    fn manipulability_batch<'py>(&self, py: Python<'py>, configurations: PyReadonlyArray2<'py, f64>, threads: i128) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let threads = crate::counts::threads(threads)?;
        let chain = self.chain();
        let (q, rows) = matrix(&configurations, "configurations", chain.dof())?;
        let out = PyArray1::<f64>::zeros(py, [rows], false);
        {
            let mut write = out.readwrite();
            let values = write.as_slice_mut().expect("fresh arrays are contiguous");
            detached(py, || kinematics::manipulability_batch(chain, q, values, threads))?;
        }
        Ok(out)
    }
}

/// Static facts about one arm (`Arm.info`), which the Python `Arm` keeps as attributes.
#[pyclass(name = "ArmInfo", module = "twohands._core", frozen, get_all)]
pub struct PyArmInfo {
    /// The arm's joints, in the order of its joint vectors.
    joint_names: Vec<String>,
    lower: Py<PyArray1<f64>>,
    upper: Py<PyArray1<f64>>,
    velocity_limits: Py<PyArray1<f64>>,
    effort_limits: Py<PyArray1<f64>>,
    /// From the robot config; None where it gives none.
    acceleration_limits: Option<Py<PyArray1<f64>>>,
    home: Py<PyArray1<f64>>,
    base_link: String,
    tcp_link: String,
    /// The base link's pose in the world (4x4).
    base_pose: Py<PyArray2<f64>>,
    /// The links the arm carries, base first.
    link_names: Vec<String>,
    gripper_links: Vec<String>,
    finger_joints: Vec<String>,
    /// Where the arm's joints sit in the robot's full configuration.
    model_q_indices: Vec<usize>,
    /// None where the config gives the arm no gripper.
    gripper: Option<PyGripperInfo>,
}

/// An arm's parallel-jaw gripper as the planner sees it (`ArmInfo.gripper`).
#[pyclass(name = "GripperInfo", module = "twohands._core", frozen, get_all)]
#[derive(Clone)]
pub struct PyGripperInfo {
    /// Finger joint values with the jaws closed and fully open.
    closed: Vec<f64>,
    open: Vec<f64>,
    /// The gap between the pads fully open [m]; None where the config must give it.
    max_opening: Option<f64>,
    /// The gap between the pads closed [m].
    closed_width: f64,
    /// TCP to palm along the approach axis [m]; None where the config must give it.
    palm_depth: Option<f64>,
}

#[boundary]
#[pymethods]
impl PyGripperInfo {
    fn __repr__(&self) -> String {
        let metres = |value: Option<f64>| value.map_or("None".to_string(), |v| format!("{v:.4}"));
        format!("GripperInfo(closed_width={:.4}, max_opening={}, palm_depth={})", self.closed_width, metres(self.max_opening), metres(self.palm_depth))
    }
}

#[boundary]
#[pymethods]
impl PyArmInfo {
    fn __repr__(&self) -> String {
        format!("ArmInfo({} joints, {} -> {})", self.joint_names.len(), self.base_link, self.tcp_link)
    }
}
