//! `morphmatch tour`: a short tour of the bundled clips.
//!
//! It reads the bundled CMU clips (`data/cmu-demo`), resamples each to the
//! paper's 128 frames, prints its Douglas-Peucker key points, then the EMD motion distance
//! (paper eq. 1, epsilon 10, lambda 128, default weights) between every pair and each clip's
//! nearest neighbour. Every figure is computed here, from the files.

use std::io::{self, Write};
use std::path::Path;
use std::time::Instant;

use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::io::cmu_demo_dir;
use crate::io::formats::{read_path, ReadOptions};
use crate::motion::weights::default_weights;
use crate::retrieval::compare::{Comparer, MotionFeatures};

/// Frames per clip, as in the paper.
const FRAMES: usize = 128;

/// One bundled clip: name, label, its features.
struct Demo {
    name: String,
    label: String,
    frames: usize,
    features: MotionFeatures,
    weights: Vec<f32>,
}

/// `clip,file,group,...` rows of `labels.csv` (quoted fields hold commas, so only the first three
/// plain fields are used).
fn labels(dir: &Path) -> Result<Vec<(String, String)>, Error> {
    let path = dir.join("labels.csv");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Error::new(e).context(path.display().to_string()))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.splitn(4, ',').collect();
        if f.len() < 3 {
            return Err(
                Error::new(format!("expected clip,file,group,..., found {line:?}"))
                    .context(format!("{}:{}:1", path.display(), k + 1)),
            );
        }
        out.push((f[1].to_string(), f[2].to_string()));
    }
    Ok(out)
}

/// Run the tour.
pub fn run() -> Result<u8, Error> {
    let dir = cmu_demo_dir();
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "morphmatch: a tour of the bundled clips in {}",
        dir.display()
    )?;
    writeln!(
        out,
        "(CMU motion capture; each clip resampled to {FRAMES} frames, Douglas-Peucker epsilon 10, lambda 128)\n"
    )?;
    let mut demos = Vec::new();
    for (file, label) in labels(&dir)? {
        let path = dir.join(&file);
        let clip = read_path(&path, &ReadOptions::default())?;
        let frames = clip.frame_count();
        let clip = clip
            .resample(FRAMES)
            .map_err(|e| Error::new(e).context(file.clone()))?;
        let features =
            MotionFeatures::paper(&clip).map_err(|e| Error::new(e).context(file.clone()))?;
        let weights = default_weights(&clip);
        let name = file.trim_end_matches(".bvh").to_string();
        demos.push(Demo {
            name,
            label,
            frames,
            features,
            weights,
        });
    }
    writeln!(
        out,
        "{:<8} {:<10} {:>7} {:>7}  key points per joint (mean, min-max)",
        "clip", "label", "frames", "joints"
    )?;
    for d in &demos {
        let counts: Vec<usize> = d.features.joints.iter().map(Vec::len).collect();
        let mean = counts.iter().sum::<usize>() as f64 / counts.len() as f64;
        let (lo, hi) = (
            counts.iter().min().unwrap_or(&0),
            counts.iter().max().unwrap_or(&0),
        );
        writeln!(
            out,
            "{:<8} {:<10} {:>7} {:>7}  {mean:>5.1}, {lo}-{hi}",
            d.name,
            d.label,
            d.frames,
            counts.len()
        )?;
    }
    let mut cmp = Comparer::new();
    let t0 = Instant::now();
    let n = demos.len();
    let mut dist = vec![vec![0.0f32; n]; n];
    for i in 0..n {
        for j in i + 1..n {
            let d = cmp.exact(&demos[i].features, &demos[j].features, &demos[i].weights)?;
            dist[i][j] = d;
            dist[j][i] = d;
        }
    }
    let elapsed = t0.elapsed();
    writeln!(out, "\nEMD motion distance (sum over joints of W_j EMD_j):")?;
    write!(out, "{:<8}", "")?;
    for d in &demos {
        write!(out, " {:>7}", d.name)?;
    }
    writeln!(out)?;
    for (i, d) in demos.iter().enumerate() {
        write!(out, "{:<8}", d.name)?;
        for v in &dist[i] {
            write!(out, " {v:>7.0}")?;
        }
        writeln!(out)?;
    }
    writeln!(out, "\nnearest neighbour:")?;
    for (i, d) in demos.iter().enumerate() {
        let Some(j) = (0..n)
            .filter(|&j| j != i)
            .min_by(|&a, &b| dist[i][a].total_cmp(&dist[i][b]))
        else {
            continue;
        };
        let same = if demos[j].label == d.label {
            "same label"
        } else {
            "other label"
        };
        writeln!(
            out,
            "  {:<8} {:<10} -> {:<8} {:<10} {:>7.0}  ({same})",
            d.name, d.label, demos[j].name, demos[j].label, dist[i][j]
        )?;
    }
    writeln!(
        out,
        "\n{} distances in {:.1} ms on one core. Next: `morphmatch features FILE`, `morphmatch info FILE`, `morphmatch bench emd`.",
        n * (n - 1) / 2,
        elapsed.as_secs_f64() * 1e3
    )?;
    Ok(EXIT_OK)
}
