//! Decisions and events: a template's distance curve ([`Event`] at a local minimum below its
//! threshold, one evaluation after it, then a refractory period) and the competition among
//! overlapping events of different templates (winner-take-all after a hold).
//!
//! It computes no distance. Held events live in a `heapless::Vec` of `K`; nothing allocates or
//! panics: an event with nowhere to go is counted as suppressed.

use crate::motion::Instant;

use super::observer::{Observer, Removal};
use super::state::Matcher;
use super::templates::Templates;
use super::window::{Window, NO_WINDOW};

/// A match: a template's distance curve had a local minimum below its threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event<'t> {
    /// The template's index in its set.
    pub template: usize,
    /// The template's label.
    pub label: &'t str,
    /// The motion distance at the minimum.
    pub distance: f32,
    /// `distance / threshold` (below 1).
    pub ratio: f32,
    /// The time scale of the best window (SPRING: matched frames over template frames).
    pub scale: f32,
    /// Time of the window's first frame.
    pub window_start: Instant,
    /// Time of the window's last frame.
    pub window_end: Instant,
    /// Time of the frame that decided the event (one evaluation after the minimum).
    pub decided_at: Instant,
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Track {
    /// Distance at the last two evaluations (+inf: above the threshold or not computed).
    pub(super) d1: f32,
    pub(super) d2: f32,
    /// The window of `d1`: the times of its first and last frames (taken when it was
    /// evaluated: the ring of times may have moved past its start by the decision), its scale.
    pub(super) win1: Window,
    pub(super) quiet_until: u64,
}

pub(super) const IDLE: Track = Track {
    d1: f32::INFINITY,
    d2: f32::INFINITY,
    win1: NO_WINDOW,
    quiet_until: 0,
};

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
    /// Template `k`'s distance curve after the evaluation of the windows ending at `end`: an
    /// event if it just had a minimum below the threshold, decided at `time`.
    pub(super) fn decide(&mut self, k: usize, end: u64, time: Instant) -> Option<Event<'t>> {
        if end < self.tracks[k].quiet_until {
            self.tracks[k] = Track {
                quiet_until: self.tracks[k].quiet_until,
                ..IDLE
            };
            return None;
        }
        let templates = self.templates;
        let threshold = templates.threshold(k);
        let (best, best_win) = self.best[k];
        let d0 = if best < threshold {
            best
        } else {
            f32::INFINITY
        };
        let t = self.tracks[k];
        if t.d1 < threshold && t.d1 <= t.d2 && t.d1 < d0 {
            let refractory = self.cfg.refractory.unwrap_or(templates.frames(k) / 2);
            self.tracks[k] = Track {
                quiet_until: end + u64::from(refractory) + 1,
                ..IDLE
            };
            self.stats.events += 1;
            let Window {
                start: window_start,
                end: window_end,
                scale,
            } = t.win1;
            return Some(Event {
                template: k,
                label: templates.label(k),
                distance: t.d1,
                ratio: if threshold > 0.0 {
                    t.d1 / threshold
                } else {
                    0.0
                },
                scale,
                window_start,
                window_end,
                decided_at: time,
            });
        }
        self.tracks[k] = Track {
            d1: d0,
            d2: t.d1,
            win1: best_win,
            quiet_until: t.quiet_until,
        };
        None
    }

    /// Competition: hold `found` events, release those whose hold ended (all with `flush`);
    /// the events removed are told to `obs`.
    pub(super) fn compete<O: Observer>(
        &mut self,
        found: heapless::Vec<Event<'t>, K>,
        frame: u64,
        flush: bool,
        obs: &mut O,
    ) -> heapless::Vec<Event<'t>, K> {
        let Some(c) = self.cfg.compete else {
            return found;
        };
        if found.is_empty() && self.held.is_empty() {
            // Nothing to weigh or release (most frames): no list is moved.
            return found;
        }
        let mut out: heapless::Vec<Event<'t>, K> = heapless::Vec::new();
        for e in found {
            let win = (e.window_start.micros(), e.window_end.micros());
            if self.released.is_some_and(|r| overlaps(r, win, c.overlap)) {
                self.stats.suppressed += 1;
                if O::LISTENS {
                    obs.removed(&e, Removal::Released);
                }
                continue;
            }
            let rivals = |h: &(Event<'t>, u64)| {
                overlaps(
                    (h.0.window_start.micros(), h.0.window_end.micros()),
                    win,
                    c.overlap,
                )
            };
            if let Some(w) = self.held.iter().find(|h| rivals(h) && h.0.ratio <= e.ratio) {
                self.stats.suppressed += 1;
                if O::LISTENS {
                    obs.removed(&e, Removal::Beaten { by: w.0.template });
                }
                continue;
            }
            let before = self.held.len();
            self.held.retain(|h| {
                let lost = rivals(h);
                if O::LISTENS && lost {
                    obs.removed(&h.0, Removal::Beaten { by: e.template });
                }
                !lost
            });
            self.stats.suppressed += (before - self.held.len()) as u64;
            if self.held.is_full() {
                // As many pending events as templates: release the oldest early.
                if out.is_full() {
                    // K events held and K released in one frame: nowhere to put this one.
                    self.stats.suppressed += 1;
                    if O::LISTENS {
                        obs.removed(&e, Removal::NoRoom);
                    }
                    continue;
                }
                let first = self.held.remove(0);
                self.release(first.0, &mut out);
            }
            let _ = self.held.push((e, frame + u64::from(c.hold)));
        }
        let mut i = 0;
        while i < self.held.len() && !out.is_full() {
            if flush || self.held[i].1 <= frame {
                let h = self.held.remove(i);
                self.release(h.0, &mut out);
            } else {
                i += 1;
            }
        }
        out
    }

    /// Release `e` into `out` (the caller checked there is room).
    pub(super) fn release(&mut self, e: Event<'t>, out: &mut heapless::Vec<Event<'t>, K>) {
        self.released = Some((e.window_start.micros(), e.window_end.micros()));
        let _ = out.push(e);
    }
}

/// Whether windows `a` and `b` (start, end) intersect by at least `share` of the shorter one.
pub(super) fn overlaps(a: (i64, i64), b: (i64, i64), share: f32) -> bool {
    let inter = a.1.min(b.1) - a.0.max(b.0);
    if inter < 0 {
        return false;
    }
    let shorter = (a.1 - a.0).min(b.1 - b.0).max(1);
    inter as f64 >= f64::from(share) * shorter as f64
}
