//! `morphmatch features FILE`: the Douglas-Peucker key points of each joint (angles unwrapped
//! first, optionally resampled), their count and the features `<x, y, z, t, m>` (docs/design.md,
//! "Feature"), with the joint weights in use.

use std::io::{self, Write};
use std::path::PathBuf;

use clap::Args;
use morphmatch_core::motion::JointKind;
use morphmatch_core::simplify::DEFAULT_EPSILON;

use crate::cli::args::{ranged, Interval, ReadArgs};
use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::io::formats::weights::read_weights_file;
use crate::json;
use crate::motion::weights::{self, Weighting};

/// Arguments of `features`.
#[derive(Debug, Args)]
pub struct FeaturesArgs {
    /// A motion file (`-` reads standard input).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,

    /// Douglas-Peucker tolerance, in the data's units (degrees for rotations).
    ///
    /// The paper's value is 10.
    #[arg(long, value_name = "E", default_value_t = DEFAULT_EPSILON, value_parser = ranged::<f32>("a number", Interval::NON_NEGATIVE))]
    pub epsilon: f32,

    /// Resample the clip to N frames first (the paper uses 128 for retrieval).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=(1 << 24)))]
    pub frames: Option<u32>,

    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,

    /// Joint weights file: `joint weight` lines, `#` comments; joints it omits keep the default.
    #[arg(long, value_name = "FILE")]
    pub weights: Option<PathBuf>,

    /// Default weights when no file is given.
    ///
    /// `uniform` is the default by measurement (docs/design.md); `perceptual` uses the detected
    /// skeleton's table.
    #[arg(long, value_name = "WEIGHTING", value_enum)]
    pub weighting: Option<Weighting>,

    /// Do not unwrap angle channels before simplifying.
    #[arg(long)]
    pub no_unwrap: bool,

    /// How to read the file.
    #[command(flatten)]
    pub read: ReadArgs,
}

/// Run `features`.
///
/// # Errors
/// A bad file, weights file, or a failure to write.
pub fn run(a: &FeaturesArgs) -> Result<u8, Error> {
    let mut clip = a.read.read(&a.file)?;
    let name = a.file.display().to_string();
    if !a.no_unwrap {
        clip.unwrap_angles();
    }
    if let Some(n) = a.frames {
        clip = clip
            .resample(n as usize)
            .map_err(|e| Error::new(e).context(name.clone()))?;
    }
    let w = match &a.weights {
        Some(p) => read_weights_file(p, clip.joint_names())?,
        None => weights::weights(
            clip.joint_names(),
            a.weighting.unwrap_or(weights::DEFAULT_WEIGHTING),
        ),
    };
    let feats = clip
        .features(a.epsilon)
        .map_err(|e| Error::new(e).context(name.clone()))?;
    let stdout = io::stdout();
    let mut out = io::BufWriter::new(stdout.lock());
    let total: usize = feats.iter().map(Vec::len).sum();
    if a.json {
        let joints: Vec<_> = clip
            .joint_names()
            .iter()
            .zip(clip.kinds())
            .zip(&feats)
            .zip(&w)
            .map(|(((n, k), f), w)| {
                serde_json::json!({
                    "name": n,
                    "kind": if *k == JointKind::Angle { "angle" } else { "linear" },
                    "weight": json::f32(*w),
                    "count": f.len(),
                    "features": f.iter().map(json::feature).collect::<Vec<_>>(),
                })
            })
            .collect();
        let v = serde_json::json!({
            "file": name,
            "frames": clip.frame_count(),
            "fps": json::f64(clip.fps()),
            "epsilon": json::f32(a.epsilon),
            "key_points": total,
            "joints": joints,
        });
        writeln!(out, "{v}")?;
    } else {
        writeln!(
            out,
            "{name}: {} joints, {} frames, epsilon {}, {total} key points",
            clip.joint_count(),
            clip.frame_count(),
            a.epsilon
        )?;
        for ((n, f), w) in clip.joint_names().iter().zip(&feats).zip(&w) {
            writeln!(out, "{n}: {} key points, weight {w}", f.len())?;
            for f in f {
                writeln!(
                    out,
                    "  t {:.4}  m {:.4}  p {} {} {}",
                    f.t, f.m, f.p[0], f.p[1], f.p[2]
                )?;
            }
        }
    }
    out.flush()?;
    Ok(EXIT_OK)
}
