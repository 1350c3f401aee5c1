//! The transportation simplex's state ([`EmdSolver`]) and its entry points: a whole solve
//! ([`EmdSolver::emd`]) and the pivots of a solve spread over deadlines ([`EmdSolver::resume`]).
//!
//! Setting a problem up (validation, costs, the starting basis) is in `start`, a pivot (pricing,
//! the cycle, the tree update) in `pivot`. The solver holds all its storage (`4 N² + O(N)`
//! bytes, const-sized), allocates nothing and panics on no input: an inconsistency is an
//! [`EmdError`].

use crate::error::EmdError;
use crate::motion::Feature;

use super::ground::Ground;

#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Q {
    pub(super) v: f32,
    pub(super) k: i32,
}

/// Flows closer than this (masses are normalised to 1) are equal and their ε counts decide.
pub(super) const FLOW_TOL: f32 = 1e-7;

impl Q {
    pub(super) const ZERO: Q = Q { v: 0.0, k: 0 };

    #[inline]
    pub(super) fn lt(self, o: Q) -> bool {
        if (self.v - o.v).abs() <= FLOW_TOL {
            self.k < o.k
        } else {
            self.v < o.v
        }
    }
    #[inline]
    pub(super) fn add(self, o: Q) -> Q {
        Q {
            v: self.v + o.v,
            k: self.k.wrapping_add(o.k),
        }
    }
    #[inline]
    pub(super) fn sub(self, o: Q) -> Q {
        Q {
            v: self.v - o.v,
            k: self.k.wrapping_sub(o.k),
        }
    }
}

pub(super) const NONE: u16 = u16::MAX;

/// The leaving arc of a pivot so far: the smallest flow among the decreasing arcs seen.
pub(super) struct Leaving {
    pub(super) theta: Q,
    pub(super) node: usize,
    pub(super) row_side: bool,
}

impl Leaving {
    /// Keep the arc at `node` (of flow `f`) if its flow is smaller.
    #[inline(always)]
    pub(super) fn consider(&mut self, f: Q, node: usize, row_side: bool) {
        if f.lt(self.theta) {
            self.theta = f;
            self.node = node;
            self.row_side = row_side;
        }
    }
}

/// Per-node arrays of the basis tree over n row nodes and m column nodes. Node ids: row `i` is
/// `i`, column `j` is `N + j`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Nodes<T: Copy, const N: usize>([[T; N]; 2]);

impl<T: Copy, const N: usize> Nodes<T, N> {
    pub(super) const fn new(fill: T) -> Self {
        Nodes([[fill; N]; 2])
    }
    /// Node `id`'s entry: rows then columns, one flat run of 2N (no branch on the side).
    #[inline(always)]
    pub(super) fn get(&self, id: usize) -> T {
        self.0.as_flattened()[id]
    }
    #[inline(always)]
    pub(super) fn set(&mut self, id: usize, v: T) {
        self.0.as_flattened_mut()[id] = v
    }
}

/// The sizes and pricing settings of a solve under way.
#[derive(Debug, Clone, Copy)]
pub(super) struct Run {
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) width: usize,
    pub(super) tol: f32,
    pub(super) cap: usize,
    pub(super) block: usize,
    /// More than 64 nodes: no subtree bit sets (see [`EmdSolver::pivot`]).
    pub(super) wide: bool,
}

/// Statistics of the last solve, for benchmarks and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolveStats {
    /// Simplex pivots after the starting basis.
    pub pivots: u32,
}

/// An exact EMD solver for feature sets of up to `N` points each, with all its storage inside
/// (`4 N² + O(N)` bytes; see the [module docs](super)). Reuse one solver for many problems.
///
/// `N` must be between 1 and 16,384 (checked at compile time).
///
/// ```
/// use morphmatch_core::{EmdSolver, Feature, Ground, JointKind};
/// let a = [Feature::new([0.0; 3], 0.0, 0.5), Feature::new([0.0; 3], 1.0, 0.5)];
/// let b = [Feature::new([3.0, 4.0, 0.0], 0.0, 0.5), Feature::new([0.0; 3], 1.0, 0.5)];
/// let mut solver = EmdSolver::<8>::new();
/// let g = Ground { lambda: 128.0, kind: JointKind::Linear };
/// // Half the mass moves 5 units, the other half stays: 2.5.
/// assert!((solver.emd(&a, &b, &g).unwrap() - 2.5).abs() < 1e-5);
/// ```
#[derive(Debug, Clone)]
pub struct EmdSolver<const N: usize> {
    pub(super) cost: [[f32; N]; N],
    /// Column coordinates in structure-of-arrays form, so the cost loop vectorises.
    pub(super) bx: [[f32; N]; 4],
    pub(super) supply: [f32; N],
    pub(super) demand: [f32; N],
    /// Potentials, in f32 like the costs (the pricing tolerance covers their rounding; f64 would
    /// be software arithmetic on a single-precision FPU such as the Cortex-M4F's).
    pub(super) u: [f32; N],
    pub(super) v: [f32; N],
    pub(super) parent: Nodes<u16, N>,
    pub(super) flow: Nodes<Q, N>,
    /// Each node's subtree as a bit set (row `i` at bit `i`, column `j` at bit `n + j`), kept
    /// while the problem has at most 64 nodes (a narrow one: see [`EmdSolver::pivot`]).
    pub(super) desc: Nodes<u64, N>,
    /// Scratch per node: the first cell of a row and the cell list of a column while the
    /// row-minimum basis is hung, done marks of fresh potentials, the apex walk of a wide problem.
    pub(super) mark: Nodes<u16, N>,
    /// The nodes in an order where each parent comes before its children (the starting basis's
    /// creation or BFS order), or the stack of a fresh-potential walk.
    pub(super) queue: Nodes<u16, N>,
    /// The row-minimum basis as a list of cells, and each cell's next cell of the same column.
    pub(super) cell_row: Nodes<u16, N>,
    pub(super) cell_col: Nodes<u16, N>,
    pub(super) cell_flow: Nodes<Q, N>,
    pub(super) next_cell: Nodes<u16, N>,
    /// Pivots since the potentials were last computed fresh from the costs.
    pub(super) stale: usize,
    /// Where block pricing resumes.
    pub(super) next_row: usize,
    /// The solve under way between [`EmdSolver::start`] and the [`EmdSolver::resume`] that
    /// finishes it, and its work so far (cost-matrix cells visited).
    pub(super) run: Option<Run>,
    pub(super) work: u32,
    /// The starting basis's remaining demands and closed-column marks (+inf).
    pub(super) rem_d: [Q; N],
    pub(super) col_mask: [f32; N],
    pub(super) stats: SolveStats,
}

impl<const N: usize> Default for EmdSolver<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> EmdSolver<N> {
    const VALID: () = assert!(
        N >= 1 && N <= 16_384,
        "EmdSolver capacity must be in 1..=16384"
    );

    /// A solver with room for `N` points per side.
    ///
    /// Not inlined: built inline inside a larger value (the matcher), it would be assembled on
    /// the stack first and copied, raising the stack's high-water by the solver's size.
    #[inline(never)]
    pub const fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::VALID;
        EmdSolver {
            cost: [[0.0; N]; N],
            bx: [[0.0; N]; 4],
            supply: [0.0; N],
            demand: [0.0; N],
            u: [0.0; N],
            v: [0.0; N],
            parent: Nodes::new(NONE),
            flow: Nodes::new(Q::ZERO),
            desc: Nodes::new(0),
            mark: Nodes::new(0),
            queue: Nodes::new(0),
            cell_row: Nodes::new(0),
            cell_col: Nodes::new(0),
            cell_flow: Nodes::new(Q::ZERO),
            next_cell: Nodes::new(0),
            stale: 0,
            next_row: 0,
            run: None,
            work: 0,
            rem_d: [Q::ZERO; N],
            col_mask: [0.0; N],
            stats: SolveStats { pivots: 0 },
        }
    }

    /// The capacity: points per side.
    pub const fn capacity(&self) -> usize {
        N
    }

    /// Statistics of the last successful solve.
    pub fn stats(&self) -> SolveStats {
        self.stats
    }

    /// The EMD between `a` and `b` under the ground distance `g`: the minimum over flows of
    /// `sum f_ij d_ij`, with both sets' masses normalised to total 1.
    ///
    /// # Errors
    /// [`EmdError::Empty`], [`EmdError::NonFinite`] (any NaN or infinity, or a ground distance
    /// that overflows), [`EmdError::BadMass`], [`EmdError::MassMismatch`],
    /// [`EmdError::BadLambda`], [`EmdError::CapacityExceeded`] (more than `N` points in a set),
    /// [`EmdError::IterationLimit`].
    pub fn emd(&mut self, a: &[Feature], b: &[Feature], g: &Ground) -> Result<f32, EmdError> {
        match self.start(a, b, g)? {
            Some(d) => Ok(d),
            None => loop {
                if let Some(d) = self.resume(u32::MAX)? {
                    return Ok(d);
                }
            },
        }
    }

    /// Carry on the solve [`EmdSolver::start`] set up: pivot until optimal (`Some` with the
    /// distance) or until this call's work reaches `max_work` cells (`None`: call again). At
    /// least one pivot is made per call, so a solve always progresses. A pivot's work is the
    /// cells its pricing scanned plus `n + m` for the tree update.
    ///
    /// # Errors
    /// [`EmdError::IterationLimit`], [`EmdError::Numerical`] (also when no solve is under way).
    /// After an error, or after `Some`, there is no solve under way.
    pub fn resume(&mut self, max_work: u32) -> Result<Option<f32>, EmdError> {
        let r = self.run.ok_or(EmdError::Numerical)?;
        let before = self.work;
        loop {
            let Some((i, j)) = self.price(r.n, r.m, r.width, r.block, r.tol) else {
                self.run = None;
                return Ok(Some(self.objective(r.n, r.m)));
            };
            if self.stats.pivots as usize >= r.cap {
                self.run = None;
                return Err(EmdError::IterationLimit { pivots: r.cap });
            }
            if let Err(e) = self.pivot(&r, i, j) {
                self.run = None;
                return Err(e);
            }
            self.stats.pivots += 1;
            self.work = self.work.saturating_add((r.n + r.m) as u32);
            if self.work - before >= max_work {
                return Ok(None);
            }
        }
    }

    /// The work of the current or last solve so far, in cost-matrix cells visited: a measure of
    /// its time for callers that spread solves over deadlines.
    pub fn work(&self) -> u32 {
        self.work
    }
}
