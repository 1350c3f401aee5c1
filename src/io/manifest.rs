//! Manifests: a CSV of `file,start_frame,end_frame,label` (end exclusive, frames from 0 at the
//! first frame of the file), one labelled segment a line, paths relative to the manifest's
//! folder, as `../shared/data/cmu/benchmark.csv`. A header line is recognised by its first field
//! `file`. Each file is read once however many segments cut it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::io::formats::{read_path, FormatError, ReadOptions};
use crate::motion::Clip;

/// One manifest line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The motion file, resolved against the manifest's folder.
    pub path: PathBuf,
    /// First frame.
    pub start: usize,
    /// One past the last frame.
    pub end: usize,
    /// The label.
    pub label: String,
}

/// A labelled segment read into a clip.
#[derive(Debug, Clone)]
pub struct LabelledClip {
    /// Its manifest line.
    pub entry: Entry,
    /// Frames `[start, end)` of the file.
    pub clip: Clip,
}

/// Parse a manifest text; `dir` resolves relative paths.
///
/// # Errors
/// [`FormatError::Syntax`] at the first malformed line.
pub fn parse(text: &str, file: &str, dir: &Path) -> Result<Vec<Entry>, FormatError> {
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let l = line.trim_end_matches('\r');
        if l.trim().is_empty() || l.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = l.split(',').collect();
        if k == 0 && f.first().map(|s| s.trim()) == Some("file") {
            continue;
        }
        let col = |i: usize| f[..i].iter().map(|s| s.chars().count() + 1).sum::<usize>() + 1;
        if f.len() != 4 {
            let at = if f.len() < 4 {
                l.chars().count() + 1
            } else {
                col(4)
            };
            return Err(FormatError::syntax(
                file,
                k + 1,
                at,
                "4 fields: file,start_frame,end_frame,label",
                format!("{} fields", f.len()),
            ));
        }
        let num = |i: usize| -> Result<usize, FormatError> {
            f[i].trim().parse::<usize>().map_err(|_| {
                FormatError::syntax(
                    file,
                    k + 1,
                    col(i),
                    "a frame number",
                    crate::io::formats::describe(f[i]),
                )
            })
        };
        let (start, end) = (num(1)?, num(2)?);
        if end <= start {
            return Err(FormatError::syntax(
                file,
                k + 1,
                col(2),
                "an end frame after the start frame",
                format!("{end}"),
            ));
        }
        if f[0].trim().is_empty() {
            return Err(FormatError::syntax(
                file,
                k + 1,
                1,
                "a file name",
                "an empty field",
            ));
        }
        out.push(Entry {
            path: dir.join(f[0].trim()),
            start,
            end,
            label: f[3].trim().to_string(),
        });
    }
    Ok(out)
}

/// Read a manifest's entries (without reading the motion files).
///
/// # Errors
/// [`FormatError`].
pub fn read_entries(path: &Path) -> Result<Vec<Entry>, FormatError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| FormatError::Io {
        file: file.clone(),
        source,
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    parse(&text, &file, dir)
}

/// Read a manifest and every segment it names, each file read once.
///
/// # Errors
/// The first [`FormatError`]; a segment outside its file's frames is [`FormatError::Invalid`].
pub fn read(path: &Path, opts: &ReadOptions) -> Result<Vec<LabelledClip>, FormatError> {
    let entries = read_entries(path)?;
    let mut cache: HashMap<PathBuf, Clip> = HashMap::new();
    let mut out = Vec::with_capacity(entries.len());
    for e in entries {
        if !cache.contains_key(&e.path) {
            let c = read_path(&e.path, opts)?;
            cache.insert(e.path.clone(), c);
        }
        let whole = &cache[&e.path];
        let clip = whole.range(e.start, e.end).map_err(|err| {
            FormatError::invalid(
                &path.display().to_string(),
                format!("{}: {err}", e.path.display()),
            )
        })?;
        out.push(LabelledClip { entry: e, clip });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_lines() {
        let t = "file,start_frame,end_frame,label\n01/01_02.bvh,240,600,climb\n";
        let e = parse(t, "m.csv", Path::new("d")).unwrap();
        assert_eq!(e[0].path, Path::new("d/01/01_02.bvh"));
        assert_eq!(
            (e[0].start, e[0].end, e[0].label.as_str()),
            (240, 600, "climb")
        );
        let err = parse("a.bvh,5,x,l\n", "m.csv", Path::new("."))
            .unwrap_err()
            .to_string();
        assert_eq!(err, "m.csv:1:9: expected a frame number, found \"x\"");
        let err = parse("a.bvh,5,3,l\n", "m.csv", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("m.csv:1:9: expected an end frame after"),
            "{err}"
        );
        assert!(parse("a.bvh,1,2\n", "m.csv", Path::new(".")).is_err());
    }
}
