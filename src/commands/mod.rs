//! The motion commands: `info`, `features`, `convert`, `search`, `eval`, `classify`, and the
//! reading flags they share.

pub mod classify;
pub mod convert;
pub mod embed;
pub mod eval;
pub mod eval_spot;
pub mod features;
pub mod info;
pub mod search;
pub mod spot;
pub mod templates;
pub mod watch;

use std::path::{Path, PathBuf};

use clap::Args;

use crate::error::Error;
use crate::formats::{read_path, Layout, ReadOptions};
use crate::motion::Clip;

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
    #[arg(long, value_name = "FPS", value_parser = positive_f64)]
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

fn positive_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a positive number")),
    }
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
