//! One simplex pivot: block pricing of the entering cell, the cycle it closes in the basis tree,
//! the leaving arc (Orden's perturbation decides ties, so no basis repeats), the re-hung subtree
//! and its shifted potentials, and the potentials recomputed fresh from the costs.
//!
//! The set-up is `start`'s, the loop over pivots `EmdSolver::resume`'s. Works in the solver's
//! storage only; no allocation, no panic: a tree walk that meets an inconsistency returns
//! [`EmdError::Numerical`].

use crate::error::EmdError;

use super::solver::{EmdSolver, Leaving, Run, NONE, Q};

impl<const N: usize> EmdSolver<N> {
    /// Recompute every potential from the costs along the tree, so that `u_i + v_j = c_ij` on
    /// every tree arc with no rounding carried over from earlier pivots: each node not yet done
    /// stacks its ancestors up to a done one (in `queue`), then sets them downwards. O(n + m).
    ///
    /// # Errors
    /// [`EmdError::Numerical`] if the parent pointers are not a tree rooted at row 0.
    pub(super) fn fresh_potentials(&mut self, n: usize, m: usize) -> Result<(), EmdError> {
        for id in (0..n).chain(N..N + m) {
            self.mark.set(id, 0);
        }
        self.mark.set(0, 1);
        self.u[0] = 0.0;
        for id in (1..n).chain(N..N + m) {
            let mut depth = 0;
            let mut x = id;
            while self.mark.get(x) == 0 {
                if depth >= n + m {
                    return Err(EmdError::Numerical);
                }
                self.queue.set(depth, x as u16);
                depth += 1;
                x = self.parent.get(x) as usize;
                if x >= 2 * N {
                    return Err(EmdError::Numerical);
                }
            }
            while depth > 0 {
                depth -= 1;
                let y = self.queue.get(depth) as usize;
                self.set_from_parent(y, self.parent.get(y) as usize);
                self.mark.set(y, 1);
            }
        }
        self.stale = 0;
        Ok(())
    }

    /// The potential of `y` from its parent `x` over their tree arc.
    #[inline(always)]
    pub(super) fn set_from_parent(&mut self, y: usize, x: usize) {
        if x < N {
            // x is row i, y is column j: v_j = c_ij - u_i.
            let j = y - N;
            self.v[j] = self.cost[x][j] - self.u[x];
        } else {
            let j = x - N;
            self.u[y] = self.cost[y][j] - self.v[j];
        }
    }

    /// The apex of the cycle that cell (`ri`, `cj`) closes in a wide problem, the lowest common
    /// ancestor of its ends: mark `ri`'s ancestors, then climb from `cj` to the first marked
    /// one. O(n + m).
    pub(super) fn apex_by_marks(
        &mut self,
        ri: usize,
        cj: usize,
        n: usize,
        m: usize,
    ) -> Result<usize, EmdError> {
        for id in (0..n).chain(N..N + m) {
            self.mark.set(id, 0);
        }
        let mut x = ri;
        for _ in 0..=n + m {
            self.mark.set(x, 1);
            x = self.parent.get(x) as usize;
            if x >= 2 * N {
                break;
            }
        }
        let mut y = cj;
        for _ in 0..=n + m {
            if self.mark.get(y) == 1 {
                return Ok(y);
            }
            y = self.parent.get(y) as usize;
            if y >= 2 * N {
                break;
            }
        }
        Err(EmdError::Numerical)
    }

    /// Block pricing: scan rows round-robin from where the last scan stopped, over `width`
    /// columns (m rounded up to a multiple of [`LANES`] where the capacity allows; padding costs
    /// +inf; work is counted over the `m` real ones), and return the most negative reduced cost
    /// below `-tol` once a block of `block` rows has been scanned and one was found. `None`
    /// after a full round without one: optimal.
    pub(super) fn price(
        &mut self,
        n: usize,
        m: usize,
        width: usize,
        block: usize,
        tol: f32,
    ) -> Option<(usize, usize)> {
        let mut best = -tol;
        let mut best_row = None;
        let v = &self.v[..width];
        let mut i = self.next_row;
        let mut scanned_rows = 0;
        // Rows from `next_row` to the end, then from 0: no wrap-around test of the row index.
        'scan: for range in [self.next_row..n, 0..self.next_row] {
            for row in range {
                let r = row_min_reduced(&self.cost[row][..width], v) - self.u[row];
                if r < best {
                    best = r;
                    best_row = Some(row);
                }
                scanned_rows += 1;
                i = row + 1;
                if best_row.is_some() && scanned_rows >= block {
                    break 'scan;
                }
            }
        }
        if i == n {
            i = 0;
        }
        self.next_row = i;
        self.work = self.work.saturating_add((scanned_rows * m) as u32);
        // The column: the first one attaining the winning row's minimum.
        let i = best_row?;
        let mut bj = 0;
        let mut bv = f32::INFINITY;
        for (j, (&c, &vj)) in self.cost[i][..width].iter().zip(v).enumerate() {
            let r = c - vj;
            if r < bv {
                bv = r;
                bj = j;
            }
        }
        Some((i, bj))
    }

    /// Pivot the cell (i, j) into the basis: find the cycle's apex and the leaving arc (the
    /// smallest flow among the arcs the cycle decreases), move θ around the cycle, re-hang the cut
    /// subtree from the entering arc, and update the potentials.
    ///
    /// A narrow problem (at most 64 nodes) keeps each node's subtree as a bit set: the apex is the
    /// first node above the row whose set holds the column, the sets change only along the cycle,
    /// and the cut subtree's potentials all shift by the entering cell's reduced cost, one add per
    /// node with no tree walk (a walk's data-dependent branches would cost a third of the solver's
    /// time). The shifts carry rounding from pivot to pivot, so every `n + m` pivots the potentials
    /// are recomputed fresh from the costs: their error stays within the chain of `n + m` roundings
    /// that the pricing tolerance allows for. A wide problem finds the apex by marks and recomputes
    /// every potential fresh at each pivot. O(cycle + n + m).
    ///
    /// # Errors
    /// [`EmdError::Numerical`] if the tree walk meets an inconsistency (never expected: a guard
    /// so that no input can make it index out of bounds).
    pub(super) fn pivot(&mut self, r: &Run, i: usize, j: usize) -> Result<(), EmdError> {
        let (n, m) = (r.n, r.m);
        let ri = i;
        let cj = N + j;
        let marked = if r.wide {
            Some(self.apex_by_marks(ri, cj, n, m)?)
        } else {
            None
        };
        let col_bit = 1u64 << ((n + j) & 63);
        let is_apex = |s: &Self, x: usize| match marked {
            Some(apex) => x == apex,
            None => s.desc.get(x) & col_bit != 0,
        };
        // The leaving arc. An arc is stored at its child node, and a path alternates rows and
        // columns: from ri the arcs at rows decrease, from cj those at columns. Ties keep the
        // first candidate found; the perturbation makes true ties impossible.
        let mut out = Leaving {
            theta: Q {
                v: f32::INFINITY,
                k: i32::MAX,
            },
            node: NONE as usize,
            row_side: false,
        };
        // Climbing from ri finds the apex on the way.
        let mut x = ri;
        let mut steps = 0;
        let apex = loop {
            if is_apex(self, x) {
                break x;
            }
            out.consider(self.flow.get(x), x, true);
            x = self.parent.get(x) as usize;
            if x >= 2 * N {
                return Err(EmdError::Numerical);
            }
            if is_apex(self, x) {
                break x;
            }
            x = self.parent.get(x) as usize;
            steps += 2;
            if x >= 2 * N || steps > n + m {
                return Err(EmdError::Numerical);
            }
        };
        let mut y = cj;
        while y != apex {
            out.consider(self.flow.get(y), y, false);
            y = self.parent.get(y) as usize;
            if y == apex {
                break;
            }
            y = self.parent.get(y) as usize;
            steps += 2;
            if y >= 2 * N || steps > 2 * (n + m) {
                return Err(EmdError::Numerical);
            }
        }
        let Leaving {
            theta,
            node: leave,
            row_side,
        } = out;
        if leave == NONE as usize {
            return Err(EmdError::Numerical);
        }
        let rc = self.cost[i][j] - self.v[j] - self.u[i];
        // The cut subtree, below the leaving arc, holds `start` and is re-hung from the entering
        // arc's other end: it leaves the sets from its old parent up to the apex and joins those
        // from `other` up to the apex; above the apex nothing changes.
        let (start, other) = if row_side { (ri, cj) } else { (cj, ri) };
        let cut = if r.wide { 0 } else { self.desc.get(leave) };
        self.cycle_side(start, apex, theta, leave, cut, 0);
        self.cycle_side(other, apex, theta, NONE as usize, 0, cut);
        // Reverse the parent pointers from `start` up to the leaving node and hang `start` from
        // `other`. Along that path each node's new subtree is the cut one less what was below it.
        let mut prev = other;
        let mut cur = start;
        let mut carried = theta;
        let mut below = 0u64;
        loop {
            let next = self.parent.get(cur) as usize;
            let next_flow = self.flow.get(cur);
            let was = self.desc.get(cur);
            self.desc.set(cur, cut & !below);
            self.parent.set(cur, prev as u16);
            self.flow.set(cur, carried);
            if cur == leave {
                break;
            }
            below = was;
            prev = cur;
            cur = next;
            carried = next_flow;
        }
        self.stale += 1;
        if r.wide || self.stale >= n + m {
            return self.fresh_potentials(n, m);
        }
        // Shift the cut subtree: `start`'s potential makes the entering arc tight, and the rest
        // of the subtree moves with it so that its own arcs stay tight.
        let (du, dv) = if start == ri { (rc, -rc) } else { (-rc, rc) };
        let (rows, cols) = (cut & ((1u64 << n) - 1), cut >> n);
        if N <= 32 {
            // Each side fits 32 bits: cheaper bit scans on a 32-bit core.
            shift_bits(&mut self.u, rows as u32, du);
            shift_bits(&mut self.v, cols as u32, dv);
        } else {
            shift_bits(&mut self.u, rows, du);
            shift_bits(&mut self.v, cols, dv);
        }
        self.set_from_parent(start, other);
        Ok(())
    }

    /// Move θ along one side of the cycle, from `from` up to the apex: the arc at `from` and at
    /// every other node above it decreases, the others increase. The subtree sets on the way
    /// gain `gain`, and those above `leave` lose `lose`.
    #[inline(always)]
    pub(super) fn cycle_side(
        &mut self,
        from: usize,
        apex: usize,
        theta: Q,
        leave: usize,
        lose: u64,
        gain: u64,
    ) {
        let mut x = from;
        let mut past = false;
        while x != apex {
            self.flow.set(x, self.flow.get(x).sub(theta));
            let keep = if past { !lose } else { !0 };
            self.desc.set(x, (self.desc.get(x) & keep) | gain);
            past |= x == leave;
            x = self.parent.get(x) as usize;
            if x == apex {
                break;
            }
            self.flow.set(x, self.flow.get(x).add(theta));
            let keep = if past { !lose } else { !0 };
            self.desc.set(x, (self.desc.get(x) & keep) | gain);
            past |= x == leave;
            x = self.parent.get(x) as usize;
        }
    }

    /// The cost of the current flow.
    pub(super) fn objective(&self, n: usize, m: usize) -> f32 {
        let mut total = 0.0f32;
        for id in (1..n).chain(N..N + m) {
            let p = self.parent.get(id) as usize;
            let (i, j) = if id < N { (id, p - N) } else { (p, id - N) };
            total += self.flow.get(id).v * self.cost[i][j];
        }
        total.max(0.0)
    }
}

/// A word of bits that [`shift_bits`] walks.
pub(super) trait Bits: Copy {
    fn is_zero(self) -> bool;
    fn lowest(self) -> usize;
    fn clear_lowest(self) -> Self;
}

macro_rules! bits_for {
    ($($t:ty),*) => {$(
        impl Bits for $t {
            fn is_zero(self) -> bool {
                self == 0
            }
            fn lowest(self) -> usize {
                self.trailing_zeros() as usize
            }
            fn clear_lowest(self) -> Self {
                self & (self - 1)
            }
        }
    )*};
}

bits_for!(u32, u64);

/// Add `d` to `values[k]` for every bit k set in `bits`.
#[inline(always)]
pub(super) fn shift_bits<B: Bits>(values: &mut [f32], mut bits: B, d: f32) {
    while !bits.is_zero() {
        if let Some(x) = values.get_mut(bits.lowest()) {
            *x += d;
        }
        bits = bits.clear_lowest();
    }
}

/// The index of the first smallest value.
#[inline]
pub(super) fn argmin(values: impl Iterator<Item = f32>) -> usize {
    let (mut best, mut at) = (f32::INFINITY, 0);
    for (k, c) in values.enumerate() {
        if c < best {
            (best, at) = (c, k);
        }
    }
    at
}

/// Rows per pricing block: about 8 sqrt(n m) cells, the best factor (against 2 and 4) on random
/// problems of 8 to 64 points (`morphmatch bench emd`).
pub(super) fn block_rows(n: usize, m: usize) -> usize {
    let cells = 8.0 * crate::float::sqrtf((n * m) as f32);
    ((cells / m as f32) as usize).clamp(1, n)
}

/// The lanes of the pricing minimum and the multiple rows are padded to: four, an SSE or NEON
/// register of f32, where the target has vectors (eight would pad rows of about ten key points
/// further, for no gain). One (no padding) on a scalar FPU such as the Cortex-M4F's, where padding
/// cells cost as much as real ones. The result is the same bits either way: a padding cell is
/// +inf and never prices, and minima and first-minimum columns do not depend on the lanes.
pub(super) const LANES: usize = if cfg!(any(
    target_arch = "x86",
    target_arch = "x86_64",
    target_arch = "aarch64",
    target_feature = "simd128",
    target_feature = "neon"
)) {
    4
} else {
    1
};

/// `min_j (row_j - v_j)`, in [`LANES`] independent lanes so it compiles to vector minimums.
#[inline]
pub(super) fn row_min_reduced(row: &[f32], v: &[f32]) -> f32 {
    let mut acc = [f32::INFINITY; LANES];
    let (rc, vc) = (row.chunks_exact(LANES), v.chunks_exact(LANES));
    let (rr, vr) = (rc.remainder(), vc.remainder());
    for (r, vv) in rc.zip(vc) {
        for k in 0..LANES {
            let x = r[k] - vv[k];
            acc[k] = if x < acc[k] { x } else { acc[k] };
        }
    }
    let mut best = f32::INFINITY;
    for (r, vv) in rr.iter().zip(vr) {
        let x = r - vv;
        best = if x < best { x } else { best };
    }
    for a in acc {
        best = if a < best { a } else { best };
    }
    best
}
