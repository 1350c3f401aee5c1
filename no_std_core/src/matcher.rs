//! The streaming matcher: feed it frames, it fires an event the moment the recent motion matches
//! one of a few preloaded templates (DESIGN.md, "Streaming, in the core").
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
//! their threshold cost no EMD at all (on `bench spot`, 31 joints and 16 templates x 3 scales,
//! the bounds settle all but 86 of 236,000 windows before or during the joint sum). With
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

use crate::distance::{given_bounds, time_bound, Centroid, Distance, JointSum};
use crate::dtw::FrameMetric;
use crate::emd::{EmdSolver, Ground};
use crate::error::{Capacity, ConfigError, StreamError};
use crate::incremental::{Incremental, KeyPoint};
use crate::motion::{AngleUnwrapper, Feature, Instant, JointKind, Sample};
use crate::pack::Pack;
use crate::simplify::simplify;
use crate::spring::Spring;

/// A set of templates and the joint layout they share, as the matcher reads them.
pub trait Templates {
    /// Joints per frame.
    fn joints(&self) -> usize;
    /// How joint `j`'s channels are compared.
    fn kind(&self, j: usize) -> JointKind;
    /// The weight `W_j` of joint `j` (eq. 1).
    fn weight(&self, j: usize) -> f32;
    /// The time scale lambda of the ground distance (eq. 3).
    fn lambda(&self) -> f32;
    /// The Douglas-Peucker tolerance the templates were simplified with.
    fn epsilon(&self) -> f32;
    /// How many templates.
    fn count(&self) -> usize;
    /// Template `k`'s label.
    fn label(&self, k: usize) -> &str;
    /// Template `k`'s threshold: an event needs a distance below it.
    fn threshold(&self, k: usize) -> f32;
    /// Template `k`'s duration in frames of the stream's rate.
    fn frames(&self, k: usize) -> u32;
    /// Template `k`'s features of joint `j`, decoded into `out`; returns how many.
    ///
    /// # Errors
    /// [`StreamError::CapacityExceeded`] when `out` is too small, or another error of the source.
    fn features(&self, k: usize, j: usize, out: &mut [Feature]) -> Result<usize, StreamError>;
    /// Template `k`'s raw frames for SPRING (0: none, the default).
    fn spring_frames(&self, _k: usize) -> usize {
        0
    }
    /// Joint `joint` of template `k`'s SPRING frame `frame` (angles as the stream's, positions
    /// as given); `None` out of range (the default).
    fn spring_sample(&self, _k: usize, _frame: usize, _joint: usize) -> Option<Sample> {
        None
    }
    /// Template `k`'s SPRING threshold on the subsequence DTW distance (NaN by default: none).
    fn spring_threshold(&self, _k: usize) -> f32 {
        f32::NAN
    }
}

/// A validated template pack (zero-copy, e.g. `include_bytes!` in firmware) as the matcher's
/// template set.
impl<const KP: usize> Templates for Pack<'_, KP> {
    fn joints(&self) -> usize {
        Pack::joints(self)
    }
    fn kind(&self, j: usize) -> JointKind {
        self.joint(j).map_or(JointKind::Angle, |i| i.kind)
    }
    fn weight(&self, j: usize) -> f32 {
        self.joint(j).map_or(f32::NAN, |i| i.weight)
    }
    fn lambda(&self) -> f32 {
        Pack::lambda(self)
    }
    fn epsilon(&self) -> f32 {
        Pack::epsilon(self)
    }
    fn count(&self) -> usize {
        self.templates()
    }
    fn label(&self, k: usize) -> &str {
        self.template(k).map_or("", |t| t.label())
    }
    fn threshold(&self, k: usize) -> f32 {
        self.template(k).map_or(f32::NAN, |t| t.threshold())
    }
    fn frames(&self, k: usize) -> u32 {
        self.template(k).map_or(0, |t| t.frames())
    }
    fn features(&self, k: usize, j: usize, out: &mut [Feature]) -> Result<usize, StreamError> {
        let t = self
            .template(k)
            .ok_or(ConfigError::NoSuchTemplate { template: k })?;
        t.features(j, out)
            .map_err(|_| StreamError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity: out.len(),
            })
    }
    fn spring_frames(&self, k: usize) -> usize {
        self.template(k).map_or(0, |t| t.spring_frames())
    }
    fn spring_sample(&self, k: usize, frame: usize, joint: usize) -> Option<Sample> {
        self.template(k)?.spring_sample(frame, joint)
    }
    fn spring_threshold(&self, k: usize) -> f32 {
        self.template(k).map_or(f32::NAN, |t| t.spring_threshold())
    }
}

/// How window features are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FeatureMode {
    /// From the incremental simplifiers (the normal mode).
    #[default]
    Incremental,
    /// By batch Douglas-Peucker over the window's raw samples (needs `R` ≥ the longest window).
    Batch,
}

/// The distance a matcher spots with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Metric {
    /// The motion distance over window key points (paper eq. 1), local minima of its curve.
    #[default]
    Emd,
    /// SPRING: streaming subsequence DTW over the templates' raw frames.
    Spring,
}

/// Winner-take-all among overlapping events of different templates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Competition {
    /// Frames an event is held for competitors before it is released.
    pub hold: u32,
    /// Two events compete when their windows' intersection is at least this share of the
    /// shorter window (0: any contact, 1: one inside the other).
    pub overlap: f32,
}

impl Default for Competition {
    /// Hold 10 frames, compete at a third of overlap.
    fn default() -> Self {
        Competition {
            hold: 10,
            overlap: 1.0 / 3.0,
        }
    }
}

/// Most time scales a matcher evaluates.
pub const MAX_SCALES: usize = 4;

/// Most evaluations queued at once: with [`MatcherConfig::budget`], the hop boundaries that
/// arrive while an evaluation is carried over frames wait for it (with their frames' samples),
/// up to this many including the one under way; a boundary finding the queue full is dropped
/// ([`MatcherStats::dropped_evaluations`]).
pub const BACKLOG: usize = 4;

/// The matcher's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatcherConfig {
    /// Evaluate every `hop` frames (at least 1).
    pub hop: u32,
    /// Time scales of the template durations; the first `scale_count` are used.
    pub scales: [f32; MAX_SCALES],
    /// How many scales.
    pub scale_count: usize,
    /// Frames a template stays quiet after an event; `None`: half its duration.
    pub refractory: Option<u32>,
    /// How window features are computed.
    pub mode: FeatureMode,
    /// The distance.
    pub metric: Metric,
    /// Winner-take-all among overlapping events; `None`: every event is released at once.
    pub compete: Option<Competition>,
    /// The motion gate g (at least 1): a window is compared with a template only when its
    /// motion, `sum_j W_j` times the path length of joint j's key points, is within a factor g
    /// of the template's ([`motion`]); a window moving much less (a rest pose) or much more than
    /// the template is skipped. `None`: every window is compared (the paper's rule).
    pub motion_gate: Option<f32>,
    /// The work one frame may spend on evaluation (at least 1), in EMD cost-matrix cells
    /// ([`EmdSolver::work`]: the cost matrix and starting basis of a solve, the cells each
    /// pivot prices), with a charge per key point for window features, centroids and template
    /// decoding. An evaluation the budget stops carries on at the next frames, down to the
    /// pivots of one EMD (the solver keeps its basis). The hop boundaries that arrive meanwhile
    /// are queued with their frames' samples (up to [`BACKLOG`], the one under way included),
    /// and each is evaluated in turn on the windows that end there, with the features those
    /// windows had at that frame ([`Incremental::window_to`]): every distance is the one an
    /// unlimited matcher computes, bit for bit, and so are the events, only decided later
    /// (their `decided_at`). When the budget is short of the stream's work: a queued boundary
    /// more than a hop late gives way to the next one, a full queue drops the new boundary, and
    /// an evaluation not finished [`max_lag`] frames after its boundary is dropped (the rings
    /// hold no more: the window ring `W` must hold the longest window plus [`max_lag`]);
    /// all are counted in [`MatcherStats::dropped_evaluations`], and the curves then miss
    /// those samples. A frame spends at most the budget plus one step (an EMD's set-up, about
    /// `3 P²` cells, or one pivot): for a real-time part, at the price of later decisions.
    /// `None`: each evaluation is done within its frame.
    pub budget: Option<u32>,
    /// Refined incremental features, `0 < f <= 1`: the simplifiers keep their key points at
    /// `f` times the templates' epsilon, and each window's points are simplified again by
    /// Douglas-Peucker at epsilon ([`Incremental::refined_window_to`]), which keeps the
    /// vertices batch DP would keep if the window's points were its samples. The smaller `f`,
    /// the nearer the features are to batch DP over the raw window (as `f` goes to 0 the points
    /// are the samples), at the price of more key points (capacity `P`) and a DP a window and
    /// joint: measured in `tests/it/spotting.rs` and the README ("Incremental against batch
    /// features"). Every sample is within `(1 + f)` epsilon of the window's features. The
    /// motion gate then measures the refined features, as in batch mode. Only for
    /// [`FeatureMode::Incremental`]. `None`: the simplifiers' key points at epsilon.
    pub refine: Option<f32>,
}

impl MatcherConfig {
    /// The settings' own checks, in the order [`Matcher::new`] makes them; returns the scales
    /// in use.
    ///
    /// # Errors
    /// The [`ConfigError`] of the first setting out of range.
    fn check(&self) -> Result<&[f32], ConfigError> {
        let scales = self
            .scales
            .get(..self.scale_count)
            .ok_or(ConfigError::ScaleCount)?;
        if self.hop == 0 {
            return Err(ConfigError::Hop);
        }
        if scales.is_empty() {
            return Err(ConfigError::ScaleCount);
        }
        if let Some(index) = scales
            .iter()
            .position(|s| !(s.is_finite() && *s > 0.0 && *s <= 4.0))
        {
            return Err(ConfigError::Scale { index });
        }
        Ok(scales)
    }

    /// The checks of the optional settings (competition, motion gate, budget, refinement), in
    /// [`Matcher::new`]'s order, after the templates' lambda and epsilon.
    ///
    /// # Errors
    /// The [`ConfigError`] of the first setting out of range.
    fn check_options(&self) -> Result<(), ConfigError> {
        if let Some(c) = self.compete {
            if !(0.0..=1.0).contains(&c.overlap) {
                return Err(ConfigError::Overlap);
            }
        }
        if self
            .motion_gate
            .is_some_and(|g| !(g.is_finite() && g >= 1.0))
        {
            return Err(ConfigError::MotionGate);
        }
        if self.budget == Some(0) {
            return Err(ConfigError::Budget);
        }
        if let Some(f) = self.refine {
            if !(f > 0.0 && f <= 1.0) {
                return Err(ConfigError::Refine);
            }
            if self.mode != FeatureMode::Incremental {
                return Err(ConfigError::RefineMode);
            }
        }
        Ok(())
    }
}

impl Default for MatcherConfig {
    /// Hop 1, scales 0.8, 1 and 1.25 (DESIGN.md), refractory half a template, incremental, EMD,
    /// no competition.
    fn default() -> Self {
        MatcherConfig {
            hop: 1,
            scales: [0.8, 1.0, 1.25, 0.0],
            scale_count: 3,
            refractory: None,
            mode: FeatureMode::Incremental,
            metric: Metric::Emd,
            compete: None,
            motion_gate: None,
            budget: None,
            refine: None,
        }
    }
}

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

/// Counters since the matcher was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MatcherStats {
    /// Frames ingested.
    pub frames: u64,
    /// Template × scale windows evaluated.
    pub windows: u64,
    /// Windows abandoned by the bounds before every joint's EMD was computed.
    pub abandoned: u64,
    /// Events fired.
    pub events: u64,
    /// Events that lost a competition (counted in `events` too).
    pub suppressed: u64,
    /// Windows skipped by the motion gate (not counted in `abandoned`).
    pub gated: u64,
    /// The EMDs' work ([`EmdSolver::work`]: cost-matrix cells visited), part of what
    /// [`MatcherConfig::budget`] limits per frame.
    pub emd_work: u64,
    /// Frames on which [`MatcherConfig::budget`] stopped an evaluation (carried to the next).
    pub budget_stops: u64,
    /// Hop boundaries not evaluated, or not finished, because [`BACKLOG`] evaluations were
    /// waiting or the evaluation lagged more than [`BACKLOG`] hops behind the stream (a budget
    /// too small for the stream's work).
    pub dropped_evaluations: u64,
    /// The most frames an evaluation finished after the frame its windows end at (0 without a
    /// budget): how much later than at once a budget makes a decision.
    pub max_lag: u64,
}

#[derive(Debug, Clone, Copy)]
struct Track {
    /// Distance at the last two evaluations (+inf: above the threshold or not computed).
    d1: f32,
    d2: f32,
    /// The window of `d1`: the times of its first and last frames (taken when it was
    /// evaluated: the ring of times may have moved past its start by the decision), its scale.
    win1: Window,
    quiet_until: u64,
}

/// Work ([`MatcherConfig::budget`]'s unit, an EMD cost-matrix cell) charged per key point for
/// a window's features, for its motion (the motion gate's path length), for its centroids
/// (three sines and cosines a point), and for decoding a template and its time bound: about
/// their cost on a Cortex-M4F relative to a cell.
const WINDOW_WORK: u32 = 2;
const MOTION_WORK: u32 = 1;
const CENTROID_WORK: u32 = 8;
const TEMPLATE_WORK: u32 = 2;

/// A template window whose joint sum is under way.
#[derive(Debug, Clone, Copy)]
struct Active<const J: usize> {
    k: usize,
    /// Its first and last frames' times and its scale.
    window: Window,
    sum: JointSum,
    /// The joints' lower bounds the sum abandons with.
    lower: [f32; J],
}

/// A window of the stream as an event reports it: the times of its first and last frames (taken
/// when it was evaluated: the ring of times may have moved past its start by the decision) and
/// its time scale.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Window {
    start: Instant,
    end: Instant,
    scale: f32,
}

/// What an evaluation step knows of the window in `win` across templates: whether
/// `win_centroids` are its centroids, and the start of the window whose motion is `win_motion`
/// (computed from the simplifiers, before and without its features: a window every template's
/// gate rejects is never built).
struct Scan {
    centroids_ready: bool,
    motion_at: Option<u64>,
}

const NO_WINDOW: Window = Window {
    start: Instant::ZERO,
    end: Instant::ZERO,
    scale: 1.0,
};

const IDLE: Track = Track {
    d1: f32::INFINITY,
    d2: f32::INFINITY,
    win1: NO_WINDOW,
    quiet_until: 0,
};

/// The streaming matcher. See the [module docs](self) for its parameters and costs.
pub struct Matcher<
    't,
    T: Templates,
    const J: usize,
    const W: usize,
    const P: usize,
    const K: usize,
    const R: usize = 0,
    const M: usize = 0,
> {
    templates: &'t T,
    cfg: MatcherConfig,
    joints: usize,
    weights: [f32; J],
    grounds: [Ground; J],
    eps2: f32,
    unwrap: [[AngleUnwrapper; 3]; J],
    simp: [Incremental<P>; J],
    /// Timestamps of the last `W` frames, by frame number modulo `W`.
    times: [Instant; W],
    /// Raw (unwrapped) samples of the last `R` frames, for batch mode.
    raw: [[Sample; J]; R],
    /// Number of the next frame.
    next: u64,
    tracks: [Track; K],
    solver: EmdSolver<P>,
    win: [[Feature; P]; J],
    win_len: [usize; J],
    tpl: [[Feature; P]; J],
    tpl_len: [usize; J],
    /// The window whose features are in `win` (its start frame and the frame it ends at), and
    /// its per-joint centroids (computed once a template passes the motion gate), so templates
    /// sharing a window length share its features.
    win_at: Option<(u64, u64)>,
    /// The window's centroids, plain; a joint's circles are added when a template's bound needs
    /// them ([`Centroid::bound`], [`Centroid::add_circle`]).
    win_centroids: [Centroid; J],
    /// The motion of the window in `win`, and of each template ([`motion`]).
    win_motion: f32,
    tpl_motion: [f32; K],
    /// Per template and joint, the centroid of its features (for the lower bounds), and the best
    /// distance and window of the current evaluation.
    tpl_centroids: [[Centroid; J]; K],
    /// Per template, its joints in the order the bound sums visit them: those where it differs
    /// most from the other templates first ([`joint_order`]), so that a sum over the bound
    /// stops after fewer joints.
    order: [[u8; J]; K],
    best: [(f32, Window); K],
    /// Per template, the scales (bit i: scale i) the current evaluation has still to start, and
    /// the window whose joint sum the budget stopped (its features in `win` and `tpl`).
    pending: [u8; K],
    active: Option<Active<J>>,
    batch: [Sample; R],
    kinds: [JointKind; J],
    /// The current frame, unwrapped, and a decoded SPRING template frame.
    frame: [Sample; J],
    tpl_frame: [Sample; J],
    springs: [Spring<M>; K],
    /// Events held for competitors, with the frame they are released at.
    held: heapless::Vec<(Event<'t>, u64), K>,
    /// The window of the last released event (start and end, microseconds).
    released: Option<(i64, i64)>,
    /// The queued evaluations (the oldest under way once `started`): a ring of [`BACKLOG`] hop
    /// boundaries, each with its frame's samples, the end points of its windows.
    ends: [(u64, [Sample; J]); BACKLOG],
    queue_head: u8,
    queue_len: u8,
    started: bool,
    stats: MatcherStats,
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
    const VALID: () = assert!(
        J >= 1 && J <= 256 && W >= 2 && P >= 2 && K >= 1,
        "matcher capacities out of range (1 to 256 joints; at least 2 frames, 2 key points, 1 template)"
    );

    /// An empty simplifier, repeated into the matcher's array without a temporary on the stack
    /// (a `from_fn` built it on the stack first: 12.8 kB of the firmware's construction peak).
    const FRESH: Incremental<P> = Incremental::new();

    /// A matcher over `templates` with `cfg`.
    ///
    /// # Errors
    /// [`StreamError::CapacityExceeded`] when the templates need more joints, templates, window
    /// frames (the longest template at the largest scale) or key points than the capacities;
    /// [`StreamError::BadConfig`] for a zero hop, no or bad scales, a template under 2 frames,
    /// a non-finite threshold, weight, lambda or epsilon, batch mode without a large enough
    /// raw ring, a refinement outside `(0, 1]` or outside incremental mode, a bad competition
    /// overlap, or SPRING with a template lacking SPRING frames or a finite non-negative
    /// SPRING threshold; `CapacityExceeded` with
    /// [`Capacity::SpringFrames`] when SPRING frames exceed `M`.
    pub fn new(templates: &'t T, cfg: MatcherConfig) -> Result<Self, StreamError> {
        #[allow(clippy::let_unit_value)]
        let () = Self::VALID;
        let joints = templates.joints();
        let count = templates.count();
        if joints == 0 || joints > J {
            return Err(StreamError::CapacityExceeded {
                what: Capacity::Joints,
                capacity: J,
            });
        }
        if count > K {
            return Err(StreamError::CapacityExceeded {
                what: Capacity::Templates,
                capacity: K,
            });
        }
        let scales = cfg.check()?;
        let (lambda, eps) = (templates.lambda(), templates.epsilon());
        if !(lambda.is_finite() && lambda >= 0.0) {
            return Err(ConfigError::Lambda.into());
        }
        if !(eps.is_finite() && eps >= 0.0) {
            return Err(ConfigError::Epsilon.into());
        }
        cfg.check_options()?;
        // Everything the templates give is computed into locals first and the matcher is built
        // last, in one expression, so that it is written where the caller keeps it: a matcher
        // built first and filled in would be a second copy on the stack (the firmware's
        // construction peak).
        let mut weights = [0.0; J];
        let mut grounds = [Ground {
            lambda,
            kind: JointKind::Angle,
        }; J];
        let mut kinds = [JointKind::Angle; J];
        for j in 0..joints {
            let w = templates.weight(j);
            if !(w.is_finite() && w >= 0.0) {
                return Err(ConfigError::Weight { joint: j }.into());
            }
            weights[j] = w;
            grounds[j].kind = templates.kind(j);
            kinds[j] = templates.kind(j);
        }
        let mut springs = [Spring::default(); K];
        let mut tpl = [[Feature::default(); P]; J];
        let mut tpl_len = [0; J];
        let mut tpl_centroids = [[Centroid::default(); J]; K];
        let mut tpl_motion = [0.0; K];
        let max_scale = scales.iter().fold(0.0f32, |a, &s| a.max(s));
        for k in 0..count {
            let frames = templates.frames(k);
            let th = templates.threshold(k);
            if frames < 2 {
                return Err(ConfigError::TemplateFrames { template: k }.into());
            }
            if !th.is_finite() {
                return Err(ConfigError::Threshold { template: k }.into());
            }
            if cfg.metric == Metric::Spring {
                let th = templates.spring_threshold(k);
                if !(th.is_finite() && th >= 0.0) {
                    return Err(ConfigError::SpringThreshold { template: k }.into());
                }
                springs[k] = match Spring::new(templates.spring_frames(k), th) {
                    Ok(s) => s,
                    Err(crate::error::SpringError::CapacityExceeded { capacity }) => {
                        return Err(StreamError::CapacityExceeded {
                            what: Capacity::SpringFrames,
                            capacity,
                        })
                    }
                    Err(_) => return Err(ConfigError::SpringFrames { template: k }.into()),
                };
                continue;
            }
            // With a budget, windows are built until they end [`BACKLOG`] hops ago: the rings
            // hold that much more.
            let lag = if cfg.budget.is_some() {
                max_lag(cfg.hop)
            } else {
                0
            };
            let longest = window_frames(frames, max_scale) + lag;
            if longest > W as u64 {
                return Err(StreamError::CapacityExceeded {
                    what: Capacity::Frames,
                    capacity: W,
                });
            }
            if cfg.mode == FeatureMode::Batch && longest > R as u64 {
                return Err(ConfigError::RawRing {
                    needed: longest,
                    capacity: R,
                }
                .into());
            }
            decode(templates, k, &mut tpl[..joints], &mut tpl_len[..joints])?;
            for j in 0..joints {
                tpl_centroids[k][j] = Centroid::with_circle(&tpl[j][..tpl_len[j]], &grounds[j]);
            }
            tpl_motion[k] = motion(&tpl[..joints], &tpl_len[..joints], &weights[..joints]);
        }
        let mut order = [[0u8; J]; K];
        for (k, o) in order[..count].iter_mut().enumerate() {
            joint_order(
                &tpl_centroids[..count],
                k,
                &weights[..joints],
                &mut o[..joints],
            );
        }
        Ok(Matcher {
            templates,
            cfg,
            joints,
            weights,
            grounds,
            eps2: eps * eps,
            unwrap: [[AngleUnwrapper::new(); 3]; J],
            simp: [Self::FRESH; J],
            times: [Instant::ZERO; W],
            raw: [[[0.0; 3]; J]; R],
            next: 0,
            tracks: [IDLE; K],
            solver: EmdSolver::new(),
            win: [[Feature::default(); P]; J],
            win_len: [0; J],
            tpl,
            tpl_len,
            win_at: None,
            win_centroids: [Centroid::default(); J],
            win_motion: 0.0,
            tpl_motion,
            tpl_centroids,
            order,
            best: [(f32::INFINITY, NO_WINDOW); K],
            pending: [0; K],
            active: None,
            batch: [[0.0; 3]; R],
            kinds,
            frame: [[0.0; 3]; J],
            tpl_frame: [[0.0; 3]; J],
            springs,
            held: heapless::Vec::new(),
            released: None,
            ends: [(0, [[0.0; 3]; J]); BACKLOG],
            queue_head: 0,
            queue_len: 0,
            started: false,
            stats: MatcherStats::default(),
        })
    }

    /// Counters since the matcher was made.
    pub fn stats(&self) -> MatcherStats {
        self.stats
    }

    /// The configuration.
    pub fn config(&self) -> &MatcherConfig {
        &self.cfg
    }

    /// Decode template `k` into the template scratch.
    fn load_template(&mut self, k: usize) -> Result<(), StreamError> {
        let n = self.joints;
        decode(
            self.templates,
            k,
            &mut self.tpl[..n],
            &mut self.tpl_len[..n],
        )
    }

    /// Feed one frame: its capture time and one sample per joint (angles raw, in degrees: the
    /// matcher unwraps them). Returns the events this frame decided.
    ///
    /// # Errors
    /// [`StreamError::JointCountMismatch`], [`StreamError::NonFinite`] and
    /// [`StreamError::TimeWentBack`] reject the frame (the state is unchanged: skip it and go
    /// on); errors of an evaluation ([`StreamError::CapacityExceeded`] when a window needs more
    /// key points than `P`, [`StreamError::Distance`]) come after the frame was taken in.
    pub fn feed(
        &mut self,
        time: Instant,
        joints: &[Sample],
    ) -> Result<heapless::Vec<Event<'t>, K>, StreamError> {
        if joints.len() != self.joints {
            return Err(StreamError::JointCountMismatch {
                expected: self.joints,
                found: joints.len(),
            });
        }
        if let Some(joint) = joints.iter().position(|s| !s.iter().all(|v| v.is_finite())) {
            return Err(StreamError::NonFinite { joint });
        }
        if self.next > 0 && time < self.times[((self.next - 1) % W as u64) as usize] {
            return Err(StreamError::TimeWentBack);
        }
        let frame = self.next;
        self.next += 1;
        self.stats.frames += 1;
        self.times[(frame % W as u64) as usize] = time;
        // The simplifiers' squared tolerance: refined features simplify at a fraction of it.
        let eps2 = match self.cfg.refine {
            Some(f) => self.eps2 * (f * f),
            None => self.eps2,
        };
        for (j, s) in joints.iter().enumerate() {
            let mut p = *s;
            if self.grounds[j].kind == JointKind::Angle {
                for (v, u) in p.iter_mut().zip(&mut self.unwrap[j]) {
                    *v = u.next(*v);
                }
            }
            self.frame[j] = p;
            if self.cfg.metric == Metric::Spring {
                continue;
            }
            self.simp[j].push(frame, p, eps2);
            if R > 0 {
                self.raw[(frame % R as u64) as usize][j] = p;
            }
        }
        let mut found: heapless::Vec<Event<'t>, K> = heapless::Vec::new();
        if self.cfg.metric == Metric::Spring {
            for k in 0..self.templates.count() {
                if let Some(e) = self.spring_step(k, frame, time)? {
                    // At most one event per template per frame, and at most K templates.
                    let _ = found.push(e);
                }
            }
        } else {
            if frame % u64::from(self.cfg.hop) == 0 {
                self.enqueue(frame);
            }
            let mut left = self.cfg.budget.unwrap_or(u32::MAX);
            self.evaluate(frame, time, &mut left, true, &mut found)?;
        }
        Ok(self.compete(found, frame, false))
    }

    /// Queue the evaluation of the windows ending at hop boundary `frame`, with the frame's
    /// samples (the windows' end points, [`Incremental::window_to`]); counted and dropped when
    /// [`BACKLOG`] evaluations are waiting already.
    fn enqueue(&mut self, frame: u64) {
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
    /// (at the end of the stream every queued one is finished).
    fn evaluate(
        &mut self,
        frame: u64,
        time: Instant,
        left: &mut u32,
        live: bool,
        found: &mut heapless::Vec<Event<'t>, K>,
    ) -> Result<(), StreamError> {
        let count = self.templates.count();
        loop {
            if self.started && frame - self.queued_end() > max_lag(self.cfg.hop) {
                // Too late: the rest of this evaluation is dropped, its templates not decided
                // yet keep their curves without this sample.
                self.pending = [0; K];
                self.active = None;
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
            if let Err(e) = self.distances(end, left) {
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

    /// The frame the oldest queued evaluation's windows end at.
    fn queued_end(&self) -> u64 {
        self.ends[usize::from(self.queue_head)].0
    }

    /// Drop the oldest queued evaluation.
    fn pop(&mut self) {
        if self.queue_len > 0 {
            self.queue_head = ((usize::from(self.queue_head) + 1) % BACKLOG) as u8;
            self.queue_len -= 1;
        }
        self.started = false;
    }

    /// End of stream: decide what is pending (evaluations a budget left queued, SPRING
    /// candidates, held events) and release it, at the last frame's time. Call it until it
    /// gives no event: each call finishes queued evaluations, without a budget, until one
    /// decides an event (an evaluation error loses that evaluation, as in [`Matcher::feed`]).
    pub fn flush(&mut self) -> heapless::Vec<Event<'t>, K> {
        let mut found: heapless::Vec<Event<'t>, K> = heapless::Vec::new();
        if self.next > 0 && self.cfg.metric == Metric::Emd {
            let last = self.next - 1;
            let time = self.time_of(last);
            while self.queue_len > 0 && found.is_empty() {
                let mut unlimited = u32::MAX;
                let _ = self.evaluate(last, time, &mut unlimited, false, &mut found);
            }
        }
        if self.next > 0 && self.cfg.metric == Metric::Spring {
            let last = self.next - 1;
            let time = self.time_of(last);
            for k in 0..self.templates.count() {
                if let Some(m) = self.springs[k].finish() {
                    if last >= self.tracks[k].quiet_until {
                        let _ = found.push(self.spring_event(k, m, time));
                    }
                }
            }
        }
        self.compete(found, self.next, true)
    }

    /// The time of `frame`, or of the oldest frame the ring still holds.
    fn time_of(&self, frame: u64) -> Instant {
        let oldest = self.next.saturating_sub(W as u64);
        self.times[(frame.max(oldest) % W as u64) as usize]
    }

    /// One SPRING step of template `k` on the current frame.
    fn spring_step(
        &mut self,
        k: usize,
        frame: u64,
        time: Instant,
    ) -> Result<Option<Event<'t>>, StreamError> {
        let templates = self.templates;
        let n = self.joints;
        let metric = FrameMetric::new(&self.weights[..n], &self.kinds[..n]);
        let (cur, buf) = (&self.frame, &mut self.tpl_frame);
        let step = self.springs[k].step(|i| {
            for (j, b) in buf[..n].iter_mut().enumerate() {
                match templates.spring_sample(k, i, j) {
                    Some(y) => *b = y,
                    None => return f32::NAN,
                }
            }
            metric.frame_distance(&cur[..n], &buf[..n])
        });
        let Some(m) = step.map_err(StreamError::Spring)? else {
            return Ok(None);
        };
        if frame < self.tracks[k].quiet_until {
            return Ok(None);
        }
        if let Some(r) = self.cfg.refractory {
            self.tracks[k].quiet_until = frame + u64::from(r) + 1;
        }
        Ok(Some(self.spring_event(k, m, time)))
    }

    fn spring_event(
        &mut self,
        k: usize,
        m: crate::spring::SpringMatch,
        time: Instant,
    ) -> Event<'t> {
        let templates = self.templates;
        let th = templates.spring_threshold(k);
        self.stats.events += 1;
        Event {
            template: k,
            label: templates.label(k),
            distance: m.distance,
            ratio: if th > 0.0 { m.distance / th } else { 0.0 },
            scale: (m.end - m.start + 1) as f32 / templates.spring_frames(k).max(1) as f32,
            window_start: self.time_of(m.start),
            window_end: self.time_of(m.end),
            decided_at: time,
        }
    }

    /// Competition: hold `found` events, release those whose hold ended (all with `flush`).
    fn compete(
        &mut self,
        found: heapless::Vec<Event<'t>, K>,
        frame: u64,
        flush: bool,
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
                continue;
            }
            let rivals = |h: &(Event<'t>, u64)| {
                overlaps(
                    (h.0.window_start.micros(), h.0.window_end.micros()),
                    win,
                    c.overlap,
                )
            };
            if self.held.iter().any(|h| rivals(h) && h.0.ratio <= e.ratio) {
                self.stats.suppressed += 1;
                continue;
            }
            let before = self.held.len();
            self.held.retain(|h| !rivals(h));
            self.stats.suppressed += (before - self.held.len()) as u64;
            if self.held.is_full() {
                // As many pending events as templates: release the oldest early.
                if out.is_full() {
                    // K events held and K released in one frame: nowhere to put this one.
                    self.stats.suppressed += 1;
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
    fn release(&mut self, e: Event<'t>, out: &mut heapless::Vec<Event<'t>, K>) {
        self.released = Some((e.window_start.micros(), e.window_end.micros()));
        let _ = out.push(e);
    }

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
    /// ([`Self::emd_step`]); a step that rules the template out skips the rest.
    fn distances(&mut self, end: u64, left: &mut u32) -> Result<(), StreamError> {
        let templates = self.templates;
        let count = templates.count();
        // First the window the budget stopped last frame.
        if !self.advance(left)? {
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
                if self.centroid_bounds(k, bound, &mut lower, left) > bound {
                    self.stats.abandoned += 1;
                    continue;
                }
                self.load_template(k)?;
                *left = left.saturating_sub(
                    TEMPLATE_WORK * self.tpl_len[..self.joints].iter().sum::<usize>() as u32,
                );
                if self.time_bounds(k, bound, &mut lower) > bound {
                    self.stats.abandoned += 1;
                    continue;
                }
                let window = Window {
                    start: self.time_of(start),
                    end: self.time_of(end),
                    scale: s,
                };
                if !self.emd_step(k, window, bound, lower, left)? {
                    return Ok(());
                }
            }
        }
        Ok(())
    }

    /// The motion gate of template `k` (gate `g`) on window `[start, end]`: whether the
    /// window's motion is within a factor `g` of the template's. The window's motion is
    /// computed once per start (`scan`), from the simplifiers' polylines without building its
    /// features, or from its own features in batch and refined modes.
    fn passes_gate(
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

    /// The plain centroids of the window in `win`, per joint, into `win_centroids`.
    fn window_centroids(&mut self, left: &mut u32) {
        let n = self.joints;
        for j in 0..n {
            self.win_centroids[j] = Centroid::of(&self.win[j][..self.win_len[j]], &self.grounds[j]);
        }
        *left = left.saturating_sub(CENTROID_WORK * self.win_len[..n].iter().sum::<usize>() as u32);
    }

    /// The first lower bounds of template `k`'s distance to the window, before the template is
    /// decoded: per joint the centroids' bound into `lower`, summed with the weights in the
    /// template's joint order until the sum passes `bound`; returns the sum. The terms are not
    /// negative (weights are checked), so a partial sum over the bound decides as the whole
    /// sum would: the rest is not computed.
    fn centroid_bounds(
        &mut self,
        k: usize,
        bound: f32,
        lower: &mut [f32; J],
        left: &mut u32,
    ) -> f32 {
        let n = self.joints;
        let mut lb = 0.0f32;
        for &j in &self.order[k][..n] {
            if lb > bound {
                break;
            }
            let j = usize::from(j);
            let tc = &self.tpl_centroids[k][j];
            let l = &mut lower[j];
            *l = match self.win_centroids[j].bound(tc) {
                Some(d) => d,
                // A pair that may be half a turn apart: the window on circles too.
                None => {
                    let set = &self.win[j][..self.win_len[j]];
                    self.win_centroids[j].add_circle(set, &self.grounds[j]);
                    *left = left.saturating_sub(CENTROID_WORK * set.len() as u32);
                    self.win_centroids[j].bound(tc).unwrap_or(0.0)
                }
            };
            lb += self.weights[j] * *l;
        }
        lb
    }

    /// The second lower bounds, once template `k` is decoded: time alone (the ground distance
    /// is at least lambda |dt|), with the channels' centroid distance where it applies; each
    /// joint's `lower` raised to the largest bound, summed as in [`Self::centroid_bounds`].
    /// It prunes most of what the centroids let through, for a merge of two sorted lists per
    /// joint.
    fn time_bounds(&self, k: usize, bound: f32, lower: &mut [f32; J]) -> f32 {
        let n = self.joints;
        let mut lb = 0.0f32;
        for &j in &self.order[k][..n] {
            if lb > bound {
                break;
            }
            let j = usize::from(j);
            let l = &mut lower[j];
            let t = time_bound(
                &self.win[j][..self.win_len[j]],
                &self.tpl[j][..self.tpl_len[j]],
                self.grounds[j].lambda,
            );
            // With the channels' centroid distance (Minkowski): at least both bounds.
            let both = self.win_centroids[j]
                .bound_with_time(&self.tpl_centroids[k][j], t)
                .unwrap_or(t);
            *l = crate::float::max(*l, crate::float::max(t, both));
            lb += self.weights[j] * *l;
        }
        lb
    }

    /// The EMD step of template `k` on `window`: the joint sum of EMDs abandoning over `bound`
    /// with the joints' `lower` bounds, started and stepped while the frame's work lasts.
    /// `false` when the budget stopped it (it is then `active`, to resume next frame).
    fn emd_step(
        &mut self,
        k: usize,
        window: Window,
        bound: f32,
        lower: [f32; J],
        left: &mut u32,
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
                self.settle(k, d, window);
                Ok(true)
            }
            Ok(sum) => {
                self.active = Some(Active {
                    k,
                    window,
                    sum,
                    lower,
                });
                self.advance(left)
            }
        }
    }

    /// The features of window `[start, frame]` into `win`, unless they are there already
    /// (`win_at`); their work is taken off `left`. `true` when they were built.
    fn build_window(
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

    /// Step the active joint sum while the frame's work lasts (`left`, taken off as it is
    /// done): `true` when it finished (or there was none), `false` when the budget stopped it.
    fn advance(&mut self, left: &mut u32) -> Result<bool, StreamError> {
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
                self.settle(a.k, d, a.window);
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
    fn settle(&mut self, k: usize, d: Distance, window: Window) {
        match d {
            Distance::Exact(d) if d < self.best[k].0 => self.best[k] = (d, window),
            Distance::Exact(_) => {}
            Distance::Abandoned { .. } => self.stats.abandoned += 1,
        }
    }

    /// Template `k`'s distance curve after the evaluation of the windows ending at `end`: an
    /// event if it just had a minimum below the threshold, decided at `time`.
    fn decide(&mut self, k: usize, end: u64, time: Instant) -> Option<Event<'t>> {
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

    /// Window features of every joint for `[start, end]` (`end` the queued evaluation's) into the
    /// window scratch; returns the refinement's work ([`MatcherConfig::refine`], else 0).
    fn window_features(&mut self, start: u64, end: u64) -> Result<u32, StreamError> {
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

/// The motion of a feature set per joint: `sum_j weights[j]` times the length of the polyline
/// through joint j's key points (in the data's units: degrees along unwrapped angles, metres
/// for positions). The motion gate ([`MatcherConfig::motion_gate`]) compares a window's with a
/// template's. Non-finite steps count 0.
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

/// Decode template `k`'s features, joint by joint, into `out` and their counts into `lens`.
fn decode<T: Templates, const P: usize>(
    templates: &T,
    k: usize,
    out: &mut [[Feature; P]],
    lens: &mut [usize],
) -> Result<(), StreamError> {
    for (j, (set, len)) in out.iter_mut().zip(lens.iter_mut()).enumerate() {
        *len = templates.features(k, j, set)?;
    }
    Ok(())
}

/// Template `k`'s joints into `order` (one slot a joint, at most 256), from the one where it is
/// farthest from the other templates to the nearest: `weights[j]` times the sum over the other
/// templates of their joint-`j` centroid bounds. A window unlike template `k` is most likely
/// unlike it where templates differ, so a bound sum in this order passes the bound after fewer
/// joints. Equal scores keep the joints' order; with one template the order is the joints'.
fn joint_order<const J: usize>(
    centroids: &[[Centroid; J]],
    k: usize,
    weights: &[f32],
    order: &mut [u8],
) {
    let mut score = [0.0f32; J];
    for (j, s) in score[..order.len()].iter_mut().enumerate() {
        let total: f32 = centroids
            .iter()
            .enumerate()
            .filter(|&(o, _)| o != k)
            .map(|(_, c)| centroids[k][j].bound(&c[j]).unwrap_or(0.0))
            .sum();
        let v = weights[j] * total;
        *s = if v.is_finite() { v } else { 0.0 };
    }
    for (i, o) in order.iter_mut().enumerate() {
        *o = i as u8;
    }
    // Insertion sort, stable: at most 256 joints, once per matcher.
    for i in 1..order.len() {
        let mut p = i;
        while p > 0 && score[usize::from(order[p - 1])] < score[usize::from(order[p])] {
            order.swap(p - 1, p);
            p -= 1;
        }
    }
}

/// Whether windows `a` and `b` (start, end) intersect by at least `share` of the shorter one.
fn overlaps(a: (i64, i64), b: (i64, i64), share: f32) -> bool {
    let inter = a.1.min(b.1) - a.0.max(b.0);
    if inter < 0 {
        return false;
    }
    let shorter = (a.1 - a.0).min(b.1 - b.0).max(1);
    inter as f64 >= f64::from(share) * shorter as f64
}

/// The most frames an evaluation may finish after the frame its windows end at, with a
/// budget: [`BACKLOG`] hops (the span of the queue). The rings of times and samples hold the
/// longest window plus this.
pub fn max_lag(hop: u32) -> u64 {
    BACKLOG as u64 * u64::from(hop)
}

/// Frames of the window for a template of `frames` frames at scale `s`: `round(s (frames - 1)) + 1`,
/// at least 2.
pub fn window_frames(frames: u32, s: f32) -> u64 {
    let span = crate::float::max(libm::roundf(s * (frames.saturating_sub(1)) as f32), 1.0);
    span as u64 + 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    #[test]
    fn joints_are_ordered_by_how_far_the_template_is_from_the_others() {
        let g = Ground {
            lambda: 1.0,
            kind: JointKind::Linear,
        };
        let at = |x: f32| Centroid::of(&[Feature::new([x, 0.0, 0.0], 0.5, 1.0)], &g);
        // Template 0 differs from the others by 1 on joint 0, 5 on joint 1, 0 on joint 2 and
        // 3 on joint 3 (times a weight of 2: 6).
        let c = [
            [at(0.0), at(0.0), at(0.0), at(0.0)],
            [at(1.0), at(5.0), at(0.0), at(3.0)],
            [at(-1.0), at(-5.0), at(0.0), at(-3.0)],
        ];
        let w = [1.0, 1.0, 1.0, 2.0];
        let mut order = [0u8; 4];
        joint_order(&c, 0, &w, &mut order);
        assert_eq!(order, [3, 1, 0, 2]);
        // One template: the joints' own order.
        joint_order(&c[..1], 0, &w, &mut order);
        assert_eq!(order, [0, 1, 2, 3]);
        // Scores that are not finite count 0, and ties keep the joints' order.
        let w = [f32::INFINITY, 0.0, 0.0, 1.0];
        joint_order(&c, 0, &w, &mut order);
        assert_eq!(order, [3, 0, 1, 2]);
    }

    /// Templates cut from a synthetic stream, held in memory.
    struct Owned {
        kinds: Vec<JointKind>,
        labels: Vec<&'static str>,
        thresholds: Vec<f32>,
        frames: Vec<u32>,
        features: Vec<Vec<Vec<Feature>>>,
        /// Per template, frame-major raw frames and a SPRING threshold.
        spring: Vec<Vec<Sample>>,
        spring_thresholds: Vec<f32>,
    }

    impl Templates for Owned {
        fn joints(&self) -> usize {
            self.kinds.len()
        }
        fn kind(&self, j: usize) -> JointKind {
            self.kinds[j]
        }
        fn weight(&self, _: usize) -> f32 {
            1.0
        }
        fn lambda(&self) -> f32 {
            128.0
        }
        fn epsilon(&self) -> f32 {
            2.0
        }
        fn count(&self) -> usize {
            self.labels.len()
        }
        fn label(&self, k: usize) -> &str {
            self.labels[k]
        }
        fn threshold(&self, k: usize) -> f32 {
            self.thresholds[k]
        }
        fn frames(&self, k: usize) -> u32 {
            self.frames[k]
        }
        fn features(&self, k: usize, j: usize, out: &mut [Feature]) -> Result<usize, StreamError> {
            let f = &self.features[k][j];
            let cap = out.len();
            out.get_mut(..f.len())
                .ok_or(StreamError::CapacityExceeded {
                    what: Capacity::KeyPoints,
                    capacity: cap,
                })?
                .copy_from_slice(f);
            Ok(f.len())
        }
        fn spring_frames(&self, k: usize) -> usize {
            self.spring[k].len() / self.kinds.len()
        }
        fn spring_sample(&self, k: usize, frame: usize, joint: usize) -> Option<Sample> {
            self.spring[k]
                .get(frame * self.kinds.len() + joint)
                .copied()
        }
        fn spring_threshold(&self, k: usize) -> f32 {
            self.spring_thresholds[k]
        }
    }

    /// A gesture: a bump on joint 0 and a wave on joint 1, 40 frames; rest elsewhere.
    fn gesture(i: usize) -> [Sample; 2] {
        let t = i as f32 / 39.0;
        let bump = 60.0 * libm::sinf(core::f32::consts::PI * t);
        [
            [bump, 0.0, 0.0],
            [0.0, 30.0 * libm::sinf(2.0 * core::f32::consts::PI * t), 0.0],
        ]
    }

    fn rest() -> [Sample; 2] {
        [[0.0; 3], [0.0; 3]]
    }

    fn templates() -> Owned {
        let frames: Vec<[Sample; 2]> = (0..40).map(gesture).collect();
        let mut features = Vec::new();
        for j in 0..2 {
            let s: Vec<Sample> = frames.iter().map(|f| f[j]).collect();
            let mut out = [Feature::default(); 64];
            let n = simplify(&s, 2.0, &mut out).unwrap();
            features.push(out[..n].to_vec());
        }
        Owned {
            kinds: std::vec![JointKind::Angle, JointKind::Linear],
            labels: std::vec!["bump"],
            thresholds: std::vec![25.0],
            frames: std::vec![40],
            features: std::vec![features],
            spring: std::vec![frames.iter().flatten().copied().collect()],
            spring_thresholds: std::vec![300.0],
        }
    }

    /// The stream of [`run`]: rest, the gesture at frame 100, rest, the gesture slower (50
    /// frames) at 250, rest.
    fn stream() -> Vec<[Sample; 2]> {
        let mut stream: Vec<[Sample; 2]> = (0..100).map(|_| rest()).collect();
        stream.extend((0..40).map(gesture));
        stream.extend((0..110).map(|_| rest()));
        stream.extend((0..50).map(|i| gesture(i * 39 / 49)));
        stream.extend((0..100).map(|_| rest()));
        stream
    }

    /// Events (label, window end frame, ratio) of a stream through a matcher of `cfg`.
    fn events_of(t: &Owned, cfg: MatcherConfig) -> Vec<(String, u64, f32)> {
        events_in(t, cfg, &stream())
    }

    /// Events (label, window end frame, ratio) of `frames` through a matcher of `cfg`.
    fn events_in(t: &Owned, cfg: MatcherConfig, frames: &[[Sample; 2]]) -> Vec<(String, u64, f32)> {
        let mut m = Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(t, cfg).unwrap();
        let mut out = Vec::new();
        let frame_of = |e: &Event<'_>| (e.window_end.micros() / 10_000) as u64;
        for (i, f) in frames.iter().enumerate() {
            for e in m.feed(Instant::from_millis(i as i64 * 10), f).unwrap() {
                assert!(e.window_start <= e.window_end && e.window_end <= e.decided_at);
                out.push((e.label.to_string(), frame_of(&e), e.ratio));
            }
        }
        for e in m.flush() {
            out.push((e.label.to_string(), frame_of(&e), e.ratio));
        }
        out
    }

    #[test]
    fn spring_fires_once_per_gesture_with_its_subsequence() {
        let t = templates();
        let cfg = MatcherConfig {
            metric: Metric::Spring,
            ..MatcherConfig::default()
        };
        let ev = events_of(&t, cfg);
        assert_eq!(ev.len(), 2, "{ev:?}");
        assert!((129..=141).contains(&ev[0].1), "{ev:?}");
        assert!((289..=301).contains(&ev[1].1), "{ev:?}");
        assert!(ev.iter().all(|e| e.2 < 1.0));
    }

    #[test]
    fn spring_needs_frames_and_capacity() {
        let mut t = templates();
        let cfg = MatcherConfig {
            metric: Metric::Spring,
            ..MatcherConfig::default()
        };
        assert!(matches!(
            Matcher::<'_, Owned, 2, 128, 64, 2, 0, 16>::new(&t, cfg),
            Err(StreamError::CapacityExceeded {
                what: Capacity::SpringFrames,
                capacity: 16
            })
        ));
        t.spring_thresholds[0] = f32::NAN;
        assert!(matches!(
            Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(&t, cfg),
            Err(StreamError::BadConfig(ConfigError::SpringThreshold {
                template: 0
            }))
        ));
    }

    #[test]
    fn competition_keeps_the_smaller_ratio() {
        let mut t = templates();
        // A twin of the template with a looser threshold: the same distances, smaller ratios.
        t.labels.push("twin");
        t.thresholds.push(30.0);
        t.frames.push(40);
        t.features.push(t.features[0].clone());
        t.spring.push(t.spring[0].clone());
        t.spring_thresholds.push(400.0);
        for metric in [Metric::Emd, Metric::Spring] {
            let base = MatcherConfig {
                metric,
                hop: 2,
                ..MatcherConfig::default()
            };
            let all = events_of(&t, base);
            assert_eq!(all.len(), 4, "{metric:?} {all:?}");
            let cfg = MatcherConfig {
                compete: Some(Competition::default()),
                ..base
            };
            let won = events_of(&t, cfg);
            assert_eq!(won.len(), 2, "{metric:?} {won:?}");
            assert!(won.iter().all(|e| e.0 == "twin"), "{metric:?} {won:?}");
        }
    }

    fn run(mode: FeatureMode) -> Vec<(u64, f32)> {
        run_with(mode, None)
    }

    fn run_with(mode: FeatureMode, refine: Option<f32>) -> Vec<(u64, f32)> {
        let t = templates();
        let cfg = MatcherConfig {
            mode,
            hop: 2,
            refine,
            ..MatcherConfig::default()
        };
        let mut m = Matcher::<'_, Owned, 2, 128, 64, 2, 128>::new(&t, cfg).unwrap();
        let mut events = Vec::new();
        // Rest, the gesture at frame 100, rest, the gesture slower (50 frames) at 250, rest.
        let mut stream: Vec<[Sample; 2]> = (0..100).map(|_| rest()).collect();
        stream.extend((0..40).map(gesture));
        stream.extend((0..110).map(|_| rest()));
        stream.extend((0..50).map(|i| gesture(i * 39 / 49)));
        stream.extend((0..100).map(|_| rest()));
        for (i, f) in stream.iter().enumerate() {
            for e in m.feed(Instant::from_millis(i as i64 * 10), f).unwrap() {
                assert!(
                    e.ratio < 1.0 && e.window_start <= e.window_end && e.window_end <= e.decided_at
                );
                events.push(((e.window_end.micros() / 10_000) as u64, e.distance));
            }
        }
        events
    }

    #[test]
    fn fires_once_per_gesture_at_its_end() {
        let ev = run(FeatureMode::Incremental);
        assert_eq!(ev.len(), 2, "{ev:?}");
        // The gestures end at frames 139 and 299; their last frames are near rest, so the best
        // window may end a few frames early.
        assert!((129..=145).contains(&ev[0].0), "{ev:?}");
        assert!((289..=305).contains(&ev[1].0), "{ev:?}");
    }

    #[test]
    fn a_turn_away_the_same_gestures_fire() {
        // The angle joint a full turn up: every window's plain centroid is 360 degrees from the
        // template's, so the bounds go through the circles, and the distances are the same.
        let t = templates();
        let turned: Vec<[Sample; 2]> = stream()
            .iter()
            .map(|f| [[f[0][0] + 360.0, f[0][1] - 360.0, f[0][2]], f[1]])
            .collect();
        let cfg = MatcherConfig::default();
        let (plain, away) = (events_of(&t, cfg), events_in(&t, cfg, &turned));
        assert_eq!(plain.len(), 2, "{plain:?}");
        assert_eq!(plain.len(), away.len(), "{plain:?} {away:?}");
        for (a, b) in plain.iter().zip(&away) {
            assert_eq!((&a.0, a.1), (&b.0, b.1), "{plain:?} {away:?}");
            assert!((a.2 - b.2).abs() < 1e-3, "{plain:?} {away:?}");
        }
    }

    #[test]
    fn the_motion_gate_skips_rest_and_keeps_the_gestures() {
        let t = templates();
        let open = events_of(&t, MatcherConfig::default());
        let gated_cfg = MatcherConfig {
            motion_gate: Some(2.0),
            ..MatcherConfig::default()
        };
        let gated = events_of(&t, gated_cfg);
        // The same two gestures fire, at the same windows and distances.
        assert_eq!(open, gated);
        let mut m = Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(&t, gated_cfg).unwrap();
        for (i, f) in stream().iter().enumerate() {
            m.feed(Instant::from_millis(i as i64 * 10), f).unwrap();
        }
        // Windows of pure rest move nothing: none of them is compared.
        let st = m.stats();
        assert!(st.gated > st.windows / 3, "{st:?}");
        // The template's motion: the bump's path on joint 0 plus the wave's on joint 1.
        let f0 = &t.features[0];
        let mut sets = [[Feature::default(); 64]; 2];
        let mut lens = [0usize; 2];
        for j in 0..2 {
            sets[j][..f0[j].len()].copy_from_slice(&f0[j]);
            lens[j] = f0[j].len();
        }
        let mv = motion(&sets, &lens, &[1.0, 1.0]);
        assert!((230.0..250.0).contains(&mv), "{mv}");
        assert_eq!(motion(&sets, &lens, &[0.0, 0.0]), 0.0);
        for bad in [0.5, f32::NAN, f32::INFINITY] {
            let cfg = MatcherConfig {
                motion_gate: Some(bad),
                ..MatcherConfig::default()
            };
            assert!(matches!(
                Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(&t, cfg),
                Err(StreamError::BadConfig(ConfigError::MotionGate))
            ));
        }
    }

    /// The most EMD work one frame did, the stats, and every event (with the frame that decided
    /// it), over the test stream.
    fn budgeted_run(t: &Owned, cfg: MatcherConfig) -> (u64, MatcherStats, Vec<(Event<'_>, u64)>) {
        let mut m = Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(t, cfg).unwrap();
        let (mut before, mut most) = (0, 0);
        let mut events = Vec::new();
        for (i, f) in stream().iter().enumerate() {
            for e in m.feed(Instant::from_millis(i as i64 * 10), f).unwrap() {
                events.push((e, i as u64));
            }
            let work = m.stats().emd_work;
            most = most.max(work - before);
            before = work;
        }
        let last = stream().len() as u64;
        events.extend(m.flush().into_iter().map(|e| (e, last)));
        (most, m.stats(), events)
    }

    #[test]
    fn a_budget_bounds_the_work_of_a_frame_and_only_delays_the_events() {
        let t = templates();
        for hop in [4u32, 8] {
            let open_cfg = MatcherConfig {
                hop,
                ..MatcherConfig::default()
            };
            let (open_most, open_stats, open) = budgeted_run(&t, open_cfg);
            assert!(!open.is_empty());
            assert_eq!(open_stats.budget_stops, 0);
            assert_eq!(open_stats.max_lag, 0);
            // A budget no frame reaches changes nothing.
            let loose = MatcherConfig {
                budget: Some(u32::MAX / 2),
                ..open_cfg
            };
            assert_eq!(open, budgeted_run(&t, loose).2);
            // The largest single step: an EMD's set-up at 64 points a side.
            let step = 3 * 64 * 64 + 2 * 64;
            // Budgets of a third and a half of the busiest unlimited frame.
            for budget in [open_most / 3, open_most / 2] {
                let budget = budget as u32;
                let cfg = MatcherConfig {
                    budget: Some(budget),
                    ..open_cfg
                };
                let (most, st, limited) = budgeted_run(&t, cfg);
                let at = format!("hop {hop}, budget {budget}: {st:?}");
                assert!(most <= u64::from(budget) + step, "{at}: {most}");
                assert!(most < open_most, "{at}: {most} against {open_most}");
                assert!(st.budget_stops > 0 && st.max_lag > 0, "{at}");
                assert_eq!(st.dropped_evaluations, 0, "{at}");
                // Every evaluation is made, on the same windows: the same events, bit for bit,
                // decided later (evaluations carried over frames queue the boundaries that
                // arrive meanwhile, with their samples).
                assert_eq!(limited.len(), open.len(), "{at}: {limited:?}");
                for ((a, fa), (b, fb)) in open.iter().zip(&limited) {
                    let decided = Event {
                        decided_at: a.decided_at,
                        ..*b
                    };
                    assert_eq!(*a, decided, "{at}");
                    assert!(fb >= fa && fb - fa <= st.max_lag, "{at}: {fa} {fb}");
                    assert!(b.decided_at >= a.decided_at);
                }
            }
        }
        let cfg = MatcherConfig {
            budget: Some(0),
            ..MatcherConfig::default()
        };
        assert!(matches!(
            Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(&t, cfg),
            Err(StreamError::BadConfig(ConfigError::Budget))
        ));
    }

    #[test]
    fn a_budget_too_small_for_the_stream_drops_whole_evaluations() {
        let t = templates();
        let cfg = MatcherConfig {
            budget: Some(1),
            ..MatcherConfig::default()
        };
        let (_, st, events) = budgeted_run(&t, cfg);
        assert!(st.dropped_evaluations > 0, "{st:?}");
        assert!(st.max_lag <= max_lag(1), "{st:?}");
        // The queue bounds how late a decision comes; whatever fires still is below its
        // threshold, on a window that ends before its decision.
        for (e, _) in &events {
            assert!(e.ratio < 1.0 && e.window_end <= e.decided_at, "{e:?}");
        }
    }

    #[test]
    fn batch_features_give_the_same_events() {
        let a = run(FeatureMode::Incremental);
        let b = run(FeatureMode::Batch);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!(x.0.abs_diff(y.0) <= 2, "{a:?} {b:?}");
        }
    }

    #[test]
    fn refined_features_come_nearer_batch_features() {
        let b = run(FeatureMode::Batch);
        let plain = run(FeatureMode::Incremental);
        let refined = run_with(FeatureMode::Incremental, Some(0.05));
        // On this stream the refined features are batch DP's, bit for bit; the plain ones not.
        assert_eq!(refined, b);
        assert_ne!(plain, b);
        let t = templates();
        for (mode, f, expected) in [
            (FeatureMode::Incremental, 0.0, ConfigError::Refine),
            (FeatureMode::Incremental, 1.5, ConfigError::Refine),
            (FeatureMode::Incremental, f32::NAN, ConfigError::Refine),
            (FeatureMode::Batch, 0.5, ConfigError::RefineMode),
        ] {
            let cfg = MatcherConfig {
                mode,
                refine: Some(f),
                ..MatcherConfig::default()
            };
            assert!(matches!(
                Matcher::<'_, Owned, 2, 128, 64, 2, 128>::new(&t, cfg),
                Err(StreamError::BadConfig(e)) if e == expected
            ));
        }
    }

    #[test]
    fn bad_frames_are_rejected_and_skipped() {
        let t = templates();
        let mut m = Matcher::<'_, Owned, 2, 128, 64, 2>::new(&t, MatcherConfig::default()).unwrap();
        assert_eq!(
            m.feed(Instant::ZERO, &[[0.0; 3]]).unwrap_err(),
            StreamError::JointCountMismatch {
                expected: 2,
                found: 1
            }
        );
        assert_eq!(
            m.feed(Instant::ZERO, &[[f32::NAN, 0.0, 0.0], [0.0; 3]])
                .unwrap_err(),
            StreamError::NonFinite { joint: 0 }
        );
        assert!(m.feed(Instant::from_millis(5), &rest()).is_ok());
        assert_eq!(
            m.feed(Instant::ZERO, &rest()).unwrap_err(),
            StreamError::TimeWentBack
        );
        assert_eq!(m.stats().frames, 1);
    }

    #[test]
    fn capacities_are_checked() {
        let t = templates();
        // 40 frames at scale 1.25 need 50 frames of ring.
        assert!(matches!(
            Matcher::<'_, Owned, 2, 32, 64, 2>::new(&t, MatcherConfig::default()),
            Err(StreamError::CapacityExceeded {
                what: Capacity::Frames,
                ..
            })
        ));
        assert!(matches!(
            Matcher::<'_, Owned, 1, 128, 64, 2>::new(&t, MatcherConfig::default()),
            Err(StreamError::CapacityExceeded {
                what: Capacity::Joints,
                ..
            })
        ));
        // With a budget the ring also holds the lag of max_lag(hop) frames (4 at hop 1).
        assert!(Matcher::<'_, Owned, 2, 50, 64, 2>::new(&t, MatcherConfig::default()).is_ok());
        let budgeted = MatcherConfig {
            budget: Some(100),
            ..MatcherConfig::default()
        };
        assert_eq!(max_lag(1), 4);
        assert!(matches!(
            Matcher::<'_, Owned, 2, 53, 64, 2>::new(&t, budgeted),
            Err(StreamError::CapacityExceeded {
                what: Capacity::Frames,
                capacity: 53
            })
        ));
        assert!(Matcher::<'_, Owned, 2, 54, 64, 2>::new(&t, budgeted).is_ok());
        let batch = MatcherConfig {
            mode: FeatureMode::Batch,
            ..MatcherConfig::default()
        };
        assert!(matches!(
            Matcher::<'_, Owned, 2, 128, 64, 2, 0>::new(&t, batch),
            Err(StreamError::BadConfig(ConfigError::RawRing {
                needed: 50,
                capacity: 0
            }))
        ));
    }
}
