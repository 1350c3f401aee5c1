//! Template packs: a versioned, checksummed binary format holding the templates of the streaming
//! matcher, read with nom into a validated zero-copy view ([`Pack`]) and written by
//! [`PackParts::emit`] into a caller's buffer.
//!
//! Firmware `include_bytes!`s a pack built on the desktop (`morphmatch templates build`) and reads
//! it with [`Pack::parse`]: no allocation, no copy of the key points (they are decoded into the
//! caller's buffer on demand, [`TemplateView::features`]), never a panic on any bytes.
//!
//! # Format, version 1 (all little-endian)
//!
//! ```text
//! magic "MMPK" | version u16 = 1 | flags u16 = 0 | joints u16 (J) | templates u16 (K)
//! lambda f32 | epsilon f32 | fps f32 (the frame rate the templates were cut at)
//! per joint:    kind u8 (0 = angle, 1 = linear) | weight f32 | name_len u8 | name (UTF-8)
//! per template: label_len u8 | label (UTF-8) | threshold f32 (EMD) | spring_threshold f32
//!               | frames u32 (the example's duration in frames at fps)
//!               | per joint: count u16 | count x (x, y, z, t, m) f32
//!               | spring_frames u16 (m) | m x J x (x, y, z) f32   (raw frames for SPRING; may be 0)
//! crc32 (IEEE, of every byte before it) u32
//! ```
//!
//! # Validation
//!
//! In this order: the magic ([`PackError::BadMagic`]), the version
//! ([`PackError::UnsupportedVersion`]: checked before the checksum, so that a later version with
//! another layout is named as such), the flags, the checksum ([`PackError::ChecksumMismatch`]:
//! any corruption or truncation of a pack ends here), then every grammar item: lengths against
//! the remaining bytes with checked arithmetic, UTF-8 names and labels, every float finite,
//! weights, lambda, epsilon and thresholds at least 0, fps above 0, at least one joint, per joint
//! of a template at least one key point with `t` in [0, 1] non-decreasing and masses at least 0
//! summing to 1 within [`MASS_TOLERANCE`]; no byte may follow the last template. Matching code
//! sees only a [`Pack`] that passed all of it.
//!
//! # Cost, memory, panics
//!
//! [`Pack::parse`] reads every byte once (O(size)); a [`Pack<K>`] holds K small template records
//! (about 64 bytes each on a 32-bit target) and borrows the bytes. [`TemplateView::key_points`]
//! and [`TemplateView::features`] skip the joints before the one asked for (O(J) reads of a
//! count). Nothing allocates or panics: out-of-range indices give `None` or
//! [`PackError::NoSuchJoint`](crate::error::PackError::NoSuchJoint).
//!
//! # Layout
//!
//! - `wire`: the constants, the CRC-32, the joint kind tag.
//! - `parse`: the nom grammar and the walk over a pack ([`validate`]).
//! - `view`: the validated views [`Pack`] and [`TemplateView`].
//! - `emit`: [`PackParts`], its size and its emitter.
//!
//! [`PackError::BadMagic`]: crate::error::PackError::BadMagic
//! [`PackError::UnsupportedVersion`]: crate::error::PackError::UnsupportedVersion
//! [`PackError::ChecksumMismatch`]: crate::error::PackError::ChecksumMismatch

mod emit;
mod parse;
mod settings;
#[cfg(test)]
mod tests;
mod view;
mod wire;

pub use emit::{JointSpec, PackParts, TemplateSpec};
pub use parse::validate;
pub use settings::{
    hold_frames, Settings, DEFAULT_HOLD_SECONDS, DEFAULT_HOP, DEFAULT_MOTION_GATE, DEFAULT_OVERLAP,
    DEFAULT_SCALES,
};
pub use view::{Header, JointInfo, Pack, TemplateView};
pub use wire::{
    checksum, KindTag, SettingTag, CHECKSUM_LEN, FEATURE_LEN, HEADER_LEN, MAGIC, MASS_TOLERANCE,
    SAMPLE_LEN, VERSION, VERSION_1,
};
