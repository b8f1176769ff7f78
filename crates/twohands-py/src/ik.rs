//! Inverse kinematics of one arm: `_core.ArmIk`, and the `IkError` exception.
#![allow(clippy::type_complexity)]

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::prelude::*;
use twohands_core::ik::{self, AnalyticSrsIk, IkSettings, IkSolver, NumericIk, Seeds};
use twohands_core::math::Frame;
use twohands_core::model::ArmChain;
use twohands_core::Error;

use crate::arrays::{matrix, vector};
use crate::counts::count;
use crate::errors::{detached, guarded, to_py, TwohandsError};
use crate::robot::PyRobot;
use twohands_py_boundary::boundary;

create_exception!(_core, IkError, TwohandsError, "No inverse-kinematics solution for a target pose (out of reach, or none within the joint limits).");

/// The IK solvers of one arm, built once; per-call settings override the defaults.
#[pyclass(name = "ArmIk", module = "twohands._core", frozen)]
pub struct PyArmIk {
    analytic: std::result::Result<AnalyticSrsIk, String>,
    numeric: NumericIk,
    home: Vec<f64>,
}

impl PyArmIk {
    fn new(chain: &ArmChain, home: Vec<f64>) -> PyResult<Self> {
        let numeric = guarded(|| NumericIk::new(chain, IkSettings::default()))?;
        let analytic = AnalyticSrsIk::new(chain, IkSettings::default()).map_err(|e| match e {
            Error::InvalidInput { message, .. } => message,
            other => other.to_string(),
        });
        Ok(Self { analytic, numeric, home })
    }

    /// A 4x4 target (borrowed) and a seed (given, or home).
    fn target_and_seed<'a>(&self, target: &'a PyReadonlyArray2<'_, f64>, seed: Option<&PyReadonlyArray1<'_, f64>>) -> PyResult<(&'a [f64], Vec<f64>)> {
        let (t, rows) = matrix(target, "target", 4)?;
        if rows != 4 {
            return Err(to_py(Error::shape("target", "a 4x4 homogeneous transform", format!("shape ({rows}, 4)"))));
        }
        let seed = match seed {
            Some(s) => vector(s, "seed", self.chain().dof())?.to_vec(),
            None => self.home.clone(),
        };
        Ok((t, seed))
    }

    fn chain(&self) -> &ArmChain {
        self.numeric.chain()
    }

    /// The solver for `name` with `settings`, borrowed when the settings are the defaults.
    pub(crate) fn solver(&self, name: &str, settings: IkSettings) -> PyResult<Solver<'_>> {
        guarded(|| settings.validate())?;
        let default = settings == IkSettings::default();
        Ok(match name {
            "analytic" => {
                let a =
                    self.analytic.as_ref().map_err(|reason| to_py(Error::invalid("solver", format!("'analytic' is not available for this arm: {reason}"))))?;
                if default {
                    Solver::Borrowed(a)
                } else {
                    let mut a = a.clone();
                    a.settings = settings;
                    Solver::Owned(Box::new(a))
                }
            }
            "numeric" => {
                if default {
                    Solver::Borrowed(&self.numeric)
                } else {
                    let mut n = self.numeric.clone();
                    n.settings = settings;
                    Solver::Owned(Box::new(n))
                }
            }
            "auto" => return self.solver(if self.analytic.is_ok() { "analytic" } else { "numeric" }, settings),
            other => return Err(to_py(Error::invalid("solver", format!("expected 'auto', 'analytic' or 'numeric', got '{other}'")))),
        })
    }
}

/// A cached solver, or a copy with other settings.
pub(crate) enum Solver<'a> {
    Borrowed(&'a (dyn IkSolver + 'static)),
    Owned(Box<dyn IkSolver>),
}

impl std::ops::Deref for Solver<'_> {
    type Target = dyn IkSolver;
    fn deref(&self) -> &(dyn IkSolver + 'static) {
        match self {
            Solver::Borrowed(s) => *s,
            Solver::Owned(s) => &**s,
        }
    }
}

/// `IkSettings` of the core, one object in Python: validated when it is made, so a solve
/// never meets a bad field.
#[pyclass(name = "IkSettings", module = "twohands._core", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyIkSettings {
    pub(crate) inner: IkSettings,
}

#[boundary]
#[pymethods]
impl PyIkSettings {
    /// Every field left out (or None) takes the core's default (docs/ik.md).
    #[new]
    #[pyo3(signature = (*, position_tolerance = None, orientation_tolerance = None, max_iterations = None, max_restarts = None,
                        redundancy_steps = None, random_seed = None, damping_floor = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        position_tolerance: Option<f64>,
        orientation_tolerance: Option<f64>,
        max_iterations: Option<i128>,
        max_restarts: Option<i128>,
        redundancy_steps: Option<i128>,
        random_seed: Option<i128>,
        damping_floor: Option<f64>,
    ) -> PyResult<Self> {
        let d = IkSettings::default();
        let or_default = |field: &str, value: Option<i128>, default: usize, minimum: usize| value.map_or(Ok(default), |v| count(field, v, minimum));
        let random_seed = match random_seed {
            None => d.random_seed,
            Some(v) => u64::try_from(v).map_err(|_| to_py(Error::invalid("random_seed", format!("must be an integer in 0..2^64, got {v}"))))?,
        };
        let inner = IkSettings {
            position_tolerance: position_tolerance.unwrap_or(d.position_tolerance),
            orientation_tolerance: orientation_tolerance.unwrap_or(d.orientation_tolerance),
            max_iterations: or_default("max_iterations", max_iterations, d.max_iterations, 1)?,
            max_restarts: or_default("max_restarts", max_restarts, d.max_restarts, 0)?,
            redundancy_steps: or_default("redundancy_steps", redundancy_steps, d.redundancy_steps, 1)?,
            random_seed,
            damping_floor: damping_floor.unwrap_or(d.damping_floor),
        };
        guarded(|| inner.validate())?;
        Ok(Self { inner })
    }

    #[getter]
    fn position_tolerance(&self) -> f64 {
        self.inner.position_tolerance
    }

    #[getter]
    fn orientation_tolerance(&self) -> f64 {
        self.inner.orientation_tolerance
    }

    #[getter]
    fn max_iterations(&self) -> usize {
        self.inner.max_iterations
    }

    #[getter]
    fn max_restarts(&self) -> usize {
        self.inner.max_restarts
    }

    #[getter]
    fn redundancy_steps(&self) -> usize {
        self.inner.redundancy_steps
    }

    #[getter]
    fn random_seed(&self) -> u64 {
        self.inner.random_seed
    }

    #[getter]
    fn damping_floor(&self) -> f64 {
        self.inner.damping_floor
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "IkSettings(position_tolerance={:e}, orientation_tolerance={:e}, max_iterations={}, max_restarts={}, redundancy_steps={}, random_seed={}, damping_floor={:e})",
            s.position_tolerance, s.orientation_tolerance, s.max_iterations, s.max_restarts, s.redundancy_steps, s.random_seed, s.damping_floor
        )
    }
}

impl PyIkSettings {
    /// The given settings, or the defaults.
    pub(crate) fn or_default(settings: Option<&PyIkSettings>) -> IkSettings {
        settings.map_or_else(IkSettings::default, |s| s.inner.clone())
    }
}

#[boundary]
#[pymethods]
impl PyArmIk {
    /// IK of arm `arm` of a loaded robot, on its own chain.
    #[staticmethod]
    fn from_robot(robot: &PyRobot, arm: &str) -> PyResult<Self> {
        let arm = guarded(|| robot.inner.arm(arm).map(|a| (a.chain.clone(), a.home.clone())))?;
        Self::new(&arm.0, arm.1)
    }

    #[getter]
    fn dof(&self) -> usize {
        self.chain().dof()
    }

    /// Names of the solvers this arm has: always "numeric", and "analytic" first for SRS arms.
    #[getter]
    fn solvers(&self) -> Vec<&'static str> {
        if self.analytic.is_ok() {
            vec!["analytic", "numeric"]
        } else {
            vec!["numeric"]
        }
    }

    /// Why the analytic solver is unavailable, or None.
    #[getter]
    fn analytic_unavailable_reason(&self) -> Option<String> {
        self.analytic.as_ref().err().cloned()
    }

    /// (shoulder–wrist distance range (m), shoulder point, wrist point at q = 0) of an SRS arm.
    fn srs_geometry(&self) -> Option<((f64, f64), [f64; 3], [f64; 3])> {
        self.analytic.as_ref().ok().map(|a| {
            let (s, w) = a.shoulder_and_wrist();
            (a.wrist_reach(), [s[0], s[1], s[2]], [w[0], w[1], w[2]])
        })
    }

    /// Every analytic branch solution within the joint limits at swivel (arm) angle `psi` (k, dof);
    /// with `psi=None`, solutions over `samples` swivel angles spread on the circle, and their angles.
    #[pyo3(signature = (target, psi = None, samples = 64, seed = None))]
    fn analytic_solutions<'py>(
        &self,
        py: Python<'py>,
        target: PyReadonlyArray2<'py, f64>,
        psi: Option<f64>,
        samples: i128,
        seed: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>)> {
        let samples = count("samples", samples, 1)?;
        let analytic =
            self.analytic.as_ref().map_err(|reason| to_py(Error::invalid("solver", format!("'analytic' is not available for this arm: {reason}"))))?;
        let dof = self.chain().dof();
        let (t, seed) = self.target_and_seed(&target, seed.as_ref())?;
        if let Some(p) = psi {
            if !p.is_finite() {
                return Err(to_py(Error::invalid("psi", format!("must be finite, got {p}"))));
            }
        }
        let found = guarded(|| {
            let frame = Frame::from_matrix_row_major("target", t)?;
            Ok(match psi {
                Some(p) => analytic.solutions_at_swivel(&frame, p, &seed).map(|v| v.into_iter().map(|q| (p, q)).collect::<Vec<_>>()),
                None => analytic.enumerate_solutions(&frame, samples, &seed),
            })
        })?;
        let found = found.unwrap_or_default();
        let angles: Vec<f64> = found.iter().map(|(p, _)| *p).collect();
        let flat: Vec<f64> = found.iter().flat_map(|(_, q)| q.iter().copied()).collect();
        let array = numpy::ndarray::Array2::from_shape_vec((found.len(), dof), flat).expect("rows of dof");
        Ok((numpy::IntoPyArray::into_pyarray(array, py), numpy::IntoPyArray::into_pyarray(angles, py)))
    }

    /// One solve; raises IkError when there is no solution. Returns (q, (position error, orientation error, iterations)).
    #[pyo3(signature = (target, seed = None, solver = "auto", settings = None))]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        target: PyReadonlyArray2<'py, f64>,
        seed: Option<PyReadonlyArray1<'py, f64>>,
        solver: &str,
        settings: Option<&PyIkSettings>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, (f64, f64, usize))> {
        let (t, seed) = self.target_and_seed(&target, seed.as_ref())?;
        let solver = self.solver(solver, PyIkSettings::or_default(settings))?;
        let (frame, result) = guarded(|| {
            let frame = Frame::from_matrix_row_major("target", t)?;
            Ok((frame, solver.solve(&frame, &seed, &mut |_| true)?))
        })?;
        match result {
            Ok(solution) => {
                Ok((PyArray1::from_vec(py, solution.q), (solution.stats.position_error, solution.stats.orientation_error, solution.stats.iterations)))
            }
            Err(failure) => Err(IkError::new_err(failure.message(&frame))),
        }
    }

    /// Solves N targets (N, 16) (row-major 4x4 matrices); seeds (N, dof), (1, dof) or None (home).
    /// Returns (solutions (N, dof), NaN rows where it failed; success (N,) bool).
    #[pyo3(signature = (targets, seeds = None, solver = "auto", threads = 0, settings = None))]
    fn solve_batch<'py>(
        &self,
        py: Python<'py>,
        targets: PyReadonlyArray2<'py, f64>,
        seeds: Option<PyReadonlyArray2<'py, f64>>,
        solver: &str,
        threads: i128,
        settings: Option<&PyIkSettings>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<bool>>)> {
        let dof = self.chain().dof();
        let threads = crate::counts::threads(threads)?;
        let (t, rows) = matrix(&targets, "targets", 16)?;
        let seed_rows = match &seeds {
            Some(s) => Some(matrix(s, "seeds", dof)?),
            None => None,
        };
        let seeds = match seed_rows {
            None => Seeds::One(&self.home),
            Some((s, 1)) => Seeds::One(s),
            Some((s, n)) if n == rows => Seeds::PerTarget(s),
            Some((_, n)) => return Err(to_py(Error::shape("seeds", format!("({rows}, {dof}) or (1, {dof})"), format!("({n}, {dof})")))),
        };
        let solver = self.solver(solver, PyIkSettings::or_default(settings))?;
        let solutions = PyArray2::<f64>::zeros(py, [rows, dof], false);
        let success = PyArray1::<bool>::zeros(py, [rows], false);
        {
            let mut q = solutions.readwrite();
            let mut ok = success.readwrite();
            let q = q.as_slice_mut().expect("fresh arrays are contiguous");
            let ok = ok.as_slice_mut().expect("fresh arrays are contiguous");
            let solver: &dyn IkSolver = &*solver;
            detached(py, || ik::ik_batch(solver, t, seeds, q, ok, threads, |_, _| true))?;
        }
        Ok((solutions, success))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("IkError", m.py().get_type::<IkError>())?;
    m.add_class::<PyIkSettings>()?;
    m.add_class::<PyArmIk>()?;
    Ok(())
}
