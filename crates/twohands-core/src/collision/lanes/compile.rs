//! Compiling a collision scene for the kernel: bodies, spheres, clusters, primitives and pairs
//! in f32, read through the scene's public interface; and held objects, compiled on their own so
//! that a layer holding one costs a few levers, not a new model.

use super::primitives::{LanePrimitive, LaneShape};
use super::{GroupPairs, LaneBody, LaneData, LaneModel, LaneObject, LanePart, PairKind, LANE_MARGIN};
use crate::collision::bodies::{lever, AttachedObject, Extent};
use crate::collision::scene::{CollisionScene, GROUPS_PER_ARM};
use crate::kinematics::{FixedTransform, LaneChain, LaneFrame};
use crate::math::Frame;
use crate::model::ArmId;
use crate::model::Robot;
use crate::vector::{Lanes, LANES};

/// Source of [`LaneModel::generation`].
static GENERATIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

impl LaneModel {
    /// The kernel's model of `scene` (its robot and world; held objects are compiled apart).
    pub fn new(scene: &CollisionScene) -> LaneModel {
        let groups = 2 * GROUPS_PER_ARM;
        let robot = scene.robot();
        let chains = [LaneChain::new(&robot.arms[0].chain), LaneChain::new(&robot.arms[1].chain)];
        let f = |x: f64| x as f32;
        let (mut cluster_local, mut cluster_radius, mut cluster_spheres) = (Vec::new(), Vec::new(), Vec::new());
        let mut body_levers = Vec::new();
        let bodies: Vec<LaneBody> = scene
            .moving()
            .iter()
            .zip(scene.group_of())
            .map(|(m, &group)| {
                let first_cluster = cluster_local.len();
                for (spheres, bound) in &m.clusters {
                    cluster_local.push(std::array::from_fn(|i| f(bound.centre[i])));
                    cluster_radius.push(f(bound.radius) + LANE_MARGIN);
                    cluster_spheres.push(spheres.clone());
                }
                let body = &scene.bodies()[m.body];
                let parts = m
                    .parts
                    .iter()
                    .map(|(offset, primitive)| {
                        let (shape, centre) = LaneShape::new(primitive);
                        LanePart { offset: FixedTransform::new(&offset.compose(&Frame::from_translation(centre))), shape }
                    })
                    .collect();
                let chain = &robot.arms[m.arm].chain;
                let centre = body.bound.centre;
                let extent = Extent { radial: centre.x.hypot(centre.y) + body.bound.radius, full: centre.norm() + body.bound.radius };
                let levers: Vec<f32> = (0..chain.dof()).map(|k| if k <= m.joint { f(lever(chain, k, m.joint, extent)) } else { 0.0 }).collect();
                body_levers.push((m.arm, levers));
                LaneBody {
                    arm: m.arm,
                    joint: m.joint,
                    group,
                    is_gripper: body.is_gripper,
                    bound: std::array::from_fn(|i| f(body.bound.centre[i])),
                    bound_radius: f(body.bound.radius) + LANE_MARGIN,
                    deep: f(body.sphere_error) + 3.0 * LANE_MARGIN,
                    clusters: first_cluster..cluster_local.len(),
                    parts,
                }
            })
            .collect();
        let spheres = scene.spheres();
        let sphere_local = (0..spheres.len()).map(|i| [f(spheres.x[i]), f(spheres.y[i]), f(spheres.z[i])]).collect();
        let sphere_radius = spheres.radius.iter().map(|&r| f(r) + LANE_MARGIN).collect();
        // How far any point of the robot can be from the world origin: per arm, from the base
        // through the links (`arm_reach`), plus the farthest body's reach from its joint.
        let arm_reach: [f64; 2] = std::array::from_fn(|arm| {
            let chain = &robot.arms[arm].chain;
            chain.base_pose.translation.norm() + chain.joints.iter().map(|j| j.pre.translation.norm()).sum::<f64>()
        });
        let reach = (0..2)
            .map(|arm| {
                let bodies = scene
                    .moving()
                    .iter()
                    .filter(|m| m.arm == arm)
                    .map(|m| scene.bodies()[m.body].bound.centre.norm() + scene.bodies()[m.body].bound.radius)
                    .fold(0.0, f64::max);
                arm_reach[arm] + bodies
            })
            .fold(0.0, f64::max);
        // World obstacles first, then the torso's parts.
        let mut primitives: Vec<LanePrimitive> = scene.obstacles().iter().map(|o| LanePrimitive::new(o, reach)).collect();
        primitives.extend(scene.static_parts().iter().map(|(_, part)| LanePrimitive::new(part, reach)));
        let world = scene.obstacles().len();
        let mut group_primitive_bodies = vec![Vec::new(); groups * primitives.len()];
        for (index, body) in bodies.iter().enumerate() {
            for &p in scene.obstacle_checks(index) {
                group_primitive_bodies[body.group * primitives.len() + p].push(index);
            }
            for &s in scene.static_checks(index) {
                group_primitive_bodies[body.group * primitives.len() + world + s].push(index);
            }
        }
        let mut group_pairs: Vec<GroupPairs> = Vec::new();
        for (pair, &(a, b)) in scene.self_pairs().iter().enumerate() {
            let key = (bodies[a].group.min(bodies[b].group), bodies[a].group.max(bodies[b].group));
            let kind = match scene.pair_table_of(pair) {
                Some(table) => PairKind::Table(table),
                None if bodies[a].arm == bodies[b].arm => PairKind::SameArm,
                None => PairKind::Cross,
            };
            match group_pairs.iter_mut().find(|g| g.groups == key) {
                Some(g) => g.pairs.push((a, b, pair, kind)),
                None => group_pairs.push(GroupPairs { groups: key, pairs: vec![(a, b, pair, kind)] }),
            }
        }
        let layout = scene.layout();
        let joint_levers = (0..layout.dof())
            .map(|j| {
                let (arm, k) = layout.joint(j);
                let levers: Vec<f32> = body_levers.iter().map(|(body_arm, levers)| if *body_arm == arm.index() { levers[k] } else { 0.0 }).collect();
                levers.chunks(LANES).map(|chunk| Lanes(std::array::from_fn(|l| chunk.get(l).copied().unwrap_or(0.0)))).collect()
            })
            .collect();
        let group_members: Vec<Vec<usize>> = (0..groups).map(|g| (0..bodies.len()).filter(|&b| bodies[b].group == g).collect()).collect();
        let group_arm = group_members.iter().map(|members| members.first().map_or(0, |&b| bodies[b].arm)).collect();
        LaneModel {
            group_members,
            joint_levers,
            layout,
            chains,
            bodies,
            sphere_local,
            sphere_radius,
            cluster_local,
            cluster_radius,
            cluster_spheres,
            groups,
            primitives,
            group_primitive_bodies,
            group_pairs,
            pair_tables: scene.shared_pair_tables().clone(),
            continuous: robot.arms.iter().flat_map(|arm| arm.chain.joints.iter().map(|j| j.continuous)).collect(),
            group_arm,
            arm_reach,
            reach,
            generation: GENERATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        }
    }

    pub fn data(&self) -> LaneData {
        let point = [Lanes::ZERO; 3];
        LaneData {
            q: vec![Lanes::ZERO; self.dof()],
            frames: [vec![LaneFrame::ZERO; self.chains[0].dof()], vec![LaneFrame::ZERO; self.chains[1].dof()]],
            bound_centre: vec![point; self.bodies.len()],
            group_lower: vec![point; self.groups],
            group_upper: vec![point; self.groups],
            world: vec![point; self.sphere_radius.len()],
            placed: vec![false; self.bodies.len()],
            cluster_world: vec![point; self.cluster_local.len()],
            cluster_placed: vec![false; self.cluster_local.len()],
            object_centre: [point; 2],
            half_width: Lanes::ZERO,
            sweeping: false,
            sweep_rates: vec![0.0; self.dof()],
            body_rates: vec![Lanes::ZERO; self.bodies.len().div_ceil(LANES)],
            object_rates: [0.0; 2],
            margin: vec![Lanes::ZERO; self.bodies.len()],
            object_margin: [Lanes::ZERO; 2],
            still: Default::default(),
            open_pairs: Vec::new(),
            open_primitives: Vec::new(),
        }
    }

    /// The object that arm `arm` of `robot` (this model's) holds. The primitives' f32 slack is
    /// sized for the robot's reach; an object that reaches farther from the world origin rounds
    /// in proportion to its reach, so its bounding sphere is grown by what the primitives would
    /// have been grown by at its reach (a grown shape moves a distance by at most √3 times as
    /// much, taken as 2).
    pub fn compile_object(&self, robot: &Robot, arm: ArmId, object: &AttachedObject) -> LaneObject {
        let f = |x: f64| x as f32;
        let chain = &robot.arm_by_id(arm).chain;
        let last = chain.dof() - 1;
        // Levers are measured in the last joint's frame.
        let extent = object.extent(chain);
        let object_reach = self.arm_reach[arm.index()] + chain.tcp_offset.translation.norm() + object.bound.centre.norm() + object.bound.radius;
        let slack = 2.0 * 8.0 * f32::EPSILON * f(3.0 * (object_reach - self.reach).max(0.0));
        LaneObject {
            bound: std::array::from_fn(|i| f(object.bound.centre[i])),
            radius: f(object.bound.radius) + LANE_MARGIN + slack,
            levers: (0..chain.dof()).map(|k| f(lever(chain, k, last, extent))).collect(),
            // The other gripper may touch the object but not the holder's closed fingers, which
            // share its bound: with fingers, the f64 checks tell the two apart.
            both_grippers: object.touchable_by_both_grippers && object.fingers.is_none(),
        }
    }
}
