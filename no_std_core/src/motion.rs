//! The motion model: samples, frames, timestamps, key-point features, and angle arithmetic.
//!
//! A motion is J joints, each a point `p(t)` in R^3 per frame: an Euler rotation in degrees (BVH,
//! AMC), a position, or three sensor axes; a joint with fewer than three channels pads with 0
//! (docs/design.md, "Motion"). What a joint's numbers mean is told by its [`JointKind`]:
//! angles are unwrapped within a clip ([`unwrap_angles`], [`AngleUnwrapper`]) and compared modulo
//! 360 between clips ([`wrap180`]); linear channels use plain differences.
//!
//! Nothing here allocates or panics.

/// One joint's sample at one frame: three channels (x, y, z).
pub type Sample = [f32; 3];

/// What a joint's three channels hold, which decides how two samples are compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JointKind {
    /// Euler angles in degrees: unwrapped within a clip, differences taken modulo 360 into
    /// [-180, 180) between clips, so a 360-degree offset between two takes costs nothing.
    #[default]
    Angle,
    /// Positions, velocities or sensor axes: plain differences.
    Linear,
}

impl JointKind {
    /// The difference `a - b` under this kind: modulo 360 into [-180, 180) for angles, plain
    /// otherwise.
    #[inline]
    pub fn diff(self, a: f32, b: f32) -> f32 {
        match self {
            JointKind::Angle => wrap180(a - b),
            JointKind::Linear => a - b,
        }
    }
}

/// A point in time, in microseconds since an origin the caller chooses (like smoltcp's
/// `Instant`): the core has no clock, time comes in with each frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Instant {
    micros: i64,
}

impl Instant {
    /// The origin.
    pub const ZERO: Instant = Instant { micros: 0 };

    /// An instant `micros` microseconds after the origin.
    pub const fn from_micros(micros: i64) -> Self {
        Instant { micros }
    }

    /// An instant `millis` milliseconds after the origin (saturating).
    pub const fn from_millis(millis: i64) -> Self {
        Instant {
            micros: millis.saturating_mul(1000),
        }
    }

    /// Microseconds since the origin.
    pub const fn micros(self) -> i64 {
        self.micros
    }

    /// Seconds since the origin, as `f64`.
    pub fn as_secs_f64(self) -> f64 {
        self.micros as f64 * 1e-6
    }
}

/// One frame of a motion: a timestamp and one [`Sample`] per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame<'a> {
    /// When the frame was captured.
    pub time: Instant,
    /// One sample per joint, in the motion's joint order.
    pub joints: &'a [Sample],
}

/// A key point of a simplified joint curve: the paper's feature `<x, y, z, t, m>`.
///
/// `t` is time normalised to [0, 1] over the clip (or window); `m`, the mass, is the share of the
/// duration the key point stands for (half of each segment it ends), so a joint's masses sum to 1.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Feature {
    /// The sample's three channels.
    pub p: Sample,
    /// Normalised time in [0, 1].
    pub t: f32,
    /// Mass: the share of the duration this key point stands for.
    pub m: f32,
}

impl Feature {
    /// A feature from its parts.
    pub const fn new(p: Sample, t: f32, m: f32) -> Self {
        Feature { p, t, m }
    }

    /// Whether every field is finite.
    pub fn is_finite(&self) -> bool {
        self.p.iter().all(|v| v.is_finite()) && self.t.is_finite() && self.m.is_finite()
    }
}

/// `d` reduced modulo 360 into [-180, 180). NaN and infinities give NaN.
#[inline]
pub fn wrap180(d: f32) -> f32 {
    if (-180.0..180.0).contains(&d) {
        return d;
    }
    let r = d - 360.0 * libm::floorf((d + 180.0) / 360.0);
    // Rounding can land exactly on +180 for inputs just below a multiple of 360 plus 180.
    if r >= 180.0 {
        r - 360.0
    } else {
        r
    }
}

/// Incremental unwrapping of one angle channel: each value is moved by a multiple of 360 so that it
/// lies within 180 degrees of the previous output, so a crossing of +-180 is not a 360-degree jump
/// and Douglas-Peucker sees a continuous curve (docs/design.md, "Angles").
///
/// Non-finite inputs pass through unchanged and do not disturb the state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AngleUnwrapper {
    prev: Option<f32>,
}

impl AngleUnwrapper {
    /// A fresh unwrapper: its first value passes through unchanged.
    pub const fn new() -> Self {
        AngleUnwrapper { prev: None }
    }

    /// The unwrapped value of the next raw angle `v`.
    #[inline]
    pub fn next(&mut self, v: f32) -> f32 {
        if !v.is_finite() {
            return v;
        }
        let out = match self.prev {
            None => v,
            Some(p) => p + wrap180(v - p),
        };
        self.prev = Some(out);
        out
    }

    /// Forget the history.
    pub fn reset(&mut self) {
        self.prev = None;
    }
}

/// Unwrap one angle channel in place (see [`AngleUnwrapper`]).
pub fn unwrap_angles(values: &mut [f32]) {
    let mut u = AngleUnwrapper::new();
    for v in values {
        *v = u.next(*v);
    }
}

/// Unwrap every channel of a joint's series in place.
pub fn unwrap_samples(samples: &mut [Sample]) {
    let mut u = [AngleUnwrapper::new(); 3];
    for s in samples {
        for (c, v) in s.iter_mut().enumerate() {
            *v = u[c].next(*v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap180_lands_in_minus_180_to_180() {
        for &(d, w) in &[
            (0.0, 0.0),
            (180.0, -180.0),
            (-180.0, -180.0),
            (359.0, -1.0),
            (-359.0, 1.0),
            (720.0, 0.0),
            (540.0, -180.0),
            (190.0, -170.0),
        ] {
            assert!(
                (wrap180(d) - w).abs() < 1e-4,
                "{d} -> {} != {w}",
                wrap180(d)
            );
        }
        for i in -10_000..10_000 {
            let d = i as f32 * 0.731;
            let w = wrap180(d);
            assert!((-180.0..180.0).contains(&w), "{d} -> {w}");
        }
        assert!(wrap180(f32::NAN).is_nan());
        assert!(wrap180(f32::INFINITY).is_nan());
    }

    #[test]
    fn unwrapping_crosses_180_continuously() {
        let mut v = [170.0, 179.0, -179.0, -170.0, 175.0];
        unwrap_angles(&mut v);
        assert_eq!(v, [170.0, 179.0, 181.0, 190.0, 175.0]);
    }

    #[test]
    fn unwrap_skips_nan() {
        let mut u = AngleUnwrapper::new();
        assert_eq!(u.next(170.0), 170.0);
        assert!(u.next(f32::NAN).is_nan());
        assert_eq!(u.next(-170.0), 190.0);
    }

    #[test]
    fn angle_differences_wrap_and_linear_ones_do_not() {
        assert_eq!(JointKind::Angle.diff(179.0, -179.0), -2.0);
        assert_eq!(JointKind::Linear.diff(179.0, -179.0), 358.0);
    }
}
