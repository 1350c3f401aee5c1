//! Setting a matcher up: reading and validating a pack, the pack's joint names, a clip conformed
//! to the pack (its joints in the pack's order, at the pack's frame rate), and the matcher
//! settings ([`MatchSettings`]) turned into the core's [`MatcherConfig`].
//!
//! `spot`, `eval-spot`, `watch`, `embed`, `templates build`'s calibration, the live pipeline and
//! the demo all set their matchers up here, so they match alike. A pack records the matcher
//! settings its thresholds were calibrated with ([`MatcherSettings::from_pack`]; a version 1
//! pack the defaults); the defaults of [`MatchSettings`] are the core's
//! ([`morphmatch_core::pack::Settings::defaults`]), those of a pack without settings.

use std::path::Path;

use morphmatch_core::matcher::{
    Competition, FeatureMode, MatcherConfig, Metric, Templates, MAX_SCALES,
};
use morphmatch_core::pack::{
    Pack, Settings, DEFAULT_HOLD_SECONDS, DEFAULT_HOP, DEFAULT_MOTION_GATE, DEFAULT_OVERLAP,
    DEFAULT_SCALES,
};

use crate::error::Error;
use crate::motion::Clip;
use crate::spotting::templates::TEMPLATES;

/// Read a pack file into memory.
///
/// # Errors
/// The I/O error, with the file name.
pub fn read_pack_bytes(path: &Path) -> Result<Vec<u8>, Error> {
    std::fs::read(path).map_err(|e| Error::new(e).context(path.display().to_string()))
}

/// Validate a pack's bytes.
///
/// # Errors
/// The core's pack error, with the file name.
pub fn parse_pack<'a>(bytes: &'a [u8], path: &Path) -> Result<Pack<'a, TEMPLATES>, Error> {
    Pack::parse(bytes).map_err(|e| Error::new(e).context(path.display().to_string()))
}

/// The joint names of a pack.
pub fn pack_joint_names(pack: &Pack<'_, TEMPLATES>) -> Vec<String> {
    (0..pack.joints())
        .map(|j| pack.joint(j).map_or(String::new(), |i| i.name.to_string()))
        .collect()
}

/// `clip` with its joints in the pack's order and at the pack's frame rate.
///
/// # Errors
/// A joint of the pack missing from the clip.
pub fn conform<T: Templates>(
    clip: &Clip,
    pack: &T,
    names: &[String],
    fps: f64,
) -> Result<Clip, Error> {
    let mut series = Vec::with_capacity(pack.joints());
    for name in names {
        let j = clip.joint_index(name).ok_or_else(|| {
            Error::new(format!(
                "the recording has no joint {name:?}, which the templates use"
            ))
        })?;
        series.push(clip.series(j).to_vec());
    }
    let kinds = (0..pack.joints()).map(|j| pack.kind(j)).collect();
    let ordered = Clip::new(names.to_vec(), kinds, series, clip.fps()).map_err(Error::new)?;
    if (clip.fps() - fps).abs() > 1e-6 * fps {
        return ordered.resample_fps(fps).map_err(Error::new);
    }
    Ok(ordered)
}

/// How a matcher evaluates and decides, in the units of the command line (seconds, shares).
#[derive(Debug, Clone, PartialEq)]
pub struct MatcherSettings {
    /// Events of different templates whose windows overlap compete (only the smallest
    /// distance/threshold is kept).
    pub compete: bool,
    /// Seconds an event waits for competitors before it is released.
    pub hold_s: f64,
    /// Share of the shorter window two events must overlap by to compete.
    pub overlap: f32,
    /// Evaluate every `hop` frames.
    pub hop: u32,
    /// Time scales of the template durations (1 to [`MAX_SCALES`]).
    pub scales: Vec<f32>,
    /// Window features by batch Douglas-Peucker instead of incrementally.
    pub batch: bool,
    /// Refined incremental features at this fraction of the pack's epsilon.
    pub refine: Option<f32>,
    /// Compare a window only when its motion is within this factor of the template's (0: off).
    pub motion_gate: f32,
    /// Units of evaluation work a frame may spend (0: no limit).
    pub budget: u32,
}

impl Default for MatcherSettings {
    /// The core's default settings (those of a pack without settings).
    fn default() -> Self {
        MatcherSettings {
            compete: true,
            hold_s: DEFAULT_HOLD_SECONDS,
            overlap: DEFAULT_OVERLAP,
            hop: DEFAULT_HOP,
            scales: DEFAULT_SCALES.to_vec(),
            batch: false,
            refine: None,
            motion_gate: DEFAULT_MOTION_GATE,
            budget: 0,
        }
    }
}

impl MatcherSettings {
    /// The settings a pack records, for templates cut at `fps` (the hold from frames to
    /// seconds).
    pub fn from_pack(s: &Settings, fps: f64) -> MatcherSettings {
        MatcherSettings {
            compete: s.compete,
            hold_s: f64::from(s.hold) / fps,
            overlap: s.overlap,
            hop: s.hop,
            scales: s.scales().to_vec(),
            batch: s.mode == FeatureMode::Batch,
            refine: s.refine,
            motion_gate: s.motion_gate.unwrap_or(0.0),
            budget: s.budget.unwrap_or(0),
        }
    }

    /// The settings to record in a pack of templates cut at `fps`.
    ///
    /// # Errors
    /// No scale, or more than [`MAX_SCALES`].
    pub fn pack_settings(&self, fps: f64) -> Result<Settings, Error> {
        let cfg = self.config(fps)?;
        Ok(Settings {
            hop: cfg.hop,
            scales: cfg.scales,
            scale_count: cfg.scale_count,
            compete: self.compete,
            hold: self.hold_frames(fps),
            overlap: self.overlap,
            motion_gate: cfg.motion_gate,
            budget: cfg.budget,
            mode: cfg.mode,
            refine: cfg.refine,
        })
    }

    /// The hold in frames at `fps`, as [`MatcherSettings::config`] rounds it.
    pub fn hold_frames(&self, fps: f64) -> u32 {
        (self.hold_s * fps).round() as u32
    }

    /// The matcher configuration for a stream at `fps`, with the EMD metric.
    ///
    /// # Errors
    /// No scale, or more than [`MAX_SCALES`].
    pub fn config(&self, fps: f64) -> Result<MatcherConfig, Error> {
        let mut cfg = scales_config(self.hop, &self.scales, self.batch)?;
        cfg.compete = self.compete.then(|| Competition {
            hold: self.hold_frames(fps),
            overlap: self.overlap,
        });
        cfg.motion_gate = (self.motion_gate > 0.0).then_some(self.motion_gate);
        cfg.budget = (self.budget > 0).then_some(self.budget);
        cfg.refine = self.refine;
        Ok(cfg)
    }
}

/// The distance, the threshold scale and the matcher settings of a spotting run.
#[derive(Debug, Clone, PartialEq)]
pub struct MatchSettings {
    /// The distance: EMD or SPRING.
    pub metric: Metric,
    /// Every template's threshold is multiplied by this.
    pub threshold_scale: f32,
    /// How the matcher evaluates and decides.
    pub matcher: MatcherSettings,
}

impl Default for MatchSettings {
    /// The defaults of `spot`'s flags: EMD, thresholds as packed, [`MatcherSettings::default`].
    fn default() -> Self {
        MatchSettings {
            metric: Metric::Emd,
            threshold_scale: 1.0,
            matcher: MatcherSettings::default(),
        }
    }
}

impl MatchSettings {
    /// The matcher configuration for a stream at `fps`.
    ///
    /// # Errors
    /// No scale, or more than [`MAX_SCALES`].
    pub fn config(&self, fps: f64) -> Result<MatcherConfig, Error> {
        let mut cfg = self.matcher.config(fps)?;
        cfg.metric = self.metric;
        Ok(cfg)
    }
}

/// The hop, scales and feature mode of a matcher configuration.
///
/// # Errors
/// No scale, or more than [`MAX_SCALES`].
pub fn scales_config(hop: u32, scales: &[f32], batch: bool) -> Result<MatcherConfig, Error> {
    if scales.is_empty() || scales.len() > MAX_SCALES {
        return Err(Error::new(format!(
            "--scales: expected 1 to {MAX_SCALES} scales, found {}",
            scales.len()
        )));
    }
    let mut cfg = MatcherConfig {
        hop,
        scale_count: scales.len(),
        mode: if batch {
            FeatureMode::Batch
        } else {
            FeatureMode::Incremental
        },
        ..MatcherConfig::default()
    };
    cfg.scales[..scales.len()].copy_from_slice(scales);
    Ok(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_the_cores_and_a_packs_settings_round_trip() {
        for fps in [30.0, 120.0, 29.97] {
            let d = MatcherSettings::default();
            assert_eq!(
                d.config(fps).unwrap(),
                Settings::defaults(fps as f32).config()
            );
            assert_eq!(
                d.pack_settings(fps).unwrap(),
                Settings::defaults(fps as f32)
            );
            let custom = MatcherSettings {
                compete: false,
                hold_s: 0.55,
                hop: 4,
                scales: vec![1.0],
                refine: Some(0.5),
                motion_gate: 0.0,
                budget: 1800,
                ..d
            };
            let s = custom.pack_settings(fps).unwrap();
            let back = MatcherSettings::from_pack(&s, fps);
            assert_eq!(back.config(fps).unwrap(), custom.config(fps).unwrap());
            assert_eq!(back.pack_settings(fps).unwrap(), s);
        }
    }
}
