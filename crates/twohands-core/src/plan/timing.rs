//! One synchronized timeline for every joint of both arms and both grippers: each segment of the
//! motion plan timed by time-optimal path following, at rest where it starts and ends (so the
//! jaws close and open with the arms still), then sampled.
//!
//! Time-optimal path following rounds the path's corners (by up to `max_deviation`), so the timed
//! motion is not the checked polyline: each timed segment is checked again, sample to sample, in
//! the surroundings it was planned in, and timed with smaller blends (down to none: a stop at
//! every corner) where that check fails. Only steps that touch a blend are checked: two samples on
//! the same straight piece of the timed path lie on the polyline, whose motions the planner checked.

use super::motion_plan::{Motion, MotionPlan, Surroundings};
use super::world::PlanningWorld;
use crate::math::Frame;
use crate::model::{ArmId, Robot};
use crate::planning::MotionValidity;
use crate::trajectory::{time_parameterize, JointLimits, SegmentShape, TimeOptimalSettings};
use crate::{Error, Result};

#[derive(Clone, Debug, PartialEq)]
pub struct TimingSettings {
    pub path: TimeOptimalSettings,
    /// Output sample spacing [s]: at 0.01 s and 2.5 rad/s², linear interpolation between samples
    /// strays from the timed path by under 2e-4 rad per joint.
    pub sample_step: f64,
    /// Acceleration limit of joints the config gives none for, as a multiple of their velocity
    /// limit [1/s].
    pub default_acceleration_per_velocity: f64,
}

impl Default for TimingSettings {
    fn default() -> Self {
        Self { path: TimeOptimalSettings::default(), sample_step: 0.01, default_acceleration_per_velocity: 2.0 }
    }
}

/// A hold in time: the object is in `arm`'s hand from `t_start` to `t_end`.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldInterval {
    pub arm: ArmId,
    pub t_start: f64,
    pub t_end: f64,
    pub object_in_tcp: Frame,
}

/// The sampled timeline.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanTrajectory {
    /// Both arms' joints (left, then right), then the left and the right finger joints.
    pub joint_names: Vec<String>,
    pub times: Vec<f64>,
    /// Row-major (times, joints).
    pub positions: Vec<f64>,
    pub holds: Vec<HoldInterval>,
    /// Start and end time of each segment of the motion plan.
    pub segment_times: Vec<(f64, f64)>,
}

impl PlanTrajectory {
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }
}

/// Where each joint sits in the timeline's vector.
struct Layout {
    arms: [std::ops::Range<usize>; 2],
    fingers: [std::ops::Range<usize>; 2],
    joints: usize,
}

fn layout(robot: &Robot) -> Layout {
    let dual = robot.layout();
    let (left_fingers, right_fingers) = (robot.arms[0].finger_joints.len(), robot.arms[1].finger_joints.len());
    let base = dual.dof();
    Layout {
        arms: [dual.range(ArmId::Left), dual.range(ArmId::Right)],
        fingers: [base..base + left_fingers, base + left_fingers..base + left_fingers + right_fingers],
        joints: base + left_fingers + right_fingers,
    }
}

fn limits(robot: &Robot, settings: &TimingSettings) -> Result<JointLimits> {
    let mut velocity = Vec::new();
    let mut acceleration = Vec::new();
    for arm in &robot.arms {
        velocity.extend_from_slice(&arm.chain.velocity);
        match &arm.acceleration_limits {
            Some(limits) => acceleration.extend_from_slice(limits),
            None => acceleration.extend(arm.chain.velocity.iter().map(|v| v * settings.default_acceleration_per_velocity)),
        }
    }
    for arm in &robot.arms {
        for &joint in &arm.finger_joints {
            let v = robot.model.joints[joint].limits.velocity;
            velocity.push(v);
            acceleration.push(v * settings.default_acceleration_per_velocity);
        }
    }
    if let Some(i) = velocity.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(Error::invalid(format!("velocity limit of joint {i}"), format!("must be positive and finite for timing, got {}", velocity[i])));
    }
    JointLimits::new(velocity, acceleration)
}

/// Checks the timed samples `rows` (full timeline vectors) of an arm motion in its surroundings,
/// the steps between samples that `on_polyline` marks left out.
fn timed_motion_is_valid<W: PlanningWorld>(
    world: &W,
    arm: ArmId,
    arm_range: &std::ops::Range<usize>,
    rows: &[Vec<f64>],
    on_polyline: &[bool],
    around: &Surroundings,
) -> Result<bool> {
    let validity = world.validity(arm, &around.other_q, &around.object)?;
    let mut workspace = validity.workspace();
    let arm_q = |row: &Vec<f64>| row[arm_range.clone()].to_vec();
    for (pair, &skip) in rows.windows(2).zip(on_polyline) {
        // A lift or a place (the steps that leave or reach a support) is never blended, so it
        // never comes here: every step here is checked in the segment's surroundings.
        if !skip && !validity.is_motion_valid(&mut workspace, &arm_q(&pair[0]), &arm_q(&pair[1])) {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Times `plan`, starting and ending with both arms at home and the jaws open.
pub fn time_motion_plan<W: PlanningWorld>(robot: &Robot, world: &W, plan: &MotionPlan, settings: &TimingSettings) -> Result<PlanTrajectory> {
    settings.path.validate()?;
    if !(settings.sample_step.is_finite() && settings.sample_step > 0.0) {
        return Err(Error::invalid("timing.sample_step", format!("must be positive and finite (seconds), got {}", settings.sample_step)));
    }
    let layout = layout(robot);
    let limits = limits(robot, settings)?;
    let mut current = vec![0.0; layout.joints];
    for arm in ArmId::BOTH {
        let a = robot.arm_by_id(arm);
        current[layout.arms[arm.index()].clone()].copy_from_slice(&a.home);
        if let Some(gripper) = &a.gripper {
            current[layout.fingers[arm.index()].clone()].copy_from_slice(&gripper.open);
        }
    }
    let mut joint_names: Vec<String> = robot.arms.iter().flat_map(|a| a.chain.joint_names.clone()).collect();
    joint_names.extend(robot.arms.iter().flat_map(|a| a.finger_joints.iter().map(|&j| robot.model.joints[j].name.clone())));
    let (mut times, mut positions) = (vec![0.0], current.clone());
    let mut segment_times = Vec::new();
    let mut t0 = 0.0;
    for segment in &plan.segments {
        let mut waypoints: Vec<Vec<f64>> = vec![current.clone()];
        let arm = match &segment.motion {
            Motion::Arm { arm, path } => {
                for q in path {
                    let mut row = current.clone();
                    row[layout.arms[arm.index()].clone()].copy_from_slice(q);
                    waypoints.push(row);
                }
                Some(*arm)
            }
            Motion::Fingers { arm, to, .. } => {
                let gripper = robot
                    .arm_by_id(*arm)
                    .gripper
                    .as_ref()
                    .ok_or_else(|| Error::invalid(format!("arms.{arm}.gripper"), "a finger motion needs the arm's gripper"))?;
                let mut row = current.clone();
                row[layout.fingers[arm.index()].clone()].copy_from_slice(&gripper.finger_values(*to));
                waypoints.push(row);
                None
            }
        };
        waypoints.dedup();
        if waypoints.len() < 2 {
            segment_times.push((t0, t0));
            continue;
        }
        let flat: Vec<f64> = waypoints.iter().flatten().copied().collect();
        // A lift or a place is a short straight line whose end touches the support: it follows
        // its checked polyline exactly (blending it would gain nothing).
        let on_support = segment.surroundings.as_ref().is_some_and(|around| around.support.is_some());
        let mut deviation = if on_support { 0.0 } else { settings.path.max_deviation };
        let samples = loop {
            let path_settings = TimeOptimalSettings { max_deviation: deviation, ..settings.path.clone() };
            let timed = time_parameterize(&flat, &limits, &path_settings)?;
            let samples = timed.sample_uniform(settings.sample_step)?;
            let rows: Vec<Vec<f64>> = samples.positions.chunks(layout.joints).map(|r| r.to_vec()).collect();
            let checked = match (arm, &segment.surroundings) {
                (Some(arm), Some(around)) if deviation > 0.0 => {
                    // A step whose two samples lie on one straight piece of the path.
                    let pieces: Vec<usize> = samples.times.iter().map(|&t| timed.path_state_at(t).3).collect();
                    let straight = |piece: usize| timed.path().segments().get(piece).is_some_and(|p| p.shape == SegmentShape::Line);
                    let on_polyline: Vec<bool> = pieces.windows(2).map(|w| w[0] == w[1] && straight(w[0])).collect();
                    timed_motion_is_valid(world, arm, &layout.arms[arm.index()], &rows, &on_polyline, around)?
                }
                _ => true,
            };
            if checked {
                break samples;
            }
            // Smaller blends stay nearer the checked polyline; none follows it exactly.
            deviation = if deviation > 1e-3 { deviation / 4.0 } else { 0.0 };
        };
        for (k, &t) in samples.times.iter().enumerate().skip(1) {
            times.push(t0 + t);
            positions.extend_from_slice(&samples.positions[k * layout.joints..(k + 1) * layout.joints]);
        }
        let duration = samples.times.last().copied().unwrap_or(0.0);
        segment_times.push((t0, t0 + duration));
        t0 += duration;
        current = waypoints.last().expect("two waypoints at least").clone();
        // The last sample is the path's end up to rounding; the next segment starts exactly there.
        let last = positions.len() - layout.joints;
        positions[last..].copy_from_slice(&current);
    }
    let holds = plan
        .holds
        .iter()
        .map(|hold| HoldInterval {
            arm: hold.arm,
            // From the start of the jaws' closing to the end of their opening: the arms are still
            // meanwhile, so the object's pose is the same either way, and during the exchange the
            // two holds overlap by the second hand's closing and the first hand's opening.
            t_start: segment_times[hold.from_segment].0,
            t_end: segment_times[hold.until_segment].1,
            object_in_tcp: hold.object_in_tcp,
        })
        .collect();
    Ok(PlanTrajectory { joint_names, times, positions, holds, segment_times })
}
