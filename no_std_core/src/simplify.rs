//! Batch Douglas-Peucker simplification of one joint's curve into key points with masses.
//!
//! The curve is the series of samples `p(i)` in R^3 at frames `i = 0 .. n`; time is the curve's
//! parameter, not a coordinate. The deviation of a sample from a chord is the Euclidean distance
//! in R^3 between the sample and the chord's value *at the same time* (linear interpolation
//! between the chord's end points), so the tolerance means the same thing at any frame rate
//! (docs/design.md, "Douglas-Peucker per joint"). A sample is kept when its deviation is strictly
//! greater than epsilon, so after simplification every sample lies within epsilon of the
//! piecewise-linear curve through the key points, and both end points are always kept.
//!
//! The recursion of the classic algorithm is replaced by a left-to-right sweep over the sorted
//! list of kept indices (split the leftmost unfinished segment, or move on), which visits the same
//! segments in the same order and needs no stack: the output buffer is the only storage. Cost:
//! O(n) per split level, O(n k) worst case for k key points. No allocation, no panics; the output
//! buffer's length is the capacity and overflow is [`SimplifyError::CapacityExceeded`].
//!
//! Features ([`simplify`]) carry `t` normalised to [0, 1] and the mass of docs/design.md, "Feature":
//! half of each segment a key point ends, the end points half of one, so masses sum to 1.

use crate::error::{Capacity, SimplifyError};
use crate::motion::{Feature, Sample};

/// The paper's tolerance, in the data's units (degrees for rotations).
pub const DEFAULT_EPSILON: f32 = 10.0;

/// Series longer than this are refused, so that frame indices stay exact in `f32`.
pub const MAX_SAMPLES: usize = 1 << 24;

/// Sorted storage of kept sample indices.
trait KeyStore {
    fn capacity(&self) -> usize;
    fn index(&self, k: usize) -> usize;
    fn set(&mut self, k: usize, index: usize);
    /// Shift `k..len` one place right and store `index` at `k`. Capacity is checked by the caller.
    fn insert(&mut self, k: usize, len: usize, index: usize);
}

impl KeyStore for [u32] {
    fn capacity(&self) -> usize {
        self.len()
    }
    fn index(&self, k: usize) -> usize {
        self[k] as usize
    }
    fn set(&mut self, k: usize, index: usize) {
        self[k] = index as u32;
    }
    fn insert(&mut self, k: usize, len: usize, index: usize) {
        self.copy_within(k..len, k + 1);
        self[k] = index as u32;
    }
}

/// While simplifying, a feature's `t` holds its frame index (exact in f32 below [`MAX_SAMPLES`]).
impl KeyStore for [Feature] {
    fn capacity(&self) -> usize {
        self.len()
    }
    fn index(&self, k: usize) -> usize {
        self[k].t as usize
    }
    fn set(&mut self, k: usize, index: usize) {
        self[k].t = index as f32;
    }
    fn insert(&mut self, k: usize, len: usize, index: usize) {
        self.copy_within(k..len, k + 1);
        self[k].t = index as f32;
    }
}

fn validate(samples: &[Sample], epsilon: f32) -> Result<(), SimplifyError> {
    if samples.is_empty() {
        return Err(SimplifyError::Empty);
    }
    if samples.len() > MAX_SAMPLES {
        return Err(SimplifyError::CapacityExceeded {
            what: Capacity::Samples,
            capacity: MAX_SAMPLES,
        });
    }
    if !(epsilon.is_finite() && epsilon >= 0.0) {
        return Err(SimplifyError::BadEpsilon);
    }
    if let Some(index) = samples
        .iter()
        .position(|s| !s.iter().all(|v| v.is_finite()))
    {
        return Err(SimplifyError::NonFinite { index });
    }
    Ok(())
}

/// The chord from `pa` to `pb`, `span` frames apart, as a change per frame.
#[inline]
fn chord_slope(pa: Sample, pb: Sample, span: f32) -> [f32; 3] {
    [
        (pb[0] - pa[0]) / span,
        (pb[1] - pa[1]) / span,
        (pb[2] - pa[2]) / span,
    ]
}

/// The squared deviation of `s`, `k` frames after the chord's start `pa`, from the chord of
/// slope `d` at the same time.
#[inline]
fn chord_dev2(s: Sample, pa: Sample, d: [f32; 3], k: f32) -> f32 {
    let e0 = s[0] - (pa[0] + d[0] * k);
    let e1 = s[1] - (pa[1] + d[1] * k);
    let e2 = s[2] - (pa[2] + d[2] * k);
    e0 * e0 + e1 * e1 + e2 * e2
}

/// The sample between `a` and `b` (exclusive) farthest from the chord `a`-`b` at the same time,
/// with its squared deviation; `None` when `b == a + 1`.
#[inline]
fn farthest(samples: &[Sample], a: usize, b: usize) -> Option<(usize, f32)> {
    let pa = samples[a];
    let d = chord_slope(pa, samples[b], (b - a) as f32);
    let mut best: Option<(usize, f32)> = None;
    for (off, s) in samples[a + 1..b].iter().enumerate() {
        let dev = chord_dev2(*s, pa, d, (off + 1) as f32);
        if best.is_none_or(|(_, b)| dev > b) {
            best = Some((a + 1 + off, dev));
        }
    }
    best
}

fn dp<S: KeyStore + ?Sized>(
    samples: &[Sample],
    epsilon: f32,
    out: &mut S,
) -> Result<usize, SimplifyError> {
    validate(samples, epsilon)?;
    let n = samples.len();
    let need = if n == 1 { 1 } else { 2 };
    if out.capacity() < need {
        return Err(SimplifyError::CapacityExceeded {
            what: Capacity::KeyPoints,
            capacity: out.capacity(),
        });
    }
    out.set(0, 0);
    if n == 1 {
        return Ok(1);
    }
    out.set(1, n - 1);
    let eps2 = epsilon * epsilon;
    let mut len = 2;
    let mut cursor = 0;
    while cursor + 1 < len {
        let (a, b) = (out.index(cursor), out.index(cursor + 1));
        match farthest(samples, a, b) {
            Some((k, dev)) if dev > eps2 => {
                if len == out.capacity() {
                    return Err(SimplifyError::CapacityExceeded {
                        what: Capacity::KeyPoints,
                        capacity: out.capacity(),
                    });
                }
                out.insert(cursor + 1, len, k);
                len += 1;
            }
            _ => cursor += 1,
        }
    }
    Ok(len)
}

/// The indices of the key points Douglas-Peucker keeps, in increasing order, written to `out`;
/// returns how many. The first and last index are always kept.
///
/// # Errors
/// [`SimplifyError::Empty`], [`SimplifyError::NonFinite`], [`SimplifyError::BadEpsilon`], and
/// [`SimplifyError::CapacityExceeded`] when `out` is too short.
///
/// ```
/// use morphmatch_core::simplify::key_indices;
/// let curve = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 50.0, 0.0], [3.0, 0.0, 0.0]];
/// let mut idx = [0u32; 4];
/// // Sample 1 is 25 from the chord 0-2 at its own time: under a tolerance of 30.
/// let k = key_indices(&curve, 30.0, &mut idx).unwrap();
/// assert_eq!(&idx[..k], &[0, 2, 3]);
/// ```
pub fn key_indices(
    samples: &[Sample],
    epsilon: f32,
    out: &mut [u32],
) -> Result<usize, SimplifyError> {
    dp(samples, epsilon, out)
}

/// Douglas-Peucker key points of one joint's series as features `<x, y, z, t, m>` written to
/// `out`; returns how many. `t` is normalised to [0, 1] over the series and masses sum to 1
/// (a single-sample series gives one feature with `t = 0`, `m = 1`).
///
/// # Errors
/// As [`key_indices`].
///
/// ```
/// use morphmatch_core::{simplify::simplify, Feature};
/// let curve = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 50.0, 0.0], [3.0, 0.0, 0.0]];
/// let mut f = [Feature::default(); 4];
/// let k = simplify(&curve, 30.0, &mut f).unwrap();
/// assert_eq!(k, 3);
/// assert_eq!(f[1].t, 2.0 / 3.0);
/// let total: f32 = f[..k].iter().map(|f| f.m).sum();
/// assert!((total - 1.0).abs() < 1e-6);
/// ```
pub fn simplify(
    samples: &[Sample],
    epsilon: f32,
    out: &mut [Feature],
) -> Result<usize, SimplifyError> {
    let k = dp(samples, epsilon, out)?;
    let scale = if samples.len() > 1 {
        1.0 / (samples.len() - 1) as f32
    } else {
        0.0
    };
    for f in out[..k].iter_mut() {
        let i = f.t as usize;
        f.p = samples[i];
        f.t = if i + 1 == samples.len() && i > 0 {
            1.0
        } else {
            i as f32 * scale
        };
    }
    assign_masses(&mut out[..k]);
    Ok(k)
}

/// Set the masses of features whose `t` are sorted and span [t_0, t_last]: each gets half of each
/// segment it ends, divided by the span, so the masses sum to 1. A single feature, or a zero span,
/// gets equal masses.
pub fn assign_masses(features: &mut [Feature]) {
    let k = features.len();
    if k == 0 {
        return;
    }
    let span = features[k - 1].t - features[0].t;
    if k == 1 || span.is_nan() || span <= 0.0 {
        let m = 1.0 / k as f32;
        features.iter_mut().for_each(|f| f.m = m);
        return;
    }
    for i in 0..k {
        let lo = features[i.saturating_sub(1)].t;
        let hi = features[(i + 1).min(k - 1)].t;
        features[i].m = 0.5 * (hi - lo) / span;
    }
}

/// Douglas-Peucker over the vertices of a polyline that already simplifies a curve (a stream's
/// key points, [`crate::incremental`]): `points[i].t` holds vertex i's frame offset from the
/// first (whole numbers, increasing), and the vertices batch DP would keep at `epsilon` if
/// they were the curve's samples are kept, in place, with `t` normalised to [0, 1] and masses
/// as [`simplify`]'s. Returns how many, and the work done (deviations computed).
///
/// When the vertices are every sample (offsets `0, 1, ..`), the features are [`simplify`]'s,
/// bit for bit: the same chord arithmetic at the same frame offsets. A vertex's deviation from
/// a chord is measured at its own time, so a curve within `e` of the polyline is within
/// `epsilon + e` of the result. Vertices are marked through their masses while it works. Does
/// not allocate or panic; offsets that are not finite or not increasing give an unspecified
/// subset of the points, never an out-of-bounds access.
#[inline(never)]
pub fn resimplify(points: &mut [Feature], epsilon: f32) -> (usize, u32) {
    let n = points.len();
    let mut work = 0u32;
    if n > 2 {
        let eps2 = epsilon * epsilon;
        for x in points.iter_mut() {
            x.m = 0.0;
        }
        points[0].m = 1.0;
        points[n - 1].m = 1.0;
        // The leftmost unfinished segment is split, or finished (as `dp`'s sweep).
        let mut a = 0;
        while a + 1 < n {
            let b = match points[a + 1..].iter().position(|f| f.m != 0.0) {
                Some(off) => a + 1 + off,
                None => n - 1,
            };
            let (ta, pa) = (points[a].t, points[a].p);
            let d = chord_slope(pa, points[b].p, points[b].t - ta);
            let (mut best, mut best_dev) = (0, f32::NEG_INFINITY);
            for (off, v) in points[a + 1..b].iter().enumerate() {
                let dev = chord_dev2(v.p, pa, d, v.t - ta);
                // The first NaN stands as `farthest`'s would (`dev > best` is false after it).
                if off == 0 || dev > best_dev {
                    (best, best_dev) = (a + 1 + off, dev);
                }
            }
            work = work.saturating_add((b - a) as u32);
            if b > a + 1 && best_dev > eps2 {
                points[best].m = 1.0;
            } else {
                a = b;
            }
        }
    }
    let last = points.last().map_or(0.0, |f| f.t);
    let first = points.first().map_or(0.0, |f| f.t);
    let scale = if last > first {
        1.0 / (last - first)
    } else {
        0.0
    };
    let mut k = 0;
    for i in 0..n {
        if n <= 2 || points[i].m != 0.0 {
            let mut f = points[i];
            f.t = if i + 1 == n && i > 0 {
                1.0
            } else {
                (f.t - first) * scale
            };
            points[k] = f;
            k += 1;
        }
    }
    assign_masses(&mut points[..k]);
    (k, work)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_ends_and_peak() {
        let s = [
            [0.0; 3],
            [0.0, 1.0, 0.0],
            [0.0, 30.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0; 3],
        ];
        let mut idx = [0u32; 5];
        let k = key_indices(&s, 15.0, &mut idx).unwrap();
        assert_eq!(&idx[..k], &[0, 2, 4]);
        // Sample 1 lies 14 from the chord 0-2 at its own time (15), so a tolerance of 10 keeps it.
        let k = key_indices(&s, 10.0, &mut idx).unwrap();
        assert_eq!(&idx[..k], &[0, 1, 2, 3, 4]);
    }

    #[test]
    fn deviation_is_at_same_time() {
        // A straight line in R^3 sampled at uneven speed is not "on the chord" in time.
        let s = [[0.0; 3], [90.0, 0.0, 0.0], [100.0, 0.0, 0.0]];
        let mut idx = [0u32; 3];
        assert_eq!(key_indices(&s, 10.0, &mut idx).unwrap(), 3);
        assert_eq!(key_indices(&s, 40.0, &mut idx).unwrap(), 2);
    }

    #[test]
    fn one_and_two_samples_are_all_kept() {
        let mut f = [Feature::default(); 2];
        assert_eq!(simplify(&[[1.0, 2.0, 3.0]], 10.0, &mut f).unwrap(), 1);
        assert_eq!(f[0], Feature::new([1.0, 2.0, 3.0], 0.0, 1.0));
        assert_eq!(simplify(&[[0.0; 3], [1.0; 3]], 10.0, &mut f).unwrap(), 2);
        assert_eq!((f[0].m, f[1].m, f[1].t), (0.5, 0.5, 1.0));
    }

    #[test]
    fn bad_inputs_give_their_errors() {
        let mut f = [Feature::default(); 2];
        assert_eq!(simplify(&[], 1.0, &mut f), Err(SimplifyError::Empty));
        assert_eq!(
            simplify(&[[0.0; 3], [f32::NAN, 0.0, 0.0]], 1.0, &mut f),
            Err(SimplifyError::NonFinite { index: 1 })
        );
        assert_eq!(
            simplify(&[[f32::INFINITY, 0.0, 0.0]], 1.0, &mut f),
            Err(SimplifyError::NonFinite { index: 0 })
        );
        assert_eq!(
            simplify(&[[0.0; 3]], f32::NAN, &mut f),
            Err(SimplifyError::BadEpsilon)
        );
        assert_eq!(
            simplify(&[[0.0; 3]], -1.0, &mut f),
            Err(SimplifyError::BadEpsilon)
        );
        let zig = [[0.0; 3], [100.0; 3], [0.0; 3]];
        assert_eq!(
            simplify(&zig, 1.0, &mut f),
            Err(SimplifyError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity: 2
            })
        );
        assert!(matches!(
            simplify(&zig, 1.0, &mut []),
            Err(SimplifyError::CapacityExceeded { capacity: 0, .. })
        ));
    }
}
