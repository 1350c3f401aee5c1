//! Uniform Scaling, the paper's second baseline (Keogh, Palpanas, Zordan, Gunopulos, Cardle,
//! "Indexing Large Human-Motion Databases", VLDB 2004), and its envelope lower bound.
//!
//! The query's first `n` frames are compared with prefixes of the candidate stretched onto `n`
//! frames: for every prefix length `L` from `n` to `L_max = min(⌊max_scale · n⌋, m)` (`m` the
//! candidate's frames; `⌊⌋` with a relative tolerance of 1e-6, so 1.15 · 100 is 115), the
//! candidate prefix is resampled to `n` frames by the paper's nearest-index rule, 1-based
//! `c'_j = c_⌈j·L/n⌉`, here 0-based `c'_j = c[⌈(j+1)·L/n⌉ - 1]` (so `c'_{n-1}` is the prefix's
//! last frame), and compared by the Euclidean-style sum over frames of the DTW's frame distance
//! ([`FrameMetric`]: weighted per-joint Euclidean norms, circular for angles). The Uniform
//! Scaling distance is the minimum over `L`. The stretch factors are only `>= 1`, as in the paper:
//! a candidate shorter than `n` frames is an error ([`DtwError::TooShort`]), not shrunk.
//!
//! ## Lower bound
//!
//! For query frame `j` the resampled index over all `L` runs over the contiguous range
//! `[j, ⌈(j+1)·L_max/n⌉ - 1]` (it grows by at most one per unit of `L`), so the envelope of the
//! candidate over that range ([`envelope`], a monotone deque, O(m) per channel) bounds every
//! scaling's value, and the distance of the query to it ([`us_lower_bound`], as
//! [`crate::dtw::lb_keogh`], angle arcs included) is at most every scaling's distance, hence at
//! most their minimum. Envelopes depend only on the candidate: a database can store them.
//!
//! ## Contract
//!
//! Nothing here allocates or panics; envelopes and deques are caller-provided, and inputs are
//! validated as in [`crate::dtw`]. [`uniform_scaling`] costs O(n · (L_max - n + 1) · joints)
//! frame-distance terms at most, fewer with abandoning, and needs no scratch.

use crate::dtw::{ang3, kind_k, lin3, mix3, Envelope, FrameMetric, Mix};
use crate::error::{DtwError, Series};
use crate::motion::Sample;

/// The paper's largest stretch factor (docs/design.md, "Baselines").
pub const DEFAULT_MAX_SCALE: f32 = 1.2;

/// The longest candidate prefix compared, `min(⌊max_scale · n⌋, candidate_frames)` (floor with
/// a relative tolerance of 1e-6).
///
/// # Errors
/// [`DtwError::Empty`] for `n == 0`, [`DtwError::BadScale`] for a NaN, infinite or sub-1
/// `max_scale`, [`DtwError::TooShort`] for a candidate shorter than `n`.
///
/// ```
/// use morphmatch_core::scaling::{max_length, DEFAULT_MAX_SCALE};
/// assert_eq!(max_length(128, DEFAULT_MAX_SCALE, 400), Ok(153));
/// assert_eq!(max_length(100, 1.15, 400), Ok(115));
/// assert_eq!(max_length(128, DEFAULT_MAX_SCALE, 140), Ok(140));
/// ```
pub fn max_length(n: usize, max_scale: f32, candidate_frames: usize) -> Result<usize, DtwError> {
    if n == 0 {
        return Err(DtwError::Empty {
            series: Series::First,
        });
    }
    if !(max_scale.is_finite() && max_scale >= 1.0) {
        return Err(DtwError::BadScale);
    }
    if candidate_frames < n {
        return Err(DtwError::TooShort {
            series: Series::Second,
            needed: n,
        });
    }
    let l = libm::floor(f64::from(max_scale) * n as f64 * (1.0 + 1e-6));
    Ok(if l >= candidate_frames as f64 {
        candidate_frames
    } else {
        (l as usize).max(n)
    })
}

/// The 0-based candidate frame that query frame `j` meets when a prefix of `len` frames is
/// stretched onto `n`: `⌈(j+1)·len/n⌉ - 1` (the paper's 1-based `⌈j·L/n⌉`). Computed in `u128`,
/// so it never overflows; `n == 0` gives 0.
///
/// ```
/// use morphmatch_core::scaling::scaled_index;
/// assert_eq!(scaled_index(0, 150, 100), 1);
/// assert_eq!(scaled_index(99, 150, 100), 149);
/// assert_eq!(scaled_index(7, 100, 100), 7);
/// ```
pub fn scaled_index(j: usize, len: usize, n: usize) -> usize {
    if n == 0 {
        return 0;
    }
    let (j, len, n) = (j as u128 + 1, len as u128, n as u128);
    ((j * len).div_ceil(n) - 1) as usize
}

/// The Uniform Scaling distance between `query`'s first `n` frames and `candidate`'s prefixes
/// stretched by factors from 1 to `max_scale` (see the [module docs](self)), abandoning each
/// scaling as soon as its partial sum passes the best so far or `bound` (pass `f32::INFINITY`
/// to always finish).
///
/// `Ok(Some(d))`: the exact distance, at or under `bound`. `Ok(None)`: every scaling passed
/// `bound`, so the distance is certainly above it. Partial sums only grow, so abandoning never
/// changes a result at or under the bound.
///
/// # Errors
/// As [`crate::dtw::dtw`] for the metric, the series and the bound; [`max_length`]'s errors;
/// [`DtwError::TooShort`] for a query shorter than `n`; [`DtwError::Overflow`].
///
/// ```
/// use morphmatch_core::{dtw::FrameMetric, scaling::uniform_scaling, JointKind};
/// let m = FrameMetric::new(&[1.0], &[JointKind::Linear]);
/// // The candidate is the query played 1.5 times slower: the prefix of 6 frames, resampled at
/// // ⌈(j+1)·6/4⌉ - 1 = 1, 2, 4, 5, is the query exactly.
/// let q = [[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [6.0, 0.0, 0.0], [9.0, 0.0, 0.0]];
/// let c = [[-1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [4.5, 0.0, 0.0], [6.0, 0.0, 0.0], [9.0, 0.0, 0.0]];
/// assert_eq!(uniform_scaling(&q, &c, &m, 4, 1.5, f32::INFINITY), Ok(Some(0.0)));
/// // Without stretching (factor 1 only) the best is the first 4 frames: 1 + 3 + 3 + 4.5.
/// assert_eq!(uniform_scaling(&q, &c, &m, 4, 1.0, f32::INFINITY), Ok(Some(11.5)));
/// assert_eq!(uniform_scaling(&q, &c, &m, 4, 1.0, 10.0), Ok(None));
/// ```
pub fn uniform_scaling(
    query: &[Sample],
    candidate: &[Sample],
    metric: &FrameMetric,
    n: usize,
    max_scale: f32,
    bound: f32,
) -> Result<Option<f32>, DtwError> {
    let joints = metric.validate()?;
    let nq = metric.frames(query, Series::First)?;
    let m = metric.frames(candidate, Series::Second)?;
    if bound.is_nan() {
        return Err(DtwError::BadBound);
    }
    let l_max = max_length(n, max_scale, m)?;
    if nq < n {
        return Err(DtwError::TooShort {
            series: Series::First,
            needed: n,
        });
    }
    let q = &query[..n * joints];
    let w = metric.weights;
    match (joints, metric.mix()) {
        (1, Mix::Linear) => scan(q, candidate, 1, n, l_max, bound, |x, y| {
            w[0] * lin3(&x[0], &y[0])
        }),
        (1, _) => scan(q, candidate, 1, n, l_max, bound, |x, y| {
            w[0] * ang3(&x[0], &y[0])
        }),
        (_, Mix::Linear) => scan(q, candidate, joints, n, l_max, bound, |x, y| {
            x.iter()
                .zip(y)
                .zip(w)
                .map(|((p, q), w)| w * lin3(p, q))
                .sum()
        }),
        (_, Mix::Angle) => scan(q, candidate, joints, n, l_max, bound, |x, y| {
            x.iter()
                .zip(y)
                .zip(w)
                .map(|((p, q), w)| w * ang3(p, q))
                .sum()
        }),
        (_, Mix::Mixed) => scan(q, candidate, joints, n, l_max, bound, |x, y| {
            x.iter()
                .zip(y)
                .zip(w)
                .zip(metric.kinds)
                .map(|(((p, q), w), k)| w * mix3(p, q, kind_k(*k)))
                .sum()
        }),
    }
}

/// All scalings over validated input. The resampled index walks by Bresenham steps (`len / n`
/// frames, plus one when the remainder carries), so no division runs per frame.
#[inline(always)]
fn scan<F: Fn(&[Sample], &[Sample]) -> f32>(
    q: &[Sample],
    c: &[Sample],
    joints: usize,
    n: usize,
    l_max: usize,
    bound: f32,
    cell: F,
) -> Result<Option<f32>, DtwError> {
    let mut best = f32::INFINITY;
    let mut finished = false;
    for len in n..=l_max {
        let cutoff = if best < bound { best } else { bound };
        let (step, rem) = (len / n, len % n);
        // k = ⌈t / n⌉ for t = (j + 1) · len, kept with the excess e = k·n - t in [0, n).
        let mut k = 0usize;
        let mut e = 0usize;
        let mut s = 0.0f32;
        let mut done = true;
        for qj in q.chunks_exact(joints) {
            let carry = rem > e;
            k += step + usize::from(carry);
            e = if carry { e + n - rem } else { e - rem };
            let at = (k - 1) * joints;
            s += cell(qj, &c[at..at + joints]);
            if s > cutoff {
                done = false;
                break;
            }
        }
        if done {
            finished = true;
            if s < best {
                best = s;
            }
        }
    }
    if best.is_finite() {
        Ok(Some(best))
    } else if finished {
        Err(DtwError::Overflow)
    } else {
        Ok(None)
    }
}

/// The deque length [`envelope`] needs: `L_max - n + 2` (0 when [`max_length`] fails).
///
/// ```
/// assert_eq!(morphmatch_core::scaling::deque_len(128, 1.2, 400), 27);
/// ```
pub fn deque_len(n: usize, max_scale: f32, candidate_frames: usize) -> usize {
    max_length(n, max_scale, candidate_frames).map_or(0, |l| l - n + 2)
}

/// The Uniform Scaling envelope of `candidate` for queries of `n` frames and stretch factors up
/// to `max_scale`: entry `j` is the channel-wise minimum and maximum of the candidate over
/// frames `[j, ⌈(j+1)·L_max/n⌉ - 1]`. `upper` and `lower` receive `n × joints` samples; `deque`
/// at least [`deque_len`] indices.
///
/// # Errors
/// As [`uniform_scaling`] for the metric and the candidate, [`max_length`]'s errors,
/// [`DtwError::ScratchTooSmall`].
///
/// ```
/// use morphmatch_core::{dtw::FrameMetric, scaling::envelope, JointKind};
/// let m = FrameMetric::new(&[1.0], &[JointKind::Linear]);
/// let c = [[0.0; 3], [4.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
/// let (mut up, mut lo, mut dq) = ([[0.0; 3]; 2], [[0.0; 3]; 2], [0usize; 4]);
/// let e = envelope(&c, &m, 2, 2.0, &mut up, &mut lo, &mut dq).unwrap();
/// // L ∈ {2, 3, 4}: frame 0 meets candidate frames 0..=1, frame 1 meets 1..=3.
/// assert_eq!((e.lower()[0][0], e.upper()[0][0]), (0.0, 4.0));
/// assert_eq!((e.lower()[1][0], e.upper()[1][0]), (1.0, 4.0));
/// ```
pub fn envelope<'a>(
    candidate: &[Sample],
    metric: &FrameMetric,
    n: usize,
    max_scale: f32,
    upper: &'a mut [Sample],
    lower: &'a mut [Sample],
    deque: &mut [usize],
) -> Result<Envelope<'a>, DtwError> {
    let joints = metric.validate()?;
    let m = metric.frames(candidate, Series::Second)?;
    let l_max = max_length(n, max_scale, m)?;
    Envelope::fill(
        candidate,
        joints,
        m,
        n,
        |j| j,
        |j| scaled_index(j, l_max, n),
        (upper, lower, deque, l_max - n + 2),
    )
}

/// The lower bound of [`uniform_scaling`]: the distance of `query`'s first `envelope.frames()`
/// frames to the candidate's [`envelope`] (see the [module docs](self)); O(n · joints), shrunk
/// like [`crate::dtw::lb_keogh`] by a relative `(2n + 8) · 2^-23` against rounding.
///
/// # Errors
/// As [`uniform_scaling`] for the metric and `query`; [`DtwError::TooShort`] for a query
/// shorter than the envelope; [`DtwError::EnvelopeMismatch`] for another joint count.
///
/// ```
/// use morphmatch_core::{dtw::FrameMetric, scaling::{envelope, uniform_scaling, us_lower_bound}, JointKind};
/// let m = FrameMetric::new(&[1.0], &[JointKind::Angle]);
/// let q = [[179.0, 0.0, 0.0], [-178.0, 0.0, 0.0], [-170.0, 0.0, 0.0]];
/// let c = [[-179.0, 1.0, 0.0], [180.0, 0.0, 0.0], [185.0, 0.0, 0.0], [200.0, 0.0, 0.0]];
/// let (mut up, mut lo, mut dq) = ([[0.0; 3]; 3], [[0.0; 3]; 3], [0usize; 4]);
/// let e = envelope(&c, &m, 3, 1.2, &mut up, &mut lo, &mut dq).unwrap();
/// let lb = us_lower_bound(&q, &e, &m).unwrap();
/// let us = uniform_scaling(&q, &c, &m, 3, 1.2, f32::INFINITY).unwrap().unwrap();
/// assert!(lb <= us);
/// ```
pub fn us_lower_bound(
    query: &[Sample],
    envelope: &Envelope,
    metric: &FrameMetric,
) -> Result<f32, DtwError> {
    let joints = metric.validate()?;
    let nq = metric.frames(query, Series::First)?;
    if joints != envelope.joints {
        return Err(DtwError::EnvelopeMismatch);
    }
    if nq < envelope.frames {
        return Err(DtwError::TooShort {
            series: Series::First,
            needed: envelope.frames,
        });
    }
    Ok(envelope.distance(query, metric))
}
