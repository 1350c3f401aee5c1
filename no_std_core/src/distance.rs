//! placeholder: API fixed, implementation in progress
use crate::emd::{EmdSolver, Ground};
use crate::error::DistanceError;
use crate::motion::Feature;

/// Per-joint metric.
pub type JointMetric = Ground;

/// Outcome of a motion distance with an abandoning bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distance {
    /// The distance, computed in full (it is at most the bound).
    Exact(f32),
    /// The computation stopped: the distance is certainly above the bound; `lower_bound` is a
    /// proven lower bound of it that exceeds the bound.
    Abandoned {
        /// A lower bound of the distance, greater than the bound.
        lower_bound: f32,
    },
}

/// Centroid lower bound of the EMD of one joint.
pub fn centroid_bound(_a: &[Feature], _b: &[Feature], _g: &Ground) -> f32 {
    0.0
}

/// Motion distance, paper eq. 1.
pub fn motion_distance<const N: usize>(
    _solver: &mut EmdSolver<N>,
    _a: &[&[Feature]],
    _b: &[&[Feature]],
    _weights: &[f32],
    _grounds: &[Ground],
    _bound: f32,
) -> Result<Distance, DistanceError> {
    Err(DistanceError::NoJoints)
}
