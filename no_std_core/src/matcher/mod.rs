//! The streaming matcher: feed it frames, it fires an event the moment the recent motion matches
//! one of a few preloaded templates (docs/design.md, "Streaming, in the core").
//!
//! Per joint an [`Incremental`] simplifier keeps epsilon-bounded key points as frames arrive.
//! Every `hop` frames, for each template k (duration T_k frames) and each time scale s of a small
//! set (default 0.8, 1, 1.25), the features of the window `[now - s (T_k - 1), now]` are compared
//! with the template's by the motion distance (paper eq. 1) with the template's threshold as the
//! abandoning bound, so lower bounds skip templates that cannot match (first the centroid bounds,
//! before the template is even decoded, then the time bounds,
//! [`crate::distance::time_bound`]; each template's bound sums visit its joints where it differs
//! most from the other templates first, so that a sum over its bound stops sooner) and the joint
//! sum abandons early. With
//! [`MatcherConfig::motion_gate`], a window whose motion is far from the template's is not
//! compared at all. The smallest distance over the scales is the template's distance curve; an
//! event fires at a local minimum of that curve below the threshold (one evaluation after the
//! minimum: the decision needs the next value), then a refractory period holds the template quiet.
//! [`Matcher::feed_observed`] tells an [`Observer`] each window's outcome and each event decided,
//! removed and returned, without changing any decision.
//!
//! With [`Metric::Spring`] the same matcher runs SPRING instead ([`crate::spring`]; Sakurai et
//! al., ICDE 2007): per template a streaming subsequence DTW over the template's raw frames
//! ([`Templates::spring_sample`]) against every frame (the hop does not apply: the DP needs each
//! column), an event when the paper's report rule decides a subsequence under the template's
//! [`Templates::spring_threshold`]. Both metrics give the same [`Event`]s, so they are compared
//! on the same streams.
//!
//! # Competition
//!
//! Several templates may match the same motion. With [`MatcherConfig::compete`] set, an event
//! is held for [`Competition::hold`] frames; an event whose window overlaps a held or the last
//! released one (by at least [`Competition::overlap`] of the shorter window) competes with it,
//! and only the smaller `distance / threshold` survives (a serious spotter's winner-take-all over
//! overlapping detections). This delays every event by the hold.
//!
//! [`FeatureMode::Batch`] computes the window features by batch Douglas-Peucker over the raw
//! samples of the window instead (a ring of `R` frames must be configured): it exists to check
//! that incremental features give the same events.
//! [`MatcherConfig::refine`] is between the two: the simplifiers run at a fraction of epsilon
//! and each window's points are simplified again by Douglas-Peucker at epsilon, which costs a
//! DP over the window's points per window and joint, O(P) per split level (charged to the
//! budget per point visited), and more key points.
//!
//! # Cost of a frame
//!
//! Ingesting a frame is O(J · [`MAX_OPEN`](crate::incremental::MAX_OPEN)) at worst (the open
//! segment check), O(J) typically. Every `hop`-th frame adds an evaluation: for each template not
//! in its refractory period and each scale, O(J · P) to build the window features, the centroid
//! and time bounds, and at most J EMDs of at most P points each; templates whose bounds exceed
//! their threshold cost no EMD at all (on `bench spot` the bounds settle nearly every window
//! before or during the joint sum). With
//! [`Metric::Spring`], every frame costs O(K · m · J) for templates of m frames: one frame
//! distance per template frame.
//!
//! With [`MatcherConfig::budget`] B, a frame's evaluation stops once its work reaches B (EMD
//! cost-matrix cells, plus a charge per key point for window features): the rest carries on
//! over the next frames, an EMD under way resuming at its next pivot on the same window, and
//! the hop boundaries that arrive meanwhile wait in a queue with their samples, each evaluated
//! later on exactly the windows it would have had. A frame costs at most the ingest plus B plus
//! one step; the price is later decisions (by at most [`max_lag`] frames), and dropped samples
//! of the distance curves only when the stream's work stays above the budget.
//!
//! # Memory and panics
//!
//! All storage is inside the matcher, sized by its const parameters: `J` joints, `W` frames of
//! timestamps (the longest window), `P` points per joint in a window or template, `K` templates,
//! `R` frames of raw samples for batch mode (0 for none), and `M` template frames per SPRING state
//! (0 for none: [`Metric::Spring`] then needs a larger `M`). Templates are read through the
//! [`Templates`] trait (a zero-copy pack in flash, say) and decoded into a scratch buffer one at a
//! time. Nothing allocates; no input panics: a bad frame is an error and is ignored.
//!
//! # Layout
//!
//! - `templates`: the [`Templates`] trait, its implementation for a [`Pack`](crate::pack::Pack).
//! - `config`: [`MatcherConfig`] and its parts, with their checks.
//! - `state`: the [`Matcher`], its construction, [`Matcher::feed`] and [`Matcher::flush`].
//! - `budget`: the work units, the queue of evaluations and the loop through it.
//! - `evaluation`: one evaluation's windows, step by step, and the EMD step.
//! - `gate`: the motion gate.
//! - `bounds`: the centroid and time lower bounds, the joints' order.
//! - `window`: a window's frames, features, centroids and motion.
//! - `event`: the decision on a distance curve, events, competition.
//! - `observer`: the [`Observer`] that hears these decisions ([`Matcher::feed_observed`]).
//! - `spring`: the SPRING step.
//!
//! [`Incremental`]: crate::incremental::Incremental

mod bounds;
mod budget;
mod config;
mod evaluation;
mod event;
mod gate;
mod observer;
mod spring;
mod state;
mod templates;
#[cfg(test)]
mod tests;
mod window;

pub use budget::{max_lag, BACKLOG};
pub use config::{Competition, FeatureMode, MatcherConfig, Metric, MAX_SCALES};
pub use event::Event;
pub use observer::{Evaluated, NoObserver, Observer, Outcome, Removal};
pub use state::{Matcher, MatcherStats};
pub use templates::Templates;
pub use window::{motion, window_frames};
