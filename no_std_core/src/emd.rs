//! placeholder, replaced below
use crate::error::EmdError;
use crate::motion::{Feature, JointKind};

/// Ground distance parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// Time scale lambda.
    pub lambda: f32,
    /// How channels are compared.
    pub kind: JointKind,
}

/// Solver.
pub struct EmdSolver<const N: usize> {}

impl<const N: usize> EmdSolver<N> {
    /// New.
    pub const fn new() -> Self {
        EmdSolver {}
    }
    /// EMD.
    pub fn emd(&mut self, _a: &[Feature], _b: &[Feature], _g: &Ground) -> Result<f32, EmdError> {
        Err(EmdError::Empty)
    }
}

/// Ground distance, paper eq. 3.
pub fn ground_distance(_a: &Feature, _b: &Feature, _g: &Ground) -> f32 {
    0.0
}
