//! The demo, what `morphmatch` (so `cargo run --release`) runs with no command: the bundled
//! templates watch the bundled recording through the live pipeline ([`crate::spotting::pipeline`]),
//! replayed in real time (`--fast`: as fast as possible), each event printed as it fires, then
//! the summary and the score against the recording's truth ([`crate::spotting::score`]).
//!
//! The data is in `data/demo` (`data/demo/make.sh` rebuilds it): `recording.csv` (34 s of CMU motion capture: walks, runs, jumps and swordplay, one
//! segment after the other), `truth.csv` (a point at the end of every 1.25 s chunk of a segment),
//! and `demo.mmpk`, built by `morphmatch templates build --truth train-truth.csv train.csv` with
//! the builder's defaults from other segments of the same CMU subjects (`train.csv`).

use std::collections::BTreeMap;
use std::io::{self, Write};

use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::io::demo_dir;
use crate::spotting::pipeline::{Source, WatchError, WatchEvent, Watcher};
use crate::spotting::score::{quantile, read_truth, score, Detection, TruthPoint};
use crate::spotting::setup::parse_pack;

/// The tolerance of the demo's score, seconds (eval-spot's default).
pub const TOLERANCE: f64 = 1.0;

/// The label of the recording at `t` seconds: that of the first truth point at or after `t`
/// (truth points end the recording's chunks), or the last one's.
fn label_at(truth: &[TruthPoint], t: f64) -> &str {
    truth
        .iter()
        .find(|p| p.time_s >= t)
        .or(truth.last())
        .map_or("-", |p| p.label.as_str())
}

/// Run the demo; `fast` replays as fast as possible instead of in real time.
///
/// # Errors
/// Missing or unreadable demo data, or a pipeline error.
pub fn run(fast: bool) -> Result<u8, Error> {
    let dir = demo_dir();
    let pack_path = dir.join("demo.mmpk");
    let recording = dir.join("recording.csv");
    let truth_path = dir.join("truth.csv");
    let bytes = std::fs::read(&pack_path)
        .map_err(|e| Error::new(e).context(pack_path.display().to_string()))?;
    let pack = parse_pack(&bytes, &pack_path)?;
    let mut labels: Vec<String> = (0..morphmatch_core::matcher::Templates::count(&pack))
        .map(|k| morphmatch_core::matcher::Templates::label(&pack, k).to_string())
        .collect();
    labels.sort();
    labels.dedup();
    let fps = f64::from(pack.fps());
    let truth = read_truth(&truth_path)?;
    let file = recording
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let truth: Vec<TruthPoint> = truth.into_iter().filter(|p| p.file == file).collect();
    let span = truth.last().map_or(0.0, |p| p.time_s);

    let mut out = io::stdout().lock();
    writeln!(
        out,
        "morphmatch demo: watching {} ({span:.1} s of CMU motion capture at {fps:.0} Hz) {},",
        recording.display(),
        if fast {
            "as fast as possible"
        } else {
            "in real time (--fast: as fast as possible; Ctrl-C stops)"
        }
    )?;
    writeln!(
        out,
        "with {} ({} templates: {}; from `templates build` defaults over data/demo/train.csv).\n",
        pack_path.display(),
        morphmatch_core::matcher::Templates::count(&pack),
        labels.join(", ")
    )?;
    writeln!(
        out,
        "{:>8}  {:<10} {:>9} {:>6}  {:<10}",
        "time s", "event", "distance", "ratio", "recording"
    )?;
    out.flush()?;

    let mut detections: Vec<Detection> = Vec::new();
    let watch =
        Watcher::with_defaults(bytes.clone())?.on_event(|e: &WatchEvent| -> io::Result<bool> {
            writeln!(
                out,
                "{:>8.3}  {:<10} {:>9.1} {:>6.3}  {:<10}",
                e.decided_s,
                e.label,
                e.distance,
                e.ratio,
                label_at(&truth, e.decided_s)
            )?;
            out.flush()?;
            detections.push(Detection {
                label: e.label.clone(),
                time_s: e.decided_s,
            });
            Ok(true)
        });
    crate::cli::commands::watch::stop_on_ctrl_c(watch.stop_handle());
    let summary = match watch.run(Source::file(&recording, Default::default()).realtime(!fast)) {
        Ok(s) => s,
        Err(WatchError::Pipeline(e)) => return Err(e.context(recording.display().to_string())),
        Err(WatchError::Callback(e)) => return Err(Error::new(e)),
    };
    let mut out = io::stdout().lock();
    writeln!(out, "\nmorphmatch: watch: {summary}")?;

    // After a Ctrl-C only the part watched is scored.
    let watched = summary.frames.saturating_sub(1) as f64 / fps;
    let truth: Vec<TruthPoint> = truth
        .into_iter()
        .filter(|p| p.time_s <= watched + 1e-9)
        .collect();
    let mut events = BTreeMap::new();
    events.insert(file, detections);
    let sc = score(&truth, &events, TOLERANCE);
    writeln!(
        out,
        "\nscore against {} ({} truth points in {watched:.1} s, tolerance {TOLERANCE} s, as eval-spot):",
        truth_path.display(),
        truth.len()
    )?;
    sc.write_table(&mut out)?;
    let lat = sc.latencies();
    if !lat.is_empty() {
        writeln!(
            out,
            "latency s    median {:.3} p90 {:.3} (event time minus truth point, {} true positives)",
            quantile(&lat, 0.5),
            quantile(&lat, 0.9),
            lat.len()
        )?;
    }
    out.flush()?;
    Ok(EXIT_OK)
}
