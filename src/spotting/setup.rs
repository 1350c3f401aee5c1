//! Setting a matcher up: reading and validating a pack, the pack's joint names, a clip conformed
//! to the pack (its joints in the pack's order, at the pack's frame rate), and the matcher
//! settings ([`MatchSettings`]) turned into the core's [`MatcherConfig`].
//!
//! `spot`, `eval-spot`, `watch`, `embed`, `templates build`'s calibration, the live pipeline and
//! the demo all set their matchers up here, so they match alike. The defaults of
//! [`MatchSettings`] are those of the command line's matcher flags.

use std::path::Path;

use morphmatch_core::matcher::{
    Competition, FeatureMode, MatcherConfig, Metric, Templates, MAX_SCALES,
};
use morphmatch_core::pack::Pack;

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
    /// The defaults of `spot`'s flags.
    fn default() -> Self {
        MatcherSettings {
            compete: true,
            hold_s: 0.3,
            overlap: 1.0 / 3.0,
            hop: 2,
            scales: vec![0.8, 1.0, 1.25],
            batch: false,
            refine: None,
            motion_gate: 2.0,
            budget: 0,
        }
    }
}

impl MatcherSettings {
    /// The matcher configuration for a stream at `fps`, with the EMD metric.
    ///
    /// # Errors
    /// No scale, or more than [`MAX_SCALES`].
    pub fn config(&self, fps: f64) -> Result<MatcherConfig, Error> {
        let mut cfg = scales_config(self.hop, &self.scales, self.batch)?;
        cfg.compete = self.compete.then(|| Competition {
            hold: (self.hold_s * fps).round() as u32,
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
