//! Tests of SPRING ([`morphmatch_core::spring`]) against a brute-force subsequence DTW: the best
//! subsequence distance, its start and its end equal the minimum over every `(start, end)` of
//! the DTW of `x[start..=end]` to the template, computed in `f64` by a plain DP per start.
//! Also: reports never overlap, each is the best of its group, and the error paths.
//!
//! Inputs come from a fixed-seed generator, so every failure reproduces.

use morphmatch_core::dtw::FrameMetric;
use morphmatch_core::error::SpringError;
use morphmatch_core::spring::{Spring, SpringMatch};
use morphmatch_core::{JointKind, Sample};

use crate::rng::Rng;

/// Frame distance in f64, the same rule as `FrameMetric` (angles modulo 360).
fn dist64(a: &[Sample], b: &[Sample], w: &[f32], kinds: &[JointKind]) -> f64 {
    let mut s = 0.0;
    for j in 0..a.len() {
        let mut q = 0.0;
        for c in 0..3 {
            let mut d = a[j][c] as f64 - b[j][c] as f64;
            if kinds[j] == JointKind::Angle {
                d -= 360.0 * (d / 360.0).round();
            }
            q += d * d;
        }
        s += w[j] as f64 * q.sqrt();
    }
    s
}

/// Minimum over `(start, end)` of DTW(x[start..=end], y). Ties (a template frame matched by
/// repeated stream frames gives several equally good starts) break as SPRING does: the earliest
/// end, then the latest start.
fn brute(x: &[Sample], y: &[Sample], j: usize, w: &[f32], k: &[JointKind]) -> (f64, usize, usize) {
    let (n, m) = (x.len() / j, y.len() / j);
    let mut all = Vec::new();
    for s in 0..n {
        // prev[i]: DTW of x[s..t-1] vs y[..=i]
        let mut prev = vec![f64::INFINITY; m];
        for t in s..n {
            let mut cur = vec![f64::INFINITY; m];
            for i in 0..m {
                let c = dist64(&x[t * j..(t + 1) * j], &y[i * j..(i + 1) * j], w, k);
                let before = if t == s && i == 0 {
                    0.0
                } else {
                    let left = if i > 0 { cur[i - 1] } else { f64::INFINITY };
                    let diag = if i > 0 { prev[i - 1] } else { f64::INFINITY };
                    left.min(diag).min(prev[i])
                };
                cur[i] = c + before;
            }
            all.push((cur[m - 1], s, t));
            prev = cur;
        }
    }
    let min = all.iter().map(|a| a.0).fold(f64::INFINITY, f64::min);
    all.into_iter()
        .filter(|a| a.0 <= min + 1e-6 * (1.0 + min))
        .min_by_key(|&(_, s, t)| (t, std::cmp::Reverse(s)))
        .unwrap()
}

fn series(r: &mut Rng, frames: usize, j: usize, scale: f32) -> Vec<Sample> {
    (0..frames * j)
        .map(|_| [r.f() * scale, r.f() * scale, r.f() * scale])
        .collect()
}

fn run<const M: usize>(
    x: &[Sample],
    y: &[Sample],
    metric: &FrameMetric<'_>,
    threshold: f32,
) -> Vec<SpringMatch> {
    let j = metric.joints();
    let mut s = Spring::<M>::new(y.len() / j, threshold).unwrap();
    let mut out = Vec::new();
    for f in x.chunks_exact(j) {
        out.extend(s.push(f, y, metric).unwrap());
    }
    out.extend(s.finish());
    out
}

#[test]
fn best_subsequence_equals_brute_force() {
    let mut r = Rng(7);
    for case in 0..60 {
        let j = 1 + r.below(3);
        let m = 2 + r.below(10);
        let n = m + r.below(50);
        let kinds: Vec<JointKind> = (0..j)
            .map(|i| {
                if (case + i) % 2 == 0 {
                    JointKind::Angle
                } else {
                    JointKind::Linear
                }
            })
            .collect();
        let w: Vec<f32> = (0..j).map(|_| 0.5 + r.f()).collect();
        let metric = FrameMetric::new(&w, &kinds);
        // Angles across the whole circle so that the circular difference matters.
        let y = series(&mut r, m, j, 300.0);
        let mut x = series(&mut r, n, j, 300.0);
        // Plant a warped copy of the template (some frames doubled) somewhere.
        let at = r.below(n - m + 1);
        for i in 0..m {
            let src = if i > 0 && r.below(3) == 0 { i - 1 } else { i };
            for jj in 0..j {
                x[(at + i) * j + jj] = y[src * j + jj];
            }
        }
        let (bd, bs, be) = brute(&x, &y, j, &w, &kinds);
        let reports = run::<16>(&x, &y, &metric, f32::MAX);
        let best = reports
            .iter()
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
            .unwrap();
        assert!(
            (best.distance as f64 - bd).abs() <= 1e-3 * (1.0 + bd),
            "case {case}: spring {best:?}, brute {bd} {bs}..{be}"
        );
        assert_eq!(
            (best.start, best.end),
            (bs as u64, be as u64),
            "case {case}: {best:?} vs {bd}"
        );
    }
}

#[test]
fn reports_do_not_overlap_and_respect_the_threshold() {
    let mut r = Rng(11);
    let kinds = [JointKind::Linear; 2];
    let w = [1.0, 1.0];
    let metric = FrameMetric::new(&w, &kinds);
    let y = series(&mut r, 8, 2, 1.0);
    // Noise with three planted copies.
    let mut x = series(&mut r, 200, 2, 1.0);
    for at in [20usize, 90, 160] {
        x[at * 2..(at + 8) * 2].copy_from_slice(&y);
    }
    let reports = run::<8>(&x, &y, &metric, 0.5);
    assert_eq!(reports.len(), 3, "{reports:?}");
    for (m, at) in reports.iter().zip([20u64, 90, 160]) {
        assert_eq!((m.start, m.end), (at, at + 7));
        assert!(m.distance <= 0.5 && m.decided >= m.end);
    }
    let loose = run::<8>(&x, &y, &metric, f32::MAX);
    for p in loose.windows(2) {
        assert!(p[0].end < p[1].start, "{p:?}");
    }
}

#[test]
fn decided_after_the_end_once_no_path_can_improve() {
    // Scalar template 0, 10, 0 on joint 0; the stream holds it exactly at frames 3..=5.
    let kinds = [JointKind::Linear];
    let metric = FrameMetric::new(&[1.0], &kinds);
    let y: Vec<Sample> = [0.0, 10.0, 0.0].iter().map(|&v| [v, 0.0, 0.0]).collect();
    let xs = [50.0, 50.0, 50.0, 0.0, 10.0, 0.0, 50.0, 50.0, 50.0];
    let mut s = Spring::<3>::new(3, 1.0).unwrap();
    let mut got = Vec::new();
    for (t, v) in xs.iter().enumerate() {
        if let Some(m) = s.push(&[[*v, 0.0, 0.0]], &y, &metric).unwrap() {
            got.push((t, m));
        }
    }
    assert_eq!(got.len(), 1);
    let (t, m) = got[0];
    assert_eq!((m.start, m.end, m.distance), (3, 5, 0.0));
    assert_eq!(t as u64, m.decided);
    assert_eq!(m.decided, 6);
}

#[test]
fn errors_leave_the_state_unchanged() {
    assert_eq!(
        Spring::<4>::new(0, 1.0).unwrap_err(),
        SpringError::EmptyTemplate
    );
    assert_eq!(
        Spring::<4>::new(5, 1.0).unwrap_err(),
        SpringError::CapacityExceeded { capacity: 4 }
    );
    assert_eq!(
        Spring::<4>::new(3, f32::NAN).unwrap_err(),
        SpringError::BadThreshold
    );
    let mut s = Spring::<4>::new(3, 1.0).unwrap();
    assert_eq!(
        s.step(|i| if i == 1 { f32::NAN } else { 0.0 }).unwrap_err(),
        SpringError::BadDistance { frame: 1 }
    );
    assert_eq!(s.frames(), 0);
    let kinds = [JointKind::Linear];
    let metric = FrameMetric::new(&[1.0], &kinds);
    assert_eq!(
        s.push(&[[0.0; 3]; 2], &[[0.0; 3]; 3], &metric).unwrap_err(),
        SpringError::JointCountMismatch
    );
    assert_eq!(
        s.push(&[[0.0; 3]], &[[0.0; 3]; 2], &metric).unwrap_err(),
        SpringError::JointCountMismatch
    );
    let bad = FrameMetric::new(&[-1.0], &kinds);
    assert_eq!(
        s.push(&[[0.0; 3]], &[[0.0; 3]; 3], &bad).unwrap_err(),
        SpringError::BadMetric
    );
    // An inactive state never reports.
    let mut idle = Spring::<4>::default();
    assert_eq!(idle.step(|_| 0.0), Ok(None));
    assert!(idle.is_empty());
}
