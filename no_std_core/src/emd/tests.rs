//! Unit tests of the solver: both starting bases, known extents, resumed solves, closed forms,
//! errors.

use super::extent::{mass_total, mass_total_fixed, Extent};
use super::ground::{ground_distance, wrap_abs_fast, Ground};
use super::solver::EmdSolver;
use crate::error::EmdError;
use crate::motion::{wrap180, Feature, JointKind};
use crate::test_rng::Rng;

/// A random set of `n` points (in the first `n` of 64): coordinates and times in [0, 100),
/// masses in (0, 1] normalised to total 1.
fn random_set(rng: &mut Rng, n: usize) -> [Feature; 64] {
    let mut v = [Feature::default(); 64];
    let mut total = 0.0;
    for f in v.iter_mut().take(n) {
        *f = Feature::new(
            [rng.f() * 100.0, rng.f() * 100.0, rng.f() * 100.0],
            rng.f() * 100.0,
            1.0 - rng.f(),
        );
        total += f.m;
    }
    v.iter_mut().take(n).for_each(|f| f.m /= total);
    v
}

#[test]
fn mass_total_is_the_rounded_f64_sum() {
    let mut r = Rng(0x9e37_79b9_7f4a_7c15);
    let f64_sum = |s: &[Feature]| s.iter().map(|f| f64::from(f.m)).sum::<f64>() as f32;
    for n in [1usize, 2, 7, 32, 64] {
        for _ in 0..500 {
            let mut v = random_set(&mut r, n);
            // Normalised masses, raw ones, some zero, tiny, large and negative ones.
            match r.f() {
                x if x < 0.2 => v[..n].iter_mut().for_each(|f| f.m *= 1000.0 * r.f()),
                x if x < 0.3 => v[0].m = 0.0,
                x if x < 0.35 => v[n - 1].m = 1e-9,
                x if x < 0.4 => v[0].m = 70_000.0,
                x if x < 0.45 => v[0].m = -0.25,
                x if x < 0.5 => v[0].m = -0.0,
                _ => {}
            }
            let s = &v[..n];
            let fixed = mass_total_fixed(s).unwrap_or_else(|| f64_sum(s));
            assert_eq!(fixed.to_bits(), f64_sum(s).to_bits(), "{s:?}");
            assert_eq!(mass_total(s).to_bits(), f64_sum(s).to_bits(), "{s:?}");
        }
    }
    assert_eq!(mass_total_fixed(&[]), Some(0.0));
}

#[test]
fn both_starting_bases_reach_the_optimum() {
    let mut rng = Rng(0x6a09_e667_f3bc_c908);
    let mut s = EmdSolver::<64>::new();
    for lambda in [0.0f32, 1.0, 128.0] {
        let g = Ground {
            lambda,
            kind: JointKind::Angle,
        };
        for n in [3usize, 5, 8, 16, 32, 64] {
            for _ in 0..20 {
                let a = random_set(&mut rng, n);
                let b = random_set(&mut rng, n - 1);
                let (a, b) = (&a[..n], &b[..n - 1]);
                let mut solve = |nw: bool| {
                    assert!(s
                        .start_with(a, b, &g, Some(nw), (None, None))
                        .unwrap()
                        .is_none());
                    loop {
                        if let Some(d) = s.resume(u32::MAX).unwrap() {
                            return (d, s.stats().pivots);
                        }
                    }
                };
                let (nw, _) = solve(true);
                let (rm, _) = solve(false);
                assert!(
                    (nw - rm).abs() <= 1e-4 * rm.max(1.0),
                    "lambda {lambda} n={n}: northwest {nw}, row minimum {rm}"
                );
            }
        }
    }
}

#[test]
fn known_extents_give_the_same_bits_and_a_stale_one_is_recomputed() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let g = Ground::default();
    let mut s = EmdSolver::<64>::new();
    let mut r = EmdSolver::<64>::new();
    let finish = |r: &mut EmdSolver<64>, started: Option<f32>| match started {
        Some(d) => d,
        None => loop {
            if let Some(d) = r.resume(u32::MAX).unwrap() {
                break d;
            }
        },
    };
    for n in [1usize, 2, 3, 9, 33, 64] {
        for _ in 0..10 {
            let (a, b, c) = (
                random_set(&mut rng, n),
                random_set(&mut rng, n.max(3) - 2),
                random_set(&mut rng, n),
            );
            let (a, b, c) = (&a[..n], &b[..n.max(3) - 2], &c[..n]);
            let want = s.emd(a, b, &g).unwrap();
            let (ea, eb, ec) = (
                Extent::of(a).unwrap(),
                Extent::of(b).unwrap(),
                Extent::of(c).unwrap(),
            );
            for (ka, kb) in [
                (Some(&ea), Some(&eb)),
                (Some(&ea), None),
                (None, Some(&eb)),
                // Another set's extents: they do not fit, so they are recomputed.
                (Some(&ec), Some(&ec)),
            ] {
                let started = r.start_known(a, ka, b, kb, &g).unwrap();
                let got = finish(&mut r, started);
                assert_eq!(got.to_bits(), want.to_bits(), "n={n}");
                assert_eq!(r.stats(), s.stats(), "n={n}");
            }
        }
    }
    // A bad set is reported whatever extent comes with it.
    let mut bad = random_set(&mut rng, 4);
    bad[2].m = f32::NAN;
    let good = random_set(&mut rng, 4);
    let e = Extent::of(&good[..4]).unwrap();
    assert_eq!(Extent::of(&bad[..4]), Err(EmdError::NonFinite));
    assert_eq!(
        r.start_known(&bad[..4], Some(&e), &good[..4], Some(&e), &g),
        Err(EmdError::NonFinite)
    );
}

#[test]
fn resumed_solves_equal_one_shot_solves() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let g = Ground::default();
    let mut s = EmdSolver::<64>::new();
    let mut r = EmdSolver::<64>::new();
    for n in [1usize, 2, 3, 8, 20, 32, 64] {
        for _ in 0..20 {
            let a = random_set(&mut rng, n);
            let b = random_set(&mut rng, n.max(2) - 1);
            let (a, b) = (&a[..n], &b[..n.max(2) - 1]);
            let want = s.emd(a, b, &g).unwrap();
            let work = s.work();
            // One pivot a call, then a few cells a call: the same bits, the same work.
            for step in [1u32, 50] {
                let mut calls = 0;
                let got = match r.start(a, b, &g).unwrap() {
                    Some(d) => d,
                    None => loop {
                        calls += 1;
                        if let Some(d) = r.resume(step).unwrap() {
                            break d;
                        }
                    },
                };
                assert_eq!(got.to_bits(), want.to_bits(), "n={n} step {step}");
                assert_eq!(r.work(), work);
                assert_eq!(r.stats(), s.stats());
                if n >= 8 && step == 1 {
                    assert_eq!(calls as u32, s.stats().pivots + 1, "n={n}");
                }
            }
        }
    }
    // Nothing under way: an error, not a panic; a new start drops an old solve.
    assert_eq!(EmdSolver::<8>::new().resume(10), Err(EmdError::Numerical));
    let a = random_set(&mut rng, 20);
    assert!(r.start(&a[..20], &a[..20], &g).unwrap().is_none());
    assert_eq!(r.emd(&a[..3], &a[..3], &g).unwrap(), 0.0);
    assert_eq!(r.resume(10), Err(EmdError::Numerical));
}

#[test]
fn random_problems_converge_and_are_symmetric() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let g = Ground {
        lambda: 1.0,
        kind: JointKind::Linear,
    };
    let mut s = EmdSolver::<64>::new();
    for n in [2usize, 3, 4, 8, 16, 32, 64] {
        let mut pivots = 0;
        for _ in 0..50 {
            let a = random_set(&mut rng, n);
            let b = random_set(&mut rng, n);
            let ab = s.emd(&a[..n], &b[..n], &g).unwrap();
            pivots += s.stats().pivots;
            let ba = s.emd(&b[..n], &a[..n], &g).unwrap();
            if n == 2 {
                let c = |i: usize, j: usize| ground_distance(&a[i], &b[j], &g);
                let lo = (b[0].m - a[1].m).max(0.0);
                let hi = a[0].m.min(b[0].m);
                let cost = |x: f32| {
                    x * c(0, 0)
                        + (a[0].m - x) * c(0, 1)
                        + (b[0].m - x) * c(1, 0)
                        + (a[1].m - b[0].m + x) * c(1, 1)
                };
                let best = cost(lo).min(cost(hi));
                assert!(
                    (best - ab).abs() < 1e-3,
                    "brute {best} ab {ab} ba {ba} a={:?} b={:?}",
                    &a[..2],
                    &b[..2]
                );
            }
            assert!(
                (ab - ba).abs() <= 1e-4 * ab.max(1.0),
                "n={n} {ab} {ba} a={:?} b={:?}",
                &a[..n],
                &b[..n]
            );
        }
        std::println!("n={n} mean pivots {}", pivots as f32 / 50.0);
    }
}

fn f(x: f32, t: f32, m: f32) -> Feature {
    Feature::new([x, 0.0, 0.0], t, m)
}

#[test]
fn branchless_wrap_agrees_with_wrap180_in_magnitude() {
    for i in -20_000..20_000 {
        let d = i as f32 * 0.377;
        assert!(
            (wrap_abs_fast(d).abs() - wrap180(d).abs()).abs() < 1e-3,
            "{d}"
        );
    }
}

#[test]
fn two_by_two_problems_reach_their_optimum() {
    let g = Ground {
        lambda: 0.0,
        kind: JointKind::Linear,
    };
    let a = [f(0.0, 0.0, 0.5), f(10.0, 0.0, 0.5)];
    let b = [f(10.0, 0.0, 0.5), f(0.0, 0.0, 0.5)];
    let mut s = EmdSolver::<4>::new();
    assert!(s.emd(&a, &b, &g).unwrap().abs() < 1e-6);
    let b = [f(1.0, 0.0, 0.25), f(11.0, 0.0, 0.75)];
    // 0.25 moves 1, 0.25 moves 11 - 0 ... optimum: a0 -> b0 (0.25, cost 1), a0 -> b1
    // (0.25, cost 11), a1 -> b1 (0.5, cost 1): 0.25 + 2.75 + 0.5 = 3.5.
    assert!((s.emd(&a, &b, &g).unwrap() - 3.5).abs() < 1e-5);
}

#[test]
fn identical_uniform_sets_are_at_distance_zero() {
    let g = Ground {
        lambda: 128.0,
        kind: JointKind::Angle,
    };
    let a: [Feature; 32] = core::array::from_fn(|i| {
        Feature::new([i as f32 * 37.0, 5.0, -3.0], i as f32 / 31.0, 1.0 / 32.0)
    });
    let mut s = EmdSolver::<32>::new();
    assert!(s.emd(&a, &a, &g).unwrap().abs() < 1e-3);
}

#[test]
fn bad_inputs_give_their_errors() {
    let g = Ground::default();
    let mut s = EmdSolver::<2>::new();
    let a = [f(0.0, 0.0, 1.0)];
    assert_eq!(s.emd(&[], &a, &g), Err(EmdError::Empty));
    assert_eq!(
        s.emd(&[f(f32::NAN, 0.0, 1.0)], &a, &g),
        Err(EmdError::NonFinite)
    );
    assert_eq!(s.emd(&[f(0.0, 0.0, -1.0)], &a, &g), Err(EmdError::BadMass));
    assert_eq!(
        s.emd(&[f(0.0, 0.0, 2.0)], &a, &g),
        Err(EmdError::MassMismatch)
    );
    let big = [f(0.0, 0.0, 0.3), f(0.0, 0.5, 0.3), f(0.0, 1.0, 0.4)];
    assert!(matches!(
        s.emd(&big, &big, &g),
        Err(EmdError::CapacityExceeded { capacity: 2, .. })
    ));
    let bad = Ground {
        lambda: f32::NAN,
        kind: JointKind::Angle,
    };
    assert_eq!(s.emd(&a, &a, &bad), Err(EmdError::BadLambda));
    let huge = [f(3e38, 0.0, 0.5), f(-3e38, 1.0, 0.5)];
    assert_eq!(
        s.emd(
            &huge,
            &[f(0.0, 0.0, 0.5), f(1.0, 1.0, 0.5)],
            &Ground {
                lambda: 1.0,
                kind: JointKind::Linear
            }
        ),
        Err(EmdError::NonFinite)
    );
}
