//! Setting a solve up: validating the sets, filling the cost matrix, building the starting basis
//! (northwest corner or row minimum) and its tree indexing.
//!
//! No pivot is made here (that is `pivot`'s); one point against many and two against two are
//! answered at once (`closed`). Writes only the solver's own storage; no allocation, no panic:
//! bad input is an [`EmdError`] before anything is filled.

use crate::error::{Capacity, EmdError};
use crate::motion::{Feature, JointKind};

use super::closed::{one_to_many, two_by_two};
use super::extent::Extent;
use super::ground::{wrap_abs_fast, Ground, NO_WRAP, WRAP_EXACT};
use super::pivot::{argmin, block_rows, LANES};
use super::solver::{EmdSolver, Run, SolveStats, NONE, Q};

impl<const N: usize> EmdSolver<N> {
    /// Begin the EMD between `a` and `b` (as [`EmdSolver::emd`]), to be finished by
    /// [`EmdSolver::resume`] in as many calls as the caller's deadlines need: `Some` with the
    /// distance when it is solved already (one point against many, two against two), `None`
    /// when the simplex is set up (the cost matrix and the starting basis: about `n m` cells of
    /// [`EmdSolver::work`] with the northwest-corner start, `3 n m` with the row-minimum one)
    /// and waits for its pivots. Any solve under way is dropped.
    /// `start` then `resume` until `Some` computes what `emd` does, bit for bit.
    ///
    /// # Errors
    /// As [`EmdSolver::emd`]'s, except [`EmdError::IterationLimit`], which only `resume`
    /// returns.
    pub fn start(
        &mut self,
        a: &[Feature],
        b: &[Feature],
        g: &Ground,
    ) -> Result<Option<f32>, EmdError> {
        self.start_with(a, b, g, None, (None, None))
    }

    /// [`EmdSolver::start`] with the sets' [`Extent`]s when the caller keeps them (`None`: this
    /// call computes it): the same result, bit for bit, without a pass over each known set.
    ///
    /// # Errors
    /// As [`EmdSolver::start`].
    pub fn start_known(
        &mut self,
        a: &[Feature],
        ea: Option<&Extent>,
        b: &[Feature],
        eb: Option<&Extent>,
        g: &Ground,
    ) -> Result<Option<f32>, EmdError> {
        self.start_with(a, b, g, None, (ea, eb))
    }

    /// [`EmdSolver::start`] with the starting basis chosen: northwest corner (`Some(true)`),
    /// row minimum (`Some(false)`) or by the sets' [`Extent`]s (`None`).
    pub(super) fn start_with(
        &mut self,
        a: &[Feature],
        b: &[Feature],
        g: &Ground,
        northwest: Option<bool>,
        known: (Option<&Extent>, Option<&Extent>),
    ) -> Result<Option<f32>, EmdError> {
        self.run = None;
        self.work = 0;
        let (n, m) = (a.len(), b.len());
        if n == 0 || m == 0 {
            return Err(EmdError::Empty);
        }
        if n > N || m > N {
            return Err(EmdError::CapacityExceeded {
                what: Capacity::EmdPoints,
                capacity: N,
            });
        }
        if !(g.lambda.is_finite() && g.lambda >= 0.0) {
            return Err(EmdError::BadLambda);
        }
        let ea = Extent::known_or_of(known.0, a)?;
        let eb = Extent::known_or_of(known.1, b)?;
        let (sa, sb) = (ea.mass, eb.mass);
        if (sa - sb).abs() > 1e-3 * crate::float::max(sa, sb) {
            return Err(EmdError::MassMismatch);
        }
        self.stats = SolveStats::default();
        if n == 1 || m == 1 {
            self.work = (n * m) as u32;
            return one_to_many(a, b, sa, sb, g).map(Some);
        }
        if n == 2 && m == 2 {
            self.work = 4;
            return two_by_two(a, b, sa, sb, g).map(Some);
        }
        for (i, f) in a.iter().enumerate() {
            self.supply[i] = f.m / sa;
        }
        // The largest cost is at most the diagonal of the sets' joint bounding box (an angle
        // difference at most 180, where the branchless wrap is exact), with a margin for
        // rounding: a bound that needs no pass over the matrix, finite when no cost overflows.
        let both = ea.union(&eb);
        let span = |c: usize| {
            let d = both.hi[c] - both.lo[c];
            if g.kind == JointKind::Angle && d < WRAP_EXACT {
                crate::float::min(d, 180.0)
            } else {
                d * 1.001
            }
        };
        let time_span = g.lambda * (both.t1 - both.t0);
        let max_cost = crate::float::sqrtf(
            span(0) * span(0) + span(1) * span(1) + span(2) * span(2) + time_span * time_span,
        );
        if max_cost.is_nan() || max_cost >= f32::MAX / 4.0 {
            return Err(EmdError::NonFinite);
        }
        for (j, f) in b.iter().enumerate() {
            self.demand[j] = f.m / sb;
            self.bx[0][j] = f.p[0];
            self.bx[1][j] = f.p[1];
            self.bx[2][j] = f.p[2];
            self.bx[3][j] = f.t * g.lambda;
        }
        // Rows are padded to a multiple of [`LANES`] (as the capacity allows) for the vector
        // loops: a padding column's time is +inf, so its cost comes out +inf and never prices.
        let width = m.next_multiple_of(LANES).min(N);
        for j in m..width {
            self.v[j] = 0.0;
            self.bx[0][j] = 0.0;
            self.bx[1][j] = 0.0;
            self.bx[2][j] = 0.0;
            self.bx[3][j] = f32::INFINITY;
        }
        // Angle differences wrap only when some channel of the two sets spans half a turn: below
        // that every difference is already in (-180, 180), where the wrap is the identity, bit
        // for bit.
        let wrap = g.kind == JointKind::Angle && (0..3).any(|c| both.hi[c] - both.lo[c] >= NO_WRAP);
        self.fill_costs(a, width, wrap, g.lambda);
        // Work: the cost matrix, the starting basis, the tree's indexing.
        let time_counts = ea.sorted && eb.sorted && time_span >= TIME_SHARE * both.space();
        let basis = if northwest.unwrap_or(time_counts) {
            self.northwest_basis(n, m);
            n + m
        } else {
            self.initial_basis(n, m);
            self.potentials_in_order(n, m);
            (n + m) * m + n * m
        };
        // Subtree bit sets fit one word up to 64 nodes (always at a capacity of 32 or less, so
        // the firmware's solver has no wide path).
        let wide = 2 * N > 64 && n + m > 64;
        if !wide {
            self.subtree_sets(n, m);
        }
        self.stale = 0;
        // A potential is a chain of at most n + m cost differences from the root, each rounded
        // in f32, so a reduced cost `c - u - v` carries up to about 2 (n + m) ulp of the largest
        // cost; below twice that margin it is noise. The final cost is then within `tol` (times
        // the unit mass) of the optimum.
        let tol = max_cost * (4 * (n + m)) as f32 * f32::EPSILON;
        self.next_row = 0;
        // Work counts the problem's own cells, not the padding, so that it is the same on every
        // target (a budgeted host run and the firmware stop at the same points).
        self.work = (n * m + basis + n + m) as u32;
        self.run = Some(Run {
            n,
            m,
            width,
            tol,
            cap: 64 * (n + m) + 256,
            block: block_rows(n, m),
            wide,
        });
        Ok(None)
    }

    /// Fill the cost matrix over `width` columns (padding columns come out +inf), with the
    /// channel differences wrapped modulo 360 when `wrap`.
    pub(super) fn fill_costs(&mut self, a: &[Feature], width: usize, wrap: bool, lambda: f32) {
        let [bx, by, bz, bt] = &self.bx;
        let (bx, by, bz, bt) = (&bx[..width], &by[..width], &bz[..width], &bt[..width]);
        for (row, f) in self.cost.iter_mut().zip(a) {
            let (ax, ay, az, at) = (f.p[0], f.p[1], f.p[2], f.t * lambda);
            let row = &mut row[..width];
            if wrap {
                for j in 0..width {
                    let dx = wrap_abs_fast(ax - bx[j]);
                    let dy = wrap_abs_fast(ay - by[j]);
                    let dz = wrap_abs_fast(az - bz[j]);
                    let dt = at - bt[j];
                    row[j] = crate::float::sqrtf(dx * dx + dy * dy + dz * dz + dt * dt);
                }
            } else {
                for j in 0..width {
                    let dx = ax - bx[j];
                    let dy = ay - by[j];
                    let dz = az - bz[j];
                    let dt = at - bt[j];
                    row[j] = crate::float::sqrtf(dx * dx + dy * dy + dz * dz + dt * dt);
                }
            }
        }
    }

    /// The row-minimum starting basis on the perturbed problem: each row in turn ships to its
    /// cheapest open column until it runs out, closing the columns it exhausts. Each allocation
    /// closes exactly one line, so the n + m - 1 cells form a spanning tree. O((n + m) m).
    /// Chosen over Vogel's approximation, whose start saves fewer pivots than it costs
    /// (docs/measurements.md).
    pub(super) fn initial_basis(&mut self, n: usize, m: usize) {
        for j in 0..m {
            self.rem_d[j] = Q {
                v: self.demand[j],
                k: 0,
            };
            self.col_mask[j] = 0.0;
        }
        self.rem_d[m - 1].k = n as i32;
        let mut open_cols = m;
        let mut cells = 0usize;
        for i in 0..n {
            let mut rem = Q {
                v: self.supply[i],
                k: 1,
            };
            loop {
                let row = self.cost[i][..m].iter().zip(&self.col_mask[..m]);
                let j = argmin(row.map(|(c, k)| c + k));
                let last_row = i + 1 == n;
                // Close the column when it runs out first, unless it is the last open one and
                // rows remain; the last row takes every remaining column.
                let close_col = if last_row {
                    open_cols > 1
                } else {
                    open_cols > 1 && self.rem_d[j].lt(rem)
                };
                let x = if close_col { self.rem_d[j] } else { rem };
                self.cell_row.set(cells, i as u16);
                self.cell_col.set(cells, j as u16);
                self.cell_flow.set(cells, x);
                cells += 1;
                rem = rem.sub(x);
                self.rem_d[j] = self.rem_d[j].sub(x);
                if close_col {
                    self.col_mask[j] = f32::INFINITY;
                    open_cols -= 1;
                } else {
                    break;
                }
            }
        }
        self.hang_tree(n, m, cells);
    }

    /// The northwest-corner starting basis on the perturbed problem: rows and columns in
    /// their given order (by time, for features), each cell shipping what the smaller of its
    /// row's and column's remainders allows, then the next row or column. The cells form a
    /// staircase path from (0, 0) to (n - 1, m - 1) in which each cell brings one new node, so
    /// the tree is hung (parents, flows, potentials, the creation order in `queue`) as it is
    /// built: the new node's parent is the cell's other end. O(n + m).
    pub(super) fn northwest_basis(&mut self, n: usize, m: usize) {
        for j in 0..m {
            self.rem_d[j] = Q {
                v: self.demand[j],
                k: 0,
            };
        }
        self.u[0] = 0.0;
        self.queue.set(0, 0);
        self.rem_d[m - 1].k = n as i32;
        self.parent.set(0, NONE);
        self.flow.set(0, Q::ZERO);
        let (mut i, mut j) = (0usize, 0usize);
        let mut rem = Q {
            v: self.supply[0],
            k: 1,
        };
        // The node the current cell brings: column 0 first (row 0 is the root), then the row
        // or column the staircase steps to.
        let mut new = N;
        let mut made = 1;
        loop {
            let last_row = i + 1 == n;
            let last_col = j + 1 == m;
            // Close the column when it runs out first; the last row takes every remaining
            // column and the last column every remaining row.
            let close_col = !last_col && (last_row || self.rem_d[j].lt(rem));
            let x = if close_col { self.rem_d[j] } else { rem };
            let other = if new < N { N + j } else { i };
            self.parent.set(new, other as u16);
            self.flow.set(new, x);
            self.set_from_parent(new, other);
            self.queue.set(made, new as u16);
            made += 1;
            rem = rem.sub(x);
            self.rem_d[j] = self.rem_d[j].sub(x);
            if close_col {
                j += 1;
                new = N + j;
            } else {
                if last_row {
                    break;
                }
                i += 1;
                new = i;
                rem = Q {
                    v: self.supply[i],
                    k: 1,
                };
            }
        }
    }

    /// Turn the `cells` basic cells in (`cell_row`, `cell_col`, `cell_flow`) into a spanning tree
    /// rooted at row 0 by a breadth-first walk: parent pointers, per-node flows, and the nodes in
    /// walk order in `queue`. The row-minimum rule lists each row's cells together, so a row's
    /// cells are a run from its first (in `mark`); a column's are linked through `next_cell` from
    /// its head (in `mark`). A node no cell reaches (possible only through rounding) is connected
    /// by a zero-flow cell, so the basis is always a spanning tree. O(n + m).
    pub(super) fn hang_tree(&mut self, n: usize, m: usize, cells: usize) {
        for id in (0..n).chain(N..N + m) {
            self.parent.set(id, NONE);
            self.mark.set(id, NONE);
        }
        for e in (0..cells).rev() {
            let (r, c) = (
                self.cell_row.get(e) as usize,
                N + self.cell_col.get(e) as usize,
            );
            self.mark.set(r, e as u16);
            self.next_cell.set(e, self.mark.get(c));
            self.mark.set(c, e as u16);
        }
        // Row 0 is its own parent while the walk runs: a node is reached when it has a parent.
        self.parent.set(0, 0);
        self.queue.set(0, 0);
        let (mut head, mut tail) = (0usize, 1usize);
        let mut unseen = (0..n).chain(N..N + m);
        while head < n + m {
            if head == tail {
                // A disconnected remainder: hang its first node from row 0, or a row from row 0's
                // first column (row 0 always has a cell).
                let id = unseen
                    .by_ref()
                    .find(|&id| self.parent.get(id) == NONE)
                    .unwrap_or(0);
                let first = self.mark.get(0) as usize;
                let root_col = N + self.cell_col.get(first.min(2 * N - 1)) as usize;
                self.parent
                    .set(id, if id < N { root_col as u16 } else { 0 });
                self.flow.set(id, Q::ZERO);
                self.queue.set(tail, id as u16);
                tail += 1;
                continue;
            }
            let x = self.queue.get(head) as usize;
            head += 1;
            let mut e = self.mark.get(x) as usize;
            while e < cells {
                let (r, c) = (
                    self.cell_row.get(e) as usize,
                    N + self.cell_col.get(e) as usize,
                );
                if x < N && r != x {
                    break;
                }
                let y = if x < N { c } else { r };
                if self.parent.get(y) == NONE {
                    self.parent.set(y, x as u16);
                    self.flow.set(y, self.cell_flow.get(e));
                    self.queue.set(tail, y as u16);
                    tail += 1;
                }
                e = if x < N {
                    e + 1
                } else {
                    self.next_cell.get(e) as usize
                };
            }
        }
        self.parent.set(0, NONE);
        self.flow.set(0, Q::ZERO);
    }

    /// The potentials of the whole tree from the costs, in `queue`'s order (parents first).
    pub(super) fn potentials_in_order(&mut self, n: usize, m: usize) {
        self.u[0] = 0.0;
        for k in 1..n + m {
            let y = self.queue.get(k) as usize;
            let x = self.parent.get(y) as usize;
            self.set_from_parent(y, x);
        }
    }

    /// The bit of node `id` in a subtree set: row `i` at `i`, column `j` at `n + j`.
    #[inline(always)]
    pub(super) fn bit(id: usize, n: usize) -> u64 {
        let at = if id < N { id } else { id - N + n };
        1u64 << (at & 63)
    }

    /// Every node's subtree set from `queue`'s order: children are folded into their parents
    /// from the back.
    pub(super) fn subtree_sets(&mut self, n: usize, m: usize) {
        for k in 0..n + m {
            let id = self.queue.get(k) as usize;
            self.desc.set(id, Self::bit(id, n));
        }
        for k in (1..n + m).rev() {
            let id = self.queue.get(k) as usize;
            let p = self.parent.get(id) as usize;
            self.desc.set(p, self.desc.get(p) | self.desc.get(id));
        }
    }
}

/// The least weight of the time term, against the largest channel span, for the
/// northwest-corner start. On time-ordered sets the northwest corner is the faster start, and a
/// larger share (the time term at least the span) would send feature-like problems to the
/// slower row minimum (`bench emd`). A small share keeps the row minimum where time hardly
/// counts (lambda 0); unordered sets, where the northwest corner is slower, keep it too.
pub(super) const TIME_SHARE: f32 = 0.25;
