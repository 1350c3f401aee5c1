//! Building template packs from labelled examples (docs/design.md, "Templates"): per label its
//! examples or representatives by EMD, an example-based threshold per template from leave-one-out
//! distances (set again against the stream by [`crate::spotting::decide`] when there is one),
//! synthetic positives for that decision, and the core's pack emitter ([`morphmatch_core::pack`]).
//!
//! # Examples
//!
//! An [`Example`] is a labelled clip: a manifest segment ([`crate::io::manifest`]), or a cut
//! `[t - before, t + after]` around an action point of a truth file ([`crate::spotting::score::read_truth`],
//! [`cut_example`]; `t` counts seconds from the recording's first frame, as
//! `../shared/data/msrc12/truth.csv`). Angle joints are unwrapped, then each example gets the
//! core's batch Douglas-Peucker features at its native frame rate, `t` normalised over the
//! example ([`MotionFeatures::of`]).
//!
//! # Representatives
//!
//! Per label, up to `per_label = N` examples: all when there are no more; else the medoid (the
//! example with the least sum of EMD motion distances, paper eq. 1, to the label's other
//! examples), then greedy k-medoids (the BUILD step of
//! PAM, Kaufman and Rousseeuw): after the medoid, repeatedly add the example that most lowers the
//! label's sum of distances to the nearest representative. Each example is then assigned to its
//! nearest representative.
//!
//! # Thresholds
//!
//! For each template, the distances from it to the other examples of its label (*within*: those
//! assigned to it, or all the label's others when none is) and to every example of the other
//! labels (*between*). The threshold is `mean(within) + k σ(within)` (population σ; GRT's
//! null-rejection rule, k = 2 by default) unless `--threshold LABEL=VALUE` overrides it; a label
//! with a single example (no within distances) gets half its nearest other-label distance. The
//! separation figures: the share of between distances at or under the threshold (would fire on
//! the wrong gesture) and of within distances above it (would miss).
//!
//! The SPRING threshold follows the same rule over SPRING distances: the core's
//! [`Spring`] (subsequence DTW, Sakurai et al., ICDE 2007) runs the template's raw frames over
//! each example's frames at the pack's frame rate, as it would over a stream, and the distance is
//! the best subsequence's (the least of the matches it reports with no threshold).

use std::collections::BTreeMap;

use morphmatch_core::dtw::FrameMetric;
use morphmatch_core::error::SpringError;
use morphmatch_core::motion::{JointKind, Sample};
use morphmatch_core::pack::{JointSpec, PackParts, Settings as PackSettings, TemplateSpec};
use morphmatch_core::spring::Spring;
use morphmatch_core::Feature;

use crate::error::Error;
use crate::motion::Clip;
use crate::parallel::par_map;
use crate::retrieval::compare::{Comparer, MotionFeatures};
use crate::spotting::templates::{Template, TemplateSet, TEMPLATES};

/// The time warps of [`warp`] that make a template's synthetic positives: the share of the
/// example its first half plays. The matcher's scales (0.8 to 1.25) stretch a window
/// uniformly; these stretch one half and squeeze the other, as a person's speed varies
/// within a gesture.
pub const WARPS: [f64; 2] = [0.4, 0.6];

/// `clip` time-warped, same frame count and rate: output frame `i` (at `u = i / (n - 1)`)
/// samples the input at `w(u)`, piecewise linear with `w(1/2) = a` (`a = 1/2`: the clip as it
/// is). Position joints are interpolated linearly, angle joints take the nearest frame.
///
/// # Errors
/// A clip of fewer than two frames, or `a` outside (0, 1).
pub fn warp(clip: &Clip, a: f64) -> Result<Clip, Error> {
    let n = clip.frame_count();
    if n < 2 || !(a > 0.0 && a < 1.0) {
        return Err(Error::new(format!(
            "a warp needs two frames and a share in (0, 1), found {n} frames and {a}"
        )));
    }
    let at = |i: usize| {
        let u = i as f64 / (n - 1) as f64;
        let w = if u <= 0.5 {
            2.0 * a * u
        } else {
            a + (u - 0.5) * 2.0 * (1.0 - a)
        };
        w * (n - 1) as f64
    };
    let series: Vec<Vec<Sample>> = (0..clip.joint_count())
        .map(|j| {
            let s = clip.series(j);
            (0..n)
                .map(|i| {
                    let x = at(i).clamp(0.0, (n - 1) as f64);
                    let lo = x.floor() as usize;
                    let hi = (lo + 1).min(n - 1);
                    let f = (x - lo as f64) as f32;
                    match clip.kinds()[j] {
                        JointKind::Angle => {
                            if f < 0.5 {
                                s[lo]
                            } else {
                                s[hi]
                            }
                        }
                        JointKind::Linear => {
                            core::array::from_fn(|c| s[lo][c] + (s[hi][c] - s[lo][c]) * f)
                        }
                    }
                })
                .collect()
        })
        .collect();
    Clip::new(
        clip.joint_names().to_vec(),
        clip.kinds().to_vec(),
        series,
        clip.fps(),
    )
    .map_err(Error::new)
}

/// The most templates a pack built or shown here holds (the core reads any `K` it is given).
pub const MAX_TEMPLATES: usize = 1024;

/// Tolerance for position joints (metres, as Kinect gives them) when every joint is linear:
/// 5 cm keeps a hand's arc (tens of cm) in a handful of key points. Chosen on MSRC-12 p01-p03
/// (docs/measurements.md, "Templates").
pub const LINEAR_EPSILON: f32 = 0.05;

/// Time scale for all-linear (metre) data: lambda 0.3 makes a shift of a third of the example
/// cost as much as 10 cm. Chosen on MSRC-12 p01-p03 (docs/measurements.md, "Templates").
pub const LINEAR_LAMBDA: f32 = 0.3;

/// A labelled example clip.
#[derive(Debug, Clone)]
pub struct Example {
    /// Its label (a template's label).
    pub label: String,
    /// Where it came from, for reports: `file:start-end` (frames, end exclusive).
    pub name: String,
    /// Its frames.
    pub clip: Clip,
    /// The recording (file name) and the action point (seconds from its first frame) it was
    /// cut around, for examples cut from a stream: the decision does not count the template's
    /// own example as a positive.
    pub origin: Option<(String, f64)>,
}

/// The frames `[start, end)` of `clip` whose time since its first frame lies within
/// `[t - before, t + after]`, starting no earlier than `start` seconds where given (where the
/// repetition starts, when known) but still at least 2 frames; `None` when fewer than two frames
/// do.
pub fn cut_example(
    clip: &Clip,
    t: f64,
    start: Option<f64>,
    before: f64,
    after: f64,
) -> Option<(usize, usize)> {
    let t0 = clip.time(0);
    let n = clip.frame_count();
    let rel = |i: usize| clip.time(i) - t0;
    let first = (0..n).find(|&i| rel(i) >= t - before)?;
    let end = (first..n).find(|&i| rel(i) > t + after).unwrap_or(n);
    // The repetition's first frame (its time written to a tenth of a millisecond).
    let from = start.map_or(first, |s| {
        (first..n).find(|&i| rel(i) >= s - 5e-5).unwrap_or(n)
    });
    let first = from.min(end.saturating_sub(2)).max(first);
    (end >= first + 2).then_some((first, end))
}

/// Per-frame labels (one a frame, in order) as runs `(start, end, label)`, end exclusive; runs
/// longer than `chunk` frames are cut into consecutive chunks of `chunk` frames (a shorter tail
/// of at least half a chunk is kept, a shorter one dropped). `chunk = 0` keeps whole runs.
pub fn label_runs(labels: &[String], chunk: usize) -> Vec<(usize, usize, String)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < labels.len() {
        let mut j = i + 1;
        while j < labels.len() && labels[j] == labels[i] {
            j += 1;
        }
        if chunk == 0 || j - i <= chunk {
            out.push((i, j, labels[i].clone()));
        } else {
            let mut s = i;
            while s < j {
                let e = (s + chunk).min(j);
                if e - s == chunk || (e - s) * 2 >= chunk {
                    out.push((s, e, labels[i].clone()));
                }
                s = e;
            }
        }
        i = j;
    }
    out
}

/// How to build a pack.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Douglas-Peucker tolerance.
    pub epsilon: f32,
    /// Time scale of the ground distance.
    pub lambda: f32,
    /// Representatives per label; 0: every example of the label, up to an equal share of
    /// [`TEMPLATES`] (the desktop matcher's capacity).
    pub per_label: usize,
    /// The k of `mean + k σ`.
    pub k: f32,
    /// Per-label threshold overrides.
    pub overrides: BTreeMap<String, f32>,
    /// Per-joint weights (one per joint of the examples).
    pub weights: Vec<f32>,
}

/// Mean and population standard deviation, min and max of some distances.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    /// How many.
    pub n: usize,
    /// Mean (NaN when empty).
    pub mean: f64,
    /// Population standard deviation (NaN when empty).
    pub sd: f64,
    /// Smallest (NaN when empty).
    pub min: f64,
}

impl Stats {
    /// The statistics of `v`.
    pub fn of(v: &[f32]) -> Stats {
        if v.is_empty() {
            return Stats {
                n: 0,
                mean: f64::NAN,
                sd: f64::NAN,
                min: f64::NAN,
            };
        }
        let n = v.len() as f64;
        let mean = v.iter().map(|&x| x as f64).sum::<f64>() / n;
        let var = v.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / n;
        let min = v.iter().fold(f64::INFINITY, |m, &x| m.min(x as f64));
        Stats {
            n: v.len(),
            mean,
            sd: var.sqrt(),
            min,
        }
    }
}

/// One metric's calibration of one template.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Distances to the label's other examples.
    pub within: Stats,
    /// Distances to the other labels' examples.
    pub between: Stats,
    /// The threshold written to the pack.
    pub threshold: f32,
    /// Whether it came from `--threshold`.
    pub overridden: bool,
    /// Share of between distances at or under the threshold.
    pub between_below: f64,
    /// Share of within distances above the threshold.
    pub within_above: f64,
    /// The chance that a within distance is below a between distance (ties count half): the
    /// area under the ROC curve of this template as a detector, whatever the threshold; NaN
    /// without both kinds of distance.
    pub auc: f64,
}

/// What was built for one template.
#[derive(Debug, Clone, PartialEq)]
pub struct TemplateReport {
    /// Its label.
    pub label: String,
    /// The example it is.
    pub example: String,
    /// Examples of its label.
    pub label_examples: usize,
    /// Its duration in frames at the pack's frame rate.
    pub frames: u32,
    /// Key points per joint.
    pub key_points: Vec<usize>,
    /// EMD calibration.
    pub emd: Calibration,
    /// SPRING (subsequence DTW) calibration.
    pub spring: Calibration,
    /// The index of its example among those built from.
    pub source: usize,
    /// Distances from it to synthetic variants of its own example (time-warped,
    /// [`warp`] at [`WARPS`]): EMD, then SPRING.
    pub synthetic: (Vec<f32>, Vec<f32>),
}

/// A built pack and its report.
#[derive(Debug, Clone)]
pub struct Built {
    /// The pack's bytes.
    pub bytes: Vec<u8>,
    /// The same templates in memory (the matcher reads them as it reads the pack).
    pub set: TemplateSet,
    /// Per template.
    pub templates: Vec<TemplateReport>,
    /// The pack's frame rate (the median of the examples').
    pub fps: f32,
    /// Examples used.
    pub examples: usize,
}

/// The longest template SPRING calibrates (frames); its state is 24 bytes a frame.
pub const CALIBRATION_SPRING_FRAMES: usize = 16384;

/// The SPRING distance of template `t` in example `e`: the best subsequence of `e` under DTW
/// against all of `t` (the least match SPRING reports with no threshold).
fn spring_distance(
    state: &mut Spring<CALIBRATION_SPRING_FRAMES>,
    t: &Prepared,
    e: &Prepared,
    metric: &FrameMetric<'_>,
) -> Result<f32, SpringError> {
    *state = Spring::new(t.frame_count as usize, f32::INFINITY)?;
    let j = metric.weights.len().max(1);
    let mut best = f32::INFINITY;
    for frame in e.frames.chunks(j) {
        if let Some(m) = state.push(frame, &t.frames, metric)? {
            best = best.min(m.distance);
        }
    }
    if let Some(m) = state.finish() {
        best = best.min(m.distance);
    }
    Ok(best)
}

/// An example prepared for distances: features and frame-major raw frames at the pack's rate.
struct Prepared {
    features: MotionFeatures,
    frames: Vec<Sample>,
    frame_count: u32,
}

/// Compute `f(i, j)` for each pair on up to 8 cores, each worker with its own state from `init`.
fn parallel<S, F>(
    pairs: &[(usize, usize)],
    init: impl Fn() -> S + Sync,
    f: F,
) -> Result<Vec<f32>, Error>
where
    F: Fn(&mut S, usize, usize) -> Result<f32, Error> + Sync,
{
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 8);
    // A SPRING state of CALIBRATION_SPRING_FRAMES is built on the worker's stack before it is
    // boxed (several copies of it in a debug build): room for them.
    par_map(
        pairs,
        workers,
        Some(64 << 20),
        "distance",
        init,
        |s, &(i, j)| f(s, i, j),
    )
}

/// The frame-major samples of `clip`.
fn frame_major(clip: &Clip) -> Vec<Sample> {
    let (j, n) = (clip.joint_count(), clip.frame_count());
    let mut out = Vec::with_capacity(j * n);
    for f in 0..n {
        for s in clip.all_series() {
            out.push(s[f]);
        }
    }
    out
}

fn calibrate(within: &[f32], between: &[f32], k: f32, over: Option<f32>) -> Calibration {
    let (w, b) = (Stats::of(within), Stats::of(between));
    let threshold = match over {
        Some(t) => t,
        None if w.n > 0 => (w.mean + k as f64 * w.sd) as f32,
        None if b.n > 0 => (0.5 * b.min) as f32,
        None => 0.0,
    };
    let share = |v: &[f32], p: &dyn Fn(f32) -> bool| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().filter(|&&x| p(x)).count() as f64 / v.len() as f64
        }
    };
    Calibration {
        within: w,
        between: b,
        threshold,
        overridden: over.is_some(),
        between_below: share(between, &|x| x <= threshold),
        within_above: share(within, &|x| x > threshold),
        auc: auc(within, between),
    }
}

/// `P(w < b) + P(w = b) / 2` over all pairs (Mann-Whitney U over n m).
fn auc(within: &[f32], between: &[f32]) -> f64 {
    if within.is_empty() || between.is_empty() {
        return f64::NAN;
    }
    let mut u = 0.0f64;
    for &w in within {
        for &b in between {
            u += if w < b {
                1.0
            } else if w == b {
                0.5
            } else {
                0.0
            };
        }
    }
    u / (within.len() * between.len()) as f64
}

/// Build a pack from `examples` (all with the same joints, names and kinds).
///
/// # Errors
/// No examples, joints that differ between examples, weights of the wrong length, an override
/// for a label no example has, or a failure of the core (simplification, EMD, DTW, emitting).
pub fn build(examples: &[Example], s: &Settings) -> Result<Built, Error> {
    let first = examples
        .first()
        .ok_or_else(|| Error::new("no examples to build templates from"))?;
    let names = first.clip.joint_names().to_vec();
    let kinds = first.clip.kinds().to_vec();
    for e in examples {
        if e.clip.joint_names() != names.as_slice() || e.clip.kinds() != kinds.as_slice() {
            return Err(Error::new(format!(
                "{}: joints differ from {}'s (every example needs the same joints)",
                e.name, first.name
            )));
        }
    }
    if s.weights.len() != names.len() {
        return Err(Error::new(format!(
            "{} weights for {} joints",
            s.weights.len(),
            names.len()
        )));
    }
    let mut labels: Vec<String> = examples.iter().map(|e| e.label.clone()).collect();
    labels.sort();
    labels.dedup();
    if let Some(l) = s.overrides.keys().find(|l| !labels.contains(l)) {
        return Err(Error::new(format!(
            "--threshold {l}=...: no example has label {l:?}"
        )));
    }
    let mut rates: Vec<f64> = examples.iter().map(|e| e.clip.fps()).collect();
    rates.sort_by(f64::total_cmp);
    let fps = rates[rates.len() / 2];
    let prepared = examples
        .iter()
        .map(|e| {
            let mut clip = e.clip.clone();
            clip.unwrap_angles();
            let features = MotionFeatures::of(&clip, s.epsilon, s.lambda)
                .map_err(|err| Error::new(err).context(e.name.clone()))?;
            // Raw frames for SPRING at the pack's rate (the examples' rates differ slightly when
            // they come from timestamps).
            let at_rate = if (clip.fps() - fps).abs() > 1e-3 * fps {
                clip.resample_fps(fps)
                    .map_err(|err| Error::new(err).context(e.name.clone()))?
            } else {
                clip
            };
            Ok(Prepared {
                features,
                frames: frame_major(&at_rate),
                frame_count: at_rate.frame_count() as u32,
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    let emd_of = |pairs: &[(usize, usize)]| {
        parallel(pairs, Comparer::new, |c, i, j| {
            c.exact(&prepared[i].features, &prepared[j].features, &s.weights)
                .map_err(|e| {
                    Error::new(e).context(format!("{} vs {}", examples[i].name, examples[j].name))
                })
        })
    };
    let by_label: Vec<Vec<usize>> = labels
        .iter()
        .map(|l| {
            (0..examples.len())
                .filter(|&i| &examples[i].label == l)
                .collect()
        })
        .collect();
    // Within-label distance matrices, for the representatives.
    let mut pairs = Vec::new();
    for m in &by_label {
        for (a, &i) in m.iter().enumerate() {
            for &j in &m[a + 1..] {
                pairs.push((i, j));
            }
        }
    }
    let d = emd_of(&pairs)?;
    let mut within: BTreeMap<(usize, usize), f32> = BTreeMap::new();
    for (&(i, j), &v) in pairs.iter().zip(&d) {
        within.insert((i, j), v);
        within.insert((j, i), v);
    }
    let wd = |i: usize, j: usize| if i == j { 0.0 } else { within[&(i, j)] };
    let mut reps: Vec<(usize, Vec<usize>)> = Vec::new();
    let share = (TEMPLATES / labels.len().max(1)).max(1);
    for m in &by_label {
        let n = if s.per_label == 0 {
            m.len().min(share)
        } else {
            s.per_label
        };
        let chosen = representatives(m, n, &wd);
        let mut assigned: Vec<Vec<usize>> = vec![Vec::new(); chosen.len()];
        for &e in m {
            let best = (0..chosen.len())
                .min_by(|&a, &b| wd(e, chosen[a]).total_cmp(&wd(e, chosen[b])))
                .unwrap_or(0);
            if e != chosen[best] {
                assigned[best].push(e);
            }
        }
        for (r, mut a) in chosen.into_iter().zip(assigned) {
            if a.is_empty() {
                a = m.iter().copied().filter(|&e| e != r).collect();
            }
            reps.push((r, a));
        }
    }
    // Rows from each template to every example of the other labels.
    let between_pairs: Vec<(usize, usize)> = reps
        .iter()
        .flat_map(|&(r, _)| {
            (0..examples.len())
                .filter(move |&e| examples[e].label != examples[r].label)
                .map(move |e| (r, e))
        })
        .collect();
    let between = emd_of(&between_pairs)?;
    // SPRING rows: each template run over its within examples and every other label's.
    let kinds_ref = &kinds;
    let metric = FrameMetric::new(&s.weights, kinds_ref);
    let dtw_pairs: Vec<(usize, usize)> = reps
        .iter()
        .flat_map(|(r, a)| a.iter().map(move |&e| (*r, e)))
        .chain(between_pairs.iter().copied())
        .collect();
    let dtw_d = parallel(
        &dtw_pairs,
        || Box::new(Spring::<CALIBRATION_SPRING_FRAMES>::default()),
        |state, i, j| {
            spring_distance(state, &prepared[i], &prepared[j], &metric).map_err(|e| {
                Error::new(e).context(format!(
                    "spring {} in {}",
                    examples[i].name, examples[j].name
                ))
            })
        },
    )?;
    let dtw_map: BTreeMap<(usize, usize), f32> = dtw_pairs
        .iter()
        .copied()
        .zip(dtw_d.iter().copied())
        .collect();
    // Synthetic positives: each template against time-warped copies of its own example.
    let warped: Vec<(usize, Prepared)> = reps
        .iter()
        .flat_map(|&(r, _)| WARPS.iter().map(move |&a| (r, a)))
        .map(|(r, a)| {
            let mut clip = warp(&examples[r].clip, a)?;
            clip.unwrap_angles();
            let features = MotionFeatures::of(&clip, s.epsilon, s.lambda)
                .map_err(|err| Error::new(err).context(examples[r].name.clone()))?;
            let at_rate = if (clip.fps() - fps).abs() > 1e-3 * fps {
                clip.resample_fps(fps)
                    .map_err(|err| Error::new(err).context(examples[r].name.clone()))?
            } else {
                clip
            };
            Ok((
                r,
                Prepared {
                    features,
                    frames: frame_major(&at_rate),
                    frame_count: at_rate.frame_count() as u32,
                },
            ))
        })
        .collect::<Result<_, Error>>()?;
    let warp_pairs: Vec<(usize, usize)> = (0..warped.len()).map(|w| (warped[w].0, w)).collect();
    let warp_emd = parallel(&warp_pairs, Comparer::new, |c, r, w| {
        c.exact(&prepared[r].features, &warped[w].1.features, &s.weights)
            .map_err(|e| Error::new(e).context(format!("{} warped", examples[r].name)))
    })?;
    let warp_dtw = parallel(
        &warp_pairs,
        || Box::new(Spring::<CALIBRATION_SPRING_FRAMES>::default()),
        |state, r, w| {
            spring_distance(state, &prepared[r], &warped[w].1, &metric)
                .map_err(|e| Error::new(e).context(format!("spring {} warped", examples[r].name)))
        },
    )?;
    let synthetic_of = |r: usize, d: &[f32]| -> Vec<f32> {
        warp_pairs
            .iter()
            .zip(d)
            .filter(|((i, _), _)| *i == r)
            .map(|(_, &v)| v)
            .collect()
    };
    let mut reports = Vec::new();
    for (r, assigned) in &reps {
        let label = &examples[*r].label;
        let w: Vec<f32> = assigned.iter().map(|&e| wd(*r, e)).collect();
        let b: Vec<f32> = between_pairs
            .iter()
            .zip(&between)
            .filter(|((i, _), _)| i == r)
            .map(|(_, &v)| v)
            .collect();
        let emd = calibrate(&w, &b, s.k, s.overrides.get(label).copied());
        let ws: Vec<f32> = assigned.iter().map(|&e| dtw_map[&(*r, e)]).collect();
        let bs: Vec<f32> = between_pairs
            .iter()
            .filter(|(i, _)| i == r)
            .map(|p| dtw_map[p])
            .collect();
        let spring = calibrate(&ws, &bs, s.k, None);
        reports.push(TemplateReport {
            label: label.clone(),
            example: examples[*r].name.clone(),
            label_examples: by_label[labels.iter().position(|l| l == label).unwrap_or(0)].len(),
            frames: prepared[*r].frame_count,
            key_points: prepared[*r].features.joints.iter().map(Vec::len).collect(),
            emd,
            spring,
            source: *r,
            synthetic: (synthetic_of(*r, &warp_emd), synthetic_of(*r, &warp_dtw)),
        });
    }
    if reps.len() > MAX_TEMPLATES {
        return Err(Error::new(format!(
            "{} templates: at most {MAX_TEMPLATES} in a pack",
            reps.len()
        )));
    }
    let set = TemplateSet {
        names,
        kinds,
        weights: s.weights.clone(),
        lambda: s.lambda,
        epsilon: s.epsilon,
        fps,
        templates: reps
            .iter()
            .zip(&reports)
            .map(|((r, _), rep)| Template {
                label: rep.label.clone(),
                threshold: rep.emd.threshold,
                frames: prepared[*r].frame_count,
                features: prepared[*r].features.joints.clone(),
                spring: prepared[*r].frames.clone(),
                spring_threshold: rep.spring.threshold,
            })
            .collect(),
    };
    Ok(Built {
        bytes: emit(&set)?,
        set,
        templates: reports,
        fps: fps as f32,
        examples: examples.len(),
    })
}

/// The pack of a template set with the default matcher settings ([`emit_with`]).
///
/// # Errors
/// A value the format does not allow (the core's [`morphmatch_core::error::EmitError`]).
pub fn emit(set: &TemplateSet) -> Result<Vec<u8>, Error> {
    emit_with(set, &PackSettings::defaults(set.fps as f32))
}

/// The pack of a template set recording the matcher settings `settings` (the core's emitter,
/// [`PackParts::emit`]).
///
/// # Errors
/// A value the format does not allow (the core's [`morphmatch_core::error::EmitError`]).
pub fn emit_with(set: &TemplateSet, settings: &PackSettings) -> Result<Vec<u8>, Error> {
    let joints: Vec<JointSpec> = set
        .names
        .iter()
        .zip(&set.kinds)
        .zip(&set.weights)
        .map(|((name, &kind), &weight)| JointSpec { kind, weight, name })
        .collect();
    let feats: Vec<Vec<&[Feature]>> = set
        .templates
        .iter()
        .map(|t| t.features.iter().map(Vec::as_slice).collect())
        .collect();
    let specs: Vec<TemplateSpec> = set
        .templates
        .iter()
        .zip(&feats)
        .map(|(t, f)| TemplateSpec {
            label: &t.label,
            threshold: t.threshold,
            spring_threshold: t.spring_threshold,
            frames: t.frames,
            features: f,
            spring: &t.spring,
        })
        .collect();
    let parts = PackParts {
        lambda: set.lambda,
        epsilon: set.epsilon,
        fps: set.fps as f32,
        settings: *settings,
        joints: &joints,
        templates: &specs,
    };
    let mut bytes = vec![0u8; parts.buffer_len()?];
    let n = parts.emit(&mut bytes)?;
    bytes.truncate(n);
    Ok(bytes)
}

/// Greedy k-medoids over `members` (PAM's BUILD): the medoid first, then each next example the
/// one that most lowers the sum of distances to the nearest chosen one. At most `n`, at least 1.
fn representatives(members: &[usize], n: usize, d: &dyn Fn(usize, usize) -> f32) -> Vec<usize> {
    let cost = |chosen: &[usize]| -> f64 {
        members
            .iter()
            .map(|&e| {
                chosen
                    .iter()
                    .map(|&c| d(e, c) as f64)
                    .fold(f64::INFINITY, f64::min)
            })
            .sum()
    };
    let mut chosen: Vec<usize> = Vec::new();
    while chosen.len() < n.max(1).min(members.len()) {
        let best = members
            .iter()
            .copied()
            .filter(|c| !chosen.contains(c))
            .map(|c| {
                let mut t = chosen.clone();
                t.push(c);
                (c, cost(&t))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match best {
            Some((c, _)) => chosen.push(c),
            None => break,
        }
    }
    chosen
}

/// The kind's name in reports and JSON.
pub fn kind_name(k: JointKind) -> &'static str {
    match k {
        JointKind::Angle => "angle",
        JointKind::Linear => "linear",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_and_chunks() {
        let l: Vec<String> = "aaaaabbc".chars().map(String::from).collect();
        assert_eq!(
            label_runs(&l, 0),
            vec![(0, 5, "a".into()), (5, 7, "b".into()), (7, 8, "c".into())]
        );
        // Chunks of 2: a's tail of 1 is half a chunk, kept.
        assert_eq!(
            label_runs(&l, 2),
            vec![
                (0, 2, "a".into()),
                (2, 4, "a".into()),
                (4, 5, "a".into()),
                (5, 7, "b".into()),
                (7, 8, "c".into())
            ]
        );
        let l3: Vec<String> = "aaaaaaa".chars().map(String::from).collect();
        assert_eq!(
            label_runs(&l3, 3),
            vec![(0, 3, "a".into()), (3, 6, "a".into())]
        );
    }

    #[test]
    fn cut_by_time() {
        let c = Clip::new(
            vec!["a".into()],
            vec![JointKind::Linear],
            vec![vec![[0.0; 3]; 10]],
            10.0,
        )
        .unwrap();
        assert_eq!(cut_example(&c, 0.5, None, 0.2, 0.1), Some((3, 7)));
        assert_eq!(cut_example(&c, 0.1, None, 1.0, 0.0), Some((0, 2)));
        assert_eq!(cut_example(&c, 5.0, None, 0.1, 0.1), None);
        // A known start cuts the second before the point short, down to two frames.
        assert_eq!(cut_example(&c, 0.5, Some(0.4), 1.0, 0.1), Some((4, 7)));
        assert_eq!(cut_example(&c, 0.5, Some(0.6), 1.0, 0.1), Some((5, 7)));
        assert_eq!(cut_example(&c, 0.5, Some(0.0), 0.2, 0.1), Some((3, 7)));
    }

    #[test]
    fn medoid_and_greedy() {
        // Points on a line: 0, 1, 2, 10, 11.
        let x = [0.0f32, 1.0, 2.0, 10.0, 11.0];
        let d = |i: usize, j: usize| (x[i] - x[j]).abs();
        let m = [0, 1, 2, 3, 4];
        assert_eq!(representatives(&m, 1, &d), vec![2]);
        assert_eq!(representatives(&m, 2, &d), vec![2, 3]);
        assert_eq!(representatives(&m, 9, &d).len(), 5);
    }

    #[test]
    fn threshold_rule() {
        let c = calibrate(&[1.0, 3.0], &[2.0, 10.0], 2.0, None);
        assert_eq!(c.threshold, 4.0);
        assert_eq!((c.between_below, c.within_above), (0.5, 0.0));
        assert_eq!(c.auc, 0.75);
        assert!(calibrate(&[], &[1.0], 2.0, None).auc.is_nan());
        let c = calibrate(&[1.0, 3.0], &[2.0, 10.0], 2.0, Some(1.5));
        assert!(c.overridden);
        assert_eq!((c.between_below, c.within_above), (0.0, 0.5));
        assert_eq!(calibrate(&[], &[8.0], 2.0, None).threshold, 4.0);
    }
}
