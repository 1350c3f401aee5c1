//! One evaluation of the windows ending at a hop boundary: per scale and template the motion
//! gate, the window's features, the lower bounds and the joint sum of EMDs (paper eq. 1) with the
//! template's threshold as the abandoning bound, the best distance of each template kept.
//!
//! The queue of boundaries and the budget are `budget`'s, the decisions `event`'s. A joint sum
//! the budget stops stays `active` and resumes at its next EMD pivot. Nothing allocates or
//! panics: an error of the distance is [`StreamError::Distance`].

use crate::distance::{given_bounds, Distance, JointSum};
use crate::error::StreamError;
use crate::motion::Feature;

use super::budget::TEMPLATE_WORK;
use super::observer::{Evaluated, Observer, Outcome};
use super::state::Matcher;
use super::templates::Templates;
use super::window::{window_frames, Scan, Window};

/// A template window whose joint sum is under way.
#[derive(Debug, Clone, Copy)]
pub(super) struct Active<const J: usize> {
    pub(super) k: usize,
    /// Its first and last frames' times and its scale.
    pub(super) window: Window,
    pub(super) sum: JointSum,
    /// The joints' lower bounds the sum abandons with.
    pub(super) lower: [f32; J],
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
    /// The pending scales of every template on the windows ending at `end` (the current frame,
    /// or an earlier one when the evaluation lags), the smallest distance of each template into
    /// `best`, until the frame's work `left` is spent. Scales are the outer loop so that
    /// templates of equal duration share one window's features and centroids; the summed
    /// centroid bounds (template centroids cached) skip a template before its features are even
    /// decoded.
    ///
    /// Per window the steps are: the motion gate ([`Self::passes_gate`]), the window's
    /// features and centroids, the centroid bounds ([`Self::centroid_bounds`]), the template's
    /// features, the time bounds ([`Self::time_bounds`]) and the joint sum of EMDs
    /// ([`Self::emd_step`]); a step that rules the template out skips the rest. Each window's
    /// outcome is told to `obs`.
    pub(super) fn distances<O: Observer>(
        &mut self,
        end: u64,
        left: &mut u32,
        obs: &mut O,
    ) -> Result<(), StreamError> {
        let templates = self.templates;
        let count = templates.count();
        // First the window the budget stopped last frame.
        if !self.advance(left, obs)? {
            return Ok(());
        }
        let mut scan = Scan {
            centroids_ready: false,
            motion_at: None,
        };
        for si in 0..self.cfg.scale_count {
            let s = self.cfg.scales[si];
            let bit = 1u8 << si;
            for k in 0..count {
                if self.pending[k] & bit == 0 {
                    continue;
                }
                if *left == 0 {
                    self.stats.budget_stops += 1;
                    return Ok(());
                }
                self.pending[k] &= !bit;
                if end < self.tracks[k].quiet_until {
                    continue;
                }
                let len = window_frames(templates.frames(k), s);
                if len > end + 1 {
                    continue;
                }
                let start = end + 1 - len;
                self.stats.windows += 1;
                if let Some(g) = self.cfg.motion_gate {
                    if !self.passes_gate(k, g, start, end, &mut scan, left)? {
                        self.stats.gated += 1;
                        self.report(obs, k, start, end, s, Outcome::Gated);
                        continue;
                    }
                }
                if self.build_window(start, end, left)? {
                    scan.centroids_ready = false;
                }
                // The window's centroids, once a template of its length passes the gate.
                if !scan.centroids_ready {
                    self.window_centroids(left);
                    scan.centroids_ready = true;
                }
                let bound = crate::float::min(templates.threshold(k), self.best[k].0);
                // Per joint bounds, kept for the distance's own abandoning (no second pass).
                let mut lower = [0.0f32; J];
                let centroid = self.centroid_bounds(k, bound, &mut lower, left);
                if centroid > bound {
                    self.stats.abandoned += 1;
                    self.report(obs, k, start, end, s, above(centroid));
                    continue;
                }
                self.load_template(k)?;
                *left = left.saturating_sub(
                    TEMPLATE_WORK * self.tpl_len[..self.joints].iter().sum::<usize>() as u32,
                );
                let time = self.time_bounds(k, bound, &mut lower);
                if time > bound {
                    self.stats.abandoned += 1;
                    self.report(obs, k, start, end, s, above(time));
                    continue;
                }
                let window = Window {
                    start: self.time_of(start),
                    end: self.time_of(end),
                    scale: s,
                };
                if !self.emd_step(k, window, bound, lower, left, obs)? {
                    return Ok(());
                }
            }
        }
        Ok(())
    }

    /// The EMD step of template `k` on `window`: the joint sum of EMDs abandoning over `bound`
    /// with the joints' `lower` bounds, started and stepped while the frame's work lasts.
    /// `false` when the budget stopped it (it is then `active`, to resume next frame).
    pub(super) fn emd_step<O: Observer>(
        &mut self,
        k: usize,
        window: Window,
        bound: f32,
        lower: [f32; J],
        left: &mut u32,
        obs: &mut O,
    ) -> Result<bool, StreamError> {
        let n = self.joints;
        let win: [&[Feature]; J] = core::array::from_fn(|j| &self.win[j][..self.win_len[j]]);
        let tpl: [&[Feature]; J] = core::array::from_fn(|j| &self.tpl[j][..self.tpl_len[j]]);
        let started = JointSum::start(
            &win[..n],
            &tpl[..n],
            &self.weights[..n],
            &self.grounds[..n],
            bound,
            &given_bounds(&lower),
        )
        .map_err(StreamError::Distance)?;
        match started {
            Err(d) => {
                self.settle(k, d, window, obs);
                Ok(true)
            }
            Ok(sum) => {
                self.active = Some(Active {
                    k,
                    window,
                    sum,
                    lower,
                });
                self.advance(left, obs)
            }
        }
    }

    /// Step the active joint sum while the frame's work lasts (`left`, taken off as it is
    /// done): `true` when it finished (or there was none), `false` when the budget stopped it.
    pub(super) fn advance<O: Observer>(
        &mut self,
        left: &mut u32,
        obs: &mut O,
    ) -> Result<bool, StreamError> {
        let Some(mut a) = self.active.take() else {
            return Ok(true);
        };
        if *left == 0 {
            self.active = Some(a);
            self.stats.budget_stops += 1;
            return Ok(false);
        }
        let n = self.joints;
        let before = *left;
        let win: [&[Feature]; J] = core::array::from_fn(|j| &self.win[j][..self.win_len[j]]);
        let tpl: [&[Feature]; J] = core::array::from_fn(|j| &self.tpl[j][..self.tpl_len[j]]);
        let step = a
            .sum
            .step(
                &mut self.solver,
                &win[..n],
                &tpl[..n],
                &self.weights[..n],
                &self.grounds[..n],
                &given_bounds(&a.lower),
                left,
            )
            .map_err(StreamError::Distance)?;
        self.stats.emd_work += u64::from(before - *left);
        match step {
            Some(d) => {
                self.settle(a.k, d, a.window, obs);
                Ok(true)
            }
            None => {
                self.active = Some(a);
                self.stats.budget_stops += 1;
                Ok(false)
            }
        }
    }

    /// Template `k`'s window `window` came out at `d`: keep it if it is the best so far.
    pub(super) fn settle<O: Observer>(
        &mut self,
        k: usize,
        d: Distance,
        window: Window,
        obs: &mut O,
    ) {
        let outcome = match d {
            Distance::Exact(d) => {
                if d < self.best[k].0 {
                    self.best[k] = (d, window);
                }
                Outcome::Distance(d)
            }
            Distance::Abandoned { lower_bound } => {
                self.stats.abandoned += 1;
                Outcome::Above { lower_bound }
            }
        };
        if O::LISTENS {
            obs.evaluated(&Evaluated {
                template: k,
                window_start: window.start,
                window_end: window.end,
                scale: window.scale,
                outcome,
            });
        }
    }

    /// Tell `obs` how template `k`'s window from frame `start` to `end` at scale `s` came out.
    pub(super) fn report<O: Observer>(
        &self,
        obs: &mut O,
        k: usize,
        start: u64,
        end: u64,
        s: f32,
        outcome: Outcome,
    ) {
        if O::LISTENS {
            obs.evaluated(&Evaluated {
                template: k,
                window_start: self.time_of(start),
                window_end: self.time_of(end),
                scale: s,
                outcome,
            });
        }
    }
}

/// A window ruled out by a bound of `lower_bound`.
fn above(lower_bound: f32) -> Outcome {
    Outcome::Above { lower_bound }
}
