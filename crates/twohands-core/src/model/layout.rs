//! The two arms' joints in one vector: the left arm's values, then the right arm's.

use std::ops::Range;

use crate::{Error, Result};

/// One of the two arms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ArmId {
    Left,
    Right,
}

impl ArmId {
    pub const BOTH: [ArmId; 2] = [ArmId::Left, ArmId::Right];

    /// 0 for the left arm, 1 for the right: the arm's place in `Robot::arms` and in a dual vector.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The arm at `index`; anything but 0 or 1 is an error naming the field.
    pub fn from_index(index: usize) -> Result<ArmId> {
        match index {
            0 => Ok(ArmId::Left),
            1 => Ok(ArmId::Right),
            _ => Err(Error::invalid("arm", format!("expected 0 (left) or 1 (right), got {index}"))),
        }
    }

    /// "left" or "right"; anything else is an error naming the field.
    pub fn parse(name: &str) -> Result<ArmId> {
        match name {
            "left" => Ok(ArmId::Left),
            "right" => Ok(ArmId::Right),
            _ => Err(Error::invalid("arm", format!("expected 'left' or 'right', got '{name}'"))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ArmId::Left => "left",
            ArmId::Right => "right",
        }
    }

    pub fn other(self) -> ArmId {
        match self {
            ArmId::Left => ArmId::Right,
            ArmId::Right => ArmId::Left,
        }
    }
}

impl std::fmt::Display for ArmId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Where each arm's joints sit in a dual configuration vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DualLayout {
    dofs: [usize; 2],
}

impl DualLayout {
    pub fn new(left_dof: usize, right_dof: usize) -> DualLayout {
        DualLayout { dofs: [left_dof, right_dof] }
    }

    /// Joints of both arms.
    pub fn dof(&self) -> usize {
        self.dofs[0] + self.dofs[1]
    }

    pub fn arm_dof(&self, arm: ArmId) -> usize {
        self.dofs[arm.index()]
    }

    /// The indices of `arm`'s joints in a dual vector.
    pub fn range(&self, arm: ArmId) -> Range<usize> {
        match arm {
            ArmId::Left => 0..self.dofs[0],
            ArmId::Right => self.dofs[0]..self.dof(),
        }
    }

    /// The arm that moves joint `index` of a dual vector, and the joint's index in that arm.
    pub fn joint(&self, index: usize) -> (ArmId, usize) {
        if index < self.dofs[0] {
            (ArmId::Left, index)
        } else {
            (ArmId::Right, index - self.dofs[0])
        }
    }

    /// The left and the right arm's values. `q` must hold [`DualLayout::dof`] values.
    pub fn split<'a, T>(&self, q: &'a [T]) -> [&'a [T]; 2] {
        debug_assert_eq!(q.len(), self.dof());
        let (left, right) = q.split_at(self.dofs[0]);
        [left, right]
    }

    pub fn split_mut<'a, T>(&self, q: &'a mut [T]) -> [&'a mut [T]; 2] {
        debug_assert_eq!(q.len(), self.dof());
        let (left, right) = q.split_at_mut(self.dofs[0]);
        [left, right]
    }

    pub fn arm<'a, T>(&self, q: &'a [T], arm: ArmId) -> &'a [T] {
        &q[self.range(arm)]
    }

    pub fn arm_mut<'a, T>(&self, q: &'a mut [T], arm: ArmId) -> &'a mut [T] {
        &mut q[self.range(arm)]
    }

    /// Writes `q_arm` into `arm`'s place in `q`.
    pub fn set_arm(&self, q: &mut [f64], arm: ArmId, q_arm: &[f64]) {
        q[self.range(arm)].copy_from_slice(q_arm);
    }

    /// A copy of `q` with `arm`'s joints at `q_arm`.
    pub fn with_arm(&self, q: &[f64], arm: ArmId, q_arm: &[f64]) -> Vec<f64> {
        let mut out = q.to_vec();
        self.set_arm(&mut out, arm, q_arm);
        out
    }

    /// A dual vector from the two arms' values.
    pub fn join(&self, left: &[f64], right: &[f64]) -> Vec<f64> {
        debug_assert_eq!((left.len(), right.len()), (self.dofs[0], self.dofs[1]));
        let mut out = Vec::with_capacity(self.dof());
        out.extend_from_slice(left);
        out.extend_from_slice(right);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_split_and_set() {
        let layout = DualLayout::new(2, 3);
        assert_eq!((layout.range(ArmId::Left), layout.range(ArmId::Right)), (0..2, 2..5));
        let q = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(layout.split(&q), [&q[..2], &q[2..]]);
        assert_eq!(layout.with_arm(&q, ArmId::Right, &[7.0, 8.0, 9.0]), vec![1.0, 2.0, 7.0, 8.0, 9.0]);
        assert_eq!(layout.joint(3), (ArmId::Right, 1));
        assert_eq!(layout.join(&[1.0, 2.0], &[3.0, 4.0, 5.0]), q.to_vec());
    }

    #[test]
    fn arm_ids_name_the_field() {
        assert_eq!(ArmId::from_index(1).unwrap(), ArmId::Right);
        assert!(ArmId::from_index(2).unwrap_err().to_string().contains("arm"));
        assert_eq!(ArmId::parse("left").unwrap().other(), ArmId::Right);
        assert!(ArmId::parse("middle").unwrap_err().to_string().contains("'middle'"));
    }
}
