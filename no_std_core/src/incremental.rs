//! Incremental Douglas-Peucker over a live stream: epsilon-bounded key points of one joint's
//! curve, kept as frames arrive, and the features of any recent window.
//!
//! The simplifier is the "opening window" form of Douglas-Peucker's tolerance test: the curve
//! since the last key point is an open segment; each new sample is accepted if every sample of the
//! open segment lies within epsilon of the chord from the last key point to the new sample, with
//! the deviation measured at the same time exactly as in batch DP ([`crate::simplify`]).
//! Otherwise the previous sample becomes a key point and the open segment restarts from it. So
//! at any moment every sample lies within epsilon of the polyline through the key points and the
//! current sample, which is the guarantee batch DP gives; the key points themselves may differ
//! from those batch DP would pick on the same window.
//!
//! Work per frame is bounded independently of the window's length: the newest [`MAX_OPEN`]
//! samples of the open segment are tested exactly; older ones are folded into a box of admissible
//! chord slopes, per channel, at tolerance `epsilon / sqrt(3)` (a slope inside the box keeps each
//! channel within `epsilon / sqrt(3)`, so the sample within epsilon). The box is conservative: it
//! may end a segment a little earlier than the exact test would, never later. A joint that holds
//! still never gets a key point, however long it holds. No re-scan of the window ever happens.
//!
//! The exact test of the ring is usually shorter than the ring: an exact check that held leaves
//! a certificate (a radius of chord slopes around its own within which every sample it checked
//! still holds, with margins for f32 rounding), and while the new chord's slope stays inside it
//! only the samples added since are tested (at most 16 before a new exact check). The answer is
//! the exact test's, bit for bit (tested against it); on the Cortex-M example frames that only
//! take the frame in went from a median 11,120 to 7,560 instructions.
//!
//! [`Incremental::window`] gives the features of the window `[start, now]`: the key points inside
//! it plus the polyline's interpolated value at `start` and the current sample at `now`, with `t`
//! renormalised to the window and masses by the rule of batch DP ([`assign_masses`]).
//!
//! Storage: `P` key points (a ring; key points older than every window are overwritten) and
//! [`MAX_OPEN`] open samples. A window that reaches back past an overwritten key point is
//! [`StreamError::CapacityExceeded`], never a silently shortened window. No allocation, no panics.

use core::cmp::Ordering;

use crate::error::{Capacity, StreamError};
use crate::motion::{Feature, Sample};
use crate::simplify::{assign_masses, resimplify};

/// Open-segment samples tested exactly; older ones are summarised by a slope box.
pub const MAX_OPEN: usize = 64;

/// `1 / sqrt(3)`: a per-channel tolerance of `epsilon / sqrt(3)` keeps the 3-D deviation within
/// epsilon.
const INV_SQRT3: f32 = 0.577_350_26;

/// A key point: its frame number (counted from the stream's first frame) and sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KeyPoint {
    /// Frame number.
    pub frame: u64,
    /// The sample.
    pub p: Sample,
}

/// The incremental simplifier of one joint, with room for `P` key points.
#[derive(Debug, Clone)]
pub struct Incremental<const P: usize> {
    /// The key points' frames and samples, apart (a [`KeyPoint`] is padded to 24 bytes: 4 a
    /// key saved, 768 bytes of the 6-joint, 32-point microcontroller matcher).
    key_frames: [u64; P],
    key_samples: [Sample; P],
    /// Index of the oldest key point in `keys`, and how many are stored.
    head: usize,
    len: usize,
    /// Whether a key point was ever overwritten (windows before the oldest key are then lost).
    overwritten: bool,
    /// The newest samples of the open segment (frames after the last key point, up to the
    /// current one), a ring of [`MAX_OPEN`]; `open_len` counts every sample since the key.
    open: [Sample; MAX_OPEN],
    open_len: u64,
    /// Admissible chord slopes (per frame, per channel) left by open samples that scrolled out
    /// of the ring: `lo[c] <= slope[c] <= hi[c]`.
    slope_lo: Sample,
    slope_hi: Sample,
    /// The last exact check of the open segment that held: at chord slope `cert_d` (per
    /// frame), with tolerance `cert_eps2`, for open samples `1..=cert_len`, every chord slope
    /// within `cert_radius` of it holds for them too ([`Incremental::chord_holds`]). A radius
    /// below 0 (or NaN) certifies nothing.
    cert_d: Sample,
    cert_radius: f32,
    cert_eps2: f32,
    cert_len: u64,
    /// The largest channel magnitude of the key and the open samples since it (for the rounding
    /// margin of the certificate).
    magnitude: f32,
    /// The current (newest) frame number, once a sample has arrived.
    current: Option<u64>,
}

/// Open samples added since a certificate before a new exact check is made.
const CERT_TAIL: u64 = 16;

/// The rounding margin of a residual, per unit of magnitude: the residual `s - (a + d k)` and
/// its norm carry a few f32 roundings of numbers up to a few times the magnitude (2^-24 each);
/// 1e-6 is several times that.
const CERT_ROUNDING: f32 = 1e-6;

impl<const P: usize> Default for Incremental<P> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const P: usize> Incremental<P> {
    const VALID: () = assert!(
        P >= 2,
        "an incremental simplifier needs room for 2 key points"
    );

    /// An empty simplifier.
    pub const fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::VALID;
        Incremental {
            key_frames: [0; P],
            key_samples: [[0.0; 3]; P],
            head: 0,
            len: 0,
            overwritten: false,
            open: [[0.0; 3]; MAX_OPEN],
            open_len: 0,
            slope_lo: [f32::NEG_INFINITY; 3],
            slope_hi: [f32::INFINITY; 3],
            cert_d: [0.0; 3],
            cert_radius: -1.0,
            cert_eps2: 0.0,
            cert_len: 0,
            magnitude: 0.0,
            current: None,
        }
    }

    /// Forget everything (a new stream).
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// The key points stored, oldest first.
    pub fn keys(&self) -> impl Iterator<Item = KeyPoint> + '_ {
        (0..self.len).map(move |k| self.key(k))
    }

    /// The newest sample and its frame number.
    pub fn current(&self) -> Option<KeyPoint> {
        let frame = self.current?;
        let p = if self.open_len > 0 {
            self.open_at(self.open_len)
        } else {
            self.key(self.len - 1).p
        };
        Some(KeyPoint { frame, p })
    }

    fn key(&self, k: usize) -> KeyPoint {
        let i = (self.head + k) % P;
        KeyPoint {
            frame: self.key_frames[i],
            p: self.key_samples[i],
        }
    }

    fn push_key(&mut self, kp: KeyPoint) {
        if self.len == P {
            // Overwrite the oldest: windows reaching back past it are no longer exact.
            self.overwritten = true;
            self.head = (self.head + 1) % P;
            self.len -= 1;
        }
        let i = (self.head + self.len) % P;
        self.key_frames[i] = kp.frame;
        self.key_samples[i] = kp.p;
        self.len += 1;
    }

    /// Add the sample of frame `frame` (frame numbers must increase by one per call; a gap is
    /// treated as consecutive). `eps2` is the squared tolerance. The caller has checked that the
    /// sample is finite.
    pub fn push(&mut self, frame: u64, p: Sample, eps2: f32) {
        self.current = Some(frame);
        if self.len == 0 {
            self.push_key(KeyPoint { frame, p });
            self.magnitude = magnitude(&p);
            return;
        }
        if !self.chord_holds(p, eps2) {
            // The previous sample ends the segment.
            let prev = KeyPoint {
                frame: frame - 1,
                p: self.open_at(self.open_len),
            };
            self.push_key(prev);
            self.open_len = 0;
            self.slope_lo = [f32::NEG_INFINITY; 3];
            self.slope_hi = [f32::INFINITY; 3];
            self.cert_radius = -1.0;
            self.cert_len = 0;
            self.magnitude = magnitude(&prev.p);
        }
        self.magnitude = crate::float::max(self.magnitude, magnitude(&p));
        if self.open_len >= MAX_OPEN as u64 {
            // The oldest ring sample scrolls out: keep its constraint as a slope interval.
            let i = self.open_len + 1 - MAX_OPEN as u64;
            self.fold_into_box(i, eps2);
        }
        self.open_len += 1;
        self.open[(self.open_len % MAX_OPEN as u64) as usize] = p;
    }

    /// The open sample `i` frames after the last key point (1-based; must be in the ring).
    #[inline]
    fn open_at(&self, i: u64) -> Sample {
        self.open[(i % MAX_OPEN as u64) as usize]
    }

    /// Fold open sample `i`'s tolerance into the slope box.
    fn fold_into_box(&mut self, i: u64, eps2: f32) {
        let a = self.key(self.len - 1).p;
        let s = self.open_at(i);
        let k = frames_f32(i);
        let tol = crate::float::sqrtf(eps2) * INV_SQRT3;
        for c in 0..3 {
            let lo = (s[c] - a[c] - tol) / k;
            let hi = (s[c] - a[c] + tol) / k;
            self.slope_lo[c] = crate::float::max(self.slope_lo[c], lo);
            self.slope_hi[c] = crate::float::min(self.slope_hi[c], hi);
        }
    }

    /// Whether every open sample lies within epsilon of the chord from the last key point to `p`
    /// (which would be the next sample), at the same time: exactly for the ring, by the slope
    /// box for older samples.
    ///
    /// The exact test of the ring is shortened by a certificate: a sample `i` frames after the
    /// key sits `r` from a chord of slope `d0`, so from a chord of slope `d` it sits at most
    /// `r + i |d - d0|`; an exact check that held at `d0` therefore gives a radius around `d0`
    /// (the least `(epsilon - r - margins) / i`) within which every sample it checked holds,
    /// and later frames whose slope falls inside test only the samples added since. The margins
    /// cover the f32 rounding of the residuals, so the answer is the exact test's, bit for bit.
    fn chord_holds(&mut self, p: Sample, eps2: f32) -> bool {
        let a = self.key(self.len - 1).p;
        // The chord spans open_len + 1 frames; open sample i sits i frames after the key.
        let span = frames_f32(self.open_len + 1);
        let d = [
            (p[0] - a[0]) / span,
            (p[1] - a[1]) / span,
            (p[2] - a[2]) / span,
        ];
        if (0..3).any(|c| d[c] < self.slope_lo[c] || d[c] > self.slope_hi[c]) {
            return false;
        }
        let residual2 = |s: Sample, i: u64| {
            let k = frames_f32(i);
            let e0 = s[0] - (a[0] + d[0] * k);
            let e1 = s[1] - (a[1] + d[1] * k);
            let e2 = s[2] - (a[2] + d[2] * k);
            e0 * e0 + e1 * e1 + e2 * e2
        };
        let first = self.open_len.saturating_sub(MAX_OPEN as u64 - 1).max(1);
        let moved = (0..3)
            .map(|c| (d[c] - self.cert_d[c]) * (d[c] - self.cert_d[c]))
            .sum::<f32>();
        if eps2 == self.cert_eps2
            && self.open_len.saturating_sub(self.cert_len) <= CERT_TAIL
            && crate::float::sqrtf(moved) * (1.0 + CERT_ROUNDING) <= self.cert_radius
        {
            let from = (self.cert_len + 1).max(first);
            return (from..=self.open_len).all(|i| residual2(self.open_at(i), i) <= eps2);
        }
        // The exact test, and a new certificate when it holds.
        let eps = crate::float::sqrtf(eps2);
        let margin =
            3.0 * CERT_ROUNDING * (4.0 * crate::float::max(self.magnitude, magnitude(&p)) + eps);
        let mut radius = f32::INFINITY;
        for i in first..=self.open_len {
            let r2 = residual2(self.open_at(i), i);
            // Above the tolerance, or NaN: the chord fails.
            if !matches!(
                r2.partial_cmp(&eps2),
                Some(Ordering::Less | Ordering::Equal)
            ) {
                self.cert_radius = -1.0;
                return false;
            }
            let room = (eps - crate::float::sqrtf(r2) - margin) / frames_f32(i);
            radius = if room < radius { room } else { radius };
        }
        self.cert_d = d;
        self.cert_radius = radius;
        self.cert_eps2 = eps2;
        self.cert_len = self.open_len;
        true
    }

    /// The simplified curve's value at `frame`, from stored key `lo`, the last vertex at or
    /// before it, and the next vertex (the next key before the end point `cur`, or `cur`).
    fn interpolate(&self, lo: usize, frame: u64, cur: KeyPoint) -> Sample {
        let a = self.key(lo);
        let b = if lo + 1 < self.len && self.key(lo + 1).frame < cur.frame {
            self.key(lo + 1)
        } else {
            cur
        };
        if a.frame == frame || b.frame == a.frame {
            return a.p;
        }
        let s = frames_f32(frame - a.frame) / frames_f32(b.frame - a.frame);
        [
            a.p[0] + (b.p[0] - a.p[0]) * s,
            a.p[1] + (b.p[1] - a.p[1]) * s,
            a.p[2] + (b.p[2] - a.p[2]) * s,
        ]
    }

    /// The checks of a window `[start, end]` (as [`Incremental::window_to`]'s errors), and the
    /// last stored key at or before `start`, found by bisection (O(log P)).
    fn reach(&self, start: u64, end: &KeyPoint) -> Result<usize, StreamError> {
        let cur = self.current.ok_or(StreamError::NotEnoughFrames)?;
        if end.frame > cur {
            return Err(StreamError::NotEnoughFrames);
        }
        let first = self.key(0).frame;
        if start < first && self.overwritten {
            // The polyline before the oldest stored key point is gone.
            return Err(StreamError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity: P,
            });
        }
        if start < first || start >= end.frame {
            return Err(StreamError::NotEnoughFrames);
        }
        // Key 0 is at or before `start`, by the checks above: bisect for the last such key
        // (`lo` at or before `start`, `hi` after it or past the end).
        let (mut lo, mut hi) = (0, self.len);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if self.key_frames[(self.head + mid) % P] <= start {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(lo)
    }

    /// The current frame and its sample, as an end point for [`Incremental::window_to`].
    fn now(&self) -> Result<KeyPoint, StreamError> {
        self.current().ok_or(StreamError::NotEnoughFrames)
    }

    /// The length of the simplified curve over the window `[start, now]`, and its number of
    /// points: the polyline through the window's features ([`Incremental::window`]'s points, in
    /// order), without building them. Steps that are not finite count 0. The same number, bit
    /// for bit, as summing the features' steps.
    ///
    /// # Errors
    /// As [`Incremental::window`], except that no output can be too small.
    pub fn path_length(&self, start: u64) -> Result<(f32, usize), StreamError> {
        self.path_length_to(start, &self.now()?)
    }

    /// [`Incremental::path_length`] over the window `[start, end.frame]` that ended at an earlier
    /// frame (see [`Incremental::window_to`]).
    ///
    /// # Errors
    /// As [`Incremental::window_to`], except that no output can be too small.
    pub fn path_length_to(&self, start: u64, end: &KeyPoint) -> Result<(f32, usize), StreamError> {
        let lo = self.reach(start, end)?;
        let cur = *end;
        let mut path = 0.0f32;
        let mut step = |a: &Sample, b: &Sample| {
            let d = (0..3).map(|c| (b[c] - a[c]) * (b[c] - a[c])).sum::<f32>();
            let s = crate::float::sqrtf(d);
            if s.is_finite() {
                path += s;
            }
        };
        let mut prev = self.interpolate(lo, start, cur);
        let mut points = 2;
        for k in lo + 1..self.len {
            let kp = self.key(k);
            if kp.frame >= cur.frame {
                break;
            }
            step(&prev, &kp.p);
            prev = kp.p;
            points += 1;
        }
        step(&prev, &cur.p);
        Ok((path, points))
    }

    /// The features of the window `[start, now]` (frame numbers, `now` the current frame) into
    /// `out`: the polyline's value at `start`, the key points strictly inside, and the current
    /// sample, `t` renormalised to [0, 1] over the window and masses summing to 1. Returns how
    /// many.
    ///
    /// # Errors
    /// [`StreamError::NotEnoughFrames`] when the stream has no frame at `start` yet or the window
    /// is shorter than 2 frames; [`StreamError::CapacityExceeded`] when `out` is too small or a
    /// key point the window needs was overwritten.
    pub fn window(&self, start: u64, out: &mut [Feature]) -> Result<usize, StreamError> {
        self.window_to(start, &self.now()?, out)
    }

    /// The features the window `[start, end.frame]` had when `end.frame` was the current frame,
    /// `end.p` the sample given for it then (a matcher whose evaluation lags the stream keeps
    /// it): the same features, bit for bit, as [`Incremental::window`] computed at that frame.
    /// Key points are only ever added at or after the frame before the current one, so those
    /// before `end.frame` never change; the polyline's value at `start` is taken towards the
    /// end point, as it was then.
    ///
    /// # Errors
    /// As [`Incremental::window`]; also [`StreamError::NotEnoughFrames`] for an end after the
    /// current frame.
    pub fn window_to(
        &self,
        start: u64,
        end: &KeyPoint,
        out: &mut [Feature],
    ) -> Result<usize, StreamError> {
        let n = self.points_to(start, end, frames_f32(end.frame - start), out)?;
        assign_masses(&mut out[..n]);
        Ok(n)
    }

    /// [`Incremental::window_to`]'s points simplified again by Douglas-Peucker at `epsilon`
    /// ([`resimplify`]: the key points batch DP would keep if the window's points were its
    /// samples), for a simplifier run at a fraction of `epsilon` (`MatcherConfig::refine`).
    /// Every sample of the window is within `epsilon` plus the simplifier's tolerance of the
    /// result. Returns how many features, and the work ([`resimplify`]'s).
    ///
    /// # Errors
    /// As [`Incremental::window_to`].
    pub fn refined_window_to(
        &self,
        start: u64,
        end: &KeyPoint,
        epsilon: f32,
        out: &mut [Feature],
    ) -> Result<(usize, u32), StreamError> {
        // Offsets divided by 1, exactly: whole frames, as `resimplify` takes them.
        let n = self.points_to(start, end, 1.0, out)?;
        Ok(resimplify(&mut out[..n], epsilon))
    }

    /// The window's points (the polyline's value at `start`, the key points strictly inside,
    /// the end point) into `out`, `t` their frame offsets from `start` divided by `span`,
    /// masses 0.
    #[inline(always)]
    fn points_to(
        &self,
        start: u64,
        end: &KeyPoint,
        span: f32,
        out: &mut [Feature],
    ) -> Result<usize, StreamError> {
        let lo = self.reach(start, end)?;
        let cur = *end;
        let cap = out.len();
        let mut n = 0;
        let mut put = |frame: u64, p: Sample| -> Result<(), StreamError> {
            let slot = out.get_mut(n).ok_or(StreamError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity: cap,
            })?;
            *slot = Feature::new(p, frames_f32(frame - start) / span, 0.0);
            n += 1;
            Ok(())
        };
        put(start, self.interpolate(lo, start, cur))?;
        for k in lo + 1..self.len {
            let kp = self.key(k);
            if kp.frame >= cur.frame {
                break;
            }
            put(kp.frame, kp.p)?;
        }
        put(cur.frame, cur.p)?;
        Ok(n)
    }
}

/// The largest magnitude of a sample's channels (NaN never: the caller checked the sample).
fn magnitude(p: &Sample) -> f32 {
    use crate::float::max;
    max(max(p[0].abs(), p[1].abs()), p[2].abs())
}

/// A count of frames as f32, the same value as `d as f32`: through u32 when it fits, which is one
/// instruction on a 32-bit FPU (a u64 conversion is a software routine there).
#[inline]
fn frames_f32(d: u64) -> f32 {
    crate::float::u64_to_f32(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dev(p: Sample, a: Sample, b: Sample, s: f32) -> f32 {
        let mut d = 0.0;
        for c in 0..3 {
            let e = p[c] - (a[c] + (b[c] - a[c]) * s);
            d += e * e;
        }
        crate::float::sqrtf(d)
    }

    /// The open-segment test without the certificate: every ring sample checked exactly.
    fn exact_holds<const P: usize>(inc: &Incremental<P>, p: Sample, eps2: f32) -> bool {
        let a = inc.key(inc.len - 1).p;
        let span = (inc.open_len + 1) as f32;
        let d = [
            (p[0] - a[0]) / span,
            (p[1] - a[1]) / span,
            (p[2] - a[2]) / span,
        ];
        if (0..3).any(|c| d[c] < inc.slope_lo[c] || d[c] > inc.slope_hi[c]) {
            return false;
        }
        let first = inc.open_len.saturating_sub(MAX_OPEN as u64 - 1).max(1);
        (first..=inc.open_len).all(|i| {
            let s = inc.open_at(i);
            let k = i as f32;
            let e0 = s[0] - (a[0] + d[0] * k);
            let e1 = s[1] - (a[1] + d[1] * k);
            let e2 = s[2] - (a[2] + d[2] * k);
            e0 * e0 + e1 * e1 + e2 * e2 <= eps2
        })
    }

    #[test]
    fn the_certificate_gives_the_exact_tests_answer() {
        let mut rng = crate::test_rng::Rng(0x9e37_79b9_7f4a_7c15);
        let mut rnd = move || rng.f() - 0.5;
        let (mut shortened, mut pushes) = (0u64, 0u64);
        // Smooth motion, jitter near epsilon, large unwrapped offsets, long still spans.
        for (offset, step, noise, eps) in [
            (0.0f32, 0.5f32, 0.05f32, 2.0f32),
            (0.0, 2.0, 1.5, 2.0),
            (20_000.0, 0.3, 0.2, 1.0),
            (-500.0, 0.0, 0.9, 1.0),
            (90.0, 0.05, 0.0, 0.5),
        ] {
            let mut inc = Incremental::<64>::new();
            let mut x = [offset; 3];
            let mut v = [0.0f32; 3];
            for frame in 0..6000u64 {
                for c in 0..3 {
                    v[c] = 0.98 * v[c] + step * rnd();
                    x[c] += v[c];
                }
                let p = [0, 1, 2].map(|c| x[c] + noise * rnd());
                let eps2 = eps * eps;
                if inc.len > 0 {
                    let want = exact_holds(&inc, p, eps2);
                    let before = inc.cert_radius;
                    assert_eq!(inc.chord_holds(p, eps2), want, "frame {frame}");
                    shortened += u64::from(before >= 0.0 && inc.cert_radius == before);
                }
                inc.push(frame, p, eps2);
                pushes += 1;
            }
        }
        // The certificate does shorten the test.
        assert!(shortened > pushes / 10, "{shortened} of {pushes}");
    }

    /// Window features `f` of `samples` (frame `frame` the last): times from 0 to 1, masses
    /// summing to 1, and every sample within `tol` of the piecewise-linear features at its time.
    fn assert_window_holds(f: &[Feature], samples: &[Sample], tol: f32, frame: usize) {
        let n = f.len();
        assert_eq!((f[0].t, f[n - 1].t), (0.0, 1.0));
        let total: f32 = f.iter().map(|f| f.m).sum();
        assert!((total - 1.0).abs() < 1e-5);
        let span = (samples.len() - 1) as f32;
        for (k, s) in samples.iter().enumerate() {
            let t = k as f32 / span;
            let seg = f.windows(2).find(|w| w[0].t <= t && t <= w[1].t).unwrap();
            let u = if seg[1].t > seg[0].t {
                (t - seg[0].t) / (seg[1].t - seg[0].t)
            } else {
                0.0
            };
            assert!(
                dev(*s, seg[0].p, seg[1].p, u) <= tol * 1.001 + 1e-4,
                "frame {frame} sample {k}"
            );
        }
    }

    #[test]
    fn every_sample_within_epsilon_of_the_window_curve() {
        let eps = 2.0f32;
        let mut inc = Incremental::<256>::new();
        let series: std::vec::Vec<Sample> = (0..400)
            .map(|i| {
                let t = i as f32 * 0.05;
                [
                    10.0 * libm::sinf(t),
                    5.0 * libm::cosf(2.3 * t),
                    (i % 37) as f32 * 0.1,
                ]
            })
            .collect();
        let mut out = [Feature::default(); 256];
        for (i, &s) in series.iter().enumerate() {
            inc.push(i as u64, s, eps * eps);
            if i < 60 {
                continue;
            }
            let start = (i - 60) as u64;
            let n = inc.window(start, &mut out).unwrap();
            // Every sample of the window lies within eps of the piecewise-linear features.
            assert_window_holds(&out[..n], &series[start as usize..=i], eps, i);
        }
    }

    #[test]
    fn refined_windows_hold_every_sample_within_epsilon_and_its_fraction() {
        // Simplified at a quarter of epsilon, each window simplified again at epsilon.
        let (eps, f) = (2.0f32, 0.25f32);
        let mut inc = Incremental::<256>::new();
        let series: std::vec::Vec<Sample> = (0..400)
            .map(|i| {
                let t = i as f32 * 0.05;
                [10.0 * libm::sinf(t), 5.0 * libm::cosf(2.3 * t), 0.0]
            })
            .collect();
        let (mut out, mut plain) = ([Feature::default(); 256], [Feature::default(); 256]);
        let (mut refined_points, mut fine_points) = (0usize, 0usize);
        for (i, &s) in series.iter().enumerate() {
            inc.push(i as u64, s, (f * eps) * (f * eps));
            if i < 60 {
                continue;
            }
            let start = (i - 60) as u64;
            let end = inc.now().unwrap();
            let (n, work) = inc.refined_window_to(start, &end, eps, &mut out).unwrap();
            let m = inc.window_to(start, &end, &mut plain).unwrap();
            assert!(n <= m && work as usize >= m - 2);
            refined_points += n;
            fine_points += m;
            assert_window_holds(&out[..n], &series[start as usize..=i], (1.0 + f) * eps, i);
        }
        // The refinement does drop the finer simplifier's extra points.
        assert!(
            4 * refined_points < 3 * fine_points,
            "{refined_points} of {fine_points}"
        );
    }

    #[test]
    fn path_length_is_the_motion_of_the_window_features() {
        let mut inc = Incremental::<64>::new();
        let mut out = [Feature::default(); 64];
        for i in 0..300u64 {
            let t = i as f32 * 0.07;
            inc.push(i, [20.0 * libm::sinf(t), (i % 23) as f32, 3.0], 1.0);
            for back in [1u64, 7, 40, 120] {
                let Some(start) = i.checked_sub(back) else {
                    continue;
                };
                let (path, points) = inc.path_length(start).unwrap();
                let n = inc.window(start, &mut out).unwrap();
                let sets = [out];
                let want = crate::matcher::motion(&sets, &[n], &[1.0]);
                assert_eq!(path.to_bits(), want.to_bits(), "frame {i} back {back}");
                assert_eq!(points, n);
            }
        }
        // The same errors as a window's.
        assert_eq!(inc.path_length(299), Err(StreamError::NotEnoughFrames));
        assert_eq!(
            Incremental::<4>::new().path_length(0),
            Err(StreamError::NotEnoughFrames)
        );
    }

    #[test]
    fn a_window_ending_earlier_has_the_features_it_had_then() {
        let mut inc = Incremental::<64>::new();
        let mut out = [Feature::default(); 64];
        let mut late = [Feature::default(); 64];
        // The features and path of windows ending at each frame, as computed then.
        let mut then: Vec<(u64, u64, KeyPoint, Vec<Feature>, f32)> = Vec::new();
        for i in 0..400u64 {
            let t = i as f32 * 0.05;
            let p = [
                30.0 * libm::sinf(t),
                10.0 * libm::cosf(2.3 * t),
                (i % 37) as f32,
            ];
            inc.push(i, p, 1.0);
            let now = inc.current().unwrap();
            assert_eq!(now, KeyPoint { frame: i, p });
            for back in [1u64, 9, 60, 150] {
                let Some(start) = i.checked_sub(back) else {
                    continue;
                };
                let n = inc.window(start, &mut out).unwrap();
                let path = inc.path_length(start).unwrap().0;
                then.push((i, start, now, out[..n].to_vec(), path));
            }
            // Windows that ended up to 24 frames ago: the same bits now.
            for (end, start, kp, want, path) in &then {
                if i - end > 24 {
                    continue;
                }
                let n = inc.window_to(*start, kp, &mut late).unwrap();
                assert_eq!(&late[..n], &want[..], "frame {i}, window {start}..{end}");
                let got = inc.path_length_to(*start, kp).unwrap().0;
                assert_eq!(
                    got.to_bits(),
                    path.to_bits(),
                    "frame {i}, window {start}..{end}"
                );
            }
        }
        let future = KeyPoint {
            frame: 400,
            p: [0.0; 3],
        };
        assert_eq!(
            inc.window_to(390, &future, &mut late),
            Err(StreamError::NotEnoughFrames)
        );
    }

    #[test]
    fn overwritten_key_points_are_an_error() {
        let mut inc = Incremental::<4>::new();
        for i in 0..50u64 {
            // A zig-zag: every sample is a key point.
            inc.push(i, [if i % 2 == 0 { 0.0 } else { 100.0 }, 0.0, 0.0], 1.0);
        }
        let mut out = [Feature::default(); 8];
        assert!(inc.window(47, &mut out).is_ok());
        assert_eq!(
            inc.window(40, &mut out),
            Err(StreamError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity: 4
            })
        );
        assert_eq!(inc.window(49, &mut out), Err(StreamError::NotEnoughFrames));
    }

    #[test]
    fn still_and_straight_segments_get_no_key_points() {
        let mut inc = Incremental::<8>::new();
        for i in 0..1000u64 {
            inc.push(i, [5.0, -3.0, 1.0], 0.01);
        }
        assert_eq!(inc.keys().count(), 1);
        let mut inc = Incremental::<8>::new();
        for i in 0..1000u64 {
            inc.push(i, [i as f32 * 0.5, 0.0, 2.0], 0.01);
        }
        assert_eq!(inc.keys().count(), 1);
        // A bend after the ring has scrolled: the slope box ends the segment.
        for i in 1000..1100u64 {
            inc.push(i, [500.0 - (i - 1000) as f32 * 0.5, 0.0, 2.0], 0.01);
        }
        assert_eq!(inc.keys().count(), 2);
        assert_eq!(inc.keys().nth(1).unwrap().frame, 1000);
    }
}
