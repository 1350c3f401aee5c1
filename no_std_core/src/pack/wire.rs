//! The format's constants and its small wire items: the magic, version and lengths, the CRC-32,
//! the joint kind tag and the little-endian reads of validated bytes.
//!
//! No grammar and no validation of a whole pack (`parse`), no writing (`emit`). Nothing
//! allocates or panics: a read outside its bytes gives 0, an unknown tag an error.

use crc::{Crc, CRC_32_ISO_HDLC};

use crate::motion::JointKind;

/// The first four bytes of every pack.
pub const MAGIC: [u8; 4] = *b"MMPK";
/// The format version this module reads and writes.
pub const VERSION: u16 = 1;
/// Bytes of the fixed header (magic to fps).
pub const HEADER_LEN: usize = 24;
/// Bytes of the trailing CRC-32.
pub const CHECKSUM_LEN: usize = 4;
/// Bytes of one key point `(x, y, z, t, m)`.
pub const FEATURE_LEN: usize = 20;
/// Bytes of one SPRING sample `(x, y, z)`.
pub const SAMPLE_LEN: usize = 12;
/// How far a joint's masses may sum from 1 (the batch simplifier's `f32` sums stay far inside).
pub const MASS_TOLERANCE: f32 = 1e-3;

/// CRC-32/ISO-HDLC: the IEEE 802.3 polynomial, reflected, as zlib and PNG use it.
pub(super) const CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// The IEEE CRC-32 of `bytes`, as stored at the end of a pack.
///
/// ```
/// assert_eq!(morphmatch_core::pack::checksum(b"123456789"), 0xcbf4_3926);
/// ```
pub fn checksum(bytes: &[u8]) -> u32 {
    CRC32.checksum(bytes)
}

/// The joint kind tag of the format: 0 angle, 1 linear.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum KindTag {
    /// [`JointKind::Angle`].
    Angle = 0,
    /// [`JointKind::Linear`].
    Linear = 1,
}

impl TryFrom<u8> for KindTag {
    type Error = u8;
    /// The tag, or the unknown byte back.
    fn try_from(b: u8) -> Result<Self, u8> {
        match b {
            0 => Ok(KindTag::Angle),
            1 => Ok(KindTag::Linear),
            other => Err(other),
        }
    }
}

impl From<KindTag> for JointKind {
    fn from(t: KindTag) -> JointKind {
        match t {
            KindTag::Angle => JointKind::Angle,
            KindTag::Linear => JointKind::Linear,
        }
    }
}

impl From<JointKind> for KindTag {
    fn from(k: JointKind) -> KindTag {
        match k {
            JointKind::Angle => KindTag::Angle,
            JointKind::Linear => KindTag::Linear,
        }
    }
}

/// The little-endian `u16` at `off`, 0 outside `b` (never reached on validated bytes).
pub(super) fn read_u16(b: &[u8], off: usize) -> u16 {
    match b.get(off..off.saturating_add(2)) {
        Some(&[a, c]) => u16::from_le_bytes([a, c]),
        _ => 0,
    }
}
