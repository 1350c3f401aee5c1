//! The work budget of a frame and the queue of evaluations it leaves: the charges per key point
//! ([`MatcherConfig::budget`]'s unit is an EMD cost-matrix cell), the ring of hop boundaries
//! waiting with their samples ([`BACKLOG`]), and the loop that works through them, oldest first,
//! deciding each template whose windows are done.
//!
//! The windows of one boundary are evaluated by `evaluation`. Storage is the matcher's own
//! (a ring of [`BACKLOG`] boundaries); nothing allocates or panics: a full queue or a late
//! evaluation is dropped and counted.
//!
//! [`MatcherConfig::budget`]: super::MatcherConfig::budget

use crate::error::StreamError;
use crate::motion::Instant;

use super::event::Event;
use super::observer::{Evaluated, Observer, Outcome};
use super::state::Matcher;
use super::templates::Templates;
use super::window::NO_WINDOW;

/// Most evaluations queued at once: with [`MatcherConfig::budget`], the hop boundaries that
/// arrive while an evaluation is carried over frames wait for it (with their frames' samples),
/// up to this many including the one under way; a boundary finding the queue full is dropped
/// ([`MatcherStats::dropped_evaluations`](super::MatcherStats::dropped_evaluations)).
///
/// [`MatcherConfig::budget`]: super::MatcherConfig::budget
pub const BACKLOG: usize = 4;

/// Work ([`MatcherConfig::budget`]'s unit, an EMD cost-matrix cell) charged per key point for
/// a window's features, for its motion (the motion gate's path length), for its centroids
/// (three sines and cosines a point), and for decoding a template and its time bound: about
/// their cost on a Cortex-M4F relative to a cell.
///
/// [`MatcherConfig::budget`]: super::MatcherConfig::budget
pub(super) const WINDOW_WORK: u32 = 2;
pub(super) const MOTION_WORK: u32 = 1;
pub(super) const CENTROID_WORK: u32 = 8;
pub(super) const TEMPLATE_WORK: u32 = 2;

/// The most frames an evaluation may finish after the frame its windows end at, with a
/// budget: [`BACKLOG`] hops (the span of the queue). The rings of times and samples hold the
/// longest window plus this.
pub fn max_lag(hop: u32) -> u64 {
    BACKLOG as u64 * u64::from(hop)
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
    /// Queue the evaluation of the windows ending at hop boundary `frame`, with the frame's
    /// samples (the windows' end points, [`Incremental::window_to`]); counted and dropped when
    /// [`BACKLOG`] evaluations are waiting already.
    pub(super) fn enqueue(&mut self, frame: u64) {
        let len = usize::from(self.queue_len);
        if len == BACKLOG {
            self.stats.dropped_evaluations += 1;
            return;
        }
        let slot = (usize::from(self.queue_head) + len) % BACKLOG;
        self.ends[slot].0 = frame;
        self.ends[slot].1[..self.joints].copy_from_slice(&self.frame[..self.joints]);
        self.queue_len += 1;
    }

    /// Work through the queued evaluations, the oldest first, while `left` lasts; decide each
    /// template whose windows are done (decided at `frame`, `time`).
    ///
    /// `live`: frames are still coming, so a boundary more than a hop late gives way to the next
    /// (at the end of the stream every queued one is finished). Windows' outcomes go to `obs`.
    pub(super) fn evaluate<O: Observer>(
        &mut self,
        frame: u64,
        time: Instant,
        left: &mut u32,
        live: bool,
        found: &mut heapless::Vec<Event<'t>, K>,
        obs: &mut O,
    ) -> Result<(), StreamError> {
        let count = self.templates.count();
        loop {
            if self.started && frame - self.queued_end() > max_lag(self.cfg.hop) {
                // Too late: the rest of this evaluation is dropped, its templates not decided
                // yet keep their curves without this sample.
                self.pending = [0; K];
                self.drop_active(obs);
                self.pop();
                self.stats.dropped_evaluations += 1;
            }
            // The evaluation under way is finished when no scale is left to start and no joint
            // sum is under way (a suspended sum may be a template's last window).
            let idle = self.active.is_none() && self.pending[..count].iter().all(|&p| p == 0);
            if idle {
                if self.started {
                    let end = self.queued_end();
                    self.stats.max_lag = self.stats.max_lag.max(frame - end);
                    self.pop();
                }
                // A frame's events fit its list: a template fires at most once an evaluation,
                // so a frame that decided events starts no other (a rule of the stream, not
                // of the capacity K, so that every build decides alike).
                if self.queue_len == 0 || *left == 0 || !found.is_empty() {
                    return Ok(());
                }
                // Behind the stream (the budget is short of its work): a boundary more than a
                // hop late gives way to the next queued one, so that the evaluation started is
                // fresh enough to finish within `max_lag` rather than be dropped half done.
                let slack = u64::from(self.cfg.hop);
                while live && self.queue_len > 1 && frame - self.queued_end() > slack {
                    self.pop();
                    self.stats.dropped_evaluations += 1;
                }
                // A new evaluation: every scale of every template, on the windows ending at
                // the oldest queued boundary.
                let all = (1u8 << self.cfg.scale_count) - 1;
                for k in 0..count {
                    self.pending[k] = all;
                    self.best[k] = (f32::INFINITY, NO_WINDOW);
                }
                self.started = true;
            }
            let end = self.queued_end();
            // The templates this step works on; those whose last window is done are decided.
            let active = self.active.map(|a| a.k);
            let due: [bool; K] =
                core::array::from_fn(|k| self.pending[k] != 0 || active == Some(k));
            self.win_at = None;
            if let Err(e) = self.distances(end, left, obs) {
                // The evaluation is lost, as a frame is; the next one starts afresh.
                self.pending = [0; K];
                self.active = None;
                self.pop();
                return Err(e);
            }
            let active = self.active.map(|a| a.k);
            for (k, &was_due) in due.iter().enumerate() {
                if was_due && self.pending[k] == 0 && active != Some(k) {
                    if let Some(e) = self.decide(k, end, time) {
                        // At most one event per template per evaluation, and every template
                        // decides before the next evaluation's events.
                        let _ = found.push(e);
                    }
                }
            }
            if active.is_some() || self.pending[..count].iter().any(|&p| p != 0) {
                // The budget stopped it.
                return Ok(());
            }
        }
    }

    /// Drop the joint sum under way, if any, telling `obs`.
    fn drop_active<O: Observer>(&mut self, obs: &mut O) {
        if let Some(a) = self.active.take() {
            if O::LISTENS {
                obs.evaluated(&Evaluated {
                    template: a.k,
                    window_start: a.window.start,
                    window_end: a.window.end,
                    scale: a.window.scale,
                    outcome: Outcome::Dropped,
                });
            }
        }
    }

    /// The frame the oldest queued evaluation's windows end at.
    pub(super) fn queued_end(&self) -> u64 {
        self.ends[usize::from(self.queue_head)].0
    }

    /// Drop the oldest queued evaluation.
    pub(super) fn pop(&mut self) {
        if self.queue_len > 0 {
            self.queue_head = ((usize::from(self.queue_head) + 1) % BACKLOG) as u8;
            self.queue_len -= 1;
        }
        self.started = false;
    }
}
