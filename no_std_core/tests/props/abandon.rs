//! The motion distance (paper eq. 1, `sum_j W_j EMD_j`) and its early abandoning: with an
//! infinite bound it is exact and equals the weighted sum of the joints' EMDs; with a finite bound
//! a result at most the bound is never changed, and an abandoned one carries a lower bound that
//! exceeds the bound and does not exceed the exact distance.

use crate::gen;
use morphmatch_core::distance::motion_distance;
use morphmatch_core::{Distance, EmdSolver, Feature, Ground};
use proptest::prelude::*;
use std::cell::RefCell;

thread_local! {
    static SOLVER: RefCell<Box<EmdSolver<16>>> = RefCell::new(Box::new(EmdSolver::new()));
}

/// A motion pair of 2..=6 joints: grounds, weights (some exactly 0), and the two motions.
#[derive(Debug, Clone)]
struct Pair {
    grounds: Vec<Ground>,
    weights: Vec<f32>,
    a: Vec<Vec<Feature>>,
    b: Vec<Vec<Feature>>,
}

fn pair() -> impl Strategy<Value = Pair> {
    (2usize..=6)
        .prop_flat_map(|j| {
            (
                prop::collection::vec(gen::ground(), j),
                prop::collection::vec(
                    prop_oneof![1 => Just(0.0f32), 1 => Just(1.0f32), 4 => 0.0f32..2.0],
                    j,
                ),
            )
        })
        .prop_flat_map(|(grounds, weights)| {
            let a = gen::motion(&grounds);
            let b = gen::motion(&grounds);
            (Just(grounds), Just(weights), a, b)
        })
        .prop_map(|(grounds, weights, a, b)| Pair {
            grounds,
            weights,
            a,
            b,
        })
}

/// How the bound is chosen relative to the exact distance `d` and the per-joint terms.
#[derive(Debug, Clone, Copy)]
enum BoundRule {
    /// `d * f`.
    Scaled(f32),
    /// Exactly `d`.
    Exact,
    /// The largest f32 below `d`.
    JustBelow,
    /// The sum of the first `k` weighted terms, in joint order (lands on partial sums).
    Partial(usize),
    /// A negative bound.
    Negative,
}

fn bound_rule() -> impl Strategy<Value = BoundRule> {
    prop_oneof![
        4 => (0.0f32..2.0).prop_map(BoundRule::Scaled),
        1 => Just(BoundRule::Exact),
        1 => Just(BoundRule::JustBelow),
        2 => (0usize..=6).prop_map(BoundRule::Partial),
        1 => Just(BoundRule::Negative),
    ]
}

fn run(p: &Pair, bound: f32) -> Result<Distance, morphmatch_core::DistanceError> {
    let a: Vec<&[Feature]> = p.a.iter().map(|s| &s[..]).collect();
    let b: Vec<&[Feature]> = p.b.iter().map(|s| &s[..]).collect();
    SOLVER.with(|s| motion_distance(&mut **s.borrow_mut(), &a, &b, &p.weights, &p.grounds, bound))
}

/// The exact distance of `p` and the bound `rule` makes of it.
fn exact_and_bound(p: &Pair, rule: BoundRule) -> Result<(f32, f32), TestCaseError> {
    let d = match run(p, f32::INFINITY) {
        Ok(Distance::Exact(d)) => d,
        other => {
            return Err(TestCaseError::fail(format!(
                "infinite bound gave {other:?}"
            )))
        }
    };
    let bound = match rule {
        BoundRule::Scaled(f) => d * f,
        BoundRule::Exact => d,
        BoundRule::JustBelow => {
            if d > 0.0 {
                f32::from_bits(d.to_bits() - 1)
            } else {
                -f32::MIN_POSITIVE
            }
        }
        BoundRule::Partial(k) => terms(p)?.iter().take(k).sum::<f64>() as f32,
        BoundRule::Negative => -1.0 - d,
    };
    Ok((d, bound))
}

/// The weighted per-joint EMDs, each from the solver directly.
fn terms(p: &Pair) -> Result<Vec<f64>, TestCaseError> {
    p.a.iter()
        .zip(&p.b)
        .zip(p.grounds.iter().zip(&p.weights))
        .map(|((a, b), (g, &w))| {
            let e = SOLVER
                .with(|s| s.borrow_mut().emd(a, b, g))
                .map_err(|e| TestCaseError::fail(format!("emd: {e:?}")))?;
            Ok(f64::from(w) * f64::from(e))
        })
        .collect()
}

proptest! {
    #![proptest_config(gen::config(600, 0xab_0001))]

    /// With an infinite bound the result is `Exact`, and equals eq. 1 (1e-4 relative).
    #[test]
    fn infinite_bound_is_exact_eq1(p in pair()) {
        let want: f64 = terms(&p)?.iter().sum();
        match run(&p, f32::INFINITY) {
            Ok(Distance::Exact(d)) => {
                prop_assert!((f64::from(d) - want).abs() <= 1e-4 * want.max(1.0), "{d} != eq. 1 {want}");
            }
            other => prop_assert!(false, "infinite bound gave {other:?}"),
        }
    }

    /// A distance at most the bound comes back `Exact` with the same value; an abandoned one has
    /// `bound < lower_bound <= exact distance` (1e-4 relative).
    #[test]
    fn abandoning_never_changes_a_result_under_the_bound(p in pair(), rule in bound_rule()) {
        let (d, bound) = exact_and_bound(&p, rule)?;
        match run(&p, bound) {
            Ok(Distance::Exact(v)) => {
                // distance.rs documents the value as bit for bit the one computed without a bound.
                prop_assert_eq!(v.to_bits(), d.to_bits(),
                    "bound {}: Exact({}) but the exact distance is {}", bound, v, d);
            }
            Ok(Distance::Abandoned { lower_bound }) => {
                prop_assert!(d > bound, "distance {d} <= bound {bound}, yet abandoned with lower bound {lower_bound}");
                prop_assert!(lower_bound > bound, "abandoned with lower bound {lower_bound} <= bound {bound}");
                prop_assert!(f64::from(lower_bound) <= f64::from(d) + 1e-4 * f64::from(d).max(1.0),
                    "lower bound {lower_bound} > exact distance {d}");
            }
            Err(e) => prop_assert!(false, "bound {bound}: error {e:?}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Given the centroid bounds it would compute itself, `motion_distance_with_bounds` (the
    /// matcher's path: centroids kept per window and template) answers exactly as
    /// `motion_distance`, abandoned or not, bit for bit.
    #[test]
    fn given_bounds_equal_computed_bounds(p in pair(), rule in bound_rule()) {
        use morphmatch_core::distance::{centroid_bound, motion_distance_with_bounds};
        let (_, bound) = exact_and_bound(&p, rule)?;
        let a: Vec<&[Feature]> = p.a.iter().map(|s| &s[..]).collect();
        let b: Vec<&[Feature]> = p.b.iter().map(|s| &s[..]).collect();
        let lower: Vec<f32> = (0..a.len()).map(|k| centroid_bound(a[k], b[k], &p.grounds[k])).collect();
        let given = SOLVER.with(|s| {
            motion_distance_with_bounds(&mut **s.borrow_mut(), &a, &b, &p.weights, &p.grounds, bound, &lower)
        });
        prop_assert_eq!(format!("{:?}", given), format!("{:?}", run(&p, bound)));
        // A wrong length is an error, not a panic.
        let short = SOLVER.with(|s| {
            motion_distance_with_bounds(&mut **s.borrow_mut(), &a, &b, &p.weights, &p.grounds, bound, &lower[1..])
        });
        prop_assert!(short.is_err());
    }
}
