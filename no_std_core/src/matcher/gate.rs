//! The motion gate ([`MatcherConfig::motion_gate`]): a window is compared with a template only
//! when its motion is within a factor of the template's, so rest poses cost no EMD.
//!
//! It builds no features when the simplifiers' polylines give the motion (incremental mode).
//! Nothing allocates or panics.

use crate::error::StreamError;
use crate::incremental::KeyPoint;

use super::budget::MOTION_WORK;
use super::config::FeatureMode;
use super::state::Matcher;
use super::templates::Templates;
use super::window::{motion, Scan};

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
    /// The motion gate of template `k` (gate `g`) on window `[start, end]`: whether the
    /// window's motion is within a factor `g` of the template's. The window's motion is
    /// computed once per start (`scan`), from the simplifiers' polylines without building its
    /// features, or from its own features in batch and refined modes.
    pub(super) fn passes_gate(
        &mut self,
        k: usize,
        g: f32,
        start: u64,
        end: u64,
        scan: &mut Scan,
        left: &mut u32,
    ) -> Result<bool, StreamError> {
        let n = self.joints;
        if scan.motion_at != Some(start) {
            // The windows' end point, per joint: the boundary's samples, kept when it was queued.
            let slot = usize::from(self.queue_head);
            self.win_motion = match self.cfg.mode {
                // `motion`'s sum, from the simplifiers' polylines.
                FeatureMode::Incremental if self.cfg.refine.is_none() => {
                    let mut total = 0.0f32;
                    let mut points = 0;
                    for j in 0..n {
                        let end = KeyPoint {
                            frame: end,
                            p: self.ends[slot].1[j],
                        };
                        let (path, count) = self.simp[j].path_length_to(start, &end)?;
                        total += self.weights[j] * path;
                        points += count;
                    }
                    *left = left.saturating_sub(MOTION_WORK * points as u32);
                    total
                }
                // Batch and refined features are not the simplifiers': their own motion.
                FeatureMode::Incremental | FeatureMode::Batch => {
                    if self.build_window(start, end, left)? {
                        scan.centroids_ready = false;
                    }
                    motion(&self.win[..n], &self.win_len[..n], &self.weights[..n])
                }
            };
            scan.motion_at = Some(start);
        }
        let t = self.tpl_motion[k];
        Ok(!(t > 0.0 && !(self.win_motion * g >= t && self.win_motion <= t * g)))
    }
}
