//! Time parameterisation: `_core.time_parameterize` and the timed trajectory `_core.Trajectory`.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use twohands_core::trajectory::{self, JointLimits, Samples, TimeOptimalSettings, TimedTrajectory};

use crate::arrays::{matrix, vector};
use crate::errors::{detached, guarded};
use twohands_py_boundary::boundary;

/// A timed trajectory along a blended path, at rest at both ends.
#[pyclass(name = "Trajectory", module = "twohands._core", frozen)]
pub struct PyTrajectory {
    inner: TimedTrajectory,
}

/// Path samples: positions, dq/ds and d²q/ds², one row per arc length.
type PathSamples<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// Times, positions, velocities and accelerations.
type Sampled<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

fn rows<'py>(py: Python<'py>, values: Vec<f64>, columns: usize) -> Bound<'py, PyArray2<f64>> {
    let count = values.len() / columns.max(1);
    Array2::from_shape_vec((count, columns), values).expect("rows of `columns` values").into_pyarray(py)
}

fn sampled(py: Python<'_>, samples: Samples, joints: usize) -> Sampled<'_> {
    (
        Array1::from_vec(samples.times).into_pyarray(py),
        rows(py, samples.positions, joints),
        rows(py, samples.velocities, joints),
        rows(py, samples.accelerations, joints),
    )
}

#[boundary]
#[pymethods]
impl PyTrajectory {
    /// Duration in seconds (0 for a single waypoint).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    #[getter]
    fn joints(&self) -> usize {
        self.inner.joints()
    }

    /// Length of the blended path (joint-space arc length).
    #[getter]
    fn path_length(&self) -> f64 {
        self.inner.path().length()
    }

    /// Constant-acceleration pieces of the time law.
    #[getter]
    fn pieces(&self) -> usize {
        self.inner.pieces()
    }

    /// Path positions where the trajectory is at rest: 0, unblended corners, the path length.
    #[getter]
    fn rests(&self) -> Vec<f64> {
        self.inner.path().rests().to_vec()
    }

    /// (times, positions, velocities, accelerations) at `times` (clamped to [0, duration]).
    fn sample<'py>(&self, py: Python<'py>, times: PyReadonlyArray1<'py, f64>) -> PyResult<Sampled<'py>> {
        let count = times.len();
        let times = vector(&times, "times", count)?;
        let samples = detached(py, || self.inner.sample(times))?;
        Ok(sampled(py, samples, self.inner.joints()))
    }

    /// (times, positions, velocities, accelerations) every `dt` seconds from 0, and at the end.
    fn sample_uniform<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<Sampled<'py>> {
        let samples = detached(py, || self.inner.sample_uniform(dt))?;
        Ok(sampled(py, samples, self.inner.joints()))
    }

    /// (positions, dq/ds, d²q/ds²) of the blended path at arc lengths `s` (clamped to the path).
    fn path_sample<'py>(&self, py: Python<'py>, s: PyReadonlyArray1<'py, f64>) -> PyResult<PathSamples<'py>> {
        let count = s.len();
        let s = vector(&s, "s", count)?;
        let path = self.inner.path();
        let n = path.joints();
        let (mut q, mut tangent, mut curvature) = (vec![0.0; count * n], vec![0.0; count * n], vec![0.0; count * n]);
        guarded(|| {
            twohands_core::error::check_finite("s", s)?;
            for (i, &value) in s.iter().enumerate() {
                let value = value.clamp(0.0, path.length());
                let segment = path.segment_at(value);
                let row = i * n..(i + 1) * n;
                path.position(segment, value, &mut q[row.clone()]);
                path.derivatives(segment, value, &mut tangent[row.clone()], &mut curvature[row]);
            }
            Ok(())
        })?;
        Ok((rows(py, q, n), rows(py, tangent, n), rows(py, curvature, n)))
    }
}

/// The time-optimal trajectory through `waypoints` (N, n) within per-joint limits (n,).
#[boundary]
#[pyfunction]
#[pyo3(signature = (waypoints, velocity_limits, acceleration_limits, max_deviation = 0.05, path_step = 1e-3))]
pub fn time_parameterize(
    py: Python<'_>,
    waypoints: PyReadonlyArray2<'_, f64>,
    velocity_limits: PyReadonlyArray1<'_, f64>,
    acceleration_limits: PyReadonlyArray1<'_, f64>,
    max_deviation: f64,
    path_step: f64,
) -> PyResult<PyTrajectory> {
    let columns = waypoints.shape()[1];
    let velocity = vector(&velocity_limits, "velocity_limits", columns)?.to_vec();
    let acceleration = vector(&acceleration_limits, "acceleration_limits", columns)?.to_vec();
    let (points, _) = matrix(&waypoints, "waypoints", columns)?;
    let settings = TimeOptimalSettings { max_deviation, path_step };
    let inner = detached(py, || trajectory::time_parameterize(points, &JointLimits::new(velocity, acceleration)?, &settings))?;
    Ok(PyTrajectory { inner })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(time_parameterize, m)?)?;
    Ok(())
}
