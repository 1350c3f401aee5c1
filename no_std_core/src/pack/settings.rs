//! The matcher settings a pack records ([`Settings`]): those its thresholds were calibrated with,
//! their defaults (a version 1 pack's, and a record's that a version 2 pack omits) and their
//! conversion into the matcher's [`MatcherConfig`].
//!
//! The grammar of the settings section is `parse`'s, its writing `emit`'s. Nothing allocates or
//! panics.

use crate::matcher::{Competition, FeatureMode, MatcherConfig, MAX_SCALES};

/// Default hop: evaluate every 2nd frame.
pub const DEFAULT_HOP: u32 = 2;
/// Default time scales of the template durations (docs/design.md).
pub const DEFAULT_SCALES: [f32; 3] = [0.8, 1.0, 1.25];
/// Default seconds an event is held for competitors.
pub const DEFAULT_HOLD_SECONDS: f64 = 0.3;
/// Default share of the shorter window two events overlap by to compete.
pub const DEFAULT_OVERLAP: f32 = 1.0 / 3.0;
/// Default motion gate.
pub const DEFAULT_MOTION_GATE: f32 = 2.0;

/// The matcher settings of a pack, validated: what `templates build` calibrated the thresholds
/// with, and what a matcher over the pack runs with unless told otherwise.
///
/// ```
/// use morphmatch_core::pack::Settings;
/// let s = Settings::defaults(120.0);
/// assert_eq!((s.hop, s.scales(), s.hold), (2, &[0.8, 1.0, 1.25][..], 36));
/// let cfg = s.config();
/// assert_eq!(cfg.compete.map(|c| c.hold), Some(36));
/// assert_eq!(cfg.motion_gate, Some(2.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Evaluate every `hop` frames (at least 1).
    pub hop: u32,
    /// Time scales of the template durations; the first `scale_count` are used (each in (0, 4]).
    pub scales: [f32; MAX_SCALES],
    /// How many scales (1 to [`MAX_SCALES`]).
    pub scale_count: usize,
    /// Winner-take-all among overlapping events of different templates.
    pub compete: bool,
    /// Frames an event is held for competitors (used when `compete`).
    pub hold: u32,
    /// Share of the shorter window two events overlap by to compete, in [0, 1].
    pub overlap: f32,
    /// The motion gate (finite, at least 1); `None`: every window is compared.
    pub motion_gate: Option<f32>,
    /// The work budget of a frame (at least 1); `None`: no limit.
    pub budget: Option<u32>,
    /// How window features are computed.
    pub mode: FeatureMode,
    /// Refined incremental features at this fraction of epsilon, in (0, 1]; only with
    /// [`FeatureMode::Incremental`].
    pub refine: Option<f32>,
}

impl Settings {
    /// The default settings for templates cut at `fps`: hop [`DEFAULT_HOP`], scales
    /// [`DEFAULT_SCALES`], competition on with a hold of [`DEFAULT_HOLD_SECONDS`] (rounded to
    /// frames) and an overlap of [`DEFAULT_OVERLAP`], motion gate [`DEFAULT_MOTION_GATE`], no
    /// budget, plain incremental features. A version 1 pack has these; a version 2 pack takes
    /// the default of each record it omits.
    pub fn defaults(fps: f32) -> Settings {
        let mut scales = [0.0; MAX_SCALES];
        scales[..DEFAULT_SCALES.len()].copy_from_slice(&DEFAULT_SCALES);
        Settings {
            hop: DEFAULT_HOP,
            scales,
            scale_count: DEFAULT_SCALES.len(),
            compete: true,
            hold: hold_frames(DEFAULT_HOLD_SECONDS, fps),
            overlap: DEFAULT_OVERLAP,
            motion_gate: Some(DEFAULT_MOTION_GATE),
            budget: None,
            mode: FeatureMode::Incremental,
            refine: None,
        }
    }

    /// The scales in use (empty when `scale_count` is out of range, which a parsed pack never
    /// has).
    pub fn scales(&self) -> &[f32] {
        self.scales.get(..self.scale_count).unwrap_or(&[])
    }

    /// The matcher configuration of these settings: the EMD metric, a refractory period of half
    /// a template (the configuration's defaults), the rest as recorded.
    pub fn config(&self) -> MatcherConfig {
        MatcherConfig {
            hop: self.hop,
            scales: self.scales,
            scale_count: self.scale_count,
            mode: self.mode,
            compete: self.compete.then_some(Competition {
                hold: self.hold,
                overlap: self.overlap,
            }),
            motion_gate: self.motion_gate,
            budget: self.budget,
            refine: self.refine,
            ..MatcherConfig::default()
        }
    }
}

impl From<Settings> for MatcherConfig {
    fn from(s: Settings) -> MatcherConfig {
        s.config()
    }
}

/// `seconds` at `fps` in whole frames, rounded half up (as `f64::round` for the positive values
/// of a pack); saturates at `u32::MAX`.
pub fn hold_frames(seconds: f64, fps: f32) -> u32 {
    let f = seconds * f64::from(fps) + 0.5;
    if f >= 0.0 {
        f as u32
    } else {
        0
    }
}
