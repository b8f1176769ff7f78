//! PROVISIONAL (replaced by the reshape's version at merge): the planners' door to collision checking.

pub trait MotionValidity {
    type Workspace;
    fn workspace(&self) -> Self::Workspace;
    fn is_valid(&self, workspace: &mut Self::Workspace, q: &[f64]) -> bool;
    fn is_motion_valid(&self, workspace: &mut Self::Workspace, from: &[f64], to: &[f64]) -> bool;
}
