//! Task evaluation and handover pose selection: `HandoverSettings` in, typed results out.

use numpy::{PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use twohands_core::handover::{self, HandoverCriterion, HandoverSettings};
use twohands_core::math::Frame;
use twohands_core::Error;

use crate::arrays::rows_slice;
use crate::counts::count;
use crate::errors::{guarded, to_py};
use crate::reach::PyReachMap;
use twohands_py_boundary::boundary;

fn pose(array: &PyReadonlyArray2<'_, f64>, field: &str) -> PyResult<Frame> {
    if array.shape() != [4, 4] {
        return Err(PyValueError::new_err(format!("{field}: expected a 4x4 transform, got shape {:?}", array.shape())));
    }
    let slice = rows_slice(array, field)?;
    guarded(|| Frame::from_matrix_row_major(field, slice))
}

/// How handover candidates are ranked and how many are kept: the core's `HandoverSettings`,
/// validated when it is made.
#[pyclass(name = "HandoverSettings", module = "twohands._core", frozen)]
pub struct PyHandoverSettings {
    inner: HandoverSettings,
}

#[boundary]
#[pymethods]
impl PyHandoverSettings {
    /// `criterion`: "average" (the paper's mean manipulability of the two arms), "max_min",
    /// "product" or "midpoint"; candidates lie within `vicinity_voxels` voxel edges of the
    /// start–goal segment (widened while none does); at most `max_candidates` are kept.
    #[new]
    #[pyo3(signature = (*, criterion = "average", vicinity_voxels = 3.0, max_candidates = 100))]
    fn new(criterion: &str, vicinity_voxels: f64, max_candidates: i128) -> PyResult<Self> {
        let criterion = guarded(|| HandoverCriterion::parse(criterion))?;
        if !(vicinity_voxels.is_finite() && vicinity_voxels > 0.0) {
            return Err(to_py(Error::invalid("vicinity_voxels", format!("must be positive, got {vicinity_voxels}"))));
        }
        let max_candidates = count("max_candidates", max_candidates, 1)?;
        Ok(Self { inner: HandoverSettings { criterion, vicinity_voxels, max_candidates } })
    }

    #[getter]
    fn criterion(&self) -> &'static str {
        self.inner.criterion.name()
    }

    #[getter]
    fn vicinity_voxels(&self) -> f64 {
        self.inner.vicinity_voxels
    }

    #[getter]
    fn max_candidates(&self) -> usize {
        self.inner.max_candidates
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!("HandoverSettings(criterion='{}', vicinity_voxels={}, max_candidates={})", s.criterion.name(), s.vicinity_voxels, s.max_candidates)
    }
}

/// What the map says of one arm at a pose.
#[pyclass(name = "ArmAtPose", module = "twohands._core", frozen, get_all)]
pub struct PyArmAtPose {
    /// Samples in the pose's voxel.
    samples: u32,
    /// Their mean manipulability (0: unreached).
    manipulability: f64,
    /// Direction bins reached there that a grasp may use.
    usable_directions: u32,
    /// Reached, with a usable approach direction.
    reachable: bool,
}

#[boundary]
#[pymethods]
impl PyArmAtPose {
    fn __repr__(&self) -> String {
        format!(
            "ArmAtPose(samples={}, manipulability={}, usable_directions={}, reachable={})",
            self.samples,
            self.manipulability,
            self.usable_directions,
            if self.reachable { "True" } else { "False" }
        )
    }
}

impl From<&handover::ArmAtPose> for PyArmAtPose {
    fn from(a: &handover::ArmAtPose) -> Self {
        Self { samples: a.samples, manipulability: a.manipulability, usable_directions: a.usable_directions, reachable: a.reachable() }
    }
}

/// One ranked handover pose.
#[pyclass(name = "HandoverCandidate", module = "twohands._core", frozen, get_all)]
pub struct PyHandoverCandidate {
    /// The handover pose T_h (4x4): the voxel centre, rotation slerp(R_start, R_goal, t).
    pose: Py<PyArray2<f64>>,
    /// Projection of the voxel centre onto the start–goal segment, in [0, 1].
    t: f64,
    /// Distance (m) from the voxel centre to the segment.
    distance: f64,
    /// Mean manipulability of the left and right arm in the voxel.
    manipulability: [f64; 2],
    /// The criterion's score (higher is better).
    score: f64,
    /// The voxel's flat index in the grid (C order: z fastest).
    voxel: usize,
}

#[boundary]
#[pymethods]
impl PyHandoverCandidate {
    fn __repr__(&self) -> String {
        format!(
            "HandoverCandidate(voxel={}, t={}, distance={}, manipulability={:?}, score={})",
            self.voxel, self.t, self.distance, self.manipulability, self.score
        )
    }
}

/// Ranked handover candidates, and the vicinity they were searched in.
#[pyclass(name = "HandoverSelection", module = "twohands._core", frozen, get_all)]
pub struct PyHandoverSelection {
    /// Best first.
    candidates: Vec<Py<PyHandoverCandidate>>,
    criterion: &'static str,
    /// The vicinity (m) finally searched.
    vicinity: f64,
    requested_vicinity: f64,
    /// Whether the vicinity had to be widened to find a candidate.
    widened: bool,
    /// Voxels both arms reach within the vicinity, before truncation to `max_candidates`.
    total: usize,
}

#[boundary]
#[pymethods]
impl PyHandoverSelection {
    fn __repr__(&self) -> String {
        format!("HandoverSelection({} of {} candidates, criterion='{}', vicinity={})", self.candidates.len(), self.total, self.criterion, self.vicinity)
    }
}

impl PyHandoverSelection {
    fn new(py: Python<'_>, selection: &handover::HandoverSelection) -> PyResult<Self> {
        let candidates = selection
            .candidates
            .iter()
            .map(|c| {
                let candidate = PyHandoverCandidate {
                    pose: crate::arrays::frame_array(py, &c.pose).unbind(),
                    t: c.t,
                    distance: c.distance,
                    manipulability: c.manipulability,
                    score: c.score,
                    voxel: c.voxel,
                };
                Py::new(py, candidate)
            })
            .collect::<PyResult<_>>()?;
        Ok(Self {
            candidates,
            criterion: selection.criterion.name(),
            vicinity: selection.vicinity,
            requested_vicinity: selection.requested_vicinity,
            widened: selection.widened(),
            total: selection.total,
        })
    }
}

/// A task's evaluation: the strategy, why, both arms at the start and the goal, and for a
/// handover the ranked handover poses.
#[pyclass(name = "TaskDecision", module = "twohands._core", frozen, get_all)]
pub struct PyTaskDecision {
    strategy: &'static str,
    reason: String,
    /// [left, right] at the start.
    start: Vec<Py<PyArmAtPose>>,
    /// [left, right] at the goal.
    goal: Vec<Py<PyArmAtPose>>,
    /// None when the task needs no handover.
    handover: Option<Py<PyHandoverSelection>>,
}

#[boundary]
#[pymethods]
impl PyTaskDecision {
    fn __repr__(&self) -> String {
        format!("TaskDecision(strategy='{}', reason='{}')", self.strategy, self.reason)
    }
}

/// Decides one arm, a handover either way, or infeasible; for a handover, ranks handover poses.
#[boundary]
#[pyfunction]
pub fn evaluate_task(
    py: Python<'_>,
    map: &PyReachMap,
    start: PyReadonlyArray2<'_, f64>,
    goal: PyReadonlyArray2<'_, f64>,
    start_usable: u64,
    goal_usable: u64,
    settings: &PyHandoverSettings,
) -> PyResult<PyTaskDecision> {
    let (start, goal) = (pose(&start, "start")?, pose(&goal, "goal")?);
    let decision = guarded(|| handover::evaluate_task(&map.inner, &start, &goal, start_usable, goal_usable, &settings.inner))?;
    let arms = |arms: &[handover::ArmAtPose; 2]| arms.iter().map(|a| Py::new(py, PyArmAtPose::from(a))).collect::<PyResult<Vec<_>>>();
    Ok(PyTaskDecision {
        strategy: decision.choice.strategy.name(),
        reason: decision.choice.reason.clone(),
        start: arms(&decision.choice.start)?,
        goal: arms(&decision.choice.goal)?,
        handover: decision.handover.as_ref().map(|s| Py::new(py, PyHandoverSelection::new(py, s)?)).transpose()?,
    })
}

/// Ranked handover candidates near the segment from `start` to `goal`, whatever the strategy.
#[boundary]
#[pyfunction]
pub fn handover_candidates(
    py: Python<'_>,
    map: &PyReachMap,
    start: PyReadonlyArray2<'_, f64>,
    goal: PyReadonlyArray2<'_, f64>,
    settings: &PyHandoverSettings,
) -> PyResult<PyHandoverSelection> {
    let (start, goal) = (pose(&start, "start")?, pose(&goal, "goal")?);
    let selection = guarded(|| handover::handover_candidates(&map.inner, &start, &goal, &settings.inner))?;
    PyHandoverSelection::new(py, &selection)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyHandoverSettings>()?;
    m.add_class::<PyArmAtPose>()?;
    m.add_class::<PyHandoverCandidate>()?;
    m.add_class::<PyHandoverSelection>()?;
    m.add_class::<PyTaskDecision>()?;
    m.add_function(wrap_pyfunction!(evaluate_task, m)?)?;
    m.add_function(wrap_pyfunction!(handover_candidates, m)?)?;
    Ok(())
}
