//! placeholder
/// Per-joint metric.
pub type JointMetric = crate::emd::Ground;
/// Result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distance {
    /// Exact.
    Exact(f32),
}
