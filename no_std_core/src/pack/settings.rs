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
/// Default seconds an event is held for competitors: long enough that the deeper of two
/// minima of one repetition (a template matching the stroke and the return) wins
/// (docs/measurements.md, "User-dependent protocol").
pub const DEFAULT_HOLD_SECONDS: f64 = 0.5;
/// Default share of the shorter window two events overlap by to compete: any contact, so that
/// no second event touches the window of the one just released.
pub const DEFAULT_OVERLAP: f32 = 0.0;
/// The hold of a version 1 pack, which records no settings, in seconds.
pub const VERSION_1_HOLD_SECONDS: f64 = 0.3;
/// The overlap of a version 1 pack.
pub const VERSION_1_OVERLAP: f32 = 1.0 / 3.0;
/// Default motion gate.
pub const DEFAULT_MOTION_GATE: f32 = 2.0;

/// The matcher settings of a pack, validated: what `templates build` calibrated the thresholds
/// with, and what a matcher over the pack runs with unless told otherwise.
///
/// ```
/// use morphmatch_core::pack::Settings;
/// let s = Settings::defaults(120.0);
/// assert_eq!((s.hop, s.scales(), s.hold), (2, &[0.8, 1.0, 1.25][..], 60));
/// let cfg = s.config();
/// assert_eq!(cfg.compete.map(|c| c.hold), Some(60));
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
    /// budget, plain incremental features. A version 2 pack takes the default of each record it
    /// omits.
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

    /// The settings of a version 1 pack (templates cut at `fps`): [`Settings::defaults`] with
    /// the competition it was calibrated for, a hold of [`VERSION_1_HOLD_SECONDS`] and an
    /// overlap of [`VERSION_1_OVERLAP`].
    pub fn version_1(fps: f32) -> Settings {
        Settings {
            hold: hold_frames(VERSION_1_HOLD_SECONDS, fps),
            overlap: VERSION_1_OVERLAP,
            ..Settings::defaults(fps)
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
