//! Comparing clips with the core: a clip's per-joint features and ground distances, and a
//! reusable comparer that calls the core's motion distance (paper eq. 1).
//!
//! This module owns no matching logic: it holds the core's EMD solvers (boxed, reused across
//! calls) and turns clips into the slices the core takes. The default solver holds 128 points per
//! side (the paper's 128-frame clips can keep every frame as a key point, docs/design.md "Capacity");
//! a larger one is allocated on first need, up to [`MAX_KEY_POINTS`].

use morphmatch_core::distance::{motion_distance_known, Distance};
use morphmatch_core::emd::{Extent, DEFAULT_LAMBDA};
use morphmatch_core::error::DistanceError;
use morphmatch_core::{EmdSolver, Feature, Ground};

use crate::motion::{Clip, ClipError};
use crate::parallel::on_stack;

/// The most key points per joint a comparison accepts.
pub const MAX_KEY_POINTS: usize = 2048;

/// A clip reduced to what the motion distance needs: per joint its features and ground.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionFeatures {
    /// Per joint, its Douglas-Peucker features.
    pub joints: Vec<Vec<Feature>>,
    /// Per joint, its ground distance parameters.
    pub grounds: Vec<Ground>,
    /// Per joint, its features' [`Extent`], computed once so that every comparison of the clip
    /// skips a pass over each set; empty when a set is one the core rejects (its comparisons
    /// then report the error). One that no longer fits its joint's features (changed since) is
    /// recomputed by the core.
    extents: Vec<Extent>,
}

impl MotionFeatures {
    /// The features of `clip` at tolerance `epsilon`, with time scale `lambda`. Angle joints
    /// are unwrapped first (idempotent), so Douglas-Peucker sees continuous curves.
    ///
    /// # Errors
    /// [`ClipError::Simplify`] from the core.
    pub fn of(clip: &Clip, epsilon: f32, lambda: f32) -> Result<Self, ClipError> {
        let mut unwrapped = clip.clone();
        unwrapped.unwrap_angles();
        let joints = unwrapped.features(epsilon)?;
        let grounds = clip
            .kinds()
            .iter()
            .map(|&kind| Ground { lambda, kind })
            .collect();
        Ok(MotionFeatures::new(joints, grounds))
    }

    /// Features and grounds, with their extents.
    pub fn new(joints: Vec<Vec<Feature>>, grounds: Vec<Ground>) -> Self {
        let extents = joints
            .iter()
            .map(|f| Extent::of(f).ok())
            .collect::<Option<Vec<_>>>()
            .unwrap_or_default();
        MotionFeatures {
            joints,
            grounds,
            extents,
        }
    }

    /// Append `other`'s joints (a derived channel: the root's velocity).
    pub fn extend(&mut self, other: MotionFeatures) {
        let known =
            self.extents.len() == self.joints.len() && other.extents.len() == other.joints.len();
        self.joints.extend(other.joints);
        self.grounds.extend(other.grounds);
        if known {
            self.extents.extend(other.extents);
        } else {
            self.extents.clear();
        }
    }

    /// The features at the paper's settings: epsilon 10, lambda 128.
    ///
    /// # Errors
    /// As [`MotionFeatures::of`].
    pub fn paper(clip: &Clip) -> Result<Self, ClipError> {
        Self::of(
            clip,
            morphmatch_core::simplify::DEFAULT_EPSILON,
            DEFAULT_LAMBDA,
        )
    }

    /// The most key points of any joint.
    pub fn max_key_points(&self) -> usize {
        self.joints.iter().map(Vec::len).max().unwrap_or(0)
    }
}

/// Computes motion distances with reusable solvers.
#[derive(Debug)]
pub struct Comparer {
    small: Box<EmdSolver<128>>,
    large: Option<Box<EmdSolver<MAX_KEY_POINTS>>>,
}

impl Default for Comparer {
    fn default() -> Self {
        Self::new()
    }
}

impl Comparer {
    /// A comparer; the large solver is allocated only when a set exceeds 128 points.
    pub fn new() -> Self {
        Comparer {
            small: Box::new(EmdSolver::new()),
            large: None,
        }
    }

    /// `sum_j weights[j] EMD_j(a_j, b_j)`, abandoned past `bound` (see the core's
    /// `motion_distance`). The grounds are `a`'s.
    ///
    /// # Errors
    /// The core's [`DistanceError`].
    pub fn distance(
        &mut self,
        a: &MotionFeatures,
        b: &MotionFeatures,
        weights: &[f32],
        bound: f32,
    ) -> Result<Distance, DistanceError> {
        let sa: Vec<&[Feature]> = a.joints.iter().map(Vec::as_slice).collect();
        let sb: Vec<&[Feature]> = b.joints.iter().map(Vec::as_slice).collect();
        // Without every extent known (empty) the core computes them and reports a bad set.
        let (ea, eb) = (&a.extents, &b.extents);
        if a.max_key_points().max(b.max_key_points()) <= 128 {
            return motion_distance_known(
                &mut self.small,
                &sa,
                ea,
                &sb,
                eb,
                weights,
                &a.grounds,
                bound,
            );
        }
        let large = self.large.get_or_insert_with(|| {
            // 16 MiB: built on the heap, never on the stack.
            boxed_solver::<MAX_KEY_POINTS>()
        });
        motion_distance_known(large, &sa, ea, &sb, eb, weights, &a.grounds, bound)
    }

    /// The exact distance (no bound: the core never abandons).
    ///
    /// # Errors
    /// As [`Comparer::distance`].
    pub fn exact(
        &mut self,
        a: &MotionFeatures,
        b: &MotionFeatures,
        weights: &[f32],
    ) -> Result<f32, DistanceError> {
        Ok(self.distance(a, b, weights, f32::INFINITY)?.at_least())
    }
}

/// A solver allocated directly on the heap: `Box::new(EmdSolver::new())` would build the value
/// on the stack first, which overflows it for large capacities.
fn boxed_solver<const N: usize>() -> Box<EmdSolver<N>> {
    on_stack(std::mem::size_of::<EmdSolver<N>>() * 2 + (1 << 20), || {
        Box::new(EmdSolver::<N>::new())
    })
}
