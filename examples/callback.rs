//! The library's watcher with a callback, on a bundled recording: `cargo run --release --example
//! callback [-- PACK FILE]`.
//!
//! The callback runs on the calling thread for each event, in order; it returns `Ok(true)` to go
//! on, `Ok(false)` to stop (here after 20 events), or `Err` to abort. A file source loses no
//! frame and no event, however slow the callback.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use morphmatch::spotting::pipeline::{Source, WatchEvent, Watcher};

fn main() -> ExitCode {
    let demo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/demo");
    let mut args = std::env::args_os().skip(1).map(PathBuf::from);
    let pack = args.next().unwrap_or_else(|| demo.join("demo.mmpk"));
    let file = args.next().unwrap_or_else(|| demo.join("recording.csv"));
    let bytes = match std::fs::read(&pack) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("callback: {}: {e}", pack.display());
            return ExitCode::from(2);
        }
    };
    let watcher = match Watcher::with_defaults(bytes) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("callback: {}: {e}", pack.display());
            return ExitCode::from(2);
        }
    };
    let mut per_label: BTreeMap<String, usize> = BTreeMap::new();
    let result = watcher
        .on_event(|e: &WatchEvent| -> Result<bool, std::io::Error> {
            println!(
                "{:>7.3} s  {:<10} distance {:>7.1}  ratio {:.3}  (frame {})",
                e.decided_s, e.label, e.distance, e.ratio, e.frame
            );
            *per_label.entry(e.label.clone()).or_default() += 1;
            // Ok(false) stops the run cleanly; the summary covers what was read so far.
            Ok(per_label.values().sum::<usize>() < 20)
        })
        .run(Source::file(&file, Default::default()));
    match result {
        Ok(summary) => {
            println!("events per label: {per_label:?}");
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("callback: {}: {e}", file.display());
            ExitCode::from(2)
        }
    }
}
