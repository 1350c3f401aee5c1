//! What the matcher decided on a clip, kept for a picture ([`crate::spotting::plot`]): every
//! template window and its outcome, every event decided, removed by the competition and fired,
//! heard through the core's [`Observer`] while the clip is replayed.
//!
//! The trace holds what the core reported and nothing more: a window a bound ruled out keeps
//! that lower bound ([`Outcome::Above`]), never a distance.

use morphmatch_core::matcher::{Evaluated, Event, Observer, Outcome, Removal, Templates};

use crate::motion::Clip;
use crate::spotting::templates::{replay_observed, DesktopMatcher, Replay, SpotEvent};

/// Template `k`'s distance curve at one evaluation: the windows of every scale ending at one
/// hop boundary, reduced the way the matcher's decision reads them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// The windows' end, seconds.
    pub end_s: f64,
    /// The smallest distance computed in full over the scales, if any.
    pub distance: Option<f32>,
    /// The smallest lower bound of the windows ruled out by a bound, if any.
    pub lower_bound: Option<f32>,
    /// Whether the motion gate skipped every scale.
    pub gated: bool,
}

/// The decisions on one clip.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Per template: its label and threshold.
    pub templates: Vec<(String, f32)>,
    /// Every window evaluated, in order.
    pub windows: Vec<Evaluated>,
    /// Events a distance curve decided (before the competition).
    pub decided: Vec<SpotEvent>,
    /// Events the competition removed, and why.
    pub removed: Vec<(SpotEvent, Removal)>,
    /// Events returned.
    pub fired: Vec<SpotEvent>,
    /// The clip's last frame time, seconds.
    pub duration_s: f64,
}

impl Observer for Trace {
    fn evaluated(&mut self, e: &Evaluated) {
        self.windows.push(*e);
    }

    fn decided(&mut self, e: &Event<'_>) {
        self.decided.push(SpotEvent::from(e));
    }

    fn removed(&mut self, e: &Event<'_>, why: Removal) {
        self.removed.push((SpotEvent::from(e), why));
    }

    fn fired(&mut self, e: &Event<'_>) {
        self.fired.push(SpotEvent::from(e));
    }
}

impl Trace {
    /// An empty trace for the templates of `set`.
    pub fn new<T: Templates>(set: &T) -> Self {
        Trace {
            templates: (0..set.count())
                .map(|k| (set.label(k).to_string(), set.threshold(k)))
                .collect(),
            ..Trace::default()
        }
    }

    /// Template `k`'s curve: one point per evaluation (windows with one end), in time order.
    pub fn curve(&self, k: usize) -> Vec<CurvePoint> {
        let mut out: Vec<CurvePoint> = Vec::new();
        let mut all_gated = false;
        for w in self.windows.iter().filter(|w| w.template == k) {
            let end_s = w.window_end.as_secs_f64();
            if out.last().is_none_or(|p| p.end_s != end_s) {
                out.push(CurvePoint {
                    end_s,
                    distance: None,
                    lower_bound: None,
                    gated: false,
                });
                all_gated = true;
            }
            let p = out.last_mut().expect("pushed above");
            let min = |a: Option<f32>, b: f32| Some(a.map_or(b, |a| a.min(b)));
            match w.outcome {
                Outcome::Distance(d) => p.distance = min(p.distance, d),
                Outcome::Above { lower_bound } => p.lower_bound = min(p.lower_bound, lower_bound),
                Outcome::Gated | Outcome::Dropped => {}
            }
            all_gated &= w.outcome == Outcome::Gated;
            p.gated = all_gated;
        }
        out
    }
}

/// Replay `clip` through `matcher` (built on `set`) and keep its decisions.
///
/// # Errors
/// As [`crate::spotting::templates::replay`].
pub fn trace<T: Templates>(
    matcher: &mut DesktopMatcher<'_, T>,
    set: &T,
    clip: &Clip,
) -> Result<(Replay, Trace), morphmatch_core::error::StreamError> {
    let mut t = Trace::new(set);
    t.duration_s = if clip.frame_count() > 0 {
        clip.time(clip.frame_count() - 1)
    } else {
        0.0
    };
    let rep = replay_observed(matcher, clip, &mut t)?;
    Ok((rep, t))
}
