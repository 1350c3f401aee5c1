//! Delimited text: comma, tab or space separated, one frame a line, read a frame at a time.
//!
//! Columns are named by a header line, by a user's column map ([`ReadOptions::columns`], the
//! same names a header would hold), or by a preset ([`Layout::Kinect20`]). A name is:
//! - `joint.channel`, split at the last dot: `rx ry rz` are Euler angles in degrees (an
//!   [`JointKind::Angle`] joint, as mocap6's `lowerback.rx`), `x y z` positions or sensor axes (a
//!   [`JointKind::Linear`] joint), `tx ty tz` a translation kept apart from the joints; missing
//!   channels of a joint pad with 0;
//! - `time` or `time_s` (seconds), `time_ms`, `time_us` or `timestamp` (microseconds): the
//!   timestamp column, which then sets the frame rate;
//! - `seq_id` or `sequence`: a sequence id, to keep one sequence with [`ReadOptions::sequence`];
//! - `_` or empty: skipped. In a header, any other name is ignored and reported
//!   ([`StreamHeader::ignored`]); in a user's map it is an error.
//!
//! The delimiter is the first of `,` and tab found in the first line, else runs of blanks. Lines
//! that are empty or start with `#` are skipped. Every field must be a finite number.

use std::collections::HashMap;
use std::io::BufRead;

use morphmatch_core::motion::JointKind;

use super::lex::{blanks, number, number_f64};
use super::{
    read_line_capped, to_format_error, trim_eol, Format, FormatError, Layout, MotionStream, PErr,
    PResult, ReadOptions, StreamFrame, StreamHeader, MAX_LINE,
};

/// The 20 joints of the Kinect v1 skeleton, in MSRC-12's column order (NUI_SKELETON_POSITION_*).
pub const KINECT20_JOINTS: [&str; 20] = [
    "HipCenter",
    "Spine",
    "ShoulderCenter",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
];

/// The column names of the `kinect20` preset: `timestamp`, then per joint `J.x J.y J.z _` (the
/// fourth value, w, is dropped).
pub fn kinect20_columns() -> Vec<String> {
    let mut v = vec!["timestamp".to_string()];
    for j in KINECT20_JOINTS {
        for c in ["x", "y", "z"] {
            v.push(format!("{j}.{c}"));
        }
        v.push("_".into());
    }
    v
}

/// A field separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delimiter {
    /// `,`.
    Comma,
    /// A tab.
    Tab,
    /// Runs of spaces or tabs.
    Blanks,
}

/// The delimiter of a first line.
pub fn delimiter(line: &str) -> Delimiter {
    if line.contains(',') {
        Delimiter::Comma
    } else if line.contains('\t') {
        Delimiter::Tab
    } else {
        Delimiter::Blanks
    }
}

/// One field: the text up to the delimiter (or the end), and the rest after the delimiter.
/// Returns `None` as the rest after the last field.
pub fn field(i: &str, d: Delimiter) -> (&str, Option<&str>) {
    match d {
        Delimiter::Comma | Delimiter::Tab => {
            let c = if d == Delimiter::Comma { ',' } else { '\t' };
            match i.find(c) {
                Some(k) => (&i[..k], Some(&i[k + 1..])),
                None => (i, None),
            }
        }
        Delimiter::Blanks => {
            let k = i.find([' ', '\t']).unwrap_or(i.len());
            let (f, r) = i.split_at(k);
            let r = r.trim_start_matches([' ', '\t']);
            (f, if r.is_empty() { None } else { Some(r) })
        }
    }
}

/// All fields of a line.
pub fn record(line: &str, d: Delimiter) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = if d == Delimiter::Blanks {
        line.trim_matches([' ', '\t'])
    } else {
        line
    };
    loop {
        let (f, r) = field(rest, d);
        out.push(f);
        match r {
            Some(r) => rest = r,
            None => return out,
        }
    }
}

/// A whole field holding one finite number (blanks around it allowed).
pub fn value_field(i: &str) -> PResult<'_, f32> {
    let (r, _) = blanks(i)?;
    let (r, v) = number(r)?;
    let (r, _) = blanks(r)?;
    if !r.is_empty() {
        return PErr::fail(r, "a delimiter or end of line after a number");
    }
    Ok((r, v))
}

/// A whole field holding one finite `f64` number (timestamps).
pub fn time_field(i: &str) -> PResult<'_, f64> {
    let (r, _) = blanks(i)?;
    let (r, v) = number_f64(r)?;
    let (r, _) = blanks(r)?;
    if !r.is_empty() {
        return PErr::fail(r, "a delimiter or end of line after a number");
    }
    Ok((r, v))
}

/// What a column holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Role {
    /// Skipped.
    Skip,
    /// The timestamp, multiplied by this to make seconds.
    Time(f64),
    /// The sequence id.
    Sequence,
    /// Joint index, channel slot.
    Joint(usize, usize),
    /// Translation track index, slot.
    Track(usize, usize),
}

/// The parsed meaning of a column name: `Ok(None)` for a name that is not a known kind.
pub fn column_name(name: &str) -> Option<ColumnName<'_>> {
    let n = name.trim().trim_matches('"');
    match n {
        "" | "_" => return Some(ColumnName::Skip),
        "time" | "time_s" => return Some(ColumnName::Time(1.0)),
        "time_ms" => return Some(ColumnName::Time(1e-3)),
        "time_us" | "timestamp" => return Some(ColumnName::Time(1e-6)),
        "seq_id" | "sequence" => return Some(ColumnName::Sequence),
        _ => {}
    }
    let (joint, ch) = n.rsplit_once('.')?;
    if joint.is_empty() {
        return None;
    }
    let (kind, slot) = match ch {
        "rx" => (Some(JointKind::Angle), 0),
        "ry" => (Some(JointKind::Angle), 1),
        "rz" => (Some(JointKind::Angle), 2),
        "x" => (Some(JointKind::Linear), 0),
        "y" => (Some(JointKind::Linear), 1),
        "z" => (Some(JointKind::Linear), 2),
        "tx" => (None, 0),
        "ty" => (None, 1),
        "tz" => (None, 2),
        _ => return None,
    };
    Some(match kind {
        Some(k) => ColumnName::Joint(joint, k, slot),
        None => ColumnName::Track(joint, slot),
    })
}

/// A column name's meaning (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColumnName<'a> {
    /// Skipped.
    Skip,
    /// Timestamp with its scale to seconds.
    Time(f64),
    /// Sequence id.
    Sequence,
    /// A joint channel: joint, kind, slot.
    Joint(&'a str, JointKind, usize),
    /// A translation channel: joint, slot.
    Track(&'a str, usize),
}

/// Delimited text read a frame at a time.
pub struct CsvReader<R> {
    reader: R,
    file: String,
    sh: StreamHeader,
    roles: Vec<Role>,
    delim: Delimiter,
    line: String,
    line_no: usize,
    pending: bool,
    sequence: Option<String>,
}

impl<R: BufRead> CsvReader<R> {
    /// Read the header (or take the user's or preset's column names) from `reader`.
    ///
    /// # Errors
    /// A [`FormatError`]: an empty file, a first line that is not a header when no column map is
    /// given, a bad name in a user's map, or one channel named twice.
    pub fn new(mut reader: R, file: &str, opts: &ReadOptions) -> Result<Self, FormatError> {
        let mut line = String::new();
        let mut line_no = 0;
        loop {
            line_no += 1;
            if read_line_capped(&mut reader, &mut line, MAX_LINE, file, line_no)? == 0 {
                return Err(FormatError::syntax(
                    file,
                    line_no,
                    1,
                    "a header or a frame line",
                    "end of file",
                ));
            }
            let l = trim_eol(&line).trim();
            if !l.is_empty() && !l.starts_with('#') {
                break;
            }
        }
        let first = trim_eol(&line).trim_start_matches('\u{feff}').to_string();
        let delim = if opts.layout == Layout::Kinect20 {
            Delimiter::Blanks
        } else {
            delimiter(&first)
        };
        let first_is_data = value_field(record(&first, delim)[0]).is_ok();
        let (names, user, pending) = match (&opts.columns, opts.layout) {
            (Some(c), _) => (c.clone(), true, first_is_data),
            (None, Layout::Kinect20) => (kinect20_columns(), true, first_is_data),
            (None, Layout::Auto) => {
                if first_is_data {
                    return Err(FormatError::syntax(
                        file,
                        line_no,
                        1,
                        "a header line naming the columns (e.g. time,lowerback.rx; or give --columns or --layout)",
                        super::describe(&first),
                    ));
                }
                (
                    record(&first, delim)
                        .iter()
                        .map(|s| s.to_string())
                        .collect(),
                    false,
                    false,
                )
            }
        };
        let header_line = if user { 0 } else { line_no };
        let mut joints: Vec<String> = Vec::new();
        let mut kinds: Vec<JointKind> = Vec::new();
        let mut chans: Vec<Vec<&'static str>> = Vec::new();
        let mut tracks: Vec<String> = Vec::new();
        let mut seen: HashMap<(bool, String, usize), usize> = HashMap::new();
        let mut roles = Vec::with_capacity(names.len());
        let mut ignored = Vec::new();
        let mut has_time = false;
        let mut has_seq = false;
        let pos = |k: usize| -> usize {
            if user {
                1
            } else {
                let fields = record(&first, delim);
                let off = fields[k].as_ptr() as usize - first.as_ptr() as usize;
                first[..off].chars().count() + 1
            }
        };
        let bad = |k: usize, expected: &str, found: &str| {
            let line = if user { 0 } else { header_line };
            if user {
                FormatError::invalid(
                    file,
                    format!(
                        "column map entry {}: expected {expected}, found {found:?}",
                        k + 1
                    ),
                )
            } else {
                FormatError::syntax(file, line, pos(k), expected, format!("{found:?}"))
            }
        };
        const CH: [[&str; 3]; 3] = [["rx", "ry", "rz"], ["x", "y", "z"], ["tx", "ty", "tz"]];
        for (k, name) in names.iter().enumerate() {
            let role = match column_name(name) {
                None if user => {
                    return Err(bad(
                        k,
                        "joint.channel (rx ry rz x y z tx ty tz), time, time_us, seq_id or _",
                        name,
                    ))
                }
                None => {
                    ignored.push(name.trim().to_string());
                    Role::Skip
                }
                Some(ColumnName::Skip) => Role::Skip,
                Some(ColumnName::Time(s)) => {
                    if has_time {
                        return Err(bad(k, "one time column", name));
                    }
                    has_time = true;
                    Role::Time(s)
                }
                Some(ColumnName::Sequence) => {
                    has_seq = true;
                    Role::Sequence
                }
                Some(ColumnName::Joint(j, kind, slot)) => {
                    let ji = match joints.iter().position(|n| n == j) {
                        Some(ji) => {
                            if kinds[ji] != kind {
                                return Err(bad(k, "the same kind (angles rx ry rz or positions x y z) for every channel of a joint", name));
                            }
                            ji
                        }
                        None => {
                            joints.push(j.to_string());
                            kinds.push(kind);
                            chans.push(Vec::new());
                            joints.len() - 1
                        }
                    };
                    if seen.insert((true, j.to_string(), slot), k).is_some() {
                        return Err(bad(k, "each channel once", name));
                    }
                    chans[ji].push(CH[if kind == JointKind::Angle { 0 } else { 1 }][slot]);
                    Role::Joint(ji, slot)
                }
                Some(ColumnName::Track(j, slot)) => {
                    let ti = match tracks.iter().position(|n| n == j) {
                        Some(t) => t,
                        None => {
                            tracks.push(j.to_string());
                            tracks.len() - 1
                        }
                    };
                    if seen.insert((false, j.to_string(), slot), k).is_some() {
                        return Err(bad(k, "each channel once", name));
                    }
                    Role::Track(ti, slot)
                }
            };
            roles.push(role);
        }
        if opts.sequence.is_some() && !has_seq {
            return Err(FormatError::invalid(
                file,
                "--sequence needs a seq_id (or sequence) column",
            ));
        }
        let fps = opts.fps.unwrap_or(DEFAULT_FPS);
        let sh = StreamHeader {
            format: Format::Csv,
            joints,
            kinds,
            channels: chans.into_iter().map(|c| c.join(" ")).collect(),
            translations: tracks,
            fps,
            fps_assumed: opts.fps.is_none() && !has_time,
            declared_frames: None,
            ignored,
            skeleton: Vec::new(),
        };
        Ok(CsvReader {
            reader,
            file: file.to_string(),
            sh,
            roles,
            delim,
            line: if pending { line } else { String::new() },
            line_no: if pending { line_no - 1 } else { line_no },
            pending,
            sequence: opts.sequence.clone(),
        })
    }

    fn parse_line(&self, out: &mut StreamFrame) -> Result<bool, FormatError> {
        let l = trim_eol(&self.line);
        let fields = record(l, self.delim);
        let col = |f: &str| -> usize {
            let off = f.as_ptr() as usize - l.as_ptr() as usize;
            l[..off].chars().count() + 1
        };
        if fields.len() != self.roles.len() {
            let (at, found) = if fields.len() < self.roles.len() {
                (l.chars().count() + 1, "end of line".to_string())
            } else {
                let f = fields[self.roles.len()];
                (col(f), super::describe(f))
            };
            return Err(FormatError::syntax(
                &self.file,
                self.line_no,
                at,
                format!(
                    "{} fields (as the header has), got {}",
                    self.roles.len(),
                    fields.len()
                ),
                found,
            ));
        }
        out.time = None;
        out.joints.clear();
        out.joints.resize(self.sh.joints.len(), [0.0; 3]);
        out.translations.clear();
        out.translations
            .resize(self.sh.translations.len(), [0.0; 3]);
        let mut keep = true;
        for (f, role) in fields.iter().zip(&self.roles) {
            let err = |e| {
                let c = col(f);
                let mut fe = to_format_error(&self.file, f, self.line_no, e);
                if let FormatError::Syntax { column, .. } = &mut fe {
                    *column += c - 1;
                }
                fe
            };
            match *role {
                Role::Skip => {}
                Role::Sequence => {
                    if let Some(s) = &self.sequence {
                        keep &= f.trim() == s;
                    }
                }
                Role::Time(scale) => out.time = Some(time_field(f).map_err(err)?.1 * scale),
                Role::Joint(j, s) => out.joints[j][s] = value_field(f).map_err(err)?.1,
                Role::Track(t, s) => out.translations[t][s] = value_field(f).map_err(err)?.1,
            }
        }
        Ok(keep)
    }
}

/// The frame rate assumed for text without a time column when `--fps` is not given.
pub const DEFAULT_FPS: f64 = 30.0;

impl<R: BufRead> MotionStream for CsvReader<R> {
    fn header(&self) -> &StreamHeader {
        &self.sh
    }

    fn next_frame(&mut self, out: &mut StreamFrame) -> Result<bool, FormatError> {
        loop {
            self.line_no += 1;
            if self.pending {
                self.pending = false;
            } else if read_line_capped(
                &mut self.reader,
                &mut self.line,
                MAX_LINE,
                &self.file,
                self.line_no,
            )? == 0
            {
                return Ok(false);
            }
            let l = trim_eol(&self.line).trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            if self.parse_line(out)? {
                return Ok(true);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::formats::read_stream;

    fn read(text: &str, opts: &ReadOptions) -> Result<crate::motion::Clip, FormatError> {
        let mut r = CsvReader::new(text.as_bytes(), "t.csv", opts)?;
        read_stream(&mut r, "t.csv")
    }

    #[test]
    fn delimiters_and_fields() {
        assert_eq!(delimiter("a,b"), Delimiter::Comma);
        assert_eq!(delimiter("a\tb"), Delimiter::Tab);
        assert_eq!(delimiter("a b"), Delimiter::Blanks);
        assert_eq!(field("1,2", Delimiter::Comma), ("1", Some("2")));
        assert_eq!(field("1  2", Delimiter::Blanks), ("1", Some("2")));
        assert_eq!(record(" 1 2  3 ", Delimiter::Blanks), vec!["1", "2", "3"]);
        assert_eq!(record("1,,3", Delimiter::Comma), vec!["1", "", "3"]);
    }

    #[test]
    fn value_fields() {
        assert_eq!(value_field(" 1.5 "), Ok(("", 1.5)));
        assert!(value_field("1.5x").is_err());
        assert!(value_field("nan").is_err());
        assert_eq!(time_field("642926216"), Ok(("", 642926216.0)));
    }

    #[test]
    fn column_names() {
        assert_eq!(
            column_name("lowerback.rx"),
            Some(ColumnName::Joint("lowerback", JointKind::Angle, 0))
        );
        assert_eq!(column_name("root.ty"), Some(ColumnName::Track("root", 1)));
        assert_eq!(
            column_name("Hips.t.x"),
            Some(ColumnName::Joint("Hips.t", JointKind::Linear, 0))
        );
        assert_eq!(column_name("time_us"), Some(ColumnName::Time(1e-6)));
        assert_eq!(column_name("tstep_id"), None);
        assert_eq!(column_name(".x"), None);
    }

    #[test]
    fn mocap6_style_header() {
        let t =
            "seq_id,tstep_id,root.ty,lowerback.rx,lowerback.ry\n0,0,1,2,3\n0,1,4,5,6\n1,0,7,8,9\n";
        let c = read(t, &ReadOptions::default()).unwrap();
        assert_eq!(c.joint_names(), ["lowerback"]);
        assert_eq!(
            c.series(0),
            &[[2.0, 3.0, 0.0], [5.0, 6.0, 0.0], [8.0, 9.0, 0.0]]
        );
        assert_eq!(c.root_translation().unwrap()[1], [0.0, 4.0, 0.0]);
        assert!(c.fps_assumed());
        let one = ReadOptions {
            sequence: Some("1".into()),
            ..Default::default()
        };
        assert_eq!(read(t, &one).unwrap().frame_count(), 1);
    }

    #[test]
    fn time_column_sets_fps() {
        let c = read("time\ta.x\n0\t1\n0.5\t2\n1\t3\n", &ReadOptions::default()).unwrap();
        assert_eq!(c.fps(), 2.0);
        assert_eq!(c.kinds(), [JointKind::Linear]);
    }

    #[test]
    fn kinect20_preset() {
        let mut line = String::from("1000000");
        for j in 0..20 {
            line.push_str(&format!(" {j} {}.5 -1 1", j));
        }
        let t = format!("{line}\n{}\n", line.replacen("1000000", "1033333", 1));
        let o = ReadOptions {
            layout: Layout::Kinect20,
            ..Default::default()
        };
        let c = read(&t, &o).unwrap();
        assert_eq!(c.joint_count(), 20);
        assert_eq!(c.series(3)[0], [3.0, 3.5, -1.0]);
        assert!((c.fps() - 30.0003).abs() < 1e-3);
    }

    #[test]
    fn errors_have_positions() {
        let e = read("a.x,a.y\n1,2\n3\n", &ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:3:2: expected 2 fields"), "{e}");
        let e = read("a.x,a.y\n1,inf\n", &ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert_eq!(e, "t.csv:2:3: expected a number, found \"inf\"");
        let e = read("1,2\n", &ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:1:1: expected a header line"), "{e}");
        let e = read("a.x,a.x\n", &ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:1:5: expected each channel once"),
            "{e}"
        );
        let e = read("", &ReadOptions::default()).unwrap_err().to_string();
        assert!(e.contains("end of file"), "{e}");
    }
}
