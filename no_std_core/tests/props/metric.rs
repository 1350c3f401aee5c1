//! The metric properties that indexing and pruning rely on (docs/design.md, "Ground distance" and
//! "EMD per joint"): the ground distance is eq. 3 with circular differences for angles, the EMD is
//! zero on equal sets, symmetric, obeys the triangle inequality and ignores 360-degree offsets of
//! angles, and the centroid bound never exceeds it.

use crate::emd_lp::emd;
use crate::gen::{self, Coords, Masses};
use crate::oracle::{lp_emd, masses, ref_diff, ref_ground};
use morphmatch_core::distance::centroid_bound;
use morphmatch_core::emd::ground_distance;
use morphmatch_core::{Feature, Ground, JointKind};
use proptest::prelude::*;

/// Tolerance 1e-4 relative to `v`, absolute below 1.
fn tol(v: f64) -> f64 {
    1e-4 * v.abs().max(1.0)
}

/// A set of 1..=40 points of the given kind, any coordinate and mass mode.
fn any_set(kind: JointKind) -> impl Strategy<Value = Vec<Feature>> {
    gen::size().prop_flat_map(move |n| gen::set(n, kind))
}

/// Two or three sets sharing one ground.
fn pair() -> impl Strategy<Value = (Ground, Vec<Feature>, Vec<Feature>)> {
    gen::ground().prop_flat_map(|g| (Just(g), any_set(g.kind), any_set(g.kind)))
}

fn triple() -> impl Strategy<Value = (Ground, Vec<Feature>, Vec<Feature>, Vec<Feature>)> {
    gen::ground().prop_flat_map(|g| {
        let s = move || (1usize..=16).prop_flat_map(move |n| gen::set(n, g.kind));
        (Just(g), s(), s(), s())
    })
}

/// A feature with coordinates anywhere in [-1000, 1000) and any time in [0, 1].
fn feature() -> impl Strategy<Value = Feature> {
    (
        -1000.0f32..1000.0,
        -1000.0f32..1000.0,
        -1000.0f32..1000.0,
        0.0f32..=1.0,
    )
        .prop_map(|(x, y, z, t)| Feature::new([x, y, z], t, 1.0))
}

/// The mass-weighted centroid in (x, y, z, lambda t), in f64.
fn centroid(s: &[Feature], lambda: f32) -> [f64; 4] {
    let m = masses(s);
    let mut c = [0.0; 4];
    for (f, w) in s.iter().zip(&m) {
        for (ck, pk) in c.iter_mut().zip(f.p) {
            *ck += w * f64::from(pk);
        }
        c[3] += w * f64::from(lambda) * f64::from(f.t);
    }
    c
}

proptest! {
    #![proptest_config(gen::config(300, 0x3e7_0001))]

    /// Paper eq. 3 with circular differences for angles, plain for linear channels; symmetric,
    /// zero on a point itself.
    #[test]
    fn ground_distance_is_eq3(a in feature(), b in feature(), g in gen::ground()) {
        let got = ground_distance(&a, &b, &g);
        let want = ref_ground(&a, &b, g.lambda, g.kind);
        // f32 rounding of `a - b` for coordinates up to 1000 is about 1e-4 absolute.
        let mag = a.p.iter().chain(&b.p).fold(0.0f64, |m, v| m.max(f64::from(v.abs())));
        let tol = 1e-5 * want.max(1.0) + 1e-6 * mag;
        prop_assert!((f64::from(got) - want).abs() <= tol, "{got} != {want}");
        let back = ground_distance(&b, &a, &g);
        prop_assert!((f64::from(got) - f64::from(back)).abs() <= tol, "{got} vs {back}");
        prop_assert_eq!(ground_distance(&a, &a, &g), 0.0);
    }

    /// For angles, a whole turn on any channel costs nothing.
    #[test]
    fn ground_distance_ignores_whole_turns(a in feature(), k in (-2i32..=2, -2i32..=2, -2i32..=2), lambda in gen::lambda()) {
        let g = Ground { lambda, kind: JointKind::Angle };
        let mut b = a;
        b.p = [a.p[0] + 360.0 * k.0 as f32, a.p[1] + 360.0 * k.1 as f32, a.p[2] + 360.0 * k.2 as f32];
        let d = ground_distance(&a, &b, &g);
        prop_assert!(d < 1e-3, "{d}");
    }

    /// EMD(a, a) = 0, also against the same set reordered (within 1e-4 of the data's scale).
    #[test]
    fn emd_zero_on_equal_sets(
        (g, a, b) in gen::ground().prop_flat_map(|g| any_set(g.kind).prop_flat_map(move |a| {
            (Just(g), Just(a.clone()), Just(a).prop_shuffle())
        }))
    ) {
        let s = gen::scale(&[&a], g.lambda);
        let d = emd(&a, &a, &g)?;
        prop_assert!(d.abs() as f64 <= 1e-4 * s, "EMD(a, a) = {d}");
        let d = emd(&a, &b, &g)?;
        prop_assert!(d.abs() as f64 <= 1e-4 * s, "EMD(a, shuffled a) = {d}");
    }

    /// EMD(a, b) = EMD(b, a) within 1e-4 relative; and it is non-negative.
    #[test]
    fn emd_symmetric((g, a, b) in pair()) {
        let ab = emd(&a, &b, &g)?;
        let ba = emd(&b, &a, &g)?;
        prop_assert!(ab >= 0.0);
        prop_assert!((f64::from(ab) - f64::from(ba)).abs() <= tol(f64::from(ab)), "{ab} vs {ba}");
    }

    /// EMD(a, c) <= EMD(a, b) + EMD(b, c) within 1e-4 relative.
    #[test]
    fn emd_triangle_inequality((g, a, b, c) in triple()) {
        let ab = f64::from(emd(&a, &b, &g)?);
        let bc = f64::from(emd(&b, &c, &g)?);
        let ac = f64::from(emd(&a, &c, &g)?);
        prop_assert!(ac <= ab + bc + tol(ab + bc), "{ac} > {ab} + {bc}");
    }

    /// Angles: shifting any coordinate of any point by whole turns leaves the EMD unchanged.
    #[test]
    fn emd_ignores_whole_turns(
        (lambda, a, b, k) in (gen::lambda(), gen::size(), gen::size()).prop_flat_map(|(l, n, m)| (
            Just(l),
            gen::set(n, JointKind::Angle),
            gen::set(m, JointKind::Angle),
            prop::collection::vec(-2i32..=2, 3 * n),
        ))
    ) {
        let g = Ground { lambda, kind: JointKind::Angle };
        let mut a2 = a.clone();
        for (i, f) in a2.iter_mut().enumerate() {
            for c in 0..3 {
                f.p[c] += 360.0 * k[3 * i + c] as f32;
            }
        }
        let d1 = f64::from(emd(&a, &b, &g)?);
        let d2 = f64::from(emd(&a2, &b, &g)?);
        prop_assert!((d1 - d2).abs() <= tol(d1), "{d1} vs {d2} after whole turns");
    }

    /// Linear: the centroid bound is the distance between the mass-weighted centroids in
    /// (x, y, z, lambda t), and at most the EMD (and the LP optimum).
    #[test]
    fn centroid_bound_linear(
        (lambda, a, b) in gen::lambda().prop_flat_map(|l| (Just(l), any_set(JointKind::Linear), any_set(JointKind::Linear)))
    ) {
        let g = Ground { lambda, kind: JointKind::Linear };
        let cb = f64::from(centroid_bound(&a, &b, &g));
        let (ca, cc) = (centroid(&a, lambda), centroid(&b, lambda));
        let want = (0..4).map(|k| (ca[k] - cc[k]).powi(2)).sum::<f64>().sqrt();
        prop_assert!((cb - want).abs() <= tol(want), "centroid bound {cb}, centroid distance {want}");
        let d = f64::from(emd(&a, &b, &g)?);
        prop_assert!(cb <= d + tol(d), "centroid bound {cb} > EMD {d}");
        let lp = lp_emd(&a, &b, lambda, g.kind).cost;
        prop_assert!(cb <= lp + tol(lp), "centroid bound {cb} > LP optimum {lp}");
    }

    /// Angles: the bound is valid for circular differences, on spread data and on data
    /// straddling +-180 (where the plain centroid distance is far above the EMD).
    #[test]
    fn centroid_bound_angle(
        (lambda, a, b) in (gen::lambda(), gen::size(), gen::size(), prop_oneof![Just(Coords::Straddle), Just(Coords::Spread), Just(Coords::Grid)])
            .prop_flat_map(|(l, n, m, c)| (
                Just(l),
                gen::set_with(n, JointKind::Angle, c, Masses::Random),
                gen::set_with(m, JointKind::Angle, c, Masses::Segments),
            ))
    ) {
        let g = Ground { lambda, kind: JointKind::Angle };
        let cb = centroid_bound(&a, &b, &g);
        prop_assert!(cb.is_finite() && cb >= 0.0, "{cb}");
        let cb = f64::from(cb);
        let d = f64::from(emd(&a, &b, &g)?);
        prop_assert!(cb <= d + tol(d), "centroid bound {cb} > EMD {d}");
        let lp = lp_emd(&a, &b, lambda, g.kind).cost;
        prop_assert!(cb <= lp + tol(lp), "centroid bound {cb} > LP optimum {lp}");
    }
}

/// `lambda` times the 1-D Wasserstein distance between the time marginals, in f64: the area
/// between the two cumulative mass curves.
fn time_w1(a: &[Feature], b: &[Feature], lambda: f32) -> f64 {
    let (ta, tb) = (
        a.iter().map(|f| f64::from(f.m)).sum::<f64>(),
        b.iter().map(|f| f64::from(f.m)).sum::<f64>(),
    );
    let mut ts: Vec<f64> = a.iter().chain(b).map(|f| f64::from(f.t)).collect();
    ts.sort_by(f64::total_cmp);
    let cdf = |s: &[Feature], total: f64, t: f64| {
        s.iter()
            .filter(|f| f64::from(f.t) <= t)
            .map(|f| f64::from(f.m))
            .sum::<f64>()
            / total
    };
    let mut area = 0.0;
    for w in ts.windows(2) {
        area += (cdf(a, ta, w[0]) - cdf(b, tb, w[0])).abs() * (w[1] - w[0]);
    }
    f64::from(lambda) * area
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The time bound (the matcher's second pruning bound) is lambda times the time marginals'
    /// 1-D Wasserstein distance, and at most the EMD and the LP optimum, for both kinds.
    #[test]
    fn time_bound_is_the_time_marginal_distance_and_at_most_the_emd(
        (g, mut a, mut b) in pair()
    ) {
        use morphmatch_core::distance::time_bound;
        a.sort_by(|x, y| x.t.total_cmp(&y.t));
        b.sort_by(|x, y| x.t.total_cmp(&y.t));
        let tb = time_bound(&a, &b, g.lambda);
        prop_assert!(tb.is_finite() && tb >= 0.0, "{tb}");
        let tb = f64::from(tb);
        let want = time_w1(&a, &b, g.lambda);
        prop_assert!((tb - want).abs() <= tol(want), "time bound {tb}, time W1 {want}");
        let d = f64::from(emd(&a, &b, &g)?);
        prop_assert!(tb <= d + tol(d), "time bound {tb} > EMD {d}");
        let lp = lp_emd(&a, &b, g.lambda, g.kind).cost;
        prop_assert!(tb <= lp + tol(lp), "time bound {tb} > LP optimum {lp}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The matcher's combined bound (`Centroid::bound_with_time`: the channels' centroid
    /// distance with the time bound, by Minkowski) is at least both bounds it combines, and at
    /// most the EMD and the LP optimum: linear sets, and angles spread or straddling +-180.
    #[test]
    fn the_combined_bound_is_at_least_both_and_at_most_the_emd(
        (g, mut a, mut b) in prop_oneof![
            pair(),
            (gen::lambda(), gen::size(), gen::size(), prop_oneof![Just(Coords::Straddle), Just(Coords::Spread)])
                .prop_flat_map(|(l, n, m, c)| (
                    Just(Ground { lambda: l, kind: JointKind::Angle }),
                    gen::set_with(n, JointKind::Angle, c, Masses::Random),
                    gen::set_with(m, JointKind::Angle, c, Masses::Segments),
                )),
        ]
    ) {
        use morphmatch_core::distance::{time_bound, Centroid};
        a.sort_by(|x, y| x.t.total_cmp(&y.t));
        b.sort_by(|x, y| x.t.total_cmp(&y.t));
        let (ca, cb) = (Centroid::with_circle(&a, &g), Centroid::with_circle(&b, &g));
        let t = time_bound(&a, &b, g.lambda);
        let both = ca.bound_with_time(&cb, t);
        prop_assert!(both.is_some());
        let both = both.unwrap();
        prop_assert!(both.is_finite() && both >= 0.0, "{both}");
        let c = ca.bound(&cb).unwrap();
        // Both parts and the norm carry a relative margin of 1e-5 (a bound must not exceed the
        // f32 EMD by rounding).
        let slack = |v: f32| 5e-5 * f64::from(v).abs() + 1e-6;
        prop_assert!(f64::from(both) + slack(t) >= f64::from(t), "combined {both} < time {t}");
        // On circles the combined bound leaves the time out of the centroids: compare the
        // plain case only, where both use the plain means.
        if g.kind == JointKind::Linear {
            prop_assert!(f64::from(both) + slack(c) >= f64::from(c), "combined {both} < centroid {c}");
        }
        let both = f64::from(both);
        let d = f64::from(emd(&a, &b, &g)?);
        prop_assert!(both <= d + tol(d), "combined bound {both} > EMD {d}");
        let lp = lp_emd(&a, &b, g.lambda, g.kind).cost;
        prop_assert!(both <= lp + tol(lp), "combined bound {both} > LP optimum {lp}");
    }
}

#[test]
fn time_bound_of_bad_input_is_zero() {
    use morphmatch_core::distance::time_bound;
    let a = [
        Feature::new([0.0; 3], 0.0, 0.5),
        Feature::new([0.0; 3], 1.0, 0.5),
    ];
    let b = [Feature::new([0.0; 3], 0.0, 1.0)];
    assert!((time_bound(&a, &b, 2.0) - 1.0).abs() < 1e-4);
    assert_eq!(time_bound(&a, &[], 2.0), 0.0);
    assert_eq!(time_bound(&a, &b, f32::NAN), 0.0);
    let nan = [Feature::new([0.0; 3], 0.0, f32::NAN)];
    assert_eq!(time_bound(&a, &nan, 2.0), 0.0);
    let nan_t = [Feature::new([0.0; 3], f32::NAN, 1.0)];
    assert_eq!(time_bound(&a, &nan_t, 2.0), 0.0);
    let zero = [Feature::new([0.0; 3], 0.5, 0.0)];
    assert_eq!(time_bound(&a, &zero, 2.0), 0.0);
    // A time that is not finite anywhere in a set, first, inside or last, in either set.
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for at in 0..3 {
            let mut c = [
                Feature::new([0.0; 3], 0.0, 0.25),
                Feature::new([0.0; 3], 0.5, 0.5),
                Feature::new([0.0; 3], 1.0, 0.25),
            ];
            c[at].t = bad;
            assert_eq!(time_bound(&a, &c, 2.0), 0.0, "{bad} at {at}");
            assert_eq!(time_bound(&c, &a, 2.0), 0.0, "{bad} at {at}");
        }
    }
}

/// The case that makes a plain centroid bound invalid for angles: every point near +-180, the two
/// sets on opposite sides of the seam. The EMD is small (about 2 degrees per point), the plain
/// centroid distance about 358.
#[test]
fn centroid_bound_angle_across_the_seam() {
    let g = Ground {
        lambda: 1.0,
        kind: JointKind::Angle,
    };
    let a = [Feature::new([179.0, 0.0, 0.0], 0.5, 1.0)];
    let b = [Feature::new([-179.0, 0.0, 0.0], 0.5, 1.0)];
    let cb = centroid_bound(&a, &b, &g);
    assert!(cb <= 2.0 + 1e-4, "centroid bound {cb} > EMD 2");
    let a = [
        Feature::new([170.0, -175.0, 0.0], 0.0, 0.5),
        Feature::new([178.0, 179.0, 0.0], 1.0, 0.5),
    ];
    let b = [
        Feature::new([-172.0, 175.0, 0.0], 0.0, 0.5),
        Feature::new([-179.0, -178.0, 0.0], 1.0, 0.5),
    ];
    let lp = lp_emd(&a, &b, 1.0, JointKind::Angle).cost;
    assert!(lp < 20.0, "{lp}");
    let cb = f64::from(centroid_bound(&a, &b, &g));
    assert!(cb <= lp + 1e-4, "centroid bound {cb} > LP optimum {lp}");
    assert!(ref_diff(JointKind::Angle, 179.0, -179.0).abs() < 2.0 + 1e-9);
}
