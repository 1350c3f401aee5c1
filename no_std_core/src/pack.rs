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
//! [`PackError::NoSuchJoint`].

use core::str;

use crc::{Crc, CRC_32_ISO_HDLC};
use nom::bytes::complete::take;
use nom::error::{ErrorKind, ParseError};
use nom::number::complete::{le_f32, le_u16, le_u32, u8 as le_u8};
use nom::IResult;

use crate::error::{Capacity, EmitError, PackError};
use crate::motion::{Feature, JointKind, Sample};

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
const CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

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

/// The fixed header of a pack, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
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
struct TemplateIndex<'a> {
    label: &'a str,
    threshold: f32,
    spring_threshold: f32,
    frames: u32,
    /// The J joint blocks `count | count x feature`, validated.
    features: &'a [u8],
    spring_frames: u16,
    /// `spring_frames x J` samples, validated.
    spring: &'a [u8],
}

/// A parse failure inside the grammar: `rest` is the length of the input where the item starts,
/// turned into an absolute offset at the top (`total - rest`). `problem: None` means the bytes
/// ran out (nom's own error).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Fail {
    rest: usize,
    problem: Option<Problem>,
}

/// What a [`Fail`] is about; [`Problem::at`] gives the public error at an offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Problem {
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
    fn at(self, offset: usize) -> PackError {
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

type Res<'a, T> = IResult<&'a [u8], T, Fail>;

fn fail<T>(at: &[u8], p: Problem) -> Res<'_, T> {
    Err(nom::Err::Failure(Fail {
        rest: at.len(),
        problem: Some(p),
    }))
}

/// The public error of a grammar failure, over an input of `total` bytes.
fn to_error(e: nom::Err<Fail>, total: usize) -> PackError {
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
fn finite_f32(i: &[u8]) -> Res<'_, f32> {
    let (r, v) = le_f32(i)?;
    if v.is_finite() {
        Ok((r, v))
    } else {
        fail(i, Problem::NonFinite)
    }
}

/// Grammar: a finite `f32` at least 0 (weights, lambda, epsilon, thresholds).
fn nonneg_f32(i: &[u8]) -> Res<'_, f32> {
    let (r, v) = finite_f32(i)?;
    if v >= 0.0 {
        Ok((r, v))
    } else {
        fail(i, Problem::Negative)
    }
}

/// Grammar: `len u8 | len bytes of UTF-8` (joint names, template labels).
fn short_str(i: &[u8]) -> Res<'_, &str> {
    let (r, len) = le_u8(i)?;
    let (r, text) = take(len)(r)?;
    match str::from_utf8(text) {
        Ok(s) => Ok((r, s)),
        Err(_) => fail(i.get(1..).unwrap_or(&[]), Problem::Utf8),
    }
}

/// Grammar: the fixed header, magic to fps.
fn header(i: &[u8]) -> Res<'_, Header> {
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
fn joint_entry(i: &[u8]) -> Res<'_, JointInfo<'_>> {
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
fn feature(i: &[u8]) -> Res<'_, Feature> {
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
fn joint_features(i: &[u8]) -> Res<'_, (u16, &[u8])> {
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
fn sample(i: &[u8]) -> Res<'_, Sample> {
    let (r, x) = finite_f32(i)?;
    let (r, y) = finite_f32(r)?;
    let (r, z) = finite_f32(r)?;
    Ok((r, [x, y, z]))
}

/// Grammar: `spring_frames u16 | m x joints x sample`. Returns m and the sample bytes.
fn spring_block(i: &[u8], joints: usize) -> Res<'_, (u16, &[u8])> {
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
fn template(i: &[u8], joints: usize) -> Res<'_, TemplateIndex<'_>> {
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
fn check_crc(bytes: &[u8]) -> Result<&[u8], PackError> {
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
fn walk<'a>(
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
/// As [`Pack::parse`], without [`PackError::CapacityExceeded`].
pub fn validate(bytes: &[u8]) -> Result<Header, PackError> {
    walk(bytes, |_| Ok(())).map(|(h, _)| h)
}

/// A validated template pack of at most `K` templates, borrowing its bytes.
///
/// ```
/// use morphmatch_core::pack::{JointSpec, Pack, PackParts, TemplateSpec};
/// use morphmatch_core::{Feature, JointKind};
/// let joints = [JointSpec { kind: JointKind::Angle, weight: 1.0, name: "elbow" }];
/// let keys = [Feature::new([0.0; 3], 0.0, 0.5), Feature::new([90.0, 0.0, 0.0], 1.0, 0.5)];
/// let features: [&[Feature]; 1] = [&keys];
/// let templates = [TemplateSpec {
///     label: "wave", threshold: 40.0, spring_threshold: 0.0, frames: 30,
///     features: &features, spring: &[],
/// }];
/// let parts = PackParts { lambda: 128.0, epsilon: 10.0, fps: 30.0, joints: &joints, templates: &templates };
/// let mut buf = [0u8; 128];
/// let n = parts.emit(&mut buf).unwrap();
/// let pack = Pack::<4>::parse(&buf[..n]).unwrap();
/// let t = pack.template(0).unwrap();
/// assert_eq!((t.label(), t.threshold(), t.key_points(0)), ("wave", 40.0, Some(2)));
/// let mut out = [Feature::default(); 8];
/// assert_eq!(t.features(0, &mut out), Ok(2));
/// assert_eq!(out[1], keys[1]);
/// ```
#[derive(Debug, Clone)]
pub struct Pack<'a, const K: usize> {
    header: Header,
    joint_table: &'a [u8],
    templates: heapless::Vec<TemplateIndex<'a>, K>,
}

impl<'a, const K: usize> Pack<'a, K> {
    /// Read and validate a whole pack (see the [module docs](self) for the rules and their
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
    index: TemplateIndex<'a>,
    joints: usize,
}

/// The little-endian `u16` at `off`, 0 outside `b` (never reached on validated bytes).
fn read_u16(b: &[u8], off: usize) -> u16 {
    match b.get(off..off.saturating_add(2)) {
        Some(&[a, c]) => u16::from_le_bytes([a, c]),
        _ => 0,
    }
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

    /// The example's duration in frames at the pack's frame rate (T_k of DESIGN.md).
    pub fn frames(&self) -> u32 {
        self.index.frames
    }

    /// The byte offset, inside the features region, of joint `j`'s block and its count.
    fn block(&self, j: usize) -> Option<(usize, usize)> {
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
    /// The joints, in frame order.
    pub joints: &'p [JointSpec<'p>],
    /// The templates.
    pub templates: &'p [TemplateSpec<'p>],
}

/// Writes into a caller's buffer, never past its end.
struct Writer<'o> {
    out: &'o mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn put(&mut self, bytes: &[u8]) -> Result<(), EmitError> {
        let end = self.pos.saturating_add(bytes.len());
        let dst = self
            .out
            .get_mut(self.pos..end)
            .ok_or(EmitError::BufferTooSmall { needed: end })?;
        dst.copy_from_slice(bytes);
        self.pos = end;
        Ok(())
    }
    fn f32(&mut self, v: f32) -> Result<(), EmitError> {
        self.put(&v.to_le_bytes())
    }
    fn u16(&mut self, v: u16) -> Result<(), EmitError> {
        self.put(&v.to_le_bytes())
    }
}

const U16_MAX: usize = u16::MAX as usize;

impl PackParts<'_> {
    /// The exact size of the pack these parts make.
    ///
    /// # Errors
    /// [`EmitError`] for parts the format cannot hold (too many, too long, wrong shape).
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
        let mut n = HEADER_LEN + CHECKSUM_LEN;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simplify::assign_masses;
    use proptest::prelude::*;

    const A: [Feature; 2] = [
        Feature::new([0.0; 3], 0.0, 0.5),
        Feature::new([90.0, 0.0, 0.0], 1.0, 0.5),
    ];
    const B: [Feature; 3] = [
        Feature::new([1.0, 2.0, 3.0], 0.0, 0.25),
        Feature::new([4.0, 5.0, 6.0], 0.5, 0.5),
        Feature::new([7.0, 8.0, 9.0], 1.0, 0.25),
    ];
    const SPRING: [Sample; 4] = [
        [1.0, 2.0, 3.0],
        [4.0, 5.0, 6.0],
        [7.0, 8.0, 9.0],
        [10.0, 11.0, 12.0],
    ];

    /// A two-joint, two-template pack. Layout: header 0..24, joint "elbow" 24..35, "hand"
    /// 35..45; template 0 at 45 (label 46..50, thresholds 50..58, frames 58..62, joint 0's count
    /// at 62, features 64..104, joint 1's count at 104, features 106..166, spring frames at 166,
    /// samples 168..216); template 1 at 216.
    fn build() -> Vec<u8> {
        let joints = [
            JointSpec {
                kind: JointKind::Angle,
                weight: 1.0,
                name: "elbow",
            },
            JointSpec {
                kind: JointKind::Linear,
                weight: 0.5,
                name: "hand",
            },
        ];
        let f0: [&[Feature]; 2] = [&A, &B];
        let f1: [&[Feature]; 2] = [&B, &A];
        let templates = [
            TemplateSpec {
                label: "wave",
                threshold: 40.0,
                spring_threshold: 12.0,
                frames: 30,
                features: &f0,
                spring: &SPRING,
            },
            TemplateSpec {
                label: "bow",
                threshold: 55.5,
                spring_threshold: 0.0,
                frames: 45,
                features: &f1,
                spring: &[],
            },
        ];
        let parts = PackParts {
            lambda: 128.0,
            epsilon: 10.0,
            fps: 30.0,
            joints: &joints,
            templates: &templates,
        };
        let mut buf = vec![0; parts.buffer_len().unwrap()];
        assert_eq!(parts.emit(&mut buf), Ok(buf.len()));
        buf
    }

    /// Recompute the trailing checksum after an edit.
    fn reseal(b: &mut [u8]) {
        let n = b.len() - CHECKSUM_LEN;
        let c = checksum(&b[..n]);
        b[n..].copy_from_slice(&c.to_le_bytes());
    }

    fn put_f32(b: &mut [u8], at: usize, v: f32) {
        b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    }

    /// The error of a grammar function on `input`, offsets counted in `input`.
    fn err<T: core::fmt::Debug>(input: &[u8], r: Res<'_, T>) -> PackError {
        to_error(r.unwrap_err(), input.len())
    }

    fn f32s(vals: &[f32]) -> Vec<u8> {
        vals.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    #[test]
    fn kind_tags() {
        assert_eq!(KindTag::try_from(0), Ok(KindTag::Angle));
        assert_eq!(KindTag::try_from(1), Ok(KindTag::Linear));
        assert_eq!(KindTag::try_from(2), Err(2));
        assert_eq!(JointKind::from(KindTag::Linear), JointKind::Linear);
        assert_eq!(KindTag::from(JointKind::Angle) as u8, 0);
    }

    #[test]
    fn grammar_header() {
        let b = build();
        let (rest, h) = header(&b).unwrap();
        assert_eq!(b.len() - rest.len(), HEADER_LEN);
        assert_eq!(
            h,
            Header {
                joints: 2,
                templates: 2,
                lambda: 128.0,
                epsilon: 10.0,
                fps: 30.0
            }
        );
        let h = &b[..HEADER_LEN];
        let edit = |at: usize, bytes: &[u8]| {
            let mut c = h.to_vec();
            c[at..at + bytes.len()].copy_from_slice(bytes);
            c
        };
        let c = edit(0, b"MMPX");
        assert_eq!(err(&c, header(&c)), PackError::BadMagic);
        let c = edit(4, &2u16.to_le_bytes());
        assert_eq!(
            err(&c, header(&c)),
            PackError::UnsupportedVersion { version: 2 }
        );
        let c = edit(6, &1u16.to_le_bytes());
        assert_eq!(err(&c, header(&c)), PackError::BadFlags { flags: 1 });
        let c = edit(8, &0u16.to_le_bytes());
        assert_eq!(err(&c, header(&c)), PackError::NoJoints);
        let c = edit(12, &(-1.0f32).to_le_bytes());
        assert_eq!(err(&c, header(&c)), PackError::Negative { offset: 12 });
        let c = edit(16, &f32::NAN.to_le_bytes());
        assert_eq!(err(&c, header(&c)), PackError::NonFinite { offset: 16 });
        let c = edit(20, &0.0f32.to_le_bytes());
        assert_eq!(err(&c, header(&c)), PackError::BadFrameRate { offset: 20 });
        let c = edit(20, &f32::INFINITY.to_le_bytes());
        assert_eq!(err(&c, header(&c)), PackError::NonFinite { offset: 20 });
        let c = &h[..21];
        assert_eq!(err(c, header(c)), PackError::Truncated { offset: 20 });
    }

    #[test]
    fn grammar_short_str() {
        assert_eq!(short_str(b"\x03abcd").unwrap(), (&b"d"[..], "abc"));
        assert_eq!(short_str(b"\x00").unwrap(), (&b""[..], ""));
        let c = b"\x02\xff\xfe";
        assert_eq!(err(c, short_str(c)), PackError::BadUtf8 { offset: 1 });
        let c = b"\x05ab";
        assert_eq!(err(c, short_str(c)), PackError::Truncated { offset: 1 });
        let c = b"";
        assert_eq!(err(c, short_str(c)), PackError::Truncated { offset: 0 });
    }

    #[test]
    fn grammar_joint_entry() {
        let mut c = vec![1u8];
        c.extend(f32s(&[0.5]));
        c.extend(b"\x04hand");
        let (rest, j) = joint_entry(&c).unwrap();
        assert!(rest.is_empty());
        assert_eq!(
            j,
            JointInfo {
                kind: JointKind::Linear,
                weight: 0.5,
                name: "hand"
            }
        );
        let mut d = c.clone();
        d[0] = 7;
        assert_eq!(
            err(&d, joint_entry(&d)),
            PackError::BadKind { offset: 0, tag: 7 }
        );
        let mut d = c.clone();
        d[1..5].copy_from_slice(&(-0.1f32).to_le_bytes());
        assert_eq!(err(&d, joint_entry(&d)), PackError::Negative { offset: 1 });
        let d = &c[..8];
        assert_eq!(err(d, joint_entry(d)), PackError::Truncated { offset: 6 });
    }

    #[test]
    fn grammar_feature_and_joint_features() {
        let raw = f32s(&[1.0, 2.0, 3.0, 0.5, 0.25]);
        assert_eq!(
            feature(&raw).unwrap().1,
            Feature::new([1.0, 2.0, 3.0], 0.5, 0.25)
        );
        let block = |fs: &[[f32; 5]]| {
            let mut c = (fs.len() as u16).to_le_bytes().to_vec();
            for f in fs {
                c.extend(f32s(f));
            }
            c
        };
        let good = block(&[[0.0, 0.0, 0.0, 0.0, 0.5], [1.0, 1.0, 1.0, 1.0, 0.5]]);
        let (rest, (n, bytes)) = joint_features(&good).unwrap();
        assert_eq!((rest.len(), n, bytes.len()), (0, 2, 40));
        let c = block(&[]);
        assert_eq!(
            err(&c, joint_features(&c)),
            PackError::NoKeyPoints { offset: 0 }
        );
        let c = block(&[[0.0, 0.0, 0.0, 0.5, 0.5], [0.0, 0.0, 0.0, 0.4, 0.5]]);
        assert_eq!(
            err(&c, joint_features(&c)),
            PackError::BadTime { offset: 22 }
        );
        let c = block(&[[0.0, 0.0, 0.0, 1.5, 1.0]]);
        assert_eq!(
            err(&c, joint_features(&c)),
            PackError::BadTime { offset: 2 }
        );
        let c = block(&[[0.0, 0.0, 0.0, -0.1, 1.0]]);
        assert_eq!(
            err(&c, joint_features(&c)),
            PackError::BadTime { offset: 2 }
        );
        let c = block(&[[0.0, 0.0, 0.0, 0.0, 1.5], [0.0, 0.0, 0.0, 1.0, -0.5]]);
        assert_eq!(
            err(&c, joint_features(&c)),
            PackError::BadMass { offset: 22 }
        );
        let c = block(&[[0.0, 0.0, 0.0, 0.0, 0.5], [0.0, 0.0, 0.0, 1.0, 0.498]]);
        assert_eq!(
            err(&c, joint_features(&c)),
            PackError::BadMass { offset: 0 }
        );
        let c = block(&[[0.0, 0.0, 0.0, 0.0, 0.5], [0.0, 0.0, 0.0, 1.0, 0.5009]]);
        assert!(joint_features(&c).is_ok(), "within the tolerance");
        let c = block(&[[0.0, f32::NAN, 0.0, 0.0, 1.0]]);
        assert_eq!(
            err(&c, joint_features(&c)),
            PackError::NonFinite { offset: 6 }
        );
        let c = &good[..30];
        assert_eq!(
            err(c, joint_features(c)),
            PackError::Truncated { offset: 2 }
        );
    }

    #[test]
    fn grammar_sample_and_spring_block() {
        let mut c = 2u16.to_le_bytes().to_vec();
        c.extend(f32s(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
        let (rest, (m, raw)) = spring_block(&c, 1).unwrap();
        assert_eq!((rest.len(), m, raw.len()), (0, 2, 24));
        assert_eq!(sample(&raw[12..]).unwrap().1, [4.0, 5.0, 6.0]);
        assert_eq!(
            err(&c, spring_block(&c, 2)),
            PackError::Truncated { offset: 2 }
        );
        assert_eq!(spring_block(&[0, 0], 31).unwrap().1 .0, 0);
        c[10..14].copy_from_slice(&f32::NEG_INFINITY.to_le_bytes());
        assert_eq!(
            err(&c, spring_block(&c, 1)),
            PackError::NonFinite { offset: 10 }
        );
    }

    #[test]
    fn grammar_template() {
        let b = build();
        let body = &b[45..b.len() - CHECKSUM_LEN];
        let (rest, t) = template(body, 2).unwrap();
        assert_eq!(body.len() - rest.len(), 216 - 45);
        assert_eq!(
            (t.label, t.threshold, t.spring_threshold, t.frames),
            ("wave", 40.0, 12.0, 30)
        );
        assert_eq!(
            (t.features.len(), t.spring_frames, t.spring.len()),
            (104, 2, 48)
        );
        let mut c = body.to_vec();
        put_f32(&mut c, 5, -1.0);
        assert_eq!(err(&c, template(&c, 2)), PackError::Negative { offset: 5 });
    }

    #[test]
    fn grammar_checksum() {
        let b = build();
        assert_eq!(check_crc(&b).unwrap().len(), b.len() - CHECKSUM_LEN);
        let mut c = b.clone();
        *c.last_mut().unwrap() ^= 1;
        let stored = u32::from_le_bytes(c[c.len() - 4..].try_into().unwrap());
        assert_eq!(
            check_crc(&c),
            Err(PackError::ChecksumMismatch {
                stored,
                computed: stored ^ (1 << 24)
            })
        );
        assert_eq!(
            check_crc(&b[..HEADER_LEN]),
            Err(PackError::Truncated { offset: HEADER_LEN })
        );
    }

    #[test]
    fn parse_reads_everything_back() {
        let b = build();
        let p = Pack::<4>::parse(&b).unwrap();
        assert_eq!((p.joints(), p.templates()), (2, 2));
        assert_eq!((p.lambda(), p.epsilon(), p.fps()), (128.0, 10.0, 30.0));
        assert_eq!(
            p.joint(1),
            Some(JointInfo {
                kind: JointKind::Linear,
                weight: 0.5,
                name: "hand"
            })
        );
        assert_eq!(p.joint(0).unwrap().name, "elbow");
        assert_eq!(p.joint(2), None);
        assert!(p.template(2).is_none());
        let t = p.template(0).unwrap();
        assert_eq!(
            (t.key_points(0), t.key_points(1), t.key_points(2)),
            (Some(2), Some(3), None)
        );
        let mut out = [Feature::default(); 3];
        assert_eq!(t.features(1, &mut out), Ok(3));
        assert_eq!(out, B);
        assert_eq!(
            t.features(1, &mut out[..2]),
            Err(PackError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity: 2
            })
        );
        assert_eq!(
            t.features(5, &mut out),
            Err(PackError::NoSuchJoint { joint: 5 })
        );
        assert_eq!(t.spring_frames(), 2);
        assert_eq!(t.spring_sample(1, 0), Some([7.0, 8.0, 9.0]));
        assert_eq!(t.spring_sample(1, 1), Some([10.0, 11.0, 12.0]));
        assert_eq!(t.spring_sample(2, 0), None);
        assert_eq!(t.spring_sample(0, 2), None);
        let t = p.template(1).unwrap();
        assert_eq!(
            (t.label(), t.threshold(), t.frames(), t.spring_frames()),
            ("bow", 55.5, 45, 0)
        );
        assert_eq!(t.features(0, &mut out), Ok(3));
        assert_eq!(out, B);
        assert_eq!(validate(&b).unwrap().templates, 2);
    }

    #[test]
    fn parse_errors_in_order() {
        let b = build();
        assert_eq!(
            Pack::<1>::parse(&b).unwrap_err(),
            PackError::CapacityExceeded {
                what: Capacity::Templates,
                capacity: 1
            }
        );
        assert_eq!(
            Pack::<0>::parse(&b).unwrap_err().to_string(),
            "capacity exceeded: more than 0 templates"
        );
        // The version is named before the checksum is checked.
        let mut c = b.clone();
        c[4] = 9;
        assert_eq!(
            Pack::<4>::parse(&c).unwrap_err(),
            PackError::UnsupportedVersion { version: 9 }
        );
        let mut c = b.clone();
        c[0] = b'X';
        assert_eq!(Pack::<4>::parse(&c).unwrap_err(), PackError::BadMagic);
        assert_eq!(
            Pack::<4>::parse(b"MM").unwrap_err(),
            PackError::Truncated { offset: 2 }
        );
        assert_eq!(
            Pack::<4>::parse(b"").unwrap_err(),
            PackError::Truncated { offset: 0 }
        );
        assert_eq!(
            Pack::<4>::parse(b"PK\x03\x04").unwrap_err(),
            PackError::BadMagic
        );
        // A value error behind a valid checksum is found at its offset.
        let mut c = b.clone();
        put_f32(&mut c, 25, -2.0);
        reseal(&mut c);
        assert_eq!(
            Pack::<4>::parse(&c).unwrap_err(),
            PackError::Negative { offset: 25 }
        );
        let mut c = b.clone();
        c[24] = 3;
        reseal(&mut c);
        assert_eq!(
            Pack::<4>::parse(&c).unwrap_err(),
            PackError::BadKind { offset: 24, tag: 3 }
        );
        let mut c = b.clone();
        put_f32(&mut c, 64 + 20 + 12, 0.5);
        put_f32(&mut c, 64 + 12, 0.7);
        reseal(&mut c);
        assert_eq!(
            Pack::<4>::parse(&c).unwrap_err(),
            PackError::BadTime { offset: 84 }
        );
        // One template fewer declared: the second becomes trailing bytes.
        let mut c = b.clone();
        c[10] = 1;
        reseal(&mut c);
        assert_eq!(
            Pack::<4>::parse(&c).unwrap_err(),
            PackError::TrailingBytes { offset: 216 }
        );
        // One more declared: the bytes run out where the third would start.
        let mut c = b.clone();
        c[10] = 3;
        reseal(&mut c);
        let end = b.len() - CHECKSUM_LEN;
        assert_eq!(
            Pack::<4>::parse(&c).unwrap_err(),
            PackError::Truncated { offset: end }
        );
    }

    #[test]
    fn every_single_byte_corruption_is_rejected() {
        let b = build();
        for i in 0..b.len() {
            for flip in [0x01u8, 0x80, 0xff] {
                let mut c = b.clone();
                c[i] ^= flip;
                assert!(
                    Pack::<4>::parse(&c).is_err(),
                    "byte {i} ^ {flip:#x} accepted"
                );
            }
        }
        // Past the version, every corruption is caught by the checksum.
        let mut c = b.clone();
        c[100] ^= 0x10;
        assert!(matches!(
            Pack::<4>::parse(&c),
            Err(PackError::ChecksumMismatch { .. })
        ));
    }

    #[test]
    fn every_truncation_and_extension_is_rejected() {
        let b = build();
        for n in 0..b.len() {
            assert!(
                Pack::<4>::parse(&b[..n]).is_err(),
                "truncated to {n} accepted"
            );
        }
        let mut c = b.clone();
        c.push(0);
        assert!(Pack::<4>::parse(&c).is_err());
    }

    #[test]
    fn emit_errors() {
        let joints = [JointSpec {
            kind: JointKind::Angle,
            weight: 1.0,
            name: "j",
        }];
        let f: [&[Feature]; 1] = [&A];
        let t = |label, features, spring| TemplateSpec {
            label,
            threshold: 1.0,
            spring_threshold: 0.0,
            frames: 10,
            features,
            spring,
        };
        let parts = |joints, templates| PackParts {
            lambda: 1.0,
            epsilon: 1.0,
            fps: 30.0,
            joints,
            templates,
        };
        let mut buf = [0u8; 512];
        let ok = [t("a", &f, &[])];
        let n = parts(&joints, &ok).buffer_len().unwrap();
        assert_eq!(
            parts(&joints, &ok).emit(&mut buf[..n - 1]),
            Err(EmitError::BufferTooSmall { needed: n })
        );
        let long = "x".repeat(256);
        let bad = [t(&long, &f, &[])];
        assert_eq!(
            parts(&joints, &bad).emit(&mut buf),
            Err(EmitError::LabelTooLong { template: 0 })
        );
        let two: [&[Feature]; 2] = [&A, &A];
        let bad = [t("a", &two, &[])];
        assert_eq!(
            parts(&joints, &bad).emit(&mut buf),
            Err(EmitError::Shape { template: 0 })
        );
        let bad_j = [JointSpec {
            weight: f32::NAN,
            ..joints[0]
        }];
        assert_eq!(
            parts(&bad_j, &ok).emit(&mut buf),
            Err(EmitError::Invalid(PackError::NonFinite { offset: 25 }))
        );
        assert_eq!(
            parts(&[], &[]).emit(&mut buf),
            Err(EmitError::Invalid(PackError::NoJoints))
        );
        let heavy = [Feature::new([0.0; 3], 0.0, 0.9)];
        let hf: [&[Feature]; 1] = [&heavy];
        let bad = [t("a", &hf, &[])];
        assert!(matches!(
            parts(&joints, &bad).emit(&mut buf),
            Err(EmitError::Invalid(PackError::BadMass { .. }))
        ));
        let named = [JointSpec {
            name: &long,
            ..joints[0]
        }];
        assert_eq!(
            parts(&named, &ok).emit(&mut buf),
            Err(EmitError::NameTooLong { joint: 0 })
        );
    }

    /// Sorted times in [0, 1] with the simplifier's masses.
    fn key_points() -> impl Strategy<Value = Vec<Feature>> {
        prop::collection::vec((prop::array::uniform3(-1e4f32..1e4), 0.0f32..=1.0), 1..6).prop_map(
            |mut v| {
                v.sort_by(|a, b| a.1.total_cmp(&b.1));
                let mut f: Vec<Feature> = v
                    .into_iter()
                    .map(|(p, t)| Feature::new(p, t, 0.0))
                    .collect();
                assign_masses(&mut f);
                f
            },
        )
    }

    proptest! {
        #[test]
        fn emit_then_parse_round_trips(
            joints in prop::collection::vec(("\\PC{0,6}", any::<bool>(), 0.0f32..10.0), 1..4),
            templates in prop::collection::vec(
                ("\\PC{0,10}", 0.0f32..1e4, 0.0f32..1e4, any::<u32>(), 0usize..3, prop::collection::vec(key_points(), 4)),
                0..4,
            ),
            spring_values in prop::collection::vec(prop::array::uniform3(-1e3f32..1e3), 12),
            (lambda, epsilon, fps) in (0.0f32..500.0, 0.0f32..50.0, 0.5f32..1000.0),
        ) {
            let jn = joints.len();
            let js: Vec<JointSpec> = joints
                .iter()
                .map(|(n, lin, w)| JointSpec {
                    kind: if *lin { JointKind::Linear } else { JointKind::Angle },
                    weight: *w,
                    name: n,
                })
                .collect();
            let feats: Vec<Vec<&[Feature]>> = templates
                .iter()
                .map(|t| t.5[..jn].iter().map(Vec::as_slice).collect())
                .collect();
            let ts: Vec<TemplateSpec> = templates
                .iter()
                .zip(&feats)
                .map(|(t, f)| TemplateSpec {
                    label: &t.0,
                    threshold: t.1,
                    spring_threshold: t.2,
                    frames: t.3,
                    features: f,
                    spring: &spring_values[..t.4 * jn],
                })
                .collect();
            let parts = PackParts { lambda, epsilon, fps, joints: &js, templates: &ts };
            let mut buf = vec![0; parts.buffer_len().unwrap()];
            prop_assert_eq!(parts.emit(&mut buf), Ok(buf.len()));
            let p = Pack::<4>::parse(&buf).unwrap();
            prop_assert_eq!((p.lambda(), p.epsilon(), p.fps()), (lambda, epsilon, fps));
            prop_assert_eq!(p.joints(), jn);
            for (j, spec) in js.iter().enumerate() {
                let info = p.joint(j).unwrap();
                prop_assert_eq!((info.kind, info.weight, info.name), (spec.kind, spec.weight, spec.name));
            }
            prop_assert_eq!(p.templates(), ts.len());
            let mut out = [Feature::default(); 8];
            for (k, spec) in ts.iter().enumerate() {
                let t = p.template(k).unwrap();
                prop_assert_eq!(t.label(), spec.label);
                prop_assert_eq!((t.threshold(), t.spring_threshold(), t.frames()), (spec.threshold, spec.spring_threshold, spec.frames));
                for j in 0..jn {
                    let n = t.features(j, &mut out).unwrap();
                    prop_assert_eq!(&out[..n], spec.features[j]);
                    prop_assert_eq!(t.key_points(j), Some(n));
                }
                prop_assert_eq!(t.spring_frames() * jn, spec.spring.len());
                for f in 0..t.spring_frames() {
                    for j in 0..jn {
                        prop_assert_eq!(t.spring_sample(f, j), Some(spec.spring[f * jn + j]));
                    }
                }
            }
        }

        #[test]
        fn parse_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..300), seal in any::<bool>()) {
            let mut b = bytes;
            if seal && b.len() >= 10 {
                b[..6].copy_from_slice(b"MMPK\x01\x00");
                reseal(&mut b);
            }
            let _ = Pack::<4>::parse(&b);
        }
    }
}
