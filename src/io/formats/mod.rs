//! Motion file formats: BVH ([`bvh`]), Acclaim ASF/AMC ([`asf_amc`]) and delimited text ([`csv`]).
//!
//! Every parser is written with nom, one named function per grammar item, and never exposes
//! `IResult`: a failure becomes a [`FormatError`] that prints `file:line:column: expected ...,
//! found ...`. Every reader reads a frame at a time from any [`BufRead`] through the
//! [`MotionStream`] trait, with lines capped in length ([`read_line_capped`]), so memory does not
//! grow with the file's length and a lying header (`Frames: 4000000000`) cannot make it allocate:
//! declared counts are only ever checked, never trusted for an allocation. [`read_path`] reads a
//! whole file into a [`Clip`]; BVH also has a whole-text parser ([`bvh::parse_str`]).
//!
//! No function here panics on any input; NaN and infinite values are rejected with a position.

pub mod asf_amc;
pub mod bvh;
pub mod csv;
pub mod lex;
pub mod ucr;
pub mod weights;

use std::borrow::Cow;
use std::fmt;
use std::fs::File;
use std::io::{self, BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use morphmatch_core::motion::{JointKind, Sample};
use nom::error::{ContextError, ErrorKind, FromExternalError, ParseError};

use crate::motion::{Clip, ClipParts, Track};

/// The longest line any reader accepts, in bytes (a BVH frame of 1,000 joints x 6 channels at
/// 40 bytes a value is 240 kB): a file without line ends cannot make a reader buffer it whole.
pub const MAX_LINE: usize = 4 << 20;

/// A file that could not be read as motion.
#[derive(Debug)]
pub enum FormatError {
    /// The file could not be opened or read.
    Io {
        /// The file's name as given.
        file: String,
        /// The cause.
        source: io::Error,
    },
    /// The text does not follow the format's grammar (or holds a value out of range).
    Syntax {
        /// The file's name as given.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// What the grammar wanted there.
        expected: String,
        /// What was there instead.
        found: String,
    },
    /// The file is readable but its options or content cannot form a clip (e.g. no joints).
    Invalid {
        /// The file's name as given.
        file: String,
        /// What is wrong.
        message: String,
    },
}

impl FormatError {
    /// A syntax error at a 1-based line and column.
    pub fn syntax(
        file: &str,
        line: usize,
        column: usize,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        FormatError::Syntax {
            file: file.to_string(),
            line,
            column,
            expected: expected.into(),
            found: found.into(),
        }
    }

    /// An invalid-content error.
    pub fn invalid(file: &str, message: impl Into<String>) -> Self {
        FormatError::Invalid {
            file: file.to_string(),
            message: message.into(),
        }
    }

    /// The 1-based (line, column) of a syntax error.
    pub fn position(&self) -> Option<(usize, usize)> {
        match self {
            FormatError::Syntax { line, column, .. } => Some((*line, *column)),
            _ => None,
        }
    }
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FormatError::Io { file, source } => write!(f, "{file}: {source}"),
            FormatError::Syntax {
                file,
                line,
                column,
                expected,
                found,
            } => write!(
                f,
                "{file}:{line}:{column}: expected {expected}, found {found}"
            ),
            FormatError::Invalid { file, message } => write!(f, "{file}: {message}"),
        }
    }
}

impl std::error::Error for FormatError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            FormatError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// The parse error of every grammar function: where it failed and what was expected there. The
/// innermost failure keeps its position; the first `context` label around it names it.
#[derive(Debug, Clone, PartialEq)]
pub struct PErr<'a> {
    /// The input where the failure happened.
    pub input: &'a str,
    /// What was expected there.
    pub expected: Cow<'static, str>,
    labelled: bool,
}

impl<'a> PErr<'a> {
    /// An error at `input` expecting `what`.
    pub fn new(input: &'a str, what: impl Into<Cow<'static, str>>) -> Self {
        PErr {
            input,
            expected: what.into(),
            labelled: true,
        }
    }

    /// As a nom failure (no backtracking).
    pub fn fail<T>(
        input: &'a str,
        what: impl Into<Cow<'static, str>>,
    ) -> nom::IResult<&'a str, T, Self> {
        Err(nom::Err::Failure(PErr::new(input, what)))
    }
}

impl<'a> ParseError<&'a str> for PErr<'a> {
    fn from_error_kind(input: &'a str, kind: ErrorKind) -> Self {
        PErr {
            input,
            expected: Cow::Owned(kind.description().to_string()),
            labelled: false,
        }
    }
    fn append(_: &'a str, _: ErrorKind, other: Self) -> Self {
        other
    }
    fn or(self, other: Self) -> Self {
        // Of two alternatives, report the one that got further.
        if other.input.len() < self.input.len() {
            other
        } else {
            self
        }
    }
}

impl<'a> ContextError<&'a str> for PErr<'a> {
    fn add_context(_: &'a str, ctx: &'static str, mut other: Self) -> Self {
        if !other.labelled {
            other.expected = Cow::Borrowed(ctx);
            other.labelled = true;
        }
        other
    }
}

impl<'a, E> FromExternalError<&'a str, E> for PErr<'a> {
    fn from_external_error(input: &'a str, kind: ErrorKind, _: E) -> Self {
        PErr::from_error_kind(input, kind)
    }
}

/// The result of a grammar function.
pub type PResult<'a, T> = nom::IResult<&'a str, T, PErr<'a>>;

/// The 1-based line and column (in characters) of `rest`, a suffix of `text`.
pub fn locate(text: &str, rest: &str) -> (usize, usize) {
    let offset = text.len().saturating_sub(rest.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// A short description of the text at `rest`: the token there, quoted, or "end of line" / "end of
/// file".
pub fn describe(rest: &str) -> String {
    if rest.is_empty() {
        return "end of file".to_string();
    }
    if rest.starts_with('\n') || rest.starts_with("\r\n") {
        return "end of line".to_string();
    }
    let tok: String = rest
        .chars()
        .take_while(|c| !c.is_whitespace())
        .take(24)
        .collect();
    if tok.is_empty() {
        let c = rest.chars().next().unwrap_or(' ');
        format!("{c:?}")
    } else {
        format!("\"{}\"", tok.escape_debug())
    }
}

/// Turn a nom error on `rest` (a suffix of `text`, which starts at 1-based line `first_line`)
/// into a [`FormatError`].
pub fn to_format_error(
    file: &str,
    text: &str,
    first_line: usize,
    e: nom::Err<PErr<'_>>,
) -> FormatError {
    match e {
        nom::Err::Error(p) | nom::Err::Failure(p) => {
            let (line, column) = locate(text, p.input);
            FormatError::syntax(
                file,
                line + first_line - 1,
                column,
                p.expected,
                describe(p.input),
            )
        }
        nom::Err::Incomplete(_) => {
            FormatError::syntax(file, first_line, 1, "more input", "end of file")
        }
    }
}

/// Read one line (through its `\n`, or to the end) into `buf`, refusing lines longer than `max`
/// bytes. Returns the bytes consumed (0 at the end of input). The line is validated as UTF-8.
///
/// # Errors
/// [`FormatError::Io`] on a read error; [`FormatError::Syntax`] for an over-long line (column
/// `max + 1`) or invalid UTF-8 (at the first invalid byte).
pub fn read_line_capped<R: BufRead + ?Sized>(
    reader: &mut R,
    buf: &mut String,
    max: usize,
    file: &str,
    line_no: usize,
) -> Result<usize, FormatError> {
    buf.clear();
    let mut bytes = std::mem::take(buf).into_bytes();
    let mut total = 0usize;
    loop {
        let chunk = match reader.fill_buf() {
            Ok(c) => c,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(source) => {
                return Err(FormatError::Io {
                    file: file.to_string(),
                    source,
                })
            }
        };
        if chunk.is_empty() {
            break;
        }
        let (take, done) = match memchr::memchr(b'\n', chunk) {
            Some(i) => (i + 1, true),
            None => (chunk.len(), false),
        };
        if bytes.len() + take > max + 1 {
            return Err(FormatError::syntax(
                file,
                line_no,
                max + 1,
                format!("a line of at most {max} bytes"),
                "a longer line",
            ));
        }
        bytes.extend_from_slice(&chunk[..take]);
        reader.consume(take);
        total += take;
        if done {
            break;
        }
    }
    match String::from_utf8(bytes) {
        Ok(s) => {
            *buf = s;
            Ok(total)
        }
        Err(e) => {
            let valid = e.utf8_error().valid_up_to();
            let bytes = e.into_bytes();
            let prefix = String::from_utf8_lossy(&bytes[..valid]);
            Err(FormatError::syntax(
                file,
                line_no,
                prefix.chars().count() + 1,
                "UTF-8 text",
                format!("byte 0x{:02x}", bytes[valid]),
            ))
        }
    }
}

/// `line` without its line end (`\n` or `\r\n`).
pub fn trim_eol(line: &str) -> &str {
    let l = line.strip_suffix('\n').unwrap_or(line);
    l.strip_suffix('\r').unwrap_or(l)
}

/// A motion file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Biovision Hierarchy.
    Bvh,
    /// Acclaim AMC motion with its ASF skeleton.
    Amc,
    /// Delimited text.
    Csv,
}

impl Format {
    /// The format's short name.
    pub fn name(self) -> &'static str {
        match self {
            Format::Bvh => "bvh",
            Format::Amc => "asf/amc",
            Format::Csv => "csv",
        }
    }
}

/// A preset column layout for headerless delimited text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Layout {
    /// Pick the reader by the file's extension and header.
    #[default]
    Auto,
    /// MSRC-12 Kinect: a timestamp in microseconds, then 20 joints x (x, y, z, w), no header.
    Kinect20,
}

/// How to read a motion file.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// A preset layout; [`Layout::Auto`] picks by extension and header.
    pub layout: Layout,
    /// The frame rate, for formats that do not state it (AMC, CSV without a time column).
    pub fps: Option<f64>,
    /// The ASF skeleton of an AMC file; by default the only `.asf` file in the AMC's folder.
    pub skeleton: Option<PathBuf>,
    /// Delimited text: column names given by the user, as a header line would name them.
    pub columns: Option<Vec<String>>,
    /// Delimited text: keep only the rows whose `seq_id` (or `sequence`) column has this value.
    pub sequence: Option<String>,
    /// Keep root (and other) translation channels as extra linear joints instead of apart.
    pub translation_as_joint: bool,
}

/// What a stream yields each frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StreamFrame {
    /// The frame's time in seconds, where the file gives one.
    pub time: Option<f64>,
    /// One sample per joint of [`StreamHeader::joints`].
    pub joints: Vec<Sample>,
    /// One sample per translation track of [`StreamHeader::translations`].
    pub translations: Vec<Sample>,
}

/// The shape of a motion stream, known before its first frame.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamHeader {
    /// The format.
    pub format: Format,
    /// Joint names, in frame order.
    pub joints: Vec<String>,
    /// Per joint, what its channels hold.
    pub kinds: Vec<JointKind>,
    /// Per joint, its channels as the file names them (e.g. `Zrotation Yrotation Xrotation`).
    pub channels: Vec<String>,
    /// Names of the joints whose translation channels are kept apart, in frame order.
    pub translations: Vec<String>,
    /// Frames per second.
    pub fps: f64,
    /// Whether `fps` was assumed rather than read from the file.
    pub fps_assumed: bool,
    /// The frame count the file declares, if it declares one.
    pub declared_frames: Option<u64>,
    /// Columns present but not used (delimited text).
    pub ignored: Vec<String>,
    /// The skeleton's hierarchy, where the format declares one (BVH, ASF).
    pub skeleton: Vec<crate::motion::Node>,
}

/// A motion read a frame at a time; memory does not depend on the number of frames.
pub trait MotionStream {
    /// The stream's shape.
    fn header(&self) -> &StreamHeader;
    /// Read the next frame into `out` (resized to the header's joints); `Ok(false)` at the end.
    ///
    /// # Errors
    /// A [`FormatError`] with the position of the bad text.
    fn next_frame(&mut self, out: &mut StreamFrame) -> Result<bool, FormatError>;
}

/// Which format a file is, by its extension, then its first bytes.
pub fn detect(path: &Path, head: &str, opts: &ReadOptions) -> Format {
    if opts.layout == Layout::Kinect20 || opts.columns.is_some() {
        return Format::Csv;
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("bvh") => return Format::Bvh,
        Some("amc") => return Format::Amc,
        Some("csv" | "tsv" | "txt") => return Format::Csv,
        _ => {}
    }
    let t = head.trim_start_matches('\u{feff}').trim_start();
    if t.starts_with("HIERARCHY") {
        Format::Bvh
    } else if t.starts_with(":FULLY-SPECIFIED") || t.starts_with("#!OML:ASF") {
        Format::Amc
    } else {
        Format::Csv
    }
}

/// The display name of a path (`-` is standard input).
pub fn display_name(path: &Path) -> String {
    path.display().to_string()
}

/// Open `path` (or standard input for `-`) as a frame-at-a-time stream.
///
/// # Errors
/// A [`FormatError`] when the file cannot be opened or its header is malformed.
pub fn open_stream(path: &Path, opts: &ReadOptions) -> Result<Box<dyn MotionStream>, FormatError> {
    let name = display_name(path);
    let mut reader: Box<dyn BufRead> = if path == Path::new("-") {
        Box::new(BufReader::with_capacity(1 << 16, io::stdin()))
    } else {
        let f = File::open(path).map_err(|source| FormatError::Io {
            file: name.clone(),
            source,
        })?;
        Box::new(BufReader::with_capacity(1 << 16, f))
    };
    let head = {
        let buf = reader.fill_buf().map_err(|source| FormatError::Io {
            file: name.clone(),
            source,
        })?;
        String::from_utf8_lossy(&buf[..buf.len().min(256)]).into_owned()
    };
    if path != Path::new("-") && is_skeleton(path, &head) {
        return Err(skeleton_given(path));
    }
    Ok(match detect(path, &head, opts) {
        Format::Bvh => Box::new(bvh::BvhReader::new(reader, &name, opts)?),
        Format::Amc => {
            let asf = find_skeleton(path, &head, opts)?;
            let asf_name = display_name(&asf);
            let mut text = String::new();
            File::open(&asf)
                .and_then(|f| f.take(64 << 20).read_to_string(&mut text))
                .map_err(|source| FormatError::Io {
                    file: asf_name.clone(),
                    source,
                })?;
            let skel = asf_amc::parse_asf(&text, &asf_name)?;
            Box::new(asf_amc::AmcReader::new(reader, &name, skel, opts)?)
        }
        Format::Csv => Box::new(csv::CsvReader::new(reader, &name, opts)?),
    })
}

/// Whether a file is an ASF skeleton (by its extension, or a `:version`, `:units`, `:root` or
/// `:bonedata` keyword line in its first bytes, which an AMC file has none of).
fn is_skeleton(path: &Path, head: &str) -> bool {
    let ext = path.extension().and_then(|e| e.to_str());
    if ext.is_some_and(|e| e.eq_ignore_ascii_case("asf")) {
        return true;
    }
    if ext.is_some_and(|e| e.eq_ignore_ascii_case("amc")) {
        return false;
    }
    head.lines().map(str::trim_start).any(|l| {
        [":version", ":units", ":root", ":bonedata"]
            .iter()
            .any(|k| l.starts_with(k))
    })
}

/// The files beside `path` with extension `ext` (any case), sorted.
fn beside(path: &Path, ext: &str) -> Vec<PathBuf> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.extension()
                        .and_then(|e| e.to_str())
                        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
                })
                .collect()
        })
        .unwrap_or_default();
    found.sort();
    found
}

/// The error for an ASF skeleton given where motion is expected: it names the AMC motion files
/// beside it (the first few), or asks for one.
fn skeleton_given(path: &Path) -> FormatError {
    let amcs = beside(path, "amc");
    let names: Vec<String> = amcs.iter().take(4).map(|p| display_name(p)).collect();
    let what = match amcs.len() {
        0 => "give its AMC motion file (the skeleton is found beside it, or given with --skeleton)"
            .to_string(),
        1 => format!("give its AMC motion file: {}", names[0]),
        n if n <= 4 => format!("give one of its AMC motion files: {}", names.join(", ")),
        n => format!(
            "give one of its AMC motion files: {} and {} more",
            names.join(", "),
            n - 4
        ),
    };
    FormatError::invalid(
        &display_name(path),
        format!("this is an ASF skeleton, not motion: {what}"),
    )
}

/// The skeleton an AMC file's header names (`#!OML:ASF path` on its first line), if any.
fn named_skeleton(head: &str) -> Option<&str> {
    let first = head.lines().next()?.trim_start_matches('\u{feff}');
    let named = first.strip_prefix("#!OML:ASF")?.trim();
    (!named.is_empty()).then_some(named)
}

/// The ASF skeleton of an AMC file: the option, or the only `.asf` beside it.
fn find_skeleton(amc: &Path, head: &str, opts: &ReadOptions) -> Result<PathBuf, FormatError> {
    if let Some(s) = &opts.skeleton {
        return Ok(s.clone());
    }
    let dir = amc
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = display_name(amc);
    let entries = std::fs::read_dir(dir).map_err(|source| FormatError::Io {
        file: dir.display().to_string(),
        source,
    })?;
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("asf"))
        })
        .collect();
    found.sort();
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(FormatError::invalid(
            &name,
            match named_skeleton(head) {
                Some(n) => format!(
                    "no .asf skeleton beside this AMC file; its header names {n}: give that \
                     skeleton with --skeleton, or put it beside the AMC"
                ),
                None => "no .asf skeleton beside this AMC file: give the ASF it was recorded \
                         with (--skeleton)"
                    .to_string(),
            },
        )),
        _ => Err(FormatError::invalid(
            &name,
            "several .asf skeletons beside this AMC file: choose one with --skeleton",
        )),
    }
}

/// Read a whole stream into a clip.
///
/// # Errors
/// The stream's first error.
pub fn read_stream(stream: &mut dyn MotionStream, source: &str) -> Result<Clip, FormatError> {
    let h = stream.header().clone();
    let mut b = ClipBuilder::new(&h, source);
    let mut frame = StreamFrame::default();
    while stream.next_frame(&mut frame)? {
        b.push(&frame);
    }
    b.finish(source)
}

/// Read a whole motion file (or standard input for `-`) into a clip.
///
/// ```no_run
/// use morphmatch::io::formats::{read_path, ReadOptions};
/// let clip = read_path("walk.bvh".as_ref(), &ReadOptions::default()).unwrap();
/// println!("{} joints, {} frames at {} fps", clip.joint_count(), clip.frame_count(), clip.fps());
/// ```
///
/// # Errors
/// A [`FormatError`] naming the file, line and column of the first problem.
pub fn read_path(path: &Path, opts: &ReadOptions) -> Result<Clip, FormatError> {
    let name = display_name(path);
    let mut s = open_stream(path, opts)?;
    let mut clip = read_stream(s.as_mut(), &name)?;
    if opts.translation_as_joint {
        clip.translations_to_joints();
    }
    Ok(clip)
}

/// Collects a stream's frames into a [`Clip`].
#[derive(Debug)]
pub struct ClipBuilder {
    header: StreamHeader,
    series: Vec<Vec<Sample>>,
    tracks: Vec<Vec<Sample>>,
    times: Vec<f64>,
    timed: bool,
    frames: usize,
}

impl ClipBuilder {
    /// A builder for frames shaped by `header`.
    pub fn new(header: &StreamHeader, _source: &str) -> Self {
        ClipBuilder {
            header: header.clone(),
            series: vec![Vec::new(); header.joints.len()],
            tracks: vec![Vec::new(); header.translations.len()],
            times: Vec::new(),
            timed: true,
            frames: 0,
        }
    }

    /// Reserve room for `n` more frames (callers bound `n` by the bytes left, never by a
    /// declared count alone).
    pub fn reserve(&mut self, n: usize) {
        for s in self.series.iter_mut().chain(self.tracks.iter_mut()) {
            s.reserve(n);
        }
    }

    /// Append one frame.
    pub fn push(&mut self, f: &StreamFrame) {
        for (s, v) in self.series.iter_mut().zip(&f.joints) {
            s.push(*v);
        }
        for (s, v) in self.tracks.iter_mut().zip(&f.translations) {
            s.push(*v);
        }
        match f.time {
            Some(t) if self.timed => self.times.push(t),
            _ => {
                self.timed = false;
                self.times = Vec::new();
            }
        }
        self.frames += 1;
    }

    /// The clip.
    ///
    /// # Errors
    /// [`FormatError::Invalid`] when there is no joint or no frame.
    pub fn finish(self, source: &str) -> Result<Clip, FormatError> {
        let h = self.header;
        if h.joints.is_empty() {
            return Err(FormatError::invalid(
                source,
                "no joint with rotation or position channels",
            ));
        }
        if self.frames == 0 {
            return Err(FormatError::invalid(source, "no frames"));
        }
        let mut fps = h.fps;
        let times = if self.timed && self.frames > 0 {
            let span = self.times[self.frames - 1] - self.times[0];
            if self.frames > 1 && span > 0.0 {
                fps = (self.frames - 1) as f64 / span;
            }
            Some(self.times)
        } else {
            None
        };
        let fps_assumed = h.fps_assumed && (times.is_none() || self.frames < 2);
        Ok(Clip::from_parts(ClipParts {
            format: h.format.name(),
            source: source.to_string(),
            names: h.joints,
            kinds: h.kinds,
            channels: h.channels,
            fps,
            fps_assumed,
            series: self.series,
            tracks: h
                .translations
                .into_iter()
                .zip(self.tracks)
                .map(|(joint, series)| Track { joint, series })
                .collect(),
            skeleton: h.skeleton,
            times,
            frames: self.frames,
            ignored: h.ignored,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_lines_and_columns() {
        let t = "ab\ncdé\nfg";
        assert_eq!(locate(t, &t[0..]), (1, 1));
        assert_eq!(locate(t, &t[4..]), (2, 2));
        assert_eq!(locate(t, &t[t.len()..]), (3, 3));
    }

    #[test]
    fn describe_tokens() {
        assert_eq!(describe(""), "end of file");
        assert_eq!(describe("\r\nx"), "end of line");
        assert_eq!(describe("nan 1"), "\"nan\"");
    }

    #[test]
    fn capped_lines() {
        let mut r: &[u8] = b"abc\r\ndef";
        let mut s = String::new();
        assert_eq!(read_line_capped(&mut r, &mut s, 10, "f", 1).unwrap(), 5);
        assert_eq!(trim_eol(&s), "abc");
        assert_eq!(read_line_capped(&mut r, &mut s, 10, "f", 2).unwrap(), 3);
        assert_eq!(s, "def");
        assert_eq!(read_line_capped(&mut r, &mut s, 10, "f", 3).unwrap(), 0);
        let mut long: &[u8] = &[b'x'; 100];
        let e = read_line_capped(&mut long, &mut s, 10, "f", 7).unwrap_err();
        assert_eq!(e.position(), Some((7, 11)));
        let mut bad: &[u8] = b"ab\xff\n";
        let e = read_line_capped(&mut bad, &mut s, 10, "f", 1).unwrap_err();
        assert!(
            e.to_string()
                .contains("f:1:3: expected UTF-8 text, found byte 0xff"),
            "{e}"
        );
    }

    #[test]
    fn detect_by_extension_and_head() {
        let o = ReadOptions::default();
        assert_eq!(detect(Path::new("a.BVH"), "", &o), Format::Bvh);
        assert_eq!(detect(Path::new("-"), "HIERARCHY\n", &o), Format::Bvh);
        assert_eq!(detect(Path::new("-"), "time,a.rx\n", &o), Format::Csv);
        let k = ReadOptions {
            layout: Layout::Kinect20,
            ..o
        };
        assert_eq!(detect(Path::new("a.bvh"), "", &k), Format::Csv);
    }

    #[test]
    fn an_asf_given_for_motion_names_the_amc_beside_it() {
        let dir = std::env::temp_dir().join(format!("mm-asf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let asf = dir.join("walk.asf");
        std::fs::write(&asf, ":version 1.10\n:name VICON\n").unwrap();
        let e = open_stream(&asf, &ReadOptions::default()).err().unwrap();
        assert!(
            e.to_string()
                .contains("an ASF skeleton, not motion: give its AMC motion file ("),
            "{e}"
        );
        std::fs::write(dir.join("walk_01.amc"), ":FULLY-SPECIFIED\n").unwrap();
        let e = open_stream(&asf, &ReadOptions::default()).err().unwrap();
        let amc = dir.join("walk_01.amc").display().to_string();
        assert!(
            e.to_string()
                .contains(&format!("give its AMC motion file: {amc}")),
            "{e}"
        );
        // Found by its keywords under another name.
        let renamed = dir.join("skeleton.txt");
        std::fs::write(&renamed, "# ASF\n:version 1.10\n:units\n").unwrap();
        assert!(open_stream(&renamed, &ReadOptions::default())
            .err()
            .unwrap()
            .to_string()
            .contains("not motion"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_amc_without_its_skeleton_names_the_one_its_header_names() {
        let dir = std::env::temp_dir().join(format!("mm-amc-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let amc = dir.join("07_01.amc");
        std::fs::write(
            &amc,
            "#!OML:ASF F:\\VICON\\07.ASF\n:FULLY-SPECIFIED\n:DEGREES\n1\n",
        )
        .unwrap();
        let e = open_stream(&amc, &ReadOptions::default()).err().unwrap();
        assert!(
            e.to_string().contains(
                "no .asf skeleton beside this AMC file; its header names F:\\VICON\\07.ASF"
            ),
            "{e}"
        );
        std::fs::write(&amc, ":FULLY-SPECIFIED\n1\n").unwrap();
        let e = open_stream(&amc, &ReadOptions::default()).err().unwrap();
        assert!(
            e.to_string().contains("give the ASF it was recorded with"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
