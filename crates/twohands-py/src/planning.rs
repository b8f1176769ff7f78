//! Planning a task end to end: `_core.PlannerSettings`, `_core.plan_task` and its result
//! `_core.PlannedTask`, with the grasps and holds it uses as typed classes.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use twohands_core::collision::{CheckMode, MotionCheck};
use twohands_core::grasp::GraspSetSettings;
use twohands_core::handover::HandoverCriterion;
use twohands_core::math::Frame;
use twohands_core::plan::{self, PlannedTask, PlannerSettings, Task};
use twohands_core::Error;

use crate::arrays::frame_array;
use crate::collision::{primitive, MeshArrays, PyCollisionChecker};
use crate::counts::count;
use crate::errors::{detached, guarded, to_py};
use crate::grasp::PyGraspSetSettings;
use crate::ik::{PyArmIk, PyIkSettings};
use crate::reach::PyReachMap;
use twohands_py_boundary::boundary;

/// A pose (4x4) and both arms' manipulability there (left, right).
type PoseAndManipulability<'py> = (Bound<'py, PyArray2<f64>>, (f64, f64));

fn positive(field: &str, value: f64) -> PyResult<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(to_py(Error::invalid(field, format!("must be positive and finite, got {value}"))))
    }
}

/// The planner's settings (docs/planning.md): one seed for every random process of a plan.
#[pyclass(name = "PlannerSettings", module = "twohands._core", frozen)]
#[derive(Clone)]
pub struct PyPlannerSettings {
    pub(crate) inner: PlannerSettings,
    seed: u64,
}

#[boundary]
#[pymethods]
impl PyPlannerSettings {
    /// Every field left out takes the core's default.
    #[new]
    #[pyo3(signature = (*, seed = 0, time_limit = None, criterion = None, vicinity_voxels = None, max_handover_candidates = None,
                        max_grasp_attempts = None, lift_distance = None, birrt_range = None, shortcut_attempts = None,
                        motion_step = None, max_deviation = None, sample_step = None, object_clearance = None, grasps = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        seed: i128,
        time_limit: Option<f64>,
        criterion: Option<&str>,
        vicinity_voxels: Option<f64>,
        max_handover_candidates: Option<i128>,
        max_grasp_attempts: Option<i128>,
        lift_distance: Option<f64>,
        birrt_range: Option<f64>,
        shortcut_attempts: Option<i128>,
        motion_step: Option<f64>,
        max_deviation: Option<f64>,
        sample_step: Option<f64>,
        object_clearance: Option<f64>,
        grasps: Option<&PyGraspSetSettings>,
    ) -> PyResult<Self> {
        let seed = u64::try_from(seed).map_err(|_| to_py(Error::invalid("planner.seed", format!("must be an integer in 0..2^64, got {seed}"))))?;
        let mut s = PlannerSettings::default().seeded(seed);
        if let Some(v) = time_limit {
            s.pipeline.time_limit = positive("planner.time_limit", v)?;
        }
        if let Some(name) = criterion {
            s.handover.criterion = guarded(|| HandoverCriterion::parse(name))?;
        }
        if let Some(v) = vicinity_voxels {
            s.handover.vicinity_voxels = positive("planner.vicinity_voxels", v)?;
        }
        if let Some(v) = max_handover_candidates {
            s.pipeline.max_handover_candidates = count("planner.max_handover_candidates", v, 1)?;
        }
        if let Some(v) = max_grasp_attempts {
            s.pipeline.max_grasp_attempts = count("planner.max_grasp_attempts", v, 1)?;
        }
        if let Some(v) = lift_distance {
            s.pipeline.lift_distance = v;
        }
        if let Some(v) = birrt_range {
            s.pipeline.birrt.range = positive("planner.birrt_range", v)?;
        }
        if let Some(v) = shortcut_attempts {
            s.pipeline.shortcut.attempts = count("planner.shortcut_attempts", v, 0)?;
        }
        if let Some(v) = motion_step {
            s.world.motion = MotionCheck::continuous(positive("planner.motion_step", v)?, CheckMode::Exact, MotionCheck::DEPTH_TOLERANCE);
        }
        if let Some(v) = max_deviation {
            s.timing.path.max_deviation = v;
        }
        if let Some(v) = sample_step {
            s.timing.sample_step = positive("planner.sample_step", v)?;
        }
        if let Some(v) = object_clearance {
            if !(v.is_finite() && (0.0..=0.1).contains(&v)) {
                return Err(to_py(Error::invalid("planner.object_clearance", format!("must be in [0, 0.1] m, got {v}"))));
            }
            s.pipeline.object_clearance = v;
        }
        if let Some(grasps) = grasps {
            // Keep the plan's seed for mesh sampling.
            s.pipeline.grasps = GraspSetSettings { seed: s.pipeline.grasps.seed, ..grasps.inner.clone() };
        }
        guarded(|| {
            s.world.validate()?;
            s.timing.path.validate()
        })?;
        Ok(Self { inner: s, seed })
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    #[getter]
    fn time_limit(&self) -> f64 {
        self.inner.pipeline.time_limit
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "PlannerSettings(seed={}, time_limit={}, criterion='{}', vicinity_voxels={}, max_handover_candidates={}, max_grasp_attempts={}, lift_distance={}, birrt_range={}, shortcut_attempts={}, motion_step={}, max_deviation={}, sample_step={}, object_clearance={})",
            self.seed,
            s.pipeline.time_limit,
            s.handover.criterion.name(),
            s.handover.vicinity_voxels,
            s.pipeline.max_handover_candidates,
            s.pipeline.max_grasp_attempts,
            s.pipeline.lift_distance,
            s.pipeline.birrt.range,
            s.pipeline.shortcut.attempts,
            s.world.motion.max_step,
            s.timing.path.max_deviation,
            s.timing.sample_step,
            s.pipeline.object_clearance
        )
    }
}

/// A grasp a plan uses.
#[pyclass(name = "UsedGrasp", module = "twohands._core", frozen, get_all)]
pub struct PyUsedGrasp {
    arm: &'static str,
    /// "start" (picked up there) or "handover" (taken over there).
    at: &'static str,
    tcp_in_object: Py<PyArray2<f64>>,
    width: f64,
    pregrasp_distance: f64,
    retreat_distance: f64,
    /// The arm's manipulability where it takes the object and where it leaves it.
    manipulability: (f64, f64),
}

#[pymethods]
impl PyUsedGrasp {
    fn __repr__(&self) -> String {
        format!("UsedGrasp(arm='{}', at='{}', width={:.4}, manipulability={:?})", self.arm, self.at, self.width, self.manipulability)
    }
}

/// An interval in which a hand holds the object: from its jaws' closing to their opening.
#[pyclass(name = "Hold", module = "twohands._core", frozen, get_all)]
pub struct PyHold {
    arm: &'static str,
    tcp_link: String,
    t_start: f64,
    t_end: f64,
    object_in_tcp: Py<PyArray2<f64>>,
}

#[pymethods]
impl PyHold {
    fn __repr__(&self) -> String {
        format!("Hold(arm='{}', tcp_link='{}', t_start={:.3}, t_end={:.3})", self.arm, self.tcp_link, self.t_start, self.t_end)
    }
}

/// A ranked handover candidate of the map.
#[pyclass(name = "HandoverOption", module = "twohands._core", frozen, get_all)]
pub struct PyHandoverOption {
    pose: Py<PyArray2<f64>>,
    manipulability: (f64, f64),
    score: f64,
}

#[pymethods]
impl PyHandoverOption {
    fn __repr__(&self) -> String {
        format!("HandoverOption(score={:.4}, manipulability={:?})", self.score, self.manipulability)
    }
}

/// What planning a task gave.
#[pyclass(name = "PlannedTask", module = "twohands._core", frozen)]
pub struct PyPlannedTask {
    inner: PlannedTask,
    /// Each arm's TCP link (the config's tcp_link, or its tip_link), and the TCP in its frame.
    tcp_links: [(String, Frame); 2],
}

#[boundary]
#[pymethods]
impl PyPlannedTask {
    /// "single_left", "single_right", "handover_left_to_right", "handover_right_to_left" or "infeasible".
    #[getter]
    fn strategy(&self) -> &str {
        &self.inner.outcome.strategy
    }

    #[getter]
    fn reason(&self) -> &str {
        &self.inner.outcome.reason
    }

    /// What the reachability map alone decided, and why.
    #[getter]
    fn map_strategy(&self) -> &'static str {
        self.inner.prior.choice.strategy.name()
    }

    #[getter]
    fn map_reason(&self) -> &str {
        &self.inner.prior.choice.reason
    }

    /// The handover pose (4x4) and both arms' manipulability there (left, right), or None.
    #[getter]
    fn handover<'py>(&self, py: Python<'py>) -> Option<PoseAndManipulability<'py>> {
        self.inner.outcome.handover.as_ref().map(|(pose, m)| (frame_array(py, pose), (m[0], m[1])))
    }

    /// The map's handover candidates, best first.
    #[getter]
    fn handover_options(&self, py: Python<'_>) -> Vec<PyHandoverOption> {
        let candidates = &self.inner.prior.handovers.candidates;
        candidates
            .iter()
            .map(|c| PyHandoverOption { pose: frame_array(py, &c.pose).unbind(), manipulability: (c.manipulability[0], c.manipulability[1]), score: c.score })
            .collect()
    }

    #[getter]
    fn grasps(&self, py: Python<'_>) -> Vec<PyUsedGrasp> {
        let Some(motion) = &self.inner.outcome.motion else { return Vec::new() };
        motion
            .grasps
            .iter()
            .map(|used| PyUsedGrasp {
                arm: used.arm.name(),
                at: used.at,
                tcp_in_object: frame_array(py, &used.grasp.tcp_in_object).unbind(),
                width: used.grasp.width,
                pregrasp_distance: used.grasp.pregrasp_distance,
                retreat_distance: used.grasp.retreat_distance,
                manipulability: (used.manipulability[0], used.manipulability[1]),
            })
            .collect()
    }

    /// Every actuated joint of the timeline: both arms, then the finger joints.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.trajectory.as_ref().map_or_else(Vec::new, |t| t.joint_names.clone())
    }

    /// Sample times [s] (empty for an infeasible task).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_vec(self.inner.trajectory.as_ref().map_or_else(Vec::new, |t| t.times.clone())).into_pyarray(py)
    }

    /// Positions, one row per sample time.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let (rows, columns, values) = match &self.inner.trajectory {
            Some(t) => (t.times.len(), t.joint_names.len(), t.positions.clone()),
            None => (0, 0, Vec::new()),
        };
        Array2::from_shape_vec((rows, columns), values).expect("rows of every joint").into_pyarray(py)
    }

    #[getter]
    fn holds(&self, py: Python<'_>) -> Vec<PyHold> {
        let Some(trajectory) = &self.inner.trajectory else { return Vec::new() };
        trajectory
            .holds
            .iter()
            .map(|h| PyHold {
                arm: h.arm.name(),
                tcp_link: self.tcp_links[h.arm.index()].0.clone(),
                t_start: h.t_start,
                t_end: h.t_end,
                // The plan file places the object in the named link's frame, which a tip_link
                // config's tcp_offset separates from the planner's TCP.
                object_in_tcp: frame_array(py, &self.tcp_links[h.arm.index()].1.compose(&h.object_in_tcp)).unbind(),
            })
            .collect()
    }

    /// (name, start time, end time) of each motion of the plan, in order.
    #[getter]
    fn segments(&self) -> Vec<(String, f64, f64)> {
        let (Some(motion), Some(trajectory)) = (&self.inner.outcome.motion, &self.inner.trajectory) else { return Vec::new() };
        motion.segments.iter().zip(&trajectory.segment_times).map(|(s, &(a, b))| (s.name.clone(), a, b)).collect()
    }

    /// Rejected options: {stage: {reason: count}}.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        for (stage, reasons) in &self.inner.outcome.report.rejections {
            let inner = PyDict::new(py);
            for (reason, n) in reasons {
                inner.set_item(reason, n)?;
            }
            out.set_item(stage, inner)?;
        }
        Ok(out)
    }

    /// Wall time per stage [s], in order.
    #[getter]
    fn stage_seconds(&self) -> Vec<(String, f64)> {
        self.inner.stage_seconds.clone()
    }

    #[getter]
    fn total_seconds(&self) -> f64 {
        self.inner.total_seconds()
    }

    fn __repr__(&self) -> String {
        format!("PlannedTask(strategy='{}', total_seconds={:.4})", self.inner.outcome.strategy, self.inner.total_seconds())
    }
}

/// Plans moving the object `object_shape` from `start` to `goal` (4x4, row-major) among the
/// checker's obstacles, with `reach_map` as the prior. `usable` masks the approach-direction
/// bins a grasp may use at the start and the goal.
#[boundary]
#[pyfunction]
#[pyo3(signature = (checker, left_ik, right_ik, reach_map, object_name, object_shape, start, goal, usable, settings, solver = "auto", ik_settings = None))]
#[allow(clippy::too_many_arguments)]
pub fn plan_task(
    py: Python<'_>,
    checker: &PyCollisionChecker,
    left_ik: &PyArmIk,
    right_ik: &PyArmIk,
    reach_map: &PyReachMap,
    object_name: String,
    object_shape: (String, Vec<f64>, Option<MeshArrays<'_>>),
    start: Vec<f64>,
    goal: Vec<f64>,
    usable: (u64, u64),
    settings: &PyPlannerSettings,
    solver: &str,
    ik_settings: Option<&PyIkSettings>,
) -> PyResult<PyPlannedTask> {
    let (kind, params, mesh) = object_shape;
    let object = primitive(&kind, &params, mesh, "object.shape")?;
    let task = guarded(|| {
        Ok(Task {
            object,
            start: Frame::from_matrix_row_major("start", &start)?,
            goal: Frame::from_matrix_row_major("goal", &goal)?,
            usable_directions: [usable.0, usable.1],
        })
    })?;
    let ik = ik_settings.map_or_else(Default::default, |s| s.inner.clone());
    let (left, right) = (left_ik.solver(solver, ik.clone())?, right_ik.solver(solver, ik)?);
    let checker = checker.read()?.clone();
    let tcp_links = std::array::from_fn(|arm| {
        let arm = &checker.robot().arms[arm];
        (arm.tcp_link.clone(), arm.tcp_in_link)
    });
    let map = reach_map.inner.clone();
    let inner = detached(py, || plan::plan_task(&checker, [&*left, &*right], &map, &object_name, &task, &settings.inner))?;
    Ok(PyPlannedTask { inner, tcp_links })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlannerSettings>()?;
    m.add_class::<PyPlannedTask>()?;
    m.add_class::<PyUsedGrasp>()?;
    m.add_class::<PyHold>()?;
    m.add_class::<PyHandoverOption>()?;
    m.add_function(wrap_pyfunction!(plan_task, m)?)?;
    Ok(())
}
