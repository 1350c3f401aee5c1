//! The Earth Mover's Distance between two feature sets: the paper's ground distance (eq. 3) and
//! the exact optimum of the transportation problem (eq. 2).
//!
//! # The problem
//!
//! Supplies are the masses of set `a`, demands the masses of set `b`, and the cost of moving mass
//! from `a_i` to `b_j` is the ground distance `d = sqrt(dx² + dy² + dz² + (lambda·dt)²)`
//! ([`ground_distance`]). With [`JointKind::Angle`] each of dx, dy, dz is taken modulo 360 into
//! [-180, 180), so a 360-degree offset costs nothing; this stays a metric (the L2 combination of
//! circle metrics and a line metric). Both sets' masses are normalised to total 1 (their totals
//! must agree within 1e-3 relative), so the EMD is the minimum total cost and a metric.
//!
//! # The algorithm
//!
//! A transportation simplex (the network simplex on the complete bipartite graph), chosen over
//! successive shortest paths because its pivots are O(n m) scans that vectorise, and over a general
//! network simplex because the dense tableau needs no arc lists:
//!
//! - the starting basis: for sets in time order whose time term counts (lambda times their time
//!   span at least a quarter of their largest channel span, as with features, whose t spans
//!   [0, 1] against lambda 128), the northwest corner over the points in time order, O(n + m):
//!   the flow is then close to the monotone one in time (the soft Sakoe-Chiba band), and on the
//!   CMU benchmark this start makes `eval`'s EMD all-pairs time 0.35 s instead of 0.62 s with
//!   the same distances; otherwise the row-minimum rule (each row in turn ships to its cheapest open column),
//!   O((n + m) m), measured faster overall than Vogel's approximation, whose better start costs
//!   more than the pivots it saves, and than the northwest corner on random problems (twice
//!   as fast at n = 32 in `bench emd`);
//! - pricing is by blocks of rows (about 8 sqrt(n m) cells, round-robin): the most negative
//!   reduced cost `c_ij - u_i - v_j` of the block enters, the row minima computed in four lanes
//!   over rows padded to a multiple of four (padding costs +inf) where the target has vectors,
//!   one lane without padding on a scalar FPU;
//! - the basis is a spanning tree stored as parent pointers, with each node's subtree as a 64-bit
//!   set while the problem has at most 64 points in all; each pivot climbs the cycle of the
//!   entering cell to its apex (the first node above the row whose set holds the column),
//!   re-hangs the cut subtree, and shifts the potentials of that subtree by the entering reduced
//!   cost, a bit scan with no tree walk (whose unpredictable branches had been a third of the
//!   solver's time: `eval`'s EMD all pairs on the CMU benchmark 0.41 s before, 0.33 s after);
//!   every n + m pivots, and at every pivot of a larger problem, the potentials are recomputed
//!   fresh from the costs. Potentials are f32, as the costs are (a single-precision FPU such as
//!   the Cortex-M4F's has no f64), and the pricing tolerance covers the rounding of a chain of up
//!   to n + m costs;
//! - **no cycling**: supplies are perturbed as in Orden's method (`a_i + ε`, last demand
//!   `b_m + n ε`), carried exactly as an integer count of ε beside each flow; every basic flow of
//!   the perturbed problem is positive, so every pivot strictly decreases the perturbed cost and
//!   no basis repeats. Degenerate problems (equal masses, duplicated points, zero distances)
//!   therefore need no special case. A pivot cap, far above what is ever needed, turns a numerical
//!   failure into [`EmdError::IterationLimit`] instead of a loop.
//!
//! One point against many, and two against two, are solved in closed form.
//!
//! The set-up is a few passes of O(n + m) (one validating pass per set gives its mass, bounding
//! box and time order; the bounding box bounds the largest cost for the tolerance and the
//! overflow check) and one vectorised pass over the cost matrix; with the `std` feature the
//! square roots vectorise too ([`crate::float`]).
//!
//! A solve can be spread over deadlines: [`EmdSolver::start`] builds the cost matrix and the
//! starting basis, [`EmdSolver::resume`] pivots until a given amount of work
//! ([`EmdSolver::work`], cost-matrix cells visited) and is called again until it gives the
//! distance; the arithmetic is [`EmdSolver::emd`]'s, so the result is the same to the bit.
//!
//! # Memory, cost, panics
//!
//! [`EmdSolver<N>`] holds an N × N cost matrix and O(N) tree arrays: `4 N² + 118 N` bytes or so
//! (7,880 bytes at N = 32, 23,880 at 64, 80,456 at 128, on a 64-bit host); no allocation, and the work of a call depends on n and m,
//! not on N. A pivot costs O(block + n + m); the number of pivots (about 2.4 n at n = m = 32 on
//! random problems) and the time per call are measured by `morphmatch bench emd`. Nothing
//! panics: every input is validated, and a tree walk that meets an inconsistency returns
//! [`EmdError::Numerical`].

// Index loops over parallel per-row and per-column arrays read more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

use crate::error::{Capacity, EmdError};
use crate::motion::{Feature, JointKind};

/// The paper's time scale: it counted t in frames of a 128-frame clip (DESIGN.md).
pub const DEFAULT_LAMBDA: f32 = 128.0;

/// Ground distance parameters of one joint: the time scale and how channels are compared.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// Time scale lambda: the weight of normalised time against the channels' units (eq. 3).
    pub lambda: f32,
    /// Angles (differences modulo 360) or linear channels (plain differences).
    pub kind: JointKind,
}

impl Default for Ground {
    fn default() -> Self {
        Ground {
            lambda: DEFAULT_LAMBDA,
            kind: JointKind::Angle,
        }
    }
}

/// The ground distance between two features, paper eq. 3:
/// `sqrt(dx² + dy² + dz² + (lambda·dt)²)`, channel differences modulo 360 for angles.
#[inline]
pub fn ground_distance(a: &Feature, b: &Feature, g: &Ground) -> f32 {
    let dx = g.kind.diff(a.p[0], b.p[0]);
    let dy = g.kind.diff(a.p[1], b.p[1]);
    let dz = g.kind.diff(a.p[2], b.p[2]);
    let dt = g.lambda * (a.t - b.t);
    crate::float::sqrtf(dx * dx + dy * dy + dz * dz + dt * dt)
}

/// Angle differences (degrees) below this in magnitude are their own circular difference, with a
/// degree to spare for rounding: sets that span less on every channel need no wrap in their costs,
/// and the centroid bounds use plain means for pairs that stay within it
/// ([`crate::distance::Centroid`]).
pub(crate) const NO_WRAP: f32 = 179.0;

/// Differences below this wrap exactly in [`wrap_abs_fast`].
const WRAP_EXACT: f32 = 1.0e9;

/// 1.5 · 2^23: adding and subtracting it rounds an `f32` of magnitude below 2^22 to an integer.
const ROUND_MAGIC: f32 = 12_582_912.0;

/// `d` reduced modulo 360 to [-180, 180] without branches, so the cost loop vectorises; agrees
/// with [`wrap180`] in magnitude (the only thing a distance sees) for |d| < 1.5e9.
#[inline(always)]
fn wrap_abs_fast(d: f32) -> f32 {
    let turns = (d * (1.0 / 360.0) + ROUND_MAGIC) - ROUND_MAGIC;
    d - 360.0 * turns
}

/// A flow or remaining quantity of the perturbed problem: `value + count·ε` for an infinitesimal ε.
#[derive(Debug, Clone, Copy, Default)]
struct Q {
    v: f32,
    k: i32,
}

/// Flows closer than this (masses are normalised to 1) are equal and their ε counts decide.
const FLOW_TOL: f32 = 1e-7;

impl Q {
    const ZERO: Q = Q { v: 0.0, k: 0 };

    #[inline]
    fn lt(self, o: Q) -> bool {
        if (self.v - o.v).abs() <= FLOW_TOL {
            self.k < o.k
        } else {
            self.v < o.v
        }
    }
    #[inline]
    fn add(self, o: Q) -> Q {
        Q {
            v: self.v + o.v,
            k: self.k.wrapping_add(o.k),
        }
    }
    #[inline]
    fn sub(self, o: Q) -> Q {
        Q {
            v: self.v - o.v,
            k: self.k.wrapping_sub(o.k),
        }
    }
}

const NONE: u16 = u16::MAX;

/// The leaving arc of a pivot so far: the smallest flow among the decreasing arcs seen.
struct Leaving {
    theta: Q,
    node: usize,
    row_side: bool,
}

impl Leaving {
    /// Keep the arc at `node` (of flow `f`) if its flow is smaller.
    #[inline(always)]
    fn consider(&mut self, f: Q, node: usize, row_side: bool) {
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
struct Nodes<T: Copy, const N: usize>([[T; N]; 2]);

impl<T: Copy, const N: usize> Nodes<T, N> {
    const fn new(fill: T) -> Self {
        Nodes([[fill; N]; 2])
    }
    /// Node `id`'s entry: rows then columns, one flat run of 2N (no branch on the side).
    #[inline(always)]
    fn get(&self, id: usize) -> T {
        self.0.as_flattened()[id]
    }
    #[inline(always)]
    fn set(&mut self, id: usize, v: T) {
        self.0.as_flattened_mut()[id] = v
    }
}

/// The sizes and pricing settings of a solve under way.
#[derive(Debug, Clone, Copy)]
struct Run {
    n: usize,
    m: usize,
    width: usize,
    tol: f32,
    cap: usize,
    block: usize,
    /// More than 64 nodes: no subtree bit sets (see [`EmdSolver::pivot`]).
    wide: bool,
}

/// Statistics of the last solve, for benchmarks and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolveStats {
    /// Simplex pivots after the starting basis.
    pub pivots: u32,
}

/// An exact EMD solver for feature sets of up to `N` points each, with all its storage inside
/// (`4 N² + O(N)` bytes; see the [module docs](self)). Reuse one solver for many problems.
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
    cost: [[f32; N]; N],
    /// Column coordinates in structure-of-arrays form, so the cost loop vectorises.
    bx: [[f32; N]; 4],
    supply: [f32; N],
    demand: [f32; N],
    /// Potentials, in f32 like the costs (the pricing tolerance covers their rounding; f64 would
    /// be software arithmetic on a single-precision FPU such as the Cortex-M4F's).
    u: [f32; N],
    v: [f32; N],
    parent: Nodes<u16, N>,
    flow: Nodes<Q, N>,
    /// Each node's subtree as a bit set (row `i` at bit `i`, column `j` at bit `n + j`), kept
    /// while the problem has at most 64 nodes (a narrow one: see [`EmdSolver::pivot`]).
    desc: Nodes<u64, N>,
    /// Scratch per node: the first cell of a row and the cell list of a column while the
    /// row-minimum basis is hung, done marks of fresh potentials, the apex walk of a wide problem.
    mark: Nodes<u16, N>,
    /// The nodes in an order where each parent comes before its children (the starting basis's
    /// creation or BFS order), or the stack of a fresh-potential walk.
    queue: Nodes<u16, N>,
    /// The row-minimum basis as a list of cells, and each cell's next cell of the same column.
    cell_row: Nodes<u16, N>,
    cell_col: Nodes<u16, N>,
    cell_flow: Nodes<Q, N>,
    next_cell: Nodes<u16, N>,
    /// Pivots since the potentials were last computed fresh from the costs.
    stale: usize,
    /// Where block pricing resumes.
    next_row: usize,
    /// The solve under way between [`EmdSolver::start`] and the [`EmdSolver::resume`] that
    /// finishes it, and its work so far (cost-matrix cells visited).
    run: Option<Run>,
    work: u32,
    /// The starting basis's remaining demands and closed-column marks (+inf).
    rem_d: [Q; N],
    col_mask: [f32; N],
    stats: SolveStats,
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
    /// Not inlined: built inline inside a larger value (the matcher), it was first assembled on
    /// the stack and copied (the Cortex-M example's stack high-water rose by the solver's size).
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
    fn start_with(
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

    /// Fill the cost matrix over `width` columns (padding columns come out +inf), with the
    /// channel differences wrapped modulo 360 when `wrap`.
    fn fill_costs(&mut self, a: &[Feature], width: usize, wrap: bool, lambda: f32) {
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
    /// Measured against Vogel's approximation (fewer pivots, 47 against 77 at n = 32, but a
    /// costlier start): row-minimum was about 20% faster at every size from 4 to 64.
    fn initial_basis(&mut self, n: usize, m: usize) {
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
    fn northwest_basis(&mut self, n: usize, m: usize) {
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
    fn hang_tree(&mut self, n: usize, m: usize, cells: usize) {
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
    fn potentials_in_order(&mut self, n: usize, m: usize) {
        self.u[0] = 0.0;
        for k in 1..n + m {
            let y = self.queue.get(k) as usize;
            let x = self.parent.get(y) as usize;
            self.set_from_parent(y, x);
        }
    }

    /// The bit of node `id` in a subtree set: row `i` at `i`, column `j` at `n + j`.
    #[inline(always)]
    fn bit(id: usize, n: usize) -> u64 {
        let at = if id < N { id } else { id - N + n };
        1u64 << (at & 63)
    }

    /// Every node's subtree set from `queue`'s order: children are folded into their parents
    /// from the back.
    fn subtree_sets(&mut self, n: usize, m: usize) {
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

    /// Recompute every potential from the costs along the tree, so that `u_i + v_j = c_ij` on
    /// every tree arc with no rounding carried over from earlier pivots: each node not yet done
    /// stacks its ancestors up to a done one (in `queue`), then sets them downwards. O(n + m).
    ///
    /// # Errors
    /// [`EmdError::Numerical`] if the parent pointers are not a tree rooted at row 0.
    fn fresh_potentials(&mut self, n: usize, m: usize) -> Result<(), EmdError> {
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
    fn set_from_parent(&mut self, y: usize, x: usize) {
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
    fn apex_by_marks(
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
    fn price(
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
    /// A narrow problem (at most 64 nodes) keeps each node's subtree as a bit set: the apex is
    /// the first node above the row whose set holds the column, the sets change only along the
    /// cycle, and the cut subtree's potentials all shift by the entering cell's reduced cost, one
    /// add per node with no tree walk (a walk's data-dependent branches were a third of the
    /// solver's time). The shifts carry rounding from pivot to pivot, so every `n + m` pivots the
    /// potentials are recomputed fresh from the costs: their error stays within the chain of
    /// `n + m` roundings that the pricing tolerance allows for. A wide problem finds the apex by
    /// marks and recomputes every potential fresh at each pivot. O(cycle + n + m).
    ///
    /// # Errors
    /// [`EmdError::Numerical`] if the tree walk meets an inconsistency (never expected: a guard
    /// so that no input can make it index out of bounds).
    fn pivot(&mut self, r: &Run, i: usize, j: usize) -> Result<(), EmdError> {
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
    fn cycle_side(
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
    fn objective(&self, n: usize, m: usize) -> f32 {
        let mut total = 0.0f32;
        for id in (1..n).chain(N..N + m) {
            let p = self.parent.get(id) as usize;
            let (i, j) = if id < N { (id, p - N) } else { (p, id - N) };
            total += self.flow.get(id).v * self.cost[i][j];
        }
        total.max(0.0)
    }
}

/// One set's validated summary: total mass, bounding box of its channels and times, and
/// whether it is in time order (as features are). One pass ([`Extent::of`]).
///
/// A caller that compares the same sets many times (all pairs of a database) computes each
/// set's extent once and gives it to [`EmdSolver::start_known`]. An extent carries its set's
/// length and its first and last features: one that does not fit the set it is given with is
/// recomputed, so a stale extent costs a pass, not a wrong bound. (A set changed inside while
/// its length and ends stayed is the caller's error: its distance may then be wrong, but
/// nothing panics.)
///
/// The northwest-corner start suits a problem whose sets are both in time order and whose time
/// term weighs at least `TIME_SHARE` (0.25) of the largest channel span (lambda times the sets'
/// joint time span against it): the optimal flow is then close to the monotone one in time (the
/// soft Sakoe-Chiba band of DESIGN.md), which the northwest corner is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    len: usize,
    /// The first and last features' bits (x, y, z, t, m): the fit check.
    ends: [[u32; 5]; 2],
    mass: f32,
    lo: [f32; 3],
    hi: [f32; 3],
    t0: f32,
    t1: f32,
    sorted: bool,
}

/// Masses from 2^-17 to below 2^16 (exponent fields 110 to 142) are whole multiples of 2^-40.
const FIXED_EXP: (u32, u32) = (110, 142);
/// Sets up to this long sum such masses below 2^63 (each is under 2^56).
const FIXED_LEN: usize = 128;

/// The sum of `s`'s masses, rounded once to f32. On 32-bit Arm, exact in 64-bit fixed point
/// (units of 2^-40) when every mass is 0 or between 2^-17 and 2^16 and there are at most 128 of
/// them, else summed in f64; elsewhere in f64 (exact for any realistic set, and a hardware add).
/// Both give the correctly rounded exact sum wherever the f64 sum is exact, as it is for
/// normalised masses of this size (at most 47 significant bits); the fixed point costs a shift
/// and an add a mass on a Cortex-M4F, whose f64 additions are library calls.
fn mass_total(s: &[Feature]) -> f32 {
    let fixed = if cfg!(target_arch = "arm") {
        mass_total_fixed(s)
    } else {
        None
    };
    fixed.unwrap_or_else(|| s.iter().map(|f| f64::from(f.m)).sum::<f64>() as f32)
}

/// [`mass_total`] in fixed point, `None` for a set it cannot take.
fn mass_total_fixed(s: &[Feature]) -> Option<f32> {
    let mut fixed = 0u64;
    let mut other = s.len() > FIXED_LEN;
    for f in s {
        let bits = f.m.to_bits();
        // The sign bit lands in `exp` too: negative masses (and -0.0) take the f64 path.
        let exp = bits >> 23;
        if (FIXED_EXP.0..=FIXED_EXP.1).contains(&exp) {
            let significand = u64::from(bits & 0x7f_ffff | 0x80_0000);
            fixed += significand << (exp - FIXED_EXP.0);
        } else {
            other |= bits != 0;
        }
    }
    // A u64 to f32 conversion rounds to nearest; the power of two is exact.
    (!other).then(|| fixed as f32 * f32::from_bits((127 - 40) << 23))
}

impl Extent {
    /// Validate a set's masses and coordinates and summarise it. The mass is summed exactly
    /// (in fixed point on Arm, else in f64) and rounded once, so that two orderings of the same
    /// masses give the same total and identical sets normalise to identical masses.
    ///
    /// # Errors
    /// [`EmdError::NonFinite`], [`EmdError::BadMass`], as [`EmdSolver::emd`] reports them.
    pub fn of(s: &[Feature]) -> Result<Extent, EmdError> {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        let mut sorted = true;
        let mut last_t = f32::NEG_INFINITY;
        // Checks folded without branches, the errors decided after the pass: `x * 0` is (plus
        // or minus) 0 for a finite `x` and NaN for an infinity or NaN, so `poison` stays 0
        // exactly when every number is finite (a multiply-accumulate a number on an FPU).
        let mut poison = 0.0f32;
        let mut negative = false;
        for f in s {
            poison += f.p[0] * 0.0;
            poison += f.p[1] * 0.0;
            poison += f.p[2] * 0.0;
            poison += f.t * 0.0;
            poison += f.m * 0.0;
            negative |= f.m < 0.0;
            for c in 0..3 {
                lo[c] = if f.p[c] < lo[c] { f.p[c] } else { lo[c] };
                hi[c] = if f.p[c] > hi[c] { f.p[c] } else { hi[c] };
            }
            sorted &= f.t >= last_t;
            last_t = f.t;
        }
        if poison != 0.0 {
            return Err(EmdError::NonFinite);
        }
        let mass = mass_total(s);
        if negative || mass.is_nan() || mass <= 0.0 || mass.is_infinite() {
            return Err(EmdError::BadMass);
        }
        let (t0, t1) = match (s.first(), s.last()) {
            (Some(a), Some(b)) if sorted => (a.t, b.t),
            _ => s
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), f| {
                    (a.min(f.t), b.max(f.t))
                }),
        };
        Ok(Extent {
            len: s.len(),
            ends: Self::ends(s),
            mass,
            lo,
            hi,
            t0,
            t1,
            sorted,
        })
    }

    fn ends(s: &[Feature]) -> [[u32; 5]; 2] {
        let bits = |f: &Feature| {
            [
                f.p[0].to_bits(),
                f.p[1].to_bits(),
                f.p[2].to_bits(),
                f.t.to_bits(),
                f.m.to_bits(),
            ]
        };
        match (s.first(), s.last()) {
            (Some(a), Some(b)) => [bits(a), bits(b)],
            _ => [[0; 5]; 2],
        }
    }

    /// Whether this extent fits `s` (its length and end features).
    fn fits(&self, s: &[Feature]) -> bool {
        self.len == s.len() && self.ends == Self::ends(s)
    }

    /// `known` if it fits `s`, else `s`'s own.
    fn known_or_of(known: Option<&Extent>, s: &[Feature]) -> Result<Extent, EmdError> {
        match known {
            Some(e) if e.fits(s) => Ok(*e),
            _ => Extent::of(s),
        }
    }

    /// The bounding box of both sets (the mass and order are `self`'s).
    fn union(&self, o: &Extent) -> Extent {
        let mut u = *self;
        for c in 0..3 {
            u.lo[c] = crate::float::min(u.lo[c], o.lo[c]);
            u.hi[c] = crate::float::max(u.hi[c], o.hi[c]);
        }
        u.t0 = crate::float::min(u.t0, o.t0);
        u.t1 = crate::float::max(u.t1, o.t1);
        u
    }

    /// The largest channel span.
    fn space(&self) -> f32 {
        (0..3)
            .map(|c| self.hi[c] - self.lo[c])
            .fold(0.0f32, f32::max)
    }
}

/// The least weight of the time term, against the largest channel span, for the
/// northwest-corner start. On time-ordered sets the northwest corner was the faster start in
/// every measurement, and requiring the time term to be at least the span (1) cost speed:
/// `bench emd`'s feature-like problems at n = 32 took 21.2 µs with the northwest corner always,
/// 29.3 µs at 1; the CMU benchmark's EMD all pairs 0.40 s against 0.42 s. A small share keeps
/// the row minimum where time hardly counts (lambda 0); on unordered sets (`bench emd`'s uniform
/// problems) the northwest corner is twice as slow, so they keep it too.
const TIME_SHARE: f32 = 0.25;

/// A word of bits that [`shift_bits`] walks.
trait Bits: Copy {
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
fn shift_bits<B: Bits>(values: &mut [f32], mut bits: B, d: f32) {
    while !bits.is_zero() {
        if let Some(x) = values.get_mut(bits.lowest()) {
            *x += d;
        }
        bits = bits.clear_lowest();
    }
}

/// The index of the first smallest value.
#[inline]
fn argmin(values: impl Iterator<Item = f32>) -> usize {
    let (mut best, mut at) = (f32::INFINITY, 0);
    for (k, c) in values.enumerate() {
        if c < best {
            (best, at) = (c, k);
        }
    }
    at
}

/// Rows per pricing block: about 8 sqrt(n m) cells, measured best (against 2 and 4) on random problems of 8 to
/// 64 points (`morphmatch bench emd`).
fn block_rows(n: usize, m: usize) -> usize {
    let cells = 8.0 * crate::float::sqrtf((n * m) as f32);
    ((cells / m as f32) as usize).clamp(1, n)
}

/// The lanes of the pricing minimum and the multiple rows are padded to: four, an SSE or NEON
/// register of f32, where the target has vectors. Eight, which pads the CMU benchmark's rows of
/// about ten key points further, made `eval`'s EMD all pairs 4% slower (0.44 s against 0.425 s
/// in the same runs). One (no padding) on a scalar FPU such as the Cortex-M4F's, where padding
/// cells cost as much as real ones. The result is the same bits either way: a padding cell is
/// +inf and never prices, and minima and first-minimum columns do not depend on the lanes.
const LANES: usize = if cfg!(any(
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
fn row_min_reduced(row: &[f32], v: &[f32]) -> f32 {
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

/// Two points against two: one free flow `x = f_00`, the cost linear in it, so the optimum is at
/// an end of its feasible interval `[max(0, b_0 - a_1), min(a_0, b_0)]`.
fn two_by_two(a: &[Feature], b: &[Feature], sa: f32, sb: f32, g: &Ground) -> Result<f32, EmdError> {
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
fn one_to_many(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::wrap180;

    /// xorshift64*: a tiny deterministic generator for the tests of this module.
    struct Rng(u64);
    impl Rng {
        fn f32(&mut self) -> f32 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32) / (1u64 << 24) as f32
        }
        fn set(&mut self, n: usize) -> [Feature; 64] {
            let mut v = [Feature::default(); 64];
            let mut total = 0.0;
            for f in v.iter_mut().take(n) {
                *f = Feature::new(
                    [self.f32() * 100.0, self.f32() * 100.0, self.f32() * 100.0],
                    self.f32() * 100.0,
                    1.0 - self.f32(),
                );
                total += f.m;
            }
            v.iter_mut().take(n).for_each(|f| f.m /= total);
            v
        }
    }

    #[test]
    fn mass_total_is_the_rounded_f64_sum() {
        let mut r = Rng(0x9e37_79b9_7f4a_7c15);
        let f64_sum = |s: &[Feature]| s.iter().map(|f| f64::from(f.m)).sum::<f64>() as f32;
        for n in [1usize, 2, 7, 32, 64] {
            for _ in 0..500 {
                let mut v = r.set(n);
                // Normalised masses, raw ones, some zero, tiny, large and negative ones.
                match r.f32() {
                    x if x < 0.2 => v[..n].iter_mut().for_each(|f| f.m *= 1000.0 * r.f32()),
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
    #[ignore = "timing probe: cargo test --release -p morphmatch-core -- --ignored --nocapture"]
    fn timing_probe() {
        let mut rng = Rng(7);
        let g = Ground {
            lambda: 1.0,
            kind: JointKind::Linear,
        };
        let mut s = EmdSolver::<64>::new();
        let sizes: std::vec::Vec<usize> = match std::env::var("EMD_PROBE_SIZES") {
            Ok(v) => v.split(',').map(|x| x.parse().unwrap()).collect(),
            Err(_) => std::vec![2, 4, 8, 16, 32, 64],
        };
        for n in sizes {
            let mut times = std::vec::Vec::new();
            for _ in 0..200 {
                let a = rng.set(n);
                let b = rng.set(n);
                let reps = if std::env::var("EMD_PROBE_ONCE").is_ok() {
                    1
                } else {
                    (2000 / (n * n)).clamp(1, 200)
                };
                let t0 = std::time::Instant::now();
                for _ in 0..reps {
                    core::hint::black_box(
                        s.emd(core::hint::black_box(&a[..n]), &b[..n], &g).unwrap(),
                    );
                }
                times.push(t0.elapsed().as_secs_f64() * 1e6 / reps as f64);
            }
            times.sort_by(f64::total_cmp);
            std::println!("n={n} median {:.3} us", times[100]);
        }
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
                    let a = rng.set(n);
                    let b = rng.set(n - 1);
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
                let (a, b, c) = (rng.set(n), rng.set(n.max(3) - 2), rng.set(n));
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
        let mut bad = rng.set(4);
        bad[2].m = f32::NAN;
        let good = rng.set(4);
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
                let a = rng.set(n);
                let b = rng.set(n.max(2) - 1);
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
        let a = rng.set(20);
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
                let a = rng.set(n);
                let b = rng.set(n);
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
    fn wrap_fast_matches() {
        for i in -20_000..20_000 {
            let d = i as f32 * 0.377;
            assert!(
                (wrap_abs_fast(d).abs() - wrap180(d).abs()).abs() < 1e-3,
                "{d}"
            );
        }
    }

    #[test]
    fn two_by_two() {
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
    fn identical_uniform_is_zero() {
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
    fn errors() {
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
}
