//! The lower bounds that rule a template out before its EMDs: the centroid bounds (before the
//! template is decoded) and the time bounds (after), each summed in the template's joint order
//! ([`joint_order`]: where it differs most from the other templates first) and stopped once the
//! sum passes the bound.
//!
//! No EMD is computed here (that is `evaluation`'s). Nothing allocates or panics.

use crate::distance::{time_bound, Centroid};

use super::budget::CENTROID_WORK;
use super::state::Matcher;
use super::templates::Templates;

impl<
        't,
        T: Templates,
        const J: usize,
        const W: usize,
        const P: usize,
        const K: usize,
        const R: usize,
        const M: usize,
    > Matcher<'t, T, J, W, P, K, R, M>
{
    /// The first lower bounds of template `k`'s distance to the window, before the template is
    /// decoded: per joint the centroids' bound into `lower`, summed with the weights in the
    /// template's joint order until the sum passes `bound`; returns the sum. The terms are not
    /// negative (weights are checked), so a partial sum over the bound decides as the whole
    /// sum would: the rest is not computed.
    pub(super) fn centroid_bounds(
        &mut self,
        k: usize,
        bound: f32,
        lower: &mut [f32; J],
        left: &mut u32,
    ) -> f32 {
        let n = self.joints;
        let mut lb = 0.0f32;
        for &j in &self.order[k][..n] {
            if lb > bound {
                break;
            }
            let j = usize::from(j);
            let tc = &self.tpl_centroids[k][j];
            let l = &mut lower[j];
            *l = match self.win_centroids[j].bound(tc) {
                Some(d) => d,
                // A pair that may be half a turn apart: the window on circles too.
                None => {
                    let set = &self.win[j][..self.win_len[j]];
                    self.win_centroids[j].add_circle(set, &self.grounds[j]);
                    *left = left.saturating_sub(CENTROID_WORK * set.len() as u32);
                    self.win_centroids[j].bound(tc).unwrap_or(0.0)
                }
            };
            lb += self.weights[j] * *l;
        }
        lb
    }

    /// The second lower bounds, once template `k` is decoded: time alone (the ground distance
    /// is at least lambda |dt|), with the channels' centroid distance where it applies; each
    /// joint's `lower` raised to the largest bound, summed as in [`Self::centroid_bounds`].
    /// It prunes most of what the centroids let through, for a merge of two sorted lists per
    /// joint.
    pub(super) fn time_bounds(&self, k: usize, bound: f32, lower: &mut [f32; J]) -> f32 {
        let n = self.joints;
        let mut lb = 0.0f32;
        for &j in &self.order[k][..n] {
            if lb > bound {
                break;
            }
            let j = usize::from(j);
            let l = &mut lower[j];
            let t = time_bound(
                &self.win[j][..self.win_len[j]],
                &self.tpl[j][..self.tpl_len[j]],
                self.grounds[j].lambda,
            );
            // With the channels' centroid distance (Minkowski): at least both bounds.
            let both = self.win_centroids[j]
                .bound_with_time(&self.tpl_centroids[k][j], t)
                .unwrap_or(t);
            *l = crate::float::max(*l, crate::float::max(t, both));
            lb += self.weights[j] * *l;
        }
        lb
    }
}

/// Template `k`'s joints into `order` (one slot a joint, at most 256), from the one where it is
/// farthest from the other templates to the nearest: `weights[j]` times the sum over the other
/// templates of their joint-`j` centroid bounds. A window unlike template `k` is most likely
/// unlike it where templates differ, so a bound sum in this order passes the bound after fewer
/// joints. Equal scores keep the joints' order; with one template the order is the joints'.
pub(super) fn joint_order<const J: usize>(
    centroids: &[[Centroid; J]],
    k: usize,
    weights: &[f32],
    order: &mut [u8],
) {
    let mut score = [0.0f32; J];
    for (j, s) in score[..order.len()].iter_mut().enumerate() {
        let total: f32 = centroids
            .iter()
            .enumerate()
            .filter(|&(o, _)| o != k)
            .map(|(_, c)| centroids[k][j].bound(&c[j]).unwrap_or(0.0))
            .sum();
        let v = weights[j] * total;
        *s = if v.is_finite() { v } else { 0.0 };
    }
    for (i, o) in order.iter_mut().enumerate() {
        *o = i as u8;
    }
    // Insertion sort, stable: at most 256 joints, once per matcher.
    for i in 1..order.len() {
        let mut p = i;
        while p > 0 && score[usize::from(order[p - 1])] < score[usize::from(order[p])] {
            order.swap(p - 1, p);
            p -= 1;
        }
    }
}
