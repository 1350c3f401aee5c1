//! Spotting evaluation (the protocol of docs/measurements.md, "Spotting"): events against truth action points, per label
//! precision, recall and F1, macro averages and latency.
//!
//! # The matching rule
//!
//! Per file, an event is a true positive when its label equals a truth point's label, their
//! times differ by at most the tolerance, and neither is matched yet. Pairs are taken greedily
//! by increasing time distance (ties: earlier truth, then earlier event), so the matching is
//! one-to-one. Unmatched events are false positives of their label, unmatched truth points false
//! negatives of theirs. The event time is its decision time (when a live system would fire), and
//! the latency of a true positive is event time minus truth time.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::Error;

/// A truth action point: `file,time_s,label`.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthPoint {
    /// The recording's file name (no folder).
    pub file: String,
    /// Seconds from the recording's first frame.
    pub time_s: f64,
    /// The label.
    pub label: String,
    /// Where the repetition starts, when known (seconds, at most `time_s`): an example cut
    /// around the point starts no earlier.
    pub start_s: Option<f64>,
}

/// Parse truth text `file,time_s,label[,start_s]` (a header line starting `file`, blank lines
/// and `#` comments are skipped; CRLF is fine); `name` names it in errors. The optional fourth
/// field is where the repetition starts (`templates record` writes it).
///
/// # Errors
/// `NAME:LINE:COLUMN: expected ..., found ...` at the first malformed line: not three or four
/// fields, a time that is not a number of seconds >= 0, or a start after the time.
pub fn parse_truth(text: &str, name: &str) -> Result<Vec<TruthPoint>, Error> {
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let l = line.trim_end_matches('\r');
        if l.trim().is_empty() || l.starts_with('#') || (k == 0 && l.starts_with("file")) {
            continue;
        }
        let f: Vec<&str> = l.split(',').collect();
        let at = |col: usize, what: &str| {
            Error::new(format!("expected {what}, found {l:?}"))
                .context(format!("{name}:{}:{col}", k + 1))
        };
        if !(3..=4).contains(&f.len()) {
            return Err(at(
                1,
                "3 fields, file,time_s,label (and optionally start_s)",
            ));
        }
        let time_s: f64 = f[1]
            .trim()
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| at(f[0].len() + 2, "a time in seconds >= 0"))?;
        let start_s = match f.get(3) {
            None => None,
            Some(x) => Some(
                x.trim()
                    .parse()
                    .ok()
                    .filter(|s: &f64| s.is_finite() && *s >= 0.0 && *s <= time_s)
                    .ok_or_else(|| {
                        at(
                            f[0].len() + f[1].len() + f[2].len() + 4,
                            "a start in seconds >= 0 and at most time_s",
                        )
                    })?,
            ),
        };
        out.push(TruthPoint {
            file: f[0].trim().to_string(),
            time_s,
            label: f[2].trim().to_string(),
            start_s,
        });
    }
    Ok(out)
}

/// Read a truth CSV.
///
/// # Errors
/// Reading or parsing, with the file name.
pub fn read_truth(path: &Path) -> Result<Vec<TruthPoint>, Error> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::new(e).context(name.clone()))?;
    parse_truth(&text, &name)
}

/// An event as the evaluation sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// Label.
    pub label: String,
    /// Decision time, seconds from the recording's first frame.
    pub time_s: f64,
}

/// Match one file's events to its truth points: for each event, the index of its truth point.
///
/// ```
/// use morphmatch::spotting::score::{match_file, Detection};
/// let truth = [(1.0, "a"), (3.0, "a")];
/// let ev = [
///     Detection { label: "a".into(), time_s: 1.4 },
///     Detection { label: "a".into(), time_s: 1.1 },
///     Detection { label: "b".into(), time_s: 3.0 },
/// ];
/// assert_eq!(match_file(&truth, &ev, 1.0), vec![None, Some(0), None]);
/// ```
pub fn match_file(
    truth: &[(f64, &str)],
    events: &[Detection],
    tolerance: f64,
) -> Vec<Option<usize>> {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (e, d) in events.iter().enumerate() {
        for (t, &(time, label)) in truth.iter().enumerate() {
            let dt = (d.time_s - time).abs();
            if label == d.label && dt <= tolerance {
                pairs.push((dt, t, e));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut of_event = vec![None; events.len()];
    let mut taken = vec![false; truth.len()];
    for (_, t, e) in pairs {
        if !taken[t] && of_event[e].is_none() {
            taken[t] = true;
            of_event[e] = Some(t);
        }
    }
    of_event
}

/// Counts and scores of one label.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LabelScore {
    /// True positives.
    pub tp: usize,
    /// False positives.
    pub fp: usize,
    /// False negatives.
    pub fn_: usize,
    /// Latencies of the true positives, seconds (event minus truth).
    pub latencies: Vec<f64>,
}

impl LabelScore {
    /// `tp / (tp + fp)`, 0 without events.
    pub fn precision(&self) -> f64 {
        ratio(self.tp, self.tp + self.fp)
    }
    /// `tp / (tp + fn)`, 0 without truth.
    pub fn recall(&self) -> f64 {
        ratio(self.tp, self.tp + self.fn_)
    }
    /// The harmonic mean of precision and recall, 0 when both are.
    pub fn f1(&self) -> f64 {
        let (p, r) = (self.precision(), self.recall());
        if p + r > 0.0 {
            2.0 * p * r / (p + r)
        } else {
            0.0
        }
    }
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// The evaluation of a set of files.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SpotScore {
    /// Per label (every label of the truth or of an event).
    pub labels: BTreeMap<String, LabelScore>,
}

impl SpotScore {
    /// Labels the truth holds (the macro averages are over these).
    pub fn truth_labels(&self) -> impl Iterator<Item = (&String, &LabelScore)> {
        self.labels.iter().filter(|(_, s)| s.tp + s.fn_ > 0)
    }
    /// Macro precision, recall and F1 over the truth's labels.
    pub fn macro_prf(&self) -> (f64, f64, f64) {
        let n = self.truth_labels().count().max(1) as f64;
        let (mut p, mut r, mut f) = (0.0, 0.0, 0.0);
        for (_, s) in self.truth_labels() {
            p += s.precision();
            r += s.recall();
            f += s.f1();
        }
        (p / n, r / n, f / n)
    }
    /// The per-label table (tp, fp, fn, precision, recall, F1) and the macro line, as
    /// `eval-spot` and the demo print them.
    ///
    /// # Errors
    /// Writing.
    pub fn write_table(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        writeln!(
            w,
            "{:<12} {:>5} {:>5} {:>5} {:>9} {:>7} {:>6}",
            "label", "tp", "fp", "fn", "precision", "recall", "f1"
        )?;
        for (l, s) in &self.labels {
            writeln!(
                w,
                "{:<12} {:>5} {:>5} {:>5} {:>9.3} {:>7.3} {:>6.3}",
                l,
                s.tp,
                s.fp,
                s.fn_,
                s.precision(),
                s.recall(),
                s.f1()
            )?;
        }
        let (p, r, f) = self.macro_prf();
        writeln!(w, "macro        precision {p:.3} recall {r:.3} f1 {f:.3}")
    }

    /// Every true positive's latency, sorted.
    pub fn latencies(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .labels
            .values()
            .flat_map(|s| s.latencies.iter().copied())
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }
}

/// The `q` quantile of sorted values (nearest rank), NaN when empty.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

/// Score files: `events` per file name, against every truth point of those files.
pub fn score(
    truth: &[TruthPoint],
    events: &BTreeMap<String, Vec<Detection>>,
    tolerance: f64,
) -> SpotScore {
    let mut out = SpotScore::default();
    for (file, ev) in events {
        let pts: Vec<(f64, &str)> = truth
            .iter()
            .filter(|t| &t.file == file)
            .map(|t| (t.time_s, t.label.as_str()))
            .collect();
        let m = match_file(&pts, ev, tolerance);
        let mut matched = vec![false; pts.len()];
        for (e, t) in ev.iter().zip(&m) {
            let s = out.labels.entry(e.label.clone()).or_default();
            match t {
                Some(t) => {
                    matched[*t] = true;
                    s.tp += 1;
                    s.latencies.push(e.time_s - pts[*t].0);
                }
                None => s.fp += 1,
            }
        }
        for (p, hit) in pts.iter().zip(matched) {
            let s = out.labels.entry(p.1.to_string()).or_default();
            if !hit {
                s.fn_ += 1;
            }
        }
    }
    out
}
