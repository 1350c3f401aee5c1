//! Template packs: a versioned, checksummed binary format holding the templates of the streaming
//! matcher, read with nom into a validated zero-copy view ([`Pack`]) and written by
//! [`PackParts::emit`] into a caller's buffer.
//!
//! Firmware `include_bytes!`s a pack built on the desktop (`morphmatch templates build`) and reads
//! it with [`Pack::parse`]: no allocation, no copy of the key points (they are decoded into the
//! caller's buffer on demand, [`TemplateView::features`]), never a panic on any bytes.
//!
//! # Format, version 2 (all little-endian)
//!
//! ```text
//! magic "MMPK" | version u16 = 2 | flags u16 = 0 | joints u16 (J) | templates u16 (K)
//! lambda f32 | epsilon f32 | fps f32 (the frame rate the templates were cut at)
//! settings_len u16 (S) | S bytes of settings records, tags ascending, each at most once:
//!               tag u8 | len u8 | value (len bytes)
//!     tag 1 hop          len 4   u32, at least 1
//!     tag 2 scales       len 4n  n x f32, n in 1..=4, each in (0, 4]
//!     tag 3 compete      len 1   u8, 0 (off) or 1 (on)
//!     tag 4 hold         len 4   u32, frames at fps
//!     tag 5 overlap      len 4   f32 in [0, 1]
//!     tag 6 motion gate  len 4   f32, 0 (off) or finite and at least 1
//!     tag 7 budget       len 4   u32, 0 (none) or the work of a frame
//!     tag 8 features     len 5   mode u8 (0 incremental, 1 batch) | refine f32 (0: none, else
//!                                in (0, 1] and mode 0)
//! per joint:    kind u8 (0 = angle, 1 = linear) | weight f32 | name_len u8 | name (UTF-8)
//! per template: label_len u8 | label (UTF-8) | threshold f32 (EMD) | spring_threshold f32
//!               | frames u32 (the example's duration in frames at fps)
//!               | per joint: count u16 | count x (x, y, z, t, m) f32
//!               | spring_frames u16 (m) | m x J x (x, y, z) f32   (raw frames for SPRING; may be 0)
//! crc32 (IEEE, of every byte before it) u32
//! ```
//!
//! The settings are those `templates build` calibrated the thresholds with; a matcher over the
//! pack runs with them ([`Pack::settings`], [`Settings::config`]). A record left out takes its
//! default ([`Settings::defaults`]); the emitter writes all eight. A tag this build does not
//! know is an error naming it ([`PackError::UnknownSetting`]): a pack may hold a setting its
//! thresholds depend on, which a matcher that ignored it would not honour. Later settings take
//! the next tags, in ascending order.
//!
//! Version 1 is version 2 without `settings_len` and the records; it is still read, with the
//! default settings ([`Settings::defaults`]: those the command line used before packs recorded
//! them). The emitter writes version 2 only.
//!
//! # Validation
//!
//! In this order: the magic ([`PackError::BadMagic`]), the version
//! ([`PackError::UnsupportedVersion`]: checked before the checksum, so that a later version with
//! another layout is named as such), the flags, the checksum ([`PackError::ChecksumMismatch`]:
//! any corruption or truncation of a pack ends here), then every grammar item: lengths against
//! the remaining bytes with checked arithmetic, the settings records (known tags, ascending
//! ([`PackError::SettingOrder`]), each of its tag's length ([`PackError::SettingLength`]) and
//! within the section, each value in its range ([`PackError::BadSetting`])), UTF-8 names and
//! labels, every float finite, weights, lambda, epsilon and thresholds at least 0, fps above 0,
//! at least one joint, per joint of a template at least one key point with `t` in [0, 1]
//! non-decreasing and masses at least 0 summing to 1 within [`MASS_TOLERANCE`]; no byte may
//! follow the last template. Matching code sees only a [`Pack`] that passed all of it, and its
//! settings make a [`MatcherConfig`](crate::matcher::MatcherConfig) that passes the matcher's
//! own checks.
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
//! - `wire`: the constants, the CRC-32, the joint kind and setting tags.
//! - `settings`: the matcher settings a pack records ([`Settings`]), their defaults and their
//!   matcher configuration.
//! - `parse`: the nom grammar and the walk over a pack ([`validate`]).
//! - `view`: the validated views [`Pack`] and [`TemplateView`].
//! - `emit`: [`PackParts`], its size and its emitter.
//!
//! [`PackError::BadMagic`]: crate::error::PackError::BadMagic
//! [`PackError::UnsupportedVersion`]: crate::error::PackError::UnsupportedVersion
//! [`PackError::ChecksumMismatch`]: crate::error::PackError::ChecksumMismatch
//! [`PackError::UnknownSetting`]: crate::error::PackError::UnknownSetting
//! [`PackError::SettingOrder`]: crate::error::PackError::SettingOrder
//! [`PackError::SettingLength`]: crate::error::PackError::SettingLength
//! [`PackError::BadSetting`]: crate::error::PackError::BadSetting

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
    DEFAULT_SCALES, VERSION_1_HOLD_SECONDS, VERSION_1_OVERLAP,
};
pub use view::{Header, JointInfo, Pack, TemplateView};
pub use wire::{
    checksum, KindTag, SettingTag, CHECKSUM_LEN, FEATURE_LEN, HEADER_LEN, MAGIC, MASS_TOLERANCE,
    SAMPLE_LEN, VERSION, VERSION_1,
};
