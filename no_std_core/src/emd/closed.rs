//! The problems solved in closed form: one point against many (the flow is forced) and two
//! points against two (one free flow, the optimum at an end of its interval).
//!
//! Larger problems are the simplex's ([`super::EmdSolver`]). The caller has validated both sets
//! and gives their mass totals; nothing allocates or panics, a non-finite cost is an
//! [`EmdError::NonFinite`].

use super::ground::{ground_distance, Ground};
use crate::error::EmdError;
use crate::motion::Feature;

/// Two points against two: one free flow `x = f_00`, the cost linear in it, so the optimum is at
/// an end of its feasible interval `[max(0, b_0 - a_1), min(a_0, b_0)]`.
pub(super) fn two_by_two(
    a: &[Feature],
    b: &[Feature],
    sa: f32,
    sb: f32,
    g: &Ground,
) -> Result<f32, EmdError> {
    let (a0, a1) = (a[0].m / sa, a[1].m / sa);
    let b0 = b[0].m / sb;
    let c = |i: usize, j: usize| ground_distance(&a[i], &b[j], g);
    let (c00, c01, c10, c11) = (c(0, 0), c(0, 1), c(1, 0), c(1, 1));
    if ![c00, c01, c10, c11].iter().all(|c| c.is_finite()) {
        return Err(EmdError::NonFinite);
    }
    let cost = |x: f32| x * c00 + (a0 - x) * c01 + (b0 - x) * c10 + (a1 - b0 + x) * c11;
    let (lo, hi) = ((b0 - a1).max(0.0), a0.min(b0));
    let total = cost(lo).min(cost(hi)).max(0.0);
    if total.is_finite() {
        Ok(total)
    } else {
        Err(EmdError::NonFinite)
    }
}

/// One point against many: all mass moves between the single point and each of the others.
pub(super) fn one_to_many(
    a: &[Feature],
    b: &[Feature],
    sa: f32,
    sb: f32,
    g: &Ground,
) -> Result<f32, EmdError> {
    let (one, many, s) = if a.len() == 1 {
        (&a[0], b, sb)
    } else {
        (&b[0], a, sa)
    };
    let mut total = 0.0f32;
    for f in many {
        total += f.m / s * ground_distance(one, f, g);
    }
    if total.is_finite() {
        Ok(total)
    } else {
        Err(EmdError::NonFinite)
    }
}
