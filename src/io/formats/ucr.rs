//! The UCR time-series archive's text format: one series a line, the class label first, then the
//! values, separated by tabs (the 2018 archive's `.tsv`), commas or spaces (older files). A
//! variable-length set pads the shorter series with `NaN` at the end of the line; the padding is
//! stripped, and a `NaN` before the last number is an error (the archive never has gaps).
//!
//! One file is one channel. Several files whose lines are aligned (the same series in the same
//! order: UWave's X, Y and Z) form one multi-channel set ([`join_channels`]); a series then becomes
//! a clip ([`UcrSet::clips`]) with its channels packed three to a [`JointKind::Linear`] joint in
//! x, y, z (a single channel: the value in x, y = z = 0).
//!
//! Labels are kept as written, except that a numeric label is normalised (`1.0000000e+00` and
//! `1` are the same class, `1`). Nothing here panics on any input.

use std::path::Path;

use morphmatch_core::motion::{JointKind, Sample};

use super::FormatError;
use crate::motion::Clip;

/// A set of labelled series, one or more channels each.
#[derive(Debug, Clone, PartialEq)]
pub struct UcrSet {
    /// Where it came from (the files, comma-separated).
    pub source: String,
    /// Per series, its label.
    pub labels: Vec<String>,
    /// Per series, per channel, its values (padding stripped; every channel the same length).
    pub series: Vec<Vec<Vec<f32>>>,
}

/// The label field: a number is normalised (`1.0` is `1`), anything else kept.
pub fn parse_label(field: &str) -> String {
    match field.parse::<f64>() {
        Ok(v) if v.is_finite() && v.fract() == 0.0 && v.abs() < 1e15 => format!("{}", v as i64),
        Ok(v) if v.is_finite() => format!("{v}"),
        _ => field.to_string(),
    }
}

/// One value field: a finite number, or `NaN` (padding; its place is checked by the caller).
pub fn parse_value(field: &str) -> Option<f32> {
    if field.eq_ignore_ascii_case("nan") {
        return Some(f32::NAN);
    }
    field.parse::<f32>().ok().filter(|v| v.is_finite())
}

/// The fields of a line with their 1-based character columns: tab-, comma- or space-separated.
fn fields(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start: Option<(usize, usize)> = None;
    for (col, (b, ch)) in (1..).zip(line.char_indices()) {
        let sep = ch == '\t' || ch == ',' || ch == ' ';
        match (sep, start) {
            (true, Some((sb, sc))) => {
                out.push((sc, &line[sb..b]));
                start = None;
            }
            (false, None) => start = Some((b, col)),
            _ => {}
        }
    }
    if let Some((sb, sc)) = start {
        out.push((sc, &line[sb..]));
    }
    out
}

/// One line: its label and its values, trailing `NaN` padding stripped.
///
/// # Errors
/// [`FormatError::Syntax`] at a field that is not a number, a `NaN` followed by a number, or a
/// line with no value.
pub fn parse_line(line: &str, file: &str, n: usize) -> Result<(String, Vec<f32>), FormatError> {
    let f = fields(line);
    let Some(&(_, label)) = f.first() else {
        return Err(FormatError::syntax(file, n, 1, "a label", "an empty line"));
    };
    let mut values = Vec::with_capacity(f.len() - 1);
    let mut pad_from: Option<usize> = None;
    for &(col, s) in &f[1..] {
        let v = parse_value(s)
            .ok_or_else(|| FormatError::syntax(file, n, col, "a number", super::describe(s)))?;
        if v.is_nan() {
            pad_from.get_or_insert(col);
        } else if let Some(c) = pad_from {
            return Err(FormatError::syntax(
                file,
                n,
                c,
                "a number (NaN may only pad the end of a series)",
                "NaN",
            ));
        } else {
            values.push(v);
        }
    }
    if values.is_empty() {
        let at = line.chars().count() + 1;
        return Err(FormatError::syntax(file, n, at, "a value", "end of line"));
    }
    Ok((parse_label(label), values))
}

/// Parse a whole file's text as a one-channel set.
///
/// # Errors
/// The first bad line's [`FormatError::Syntax`]; an empty file is [`FormatError::Invalid`].
pub fn parse(text: &str, file: &str) -> Result<UcrSet, FormatError> {
    let mut labels = Vec::new();
    let mut series = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let l = line.trim_end_matches('\r');
        if l.trim().is_empty() {
            continue;
        }
        let (label, values) = parse_line(l, file, k + 1)?;
        labels.push(label);
        series.push(vec![values]);
    }
    if series.is_empty() {
        return Err(FormatError::invalid(file, "no series"));
    }
    Ok(UcrSet {
        source: file.to_string(),
        labels,
        series,
    })
}

/// Read one UCR file.
///
/// # Errors
/// As [`parse`], or the file cannot be read.
pub fn read(path: &Path) -> Result<UcrSet, FormatError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| FormatError::Io {
        file: file.clone(),
        source,
    })?;
    parse(&text, &file)
}

/// Join aligned one-or-more-channel sets into one: series `i` of the result has the channels of
/// series `i` of every set, in order.
///
/// # Errors
/// [`FormatError::Invalid`] when the sets differ in series count, in a series' label, or in a
/// series' length (they are then not aligned).
pub fn join_channels(sets: Vec<UcrSet>) -> Result<UcrSet, FormatError> {
    let mut it = sets.into_iter();
    let Some(mut out) = it.next() else {
        return Err(FormatError::invalid("", "no file"));
    };
    for s in it {
        let what = format!("{} and {}", out.source, s.source);
        if s.series.len() != out.series.len() {
            return Err(FormatError::invalid(
                &what,
                format!(
                    "not aligned: {} and {} series",
                    out.series.len(),
                    s.series.len()
                ),
            ));
        }
        for (i, (a, b)) in out.series.iter_mut().zip(s.series).enumerate() {
            if out.labels[i] != s.labels[i] || a[0].len() != b[0].len() {
                return Err(FormatError::invalid(
                    &what,
                    format!(
                        "not aligned at series {} (line {}): label {} vs {}, {} vs {} values",
                        i,
                        i + 1,
                        out.labels[i],
                        s.labels[i],
                        a[0].len(),
                        b[0].len()
                    ),
                ));
            }
            a.extend(b);
        }
        out.source = format!("{},{}", out.source, s.source);
    }
    Ok(out)
}

/// Read aligned files as one set (one file: a one-channel set).
///
/// # Errors
/// As [`read`] and [`join_channels`].
pub fn read_channels(paths: &[impl AsRef<Path>]) -> Result<UcrSet, FormatError> {
    let sets = paths
        .iter()
        .map(|p| read(p.as_ref()))
        .collect::<Result<Vec<_>, _>>()?;
    join_channels(sets)
}

impl UcrSet {
    /// Channels per series.
    pub fn channels(&self) -> usize {
        self.series.first().map_or(0, Vec::len)
    }

    /// Z-normalise every series, channel by channel: minus its mean, over its standard
    /// deviation (a constant channel becomes zeros), as the archive's equal-length sets come.
    pub fn z_normalise(&mut self) {
        for ch in self.series.iter_mut().flatten() {
            let n = ch.len() as f64;
            if n == 0.0 {
                continue;
            }
            let m = ch.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
            let var = ch.iter().map(|&v| (f64::from(v) - m).powi(2)).sum::<f64>() / n;
            let sd = var.sqrt();
            for v in ch.iter_mut() {
                *v = if sd > 0.0 {
                    ((f64::from(*v) - m) / sd) as f32
                } else {
                    0.0
                };
            }
        }
    }

    /// The values' pooled standard deviation over every series and channel.
    pub fn std(&self) -> f64 {
        let (mut n, mut s, mut s2) = (0f64, 0f64, 0f64);
        for v in self.series.iter().flatten().flatten() {
            let v = f64::from(*v);
            n += 1.0;
            s += v;
            s2 += v * v;
        }
        if n < 2.0 {
            return 0.0;
        }
        let m = s / n;
        (s2 / n - m * m).max(0.0).sqrt()
    }

    /// Each series as a clip at `fps` 1: channels packed three to a linear joint `ch0`, `ch1`,
    /// ... (x, y, z; missing channels 0). The clip's source is `file:line`.
    pub fn clips(&self) -> Vec<Clip> {
        let joints = self.channels().div_ceil(3);
        let names: Vec<String> = (0..joints).map(|j| format!("ch{j}")).collect();
        self.series
            .iter()
            .enumerate()
            .map(|(i, chans)| {
                let n = chans[0].len();
                let series: Vec<Vec<Sample>> = (0..joints)
                    .map(|j| {
                        (0..n)
                            .map(|f| {
                                let mut s = [0.0f32; 3];
                                for (c, v) in s.iter_mut().enumerate() {
                                    if let Some(ch) = chans.get(3 * j + c) {
                                        *v = ch[f];
                                    }
                                }
                                s
                            })
                            .collect()
                    })
                    .collect();
                let mut c = Clip::new(names.clone(), vec![JointKind::Linear; joints], series, 1.0)
                    .expect("UCR series have at least one value and equal channel lengths");
                c.source = format!("{}:{}", self.source, i + 1);
                c
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_normalise_per_series_and_channel() {
        let mut s = UcrSet {
            source: String::new(),
            labels: vec!["1".into()],
            series: vec![vec![vec![1.0, 3.0], vec![5.0, 5.0]]],
        };
        s.z_normalise();
        assert_eq!(s.series[0], vec![vec![-1.0, 1.0], vec![0.0, 0.0]]);
    }

    #[test]
    fn labels_normalise() {
        assert_eq!(parse_label("1"), "1");
        assert_eq!(parse_label("1.0000000e+00"), "1");
        assert_eq!(parse_label("-1"), "-1");
        assert_eq!(parse_label("2.5"), "2.5");
        assert_eq!(parse_label("walk"), "walk");
    }

    #[test]
    fn values() {
        assert_eq!(parse_value("0.5"), Some(0.5));
        assert!(parse_value("NaN").unwrap().is_nan());
        assert_eq!(parse_value("inf"), None);
        assert_eq!(parse_value("x"), None);
    }

    #[test]
    fn lines_strip_padding_and_reject_gaps() {
        let (l, v) = parse_line("3\t1.5\t-2\tNaN\tNaN", "f", 1).unwrap();
        assert_eq!((l.as_str(), v), ("3", vec![1.5, -2.0]));
        let (_, v) = parse_line("3,1,2", "f", 1).unwrap();
        assert_eq!(v, vec![1.0, 2.0]);
        let e = parse_line("3\t1\tNaN\t2", "f", 7).unwrap_err().to_string();
        assert!(e.starts_with("f:7:5: expected a number (NaN"), "{e}");
        let e = parse_line("3\t1\tx", "f", 2).unwrap_err().to_string();
        assert_eq!(e, "f:2:5: expected a number, found \"x\"");
        assert!(parse_line("3\tNaN", "f", 1).is_err());
    }

    #[test]
    fn channels_join_when_aligned() {
        let a = parse("1\t1\t2\n2\t3\t4\n", "a").unwrap();
        let b = parse("1\t5\t6\n2\t7\t8\n", "b").unwrap();
        let j = join_channels(vec![a.clone(), b]).unwrap();
        assert_eq!(j.channels(), 2);
        let c = j.clips();
        assert_eq!(c[1].series(0), &[[3.0, 7.0, 0.0], [4.0, 8.0, 0.0]]);
        let bad = parse("1\t5\t6\n3\t7\t8\n", "b").unwrap();
        assert!(join_channels(vec![a, bad]).is_err());
    }
}
