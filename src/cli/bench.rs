//! Benchmark commands that print figures (`morphmatch bench ...`).
//!
//! `bench emd` times the core's exact EMD on random problems of the kind published peers are measured
//! on: per side n points with all four coordinates uniform in [0, 100), lambda 1, masses
//! uniform in (0, 1] normalised to sum 1; the median time per call over many problems. A second
//! column times problems shaped like motion features: per side n key points of a random walk in
//! three angles (steps of up to 20 degrees), `t` evenly spaced over [0, 1], masses by the
//! feature rule (half of each neighbouring segment), the paper's lambda 128, angle channels.
//!
//! `bench dtw` times the core's banded DTW the way published peers are measured: two
//! random series of `len` frames, one linear joint of `channels` channels (the rest padded with
//! 0) uniform in [0, 100), weight 1, Sakoe-Chiba radius `radius`, no abandoning bound; the median
//! over pairs of the best of three timed repetitions.

use std::hint::black_box;
use std::io::{self, Write};
use std::time::Instant;

use clap::{Args, Subcommand};
use morphmatch_core::dtw::{self, FrameMetric};
use morphmatch_core::{EmdSolver, Feature, Ground, JointKind, Sample};

use crate::cli::args::{ranged, Interval};
use crate::cli::EXIT_OK;
use crate::error::Error;

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Median time per EMD call on random problems, per problem size.
    Emd(EmdArgs),
    /// Median time per banded DTW call on random series pairs.
    Dtw(DtwArgs),
    /// Per-frame cost of the streaming matcher on the bundled clips, and matcher sizes.
    Spot(SpotBenchArgs),
    /// Latency of `morphmatch watch`: a frame written into its stdin to its event line (p50, p99).
    Latency(crate::cli::latency::LatencyArgs),
    /// Memory of an hour-long `morphmatch watch` (peak RSS after a minute and at the end), and
    /// its events against `spot`'s.
    Soak(crate::cli::soak::SoakArgs),
}

/// Arguments of `bench spot`.
#[derive(Debug, Args)]
pub struct SpotBenchArgs {
    /// Evaluate every N frames (1: every frame, the worst case).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub hop: u32,

    /// Templates: one-second cuts spread over each bundled clip (three a clip, more when K
    /// needs them), up to this many.
    ///
    /// Up to 24, three cuts a clip; 64 (the desktop matcher's capacity) takes eight.
    #[arg(long, value_name = "K", default_value_t = 16, value_parser = clap::value_parser!(u16).range(1..=64))]
    pub templates: u16,

    /// Events compete as `spot` lets them by default (a hold of 0.5 s, any contact of
    /// windows: the pack settings' defaults).
    #[arg(long)]
    pub compete: bool,

    /// Refined features: the simplifiers at F times epsilon, each window simplified again at
    /// epsilon (as `spot --refine`).
    #[arg(long, value_name = "F", value_parser = ranged::<f32>("a fraction", Interval::open_closed(0.0, 1.0)), conflicts_with = "batch")]
    pub refine: Option<f32>,

    /// Window features by batch Douglas-Peucker over the raw window (as `spot --batch`).
    #[arg(long)]
    pub batch: bool,

    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `bench dtw`.
#[derive(Debug, Args)]
pub struct DtwArgs {
    /// Frames of each series.
    ///
    /// Both series of a pair have this many frames (the paper resamples clips to 128).
    #[arg(long, value_name = "FRAMES", default_value_t = 128,
          value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub len: u32,

    /// Sakoe-Chiba radius in frames.
    ///
    /// Cells with |i - j| above it are outside the band; 13 is the paper's 10% of 128.
    #[arg(long, value_name = "FRAMES", default_value_t = 13)]
    pub radius: u32,

    /// Channels of the single joint, 1 to 3.
    ///
    /// The frame distance is the Euclidean distance over these channels; unused ones are 0.
    #[arg(long, value_name = "N", default_value_t = 3,
          value_parser = clap::value_parser!(u8).range(1..=3))]
    pub channels: u8,

    /// Random series pairs.
    ///
    /// Each pair is timed three times and the fastest kept; the figure is the median over pairs.
    #[arg(long, value_name = "N", default_value_t = 400,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub pairs: u32,

    /// Seed of the random series.
    #[arg(long, value_name = "SEED", default_value_t = 1)]
    pub seed: u64,

    /// Print one JSON object `{"dtw_us": ...}` instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `bench emd`.
#[derive(Debug, Args)]
pub struct EmdArgs {
    /// Problem sizes (points per side), comma-separated.
    ///
    /// Each size n times EMD between two random sets of n points; at most 128.
    #[arg(long, value_name = "SIZES", value_delimiter = ',', default_value = "2,4,8,16,32,64",
          value_parser = clap::value_parser!(u16).range(1..=128))]
    pub sizes: Vec<u16>,

    /// Random problems per size.
    ///
    /// Each problem is solved several times and the fastest repetition kept; the reported figure
    /// is the median over problems.
    #[arg(long, value_name = "N", default_value_t = 400,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub problems: u32,

    /// Seed of the random problems.
    #[arg(long, value_name = "SEED", default_value_t = 1)]
    pub seed: u64,

    /// Print one JSON object `{"emd_us": {"2": ..., ...}}` instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Run a benchmark command.
pub fn run(cmd: BenchCommand) -> Result<u8, Error> {
    match cmd {
        BenchCommand::Emd(a) => emd(&a),
        BenchCommand::Dtw(a) => dtw(&a),
        BenchCommand::Spot(a) => spot(&a),
        BenchCommand::Latency(a) => crate::cli::latency::run(&a),
        BenchCommand::Soak(a) => crate::cli::soak::run(&a),
    }
}

/// A random feature set of `n` points as `bench emd` times them: coordinates uniform in [0, 100), masses
/// uniform in (0, 1] normalised.
pub fn random_features(rng: &mut fastrand::Rng, n: usize) -> Vec<Feature> {
    let mut v: Vec<Feature> = (0..n)
        .map(|_| {
            let mut c = || rng.f32() * 100.0;
            Feature::new([c(), c(), c()], c(), 1.0 - rng.f32())
        })
        .collect();
    let total: f32 = v.iter().map(|f| f.m).sum();
    v.iter_mut().for_each(|f| f.m /= total);
    v
}

/// A feature set shaped like a joint's key points: a random walk in three angles (steps uniform
/// in [-20, 20) degrees), `t = i / (n - 1)`, masses half of each neighbouring segment.
pub fn walk_features(rng: &mut fastrand::Rng, n: usize) -> Vec<Feature> {
    let mut p = [0.0f32; 3];
    let last = n.saturating_sub(1).max(1) as f32;
    (0..n)
        .map(|i| {
            p.iter_mut().for_each(|v| *v += (rng.f32() - 0.5) * 40.0);
            let m = if i == 0 || i + 1 == n { 0.5 } else { 1.0 } / last;
            Feature::new(p, i as f32 / last, m)
        })
        .collect()
}

/// The two problem families of `bench emd`.
#[derive(Debug, Clone, Copy)]
pub enum Family {
    /// The peers' random problems: coordinates uniform in [0, 100), lambda 1.
    Uniform,
    /// Motion-feature-like problems: [`walk_features`], lambda 128, angles.
    Features,
}

/// Median microseconds per EMD call for each size: (size, uniform problems, feature-like ones).
///
/// Each size is solved by a solver of capacity 16, 64 or 128, the smallest that holds it, as a
/// caller sizes its solver to its data (the solver's fixed arrays are sized by its capacity).
pub fn time_emd(sizes: &[u16], problems: u32, seed: u64) -> Result<Vec<(u16, f64, f64)>, Error> {
    let mut rng = fastrand::Rng::with_seed(seed);
    let mut s16 = Box::new(EmdSolver::<16>::new());
    let mut s64 = Box::new(EmdSolver::<64>::new());
    let mut s128 = Box::new(EmdSolver::<128>::new());
    let mut out = Vec::with_capacity(sizes.len());
    for &n in sizes {
        let mut us = [0.0; 2];
        for (u, family) in us.iter_mut().zip([Family::Uniform, Family::Features]) {
            *u = match n {
                0..=16 => time_size(&mut s16, &mut rng, n.into(), problems, family)?,
                17..=64 => time_size(&mut s64, &mut rng, n.into(), problems, family)?,
                _ => time_size(&mut s128, &mut rng, n.into(), problems, family)?,
            };
        }
        out.push((n, us[0], us[1]));
    }
    Ok(out)
}

/// Median microseconds per call for problems of `n` points a side.
fn time_size<const N: usize>(
    solver: &mut EmdSolver<N>,
    rng: &mut fastrand::Rng,
    n: usize,
    problems: u32,
    family: Family,
) -> Result<f64, Error> {
    let ground = match family {
        Family::Uniform => Ground {
            lambda: 1.0,
            kind: JointKind::Linear,
        },
        Family::Features => Ground {
            lambda: morphmatch_core::emd::DEFAULT_LAMBDA,
            kind: JointKind::Angle,
        },
    };
    let set = |rng: &mut fastrand::Rng| match family {
        Family::Uniform => random_features(rng, n),
        Family::Features => walk_features(rng, n),
    };
    // Enough repetitions that one timing spans about 20 µs or more.
    let reps = (2000 / (n * n)).clamp(1, 200);
    let mut times = Vec::with_capacity(problems as usize);
    for _ in 0..problems {
        let a = set(rng);
        let b = set(rng);
        solver
            .emd(&a, &b, &ground)
            .map_err(|e| Error::new(e).context("emd"))?;
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t0 = Instant::now();
            for _ in 0..reps {
                black_box(solver.emd(black_box(&a), black_box(&b), &ground).ok());
            }
            best = best.min(t0.elapsed().as_secs_f64() * 1e6 / reps as f64);
        }
        times.push(best);
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

fn emd(a: &EmdArgs) -> Result<u8, Error> {
    let rows = time_emd(&a.sizes, a.problems, a.seed)?;
    let mut w = io::stdout().lock();
    if a.json {
        let map =
            |pick: fn(&(u16, f64, f64)) -> f64| -> serde_json::Map<String, serde_json::Value> {
                rows.iter()
                    .map(|r| (r.0.to_string(), serde_json::json!(round3(pick(r)))))
                    .collect()
            };
        writeln!(
            w,
            "{}",
            serde_json::json!({ "emd_us": map(|r| r.1), "emd_features_us": map(|r| r.2) })
        )?;
    } else {
        writeln!(
            w,
            "{:>6}  {:>12}  {:>12}",
            "n = m", "median µs", "features µs"
        )?;
        for (n, us, fus) in rows {
            writeln!(w, "{n:>6}  {us:>12.3}  {fus:>12.3}")?;
        }
    }
    Ok(EXIT_OK)
}

/// Median microseconds per banded DTW call between random series of `len` frames, one linear
/// joint of `channels` channels uniform in [0, 100) (the rest 0), weight 1.
pub fn time_dtw(
    len: usize,
    radius: usize,
    channels: usize,
    pairs: u32,
    seed: u64,
) -> Result<f64, Error> {
    let mut rng = fastrand::Rng::with_seed(seed);
    let metric = FrameMetric::new(&[1.0], &[JointKind::Linear]);
    let mut scratch = vec![0.0f32; 2 * (len + 1)];
    let series = |rng: &mut fastrand::Rng| -> Vec<Sample> {
        (0..len)
            .map(|_| {
                let mut s = [0.0f32; 3];
                s[..channels]
                    .iter_mut()
                    .for_each(|v| *v = rng.f32() * 100.0);
                s
            })
            .collect()
    };
    // Enough repetitions that one timing spans about 50 µs or more.
    let cells = len * (2 * radius.min(len) + 1);
    let reps = (20_000 / cells.max(1)).clamp(1, 1000);
    let mut times = Vec::with_capacity(pairs as usize);
    for _ in 0..pairs {
        let (a, b) = (series(&mut rng), series(&mut rng));
        dtw::dtw(&a, &b, &metric, radius, f32::INFINITY, &mut scratch)
            .map_err(|e| Error::new(e).context("dtw"))?;
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t0 = Instant::now();
            for _ in 0..reps {
                black_box(
                    dtw::dtw(
                        black_box(&a),
                        black_box(&b),
                        &metric,
                        radius,
                        f32::INFINITY,
                        &mut scratch,
                    )
                    .ok(),
                );
            }
            best = best.min(t0.elapsed().as_secs_f64() * 1e6 / reps as f64);
        }
        times.push(best);
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

fn dtw(a: &DtwArgs) -> Result<u8, Error> {
    let (len, radius) = (a.len as usize, a.radius as usize);
    let us = time_dtw(len, radius, usize::from(a.channels), a.pairs, a.seed)?;
    let mut w = io::stdout().lock();
    if a.json {
        writeln!(w, "{}", serde_json::json!({ "dtw_us": round3(us) }))?;
    } else {
        writeln!(
            w,
            "{:>6}  {:>6}  {:>8}  {:>12}",
            "len", "radius", "channels", "median µs"
        )?;
        writeln!(w, "{len:>6}  {radius:>6}  {:>8}  {us:>12.3}", a.channels)?;
    }
    Ok(EXIT_OK)
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// `bench spot`: 31-joint CMU frames at 120 Hz through a desktop matcher with templates cut from
/// the bundled clips (three one-second cuts from each, spread over it; threshold
/// 0.6 of the template's distance to its nearest other template), three scales; the time of each
/// `feed` call over all eight clips replayed back to back.
fn spot(a: &SpotBenchArgs) -> Result<u8, Error> {
    use crate::spotting::templates::{cut_templates, demo_clips, new_matcher, TemplateSet};
    use morphmatch_core::matcher::{FeatureMode, Matcher, MatcherConfig};
    use morphmatch_core::motion::Instant as At;

    let named = demo_clips()?;
    let k = usize::from(a.templates);
    let per_clip = k.div_ceil(named.len().max(1)).max(3);
    let set = cut_templates(&named, per_clip, k, 0.6)?;
    let clips: Vec<_> = named.into_iter().map(|(_, c)| c).collect();
    let first = &clips[0];
    let cfg = MatcherConfig {
        hop: a.hop,
        refine: a.refine,
        mode: if a.batch {
            FeatureMode::Batch
        } else {
            FeatureMode::Incremental
        },
        compete: if a.compete {
            morphmatch_core::pack::Settings::defaults(set.fps as f32)
                .config()
                .compete
        } else {
            None
        },
        ..MatcherConfig::default()
    };
    let features = match (a.batch, a.refine) {
        (true, _) => "batch".to_string(),
        (false, Some(f)) => format!("refined {f}"),
        (false, None) => "incremental".to_string(),
    };
    let mut m = new_matcher(&set, cfg)?;
    let mut times = Vec::new();
    let mut events = 0usize;
    let mut frame = vec![[0.0f32; 3]; first.joint_count()];
    let mut n = 0i64;
    for c in &clips {
        for i in 0..c.frame_count() {
            for (j, s) in frame.iter_mut().enumerate() {
                *s = c.series(j)[i];
            }
            let at = At::from_micros(n * 1_000_000 / 120);
            n += 1;
            let t0 = Instant::now();
            let r = m.feed(at, black_box(&frame));
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            events += r.map_err(Error::new)?.len();
        }
    }
    let stats = m.stats();
    times.sort_by(f64::total_cmp);
    let q = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    let desktop =
        std::mem::size_of::<crate::spotting::templates::DesktopMatcher<'_, TemplateSet>>();
    let micro = std::mem::size_of::<Matcher<'_, TemplateSet, 6, 256, 32, 8>>();
    let mut w = io::stdout().lock();
    if a.json {
        writeln!(
            w,
            "{}",
            serde_json::json!({
                "frames": times.len(), "joints": first.joint_count(), "templates": set.templates.len(),
                "scales": 3, "hop": a.hop, "features": features, "compete": a.compete, "events": events,
                "windows": stats.windows, "abandoned": stats.abandoned,
                "frame_us": {"median": round3(q(0.5)), "mean": round3(mean), "p90": round3(q(0.9)),
                             "p99": round3(q(0.99)), "max": round3(q(1.0))},
                "matcher_bytes": {"desktop": desktop, "micro_6j_256f_32p_8t": micro},
            })
        )?;
    } else {
        writeln!(
            w,
            "{} frames, {} joints, {} templates x 3 scales, hop {}, {features} features, {}: {} events; {} windows, {} abandoned by the bounds",
            times.len(),
            first.joint_count(),
            set.templates.len(),
            a.hop,
            if a.compete { "competition" } else { "no competition" },
            events,
            stats.windows,
            stats.abandoned
        )?;
        writeln!(
            w,
            "µs per frame: median {:.1}  mean {:.1}  p90 {:.1}  p99 {:.1}  max {:.1}  (a 120 Hz frame lasts 8333)",
            q(0.5),
            mean,
            q(0.9),
            q(0.99),
            q(1.0)
        )?;
        writeln!(w, "matcher state: desktop {desktop} bytes; micro (6 joints, 256 frames, 32 points, 8 templates, no raw ring) {micro} bytes")?;
    }
    Ok(EXIT_OK)
}
