//! Douglas-Peucker (docs/design.md, "Douglas-Peucker per joint" and "Feature"): both ends kept, every
//! sample within epsilon of the simplified curve at the same time, epsilon 0 keeps every corner,
//! masses sum to 1, times normalised and strictly increasing, overflow is an error.

use crate::gen;
use morphmatch_core::error::{Capacity, SimplifyError};
use morphmatch_core::simplify::{key_indices, resimplify, simplify};
use morphmatch_core::{Feature, Sample};
use proptest::prelude::*;

/// A random-walk series of 1..=200 samples, steps up to `step` per axis.
fn walk(step: f32) -> impl Strategy<Value = Vec<Sample>> {
    prop::collection::vec(
        (-step..=step, -step..=step, -step..=step).prop_map(|(x, y, z)| [x, y, z]),
        1..=200,
    )
    .prop_map(|steps| {
        let mut p = [0.0f32; 3];
        steps
            .iter()
            .map(|s| {
                for c in 0..3 {
                    p[c] += s[c];
                }
                p
            })
            .collect()
    })
}

/// Piecewise-linear integer series: runs of 1..=8 frames, each with a constant integer velocity,
/// so many samples lie exactly on the line through their neighbours and the others are corners.
fn runs() -> impl Strategy<Value = Vec<Sample>> {
    prop::collection::vec((1usize..=8, (-3i32..=3, -3i32..=3, -3i32..=3)), 1..=25).prop_map(
        |runs| {
            let mut p = [0i32; 3];
            let mut out = vec![[0.0f32; 3]];
            for (len, v) in runs {
                for _ in 0..len {
                    p = [p[0] + v.0, p[1] + v.1, p[2] + v.2];
                    out.push([p[0] as f32, p[1] as f32, p[2] as f32]);
                }
            }
            out
        },
    )
}

/// Any series: smooth walks, rough walks, integer runs.
fn series() -> impl Strategy<Value = Vec<Sample>> {
    prop_oneof![walk(2.0), walk(30.0), runs()]
}

fn epsilon() -> impl Strategy<Value = f32> {
    prop_oneof![Just(0.0f32), 0.0f32..5.0, 5.0f32..50.0, Just(10.0f32)]
}

/// The chord from sample `a` to sample `b` at frame `i`, in f64.
fn chord(s: &[Sample], a: usize, b: usize, i: usize) -> [f64; 3] {
    let u = (i - a) as f64 / (b - a) as f64;
    let mut p = [0.0; 3];
    for c in 0..3 {
        p[c] = f64::from(s[a][c]) + u * (f64::from(s[b][c]) - f64::from(s[a][c]));
    }
    p
}

fn dist(p: &Sample, q: &[f64; 3]) -> f64 {
    (0..3)
        .map(|c| (f64::from(p[c]) - q[c]).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn keys(s: &[Sample], eps: f32) -> Vec<u32> {
    let mut idx = vec![0u32; s.len()];
    let k = key_indices(s, eps, &mut idx).expect("capacity n always suffices");
    idx.truncate(k);
    idx
}

proptest! {
    #![proptest_config(gen::config(400, 0xd0_0001))]

    /// Both end points are kept and the indices strictly increase.
    #[test]
    fn keeps_both_ends(s in series(), eps in epsilon()) {
        let idx = keys(&s, eps);
        prop_assert_eq!(idx[0], 0);
        prop_assert_eq!(*idx.last().unwrap() as usize, s.len() - 1);
        prop_assert_eq!(idx.len() == 1, s.len() == 1);
        prop_assert!(idx.windows(2).all(|w| w[0] < w[1]), "{:?}", idx);
    }

    /// Every sample lies within epsilon of the piecewise-linear curve through the key points at
    /// the same time (float tolerance 1e-5 of the data's magnitude).
    #[test]
    fn every_sample_within_epsilon(s in series(), eps in epsilon()) {
        let idx = keys(&s, eps);
        let mag = s.iter().flatten().fold(1.0f64, |m, v| m.max(f64::from(v.abs())));
        let tol = 1e-5 * mag;
        for w in idx.windows(2) {
            let (a, b) = (w[0] as usize, w[1] as usize);
            for i in a + 1..b {
                let d = dist(&s[i], &chord(&s, a, b, i));
                prop_assert!(d <= f64::from(eps) + tol,
                    "sample {i} deviates {d} > {eps} from chord {a}-{b}");
            }
        }
    }

    /// With epsilon 0, every sample that is not on the line through its two neighbours at the
    /// same time (not their midpoint) is kept.
    #[test]
    fn epsilon_zero_keeps_every_corner(s in runs()) {
        let idx = keys(&s, 0.0);
        for i in 1..s.len().saturating_sub(1) {
            let mid = chord(&s, i - 1, i + 1, i);
            if dist(&s[i], &mid) > 0.0 {
                prop_assert!(idx.binary_search(&(i as u32)).is_ok(),
                    "corner {i} dropped; kept {:?}", idx);
            }
        }
    }

    /// The features: the key samples, t = i / (n - 1) in [0, 1] strictly increasing from 0 to 1,
    /// masses half of each adjacent segment, summing to 1 within 1e-5.
    #[test]
    fn features_times_and_masses(s in series(), eps in epsilon()) {
        let idx = keys(&s, eps);
        let mut f = vec![Feature::default(); s.len()];
        let k = simplify(&s, eps, &mut f).unwrap();
        prop_assert_eq!(k, idx.len());
        let f = &f[..k];
        let n = s.len();
        for (feat, &i) in f.iter().zip(&idx) {
            prop_assert_eq!(feat.p, s[i as usize]);
            let t = if n > 1 { i as f64 / (n - 1) as f64 } else { 0.0 };
            prop_assert!((f64::from(feat.t) - t).abs() < 1e-6, "t {} != {t}", feat.t);
            prop_assert!((0.0..=1.0).contains(&feat.t));
            prop_assert!(feat.m >= 0.0);
        }
        prop_assert!(f.windows(2).all(|w| w[0].t < w[1].t), "t not strictly increasing");
        prop_assert_eq!(f[0].t, 0.0);
        if n > 1 {
            prop_assert_eq!(f[k - 1].t, 1.0);
        }
        let total: f64 = f.iter().map(|x| f64::from(x.m)).sum();
        prop_assert!((total - 1.0).abs() < 1e-5, "masses sum to {total}");
        if k > 1 {
            for j in 0..k {
                let lo = f64::from(f[j.saturating_sub(1)].t);
                let hi = f64::from(f[(j + 1).min(k - 1)].t);
                prop_assert!((f64::from(f[j].m) - 0.5 * (hi - lo)).abs() < 1e-6,
                    "mass {j} = {} is not half its segments", f[j].m);
            }
        } else {
            prop_assert_eq!(f[0].m, 1.0);
        }
    }

    /// An output buffer one short of the key points gives `CapacityExceeded` with that capacity
    /// (never a panic, never a truncated result); a buffer of exactly the key count succeeds.
    #[test]
    fn capacity_overflow_is_an_error(s in series(), eps in epsilon(), short in 1usize..=4) {
        let idx = keys(&s, eps);
        let k = idx.len();
        let cap = k.saturating_sub(short);
        let mut f = vec![Feature::default(); cap];
        let mut u = vec![0u32; cap];
        let want = Err(SimplifyError::CapacityExceeded { what: Capacity::KeyPoints, capacity: cap });
        prop_assert_eq!(simplify(&s, eps, &mut f), want);
        prop_assert_eq!(key_indices(&s, eps, &mut u), want);
        let mut f = vec![Feature::default(); k];
        prop_assert_eq!(simplify(&s, eps, &mut f), Ok(k));
        let mut u = vec![0u32; k];
        prop_assert_eq!(key_indices(&s, eps, &mut u), Ok(k));
        prop_assert_eq!(&u[..], &idx[..]);
    }
}

/// An epsilon above the whole curve's deviation keeps only the two ends.
#[test]
fn huge_epsilon_keeps_only_ends() {
    let s: Vec<Sample> = (0..100)
        .map(|i| {
            let x = i as f32;
            [x.sin() * 50.0, x, -x]
        })
        .collect();
    assert_eq!(keys(&s, 1e6), vec![0, 99]);
}

/// The same-time reading: a straight line in R^3 traversed at uneven speed is not on its chord
/// (a perpendicular-distance DP would drop the middle sample).
#[test]
fn uneven_speed_on_a_line_is_kept() {
    let s = [[0.0; 3], [90.0, 0.0, 0.0], [100.0, 0.0, 0.0]];
    assert_eq!(keys(&s, 10.0), vec![0, 1, 2]);
}

proptest! {

    /// Douglas-Peucker over a polyline's vertices, given every sample as a vertex (`t` the
    /// frame offsets), is batch DP over the samples, bit for bit: points, times and masses.
    #[test]
    fn resimplify_of_every_sample_is_simplify(s in series(), eps in epsilon()) {
        let mut want = vec![Feature::default(); s.len()];
        let k = simplify(&s, eps, &mut want).unwrap();
        let mut got: Vec<Feature> =
            s.iter().enumerate().map(|(i, &p)| Feature::new(p, i as f32, 0.0)).collect();
        let (n, work) = resimplify(&mut got, eps);
        prop_assert_eq!(&got[..n], &want[..k]);
        prop_assert!(work as usize >= s.len().saturating_sub(2));
    }

    /// Over a subset of the samples (every third, and both ends), every chosen vertex is within
    /// epsilon of the result at its own time, both ends are kept and the masses sum to 1.
    #[test]
    fn resimplify_keeps_every_vertex_within_epsilon(s in series(), eps in epsilon()) {
        let mut pts: Vec<Feature> = s
            .iter()
            .enumerate()
            .filter(|(i, _)| i % 3 == 0 || *i + 1 == s.len())
            .map(|(i, &p)| Feature::new(p, i as f32, 0.0))
            .collect();
        let before = pts.clone();
        let span = before.last().unwrap().t.max(1.0);
        let (n, _) = resimplify(&mut pts, eps);
        let f = &pts[..n];
        prop_assert_eq!(f[0].p, before[0].p);
        prop_assert_eq!(f[n - 1].p, before[before.len() - 1].p);
        let total: f64 = f.iter().map(|x| f64::from(x.m)).sum();
        prop_assert!((total - 1.0).abs() < 1e-5, "masses sum to {total}");
        for v in &before {
            let t = if before.len() > 1 { v.t / span } else { 0.0 };
            let seg = f.windows(2).find(|w| w[0].t <= t && t <= w[1].t);
            let Some(seg) = seg else {
                prop_assert_eq!(n, 1);
                continue;
            };
            let u = if seg[1].t > seg[0].t { (t - seg[0].t) / (seg[1].t - seg[0].t) } else { 0.0 };
            let d: f32 = (0..3)
                .map(|c| {
                    let e = v.p[c] - (seg[0].p[c] + (seg[1].p[c] - seg[0].p[c]) * u);
                    e * e
                })
                .sum::<f32>()
                .sqrt();
            prop_assert!(d <= eps * 1.001 + 1e-3, "vertex at {} is {d} from the result", v.t);
        }
    }
}
