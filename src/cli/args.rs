//! The flag groups several commands share, and the value parsers of every numeric flag.
//!
//! Groups: [`ReadArgs`] (how to read motion: every command that reads it), [`MatchArgs`] and
//! [`MatcherArgs`] (how to spot: `spot`, `eval-spot`, `watch`, `embed`, and `templates build`'s
//! calibration), [`ProtocolArgs`] (how clips are prepared and compared: `search`, `eval`,
//! `classify`). The spotting flags become the spotting layer's
//! [`crate::spotting::setup::MatchSettings`].
//!
//! Values: [`ranged`] parses a number and checks it against an [`Interval`], one parser for
//! every ranged flag; its message names the interval (`"2" is not a fraction in (0, 1]`).
//! [`motion_gate`] accepts 0 (off) or a factor of at least 1.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use clap::{Args, ValueEnum};
use morphmatch_core::matcher::{MatcherConfig, Metric as MatcherMetric};

use crate::error::Error;
use crate::io::formats::weights::read_weights_file;
use crate::io::formats::{read_path, Layout, ReadOptions};
use crate::motion::weights::{self, Weighting};
use crate::motion::Clip;
use crate::retrieval::metric::{Metric, Protocol, RootVelocity, Space};
use crate::spotting::pipeline::Source;
use crate::spotting::setup::{MatchSettings, MatcherSettings};
use crate::spotting::templates::TEMPLATES;
use morphmatch_core::pack::Pack;

/// An interval of accepted values; its ends are open or closed, an infinite end is open.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    low: f64,
    low_open: bool,
    high: f64,
    high_open: bool,
}

impl Interval {
    /// `[0, inf)`.
    pub const NON_NEGATIVE: Interval = Interval::at_least(0.0);
    /// `(0, inf)`.
    pub const POSITIVE: Interval = Interval {
        low: 0.0,
        low_open: true,
        high: f64::INFINITY,
        high_open: true,
    };

    /// `[low, inf)`.
    pub const fn at_least(low: f64) -> Interval {
        Interval {
            low,
            low_open: false,
            high: f64::INFINITY,
            high_open: true,
        }
    }

    /// `[low, high]`.
    pub const fn closed(low: f64, high: f64) -> Interval {
        Interval {
            low,
            low_open: false,
            high,
            high_open: false,
        }
    }

    /// `(low, high]`.
    pub const fn open_closed(low: f64, high: f64) -> Interval {
        Interval {
            low,
            low_open: true,
            high,
            high_open: false,
        }
    }

    /// Whether `v` is finite and in the interval (NaN never is).
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.low_open {
            v > self.low
        } else {
            v >= self.low
        };
        let below = if self.high_open {
            v < self.high
        } else {
            v <= self.high
        };
        v.is_finite() && above && below
    }
}

impl fmt::Display for Interval {
    /// `>= 0`, `> 0` for a half-line; `in (0, 1]` otherwise.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.high.is_infinite() {
            let op = if self.low_open { ">" } else { ">=" };
            write!(f, "{op} {}", self.low)
        } else {
            let l = if self.low_open { '(' } else { '[' };
            let h = if self.high_open { ')' } else { ']' };
            write!(f, "in {l}{}, {}{h}", self.low, self.high)
        }
    }
}

/// A clap value parser for a number of type `T` in `interval`; `noun` names the value in the
/// message (`"a fraction"`: `"2" is not a fraction in (0, 1]`).
pub fn ranged<T>(
    noun: &'static str,
    interval: Interval,
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static
where
    T: FromStr + Into<f64> + Copy + Send + Sync + 'static,
{
    move |s: &str| match s.parse::<T>() {
        Ok(v) if interval.contains(v.into()) => Ok(v),
        _ => Err(format!("{s:?} is not {noun} {interval}")),
    }
}

/// The clap value parser of `--motion-gate`: 0 (off) or a factor of at least 1.
///
/// # Errors
/// Anything else, as a message.
pub fn motion_gate(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v == 0.0 || Interval::at_least(1.0).contains(v.into()) => Ok(v),
        _ => Err(format!("{s:?} is neither 0 (off) nor a factor >= 1")),
    }
}

/// How to read a motion file: flags shared by every command that reads motion.
#[derive(Debug, Clone, Args)]
pub struct ReadArgs {
    /// Column layout preset.
    ///
    /// `auto` picks the reader by the file's extension (.bvh, .amc, .csv/.tsv/.txt) or header;
    /// `kinect20` reads MSRC-12 Kinect text: a timestamp in microseconds, then 20 joints x
    /// (x, y, z, w) with no header (w is dropped).
    #[arg(long, value_name = "LAYOUT", value_enum, default_value_t = Layout::Auto)]
    pub layout: Layout,

    /// Frame rate, for files that do not state it.
    ///
    /// AMC files assume 120 (CMU's rate) and delimited text without a time column assumes 30;
    /// given, this overrides any rate the file states.
    #[arg(long, value_name = "FPS", value_parser = ranged::<f64>("a number", Interval::POSITIVE))]
    pub fps: Option<f64>,

    /// The ASF skeleton of an AMC file.
    ///
    /// By default the only .asf file in the AMC file's folder.
    #[arg(long, value_name = "FILE")]
    pub skeleton: Option<PathBuf>,

    /// Column names of delimited text, comma-separated, as a header would give them.
    ///
    /// `joint.rx|ry|rz` (angles), `joint.x|y|z` (positions), `joint.tx|ty|tz` (translation, kept
    /// apart), `time` (seconds), `time_us` (microseconds), `seq_id`, or `_` to skip a column.
    /// A first line that is a header is then skipped.
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub columns: Option<Vec<String>>,

    /// Keep only the rows of delimited text whose `seq_id` column is ID.
    ///
    /// For files holding several sequences, such as mocap6's.
    #[arg(long, value_name = "ID")]
    pub sequence: Option<String>,

    /// Make positions relative to this joint, frame by frame (e.g. HipCenter for Kinect).
    ///
    /// Only linear (position) joints change; the reference joint becomes zero.
    #[arg(long, value_name = "JOINT")]
    pub relative_to: Option<String>,

    /// Keep only these joints, in this order, comma-separated (after --relative-to).
    ///
    /// For small configurations, e.g. 6 of a CMU skeleton's 31 joints for a microcontroller.
    /// Matching against a pack (spot, watch) picks the pack's joints by name in any case.
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub joints: Option<Vec<String>>,

    /// Keep translation channels (the root's position) as extra linear joints `<joint>.t`.
    ///
    /// By default they are kept apart from the joints.
    #[arg(long)]
    pub translation_as_joint: bool,

    /// First frame to keep (0-based).
    #[arg(long, value_name = "N")]
    pub start: Option<usize>,

    /// One past the last frame to keep.
    #[arg(long, value_name = "N")]
    pub end: Option<usize>,
}

impl ReadArgs {
    /// These flags with the spotting commands' Kinect default: with `--layout kinect20`,
    /// positions are made relative to HipCenter unless `--relative-to` names another joint, or
    /// `none` for raw positions. `templates build`, `spot`, `eval-spot` and `watch` share it, so a
    /// pack and the streams matched against it are prepared alike.
    pub fn with_kinect_default(&self) -> ReadArgs {
        let mut r = self.clone();
        match r.relative_to.as_deref() {
            Some("none") => r.relative_to = None,
            None if r.layout == Layout::Kinect20 => r.relative_to = Some("HipCenter".into()),
            _ => {}
        }
        r
    }

    /// The reader options these flags ask for.
    pub fn options(&self) -> ReadOptions {
        ReadOptions {
            layout: self.layout,
            fps: self.fps,
            skeleton: self.skeleton.clone(),
            columns: self.columns.clone(),
            sequence: self.sequence.clone(),
            translation_as_joint: self.translation_as_joint,
        }
    }

    /// Read `path` and apply the frame rate, range and reference joint.
    ///
    /// # Errors
    /// The reader's error, or a bad range or joint, with the file as context.
    pub fn read(&self, path: &Path) -> Result<Clip, Error> {
        let mut clip = read_path(path, &self.options())?;
        let name = path.display().to_string();
        if let Some(f) = self.fps {
            clip.set_fps(f);
        }
        if self.start.is_some() || self.end.is_some() {
            let s = self.start.unwrap_or(0);
            let e = self.end.unwrap_or(clip.frame_count());
            clip = clip
                .range(s, e)
                .map_err(|e| Error::new(e).context(name.clone()))?;
        }
        if let Some(j) = &self.relative_to {
            clip.relative_to(j)
                .map_err(|e| Error::new(e).context(name.clone()))?;
        }
        self.select(clip, &name)
    }

    /// `clip` with only the joints of `--joints` (all without it).
    ///
    /// # Errors
    /// A joint the clip lacks, with `name` as context.
    pub fn select(&self, clip: Clip, name: &str) -> Result<Clip, Error> {
        match &self.joints {
            Some(j) => clip
                .select_joints(j)
                .map_err(|e| Error::new(e).context(name.to_string())),
            None => Ok(clip),
        }
    }
}

/// Where a stream comes from: a file, standard input or a serial port (`watch`, `templates
/// record`).
#[derive(Debug, Clone, Args)]
pub struct SourceArgs {
    /// The stream: a file, or `-` for standard input (live, the default).
    ///
    /// A file is read as fast as the matcher takes it; standard input is read line by line as
    /// lines arrive, and a line that does not parse is counted and skipped. Neither loses a
    /// frame: when the matcher falls behind the reader waits for it (a pipe's writer is then held
    /// back by the pipe), unless --drop-late.
    #[arg(long, value_name = "FILE", default_value = "-")]
    pub input: PathBuf,

    /// Read a serial port instead: lines in the same CSV forms as standard input.
    ///
    /// Garbage (partial lines, binary noise, lines over 64 KiB, text before the header) is
    /// counted as bad lines and skipped to the next line; when the port goes away (an unplugged
    /// USB adapter) it is reopened with backoff (50 ms doubling to 2 s) and counted as a
    /// reconnect. A header line repeated after a board reset is skipped.
    ///
    /// A port is read as lines arrive even when the matcher falls behind (the oldest queued
    /// frames are then dropped and counted, as --drop-late does): a port that is not read loses
    /// bytes mid-line.
    #[arg(long, value_name = "PATH", conflicts_with_all = ["input", "realtime"])]
    pub serial: Option<PathBuf>,

    /// The serial port's speed in bits per second.
    #[arg(long, value_name = "N", default_value_t = 115_200, requires = "serial",
          value_parser = clap::value_parser!(u32).range(1..))]
    pub baud: u32,

    /// Replay a file at its own frame rate (its time column, or its stated rate) instead of as
    /// fast as possible.
    #[arg(long)]
    pub realtime: bool,
}

impl SourceArgs {
    /// Refuse flags that do not go together (`--realtime` on a live stream), for `command`.
    ///
    /// # Errors
    /// The flags' conflict.
    pub fn check(&self, command: &str) -> Result<(), Error> {
        if self.realtime && self.input == Path::new("-") && self.serial.is_none() {
            return Err(Error::new(format!(
                "{command}: --realtime replays a file (--input FILE); a live stream is already real time"
            )));
        }
        Ok(())
    }

    /// Whether the stream is live (standard input or a serial port), not a file.
    pub fn is_live(&self) -> bool {
        self.serial.is_some() || self.input == Path::new("-")
    }

    /// The pipeline's source for these flags, read with `read` (its options and reference
    /// joint).
    pub fn source(&self, read: &ReadArgs) -> Source {
        match &self.serial {
            Some(port) => Source::serial(port, self.baud, read.options()),
            None => Source::from_arg(&self.input, read.options()).realtime(self.realtime),
        }
        .with_relative_to(read.relative_to.clone())
    }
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
    #[arg(long, value_name = "F", default_value_t = 1.0, value_parser = ranged::<f32>("a number", Interval::NON_NEGATIVE))]
    pub threshold_scale: f32,

    /// How the matcher evaluates and decides.
    #[command(flatten)]
    pub matcher: MatcherArgs,
}

/// The matcher's evaluation and decision flags: those of `spot`, and those `templates build`
/// calibrates its thresholds with and records in the pack (so that a pack is used as it was
/// calibrated). Each is optional: `spot`, `eval-spot`, `watch` and `embed` take a flag left out
/// from the pack's settings ([`MatcherArgs::over`]), `templates build` from the defaults.
#[derive(Debug, Clone, Args)]
pub struct MatcherArgs {
    /// Let every template fire on its own, without competition.
    ///
    /// By default (and when the pack records competition), events of different templates
    /// whose windows overlap by at least --overlap of the shorter compete and only the smallest
    /// distance/threshold is kept.
    #[arg(long, overrides_with = "compete")]
    pub no_compete: bool,

    /// Let events of different templates compete (the default unless the pack records
    /// --no-compete).
    #[arg(long, overrides_with = "no_compete")]
    pub compete: bool,

    /// Seconds an event waits for competitors before it is released [default: the pack's, else
    /// 0.5].
    ///
    /// Adds to the latency of every event.
    #[arg(long, value_name = "SECONDS", value_parser = ranged::<f64>("a number", Interval::NON_NEGATIVE))]
    pub hold: Option<f64>,

    /// Share of the shorter window two events must overlap by to compete [default: the pack's,
    /// else 0: any contact].
    #[arg(long, value_name = "SHARE", value_parser = ranged::<f32>("a share", Interval::closed(0.0, 1.0)))]
    pub overlap: Option<f32>,

    /// Evaluate every N frames [default: the pack's, else 2].
    ///
    /// A larger hop costs less and decides events up to N - 1 frames later.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub hop: Option<u32>,

    /// Time scales of the template durations, comma-separated, at most 4 [default: the pack's,
    /// else 0.8,1,1.25].
    #[arg(long, value_name = "SCALES", value_delimiter = ',',
          value_parser = ranged::<f32>("a scale", Interval::open_closed(0.0, 4.0)))]
    pub scales: Option<Vec<f32>>,

    /// Compute window features by batch Douglas-Peucker instead of incrementally (a check).
    #[arg(long, conflicts_with_all = ["refine", "incremental"])]
    pub batch: bool,

    /// Refined incremental features: simplify the stream at F times the pack's epsilon and
    /// each window again by Douglas-Peucker at epsilon (F in (0, 1]).
    ///
    /// The smaller F, the nearer the events are to --batch's, at the price of more key points
    /// (too many is an error) and a Douglas-Peucker pass per window and joint.
    #[arg(long, value_name = "F", value_parser = ranged::<f32>("a fraction", Interval::open_closed(0.0, 1.0)), conflicts_with = "incremental")]
    pub refine: Option<f32>,

    /// Plain incremental features, neither --batch nor --refine (the default unless the pack
    /// records one of them).
    #[arg(long)]
    pub incremental: bool,

    /// Compare a window with a template only when its motion is within this factor of the
    /// template's, 0: every window, the paper's rule [default: the pack's, else 2].
    ///
    /// Motion: the weighted sum over joints of the path length through the key points. A rest
    /// pose between gestures moves far less than a gesture's template, so it is skipped instead
    /// of matching a small gesture by accident.
    #[arg(long, value_name = "G", value_parser = motion_gate)]
    pub motion_gate: Option<f32>,

    /// Spend at most N units of evaluation work in one frame, 0: no limit [default: the pack's,
    /// else 0].
    ///
    /// A unit is an EMD cost-matrix cell (set-up or pricing), with a charge per key point for
    /// window features. An evaluation the budget stops carries on at the next frames, down to
    /// one EMD's pivots, so no frame costs much more than N units: for a real-time part (the
    /// Cortex-M4F example's pack records 1,800 and hop 4). Hop
    /// boundaries that arrive meanwhile are queued and evaluated later on the same windows, so
    /// the events are an unlimited matcher's, decided up to 4 hops later; when the stream's
    /// work stays above the budget, evaluations are dropped (counted on stderr).
    #[arg(long, value_name = "N")]
    pub budget: Option<u32>,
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

/// How clips are prepared and compared: the paper's protocol by default.
#[derive(Debug, Clone, Args)]
pub struct ProtocolArgs {
    /// Frames every clip is resampled to for EMD, DTW and ED.
    ///
    /// The paper resampled its segments to 128 frames. Uniform Scaling keeps each clip's own
    /// length.
    #[arg(long, value_name = "N", default_value_t = 128,
          value_parser = clap::value_parser!(u32).range(2..=(1 << 20)))]
    pub frames: u32,

    /// DTW's Sakoe-Chiba band, as a fraction of the length.
    ///
    /// 0.1 (10%) is the setting of the paper's baseline.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.1, value_parser = ranged::<f32>("a fraction", Interval::closed(0.0, 1.0)))]
    pub band: f32,

    /// Uniform Scaling: frames of the query's prefix compared.
    ///
    /// 128 as the paper, or the shortest clip's length when a clip is shorter (`eval` and
    /// `search` say so). Given explicitly, a clip shorter than N is an error.
    #[arg(long, value_name = "N",
          value_parser = clap::value_parser!(u32).range(2..=(1 << 20)))]
    pub us_query: Option<u32>,

    /// Uniform Scaling: the largest stretch factor of a candidate's prefix.
    ///
    /// Keogh et al.'s setting here is 1.2.
    #[arg(long, value_name = "FACTOR", default_value_t = 1.2, value_parser = ranged::<f32>("a stretch factor", Interval::closed(1.0, 4.0)))]
    pub us_stretch: f32,

    /// Douglas-Peucker tolerance for EMD, in the data's units (degrees for rotations).
    ///
    /// The paper's value is 10 (degrees). `classify` on UCR series defaults to a fraction of the
    /// data's standard deviation instead (see its `--epsilon-std`).
    #[arg(long, value_name = "E", value_parser = ranged::<f32>("a number", Interval::NON_NEGATIVE))]
    pub epsilon: Option<f32>,

    /// The EMD ground distance's time scale lambda (paper eq. 3).
    ///
    /// 128 by default: the paper counted time in frames of a 128-frame clip.
    #[arg(long, value_name = "LAMBDA", value_parser = ranged::<f32>("a number", Interval::NON_NEGATIVE))]
    pub lambda: Option<f32>,

    /// Do not unwrap angle channels within each clip.
    #[arg(long)]
    pub no_unwrap: bool,

    /// Joint weights file: `joint weight` lines, `#` comments; joints it omits keep the default.
    #[arg(long, value_name = "FILE")]
    pub weights: Option<PathBuf>,

    /// Default weights when no file is given.
    ///
    /// `uniform` is the default by measurement (docs/design.md); `perceptual` uses the detected
    /// skeleton's table.
    #[arg(long, value_name = "WEIGHTING", value_enum)]
    pub weighting: Option<Weighting>,

    /// Scale of the moving root's velocity pseudo-joint (body heights per second times SCALE).
    ///
    /// The moving root's horizontal velocity in its heading frame is a pseudo-joint by default
    /// (docs/design.md, "The root"), in body heights per second from the skeleton's offsets, so
    /// that one scale serves inch, centimetre and metre files. SCALE makes it comparable with
    /// the joints' degrees; the default is 300. Given explicitly, clips without a moving root
    /// or a skeleton are an error; by default they go without it.
    #[arg(long, value_name = "SCALE", value_parser = ranged::<f32>("a number", Interval::NON_NEGATIVE),
          conflicts_with = "no_root_velocity")]
    pub root_velocity: Option<f32>,

    /// The root-velocity pseudo-joint's weight.
    #[arg(long, value_name = "W", value_parser = ranged::<f32>("a number", Interval::NON_NEGATIVE))]
    pub root_velocity_weight: Option<f32>,

    /// The root-velocity pseudo-joint's own Douglas-Peucker tolerance (EMD), in its scaled units.
    #[arg(long, value_name = "E", value_parser = ranged::<f32>("a number", Interval::NON_NEGATIVE))]
    pub root_velocity_epsilon: Option<f32>,

    /// Leave the root-velocity pseudo-joint out: the paper's joints only.
    #[arg(long)]
    pub no_root_velocity: bool,

    /// The moving root: the joint whose translation carries the body.
    ///
    /// By default the topmost joint whose translation channels vary (`info` prints it), so that
    /// a static root bone above the hips is passed over.
    #[arg(long, value_name = "JOINT")]
    pub root: Option<String>,
}

/// Uniform Scaling's query length unless a clip is shorter (the paper's 128).
pub const DEFAULT_US_QUERY: usize = 128;

impl ProtocolArgs {
    /// Uniform Scaling's query adapted to a database whose shortest clip has `shortest`
    /// frames: without `--us-query`, `min(128, shortest)` (at least 2); `Some(n)` when that
    /// differs from 128, for the report to say so.
    pub fn adapt_us_query(&self, protocol: &mut Protocol, shortest: usize) -> Option<usize> {
        if self.us_query.is_some() || shortest >= protocol.us_query {
            return None;
        }
        protocol.us_query = shortest.max(2);
        Some(protocol.us_query)
    }

    /// The protocol these flags ask for, with `epsilon` and `lambda` defaults given.
    pub fn protocol(&self, epsilon: f32, lambda: f32) -> Protocol {
        Protocol {
            frames: self.frames as usize,
            band: self.band,
            us_query: self.us_query.map_or(DEFAULT_US_QUERY, |n| n as usize),
            us_max_stretch: self.us_stretch,
            epsilon: self.epsilon.unwrap_or(epsilon),
            lambda: self.lambda.unwrap_or(lambda),
            unwrap: !self.no_unwrap,
            root_velocity: (!self.no_root_velocity).then(|| {
                let d = RootVelocity::DEFAULT;
                RootVelocity {
                    scale: self.root_velocity.unwrap_or(d.scale),
                    weight: self.root_velocity_weight.unwrap_or(d.weight),
                    epsilon: self.root_velocity_epsilon.unwrap_or(d.epsilon),
                    optional: self.root_velocity.is_none() && self.root.is_none(),
                }
            }),
            root: self.root.clone(),
        }
    }

    /// The paper's protocol with these flags: epsilon 10, lambda 128 unless given.
    pub fn paper(&self) -> Protocol {
        self.protocol(
            morphmatch_core::simplify::DEFAULT_EPSILON,
            morphmatch_core::emd::DEFAULT_LAMBDA,
        )
    }

    /// Per-joint weights for clips shaped like `clip`: the file, else the weighting.
    ///
    /// # Errors
    /// A bad weights file.
    pub fn joint_weights(&self, clip: &Clip) -> Result<Vec<f32>, Error> {
        Ok(match &self.weights {
            Some(p) => read_weights_file(p, clip.joint_names())?,
            None => weights::weights(
                clip.joint_names(),
                self.weighting.unwrap_or(weights::DEFAULT_WEIGHTING),
            ),
        })
    }

    /// A space for `metric` over clips shaped like `like`.
    ///
    /// # Errors
    /// As [`Space::new`], or a bad weights file.
    pub fn space(&self, metric: Metric, protocol: Protocol, like: &Clip) -> Result<Space, Error> {
        Space::new(metric, protocol, like, self.joint_weights(like)?)
    }
}

impl MatcherArgs {
    /// The matcher settings these flags give over the defaults (`templates build`).
    pub fn settings(&self) -> MatcherSettings {
        self.over(&MatcherSettings::default(), 0.0).0
    }

    /// The matcher settings these flags give over `base` (a pack's settings, at `fps`), and
    /// one line per flag that changes a setting of `base`: the setting, `base`'s value and the
    /// flag's.
    pub fn over(&self, base: &MatcherSettings, fps: f64) -> (MatcherSettings, Vec<String>) {
        let mut s = base.clone();
        let mut changed = Vec::new();
        let mut note = |name: &str, pack: String, flag: String| {
            changed.push(format!(
                "{name}: the pack records {pack}, the flag gives {flag}"
            ));
        };
        let compete = match (self.compete, self.no_compete) {
            (true, _) => Some(true),
            (_, true) => Some(false),
            _ => None,
        };
        let on_off = |b: bool| if b { "--compete" } else { "--no-compete" }.to_string();
        if let Some(c) = compete.filter(|&c| c != base.compete) {
            note("competition", on_off(base.compete), on_off(c));
            s.compete = c;
        }
        if let Some(h) = self.hold {
            let secs = |v: f64, frames: u32| format!("{v} s ({frames} frames)");
            let (was, now) = (base.hold_frames(fps), (h * fps).round() as u32);
            if now != was || fps == 0.0 && h != base.hold_s {
                note(
                    "hold",
                    secs(base.hold_s, was),
                    format!("--hold {}", secs(h, now)),
                );
            }
            s.hold_s = h;
        }
        if let Some(o) = self.overlap.filter(|&o| o != base.overlap) {
            note(
                "overlap",
                base.overlap.to_string(),
                format!("--overlap {o}"),
            );
            s.overlap = o;
        }
        if let Some(h) = self.hop.filter(|&h| h != base.hop) {
            note("hop", base.hop.to_string(), format!("--hop {h}"));
            s.hop = h;
        }
        if let Some(sc) = self.scales.as_ref().filter(|sc| **sc != base.scales) {
            let list = |v: &[f32]| v.iter().map(f32::to_string).collect::<Vec<_>>().join(",");
            note(
                "scales",
                list(&base.scales),
                format!("--scales {}", list(sc)),
            );
            s.scales = sc.clone();
        }
        let features = if self.batch {
            Some((true, None))
        } else if let Some(f) = self.refine {
            Some((false, Some(f)))
        } else if self.incremental {
            Some((false, None))
        } else {
            None
        };
        let mode = |(batch, refine): (bool, Option<f32>)| match (batch, refine) {
            (true, _) => "--batch".to_string(),
            (false, Some(f)) => format!("--refine {f}"),
            (false, None) => "--incremental".to_string(),
        };
        if let Some(f) = features.filter(|&f| f != (base.batch, base.refine)) {
            note("features", mode((base.batch, base.refine)), mode(f));
            (s.batch, s.refine) = f;
        }
        let gate = |g: f32| {
            if g == 0.0 {
                "0 (off)".to_string()
            } else {
                g.to_string()
            }
        };
        if let Some(g) = self.motion_gate.filter(|&g| g != base.motion_gate) {
            note(
                "motion gate",
                gate(base.motion_gate),
                format!("--motion-gate {}", gate(g)),
            );
            s.motion_gate = g;
        }
        let budget = |b: u32| {
            if b == 0 {
                "0 (none)".to_string()
            } else {
                b.to_string()
            }
        };
        if let Some(b) = self.budget.filter(|&b| b != base.budget) {
            note(
                "budget",
                budget(base.budget),
                format!("--budget {}", budget(b)),
            );
            s.budget = b;
        }
        (s, changed)
    }

    /// The matcher configuration these flags give over the defaults for a stream at `fps`,
    /// with the EMD metric.
    ///
    /// # Errors
    /// No scale, or more than the core's `MAX_SCALES`.
    pub fn config(&self, fps: f64) -> Result<MatcherConfig, Error> {
        self.settings().config(fps)
    }
}

impl MatchArgs {
    /// The spotting settings these flags give over the defaults.
    pub fn settings(&self) -> MatchSettings {
        self.settings_over(&MatcherSettings::default(), 0.0).0
    }

    /// The spotting settings these flags give over a pack's matcher settings (at `fps`), and
    /// the lines of [`MatcherArgs::over`].
    pub fn settings_over(&self, base: &MatcherSettings, fps: f64) -> (MatchSettings, Vec<String>) {
        let (matcher, changed) = self.matcher.over(base, fps);
        let settings = MatchSettings {
            metric: match self.metric {
                MetricArg::Emd => MatcherMetric::Emd,
                MetricArg::Spring => MatcherMetric::Spring,
            },
            threshold_scale: self.threshold_scale,
            matcher,
        };
        (settings, changed)
    }

    /// The spotting settings for `pack` (read from `path`): the pack's matcher settings, each
    /// flag given overriding its own. A flag that changes a setting a version 2 pack records
    /// says so on stderr, one line each (`morphmatch: PACK: hop: the pack records 4, the flag
    /// gives --hop 2`); a version 1 pack records none, its settings are the defaults.
    pub fn for_pack(&self, pack: &Pack<'_, TEMPLATES>, path: &Path) -> MatchSettings {
        let fps = f64::from(pack.fps());
        let base = MatcherSettings::from_pack(&pack.settings(), fps);
        let (settings, changed) = self.settings_over(&base, fps);
        if pack.version() >= 2 {
            for line in changed {
                eprintln!("morphmatch: {}: {line}", path.display());
            }
        }
        settings
    }
}

/// The matcher configuration of the spotting flags over the defaults, for a stream at `fps`.
///
/// # Errors
/// No scale, or more than the core's `MAX_SCALES`.
pub fn matcher_config(m: &MatchArgs, fps: f64) -> Result<MatcherConfig, Error> {
    m.settings().config(fps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flag_defaults_are_the_spotting_defaults() {
        assert_eq!(MatchArgs::default().settings(), MatchSettings::default());
    }

    fn args(flags: &[&str]) -> MatchArgs {
        #[derive(clap::Parser)]
        struct Only {
            #[command(flatten)]
            m: MatchArgs,
        }
        let argv = std::iter::once("morphmatch").chain(flags.iter().copied());
        <Only as clap::Parser>::try_parse_from(argv).unwrap().m
    }

    #[test]
    fn flags_override_a_packs_settings_and_name_each_change() {
        let pack = MatcherSettings {
            compete: false,
            hold_s: 0.5,
            hop: 4,
            scales: vec![1.0],
            refine: Some(0.5),
            motion_gate: 0.0,
            budget: 1800,
            ..MatcherSettings::default()
        };
        let (same, changed) = args(&[]).settings_over(&pack, 30.0);
        assert_eq!((same.matcher, changed), (pack.clone(), vec![]));
        // A flag equal to the pack's setting changes nothing and says nothing.
        let (_, changed) =
            args(&["--hop", "4", "--no-compete", "--budget", "1800"]).settings_over(&pack, 30.0);
        assert!(changed.is_empty(), "{changed:?}");
        let (s, changed) = args(&[
            "--hop",
            "2",
            "--compete",
            "--hold",
            "0.3",
            "--overlap",
            "0.5",
            "--scales",
            "0.8,1",
            "--incremental",
            "--motion-gate",
            "2",
            "--budget",
            "0",
        ])
        .settings_over(&pack, 30.0);
        assert_eq!(
            changed,
            [
                "competition: the pack records --no-compete, the flag gives --compete",
                "hold: the pack records 0.5 s (15 frames), the flag gives --hold 0.3 s (9 frames)",
                "overlap: the pack records 0, the flag gives --overlap 0.5",
                "hop: the pack records 4, the flag gives --hop 2",
                "scales: the pack records 1, the flag gives --scales 0.8,1",
                "features: the pack records --refine 0.5, the flag gives --incremental",
                "motion gate: the pack records 0 (off), the flag gives --motion-gate 2",
                "budget: the pack records 1800, the flag gives --budget 0 (none)",
            ]
        );
        let m = s.matcher;
        assert_eq!(
            (m.compete, m.hop, m.refine, m.motion_gate, m.budget),
            (true, 2, None, 2.0, 0)
        );
        assert_eq!(m.scales, [0.8, 1.0]);
        let (s, changed) = args(&["--batch"]).settings_over(&pack, 30.0);
        assert_eq!((s.matcher.batch, s.matcher.refine), (true, None));
        assert_eq!(
            changed,
            ["features: the pack records --refine 0.5, the flag gives --batch"]
        );
    }

    #[test]
    fn ranged_checks_the_interval_and_names_it() {
        let fraction = ranged::<f32>("a fraction", Interval::open_closed(0.0, 1.0));
        assert_eq!(fraction("1"), Ok(1.0));
        assert_eq!(
            fraction("0").unwrap_err(),
            "\"0\" is not a fraction in (0, 1]"
        );
        let band = ranged::<f32>("a fraction", Interval::closed(0.0, 1.0));
        assert_eq!(band("0"), Ok(0.0));
        let n = ranged::<f64>("a number", Interval::NON_NEGATIVE);
        assert_eq!(n("-1").unwrap_err(), "\"-1\" is not a number >= 0");
        assert!(n("inf").is_err() && n("NaN").is_err());
        let p = ranged::<f64>("a number", Interval::POSITIVE);
        assert_eq!(p("0").unwrap_err(), "\"0\" is not a number > 0");
        assert_eq!(motion_gate("0"), Ok(0.0));
        assert!(motion_gate("0.5").is_err());
    }
}
