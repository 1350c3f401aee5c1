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
//!   the flow is then close to the monotone one in time (the soft Sakoe-Chiba band), so this
//!   start leaves few pivots, with the same distances; otherwise the row-minimum rule (each row
//!   in turn ships to its cheapest open column), O((n + m) m), faster overall than Vogel's
//!   approximation, whose better start costs more than the pivots it saves, and than the
//!   northwest corner on random problems (`bench emd`; figures in docs/measurements.md);
//! - pricing is by blocks of rows (about 8 sqrt(n m) cells, round-robin): the most negative
//!   reduced cost `c_ij - u_i - v_j` of the block enters, the row minima computed in four lanes
//!   over rows padded to a multiple of four (padding costs +inf) where the target has vectors,
//!   one lane without padding on a scalar FPU;
//! - the basis is a spanning tree stored as parent pointers, with each node's subtree as a 64-bit
//!   set while the problem has at most 64 points in all; each pivot climbs the cycle of the
//!   entering cell to its apex (the first node above the row whose set holds the column),
//!   re-hangs the cut subtree, and shifts the potentials of that subtree by the entering reduced
//!   cost, a bit scan with no tree walk (a walk's unpredictable branches cost a third of the
//!   solver's time);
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
//! on a 64-bit host; no allocation, and the work of a call depends on n and m, not on N. A pivot
//! costs O(block + n + m); the number of pivots and the time per call are measured by
//! `morphmatch bench emd`. Nothing
//! panics: every input is validated, and a tree walk that meets an inconsistency returns
//! [`EmdError::Numerical`](crate::error::EmdError::Numerical).
//!
//! # Layout
//!
//! - `ground`: the ground distance (eq. 3) and the branchless angle wrap.
//! - `extent`: a set's validated summary (mass, bounding box, time order).
//! - `solver`: the solver's state, [`EmdSolver::emd`] and [`EmdSolver::resume`].
//! - `start`: validation, the cost matrix and the starting bases.
//! - `pivot`: pricing, the pivot and the potentials.
//! - `closed`: one point against many, two against two.
//!
//! [`JointKind::Angle`]: crate::motion::JointKind::Angle
//! [`EmdError::IterationLimit`]: crate::error::EmdError::IterationLimit

// Index loops over parallel per-row and per-column arrays read more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

mod closed;
mod extent;
mod ground;
mod pivot;
mod solver;
mod start;
#[cfg(test)]
mod tests;

pub use extent::Extent;
pub(crate) use ground::NO_WRAP;
pub use ground::{ground_distance, Ground, DEFAULT_LAMBDA};
pub use solver::{EmdSolver, SolveStats};
