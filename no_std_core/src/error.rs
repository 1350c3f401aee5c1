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
    /// Frames of the matcher's ring.
    Frames,
    /// Templates of a matcher or pack.
    Templates,
    /// Frames of one template's SPRING state.
    SpringFrames,
}

impl fmt::Display for Capacity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Capacity::KeyPoints => "key points",
            Capacity::EmdPoints => "emd points",
            Capacity::Joints => "joints",
            Capacity::Samples => "samples",
            Capacity::Frames => "frames",
            Capacity::Templates => "templates",
            Capacity::SpringFrames => "spring template frames",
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

/// Errors of the streaming matcher ([`crate::matcher`], [`crate::incremental`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StreamError {
    /// A frame's joint count differs from the templates'.
    JointCountMismatch {
        /// Joints the templates have.
        expected: usize,
        /// Joints the frame has.
        found: usize,
    },
    /// A sample holds NaN or an infinity; the frame was ignored.
    NonFinite {
        /// The joint.
        joint: usize,
    },
    /// A frame's timestamp is earlier than the previous frame's; the frame was ignored.
    TimeWentBack,
    /// The stream does not yet reach back to the window's start.
    NotEnoughFrames,
    /// A capacity of the matcher was exceeded.
    CapacityExceeded {
        /// What ran out.
        what: Capacity,
        /// The capacity that was exceeded.
        capacity: usize,
    },
    /// The configuration or the templates are unusable: the [`ConfigError`] names the setting
    /// and the rule it breaks.
    BadConfig(ConfigError),
    /// The motion distance failed.
    Distance(DistanceError),
    /// SPRING failed (a bad frame distance).
    Spring(SpringError),
}

impl fmt::Display for StreamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StreamError::JointCountMismatch { expected, found } => {
                write!(f, "frame has {found} joints, the templates {expected}")
            }
            StreamError::NonFinite { joint } => write!(f, "non-finite sample in joint {joint}"),
            StreamError::TimeWentBack => f.write_str("timestamp earlier than the previous frame's"),
            StreamError::NotEnoughFrames => f.write_str("not enough frames for the window yet"),
            StreamError::CapacityExceeded { what, capacity } => {
                write!(f, "capacity exceeded: more than {capacity} {what}")
            }
            StreamError::BadConfig(e) => write!(f, "unusable matcher configuration: {e}"),
            StreamError::Distance(e) => write!(f, "distance: {e}"),
            StreamError::Spring(e) => write!(f, "spring: {e}"),
        }
    }
}

impl core::error::Error for StreamError {}

impl From<ConfigError> for StreamError {
    fn from(e: ConfigError) -> Self {
        StreamError::BadConfig(e)
    }
}

/// Which setting of a matcher ([`crate::matcher::MatcherConfig`] or its templates) is unusable,
/// in [`StreamError::BadConfig`]: one variant per check of [`crate::matcher::Matcher::new`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigError {
    /// `scale_count` is 0 or more than [`crate::matcher::MAX_SCALES`].
    ScaleCount,
    /// `hop` is 0.
    Hop,
    /// A time scale is not finite or outside `(0, 4]`.
    Scale {
        /// The scale's index in `scales`.
        index: usize,
    },
    /// The templates' time scale lambda is not finite or is negative.
    Lambda,
    /// The templates' Douglas-Peucker tolerance is not finite or is negative.
    Epsilon,
    /// The competition's overlap is outside `[0, 1]`.
    Overlap,
    /// The motion gate is not finite or is below 1.
    MotionGate,
    /// The budget is 0.
    Budget,
    /// The refinement is outside `(0, 1]`.
    Refine,
    /// A refinement is set outside incremental feature mode.
    RefineMode,
    /// A joint's weight is not finite or is negative.
    Weight {
        /// The joint.
        joint: usize,
    },
    /// A template is shorter than 2 frames.
    TemplateFrames {
        /// The template.
        template: usize,
    },
    /// A template's threshold is not finite.
    Threshold {
        /// The template.
        template: usize,
    },
    /// With SPRING, a template's SPRING threshold is not finite or is negative.
    SpringThreshold {
        /// The template.
        template: usize,
    },
    /// With SPRING, a template has no SPRING frames.
    SpringFrames {
        /// The template.
        template: usize,
    },
    /// Batch feature mode needs a raw ring (`R`) at least as long as the longest window.
    RawRing {
        /// Frames the longest window needs.
        needed: u64,
        /// The ring's frames.
        capacity: usize,
    },
    /// A template index the template set does not have.
    NoSuchTemplate {
        /// The index.
        template: usize,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::ScaleCount => {
                write!(f, "scale count must be 1 to {}", crate::matcher::MAX_SCALES)
            }
            ConfigError::Hop => f.write_str("hop must be at least 1"),
            ConfigError::Scale { index } => {
                write!(f, "scale {index} must be finite, above 0 and at most 4")
            }
            ConfigError::Lambda => f.write_str("lambda must be finite and at least 0"),
            ConfigError::Epsilon => f.write_str("epsilon must be finite and at least 0"),
            ConfigError::Overlap => f.write_str("competition overlap must be from 0 to 1"),
            ConfigError::MotionGate => f.write_str("motion gate must be finite and at least 1"),
            ConfigError::Budget => f.write_str("budget must be at least 1"),
            ConfigError::Refine => f.write_str("refine must be above 0 and at most 1"),
            ConfigError::RefineMode => f.write_str("refine needs incremental features"),
            ConfigError::Weight { joint } => {
                write!(f, "weight of joint {joint} must be finite and at least 0")
            }
            ConfigError::TemplateFrames { template } => {
                write!(f, "template {template} must be at least 2 frames long")
            }
            ConfigError::Threshold { template } => {
                write!(f, "threshold of template {template} must be finite")
            }
            ConfigError::SpringThreshold { template } => write!(
                f,
                "spring threshold of template {template} must be finite and at least 0"
            ),
            ConfigError::SpringFrames { template } => {
                write!(f, "template {template} must have spring frames")
            }
            ConfigError::RawRing { needed, capacity } => write!(
                f,
                "batch features need a raw ring of at least {needed} frames, not {capacity}"
            ),
            ConfigError::NoSuchTemplate { template } => {
                write!(f, "template {template} does not exist")
            }
        }
    }
}

impl core::error::Error for ConfigError {}

/// Errors of reading a template pack ([`crate::pack`]). Offsets count bytes from the pack's start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum PackError {
    /// The bytes end inside an item (or before the smallest possible pack).
    Truncated {
        /// Where the item that does not fit starts.
        offset: usize,
    },
    /// The first four bytes are not `MMPK`.
    BadMagic,
    /// A format version this build does not read.
    UnsupportedVersion {
        /// The version in the pack.
        version: u16,
    },
    /// Flags that versions 1 and 2 do not define (they must be 0).
    BadFlags {
        /// The flags in the pack.
        flags: u16,
    },
    /// The CRC-32 stored at the end differs from the one of the bytes before it.
    ChecksumMismatch {
        /// The checksum stored in the pack.
        stored: u32,
        /// The checksum of the bytes.
        computed: u32,
    },
    /// Bytes follow the last template.
    TrailingBytes {
        /// Where they start.
        offset: usize,
    },
    /// The pack declares no joints.
    NoJoints,
    /// A joint name or template label is not UTF-8.
    BadUtf8 {
        /// Where the text starts.
        offset: usize,
    },
    /// A joint kind tag other than 0 (angle) or 1 (linear).
    BadKind {
        /// Where the tag is.
        offset: usize,
        /// The tag.
        tag: u8,
    },
    /// A float is NaN or infinite.
    NonFinite {
        /// Where the float is.
        offset: usize,
    },
    /// A weight, time scale, tolerance or threshold is negative.
    Negative {
        /// Where the value is.
        offset: usize,
    },
    /// The frame rate is not positive.
    BadFrameRate {
        /// Where the value is.
        offset: usize,
    },
    /// A joint of a template has no key point.
    NoKeyPoints {
        /// Where its count is.
        offset: usize,
    },
    /// A key point's time is outside [0, 1] or before the previous key point's.
    BadTime {
        /// Where the key point starts.
        offset: usize,
    },
    /// A mass is negative, or a joint's masses do not sum to 1 within 1e-3.
    BadMass {
        /// Where the key point (or, for the sum, the joint's count) is.
        offset: usize,
    },
    /// More templates than the caller's capacity, or more key points than its buffer holds.
    CapacityExceeded {
        /// What ran out.
        what: Capacity,
        /// The capacity that was exceeded.
        capacity: usize,
    },
    /// A joint index past the pack's joints.
    NoSuchJoint {
        /// The index asked for.
        joint: usize,
    },
    /// A settings record with a tag this build does not know: its setting cannot be honoured.
    UnknownSetting {
        /// Where the record starts.
        offset: usize,
        /// The tag.
        tag: u8,
    },
    /// A settings record whose tag is not above the one before it (tags ascend, each once).
    SettingOrder {
        /// Where the record starts.
        offset: usize,
        /// The tag.
        tag: u8,
    },
    /// A settings record whose length is not its tag's.
    SettingLength {
        /// Where the record starts.
        offset: usize,
        /// The tag.
        tag: u8,
        /// The length in the record.
        len: u8,
    },
    /// A setting's value out of its range.
    BadSetting {
        /// Where the value starts.
        offset: usize,
        /// The setting.
        setting: crate::pack::SettingTag,
    },
}

impl fmt::Display for PackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PackError::Truncated { offset } => write!(f, "truncated: item at byte {offset} does not fit"),
            PackError::BadMagic => f.write_str("not a template pack (magic is not MMPK)"),
            PackError::UnsupportedVersion { version } => {
                write!(f, "unsupported pack version {version} (this build reads 1 and 2)")
            }
            PackError::BadFlags { flags } => write!(f, "unknown flags {flags:#06x}"),
            PackError::ChecksumMismatch { stored, computed } => write!(
                f,
                "checksum mismatch: stored {stored:#010x}, computed {computed:#010x} (corrupt or truncated)"
            ),
            PackError::TrailingBytes { offset } => write!(f, "trailing bytes at byte {offset}"),
            PackError::NoJoints => f.write_str("pack has no joints"),
            PackError::BadUtf8 { offset } => write!(f, "text at byte {offset} is not utf-8"),
            PackError::BadKind { offset, tag } => {
                write!(f, "unknown joint kind {tag} at byte {offset}")
            }
            PackError::NonFinite { offset } => write!(f, "non-finite number at byte {offset}"),
            PackError::Negative { offset } => write!(f, "negative value at byte {offset}"),
            PackError::BadFrameRate { offset } => {
                write!(f, "frame rate at byte {offset} is not positive")
            }
            PackError::NoKeyPoints { offset } => write!(f, "joint without key points at byte {offset}"),
            PackError::BadTime { offset } => {
                write!(f, "key point time outside [0, 1] or decreasing at byte {offset}")
            }
            PackError::BadMass { offset } => {
                write!(f, "negative mass or masses not summing to 1 at byte {offset}")
            }
            PackError::CapacityExceeded { what, capacity } => {
                write!(f, "capacity exceeded: more than {capacity} {what}")
            }
            PackError::NoSuchJoint { joint } => write!(f, "no joint {joint} in the pack"),
            PackError::UnknownSetting { offset, tag } => {
                write!(f, "unknown setting tag {tag} at byte {offset}")
            }
            PackError::SettingOrder { offset, tag } => write!(
                f,
                "setting tag {tag} at byte {offset} out of order (tags ascend, each once)"
            ),
            PackError::SettingLength { offset, tag, len } => {
                write!(f, "setting tag {tag} at byte {offset}: wrong length {len}")
            }
            PackError::BadSetting { offset, setting } => write!(
                f,
                "setting {} at byte {offset} out of range ({})",
                setting.name(),
                setting.range()
            ),
        }
    }
}

impl core::error::Error for PackError {}

/// Errors of writing a template pack ([`crate::pack::PackParts::emit`]): the parts do not fit the
/// format, or the output buffer is too small.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum EmitError {
    /// The output buffer is shorter than [`crate::pack::PackParts::buffer_len`].
    BufferTooSmall {
        /// The bytes the pack needs.
        needed: usize,
    },
    /// A joint name is longer than 255 bytes.
    NameTooLong {
        /// The joint.
        joint: usize,
    },
    /// A template label is longer than 255 bytes.
    LabelTooLong {
        /// The template.
        template: usize,
    },
    /// More joints, templates, key points or SPRING frames than the format's u16 counts hold.
    TooMany {
        /// What.
        what: Capacity,
        /// The format's limit.
        capacity: usize,
    },
    /// A template's per-joint features are not one slice per joint, or its SPRING samples are not
    /// a whole number of frames of the pack's joints.
    Shape {
        /// The template.
        template: usize,
    },
    /// The settings hold no scale or more than [`crate::matcher::MAX_SCALES`].
    ScaleCount {
        /// The settings' scale count.
        count: usize,
    },
    /// The emitted bytes break a rule of the format (a NaN, a negative weight, masses not summing
    /// to 1, ...): reading them back fails with this error.
    Invalid(PackError),
}

impl fmt::Display for EmitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EmitError::BufferTooSmall { needed } => {
                write!(f, "output buffer too small: {needed} bytes needed")
            }
            EmitError::NameTooLong { joint } => {
                write!(f, "name of joint {joint} is longer than 255 bytes")
            }
            EmitError::LabelTooLong { template } => {
                write!(f, "label of template {template} is longer than 255 bytes")
            }
            EmitError::TooMany { what, capacity } => {
                write!(f, "more than {capacity} {what} in one pack")
            }
            EmitError::Shape { template } => write!(
                f,
                "template {template}: features or spring samples do not match the joints"
            ),
            EmitError::ScaleCount { count } => write!(
                f,
                "{count} scales: a pack holds 1 to {}",
                crate::matcher::MAX_SCALES
            ),
            EmitError::Invalid(e) => write!(f, "invalid pack: {e}"),
        }
    }
}

impl core::error::Error for EmitError {}

/// Errors of SPRING, streaming subsequence DTW ([`crate::spring`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SpringError {
    /// The template has no frames.
    EmptyTemplate,
    /// The template has more frames than the state's capacity.
    CapacityExceeded {
        /// The capacity in template frames.
        capacity: usize,
    },
    /// The threshold is NaN or negative.
    BadThreshold,
    /// A frame distance was NaN, negative or infinite; the frame was not taken in.
    BadDistance {
        /// The template frame whose distance was bad.
        frame: usize,
    },
    /// A frame or the template does not have the metric's joint count.
    JointCountMismatch,
    /// The frame metric is unusable (no joints, a bad weight).
    BadMetric,
}

impl fmt::Display for SpringError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpringError::EmptyTemplate => f.write_str("template has no frames"),
            SpringError::CapacityExceeded { capacity } => {
                write!(f, "capacity exceeded: more than {capacity} template frames")
            }
            SpringError::BadThreshold => f.write_str("threshold is NaN or negative"),
            SpringError::BadDistance { frame } => {
                write!(f, "bad frame distance to template frame {frame}")
            }
            SpringError::JointCountMismatch => {
                f.write_str("frame and template joint counts differ from the metric's")
            }
            SpringError::BadMetric => f.write_str("unusable frame metric"),
        }
    }
}

impl core::error::Error for SpringError {}
