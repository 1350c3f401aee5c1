//! The matcher's settings ([`MatcherConfig`], [`FeatureMode`], [`Metric`], [`Competition`])
//! and their own checks, each failure a named [`ConfigError`].
//!
//! Checks that need the templates (weights, thresholds, capacities) are made by
//! [`Matcher::new`](super::Matcher::new). Nothing allocates or panics.

use crate::error::ConfigError;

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
    ///
    /// [`motion`]: super::motion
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
    ///
    /// [`EmdSolver::work`]: crate::emd::EmdSolver::work
    /// [`BACKLOG`]: super::BACKLOG
    /// [`Incremental::window_to`]: crate::incremental::Incremental::window_to
    /// [`max_lag`]: super::max_lag
    /// [`MatcherStats::dropped_evaluations`]: super::MatcherStats::dropped_evaluations
    pub budget: Option<u32>,
    /// Refined incremental features, `0 < f <= 1`: the simplifiers keep their key points at `f`
    /// times the templates' epsilon, and each window's points are simplified again by
    /// Douglas-Peucker at epsilon ([`Incremental::refined_window_to`]), which keeps the vertices
    /// batch DP would keep if the window's points were its samples. The smaller `f`, the nearer the
    /// features are to batch DP over the raw window (as `f` goes to 0 the points are the samples),
    /// at the price of more key points (capacity `P`) and a DP a window and joint
    /// (docs/measurements.md). Every sample is within `(1 + f)` epsilon of the window's features.
    /// The motion gate then measures the refined features, as in batch mode. Only for
    /// [`FeatureMode::Incremental`]. `None`: the simplifiers' key points at epsilon.
    ///
    /// [`Incremental::refined_window_to`]: crate::incremental::Incremental::refined_window_to
    pub refine: Option<f32>,
}

impl MatcherConfig {
    /// The settings' own checks, in the order [`Matcher::new`] makes them; returns the scales
    /// in use.
    ///
    /// # Errors
    /// The [`ConfigError`] of the first setting out of range.
    pub(crate) fn check(&self) -> Result<&[f32], ConfigError> {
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
    pub(crate) fn check_options(&self) -> Result<(), ConfigError> {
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
    /// Hop 1, scales 0.8, 1 and 1.25 (docs/design.md), refractory half a template, incremental,
    /// EMD, no competition.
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
