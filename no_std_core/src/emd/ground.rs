//! The paper's ground distance between two features (eq. 3) and the branchless wrap of angle
//! differences the cost matrix is filled with.
//!
//! It does not solve anything: the solver ([`super::EmdSolver`]) fills its cost matrix with the
//! same arithmetic. Nothing here allocates or panics; a non-finite input gives a non-finite
//! distance, which the solver rejects.

use crate::motion::{Feature, JointKind};

/// The paper's time scale: it counted t in frames of a 128-frame clip (docs/design.md).
pub const DEFAULT_LAMBDA: f32 = 128.0;

/// Ground distance parameters of one joint: the time scale and how channels are compared.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// Time scale lambda: the weight of normalised time against the channels' units (eq. 3).
    pub lambda: f32,
    /// Angles (differences modulo 360) or linear channels (plain differences).
    pub kind: JointKind,
}

impl Default for Ground {
    fn default() -> Self {
        Ground {
            lambda: DEFAULT_LAMBDA,
            kind: JointKind::Angle,
        }
    }
}

/// The ground distance between two features, paper eq. 3:
/// `sqrt(dx² + dy² + dz² + (lambda·dt)²)`, channel differences modulo 360 for angles.
#[inline]
pub fn ground_distance(a: &Feature, b: &Feature, g: &Ground) -> f32 {
    let dx = g.kind.diff(a.p[0], b.p[0]);
    let dy = g.kind.diff(a.p[1], b.p[1]);
    let dz = g.kind.diff(a.p[2], b.p[2]);
    let dt = g.lambda * (a.t - b.t);
    crate::float::sqrtf(dx * dx + dy * dy + dz * dz + dt * dt)
}

/// Angle differences (degrees) below this in magnitude are their own circular difference, with a
/// degree to spare for rounding: sets that span less on every channel need no wrap in their costs,
/// and the centroid bounds use plain means for pairs that stay within it
/// ([`crate::distance::Centroid`]).
pub(crate) const NO_WRAP: f32 = 179.0;

/// Differences below this wrap exactly in [`wrap_abs_fast`].
pub(super) const WRAP_EXACT: f32 = 1.0e9;

/// 1.5 · 2^23: adding and subtracting it rounds an `f32` of magnitude below 2^22 to an integer.
pub(super) const ROUND_MAGIC: f32 = 12_582_912.0;

/// `d` reduced modulo 360 to [-180, 180] without branches, so the cost loop vectorises; agrees
/// with [`wrap180`] in magnitude (the only thing a distance sees) for |d| < 1.5e9.
#[inline(always)]
pub(super) fn wrap_abs_fast(d: f32) -> f32 {
    let turns = (d * (1.0 / 360.0) + ROUND_MAGIC) - ROUND_MAGIC;
    d - 360.0 * turns
}
