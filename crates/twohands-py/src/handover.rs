//! Task evaluation and handover pose selection.

use numpy::{IntoPyArray, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use twohands_core::handover::{self, ArmAtPose, HandoverCriterion, HandoverSelection, HandoverSettings};
use twohands_core::math::Frame;

use crate::arrays::rows_slice;
use crate::errors::guarded;
use crate::reach::PyReachMap;
use twohands_py_boundary::boundary;

fn pose(array: &PyReadonlyArray2<'_, f64>, field: &str) -> PyResult<Frame> {
    if array.shape() != [4, 4] {
        return Err(PyValueError::new_err(format!("{field}: expected a 4x4 transform, got shape {:?}", array.shape())));
    }
    let slice = rows_slice(array, field)?;
    guarded(|| Frame::from_matrix_row_major(field, slice))
}

fn poses_and_settings(
    start: &PyReadonlyArray2<'_, f64>,
    goal: &PyReadonlyArray2<'_, f64>,
    criterion: &str,
    vicinity_voxels: f64,
    max_candidates: usize,
) -> PyResult<(Frame, Frame, HandoverSettings)> {
    let settings = HandoverSettings { criterion: guarded(|| HandoverCriterion::parse(criterion))?, vicinity_voxels, max_candidates };
    Ok((pose(start, "start")?, pose(goal, "goal")?, settings))
}

fn arm_dict<'py>(py: Python<'py>, arm_at_pose: &ArmAtPose) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("samples", arm_at_pose.samples)?;
    d.set_item("manipulability", arm_at_pose.manipulability)?;
    d.set_item("usable_directions", arm_at_pose.usable_directions)?;
    d.set_item("reachable", arm_at_pose.reachable())?;
    Ok(d)
}

/// Strategy, reason, per-arm map values and (for handovers) ranked handover candidates.
#[boundary]
#[pyfunction]
#[pyo3(signature = (map, start, goal, start_usable, goal_usable, criterion = "average", vicinity_voxels = 3.0, max_candidates = 100))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate_task<'py>(
    py: Python<'py>,
    map: &PyReachMap,
    start: PyReadonlyArray2<'py, f64>,
    goal: PyReadonlyArray2<'py, f64>,
    start_usable: u64,
    goal_usable: u64,
    criterion: &str,
    vicinity_voxels: f64,
    max_candidates: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let (start, goal, settings) = poses_and_settings(&start, &goal, criterion, vicinity_voxels, max_candidates)?;
    let decision = guarded(|| handover::evaluate_task(&map.inner, &start, &goal, start_usable, goal_usable, &settings))?;
    let names = &map.inner.arm_names;
    let out = PyDict::new(py);
    out.set_item("strategy", decision.choice.strategy.name())?;
    out.set_item("reason", &decision.choice.reason)?;
    for (label, arms_at_pose) in [("start", &decision.choice.start), ("goal", &decision.choice.goal)] {
        let d = PyDict::new(py);
        for (name, arm_at_pose) in names.iter().zip(arms_at_pose.iter()) {
            d.set_item(name, arm_dict(py, arm_at_pose)?)?;
        }
        out.set_item(label, d)?;
    }
    match decision.handover {
        Some(selection) => out.set_item("handover", selection_dict(py, &selection)?)?,
        None => out.set_item("handover", py.None())?,
    }
    Ok(out)
}

fn selection_dict<'py>(py: Python<'py>, selection: &HandoverSelection) -> PyResult<Bound<'py, PyDict>> {
    {
        let d = PyDict::new(py);
        d.set_item("criterion", selection.criterion.name())?;
        d.set_item("vicinity", selection.vicinity)?;
        d.set_item("requested_vicinity", selection.requested_vicinity)?;
        d.set_item("widened", selection.widened())?;
        d.set_item("total", selection.total)?;
        let mut candidates = Vec::new();
        for c in &selection.candidates {
            let item = PyDict::new(py);
            let mut matrix = numpy::ndarray::Array2::<f64>::zeros((4, 4));
            c.pose.to_matrix_row_major(matrix.as_slice_mut().expect("contiguous"));
            item.set_item("pose", matrix.into_pyarray(py))?;
            item.set_item("t", c.t)?;
            item.set_item("distance", c.distance)?;
            item.set_item("manipulability", c.manipulability.to_vec())?;
            item.set_item("score", c.score)?;
            item.set_item("voxel", c.voxel)?;
            candidates.push(item);
        }
        d.set_item("candidates", candidates)?;
        Ok(d)
    }
}

/// Ranked handover candidates near the segment from `start` to `goal`, whatever the strategy.
#[boundary]
#[pyfunction]
#[pyo3(signature = (map, start, goal, criterion = "average", vicinity_voxels = 3.0, max_candidates = 100))]
pub fn handover_candidates<'py>(
    py: Python<'py>,
    map: &PyReachMap,
    start: PyReadonlyArray2<'py, f64>,
    goal: PyReadonlyArray2<'py, f64>,
    criterion: &str,
    vicinity_voxels: f64,
    max_candidates: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let (start, goal, settings) = poses_and_settings(&start, &goal, criterion, vicinity_voxels, max_candidates)?;
    let selection = guarded(|| handover::handover_candidates(&map.inner, &start, &goal, &settings))?;
    selection_dict(py, &selection)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(evaluate_task, m)?)?;
    m.add_function(wrap_pyfunction!(handover_candidates, m)?)?;
    Ok(())
}
