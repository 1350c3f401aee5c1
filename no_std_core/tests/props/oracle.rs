//! The independent oracle: the transportation problem of the paper's eq. 2 solved as a plain LP by
//! minilp in f64, on ground distances computed here in f64 from the definition (paper eq. 3, with
//! the circular differences of docs/design.md, "Angles"). Nothing in this file calls the core's EMD or
//! ground distance, so agreement is evidence, not an echo.
//!
//! The oracle is itself checked against closed forms: the 1-D EMD (the L1 distance between the
//! two cumulative distributions), the assignment problem by brute force over permutations, and
//! one supply point against many (the flow is forced).

use minilp::{ComparisonOp, OptimizationDirection, Problem};
use morphmatch_core::{Feature, JointKind};

/// `a - b` in f64: modulo 360 into [-180, 180) for angles, plain otherwise.
pub fn ref_diff(kind: JointKind, a: f32, b: f32) -> f64 {
    let d = f64::from(a) - f64::from(b);
    match kind {
        JointKind::Angle => d - 360.0 * ((d + 180.0) / 360.0).floor(),
        JointKind::Linear => d,
    }
}

/// The ground distance of paper eq. 3, `sqrt(dx^2 + dy^2 + dz^2 + (lambda dt)^2)`, in f64.
pub fn ref_ground(a: &Feature, b: &Feature, lambda: f32, kind: JointKind) -> f64 {
    let mut s = 0.0;
    for c in 0..3 {
        let d = ref_diff(kind, a.p[c], b.p[c]);
        s += d * d;
    }
    let dt = f64::from(lambda) * (f64::from(a.t) - f64::from(b.t));
    (s + dt * dt).sqrt()
}

/// An optimal flow of the transportation problem and its cost.
#[derive(Debug, Clone)]
pub struct LpSolution {
    /// The optimum `min sum f_ij d_ij`.
    pub cost: f64,
    /// The flow, row-major `n x m`.
    pub flow: Vec<f64>,
}

/// The exact optimum of the transportation problem with supplies `a[i].m` and demands `b[j].m`,
/// each side normalised to total 1 in f64 (the core requires totals equal within 1e-3, and the
/// generators make them equal to f32 rounding), cost `d_ij` from [`ref_ground`].
///
/// One demand equation is dropped: the system has rank `n + m - 1`, and the dropped equation is
/// implied by the others up to rounding, which keeps the LP feasible whatever the last bits.
///
/// # Panics
/// If minilp reports the problem infeasible or unbounded (it is neither), or a side's total mass
/// is not positive.
pub fn lp_emd(a: &[Feature], b: &[Feature], lambda: f32, kind: JointKind) -> LpSolution {
    let cost: Vec<f64> = a
        .iter()
        .flat_map(|fa| b.iter().map(move |fb| ref_ground(fa, fb, lambda, kind)))
        .collect();
    lp_transport(&masses(a), &masses(b), &cost)
}

/// The masses of a set in f64, normalised to total 1.
pub fn masses(s: &[Feature]) -> Vec<f64> {
    let total: f64 = s.iter().map(|f| f64::from(f.m)).sum();
    assert!(total > 0.0, "oracle needs a positive total mass");
    s.iter().map(|f| f64::from(f.m) / total).collect()
}

/// The transportation LP for supplies `sa`, demands `sb` and a row-major cost matrix.
pub fn lp_transport(sa: &[f64], sb: &[f64], cost: &[f64]) -> LpSolution {
    let (n, m) = (sa.len(), sb.len());
    assert_eq!(cost.len(), n * m);
    let mut p = Problem::new(OptimizationDirection::Minimize);
    let vars: Vec<_> = cost
        .iter()
        .map(|&c| p.add_var(c, (0.0, f64::INFINITY)))
        .collect();
    for (i, &s) in sa.iter().enumerate() {
        p.add_constraint(
            (0..m).map(|j| (vars[i * m + j], 1.0)).collect::<Vec<_>>(),
            ComparisonOp::Eq,
            s,
        );
    }
    for (j, &d) in sb.iter().enumerate().take(m - 1) {
        p.add_constraint(
            (0..n).map(|i| (vars[i * m + j], 1.0)).collect::<Vec<_>>(),
            ComparisonOp::Eq,
            d,
        );
    }
    let sol = p
        .solve()
        .expect("transportation LP is feasible and bounded");
    let flow: Vec<f64> = vars.iter().map(|&v| sol[v]).collect();
    LpSolution {
        cost: sol.objective(),
        flow,
    }
}

/// Whether `got` (the core's f32 EMD) matches the oracle's optimum `want`: 1e-4 relative, or 1e-4
/// absolute when the optimum is below 1.
pub fn close(got: f32, want: f64) -> bool {
    (f64::from(got) - want).abs() <= 1e-4 * want.abs().max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn f(x: f32, t: f32, m: f32) -> Feature {
        Feature::new([x, 0.0, 0.0], t, m)
    }

    /// The 1-D EMD in closed form: the integral of |F_a - F_b| over the line.
    fn emd_1d(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
        let mut ev: Vec<(f64, f64)> = a.to_vec();
        ev.extend(b.iter().map(|&(x, m)| (x, -m)));
        ev.sort_by(|p, q| p.0.total_cmp(&q.0));
        let (mut cdf, mut total) = (0.0, 0.0);
        for w in ev.windows(2) {
            cdf += w[0].1;
            total += cdf.abs() * (w[1].0 - w[0].0);
        }
        total
    }

    /// Feasibility of a flow: non-negative, rows and columns sum to the masses.
    fn assert_feasible(sol: &LpSolution, sa: &[f64], sb: &[f64]) {
        let m = sb.len();
        assert!(sol.flow.iter().all(|&v| v >= -1e-9));
        for (i, &s) in sa.iter().enumerate() {
            let r: f64 = sol.flow[i * m..(i + 1) * m].iter().sum();
            assert!((r - s).abs() < 1e-9, "row {i}: {r} != {s}");
        }
        for (j, &d) in sb.iter().enumerate() {
            let c: f64 = (0..sa.len()).map(|i| sol.flow[i * m + j]).sum();
            assert!((c - d).abs() < 1e-9, "column {j}: {c} != {d}");
        }
    }

    #[test]
    fn hand_solved_two_by_two() {
        // Moving 0.5 from 0 to 1 and 0.5 from 10 to 12: 0.5 + 1.0.
        let a = [f(0.0, 0.0, 0.5), f(10.0, 0.0, 0.5)];
        let b = [f(1.0, 0.0, 0.5), f(12.0, 0.0, 0.5)];
        let sol = lp_emd(&a, &b, 1.0, JointKind::Linear);
        assert!((sol.cost - 1.5).abs() < 1e-12, "{}", sol.cost);
        assert_feasible(&sol, &[0.5, 0.5], &[0.5, 0.5]);
    }

    #[test]
    fn hand_solved_where_greedy_fails() {
        // Costs [[1, 2], [2, 100]], unit masses 0.5 each: the greedy cheapest cell (0,0) first
        // forces (1,1) at 100 (total 50.5); the optimum crosses, 0.5 * 2 + 0.5 * 2 = 2.
        let sol = lp_transport(&[0.5, 0.5], &[0.5, 0.5], &[1.0, 2.0, 2.0, 100.0]);
        assert!((sol.cost - 2.0).abs() < 1e-12, "{}", sol.cost);
        // Unequal masses, 3 x 2: supplies 0.2, 0.3, 0.5; demands 0.6, 0.4.
        // Costs rows: [4, 1], [2, 3], [1, 5]. Optimum: row0 -> col1 0.2 (0.2), row2 -> col0 0.5
        // (0.5), row1 -> col0 0.1 (0.2) and col1 0.2 (0.6): 1.5.
        let sol = lp_transport(
            &[0.2, 0.3, 0.5],
            &[0.6, 0.4],
            &[4.0, 1.0, 2.0, 3.0, 1.0, 5.0],
        );
        assert!((sol.cost - 1.5).abs() < 1e-12, "{}", sol.cost);
        assert_feasible(&sol, &[0.2, 0.3, 0.5], &[0.6, 0.4]);
    }

    #[test]
    fn reference_ground_distance() {
        let a = Feature::new([170.0, 0.0, 10.0], 0.25, 1.0);
        let b = Feature::new([-170.0, 720.0, 10.0], 0.5, 1.0);
        // Angle: dx = 340 -> -20, dy = -720 -> 0, dz = 0, dt = 0.25 * 128 = 32.
        let d = ref_ground(&a, &b, 128.0, JointKind::Angle);
        assert!((d - (20.0f64 * 20.0 + 32.0 * 32.0).sqrt()).abs() < 1e-9);
        let d = ref_ground(&a, &b, 1.0, JointKind::Linear);
        let want = (340.0f64 * 340.0 + 720.0 * 720.0 + 0.0625).sqrt();
        assert!((d - want).abs() < 1e-9);
        assert_eq!(ref_diff(JointKind::Angle, 180.0, 0.0), -180.0);
        assert_eq!(ref_diff(JointKind::Angle, -180.0, 0.0), -180.0);
    }

    proptest! {
        #![proptest_config(crate::gen::config(200, 0x5ac1e))]

        /// The oracle against the 1-D closed form (points on the x axis, one common time).
        #[test]
        fn oracle_matches_1d_closed_form(
            xa in prop::collection::vec((-100i32..100, 1u32..10), 1..12),
            xb in prop::collection::vec((-100i32..100, 1u32..10), 1..12),
        ) {
            let ta: f64 = xa.iter().map(|p| f64::from(p.1)).sum();
            let tb: f64 = xb.iter().map(|p| f64::from(p.1)).sum();
            let a: Vec<(f64, f64)> = xa.iter().map(|p| (f64::from(p.0), f64::from(p.1) / ta)).collect();
            let b: Vec<(f64, f64)> = xb.iter().map(|p| (f64::from(p.0), f64::from(p.1) / tb)).collect();
            let cost: Vec<f64> = a.iter().flat_map(|p| b.iter().map(move |q| (p.0 - q.0).abs())).collect();
            let sa: Vec<f64> = a.iter().map(|p| p.1).collect();
            let sb: Vec<f64> = b.iter().map(|p| p.1).collect();
            let sol = lp_transport(&sa, &sb, &cost);
            assert_feasible(&sol, &sa, &sb);
            let want = emd_1d(&a, &b);
            prop_assert!((sol.cost - want).abs() < 1e-9 * want.max(1.0), "lp {} closed form {}", sol.cost, want);
        }

        /// The oracle against brute force on assignment problems (uniform masses, n = m <= 6):
        /// by Birkhoff-von Neumann the optimum is a permutation.
        #[test]
        fn oracle_matches_brute_force_assignment(
            costs in (1usize..=6).prop_flat_map(|n| prop::collection::vec(0u32..50, n * n)),
        ) {
            let n = (costs.len() as f64).sqrt() as usize;
            let cost: Vec<f64> = costs.iter().map(|&c| f64::from(c)).collect();
            let u = vec![1.0 / n as f64; n];
            let sol = lp_transport(&u, &u, &cost);
            assert_feasible(&sol, &u, &u);
            let mut perm: Vec<usize> = (0..n).collect();
            let mut best = f64::INFINITY;
            permutations(&mut perm, 0, &mut |p| {
                let c: f64 = p.iter().enumerate().map(|(i, &j)| cost[i * n + j]).sum();
                best = best.min(c / n as f64);
            });
            prop_assert!((sol.cost - best).abs() < 1e-9 * best.max(1.0), "lp {} brute {}", sol.cost, best);
        }

        /// The oracle on one point against many: the flow is forced, cost `sum_j m_j d_0j`.
        #[test]
        fn oracle_one_against_many(
            b in prop::collection::vec((-500.0f32..500.0, 0.0f32..1.0, 0.01f32..1.0), 1..40),
            x in -500.0f32..500.0,
        ) {
            let a = [Feature::new([x, 0.0, 0.0], 0.5, 1.0)];
            let b: Vec<Feature> = b.iter().map(|&(x, t, m)| Feature::new([x, -x, 1.0], t, m)).collect();
            let sol = lp_emd(&a, &b, 128.0, JointKind::Angle);
            let mb = masses(&b);
            let want: f64 = b.iter().zip(&mb).map(|(fb, m)| m * ref_ground(&a[0], fb, 128.0, JointKind::Angle)).sum();
            prop_assert!((sol.cost - want).abs() < 1e-9 * want.max(1.0));
        }
    }

    fn permutations(p: &mut [usize], k: usize, visit: &mut dyn FnMut(&[usize])) {
        if k == p.len() {
            visit(p);
            return;
        }
        for i in k..p.len() {
            p.swap(k, i);
            permutations(p, k + 1, visit);
            p.swap(k, i);
        }
    }
}
