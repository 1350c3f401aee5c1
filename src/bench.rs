//! Benchmark commands that print figures (`morphmatch bench ...`).
//!
//! `bench emd` times the core's exact EMD on random problems of the kind the peers were measured
//! on (issue 2): per side n points with all four coordinates uniform in [0, 100), lambda 1, masses
//! uniform in (0, 1] normalised to sum 1; the median time per call over many problems.

use std::hint::black_box;
use std::io::{self, Write};
use std::time::Instant;

use clap::{Args, Subcommand};
use morphmatch_core::{EmdSolver, Feature, Ground, JointKind};

use crate::cli::{Error, EXIT_OK};

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Median time per EMD call on random problems, per problem size.
    Emd(EmdArgs),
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
    }
}

/// A random feature set of `n` points as in the issue: coordinates uniform in [0, 100), masses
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

/// Median microseconds per EMD call for each size.
pub fn time_emd(sizes: &[u16], problems: u32, seed: u64) -> Result<Vec<(u16, f64)>, Error> {
    let mut rng = fastrand::Rng::with_seed(seed);
    let mut solver = Box::new(EmdSolver::<128>::new());
    let ground = Ground {
        lambda: 1.0,
        kind: JointKind::Linear,
    };
    let mut out = Vec::with_capacity(sizes.len());
    for &n in sizes {
        let n = usize::from(n);
        // Enough repetitions that one timing spans about 20 µs or more.
        let reps = (2000 / (n * n)).clamp(1, 200);
        let mut times = Vec::with_capacity(problems as usize);
        for _ in 0..problems {
            let a = random_features(&mut rng, n);
            let b = random_features(&mut rng, n);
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
        out.push((n as u16, times[times.len() / 2]));
    }
    Ok(out)
}

fn emd(a: &EmdArgs) -> Result<u8, Error> {
    let rows = time_emd(&a.sizes, a.problems, a.seed)?;
    let mut w = io::stdout().lock();
    if a.json {
        let map: serde_json::Map<String, serde_json::Value> = rows
            .iter()
            .map(|&(n, us)| (n.to_string(), serde_json::json!(round3(us))))
            .collect();
        writeln!(w, "{}", serde_json::json!({ "emd_us": map }))?;
    } else {
        writeln!(w, "{:>6}  {:>12}", "n = m", "median µs")?;
        for (n, us) in rows {
            writeln!(w, "{n:>6}  {us:>12.3}")?;
        }
    }
    Ok(EXIT_OK)
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}
