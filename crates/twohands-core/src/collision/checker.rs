//! The collision checker: a shared [`CollisionScene`] (and its kernel model) with a layer of
//! held objects on top, and the workspace that places the robot for the f64 checks. The checks
//! themselves are elsewhere: the exact f64 ones in `exact.rs`, the kernel's in `lanes/`, and the
//! batches and motions through the kernel in `queries.rs`.
//!
//! *Fast* mode tests the conservative sphere models against exact primitives and each other: it
//! never misses a collision, and may report one where spheres overlap but the true geometry does
//! not. Sphere hits between two links of the same arm are confirmed on the true geometry even in
//! fast mode, since neighbours across a joint face each other with their sphere-capped ends.
//! *Exact* mode confirms each sphere hit with an exact distance query (parry) on the true
//! geometry, so it reports a collision only where the geometry is within `EXACT_MARGIN`.

use std::sync::Arc;

use nalgebra::Vector3;

use super::bodies::{AttachedObject, MovingBody};
use super::environment::Obstacle;
use super::held::HeldObjects;
use super::lanes::{LaneData, LaneModel};
use super::scene::{CollisionScene, GROUPS_PER_ARM};
use super::shapes::{parry_pose, Primitive};
use super::spheres::Sphere;
use crate::kinematics::{forward_kinematics, ChainData};
use crate::math::Frame;
use crate::model::{ArmId, Robot};
use crate::Result;

/// Which checks a query runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scope {
    /// Only the bodies of this arm (with the static robot and, if `world`, the obstacles).
    pub arm: Option<ArmId>,
    pub world: bool,
}

impl Scope {
    pub const ALL: Scope = Scope { arm: None, world: true };

    /// One arm against itself and the torso: what the reachability map leaves out.
    pub fn arm_self(arm: ArmId) -> Scope {
        Scope { arm: Some(arm), world: false }
    }
}

/// One side of a collision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Body(usize),
    Obstacle(usize),
    /// The object held by this arm.
    Object(ArmId),
    /// This arm's fingers, closed on the object it holds.
    Fingers(ArmId),
}

/// One true shape of what a hand holds: the object, or one of its closed fingers.
pub(super) struct HeldShape<'a> {
    pub pose: parry3d_f64::math::Pose,
    pub shape: &'a parry3d_f64::shape::SharedShape,
    pub finger: bool,
}

/// A scene with held objects: what every check is asked of. Cheap to clone and to layer
/// ([`CollisionChecker::holding`]): the scene and its kernel model are shared.
#[derive(Clone)]
pub struct CollisionChecker {
    scene: Arc<CollisionScene>,
    /// The scene compiled for the batch kernel (on the heap: its 32-byte alignment would not
    /// survive being embedded in memory that Python allocates).
    kernel: Arc<LaneModel>,
    held: HeldObjects,
}

/// Workspace for one thread.
#[derive(Clone, Debug)]
pub struct CheckerData {
    pub(super) chains: [ChainData; 2],
    /// The configuration of the last placement, per arm, continuous joints within [−π, π].
    pub(super) q_arms: [Vec<f64>; 2],
    pub(super) world_x: Vec<f64>,
    pub(super) world_y: Vec<f64>,
    pub(super) world_z: Vec<f64>,
    pub(super) bounds: Vec<(Vector3<f64>, f64)>,
    /// Whether a body's spheres are placed for the current query: they are placed on first use,
    /// so bodies that the bounding-sphere tests rule out never cost a transform.
    pub(super) placed: Vec<bool>,
    /// World bounds of all spheres of each arm (held object included).
    pub(super) arm_lower: [Vector3<f64>; 2],
    pub(super) arm_upper: [Vector3<f64>; 2],
    pub(super) objects: [Vec<Sphere>; 2],
    /// The closed fingers' spheres of each holding hand, in the world.
    pub(super) fingers: [Vec<Sphere>; 2],
    pub(super) object_bounds: [(Vector3<f64>, f64); 2],
    /// World bounds of each body group: lower and upper corners.
    pub(super) group_lower: [Vector3<f64>; 2 * GROUPS_PER_ARM],
    pub(super) group_upper: [Vector3<f64>; 2 * GROUPS_PER_ARM],
    pub lanes: Box<LaneData>,
    /// Motion checks' queue of segment stretches still to certify.
    pub(super) stretches: Vec<(usize, usize)>,
    /// Scratch for the pieces of stretches that go to the front of that queue.
    pub(super) stretch_pieces: Vec<(usize, usize)>,
}

impl AsMut<LaneData> for CheckerData {
    fn as_mut(&mut self) -> &mut LaneData {
        &mut self.lanes
    }
}

impl CollisionChecker {
    /// A checker of `scene` with empty hands; compiles the scene for the kernel.
    pub fn new(scene: Arc<CollisionScene>) -> CollisionChecker {
        let kernel = Arc::new(LaneModel::new(&scene));
        CollisionChecker { scene, kernel, held: HeldObjects::none() }
    }

    /// A checker of a new scene of `robot` (see [`CollisionScene::new`]), with empty hands.
    pub fn build(robot: Arc<Robot>, bodies: Vec<super::robot_model::CollisionBody>, acm: super::acm::AllowedCollisions) -> Result<CollisionChecker> {
        Ok(CollisionChecker::new(Arc::new(CollisionScene::new(robot, bodies, acm)?)))
    }

    /// This checker with `object` held by `arm` (and whatever the other hand holds): a layer
    /// over the same scene and kernel, made in microseconds.
    pub fn holding(&self, arm: ArmId, object: Arc<AttachedObject>) -> CollisionChecker {
        CollisionChecker { held: self.held.with(&self.kernel, self.scene.robot(), arm, object), ..self.clone() }
    }

    /// This checker with `arm`'s hand empty.
    pub fn without(&self, arm: ArmId) -> CollisionChecker {
        CollisionChecker { held: self.held.without(arm), ..self.clone() }
    }

    pub fn scene(&self) -> &Arc<CollisionScene> {
        &self.scene
    }

    /// The batch kernel's model of the scene.
    pub fn lane_model(&self) -> &LaneModel {
        &self.kernel
    }

    pub fn held(&self) -> &HeldObjects {
        &self.held
    }

    pub fn dof(&self) -> usize {
        self.scene.dof()
    }

    pub fn robot(&self) -> &Arc<Robot> {
        self.scene.robot()
    }

    /// The object held by `arm`, if any.
    pub fn attached(&self, arm: ArmId) -> Option<&AttachedObject> {
        self.held.object(arm)
    }

    /// Replaces the world's obstacles: a new scene, compiled anew, with the same held objects.
    pub fn set_obstacles(&mut self, obstacles: Vec<Obstacle>) {
        let held = std::mem::take(&mut self.held);
        *self = CollisionChecker::new(Arc::new(self.scene.with_obstacles(obstacles)));
        self.held = held.recompiled(&self.kernel, self.scene.robot());
    }

    /// Holds `shape` in the gripper of `arm`, placed at `object_in_tcp` in the TCP frame, covered
    /// by spheres within `max_error`.
    pub fn attach(&mut self, arm: ArmId, name: &str, shape: Primitive, object_in_tcp: Frame, max_error: f64) -> Result<()> {
        let object = Arc::new(AttachedObject::new(name, shape, object_in_tcp, max_error)?);
        *self = self.holding(arm, object);
        Ok(())
    }

    pub fn detach(&mut self, arm: ArmId) {
        *self = self.without(arm);
    }

    pub fn data(&self) -> CheckerData {
        let n = self.scene.sphere_count();
        let arms = &self.scene.robot().arms;
        CheckerData {
            chains: [ChainData::new(&arms[0].chain), ChainData::new(&arms[1].chain)],
            q_arms: [vec![0.0; arms[0].chain.dof()], vec![0.0; arms[1].chain.dof()]],
            world_x: vec![0.0; n],
            world_y: vec![0.0; n],
            world_z: vec![0.0; n],
            bounds: vec![(Vector3::zeros(), 0.0); self.scene.moving().len()],
            placed: vec![false; self.scene.moving().len()],
            arm_lower: [Vector3::zeros(); 2],
            arm_upper: [Vector3::zeros(); 2],
            objects: [Vec::new(), Vec::new()],
            fingers: [Vec::new(), Vec::new()],
            object_bounds: [(Vector3::zeros(), 0.0); 2],
            group_lower: [Vector3::zeros(); 2 * GROUPS_PER_ARM],
            group_upper: [Vector3::zeros(); 2 * GROUPS_PER_ARM],
            lanes: Box::new(self.lane_model().data()),
            stretches: Vec::new(),
            stretch_pieces: Vec::new(),
        }
    }

    /// Places every sphere for configuration `q` (left joints, then right joints).
    #[inline]
    pub(super) fn place(&self, data: &mut CheckerData, q: &[f64]) {
        let robot = self.scene.robot();
        for (arm, values) in self.scene.layout().split(q).into_iter().enumerate() {
            let chain = &robot.arms[arm].chain;
            forward_kinematics(chain, &mut data.chains[arm], values);
            // Continuous joints brought into [−π, π], the span of the clearance tables.
            for ((slot, &value), joint) in data.q_arms[arm].iter_mut().zip(values).zip(&chain.joints) {
                *slot = if joint.continuous { crate::math::wrap_to_pi(value) } else { value };
            }
        }
        data.arm_lower = [Vector3::repeat(f64::INFINITY); 2];
        data.arm_upper = [Vector3::repeat(f64::NEG_INFINITY); 2];
        data.placed.iter_mut().for_each(|p| *p = false);
        data.group_lower = [Vector3::repeat(f64::INFINITY); 2 * GROUPS_PER_ARM];
        data.group_upper = [Vector3::repeat(f64::NEG_INFINITY); 2 * GROUPS_PER_ARM];
        for ((m, bound), &group) in self.scene.moving().iter().zip(data.bounds.iter_mut()).zip(self.scene.group_of()) {
            let frame = &data.chains[m.arm].joint_frames[m.joint];
            let b = &self.scene.bodies()[m.body].bound;
            *bound = (frame.transform_point(&b.centre), b.radius);
            let reach = Vector3::repeat(bound.1);
            let (lower, upper) = (bound.0 - reach, bound.0 + reach);
            data.arm_lower[m.arm] = data.arm_lower[m.arm].inf(&lower);
            data.arm_upper[m.arm] = data.arm_upper[m.arm].sup(&upper);
            data.group_lower[group] = data.group_lower[group].inf(&lower);
            data.group_upper[group] = data.group_upper[group].sup(&upper);
        }
        for arm in 0..2 {
            data.objects[arm].clear();
            data.fingers[arm].clear();
            if let Some(object) = self.held.by_index(arm) {
                let tcp = data.chains[arm].tcp;
                let place = |s: &Sphere| Sphere { centre: tcp.transform_point(&s.centre), radius: s.radius };
                data.objects[arm].extend(object.spheres.iter().map(place));
                if let Some(fingers) = &object.fingers {
                    data.fingers[arm].extend(fingers.spheres.iter().map(place));
                }
                data.object_bounds[arm] = (tcp.transform_point(&object.bound.centre), object.bound.radius);
                let reach = Vector3::repeat(data.object_bounds[arm].1);
                data.arm_lower[arm] = data.arm_lower[arm].inf(&(data.object_bounds[arm].0 - reach));
                data.arm_upper[arm] = data.arm_upper[arm].sup(&(data.object_bounds[arm].0 + reach));
            }
        }
    }

    /// Places the spheres of moving body `index` (once per query).
    #[inline]
    pub(super) fn ensure_placed(&self, data: &mut CheckerData, index: usize) {
        if data.placed[index] {
            return;
        }
        data.placed[index] = true;
        let m = &self.scene.moving()[index];
        let frame = data.chains[m.arm].joint_frames[m.joint];
        let r = frame.rotation.as_slice(); // column-major
        let t = frame.translation;
        let range = m.spheres.clone();
        let spheres = self.scene.spheres();
        let (lx, ly, lz) = (&spheres.x[range.clone()], &spheres.y[range.clone()], &spheres.z[range.clone()]);
        let (wx, wy, wz) = (&mut data.world_x[range.clone()], &mut data.world_y[range.clone()], &mut data.world_z[range]);
        for k in 0..lx.len() {
            let (x, y, z) = (lx[k], ly[k], lz[k]);
            wx[k] = r[0] * x + r[3] * y + r[6] * z + t.x;
            wy[k] = r[1] * x + r[4] * y + r[7] * z + t.y;
            wz[k] = r[2] * x + r[5] * y + r[8] * z + t.z;
        }
    }

    #[inline]
    pub(super) fn sphere(&self, data: &CheckerData, i: usize) -> (Vector3<f64>, f64) {
        (Vector3::new(data.world_x[i], data.world_y[i], data.world_z[i]), self.scene.spheres().radius[i])
    }

    pub(super) fn link_pose(&self, data: &CheckerData, m: &MovingBody) -> Frame {
        data.chains[m.arm].joint_frames[m.joint]
    }

    pub(super) fn object_pose(&self, data: &CheckerData, arm: usize) -> parry3d_f64::math::Pose {
        let object = self.held.by_index(arm).expect("attached");
        parry_pose(&data.chains[arm].tcp.compose(&object.parry.1))
    }

    /// Every true shape arm `arm` holds, posed in the world: the object, then its closed fingers.
    pub(super) fn held_shapes<'a>(&'a self, data: &'a CheckerData, arm: usize) -> impl Iterator<Item = HeldShape<'a>> + 'a {
        let object = self.held.by_index(arm).expect("attached");
        let tcp = data.chains[arm].tcp;
        std::iter::once(HeldShape { pose: self.object_pose(data, arm), shape: &object.parry.0, finger: false }).chain(
            object
                .fingers
                .iter()
                .flat_map(move |f| f.parts.iter().map(move |(shape, local)| HeldShape { pose: parry_pose(&tcp.compose(local)), shape, finger: true })),
        )
    }

    /// World-frame spheres at `q`, for drawing and debugging: (body name, centre, radius).
    pub fn world_spheres(&self, data: &mut CheckerData, q: &[f64]) -> Vec<(String, Vector3<f64>, f64)> {
        self.place(data, q);
        for index in 0..self.scene.moving().len() {
            self.ensure_placed(data, index);
        }
        let mut out = Vec::new();
        for m in self.scene.moving() {
            for i in m.spheres.clone() {
                let (c, r) = self.sphere(data, i);
                out.push((self.scene.bodies()[m.body].name.clone(), c, r));
            }
        }
        for arm in 0..2 {
            if let Some(object) = self.held.by_index(arm) {
                out.extend(data.objects[arm].iter().map(|s| (object.name.clone(), s.centre, s.radius)));
                out.extend(data.fingers[arm].iter().map(|s| (format!("{} (closed fingers)", object.name), s.centre, s.radius)));
            }
        }
        out
    }
}
