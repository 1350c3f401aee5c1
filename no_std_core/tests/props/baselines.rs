//! Tests of the DTW and Uniform Scaling baselines against plain references in
//! `f64`: the banded DP, the brute-force minimum over scalings, the lower bounds (angles
//! straddling ±180 included), early abandoning and the error paths.
//!
//! Inputs come from a fixed-seed generator, so every failure reproduces.

// Channel loops index several parallel arrays; ranges read more plainly than zips.
#![allow(clippy::needless_range_loop)]

use morphmatch_core::dtw::{band_radius, dtw, effective_radius, lb_keogh, Envelope, FrameMetric};
use morphmatch_core::error::{DtwError, Series};
use morphmatch_core::scaling::{
    deque_len, envelope, max_length, scaled_index, uniform_scaling, us_lower_bound,
};
use morphmatch_core::{JointKind, Sample};

use crate::rng::Rng;

/// How angle data is drawn.
#[derive(Clone, Copy, Debug)]
enum Style {
    /// Uniform over [-540, 540): the circular difference matters everywhere.
    Spread,
    /// A random walk around ±180, raw (jumps of about 360 where it crosses).
    StraddleRaw,
    /// The same walk unwrapped (continuous across ±180), plus a random multiple of 360.
    StraddleUnwrapped,
}

struct Case {
    joints: usize,
    weights: Vec<f32>,
    kinds: Vec<JointKind>,
}

impl Case {
    fn random(rng: &mut Rng, max_joints: usize) -> Case {
        let joints = 1 + rng.below(max_joints);
        let weights = (0..joints)
            .map(|_| {
                if rng.below(8) == 0 {
                    0.0
                } else {
                    rng.range(0.1, 2.0)
                }
            })
            .collect();
        let kinds = (0..joints)
            .map(|_| {
                if rng.below(2) == 0 {
                    JointKind::Angle
                } else {
                    JointKind::Linear
                }
            })
            .collect();
        Case {
            joints,
            weights,
            kinds,
        }
    }

    fn metric(&self) -> FrameMetric<'_> {
        FrameMetric::new(&self.weights, &self.kinds)
    }

    fn series(&self, rng: &mut Rng, frames: usize, style: Style) -> Vec<Sample> {
        let mut out = vec![[0.0; 3]; frames * self.joints];
        for (j, kind) in self.kinds.iter().enumerate() {
            for c in 0..3 {
                let offset = 360.0 * (rng.below(5) as f32 - 2.0);
                let mut walk = rng.range(170.0, 190.0);
                for f in 0..frames {
                    let v = match (kind, style) {
                        (JointKind::Linear, _) => rng.range(-100.0, 100.0),
                        (JointKind::Angle, Style::Spread) => rng.range(-540.0, 540.0),
                        (JointKind::Angle, Style::StraddleRaw) => {
                            walk += rng.range(-6.0, 6.0);
                            let w = walk % 360.0;
                            if w >= 180.0 {
                                w - 360.0
                            } else {
                                w
                            }
                        }
                        (JointKind::Angle, Style::StraddleUnwrapped) => {
                            walk += rng.range(-6.0, 6.0);
                            walk + offset
                        }
                    };
                    out[f * self.joints + j][c] = v;
                }
            }
        }
        out
    }
}

fn style(rng: &mut Rng) -> Style {
    match rng.below(3) {
        0 => Style::Spread,
        1 => Style::StraddleRaw,
        _ => Style::StraddleUnwrapped,
    }
}

/// The frame distance in `f64`, angles reduced by `floor`.
fn frame_ref(a: &[Sample], b: &[Sample], w: &[f32], k: &[JointKind]) -> f64 {
    let mut s = 0.0;
    for j in 0..w.len() {
        let mut e = 0.0;
        for c in 0..3 {
            let mut d = f64::from(a[j][c]) - f64::from(b[j][c]);
            if k[j] == JointKind::Angle {
                d -= 360.0 * ((d + 180.0) / 360.0).floor();
            }
            e += d * d;
        }
        s += f64::from(w[j]) * e.sqrt();
    }
    s
}

/// The plain O(n m) DTW restricted to `|i - j| <= r`, in `f64`.
fn dtw_ref(a: &[Sample], b: &[Sample], case: &Case, r: usize) -> f64 {
    let j = case.joints;
    let (n, m) = (a.len() / j, b.len() / j);
    let mut d = vec![vec![f64::INFINITY; m + 1]; n + 1];
    d[0][0] = 0.0;
    for i in 1..=n {
        for k in 1..=m {
            if (i as i64 - k as i64).unsigned_abs() as usize > r {
                continue;
            }
            let c = frame_ref(
                &a[(i - 1) * j..i * j],
                &b[(k - 1) * j..k * j],
                &case.weights,
                &case.kinds,
            );
            d[i][k] = c + d[i - 1][k - 1].min(d[i - 1][k]).min(d[i][k - 1]);
        }
    }
    d[n][m]
}

/// Uniform Scaling by brute force: every prefix length, indices by the ceiling formula in `f64`.
fn us_ref(q: &[Sample], c: &[Sample], case: &Case, n: usize, l_max: usize) -> f64 {
    let j = case.joints;
    (n..=l_max)
        .map(|len| {
            (0..n)
                .map(|i| {
                    let k = (((i + 1) * len) as f64 / n as f64).ceil() as usize - 1;
                    frame_ref(
                        &q[i * j..(i + 1) * j],
                        &c[k * j..(k + 1) * j],
                        &case.weights,
                        &case.kinds,
                    )
                })
                .sum::<f64>()
        })
        .fold(f64::INFINITY, f64::min)
}

fn close(x: f32, y: f64) -> bool {
    (f64::from(x) - y).abs() <= 1e-4 * (1.0 + y.abs())
}

#[test]
fn dtw_equals_the_banded_reference() {
    let mut rng = Rng(1);
    for t in 0..600 {
        let case = Case::random(&mut rng, 4);
        let (n, m) = (1 + rng.below(40), 1 + rng.below(40));
        let r = rng.below(45);
        let s = style(&mut rng);
        let a = case.series(&mut rng, n, s);
        let b = case.series(&mut rng, m, s);
        let mut scratch = vec![f32::NAN; 2 * (m + 1)];
        let got = dtw(&a, &b, &case.metric(), r, f32::INFINITY, &mut scratch)
            .unwrap()
            .unwrap();
        let want = dtw_ref(&a, &b, &case, effective_radius(n, m, r));
        assert!(
            close(got, want),
            "case {t}: n {n} m {m} r {r}: {got} vs {want}"
        );
    }
}

#[test]
fn dtw_paper_case_one_linear_joint() {
    let mut rng = Rng(2);
    let case = Case {
        joints: 1,
        weights: vec![1.0],
        kinds: vec![JointKind::Linear],
    };
    let r = band_radius(128, 0.1);
    assert_eq!(r, 13);
    for _ in 0..20 {
        let a: Vec<Sample> = (0..128)
            .map(|_| {
                [
                    rng.range(0.0, 100.0),
                    rng.range(0.0, 100.0),
                    rng.range(0.0, 100.0),
                ]
            })
            .collect();
        let b: Vec<Sample> = (0..128)
            .map(|_| {
                [
                    rng.range(0.0, 100.0),
                    rng.range(0.0, 100.0),
                    rng.range(0.0, 100.0),
                ]
            })
            .collect();
        let got = dtw(&a, &b, &case.metric(), r, f32::INFINITY, &mut [0.0; 258])
            .unwrap()
            .unwrap();
        assert!(close(got, dtw_ref(&a, &b, &case, r)));
    }
}

#[test]
fn dtw_is_symmetric_and_zero_on_itself() {
    let mut rng = Rng(3);
    for _ in 0..100 {
        let case = Case::random(&mut rng, 3);
        let (n, m, r) = (1 + rng.below(30), 1 + rng.below(30), rng.below(10));
        let a = case.series(&mut rng, n, Style::Spread);
        let b = case.series(&mut rng, m, Style::Spread);
        let mut s = vec![0.0; 2 * (n.max(m) + 1)];
        let ab = dtw(&a, &b, &case.metric(), r, f32::INFINITY, &mut s)
            .unwrap()
            .unwrap();
        let ba = dtw(&b, &a, &case.metric(), r, f32::INFINITY, &mut s)
            .unwrap()
            .unwrap();
        assert!((ab - ba).abs() <= 1e-4 * (1.0 + ab));
        let aa = dtw(&a, &a, &case.metric(), r, f32::INFINITY, &mut s)
            .unwrap()
            .unwrap();
        assert_eq!(aa, 0.0);
    }
}

/// A 360-degree offset between two takes costs nothing.
#[test]
fn dtw_ignores_whole_turns() {
    let case = Case {
        joints: 1,
        weights: vec![1.0],
        kinds: vec![JointKind::Angle],
    };
    let a: Vec<Sample> = (0..20).map(|i| [170.0 + i as f32, 5.0, -179.0]).collect();
    let b: Vec<Sample> = a
        .iter()
        .map(|s| [s[0] - 720.0, s[1] + 360.0, 179.0])
        .collect();
    let d = dtw(&a, &b, &case.metric(), 2, f32::INFINITY, &mut [0.0; 42])
        .unwrap()
        .unwrap();
    assert!((d - 40.0).abs() < 1e-2, "{d}");
}

fn build_env<'a>(
    s: &[Sample],
    case: &Case,
    r: usize,
    other: usize,
    up: &'a mut Vec<Sample>,
    lo: &'a mut Vec<Sample>,
) -> Envelope<'a> {
    let m = s.len() / case.joints;
    up.resize(other * case.joints, [0.0; 3]);
    lo.resize(other * case.joints, [0.0; 3]);
    let mut dq = vec![0usize; Envelope::deque_len(m, other, r)];
    Envelope::build(s, &case.metric(), r, other, up, lo, &mut dq).unwrap()
}

#[test]
fn envelope_equals_window_extremes() {
    let mut rng = Rng(4);
    for _ in 0..200 {
        let case = Case::random(&mut rng, 3);
        let (n, m, r) = (1 + rng.below(40), 1 + rng.below(40), rng.below(20));
        let s = case.series(&mut rng, m, Style::Spread);
        let (mut up, mut lo) = (Vec::new(), Vec::new());
        let e = build_env(&s, &case, r, n, &mut up, &mut lo);
        let re = effective_radius(n, m, r);
        for i in 0..n {
            let (a, b) = (i.saturating_sub(re), (i + re).min(m - 1));
            for j in 0..case.joints {
                for c in 0..3 {
                    let w = (a..=b).map(|k| s[k * case.joints + j][c]);
                    let max = w.clone().fold(f32::MIN, f32::max);
                    let min = w.fold(f32::MAX, f32::min);
                    assert_eq!(e.upper()[i * case.joints + j][c], max);
                    assert_eq!(e.lower()[i * case.joints + j][c], min);
                }
            }
        }
    }
}

#[test]
fn lb_keogh_is_below_dtw() {
    let mut rng = Rng(5);
    let mut positive = 0;
    for t in 0..1500 {
        let case = Case::random(&mut rng, 3);
        let n = 1 + rng.below(50);
        let m = if rng.below(2) == 0 {
            n
        } else {
            1 + rng.below(50)
        };
        let r = rng.below(12);
        let s = style(&mut rng);
        let a = case.series(&mut rng, n, s);
        let b = case.series(&mut rng, m, s);
        let mut scratch = vec![0.0; 2 * (n.max(m) + 1)];
        let d = dtw(&a, &b, &case.metric(), r, f32::INFINITY, &mut scratch)
            .unwrap()
            .unwrap();
        let (mut up, mut lo) = (Vec::new(), Vec::new());
        let env_b = build_env(&b, &case, r, n, &mut up, &mut lo);
        let lb = lb_keogh(&a, &env_b, &case.metric()).unwrap();
        assert!(lb <= d, "case {t} ({s:?}): lb {lb} > dtw {d}");
        let (mut up, mut lo) = (Vec::new(), Vec::new());
        let env_a = build_env(&a, &case, r, m, &mut up, &mut lo);
        let lb2 = lb_keogh(&b, &env_a, &case.metric()).unwrap();
        assert!(lb2 <= d, "case {t} ({s:?}): reverse lb {lb2} > dtw {d}");
        positive += usize::from(lb > 0.0);
    }
    // The bound is not trivially zero.
    assert!(positive > 1000, "{positive}");
}

/// Tightness where it must be exact: radius 0 between equal lengths is the Euclidean sum.
#[test]
fn lb_keogh_is_tight_at_radius_zero() {
    let mut rng = Rng(6);
    for _ in 0..200 {
        let case = Case::random(&mut rng, 3);
        let n = 1 + rng.below(40);
        let s = style(&mut rng);
        let a = case.series(&mut rng, n, s);
        let b = case.series(&mut rng, n, s);
        let d = dtw(
            &a,
            &b,
            &case.metric(),
            0,
            f32::INFINITY,
            &mut vec![0.0; 2 * n + 2],
        )
        .unwrap()
        .unwrap();
        let (mut up, mut lo) = (Vec::new(), Vec::new());
        let e = build_env(&b, &case, 0, n, &mut up, &mut lo);
        let lb = lb_keogh(&a, &e, &case.metric()).unwrap();
        assert!(lb <= d && lb >= d * 0.999 - 1e-3, "{lb} vs {d}");
    }
}

/// Angles straddling ±180: the raw envelope of a window that jumps from 179 to -179 is an arc of
/// 358 degrees, never the short way round, so the bound stays below the DTW.
#[test]
fn lb_keogh_straddling_180() {
    let case = Case {
        joints: 1,
        weights: vec![1.0],
        kinds: vec![JointKind::Angle],
    };
    let b: Vec<Sample> = [178.0, 179.5, -179.5, -178.0, 179.0]
        .iter()
        .map(|&x| [x, 0.0, 0.0])
        .collect();
    let a: Vec<Sample> = [-179.0, 180.0, 179.0, -179.0, 178.5]
        .iter()
        .map(|&x| [x, 0.0, 0.0])
        .collect();
    let d = dtw(&a, &b, &case.metric(), 1, f32::INFINITY, &mut [0.0; 12])
        .unwrap()
        .unwrap();
    assert!(d < 10.0, "{d}");
    let (mut up, mut lo) = (Vec::new(), Vec::new());
    let e = build_env(&b, &case, 1, 5, &mut up, &mut lo);
    assert!(lb_keogh(&a, &e, &case.metric()).unwrap() <= d);
    // Far from the window, the arc still bounds: 0 against values near 180.
    let z: Vec<Sample> = vec![[0.0; 3]; 5];
    let lbz = lb_keogh(&z, &e, &case.metric()).unwrap();
    let dz = dtw(&z, &b, &case.metric(), 1, f32::INFINITY, &mut [0.0; 12])
        .unwrap()
        .unwrap();
    assert!(lbz <= dz, "{lbz} vs {dz}");
}

#[test]
fn dtw_abandoning_never_changes_a_result_under_the_bound() {
    let mut rng = Rng(7);
    for _ in 0..500 {
        let case = Case::random(&mut rng, 3);
        let (n, m, r) = (1 + rng.below(30), 1 + rng.below(30), rng.below(12));
        let s = style(&mut rng);
        let a = case.series(&mut rng, n, s);
        let b = case.series(&mut rng, m, s);
        let mut sc = vec![0.0; 2 * (m + 1)];
        let full = dtw(&a, &b, &case.metric(), r, f32::INFINITY, &mut sc)
            .unwrap()
            .unwrap();
        assert_eq!(
            dtw(&a, &b, &case.metric(), r, full, &mut sc).unwrap(),
            Some(full)
        );
        let bound = full * rng.range(0.0, 2.0);
        match dtw(&a, &b, &case.metric(), r, bound, &mut sc).unwrap() {
            Some(d) => assert_eq!(d.to_bits(), full.to_bits()),
            None => assert!(full > bound),
        }
    }
}

#[test]
fn uniform_scaling_equals_brute_force() {
    let mut rng = Rng(8);
    for t in 0..400 {
        let case = Case::random(&mut rng, 3);
        let n = 1 + rng.below(40);
        let nq = n + rng.below(5);
        let m = n + rng.below(30);
        let scale = [1.0, 1.1, 1.2, 1.5, 2.0][rng.below(5)];
        let s = style(&mut rng);
        let q = case.series(&mut rng, nq, s);
        let c = case.series(&mut rng, m, s);
        let got = uniform_scaling(&q, &c, &case.metric(), n, scale, f32::INFINITY)
            .unwrap()
            .unwrap();
        let l_max = max_length(n, scale, m).unwrap();
        assert!(l_max >= n && l_max <= m);
        let want = us_ref(&q, &c, &case, n, l_max);
        assert!(close(got, want), "case {t}: {got} vs {want}");
    }
}

#[test]
fn scaled_index_is_the_ceiling_rule() {
    for n in 1usize..60 {
        for len in n..3 * n {
            for j in 0..n {
                let want = ((j + 1) * len).div_ceil(n) - 1;
                assert_eq!(scaled_index(j, len, n), want);
            }
            assert_eq!(scaled_index(n - 1, len, n), len - 1);
        }
    }
    assert_eq!(max_length(128, 1.2, 1000), Ok(153));
}

#[test]
fn us_bound_is_below_us() {
    let mut rng = Rng(9);
    let mut positive = 0;
    for t in 0..1000 {
        let case = Case::random(&mut rng, 3);
        let n = 1 + rng.below(50);
        let m = n + rng.below(30);
        let scale = [1.0, 1.2, 1.5][rng.below(3)];
        let s = style(&mut rng);
        let nq = n + rng.below(3);
        let q = case.series(&mut rng, nq, s);
        let c = case.series(&mut rng, m, s);
        let us = uniform_scaling(&q, &c, &case.metric(), n, scale, f32::INFINITY)
            .unwrap()
            .unwrap();
        let (mut up, mut lo) = (
            vec![[0.0; 3]; n * case.joints],
            vec![[0.0; 3]; n * case.joints],
        );
        let mut dq = vec![0usize; deque_len(n, scale, m)];
        let e = envelope(&c, &case.metric(), n, scale, &mut up, &mut lo, &mut dq).unwrap();
        let lb = us_lower_bound(&q, &e, &case.metric()).unwrap();
        assert!(lb <= us, "case {t} ({s:?}): {lb} > {us}");
        positive += usize::from(lb > 0.0);
    }
    assert!(positive > 700, "{positive}");
}

#[test]
fn us_abandoning_never_changes_a_result_under_the_bound() {
    let mut rng = Rng(10);
    for _ in 0..400 {
        let case = Case::random(&mut rng, 2);
        let n = 1 + rng.below(30);
        let m = n + rng.below(10);
        let q = case.series(&mut rng, n, Style::Spread);
        let c = case.series(&mut rng, m, Style::Spread);
        let full = uniform_scaling(&q, &c, &case.metric(), n, 1.2, f32::INFINITY)
            .unwrap()
            .unwrap();
        assert_eq!(
            uniform_scaling(&q, &c, &case.metric(), n, 1.2, full).unwrap(),
            Some(full)
        );
        let bound = full * rng.range(0.0, 2.0);
        match uniform_scaling(&q, &c, &case.metric(), n, 1.2, bound).unwrap() {
            Some(d) => assert_eq!(d.to_bits(), full.to_bits()),
            None => assert!(full > bound),
        }
    }
}

fn lin1() -> Case {
    Case {
        joints: 1,
        weights: vec![1.0],
        kinds: vec![JointKind::Linear],
    }
}

const OK: [Sample; 3] = [[0.0; 3], [1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];

#[test]
fn nan_gives_an_error() {
    let c = lin1();
    let mut bad = OK;
    bad[1][2] = f32::NAN;
    let e = Err(DtwError::NonFinite {
        series: Series::Second,
        frame: 1,
    });
    assert_eq!(dtw(&OK, &bad, &c.metric(), 1, 1.0, &mut [0.0; 8]), e);
    assert_eq!(uniform_scaling(&OK, &bad, &c.metric(), 3, 1.2, 1.0), e);
    let (mut u, mut l, mut d) = ([[0.0; 3]; 3], [[0.0; 3]; 3], [0; 8]);
    assert_eq!(
        Envelope::build(&bad, &c.metric(), 1, 3, &mut u, &mut l, &mut d),
        Err(DtwError::NonFinite {
            series: Series::Second,
            frame: 1
        })
    );
    assert_eq!(
        dtw(&OK, &OK, &c.metric(), 1, f32::NAN, &mut [0.0; 8]),
        Err(DtwError::BadBound)
    );
    assert_eq!(
        dtw(
            &OK,
            &OK,
            &FrameMetric::new(&[f32::NAN], &c.kinds),
            1,
            1.0,
            &mut [0.0; 8]
        ),
        Err(DtwError::BadWeight { joint: 0 })
    );
    assert_eq!(
        uniform_scaling(&OK, &OK, &c.metric(), 3, f32::NAN, 1.0),
        Err(DtwError::BadScale)
    );
}

#[test]
fn infinity_gives_an_error() {
    let c = lin1();
    let mut bad = OK;
    bad[2][0] = f32::NEG_INFINITY;
    assert_eq!(
        dtw(&bad, &OK, &c.metric(), 1, 1.0, &mut [0.0; 8]),
        Err(DtwError::NonFinite {
            series: Series::First,
            frame: 2
        })
    );
    let (mut u, mut l) = ([[0.0; 3]; 3], [[0.0; 3]; 3]);
    let env = lb_env(&OK, &c, &mut u, &mut l);
    assert!(lb_keogh(&bad, &env, &c.metric()).is_err());
    assert!(us_lower_bound(&bad, &env, &c.metric()).is_err());
    assert_eq!(
        uniform_scaling(&OK, &OK, &c.metric(), 3, f32::INFINITY, 1.0),
        Err(DtwError::BadScale)
    );
    // Finite input whose distance overflows f32.
    let big = [[1e18, 1e18, 1e18], [-1e18, -1e18, -1e18]];
    let heavy = FrameMetric::new(&[3e38], &c.kinds);
    assert_eq!(
        dtw(&big, &big[1..], &heavy, 1, f32::INFINITY, &mut [0.0; 4]),
        Err(DtwError::Overflow)
    );
    assert_eq!(
        uniform_scaling(&big[1..], &big, &heavy, 1, 1.0, f32::INFINITY),
        Err(DtwError::Overflow)
    );
}

fn lb_env<'a>(s: &[Sample], c: &Case, u: &'a mut [Sample], l: &'a mut [Sample]) -> Envelope<'a> {
    Envelope::build(s, &c.metric(), 1, s.len(), u, l, &mut [0; 8]).unwrap()
}

#[test]
fn empty_gives_an_error() {
    let c = lin1();
    assert_eq!(
        dtw(&[], &OK, &c.metric(), 1, 1.0, &mut [0.0; 8]),
        Err(DtwError::Empty {
            series: Series::First
        })
    );
    assert_eq!(
        dtw(&OK, &[], &c.metric(), 1, 1.0, &mut [0.0; 8]),
        Err(DtwError::Empty {
            series: Series::Second
        })
    );
    assert_eq!(
        dtw(&OK, &OK, &FrameMetric::new(&[], &[]), 1, 1.0, &mut [0.0; 8]),
        Err(DtwError::NoJoints)
    );
    assert_eq!(
        dtw(
            &OK,
            &OK,
            &FrameMetric::new(&[1.0], &[]),
            1,
            1.0,
            &mut [0.0; 8]
        ),
        Err(DtwError::JointCountMismatch)
    );
    assert!(uniform_scaling(&[], &OK, &c.metric(), 1, 1.2, 1.0).is_err());
    assert_eq!(
        uniform_scaling(&OK, &OK, &c.metric(), 0, 1.2, 1.0),
        Err(DtwError::Empty {
            series: Series::First
        })
    );
    let (mut u, mut l) = ([[0.0; 3]; 3], [[0.0; 3]; 3]);
    assert!(Envelope::build(&OK, &c.metric(), 1, 0, &mut u, &mut l, &mut [0; 8]).is_err());
}

#[test]
fn oversized_gives_an_error() {
    let c = lin1();
    let two = FrameMetric::new(&[1.0, 1.0], &[JointKind::Linear, JointKind::Angle]);
    // Three samples are not a whole number of two-joint frames.
    assert_eq!(
        dtw(&OK, &OK[..2], &two, 1, 1.0, &mut [0.0; 8]),
        Err(DtwError::Ragged {
            series: Series::First
        })
    );
    // Scratch for 3 frames is 8 floats.
    assert_eq!(
        dtw(&OK, &OK, &c.metric(), 1, 1.0, &mut [0.0; 7]),
        Err(DtwError::ScratchTooSmall { needed: 8 })
    );
    let (mut u, mut l) = ([[0.0; 3]; 3], [[0.0; 3]; 3]);
    assert_eq!(
        Envelope::build(&OK, &c.metric(), 1, 3, &mut u[..2], &mut l, &mut [0; 8]),
        Err(DtwError::ScratchTooSmall { needed: 3 })
    );
    assert_eq!(
        Envelope::build(&OK, &c.metric(), 1, 3, &mut u, &mut l, &mut [0; 3]),
        Err(DtwError::ScratchTooSmall { needed: 4 })
    );
    assert!(envelope(&OK, &c.metric(), 3, 2.0, &mut u, &mut l, &mut [0; 1]).is_err());
    // Values past the limits of their kind.
    let angle = FrameMetric::new(&[1.0], &[JointKind::Angle]);
    let huge = [[0.0, 2e8, 0.0]];
    assert_eq!(
        dtw(&OK, &huge, &angle, 1, 1.0, &mut [0.0; 4]),
        Err(DtwError::OutOfRange {
            series: Series::Second,
            frame: 0
        })
    );
    assert!(dtw(&OK, &huge, &c.metric(), 1, 1.0, &mut [0.0; 4]).is_ok());
    assert_eq!(
        dtw(&OK, &[[2e18, 0.0, 0.0]], &c.metric(), 1, 1.0, &mut [0.0; 4]),
        Err(DtwError::OutOfRange {
            series: Series::Second,
            frame: 0
        })
    );
    // Lengths: a candidate or query shorter than n, an envelope for another length.
    assert_eq!(
        uniform_scaling(&OK, &OK[..2], &c.metric(), 3, 1.2, 1.0),
        Err(DtwError::TooShort {
            series: Series::Second,
            needed: 3
        })
    );
    assert_eq!(
        uniform_scaling(&OK[..2], &OK, &c.metric(), 3, 1.2, 1.0),
        Err(DtwError::TooShort {
            series: Series::First,
            needed: 3
        })
    );
    assert_eq!(
        uniform_scaling(&OK, &OK, &c.metric(), 3, 0.5, 1.0),
        Err(DtwError::BadScale)
    );
    let e = Envelope::build(&OK, &c.metric(), 1, 3, &mut u, &mut l, &mut [0; 8]).unwrap();
    assert_eq!(
        lb_keogh(&OK[..2], &e, &c.metric()),
        Err(DtwError::EnvelopeMismatch)
    );
    assert_eq!(
        us_lower_bound(&OK[..2], &e, &c.metric()),
        Err(DtwError::TooShort {
            series: Series::First,
            needed: 3
        })
    );
    // A radius far past the lengths is an unconstrained DTW, not an overflow.
    let d = dtw(
        &OK,
        &OK[..2],
        &c.metric(),
        usize::MAX,
        f32::INFINITY,
        &mut [0.0; 6],
    );
    assert!(d.unwrap().is_some());
    assert_eq!(max_length(3, 1e30, 3), Ok(3));
}

#[test]
fn errors_display_in_lower_case() {
    let e = DtwError::NonFinite {
        series: Series::First,
        frame: 3,
    };
    assert_eq!(e.to_string(), "first series: non-finite value in frame 3");
    assert_eq!(
        DtwError::ScratchTooSmall { needed: 8 }.to_string(),
        "scratch too small: 8 elements needed"
    );
}
