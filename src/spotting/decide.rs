//! Thresholds set against the stream (docs/design.md, "Templates"): each template's threshold at
//! the best F1 of its own positives against the negatives its training streams give.
//!
//! # Candidates
//!
//! The core's matcher ([`crate::spotting::templates::replay`]) runs over the training streams
//! with every threshold at [`MINING_THRESHOLD`], no competition and no motion gate, so that every
//! local minimum of each template's distance curve (one a refractory period, as the matcher
//! decides) fires as a candidate with its distance. A candidate of template `k` (label `L`)
//! decided within the tolerance of:
//! - the action point its own example was cut around: ignored (the template is at distance 0
//!   from its own example);
//! - another action point of `L`: a positive of that point (the least distance of the point's
//!   candidates); a point of `L` without a candidate is a positive the template cannot reach;
//! - anything else (background, rest, other labels' gestures and examples): a negative.
//!
//! With fewer than [`SYNTHETIC_BELOW`] positives (one example of a label, or two), the template's
//! distances to time-warped copies of its own example ([`crate::spotting::build::warp`]) are
//! positives too ([`best_threshold_with`]).
//!
//! # The choice
//!
//! [`best_threshold`]: over the cuts after each positive, the one of the best F1
//! (`2 tp / (2 tp + fp + fn)`, unreachable positives counted as misses); the threshold is the
//! geometric mean of the last accepted positive and the first rejected negative (the middle of
//! the gap on a log scale), or [`OPEN_GAP`] times the last positive when no negative lies above
//! it. Equal F1: the wider gap (ratio of the two), then the fewer accepted.

use std::collections::BTreeMap;

use morphmatch_core::matcher::{MatcherConfig, Metric, Templates};

use crate::error::Error;
use crate::spotting::build::Built;
use crate::spotting::calibrate::{spot_all, Recording};
use crate::spotting::score::TruthPoint;
use crate::spotting::templates::{SpotEvent, WithThresholds};

/// The threshold every template mines candidates with: above any distance, finite (the core
/// rejects a non-finite threshold).
pub const MINING_THRESHOLD: f32 = 1e30;

/// Below this many positives from the streams, a template's synthetic positives join them.
pub const SYNTHETIC_BELOW: usize = 3;

/// The threshold over the last accepted positive when no negative lies above it.
pub const OPEN_GAP: f32 = 1.25;

/// One template's evidence from the training streams.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Evidence {
    /// Per action point of its label reached by a candidate, the least distance.
    pub positives: Vec<f32>,
    /// Action points of its label no candidate reached.
    pub missed: usize,
    /// Every other candidate's distance.
    pub negatives: Vec<f32>,
    /// Synthetic positives used (0 when the streams gave enough; not in `positives`).
    pub synthetic: usize,
}

/// A threshold chosen at the best F1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// The threshold.
    pub threshold: f32,
    /// F1 of the template on its evidence at that threshold.
    pub f1: f64,
    /// Positives under it.
    pub tp: usize,
    /// Negatives under it.
    pub fp: usize,
    /// Positives above it or unreachable.
    pub fn_: usize,
}

/// The threshold of the best F1 for `positives` (distances), `missed` positives no threshold
/// reaches, and `negatives`: see the module's doc. `None` without a finite positive. Non-finite
/// distances are left out.
///
/// ```
/// use morphmatch::spotting::decide::best_threshold;
/// // Positives 1, 2 and 9; negatives 4 and 5: accepting 1 and 2 gives F1 0.8 (9 would cost two
/// // false positives for one more hit: 0.75), so the threshold sits between 2 and 4.
/// let c = best_threshold(&[1.0, 2.0, 9.0], 0, &[4.0, 5.0]).unwrap();
/// assert!((c.threshold - 8f32.sqrt()).abs() < 1e-6);
/// assert_eq!((c.tp, c.fp, c.fn_), (2, 0, 1));
/// ```
pub fn best_threshold(positives: &[f32], missed: usize, negatives: &[f32]) -> Option<Choice> {
    best_threshold_with(positives, &[], missed, negatives)
}

/// [`best_threshold`] with synthetic positives besides the real ones. A synthetic positive
/// (a warped copy of the template's own example) is far closer than a real repetition, so
/// when the last accepted positive is synthetic the threshold is the first rejected negative
/// itself (fire on anything closer than the nearest background candidate), not the middle of
/// the gap.
///
/// ```
/// use morphmatch::spotting::decide::best_threshold_with;
/// let c = best_threshold_with(&[], &[0.1, 0.2], 0, &[5.0, 6.0]).unwrap();
/// assert_eq!((c.threshold, c.tp, c.fp), (5.0, 2, 0));
/// ```
pub fn best_threshold_with(
    positives: &[f32],
    synthetic: &[f32],
    missed: usize,
    negatives: &[f32],
) -> Option<Choice> {
    let mut pos: Vec<(f32, bool)> = positives
        .iter()
        .map(|&d| (d, false))
        .chain(synthetic.iter().map(|&d| (d, true)))
        .filter(|d| d.0.is_finite())
        .collect();
    let mut neg: Vec<f32> = negatives
        .iter()
        .copied()
        .filter(|d| d.is_finite())
        .collect();
    pos.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    neg.sort_by(f32::total_cmp);
    let total = pos.len() + missed;
    let mut best: Option<(Choice, f64)> = None;
    for (i, &(p, syn)) in pos.iter().enumerate() {
        // Accepting pos[..=i]: the next positive is higher (ties accept together).
        if pos.get(i + 1).is_some_and(|q| q.0 <= p) {
            continue;
        }
        let fp = neg.partition_point(|&n| n <= p);
        let tp = i + 1;
        let fn_ = total - tp;
        let f1 = 2.0 * tp as f64 / (2 * tp + fp + fn_) as f64;
        let (threshold, gap) = match neg.get(fp) {
            Some(&n) if syn => (n, f64::from(n / p.max(f32::MIN_POSITIVE))),
            Some(&n) if p > 0.0 => ((p * n).sqrt(), f64::from(n / p)),
            Some(&n) => (0.5 * n, f64::INFINITY),
            None if p > 0.0 => (p * OPEN_GAP, f64::from(OPEN_GAP)),
            None => (f32::MIN_POSITIVE, f64::INFINITY),
        };
        let c = Choice {
            threshold,
            f1,
            tp,
            fp,
            fn_,
        };
        let better = match &best {
            None => true,
            Some((b, g)) => f1 > b.f1 || (f1 == b.f1 && gap > *g),
        };
        if better {
            best = Some((c, gap));
        }
    }
    best.map(|b| b.0)
}

/// The cut of a recording whose first `k` action points are examples: halfway between the
/// `k`-th and the `k + 1`-th (seconds from the first frame; `times` in any order). `None` when
/// it has no more than `k` points (nothing after the examples); `Some(0.0)` for `k = 0`.
///
/// ```
/// use morphmatch::spotting::decide::cut_after;
/// assert_eq!(cut_after(&[4.0, 2.0, 8.0], 2), Some(6.0));
/// assert_eq!(cut_after(&[2.0, 4.0], 2), None);
/// assert_eq!(cut_after(&[2.0], 0), Some(0.0));
/// ```
pub fn cut_after(times: &[f64], k: usize) -> Option<f64> {
    if k == 0 {
        return Some(0.0);
    }
    let mut t: Vec<f64> = times.to_vec();
    t.sort_by(f64::total_cmp);
    (t.len() > k).then(|| 0.5 * (t[k - 1] + t[k]))
}

/// Where a template's own example came from: the recording and its action point.
pub type Origin = Option<(String, f64)>;

/// Label the candidates `events` (per recording name) of each template against `truth`: the
/// evidence of each template of `set` (see the module's doc). Truth points of a recording
/// outside its stretch (after its last frame) are not counted.
pub fn label_candidates<T: Templates>(
    set: &T,
    origins: &[Origin],
    stretches: &[Recording],
    events: &BTreeMap<String, Vec<SpotEvent>>,
    truth: &[TruthPoint],
    tolerance: f64,
) -> Vec<Evidence> {
    let mut out = vec![Evidence::default(); set.count()];
    for r in stretches {
        let n = r.clip.frame_count();
        let span = if n == 0 {
            -1.0
        } else {
            r.clip.time(n - 1) - r.clip.time(0)
        };
        let points: Vec<&TruthPoint> = truth
            .iter()
            .filter(|p| p.file == r.name && p.time_s <= span)
            .collect();
        let ev: &[SpotEvent] = events.get(&r.name).map_or(&[], Vec::as_slice);
        for (k, e) in out.iter_mut().enumerate() {
            let label = set.label(k);
            let own = origins
                .get(k)
                .and_then(|o| o.as_ref())
                .filter(|(f, _)| *f == r.name)
                .map(|o| o.1);
            let mine: Vec<usize> = (0..points.len())
                .filter(|&i| points[i].label == label)
                .filter(|&i| own.is_none_or(|t| (points[i].time_s - t).abs() > 1e-6))
                .collect();
            let mut best = vec![f32::INFINITY; mine.len()];
            for c in ev.iter().filter(|c| c.template == k) {
                let t = c.decided_s;
                if own.is_some_and(|o| (t - o).abs() <= tolerance) {
                    continue;
                }
                let near = mine
                    .iter()
                    .enumerate()
                    .filter(|(_, &i)| (points[i].time_s - t).abs() <= tolerance)
                    .min_by(|a, b| {
                        (points[*a.1].time_s - t)
                            .abs()
                            .total_cmp(&(points[*b.1].time_s - t).abs())
                    });
                match near {
                    Some((slot, _)) => best[slot] = best[slot].min(c.distance),
                    None => e.negatives.push(c.distance),
                }
            }
            for d in best {
                if d.is_finite() {
                    e.positives.push(d);
                } else {
                    e.missed += 1;
                }
            }
        }
    }
    out
}

/// One template's decision for one metric.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The evidence.
    pub evidence: Evidence,
    /// The choice; `None` without a positive (the threshold stays as built).
    pub choice: Option<Choice>,
}

/// The decisions of a pack, per template: EMD, then SPRING.
pub type Decisions = Vec<(Decision, Decision)>;

/// Set the thresholds of `built` against `stretches` (the training streams, in the pack's joint
/// order and frame rate) and their `truth`: candidates of the matcher `cfg` (thresholds at
/// [`MINING_THRESHOLD`], no competition, no gate), labelled, each template's threshold at its
/// best F1 ([`best_threshold`]), EMD and SPRING apart. Thresholds given by `--threshold`
/// (`overridden`) stay. The pack's bytes are emitted again.
///
/// # Errors
/// A matcher error of the core, or emitting.
pub fn decide(
    built: &mut Built,
    origins: &[Origin],
    stretches: &[Recording],
    truth: &[TruthPoint],
    tolerance: f64,
    cfg: MatcherConfig,
) -> Result<Decisions, Error> {
    let n = built.set.templates.len();
    let mut mining = cfg;
    mining.compete = None;
    mining.motion_gate = None;
    mining.budget = None;
    let open = WithThresholds {
        inner: &built.set,
        emd: vec![MINING_THRESHOLD; n],
        spring: vec![MINING_THRESHOLD; n],
    };
    let mut per_metric = Vec::new();
    for metric in [Metric::Emd, Metric::Spring] {
        mining.metric = metric;
        let events = spot_all(&open, mining, stretches)?;
        let ev = label_candidates(&open, origins, stretches, &events, truth, tolerance);
        let decisions: Vec<Decision> = ev
            .into_iter()
            .enumerate()
            .map(|(k, mut e)| {
                let rep = &built.templates[k];
                let syn: &[f32] = if e.positives.len() + e.missed >= SYNTHETIC_BELOW {
                    &[]
                } else if metric == Metric::Emd {
                    &rep.synthetic.0
                } else {
                    &rep.synthetic.1
                };
                e.synthetic = syn.len();
                let choice = best_threshold_with(&e.positives, syn, e.missed, &e.negatives);
                Decision {
                    evidence: e,
                    choice,
                }
            })
            .collect();
        per_metric.push(decisions);
    }
    let spring = per_metric.pop().unwrap_or_default();
    let emd = per_metric.pop().unwrap_or_default();
    for (k, t) in built.set.templates.iter_mut().enumerate() {
        if let Some(c) = emd[k].choice {
            if !built.templates[k].emd.overridden {
                t.threshold = c.threshold;
            }
        }
        if let Some(c) = spring[k].choice {
            t.spring_threshold = c.threshold;
        }
    }
    built.bytes = crate::spotting::build::emit(&built.set)?;
    Ok(emd.into_iter().zip(spring).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_f1_cut_sits_in_the_middle_of_its_gap() {
        // Two clean positives far below the negatives: both accepted, no false positive, the
        // threshold the geometric mean of 2 and 8.
        let c = best_threshold(&[1.0, 2.0], 0, &[8.0, 9.0, 10.0]).unwrap();
        assert_eq!((c.tp, c.fp, c.fn_), (2, 0, 0));
        assert!((c.threshold - 4.0).abs() < 1e-6);
        assert_eq!(c.f1, 1.0);
        // A missed positive counts against every cut.
        let c = best_threshold(&[1.0], 1, &[4.0]).unwrap();
        assert_eq!((c.tp, c.fn_), (1, 1));
        assert!((c.f1 - 2.0 / 3.0).abs() < 1e-12);
        // A positive among many negatives: accepting it (F1 2/7 with 5 false positives) loses
        // to the cut below the negatives.
        let c = best_threshold(&[0.5, 0.6, 5.0], 0, &[1.0, 2.0, 3.0, 4.0, 4.5]).unwrap();
        assert_eq!((c.tp, c.fp), (2, 0));
        assert!((c.threshold - 0.6f32.sqrt()).abs() < 1e-6);
        // Nothing above the last positive: OPEN_GAP over it.
        let c = best_threshold(&[3.0], 0, &[1.0]).unwrap();
        assert_eq!((c.tp, c.fp), (1, 1));
        assert_eq!(c.threshold, 3.0 * OPEN_GAP);
        // No positive, or only non-finite ones: no choice.
        assert!(best_threshold(&[], 3, &[1.0]).is_none());
        assert!(best_threshold(&[f32::NAN, f32::INFINITY], 0, &[1.0]).is_none());
    }

    #[test]
    fn equal_f1_takes_the_wider_gap() {
        // Both cuts give F1 2/3: accepting 1 (tp 1, fn 1) or 1 and 4 (tp 2, fp 2).
        let c = best_threshold(&[1.0, 4.0], 0, &[1.5, 2.0, 40.0]).unwrap();
        assert!((c.f1 - 2.0 / 3.0).abs() < 1e-12);
        // Gaps: 1.5 / 1 = 1.5 against 40 / 4 = 10: the wider wins.
        assert_eq!(c.tp, 2);
        assert!((c.threshold - 160f32.sqrt()).abs() < 1e-4);
    }

    #[test]
    fn the_cut_is_halfway_after_the_examples() {
        assert_eq!(cut_after(&[1.0, 3.0, 5.0, 7.0], 1), Some(2.0));
        assert_eq!(cut_after(&[1.0, 3.0, 5.0, 7.0], 3), Some(6.0));
        assert_eq!(cut_after(&[1.0, 3.0, 5.0, 7.0], 4), None);
        assert_eq!(cut_after(&[], 0), Some(0.0));
        assert_eq!(cut_after(&[], 1), None);
    }
}
