//! What moves, as the checks hold it: each moving robot body's spheres (in clusters), its true
//! shapes for parry, and the objects held in the grippers; with the lever arms that bound how far
//! a body moves per unit of each joint.

use std::ops::Range;
use std::sync::Arc;

use parry3d_f64::shape::SharedShape;

use super::robot_model::{bound_of, object_spheres, CollisionBody};
use super::shapes::{inflated, Primitive};
use super::spheres::{cluster_spheres, Sphere};
use crate::math::Frame;
use crate::model::ArmChain;
use crate::Result;

/// Most spheres per cluster of a link's cover.
const SPHERE_CLUSTER: usize = 16;

/// Sphere centres in their anchor joint frame, and radii, of every moving body (structure of
/// arrays, body after body, each body's cluster after cluster).
#[derive(Clone, Debug, Default)]
pub struct SphereArrays {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub radius: Vec<f64>,
}

impl SphereArrays {
    pub fn len(&self) -> usize {
        self.radius.len()
    }

    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }

    fn push(&mut self, s: &Sphere) {
        self.x.push(s.centre.x);
        self.y.push(s.centre.y);
        self.z.push(s.centre.z);
        self.radius.push(s.radius);
    }

    /// How far body `spheres` reaches from its anchor frame, measured on its cover.
    pub fn extent(&self, spheres: Range<usize>) -> Extent {
        let reach = |f: &dyn Fn(usize) -> f64| spheres.clone().map(|i| f(i) + self.radius[i]).fold(0.0, f64::max);
        Extent {
            radial: reach(&|i| self.x[i].hypot(self.y[i])),
            full: reach(&|i| (self.x[i] * self.x[i] + self.y[i] * self.y[i] + self.z[i] * self.z[i]).sqrt()),
        }
    }
}

/// A robot body that an arm joint moves.
#[derive(Clone)]
pub struct MovingBody {
    /// Index among the robot's collision bodies.
    pub body: usize,
    /// 0 for the left arm, 1 for the right (an index, since the checks index arrays by it).
    pub arm: usize,
    pub joint: usize,
    /// Its spheres in the scene's [`SphereArrays`].
    pub spheres: Range<usize>,
    /// The spheres in clusters (see [`cluster_spheres`]): ranges of `spheres`, with bounds in the
    /// anchor frame.
    pub clusters: Vec<(Range<usize>, Sphere)>,
    pub parry_parts: Vec<(SharedShape, Frame)>,
    /// The same parts with each mesh replaced by its convex hull: a hull holds its mesh, so its
    /// distance bounds the true one from below, and GJK on it costs microseconds where a mesh
    /// pair costs tens. The clearance tables are built on them.
    pub hull_parts: Vec<(SharedShape, Frame)>,
    /// True geometry, placed in the anchor frame, for sphere-against-shape tests.
    pub parts: Vec<(Frame, Primitive)>,
}

impl MovingBody {
    /// Body `index` (`body`, carried by `joint` of arm `arm`), its spheres appended to `spheres`
    /// cluster by cluster, so that each cluster is a range of the arrays.
    pub fn new(index: usize, body: &CollisionBody, arm: usize, joint: usize, spheres: &mut SphereArrays) -> Result<MovingBody> {
        let start = spheres.len();
        let mut clusters = Vec::new();
        for members in cluster_spheres(&body.spheres, SPHERE_CLUSTER) {
            let first = spheres.len();
            for &i in &members {
                spheres.push(&body.spheres[i]);
            }
            let members: Vec<Sphere> = members.iter().map(|&i| body.spheres[i]).collect();
            clusters.push((first..spheres.len(), bound_of(&members)));
        }
        let mut parry_parts = Vec::new();
        for (origin, shape) in &body.parts {
            let (parry, convention) = shape.to_parry()?;
            parry_parts.push((parry, body.offset.compose(origin).compose(&convention)));
        }
        let parts = body.parts.iter().map(|(origin, shape)| (body.offset.compose(origin), shape.clone())).collect();
        let hull_parts = parry_parts
            .iter()
            .zip(&body.parts)
            .map(|((shape, local), (_, primitive))| match primitive {
                Primitive::Mesh(mesh) => {
                    let points: Vec<_> = mesh.vertices().iter().map(|v| parry3d_f64::math::Vector::new(v[0], v[1], v[2])).collect();
                    (SharedShape::convex_hull(&points).unwrap_or_else(|| shape.clone()), *local)
                }
                _ => (shape.clone(), *local),
            })
            .collect();
        Ok(MovingBody { body: index, arm, joint, spheres: start..spheres.len(), clusters, parry_parts, hull_parts, parts })
    }
}

/// An object held by a gripper: it moves with the TCP, may touch its own gripper, and
/// collides with everything else, the other arm included (but for the other gripper during the
/// exchange, when `touchable_by_both_grippers`).
#[derive(Clone)]
pub struct AttachedObject {
    pub name: String,
    pub shape: Primitive,
    pub object_in_tcp: Frame,
    /// Spheres in the TCP frame.
    pub spheres: Vec<Sphere>,
    pub bound: Sphere,
    pub sphere_error: f64,
    /// The parry shape, and its pose in the TCP frame.
    pub parry: (SharedShape, Frame),
    /// The other gripper may touch it too: it closes on the object or lets it go.
    pub touchable_by_both_grippers: bool,
    /// The holding hand's fingers, closed on the object, if the holder gave them.
    pub fingers: Option<Arc<ClosedFingers>>,
    /// Grown by a clearance ([`AttachedObject::kept_clear_by`]): checked against the other arm
    /// alone. The holding arm and the world stand still around it while the other arm moves, and
    /// were checked against the true object as the holder brought it there.
    pub kept_clear: bool,
}

/// The fingers of the hand that holds an object, closed at the grasp's width. The collision model
/// holds every finger open; a holding hand's fingers stand further in, next to the object, where
/// the other hand reaches to take it. They are rigid in the TCP frame while the hand holds, so
/// they travel with the object, and are checked against everything but their own arm and object
/// (no gripper but their own may touch them, even during the exchange).
#[derive(Clone)]
pub struct ClosedFingers {
    /// The finger joints' opening [m].
    pub width: f64,
    /// Spheres in the TCP frame: the open fingers' cover, moved.
    pub spheres: Vec<Sphere>,
    /// True shapes and their poses in the TCP frame.
    pub parts: Vec<(SharedShape, Frame)>,
}

impl AttachedObject {
    /// `shape` held at `object_in_tcp` in the TCP frame, covered by spheres within `max_error`.
    pub fn new(name: &str, shape: Primitive, object_in_tcp: Frame, max_error: f64) -> Result<AttachedObject> {
        shape.validate(&format!("object '{name}'"))?;
        let (spheres, sphere_error) = object_spheres(&shape, &object_in_tcp, max_error);
        let (parry, convention) = shape.to_parry()?;
        Ok(AttachedObject {
            name: name.to_string(),
            bound: bound_of(&spheres),
            spheres,
            sphere_error,
            parry: (parry, object_in_tcp.compose(&convention)),
            shape,
            object_in_tcp,
            touchable_by_both_grippers: false,
            fingers: None,
            kept_clear: false,
        })
    }

    /// The same object held at `object_in_tcp` instead: its sphere cover moved, not fitted again
    /// (a mesh's fit costs milliseconds; a planner holds one object at many grasps).
    pub fn held_at(&self, object_in_tcp: Frame) -> AttachedObject {
        let change = object_in_tcp.compose(&self.object_in_tcp.inverse());
        let spheres: Vec<Sphere> = self.spheres.iter().map(|s| Sphere { centre: change.transform_point(&s.centre), radius: s.radius }).collect();
        let object = AttachedObject {
            name: self.name.clone(),
            bound: Sphere { centre: change.transform_point(&self.bound.centre), radius: self.bound.radius },
            spheres,
            sphere_error: self.sphere_error,
            parry: (self.parry.0.clone(), change.compose(&self.parry.1)),
            shape: self.shape.clone(),
            object_in_tcp,
            touchable_by_both_grippers: self.touchable_by_both_grippers,
            fingers: None,
            kept_clear: self.kept_clear,
        };
        match &self.fingers {
            Some(fingers) => object.gripped_by(fingers.clone()),
            None => object,
        }
    }

    /// The object with the holding hand's `fingers` closed on it; its bound grows to hold them,
    /// so every cull on the bound sees the fingers too.
    pub fn gripped_by(mut self, fingers: Arc<ClosedFingers>) -> AttachedObject {
        let all: Vec<Sphere> = self.spheres.iter().chain(&fingers.spheres).copied().collect();
        self.bound = bound_of(&all);
        self.fingers = Some(fingers);
        self
    }

    /// The object and its holding fingers grown by `clearance` [m] on every side (spheres, bound
    /// and shapes), checked against the other arm alone (`kept_clear`): what must not touch the
    /// grown ones keeps that clearance from the true ones.
    /// The other hand reaching for the object keeps clear of them by this much, so that the
    /// tracking error of a real arm does not knock the object out of the holding hand.
    pub fn kept_clear_by(&self, clearance: f64) -> AttachedObject {
        let grow = |spheres: &[Sphere]| spheres.iter().map(|s| Sphere { centre: s.centre, radius: s.radius + clearance }).collect::<Vec<_>>();
        let fingers = self.fingers.as_ref().map(|fingers| {
            let parts = fingers.parts.iter().map(|(shape, local)| (inflated(shape, clearance), *local)).collect();
            Arc::new(ClosedFingers { width: fingers.width, spheres: grow(&fingers.spheres), parts })
        });
        let object = AttachedObject {
            spheres: grow(&self.spheres),
            bound: Sphere { centre: self.bound.centre, radius: self.bound.radius + clearance },
            parry: (inflated(&self.parry.0, clearance), self.parry.1),
            fingers: None,
            kept_clear: true,
            ..self.clone()
        };
        match fingers {
            Some(fingers) => object.gripped_by(fingers),
            None => object,
        }
    }

    /// The object, touchable by both grippers (held in one hand while the other takes or
    /// releases it).
    pub fn shared_by_both_grippers(mut self) -> AttachedObject {
        self.touchable_by_both_grippers = true;
        self
    }

    /// Whether the object held by arm `holder` may touch a body of arm `arm`.
    pub fn may_touch(&self, holder: usize, arm: usize, is_gripper: bool) -> bool {
        (is_gripper && (arm == holder || self.touchable_by_both_grippers)) || (self.kept_clear && arm == holder)
    }

    /// Whether the holding hand's closed fingers may touch a body of arm `arm`: only their own
    /// arm's (the open fingers' model already keeps the rest of that arm clear of them).
    pub fn fingers_may_touch(holder: usize, arm: usize) -> bool {
        arm == holder
    }

    /// How far the object reaches from the origin of `chain`'s last joint frame, where its
    /// levers are measured.
    pub fn extent(&self, chain: &ArmChain) -> Extent {
        let centre = chain.tcp_offset.transform_point(&self.bound.centre);
        Extent { radial: centre.x.hypot(centre.y) + self.bound.radius, full: centre.norm() + self.bound.radius }
    }
}

/// How far a body reaches from its anchor frame: from the z axis (`radial`) and from the origin
/// (`full`), measured on its sphere cover, which holds the geometry.
#[derive(Clone, Copy, Debug)]
pub struct Extent {
    pub radial: f64,
    pub full: f64,
}

/// Lever arm of joint `k` over the body on joint `jb`: a bound on how far any of its points
/// moves per radian of joint k. The body's own joint turns it about its z axis, so only the
/// radial extent counts; an earlier joint's axis passes through that joint's origin, which is at
/// most the links in between away.
pub fn lever(chain: &ArmChain, k: usize, jb: usize, extent: Extent) -> f64 {
    if chain.joints[k].prismatic {
        return 1.0;
    }
    if k == jb {
        return extent.radial;
    }
    let links: f64 = chain.joints[k + 1..=jb].iter().map(|j| j.pre.translation.norm()).sum();
    links + extent.full
}
