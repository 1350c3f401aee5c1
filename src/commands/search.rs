//! `morphmatch search --db MANIFEST_OR_DIR --query FILE`: the k nearest clips of a database to a
//! query clip under EMD, DTW or Uniform Scaling, with lower bounds skipping full computations
//! (see [`crate::retrieval`]); and the protocol flags that `search`, `eval` and `classify` share.

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

use super::ReadArgs;
use crate::cli::{EXIT_NOT_FOUND, EXIT_OK};
use crate::error::Error;
use crate::metric::{Matcher, Metric, Prepared, Protocol, RootVelocity, Space};
use crate::motion::Clip;
use crate::retrieval::{self, knn};
use crate::weights::{self, Weighting};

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
    #[arg(long, value_name = "FRACTION", default_value_t = 0.1, value_parser = fraction)]
    pub band: f32,

    /// Uniform Scaling: frames of the query's prefix compared.
    ///
    /// 128, as the paper; a clip shorter than this is an error.
    #[arg(long, value_name = "N", default_value_t = 128,
          value_parser = clap::value_parser!(u32).range(2..=(1 << 20)))]
    pub us_query: u32,

    /// Uniform Scaling: the largest stretch factor of a candidate's prefix.
    ///
    /// Keogh et al.'s setting here is 1.2.
    #[arg(long, value_name = "FACTOR", default_value_t = 1.2, value_parser = stretch)]
    pub us_stretch: f32,

    /// Douglas-Peucker tolerance for EMD, in the data's units (degrees for rotations).
    ///
    /// The paper's value is 10 (degrees). `classify` on UCR series defaults to a fraction of the
    /// data's standard deviation instead (see its `--epsilon-std`).
    #[arg(long, value_name = "E", value_parser = nonneg_f32)]
    pub epsilon: Option<f32>,

    /// The EMD ground distance's time scale lambda (paper eq. 3).
    ///
    /// 128 by default: the paper counted time in frames of a 128-frame clip.
    #[arg(long, value_name = "LAMBDA", value_parser = nonneg_f32)]
    pub lambda: Option<f32>,

    /// Do not unwrap angle channels within each clip.
    #[arg(long)]
    pub no_unwrap: bool,

    /// Joint weights file: `joint weight` lines, `#` comments; joints it omits keep the default.
    #[arg(long, value_name = "FILE")]
    pub weights: Option<PathBuf>,

    /// Default weights when no file is given.
    ///
    /// `uniform` is the default by measurement (see DESIGN.md); `perceptual` uses the detected
    /// skeleton's table.
    #[arg(long, value_name = "WEIGHTING", value_enum)]
    pub weighting: Option<Weighting>,

    /// Add the root's horizontal velocity in the body's heading frame as a pseudo-joint, scaled.
    ///
    /// SCALE multiplies the velocity (data units per second; CMU BVH: inches-like units) to make
    /// it comparable with the joints' degrees. Off by default: its value is being measured.
    #[arg(long, value_name = "SCALE", value_parser = nonneg_f32)]
    pub root_velocity: Option<f32>,

    /// The root-velocity pseudo-joint's weight.
    #[arg(long, value_name = "W", default_value_t = 1.0, value_parser = nonneg_f32,
          requires = "root_velocity")]
    pub root_velocity_weight: f32,
}

fn nonneg_f32(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a number >= 0")),
    }
}

fn fraction(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("{s:?} is not a fraction in [0, 1]")),
    }
}

fn stretch(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (1.0..=4.0).contains(&v) => Ok(v),
        _ => Err(format!("{s:?} is not a stretch factor in [1, 4]")),
    }
}

impl ProtocolArgs {
    /// The protocol these flags ask for, with `epsilon` and `lambda` defaults given.
    pub fn protocol(&self, epsilon: f32, lambda: f32) -> Protocol {
        Protocol {
            frames: self.frames as usize,
            band: self.band,
            us_query: self.us_query as usize,
            us_max_stretch: self.us_stretch,
            epsilon: self.epsilon.unwrap_or(epsilon),
            lambda: self.lambda.unwrap_or(lambda),
            unwrap: !self.no_unwrap,
            root_velocity: self.root_velocity.map(|scale| RootVelocity {
                scale,
                weight: self.root_velocity_weight,
            }),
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
            Some(p) => weights::read_weights_file(p, clip.joint_names())?,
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

/// Arguments of `search`.
#[derive(Debug, Args)]
pub struct SearchArgs {
    /// The database: a manifest (`file,start_frame,end_frame,label`) or a folder of motion files.
    ///
    /// In a folder, every file with an `--ext` extension, whole; its label is the sub-folder
    /// holding it, or its stem for a file directly in the folder.
    #[arg(long, value_name = "MANIFEST_OR_DIR")]
    pub db: PathBuf,

    /// The query motion file (`--start`/`--end` cut a range of it).
    #[arg(long, value_name = "FILE")]
    pub query: PathBuf,

    /// How many neighbours.
    #[arg(short, long, value_name = "K", default_value_t = 10,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub k: u32,

    /// The distance.
    ///
    /// `emd` (the paper's method), `dtw` (banded, LB_Keogh prunes), `us` (Uniform Scaling).
    #[arg(long, value_name = "METRIC", value_enum, default_value_t = Metric::Emd)]
    pub metric: Metric,

    /// Compute every distance (no lower bounds, no abandoning): for checking the pruned answer.
    #[arg(long)]
    pub exhaustive: bool,

    /// Motion file extensions taken from a database folder, comma-separated.
    #[arg(
        long,
        value_name = "EXTS",
        value_delimiter = ',',
        default_value = "bvh,amc"
    )]
    pub ext: Vec<String>,

    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,

    /// How clips are prepared and compared.
    #[command(flatten)]
    pub protocol: ProtocolArgs,

    /// How to read the query (and the database's files, range flags aside).
    #[command(flatten)]
    pub read: ReadArgs,
}

/// Prepare every clip under `space`.
///
/// # Errors
/// The first clip that fails, named.
pub fn prepare_all<'a>(
    space: &Space,
    clips: impl IntoIterator<Item = &'a Clip>,
) -> Result<Vec<Prepared>, Error> {
    clips.into_iter().map(|c| space.prepare(c)).collect()
}

/// Run `search`.
///
/// # Errors
/// Unreadable files, clips of another skeleton, an unavailable metric, or a failure to write.
pub fn run(a: &SearchArgs) -> Result<u8, Error> {
    let opts = a.read.options();
    let db = retrieval::load(&a.db, &opts, &a.ext)?;
    let query = a.read.read(&a.query)?;
    let like = db.first().map_or(&query, |i| &i.clip);
    let space = a.protocol.space(a.metric, a.protocol.paper(), like)?;
    let t0 = Instant::now();
    let items = prepare_all(&space, db.iter().map(|i| &i.clip))?;
    let q = space.prepare(&query)?;
    let prepare_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let mut m = Matcher::new();
    let (hits, stats) = knn(
        &space,
        &mut m,
        &items,
        &q,
        a.k as usize,
        None,
        !a.exhaustive,
    )?;
    let search_s = t1.elapsed().as_secs_f64();
    write_hits(a, &db, &hits, stats, prepare_s, search_s)?;
    Ok(if hits.is_empty() {
        EXIT_NOT_FOUND
    } else {
        EXIT_OK
    })
}

fn write_hits(
    a: &SearchArgs,
    db: &[retrieval::Item],
    hits: &[retrieval::Hit],
    stats: retrieval::SearchStats,
    prepare_s: f64,
    search_s: f64,
) -> Result<(), Error> {
    let mut out = io::BufWriter::new(io::stdout().lock());
    let qname = display(&a.query, a.read.start, a.read.end);
    if a.json {
        let v = serde_json::json!({
            "query": qname,
            "db": a.db.display().to_string(),
            "metric": a.metric.name(),
            "k": a.k,
            "database_size": db.len(),
            "computed": stats.computed,
            "skipped": stats.skipped,
            "prepare_s": prepare_s,
            "search_s": search_s,
            "hits": hits.iter().enumerate().map(|(r, h)| serde_json::json!({
                "rank": r + 1,
                "name": db[h.index].name,
                "label": db[h.index].label,
                "distance": h.distance,
            })).collect::<Vec<_>>(),
        });
        writeln!(out, "{v}")?;
    } else {
        writeln!(
            out,
            "{qname}: {} nearest of {} by {} ({} computed, {} skipped by a lower bound or abandoned; {:.1} ms)",
            hits.len(),
            db.len(),
            a.metric,
            stats.computed,
            stats.skipped,
            search_s * 1e3
        )?;
        for (r, h) in hits.iter().enumerate() {
            let it = &db[h.index];
            writeln!(
                out,
                "{:>4}  {:>12.3}  {:<12} {}",
                r + 1,
                h.distance,
                it.label,
                it.name
            )?;
        }
    }
    out.flush()?;
    Ok(())
}

fn display(p: &Path, s: Option<usize>, e: Option<usize>) -> String {
    match (s, e) {
        (None, None) => p.display().to_string(),
        _ => format!(
            "{}[{}..{}]",
            p.display(),
            s.unwrap_or(0),
            e.map_or_else(String::new, |e| e.to_string())
        ),
    }
}
