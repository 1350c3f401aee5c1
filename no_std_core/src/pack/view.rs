//! The validated, zero-copy view of a pack: [`Pack`] (its header, joints and template records)
//! and [`TemplateView`] (one template's fields, key points decoded on demand, SPRING frames).
//!
//! Only bytes that passed `parse`'s validation reach it, so its reads cannot fail on a format
//! error; an index out of range gives `None` or [`PackError::NoSuchJoint`]. It borrows the bytes
//! and holds `K` small records; nothing allocates or panics.

use crate::error::{Capacity, PackError};
use crate::motion::{Feature, JointKind, Sample};

use super::parse::{feature, joint_entry, sample, to_error, walk, Problem};
use super::settings::Settings;
use super::wire::{read_u16, FEATURE_LEN, SAMPLE_LEN};

/// The header of a pack, validated: the fixed fields and the matcher settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// The format version (1 or 2).
    pub version: u16,
    /// The matcher settings (version 1: [`Settings::defaults`]).
    pub settings: Settings,
    /// Number of joints J (at least 1).
    pub joints: u16,
    /// Number of templates K.
    pub templates: u16,
    /// The ground distance's time scale (paper eq. 3).
    pub lambda: f32,
    /// The Douglas-Peucker tolerance the key points were made with.
    pub epsilon: f32,
    /// The frame rate the templates were cut at.
    pub fps: f32,
}

/// One joint of a pack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointInfo<'a> {
    /// How its channels are compared.
    pub kind: JointKind,
    /// Its weight `W_j` in the motion distance (paper eq. 1).
    pub weight: f32,
    /// Its name.
    pub name: &'a str,
}

/// A template's record inside a [`Pack`]: its scalar fields and its two byte regions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct TemplateIndex<'a> {
    pub(super) label: &'a str,
    pub(super) threshold: f32,
    pub(super) spring_threshold: f32,
    pub(super) frames: u32,
    /// The J joint blocks `count | count x feature`, validated.
    pub(super) features: &'a [u8],
    pub(super) spring_frames: u16,
    /// `spring_frames x J` samples, validated.
    pub(super) spring: &'a [u8],
}

/// A validated template pack of at most `K` templates, borrowing its bytes.
///
/// ```
/// use morphmatch_core::pack::{JointSpec, Pack, PackParts, Settings, TemplateSpec};
/// use morphmatch_core::{Feature, JointKind};
/// let joints = [JointSpec { kind: JointKind::Angle, weight: 1.0, name: "elbow" }];
/// let keys = [Feature::new([0.0; 3], 0.0, 0.5), Feature::new([90.0, 0.0, 0.0], 1.0, 0.5)];
/// let features: [&[Feature]; 1] = [&keys];
/// let templates = [TemplateSpec {
///     label: "wave", threshold: 40.0, spring_threshold: 0.0, frames: 30,
///     features: &features, spring: &[],
/// }];
/// let settings = Settings { hop: 4, budget: Some(1800), ..Settings::defaults(30.0) };
/// let parts = PackParts {
///     lambda: 128.0, epsilon: 10.0, fps: 30.0, settings, joints: &joints, templates: &templates,
/// };
/// let mut buf = [0u8; 256];
/// let n = parts.emit(&mut buf).unwrap();
/// let pack = Pack::<4>::parse(&buf[..n]).unwrap();
/// let t = pack.template(0).unwrap();
/// assert_eq!((t.label(), t.threshold(), t.key_points(0)), ("wave", 40.0, Some(2)));
/// let mut out = [Feature::default(); 8];
/// assert_eq!(t.features(0, &mut out), Ok(2));
/// assert_eq!(out[1], keys[1]);
/// assert_eq!((pack.version(), pack.settings()), (2, settings));
/// assert_eq!(pack.settings().config().hop, 4);
/// ```
#[derive(Debug, Clone)]
pub struct Pack<'a, const K: usize> {
    pub(super) header: Header,
    pub(super) joint_table: &'a [u8],
    pub(super) templates: heapless::Vec<TemplateIndex<'a>, K>,
}

impl<'a, const K: usize> Pack<'a, K> {
    /// Read and validate a whole pack (see the [module docs](super) for the rules and their
    /// order).
    ///
    /// # Errors
    /// A [`PackError`] naming the first problem, with its byte offset where one helps;
    /// [`PackError::CapacityExceeded`] (templates) when the pack holds more than `K`.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, PackError> {
        let mut templates = heapless::Vec::new();
        let (header, joint_table) = walk(bytes, |t| {
            templates
                .push(t)
                .map_err(|_| Problem::Capacity(Capacity::Templates, K))
        })?;
        Ok(Pack {
            header,
            joint_table,
            templates,
        })
    }

    /// The fixed header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The format version the pack was written in (1 or 2).
    pub fn version(&self) -> u16 {
        self.header.version
    }

    /// The matcher settings the pack records (version 1: [`Settings::defaults`] at its fps); a
    /// matcher over the pack runs with [`Settings::config`].
    pub fn settings(&self) -> Settings {
        self.header.settings
    }

    /// Number of joints J.
    pub fn joints(&self) -> usize {
        self.header.joints as usize
    }

    /// Joint `j`'s kind, weight and name; `None` past the last joint. O(j).
    pub fn joint(&self, j: usize) -> Option<JointInfo<'a>> {
        if j >= self.joints() {
            return None;
        }
        let mut r = self.joint_table;
        for _ in 0..j {
            r = joint_entry(r).ok()?.0;
        }
        joint_entry(r).ok().map(|(_, info)| info)
    }

    /// The ground distance's time scale (paper eq. 3).
    pub fn lambda(&self) -> f32 {
        self.header.lambda
    }

    /// The Douglas-Peucker tolerance of the key points.
    pub fn epsilon(&self) -> f32 {
        self.header.epsilon
    }

    /// The frame rate the templates were cut at.
    pub fn fps(&self) -> f32 {
        self.header.fps
    }

    /// Number of templates.
    pub fn templates(&self) -> usize {
        self.templates.len()
    }

    /// Template `k`; `None` past the last one.
    pub fn template(&self, k: usize) -> Option<TemplateView<'a>> {
        self.templates.get(k).map(|&index| TemplateView {
            index,
            joints: self.joints(),
        })
    }
}

/// One template of a [`Pack`]: its label, thresholds, duration, key points per joint and the raw
/// frames kept for SPRING.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemplateView<'a> {
    pub(super) index: TemplateIndex<'a>,
    pub(super) joints: usize,
}

impl<'a> TemplateView<'a> {
    /// The label (what an event reports).
    pub fn label(&self) -> &'a str {
        self.index.label
    }

    /// The EMD motion distance at or under which the template fires.
    pub fn threshold(&self) -> f32 {
        self.index.threshold
    }

    /// The SPRING (subsequence DTW) distance at or under which it fires; 0 when not calibrated.
    pub fn spring_threshold(&self) -> f32 {
        self.index.spring_threshold
    }

    /// The example's duration in frames at the pack's frame rate (T_k of docs/design.md).
    pub fn frames(&self) -> u32 {
        self.index.frames
    }

    /// The byte offset, inside the features region, of joint `j`'s block and its count.
    pub(super) fn block(&self, j: usize) -> Option<(usize, usize)> {
        if j >= self.joints {
            return None;
        }
        let b = self.index.features;
        let mut off = 0usize;
        for _ in 0..j {
            off = off.checked_add(2 + read_u16(b, off) as usize * FEATURE_LEN)?;
        }
        Some((off, read_u16(b, off) as usize))
    }

    /// Joint `j`'s number of key points; `None` past the last joint. O(j).
    pub fn key_points(&self, j: usize) -> Option<usize> {
        self.block(j).map(|(_, n)| n)
    }

    /// Decode joint `j`'s key points into `out`; returns how many. O(j + count).
    ///
    /// # Errors
    /// [`PackError::NoSuchJoint`], or [`PackError::CapacityExceeded`] (key points) when `out` is
    /// shorter than [`TemplateView::key_points`].
    pub fn features(&self, j: usize, out: &mut [Feature]) -> Result<usize, PackError> {
        let (off, n) = self.block(j).ok_or(PackError::NoSuchJoint { joint: j })?;
        if out.len() < n {
            return Err(PackError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity: out.len(),
            });
        }
        let mut cur = self.index.features.get(off + 2..).unwrap_or(&[]);
        if let Some(block) = cur.get(..n * FEATURE_LEN) {
            // Parsing checked these bytes already (every float finite): read them straight,
            // the same values the grammar gives, without its checks (the streaming matcher
            // decodes a template for every window that passes its centroid bounds).
            for (slot, c) in out[..n].iter_mut().zip(block.chunks_exact(FEATURE_LEN)) {
                let f = |k: usize| f32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
                *slot = Feature::new([f(0), f(4), f(8)], f(12), f(16));
            }
            return Ok(n);
        }
        // A block shorter than its count (never after parsing): the grammar says what is wrong.
        for slot in out[..n].iter_mut() {
            let (next, f) = feature(cur).map_err(|e| to_error(e, 0))?;
            *slot = f;
            cur = next;
        }
        Ok(n)
    }

    /// Number of raw frames kept for SPRING (0 when none were).
    pub fn spring_frames(&self) -> usize {
        self.index.spring_frames as usize
    }

    /// The raw sample of `joint` at SPRING frame `frame`; `None` outside.
    pub fn spring_sample(&self, frame: usize, joint: usize) -> Option<Sample> {
        if frame >= self.spring_frames() || joint >= self.joints {
            return None;
        }
        let off = (frame * self.joints + joint) * SAMPLE_LEN;
        let bytes = self.index.spring.get(off..)?;
        sample(bytes).ok().map(|(_, s)| s)
    }
}
