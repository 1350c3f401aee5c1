//! The nom grammar of a pack, one named function per item, and the walk over a whole pack in the
//! order of the module docs' validation rules ([`validate`]).
//!
//! It keeps no view (that is `view`'s [`Pack`](super::Pack)) and never exposes `IResult`: a
//! failure becomes a [`PackError`] with its byte offset. Lengths are checked against the
//! remaining bytes before any slice, so no input panics; nothing allocates.

use core::str;

use nom::bytes::complete::take;
use nom::error::{ErrorKind, ParseError};
use nom::number::complete::{le_f32, le_u16, le_u32, u8 as le_u8};
use nom::IResult;

use crate::error::{Capacity, PackError};
use crate::motion::{Feature, JointKind, Sample};

use crate::matcher::{FeatureMode, MAX_SCALES};

use super::settings::Settings;
use super::view::{Header, JointInfo, TemplateIndex};
use super::wire::{
    checksum, KindTag, SettingTag, CHECKSUM_LEN, FEATURE_LEN, HEADER_LEN, MAGIC, MASS_TOLERANCE,
    SAMPLE_LEN, VERSION, VERSION_1,
};

/// A parse failure inside the grammar: `rest` is the length of the input where the item starts,
/// turned into an absolute offset at the top (`total - rest`). `problem: None` means the bytes
/// ran out (nom's own error).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Fail {
    pub(super) rest: usize,
    pub(super) problem: Option<Problem>,
}

/// What a [`Fail`] is about; [`Problem::at`] gives the public error at an offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Problem {
    BadMagic,
    Version(u16),
    Flags(u16),
    NoJoints,
    Utf8,
    Kind(u8),
    NonFinite,
    Negative,
    FrameRate,
    NoKeyPoints,
    Time,
    Mass,
    Trailing,
    Capacity(Capacity, usize),
    UnknownSetting(u8),
    SettingOrder(u8),
    SettingLength(u8, u8),
    BadSetting(SettingTag),
}

impl Problem {
    pub(super) fn at(self, offset: usize) -> PackError {
        match self {
            Problem::BadMagic => PackError::BadMagic,
            Problem::Version(version) => PackError::UnsupportedVersion { version },
            Problem::Flags(flags) => PackError::BadFlags { flags },
            Problem::NoJoints => PackError::NoJoints,
            Problem::Utf8 => PackError::BadUtf8 { offset },
            Problem::Kind(tag) => PackError::BadKind { offset, tag },
            Problem::NonFinite => PackError::NonFinite { offset },
            Problem::Negative => PackError::Negative { offset },
            Problem::FrameRate => PackError::BadFrameRate { offset },
            Problem::NoKeyPoints => PackError::NoKeyPoints { offset },
            Problem::Time => PackError::BadTime { offset },
            Problem::Mass => PackError::BadMass { offset },
            Problem::Trailing => PackError::TrailingBytes { offset },
            Problem::Capacity(what, capacity) => PackError::CapacityExceeded { what, capacity },
            Problem::UnknownSetting(tag) => PackError::UnknownSetting { offset, tag },
            Problem::SettingOrder(tag) => PackError::SettingOrder { offset, tag },
            Problem::SettingLength(tag, len) => PackError::SettingLength { offset, tag, len },
            Problem::BadSetting(setting) => PackError::BadSetting { offset, setting },
        }
    }
}

impl<'a> ParseError<&'a [u8]> for Fail {
    fn from_error_kind(input: &'a [u8], _: ErrorKind) -> Self {
        Fail {
            rest: input.len(),
            problem: None,
        }
    }
    fn append(_: &'a [u8], _: ErrorKind, other: Self) -> Self {
        other
    }
}

pub(super) type Res<'a, T> = IResult<&'a [u8], T, Fail>;

pub(super) fn fail<T>(at: &[u8], p: Problem) -> Res<'_, T> {
    Err(nom::Err::Failure(Fail {
        rest: at.len(),
        problem: Some(p),
    }))
}

/// The public error of a grammar failure, over an input of `total` bytes.
pub(super) fn to_error(e: nom::Err<Fail>, total: usize) -> PackError {
    let f = match e {
        nom::Err::Error(f) | nom::Err::Failure(f) => f,
        nom::Err::Incomplete(_) => Fail {
            rest: 0,
            problem: None,
        },
    };
    let offset = total.saturating_sub(f.rest);
    match f.problem {
        Some(p) => p.at(offset),
        None => PackError::Truncated { offset },
    }
}

/// Grammar: a finite `f32`.
pub(super) fn finite_f32(i: &[u8]) -> Res<'_, f32> {
    let (r, v) = le_f32(i)?;
    if v.is_finite() {
        Ok((r, v))
    } else {
        fail(i, Problem::NonFinite)
    }
}

/// Grammar: a finite `f32` at least 0 (weights, lambda, epsilon, thresholds).
pub(super) fn nonneg_f32(i: &[u8]) -> Res<'_, f32> {
    let (r, v) = finite_f32(i)?;
    if v >= 0.0 {
        Ok((r, v))
    } else {
        fail(i, Problem::Negative)
    }
}

/// Grammar: `len u8 | len bytes of UTF-8` (joint names, template labels).
pub(super) fn short_str(i: &[u8]) -> Res<'_, &str> {
    let (r, len) = le_u8(i)?;
    let (r, text) = take(len)(r)?;
    match str::from_utf8(text) {
        Ok(s) => Ok((r, s)),
        Err(_) => fail(i.get(1..).unwrap_or(&[]), Problem::Utf8),
    }
}

/// Whether this build reads `version`.
pub(super) fn readable(version: u16) -> bool {
    version == VERSION || version == VERSION_1
}

/// Grammar: the header, magic to fps, then (version 2) the settings section.
pub(super) fn header(i: &[u8]) -> Res<'_, Header> {
    let (r, magic) = take(4usize)(i)?;
    if magic != MAGIC {
        return fail(i, Problem::BadMagic);
    }
    let (r2, version) = le_u16(r)?;
    if !readable(version) {
        return fail(r, Problem::Version(version));
    }
    let (r3, flags) = le_u16(r2)?;
    if flags != 0 {
        return fail(r2, Problem::Flags(flags));
    }
    let (r4, joints) = le_u16(r3)?;
    if joints == 0 {
        return fail(r3, Problem::NoJoints);
    }
    let (r, templates) = le_u16(r4)?;
    let (r, lambda) = nonneg_f32(r)?;
    let (r, epsilon) = nonneg_f32(r)?;
    let (r5, fps) = finite_f32(r)?;
    if fps <= 0.0 {
        return fail(r, Problem::FrameRate);
    }
    let (r5, settings) = if version == VERSION_1 {
        (r5, Settings::version_1(fps))
    } else {
        settings_section(r5, fps)?
    };
    Ok((
        r5,
        Header {
            version,
            settings,
            joints,
            templates,
            lambda,
            epsilon,
            fps,
        },
    ))
}

/// Grammar: the settings section of version 2, `settings_len u16 (S) | S bytes of records`,
/// each record [`setting_record`], tags ascending (so each at most once); a record left out
/// keeps its default ([`Settings::defaults`] at `fps`).
pub(super) fn settings_section(i: &[u8], fps: f32) -> Res<'_, Settings> {
    let (r, len) = le_u16(i)?;
    let (rest, _) = take(len as usize)(r)?;
    let end = rest.len();
    let mut s = Settings::defaults(fps);
    let mut cur = r;
    let mut last = 0u8;
    while cur.len() > end {
        // A record must end inside the section: it is read from the section's bytes alone, and
        // its error offsets moved back to the whole input's.
        let section = cur.get(..cur.len() - end).unwrap_or(&[]);
        if let Some(&byte) = section.first() {
            if byte <= last && SettingTag::try_from(byte).is_ok() {
                return fail(cur, Problem::SettingOrder(byte));
            }
            last = byte;
        }
        let (after, _) = setting_record(section, &mut s).map_err(|e| {
            e.map(|f| Fail {
                rest: f.rest + end,
                ..f
            })
        })?;
        cur = cur.get(section.len() - after.len()..).unwrap_or(&[]);
    }
    Ok((rest, s))
}

/// Grammar: one settings record, `tag u8 | len u8 | value (len bytes)`: a known tag
/// ([`SettingTag`]), the tag's length, a value in the setting's range, written into `s`.
/// Returns the tag byte.
pub(super) fn setting_record<'a>(i: &'a [u8], s: &mut Settings) -> Res<'a, u8> {
    let (r, byte) = le_u8(i)?;
    let tag = match SettingTag::try_from(byte) {
        Ok(t) => t,
        Err(b) => return fail(i, Problem::UnknownSetting(b)),
    };
    let (r, len) = le_u8(r)?;
    let fits = match tag {
        SettingTag::Scales => len % 4 == 0 && (1..=MAX_SCALES).contains(&(len as usize / 4)),
        SettingTag::Compete => len == 1,
        SettingTag::Features => len == 5,
        _ => len == 4,
    };
    if !fits {
        return fail(i, Problem::SettingLength(byte, len));
    }
    let (rest, v) = take(len)(r)?;
    // At the value's start: `r`, not the taken `v`, so that the offset stays absolute.
    let bad = || fail(r, Problem::BadSetting(tag));
    let u32_at = |v: &[u8]| le_u32::<_, Fail>(v).map(|(_, x)| x).unwrap_or(0);
    let f32_at = |v: &[u8]| le_f32::<_, Fail>(v).map(|(_, x)| x).unwrap_or(f32::NAN);
    match tag {
        SettingTag::Hop => match u32_at(v) {
            0 => return bad(),
            h => s.hop = h,
        },
        SettingTag::Scales => {
            let n = v.len() / 4;
            for k in 0..n {
                let x = f32_at(v.get(4 * k..).unwrap_or(&[]));
                if !(x.is_finite() && x > 0.0 && x <= 4.0) {
                    return bad();
                }
                s.scales[k] = x;
            }
            s.scales[n..].fill(0.0);
            s.scale_count = n;
        }
        SettingTag::Compete => match v.first() {
            Some(0) => s.compete = false,
            Some(1) => s.compete = true,
            _ => return bad(),
        },
        SettingTag::Hold => s.hold = u32_at(v),
        SettingTag::Overlap => match f32_at(v) {
            x if (0.0..=1.0).contains(&x) => s.overlap = x,
            _ => return bad(),
        },
        SettingTag::MotionGate => match f32_at(v) {
            0.0 => s.motion_gate = None,
            g if g.is_finite() && g >= 1.0 => s.motion_gate = Some(g),
            _ => return bad(),
        },
        SettingTag::Budget => s.budget = Some(u32_at(v)).filter(|&b| b > 0),
        SettingTag::Features => {
            let refine = f32_at(v.get(1..).unwrap_or(&[]));
            let mode = match v.first() {
                Some(0) => FeatureMode::Incremental,
                Some(1) => FeatureMode::Batch,
                _ => return bad(),
            };
            let refine = match refine {
                0.0 => None,
                f if f > 0.0 && f <= 1.0 && mode == FeatureMode::Incremental => Some(f),
                _ => return bad(),
            };
            s.mode = mode;
            s.refine = refine;
        }
    }
    Ok((rest, byte))
}

/// Grammar: one joint entry, `kind u8 | weight f32 | name`.
pub(super) fn joint_entry(i: &[u8]) -> Res<'_, JointInfo<'_>> {
    let (r, tag) = le_u8(i)?;
    let kind = match KindTag::try_from(tag) {
        Ok(k) => JointKind::from(k),
        Err(t) => return fail(i, Problem::Kind(t)),
    };
    let (r, weight) = nonneg_f32(r)?;
    let (r, name) = short_str(r)?;
    Ok((r, JointInfo { kind, weight, name }))
}

/// Grammar: one key point `(x, y, z, t, m)`, every float finite (ranges are the block's job).
pub(super) fn feature(i: &[u8]) -> Res<'_, Feature> {
    let (r, x) = finite_f32(i)?;
    let (r, y) = finite_f32(r)?;
    let (r, z) = finite_f32(r)?;
    let (r, t) = finite_f32(r)?;
    let (r, m) = finite_f32(r)?;
    Ok((r, Feature::new([x, y, z], t, m)))
}

/// Grammar: one joint's key points, `count u16 | count x feature`: at least one, `t` in [0, 1]
/// and non-decreasing, masses at least 0 summing to 1 within [`MASS_TOLERANCE`]. Returns the
/// count and the feature bytes.
pub(super) fn joint_features(i: &[u8]) -> Res<'_, (u16, &[u8])> {
    let (r, count) = le_u16(i)?;
    if count == 0 {
        return fail(i, Problem::NoKeyPoints);
    }
    // Take the block first, so that a short block is one truncation at its count; then decode
    // from `r` itself (not from the taken slice), so that error offsets stay absolute.
    let (rest, raw) = take(count as usize * FEATURE_LEN)(r)?;
    let mut cur = r;
    let mut prev_t = 0.0f32;
    let mut total = 0.0f64;
    for _ in 0..count {
        let (next, f) = feature(cur)?;
        if !(f.t >= prev_t && f.t <= 1.0) {
            return fail(cur, Problem::Time);
        }
        if f.m < 0.0 {
            return fail(cur, Problem::Mass);
        }
        prev_t = f.t;
        total += f.m as f64;
        cur = next;
    }
    if (total - 1.0).abs() > MASS_TOLERANCE as f64 {
        return fail(i, Problem::Mass);
    }
    Ok((rest, (count, raw)))
}

/// Grammar: one SPRING sample `(x, y, z)`, finite.
pub(super) fn sample(i: &[u8]) -> Res<'_, Sample> {
    let (r, x) = finite_f32(i)?;
    let (r, y) = finite_f32(r)?;
    let (r, z) = finite_f32(r)?;
    Ok((r, [x, y, z]))
}

/// Grammar: `spring_frames u16 | m x joints x sample`. Returns m and the sample bytes.
pub(super) fn spring_block(i: &[u8], joints: usize) -> Res<'_, (u16, &[u8])> {
    let (r, m) = le_u16(i)?;
    let Some(len) = (m as usize)
        .checked_mul(joints)
        .and_then(|n| n.checked_mul(SAMPLE_LEN))
    else {
        // Larger than the address space: it cannot be in the bytes.
        return Err(nom::Err::Failure(Fail {
            rest: r.len(),
            problem: None,
        }));
    };
    let (rest, raw) = take(len)(r)?;
    // Decoded from `r`, not `raw`, so that error offsets stay absolute.
    let mut cur = r;
    for _ in 0..len / SAMPLE_LEN {
        cur = sample(cur)?.0;
    }
    Ok((rest, (m, raw)))
}

/// Grammar: one template, its head, its J joint blocks and its SPRING block.
pub(super) fn template(i: &[u8], joints: usize) -> Res<'_, TemplateIndex<'_>> {
    let (r, label) = short_str(i)?;
    let (r, threshold) = nonneg_f32(r)?;
    let (r, spring_threshold) = nonneg_f32(r)?;
    let (start, frames) = le_u32(r)?;
    let mut cur = start;
    for _ in 0..joints {
        cur = joint_features(cur)?.0;
    }
    let used = start.len() - cur.len();
    let features = &start[..used];
    let (r, (spring_frames, spring)) = spring_block(cur, joints)?;
    Ok((
        r,
        TemplateIndex {
            label,
            threshold,
            spring_threshold,
            frames,
            features,
            spring_frames,
            spring,
        },
    ))
}

/// Grammar: the trailing checksum, checked against the bytes before it.
pub(super) fn check_crc(bytes: &[u8]) -> Result<&[u8], PackError> {
    if bytes.len() < HEADER_LEN + CHECKSUM_LEN {
        return Err(PackError::Truncated {
            offset: bytes.len(),
        });
    }
    let (body, tail) = bytes.split_at(bytes.len() - CHECKSUM_LEN);
    let stored = match le_u32::<_, Fail>(tail) {
        Ok((_, v)) => v,
        Err(e) => return Err(to_error(e, bytes.len())),
    };
    let computed = checksum(body);
    if stored != computed {
        return Err(PackError::ChecksumMismatch { stored, computed });
    }
    Ok(body)
}

/// Validate `bytes` as a whole pack, handing each template's record to `sink` in order.
pub(super) fn walk<'a>(
    bytes: &'a [u8],
    mut sink: impl FnMut(TemplateIndex<'a>) -> Result<(), Problem>,
) -> Result<(Header, &'a [u8]), PackError> {
    // Magic and version come before the checksum: a later version may place it elsewhere.
    let prefix = bytes.len().min(4);
    if bytes[..prefix] != MAGIC[..prefix] {
        return Err(PackError::BadMagic);
    }
    if bytes.len() < 6 {
        return Err(PackError::Truncated { offset: prefix });
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if !readable(version) {
        return Err(PackError::UnsupportedVersion { version });
    }
    let body = check_crc(bytes)?;
    // Offsets are counted in `body`, which starts where `bytes` does.
    let total = body.len();
    let e = |e| to_error(e, total);
    let (mut r, h) = header(body).map_err(e)?;
    let joints_start = r;
    for _ in 0..h.joints {
        r = joint_entry(r).map_err(e)?.0;
    }
    let joint_table = &joints_start[..joints_start.len() - r.len()];
    for _ in 0..h.templates {
        let at = r.len();
        let (next, t) = template(r, h.joints as usize).map_err(e)?;
        sink(t).map_err(|p| p.at(total - at))?;
        r = next;
    }
    if !r.is_empty() {
        return Err(Problem::Trailing.at(total - r.len()));
    }
    Ok((h, joint_table))
}

/// Check that `bytes` is a valid pack of any number of templates, without keeping a view; returns
/// its header.
///
/// # Errors
/// As [`Pack::parse`](super::Pack::parse), without [`PackError::CapacityExceeded`].
pub fn validate(bytes: &[u8]) -> Result<Header, PackError> {
    walk(bytes, |_| Ok(())).map(|(h, _)| h)
}
