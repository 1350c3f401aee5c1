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

use super::view::{Header, JointInfo, TemplateIndex};
use super::wire::{
    checksum, KindTag, CHECKSUM_LEN, FEATURE_LEN, HEADER_LEN, MAGIC, MASS_TOLERANCE, SAMPLE_LEN,
    VERSION,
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

/// Grammar: the fixed header, magic to fps.
pub(super) fn header(i: &[u8]) -> Res<'_, Header> {
    let (r, magic) = take(4usize)(i)?;
    if magic != MAGIC {
        return fail(i, Problem::BadMagic);
    }
    let (r2, version) = le_u16(r)?;
    if version != VERSION {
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
    Ok((
        r5,
        Header {
            joints,
            templates,
            lambda,
            epsilon,
            fps,
        },
    ))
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
    if version != VERSION {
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
