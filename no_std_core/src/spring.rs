//! SPRING: streaming subsequence DTW of a stream against a template (Sakurai, Faloutsos,
//! Yamamuro, "Stream Monitoring under the Time Warping Distance", ICDE 2007): the second metric
//! of the matcher, the baseline the EMD matcher is compared with (docs/design.md, "Baselines").
//!
//! For a template `y_1..y_m` and a stream `x_1, x_2, ...`, the subsequence distance of
//! `x[ts..=te]` is the DTW `D(x[ts..=te], y)` (the sum of the frame distances along the best
//! warping path, no normalisation, as in [`crate::dtw`]). SPRING keeps the *subsequence time
//! warping matrix* (STWM, the paper's eq. 5-6) one column at a time: with a star-padded
//! `d(t, 0) = 0`,
//!
//! ```text
//! d(t, i) = |x_t - y_i| + min(d(t, i-1), d(t-1, i-1), d(t-1, i))
//! s(t, i) = the start of the predecessor chosen (s(t, 0) = t)
//! ```
//!
//! so `d(t, m)` is the best distance of a subsequence ending at `t` and `s(t, m)` its start. The
//! report rule (the paper's Fig. 4): the best candidate `d_min` (with `ts`, `te`) is kept while
//! `d(t, m) <= threshold` improves it; it is reported as soon as no cell of the column can still
//! lead to a better overlapping match (every `d(t, i) >= d_min` or `s(t, i) > te`), and the cells
//! whose paths overlap it are then reset to infinity, so overlapping subsequences are never
//! reported twice. The paper proves the reported subsequences are the best of their overlapping
//! groups; in particular the globally best subsequence under the threshold is always reported.
//!
//! The frame distance is the caller's: [`Spring::step`] takes it as a closure over the template
//! frame index, [`Spring::push`] uses the weighted per-joint Euclidean distance of
//! [`FrameMetric`] (circular for angle joints) against a frame-major template.
//!
//! # Cost, memory, panics
//!
//! O(m) distance evaluations and O(m) work per stream frame; the state is two distance and two
//! start columns of `M` entries each (`M · 24` bytes), swapped by index, nothing else. Nothing
//! allocates; no input panics: a bad distance is an error and leaves the state unchanged.

use crate::dtw::FrameMetric;
use crate::error::SpringError;
use crate::motion::Sample;

/// A reported match: the best subsequence of its overlapping group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringMatch {
    /// The DTW distance of the subsequence to the template.
    pub distance: f32,
    /// Its first stream frame (frames count from 0 at the first [`Spring::step`]).
    pub start: u64,
    /// Its last stream frame.
    pub end: u64,
    /// The frame at which it was reported (at or after `end`).
    pub decided: u64,
}

/// The SPRING state for a template of up to `M` frames.
///
/// ```
/// use morphmatch_core::spring::Spring;
/// // Template 1, 2, 3 (scalar frames), threshold 0.5.
/// let y = [1.0f32, 2.0, 3.0];
/// let mut s = Spring::<8>::new(3, 0.5).unwrap();
/// let mut found = None;
/// for x in [0.0f32, 0.0, 1.0, 2.0, 2.0, 3.0, 0.0, 0.0] {
///     if let Some(m) = s.step(|i| (x - y[i]).abs()).unwrap() {
///         found = Some(m);
///     }
/// }
/// let m = found.unwrap();
/// assert_eq!((m.distance, m.start, m.end), (0.0, 2, 5));
/// assert_eq!(m.decided, 6); // the first frame after which no overlapping path could do better
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Spring<const M: usize> {
    len: usize,
    threshold: f32,
    d: [[f32; M]; 2],
    s: [[u64; M]; 2],
    /// Which of the two columns holds `d(t-1, .)`.
    cur: usize,
    /// Frames taken in.
    t: u64,
    dmin: f32,
    ts: u64,
    te: u64,
}

impl<const M: usize> Default for Spring<M> {
    /// An inactive state (a template of no frames): [`Spring::step`] never reports.
    fn default() -> Self {
        Spring {
            len: 0,
            threshold: 0.0,
            d: [[f32::INFINITY; M]; 2],
            s: [[0; M]; 2],
            cur: 0,
            t: 0,
            dmin: f32::INFINITY,
            ts: 0,
            te: 0,
        }
    }
}

impl<const M: usize> Spring<M> {
    /// A state for a template of `len` frames reporting matches at or under `threshold`
    /// (`f32::INFINITY`: every group's best).
    ///
    /// # Errors
    /// [`SpringError::EmptyTemplate`], [`SpringError::CapacityExceeded`] when `len > M`,
    /// [`SpringError::BadThreshold`] for NaN or a negative threshold.
    pub fn new(len: usize, threshold: f32) -> Result<Self, SpringError> {
        if len == 0 {
            return Err(SpringError::EmptyTemplate);
        }
        if len > M {
            return Err(SpringError::CapacityExceeded { capacity: M });
        }
        if threshold.is_nan() || threshold < 0.0 {
            return Err(SpringError::BadThreshold);
        }
        Ok(Spring {
            len,
            threshold,
            ..Self::default()
        })
    }

    /// Template frames.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the template has no frames (an inactive state).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The threshold.
    pub fn threshold(&self) -> f32 {
        self.threshold
    }

    /// Frames taken in so far.
    pub fn frames(&self) -> u64 {
        self.t
    }

    /// Forget the stream (the template and threshold stay).
    pub fn reset(&mut self) {
        *self = Spring {
            len: self.len,
            threshold: self.threshold,
            ..Self::default()
        };
    }

    /// The candidate not yet reported, if any: the best subsequence under the threshold since
    /// the last report.
    pub fn pending(&self) -> Option<SpringMatch> {
        (self.dmin <= self.threshold && self.dmin.is_finite()).then_some(SpringMatch {
            distance: self.dmin,
            start: self.ts,
            end: self.te,
            decided: self.t.saturating_sub(1),
        })
    }

    /// End of stream: report the pending candidate (and forget it).
    pub fn finish(&mut self) -> Option<SpringMatch> {
        let m = self.pending();
        self.dmin = f32::INFINITY;
        m
    }

    /// Take in one stream frame, given `dist(i)`, its distance to template frame `i` (0-based,
    /// `i < len`). Returns the match this frame decided, if any.
    ///
    /// # Errors
    /// [`SpringError::BadDistance`] when a distance is NaN, negative or infinite: the frame is
    /// not taken in.
    pub fn step(
        &mut self,
        mut dist: impl FnMut(usize) -> f32,
    ) -> Result<Option<SpringMatch>, SpringError> {
        let m = self.len;
        if m == 0 {
            return Ok(None);
        }
        let t = self.t;
        let (prev, next) = (self.cur, 1 - self.cur);
        // Column t into `next`, from column t-1 in `prev` (the STWM, eq. 5-6).
        let (mut left_d, mut left_s) = (0.0f32, t);
        for i in 0..m {
            let c = dist(i);
            if !(c.is_finite() && c >= 0.0) {
                return Err(SpringError::BadDistance { frame: i });
            }
            let (diag_d, diag_s) = if i == 0 {
                (0.0, t)
            } else {
                (self.d[prev][i - 1], self.s[prev][i - 1])
            };
            let (up_d, up_s) = (self.d[prev][i], self.s[prev][i]);
            // Ties prefer the later start: the shorter of equally good subsequences.
            let (mut bd, mut bs) = (left_d, left_s);
            if diag_d < bd || (diag_d == bd && diag_s > bs) {
                (bd, bs) = (diag_d, diag_s);
            }
            if up_d < bd || (up_d == bd && up_s > bs) {
                (bd, bs) = (up_d, up_s);
            }
            let d = c + bd;
            self.d[next][i] = d;
            self.s[next][i] = bs;
            (left_d, left_s) = (d, bs);
        }
        self.cur = next;
        self.t = t + 1;
        let mut out = None;
        if self.dmin <= self.threshold {
            let (d, s) = (&self.d[next][..m], &self.s[next][..m]);
            let done = d
                .iter()
                .zip(s)
                .all(|(&di, &si)| di >= self.dmin || si > self.te);
            if done {
                out = Some(SpringMatch {
                    distance: self.dmin,
                    start: self.ts,
                    end: self.te,
                    decided: t,
                });
                self.dmin = f32::INFINITY;
                for (di, &si) in self.d[next][..m].iter_mut().zip(&self.s[next][..m]) {
                    if si <= self.te {
                        *di = f32::INFINITY;
                    }
                }
            }
        }
        let dm = self.d[next][m - 1];
        if dm <= self.threshold && dm < self.dmin {
            self.dmin = dm;
            self.ts = self.s[next][m - 1];
            self.te = t;
        }
        Ok(out)
    }

    /// Take in one stream frame (`metric.joints()` samples) against a frame-major template
    /// (`len × joints` samples) under the weighted per-joint Euclidean distance.
    ///
    /// # Errors
    /// [`SpringError::BadMetric`], [`SpringError::JointCountMismatch`] when the frame or the
    /// template does not fit the metric and the length, [`SpringError::BadDistance`] for
    /// non-finite samples.
    ///
    /// ```
    /// use morphmatch_core::{spring::Spring, FrameMetric, JointKind};
    /// let metric = FrameMetric::new(&[1.0], &[JointKind::Angle]);
    /// let tpl = [[10.0, 0.0, 0.0], [20.0, 0.0, 0.0]];
    /// let mut s = Spring::<4>::new(2, 1.0).unwrap();
    /// let mut hits = 0;
    /// for x in [0.0, 10.0, 20.0, 0.0] {
    ///     hits += s.push(&[[x, 0.0, 0.0]], &tpl, &metric).unwrap().is_some() as u32;
    /// }
    /// assert_eq!(hits, 1);
    /// ```
    pub fn push(
        &mut self,
        frame: &[Sample],
        template: &[Sample],
        metric: &FrameMetric<'_>,
    ) -> Result<Option<SpringMatch>, SpringError> {
        let j = metric.validate().map_err(|_| SpringError::BadMetric)?;
        if frame.len() != j || Some(template.len()) != self.len.checked_mul(j) {
            return Err(SpringError::JointCountMismatch);
        }
        self.step(|i| {
            template
                .get(i * j..(i + 1) * j)
                .map_or(f32::NAN, |y| metric.frame_distance(frame, y))
        })
    }
}
