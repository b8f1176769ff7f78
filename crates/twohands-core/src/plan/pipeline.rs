//! From a task to a motion plan: Algorithm 1 (DualArmPlanner) and its single-arm counterpart,
//! with the reachability map as a prior and IK as the judge.
//!
//! ```text
//! for each arm A the map puts near the start and the goal:           single arm first
//!     G ← GraspGeneration(A, T_s, T_g);  for x ∈ G: try pick, carry, place with x
//! for each handover direction (A_s → A_g) and candidate T_h, best first:
//!     G_s ← GraspGeneration(A_s, T_s, T_h)
//!     for x ∈ G_s:
//!         Simulate(x, A_s, T_h)                      A_s holds the object at T_h
//!         G_g ← GraspGeneration(A_g, T_h, T_g)        A_s's hand and arm are obstacles
//!         if G_g ≠ ∅: plan both arms' paths with x and G_g.front(); done
//! ```

use std::time::Instant;

use super::motion_plan::{HoldSpan, Motion, MotionPlan, Segment, Support, Surroundings, UsedGrasp};
use super::report::Report;
use super::world::{ObjectState, PlanningWorld};
use crate::collision::Primitive;
use crate::grasp::{
    grasp_set, intersect_by_goal_manipulability, sample_grasps, Grasp, GraspPair, GraspRejections, GraspSampling, GraspSetSettings, GraspSolution,
};
use crate::ik::IkSolver;
use crate::math::Frame;
use crate::model::{ArmId, Gripper, Robot};
use crate::planning::{
    cartesian_line, ik_birrt, shortcut, CartesianSettings, GoalConfigurations, IkBiRrtSettings, JointSpace, MotionValidity, PathFailure, PlannerStats,
    ShortcutSettings,
};
use crate::{Error, Result};

#[derive(Clone, Debug, PartialEq)]
pub struct PipelineSettings {
    pub grasps: GraspSetSettings,
    pub sampling: GraspSampling,
    pub birrt: IkBiRrtSettings,
    pub shortcut: ShortcutSettings,
    pub cartesian: CartesianSettings,
    /// How far the object is lifted off its support, and lowered onto it [m].
    pub lift_distance: f64,
    /// Handover poses tried, best first.
    pub max_handover_candidates: usize,
    /// Handover candidates closer than this to one already taken are skipped [m]: the map ranks
    /// neighbouring voxels alike, and a few metres apart give the grasps more to choose from than
    /// many side by side.
    pub handover_spacing: f64,
    /// Turns of the object about the vertical tried at each handover position, as offsets from the
    /// rotation interpolated between start and goal [rad], in order (the first is usually 0). The
    /// paper fixes the rotation; a turn there changes where each hand's grasp sits around the
    /// object, and is often what lets both hands in.
    pub handover_turns: Vec<f64>,
    /// Grasps tried per stage before giving up on a candidate.
    pub max_grasp_attempts: usize,
    /// Algorithm 1 takes the second arm's grasps by manipulability at the goal; with this, those
    /// that approach the object from the side opposite the first hand's approach (in the object's
    /// frame) come first, each half in that order: a hand coming from the same side as the other
    /// nearly always meets it.
    pub opposite_grasps_first: bool,
    /// How far [m] an arm's paths keep from the object, resting or held, and from the fingers
    /// that hold it: to a pregrasp, home, and beside the other hand holding it; not the straight
    /// approach, lift, place and retreat, which must come close. A planned path may graze them;
    /// a real arm's tracking error then knocks the object over or out of the hand.
    pub object_clearance: f64,
    /// Wall-clock limit of the whole plan [s]: each path search gets what is left.
    pub time_limit: f64,
}

impl Default for PipelineSettings {
    fn default() -> Self {
        Self {
            grasps: GraspSetSettings::default(),
            sampling: GraspSampling::default(),
            birrt: IkBiRrtSettings::default(),
            shortcut: ShortcutSettings::default(),
            cartesian: CartesianSettings::default(),
            lift_distance: 0.05,
            max_handover_candidates: 20,
            handover_spacing: 0.06,
            handover_turns: [0.0, -90.0, 90.0, 180.0, -45.0, 45.0, -135.0, 135.0].iter().map(|d: &f64| d.to_radians()).collect(),
            max_grasp_attempts: 6,
            opposite_grasps_first: true,
            object_clearance: 0.005,
            time_limit: 10.0,
        }
    }
}

/// The task, with what the reachability map says of it.
#[derive(Clone, Debug)]
pub struct TaskInput {
    pub object: Primitive,
    pub start: Frame,
    pub goal: Frame,
    /// Arms to try alone, in order (those the map puts near both the start and the goal).
    pub single_arm: Vec<ArmId>,
    /// Handover directions to try, in order, as (first arm, second arm).
    pub handover_directions: Vec<(ArmId, ArmId)>,
    /// Handover poses, best first, with both arms' manipulability from the map [left, right].
    pub handovers: Vec<(Frame, [f64; 2])>,
}

/// What the pipeline found.
#[derive(Clone, Debug)]
pub struct PipelineOutcome {
    /// `None`: infeasible (see `reason` and `report`).
    pub motion: Option<MotionPlan>,
    /// "single_left", "handover_left_to_right", ..., or "infeasible".
    pub strategy: String,
    pub reason: String,
    pub handover: Option<(Frame, [f64; 2])>,
    pub report: Report,
    /// Wall time per stage [s], in order.
    pub stage_seconds: Vec<(String, f64)>,
}

struct Pipeline<'a, W: PlanningWorld> {
    robot: &'a Robot,
    solvers: [&'a dyn IkSolver; 2],
    world: &'a W,
    settings: &'a PipelineSettings,
    report: Report,
    stage_seconds: Vec<(String, f64)>,
    /// Seeds each planner call differently but reproducibly.
    calls: u64,
    deadline: Instant,
    /// The validity grasp sampling last used, kept while the arm, the other arm and the object's
    /// state stay the same.
    sampling_validity: Option<SamplingValidity<W::Validity>>,
    /// Grasps found out of reach, per arm and object pose (see [`pose_key`]).
    unreachable_cache: std::collections::HashMap<(ArmId, [u64; 12]), std::collections::HashSet<usize>>,
    /// Each arm's grasp set, made once.
    grasp_sets_cache: [Option<std::sync::Arc<Vec<Grasp>>>; 2],
    /// SampleGrasps at the start and the goal, per arm: the same for every option tried.
    ends_cache: std::collections::HashMap<(ArmId, FixedEnd), Vec<GraspSolution>>,
}

fn home(robot: &Robot, arm: ArmId) -> Vec<f64> {
    robot.arm_by_id(arm).home.clone()
}

/// Grasps sampled between two looks at the clock: few, since a grasp of a numeric-IK arm with mesh
/// links (PR2) can take a tenth of a second to settle (up to 16 IK solutions checked exactly).
const SAMPLING_CHUNK: usize = 4;

/// A pose as a hashable key: its exact bits.
fn pose_key(pose: &Frame) -> [u64; 12] {
    std::array::from_fn(|i| if i < 9 { pose.rotation[i].to_bits() } else { pose.translation[i - 9].to_bits() })
}

fn lifted(pose: &Frame, height: f64) -> Frame {
    Frame::new(pose.rotation, pose.translation + nalgebra::Vector3::z() * height)
}

/// A pick (or a hand-over take): the straight approach to the grasp.
struct Approach {
    /// Pregrasp to grasp.
    path: Vec<Vec<f64>>,
}

/// One object pose of Algorithm 2: where the object is, where the other arm stands, and the
/// object's state for a given grasp.
struct PoseOfTask<'s> {
    pose: &'s Frame,
    other_q: &'s [f64],
    object: &'s dyn Fn(&Grasp) -> ObjectState,
}

/// A validity of grasp sampling, and what it was made for.
struct SamplingValidity<V: MotionValidity> {
    arm: ArmId,
    other_q: Vec<f64>,
    state: ObjectState,
    validity: V,
    workspace: V::Workspace,
}

/// The ends of the task, where the object rests and the other arm stands at home.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum FixedEnd {
    Start,
    Goal,
}

impl FixedEnd {
    fn name(self) -> &'static str {
        match self {
            FixedEnd::Start => "start",
            FixedEnd::Goal => "goal",
        }
    }
}

/// A grasp taken by an arm at an object pose.
struct GraspAt<'g> {
    grasp: &'g Grasp,
    q: &'g [f64],
    pose: &'g Frame,
}

impl<'a, W: PlanningWorld> Pipeline<'a, W> {
    fn timed<T>(&mut self, stage: &str, f: impl FnOnce(&mut Self) -> T) -> T {
        let began = Instant::now();
        let out = f(self);
        self.stage_seconds.push((stage.to_string(), began.elapsed().as_secs_f64()));
        out
    }

    /// The grasp set of `arm`'s gripper for `object`, made once per plan.
    fn grasps_of(&mut self, arm: ArmId, object: &Primitive) -> Result<std::sync::Arc<Vec<Grasp>>> {
        if let Some(grasps) = &self.grasp_sets_cache[arm.index()] {
            return Ok(grasps.clone());
        }
        let grasps = std::sync::Arc::new(grasp_set(object, self.gripper(arm)?, &self.settings.grasps)?);
        if grasps.is_empty() {
            let gripper = self.gripper(arm)?;
            let opening = gripper.opening()?;
            self.report.count(&format!("{arm} grasps"), &format!("none fits the gripper (its stroke opens {opening:.3} m)"), 1);
        }
        self.grasp_sets_cache[arm.index()] = Some(grasps.clone());
        Ok(grasps)
    }

    fn seconds_left(&self) -> f64 {
        self.deadline.saturating_duration_since(Instant::now()).as_secs_f64()
    }

    fn out_of_time(&self) -> bool {
        self.seconds_left() <= 0.0
    }

    fn gripper(&self, arm: ArmId) -> Result<&'a Gripper> {
        self.robot.arm_by_id(arm).gripper.as_ref().ok_or_else(|| {
            Error::invalid(format!("arms.{arm}.gripper"), "grasp planning needs the arm's gripper (links and finger_joints) in the robot config")
        })
    }

    fn space(&self, arm: ArmId) -> JointSpace {
        JointSpace::of_arm(self.robot, arm)
    }

    /// SampleGrasps(A, T) with the object in `state` and the other arm at `other_q`.
    fn sample(
        &mut self,
        stage: &str,
        arm: ArmId,
        grasps: &[Grasp],
        pose: &Frame,
        other_q: &[f64],
        state: &dyn Fn(&Grasp) -> ObjectState,
    ) -> Result<Vec<GraspSolution>> {
        let mut rejections = GraspRejections::default();
        let world = self.world;
        let mut error = None;
        // One validity (and workspace) serves every IK solution of a grasp, and every grasp that
        // leaves the object in the same state, from call to call.
        let cache = &mut self.sampling_validity;
        let mut is_free = |grasp: &Grasp, q: &[f64]| {
            let wanted = state(grasp);
            let fresh = cache.as_ref().is_some_and(|c| c.arm == arm && c.other_q == other_q && c.state == wanted);
            if !fresh {
                match world.configuration_validity(arm, other_q, &wanted) {
                    Ok(validity) => {
                        let workspace = validity.workspace();
                        *cache = Some(SamplingValidity { arm, other_q: other_q.to_vec(), state: wanted, validity, workspace });
                    }
                    Err(e) => {
                        error.get_or_insert(e);
                        return false;
                    }
                }
            }
            let c = cache.as_mut().expect("set just above");
            c.validity.is_valid(&mut c.workspace, q)
        };
        // A grasp out of reach at a pose stays so whatever the other arm and the object do.
        let key = (arm, pose_key(pose));
        let known = self.unreachable_cache.entry(key).or_default();
        let reachable: Vec<Grasp> = grasps.iter().filter(|g| !known.contains(&g.id)).cloned().collect();
        rejections.no_ik = grasps.len() - reachable.len();
        // In chunks, so that the time limit holds while a large set (a mesh's) is sampled.
        let mut found = Vec::new();
        for chunk in reachable.chunks(SAMPLING_CHUNK) {
            if self.deadline <= Instant::now() {
                self.report.count(stage, "time limit reached", 1);
                break;
            }
            found.extend(sample_grasps(self.solvers[arm.index()], chunk, pose, &home(self.robot, arm), &self.settings.sampling, &mut is_free, &mut rejections));
        }
        self.unreachable_cache.entry(key).or_default().extend(rejections.unreachable.iter().copied());
        if let Some(error) = error {
            return Err(error);
        }
        self.report.grasps(stage, grasps.len(), &rejections);
        Ok(found)
    }

    /// SampleGrasps at the start or the goal, which stay the same across the options tried (the
    /// other arm stands at home there): sampled once per arm and end.
    fn sampled_at_end(&mut self, arm: ArmId, end: FixedEnd, grasps: &[Grasp], at: PoseOfTask) -> Result<Vec<GraspSolution>> {
        if let Some(found) = self.ends_cache.get(&(arm, end)) {
            return Ok(found.clone());
        }
        let found = self.sample(&format!("{arm} grasps at the {}", end.name()), arm, grasps, at.pose, at.other_q, at.object)?;
        self.ends_cache.insert((arm, end), found.clone());
        Ok(found)
    }

    /// Algorithm 2 for `arm` between the start or the goal (`fixed`, sampled once) and another pose
    /// (`other`, named), sorted by the manipulability at the later of the two poses.
    fn generate(&mut self, arm: ArmId, grasps: &[Grasp], fixed: (FixedEnd, PoseOfTask), other: (&str, PoseOfTask)) -> Result<Vec<GraspPair>> {
        let at_fixed = self.sampled_at_end(arm, fixed.0, grasps, fixed.1)?;
        if at_fixed.is_empty() {
            return Ok(Vec::new());
        }
        // Only grasps valid at the fixed end matter at the other pose.
        let kept: Vec<Grasp> = at_fixed.iter().map(|s| grasps[s.grasp].clone()).collect();
        let (label, at) = other;
        let at_other = self.sample(&format!("{arm} grasps at the {label}"), arm, &kept, at.pose, at.other_q, at.object)?;
        Ok(match fixed.0 {
            FixedEnd::Start => intersect_by_goal_manipulability(at_fixed, at_other),
            FixedEnd::Goal => intersect_by_goal_manipulability(at_other, at_fixed),
        })
    }

    /// A shortcut IK-BiRRT path of `arm` from `from` to one of `goals`.
    fn connect(&mut self, stage: &str, arm: ArmId, from: &[f64], goals: Vec<Vec<f64>>, other_q: &[f64], object: &ObjectState) -> Result<Option<Vec<Vec<f64>>>> {
        match self.search(arm, from, goals, other_q, object)? {
            Ok(path) => Ok(Some(path)),
            Err(failure) => {
                self.report.count(stage, failure.describe(), 1);
                Ok(None)
            }
        }
    }

    /// [`Self::connect`] keeping `object_clearance` from the object (`object` kept clear), and
    /// the state it kept: the plain one where an end of the path stands closer to the object
    /// than that (a home beside the goal), which the report counts.
    fn connect_kept_clear(
        &mut self,
        stage: &str,
        arm: ArmId,
        from: &[f64],
        goals: Vec<Vec<f64>>,
        other_q: &[f64],
        object: &ObjectState,
    ) -> Result<Option<(Vec<Vec<f64>>, ObjectState)>> {
        if self.settings.object_clearance > 0.0 {
            let kept_clear = object.clone().kept_clear_by(self.settings.object_clearance);
            match self.search(arm, from, goals.clone(), other_q, &kept_clear)? {
                Ok(path) => return Ok(Some((path, kept_clear))),
                Err(PathFailure::StartInvalid | PathFailure::NoValidGoal) => {
                    self.report.count(stage, "an end within object_clearance of the object: planned without it", 1);
                }
                Err(failure) => {
                    self.report.count(stage, failure.describe(), 1);
                    return Ok(None);
                }
            }
        }
        Ok(self.connect(stage, arm, from, goals, other_q, object)?.map(|path| (path, object.clone())))
    }

    /// One IK-BiRRT search and its shortcutting, or why it found no path.
    fn search(
        &mut self,
        arm: ArmId,
        from: &[f64],
        goals: Vec<Vec<f64>>,
        other_q: &[f64],
        object: &ObjectState,
    ) -> Result<std::result::Result<Vec<Vec<f64>>, PathFailure>> {
        let left = self.seconds_left();
        if left <= 0.0 {
            return Ok(Err(PathFailure::Timeout));
        }
        let validity = self.world.validity(arm, other_q, object)?;
        let space = self.space(arm);
        self.calls += 1;
        let birrt = IkBiRrtSettings {
            seed: self.settings.birrt.seed ^ self.calls.wrapping_mul(0x9E37_79B9_7F4A_7C15),
            time_limit: self.settings.birrt.time_limit.min(left),
            ..self.settings.birrt.clone()
        };
        let mut stats = PlannerStats::default();
        Ok(ik_birrt(&space, &validity, from, &mut GoalConfigurations::new(goals), &birrt, &mut stats)?.map(|mut path| {
            let mut workspace = validity.workspace();
            let settings = ShortcutSettings { seed: birrt.seed, deadline: Some(self.deadline), ..self.settings.shortcut.clone() };
            shortcut(&validity, &mut workspace, &mut path, &settings);
            path
        }))
    }

    /// A straight TCP line of `arm` from `from` to `to`, checked in `object`'s state.
    fn line(&mut self, stage: &str, arm: ArmId, from: &[f64], to: &Frame, other_q: &[f64], object: &ObjectState) -> Result<Option<Vec<Vec<f64>>>> {
        let validity = self.world.validity(arm, other_q, object)?;
        let mut workspace = validity.workspace();
        match cartesian_line(self.solvers[arm.index()], &validity, &mut workspace, from, to, &self.settings.cartesian)? {
            Ok(path) => Ok(Some(path)),
            Err(failure) => {
                let reason = match failure {
                    crate::planning::CartesianFailure::NoIk { .. } => "no IK along the straight line",
                    crate::planning::CartesianFailure::Collision { .. } => "straight line in collision",
                };
                self.report.count(stage, reason, 1);
                Ok(None)
            }
        }
    }

    /// The approach to a grasp at `pose`: the straight line back from the grasp configuration to
    /// the pregrasp pose, reversed. The object rests there, touchable by this gripper, unless
    /// `object` says otherwise (during a hand-over, the other hand holds it).
    fn approach(&mut self, stage: &str, arm: ArmId, at: GraspAt, other_q: &[f64], object: &ObjectState) -> Result<Option<Approach>> {
        let pregrasp = at.grasp.pregrasp_pose(at.pose);
        Ok(self.line(stage, arm, at.q, &pregrasp, other_q, object)?.map(|mut path| {
            path.reverse();
            Approach { path }
        }))
    }

    /// The vertical line from the grasp configuration at `pose` up by the lift distance: the first
    /// step is checked with the object still resting (it leaves its support), the rest with it held.
    fn lift(&mut self, stage: &str, arm: ArmId, at: GraspAt, other_q: &[f64]) -> Result<Option<Vec<Vec<f64>>>> {
        let resting = ObjectState::resting(*at.pose, Some(arm));
        let up = lifted(&at.grasp.tcp_pose(at.pose), self.settings.lift_distance);
        let Some(path) = self.line(stage, arm, at.q, &up, other_q, &resting)? else { return Ok(None) };
        let held = self.world.validity(arm, other_q, &ObjectState::held(arm, at.grasp, None))?;
        let mut workspace = held.workspace();
        let clear = path.iter().skip(1).all(|q| held.is_valid(&mut workspace, q))
            && path.windows(2).skip(1).all(|w| held.is_motion_valid(&mut workspace, &w[0], &w[1]));
        if !clear {
            self.report.count(stage, "held object in collision while lifting", 1);
            return Ok(None);
        }
        Ok(Some(path))
    }

    fn single_arm(&mut self, arm: ArmId, task: &TaskInput) -> Result<Option<MotionPlan>> {
        let gripper = self.gripper(arm)?;
        let grasps = self.grasps_of(arm, &task.object)?;
        let other = arm.other();
        let other_home = home(self.robot, other);
        let (start, goal) = (task.start, task.goal);
        let at_start = move |_: &Grasp| ObjectState::resting(start, Some(arm));
        let at_goal = move |_: &Grasp| ObjectState::resting(goal, Some(arm));
        let pairs = self.timed(&format!("{arm} grasps, one arm"), |p| {
            p.generate(
                arm,
                &grasps,
                (FixedEnd::Start, PoseOfTask { pose: &start, other_q: &other_home, object: &at_start }),
                ("goal", PoseOfTask { pose: &goal, other_q: &other_home, object: &at_goal }),
            )
        })?;
        for pair in pairs.iter().take(self.settings.max_grasp_attempts) {
            if self.out_of_time() {
                break;
            }
            let grasp = &grasps[pair.grasp];
            if let Some(plan) = self.timed(&format!("{arm} paths, one arm"), |p| p.single_arm_paths(arm, grasp, pair, task, gripper))? {
                return Ok(Some(plan));
            }
        }
        Ok(None)
    }

    fn single_arm_paths(&mut self, arm: ArmId, grasp: &Grasp, pair: &GraspPair, task: &TaskInput, gripper: &Gripper) -> Result<Option<MotionPlan>> {
        let other_q = home(self.robot, arm.other());
        let home_q = home(self.robot, arm);
        let held = ObjectState::held(arm, grasp, None);
        let Some(pick) = self.approach(
            &format!("{arm} approach at the start"),
            arm,
            GraspAt { grasp, q: &pair.at_start.q, pose: &task.start },
            &other_q,
            &ObjectState::resting(task.start, Some(arm)),
        )?
        else {
            return Ok(None);
        };
        let Some(lift) = self.lift(&format!("{arm} lift at the start"), arm, GraspAt { grasp, q: &pair.at_start.q, pose: &task.start }, &other_q)? else {
            return Ok(None);
        };
        let Some(mut lower) = self.lift(&format!("{arm} place at the goal"), arm, GraspAt { grasp, q: &pair.at_goal.q, pose: &task.goal }, &other_q)? else {
            return Ok(None);
        };
        lower.reverse();
        let retreat_pose = grasp.retreat_pose(&task.goal);
        let Some(retreat) =
            self.line(&format!("{arm} retreat at the goal"), arm, &pair.at_goal.q, &retreat_pose, &other_q, &ObjectState::resting(task.goal, Some(arm)))?
        else {
            return Ok(None);
        };
        let Some((transit, resting_start)) = self.connect_kept_clear(
            &format!("{arm} path to the pregrasp"),
            arm,
            &home_q,
            vec![pick.path[0].clone()],
            &other_q,
            &ObjectState::resting(task.start, None),
        )?
        else {
            return Ok(None);
        };
        let Some(carry) =
            self.connect(&format!("{arm} carry to the goal"), arm, lift.last().expect("a line has states"), vec![lower[0].clone()], &other_q, &held)?
        else {
            return Ok(None);
        };
        let Some((back, resting_goal)) = self.connect_kept_clear(
            &format!("{arm} path home"),
            arm,
            retreat.last().expect("a line has states"),
            vec![home_q],
            &other_q,
            &ObjectState::resting(task.goal, None),
        )?
        else {
            return Ok(None);
        };
        let open = gripper.opening()?;
        let touching_start = ObjectState::resting(task.start, Some(arm));
        let touching_goal = ObjectState::resting(task.goal, Some(arm));
        let around = |object: &ObjectState, support: Option<Support>| Some(Surroundings { other_q: other_q.clone(), object: object.clone(), support });
        let mut plan = MotionPlan::default();
        let mut push = |name: &str, motion: Motion, surroundings: Option<Surroundings>| {
            plan.segments.push(Segment { name: format!("{arm}: {name}"), motion, surroundings });
            plan.segments.len() - 1
        };
        push("to the pregrasp", Motion::Arm { arm, path: transit }, around(&resting_start, None));
        push("approach", Motion::Arm { arm, path: pick.path }, around(&touching_start, None));
        let closed = push("close", Motion::Fingers { arm, from: open, to: grasp.width }, None);
        push("lift", Motion::Arm { arm, path: lift }, around(&held, Some(Support::Leaving(task.start))));
        push("carry", Motion::Arm { arm, path: carry }, around(&held, None));
        push("place", Motion::Arm { arm, path: lower }, around(&held, Some(Support::Reaching(task.goal))));
        let opened = push("open", Motion::Fingers { arm, from: grasp.width, to: open }, None);
        push("retreat", Motion::Arm { arm, path: retreat }, around(&touching_goal, None));
        push("home", Motion::Arm { arm, path: back }, around(&resting_goal, None));
        plan.holds.push(HoldSpan { arm, from_segment: closed, until_segment: opened, object_in_tcp: grasp.object_in_tcp() });
        plan.grasps.push(UsedGrasp { arm, at: "start", grasp: grasp.clone(), manipulability: [pair.at_start.manipulability, pair.at_goal.manipulability] });
        Ok(Some(plan))
    }

    fn handover(&mut self, first: ArmId, second: ArmId, handover: &Frame, task: &TaskInput) -> Result<Option<MotionPlan>> {
        let (first_grasps, second_grasps) = (self.grasps_of(first, &task.object)?, self.grasps_of(second, &task.object)?);
        let (start, goal, handover) = (task.start, task.goal, *handover);
        let (first_home, second_home) = (home(self.robot, first), home(self.robot, second));
        let at_start = move |_: &Grasp| ObjectState::resting(start, Some(first));
        let held_by_first = move |g: &Grasp| ObjectState::held(first, g, None);
        let first_pairs = self.timed(&format!("{first} grasps, start to handover"), |p| {
            p.generate(
                first,
                &first_grasps,
                (FixedEnd::Start, PoseOfTask { pose: &start, other_q: &second_home, object: &at_start }),
                ("handover", PoseOfTask { pose: &handover, other_q: &second_home, object: &held_by_first }),
            )
        })?;
        for x in first_pairs.iter().take(self.settings.max_grasp_attempts) {
            if self.out_of_time() {
                break;
            }
            // Simulate(x, A_s, T_h): the first arm holds the object at the handover.
            let first_grasp = first_grasps[x.grasp].clone();
            let first_at_handover = x.at_goal.q.clone();
            let shared_by_first = ObjectState::held(first, &first_grasp, Some(second));
            let shared = move |_: &Grasp| shared_by_first.clone();
            // Algorithm 1's second arm, lazily: its grasps valid at the goal, best manipulability
            // there first, each tried at the handover until one works.
            let at_goal = move |_: &Grasp| ObjectState::resting(goal, Some(second));
            let mut by_goal = self.timed(&format!("{second} grasps, handover to goal"), |p| {
                p.sampled_at_end(second, FixedEnd::Goal, &second_grasps, PoseOfTask { pose: &goal, other_q: &first_home, object: &at_goal })
            })?;
            by_goal.sort_by(|a, b| b.manipulability.total_cmp(&a.manipulability).then(a.grasp.cmp(&b.grasp)));
            if self.settings.opposite_grasps_first {
                // Stable: by manipulability within each half.
                let approach = first_grasp.approach();
                by_goal.sort_by_key(|s| second_grasps[s.grasp].approach().dot(&approach) > 0.0);
            }
            let mut attempts = 0;
            for at_goal_solution in by_goal {
                if attempts >= self.settings.max_grasp_attempts || self.out_of_time() {
                    break;
                }
                let candidate = [second_grasps[at_goal_solution.grasp].clone()];
                let at_handover = self.timed(&format!("{second} grasps, handover to goal"), |p| {
                    p.sample(&format!("{second} grasps at the handover"), second, &candidate, &handover, &first_at_handover, &shared)
                })?;
                let Some(at_start) = at_handover.into_iter().next() else { continue };
                attempts += 1;
                let y = &GraspPair { grasp: at_goal_solution.grasp, at_start, at_goal: at_goal_solution };
                let second_grasp = second_grasps[y.grasp].clone();
                let plan = self.timed(&format!("paths, {first} to {second}"), |p| {
                    p.handover_paths(first, second, (&first_grasp, x), (&second_grasp, y), &handover, task)
                })?;
                if let Some(mut plan) = plan {
                    plan.grasps = vec![
                        UsedGrasp {
                            arm: first,
                            at: "start",
                            grasp: first_grasp.clone(),
                            manipulability: [x.at_start.manipulability, x.at_goal.manipulability],
                        },
                        UsedGrasp { arm: second, at: "handover", grasp: second_grasp, manipulability: [y.at_start.manipulability, y.at_goal.manipulability] },
                    ];
                    return Ok(Some(plan));
                }
            }
        }
        Ok(None)
    }

    fn handover_paths(
        &mut self,
        first: ArmId,
        second: ArmId,
        (first_grasp, x): (&Grasp, &GraspPair),
        (second_grasp, y): (&Grasp, &GraspPair),
        handover: &Frame,
        task: &TaskInput,
    ) -> Result<Option<MotionPlan>> {
        let (first_home, second_home) = (home(self.robot, first), home(self.robot, second));
        let first_holds = ObjectState::held(first, first_grasp, None);
        let second_holds = ObjectState::held(second, second_grasp, None);
        // Straight lines first (cheap, and where a grasp pair most often fails), then the paths.
        // The first arm: pick at the start and carry to the handover, the second arm at home.
        let Some(pick) = self.approach(
            &format!("{first} approach at the start"),
            first,
            GraspAt { grasp: first_grasp, q: &x.at_start.q, pose: &task.start },
            &second_home,
            &ObjectState::resting(task.start, Some(first)),
        )?
        else {
            return Ok(None);
        };
        let Some(lift) =
            self.lift(&format!("{first} lift at the start"), first, GraspAt { grasp: first_grasp, q: &x.at_start.q, pose: &task.start }, &second_home)?
        else {
            return Ok(None);
        };
        let first_at_handover = x.at_goal.q.clone();
        // The second arm takes it at the handover, the first arm holding still.
        let shared_by_first = ObjectState::held(first, first_grasp, Some(second));
        let Some(take) = self.approach(
            &format!("{second} approach at the handover"),
            second,
            GraspAt { grasp: second_grasp, q: &y.at_start.q, pose: handover },
            &first_at_handover,
            &shared_by_first,
        )?
        else {
            return Ok(None);
        };
        // The first arm lets go and withdraws, the second holding still.
        let second_at_handover = y.at_start.q.clone();
        let shared_by_second = ObjectState::held(second, second_grasp, Some(first));
        let Some(release) = self.line(
            &format!("{first} retreat at the handover"),
            first,
            &first_at_handover,
            &first_grasp.retreat_pose(handover),
            &second_at_handover,
            &shared_by_second,
        )?
        else {
            return Ok(None);
        };
        // The second arm carries it to the goal and places it, the first arm at home.
        let Some(mut lower) =
            self.lift(&format!("{second} place at the goal"), second, GraspAt { grasp: second_grasp, q: &y.at_goal.q, pose: &task.goal }, &first_home)?
        else {
            return Ok(None);
        };
        lower.reverse();
        let Some(retreat) = self.line(
            &format!("{second} retreat at the goal"),
            second,
            &y.at_goal.q,
            &second_grasp.retreat_pose(&task.goal),
            &first_home,
            &ObjectState::resting(task.goal, Some(second)),
        )?
        else {
            return Ok(None);
        };
        let Some((transit, resting_start)) = self.connect_kept_clear(
            &format!("{first} path to the pregrasp"),
            first,
            &first_home,
            vec![pick.path[0].clone()],
            &second_home,
            &ObjectState::resting(task.start, None),
        )?
        else {
            return Ok(None);
        };
        let Some(carry) = self.connect(
            &format!("{first} carry to the handover"),
            first,
            lift.last().expect("a line has states"),
            vec![first_at_handover.clone()],
            &second_home,
            &first_holds,
        )?
        else {
            return Ok(None);
        };
        // The arm moving beside the held object keeps clear of it and of the fingers holding it.
        let Some((second_transit, first_holds_kept_clear)) = self.connect_kept_clear(
            &format!("{second} path to the handover"),
            second,
            &second_home,
            vec![take.path[0].clone()],
            &first_at_handover,
            &first_holds,
        )?
        else {
            return Ok(None);
        };
        let Some((first_back, second_holds_kept_clear)) = self.connect_kept_clear(
            &format!("{first} path home"),
            first,
            release.last().expect("a line has states"),
            vec![first_home.clone()],
            &second_at_handover,
            &second_holds,
        )?
        else {
            return Ok(None);
        };
        let Some(second_carry) =
            self.connect(&format!("{second} carry to the goal"), second, &second_at_handover, vec![lower[0].clone()], &first_home, &second_holds)?
        else {
            return Ok(None);
        };
        let Some((second_back, resting_goal)) = self.connect_kept_clear(
            &format!("{second} path home"),
            second,
            retreat.last().expect("a line has states"),
            vec![second_home.clone()],
            &first_home,
            &ObjectState::resting(task.goal, None),
        )?
        else {
            return Ok(None);
        };
        let (first_open, second_open) = (self.gripper(first)?.opening()?, self.gripper(second)?.opening()?);
        let around =
            |other_q: &[f64], object: &ObjectState, support: Option<Support>| Some(Surroundings { other_q: other_q.to_vec(), object: object.clone(), support });
        let touching_start = ObjectState::resting(task.start, Some(first));
        let touching_goal = ObjectState::resting(task.goal, Some(second));
        let mut plan = MotionPlan::default();
        let mut push = |arm: ArmId, name: &str, motion: Motion, surroundings: Option<Surroundings>| {
            plan.segments.push(Segment { name: format!("{arm}: {name}"), motion, surroundings });
            plan.segments.len() - 1
        };
        push(first, "to the pregrasp", Motion::Arm { arm: first, path: transit }, around(&second_home, &resting_start, None));
        push(first, "approach", Motion::Arm { arm: first, path: pick.path }, around(&second_home, &touching_start, None));
        let first_closed = push(first, "close", Motion::Fingers { arm: first, from: first_open, to: first_grasp.width }, None);
        push(first, "lift", Motion::Arm { arm: first, path: lift }, around(&second_home, &first_holds, Some(Support::Leaving(task.start))));
        push(first, "carry to the handover", Motion::Arm { arm: first, path: carry }, around(&second_home, &first_holds, None));
        push(second, "to the handover pregrasp", Motion::Arm { arm: second, path: second_transit }, around(&first_at_handover, &first_holds_kept_clear, None));
        push(second, "approach", Motion::Arm { arm: second, path: take.path }, around(&first_at_handover, &shared_by_first, None));
        let second_closed = push(second, "close", Motion::Fingers { arm: second, from: second_open, to: second_grasp.width }, None);
        let first_opened = push(first, "open", Motion::Fingers { arm: first, from: first_grasp.width, to: first_open }, None);
        push(first, "retreat", Motion::Arm { arm: first, path: release }, around(&second_at_handover, &shared_by_second, None));
        push(first, "home", Motion::Arm { arm: first, path: first_back }, around(&second_at_handover, &second_holds_kept_clear, None));
        push(second, "carry to the goal", Motion::Arm { arm: second, path: second_carry }, around(&first_home, &second_holds, None));
        push(second, "place", Motion::Arm { arm: second, path: lower }, around(&first_home, &second_holds, Some(Support::Reaching(task.goal))));
        let second_opened = push(second, "open", Motion::Fingers { arm: second, from: second_grasp.width, to: second_open }, None);
        push(second, "retreat", Motion::Arm { arm: second, path: retreat }, around(&first_home, &touching_goal, None));
        push(second, "home", Motion::Arm { arm: second, path: second_back }, around(&first_home, &resting_goal, None));
        plan.holds.push(HoldSpan { arm: first, from_segment: first_closed, until_segment: first_opened, object_in_tcp: first_grasp.object_in_tcp() });
        plan.holds.push(HoldSpan { arm: second, from_segment: second_closed, until_segment: second_opened, object_in_tcp: second_grasp.object_in_tcp() });
        Ok(Some(plan))
    }
}

/// Plans `task` in `world`: single arm where one can do it, else a handover, else infeasible
/// with the reason. Errors only for bad input.
pub fn plan_motion<W: PlanningWorld>(
    robot: &Robot,
    solvers: [&dyn IkSolver; 2],
    world: &W,
    task: &TaskInput,
    settings: &PipelineSettings,
) -> Result<PipelineOutcome> {
    settings.grasps.validate()?;
    settings.birrt.validate()?;
    settings.cartesian.validate()?;
    if let Some(turn) = settings.handover_turns.iter().find(|t| !t.is_finite()) {
        return Err(Error::invalid("planner.handover_turns", format!("must be finite angles [rad], got {turn}")));
    }
    if !(settings.handover_spacing.is_finite() && settings.handover_spacing >= 0.0) {
        return Err(Error::invalid("planner.handover_spacing", format!("must be non-negative and finite [m], got {}", settings.handover_spacing)));
    }
    if !(settings.time_limit.is_finite() && settings.time_limit > 0.0) {
        return Err(Error::invalid("planner.time_limit", format!("must be positive and finite (seconds), got {}", settings.time_limit)));
    }
    if !(settings.object_clearance.is_finite() && (0.0..=0.1).contains(&settings.object_clearance)) {
        return Err(Error::invalid("planner.object_clearance", format!("must be in [0, 0.1] m, got {}", settings.object_clearance)));
    }
    if !(settings.lift_distance.is_finite() && settings.lift_distance >= 0.0) {
        return Err(Error::invalid("planner.lift_distance", format!("must be non-negative and finite, got {}", settings.lift_distance)));
    }
    task.object.validate("object")?;
    let mut pipeline = Pipeline {
        robot,
        solvers,
        world,
        settings,
        report: Report::default(),
        stage_seconds: Vec::new(),
        calls: 0,
        deadline: Instant::now() + std::time::Duration::from_secs_f64(settings.time_limit),
        ends_cache: Default::default(),
        grasp_sets_cache: [None, None],
        sampling_validity: None,
        unreachable_cache: Default::default(),
    };
    let infeasible = |pipeline: Pipeline<W>, reason: String| PipelineOutcome {
        motion: None,
        strategy: "infeasible".into(),
        reason,
        handover: None,
        report: pipeline.report,
        stage_seconds: pipeline.stage_seconds,
    };
    for (what, pose) in [("start", &task.start), ("goal", &task.goal)] {
        if let Some(obstacle) = world.object_inside_obstacle(pose) {
            return Ok(infeasible(pipeline, format!("the object at the {what} pose lies inside obstacle '{obstacle}'")));
        }
    }
    let mut fitting = false;
    for arm in ArmId::BOTH {
        fitting |= !pipeline.grasps_of(arm, &task.object)?.is_empty();
    }
    if !fitting {
        let openings = ArmId::BOTH.map(|arm| pipeline.gripper(arm).and_then(|g| g.opening()).unwrap_or(f64::NAN));
        let reason =
            format!("no grasp fits: the object is wider than both grippers' stroke (the left opens {:.3} m, the right {:.3} m)", openings[0], openings[1]);
        return Ok(infeasible(pipeline, reason));
    }
    for &arm in &task.single_arm {
        if pipeline.out_of_time() {
            break;
        }
        if let Some(motion) = pipeline.single_arm(arm, task)? {
            return Ok(PipelineOutcome {
                motion: Some(motion),
                strategy: format!("single_{arm}"),
                reason: format!("the {arm} arm grasps the object at the start and places it at the goal"),
                handover: None,
                report: pipeline.report,
                stage_seconds: pipeline.stage_seconds,
            });
        }
    }
    let turns = if settings.handover_turns.is_empty() { vec![0.0] } else { settings.handover_turns.clone() };
    let mut spread: Vec<&(Frame, [f64; 2])> = Vec::new();
    for candidate in &task.handovers {
        if spread.len() >= settings.max_handover_candidates {
            break;
        }
        if spread.iter().all(|taken| (taken.0.translation - candidate.0.translation).norm() >= settings.handover_spacing) {
            spread.push(candidate);
        }
    }
    for &(first, second) in &task.handover_directions {
        for ((interpolated, manipulability), &turn) in spread.iter().flat_map(|&c| turns.iter().map(move |t| (c, t))) {
            if pipeline.out_of_time() {
                break;
            }
            let pose = Frame::new(
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), turn).into_inner() * interpolated.rotation,
                interpolated.translation,
            );
            if let Some(motion) = pipeline.handover(first, second, &pose, task)? {
                return Ok(PipelineOutcome {
                    motion: Some(motion),
                    strategy: format!("handover_{first}_to_{second}"),
                    reason: format!("the {first} arm picks the object and hands it to the {second} arm"),
                    handover: Some((pose, *manipulability)),
                    report: pipeline.report,
                    stage_seconds: pipeline.stage_seconds,
                });
            }
        }
    }
    let reason = if task.single_arm.is_empty() && task.handover_directions.is_empty() {
        "the reachability map puts no arm near the start, or none near the goal".to_string()
    } else if pipeline.out_of_time() {
        format!("the time limit of {} s ran out: {}", settings.time_limit, pipeline.report.summary())
    } else {
        format!("every option was rejected: {}", pipeline.report.summary())
    };
    Ok(infeasible(pipeline, reason))
}
