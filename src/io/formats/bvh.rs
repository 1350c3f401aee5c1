//! BVH (Biovision Hierarchy): the HIERARCHY (ROOT, JOINT, End Site, OFFSET, CHANNELS with 1 to 6
//! channels in any order per joint, several roots allowed) and the MOTION section (`Frames:`,
//! `Frame Time:`, one line of channel values a frame).
//!
//! Rotation channels map to the sample's (x, y, z) by their names, whatever their order in the
//! file (CMU writes `Zrotation Yrotation Xrotation`); a joint with fewer than three rotation
//! channels pads with 0; a joint with none is not a joint of the clip. Position channels are kept
//! apart as the joint's translation track (docs/design.md, "The root").
//!
//! Two ways in: [`parse_str`] parses a whole text with `complete` parsers; [`BvhReader`] reads a
//! frame at a time from any [`BufRead`], the header through its `Frame Time:` line, then one
//! capped line a frame, so its memory is independent of the file's length. The declared frame
//! count is checked against the frames found (a truncated file is an error), never used to size
//! an allocation. Nesting depth, joint and channel counts are capped so that no input can exhaust
//! the stack or memory.

use std::io::BufRead;

use morphmatch_core::motion::JointKind;
use nom::Parser;

use super::lex::{blanks, keyword, line_end, number, number_f64, rest_of_line, space, unsigned};
use super::ClipBuilder;
use super::{
    read_line_capped, to_format_error, trim_eol, Format, FormatError, MotionStream, PErr, PResult,
    ReadOptions, StreamFrame, StreamHeader, MAX_LINE,
};
use crate::motion::Clip;

/// Deepest joint nesting accepted (CMU's deepest is 8).
pub const MAX_DEPTH: usize = 256;
/// Most joints (End Sites excluded) accepted in one hierarchy.
pub const MAX_JOINTS: usize = 4096;
/// Largest header accepted by the streaming reader, in bytes.
pub const MAX_HEADER: usize = 16 << 20;

/// One BVH channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// `Xposition`.
    Xposition,
    /// `Yposition`.
    Yposition,
    /// `Zposition`.
    Zposition,
    /// `Xrotation`.
    Xrotation,
    /// `Yrotation`.
    Yrotation,
    /// `Zrotation`.
    Zrotation,
}

impl Channel {
    /// The channel's name in a BVH file.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// Whether a rotation channel, and the sample slot (0 = x, 1 = y, 2 = z).
    pub fn slot(self) -> (bool, usize) {
        match self {
            Channel::Xposition => (false, 0),
            Channel::Yposition => (false, 1),
            Channel::Zposition => (false, 2),
            Channel::Xrotation => (true, 0),
            Channel::Yrotation => (true, 1),
            Channel::Zrotation => (true, 2),
        }
    }
}

/// One joint of the hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its name.
    pub name: String,
    /// Index of its parent in [`Header::joints`], `None` for a root.
    pub parent: Option<usize>,
    /// Its offset from the parent.
    pub offset: [f32; 3],
    /// Its channels, in file order.
    pub channels: Vec<Channel>,
}

/// A parsed HIERARCHY and MOTION header.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// Joints in file order (depth first).
    pub joints: Vec<Joint>,
    /// The declared frame count.
    pub frames: u64,
    /// Seconds per frame.
    pub frame_time: f64,
}

impl Header {
    /// Channels per frame line.
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }
}

/// A channel name.
pub fn channel(i: &str) -> PResult<'_, Channel> {
    let (r, w) = super::lex::word(i)?;
    let c = match w {
        "Xposition" => Channel::Xposition,
        "Yposition" => Channel::Yposition,
        "Zposition" => Channel::Zposition,
        "Xrotation" => Channel::Xrotation,
        "Yrotation" => Channel::Yrotation,
        "Zrotation" => Channel::Zrotation,
        _ => {
            return Err(nom::Err::Error(PErr::new(
                i,
                "a channel name (Xposition .. Zrotation)",
            )))
        }
    };
    Ok((r, c))
}

/// `CHANNELS n name*n`, 1 to 6 channels, none repeated.
pub fn channels(i: &str) -> PResult<'_, Vec<Channel>> {
    let (r, _) = keyword("CHANNELS")(i)?;
    let (r, _) = blanks(r)?;
    let count_at = r;
    let (mut r, n) = unsigned(r).map_err(fail_with(r, "a channel count"))?;
    if !(1..=6).contains(&n) {
        return PErr::fail(count_at, "a channel count from 1 to 6");
    }
    let mut out = Vec::with_capacity(n as usize);
    for _ in 0..n {
        let (r2, _) = blanks(r)?;
        let at = r2;
        let (r2, c) =
            channel(r2).map_err(fail_with(r2, "a channel name (Xposition .. Zrotation)"))?;
        if out.contains(&c) {
            return PErr::fail(at, "a channel not listed twice");
        }
        out.push(c);
        r = r2;
    }
    let (r, _) = line_end(r).map_err(fail_with_end(n))?;
    Ok((r, out))
}

fn fail_with<'a>(
    at: &'a str,
    what: &'static str,
) -> impl Fn(nom::Err<PErr<'a>>) -> nom::Err<PErr<'a>> {
    move |e| match e {
        nom::Err::Error(_) => nom::Err::Failure(PErr::new(at, what)),
        other => other,
    }
}

fn fail_with_end<'a>(n: u64) -> impl Fn(nom::Err<PErr<'a>>) -> nom::Err<PErr<'a>> {
    move |e| match e {
        nom::Err::Error(p) => nom::Err::Failure(PErr::new(
            p.input,
            format!("end of line after {n} channel names"),
        )),
        other => other,
    }
}

/// `OFFSET x y z`.
pub fn offset(i: &str) -> PResult<'_, [f32; 3]> {
    let (mut r, _) = keyword("OFFSET")(i)?;
    let mut v = [0.0f32; 3];
    for x in &mut v {
        let (r2, _) = blanks(r)?;
        let (r2, n) = number(r2).map_err(fail_with(r2, "an OFFSET coordinate"))?;
        *x = n;
        r = r2;
    }
    let (r, _) = line_end(r).map_err(|e| match e {
        nom::Err::Error(p) => {
            nom::Err::Failure(PErr::new(p.input, "end of line after 3 OFFSET values"))
        }
        o => o,
    })?;
    Ok((r, v))
}

/// `End Site { OFFSET x y z }`.
pub fn end_site(i: &str) -> PResult<'_, ()> {
    let (r, _) = (keyword("End"), blanks, keyword("Site"), rest_of_line).parse(i)?;
    let (r, _) = space(r)?;
    let (r, _) = open_brace(r)?;
    let (r, _) = space(r)?;
    let (r, _) = offset(r).map_err(fail_with(r, "OFFSET"))?;
    let (r, _) = space(r)?;
    close_brace(r)
}

/// `{` on its own line.
pub fn open_brace(i: &str) -> PResult<'_, ()> {
    match i.strip_prefix('{') {
        Some(r) => Ok((line_end(r).map(|(r, _)| r).unwrap_or(r), ())),
        None => PErr::fail(i, "\"{\""),
    }
}

/// `}`.
pub fn close_brace(i: &str) -> PResult<'_, ()> {
    match i.strip_prefix('}') {
        Some(r) => Ok((line_end(r).map(|(r, _)| r).unwrap_or(r), ())),
        None => PErr::fail(i, "\"}\""),
    }
}

/// A joint name: the rest of the line (BVH names may hold spaces).
pub fn joint_name(i: &str) -> PResult<'_, &str> {
    let (r, _) = blanks(i)?;
    let (r2, name) = rest_of_line(r)?;
    if name.is_empty() {
        return PErr::fail(r, "a joint name");
    }
    Ok((r2, name))
}

/// A `ROOT` or `JOINT` block with its children, appended depth first to `out`.
pub fn joint_block<'a>(
    i: &'a str,
    kw: &'static str,
    parent: Option<usize>,
    depth: usize,
    out: &mut Vec<Joint>,
) -> PResult<'a, ()> {
    if depth > MAX_DEPTH {
        return PErr::fail(i, "at most 256 nested joints");
    }
    if out.len() >= MAX_JOINTS {
        return PErr::fail(i, "at most 4096 joints");
    }
    let (r, _) = keyword(kw)(i)?;
    let (r, name) = joint_name(r)?;
    let (r, _) = space(r)?;
    let (r, _) = open_brace(r)?;
    let (r, _) = space(r)?;
    let (r, off) = offset(r).map_err(fail_with(r, "OFFSET"))?;
    let (r, _) = space(r)?;
    let (mut r, chans) = match channels(r) {
        Ok(x) => x,
        Err(nom::Err::Error(_)) => (r, Vec::new()),
        Err(e) => return Err(e),
    };
    let me = out.len();
    out.push(Joint {
        name: name.to_string(),
        parent,
        offset: off,
        channels: chans,
    });
    loop {
        let (r2, _) = space(r)?;
        r = r2;
        if r.starts_with('}') {
            return close_brace(r);
        }
        if keyword("JOINT")(r).is_ok() {
            let (r2, _) = joint_block(r, "JOINT", Some(me), depth + 1, out)?;
            r = r2;
        } else if keyword("End")(r).is_ok() {
            let (r2, _) = end_site(r)?;
            r = r2;
        } else {
            return PErr::fail(r, "JOINT, End Site or \"}\"");
        }
    }
}

/// `HIERARCHY` and one or more `ROOT` blocks.
pub fn hierarchy(i: &str) -> PResult<'_, Vec<Joint>> {
    let (r, _) = space(i.trim_start_matches('\u{feff}'))?;
    let (r, _) = keyword("HIERARCHY")(r).map_err(fail_with(r, "HIERARCHY"))?;
    let (mut r, _) = space(r)?;
    let mut joints = Vec::new();
    let (r2, _) = joint_block(r, "ROOT", None, 0, &mut joints).map_err(fail_with(r, "ROOT"))?;
    r = r2;
    loop {
        let (r2, _) = space(r)?;
        r = r2;
        if keyword("ROOT")(r).is_err() {
            return Ok((r, joints));
        }
        let (r2, _) = joint_block(r, "ROOT", None, 0, &mut joints)?;
        r = r2;
    }
}

/// `MOTION`, `Frames: n`, `Frame Time: t` (t > 0), through the end of the `Frame Time:` line.
pub fn motion_header(i: &str) -> PResult<'_, (u64, f64)> {
    let (r, _) = keyword("MOTION")(i).map_err(fail_with(i, "MOTION"))?;
    let (r, _) = space(r)?;
    let (r, _) = nom::bytes::complete::tag("Frames:")(r)
        .map_err(|_: nom::Err<PErr>| nom::Err::Failure(PErr::new(r, "\"Frames:\"")))?;
    let (r, _) = blanks(r)?;
    let (r, frames) = unsigned(r).map_err(fail_with(r, "a frame count"))?;
    let (r, _) = line_end(r).map_err(fail_with_end_line)?;
    let (r, _) = space(r)?;
    let (r, _) = (keyword("Frame"), blanks, nom::bytes::complete::tag("Time:"))
        .parse(r)
        .map_err(|_: nom::Err<PErr>| nom::Err::Failure(PErr::new(r, "\"Frame Time:\"")))?;
    let (r, _) = blanks(r)?;
    let at = r;
    let (r, t) = number_f64(r).map_err(fail_with(r, "a frame time in seconds"))?;
    if t <= 0.0 {
        return PErr::fail(at, "a positive frame time");
    }
    let (r, _) = line_end(r).map_err(fail_with_end_line)?;
    Ok((r, (frames, t)))
}

fn fail_with_end_line(e: nom::Err<PErr<'_>>) -> nom::Err<PErr<'_>> {
    match e {
        nom::Err::Error(p) => nom::Err::Failure(PErr::new(p.input, "end of line")),
        o => o,
    }
}

/// Whether `line` opens as [`motion_header`]'s `Frame Time:` line does (any blanks between the
/// words, tabs included): the line [`BvhReader::new`] stops its header at.
fn is_frame_time_line(line: &str) -> bool {
    let r = line.trim_start_matches([' ', '\t', '\r', '\n']);
    (
        keyword("Frame"),
        blanks,
        nom::bytes::complete::tag::<_, _, PErr>("Time:"),
    )
        .parse(r)
        .is_ok()
}

/// The whole header: hierarchy then motion header.
pub fn header(i: &str) -> PResult<'_, Header> {
    let (r, joints) = hierarchy(i)?;
    let (r, (frames, frame_time)) = motion_header(r)?;
    Ok((
        r,
        Header {
            joints,
            frames,
            frame_time,
        },
    ))
}

/// One frame line of exactly `n` values separated by blanks, appended to `out`.
///
/// This is the hot loop of BVH reading: it walks the line's bytes with an index and converts
/// each value with [`super::lex::fast_f32`] (Clinger's exact fast path), falling back to the
/// general [`number`] parser for the rest.
pub fn frame_values<'a>(i: &'a str, n: usize, out: &mut Vec<f32>) -> PResult<'a, ()> {
    let b = i.as_bytes();
    let blank = |p: &mut usize| {
        while matches!(b.get(*p), Some(b' ' | b'\t')) {
            *p += 1;
        }
    };
    let mut p = 0;
    blank(&mut p);
    out.reserve(n);
    for k in 0..n {
        let v = match super::lex::fast_f32(&b[p..]) {
            (len, Some(v)) => {
                p += len;
                v
            }
            _ => match number(&i[p..]) {
                Ok((r, v)) => {
                    p = i.len() - r.len();
                    v
                }
                Err(nom::Err::Error(_)) => {
                    return PErr::fail(
                        &i[p..],
                        format!("{n} channel values (value {} is missing or bad)", k + 1),
                    )
                }
                Err(e) => return Err(e),
            },
        };
        out.push(v);
        let before = p;
        blank(&mut p);
        if p == before && k + 1 < n && !matches!(b.get(p), None | Some(b'\r' | b'\n')) {
            return PErr::fail(&i[p..], "a blank between values");
        }
    }
    match line_end(&i[p..]) {
        Ok(x) => Ok(x),
        Err(_) => PErr::fail(&i[p..], format!("end of line after {n} channel values")),
    }
}

/// How a frame's values become joint and translation samples.
#[derive(Debug, Clone)]
struct Decoder {
    /// (value index, joint, slot) of rotation values.
    rot: Vec<(usize, usize, usize)>,
    /// (value index, track, slot) of position values.
    pos: Vec<(usize, usize, usize)>,
}

fn stream_header(h: &Header) -> (StreamHeader, Decoder) {
    let mut joints = Vec::new();
    let mut kinds = Vec::new();
    let mut chans = Vec::new();
    let mut trans = Vec::new();
    let mut dec = Decoder {
        rot: Vec::new(),
        pos: Vec::new(),
    };
    let mut v = 0;
    for j in &h.joints {
        let has_rot = j.channels.iter().any(|c| c.slot().0);
        let has_pos = j.channels.iter().any(|c| !c.slot().0);
        let (ji, ti) = (joints.len(), trans.len());
        if has_rot {
            joints.push(j.name.clone());
            kinds.push(JointKind::Angle);
            chans.push(
                j.channels
                    .iter()
                    .filter(|c| c.slot().0)
                    .map(|c| c.name())
                    .collect::<Vec<_>>()
                    .join(" "),
            );
        }
        if has_pos {
            trans.push(j.name.clone());
        }
        for c in &j.channels {
            let (rot, slot) = c.slot();
            if rot {
                dec.rot.push((v, ji, slot));
            } else {
                dec.pos.push((v, ti, slot));
            }
            v += 1;
        }
    }
    (
        StreamHeader {
            format: Format::Bvh,
            joints,
            kinds,
            channels: chans,
            translations: trans,
            fps: 1.0 / h.frame_time,
            fps_assumed: false,
            declared_frames: Some(h.frames),
            ignored: Vec::new(),
            skeleton: h
                .joints
                .iter()
                .map(|j| crate::motion::Node {
                    name: j.name.clone(),
                    parent: j.parent,
                    offset: j.offset,
                })
                .collect(),
        },
        dec,
    )
}

impl Decoder {
    fn decode(&self, values: &[f32], sh: &StreamHeader, out: &mut StreamFrame) {
        out.time = None;
        out.joints.clear();
        out.joints.resize(sh.joints.len(), [0.0; 3]);
        out.translations.clear();
        out.translations.resize(sh.translations.len(), [0.0; 3]);
        for &(v, j, s) in &self.rot {
            out.joints[j][s] = values[v];
        }
        for &(v, t, s) in &self.pos {
            out.translations[t][s] = values[v];
        }
    }
}

fn frame_count_error(file: &str, line: usize, declared: u64, found: u64) -> FormatError {
    FormatError::syntax(
        file,
        line,
        1,
        format!("{declared} frames (as the Frames: line says)"),
        format!("end of file after {found}"),
    )
}

/// Parse a whole BVH text into a clip.
///
/// # Errors
/// A [`FormatError`] at the first malformed item, or when the frame count differs from the
/// `Frames:` line.
pub fn parse_str(text: &str, file: &str) -> Result<Clip, FormatError> {
    let (body, h) = header(text).map_err(|e| to_format_error(file, text, 1, e))?;
    let (sh, dec) = stream_header(&h);
    let mut b = ClipBuilder::new(&sh, file);
    let n = h.channel_count();
    // The declared count is not trusted for allocation: at most one frame per 2n bytes left.
    b.reserve((h.frames as usize).min(body.len() / (2 * n.max(1)) + 1));
    let mut line_no = super::locate(text, body).0;
    let mut values = Vec::with_capacity(n);
    let mut frame = StreamFrame::default();
    let mut found = 0u64;
    for line in body.split_inclusive('\n') {
        let l = trim_eol(line);
        if !l.trim().is_empty() {
            if found == h.frames {
                return Err(FormatError::syntax(
                    file,
                    line_no,
                    1,
                    format!(
                        "end of file after {} frames (as the Frames: line says)",
                        h.frames
                    ),
                    super::describe(l.trim_start()),
                ));
            }
            values.clear();
            frame_values(line, n, &mut values)
                .map_err(|e| to_format_error(file, line, line_no, e))?;
            dec.decode(&values, &sh, &mut frame);
            b.push(&frame);
            found += 1;
        }
        line_no += 1;
    }
    if found != h.frames {
        return Err(frame_count_error(file, line_no, h.frames, found));
    }
    b.finish(file)
}

/// A BVH file read a frame at a time from any reader.
pub struct BvhReader<R> {
    reader: R,
    file: String,
    header: Header,
    sh: StreamHeader,
    dec: Decoder,
    line: String,
    line_no: usize,
    values: Vec<f32>,
    found: u64,
}

impl<R: BufRead> BvhReader<R> {
    /// Read the header (through `Frame Time:`) from `reader`.
    ///
    /// # Errors
    /// A [`FormatError`] for a malformed or over-long header.
    pub fn new(mut reader: R, file: &str, _opts: &ReadOptions) -> Result<Self, FormatError> {
        let mut text = String::new();
        let mut line = String::new();
        let mut line_no = 0;
        loop {
            line_no += 1;
            let n = read_line_capped(&mut reader, &mut line, MAX_LINE, file, line_no)?;
            if n == 0 {
                break;
            }
            if text.len() + line.len() > MAX_HEADER {
                return Err(FormatError::syntax(
                    file,
                    line_no,
                    1,
                    "a header of at most 16 MiB",
                    "a longer header",
                ));
            }
            text.push_str(&line);
            if is_frame_time_line(&line) {
                break;
            }
        }
        let (rest, header) = header(&text).map_err(|e| to_format_error(file, &text, 1, e))?;
        debug_assert!(rest.trim().is_empty());
        let (sh, dec) = stream_header(&header);
        let n = header.channel_count();
        Ok(BvhReader {
            reader,
            file: file.to_string(),
            header,
            sh,
            dec,
            line,
            line_no,
            values: Vec::with_capacity(n),
            found: 0,
        })
    }

    /// The parsed hierarchy and motion header.
    pub fn bvh_header(&self) -> &Header {
        &self.header
    }

    /// The raw channel values of the next frame, in file order; `None` at the end.
    ///
    /// # Errors
    /// A [`FormatError`] at a malformed line, or when the frame count differs from `Frames:`.
    pub fn next_values(&mut self) -> Result<Option<&[f32]>, FormatError> {
        loop {
            self.line_no += 1;
            let got = read_line_capped(
                &mut self.reader,
                &mut self.line,
                MAX_LINE,
                &self.file,
                self.line_no,
            )?;
            if got == 0 {
                if self.found != self.header.frames {
                    return Err(frame_count_error(
                        &self.file,
                        self.line_no,
                        self.header.frames,
                        self.found,
                    ));
                }
                return Ok(None);
            }
            let l = trim_eol(&self.line);
            if l.trim().is_empty() {
                continue;
            }
            if self.found == self.header.frames {
                return Err(FormatError::syntax(
                    &self.file,
                    self.line_no,
                    1,
                    format!(
                        "end of file after {} frames (as the Frames: line says)",
                        self.header.frames
                    ),
                    super::describe(l.trim_start()),
                ));
            }
            self.values.clear();
            let n = self.header.channel_count();
            let line = &self.line;
            frame_values(line, n, &mut self.values)
                .map_err(|e| to_format_error(&self.file, line, self.line_no, e))?;
            self.found += 1;
            return Ok(Some(&self.values));
        }
    }
}

impl<R: BufRead> MotionStream for BvhReader<R> {
    fn header(&self) -> &StreamHeader {
        &self.sh
    }

    fn next_frame(&mut self, out: &mut StreamFrame) -> Result<bool, FormatError> {
        if self.next_values()?.is_none() {
            return Ok(false);
        }
        self.dec.decode(&self.values, &self.sh, out);
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n  JOINT Spine\n  {\n    OFFSET 0 1 0\n    CHANNELS 2 Xrotation Zrotation\n    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n1 2 3 30 20 10 5 6\n1 2 3 31 21 11 7 8\n";

    #[test]
    fn channel_names() {
        assert_eq!(channel("Zrotation x"), Ok((" x", Channel::Zrotation)));
        assert!(channel("Wrotation").is_err());
    }

    #[test]
    fn channels_line() {
        let (_, c) = channels("CHANNELS 3 Zrotation Yrotation Xrotation\n").unwrap();
        assert_eq!(
            c,
            vec![Channel::Zrotation, Channel::Yrotation, Channel::Xrotation]
        );
        assert!(matches!(
            channels("CHANNELS 7 Xrotation\n"),
            Err(nom::Err::Failure(_))
        ));
        assert!(matches!(
            channels("CHANNELS 2 Xrotation\n"),
            Err(nom::Err::Failure(_))
        ));
        assert!(matches!(
            channels("CHANNELS 2 Xrotation Xrotation\n"),
            Err(nom::Err::Failure(_))
        ));
    }

    #[test]
    fn offset_line() {
        assert_eq!(offset("OFFSET 1 -2 .5\r\n"), Ok(("", [1.0, -2.0, 0.5])));
        assert!(offset("OFFSET 1 2\n").is_err());
    }

    #[test]
    fn braces_and_end_site() {
        assert_eq!(open_brace("{\n x"), Ok((" x", ())));
        assert!(open_brace("x").is_err());
        assert_eq!(close_brace("}"), Ok(("", ())));
        assert!(end_site("End Site\n{\nOFFSET 0 0 1\n}\n").is_ok());
    }

    #[test]
    fn names() {
        assert_eq!(joint_name(" Left Arm\nx"), Ok(("x", "Left Arm")));
        assert!(joint_name(" \n").is_err());
    }

    #[test]
    fn hierarchy_and_motion_header() {
        let (r, h) = header(SMALL).unwrap();
        assert!(r.starts_with("1 2 3"));
        assert_eq!(h.joints.len(), 2);
        assert_eq!(h.joints[1].parent, Some(0));
        assert_eq!(h.frames, 2);
        assert_eq!(h.channel_count(), 8);
        assert!(
            hierarchy("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n}\nROOT b\n{\nOFFSET 0 0 0\n}\n")
                .is_ok()
        );
        assert!(matches!(
            motion_header("MOTION\nFrames: 1\nFrame Time: 0\n"),
            Err(nom::Err::Failure(_))
        ));
        assert!(joint_block_depth_capped());
    }

    fn joint_block_depth_capped() -> bool {
        let mut s = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n");
        for _ in 0..300 {
            s.push_str("JOINT j\n{\nOFFSET 0 0 0\n");
        }
        let mut out = Vec::new();
        let e = joint_block(&s["HIERARCHY\n".len()..], "ROOT", None, 0, &mut out).unwrap_err();
        matches!(e, nom::Err::Failure(p) if p.expected.contains("nested"))
    }

    #[test]
    fn frame_lines() {
        let mut v = Vec::new();
        assert_eq!(frame_values(" 1 2\t3 ", 3, &mut v), Ok(("", ())));
        assert_eq!(v, vec![1.0, 2.0, 3.0]);
        v.clear();
        assert!(matches!(
            frame_values("1 2", 3, &mut v),
            Err(nom::Err::Failure(_))
        ));
        assert!(matches!(
            frame_values("1 2 3 4", 3, &mut v),
            Err(nom::Err::Failure(_))
        ));
        assert!(matches!(
            frame_values("1 nan 3", 3, &mut v),
            Err(nom::Err::Failure(_))
        ));
    }

    #[test]
    fn whole_and_stream_agree() {
        let c = parse_str(SMALL, "t.bvh").unwrap();
        assert_eq!(c.joint_names(), ["Hips", "Spine"]);
        assert_eq!(c.series(0), &[[10.0, 20.0, 30.0], [11.0, 21.0, 31.0]]);
        assert_eq!(c.series(1), &[[5.0, 0.0, 6.0], [7.0, 0.0, 8.0]]);
        assert_eq!(
            c.root_translation(),
            Some(&[[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]][..])
        );
        assert_eq!(c.fps(), 2.0);
        let mut r = BvhReader::new(SMALL.as_bytes(), "t.bvh", &ReadOptions::default()).unwrap();
        let s = super::super::read_stream(&mut r, "t.bvh").unwrap();
        assert_eq!(s.series(1), c.series(1));
    }

    #[test]
    fn frame_count_checked() {
        let short = SMALL.replace("Frames: 2", "Frames: 3");
        let e = parse_str(&short, "t.bvh").unwrap_err().to_string();
        assert!(e.contains("expected 3 frames"), "{e}");
        let long = SMALL.replace("Frames: 2", "Frames: 1");
        let e = parse_str(&long, "t.bvh").unwrap_err().to_string();
        assert!(
            e.starts_with("t.bvh:20:1: expected end of file after 1 frames"),
            "{e}"
        );
    }

    #[test]
    fn tab_between_frame_and_time_ends_the_streamed_header() {
        // The grammar allows any blanks in `Frame Time:`; the streamed reader used to stop its
        // header only at a space, so it swallowed the frames into the header.
        let text = SMALL.replace("Frame Time:", "Frame\tTime:");
        let whole = parse_str(&text, "f").unwrap();
        let mut r = BvhReader::new(text.as_bytes(), "f", &ReadOptions::default()).unwrap();
        let streamed = crate::io::formats::read_stream(&mut r, "f").unwrap();
        assert_eq!(streamed.frame_count(), 2);
        assert_eq!(whole.all_series(), streamed.all_series());
        assert!(is_frame_time_line("  Frame \t Time: 0.5\r\n"));
        assert!(!is_frame_time_line("Frames: 2\n"));
        assert!(!is_frame_time_line("FrameTime: 0.5\n"));
    }
}
