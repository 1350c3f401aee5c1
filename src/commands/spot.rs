//! `morphmatch spot --templates PACK FILE`: replay a recording through the core's streaming
//! matcher and print the events, one JSON object a line with `--json`.
//!
//! The recording's joints are matched to the pack's by name (the pack's order wins; a joint the
//! recording lacks is an error), and a recording at another frame rate than the pack's is
//! resampled to it, since template durations are counted in frames.
//!
//! `--metric spring` runs SPRING (streaming subsequence DTW over the templates' raw frames)
//! through the same matcher; competition among overlapping events of different templates is on
//! unless `--no-compete` (README, "Spotting").

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::Args;
use clap::ValueEnum;
use morphmatch_core::matcher::{
    Competition, FeatureMode, MatcherConfig, Metric, Templates, MAX_SCALES,
};
use morphmatch_core::pack::Pack;

use crate::cli::{EXIT_NOT_FOUND, EXIT_OK};
use crate::commands::ReadArgs;
use crate::error::Error;
use crate::motion::Clip;
use crate::spotting::{new_matcher, replay, stream_error, SpotEvent, WithThresholds, TEMPLATES};

/// Arguments of `spot`.
#[derive(Debug, Args)]
pub struct SpotArgs {
    /// The template pack (from `morphmatch templates build`).
    #[arg(long, value_name = "PACK")]
    pub templates: PathBuf,

    /// The recording to spot gestures in.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,

    /// How to match.
    #[command(flatten)]
    pub matching: MatchArgs,

    /// Print one JSON object per event instead of a table.
    #[arg(long)]
    pub json: bool,

    /// How to read the recording.
    #[command(flatten)]
    pub read: ReadArgs,
}

/// The distance to spot with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MetricArg {
    /// The motion distance (EMD over key points), local minima of its curve.
    Emd,
    /// SPRING: streaming subsequence DTW over the templates' raw frames.
    Spring,
}

/// Matcher flags shared by `spot`, `eval-spot`, `watch` and `embed`.
#[derive(Debug, Clone, Args)]
pub struct MatchArgs {
    /// The distance: emd or spring.
    ///
    /// Both run in the core's matcher and give the same events; spring uses each template's
    /// SPRING threshold and ignores --hop and --scales.
    #[arg(long, value_name = "METRIC", value_enum, default_value_t = MetricArg::Emd)]
    pub metric: MetricArg,

    /// Multiply every template's threshold by this (tighter below 1).
    #[arg(long, value_name = "F", default_value_t = 1.0, value_parser = nonneg_f32)]
    pub threshold_scale: f32,

    /// How the matcher evaluates and decides.
    #[command(flatten)]
    pub matcher: MatcherArgs,
}

/// The matcher's evaluation and decision flags: those of `spot`, and those `templates build`
/// calibrates its thresholds with (so that a pack is calibrated as it will be used).
#[derive(Debug, Clone, Args)]
pub struct MatcherArgs {
    /// Let every template fire on its own, without competition.
    ///
    /// By default, events of different templates whose windows overlap by at least
    /// --overlap of the shorter compete and only the smallest distance/threshold is kept.
    #[arg(long)]
    pub no_compete: bool,

    /// Seconds an event waits for competitors before it is released.
    ///
    /// Adds to the latency of every event.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.3, value_parser = nonneg)]
    pub hold: f64,

    /// Share of the shorter window two events must overlap by to compete.
    #[arg(long, value_name = "SHARE", default_value_t = 1.0 / 3.0, value_parser = share)]
    pub overlap: f32,

    /// Evaluate every N frames.
    ///
    /// A larger hop costs less and decides events up to N - 1 frames later.
    #[arg(long, value_name = "N", default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub hop: u32,

    /// Time scales of the template durations, comma-separated (at most 4).
    #[arg(long, value_name = "SCALES", value_delimiter = ',', default_value = "0.8,1,1.25",
          value_parser = scale)]
    pub scales: Vec<f32>,

    /// Compute window features by batch Douglas-Peucker instead of incrementally (a check).
    #[arg(long)]
    pub batch: bool,

    /// Refined incremental features: simplify the stream at F times the pack's epsilon and
    /// each window again by Douglas-Peucker at epsilon (F in (0, 1]).
    ///
    /// The smaller F, the nearer the events are to --batch's (README, "Incremental against
    /// batch features": on the bundled clips 54% of the events differ without, 9% at 0.1), at
    /// the price of more key points (too many is an error) and a Douglas-Peucker pass per
    /// window and joint (about 4 times the cost at 0.1).
    #[arg(long, value_name = "F", value_parser = fraction, conflicts_with = "batch")]
    pub refine: Option<f32>,

    /// Compare a window with a template only when its motion is within this factor of the
    /// template's (0: every window, the paper's rule).
    ///
    /// Motion: the weighted sum over joints of the path length through the key points. A rest
    /// pose between gestures moves far less than a gesture's template, so it is skipped instead
    /// of matching a small gesture by accident (README, "Spotting": MSRC-12 F1 0.372 without,
    /// 0.396 with 2).
    #[arg(long, value_name = "G", default_value_t = 2.0, value_parser = gate)]
    pub motion_gate: f32,

    /// Spend at most N units of evaluation work in one frame (0: no limit).
    ///
    /// A unit is an EMD cost-matrix cell (set-up or pricing), with a charge per key point for
    /// window features. An evaluation the budget stops carries on at the next frames, down to
    /// one EMD's pivots, so no frame costs much more than N units: for a real-time part (the
    /// Cortex-M4F example runs with 1,800 and hop 4, about 40 instructions a unit there). Hop
    /// boundaries that arrive meanwhile are queued and evaluated later on the same windows, so
    /// the events are an unlimited matcher's, decided up to 4 hops later; when the stream's
    /// work stays above the budget, evaluations are dropped (counted on stderr).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub budget: u32,
}

fn gate(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v == 0.0 || (v.is_finite() && v >= 1.0) => Ok(v),
        _ => Err(format!("{s:?} is neither 0 (off) nor a factor >= 1")),
    }
}

impl Default for MatchArgs {
    /// The flags' own defaults, as `spot` with none of them given (read from clap, so they
    /// cannot drift from the attributes above).
    fn default() -> Self {
        #[derive(clap::Parser)]
        struct Only {
            #[command(flatten)]
            m: MatchArgs,
        }
        <Only as clap::Parser>::parse_from(["morphmatch"]).m
    }
}

/// A clap parser for a fraction in (0, 1].
///
/// # Errors
/// Anything else, as a message.
pub fn fraction(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v > 0.0 && v <= 1.0 => Ok(v),
        _ => Err(format!("{s:?} is not a fraction in (0, 1]")),
    }
}

fn nonneg(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a number >= 0")),
    }
}

fn nonneg_f32(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a number >= 0")),
    }
}

fn share(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("{s:?} is not a share in [0, 1]")),
    }
}

fn scale(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 4.0 => Ok(v),
        _ => Err(format!("{s:?} is not a scale in (0, 4]")),
    }
}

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

/// The matcher settings from the command line, for a stream at `fps`.
///
/// # Errors
/// More than [`MAX_SCALES`] scales.
pub fn matcher_config(m: &MatchArgs, fps: f64) -> Result<MatcherConfig, Error> {
    let mut cfg = m.matcher.config(fps)?;
    cfg.metric = match m.metric {
        MetricArg::Emd => Metric::Emd,
        MetricArg::Spring => Metric::Spring,
    };
    Ok(cfg)
}

impl MatcherArgs {
    /// The matcher settings these flags give for a stream at `fps`, with the EMD metric.
    ///
    /// # Errors
    /// More than [`MAX_SCALES`] scales.
    pub fn config(&self, fps: f64) -> Result<MatcherConfig, Error> {
        let mut cfg = scales_config(self.hop, &self.scales, self.batch)?;
        cfg.compete = (!self.no_compete).then(|| Competition {
            hold: (self.hold * fps).round() as u32,
            overlap: self.overlap,
        });
        cfg.motion_gate = (self.motion_gate > 0.0).then_some(self.motion_gate);
        cfg.budget = (self.budget > 0).then_some(self.budget);
        cfg.refine = self.refine;
        Ok(cfg)
    }
}

/// The hop, scales and feature mode of a matcher configuration.
///
/// # Errors
/// More than [`MAX_SCALES`] scales.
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

/// The joint names of a pack.
pub fn pack_joint_names(pack: &Pack<'_, TEMPLATES>) -> Vec<String> {
    (0..pack.joints())
        .map(|j| pack.joint(j).map_or(String::new(), |i| i.name.to_string()))
        .collect()
}

/// Run `spot`.
pub fn run(a: &SpotArgs) -> Result<u8, Error> {
    let bytes = read_pack_bytes(&a.templates)?;
    let pack = parse_pack(&bytes, &a.templates)?;
    let names = pack_joint_names(&pack);
    let clip = a.read.with_kinect_default().read(&a.file)?;
    let file = a.file.display().to_string();
    let clip = conform(&clip, &pack, &names, f64::from(pack.fps()))
        .map_err(|e| e.context(file.clone()))?;
    let cfg = matcher_config(&a.matching, f64::from(pack.fps()))?;
    let set = WithThresholds::scaled(&pack, a.matching.threshold_scale);
    let mut matcher = new_matcher(&set, cfg)
        .map_err(|e| Error::new(e).context(a.templates.display().to_string()))?;
    let out =
        replay(&mut matcher, &clip).map_err(|e| stream_error(e, &cfg).context(file.clone()))?;
    print_events(&out.events, a.json)?;
    if out.rejected > 0 {
        eprintln!(
            "morphmatch: {file}: {} frames rejected (non-finite or out of order)",
            out.rejected
        );
    }
    if cfg.budget.is_some() {
        let st = out.stats;
        eprintln!(
            "morphmatch: {file}: budget {}: {} frames carried an evaluation on, decisions up to {} frames late, {} evaluations dropped",
            a.matching.matcher.budget, st.budget_stops, st.max_lag, st.dropped_evaluations
        );
    }
    Ok(if out.events.is_empty() {
        EXIT_NOT_FOUND
    } else {
        EXIT_OK
    })
}

/// Print events as JSON lines or a table.
///
/// # Errors
/// Writing to stdout.
pub fn print_events(events: &[SpotEvent], json: bool) -> Result<(), Error> {
    let mut w = io::stdout().lock();
    if json {
        for e in events {
            writeln!(w, "{}", e.to_json())?;
        }
    } else {
        writeln!(
            w,
            "{:>9}  {:<16} {:>10} {:>6} {:>6}  window",
            "time s", "label", "distance", "ratio", "scale"
        )?;
        for e in events {
            writeln!(
                w,
                "{:>9.3}  {:<16} {:>10.1} {:>6.3} {:>6.2}  {:.3}-{:.3}",
                e.decided_s, e.label, e.distance, e.ratio, e.scale, e.start_s, e.end_s
            )?;
        }
    }
    w.flush()?;
    Ok(())
}
