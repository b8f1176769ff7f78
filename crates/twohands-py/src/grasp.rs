//! Grasp sets and SampleGrasps at a resting pose: `_core.GraspSetSettings`, `_core.grasp_set`
//! (`_core.GraspSet`) and `_core.resting_grasps` (`_core.RestingGrasps`).

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use twohands_core::grasp::{grasp_set as core_grasp_set, Grasp, GraspSetSettings};
use twohands_core::math::Frame;
use twohands_core::model::ArmId;
use twohands_core::plan::resting_grasps as core_resting_grasps;
use twohands_core::Error;

use crate::collision::{primitive, MeshArrays, PyCollisionChecker};
use crate::counts::count;
use crate::errors::{detached, guarded, to_py};
use crate::ik::{PyArmIk, PyIkSettings};
use crate::planning::PyPlannerSettings;
use crate::robot::PyRobot;
use twohands_py_boundary::boundary;

/// How densely each shape's grasps are sampled, and the hand's margins (docs/planning.md).
#[pyclass(name = "GraspSetSettings", module = "twohands._core", frozen)]
#[derive(Clone)]
pub struct PyGraspSetSettings {
    pub(crate) inner: GraspSetSettings,
}

#[boundary]
#[pymethods]
impl PyGraspSetSettings {
    /// Every field left out takes the core's default.
    #[new]
    #[pyo3(signature = (*, side_headings = None, levels = None, end_rolls = None, sphere_directions = None, sphere_rolls = None, mesh_samples = None,
                        mesh_rolls = None, friction_angle = None, clearance = None, palm_clearance = None, edge_margin = None,
                        pregrasp_distance = None, retreat_distance = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        side_headings: Option<i128>,
        levels: Option<i128>,
        end_rolls: Option<i128>,
        sphere_directions: Option<i128>,
        sphere_rolls: Option<i128>,
        mesh_samples: Option<i128>,
        mesh_rolls: Option<i128>,
        friction_angle: Option<f64>,
        clearance: Option<f64>,
        palm_clearance: Option<f64>,
        edge_margin: Option<f64>,
        pregrasp_distance: Option<f64>,
        retreat_distance: Option<f64>,
    ) -> PyResult<Self> {
        let mut s = GraspSetSettings::default();
        for (field, value, target) in [
            ("grasps.side_headings", side_headings, &mut s.side_headings),
            ("grasps.levels", levels, &mut s.levels),
            ("grasps.end_rolls", end_rolls, &mut s.end_rolls),
            ("grasps.sphere_directions", sphere_directions, &mut s.sphere_directions),
            ("grasps.sphere_rolls", sphere_rolls, &mut s.sphere_rolls),
            ("grasps.mesh_samples", mesh_samples, &mut s.mesh_samples),
            ("grasps.mesh_rolls", mesh_rolls, &mut s.mesh_rolls),
        ] {
            if let Some(v) = value {
                *target = count(field, v, 1)?;
            }
        }
        for (value, target) in [
            (friction_angle, &mut s.friction_angle),
            (clearance, &mut s.clearance),
            (palm_clearance, &mut s.palm_clearance),
            (edge_margin, &mut s.edge_margin),
            (pregrasp_distance, &mut s.pregrasp_distance),
            (retreat_distance, &mut s.retreat_distance),
        ] {
            if let Some(v) = value {
                *target = v;
            }
        }
        guarded(|| s.validate())?;
        Ok(Self { inner: s })
    }

    fn __repr__(&self) -> String {
        format!("GraspSetSettings({:?})", self.inner).replace("GraspSetSettings { ", "").replace(" })", ")")
    }
}

/// A grasp set in the object frame: one row per grasp, its id the row.
#[pyclass(name = "GraspSet", module = "twohands._core", frozen)]
pub struct PyGraspSet {
    /// (N, 4, 4): the TCP pose in the object frame, jaws closed on the object (z approaches, y closes).
    #[pyo3(get)]
    tcp_in_object: Py<PyArray3<f64>>,
    /// (N,): the object's width between the jaws [m].
    #[pyo3(get)]
    width: Py<PyArray1<f64>>,
    #[pyo3(get)]
    pregrasp_distance: Py<PyArray1<f64>>,
    #[pyo3(get)]
    retreat_distance: Py<PyArray1<f64>>,
    size: usize,
}

#[pymethods]
impl PyGraspSet {
    fn __len__(&self) -> usize {
        self.size
    }

    fn __repr__(&self) -> String {
        format!("GraspSet({} grasps)", self.size)
    }
}

fn grasp_set_arrays(py: Python<'_>, grasps: &[Grasp]) -> PyGraspSet {
    let mut poses = Array3::<f64>::zeros((grasps.len(), 4, 4));
    for (i, grasp) in grasps.iter().enumerate() {
        let mut row = poses.index_axis_mut(numpy::ndarray::Axis(0), i);
        grasp.tcp_in_object.to_matrix_row_major(row.as_slice_mut().expect("rows of a fresh array are contiguous"));
    }
    let column = |f: fn(&Grasp) -> f64| Array1::from_iter(grasps.iter().map(f)).into_pyarray(py).unbind();
    PyGraspSet {
        tcp_in_object: poses.into_pyarray(py).unbind(),
        width: column(|g| g.width),
        pregrasp_distance: column(|g| g.pregrasp_distance),
        retreat_distance: column(|g| g.retreat_distance),
        size: grasps.len(),
    }
}

/// The grasp set of `arm`'s gripper for `object_shape` (shape kind, parameters, mesh arrays).
#[boundary]
#[pyfunction]
#[pyo3(signature = (robot, arm, object_shape, settings = None))]
pub fn grasp_set(
    py: Python<'_>,
    robot: &PyRobot,
    arm: &str,
    object_shape: (String, Vec<f64>, Option<MeshArrays<'_>>),
    settings: Option<&PyGraspSetSettings>,
) -> PyResult<PyGraspSet> {
    let (kind, params, mesh) = object_shape;
    let object = primitive(&kind, &params, mesh, "object.shape")?;
    let arm = guarded(|| ArmId::parse(arm))?;
    let gripper =
        robot.inner.arm_by_id(arm).gripper.as_ref().ok_or_else(|| {
            to_py(Error::invalid(format!("arms.{arm}.gripper"), "grasps need the arm's gripper (links and finger_joints) in the robot config"))
        })?;
    let settings = settings.map_or_else(GraspSetSettings::default, |s| s.inner.clone());
    let grasps = detached(py, || core_grasp_set(&object, gripper, &settings))?;
    Ok(grasp_set_arrays(py, &grasps))
}

/// An arm's grasp set at a resting pose, and the grasps with a collision-free IK there.
#[pyclass(name = "RestingGrasps", module = "twohands._core", frozen)]
pub struct PyRestingGrasps {
    #[pyo3(get)]
    grasps: Py<PyGraspSet>,
    /// (K,): rows of `grasps` accepted, best manipulability first.
    #[pyo3(get)]
    accepted: Py<PyArray1<i64>>,
    /// (K, dof): the arm's joint values for each accepted grasp.
    #[pyo3(get)]
    q: Py<PyArray2<f64>>,
    /// (K,): their manipulability.
    #[pyo3(get)]
    manipulability: Py<PyArray1<f64>>,
    /// Grasps the arm cannot reach, and grasps whose IK solutions all collide.
    #[pyo3(get)]
    no_ik: usize,
    #[pyo3(get)]
    in_collision: usize,
    summary: (usize, usize),
}

#[pymethods]
impl PyRestingGrasps {
    fn __repr__(&self) -> String {
        format!("RestingGrasps({} of {} accepted, {} without IK, {} in collision)", self.summary.0, self.summary.1, self.no_ik, self.in_collision)
    }
}

/// SampleGrasps(`arm`, `pose`) with the object resting at `pose` (4x4, row-major) among the
/// checker's obstacles, checked as the planner checks grasps.
#[boundary]
#[pyfunction]
#[pyo3(signature = (checker, arm_ik, arm, object_name, object_shape, pose, settings, solver = "auto", ik_settings = None))]
#[allow(clippy::too_many_arguments)]
pub fn resting_grasps(
    py: Python<'_>,
    checker: &PyCollisionChecker,
    arm_ik: &PyArmIk,
    arm: &str,
    object_name: String,
    object_shape: (String, Vec<f64>, Option<MeshArrays<'_>>),
    pose: Vec<f64>,
    settings: &PyPlannerSettings,
    solver: &str,
    ik_settings: Option<&PyIkSettings>,
) -> PyResult<PyRestingGrasps> {
    let (kind, params, mesh) = object_shape;
    let object = primitive(&kind, &params, mesh, "object.shape")?;
    let arm = guarded(|| ArmId::parse(arm))?;
    let pose = guarded(|| Frame::from_matrix_row_major("pose", &pose))?;
    let solver = arm_ik.solver(solver, ik_settings.map_or_else(Default::default, |s| s.inner.clone()))?;
    let checker = checker.read()?.clone();
    let found = detached(py, || core_resting_grasps(&checker, &*solver, arm, (&object_name, &object), &pose, &settings.inner))?;
    let dof = checker.robot().arm_by_id(arm).chain.dof();
    let q = Array2::from_shape_vec((found.accepted.len(), dof), found.accepted.iter().flat_map(|s| s.q.iter().copied()).collect())
        .expect("dof values per solution");
    Ok(PyRestingGrasps {
        grasps: Py::new(py, grasp_set_arrays(py, &found.grasps))?,
        accepted: Array1::from_iter(found.accepted.iter().map(|s| s.grasp as i64)).into_pyarray(py).unbind(),
        q: q.into_pyarray(py).unbind(),
        manipulability: Array1::from_iter(found.accepted.iter().map(|s| s.manipulability)).into_pyarray(py).unbind(),
        no_ik: found.rejections.no_ik,
        in_collision: found.rejections.in_collision,
        summary: (found.accepted.len(), found.grasps.len()),
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGraspSetSettings>()?;
    m.add_class::<PyGraspSet>()?;
    m.add_class::<PyRestingGrasps>()?;
    m.add_function(wrap_pyfunction!(grasp_set, m)?)?;
    m.add_function(wrap_pyfunction!(resting_grasps, m)?)?;
    Ok(())
}
