//! The door from a planner into collision checking, after OMPL's StateValidityChecker and
//! MotionValidator: whether a configuration is valid, and whether the straight segment between
//! two is. A planner holds one [`MotionValidity`] per layer of the scene it plans in (the object
//! in the left hand, in both, in the right hand) and a workspace per thread.

use crate::collision::{check_motion, CheckerData, CollisionChecker, MotionCheck};
use crate::Result;

/// Validity of configurations and of the straight motions between them.
pub trait MotionValidity {
    /// Mutable state of the checks, one per thread: made once, reused for every call.
    type Workspace;

    fn workspace(&self) -> Self::Workspace;

    /// Whether configuration `q` is valid.
    fn is_valid(&self, workspace: &mut Self::Workspace, q: &[f64]) -> bool;

    /// Whether the straight segment from `a` to `b` (in joint space) is valid.
    fn is_motion_valid(&self, workspace: &mut Self::Workspace, a: &[f64], b: &[f64]) -> bool;
}

/// Collision-free configurations and motions of one checker (a scene with its held objects),
/// checked as `motion` says: states `max_step` apart in the joint space's metric, or the whole
/// segment (`MotionCheck::continuous`). A configuration that the checker refuses (outside the
/// values it checks, or not finite) is invalid.
#[derive(Clone)]
pub struct CollisionValidity {
    checker: CollisionChecker,
    motion: MotionCheck,
}

/// The workspace of [`CollisionValidity`]: the checker's, which also keeps what the checks
/// proved about an arm held still from call to call, and an interpolated state.
pub struct ValidityWorkspace {
    data: CheckerData,
    state: Vec<f64>,
}

impl CollisionValidity {
    /// An error names `max_step` or `depth_tolerance` where `motion` is not a valid check.
    pub fn new(checker: CollisionChecker, motion: MotionCheck) -> Result<CollisionValidity> {
        motion.validate()?;
        Ok(CollisionValidity { checker, motion })
    }

    pub fn checker(&self) -> &CollisionChecker {
        &self.checker
    }

    pub fn motion(&self) -> &MotionCheck {
        &self.motion
    }
}

impl MotionValidity for CollisionValidity {
    type Workspace = ValidityWorkspace;

    fn workspace(&self) -> ValidityWorkspace {
        ValidityWorkspace { data: self.checker.data(), state: Vec::with_capacity(self.checker.dof()) }
    }

    fn is_valid(&self, workspace: &mut ValidityWorkspace, q: &[f64]) -> bool {
        self.checker.scene().check_configuration(q).is_ok() && !self.checker.in_collision(&mut workspace.data, q, self.motion.mode)
    }

    fn is_motion_valid(&self, workspace: &mut ValidityWorkspace, a: &[f64], b: &[f64]) -> bool {
        let scene = self.checker.scene();
        scene.check_configuration(a).is_ok()
            && scene.check_configuration(b).is_ok()
            && !check_motion(&self.checker, &mut workspace.data, a, b, &self.motion, &mut workspace.state).1
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::collision::{build_collision_model, AcmSettings, CheckMode, CollisionScene, Obstacle, Primitive, SphereModelSettings, TriangleMesh};
    use crate::kinematics::{forward_kinematics, ChainData};
    use crate::math::Frame;
    use crate::model::{ArmId, Robot};
    use crate::planning::JointSpace;

    fn robot() -> Arc<Robot> {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
        Arc::new(Robot::from_files(None, &dir.join("robot.yaml"), &[]).unwrap())
    }

    fn no_meshes(path: &std::path::Path, _: [f64; 3]) -> crate::Result<TriangleMesh> {
        panic!("the shipped robot has no meshes, asked for {}", path.display())
    }

    /// A segment of the left arm whose ends are free but whose middle passes through a box
    /// placed at the middle state's TCP, and the checker with that box: the first joint and
    /// swing (from home) for which both ends are free with the box in place.
    fn through_a_box() -> (CollisionChecker, Vec<f64>, Vec<f64>, Vec<f64>) {
        let robot = robot();
        let (bodies, acm, _) =
            build_collision_model(&robot, &SphereModelSettings::default(), &AcmSettings { samples: 500, seed: 0 }, &no_meshes, None, &[]).unwrap();
        let scene = CollisionScene::new(robot.clone(), bodies, acm).unwrap();
        let layout = robot.layout();
        let home = layout.join(&robot.arms[0].home, &robot.arms[1].home);
        let space = JointSpace::new(&robot);
        let chain = &robot.arms[0].chain;
        let mut kinematics = ChainData::new(chain);
        for joint in layout.range(ArmId::Left) {
            for swing in [0.6, 0.8, 1.0] {
                let (mut a, mut b) = (home.clone(), home.clone());
                a[joint] -= swing;
                b[joint] += swing;
                let mut middle = home.clone();
                space.interpolate(&a, &b, 0.5, &mut middle);
                forward_kinematics(chain, &mut kinematics, layout.arm(&middle, ArmId::Left));
                let at = kinematics.tcp.translation;
                let block = Obstacle::new("block", Primitive::Box { half: [0.06; 3] }, Frame::from_translation([at.x, at.y, at.z])).unwrap();
                let checker = CollisionChecker::new(Arc::new(scene.with_obstacles(vec![block])));
                let mut data = checker.data();
                if !checker.in_collision(&mut data, &a, CheckMode::Fast) && !checker.in_collision(&mut data, &b, CheckMode::Fast) {
                    return (checker, a, b, middle);
                }
            }
        }
        panic!("no free swing of the left arm from home");
    }

    #[test]
    fn a_motion_through_an_obstacle_between_free_ends_is_invalid() {
        let (checker, a, b, middle) = through_a_box();
        for motion in
            [MotionCheck::discrete(0.02, CheckMode::Fast), MotionCheck::discrete(0.02, CheckMode::Exact), MotionCheck::continuous(0.02, CheckMode::Exact, 1e-5)]
        {
            let validity = CollisionValidity::new(checker.clone(), motion).unwrap();
            let mut workspace = validity.workspace();
            assert!(validity.is_valid(&mut workspace, &a) && validity.is_valid(&mut workspace, &b), "{motion:?}: the ends are free");
            assert!(!validity.is_valid(&mut workspace, &middle), "{motion:?}: the middle state collides");
            assert!(!validity.is_motion_valid(&mut workspace, &a, &b), "{motion:?}: a motion through the box is invalid");
            // Each half up to a free state short of the box is valid.
            let space = JointSpace::new(checker.robot());
            let mut near = a.clone();
            space.interpolate(&a, &b, 0.1, &mut near);
            assert!(validity.is_motion_valid(&mut workspace, &a, &near), "{motion:?}: a short free motion is valid");
        }
    }

    #[test]
    fn refused_configurations_are_invalid() {
        let (checker, a, _, _) = through_a_box();
        let validity = CollisionValidity::new(checker, MotionCheck::discrete(0.02, CheckMode::Fast)).unwrap();
        let mut workspace = validity.workspace();
        let mut bad = a.clone();
        bad[0] = f64::NAN;
        assert!(!validity.is_valid(&mut workspace, &bad));
        assert!(!validity.is_motion_valid(&mut workspace, &a, &bad));
        assert!(!validity.is_valid(&mut workspace, &a[1..]));
        let refused = CollisionValidity::new(validity.checker().clone(), MotionCheck::discrete(0.0, CheckMode::Fast));
        assert!(refused.err().expect("a zero step is refused").to_string().contains("max_step"));
    }
}
