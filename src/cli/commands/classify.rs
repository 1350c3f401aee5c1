//! `morphmatch classify --train TRAIN [--test TEST]`: 1-NN classification under ED, DTW or EMD,
//! with accuracy and a confusion matrix; without `--test`, leave-one-out on the training set.
//!
//! Sets are UCR archive files ([`crate::io::formats::ucr`]) or manifests. A UCR set may have several
//! channels: the files of one `--train` (a comma list, or the flag repeated) are aligned channels
//! of one set (UWave's X, Y, Z), packed three to a linear joint, so UWave's three axes become one
//! 3-D joint; `--test` takes as many files, in the same order.
//!
//! ## UCR defaults (measured: docs/measurements.md)
//!
//! UCR series are compared at one length: every series (training and test) is resampled to the
//! longest one's length (equal-length sets are unchanged), and `--frames` applies to manifests
//! only. EMD needs a Douglas-Peucker tolerance and a time scale in the data's units, where the
//! paper's 10 degrees and 128 mean nothing: by default epsilon is `--epsilon-std` times the
//! training values' pooled standard deviation (0.2), and lambda `--lambda-std` times that
//! deviation times the series length (0.03): time `t` runs over [0, 1], so one frame of time
//! then costs 0.03 deviations in the ground distance (paper eq. 3), as a frame costs one degree
//! in the paper's setting. Both defaults were chosen by a sweep of leave-one-out accuracy on
//! UWave X (first 300 series) and GesturePebbleZ1 (docs/measurements.md, "Retrieval, evaluation, classification"). `--epsilon` and `--lambda` set the
//! values directly; `--select` chooses both by leave-one-out on the training set, from a grid
//! (the archive's variable-length sets do best with a smaller lambda than the default).
//! `--znorm` z-normalises every series first, as the archive's equal-length sets come.

use std::io::{self, Write};
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};
use serde_json::json;

use super::eval::Progress;
use crate::cli::args::ProtocolArgs;
use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::io::formats::{ucr, Layout, ReadOptions};
use crate::io::manifest;
use crate::json;
use crate::motion::Clip;
use crate::retrieval::eval::Confusion;
use crate::retrieval::metric::prepare_all;
use crate::retrieval::metric::{Matcher, Metric, Protocol};
use crate::retrieval::search::knn;

/// What the `--train` and `--test` files are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SetFormat {
    /// `.csv` is a manifest, anything else (`.tsv`, `.txt`, no extension) a UCR file.
    Auto,
    /// UCR archive text: label, then values.
    Ucr,
    /// A manifest: `file,start_frame,end_frame,label`.
    Manifest,
}

/// Arguments of `classify`.
#[derive(Debug, Args)]
pub struct ClassifyArgs {
    /// The training set: a UCR file or a manifest.
    ///
    /// Several UCR files (comma-separated, or the flag repeated) are aligned channels of one set,
    /// such as UWave's X, Y and Z files.
    #[arg(long, value_name = "TRAIN", value_delimiter = ',', required = true)]
    pub train: Vec<PathBuf>,

    /// The test set, shaped like the training set; left out, leave-one-out on the training set.
    #[arg(long, value_name = "TEST", value_delimiter = ',')]
    pub test: Vec<PathBuf>,

    /// The distance of the nearest-neighbour rule.
    #[arg(long, value_name = "METRIC", value_enum, default_value_t = Metric::Emd)]
    pub metric: Metric,

    /// What the set files are.
    #[arg(long, value_name = "FORMAT", value_enum, default_value_t = SetFormat::Auto)]
    pub format: SetFormat,

    /// UCR, EMD: the Douglas-Peucker tolerance as a multiple of the training values' standard
    /// deviation (when `--epsilon` is not given).
    #[arg(long, value_name = "F", default_value_t = DEFAULT_EPSILON_STD)]
    pub epsilon_std: f32,

    /// UCR, EMD: lambda as a multiple of the training values' standard deviation times the
    /// series length (when `--lambda` is not given).
    #[arg(long, value_name = "F", default_value_t = DEFAULT_LAMBDA_STD)]
    pub lambda_std: f32,

    /// UCR, EMD: choose `--epsilon-std` and `--lambda-std` by leave-one-out on the training set.
    ///
    /// The grid is epsilon-std 0.1, 0.2, 0.4 by lambda-std 0.001, 0.003, 0.01, 0.03, 0.1; the first best
    /// is kept (ties to the smaller values). Without `--test`, the accuracy reported is the
    /// best of the grid on the same series: an optimistic estimate.
    #[arg(long)]
    pub select: bool,

    /// UCR: z-normalise every series (each channel: minus its mean, over its deviation) first.
    ///
    /// The archive's equal-length sets (UWave, Cricket) come z-normalised; its variable-length
    /// gesture sets (AllGestureWiimote, GestureMidAir, GesturePebble, Pickup, Shake) do not.
    #[arg(long)]
    pub znorm: bool,

    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,

    /// Column layout preset of a manifest's motion files.
    #[arg(long, value_name = "LAYOUT", value_enum, default_value_t = Layout::Auto)]
    pub layout: Layout,

    /// How series are prepared and compared.
    #[command(flatten)]
    pub protocol: ProtocolArgs,
}

/// The default `--epsilon-std` (measured on the UCR gesture sets; docs/measurements.md).
pub const DEFAULT_EPSILON_STD: f32 = 0.2;
/// The default `--lambda-std` (measured on the UCR gesture sets; docs/measurements.md).
pub const DEFAULT_LAMBDA_STD: f32 = 0.03;

/// `--select`'s grid of `--epsilon-std` values.
pub const SELECT_EPSILON_STD: [f32; 3] = [0.1, 0.2, 0.4];
/// `--select`'s grid of `--lambda-std` values.
pub const SELECT_LAMBDA_STD: [f32; 5] = [0.001, 0.003, 0.01, 0.03, 0.1];

/// The UCR protocol: every series at the longest length, EMD's epsilon and lambda from the
/// training values' deviation (module docs), unless `--epsilon` and `--lambda` give them.
fn ucr_protocol(
    a: &ClassifyArgs,
    u: &ucr::UcrSet,
    longest: usize,
    epsilon_std: f32,
    lambda_std: f32,
) -> Protocol {
    let sd = u.std() as f32;
    let sd = if sd > 0.0 { sd } else { 1.0 };
    Protocol {
        frames: longest,
        ..a.protocol
            .protocol(epsilon_std * sd, lambda_std * sd * longest as f32)
    }
}

/// Leave-one-out 1-NN accuracy over prepared `items`.
fn leave_one_out(
    space: &crate::retrieval::metric::Space,
    items: &[crate::retrieval::metric::Prepared],
    labels: &[String],
) -> Result<f64, Error> {
    let mut m = Matcher::new();
    let mut confusion = Confusion::new(labels.iter());
    for i in 0..items.len() {
        let (hits, _) = knn(space, &mut m, items, &items[i], 1, Some(i), true)
            .map_err(|e| e.context(format!("query {}", i + 1)))?;
        if let Some(h) = hits.first() {
            confusion.add(&labels[i], &labels[h.index]);
        }
    }
    Ok(confusion.accuracy())
}

/// A labelled set read for classification.
#[derive(Debug)]
struct Set {
    labels: Vec<String>,
    clips: Vec<Clip>,
    ucr: Option<ucr::UcrSet>,
}

fn read_set(a: &ClassifyArgs, files: &[PathBuf]) -> Result<Set, Error> {
    let manifest = match a.format {
        SetFormat::Manifest => true,
        SetFormat::Ucr => false,
        SetFormat::Auto => {
            files.len() == 1
                && files[0]
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
        }
    };
    if manifest {
        if files.len() != 1 {
            return Err(Error::new("a manifest set is one file"));
        }
        let opts = ReadOptions {
            layout: a.layout,
            ..ReadOptions::default()
        };
        let segs = manifest::read(&files[0], &opts)?;
        Ok(Set {
            labels: segs.iter().map(|s| s.entry.label.clone()).collect(),
            clips: segs.into_iter().map(|s| s.clip).collect(),
            ucr: None,
        })
    } else {
        let mut s = ucr::read_channels(files)?;
        if a.znorm {
            s.z_normalise();
        }
        Ok(Set {
            labels: s.labels.clone(),
            clips: s.clips(),
            ucr: Some(s),
        })
    }
}

/// Run `classify`.
///
/// # Errors
/// Unreadable or misaligned sets, an unavailable metric, or a failure to write.
pub fn run(a: &ClassifyArgs) -> Result<u8, Error> {
    let train = read_set(a, &a.train)?;
    let test = if a.test.is_empty() {
        None
    } else {
        Some(read_set(a, &a.test)?)
    };
    if train.clips.len() < 2 && test.is_none() {
        return Err(Error::new("leave-one-out needs at least 2 training series"));
    }
    let longest = train
        .clips
        .iter()
        .chain(test.iter().flat_map(|t| &t.clips))
        .map(Clip::frame_count)
        .max()
        .unwrap_or(1);
    let mut grid = Vec::new();
    let (epsilon_std, lambda_std) = match &train.ucr {
        Some(u) if a.select && a.metric == Metric::Emd => {
            let mut best = (a.epsilon_std, a.lambda_std, -1.0f64);
            for &e in &SELECT_EPSILON_STD {
                for &l in &SELECT_LAMBDA_STD {
                    let p = ucr_protocol(a, u, longest, e, l);
                    let space = a.protocol.space(a.metric, p, &train.clips[0])?;
                    let items = prepare_all(&space, &train.clips)?;
                    let acc = leave_one_out(&space, &items, &train.labels)?;
                    grid.push((e, l, acc));
                    if acc > best.2 {
                        best = (e, l, acc);
                    }
                }
            }
            (best.0, best.1)
        }
        _ => (a.epsilon_std, a.lambda_std),
    };
    let protocol = match &train.ucr {
        Some(u) => ucr_protocol(a, u, longest, epsilon_std, lambda_std),
        None => a.protocol.paper(),
    };
    let space = a
        .protocol
        .space(a.metric, protocol.clone(), &train.clips[0])?;
    let t0 = Instant::now();
    let items = prepare_all(&space, &train.clips)?;
    let queries = match &test {
        Some(t) => prepare_all(&space, &t.clips)?,
        None => Vec::new(),
    };
    let prepare_s = t0.elapsed().as_secs_f64();
    let (qlabels, n) = match &test {
        Some(t) => (&t.labels, t.clips.len()),
        None => (&train.labels, train.clips.len()),
    };
    let mut confusion = Confusion::new(train.labels.iter().chain(qlabels));
    let mut m = Matcher::new();
    let mut bar = Progress::new(n, a.metric.name());
    let (mut computed, mut skipped) = (0usize, 0usize);
    let t1 = Instant::now();
    for i in 0..n {
        let (q, exclude) = match &test {
            Some(_) => (&queries[i], None),
            None => (&items[i], Some(i)),
        };
        let (hits, st) = knn(&space, &mut m, &items, q, 1, exclude, true)
            .map_err(|e| e.context(format!("query {}", i + 1)))?;
        computed += st.computed;
        skipped += st.skipped;
        if let Some(h) = hits.first() {
            confusion.add(&qlabels[i], &train.labels[h.index]);
        }
        bar.tick();
    }
    bar.finish();
    let classify_s = t1.elapsed().as_secs_f64();
    let mode = if test.is_some() {
        "test"
    } else {
        "leave-one-out"
    };
    let mut out = io::BufWriter::new(io::stdout().lock());
    let files = |f: &[PathBuf]| {
        f.iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
    };
    if a.json {
        let v = json!({
            "train": files(&a.train),
            "test": files(&a.test),
            "mode": mode,
            "metric": a.metric.name(),
            "series": n,
            "length": protocol.frames,
            "epsilon": json::f32(protocol.epsilon),
            "lambda": json::f32(protocol.lambda),
            "band": json::f32(protocol.band),
            "znorm": a.znorm,
            "selection": grid.iter().map(|&(e, l, acc)| json!({"epsilon_std": json::f32(e), "lambda_std": json::f32(l), "accuracy": acc})).collect::<Vec<_>>(),
            "accuracy": confusion.accuracy(),
            "classes": confusion.classes,
            "confusion": confusion.counts,
            "computed": computed,
            "skipped": skipped,
            "prepare_s": json::secs(prepare_s),
            "classify_s": json::secs(classify_s),
        });
        writeln!(out, "{v}")?;
    } else {
        writeln!(
            out,
            "{}: 1-NN {mode} by {}, {n} series{}: accuracy {:.4} ({} of {})",
            files(&a.train).join(","),
            a.metric,
            if a.metric == Metric::Emd {
                format!(", epsilon {}, lambda {}", protocol.epsilon, protocol.lambda)
            } else {
                String::new()
            },
            confusion.accuracy(),
            (0..confusion.classes.len())
                .map(|i| confusion.counts[i][i])
                .sum::<usize>(),
            confusion.total()
        )?;
        if !grid.is_empty() {
            writeln!(
                out,
                "epsilon-std {epsilon_std}, lambda-std {lambda_std}: the best of {} settings by leave-one-out on the training set",
                grid.len()
            )?;
        }
        writeln!(
            out,
            "{computed} distances computed, {skipped} skipped (lower bound or early abandoning); {:.2} s (+{:.2} s preparing)",
            classify_s, prepare_s
        )?;
        writeln!(out, "confusion (rows: true class, columns: predicted):")?;
        let w = confusion
            .classes
            .iter()
            .map(|c| c.len())
            .max()
            .unwrap_or(1)
            .max(4);
        write!(out, "{:>w$}", "")?;
        for c in &confusion.classes {
            write!(out, " {c:>w$}")?;
        }
        writeln!(out)?;
        for (i, c) in confusion.classes.iter().enumerate() {
            write!(out, "{c:>w$}")?;
            for v in &confusion.counts[i] {
                write!(out, " {v:>w$}")?;
            }
            writeln!(out)?;
        }
    }
    out.flush()?;
    Ok(EXIT_OK)
}
