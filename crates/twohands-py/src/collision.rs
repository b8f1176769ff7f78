//! The collision checker: built from a robot (with cached spheres and ACM), obstacles, held objects.
//! The Python `CollisionChecker` subclasses it: the checks its instances call are these methods,
//! which take array-likes, arm names and the checker's default mode themselves.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, RwLock};

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use twohands_core::collision::{
    self, AcmSettings, CheckMode, CollisionChecker, CollisionModelCache, MotionCheck, Obstacle, Primitive, SphereModelSettings, TriangleMesh,
};
use twohands_core::math::Frame;
use twohands_core::parallel::Threads;
use twohands_core::Error;

use crate::arrays::{float_rows, float_vector, matrix, rows_slice, with_vector};
use crate::counts::{count, threads};
use crate::errors::{detached, guarded};
use crate::ik::{IkError, PyArmIk, PyIkSettings};
use crate::locks;
use crate::robot::PyRobot;
use twohands_core::ik::{self, ArmTarget, CollisionFreeSettings, Ranking};
use twohands_core::model::ArmId;
use twohands_py_boundary::boundary;

pub(crate) type MeshArrays<'py> = (PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, i64>);
/// An obstacle as the Python wrapper passes it: name, shape kind, parameters, row-major pose, mesh.
type ObstacleArguments<'py> = (String, String, Vec<f64>, Vec<f64>, Option<MeshArrays<'py>>);
/// Batched IK: one solution per target (rows), and which targets were solved.
type IkBatch<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<bool>>);

fn triangle_mesh(vertices: &PyReadonlyArray2<'_, f64>, faces: &PyReadonlyArray2<'_, i64>, field: &str) -> PyResult<TriangleMesh> {
    if vertices.shape()[1] != 3 || faces.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!("{field}: expected vertices (N, 3) and faces (M, 3)")));
    }
    let v = rows_slice(vertices, &format!("{field} vertices"))?;
    let f = rows_slice(faces, &format!("{field} faces"))?;
    if f.iter().any(|&i| i < 0 || i > u32::MAX as i64) {
        return Err(PyValueError::new_err(format!("{field}: face indices must be non-negative")));
    }
    Ok(TriangleMesh::new(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(), f.chunks_exact(3).map(|c| [c[0] as u32, c[1] as u32, c[2] as u32]).collect()))
}

/// A shape from the Python side, parsed by the core (`Primitive::from_spec`).
pub(crate) fn primitive(kind: &str, params: &[f64], mesh: Option<MeshArrays<'_>>, field: &str) -> PyResult<Primitive> {
    let mesh = mesh.map(|(v, f)| triangle_mesh(&v, &f, field)).transpose()?;
    guarded(|| Primitive::from_spec(field, kind, params, mesh))
}

fn pose16(values: &[f64], field: &str) -> PyResult<Frame> {
    guarded(|| Frame::from_matrix_row_major(field, values))
}

#[pyclass(name = "CollisionChecker", module = "twohands._core", frozen, subclass)]
pub struct PyCollisionChecker {
    inner: RwLock<CollisionChecker>,
    cache_json: String,
    /// Workspace reused by single calls (configurations and segments), so that they allocate
    /// nothing; a motion check's workspace also remembers arms it proved free (see
    /// `collision::check_motion`), which then carries over from call to call.
    scratch: std::sync::Mutex<Option<Workspace>>,
    exact_by_default: std::sync::atomic::AtomicBool,
    /// The checker's joint count, fixed by its robot.
    dof: usize,
}

/// Batches of motions this small run on the checker's reused workspace, without releasing the GIL.
const SMALL_BATCH: usize = 8;

/// The checker's workspace, with the scratch state of motion checks.
struct Workspace {
    data: twohands_core::collision::CheckerData,
    state: Vec<f64>,
}

impl PyCollisionChecker {
    /// The mode named, or the checker's default one.
    fn mode_or_default(&self, mode: Option<&str>) -> PyResult<CheckMode> {
        match mode {
            Some(name) => self::mode(name),
            None if self.exact_by_default.load(std::sync::atomic::Ordering::Relaxed) => Ok(CheckMode::Exact),
            None => Ok(CheckMode::Fast),
        }
    }

    /// A motion check's settings, validated (errors name `max_step` or `depth_tolerance`).
    fn motion_check(&self, max_step: f64, mode: Option<&str>, continuous: bool, depth_tolerance: f64) -> PyResult<MotionCheck> {
        let mode = self.mode_or_default(mode)?;
        let motion = if continuous { MotionCheck::continuous(max_step, mode, depth_tolerance) } else { MotionCheck::discrete(max_step, mode) };
        guarded(|| motion.validate().map(|()| motion))
    }

    /// Runs `f` on the reused workspace (made on first use), the checker read-locked.
    fn with_workspace<T>(&self, f: impl FnOnce(&CollisionChecker, &mut Workspace) -> PyResult<T>) -> PyResult<T> {
        let checker = self.read()?;
        let mut scratch = self.scratch.lock().map_err(|_| PyRuntimeError::new_err("collision workspace poisoned"))?;
        let workspace = scratch.get_or_insert_with(|| Workspace { data: checker.data(), state: Vec::with_capacity(self.dof) });
        f(&checker, workspace)
    }

    pub(crate) fn read(&self) -> PyResult<std::sync::RwLockReadGuard<'_, CollisionChecker>> {
        locks::read(&self.inner, "collision checker")
    }
    fn write(&self) -> PyResult<std::sync::RwLockWriteGuard<'_, CollisionChecker>> {
        locks::write(&self.inner, "collision checker")
    }
}

fn mode(name: &str) -> PyResult<CheckMode> {
    guarded(|| CheckMode::parse(name))
}

#[boundary]
#[pymethods]
impl PyCollisionChecker {
    /// `meshes` maps each collision mesh path of the URDF to (vertices, faces); `cache_json` is a
    /// previous `cache_json` (reused when it fits the robot and settings).
    #[new]
    #[pyo3(signature = (robot, max_error, gripper_max_error, acm_samples, acm_seed, meshes, cache_json = None, disabled_pairs = Vec::new()))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: &PyRobot,
        max_error: f64,
        gripper_max_error: f64,
        acm_samples: usize,
        acm_seed: u64,
        meshes: HashMap<PathBuf, MeshArrays<'_>>,
        cache_json: Option<String>,
        disabled_pairs: Vec<(String, String)>,
    ) -> PyResult<Self> {
        let mut loaded: HashMap<PathBuf, TriangleMesh> = HashMap::new();
        for (path, (v, f)) in &meshes {
            loaded.insert(path.clone(), triangle_mesh(v, f, &format!("meshes['{}']", path.display()))?);
        }
        let robot = robot.inner.clone();
        let cache: Option<CollisionModelCache> = cache_json.and_then(|text| serde_json::from_str(&text).ok());
        let (checker, cache) = detached(py, move || {
            let loader = |path: &std::path::Path, scale: [f64; 3]| -> twohands_core::Result<TriangleMesh> {
                let mesh = loaded.get(path).ok_or_else(|| Error::invalid("meshes", format!("no vertices given for mesh {}", path.display())))?;
                Ok(mesh.scaled(scale))
            };
            let spheres = SphereModelSettings { max_error, gripper_max_error };
            let acm = AcmSettings { samples: acm_samples, seed: acm_seed };
            let (bodies, acm, cache) = collision::build_collision_model(&robot, &spheres, &acm, &loader, cache.as_ref(), &disabled_pairs)?;
            Ok((CollisionChecker::build(robot, bodies, acm)?, cache))
        })?;
        let cache_json = serde_json::to_string(&cache).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let dof = checker.dof();
        Ok(Self {
            inner: RwLock::new(checker),
            cache_json,
            scratch: std::sync::Mutex::new(None),
            exact_by_default: std::sync::atomic::AtomicBool::new(false),
            dof,
        })
    }

    #[getter]
    fn cache_json(&self) -> String {
        self.cache_json.clone()
    }

    #[getter]
    fn dof(&self) -> PyResult<usize> {
        Ok(self.read()?.dof())
    }

    #[getter]
    fn sphere_count(&self) -> PyResult<usize> {
        Ok(self.read()?.scene().sphere_count())
    }

    /// Per collision body: name, whether it moves, whether it is a gripper link, its sphere count
    /// and its measured over-approximation (m).
    fn sphere_report(&self) -> PyResult<Vec<PyBodySpheres>> {
        let checker = self.read()?;
        Ok(checker
            .scene()
            .bodies()
            .iter()
            .map(|b| PyBodySpheres {
                name: b.name.clone(),
                moving: b.anchor != collision::Anchor::Static,
                gripper: b.is_gripper,
                spheres: b.spheres.len(),
                max_error: b.sphere_error,
            })
            .collect())
    }

    /// Pairs never checked, with why: adjacent, always, never, static or user.
    fn allowed_pairs(&self) -> PyResult<HashMap<(String, String), String>> {
        let checker = self.read()?;
        Ok(checker.scene().acm().pairs.iter().map(|(k, v)| (k.clone(), format!("{v:?}").to_lowercase())).collect())
    }

    /// Replaces the obstacles: (name, type, params, pose 4x4 flat, optional (vertices, faces)).
    fn _set_obstacles(&self, obstacles: Vec<ObstacleArguments<'_>>) -> PyResult<()> {
        let mut built = Vec::new();
        for (name, kind, params, pose, mesh) in obstacles {
            let field = format!("obstacles['{name}']");
            let shape = primitive(&kind, &params, mesh, &field)?;
            let pose = pose16(&pose, &format!("{field}.pose"))?;
            built.push(guarded(|| Obstacle::new(&name, shape, pose))?);
        }
        self.write()?.set_obstacles(built);
        Ok(())
    }

    #[getter]
    fn obstacle_names(&self) -> PyResult<Vec<String>> {
        Ok(self.read()?.scene().obstacles().iter().map(|o| o.name.clone()).collect())
    }

    /// Holds a shape (type, params, optional mesh: see `Primitive::from_spec`) in `arm`'s gripper.
    #[pyo3(signature = (arm, name, kind, params, object_in_tcp, max_error = 0.005, mesh = None))]
    #[allow(clippy::too_many_arguments)]
    fn _attach(
        &self,
        arm: &str,
        name: String,
        kind: String,
        params: Vec<f64>,
        object_in_tcp: Vec<f64>,
        max_error: f64,
        mesh: Option<MeshArrays<'_>>,
    ) -> PyResult<()> {
        let arm = guarded(|| ArmId::parse(arm))?;
        let shape = primitive(&kind, &params, mesh, "object")?;
        let pose = pose16(&object_in_tcp, "object_in_tcp")?;
        let mut checker = self.write()?;
        guarded(|| checker.attach(arm, &name, shape, pose, max_error))
    }

    /// Lets go of what `arm` ("left" or "right") holds.
    fn detach(&self, arm: &str) -> PyResult<()> {
        let arm = guarded(|| ArmId::parse(arm))?;
        self.write()?.detach(arm);
        Ok(())
    }

    /// The mode of calls that name none: "fast" or "exact".
    #[getter]
    fn get_mode(&self) -> &'static str {
        if self.exact_by_default.load(std::sync::atomic::Ordering::Relaxed) {
            "exact"
        } else {
            "fast"
        }
    }

    #[setter]
    fn set_mode(&self, name: &str) -> PyResult<()> {
        let exact = mode(name)? == CheckMode::Exact;
        self.exact_by_default.store(exact, std::sync::atomic::Ordering::Relaxed);
        Ok(())
    }

    /// Whether configuration `q` (any array-like of the checker's `dof` values) collides.
    #[pyo3(signature = (q, mode = None))]
    fn in_collision(&self, q: &Bound<'_, PyAny>, mode: Option<&str>) -> PyResult<bool> {
        let mode = self.mode_or_default(mode)?;
        // Converted before any lock is taken.
        let array = float_vector(q, "q", self.dof)?;
        self.with_workspace(|checker, workspace| {
            with_vector(&array, "q", self.dof, |q| {
                guarded(|| {
                    checker.scene().check_configuration(q)?;
                    Ok(checker.in_collision(&mut workspace.data, q, mode))
                })
            })
        })
    }

    /// Whether the segment from `start` to `end` collides at any state interpolated every
    /// `max_step` (largest joint step): one segment, in a few microseconds, for planners that
    /// check their motions one at a time (the GIL is kept and the checker's workspace reused).
    /// Runs of segments that hold one arm still check that arm once (the checker remembers it
    /// from call to call).
    ///
    /// With `continuous`, every configuration between the states too: the segment is free only
    /// if no contact deeper than `depth_tolerance` metres lies anywhere on it (about 3.5x the
    /// cost of a discrete check; docs/collision.md).
    #[pyo3(signature = (start, end, max_step = 0.02, mode = None, continuous = false, depth_tolerance = MotionCheck::DEPTH_TOLERANCE))]
    #[allow(clippy::too_many_arguments)]
    fn check_motion(
        &self,
        start: &Bound<'_, PyAny>,
        end: &Bound<'_, PyAny>,
        max_step: f64,
        mode: Option<&str>,
        continuous: bool,
        depth_tolerance: f64,
    ) -> PyResult<bool> {
        let motion = self.motion_check(max_step, mode, continuous, depth_tolerance)?;
        let (start, end) = (float_vector(start, "start", self.dof)?, float_vector(end, "end", self.dof)?);
        self.with_workspace(|checker, workspace| {
            with_vector(&start, "start", self.dof, |start| {
                with_vector(&end, "end", self.dof, |end| {
                    guarded(|| {
                        checker.scene().check_joint_values("start", start, 0)?;
                        checker.scene().check_joint_values("end", end, 0)?;
                        Ok(collision::check_motion(checker, &mut workspace.data, start, end, &motion, &mut workspace.state).1)
                    })
                })
            })
        })
    }

    /// Whether `arm` ("left" or "right") at `q_arm` hits itself or the torso, the other arm and
    /// the world ignored: the samples the reachability map leaves out.
    #[pyo3(signature = (arm, q_arm, mode = "exact"))]
    fn arm_self_collision(&self, arm: &str, q_arm: &Bound<'_, PyAny>, mode: &str) -> PyResult<bool> {
        let arm = guarded(|| ArmId::parse(arm))?;
        let mode = self::mode(mode)?;
        let checker = self.read()?;
        let q_arm = float_vector(q_arm, "q", checker.scene().layout().arm_dof(arm))?;
        let q_arm = q_arm.readonly();
        let q_arm = q_arm.as_slice()?;
        guarded(|| {
            let mut data = checker.data();
            checker.arm_self_collision(&mut data, arm, q_arm, mode)
        })
    }

    /// Every colliding pair at `q`, by link, obstacle or object name.
    #[pyo3(signature = (q, mode = None))]
    fn collisions(&self, q: &Bound<'_, PyAny>, mode: Option<&str>) -> PyResult<Vec<(String, String)>> {
        let mode = self.mode_or_default(mode)?;
        let q = float_vector(q, "q", self.dof)?;
        let q = q.readonly();
        let q = q.as_slice()?;
        let checker = self.read()?;
        guarded(|| {
            checker.scene().check_configuration(q)?;
            let mut data = checker.data();
            Ok(checker.all_collisions(&mut data, q, mode).into_iter().map(|(a, b)| (checker.part_name(a), checker.part_name(b))).collect())
        })
    }

    /// In-collision flags (N,) for configurations (N, dof). `threads=0` uses all cores.
    #[pyo3(signature = (configurations, mode = None, threads = 0))]
    fn check_batch<'py>(&self, py: Python<'py>, configurations: &Bound<'py, PyAny>, mode: Option<&str>, threads: i128) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let mode = self.mode_or_default(mode)?;
        let threads = self::threads(threads)?;
        let configurations = float_rows(configurations, "configurations", self.dof)?;
        let configurations = configurations.readonly();
        let (q, rows) = matrix(&configurations, "configurations", self.dof)?;
        let checker = self.read()?;
        let mut out = vec![false; rows];
        detached(py, || collision::check_batch(&checker, q, mode, threads, &mut out))?;
        Ok(out.into_pyarray(py))
    }

    /// Per segment, whether any state interpolated every `max_step` (largest joint step)
    /// collides; with `continuous`, any configuration on it (see `check_motion`).
    #[pyo3(signature = (starts, ends, max_step = 0.02, mode = None, threads = 0, continuous = false, depth_tolerance = MotionCheck::DEPTH_TOLERANCE))]
    #[allow(clippy::too_many_arguments)]
    fn check_motions<'py>(
        &self,
        py: Python<'py>,
        starts: &Bound<'py, PyAny>,
        ends: &Bound<'py, PyAny>,
        max_step: f64,
        mode: Option<&str>,
        threads: i128,
        continuous: bool,
        depth_tolerance: f64,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        Ok(self.check_motions_counted(py, starts, ends, max_step, mode, threads, continuous, depth_tolerance)?.0)
    }

    /// As `check_motions`, also returning the number of interpolated states checked (in
    /// continuous checks, of the fine states, no farther apart than `depth_tolerance`).
    #[pyo3(signature = (starts, ends, max_step = 0.02, mode = None, threads = 0, continuous = false, depth_tolerance = MotionCheck::DEPTH_TOLERANCE))]
    #[allow(clippy::too_many_arguments)]
    fn check_motions_counted<'py>(
        &self,
        py: Python<'py>,
        starts: &Bound<'py, PyAny>,
        ends: &Bound<'py, PyAny>,
        max_step: f64,
        mode: Option<&str>,
        threads: i128,
        continuous: bool,
        depth_tolerance: f64,
    ) -> PyResult<(Bound<'py, PyArray1<bool>>, usize)> {
        let motion = self.motion_check(max_step, mode, continuous, depth_tolerance)?;
        let threads = self::threads(threads)?;
        // Converted before any lock is taken.
        let (starts, ends) = (float_rows(starts, "starts", self.dof)?, float_rows(ends, "ends", self.dof)?);
        let (starts, ends) = (starts.readonly(), ends.readonly());
        let (a, rows) = matrix(&starts, "starts", self.dof)?;
        let (b, rows_b) = matrix(&ends, "ends", self.dof)?;
        if rows != rows_b {
            return Err(PyValueError::new_err(format!("ends: expected {rows} rows like starts, got {rows_b}")));
        }
        let mut out = vec![false; rows];
        let states = if rows <= SMALL_BATCH {
            // Microseconds of work: on the reused workspace (a new one costs more than a few
            // segments), with the GIL kept, as single calls do.
            self.with_workspace(|checker, workspace| {
                guarded(|| collision::check_motions_in(checker, &mut workspace.data, &mut workspace.state, a, b, &motion, &mut out))
            })?
        } else {
            let checker = self.read()?;
            detached(py, || collision::check_motions(&checker, a, b, &motion, threads, &mut out))?
        };
        Ok((out.into_pyarray(py), states))
    }

    /// The sphere model placed at `q`: (body names, centres (S, 3), radii (S,)).
    #[allow(clippy::type_complexity)]
    fn world_spheres<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<(Vec<String>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>)> {
        let q = float_vector(q, "q", self.dof)?;
        let q = q.readonly();
        let q = q.as_slice()?;
        let checker = self.read()?;
        let spheres = guarded(|| {
            checker.scene().check_configuration(q)?;
            let mut data = checker.data();
            Ok(checker.world_spheres(&mut data, q))
        })?;
        let names = spheres.iter().map(|s| s.0.clone()).collect();
        let centres: Vec<f64> = spheres.iter().flat_map(|s| [s.1.x, s.1.y, s.1.z]).collect();
        let radii: Vec<f64> = spheres.iter().map(|s| s.2).collect();
        let centres = numpy::ndarray::Array2::from_shape_vec((radii.len(), 3), centres).expect("rows of 3");
        Ok((names, centres.into_pyarray(py), radii.into_pyarray(py)))
    }

    /// The smallest exact distance (m) between any checked pair at `q`, with the pair (0 in contact).
    fn min_distance(&self, q: &Bound<'_, PyAny>) -> PyResult<(f64, Option<(String, String)>)> {
        let q = float_vector(q, "q", self.dof)?;
        let q = q.readonly();
        let q = q.as_slice()?;
        let checker = self.read()?;
        guarded(|| {
            checker.scene().check_configuration(q)?;
            let mut data = checker.data();
            let (d, parts) = checker.min_distance(&mut data, q);
            Ok((d, parts.map(|(a, b)| (checker.part_name(a), checker.part_name(b)))))
        })
    }

    /// Collision-free IK solutions of `arm` for `target` (4x4), the other arm at `other_q` (None:
    /// home), from `seed` (None: home), best first.
    #[pyo3(signature = (arm_ik, arm, target, other_q, seed, solver, ik_settings, settings))]
    #[allow(clippy::too_many_arguments)]
    fn _ik(
        &self,
        py: Python<'_>,
        arm_ik: &PyArmIk,
        arm: &str,
        target: PyReadonlyArray2<'_, f64>,
        other_q: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        solver: &str,
        ik_settings: Option<&PyIkSettings>,
        settings: &PyCollisionFreeSettings,
    ) -> PyResult<Vec<PyIkSolution>> {
        let arm = guarded(|| ArmId::parse(arm))?;
        let (t, rows) = matrix(&target, "target", 4)?;
        if rows != 4 {
            return Err(PyValueError::new_err(format!("target: expected a 4x4 transform, got ({rows}, 4)")));
        }
        let checker = self.read()?;
        let robot = checker.robot();
        let layout = checker.scene().layout();
        let other_q = match other_q {
            Some(values) => float_vector(values, "other_q", layout.arm_dof(arm.other()))?.to_vec()?,
            None => robot.arms[arm.other().index()].home.clone(),
        };
        let seed = match seed {
            Some(values) => float_vector(values, "seed", layout.arm_dof(arm))?.to_vec()?,
            None => robot.arms[arm.index()].home.clone(),
        };
        let solver = arm_ik.solver(solver, PyIkSettings::or_default(ik_settings))?;
        let settings = settings.inner;
        let result = detached(py, || {
            let target = Frame::from_matrix_row_major("target", t)?;
            checker.scene().check_joint_values("other_q", &other_q, layout.range(arm.other()).start)?;
            twohands_core::error::check_finite("seed", &seed)?;
            let mut data = checker.data();
            let mut workspace = solver.workspace();
            let problem = ArmTarget { arm, target: &target, other_q: &other_q, seed: &seed, stream: 0 };
            Ok(ik::collision_free_solutions(&*solver, &checker, &mut data, &mut workspace, &problem, &settings).map_err(|failure| failure.message(&target)))
        })?;
        match result {
            Ok(solutions) => Ok(solutions
                .into_iter()
                .map(|s| PyIkSolution { q: s.q.into_pyarray(py).unbind(), manipulability: s.manipulability, seed_distance: s.seed_distance })
                .collect()),
            Err(message) => Err(IkError::new_err(format!("no collision-free IK solution: {message}"))),
        }
    }

    /// The best collision-free solution per target (N, 16: row-major 4x4), from seeds (N, dof):
    /// (solutions (N, dof), NaN rows where none was found; success (N,)).
    #[pyo3(signature = (arm_ik, arm, targets, other_q, seeds, solver, ik_settings, settings))]
    #[allow(clippy::too_many_arguments)]
    fn _ik_batch<'py>(
        &self,
        py: Python<'py>,
        arm_ik: &PyArmIk,
        arm: &str,
        targets: PyReadonlyArray2<'py, f64>,
        other_q: Option<&Bound<'py, PyAny>>,
        seeds: PyReadonlyArray2<'py, f64>,
        solver: &str,
        ik_settings: Option<&PyIkSettings>,
        settings: &PyCollisionFreeSettings,
    ) -> PyResult<IkBatch<'py>> {
        let arm = guarded(|| ArmId::parse(arm))?;
        let checker = self.read()?;
        let layout = checker.scene().layout();
        let own = layout.arm_dof(arm);
        let (t, rows) = matrix(&targets, "targets", 16)?;
        let (s, seed_rows) = matrix(&seeds, "seeds", own)?;
        if seed_rows != rows {
            return Err(PyValueError::new_err(format!("seeds: expected {rows} rows like targets, got {seed_rows}")));
        }
        let other_q = match other_q {
            Some(values) => float_vector(values, "other_q", layout.arm_dof(arm.other()))?.to_vec()?,
            None => checker.robot().arms[arm.other().index()].home.clone(),
        };
        let solver = arm_ik.solver(solver, PyIkSettings::or_default(ik_settings))?;
        let settings = settings.inner;
        let mut solutions = vec![f64::NAN; rows * own];
        let mut success = vec![false; rows];
        detached(py, || {
            let frames = (0..rows)
                .map(|i| Frame::from_matrix_row_major(&format!("targets[{i}]"), &t[i * 16..(i + 1) * 16]))
                .collect::<twohands_core::Result<Vec<_>>>()?;
            ik::collision_free_batch(&*solver, &checker, arm, &frames, &other_q, s, &settings, Threads::All, &mut solutions, &mut success)
        })?;
        let solutions = numpy::ndarray::Array2::from_shape_vec((rows, own), solutions).expect("rows of dof");
        Ok((solutions.into_pyarray(py), success.into_pyarray(py)))
    }
}

/// One body of the sphere model (`CollisionChecker.sphere_report`).
#[pyclass(name = "BodySpheres", module = "twohands._core", frozen, get_all)]
pub struct PyBodySpheres {
    name: String,
    /// Whether it moves with an arm (static bodies are checked on their true geometry).
    moving: bool,
    /// Whether it is a gripper link (its cover has its own error budget).
    gripper: bool,
    /// The number of spheres that cover it.
    spheres: usize,
    /// The measured over-approximation of its cover (m).
    max_error: f64,
}

#[boundary]
#[pymethods]
impl PyBodySpheres {
    fn __repr__(&self) -> String {
        let flag = |b: bool| if b { "True" } else { "False" };
        format!(
            "BodySpheres(name='{}', moving={}, gripper={}, spheres={}, max_error={})",
            self.name,
            flag(self.moving),
            flag(self.gripper),
            self.spheres,
            self.max_error
        )
    }
}

/// One collision-free IK solution (`CollisionChecker.ik`).
#[pyclass(name = "IkSolution", module = "twohands._core", frozen, get_all)]
pub struct PyIkSolution {
    /// The arm's joint values.
    q: Py<PyArray1<f64>>,
    manipulability: f64,
    /// Distance to the seed (the largest joint difference, as the ranking measures it).
    seed_distance: f64,
}

#[boundary]
#[pymethods]
impl PyIkSolution {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let q: Vec<f64> = self.q.bind(py).to_vec()?;
        Ok(format!("IkSolution(q={q:?}, manipulability={}, seed_distance={})", self.manipulability, self.seed_distance))
    }
}

/// How collision-free IK searches and ranks its solutions: the core's `CollisionFreeSettings`.
#[pyclass(name = "CollisionFreeSettings", module = "twohands._core", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyCollisionFreeSettings {
    inner: CollisionFreeSettings,
}

#[boundary]
#[pymethods]
impl PyCollisionFreeSettings {
    /// `ranking`: "manipulability" or "seed_distance"; `max_solutions`: distinct solutions to
    /// collect (at least 1); `mode`: how candidates are checked, "exact" or "fast".
    #[new]
    #[pyo3(signature = (*, ranking = "manipulability", max_solutions = 8, mode = "exact"))]
    fn new(ranking: &str, max_solutions: i128, mode: &str) -> PyResult<Self> {
        let inner = CollisionFreeSettings {
            ranking: guarded(|| Ranking::parse(ranking))?,
            max_solutions: count("max_solutions", max_solutions, 1)?,
            mode: self::mode(mode)?,
        };
        Ok(Self { inner })
    }

    #[getter]
    fn ranking(&self) -> &'static str {
        self.ranking_name()
    }

    #[getter]
    fn max_solutions(&self) -> usize {
        self.inner.max_solutions
    }

    #[getter]
    fn mode(&self) -> &'static str {
        self.mode_name()
    }

    fn __repr__(&self) -> String {
        format!("CollisionFreeSettings(ranking='{}', max_solutions={}, mode='{}')", self.ranking_name(), self.inner.max_solutions, self.mode_name())
    }
}

impl PyCollisionFreeSettings {
    fn ranking_name(&self) -> &'static str {
        match self.inner.ranking {
            Ranking::Manipulability => "manipulability",
            Ranking::SeedDistance => "seed_distance",
        }
    }

    fn mode_name(&self) -> &'static str {
        match self.inner.mode {
            CheckMode::Fast => "fast",
            CheckMode::Exact => "exact",
        }
    }
}

impl PyCollisionChecker {
    /// A snapshot of the checker, for the reachability map's sample filter: its scene and kernel
    /// are shared, not copied.
    pub fn snapshot(&self) -> PyResult<Arc<CollisionChecker>> {
        Ok(Arc::new(self.read()?.clone()))
    }
}

#[boundary]
#[pyfunction]
pub fn srdf_disabled_pairs(text: &str) -> PyResult<Vec<(String, String)>> {
    guarded(|| collision::srdf_disabled_pairs(text))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCollisionChecker>()?;
    m.add_class::<PyBodySpheres>()?;
    m.add_class::<PyIkSolution>()?;
    m.add_class::<PyCollisionFreeSettings>()?;
    m.add_function(wrap_pyfunction!(srdf_disabled_pairs, m)?)?;
    m.add("EXACT_MARGIN", collision::EXACT_MARGIN)?;
    m.add("COLLISION_CACHE_VERSION", collision::CACHE_FORMAT_VERSION)?;
    Ok(())
}
