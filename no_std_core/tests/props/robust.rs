//! Untrusted input never panics (CONVENTIONS.md item 4): NaN, infinities, empty and oversized
//! inputs give the documented error, one test per case; then proptests feed arbitrary f32 bit
//! patterns into `simplify`, `emd` and `motion_distance` and only ask for a `Result`.

use crate::gen;
use morphmatch_core::distance::{centroid_bound, motion_distance};
use morphmatch_core::emd::ground_distance;
use morphmatch_core::error::{Capacity, DistanceError, EmdError, SimplifyError};
use morphmatch_core::simplify::{key_indices, resimplify, simplify};
use morphmatch_core::{Distance, EmdSolver, Feature, Ground, JointKind, Sample};
use proptest::prelude::*;

const G: Ground = Ground {
    lambda: 128.0,
    kind: JointKind::Angle,
};

fn two() -> [Feature; 2] {
    [
        Feature::new([1.0, 2.0, 3.0], 0.0, 0.5),
        Feature::new([10.0, -20.0, 30.0], 1.0, 0.5),
    ]
}

fn one() -> [Feature; 1] {
    [Feature::new([0.0, 0.0, 0.0], 0.5, 1.0)]
}

fn emd(a: &[Feature], b: &[Feature], g: &Ground) -> Result<f32, EmdError> {
    EmdSolver::<8>::new().emd(a, b, g)
}

/// `emd(a, b)` and `emd(b, a)` both give `want`.
fn both_ways(a: &[Feature], b: &[Feature], want: EmdError) {
    assert_eq!(emd(a, b, &G), Err(want), "a = {a:?}, b = {b:?}");
    assert_eq!(emd(b, a, &G), Err(want), "a = {b:?}, b = {a:?}");
}

// ---- simplify ----

#[test]
fn resimplify_bad_points_neither_panic_nor_loop() {
    let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
    for &x in &bad {
        for which in 0..3 {
            // A bad sample, a bad time, or times out of order.
            let mut f: Vec<Feature> = (0..7)
                .map(|i| Feature::new([i as f32, (i * i) as f32, 0.0], i as f32, 0.0))
                .collect();
            match which {
                0 => f[3].p[1] = x,
                1 => f[3].t = x,
                _ => f[3].t = 9.0,
            }
            let (n, _) = resimplify(&mut f, 0.5);
            assert!((1..=7).contains(&n), "{n}");
        }
    }
    assert_eq!(resimplify(&mut [], 1.0).0, 0);
    let mut one = [Feature::new([1.0; 3], 0.0, 0.0)];
    assert_eq!(resimplify(&mut one, 1.0), (1, 0));
    assert_eq!(one[0].m, 1.0);
}

#[test]
fn simplify_empty() {
    let mut f = [Feature::default(); 4];
    assert_eq!(simplify(&[], 10.0, &mut f), Err(SimplifyError::Empty));
    assert_eq!(
        key_indices(&[], 10.0, &mut [0; 4]),
        Err(SimplifyError::Empty)
    );
}

#[test]
fn simplify_nan_and_infinite_samples() {
    let mut f = [Feature::default(); 8];
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for c in 0..3 {
            let mut s: Vec<Sample> = (0..5).map(|i| [i as f32; 3]).collect();
            s[3][c] = bad;
            assert_eq!(
                simplify(&s, 1.0, &mut f),
                Err(SimplifyError::NonFinite { index: 3 })
            );
            assert_eq!(
                key_indices(&s, 1.0, &mut [0; 8]),
                Err(SimplifyError::NonFinite { index: 3 })
            );
        }
    }
}

#[test]
fn simplify_bad_epsilon() {
    let s = [[0.0; 3], [1.0; 3]];
    let mut f = [Feature::default(); 2];
    for eps in [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        -1.0,
        -f32::MIN_POSITIVE,
    ] {
        assert_eq!(
            simplify(&s, eps, &mut f),
            Err(SimplifyError::BadEpsilon),
            "{eps}"
        );
        assert_eq!(
            key_indices(&s, eps, &mut [0; 2]),
            Err(SimplifyError::BadEpsilon)
        );
    }
}

#[test]
fn simplify_oversized() {
    let zig: Vec<Sample> = (0..10)
        .map(|i| [if i % 2 == 0 { 0.0 } else { 100.0 }; 3])
        .collect();
    for cap in 0..10 {
        let mut f = vec![Feature::default(); cap];
        assert_eq!(
            simplify(&zig, 1.0, &mut f),
            Err(SimplifyError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity: cap
            })
        );
    }
    let mut f = [Feature::default(); 10];
    assert_eq!(simplify(&zig, 1.0, &mut f), Ok(10));
}

// ---- emd ----

#[test]
fn emd_empty() {
    both_ways(&[], &two(), EmdError::Empty);
    assert_eq!(emd(&[], &[], &G), Err(EmdError::Empty));
}

#[test]
fn emd_nan_and_infinite() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for field in 0..5 {
            let mut a = two();
            match field {
                0..=2 => a[1].p[field] = bad,
                3 => a[1].t = bad,
                _ => a[1].m = bad,
            }
            both_ways(&a, &two(), EmdError::NonFinite);
        }
    }
}

#[test]
fn emd_negative_mass() {
    let mut a = two();
    a[0].m = -0.5;
    a[1].m = 1.5;
    both_ways(&a, &two(), EmdError::BadMass);
}

#[test]
fn emd_zero_total_mass() {
    let mut a = two();
    a[0].m = 0.0;
    a[1].m = 0.0;
    assert_eq!(emd(&a, &a, &G), Err(EmdError::BadMass));
    // One side zero, the other 1: a zero total (BadMass); MassMismatch is also defensible.
    for r in [emd(&a, &two(), &G), emd(&two(), &a, &G)] {
        assert!(
            matches!(r, Err(EmdError::BadMass | EmdError::MassMismatch)),
            "{r:?}"
        );
    }
}

#[test]
fn emd_mass_mismatch() {
    let mut a = two();
    a[0].m = 0.25;
    a[1].m = 0.25;
    both_ways(&a, &two(), EmdError::MassMismatch);
    // 1e-3 relative is the line: 1.002 is refused, 1.0005 accepted.
    a[0].m = 0.501;
    a[1].m = 0.501;
    both_ways(&a, &two(), EmdError::MassMismatch);
    a[0].m = 0.50025;
    a[1].m = 0.50025;
    let d = emd(&a, &two(), &G).expect("totals within 1e-3 are accepted");
    assert!(d.is_finite() && d >= 0.0, "{d}");
}

#[test]
fn emd_bad_lambda() {
    for lambda in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0] {
        let g = Ground {
            lambda,
            kind: JointKind::Linear,
        };
        assert_eq!(
            emd(&two(), &one(), &g),
            Err(EmdError::BadLambda),
            "{lambda}"
        );
    }
    let g = Ground {
        lambda: 0.0,
        kind: JointKind::Linear,
    };
    assert!(
        emd(&two(), &one(), &g).is_ok(),
        "lambda 0 is a valid time scale"
    );
}

#[test]
fn emd_oversized() {
    let many: Vec<Feature> = (0..9)
        .map(|i| Feature::new([i as f32; 3], i as f32 / 8.0, 1.0 / 9.0))
        .collect();
    both_ways(
        &many,
        &one(),
        EmdError::CapacityExceeded {
            what: Capacity::EmdPoints,
            capacity: 8,
        },
    );
    let eight: Vec<Feature> = (0..8)
        .map(|i| Feature::new([i as f32; 3], i as f32 / 7.0, 0.125))
        .collect();
    assert!(emd(&eight, &one(), &G).is_ok());
    assert!(emd(&eight, &eight, &G).is_ok());
}

#[test]
fn emd_huge_finite_coordinates_do_not_panic() {
    let mut a = two();
    a[0].p = [f32::MAX, -f32::MAX, f32::MAX];
    for g in [
        G,
        Ground {
            lambda: f32::MAX,
            kind: JointKind::Linear,
        },
    ] {
        let r = emd(&a, &two(), &g);
        assert!(!matches!(r, Ok(v) if v.is_nan() || v < 0.0), "{r:?}");
        let _ = ground_distance(&a[0], &two()[1], &g);
        let _ = centroid_bound(&a, &two(), &g);
    }
}

// ---- motion_distance ----

fn md(
    a: &[&[Feature]],
    b: &[&[Feature]],
    w: &[f32],
    g: &[Ground],
    bound: f32,
) -> Result<Distance, DistanceError> {
    motion_distance(&mut EmdSolver::<8>::new(), a, b, w, g, bound)
}

#[test]
fn motion_no_joints() {
    assert_eq!(
        md(&[], &[], &[], &[], f32::INFINITY),
        Err(DistanceError::NoJoints)
    );
}

#[test]
fn motion_joint_count_mismatch() {
    let (x, y) = (two(), one());
    let (a2, a1): ([&[Feature]; 2], [&[Feature]; 1]) = ([&x, &y], [&x]);
    let inf = f32::INFINITY;
    let want = Err(DistanceError::JointCountMismatch);
    assert_eq!(md(&a2, &a1, &[1.0; 2], &[G; 2], inf), want);
    assert_eq!(md(&a1, &a2, &[1.0; 2], &[G; 2], inf), want);
    assert_eq!(md(&a2, &a2, &[1.0; 1], &[G; 2], inf), want);
    assert_eq!(md(&a2, &a2, &[1.0; 2], &[G; 3], inf), want);
    assert_eq!(md(&a2, &a2, &[1.0; 3], &[G; 2], inf), want);
}

#[test]
fn motion_bad_weights() {
    let (x, y) = (two(), one());
    let a: [&[Feature]; 2] = [&x, &y];
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0] {
        assert_eq!(
            md(&a, &a, &[1.0, bad], &[G; 2], f32::INFINITY),
            Err(DistanceError::BadWeight { joint: 1 }),
            "{bad}"
        );
    }
}

#[test]
fn motion_nan_bound() {
    let x = two();
    let a: [&[Feature]; 1] = [&x];
    assert_eq!(
        md(&a, &a, &[1.0], &[G], f32::NAN),
        Err(DistanceError::BadBound)
    );
}

#[test]
fn motion_negative_infinite_bound_is_valid() {
    let (x, y) = (two(), one());
    let a: [&[Feature]; 1] = [&x];
    let b: [&[Feature]; 1] = [&y];
    match md(&a, &b, &[1.0], &[G], f32::NEG_INFINITY) {
        Ok(Distance::Abandoned { lower_bound }) => assert!(lower_bound > f32::NEG_INFINITY),
        Ok(Distance::Exact(d)) => assert!(d > 0.0),
        Err(e) => panic!("{e:?}"),
    }
}

#[test]
fn motion_joint_errors_name_the_joint() {
    let (x, y) = (two(), one());
    let mut nan = two();
    nan[0].p[1] = f32::NAN;
    let nine: Vec<Feature> = (0..9)
        .map(|i| Feature::new([i as f32; 3], 0.0, 1.0 / 9.0))
        .collect();
    let a: [&[Feature]; 3] = [&x, &y, &x];
    let inf = f32::INFINITY;
    for (bad, err) in [
        (&[][..], EmdError::Empty),
        (&nan[..], EmdError::NonFinite),
        (
            &nine[..],
            EmdError::CapacityExceeded {
                what: Capacity::EmdPoints,
                capacity: 8,
            },
        ),
    ] {
        let b: [&[Feature]; 3] = [&x, &y, bad];
        assert_eq!(
            md(&a, &b, &[1.0; 3], &[G; 3], inf),
            Err(DistanceError::Emd {
                joint: 2,
                error: err
            })
        );
        let g = [
            G,
            Ground {
                lambda: f32::NAN,
                kind: JointKind::Linear,
            },
            G,
        ];
        assert_eq!(
            md(&a, &a, &[1.0; 3], &g, inf),
            Err(DistanceError::Emd {
                joint: 1,
                error: EmdError::BadLambda
            })
        );
    }
}

// ---- arbitrary bits ----

/// Any f32: raw bit patterns (NaN payloads, subnormals, infinities), the special values, and
/// ordinary magnitudes.
fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => any::<u32>().prop_map(f32::from_bits),
        2 => prop::sample::select(vec![
            f32::NAN, -f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0, f32::MAX, f32::MIN,
            f32::MIN_POSITIVE, -f32::MIN_POSITIVE, 1e-45, 1.0, -1.0, 0.5, 180.0, -180.0, 360.0,
        ]),
        3 => -1000.0f32..1000.0,
    ]
}

fn any_feature() -> impl Strategy<Value = Feature> {
    (any_f32(), any_f32(), any_f32(), any_f32(), any_f32())
        .prop_map(|(x, y, z, t, m)| Feature::new([x, y, z], t, m))
}

/// Valid masses (summing to 1) with arbitrary finite coordinates, huge ones included: passes
/// validation, so the solver itself meets the extreme values.
fn finite_set(max: usize) -> impl Strategy<Value = Vec<Feature>> {
    let coord = prop_oneof![
        any::<u32>()
            .prop_map(f32::from_bits)
            .prop_filter("finite", |v| v.is_finite()),
        -1000.0f32..1000.0,
    ];
    prop::collection::vec(
        (
            coord.clone(),
            coord.clone(),
            coord,
            0.0f32..=1.0,
            0.0f32..=1.0,
        ),
        1..=max,
    )
    .prop_map(|v| {
        let mut s: Vec<Feature> = v
            .iter()
            .map(|&(x, y, z, t, m)| Feature::new([x, y, z], t, m))
            .collect();
        if s.iter().all(|f| f.m == 0.0) {
            s[0].m = 1.0;
        }
        let mut w: Vec<f32> = s.iter().map(|f| f.m).collect();
        gen::normalise(&mut w);
        for (f, m) in s.iter_mut().zip(w) {
            f.m = m;
        }
        s
    })
}

fn any_ground() -> impl Strategy<Value = Ground> {
    (
        prop_oneof![any_f32(), Just(1.0f32), Just(128.0f32)],
        gen::kind(),
    )
        .prop_map(|(lambda, kind)| Ground { lambda, kind })
}

/// A result is fine when it is an error, or a value that is a distance (not NaN, not negative).
fn is_distance(v: f32) -> bool {
    !v.is_nan() && v >= 0.0
}

proptest! {
    #![proptest_config(gen::config(500, 0xf022_0001))]

    #[test]
    fn simplify_any_bits_no_panic(
        s in prop::collection::vec([any_f32(), any_f32(), any_f32()], 0..40),
        eps in any_f32(),
        cap in 0usize..48,
    ) {
        let mut f = vec![Feature::default(); cap];
        let r = simplify(&s, eps, &mut f);
        let mut u = vec![0u32; cap];
        let r2 = key_indices(&s, eps, &mut u);
        prop_assert_eq!(r, r2);
        if let Ok(k) = r {
            prop_assert!(eps.is_finite() && eps >= 0.0 && s.iter().flatten().all(|v| v.is_finite()));
            prop_assert!(k >= 1 && k <= cap);
        }
    }

    #[test]
    fn emd_any_bits_no_panic(
        a in prop::collection::vec(any_feature(), 0..10),
        b in prop::collection::vec(any_feature(), 0..10),
        g in any_ground(),
    ) {
        let r = emd(&a, &b, &g);
        prop_assert!(!matches!(r, Ok(v) if !is_distance(v)), "{:?}", r);
        let _ = centroid_bound(&a, &b, &g);
    }

    #[test]
    fn emd_extreme_finite_no_panic(a in finite_set(8), b in finite_set(8), g in gen::ground()) {
        let r = emd(&a, &b, &g);
        prop_assert!(!matches!(r, Ok(v) if !is_distance(v)), "{:?}", r);
        let _ = centroid_bound(&a, &b, &g);
    }

    #[test]
    fn motion_distance_any_bits_no_panic(
        a in prop::collection::vec(prop::collection::vec(any_feature(), 0..6), 0..4),
        b in prop::collection::vec(prop::collection::vec(any_feature(), 0..6), 0..4),
        w in prop::collection::vec(any_f32(), 0..4),
        g in prop::collection::vec(any_ground(), 0..4),
        bound in any_f32(),
    ) {
        let a: Vec<&[Feature]> = a.iter().map(|s| &s[..]).collect();
        let b: Vec<&[Feature]> = b.iter().map(|s| &s[..]).collect();
        let r = md(&a, &b, &w, &g, bound);
        match r {
            Ok(Distance::Exact(v)) => prop_assert!(is_distance(v), "{:?}", r),
            Ok(Distance::Abandoned { lower_bound }) => prop_assert!(lower_bound > bound, "{:?}", r),
            Err(_) => {}
        }
    }

    #[test]
    fn motion_distance_valid_sets_any_weights_no_panic(
        sets in prop::collection::vec((finite_set(6), finite_set(6)), 1..4),
        w in prop::collection::vec(any_f32(), 1..4),
        g in prop::collection::vec(any_ground(), 1..4),
        bound in any_f32(),
    ) {
        let a: Vec<&[Feature]> = sets.iter().map(|s| &s.0[..]).collect();
        let b: Vec<&[Feature]> = sets.iter().map(|s| &s.1[..]).collect();
        let r = md(&a, &b, &w, &g, bound);
        match r {
            Ok(Distance::Exact(v)) => prop_assert!(is_distance(v), "{:?}", r),
            Ok(Distance::Abandoned { lower_bound }) => prop_assert!(lower_bound > bound, "{:?}", r),
            Err(_) => {}
        }
    }
}
