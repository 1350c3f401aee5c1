//! The motion distance (paper eq. 1): the weighted sum over joints of the EMD between their
//! feature sets, with centroid lower bounds and early abandoning.
//!
//! `D(A, B) = sum_j W_j · EMD_j(A_j, B_j)`. Given a bound (the current k-th best in a search, or a
//! template's threshold), [`motion_distance`] first sums the joints' lower bounds and, while
//! computing the exact EMDs joint by joint, keeps `exact so far + lower bounds of the rest`; as
//! soon as that exceeds the bound it stops and says so ([`Distance::Abandoned`]) instead of
//! computing the rest. A result at or under the bound is always computed in full, so abandoning
//! never changes an answer that matters.
//!
//! ## The lower bounds
//!
//! - [`JointKind::Linear`]: the distance between the two sets' mass-weighted centroids in the
//!   ground distance's space `(x, y, z, lambda·t)`. The ground distance is a Euclidean norm, so by
//!   Jensen's inequality the centroid distance is at most any flow's cost (Rubner et al.).
//! - [`JointKind::Angle`]: plain centroids are *not* a bound under circular differences (two
//!   sets at +179 and -179 degrees have EMD 2 and centroids 358 apart). Each angle channel is
//!   embedded on a circle of radius `R = 180/π` degrees, `θ -> (R cos θ, R sin θ)`: the chord
//!   `2R sin(|Δ|/2)` never exceeds the arc `|Δ|` (the circular difference in degrees), so the
//!   embedded distance is a Euclidean distance below the ground distance, and the centroid bound
//!   in the embedding (7-D: 3 circles and time) is a lower bound of the EMD. That costs a sine
//!   and a cosine per channel and point, so a pair of sets that cannot be half a turn apart
//!   (their plain means differ by less than 179 degrees less both spreads, on every channel:
//!   then every circular difference between their points is the plain one) is bounded by its
//!   plain centroids, as linear channels are ([`Centroid::bound`]); only the other pairs go on
//!   circles ([`Centroid::with_circle`]). On the Cortex-M example this took the mean frame
//!   from 58,576 to 54,627 instructions, with the same events.
//!
//! Nothing here allocates or panics; the cost is one EMD per joint at most, plus O(n) per joint
//! for the bounds (computed twice: once for the total, once as the joints are done, so that no
//! per-joint storage is needed).

use crate::emd::{EmdSolver, Extent, Ground, NO_WRAP};
use crate::error::DistanceError;
use crate::motion::{Feature, JointKind};

/// The ground distance parameters of one joint.
pub type JointMetric = Ground;

/// The outcome of a motion distance with an abandoning bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distance {
    /// The distance, computed in full.
    Exact(f32),
    /// The computation stopped: the distance is certainly above the bound.
    Abandoned {
        /// A proven lower bound of the distance, greater than the bound.
        lower_bound: f32,
    },
}

impl Distance {
    /// The exact distance, if it was computed.
    pub fn exact(self) -> Option<f32> {
        match self {
            Distance::Exact(d) => Some(d),
            Distance::Abandoned { .. } => None,
        }
    }

    /// The exact distance, or the lower bound that exceeded the bound.
    pub fn at_least(self) -> f32 {
        match self {
            Distance::Exact(d) => d,
            Distance::Abandoned { lower_bound } => lower_bound,
        }
    }
}

/// Radius of the circle that embeds an angle in degrees so that arc length equals degrees.
const R: f32 = 180.0 / core::f32::consts::PI;

/// Largest error of [`sincos_deg`]'s sine or cosine (Taylor remainders at half angle, doubled,
/// plus f32 rounding; the unit test checks it against libm over the whole range).
const SINCOS_ERR: f32 = 2e-6;

/// How far an approximate centroid may sit from the exact embedding's: three circles of radius R,
/// each point within `2 SINCOS_ERR R` (sine and cosine), plus f32 rounding of the mass-weighted
/// sums (1e-3 degrees, generous).
const SINCOS_MARGIN: f32 = 1.733 * 2.0 * SINCOS_ERR * R + 1e-3;

/// 1.5 · 2^23: adding and subtracting it rounds an f32 below 2^22 to an integer.
const ROUND_MAGIC: f32 = 12_582_912.0;

/// Sine and cosine of an angle in degrees, by polynomials: reduce to [-180, 180], halve, Taylor
/// series to the 11th (sine) and 10th (cosine) power on [-π/2, π/2], then double the angle. About
/// five times cheaper than libm's `sincosf`, which is the cost of the angle centroid bound.
#[inline]
fn sincos_deg(x: f32) -> (f32, f32) {
    let turns = (x * (1.0 / 360.0) + ROUND_MAGIC) - ROUND_MAGIC;
    let d = x - 360.0 * turns;
    if !(-180.5..=180.5).contains(&d) {
        // Magnitudes beyond 1.5e9 degrees (or NaN): the exact routine.
        return libm::sincosf(x.to_radians());
    }
    let h = d * (core::f32::consts::PI / 360.0);
    let h2 = h * h;
    // Horner's rule on Taylor coefficients, multiplications only (f32 division is slow and
    // is not turned into a multiplication without fast-math).
    let s = h
        * (1.0
            + h2 * (-1.0 / 6.0
                + h2 * (1.0 / 120.0
                    + h2 * (-1.0 / 5040.0 + h2 * (1.0 / 362_880.0 - h2 * (1.0 / 39_916_800.0))))));
    let c = 1.0
        + h2 * (-0.5
            + h2 * (1.0 / 24.0
                + h2 * (-1.0 / 720.0 + h2 * (1.0 / 40_320.0 - h2 * (1.0 / 3_628_800.0)))));
    (2.0 * s * c, 1.0 - 2.0 * s * s)
}

/// The mass-weighted centroid of one joint's feature set in the space where its lower bound is
/// a Euclidean distance (see the [module docs](self)). Compute it once per set and reuse it.
///
/// Every centroid holds the plain mean of (x, y, z, lambda·t) and, for angles, the spread (the
/// largest distance of a point's channel from the mean's), which cost no sine or cosine: against
/// another angle set whose every point is less than half a turn from its every point (as the
/// means and spreads show), the circular differences are the plain ones, the ground distance is
/// Euclidean and the plain centroids bound the EMD as linear ones do. A pair that may be half a
/// turn apart needs both sets on circles as well ([`Centroid::with_circle`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Centroid {
    mean: [f32; 4],
    /// Angles: the spread (NaN from non-finite channels: no plain bound).
    spread: f32,
    /// Angles on circles: (R cos x, R sin x, ..., lambda·t), once `circle_ready`.
    circle: [f32; 7],
    angle: bool,
    circle_ready: bool,
}

impl Centroid {
    /// The plain centroid of `set` under `g` (for angles without the circles). Masses are
    /// normalised; a set with no positive finite total mass gives the origin.
    pub fn of(set: &[Feature], g: &Ground) -> Centroid {
        let mut c = Centroid {
            angle: g.kind == JointKind::Angle,
            ..Centroid::default()
        };
        let mut total = 0.0f32;
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for f in set {
            let m = f.m;
            total += m;
            c.mean[0] += m * f.p[0];
            c.mean[1] += m * f.p[1];
            c.mean[2] += m * f.p[2];
            c.mean[3] += m * g.lambda * f.t;
            for k in 0..3 {
                lo[k] = if f.p[k] < lo[k] { f.p[k] } else { lo[k] };
                hi[k] = if f.p[k] > hi[k] { f.p[k] } else { hi[k] };
            }
        }
        if !(total > 0.0 && total.is_finite()) {
            c.mean = [0.0; 4];
            return c;
        }
        c.mean.iter_mut().for_each(|v| *v /= total);
        if c.angle {
            // The largest `|x - mean|` of the set's channels. A rounded difference is monotone
            // in `x`, so the largest sits at a channel's least or greatest value: the same
            // number as a pass over every point. A point that is not finite makes the mean NaN
            // or infinite, and so the spread.
            for k in 0..3 {
                for x in [lo[k], hi[k]] {
                    let d = (x - c.mean[k]).abs();
                    c.spread = if d > c.spread || d.is_nan() {
                        d
                    } else {
                        c.spread
                    };
                }
            }
        }
        c
    }

    /// The centroid of `set` with, for angles, its circles too.
    pub fn with_circle(set: &[Feature], g: &Ground) -> Centroid {
        let mut c = Centroid::of(set, g);
        c.add_circle(set, g);
        c
    }

    /// Add the circles of `set` (the set this centroid is of) to an angle centroid, unless they
    /// are there.
    pub fn add_circle(&mut self, set: &[Feature], g: &Ground) {
        if !self.angle || self.circle_ready {
            return;
        }
        let mut c = [0.0f32; 7];
        let mut total = 0.0f32;
        for f in set {
            let m = f.m;
            total += m;
            for k in 0..3 {
                let (s, co) = sincos_deg(f.p[k]);
                c[2 * k] += m * R * co;
                c[2 * k + 1] += m * R * s;
            }
            c[6] += m * g.lambda * f.t;
        }
        if total > 0.0 && total.is_finite() {
            c.iter_mut().for_each(|v| *v /= total);
        } else {
            c = [0.0; 7];
        }
        self.circle = c;
        self.circle_ready = true;
    }

    /// Whether no channel difference of the two sets can wrap (always for linear sets), as
    /// their means and spreads show: then the plain means bound the EMD.
    fn plain_with(&self, other: &Centroid) -> bool {
        !self.angle || {
            let reach = self.spread + other.spread;
            (0..3).all(|k| (self.mean[k] - other.mean[k]).abs() + reach < NO_WRAP)
        }
    }

    /// The lower bound between two centroids under the same ground: by the plain means where no
    /// difference of the pair can wrap (always for linear sets), else on circles; `None` when
    /// that needs circles one of them has not got ([`Centroid::add_circle`]). NaN from
    /// non-finite input gives 0, which is always a valid bound.
    pub fn bound(&self, other: &Centroid) -> Option<f32> {
        let plain = self.plain_with(other);
        if plain {
            return Some(euclidean(&self.mean, &other.mean, 0.0));
        }
        if !(self.circle_ready && other.circle_ready) {
            return None;
        }
        // The embedding's sine and cosine are polynomials within SINCOS_ERR of the true values
        // (and f32 sums carry rounding): each angle centroid sits within SINCOS_MARGIN of the
        // exact embedding's, so shrinking by both slacks keeps the bound valid.
        Some(euclidean(&self.circle, &other.circle, 2.0 * SINCOS_MARGIN))
    }

    /// A bound at least [`Centroid::bound`] once a bound `time` on the time part is known (such
    /// as [`time_bound`]): `sqrt(c² + time²)`, `c` the centroids' distance on the channels
    /// alone. Every flow `f` of the EMD pays `f |(dp, lambda dt)|`, and the norm of a sum is at
    /// most the sum of the norms (Minkowski), so the EMD is at least the norm of
    /// `(sum f |dp|, sum f lambda |dt|)`; the first is at least the centroids' distance on the
    /// channels (on circles for a pair that may wrap, whose chords are shorter than the arcs),
    /// the second at least `time` (the 1-D transport of the time marginals is the cheapest of
    /// all flows). `None` when circles are needed and missing, as for [`Centroid::bound`].
    pub fn bound_with_time(&self, other: &Centroid, time: f32) -> Option<f32> {
        let plain = self.plain_with(other);
        let space = if plain {
            euclidean(&self.mean[..3], &other.mean[..3], 0.0)
        } else if self.circle_ready && other.circle_ready {
            euclidean(&self.circle[..6], &other.circle[..6], 2.0 * SINCOS_MARGIN)
        } else {
            return None;
        };
        let time = if time.is_finite() { time } else { 0.0 };
        // The two parts each carry their rounding; a relative margin covers the norm's.
        let v = crate::float::sqrtf(space * space + time * time) * (1.0 - 1e-5);
        Some(if v.is_finite() { v } else { 0.0 })
    }
}

/// `|a - b|`, less `slack`, at least 0 (0 when not finite).
fn euclidean(a: &[f32], b: &[f32], slack: f32) -> f32 {
    let mut s = 0.0f32;
    for (x, y) in a.iter().zip(b) {
        let d = x - y;
        s += d * d;
    }
    let d = crate::float::sqrtf(s) - slack;
    if d.is_finite() {
        crate::float::max(d, 0.0)
    } else {
        0.0
    }
}

/// A lower bound of the EMD from time alone: `lambda` times the 1-D Wasserstein distance between
/// the two sets' time marginals (the ground distance is at least `lambda |dt|`, so every flow
/// costs at least that much). Sets are sorted by `t`, as features are (unsorted sets give a
/// number that is no bound); O(n + m). Non-finite or massless input gives 0, always valid.
pub fn time_bound(a: &[Feature], b: &[Feature], lambda: f32) -> f32 {
    let total = |s: &[Feature]| s.iter().map(|f| f.m).sum::<f32>();
    let (ta, tb) = (total(a), total(b));
    if !(ta > 0.0 && tb > 0.0 && ta.is_finite() && tb.is_finite() && lambda.is_finite()) {
        return 0.0;
    }
    let (ia, ib) = (1.0 / ta, 1.0 / tb);
    // Merge the two time lists, one point at a time: between consecutive times the cumulative
    // masses differ by `diff`. Points at equal times close an interval of length 0. A time
    // that is not finite makes the area NaN or infinite (every point's time enters it), so 0.
    let (mut i, mut j) = (0, 0);
    let mut diff = 0.0f32;
    let mut t = crate::float::min(a[0].t, b[0].t);
    let mut area = 0.0f32;
    while let (Some(x), Some(y)) = (a.get(i), b.get(j)) {
        let (next, dm) = if x.t <= y.t {
            i += 1;
            (x.t, x.m * ia)
        } else {
            j += 1;
            (y.t, -(y.m * ib))
        };
        area += diff.abs() * (next - t);
        t = next;
        diff += dm;
    }
    // One list is done: the other's points close the rest.
    for (f, w) in a[i..]
        .iter()
        .map(|f| (f, ia))
        .chain(b[j..].iter().map(|f| (f, -ib)))
    {
        area += diff.abs() * (f.t - t);
        t = f.t;
        diff += f.m * w;
    }
    let v = lambda * area * (1.0 - 1e-5);
    if v.is_finite() && v > 0.0 {
        v
    } else {
        0.0
    }
}

/// The centroid lower bound of `EMD(a, b)` under `g`; see the [module docs](self).
///
/// ```
/// use morphmatch_core::{distance::centroid_bound, Feature, Ground, JointKind};
/// let a = [Feature::new([179.0, 0.0, 0.0], 0.0, 1.0)];
/// let b = [Feature::new([-179.0, 0.0, 0.0], 0.0, 1.0)];
/// let g = Ground { lambda: 128.0, kind: JointKind::Angle };
/// let lb = centroid_bound(&a, &b, &g);
/// assert!(lb <= 2.0 && lb > 1.99);
/// ```
pub fn centroid_bound(a: &[Feature], b: &[Feature], g: &Ground) -> f32 {
    let (ca, cb) = (Centroid::of(a, g), Centroid::of(b, g));
    ca.bound(&cb).unwrap_or_else(|| {
        let (ca, cb) = (Centroid::with_circle(a, g), Centroid::with_circle(b, g));
        ca.bound(&cb).unwrap_or(0.0)
    })
}

/// The motion distance `sum_j weights[j] · EMD_j(a[j], b[j])` (paper eq. 1), abandoned as soon as
/// it provably exceeds `bound` (pass `f32::INFINITY` for the exact distance always). A distance
/// at or under the bound always comes back [`Distance::Exact`], bit for bit the value computed
/// without a bound; once every joint is computed the result is exact even above the bound.
///
/// # Errors
/// [`DistanceError::NoJoints`], [`DistanceError::JointCountMismatch`] (`a`, `b`, `weights` and
/// `grounds` must have one entry per joint), [`DistanceError::BadWeight`] (negative, NaN or
/// infinite), [`DistanceError::BadBound`] (NaN), and [`DistanceError::Emd`] for a joint whose
/// EMD fails (empty, non-finite, capacity, ...).
///
/// ```
/// use morphmatch_core::{distance::{motion_distance, Distance}, EmdSolver, Feature, Ground};
/// let still = [Feature::new([0.0; 3], 0.0, 0.5), Feature::new([0.0; 3], 1.0, 0.5)];
/// let moved = [Feature::new([30.0, 40.0, 0.0], 0.0, 0.5), Feature::new([30.0, 40.0, 0.0], 1.0, 0.5)];
/// let (a, b): ([&[Feature]; 2], [&[Feature]; 2]) = ([&still, &still], [&still, &moved]);
/// let mut solver = EmdSolver::<8>::new();
/// let g = [Ground::default(); 2];
/// let d = motion_distance(&mut solver, &a, &b, &[1.0, 0.5], &g, f32::INFINITY).unwrap();
/// assert!((d.exact().unwrap() - 25.0).abs() < 1e-3);
/// let d = motion_distance(&mut solver, &a, &b, &[1.0, 0.5], &g, 10.0).unwrap();
/// assert!(matches!(d, Distance::Abandoned { lower_bound } if lower_bound > 10.0));
/// ```
pub fn motion_distance<const N: usize>(
    solver: &mut EmdSolver<N>,
    a: &[&[Feature]],
    b: &[&[Feature]],
    weights: &[f32],
    grounds: &[Ground],
    bound: f32,
) -> Result<Distance, DistanceError> {
    motion_distance_known(solver, a, &[], b, &[], weights, grounds, bound)
}

/// [`motion_distance`] with each set's [`Extent`] known (`ea[k]` of `a[k]`, `eb[k]` of `b[k]`;
/// joints past a slice's end are computed, and an extent that does not fit its set is
/// recomputed): the same result, bit for bit, without a pass over every set per call. For a caller that compares the same sets many times (every pair
/// of a database: `morphmatch eval`).
///
/// # Errors
/// As [`motion_distance`].
#[allow(clippy::too_many_arguments)]
pub fn motion_distance_known<const N: usize>(
    solver: &mut EmdSolver<N>,
    a: &[&[Feature]],
    ea: &[Extent],
    b: &[&[Feature]],
    eb: &[Extent],
    weights: &[f32],
    grounds: &[Ground],
    bound: f32,
) -> Result<Distance, DistanceError> {
    distance_with(
        solver,
        a,
        b,
        weights,
        grounds,
        bound,
        |k| centroid_bound(a[k], b[k], &grounds[k]),
        (ea, eb),
    )
}

/// [`motion_distance`] with the per-joint lower bounds given: `lower[k]` must be at most joint
/// k's EMD (unweighted), as [`Centroid::bound`] of the two sets' centroids is. A caller that
/// keeps centroids (the streaming matcher: a window's are shared by every template, a
/// template's are computed once) saves computing them twice per call. A NaN bound counts as 0.
/// The result is [`motion_distance`]'s when the bounds are its own.
///
/// # Errors
/// As [`motion_distance`]; [`DistanceError::JointCountMismatch`] also when `lower` has another
/// length.
pub fn motion_distance_with_bounds<const N: usize>(
    solver: &mut EmdSolver<N>,
    a: &[&[Feature]],
    b: &[&[Feature]],
    weights: &[f32],
    grounds: &[Ground],
    bound: f32,
    lower: &[f32],
) -> Result<Distance, DistanceError> {
    if lower.len() != a.len() {
        return Err(DistanceError::JointCountMismatch);
    }
    distance_with(
        solver,
        a,
        b,
        weights,
        grounds,
        bound,
        given_bounds(lower),
        (&[], &[]),
    )
}

/// Joint k's lower bound from per-joint bounds given by the caller: `lower[k]`, NaN counted as 0
/// (always valid).
pub(crate) fn given_bounds(lower: &[f32]) -> impl Fn(usize) -> f32 + '_ {
    move |k| {
        let l = lower[k];
        if l.is_nan() {
            0.0
        } else {
            l
        }
    }
}

/// The motion distance with `joint_bound(k)` as joint k's (unweighted) lower bound and the sets'
/// extents as far as `known` gives them.
#[allow(clippy::too_many_arguments)]
fn distance_with<const N: usize>(
    solver: &mut EmdSolver<N>,
    a: &[&[Feature]],
    b: &[&[Feature]],
    weights: &[f32],
    grounds: &[Ground],
    bound: f32,
    joint_bound: impl Fn(usize) -> f32,
    known: (&[Extent], &[Extent]),
) -> Result<Distance, DistanceError> {
    let mut sum = match JointSum::start(a, b, weights, grounds, bound, &joint_bound)? {
        Ok(sum) => sum,
        Err(done) => return Ok(done),
    };
    let mut budget = u32::MAX;
    loop {
        if let Some(d) = sum.step_inner(
            solver,
            a,
            b,
            weights,
            grounds,
            &joint_bound,
            &mut budget,
            known,
        )? {
            return Ok(d);
        }
    }
}

/// The motion distance's joint sum in steps of bounded work, so that a caller with a deadline
/// (the streaming matcher's [`budget`](crate::matcher::MatcherConfig::budget)) can spread one
/// distance over several calls, down to the pivots of one joint's EMD
/// ([`EmdSolver::start`], [`EmdSolver::resume`]). [`motion_distance`] is `start` followed by
/// `step` until it gives the result; the arithmetic is the same whatever the steps, so the
/// result is bit-identical. Between calls the sets, weights, grounds and bounds must stay as
/// they were, and the solver must not be used for anything else (it holds the joint under
/// way).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSum {
    /// The next joint to compute.
    next: usize,
    /// The weighted EMDs of the joints done.
    exact: f32,
    /// The weighted lower bounds of the joints not done (0 without abandoning).
    rest: f32,
    bound: f32,
    /// Whether joint `next`'s EMD is under way in the solver.
    running: bool,
}

impl JointSum {
    /// Check the inputs and the summed lower bounds: `Err(distance)` when the bounds alone
    /// abandon, else the sum to step. `joint_bound(k)` is joint k's unweighted lower bound.
    ///
    /// # Errors
    /// As [`motion_distance`].
    pub fn start(
        a: &[&[Feature]],
        b: &[&[Feature]],
        weights: &[f32],
        grounds: &[Ground],
        bound: f32,
        joint_bound: &impl Fn(usize) -> f32,
    ) -> Result<Result<JointSum, Distance>, DistanceError> {
        let j = a.len();
        if j == 0 {
            return Err(DistanceError::NoJoints);
        }
        if b.len() != j || weights.len() != j || grounds.len() != j {
            return Err(DistanceError::JointCountMismatch);
        }
        if let Some(joint) = weights.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err(DistanceError::BadWeight { joint });
        }
        if bound.is_nan() {
            return Err(DistanceError::BadBound);
        }
        // Lower bounds of the joints not computed yet.
        let mut rest = 0.0f32;
        if bound < f32::INFINITY {
            rest = (0..j).map(|k| weights[k] * joint_bound(k)).sum();
            if rest > bound + 1e-5 * (rest.abs() + bound.abs()) {
                return Ok(Err(Distance::Abandoned { lower_bound: rest }));
            }
        }
        Ok(Ok(JointSum {
            next: 0,
            exact: 0.0,
            rest,
            bound,
            running: false,
        }))
    }

    /// Compute joints' EMDs (joints of weight 0 are passed over) until the distance is
    /// finished or abandoned (`Some`), or `budget`, in EMD work ([`EmdSolver::work`]: cells of
    /// the cost matrix visited), runs out (`None`: call again). The work done is taken off
    /// `budget`; a call always makes progress, even on an empty budget.
    ///
    /// # Errors
    /// [`DistanceError::Emd`] from a joint's EMD; [`DistanceError::JointCountMismatch`] if
    /// the sets changed length since [`JointSum::start`].
    #[allow(clippy::too_many_arguments)]
    pub fn step<const N: usize>(
        &mut self,
        solver: &mut EmdSolver<N>,
        a: &[&[Feature]],
        b: &[&[Feature]],
        weights: &[f32],
        grounds: &[Ground],
        joint_bound: &impl Fn(usize) -> f32,
        budget: &mut u32,
    ) -> Result<Option<Distance>, DistanceError> {
        self.step_inner(
            solver,
            a,
            b,
            weights,
            grounds,
            joint_bound,
            budget,
            (&[], &[]),
        )
    }

    /// [`JointSum::step`] with the sets' extents as far as `known` gives them.
    #[allow(clippy::too_many_arguments)]
    fn step_inner<const N: usize>(
        &mut self,
        solver: &mut EmdSolver<N>,
        a: &[&[Feature]],
        b: &[&[Feature]],
        weights: &[f32],
        grounds: &[Ground],
        joint_bound: &impl Fn(usize) -> f32,
        budget: &mut u32,
        known: (&[Extent], &[Extent]),
    ) -> Result<Option<Distance>, DistanceError> {
        let j = a.len();
        if b.len() != j || weights.len() != j || grounds.len() != j {
            return Err(DistanceError::JointCountMismatch);
        }
        loop {
            let e = if self.running {
                let k = self.next;
                let before = solver.work();
                let done = solver.resume((*budget).max(1));
                *budget = budget.saturating_sub(solver.work().saturating_sub(before));
                match done.map_err(|error| DistanceError::Emd { joint: k, error })? {
                    Some(e) => {
                        self.running = false;
                        e
                    }
                    None => return Ok(None),
                }
            } else {
                while self.next < j && weights[self.next] == 0.0 {
                    self.next += 1;
                }
                let k = self.next;
                if k == j {
                    // Computed in full: exact, even if above the bound.
                    return Ok(Some(Distance::Exact(self.exact)));
                }
                let (ea, eb) = (known.0.get(k), known.1.get(k));
                let started = solver
                    .start_known(a[k], ea, b[k], eb, &grounds[k])
                    .map_err(|error| DistanceError::Emd { joint: k, error })?;
                *budget = budget.saturating_sub(solver.work());
                match started {
                    Some(e) => e,
                    None => {
                        self.running = true;
                        if *budget == 0 {
                            return Ok(None);
                        }
                        continue;
                    }
                }
            };
            let k = self.next;
            self.next += 1;
            self.exact += weights[k] * e;
            if self.bound < f32::INFINITY && k + 1 < j {
                // The bound of a finished joint is replaced by its exact value. `rest` is a
                // running difference, so it carries rounding: abandon only past a relative
                // margin of 1e-5, so that a distance at the bound is never abandoned by noise.
                self.rest = (self.rest - weights[k] * joint_bound(k)).max(0.0);
                let partial = self.exact + self.rest;
                if partial > self.bound + 1e-5 * (partial.abs() + self.bound.abs()) {
                    return Ok(Some(Distance::Abandoned {
                        lower_bound: partial,
                    }));
                }
            }
            if self.next == j {
                return Ok(Some(Distance::Exact(self.exact)));
            }
            if *budget == 0 {
                return Ok(None);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_rng::Rng;

    /// A stream of numbers in [0, 1) from `seed`.
    fn uniform(seed: u64) -> impl FnMut() -> f32 {
        let mut rng = Rng(seed);
        move || rng.f()
    }

    fn set(x: f32) -> [Feature; 2] {
        [
            Feature::new([x, 0.0, 0.0], 0.0, 0.5),
            Feature::new([x, 0.0, 0.0], 1.0, 0.5),
        ]
    }

    #[test]
    fn sincos_deg_is_within_its_error() {
        let mut worst = 0.0f32;
        for i in -200_000..200_000 {
            let x = i as f32 * 0.0123;
            let (s, c) = sincos_deg(x);
            let (es, ec) = libm::sincos(f64::from(x).to_radians());
            worst = worst
                .max((f64::from(s) - es).abs() as f32)
                .max((f64::from(c) - ec).abs() as f32);
        }
        assert!(worst <= SINCOS_ERR, "worst error {worst}");
        let (s, c) = sincos_deg(1e12);
        assert!(s.is_finite() && c.is_finite());
    }

    #[test]
    fn the_spread_from_the_extremes_is_the_largest_deviation_of_every_point() {
        let g = Ground {
            lambda: 64.0,
            kind: JointKind::Angle,
        };
        let mut rnd = uniform(0x853c_49e6_748f_ea9b);
        for round in 0..2000 {
            let n = 1 + round % 40;
            let scale = [1.0f32, 90.0, 400.0, 20_000.0][round % 4];
            let set: Vec<Feature> = (0..n)
                .map(|i| {
                    let p = [0, 1, 2].map(|_| (rnd() - 0.5) * scale);
                    Feature::new(p, i as f32 / n as f32, 0.01 + rnd())
                })
                .collect();
            let c = Centroid::of(&set, &g);
            let every = set
                .iter()
                .flat_map(|f| (0..3).map(move |k| (f.p[k] - c.mean[k]).abs()))
                .fold(0.0f32, f32::max);
            assert_eq!(c.spread.to_bits(), every.to_bits(), "{set:?}");
        }
        let mut bad = [Feature::new([1.0, 2.0, 3.0], 0.0, 1.0); 3];
        bad[1].p[2] = f32::NAN;
        assert!(Centroid::of(&bad, &g).spread.is_nan());
    }

    #[test]
    fn circular_bound_is_valid_across_180() {
        let g = Ground {
            lambda: 128.0,
            kind: JointKind::Angle,
        };
        let (a, b) = (set(179.0), set(-179.0));
        let mut s = EmdSolver::<4>::new();
        let e = s.emd(&a, &b, &g).unwrap();
        assert!((e - 2.0).abs() < 1e-3);
        assert!(centroid_bound(&a, &b, &g) <= e + 1e-4);
        // The plain centroid bound would claim 358.
        let lin = Ground {
            lambda: 128.0,
            kind: JointKind::Linear,
        };
        assert!(centroid_bound(&a, &b, &lin) > 300.0);
    }

    #[test]
    fn plain_angle_bound_is_valid_and_only_where_no_difference_wraps() {
        let g = Ground {
            lambda: 128.0,
            kind: JointKind::Angle,
        };
        let mut solver = EmdSolver::<16>::new();
        let mut rnd = uniform(0x2545_f491_4f6c_dd1d);
        let (mut plain, mut circle) = (0, 0);
        for trial in 0..400 {
            // Centres anywhere (unwrapped angles stray past a turn), spreads up to 100 degrees.
            let ca = 720.0 * (rnd() - 0.5);
            let cb = if trial % 2 == 0 {
                ca + 60.0 * (rnd() - 0.5)
            } else {
                720.0 * (rnd() - 0.5)
            };
            let mut sets = [[Feature::default(); 6]; 2];
            for (f, centre) in sets.iter_mut().zip([ca, cb]) {
                let spread = 100.0 * rnd();
                for (i, x) in f.iter_mut().enumerate() {
                    let p = [0, 1, 2].map(|_| centre + spread * (rnd() - 0.5));
                    *x = Feature::new(p, i as f32 / 5.0, 0.0);
                }
                crate::simplify::assign_masses(f);
            }
            let [a, b] = sets;
            let e = solver.emd(&a, &b, &g).unwrap();
            let lb = centroid_bound(&a, &b, &g);
            assert!(
                lb <= e * (1.0 + 1e-5) + 1e-3,
                "trial {trial}: bound {lb} over EMD {e}"
            );
            match Centroid::of(&a, &g).bound(&Centroid::of(&b, &g)) {
                Some(d) => {
                    plain += 1;
                    assert_eq!(d, lb);
                    // No channel difference of the pair wraps.
                    for (p, q) in a.iter().flat_map(|p| b.iter().map(move |q| (p, q))) {
                        assert!((0..3).all(|k| (p.p[k] - q.p[k]).abs() < 180.0));
                    }
                }
                None => circle += 1,
            }
        }
        // Both paths are exercised.
        assert!(
            plain > 100 && circle > 100,
            "plain {plain}, circle {circle}"
        );
        // Across +-180 the plain means are 358 apart: no plain bound, the circles give one.
        let g1 = Ground {
            lambda: 128.0,
            kind: JointKind::Angle,
        };
        let (a, b) = (set(179.0), set(-179.0));
        assert_eq!(Centroid::of(&a, &g1).bound(&Centroid::of(&b, &g1)), None);
        let (ca, cb) = (
            Centroid::with_circle(&a, &g1),
            Centroid::with_circle(&b, &g1),
        );
        assert!(ca.bound(&cb).unwrap() <= 2.0);
        // Circles on one side only are not enough.
        assert_eq!(ca.bound(&Centroid::of(&b, &g1)), None);
    }

    #[test]
    fn abandon_keeps_results_under_the_bound() {
        let mut s = EmdSolver::<4>::new();
        let (p, q) = (set(0.0), set(10.0));
        let a: [&[Feature]; 3] = [&p, &p, &p];
        let b: [&[Feature]; 3] = [&q, &p, &q];
        let g = [Ground {
            lambda: 1.0,
            kind: JointKind::Linear,
        }; 3];
        let w = [1.0, 1.0, 2.0];
        let full = motion_distance(&mut s, &a, &b, &w, &g, f32::INFINITY).unwrap();
        assert_eq!(full, Distance::Exact(30.0));
        assert_eq!(
            motion_distance(&mut s, &a, &b, &w, &g, 30.0).unwrap(),
            Distance::Exact(30.0)
        );
        let cut = motion_distance(&mut s, &a, &b, &w, &g, 9.0).unwrap();
        assert!(matches!(cut, Distance::Abandoned { lower_bound } if lower_bound > 9.0));
        // Here the centroid bounds are tight: the sum of bounds alone (30) decides.
        let cut = motion_distance(&mut s, &a, &b, &w, &g, 29.0).unwrap();
        assert_eq!(cut, Distance::Abandoned { lower_bound: 30.0 });
    }

    #[test]
    fn known_extents_change_nothing() {
        let mut s = EmdSolver::<8>::new();
        let sets: [[Feature; 5]; 3] = core::array::from_fn(|k| {
            core::array::from_fn(|i| {
                let x = (i * 7 + k * 3) as f32 % 5.0;
                Feature::new([x, -x, 0.5 * x], i as f32 / 4.0, 0.2)
            })
        });
        let a: [&[Feature]; 3] = [&sets[0], &sets[1], &sets[2]];
        let b: [&[Feature]; 3] = [&sets[2], &sets[0], &sets[1][..4]];
        let ea = a.map(|f| Extent::of(f).unwrap());
        let eb = b.map(|f| Extent::of(f).unwrap());
        let g = [Ground::default(); 3];
        let w = [1.0, 0.5, 2.0];
        // b's last set has another mass: the core's mismatch error either way.
        let want = motion_distance(&mut s, &a, &b, &w, &g, f32::INFINITY);
        let got = motion_distance_known(&mut s, &a, &ea, &b, &eb, &w, &g, f32::INFINITY);
        assert_eq!(got, want);
        let b: [&[Feature]; 3] = [&sets[2], &sets[0], &sets[1]];
        let eb = b.map(|f| Extent::of(f).unwrap());
        for bound in [f32::INFINITY, 1.0] {
            let want = motion_distance(&mut s, &a, &b, &w, &g, bound).unwrap();
            let got = motion_distance_known(&mut s, &a, &ea, &b, &eb, &w, &g, bound).unwrap();
            assert_eq!(got, want);
            // Too few extents leave the rest computed; swapped ones do not fit and are redone.
            let got = motion_distance_known(&mut s, &a, &ea[..1], &b, &ea, &w, &g, bound).unwrap();
            assert_eq!(got, want);
        }
    }

    #[test]
    fn bad_inputs_give_their_errors() {
        let mut s = EmdSolver::<4>::new();
        let p = set(0.0);
        let a: [&[Feature]; 1] = [&p];
        let g = [Ground::default()];
        assert_eq!(
            motion_distance(&mut s, &[], &[], &[], &[], 1.0),
            Err(DistanceError::NoJoints)
        );
        assert_eq!(
            motion_distance(&mut s, &a, &a, &[1.0, 1.0], &g, 1.0),
            Err(DistanceError::JointCountMismatch)
        );
        assert_eq!(
            motion_distance(&mut s, &a, &a, &[f32::NAN], &g, 1.0),
            Err(DistanceError::BadWeight { joint: 0 })
        );
        assert_eq!(
            motion_distance(&mut s, &a, &a, &[1.0], &g, f32::NAN),
            Err(DistanceError::BadBound)
        );
        let empty: [&[Feature]; 1] = [&[]];
        assert!(matches!(
            motion_distance(&mut s, &empty, &a, &[1.0], &g, f32::INFINITY),
            Err(DistanceError::Emd { joint: 0, .. })
        ));
    }
}
