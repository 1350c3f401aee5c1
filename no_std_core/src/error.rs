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
    /// The simplex's basis became inconsistent through rounding (never expected; a guard).
    Numerical,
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
            EmdError::Numerical => f.write_str("transportation simplex lost its basis to rounding"),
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

/// Which of a baseline's two series an error is about ([`DtwError`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Series {
    /// The first series argument (`a`, the query).
    First,
    /// The second series argument (`b`, the candidate).
    Second,
}

impl fmt::Display for Series {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Series::First => "first series",
            Series::Second => "second series",
        })
    }
}

/// Errors of the DTW and Uniform Scaling baselines ([`crate::dtw`], [`crate::scaling`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DtwError {
    /// The frame metric has no joints.
    NoJoints,
    /// The metric's weights and kinds have different lengths.
    JointCountMismatch,
    /// A joint weight is negative, NaN or infinite.
    BadWeight {
        /// The joint.
        joint: usize,
    },
    /// A series has no frames.
    Empty {
        /// Which series.
        series: Series,
    },
    /// A series' sample count is not a multiple of the joint count.
    Ragged {
        /// Which series.
        series: Series,
    },
    /// A sample holds NaN or an infinity.
    NonFinite {
        /// Which series.
        series: Series,
        /// The first frame that holds one.
        frame: usize,
    },
    /// A sample is beyond the magnitude limit of its joint kind ([`crate::dtw::MAX_ANGLE`],
    /// [`crate::dtw::MAX_LINEAR`]), where the distance arithmetic would lose its meaning.
    OutOfRange {
        /// Which series.
        series: Series,
        /// The first frame that holds one.
        frame: usize,
    },
    /// The abandoning bound is NaN.
    BadBound,
    /// The maximum scale factor is NaN, infinite or below 1.
    BadScale,
    /// A series is shorter than the comparison needs (Uniform Scaling: the query and the
    /// candidate must have at least `n` frames).
    TooShort {
        /// Which series.
        series: Series,
        /// The frames it needs.
        needed: usize,
    },
    /// The caller-provided scratch or output storage is too small.
    ScratchTooSmall {
        /// The length it needs.
        needed: usize,
    },
    /// The envelope was built for another length, joint count or radius than it is used with.
    EnvelopeMismatch,
    /// The distance overflowed `f32` (finite inputs with huge values or weights).
    Overflow,
}

impl fmt::Display for DtwError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DtwError::NoJoints => f.write_str("no joints"),
            DtwError::JointCountMismatch => f.write_str("weights and kinds differ in length"),
            DtwError::BadWeight { joint } => write!(f, "bad weight for joint {joint}"),
            DtwError::Empty { series } => write!(f, "{series} has no frames"),
            DtwError::Ragged { series } => {
                write!(f, "{series}: sample count is not a multiple of the joints")
            }
            DtwError::NonFinite { series, frame } => {
                write!(f, "{series}: non-finite value in frame {frame}")
            }
            DtwError::OutOfRange { series, frame } => {
                write!(f, "{series}: value out of range in frame {frame}")
            }
            DtwError::BadBound => f.write_str("abandoning bound is nan"),
            DtwError::BadScale => f.write_str("maximum scale must be finite and at least 1"),
            DtwError::TooShort { series, needed } => {
                write!(f, "{series} is shorter than {needed} frames")
            }
            DtwError::ScratchTooSmall { needed } => {
                write!(f, "scratch too small: {needed} elements needed")
            }
            DtwError::EnvelopeMismatch => f.write_str("envelope does not fit the series"),
            DtwError::Overflow => f.write_str("distance overflowed f32"),
        }
    }
}

impl core::error::Error for DtwError {}
