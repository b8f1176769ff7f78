//! Time parameterisation: from joint-space waypoints to a timed trajectory that starts and ends
//! at rest and keeps every joint within its velocity and acceleration limits.
//!
//! - [`BlendedPath`] (`path.rs`): straight lines through the waypoints, rounded at each interior
//!   waypoint by a circular blend within a maximum deviation (Kunz & Stilman 2012).
//! - [`time_parameterize`] (`time_optimal.rs`): the time-optimal time law along that path, by
//!   phase-plane integration between switching points, with its [`TimeOptimalSettings`].
//! - [`TimedTrajectory`] (`timed.rs`): position, velocity and acceleration at any time, and sampling.
//!
//! See docs/trajectory.md.

mod path;
mod time_optimal;
mod timed;

pub use path::{BlendedPath, Segment, SegmentShape, DUPLICATE_DISTANCE};
pub use time_optimal::{time_parameterize, time_parameterize_path, JointLimits, TimeOptimalSettings, MIN_PATH_STEP};
pub use timed::{Samples, TimedTrajectory, MAX_SAMPLES};
