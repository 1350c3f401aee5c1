//! Error types of the core, one `#[non_exhaustive]` enum per operation family.
//!
//! All are `Copy + Eq`, display in lower case and implement `core::error::Error`. Nothing here
//! allocates or panics.

use core::fmt;

/// Which capacity was exceeded, in [`SimplifyError::CapacityExceeded`] and friends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Capacity {
    /// Key points of one joint.
    KeyPoints,
    /// Feature points of one side of an EMD problem.
    EmdPoints,
    /// Joints of a motion.
    Joints,
    /// Samples of a series (index arithmetic must stay exact in `f32`).
    Samples,
}

impl fmt::Display for Capacity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Capacity::KeyPoints => "key points",
            Capacity::EmdPoints => "emd points",
            Capacity::Joints => "joints",
            Capacity::Samples => "samples",
        })
    }
}

/// Errors of Douglas-Peucker simplification ([`crate::simplify`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SimplifyError {
    /// The series has no samples.
    Empty,
    /// A sample holds NaN or an infinity.
    NonFinite {
        /// Index of the offending sample.
        index: usize,
    },
    /// The tolerance is negative, NaN or infinite.
    BadEpsilon,
    /// The output storage is too small for the key points.
    CapacityExceeded {
        /// What ran out.
        what: Capacity,
        /// The capacity that was exceeded.
        capacity: usize,
    },
}

impl fmt::Display for SimplifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimplifyError::Empty => f.write_str("empty series"),
            SimplifyError::NonFinite { index } => write!(f, "non-finite value in sample {index}"),
            SimplifyError::BadEpsilon => f.write_str("tolerance must be finite and non-negative"),
            SimplifyError::CapacityExceeded { what, capacity } => {
                write!(f, "capacity exceeded: more than {capacity} {what}")
            }
        }
    }
}

impl core::error::Error for SimplifyError {}

/// Errors of one Earth Mover's Distance computation ([`crate::emd`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum EmdError {
    /// One of the two feature sets is empty.
    Empty,
    /// A coordinate, time or mass is NaN or infinite.
    NonFinite,
    /// A mass is negative, or a set's total mass is zero.
    BadMass,
    /// The two sets' total masses differ by more than 1e-3 relative: EMD is only a metric for
    /// equal totals, so this is refused rather than silently normalised.
    MassMismatch,
    /// The time scale lambda is negative, NaN or infinite.
    BadLambda,
    /// A set has more points than the solver's capacity.
    CapacityExceeded {
        /// What ran out.
        what: Capacity,
        /// The capacity that was exceeded.
        capacity: usize,
    },
    /// The simplex did not converge within its pivot cap (a numerical failure, never expected).
    IterationLimit {
        /// The cap that was hit.
        pivots: usize,
    },
}

impl fmt::Display for EmdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EmdError::Empty => f.write_str("empty feature set"),
            EmdError::NonFinite => f.write_str("non-finite coordinate, time or mass"),
            EmdError::BadMass => f.write_str("negative mass or zero total mass"),
            EmdError::MassMismatch => f.write_str("total masses differ"),
            EmdError::BadLambda => f.write_str("time scale must be finite and non-negative"),
            EmdError::CapacityExceeded { what, capacity } => {
                write!(f, "capacity exceeded: more than {capacity} {what}")
            }
            EmdError::IterationLimit { pivots } => {
                write!(
                    f,
                    "transportation simplex did not converge in {pivots} pivots"
                )
            }
        }
    }
}

impl core::error::Error for EmdError {}

/// Errors of the motion distance ([`crate::distance`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DistanceError {
    /// The two motions, the weights and the metrics do not all have the same number of joints.
    JointCountMismatch,
    /// The motions have no joints.
    NoJoints,
    /// A joint weight is negative, NaN or infinite.
    BadWeight {
        /// The joint.
        joint: usize,
    },
    /// The abandoning bound is NaN.
    BadBound,
    /// The EMD of one joint failed.
    Emd {
        /// The joint.
        joint: usize,
        /// Why.
        error: EmdError,
    },
}

impl fmt::Display for DistanceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DistanceError::JointCountMismatch => f.write_str("joint counts differ"),
            DistanceError::NoJoints => f.write_str("no joints"),
            DistanceError::BadWeight { joint } => write!(f, "bad weight for joint {joint}"),
            DistanceError::BadBound => f.write_str("abandoning bound is nan"),
            DistanceError::Emd { joint, error } => write!(f, "joint {joint}: {error}"),
        }
    }
}

impl core::error::Error for DistanceError {}
