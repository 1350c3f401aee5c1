//! Dynamic Time Warping over whole frames, with a Sakoe-Chiba band, early abandoning and the
//! LB_Keogh lower bound: the paper's first baseline (docs/design.md, "Baselines").
//!
//! A series is frame-major: `frames × joints` [`Sample`]s, frame `f`'s joint `j` at index
//! `f * joints + j`. The frame distance is `sum_j w_j · ||a_j - b_j||`, the weighted sum over
//! joints of the Euclidean distance between joint samples ([`FrameMetric`]); for
//! [`JointKind::Angle`] joints each channel difference is taken modulo 360 into [-180, 180)
//! (docs/design.md, "Angles"), for [`JointKind::Linear`] joints it is plain. The DTW is the minimum, over
//! warping paths inside the band, of the sum of the frame distances along the path (no square
//! root, no normalisation by the path length).
//!
//! ## The band
//!
//! Cell `(i, j)` is inside the band iff `|i - j| <= r`. When the lengths differ by more than `r`
//! the corners `(0, 0)` and `(n-1, m-1)` would not connect, so the radius is **widened** to
//! `max(r, |n - m|)` ([`effective_radius`]); it is also capped at the longer length, which is
//! then an unconstrained DTW. [`band_radius`] turns a fraction of the length into `r` by rounding
//! to the nearest integer: the paper's protocol, 10% of 128 frames, is `r = 13` (12.8 rounded).
//!
//! ## Lower bound
//!
//! [`Envelope::build`] takes, per joint channel, the running minimum and maximum of a series over
//! the band window (a monotone deque, O(frames) per channel); [`lb_keogh`] sums over the other
//! series' frames `sum_j w_j · sqrt(sum_c e_c²)`, `e_c` the distance of a channel value to the
//! envelope interval. It is a lower bound because every frame `i` of a warping path inside the
//! band meets some frame `k` with `|i - k| <= r`, whose every channel lies inside the envelope at
//! `i`, and the per-joint Euclidean norm grows with each channel's magnitude. For angle channels
//! the envelope `[lo, hi]` of the (raw or unwrapped) values is read as the arc from `lo` to `hi`
//! on the circle, which holds every value of the window modulo 360; `e_c` is the circular distance
//! to that arc, and 0 when the arc spans 360 degrees or more. Unwrapped clips give tight arcs; raw
//! ±180 jumps give wide ones, which only weakens the bound.
//!
//! ## Contract
//!
//! Nothing here allocates or panics: rows, envelopes and deques are caller-provided, and every
//! input is validated (empty, ragged, NaN, infinities, values beyond [`MAX_ANGLE`] or
//! [`MAX_LINEAR`], short scratch) into a [`DtwError`]. The cost of [`dtw`] is
//! O(n · (2r + 1) · joints) with no branch per cell besides the loop; memory `2 (m + 1)` floats.

use crate::error::{DtwError, Series};
use crate::motion::{JointKind, Sample};

/// The paper's band: 10% of the length (docs/design.md, "Baselines").
pub const DEFAULT_BAND: f32 = 0.1;

/// Largest angle magnitude accepted, in degrees (about 280 000 turns): the branch-free modulo-360
/// reduction needs differences below 1.5e9, and beyond this `f32` no longer resolves a degree.
pub const MAX_ANGLE: f32 = 1e8;

/// Largest linear magnitude accepted: the squared difference of two such values summed over
/// three channels stays finite in `f32`.
pub const MAX_LINEAR: f32 = 1e18;

/// The frame distance: per-joint weights and kinds (one entry per joint each).
///
/// `d(a, b) = sum_j weights[j] · ||a_j - b_j||`, channel differences modulo 360 for
/// [`JointKind::Angle`] joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMetric<'a> {
    /// Per-joint weights, finite and non-negative.
    pub weights: &'a [f32],
    /// Per-joint kinds.
    pub kinds: &'a [JointKind],
}

/// How the kinds of a metric's joints split, to pick a kernel without per-cell branches.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mix {
    Linear,
    Angle,
    Mixed,
}

impl<'a> FrameMetric<'a> {
    /// A metric from its weights and kinds.
    pub const fn new(weights: &'a [f32], kinds: &'a [JointKind]) -> Self {
        FrameMetric { weights, kinds }
    }

    /// The number of joints (the weights' length).
    pub fn joints(&self) -> usize {
        self.weights.len()
    }

    /// Check the metric; the number of joints.
    ///
    /// # Errors
    /// [`DtwError::NoJoints`], [`DtwError::JointCountMismatch`], [`DtwError::BadWeight`].
    ///
    /// ```
    /// use morphmatch_core::{dtw::FrameMetric, JointKind};
    /// let m = FrameMetric::new(&[1.0, 0.5], &[JointKind::Angle, JointKind::Linear]);
    /// assert_eq!(m.validate(), Ok(2));
    /// assert!(FrameMetric::new(&[-1.0], &[JointKind::Angle]).validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<usize, DtwError> {
        let j = self.weights.len();
        if j == 0 {
            return Err(DtwError::NoJoints);
        }
        if self.kinds.len() != j {
            return Err(DtwError::JointCountMismatch);
        }
        if let Some(joint) = self
            .weights
            .iter()
            .position(|w| !(w.is_finite() && *w >= 0.0))
        {
            return Err(DtwError::BadWeight { joint });
        }
        Ok(j)
    }

    /// The distance between two frames (`joints` samples each) under this metric; frames of the
    /// wrong length or non-finite values give NaN or a partial sum, so validate first.
    ///
    /// ```
    /// use morphmatch_core::{dtw::FrameMetric, JointKind};
    /// let m = FrameMetric::new(&[1.0, 2.0], &[JointKind::Angle, JointKind::Linear]);
    /// let d = m.frame_distance(&[[179.0, 0.0, 0.0], [0.0; 3]], &[[-178.0, 4.0, 0.0], [3.0, 4.0, 0.0]]);
    /// assert!((d - (5.0 + 2.0 * 5.0)).abs() < 1e-4);
    /// ```
    pub fn frame_distance(&self, a: &[Sample], b: &[Sample]) -> f32 {
        let mut s = 0.0f32;
        for (((x, y), w), k) in a.iter().zip(b).zip(self.weights).zip(self.kinds) {
            s += *w
                * match k {
                    JointKind::Angle => ang3(x, y),
                    JointKind::Linear => lin3(x, y),
                };
        }
        s
    }

    pub(crate) fn mix(&self) -> Mix {
        let angles = self
            .kinds
            .iter()
            .filter(|k| **k == JointKind::Angle)
            .count();
        if angles == 0 {
            Mix::Linear
        } else if angles == self.kinds.len() {
            Mix::Angle
        } else {
            Mix::Mixed
        }
    }

    /// Validate a series against the metric; its frame count.
    pub(crate) fn frames(&self, s: &[Sample], series: Series) -> Result<usize, DtwError> {
        let j = self.joints();
        if s.is_empty() {
            return Err(DtwError::Empty { series });
        }
        if s.len() % j != 0 {
            return Err(DtwError::Ragged { series });
        }
        // One vectorisable pass; the failing frame is located only on failure.
        let mut ok = true;
        for frame in s.chunks_exact(j) {
            for (x, k) in frame.iter().zip(self.kinds) {
                let lim = limit(*k);
                ok &= (x[0].abs() <= lim) & (x[1].abs() <= lim) & (x[2].abs() <= lim);
            }
        }
        if ok {
            return Ok(s.len() / j);
        }
        for (frame, f) in s.chunks_exact(j).enumerate() {
            for (x, k) in f.iter().zip(self.kinds) {
                if !x.iter().all(|v| v.is_finite()) {
                    return Err(DtwError::NonFinite { series, frame });
                }
                if !x.iter().all(|v| v.abs() <= limit(*k)) {
                    return Err(DtwError::OutOfRange { series, frame });
                }
            }
        }
        Ok(s.len() / j)
    }
}

fn limit(k: JointKind) -> f32 {
    match k {
        JointKind::Angle => MAX_ANGLE,
        JointKind::Linear => MAX_LINEAR,
    }
}

/// 1.5 · 2^23: adding and subtracting it rounds an `f32` of magnitude below 2^22 to an integer.
const ROUND_MAGIC: f32 = 12_582_912.0;

/// `d - 360 · round(d · k)`: with `k = 1/360` the difference modulo 360 into [-180, 180] (equal to
/// [`crate::motion::wrap180`] in magnitude), with `k = 0` the plain difference. No branch, so
/// mixed-kind frames need none either.
#[inline(always)]
fn wrap_k(d: f32, k: f32) -> f32 {
    let turns = (d * k + ROUND_MAGIC) - ROUND_MAGIC;
    d - 360.0 * turns
}

#[inline(always)]
pub(crate) fn lin3(a: &Sample, b: &Sample) -> f32 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    crate::float::sqrtf(x * x + y * y + z * z)
}

#[inline(always)]
pub(crate) fn ang3(a: &Sample, b: &Sample) -> f32 {
    mix3(a, b, 1.0 / 360.0)
}

#[inline(always)]
pub(crate) fn mix3(a: &Sample, b: &Sample, k: f32) -> f32 {
    let x = wrap_k(a[0] - b[0], k);
    let y = wrap_k(a[1] - b[1], k);
    let z = wrap_k(a[2] - b[2], k);
    crate::float::sqrtf(x * x + y * y + z * z)
}

/// The reduction factor of [`wrap_k`] for a kind.
#[inline(always)]
pub(crate) fn kind_k(k: JointKind) -> f32 {
    if k == JointKind::Angle {
        1.0 / 360.0
    } else {
        0.0
    }
}

/// `min` that compiles to one `minss`: no NaN reaches it (inputs are validated).
#[inline(always)]
fn fmin(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// The Sakoe-Chiba radius for a band of `fraction` of `len` frames: `fraction · len` rounded to
/// the nearest integer (halves up), clamped to `[0, len]`; NaN or a negative fraction gives 0.
/// The paper's 10% of 128 frames is 12.8, so `r = 13`.
///
/// ```
/// use morphmatch_core::dtw::{band_radius, DEFAULT_BAND};
/// assert_eq!(band_radius(128, DEFAULT_BAND), 13);
/// assert_eq!(band_radius(100, 0.1), 10);
/// assert_eq!(band_radius(10, f32::NAN), 0);
/// assert_eq!(band_radius(10, 5.0), 10);
/// ```
pub fn band_radius(len: usize, fraction: f32) -> usize {
    let r = libm::floor(f64::from(fraction) * len as f64 + 0.5);
    if r >= len as f64 {
        len
    } else if r > 0.0 {
        r as usize
    } else {
        0
    }
}

/// The radius actually used between series of `n` and `m` frames for a requested radius `r`:
/// `max(r, |n - m|)`, so the band connects the corners, capped at `max(n, m)`.
///
/// ```
/// use morphmatch_core::dtw::effective_radius;
/// assert_eq!(effective_radius(128, 128, 13), 13);
/// assert_eq!(effective_radius(100, 130, 13), 30);
/// assert_eq!(effective_radius(5, 5, usize::MAX), 5);
/// ```
pub fn effective_radius(n: usize, m: usize, r: usize) -> usize {
    r.max(n.abs_diff(m)).min(n.max(m))
}

/// The DTW of `a` and `b` (frame-major, `metric.joints()` samples a frame) inside a Sakoe-Chiba
/// band of `radius` (widened to [`effective_radius`]), abandoned as soon as a whole row of the
/// cumulative cost exceeds `bound` (pass `f32::INFINITY` to always finish).
///
/// `Ok(None)`: abandoned, the distance is certainly above `bound`. `Ok(Some(d))`: computed in
/// full, bit for bit the value computed without a bound (even when above it). Cumulative costs
/// only grow along a path, so a row above the bound proves the result is, in the same `f32`
/// arithmetic: abandoning never changes a result at or under the bound.
///
/// `scratch` holds the two rows: at least `2 * (b_frames + 1)` floats; its contents on entry do
/// not matter.
///
/// # Errors
/// Metric errors ([`FrameMetric::validate`]); [`DtwError::Empty`], [`DtwError::Ragged`],
/// [`DtwError::NonFinite`], [`DtwError::OutOfRange`] for a series; [`DtwError::BadBound`] (NaN);
/// [`DtwError::ScratchTooSmall`]; [`DtwError::Overflow`] if the distance is not finite.
///
/// ```
/// use morphmatch_core::{dtw::{dtw, FrameMetric}, JointKind};
/// let m = FrameMetric::new(&[1.0], &[JointKind::Linear]);
/// let a = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
/// let b = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
/// let mut scratch = [0.0f32; 6];
/// // Path (0,0) (1,0) (2,1): 0 + 1 + 0 (or (1,1): 0 + 1 + 0).
/// assert_eq!(dtw(&a, &b, &m, 1, f32::INFINITY, &mut scratch), Ok(Some(1.0)));
/// assert_eq!(dtw(&a, &b, &m, 1, 0.5, &mut scratch), Ok(None));
/// ```
pub fn dtw(
    a: &[Sample],
    b: &[Sample],
    metric: &FrameMetric,
    radius: usize,
    bound: f32,
    scratch: &mut [f32],
) -> Result<Option<f32>, DtwError> {
    let joints = metric.validate()?;
    let n = metric.frames(a, Series::First)?;
    let m = metric.frames(b, Series::Second)?;
    if bound.is_nan() {
        return Err(DtwError::BadBound);
    }
    let needed = 2 * (m + 1);
    if scratch.len() < needed {
        return Err(DtwError::ScratchTooSmall { needed });
    }
    let (prev, rest) = scratch.split_at_mut(m + 1);
    let cur = &mut rest[..m + 1];
    let r = effective_radius(n, m, radius);
    let out = match (joints, metric.mix()) {
        (1, Mix::Linear) => {
            let w = metric.weights[0];
            band(a, b, 1, n, m, r, bound, prev, cur, |x, y| {
                w * lin3(&x[0], &y[0])
            })
        }
        (1, _) => {
            let w = metric.weights[0];
            band(a, b, 1, n, m, r, bound, prev, cur, |x, y| {
                w * ang3(&x[0], &y[0])
            })
        }
        (_, Mix::Linear) => band(a, b, joints, n, m, r, bound, prev, cur, |x, y| {
            let mut s = 0.0;
            for ((p, q), w) in x.iter().zip(y).zip(metric.weights) {
                s += w * lin3(p, q);
            }
            s
        }),
        (_, Mix::Angle) => band(a, b, joints, n, m, r, bound, prev, cur, |x, y| {
            let mut s = 0.0;
            for ((p, q), w) in x.iter().zip(y).zip(metric.weights) {
                s += w * ang3(p, q);
            }
            s
        }),
        (_, Mix::Mixed) => band(a, b, joints, n, m, r, bound, prev, cur, |x, y| {
            let mut s = 0.0;
            for (((p, q), w), k) in x.iter().zip(y).zip(metric.weights).zip(metric.kinds) {
                s += w * mix3(p, q, kind_k(*k));
            }
            s
        }),
    };
    match out {
        Some(d) if !d.is_finite() => Err(DtwError::Overflow),
        o => Ok(o),
    }
}

/// The banded DP over validated input: rows of `a`, columns of `b`, two rows swapped by reference.
/// Row buffers are indexed by column + 1; index `lo` of a row (column `lo - 1`) and index `hi + 2`
/// are set to infinity so that the next row, whose band is at most one column further right,
/// reads only this row's cells or infinity.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn band<'s, F: Fn(&[Sample], &[Sample]) -> f32>(
    a: &[Sample],
    b: &[Sample],
    joints: usize,
    n: usize,
    m: usize,
    r: usize,
    bound: f32,
    prev: &'s mut [f32],
    cur: &'s mut [f32],
    cell: F,
) -> Option<f32> {
    // Without a bound no row can exceed it: the loop then keeps no row minimum.
    if bound == f32::INFINITY {
        band_rows::<false, F>(a, b, joints, n, m, r, bound, prev, cur, cell)
    } else {
        band_rows::<true, F>(a, b, joints, n, m, r, bound, prev, cur, cell)
    }
}

/// [`band`], abandoning when a row's minimum exceeds `bound` if `ABANDON`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn band_rows<'s, const ABANDON: bool, F: Fn(&[Sample], &[Sample]) -> f32>(
    a: &[Sample],
    b: &[Sample],
    joints: usize,
    n: usize,
    m: usize,
    r: usize,
    bound: f32,
    mut prev: &'s mut [f32],
    mut cur: &'s mut [f32],
    cell: F,
) -> Option<f32> {
    // Row -1: only the virtual corner (-1, -1) costs 0.
    let hi0 = r.min(m - 1);
    prev[0] = 0.0;
    prev[1..hi0 + 2].fill(f32::INFINITY);
    for (i, ai) in a.chunks_exact(joints).enumerate().take(n) {
        let lo = i.saturating_sub(r);
        let hi = (i + r).min(m - 1);
        let p = &prev[lo..hi + 2];
        let (edge, c) = cur[lo..hi + 2].split_at_mut(1);
        edge[0] = f32::INFINITY;
        let bs = b[lo * joints..(hi + 1) * joints].chunks_exact(joints);
        let mut left = f32::INFINITY;
        let mut row_min = f32::INFINITY;
        for (((out, diag), up), bj) in c.iter_mut().zip(p).zip(&p[1..]).zip(bs) {
            let best = fmin(fmin(*diag, *up), left);
            left = cell(ai, bj) + best;
            *out = left;
            if ABANDON {
                row_min = fmin(row_min, left);
            }
        }
        if let Some(x) = cur.get_mut(hi + 2) {
            *x = f32::INFINITY;
        }
        if ABANDON && row_min > bound {
            return None;
        }
        core::mem::swap(&mut prev, &mut cur);
    }
    Some(prev[m])
}

/// The upper and lower envelopes of a series, per joint channel, over the windows of a band or of
/// a set of scalings: the precomputed half of [`lb_keogh`] and
/// [`crate::scaling::us_lower_bound`]. Entry `i` (one [`Sample`] per joint) bounds every value
/// the other series' frame `i` can be compared with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Envelope<'a> {
    pub(crate) upper: &'a [Sample],
    pub(crate) lower: &'a [Sample],
    pub(crate) joints: usize,
    pub(crate) frames: usize,
}

impl<'a> Envelope<'a> {
    /// The LB_Keogh envelope of `series` for comparison with a series of `other_frames` frames
    /// under a band of `radius` (widened as in [`dtw`]): entry `i` is the channel-wise minimum
    /// and maximum of `series` frames `k` with `|i - k| <= effective_radius`. `upper` and
    /// `lower` receive `other_frames × joints` samples; `deque` at least
    /// [`Envelope::deque_len`]`(series frames, other_frames, radius)` indices.
    ///
    /// # Errors
    /// As [`dtw`] for the metric and the series; [`DtwError::Empty`] for `other_frames == 0`;
    /// [`DtwError::ScratchTooSmall`] for short `upper`, `lower` or `deque`.
    ///
    /// ```
    /// use morphmatch_core::{dtw::{Envelope, FrameMetric}, JointKind};
    /// let m = FrameMetric::new(&[1.0], &[JointKind::Linear]);
    /// let s = [[0.0; 3], [5.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    /// let (mut up, mut lo, mut dq) = ([[0.0; 3]; 3], [[0.0; 3]; 3], [0usize; 8]);
    /// let e = Envelope::build(&s, &m, 1, 3, &mut up, &mut lo, &mut dq).unwrap();
    /// assert_eq!(e.upper()[0][0], 5.0);
    /// assert_eq!(e.lower()[1][0], 0.0);
    /// assert_eq!(e.lower()[2][0], 1.0);
    /// ```
    pub fn build(
        series: &[Sample],
        metric: &FrameMetric,
        radius: usize,
        other_frames: usize,
        upper: &'a mut [Sample],
        lower: &'a mut [Sample],
        deque: &mut [usize],
    ) -> Result<Envelope<'a>, DtwError> {
        let joints = metric.validate()?;
        let m = metric.frames(series, Series::Second)?;
        if other_frames == 0 {
            return Err(DtwError::Empty {
                series: Series::First,
            });
        }
        let r = effective_radius(other_frames, m, radius);
        let dq = Self::deque_len(m, other_frames, radius);
        Self::fill(
            series,
            joints,
            m,
            other_frames,
            |i| i.saturating_sub(r),
            |i| (i + r).min(m - 1),
            (upper, lower, deque, dq),
        )
    }

    /// The deque length [`Envelope::build`] needs for a series of `series_frames` frames.
    ///
    /// ```
    /// assert_eq!(morphmatch_core::dtw::Envelope::deque_len(128, 128, 13), 28);
    /// ```
    pub fn deque_len(series_frames: usize, other_frames: usize, radius: usize) -> usize {
        let r = effective_radius(other_frames, series_frames, radius);
        (2 * r + 1).min(series_frames) + 1
    }

    /// Fill the envelopes over the windows `[lo(i), hi(i)]` (both non-decreasing, non-empty,
    /// inside the series) by a monotone deque per channel.
    pub(crate) fn fill(
        series: &[Sample],
        joints: usize,
        m: usize,
        frames: usize,
        lo: impl Fn(usize) -> usize + Copy,
        hi: impl Fn(usize) -> usize + Copy,
        (upper, lower, deque, dq): (&'a mut [Sample], &'a mut [Sample], &mut [usize], usize),
    ) -> Result<Envelope<'a>, DtwError> {
        let len = frames
            .checked_mul(joints)
            .ok_or(DtwError::ScratchTooSmall { needed: usize::MAX })?;
        if upper.len() < len || lower.len() < len {
            return Err(DtwError::ScratchTooSmall { needed: len });
        }
        if deque.len() < dq {
            return Err(DtwError::ScratchTooSmall { needed: dq });
        }
        let (upper, lower) = (&mut upper[..len], &mut lower[..len]);
        let deque = &mut deque[..dq];
        for j in 0..joints {
            for c in 0..3 {
                let v = |k: usize| series[k * joints + j][c];
                sliding(
                    m,
                    frames,
                    lo,
                    hi,
                    v,
                    |a, b| a >= b,
                    deque,
                    |i, x| upper[i * joints + j][c] = x,
                );
                sliding(
                    m,
                    frames,
                    lo,
                    hi,
                    v,
                    |a, b| a <= b,
                    deque,
                    |i, x| lower[i * joints + j][c] = x,
                );
            }
        }
        Ok(Envelope {
            upper,
            lower,
            joints,
            frames,
        })
    }

    /// The upper envelope: `frames() × joints` samples.
    pub fn upper(&self) -> &'a [Sample] {
        self.upper
    }

    /// The lower envelope: `frames() × joints` samples.
    pub fn lower(&self) -> &'a [Sample] {
        self.lower
    }

    /// The number of frames of the series it bounds against.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The sum over the first [`frames`](Self::frames) frames of `q` of the metric's distance of
    /// each frame to the envelope. `q` must be validated, with at least that many frames.
    pub(crate) fn distance(&self, q: &[Sample], metric: &FrameMetric) -> f32 {
        let j = self.joints;
        let mut s = 0.0f32;
        let frames = q
            .chunks_exact(j)
            .zip(self.upper.chunks_exact(j))
            .zip(self.lower.chunks_exact(j));
        for ((f, u), l) in frames {
            for ((((x, u), l), w), k) in
                f.iter().zip(u).zip(l).zip(metric.weights).zip(metric.kinds)
            {
                let mut e2 = 0.0f32;
                for c in 0..3 {
                    let e = match k {
                        JointKind::Linear => (x[c] - u[c]).max(0.0) + (l[c] - x[c]).max(0.0),
                        JointKind::Angle => arc_distance(x[c], l[c], u[c]),
                    };
                    e2 += e * e;
                }
                s += w * crate::float::sqrtf(e2);
            }
        }
        // The DTW accumulates its own rounding along up to 2n cells: shrink the bound by a
        // relative (2n + 8) · 2^-23 so that rounding cannot lift it above the DTW.
        let slack = ((2 * self.frames + 8) as f32) * f32::EPSILON;
        (s * (1.0 - slack)).max(0.0)
    }
}

/// The circular distance from angle `x` to the arc from `lo` to `hi` (`lo <= hi`; an arc of 360
/// degrees or more is the whole circle). Branch-free; reduction rounding can only make it smaller
/// (a point next to the arc's start read as 360 degrees past it reads as inside).
#[inline]
pub(crate) fn arc_distance(x: f32, lo: f32, hi: f32) -> f32 {
    let width = hi - lo;
    let d = x - lo;
    // `d` reduced into [0, 360) up to rounding at the ends.
    let turns = (d * (1.0 / 360.0) - 0.5 + ROUND_MAGIC) - ROUND_MAGIC;
    let d = d - 360.0 * turns;
    (d - width).min(360.0 - d).max(0.0)
}

/// Running extreme of `v(k)` over windows `[lo(i), hi(i)]` for `i < frames` by a monotone deque
/// held in a ring of `deque.len()` slots (enough for the largest window plus one); `keep(a, b)`
/// says that an older value `a` stays in front of a newer `b` (`>=` for maxima, `<=` for minima).
#[allow(clippy::too_many_arguments)]
#[inline]
fn sliding(
    m: usize,
    frames: usize,
    lo: impl Fn(usize) -> usize,
    hi: impl Fn(usize) -> usize,
    v: impl Fn(usize) -> f32,
    keep: impl Fn(f32, f32) -> bool,
    deque: &mut [usize],
    mut out: impl FnMut(usize, f32),
) {
    let cap = deque.len();
    let (mut head, mut len, mut next) = (0usize, 0usize, 0usize);
    for i in 0..frames {
        let h = hi(i).min(m - 1);
        while next <= h {
            let x = v(next);
            while len > 0 && !keep(v(deque[(head + len - 1) % cap]), x) {
                len -= 1;
            }
            if len == cap {
                // Unreachable with the documented capacity; keep the newest rather than panic.
                head = (head + 1) % cap;
                len -= 1;
            }
            deque[(head + len) % cap] = next;
            len += 1;
            next += 1;
        }
        let l = lo(i);
        while len > 1 && deque[head] < l {
            head = (head + 1) % cap;
            len -= 1;
        }
        out(i, v(deque[head]));
    }
}

/// LB_Keogh: a lower bound of [`dtw`]`(query, series, metric, radius, ..)` from the envelope of
/// `series` built for `query`'s length and the same radius (see the [module docs](self) for the
/// proof, angle channels included). O(frames · joints); the bound is shrunk by a relative
/// `(2 n + 8) · 2^-23` so that the DTW's own `f32` rounding cannot fall below it.
///
/// The DTW is symmetric, so the envelope may be of either side: build it once for the fixed
/// query of a search and bound each candidate against it.
///
/// # Errors
/// As [`dtw`] for the metric and `query`; [`DtwError::EnvelopeMismatch`] if the envelope was
/// built for another frame count or joint count.
///
/// ```
/// use morphmatch_core::{dtw::{dtw, lb_keogh, Envelope, FrameMetric}, JointKind};
/// let m = FrameMetric::new(&[1.0], &[JointKind::Angle]);
/// let a = [[170.0, 0.0, 0.0], [179.0, 0.0, 0.0], [-175.0, 0.0, 0.0]];
/// let b = [[-179.0, 0.0, 0.0], [178.0, 0.0, 0.0], [160.0, 0.0, 0.0]];
/// let (mut up, mut lo, mut dq) = ([[0.0; 3]; 3], [[0.0; 3]; 3], [0usize; 4]);
/// let env = Envelope::build(&b, &m, 1, 3, &mut up, &mut lo, &mut dq).unwrap();
/// let lb = lb_keogh(&a, &env, &m).unwrap();
/// let d = dtw(&a, &b, &m, 1, f32::INFINITY, &mut [0.0; 8]).unwrap().unwrap();
/// assert!(lb <= d);
/// ```
pub fn lb_keogh(
    query: &[Sample],
    envelope: &Envelope,
    metric: &FrameMetric,
) -> Result<f32, DtwError> {
    let joints = metric.validate()?;
    let n = metric.frames(query, Series::First)?;
    if joints != envelope.joints || n != envelope.frames {
        return Err(DtwError::EnvelopeMismatch);
    }
    Ok(envelope.distance(query, metric))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_distance_cases() {
        assert_eq!(arc_distance(5.0, 0.0, 10.0), 0.0);
        assert!((arc_distance(-175.0, 170.0, 178.0) - 7.0).abs() < 1e-4);
        assert!((arc_distance(185.0, -170.0, -160.0) - 5.0).abs() < 1e-4);
        assert!((arc_distance(150.0, -170.0, -160.0) - 40.0).abs() < 1e-4);
        assert_eq!(arc_distance(90.0, 0.0, 400.0), 0.0);
        assert!((arc_distance(720.0, 10.0, 20.0) - 10.0).abs() < 1e-3);
        assert!((arc_distance(0.0, 10.0, 20.0) - 10.0).abs() < 1e-3);
        assert!((arc_distance(30.0, 10.0, 20.0) - 10.0).abs() < 1e-3);
    }
}
