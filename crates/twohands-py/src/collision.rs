//! The collision checker: built from a robot (with cached spheres and ACM), obstacles, held objects.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, RwLock};

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use twohands_core::collision::{
    self, AcmSettings, CheckMode, CollisionChecker, CollisionModelCache, MotionCheck, Obstacle, Primitive, SphereModelSettings, TriangleMesh,
};
use twohands_core::math::Frame;
use twohands_core::parallel::Threads;
use twohands_core::Error;

use crate::arrays::{matrix, rows_slice, vector, with_vector};
use crate::errors::{detached, guarded, to_py};
use crate::ik::{IkError, PyArmIk};
use crate::locks;
use crate::robot::PyRobot;
use twohands_core::ik::{self, ArmTarget, CollisionFreeSettings, IkSettings, Ranking};
use twohands_core::model::ArmId;
use twohands_py_boundary::boundary;

pub(crate) type MeshArrays<'py> = (PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, i64>);
/// An obstacle as the Python wrapper passes it: name, shape kind, parameters, row-major pose, mesh.
type ObstacleArguments<'py> = (String, String, Vec<f64>, Vec<f64>, Option<MeshArrays<'py>>);
/// IK solutions: joint values, manipulability, distance to the seed.
type IkSolutions<'py> = Vec<(Bound<'py, PyArray1<f64>>, f64, f64)>;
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
    Ok(TriangleMesh {
        vertices: v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        triangles: f.chunks_exact(3).map(|c| [c[0] as u32, c[1] as u32, c[2] as u32]).collect(),
    })
}

/// A shape from the Python side: ("box", [sx, sy, sz]) full sizes, ("cylinder", [radius, length]),
/// ("capsule", [radius, length]), ("sphere", [radius]) or ("mesh", [scale x, y, z] or [], mesh arrays).
pub(crate) fn primitive(kind: &str, params: &[f64], mesh: Option<MeshArrays<'_>>, field: &str) -> PyResult<Primitive> {
    let need = |n: usize| {
        if params.len() == n {
            Ok(())
        } else {
            Err(PyValueError::new_err(format!("{field}: a {kind} takes {n} parameters, got {}", params.len())))
        }
    };
    Ok(match kind {
        "box" => {
            need(3)?;
            Primitive::Box { half: [params[0] / 2.0, params[1] / 2.0, params[2] / 2.0] }
        }
        "cylinder" => {
            need(2)?;
            Primitive::Cylinder { radius: params[0], half_length: params[1] / 2.0 }
        }
        "capsule" => {
            need(2)?;
            Primitive::Capsule { radius: params[0], half_length: params[1] / 2.0 }
        }
        "sphere" => {
            need(1)?;
            Primitive::Sphere { radius: params[0] }
        }
        // A mesh's parameters are its scale per axis (none: unscaled).
        "mesh" => {
            let (v, f) = mesh.ok_or_else(|| PyValueError::new_err(format!("{field}: a mesh needs vertices and faces")))?;
            let mesh = triangle_mesh(&v, &f, field)?;
            if params.is_empty() {
                Primitive::Mesh(Arc::new(mesh))
            } else {
                need(3)?;
                let scale = [params[0], params[1], params[2]];
                twohands_core::model::check_mesh_scale(&format!("{field}.scale"), scale).map_err(to_py)?;
                Primitive::Mesh(Arc::new(mesh.scaled(scale)))
            }
        }
        other => return Err(PyValueError::new_err(format!("{field}: unknown shape type '{other}' (box, cylinder, capsule, sphere, mesh)"))),
    })
}

fn pose16(values: &[f64], field: &str) -> PyResult<Frame> {
    guarded(|| Frame::from_matrix_row_major(field, values))
}

#[pyclass(name = "CollisionChecker", module = "twohands._core", frozen)]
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

    /// `value` as a float64 vector of `dof` values (see [`float_array`]).
    fn float_vector<'py>(&self, value: &Bound<'py, PyAny>, field: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        static VECTOR: Converter = Converter::new();
        float_array(value, field, self.dof, &VECTOR, "vector")
    }

    /// `value` as a float64 matrix of `dof` columns (see [`float_array`]).
    fn float_rows<'py>(&self, value: &Bound<'py, PyAny>, field: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        static ROWS: Converter = Converter::new();
        float_array(value, field, self.dof, &ROWS, "rows")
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

/// A converter of `twohands._arrays`, looked up once: an import per call costs several
/// microseconds.
type Converter = pyo3::sync::PyOnceLock<Py<PyAny>>;

/// `value` as a float64 array: as it is where it is a C-contiguous one, else converted (or
/// refused, naming `field`) by `twohands._arrays.<name>(value, field, dof)`, as the rest of the
/// package does.
fn float_array<'py, D: numpy::ndarray::Dimension>(
    value: &Bound<'py, PyAny>,
    field: &str,
    dof: usize,
    converter: &Converter,
    name: &str,
) -> PyResult<Bound<'py, numpy::PyArray<f64, D>>> {
    if let Ok(array) = value.cast::<numpy::PyArray<f64, D>>() {
        if array.is_c_contiguous() {
            return Ok(array.clone());
        }
    }
    let py = value.py();
    let convert = converter.get_or_try_init(py, || py.import("twohands._arrays")?.getattr(name).map(Bound::unbind))?;
    Ok(convert.bind(py).call1((value, field, dof))?.cast_into::<numpy::PyArray<f64, D>>()?)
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

    /// Per body: name, link, whether it moves, whether it is the gripper, sphere count, measured error (m).
    fn bodies<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let checker = self.read()?;
        checker
            .scene()
            .bodies()
            .iter()
            .map(|b| {
                let d = PyDict::new(py);
                d.set_item("name", &b.name)?;
                d.set_item("moving", b.anchor != collision::Anchor::Static)?;
                d.set_item("gripper", b.is_gripper)?;
                d.set_item("spheres", b.spheres.len())?;
                d.set_item("max_error", b.sphere_error)?;
                Ok(d)
            })
            .collect()
    }

    /// Disabled pairs: {(a, b): reason}.
    fn allowed_pairs(&self) -> PyResult<HashMap<(String, String), String>> {
        let checker = self.read()?;
        Ok(checker.scene().acm().pairs.iter().map(|(k, v)| (k.clone(), format!("{v:?}").to_lowercase())).collect())
    }

    /// Replaces the obstacles: (name, type, params, pose 4x4 flat, optional (vertices, faces)).
    fn set_obstacles(&self, obstacles: Vec<ObstacleArguments<'_>>) -> PyResult<()> {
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

    fn obstacle_names(&self) -> PyResult<Vec<String>> {
        Ok(self.read()?.scene().obstacles().iter().map(|o| o.name.clone()).collect())
    }

    #[pyo3(signature = (arm, name, kind, params, object_in_tcp, max_error = 0.005, mesh = None))]
    #[allow(clippy::too_many_arguments)]
    fn attach(
        &self,
        arm: usize,
        name: String,
        kind: String,
        params: Vec<f64>,
        object_in_tcp: Vec<f64>,
        max_error: f64,
        mesh: Option<MeshArrays<'_>>,
    ) -> PyResult<()> {
        let arm = guarded(|| ArmId::from_index(arm))?;
        let shape = primitive(&kind, &params, mesh, "object")?;
        let pose = pose16(&object_in_tcp, "object_in_tcp")?;
        let mut checker = self.write()?;
        guarded(|| checker.attach(arm, &name, shape, pose, max_error))
    }

    fn detach(&self, arm: usize) -> PyResult<()> {
        let arm = guarded(|| ArmId::from_index(arm))?;
        self.write()?.detach(arm);
        Ok(())
    }

    /// The mode that calls without one use ("fast" or "exact").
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

    /// Whether `q` collides. Called straight from Python (the wrapper binds it to its instances),
    /// so it takes what the wrapper would: any array-like `q`, and no mode for the default one.
    #[pyo3(signature = (q, mode = None))]
    fn in_collision(&self, q: &Bound<'_, PyAny>, mode: Option<&str>) -> PyResult<bool> {
        let mode = self.mode_or_default(mode)?;
        // Converted before any lock is taken.
        let array = self.float_vector(q, "q")?;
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
    /// `max_step` (largest joint motion). A single segment takes microseconds, so the call keeps
    /// the GIL and reuses the checker's workspace, as `in_collision` does.
    /// With `continuous`, the whole segment between the states too, down to contacts shallower
    /// than `depth_tolerance` metres (`collision::check_motion`).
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
        let (start, end) = (self.float_vector(start, "start")?, self.float_vector(end, "end")?);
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

    /// Whether arm `arm` (0 or 1) at `q_arm` hits itself or the torso, the other arm at home.
    fn arm_self_collision(&self, arm: usize, q_arm: PyReadonlyArray1<'_, f64>, mode_name: &str) -> PyResult<bool> {
        let arm = guarded(|| ArmId::from_index(arm))?;
        let checker = self.read()?;
        let layout = checker.scene().layout();
        let q_arm = vector(&q_arm, "q", layout.arm_dof(arm))?;
        let mode = mode(mode_name)?;
        guarded(|| {
            checker.scene().check_joint_values("q", q_arm, layout.range(arm).start)?;
            let robot = checker.robot();
            let mut full = layout.join(&robot.arms[0].home, &robot.arms[1].home);
            layout.set_arm(&mut full, arm, q_arm);
            let mut data = checker.data();
            Ok(checker.collision_in_scope(&mut data, &full, mode, collision::Scope::arm_self(arm)).is_some())
        })
    }

    /// Every colliding pair at `q`, by name.
    fn collisions(&self, q: PyReadonlyArray1<'_, f64>, mode_name: &str) -> PyResult<Vec<(String, String)>> {
        let checker = self.read()?;
        let q = vector(&q, "q", checker.dof())?;
        let mode = mode(mode_name)?;
        guarded(|| {
            checker.scene().check_configuration(q)?;
            let mut data = checker.data();
            Ok(checker.all_collisions(&mut data, q, mode).into_iter().map(|(a, b)| (checker.part_name(a), checker.part_name(b))).collect())
        })
    }

    #[pyo3(signature = (configurations, mode_name, threads = 0))]
    fn check_batch<'py>(
        &self,
        py: Python<'py>,
        configurations: PyReadonlyArray2<'py, f64>,
        mode_name: &str,
        threads: usize,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let checker = self.read()?;
        let (q, rows) = matrix(&configurations, "configurations", checker.dof())?;
        let mode = mode(mode_name)?;
        let mut out = vec![false; rows];
        detached(py, || collision::check_batch(&checker, q, mode, Threads::from_count(threads), &mut out))?;
        Ok(out.into_pyarray(py))
    }

    /// Per segment, whether any state interpolated every `max_step` (largest joint motion)
    /// collides (with `continuous`, anywhere on it, as `check_motion`).
    #[pyo3(signature = (starts, ends, max_step = 0.02, mode = None, threads = 0, continuous = false, depth_tolerance = MotionCheck::DEPTH_TOLERANCE))]
    #[allow(clippy::too_many_arguments)]
    fn check_motions<'py>(
        &self,
        py: Python<'py>,
        starts: &Bound<'py, PyAny>,
        ends: &Bound<'py, PyAny>,
        max_step: f64,
        mode: Option<&str>,
        threads: usize,
        continuous: bool,
        depth_tolerance: f64,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        Ok(self.check_motions_counted(py, starts, ends, max_step, mode, threads, continuous, depth_tolerance)?.0)
    }

    /// As `check_motions`, also returning the number of interpolated states checked.
    #[pyo3(signature = (starts, ends, max_step = 0.02, mode = None, threads = 0, continuous = false, depth_tolerance = MotionCheck::DEPTH_TOLERANCE))]
    #[allow(clippy::too_many_arguments)]
    fn check_motions_counted<'py>(
        &self,
        py: Python<'py>,
        starts: &Bound<'py, PyAny>,
        ends: &Bound<'py, PyAny>,
        max_step: f64,
        mode: Option<&str>,
        threads: usize,
        continuous: bool,
        depth_tolerance: f64,
    ) -> PyResult<(Bound<'py, PyArray1<bool>>, usize)> {
        let motion = self.motion_check(max_step, mode, continuous, depth_tolerance)?;
        // Converted before any lock is taken.
        let (starts, ends) = (self.float_rows(starts, "starts")?, self.float_rows(ends, "ends")?);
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
            detached(py, || collision::check_motions(&checker, a, b, &motion, Threads::from_count(threads), &mut out))?
        };
        Ok((out.into_pyarray(py), states))
    }

    /// World spheres at `q`: (names, centres (S, 3), radii (S,)).
    #[allow(clippy::type_complexity)]
    fn world_spheres<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Vec<String>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>)> {
        let checker = self.read()?;
        let q = vector(&q, "q", checker.dof())?;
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

    /// The smallest exact distance (m) between any checked pair at `q`, and the pair's names.
    fn min_distance(&self, q: PyReadonlyArray1<'_, f64>) -> PyResult<(f64, Option<(String, String)>)> {
        let checker = self.read()?;
        let q = vector(&q, "q", checker.dof())?;
        guarded(|| {
            checker.scene().check_configuration(q)?;
            let mut data = checker.data();
            let (d, parts) = checker.min_distance(&mut data, q);
            Ok((d, parts.map(|(a, b)| (checker.part_name(a), checker.part_name(b)))))
        })
    }

    /// Collision-free IK solutions of `arm` (0 or 1) for `target`, best first: (q, manipulability, seed distance).
    #[pyo3(signature = (arm_ik, arm, target, other_q, seed, solver = "auto", ranking = "manipulability", max_solutions = 8, mode_name = "exact"))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        arm_ik: &PyArmIk,
        arm: usize,
        target: PyReadonlyArray2<'py, f64>,
        other_q: PyReadonlyArray1<'py, f64>,
        seed: PyReadonlyArray1<'py, f64>,
        solver: &str,
        ranking: &str,
        max_solutions: usize,
        mode_name: &str,
    ) -> PyResult<IkSolutions<'py>> {
        let arm = guarded(|| ArmId::from_index(arm))?;
        let checker = self.read()?;
        let layout = checker.scene().layout();
        let (t, rows) = matrix(&target, "target", 4)?;
        if rows != 4 {
            return Err(PyValueError::new_err(format!("target: expected a 4x4 transform, got ({rows}, 4)")));
        }
        let other_q = vector(&other_q, "other_q", layout.arm_dof(arm.other()))?;
        let seed = vector(&seed, "seed", layout.arm_dof(arm))?;
        let solver = arm_ik.solver(solver, IkSettings::default())?;
        let settings = CollisionFreeSettings { ranking: guarded(|| Ranking::parse(ranking))?, max_solutions, mode: mode(mode_name)? };
        let result = detached(py, || {
            let target = Frame::from_matrix_row_major("target", t)?;
            checker.scene().check_joint_values("other_q", other_q, layout.range(arm.other()).start)?;
            twohands_core::error::check_finite("seed", seed)?;
            let mut data = checker.data();
            let mut workspace = solver.workspace();
            let problem = ArmTarget { arm, target: &target, other_q, seed, stream: 0 };
            Ok(ik::collision_free_solutions(&*solver, &checker, &mut data, &mut workspace, &problem, &settings).map_err(|failure| failure.message(&target)))
        })?;
        match result {
            Ok(solutions) => Ok(solutions.into_iter().map(|s| (s.q.into_pyarray(py), s.manipulability, s.seed_distance)).collect()),
            Err(message) => Err(IkError::new_err(format!("no collision-free IK solution: {message}"))),
        }
    }

    /// The best collision-free solution per target (N, 4, 4 flattened to N, 16): (solutions (N, dof), success (N,)).
    #[pyo3(signature = (arm_ik, arm, targets, other_q, seeds, solver = "auto", ranking = "manipulability", max_solutions = 4, mode_name = "exact"))]
    #[allow(clippy::too_many_arguments)]
    fn ik_batch<'py>(
        &self,
        py: Python<'py>,
        arm_ik: &PyArmIk,
        arm: usize,
        targets: PyReadonlyArray2<'py, f64>,
        other_q: PyReadonlyArray1<'py, f64>,
        seeds: PyReadonlyArray2<'py, f64>,
        solver: &str,
        ranking: &str,
        max_solutions: usize,
        mode_name: &str,
    ) -> PyResult<IkBatch<'py>> {
        let arm = guarded(|| ArmId::from_index(arm))?;
        let checker = self.read()?;
        let layout = checker.scene().layout();
        let own = layout.arm_dof(arm);
        let (t, rows) = matrix(&targets, "targets", 16)?;
        let (s, seed_rows) = matrix(&seeds, "seeds", own)?;
        if seed_rows != rows {
            return Err(PyValueError::new_err(format!("seeds: expected {rows} rows like targets, got {seed_rows}")));
        }
        let other_q = vector(&other_q, "other_q", layout.arm_dof(arm.other()))?;
        let solver = arm_ik.solver(solver, IkSettings::default())?;
        let settings = CollisionFreeSettings { ranking: guarded(|| Ranking::parse(ranking))?, max_solutions, mode: mode(mode_name)? };
        let mut solutions = vec![f64::NAN; rows * own];
        let mut success = vec![false; rows];
        detached(py, || {
            let frames = (0..rows)
                .map(|i| Frame::from_matrix_row_major(&format!("targets[{i}]"), &t[i * 16..(i + 1) * 16]))
                .collect::<twohands_core::Result<Vec<_>>>()?;
            ik::collision_free_batch(&*solver, &checker, arm, &frames, other_q, s, &settings, Threads::All, &mut solutions, &mut success)
        })?;
        let solutions = numpy::ndarray::Array2::from_shape_vec((rows, own), solutions).expect("rows of dof");
        Ok((solutions.into_pyarray(py), success.into_pyarray(py)))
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
    m.add_function(wrap_pyfunction!(srdf_disabled_pairs, m)?)?;
    m.add("EXACT_MARGIN", collision::EXACT_MARGIN)?;
    m.add("COLLISION_CACHE_VERSION", collision::CACHE_FORMAT_VERSION)?;
    Ok(())
}
