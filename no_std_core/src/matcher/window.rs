//! A window of the stream and its features: the [`Window`] an event reports, the number of
//! frames of a template's window at a scale ([`window_frames`]), the window's key points per
//! joint (from the incremental simplifiers, refined, or by batch Douglas-Peucker over the raw
//! ring), their centroids, and the motion of a feature set ([`motion`]).
//!
//! No bound and no distance is computed here. The features go into the matcher's scratch
//! (`P` points a joint); nothing allocates or panics: a window with more key points than `P` is
//! [`StreamError::CapacityExceeded`].

use crate::distance::Centroid;
use crate::error::{Capacity, StreamError};
use crate::incremental::KeyPoint;
use crate::motion::{Feature, Instant};
use crate::simplify::simplify;

use super::budget::{CENTROID_WORK, WINDOW_WORK};
use super::config::FeatureMode;
use super::state::Matcher;
use super::templates::Templates;

/// A window of the stream as an event reports it: the times of its first and last frames (taken
/// when it was evaluated: the ring of times may have moved past its start by the decision) and
/// its time scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Window {
    pub(super) start: Instant,
    pub(super) end: Instant,
    pub(super) scale: f32,
}

/// What an evaluation step knows of the window in `win` across templates: whether
/// `win_centroids` are its centroids, and the start of the window whose motion is `win_motion`
/// (computed from the simplifiers, before and without its features: a window every template's
/// gate rejects is never built).
pub(super) struct Scan {
    pub(super) centroids_ready: bool,
    pub(super) motion_at: Option<u64>,
}

pub(super) const NO_WINDOW: Window = Window {
    start: Instant::ZERO,
    end: Instant::ZERO,
    scale: 1.0,
};

/// Frames of the window for a template of `frames` frames at scale `s`:
/// `round(s (frames - 1)) + 1`, at least 2.
pub fn window_frames(frames: u32, s: f32) -> u64 {
    let span = crate::float::max(libm::roundf(s * (frames.saturating_sub(1)) as f32), 1.0);
    span as u64 + 1
}

/// The motion of a feature set per joint: `sum_j weights[j]` times the length of the polyline
/// through joint j's key points (in the data's units: degrees along unwrapped angles, metres
/// for positions). The motion gate ([`MatcherConfig::motion_gate`]) compares a window's with a
/// template's. Non-finite steps count 0.
///
/// [`MatcherConfig::motion_gate`]: super::MatcherConfig::motion_gate
pub fn motion<const P: usize>(sets: &[[Feature; P]], lens: &[usize], weights: &[f32]) -> f32 {
    let mut total = 0.0f32;
    for ((set, &len), &w) in sets.iter().zip(lens).zip(weights) {
        let mut path = 0.0f32;
        for s in set[..len.min(P)].windows(2) {
            let d = (0..3)
                .map(|c| (s[1].p[c] - s[0].p[c]) * (s[1].p[c] - s[0].p[c]))
                .sum::<f32>();
            let step = crate::float::sqrtf(d);
            if step.is_finite() {
                path += step;
            }
        }
        total += w * path;
    }
    total
}

impl<
        't,
        T: Templates,
        const J: usize,
        const W: usize,
        const P: usize,
        const K: usize,
        const R: usize,
        const M: usize,
    > Matcher<'t, T, J, W, P, K, R, M>
{
    /// The features of window `[start, frame]` into `win`, unless they are there already
    /// (`win_at`); their work is taken off `left`. `true` when they were built.
    pub(super) fn build_window(
        &mut self,
        start: u64,
        frame: u64,
        left: &mut u32,
    ) -> Result<bool, StreamError> {
        if self.win_at == Some((start, frame)) {
            return Ok(false);
        }
        let refined = self.window_features(start, frame)?;
        let points = self.win_len[..self.joints].iter().sum::<usize>() as u32;
        *left = left
            .saturating_sub(WINDOW_WORK * points)
            .saturating_sub(refined);
        self.win_at = Some((start, frame));
        Ok(true)
    }

    /// The plain centroids of the window in `win`, per joint, into `win_centroids`.
    pub(super) fn window_centroids(&mut self, left: &mut u32) {
        let n = self.joints;
        for j in 0..n {
            self.win_centroids[j] = Centroid::of(&self.win[j][..self.win_len[j]], &self.grounds[j]);
        }
        *left = left.saturating_sub(CENTROID_WORK * self.win_len[..n].iter().sum::<usize>() as u32);
    }

    /// Window features of every joint for `[start, end]` (`end` the queued evaluation's) into the
    /// window scratch; returns the refinement's work ([`MatcherConfig::refine`], else 0).
    pub(super) fn window_features(&mut self, start: u64, end: u64) -> Result<u32, StreamError> {
        let slot = usize::from(self.queue_head);
        let eps = crate::float::sqrtf(self.eps2);
        let mut work = 0u32;
        for j in 0..self.joints {
            self.win_len[j] = match self.cfg.mode {
                FeatureMode::Incremental => {
                    let end = KeyPoint {
                        frame: end,
                        p: self.ends[slot].1[j],
                    };
                    if self.cfg.refine.is_some() {
                        let (n, w) =
                            self.simp[j].refined_window_to(start, &end, eps, &mut self.win[j])?;
                        work = work.saturating_add(w);
                        n
                    } else {
                        self.simp[j].window_to(start, &end, &mut self.win[j])?
                    }
                }
                FeatureMode::Batch => {
                    let len = (end - start + 1) as usize;
                    for (i, f) in (start..=end).enumerate() {
                        self.batch[i] = self.raw[(f % R as u64) as usize][j];
                    }
                    simplify(&self.batch[..len], eps, &mut self.win[j]).map_err(|_| {
                        StreamError::CapacityExceeded {
                            what: Capacity::KeyPoints,
                            capacity: P,
                        }
                    })?
                }
            };
        }
        Ok(work)
    }
}
