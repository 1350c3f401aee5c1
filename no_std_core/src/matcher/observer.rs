//! What the matcher decided, told as it decides it: an [`Observer`] passed to
//! [`Matcher::feed_observed`](super::Matcher::feed_observed) and
//! [`Matcher::flush_observed`](super::Matcher::flush_observed) hears every template window the
//! matcher evaluated and how it came out ([`Evaluated`]), every event a distance curve decided,
//! every event the competition removed ([`Removal`]) and every event returned.
//!
//! An observer only listens: the matcher computes exactly what it computes without one (the
//! same distances, bounds, budget and events), and [`Matcher::feed`](super::Matcher::feed) is
//! `feed_observed` with [`NoObserver`], whose [`Observer::LISTENS`] is `false`, so that not even
//! a report is built (the calls are monomorphised away). A window ruled out by a lower bound
//! reports that bound, not a distance: the matcher never computed one. SPRING steps report
//! their events, not per-frame distances. Nothing here allocates or panics.

use crate::motion::Instant;

use super::event::Event;

/// How one template window came out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// The joint sum of EMDs was computed in full: the motion distance (paper eq. 1).
    Distance(f32),
    /// A lower bound (the centroid or time bounds, or the joint sum abandoned part way)
    /// exceeded the bound the window was compared with (the threshold, or the template's best
    /// distance at a smaller scale of the same evaluation): the distance is at least
    /// `lower_bound`, and is not known beyond that.
    Above {
        /// A proven lower bound of the distance.
        lower_bound: f32,
    },
    /// The motion gate ([`MatcherConfig::motion_gate`](super::MatcherConfig::motion_gate))
    /// skipped the window: its motion was too far from the template's.
    Gated,
    /// With a budget, the evaluation fell more than [`max_lag`](super::max_lag) frames behind
    /// and was dropped while this window's joint sum was under way.
    Dropped,
}

/// One template window the matcher evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluated {
    /// The template's index in its set.
    pub template: usize,
    /// Time of the window's first frame.
    pub window_start: Instant,
    /// Time of the window's last frame (the hop boundary evaluated; the same for every window
    /// of one evaluation).
    pub window_end: Instant,
    /// The window's time scale.
    pub scale: f32,
    /// How it came out.
    pub outcome: Outcome,
}

/// Why the competition removed an event ([`MatcherConfig::compete`](super::MatcherConfig::compete)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Removal {
    /// Its window overlapped the window of the event released last.
    Released,
    /// An overlapping event of a smaller (or equal, held first) `distance / threshold` won:
    /// that event's template.
    Beaten {
        /// The winner's template index.
        by: usize,
    },
    /// Every slot was taken: as many events held as templates, and as many released in the
    /// same frame.
    NoRoom,
}

/// Listens to the matcher's decisions. Every method has a no-op default; all are called from
/// within `feed_observed` or `flush_observed`, in the order the matcher makes its decisions.
///
/// Counts: the [`Observer::evaluated`] calls are [`MatcherStats::windows`], those with
/// [`Outcome::Gated`] [`MatcherStats::gated`], with [`Outcome::Above`]
/// [`MatcherStats::abandoned`]; the [`Observer::decided`] calls are [`MatcherStats::events`],
/// the [`Observer::removed`] calls [`MatcherStats::suppressed`], and the [`Observer::fired`]
/// calls are the events returned, in order (an evaluation lost to an error is not reported).
///
/// [`MatcherStats::windows`]: super::MatcherStats::windows
/// [`MatcherStats::gated`]: super::MatcherStats::gated
/// [`MatcherStats::abandoned`]: super::MatcherStats::abandoned
/// [`MatcherStats::events`]: super::MatcherStats::events
/// [`MatcherStats::suppressed`]: super::MatcherStats::suppressed
pub trait Observer {
    /// `false`: the matcher does not build reports for this observer at all.
    const LISTENS: bool = true;

    /// A template window was evaluated.
    fn evaluated(&mut self, _e: &Evaluated) {}

    /// A distance curve (or a SPRING step) decided an event; with competition it is held, and
    /// later fired or removed.
    fn decided(&mut self, _e: &Event<'_>) {}

    /// The competition removed a decided event.
    fn removed(&mut self, _e: &Event<'_>, _why: Removal) {}

    /// An event is returned by `feed_observed` or `flush_observed`.
    fn fired(&mut self, _e: &Event<'_>) {}
}

/// The observer that listens to nothing ([`Matcher::feed`](super::Matcher::feed)'s).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    const LISTENS: bool = false;
}

impl<O: Observer> Observer for &mut O {
    const LISTENS: bool = O::LISTENS;

    fn evaluated(&mut self, e: &Evaluated) {
        (**self).evaluated(e);
    }

    fn decided(&mut self, e: &Event<'_>) {
        (**self).decided(e);
    }

    fn removed(&mut self, e: &Event<'_>, why: Removal) {
        (**self).removed(e, why);
    }

    fn fired(&mut self, e: &Event<'_>) {
        (**self).fired(e);
    }
}
