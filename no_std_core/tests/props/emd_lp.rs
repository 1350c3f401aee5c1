//! The core's EMD equals the optimum of the independent LP oracle (within 1e-4 relative,
//! or 1e-4 absolute when the optimum is below 1, on at least 1,000 random problems with the
//! degenerate ones among them).
//!
//! One solver is reused across all cases of a property, as a caller would reuse it, so state
//! left over from a previous problem (of another size) is exercised too; a mismatch also reports
//! what a fresh solver gives.

use crate::gen::{self, Case, Class};
use crate::oracle::{close, lp_emd};
use morphmatch_core::{EmdSolver, Ground, JointKind};
use proptest::prelude::*;
use std::cell::RefCell;

/// Capacity of the solvers under test: above the largest generated set (40).
pub const CAP: usize = 64;

thread_local! {
    static SOLVER: RefCell<Box<EmdSolver<CAP>>> = RefCell::new(Box::new(EmdSolver::new()));
}

fn check(c: &Case) -> Result<(), TestCaseError> {
    let want = lp_emd(&c.a, &c.b, c.g.lambda, c.g.kind).cost;
    let shared = SOLVER.with(|s| s.borrow_mut().emd(&c.a, &c.b, &c.g));
    match shared {
        Ok(got) if close(got, want) => Ok(()),
        _ => {
            let fresh = EmdSolver::<CAP>::new().emd(&c.a, &c.b, &c.g);
            Err(TestCaseError::fail(format!(
                "{:?} n={} m={} {:?}: emd {:?} (fresh solver {:?}), LP optimum {want}",
                c.class,
                c.a.len(),
                c.b.len(),
                c.g,
                shared,
                fresh
            )))
        }
    }
}

proptest! {
    #![proptest_config(gen::config(2000, 0xe3d_0001))]

    /// 2,000 problems of every class (general, identical, one against many, assignment,
    /// duplicates), sizes 1..=40, both kinds, lambda 1 and 128.
    #[test]
    fn emd_equals_lp_optimum(c in gen::case()) {
        check(&c)?;
    }
}

proptest! {
    #![proptest_config(gen::config(150, 0xe3d_0002))]

    /// Large assignment problems (uniform masses, n = m in 30..=40), both kinds: the most
    /// degenerate bases a transportation simplex meets.
    #[test]
    fn emd_equals_lp_on_large_assignments(
        c in (30usize..=40, gen::ground()).prop_flat_map(|(n, g)| {
            (gen::set_with(n, g.kind, gen::Coords::Grid, gen::Masses::Uniform),
             gen::set_with(n, g.kind, gen::Coords::Spread, gen::Masses::Uniform),
             Just(g))
        }).prop_map(|(a, b, g)| Case { class: Class::Assignment, g, a, b })
    ) {
        check(&c)?;
    }

    /// Angle problems whose points straddle +-180: the wrapped ground distance decides.
    #[test]
    fn emd_equals_lp_straddling_180(
        c in (gen::size(), gen::size(), gen::lambda()).prop_flat_map(|(n, m, lambda)| {
            let g = Ground { lambda, kind: JointKind::Angle };
            (gen::set_with(n, g.kind, gen::Coords::Straddle, gen::Masses::Random),
             gen::set_with(m, g.kind, gen::Coords::Straddle, gen::Masses::Segments),
             Just(g))
        }).prop_map(|(a, b, g)| Case { class: Class::General, g, a, b })
    ) {
        check(&c)?;
    }
}

proptest! {
    #![proptest_config(gen::config(120, 0xe3d_0005))]

    /// Sizes around the 64 points in all up to which the solver keeps each node's subtree as a
    /// bit set (n + m from 56 to 72): narrow problems whose pivots outnumber their points (so the
    /// potentials are recomputed fresh on the way) and wide ones, both kinds.
    #[test]
    fn emd_equals_lp_around_the_subtree_set_width(
        c in (28usize..=36, 28usize..=36, gen::ground()).prop_flat_map(|(n, m, g)| {
            (gen::set_with(n, g.kind, gen::Coords::Spread, gen::Masses::Random),
             gen::set_with(m, g.kind, gen::Coords::Spread, gen::Masses::Random),
             Just(g))
        }).prop_map(|(a, b, g)| Case { class: Class::General, g, a, b })
    ) {
        check(&c)?;
    }
}

/// The EMD of `a` and `b` with this thread's shared solver, or a test failure naming the error.
pub fn emd(
    a: &[morphmatch_core::Feature],
    b: &[morphmatch_core::Feature],
    g: &Ground,
) -> Result<f32, TestCaseError> {
    SOLVER.with(|s| s.borrow_mut().emd(a, b, g)).map_err(|e| {
        TestCaseError::fail(format!(
            "emd failed: {e:?} (n={}, m={}, {g:?})",
            a.len(),
            b.len()
        ))
    })
}

/// A random-walk joint curve of 2..=48 frames simplified by the core's Douglas-Peucker (at most
/// 40 key points kept, the LP oracle's budget): the feature sets the EMD really meets.
fn dp_set(kind: JointKind) -> impl Strategy<Value = Vec<morphmatch_core::Feature>> {
    (
        prop::collection::vec([-20.0f32..20.0, -20.0f32..20.0, -20.0f32..20.0], 2..=48),
        0.0f32..20.0,
    )
        .prop_map(move |(steps, eps)| {
            // Angle curves wander over several hundred degrees, so the wrap matters.
            let k = if kind == JointKind::Angle { 5.0 } else { 1.0 };
            let mut p = [0.0f32; 3];
            let s: Vec<[f32; 3]> = steps
                .iter()
                .map(|d| {
                    p = [p[0] + k * d[0], p[1] + k * d[1], p[2] + k * d[2]];
                    p
                })
                .collect();
            let mut f = vec![morphmatch_core::Feature::default(); s.len()];
            let k = morphmatch_core::simplify::simplify(&s, eps, &mut f).unwrap();
            f.truncate(k.min(40));
            morphmatch_core::simplify::assign_masses(&mut f);
            f
        })
}

proptest! {
    #![proptest_config(gen::config(60, 0xe3d_0003))]

    /// Feature sets from the core's own Douglas-Peucker of random walks.
    #[test]
    fn emd_equals_lp_on_simplified_curves(
        (g, a, b) in gen::ground().prop_flat_map(|g| (Just(g), dp_set(g.kind), dp_set(g.kind)))
    ) {
        check(&Case { class: Class::General, g, a, b })?;
    }

    /// Totals within the accepted 1e-3 of each other (and not exactly 1) are normalised: the
    /// EMD is that of the normalised sets.
    #[test]
    fn emd_normalises_totals_within_tolerance(
        c in gen::case(),
        sa in -4e-4f32..4e-4,
        sb in -4e-4f32..4e-4,
    ) {
        let mut c = c;
        for f in &mut c.a {
            f.m *= 1.0 + sa;
        }
        for f in &mut c.b {
            f.m *= 1.0 + sb;
        }
        check(&c)?;
    }
}

proptest! {
    #![proptest_config(gen::config(200, 0xe3d_0004))]

    /// Sets at exactly the solver's capacity (8), shared solver reused across sizes.
    #[test]
    fn emd_equals_lp_at_capacity(
        (g, a, b) in gen::ground().prop_flat_map(|g| (Just(g), gen::set(8, g.kind), (1usize..=8).prop_flat_map(move |m| gen::set(m, g.kind))))
    ) {
        thread_local! {
            static SMALL: RefCell<EmdSolver<8>> = const { RefCell::new(EmdSolver::new()) };
        }
        let want = lp_emd(&a, &b, g.lambda, g.kind).cost;
        for (x, y) in [(&a, &b), (&b, &a)] {
            let got = SMALL.with(|s| s.borrow_mut().emd(x, y, &g));
            prop_assert!(matches!(got, Ok(d) if close(d, want)), "{:?} n={} m={}: {:?}, LP {}", g, x.len(), y.len(), got, want);
        }
    }
}
