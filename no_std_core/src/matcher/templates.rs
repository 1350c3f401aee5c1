//! The template set as the matcher reads it: the [`Templates`] trait (joint layout, labels,
//! thresholds, durations, key points decoded on demand, SPRING frames), its implementation for a
//! validated [`Pack`], and the decoding of one template into a scratch buffer.
//!
//! It neither validates settings (that is [`Matcher::new`](super::Matcher::new)'s) nor compares
//! anything. Nothing allocates; no index panics: an index out of range gives a neutral value or
//! an error.

use crate::error::{Capacity, ConfigError, StreamError};
use crate::motion::{Feature, JointKind, Sample};
use crate::pack::Pack;

/// A set of templates and the joint layout they share, as the matcher reads them.
pub trait Templates {
    /// Joints per frame.
    fn joints(&self) -> usize;
    /// How joint `j`'s channels are compared.
    fn kind(&self, j: usize) -> JointKind;
    /// The weight `W_j` of joint `j` (eq. 1).
    fn weight(&self, j: usize) -> f32;
    /// The time scale lambda of the ground distance (eq. 3).
    fn lambda(&self) -> f32;
    /// The Douglas-Peucker tolerance the templates were simplified with.
    fn epsilon(&self) -> f32;
    /// How many templates.
    fn count(&self) -> usize;
    /// Template `k`'s label.
    fn label(&self, k: usize) -> &str;
    /// Template `k`'s threshold: an event needs a distance below it.
    fn threshold(&self, k: usize) -> f32;
    /// Template `k`'s duration in frames of the stream's rate.
    fn frames(&self, k: usize) -> u32;
    /// Template `k`'s features of joint `j`, decoded into `out`; returns how many.
    ///
    /// # Errors
    /// [`StreamError::CapacityExceeded`] when `out` is too small, or another error of the source.
    fn features(&self, k: usize, j: usize, out: &mut [Feature]) -> Result<usize, StreamError>;
    /// Template `k`'s raw frames for SPRING (0: none, the default).
    fn spring_frames(&self, _k: usize) -> usize {
        0
    }
    /// Joint `joint` of template `k`'s SPRING frame `frame` (angles as the stream's, positions
    /// as given); `None` out of range (the default).
    fn spring_sample(&self, _k: usize, _frame: usize, _joint: usize) -> Option<Sample> {
        None
    }
    /// Template `k`'s SPRING threshold on the subsequence DTW distance (NaN by default: none).
    fn spring_threshold(&self, _k: usize) -> f32 {
        f32::NAN
    }
}

/// A validated template pack (zero-copy, e.g. `include_bytes!` in firmware) as the matcher's
/// template set.
impl<const KP: usize> Templates for Pack<'_, KP> {
    fn joints(&self) -> usize {
        Pack::joints(self)
    }
    fn kind(&self, j: usize) -> JointKind {
        self.joint(j).map_or(JointKind::Angle, |i| i.kind)
    }
    fn weight(&self, j: usize) -> f32 {
        self.joint(j).map_or(f32::NAN, |i| i.weight)
    }
    fn lambda(&self) -> f32 {
        Pack::lambda(self)
    }
    fn epsilon(&self) -> f32 {
        Pack::epsilon(self)
    }
    fn count(&self) -> usize {
        self.templates()
    }
    fn label(&self, k: usize) -> &str {
        self.template(k).map_or("", |t| t.label())
    }
    fn threshold(&self, k: usize) -> f32 {
        self.template(k).map_or(f32::NAN, |t| t.threshold())
    }
    fn frames(&self, k: usize) -> u32 {
        self.template(k).map_or(0, |t| t.frames())
    }
    fn features(&self, k: usize, j: usize, out: &mut [Feature]) -> Result<usize, StreamError> {
        let t = self
            .template(k)
            .ok_or(ConfigError::NoSuchTemplate { template: k })?;
        t.features(j, out)
            .map_err(|_| StreamError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity: out.len(),
            })
    }
    fn spring_frames(&self, k: usize) -> usize {
        self.template(k).map_or(0, |t| t.spring_frames())
    }
    fn spring_sample(&self, k: usize, frame: usize, joint: usize) -> Option<Sample> {
        self.template(k)?.spring_sample(frame, joint)
    }
    fn spring_threshold(&self, k: usize) -> f32 {
        self.template(k).map_or(f32::NAN, |t| t.spring_threshold())
    }
}

/// Decode template `k`'s features, joint by joint, into `out` and their counts into `lens`.
pub(super) fn decode<T: Templates, const P: usize>(
    templates: &T,
    k: usize,
    out: &mut [[Feature; P]],
    lens: &mut [usize],
) -> Result<(), StreamError> {
    for (j, (set, len)) in out.iter_mut().zip(lens.iter_mut()).enumerate() {
        *len = templates.features(k, j, set)?;
    }
    Ok(())
}
