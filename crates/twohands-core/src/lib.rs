//! twohands-core: planning object handovers between the two arms of a fixed
//! dual-arm robot (Huamán Quispe et al., "It takes two hands to grasp").
//!
//! Pure Rust; the Python package binds it through `twohands-py`.

pub mod collision;
pub mod error;
pub mod handover;
pub mod ik;
pub mod kinematics;
pub mod math;
pub mod model;
pub mod parallel;
pub mod planning;
pub mod reach;
pub mod vector;

pub use error::{Error, Result};
