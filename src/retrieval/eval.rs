//! Evaluation, the paper's section 4: every clip a query against all the others (itself left
//! out), distance matrices, precision-recall, mean average precision, matching times, and 1-NN
//! classification accuracy.
//!
//! ## Definitions
//!
//! For a query q of label L, the other clips are ranked by distance from q, nearest first (ties
//! in database order). The relevant clips are the other clips labelled L; R is their number (a
//! query whose label has no other clip is left out of every figure). At rank k, with `rel(k)`
//! relevant clips among the first k:
//!
//! - precision `P(k) = rel(k) / k`, recall `Rc(k) = rel(k) / R`;
//! - **interpolated precision** at recall level r (the standard 11-point interpolation of
//!   information retrieval): `P_int(r) = max { P(k) : Rc(k) >= r }`, at r = 0, 0.1, ..., 1.0, so
//!   the curve never rises with recall; `P_int(0)` is the best precision anywhere;
//! - **average precision** `AP = (1/R) sum over the ranks k of relevant clips of P(k)`
//!   (non-interpolated; the area under the uninterpolated precision-recall curve);
//! - **mAP**: the mean of AP over queries; an **average precision-recall curve** is the mean of
//!   `P_int(r)` over queries, per level (over all queries, or over the queries of one label).
//!
//! Matching time (the paper's Table 1) is the mean wall time of one query against all the other
//! clips, per query label, without preparation (resampling and feature extraction are timed
//! apart); the all-pairs time is the sum over every query.

use std::time::Instant;

use crate::error::Error;
use crate::retrieval::metric::{Matcher, Prepared, Space};

/// The recall levels of the interpolated precision-recall curve: 0, 0.1, ..., 1.0.
pub const RECALL_LEVELS: [f64; 11] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];

/// Every query's distances to every other clip, and the time each query took.
#[derive(Debug, Clone)]
pub struct Matrix {
    /// Clips.
    pub n: usize,
    /// Row-major `n x n`: row q, column c is the distance from query q to candidate c; the
    /// diagonal (a clip against itself, left out) is NaN.
    pub d: Vec<f32>,
    /// Per query, the seconds its row took.
    pub query_s: Vec<f64>,
}

impl Matrix {
    /// The distance from query `q` to candidate `c` (NaN on the diagonal).
    pub fn get(&self, q: usize, c: usize) -> f32 {
        self.d[q * self.n + c]
    }

    /// The smallest and largest off-diagonal distance.
    pub fn range(&self) -> (f32, f32) {
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for v in self.d.iter().filter(|v| !v.is_nan()) {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        (lo, hi)
    }

    /// The total seconds over every query.
    pub fn all_pairs_s(&self) -> f64 {
        self.query_s.iter().sum()
    }
}

/// Compute every query's row: every ordered pair, computed exactly (no bound), so that each
/// query's time is that of a full scan, as the paper timed. `tick` is called after each row.
///
/// # Errors
/// A comparison's error, naming the pair.
pub fn matrix(space: &Space, items: &[Prepared], mut tick: impl FnMut()) -> Result<Matrix, Error> {
    let n = items.len();
    let mut d = vec![f32::NAN; n * n];
    let mut query_s = Vec::with_capacity(n);
    let mut m = Matcher::new();
    for q in 0..n {
        let t0 = Instant::now();
        for c in 0..n {
            if c != q {
                d[q * n + c] = m
                    .exact(space, &items[q], &items[c])
                    .map_err(|e| e.context(format!("query {q} against clip {c}")))?;
            }
        }
        query_s.push(t0.elapsed().as_secs_f64());
        tick();
    }
    Ok(Matrix { n, d, query_s })
}

/// One query's figures: its interpolated precision at [`RECALL_LEVELS`] and its average
/// precision, or `None` when no other clip shares its label.
pub fn query_pr(m: &Matrix, labels: &[String], q: usize) -> Option<([f64; 11], f64)> {
    let mut order: Vec<usize> = (0..m.n).filter(|&c| c != q).collect();
    order.sort_by(|&a, &b| m.get(q, a).total_cmp(&m.get(q, b)).then(a.cmp(&b)));
    let r = order.iter().filter(|&&c| labels[c] == labels[q]).count();
    if r == 0 {
        return None;
    }
    let mut points = Vec::with_capacity(order.len());
    let (mut rel, mut ap) = (0usize, 0f64);
    for (k, &c) in order.iter().enumerate() {
        if labels[c] == labels[q] {
            rel += 1;
            ap += rel as f64 / (k + 1) as f64;
        }
        points.push((rel as f64 / r as f64, rel as f64 / (k + 1) as f64));
    }
    let mut p = [0f64; 11];
    for (i, &level) in RECALL_LEVELS.iter().enumerate() {
        p[i] = points
            .iter()
            .filter(|(rc, _)| *rc >= level - 1e-12)
            .map(|&(_, pr)| pr)
            .fold(0.0, f64::max);
    }
    Some((p, ap / r as f64))
}

/// Precision-recall figures over a group of queries.
#[derive(Debug, Clone, PartialEq)]
pub struct PrSummary {
    /// Queries counted (those with at least one relevant clip).
    pub queries: usize,
    /// Mean average precision.
    pub map: f64,
    /// Mean interpolated precision at [`RECALL_LEVELS`].
    pub precision: [f64; 11],
}

/// The summary over the queries `qs` (indices), from per-query figures.
pub fn summarise(per_query: &[Option<([f64; 11], f64)>], qs: &[usize]) -> PrSummary {
    let mut s = PrSummary {
        queries: 0,
        map: 0.0,
        precision: [0.0; 11],
    };
    for &q in qs {
        if let Some((p, ap)) = &per_query[q] {
            s.queries += 1;
            s.map += ap;
            for (a, b) in s.precision.iter_mut().zip(p) {
                *a += b;
            }
        }
    }
    if s.queries > 0 {
        let n = s.queries as f64;
        s.map /= n;
        s.precision.iter_mut().for_each(|v| *v /= n);
    }
    s
}

/// The labels in order of first appearance.
pub fn label_order(labels: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for l in labels {
        if !out.contains(l) {
            out.push(l.clone());
        }
    }
    out
}

/// Clip indices grouped by label (labels sorted by name, clips in database order within).
pub fn grouped(labels: &[String]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..labels.len()).collect();
    idx.sort_by(|&a, &b| labels[a].cmp(&labels[b]).then(a.cmp(&b)));
    idx
}

/// A 1-NN classification's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Confusion {
    /// The classes, sorted (numerically when every label is a number).
    pub classes: Vec<String>,
    /// `counts[true][predicted]`.
    pub counts: Vec<Vec<usize>>,
}

impl Confusion {
    /// An empty matrix over the classes of `labels`.
    pub fn new<'a>(labels: impl IntoIterator<Item = &'a String>) -> Self {
        let mut classes: Vec<String> = Vec::new();
        for l in labels {
            if !classes.contains(l) {
                classes.push(l.clone());
            }
        }
        if classes.iter().all(|c| c.parse::<f64>().is_ok()) {
            classes.sort_by(|a, b| {
                a.parse::<f64>()
                    .unwrap_or(0.0)
                    .total_cmp(&b.parse::<f64>().unwrap_or(0.0))
            });
        } else {
            classes.sort();
        }
        let k = classes.len();
        Confusion {
            classes,
            counts: vec![vec![0; k]; k],
        }
    }

    /// Count one prediction (labels outside the classes are added).
    pub fn add(&mut self, truth: &str, predicted: &str) {
        let t = self.class(truth);
        let p = self.class(predicted);
        self.counts[t][p] += 1;
    }

    fn class(&mut self, l: &str) -> usize {
        if let Some(i) = self.classes.iter().position(|c| c == l) {
            return i;
        }
        self.classes.push(l.to_string());
        for r in &mut self.counts {
            r.push(0);
        }
        self.counts.push(vec![0; self.classes.len()]);
        self.classes.len() - 1
    }

    /// Predictions counted.
    pub fn total(&self) -> usize {
        self.counts.iter().flatten().sum()
    }

    /// The share of correct predictions (0 with none).
    pub fn accuracy(&self) -> f64 {
        let right: usize = (0..self.classes.len()).map(|i| self.counts[i][i]).sum();
        match self.total() {
            0 => 0.0,
            n => right as f64 / n as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(n: usize, d: &[f32]) -> Matrix {
        Matrix {
            n,
            d: d.to_vec(),
            query_s: vec![0.0; n],
        }
    }

    #[test]
    fn precision_recall_of_a_hand_ranking() {
        // Query 0 (label a); ranked: 1 (a), 2 (b), 3 (a), 4 (b).
        let nan = f32::NAN;
        let mut d = vec![nan; 25];
        d[1..5].copy_from_slice(&[1.0, 2.0, 3.0, 4.0]);
        let mat = m(5, &d);
        let labels: Vec<String> = ["a", "a", "b", "a", "b"].map(String::from).to_vec();
        let (p, ap) = query_pr(&mat, &labels, 0).unwrap();
        // Relevant at ranks 1 and 3: AP = (1 + 2/3) / 2.
        assert!((ap - 5.0 / 6.0).abs() < 1e-12);
        assert_eq!(p[0], 1.0);
        assert_eq!(p[5], 1.0);
        assert!((p[6] - 2.0 / 3.0).abs() < 1e-12);
        assert!((p[10] - 2.0 / 3.0).abs() < 1e-12);
        // A label of one clip has no relevant clip.
        assert!(query_pr(&mat, &labels, 2).is_some());
        let lone: Vec<String> = ["a", "b", "b", "b", "b"].map(String::from).to_vec();
        assert!(query_pr(&mat, &lone, 0).is_none());
    }

    #[test]
    fn confusion_counts() {
        let l: Vec<String> = ["2", "10", "1"].map(String::from).to_vec();
        let mut c = Confusion::new(&l);
        assert_eq!(c.classes, ["1", "2", "10"]);
        c.add("1", "1");
        c.add("2", "1");
        assert_eq!(c.total(), 2);
        assert_eq!(c.accuracy(), 0.5);
        assert_eq!(c.counts[1][0], 1);
    }
}
