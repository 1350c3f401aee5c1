//! The format's constants and its small wire items: the magic, versions and lengths, the CRC-32,
//! the joint kind tag, the settings record tags and the little-endian reads of validated bytes.
//!
//! No grammar and no validation of a whole pack (`parse`), no writing (`emit`). Nothing
//! allocates or panics: a read outside its bytes gives 0, an unknown tag an error.

use crc::{Crc, CRC_32_ISO_HDLC};

use crate::motion::JointKind;

/// The first four bytes of every pack.
pub const MAGIC: [u8; 4] = *b"MMPK";
/// The format version this module writes (and reads, with [`VERSION_1`]).
pub const VERSION: u16 = 2;
/// The first version, without a settings section: still read, its settings the defaults
/// ([`Settings::defaults`](super::Settings::defaults)).
pub const VERSION_1: u16 = 1;
/// Bytes of the fixed header (magic to fps; the settings section of version 2 follows it).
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

/// The tag of a settings record (version 2), one per matcher setting; the value after it is
/// `len` bytes, the length fixed by the tag (scales: 4 per scale).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum SettingTag {
    /// `hop u32`, at least 1.
    Hop = 1,
    /// `n x f32`, 1 to [`MAX_SCALES`](crate::matcher::MAX_SCALES) scales, each in (0, 4].
    Scales = 2,
    /// `u8`: 1 competition on, 0 off.
    Compete = 3,
    /// `u32`: frames an event is held for competitors (at the pack's fps).
    Hold = 4,
    /// `f32` in [0, 1]: the share of the shorter window two events overlap by to compete.
    Overlap = 5,
    /// `f32`: the motion gate, 0 (off) or finite and at least 1.
    MotionGate = 6,
    /// `u32`: the work budget of a frame, 0 (none) or at least 1.
    Budget = 7,
    /// `mode u8 (0 incremental, 1 batch) | refine f32` (0: none; else in (0, 1], incremental
    /// only).
    Features = 8,
}

impl SettingTag {
    /// Every tag, in the ascending order a pack holds them in.
    pub const ALL: [SettingTag; 8] = [
        SettingTag::Hop,
        SettingTag::Scales,
        SettingTag::Compete,
        SettingTag::Hold,
        SettingTag::Overlap,
        SettingTag::MotionGate,
        SettingTag::Budget,
        SettingTag::Features,
    ];

    /// The setting's name, as the command line's flag spells it.
    pub fn name(self) -> &'static str {
        match self {
            SettingTag::Hop => "hop",
            SettingTag::Scales => "scales",
            SettingTag::Compete => "compete",
            SettingTag::Hold => "hold",
            SettingTag::Overlap => "overlap",
            SettingTag::MotionGate => "motion-gate",
            SettingTag::Budget => "budget",
            SettingTag::Features => "features",
        }
    }

    /// The setting's range, as its error states it.
    pub fn range(self) -> &'static str {
        match self {
            SettingTag::Hop => "at least 1",
            SettingTag::Scales => "each above 0 and at most 4",
            SettingTag::Compete => "0 or 1",
            SettingTag::Hold => "any frame count",
            SettingTag::Overlap => "from 0 to 1",
            SettingTag::MotionGate => "0 or finite and at least 1",
            SettingTag::Budget => "any work count, 0 for none",
            SettingTag::Features => "mode 0 or 1; refine 0, or above 0 and at most 1 with mode 0",
        }
    }
}

impl TryFrom<u8> for SettingTag {
    type Error = u8;
    /// The tag, or the unknown byte back.
    fn try_from(b: u8) -> Result<Self, u8> {
        SettingTag::ALL
            .iter()
            .copied()
            .find(|t| *t as u8 == b)
            .ok_or(b)
    }
}

/// The little-endian `u16` at `off`, 0 outside `b` (never reached on validated bytes).
pub(super) fn read_u16(b: &[u8], off: usize) -> u16 {
    match b.get(off..off.saturating_add(2)) {
        Some(&[a, c]) => u16::from_le_bytes([a, c]),
        _ => 0,
    }
}
