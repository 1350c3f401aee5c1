//! Acclaim ASF (skeleton) and AMC (motion), CMU's native format.
//!
//! ASF: `:units` (`angle deg|rad`, `length`, `mass`), `:root` (`order` of the root's channels,
//! `axis`, `position`, `orientation`), `:bonedata` (`begin` .. `end` blocks with `id`, `name`,
//! `direction`, `length`, `axis x y z XYZ`, `dof`, `limits (lo hi)` one pair a dof, `-inf`/`inf`
//! allowed), `:hierarchy` (`begin`, `parent child...` lines, `end`); other sections are skipped.
//! Keywords and dof names are case-insensitive (`TX TY TZ`), `#` starts a comment line, CRLF is
//! accepted. [`parse_asf`] parses a whole text with `complete` parsers.
//!
//! AMC: header lines (`#` comments, `:FULLY-SPECIFIED`, `:DEGREES` / `:RADIANS`), then per frame
//! a frame-number line and one line a bone, `name v...` with the bone's dof values in the ASF's
//! order, bones in any order. [`AmcReader`] reads it a frame at a time, one capped line at a
//! time. Every bone with a dof must appear once per frame; an unknown bone or a wrong value
//! count is an error with its position.
//!
//! The clip's joints are the root (if its order has rotations) and every bone with a rotation
//! dof, in ASF order; angles are converted to degrees; translations (`tx ty tz`) are kept apart,
//! in the ASF's length units; `l` (bone length) dofs are read and dropped.

use std::collections::HashMap;
use std::io::BufRead;

use morphmatch_core::motion::JointKind;

use super::lex::{blanks, number, rest_of_line, unsigned, word};
use super::{
    read_line_capped, to_format_error, trim_eol, Format, FormatError, MotionStream, PErr, PResult,
    ReadOptions, StreamFrame, StreamHeader, MAX_LINE,
};

/// Most bones accepted in one skeleton.
pub const MAX_BONES: usize = 4096;

/// One degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dof {
    /// Rotation about x.
    Rx,
    /// Rotation about y.
    Ry,
    /// Rotation about z.
    Rz,
    /// Translation along x.
    Tx,
    /// Translation along y.
    Ty,
    /// Translation along z.
    Tz,
    /// Bone length.
    L,
}

impl Dof {
    fn name(self) -> &'static str {
        match self {
            Dof::Rx => "rx",
            Dof::Ry => "ry",
            Dof::Rz => "rz",
            Dof::Tx => "tx",
            Dof::Ty => "ty",
            Dof::Tz => "tz",
            Dof::L => "l",
        }
    }
}

/// A bone of the skeleton.
#[derive(Debug, Clone, PartialEq)]
pub struct Bone {
    /// Its name.
    pub name: String,
    /// Its degrees of freedom, in AMC value order.
    pub dof: Vec<Dof>,
    /// Its parent's name, from `:hierarchy`.
    pub parent: Option<String>,
    /// Where the bone ends relative to where it starts, in the rest pose: `direction` times
    /// `length` (zero when the bone does not say).
    pub offset: [f32; 3],
}

/// A parsed ASF skeleton.
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    /// Whether angles are in radians (`angle rad`).
    pub radians: bool,
    /// The `length` unit factor.
    pub length: f32,
    /// The root's channel order.
    pub root_order: Vec<Dof>,
    /// Bones in `:bonedata` order.
    pub bones: Vec<Bone>,
}

/// A dof name (case-insensitive).
pub fn dof(i: &str) -> PResult<'_, Dof> {
    let (r, w) = word(i)?;
    let d = match w.to_ascii_lowercase().as_str() {
        "rx" => Dof::Rx,
        "ry" => Dof::Ry,
        "rz" => Dof::Rz,
        "tx" => Dof::Tx,
        "ty" => Dof::Ty,
        "tz" => Dof::Tz,
        "l" => Dof::L,
        _ => return Err(nom::Err::Error(PErr::new(i, "a dof (rx ry rz tx ty tz l)"))),
    };
    Ok((r, d))
}

/// A list of dofs to the end of the line, none repeated.
pub fn dof_list(i: &str) -> PResult<'_, Vec<Dof>> {
    let mut out = Vec::new();
    let mut r = i;
    loop {
        let (r2, _) = blanks(r)?;
        if r2.is_empty() || r2.starts_with(['\r', '\n']) {
            let (r3, _) = rest_of_line(r2)?;
            return Ok((r3, out));
        }
        let (r3, d) = dof(r2).map_err(to_failure)?;
        if out.contains(&d) || out.len() >= 7 {
            return PErr::fail(r2, "each dof once");
        }
        out.push(d);
        r = r3;
    }
}

fn to_failure(e: nom::Err<PErr<'_>>) -> nom::Err<PErr<'_>> {
    match e {
        nom::Err::Error(p) => nom::Err::Failure(p),
        o => o,
    }
}

/// Blank lines and `#` comment lines.
pub fn skip_lines(i: &str) -> PResult<'_, ()> {
    let mut r = i;
    loop {
        let t = r.trim_start_matches([' ', '\t', '\r', '\n']);
        if t.starts_with('#') {
            r = rest_of_line(t)?.0;
        } else {
            return Ok((t, ()));
        }
    }
}

/// `n` numbers on the rest of the line, then the line's end.
pub fn numbers_line(i: &str, n: usize) -> PResult<'_, Vec<f32>> {
    let mut r = i;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let (r2, _) = blanks(r)?;
        let (r2, v) = number(r2).map_err(|e| match e {
            nom::Err::Error(p) => nom::Err::Failure(PErr::new(p.input, format!("{n} numbers"))),
            o => o,
        })?;
        out.push(v);
        r = r2;
    }
    let (r2, _) = blanks(r)?;
    if !(r2.is_empty() || r2.starts_with(['\r', '\n'])) {
        return PErr::fail(r2, format!("end of line after {n} numbers"));
    }
    Ok((rest_of_line(r2)?.0, out))
}

/// A `limits` bound: a number, or `-inf` / `inf`.
pub fn bound(i: &str) -> PResult<'_, f32> {
    let (r, _) = blanks(i)?;
    for (k, v) in [
        ("-inf", f32::NEG_INFINITY),
        ("+inf", f32::INFINITY),
        ("inf", f32::INFINITY),
    ] {
        if r.get(..k.len()).is_some_and(|p| p.eq_ignore_ascii_case(k)) {
            return Ok((&r[k.len()..], v));
        }
    }
    number(r)
}

/// One `(lo hi)` pair.
pub fn limit_pair(i: &str) -> PResult<'_, (f32, f32)> {
    let (r, _) = blanks(i)?;
    let r = r
        .strip_prefix('(')
        .ok_or_else(|| nom::Err::Error(PErr::new(r, "\"(\"")))?;
    let (r, lo) = bound(r).map_err(to_failure)?;
    let (r, hi) = bound(r).map_err(to_failure)?;
    let (r, _) = blanks(r)?;
    let r = r
        .strip_prefix(')')
        .ok_or_else(|| nom::Err::Failure(PErr::new(r, "\")\"")))?;
    let (r, _) = rest_of_line(r)?;
    Ok((r, (lo, hi)))
}

/// `:units` lines until the next section.
pub fn units(i: &str) -> PResult<'_, (bool, f32)> {
    let (mut r, _) = rest_of_line(i)?;
    let (mut radians, mut length) = (false, 1.0);
    loop {
        let (r2, _) = skip_lines(r)?;
        if r2.is_empty() || r2.starts_with(':') {
            return Ok((r2, (radians, length)));
        }
        let (r3, key) = word(r2)?;
        let (r3, _) = blanks(r3)?;
        match key.to_ascii_lowercase().as_str() {
            "angle" => {
                let (r4, v) =
                    word(r3).map_err(|_| nom::Err::Failure(PErr::new(r3, "deg or rad")))?;
                radians = match v.to_ascii_lowercase().as_str() {
                    "deg" | "degree" | "degrees" => false,
                    "rad" | "radian" | "radians" => true,
                    _ => return PErr::fail(r3, "deg or rad"),
                };
                r = rest_of_line(r4)?.0;
            }
            "length" => {
                let (r4, v) = number(r3).map_err(to_failure)?;
                length = v;
                r = rest_of_line(r4)?.0;
            }
            _ => r = rest_of_line(r3)?.0,
        }
    }
}

/// `:root` lines until the next section: the channel `order` (other keys read and dropped).
pub fn root_section(i: &str) -> PResult<'_, Vec<Dof>> {
    let (mut r, _) = rest_of_line(i)?;
    let mut order = None;
    loop {
        let (r2, _) = skip_lines(r)?;
        if r2.is_empty() || r2.starts_with(':') {
            return match order {
                Some(o) => Ok((r2, o)),
                None => PErr::fail(r2, "an order line in :root"),
            };
        }
        let (r3, key) = word(r2)?;
        if key.eq_ignore_ascii_case("order") {
            let (r4, o) = dof_list(r3)?;
            if o.contains(&Dof::L) {
                return PErr::fail(r3, "root channels tx ty tz rx ry rz");
            }
            order = Some(o);
            r = r4;
        } else {
            r = rest_of_line(r3)?.0;
        }
    }
}

/// One `begin` .. `end` bone block.
pub fn bone(i: &str) -> PResult<'_, Bone> {
    let (r, _) = skip_lines(i)?;
    let (r, b) = word(r)?;
    if !b.eq_ignore_ascii_case("begin") {
        return Err(nom::Err::Error(PErr::new(i.trim_start(), "begin")));
    }
    let (mut r, _) = rest_of_line(r)?;
    let (mut name, mut dofs) = (None, Vec::new());
    let (mut direction, mut length) = ([0.0f32; 3], 0.0f32);
    loop {
        let (r2, _) = skip_lines(r)?;
        if r2.is_empty() || r2.starts_with(':') {
            return PErr::fail(r2, "end");
        }
        let (r3, key) = word(r2)?;
        match key.to_ascii_lowercase().as_str() {
            "end" => {
                let r4 = rest_of_line(r3)?.0;
                return match name {
                    Some(n) => Ok((
                        r4,
                        Bone {
                            name: n,
                            dof: dofs,
                            parent: None,
                            offset: direction.map(|d| d * length),
                        },
                    )),
                    None => PErr::fail(r2, "a name line in the bone"),
                };
            }
            "name" => {
                let (r4, n) = rest_of_line(r3)?;
                if n.is_empty() || n.contains(char::is_whitespace) {
                    return PErr::fail(r3, "a bone name");
                }
                name = Some(n.to_string());
                r = r4;
            }
            "dof" => {
                let (r4, d) = dof_list(r3)?;
                dofs = d;
                r = r4;
            }
            "direction" => {
                let (r4, v) = numbers_line(r3, 3)?;
                direction = [v[0], v[1], v[2]];
                r = r4;
            }
            "length" => {
                let (r4, v) = numbers_line(r3, 1)?;
                length = v[0];
                r = r4;
            }
            "limits" => {
                let (mut r4, _) = limit_pair(r3).map_err(to_failure)?;
                while limit_pair(r4).is_ok() {
                    r4 = limit_pair(r4)?.0;
                }
                r = r4;
            }
            _ => r = rest_of_line(r3)?.0,
        }
    }
}

/// `:hierarchy`: `begin`, `parent child...` lines, `end`.
pub fn hierarchy(i: &str) -> PResult<'_, Vec<(String, String)>> {
    let (r, _) = rest_of_line(i)?;
    let (r, _) = skip_lines(r)?;
    let (r, b) = word(r).map_err(|_| nom::Err::Failure(PErr::new(r, "begin")))?;
    if !b.eq_ignore_ascii_case("begin") {
        return PErr::fail(r, "begin");
    }
    let (mut r, _) = rest_of_line(r)?;
    let mut links = Vec::new();
    loop {
        let (r2, _) = skip_lines(r)?;
        if r2.is_empty() || r2.starts_with(':') {
            return PErr::fail(r2, "end");
        }
        let (r3, line) = rest_of_line(r2)?;
        let mut words = line.split_whitespace();
        let parent = words.next().unwrap_or("");
        if parent.eq_ignore_ascii_case("end") {
            return Ok((r3, links));
        }
        for child in words {
            links.push((parent.to_string(), child.to_string()));
        }
        r = r3;
    }
}

/// The whole ASF text.
pub fn asf(i: &str) -> PResult<'_, Skeleton> {
    let mut sk = Skeleton {
        radians: false,
        length: 1.0,
        root_order: Vec::new(),
        bones: Vec::new(),
    };
    let mut links = Vec::new();
    let mut have_root = false;
    let mut r = i.trim_start_matches('\u{feff}');
    loop {
        let (r2, _) = skip_lines(r)?;
        if r2.is_empty() {
            break;
        }
        if !r2.starts_with(':') {
            return PErr::fail(
                r2,
                "a section keyword (:units, :root, :bonedata, :hierarchy, ...)",
            );
        }
        let (r3, key) = word(r2)?;
        match key.to_ascii_lowercase().as_str() {
            ":units" => {
                let (r4, (rad, len)) = units(r3)?;
                sk.radians = rad;
                sk.length = len;
                r = r4;
            }
            ":root" => {
                let (r4, o) = root_section(r3)?;
                sk.root_order = o;
                have_root = true;
                r = r4;
            }
            ":bonedata" => {
                let (mut r4, _) = rest_of_line(r3)?;
                loop {
                    let (r5, _) = skip_lines(r4)?;
                    if r5.is_empty() || r5.starts_with(':') {
                        break;
                    }
                    if sk.bones.len() >= MAX_BONES {
                        return PErr::fail(r5, "at most 4096 bones");
                    }
                    let (r6, b) = bone(r5).map_err(to_failure)?;
                    if b.name == "root" || sk.bones.iter().any(|x| x.name == b.name) {
                        return PErr::fail(r5, "a bone name not used before");
                    }
                    sk.bones.push(b);
                    r4 = r6;
                }
                r = r4;
            }
            ":hierarchy" => {
                let (r4, l) = hierarchy(r3)?;
                links = l;
                r = r4;
            }
            _ => {
                // :version, :name, :documentation and unknown sections: skip to the next section.
                let (mut r4, _) = rest_of_line(r3)?;
                loop {
                    let (r5, _) = skip_lines(r4)?;
                    if r5.is_empty() || r5.starts_with(':') {
                        break;
                    }
                    r4 = rest_of_line(r5)?.0;
                }
                r = r4;
            }
        }
    }
    if !have_root {
        return PErr::fail(r, "a :root section");
    }
    for (p, c) in links {
        if let Some(b) = sk.bones.iter_mut().find(|b| b.name == c) {
            b.parent = Some(p);
        }
    }
    Ok((r, sk))
}

/// Parse a whole ASF text.
///
/// # Errors
/// A [`FormatError`] at the first malformed item.
pub fn parse_asf(text: &str, file: &str) -> Result<Skeleton, FormatError> {
    asf(text)
        .map(|(_, s)| s)
        .map_err(|e| to_format_error(file, text, 1, e))
}

/// The skeleton's hierarchy as nodes: `root` first (at the origin), then the bones in
/// `:bonedata` order; a bone whose parent is not known hangs from `root`.
fn asf_nodes(skel: &Skeleton) -> Vec<crate::motion::Node> {
    let mut nodes = vec![crate::motion::Node {
        name: "root".into(),
        parent: None,
        offset: [0.0; 3],
    }];
    for b in &skel.bones {
        let parent = match &b.parent {
            Some(p) if p == "root" => Some(0),
            Some(p) => skel.bones.iter().position(|x| &x.name == p).map(|i| i + 1),
            None => Some(0),
        };
        nodes.push(crate::motion::Node {
            name: b.name.clone(),
            parent: parent.or(Some(0)),
            offset: b.offset,
        });
    }
    nodes
}

/// Where one AMC value goes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Joint(usize, usize),
    Track(usize, usize),
    Drop,
}

/// A frame-number line: an unsigned integer alone.
pub fn frame_number(i: &str) -> PResult<'_, u64> {
    let (r, _) = blanks(i)?;
    let (r, n) = unsigned(r)?;
    let (r, _) = blanks(r)?;
    if !r.is_empty() {
        return Err(nom::Err::Error(PErr::new(
            r,
            "end of line after the frame number",
        )));
    }
    Ok((r, n))
}

/// A bone line: the bone's name and the rest (its values).
pub fn bone_line(i: &str) -> PResult<'_, &str> {
    let (r, _) = blanks(i)?;
    word(r)
}

/// An AMC file read a frame at a time, against its skeleton.
pub struct AmcReader<R> {
    reader: R,
    file: String,
    sh: StreamHeader,
    bones: HashMap<String, (usize, Vec<Target>)>,
    required: usize,
    scale: f32,
    line: String,
    line_no: usize,
    /// A frame-number line has been read and its frame not yet.
    at_frame: bool,
    seen: Vec<u32>,
    frame_index: u32,
    values: Vec<f32>,
}

impl<R: BufRead> AmcReader<R> {
    /// Read the AMC header lines up to the first frame.
    ///
    /// # Errors
    /// A [`FormatError`] for a line that is neither a header line nor a frame number.
    pub fn new(
        mut reader: R,
        file: &str,
        skel: Skeleton,
        opts: &ReadOptions,
    ) -> Result<Self, FormatError> {
        let mut joints = Vec::new();
        let mut kinds = Vec::new();
        let mut chans = Vec::new();
        let mut tracks = Vec::new();
        let mut bones = HashMap::new();
        let mut add = |name: &str, dofs: &[Dof]| {
            let rot = dofs
                .iter()
                .any(|d| matches!(d, Dof::Rx | Dof::Ry | Dof::Rz));
            let tr = dofs
                .iter()
                .any(|d| matches!(d, Dof::Tx | Dof::Ty | Dof::Tz));
            let (ji, ti) = (joints.len(), tracks.len());
            if rot {
                joints.push(name.to_string());
                kinds.push(JointKind::Angle);
                chans.push(
                    dofs.iter()
                        .filter(|d| matches!(d, Dof::Rx | Dof::Ry | Dof::Rz))
                        .map(|d| d.name())
                        .collect::<Vec<_>>()
                        .join(" "),
                );
            }
            if tr {
                tracks.push(name.to_string());
            }
            let targets = dofs
                .iter()
                .map(|d| match d {
                    Dof::Rx => Target::Joint(ji, 0),
                    Dof::Ry => Target::Joint(ji, 1),
                    Dof::Rz => Target::Joint(ji, 2),
                    Dof::Tx => Target::Track(ti, 0),
                    Dof::Ty => Target::Track(ti, 1),
                    Dof::Tz => Target::Track(ti, 2),
                    Dof::L => Target::Drop,
                })
                .collect::<Vec<_>>();
            let idx = bones.len();
            bones.insert(name.to_string(), (idx, targets));
        };
        add("root", &skel.root_order);
        for b in &skel.bones {
            add(&b.name, &b.dof);
        }
        let required = bones.values().filter(|(_, t)| !t.is_empty()).count();
        let mut scale = if skel.radians {
            180.0 / std::f32::consts::PI
        } else {
            1.0
        };
        let mut line = String::new();
        let mut line_no = 0;
        let mut at_frame = false;
        loop {
            line_no += 1;
            if read_line_capped(&mut reader, &mut line, MAX_LINE, file, line_no)? == 0 {
                break;
            }
            let l = trim_eol(&line).trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            if l.starts_with(':') {
                if l.eq_ignore_ascii_case(":radians") {
                    scale = 180.0 / std::f32::consts::PI;
                } else if l.eq_ignore_ascii_case(":degrees") {
                    scale = 1.0;
                }
                continue;
            }
            let t = trim_eol(&line);
            frame_number(t).map_err(|e| to_format_error(file, t, line_no, to_failure(e)))?;
            at_frame = true;
            break;
        }
        let n = bones.len();
        Ok(AmcReader {
            reader,
            file: file.to_string(),
            sh: StreamHeader {
                format: Format::Amc,
                joints,
                kinds,
                channels: chans,
                translations: tracks,
                fps: opts.fps.unwrap_or(DEFAULT_FPS),
                fps_assumed: opts.fps.is_none(),
                declared_frames: None,
                ignored: Vec::new(),
                skeleton: asf_nodes(&skel),
            },
            bones,
            required,
            scale,
            line,
            line_no,
            at_frame,
            seen: vec![0; n],
            frame_index: 0,
            values: Vec::new(),
        })
    }

    fn bone_values(&mut self, out: &mut StreamFrame) -> Result<(), FormatError> {
        let l = self.line.as_str();
        let (rest, name) =
            bone_line(l).map_err(|e| to_format_error(&self.file, l, self.line_no, e))?;
        let Some((idx, targets)) = self.bones.get(name) else {
            return Err(to_format_error(
                &self.file,
                l,
                self.line_no,
                nom::Err::Failure(PErr::new(
                    l.trim_start(),
                    "a bone of the ASF skeleton or a frame number",
                )),
            ));
        };
        if self.seen[*idx] == self.frame_index {
            return Err(to_format_error(
                &self.file,
                l,
                self.line_no,
                nom::Err::Failure(PErr::new(l.trim_start(), "each bone once a frame")),
            ));
        }
        self.seen[*idx] = self.frame_index;
        let n = targets.len();
        let (_, vals) =
            numbers_line(rest, n).map_err(|e| to_format_error(&self.file, l, self.line_no, e))?;
        self.values = vals;
        for (v, t) in self.values.iter().zip(targets) {
            match *t {
                Target::Joint(j, s) => out.joints[j][s] = v * self.scale,
                Target::Track(k, s) => out.translations[k][s] = *v,
                Target::Drop => {}
            }
        }
        Ok(())
    }
}

/// The frame rate assumed for AMC files when `--fps` is not given: CMU's capture rate.
pub const DEFAULT_FPS: f64 = 120.0;

impl<R: BufRead> MotionStream for AmcReader<R> {
    fn header(&self) -> &StreamHeader {
        &self.sh
    }

    fn next_frame(&mut self, out: &mut StreamFrame) -> Result<bool, FormatError> {
        if !self.at_frame {
            return Ok(false);
        }
        self.at_frame = false;
        self.frame_index = self.frame_index.wrapping_add(1).max(1);
        let start_line = self.line_no;
        out.time = None;
        out.joints.clear();
        out.joints.resize(self.sh.joints.len(), [0.0; 3]);
        out.translations.clear();
        out.translations
            .resize(self.sh.translations.len(), [0.0; 3]);
        let mut count = 0;
        loop {
            self.line_no += 1;
            if read_line_capped(
                &mut self.reader,
                &mut self.line,
                MAX_LINE,
                &self.file,
                self.line_no,
            )? == 0
            {
                break;
            }
            let l = trim_eol(&self.line);
            let t = l.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            if frame_number(l).is_ok() {
                self.at_frame = true;
                break;
            }
            let counts = self
                .bones
                .get(bone_line(l).map(|x| x.1).unwrap_or(""))
                .is_some_and(|(_, t)| !t.is_empty());
            self.bone_values(out)?;
            if counts {
                count += 1;
            }
        }
        if count != self.required {
            let missing = self
                .bones
                .iter()
                .filter(|(_, (i, t))| !t.is_empty() && self.seen[*i] != self.frame_index)
                .map(|(n, _)| n.as_str())
                .min()
                .unwrap_or("?");
            return Err(FormatError::syntax(
                &self.file,
                start_line,
                1,
                format!("a line for every bone with a dof in this frame (missing {missing})"),
                if self.at_frame {
                    "the next frame".to_string()
                } else {
                    "end of file".to_string()
                },
            ));
        }
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::formats::read_stream;

    const ASF: &str = "# c\r\n:version 1.10\r\n:units\r\n  angle rad\r\n:documentation\r\n  free text\r\n:root\r\n   order TX TY TZ RX RY RZ\r\n   axis XYZ\r\n:bonedata\r\n  begin\r\n   id 1\r\n   name a\r\n   direction 0 1 0\r\n   length 2\r\n   axis 0 0 0 XYZ\r\n   dof rx rz\r\n   limits (-inf inf)\r\n          (-10 10.0)\r\n  end\r\n  begin\r\n   name b\r\n  end\r\n:hierarchy\r\n begin\r\n  root a\r\n  a b\r\n end\r\n";

    #[test]
    fn dofs() {
        assert_eq!(dof("TX"), Ok(("", Dof::Tx)));
        assert!(dof("q").is_err());
        assert_eq!(dof_list(" rx rz\n"), Ok(("", vec![Dof::Rx, Dof::Rz])));
        assert!(dof_list(" rx rx\n").is_err());
    }

    #[test]
    fn limits_and_numbers() {
        assert_eq!(
            limit_pair(" (-inf inf)\n"),
            Ok(("", (f32::NEG_INFINITY, f32::INFINITY)))
        );
        assert_eq!(limit_pair("(-10 10.0)"), Ok(("", (-10.0, 10.0))));
        assert!(limit_pair("(1 2").is_err());
        assert_eq!(bound(" 5"), Ok(("", 5.0)));
        assert_eq!(
            numbers_line(" 1 2 3 \r\nx", 3),
            Ok(("x", vec![1.0, 2.0, 3.0]))
        );
        assert!(numbers_line(" 1 2\n", 3).is_err());
        assert!(numbers_line(" 1 2 3 4\n", 3).is_err());
    }

    #[test]
    fn regression_bound_non_char_boundary() {
        // Found by the asf_amc fuzz target: a multi-byte character where `inf` might start.
        assert!(bound("abѾ").is_err());
        assert!(limit_pair("(-1 aѾ)").is_err());
    }

    #[test]
    fn sections() {
        assert_eq!(
            units("\n angle deg\n length 0.45\n:root").map(|x| x.1),
            Ok((false, 0.45))
        );
        assert_eq!(
            root_section("\n order TX RZ\n axis XYZ\n").map(|x| x.1),
            Ok(vec![Dof::Tx, Dof::Rz])
        );
        assert!(root_section("\n axis XYZ\n").is_err());
        let (_, b) = bone("begin\n name x\n dof ry\nend\n").unwrap();
        assert_eq!(b.dof, vec![Dof::Ry]);
        assert!(bone("begin\n dof ry\nend\n").is_err());
        let (_, h) = hierarchy("\n begin\n root a b\n end\n").unwrap();
        assert_eq!(h.len(), 2);
        assert!(skip_lines("# x\n\n y").unwrap().0 == "y");
        assert_eq!(frame_number(" 12 "), Ok(("", 12)));
        assert!(frame_number("12 a").is_err());
        assert_eq!(bone_line(" lfoot 1 2"), Ok((" 1 2", "lfoot")));
    }

    #[test]
    fn asf_and_amc() {
        let sk = parse_asf(ASF, "t.asf").unwrap();
        assert!(sk.radians);
        assert_eq!(sk.bones[1].parent.as_deref(), Some("a"));
        let amc = ":FULLY-SPECIFIED\r\n:RADIANS\r\n1\r\na 1 0\r\nroot 1 2 3 0 0 0\r\n2\r\nroot 4 5 6 0 1 0\r\na 0 0\r\n";
        let mut r =
            AmcReader::new(amc.as_bytes(), "t.amc", sk.clone(), &ReadOptions::default()).unwrap();
        let c = read_stream(&mut r, "t.amc").unwrap();
        assert_eq!(c.joint_names(), ["root", "a"]);
        assert_eq!(c.frame_count(), 2);
        assert!((c.series(1)[0][0] - 57.29578).abs() < 1e-4);
        assert_eq!(c.root_translation().unwrap()[1], [4.0, 5.0, 6.0]);
        let bad = "1\nroot 1 2 3 0 0 0\n2\nroot 4 5 6 0 1 0\n";
        let mut r =
            AmcReader::new(bad.as_bytes(), "t.amc", sk.clone(), &ReadOptions::default()).unwrap();
        let e = read_stream(&mut r, "t.amc").unwrap_err().to_string();
        assert!(
            e.starts_with("t.amc:1:1: expected a line for every bone"),
            "{e}"
        );
        let unknown = "1\nroot 1 2 3 0 0 0\nzz 1\n";
        let mut r =
            AmcReader::new(unknown.as_bytes(), "t.amc", sk, &ReadOptions::default()).unwrap();
        let e = read_stream(&mut r, "t.amc").unwrap_err().to_string();
        assert!(
            e.starts_with("t.amc:3:1: expected a bone of the ASF"),
            "{e}"
        );
    }
}
