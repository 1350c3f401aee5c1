//! Writing a pack: the borrowed parts ([`PackParts`], [`TemplateSpec`], [`JointSpec`]), the
//! exact size of their pack ([`PackParts::buffer_len`]) and the emitter into a caller's buffer
//! ([`PackParts::emit`]), which validates what it wrote.
//!
//! Reading is `parse`'s and `view`'s. Sizes use checked arithmetic and the writer never writes
//! past the buffer's end: parts the format cannot hold, or a buffer too small, are an
//! [`EmitError`]; nothing allocates or panics.

use crate::error::{Capacity, EmitError};
use crate::motion::{Feature, JointKind, Sample};

use crate::matcher::{FeatureMode, MAX_SCALES};

use super::parse::validate;
use super::settings::Settings;
use super::wire::{
    checksum, KindTag, SettingTag, CHECKSUM_LEN, FEATURE_LEN, HEADER_LEN, MAGIC, SAMPLE_LEN,
    VERSION,
};

/// A joint to write into a pack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSpec<'p> {
    /// How its channels are compared.
    pub kind: JointKind,
    /// Its weight (at least 0).
    pub weight: f32,
    /// Its name (at most 255 bytes of UTF-8).
    pub name: &'p str,
}

/// A template to write into a pack, from borrowed parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemplateSpec<'p> {
    /// Its label (at most 255 bytes).
    pub label: &'p str,
    /// EMD threshold (at least 0).
    pub threshold: f32,
    /// SPRING threshold (at least 0; 0 when not calibrated).
    pub spring_threshold: f32,
    /// The example's duration in frames at the pack's fps.
    pub frames: u32,
    /// Per joint, its key points (one slice per pack joint, each 1 to 65535 features).
    pub features: &'p [&'p [Feature]],
    /// The example's raw frames, frame-major (`frames x joints` samples; may be empty).
    pub spring: &'p [Sample],
}

/// Everything a pack holds, borrowed: the input of [`PackParts::emit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackParts<'p> {
    /// The ground distance's time scale.
    pub lambda: f32,
    /// The Douglas-Peucker tolerance the key points were made with.
    pub epsilon: f32,
    /// The frame rate the templates were cut at.
    pub fps: f32,
    /// The matcher settings the thresholds were calibrated with (every record is written).
    pub settings: Settings,
    /// The joints, in frame order.
    pub joints: &'p [JointSpec<'p>],
    /// The templates.
    pub templates: &'p [TemplateSpec<'p>],
}

/// Writes into a caller's buffer, never past its end.
pub(super) struct Writer<'o> {
    pub(super) out: &'o mut [u8],
    pub(super) pos: usize,
}

impl Writer<'_> {
    pub(super) fn put(&mut self, bytes: &[u8]) -> Result<(), EmitError> {
        let end = self.pos.saturating_add(bytes.len());
        let dst = self
            .out
            .get_mut(self.pos..end)
            .ok_or(EmitError::BufferTooSmall { needed: end })?;
        dst.copy_from_slice(bytes);
        self.pos = end;
        Ok(())
    }
    pub(super) fn f32(&mut self, v: f32) -> Result<(), EmitError> {
        self.put(&v.to_le_bytes())
    }
    pub(super) fn u16(&mut self, v: u16) -> Result<(), EmitError> {
        self.put(&v.to_le_bytes())
    }
    pub(super) fn u32(&mut self, v: u32) -> Result<(), EmitError> {
        self.put(&v.to_le_bytes())
    }
    /// A settings record's `tag | len`.
    fn record(&mut self, tag: SettingTag, len: usize) -> Result<(), EmitError> {
        // Lengths are at most 16 (four scales).
        self.put(&[tag as u8, len as u8])
    }
}

/// Bytes of the settings section of `s`, its length field included; `s`'s scale count checked.
fn settings_len(s: &Settings) -> Result<usize, EmitError> {
    if !(1..=MAX_SCALES).contains(&s.scale_count) {
        return Err(EmitError::ScaleCount {
            count: s.scale_count,
        });
    }
    // Eight records of `tag | len` and values of 4 bytes, but compete (1), features (5) and the
    // scales (4 each).
    Ok(2 + 8 * 2 + 5 * 4 + 1 + 5 + 4 * s.scale_count)
}

/// Write the settings section: every record, in tag order.
fn put_settings(w: &mut Writer<'_>, s: &Settings) -> Result<(), EmitError> {
    // `settings_len` checked the count, and the section is far under u16::MAX.
    w.u16((settings_len(s)? - 2) as u16)?;
    w.record(SettingTag::Hop, 4)?;
    w.u32(s.hop)?;
    let scales = s.scales();
    w.record(SettingTag::Scales, 4 * scales.len())?;
    for &x in scales {
        w.f32(x)?;
    }
    w.record(SettingTag::Compete, 1)?;
    w.put(&[u8::from(s.compete)])?;
    w.record(SettingTag::Hold, 4)?;
    w.u32(s.hold)?;
    w.record(SettingTag::Overlap, 4)?;
    w.f32(s.overlap)?;
    w.record(SettingTag::MotionGate, 4)?;
    w.f32(s.motion_gate.unwrap_or(0.0))?;
    w.record(SettingTag::Budget, 4)?;
    w.u32(s.budget.unwrap_or(0))?;
    w.record(SettingTag::Features, 5)?;
    w.put(&[match s.mode {
        FeatureMode::Incremental => 0,
        FeatureMode::Batch => 1,
    }])?;
    w.f32(s.refine.unwrap_or(0.0))
}

pub(super) const U16_MAX: usize = u16::MAX as usize;

impl PackParts<'_> {
    /// The exact size of the pack these parts make.
    ///
    /// # Errors
    /// [`EmitError`] for parts the format cannot hold (too many, too long, wrong shape, no scale
    /// or more than the matcher's).
    pub fn buffer_len(&self) -> Result<usize, EmitError> {
        let j = self.joints.len();
        let too_many = |what, capacity| EmitError::TooMany { what, capacity };
        if j > U16_MAX {
            return Err(too_many(Capacity::Joints, U16_MAX));
        }
        if self.templates.len() > U16_MAX {
            return Err(too_many(Capacity::Templates, U16_MAX));
        }
        let overflow = too_many(Capacity::Samples, usize::MAX);
        let mut n = HEADER_LEN + settings_len(&self.settings)? + CHECKSUM_LEN;
        for (k, js) in self.joints.iter().enumerate() {
            if js.name.len() > 255 {
                return Err(EmitError::NameTooLong { joint: k });
            }
            n = n.checked_add(6 + js.name.len()).ok_or(overflow)?;
        }
        for (k, t) in self.templates.iter().enumerate() {
            if t.label.len() > 255 {
                return Err(EmitError::LabelTooLong { template: k });
            }
            if t.features.len() != j || (j > 0 && t.spring.len() % j != 0) {
                return Err(EmitError::Shape { template: k });
            }
            let m = t.spring.len().checked_div(j).unwrap_or(0);
            if m > U16_MAX {
                return Err(too_many(Capacity::Samples, U16_MAX));
            }
            n = n.checked_add(1 + t.label.len() + 12 + 2).ok_or(overflow)?;
            for f in t.features {
                if f.len() > U16_MAX {
                    return Err(too_many(Capacity::KeyPoints, U16_MAX));
                }
                n = n.checked_add(2 + f.len() * FEATURE_LEN).ok_or(overflow)?;
            }
            n = t
                .spring
                .len()
                .checked_mul(SAMPLE_LEN)
                .and_then(|s| n.checked_add(s))
                .ok_or(overflow)?;
        }
        Ok(n)
    }

    /// Write the pack into `out`; returns its length ([`PackParts::buffer_len`]). The written
    /// bytes are then read back with the parser's rules, so what `emit` accepts, [`Pack::parse`]
    /// accepts.
    ///
    /// # Errors
    /// As [`PackParts::buffer_len`]; [`EmitError::BufferTooSmall`]; [`EmitError::Invalid`] when a
    /// value breaks a rule of the format (NaN, negative weight, masses not summing to 1, no
    /// joint, ...).
    ///
    /// [`Pack::parse`]: super::Pack::parse
    pub fn emit(&self, out: &mut [u8]) -> Result<usize, EmitError> {
        let needed = self.buffer_len()?;
        if out.len() < needed {
            return Err(EmitError::BufferTooSmall { needed });
        }
        let mut w = Writer { out, pos: 0 };
        w.put(&MAGIC)?;
        w.u16(VERSION)?;
        w.u16(0)?;
        // Counts were checked by `buffer_len`.
        w.u16(self.joints.len() as u16)?;
        w.u16(self.templates.len() as u16)?;
        w.f32(self.lambda)?;
        w.f32(self.epsilon)?;
        w.f32(self.fps)?;
        put_settings(&mut w, &self.settings)?;
        for js in self.joints {
            w.put(&[KindTag::from(js.kind) as u8])?;
            w.f32(js.weight)?;
            w.put(&[js.name.len() as u8])?;
            w.put(js.name.as_bytes())?;
        }
        let j = self.joints.len();
        for t in self.templates {
            w.put(&[t.label.len() as u8])?;
            w.put(t.label.as_bytes())?;
            w.f32(t.threshold)?;
            w.f32(t.spring_threshold)?;
            w.put(&t.frames.to_le_bytes())?;
            for f in t.features {
                w.u16(f.len() as u16)?;
                for x in *f {
                    for v in [x.p[0], x.p[1], x.p[2], x.t, x.m] {
                        w.f32(v)?;
                    }
                }
            }
            w.u16(t.spring.len().checked_div(j).unwrap_or(0) as u16)?;
            for s in t.spring {
                for v in s {
                    w.f32(*v)?;
                }
            }
        }
        let crc = checksum(w.out.get(..w.pos).unwrap_or(&[]));
        w.put(&crc.to_le_bytes())?;
        let n = w.pos;
        validate(w.out.get(..n).unwrap_or(&[])).map_err(EmitError::Invalid)?;
        Ok(n)
    }
}
