//! The matcher itself ([`Matcher`]): its state, its construction from templates and settings
//! (every check, each failure named), and the frame intake ([`Matcher::feed`],
//! [`Matcher::flush`]) that unwraps angles, feeds the simplifiers and runs an evaluation or a
//! SPRING step.
//!
//! The steps themselves are in the sibling modules. All storage is inside the matcher, sized by
//! its const parameters; nothing allocates; no input panics: a bad frame is an error and is
//! ignored.

use crate::distance::Centroid;
use crate::emd::{EmdSolver, Ground};
use crate::error::{Capacity, ConfigError, StreamError};
use crate::incremental::Incremental;
use crate::motion::{AngleUnwrapper, Feature, Instant, JointKind, Sample};
use crate::spring::Spring;

use super::bounds::joint_order;
use super::budget::{max_lag, BACKLOG};
use super::config::{FeatureMode, MatcherConfig, Metric};
use super::evaluation::Active;
use super::event::{Event, Track, IDLE};
use super::observer::{NoObserver, Observer};
use super::templates::{decode, Templates};
use super::window::{motion, window_frames, Window, NO_WINDOW};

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

/// The streaming matcher. See the [module docs](super) for its parameters and costs.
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
    pub(super) templates: &'t T,
    pub(super) cfg: MatcherConfig,
    pub(super) joints: usize,
    pub(super) weights: [f32; J],
    pub(super) grounds: [Ground; J],
    pub(super) eps2: f32,
    pub(super) unwrap: [[AngleUnwrapper; 3]; J],
    pub(super) simp: [Incremental<P>; J],
    /// Timestamps of the last `W` frames, by frame number modulo `W`.
    pub(super) times: [Instant; W],
    /// Raw (unwrapped) samples of the last `R` frames, for batch mode.
    pub(super) raw: [[Sample; J]; R],
    /// Number of the next frame.
    pub(super) next: u64,
    pub(super) tracks: [Track; K],
    pub(super) solver: EmdSolver<P>,
    pub(super) win: [[Feature; P]; J],
    pub(super) win_len: [usize; J],
    pub(super) tpl: [[Feature; P]; J],
    pub(super) tpl_len: [usize; J],
    /// The window whose features are in `win` (its start frame and the frame it ends at), and
    /// its per-joint centroids (computed once a template passes the motion gate), so templates
    /// sharing a window length share its features.
    pub(super) win_at: Option<(u64, u64)>,
    /// The window's centroids, plain; a joint's circles are added when a template's bound needs
    /// them ([`Centroid::bound`], [`Centroid::add_circle`]).
    pub(super) win_centroids: [Centroid; J],
    /// The motion of the window in `win`, and of each template ([`motion`]).
    pub(super) win_motion: f32,
    pub(super) tpl_motion: [f32; K],
    /// Per template and joint, the centroid of its features (for the lower bounds), and the best
    /// distance and window of the current evaluation.
    pub(super) tpl_centroids: [[Centroid; J]; K],
    /// Per template, its joints in the order the bound sums visit them: those where it differs
    /// most from the other templates first ([`joint_order`]), so that a sum over the bound
    /// stops after fewer joints.
    pub(super) order: [[u8; J]; K],
    pub(super) best: [(f32, Window); K],
    /// Per template, the scales (bit i: scale i) the current evaluation has still to start, and
    /// the window whose joint sum the budget stopped (its features in `win` and `tpl`).
    pub(super) pending: [u8; K],
    pub(super) active: Option<Active<J>>,
    pub(super) batch: [Sample; R],
    pub(super) kinds: [JointKind; J],
    /// The current frame, unwrapped, and a decoded SPRING template frame.
    pub(super) frame: [Sample; J],
    pub(super) tpl_frame: [Sample; J],
    pub(super) springs: [Spring<M>; K],
    /// Events held for competitors, with the frame they are released at.
    pub(super) held: heapless::Vec<(Event<'t>, u64), K>,
    /// The window of the last released event (start and end, microseconds).
    pub(super) released: Option<(i64, i64)>,
    /// The queued evaluations (the oldest under way once `started`): a ring of [`BACKLOG`] hop
    /// boundaries, each with its frame's samples, the end points of its windows.
    pub(super) ends: [(u64, [Sample; J]); BACKLOG],
    pub(super) queue_head: u8,
    pub(super) queue_len: u8,
    pub(super) started: bool,
    pub(super) stats: MatcherStats,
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
    /// (a `from_fn` would build the array on the stack first, then copy it).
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
    pub(super) fn load_template(&mut self, k: usize) -> Result<(), StreamError> {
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
        self.feed_observed(time, joints, &mut NoObserver)
    }

    /// [`Matcher::feed`], telling `obs` every window evaluated, every event decided, removed
    /// by the competition and returned ([`Observer`]). The events and every later decision are
    /// the same as `feed`'s.
    ///
    /// # Errors
    /// As [`Matcher::feed`].
    pub fn feed_observed<O: Observer>(
        &mut self,
        time: Instant,
        joints: &[Sample],
        obs: &mut O,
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
            self.evaluate(frame, time, &mut left, true, &mut found, obs)?;
        }
        Ok(self.finish_frame(found, frame, false, obs))
    }

    /// Tell `obs` the events decided, run the competition on them and tell `obs` those
    /// returned.
    fn finish_frame<O: Observer>(
        &mut self,
        found: heapless::Vec<Event<'t>, K>,
        frame: u64,
        flush: bool,
        obs: &mut O,
    ) -> heapless::Vec<Event<'t>, K> {
        if O::LISTENS {
            for e in &found {
                obs.decided(e);
            }
        }
        let out = self.compete(found, frame, flush, obs);
        if O::LISTENS {
            for e in &out {
                obs.fired(e);
            }
        }
        out
    }

    /// End of stream: decide what is pending (evaluations a budget left queued, SPRING
    /// candidates, held events) and release it, at the last frame's time. Call it until it
    /// gives no event: each call finishes queued evaluations, without a budget, until one
    /// decides an event (an evaluation error loses that evaluation, as in [`Matcher::feed`]).
    pub fn flush(&mut self) -> heapless::Vec<Event<'t>, K> {
        self.flush_observed(&mut NoObserver)
    }

    /// [`Matcher::flush`], telling `obs` what it decides ([`Matcher::feed_observed`]).
    pub fn flush_observed<O: Observer>(&mut self, obs: &mut O) -> heapless::Vec<Event<'t>, K> {
        let mut found: heapless::Vec<Event<'t>, K> = heapless::Vec::new();
        if self.next > 0 && self.cfg.metric == Metric::Emd {
            let last = self.next - 1;
            let time = self.time_of(last);
            while self.queue_len > 0 && found.is_empty() {
                let mut unlimited = u32::MAX;
                let _ = self.evaluate(last, time, &mut unlimited, false, &mut found, obs);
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
        self.finish_frame(found, self.next, true, obs)
    }

    /// The time of `frame`, or of the oldest frame the ring still holds.
    pub(super) fn time_of(&self, frame: u64) -> Instant {
        let oldest = self.next.saturating_sub(W as u64);
        self.times[(frame.max(oldest) % W as u64) as usize]
    }
}
