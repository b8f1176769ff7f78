//! The reachability map: incremental building (for progress bars), queries and storage arrays.

use std::sync::{Arc, Mutex};

use nalgebra::Vector3;
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use twohands_core::model::ArmId;
use twohands_core::reach::{self, ArmReach, KeepAll, ReachBuilder, ReachMap, ReachSettings, VoxelGrid};

use crate::arrays::matrix;
use crate::collision::PyCollisionChecker;
use crate::errors::{detached, guarded};
use crate::locks;
use crate::robot::PyRobot;
use twohands_py_boundary::boundary;

#[pyclass(name = "ReachBuilder", module = "twohands._core", frozen)]
pub struct PyReachBuilder {
    builder: Mutex<Option<ReachBuilder>>,
}

/// The voxel grid of a map: its lower corner, voxel edge and voxel counts.
#[pyclass(name = "VoxelGrid", module = "twohands._core", frozen, get_all)]
pub struct PyVoxelGrid {
    /// The grid's lower corner (m).
    origin: [f64; 3],
    /// The voxel edge (m).
    resolution: f64,
    /// Voxels along x, y and z.
    dims: [usize; 3],
}

impl From<&VoxelGrid> for PyVoxelGrid {
    fn from(grid: &VoxelGrid) -> Self {
        Self { origin: grid.origin, resolution: grid.resolution, dims: grid.dims }
    }
}

#[boundary]
#[pymethods]
impl PyVoxelGrid {
    fn __repr__(&self) -> String {
        format!("VoxelGrid(origin={:?}, resolution={}, dims={:?})", self.origin, self.resolution, self.dims)
    }
}

impl PyReachBuilder {
    fn with<T>(&self, f: impl FnOnce(&mut ReachBuilder) -> T) -> PyResult<T> {
        let mut guard = locks::lock(&self.builder, "reach builder")?;
        let builder = guard.as_mut().ok_or_else(|| PyRuntimeError::new_err("reach builder already finished"))?;
        Ok(f(builder))
    }
}

#[boundary]
#[pymethods]
impl PyReachBuilder {
    /// With `checker`, samples where an arm hits itself or the torso are left out.
    #[new]
    #[pyo3(signature = (robot, resolution, samples_per_arm, seed, checker = None))]
    fn new(py: Python<'_>, robot: &PyRobot, resolution: f64, samples_per_arm: usize, seed: u64, checker: Option<&PyCollisionChecker>) -> PyResult<Self> {
        let robot = robot.inner.clone();
        let filter: Arc<dyn reach::SampleFilter> = match checker {
            Some(checker) => Arc::new(reach::SelfCollisionFilter::new(&*checker.snapshot()?)),
            None => Arc::new(KeepAll),
        };
        let builder = detached(py, move || ReachBuilder::new(robot, ReachSettings { resolution, samples_per_arm, seed }, filter))?;
        Ok(Self { builder: Mutex::new(Some(builder)) })
    }

    #[getter]
    fn total_chunks(&self) -> PyResult<usize> {
        self.with(|b| b.total_chunks())
    }

    fn grid(&self) -> PyResult<PyVoxelGrid> {
        self.with(|b| PyVoxelGrid::from(b.grid()))
    }

    /// Samples the next `chunks` chunks of arm 0 (left) or 1 (right); returns the number done.
    fn add_chunks(&self, py: Python<'_>, arm: usize, chunks: usize) -> PyResult<usize> {
        guarded(|| ArmId::from_index(arm))?;
        let mut guard = locks::lock(&self.builder, "reach builder")?;
        let builder = guard.as_mut().ok_or_else(|| PyRuntimeError::new_err("reach builder already finished"))?;
        detached(py, || Ok(builder.add_chunks(arm, chunks)))
    }

    /// The configurations (S, dof) that chunk `chunk` of `arm` samples.
    fn chunk_configurations<'py>(&self, py: Python<'py>, arm: usize, chunk: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guarded(|| ArmId::from_index(arm))?;
        let (flat, dof) = self.with(|b| (b.chunk_configurations(arm, chunk), b.dof(arm)))?;
        Ok(numpy::ndarray::Array2::from_shape_vec((flat.len() / dof, dof), flat).expect("rows of dof").into_pyarray(py))
    }

    fn finish(&self, py: Python<'_>) -> PyResult<PyReachMap> {
        let builder = self
            .builder
            .lock()
            .map_err(|_| PyRuntimeError::new_err("reach builder poisoned by an earlier panic"))?
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("reach builder already finished"))?;
        let map = detached(py, move || Ok(builder.finish()))?;
        Ok(PyReachMap { inner: Arc::new(map) })
    }
}

#[pyclass(name = "ReachMap", module = "twohands._core", frozen)]
pub struct PyReachMap {
    pub inner: Arc<ReachMap>,
}

fn arm_index(map: &ReachMap, name: &str) -> PyResult<usize> {
    guarded(|| map.arm_index(name))
}

#[boundary]
#[pymethods]
impl PyReachMap {
    /// Rebuilds a map from stored arrays (flat, in grid order).
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        origin: [f64; 3],
        resolution: f64,
        dims: [usize; 3],
        arm_names: [String; 2],
        samples_per_arm: usize,
        seed: u64,
        filter: String,
        counts: [PyReadonlyArray1<'_, u32>; 2],
        manipulability: [PyReadonlyArray1<'_, f64>; 2],
        directions: [PyReadonlyArray1<'_, u64>; 2],
        rejected: [u64; 2],
    ) -> PyResult<Self> {
        let grid = VoxelGrid { origin, resolution, dims };
        fn owned<T: numpy::Element + Copy>(array: &PyReadonlyArray1<'_, T>, name: &str, arm: usize) -> PyResult<Vec<T>> {
            array.as_slice().map(<[T]>::to_vec).map_err(|_| PyValueError::new_err(format!("{name}[{arm}]: expected a contiguous array")))
        }
        let mut arms = Vec::new();
        for a in 0..2 {
            arms.push(ArmReach {
                counts: owned(&counts[a], "counts", a)?,
                manipulability: owned(&manipulability[a], "manipulability", a)?,
                directions: owned(&directions[a], "directions", a)?,
                rejected_samples: rejected[a],
            });
        }
        let arms: [ArmReach; 2] = arms.try_into().expect("two arms");
        let map = guarded(|| ReachMap::from_parts(grid, arms, arm_names, samples_per_arm, seed, filter))?;
        Ok(Self { inner: Arc::new(map) })
    }

    fn grid(&self) -> PyVoxelGrid {
        PyVoxelGrid::from(&self.inner.grid)
    }

    #[getter]
    fn arm_names(&self) -> Vec<String> {
        self.inner.arm_names.to_vec()
    }
    #[getter]
    fn samples_per_arm(&self) -> usize {
        self.inner.samples_per_arm
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    #[getter]
    fn filter(&self) -> String {
        self.inner.filter.clone()
    }

    fn rejected_samples(&self, arm: &str) -> PyResult<u64> {
        Ok(self.inner.arms[arm_index(&self.inner, arm)?].rejected_samples)
    }

    fn counts<'py>(&self, py: Python<'py>, arm: &str) -> PyResult<Bound<'py, PyArray1<u32>>> {
        Ok(self.inner.arms[arm_index(&self.inner, arm)?].counts.clone().into_pyarray(py))
    }

    fn manipulability<'py>(&self, py: Python<'py>, arm: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.inner.arms[arm_index(&self.inner, arm)?].manipulability.clone().into_pyarray(py))
    }

    fn directions<'py>(&self, py: Python<'py>, arm: &str) -> PyResult<Bound<'py, PyArray1<u64>>> {
        Ok(self.inner.arms[arm_index(&self.inner, arm)?].directions.clone().into_pyarray(py))
    }

    fn reachable_voxels(&self, arm: &str) -> PyResult<usize> {
        Ok(self.inner.reachable_voxels(arm_index(&self.inner, arm)?))
    }

    fn both_reachable_voxels(&self) -> usize {
        self.inner.both_reachable_voxels()
    }

    fn reachability_change(&self, other: &PyReachMap, arm: &str) -> PyResult<f64> {
        let index = arm_index(&self.inner, arm)?;
        guarded(|| self.inner.reachability_change(&other.inner, index))
    }

    /// Per point (N, 3): sample count, mean manipulability and direction mask of the voxel.
    #[allow(clippy::type_complexity)]
    fn query<'py>(
        &self,
        py: Python<'py>,
        arm: &str,
        points: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<u32>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<u64>>)> {
        let index = arm_index(&self.inner, arm)?;
        let (flat, rows) = matrix(&points, "points", 3)?;
        let map = &self.inner;
        let mut counts = Array1::<u32>::zeros(rows);
        let mut values = Array1::<f64>::zeros(rows);
        let mut masks = Array1::<u64>::zeros(rows);
        for r in 0..rows {
            let p = Vector3::new(flat[3 * r], flat[3 * r + 1], flat[3 * r + 2]);
            counts[r] = map.count_at(index, &p);
            values[r] = map.manipulability_at(index, &p);
            masks[r] = map.directions_at(index, &p);
        }
        Ok((counts.into_pyarray(py), values.into_pyarray(py), masks.into_pyarray(py)))
    }

    /// The 64 approach-direction bins (64, 3).
    fn direction_bins<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let flat: Vec<f64> = self.inner.bins.directions.iter().flatten().copied().collect();
        numpy::ndarray::Array2::from_shape_vec((flat.len() / 3, 3), flat).expect("64 x 3").into_pyarray(py)
    }

    /// Mask of the bins within `angle` radians of `axis`.
    fn cone_mask(&self, axis: [f64; 3], angle: f64) -> PyResult<u64> {
        let v = Vector3::from(axis);
        if !(v.norm() > 1e-12 && v.iter().all(|x| x.is_finite()) && angle.is_finite()) {
            return Err(PyValueError::new_err(format!("axis: expected a finite non-zero vector and a finite angle, got {axis:?}, {angle}")));
        }
        Ok(self.inner.bins.cone_mask(&v, angle))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyReachBuilder>()?;
    m.add_class::<PyReachMap>()?;
    m.add_class::<PyVoxelGrid>()?;
    m.add("DIRECTION_BINS", reach::DIRECTION_BINS)?;
    m.add("CHUNK_SAMPLES", reach::CHUNK_SAMPLES)?;
    Ok(())
}
