//! `morphmatch watch --templates PACK [--input FILE|- [--realtime] [--drop-late] | --serial PATH
//! --baud N] [--exec 'PROGRAM ARGS'] [--quiet]`: spot gestures in a live stream through
//! [`crate::spotting::pipeline`]; one JSON line per event on stdout, flushed at once, and a summary on
//! stderr at the end of the input or on Ctrl-C (with the policy that ran: `lossless` or
//! `drop-late`, see [`crate::spotting::pipeline::Overflow`]).
//!
//! `--exec` starts a process per event (program and arguments split on whitespace, no shell)
//! with the event in its environment: `MORPHMATCH_LABEL`, `MORPHMATCH_DISTANCE`,
//! `MORPHMATCH_RATIO`, `MORPHMATCH_SCALE`, `MORPHMATCH_TIME` (seconds), `MORPHMATCH_WINDOW_START`,
//! `MORPHMATCH_WINDOW_END` (seconds), `MORPHMATCH_TEMPLATE` (index) and `MORPHMATCH_FRAME` (the
//! input frame that released the event). Finished processes are reaped at each event, the rest at
//! the end of the run, so a long watch keeps only the processes still running.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

use clap::Args;

use crate::cli::args::{MatchArgs, ReadArgs, SourceArgs};
use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::json;
use crate::spotting::pipeline::{Overflow, WatchConfig, WatchError, WatchEvent, Watcher};
use crate::spotting::setup::{parse_pack, read_pack_bytes};

/// Arguments of `watch`.
#[derive(Debug, Args)]
pub struct WatchArgs {
    /// The template pack (from `morphmatch templates build`).
    #[arg(long, value_name = "PACK")]
    pub templates: PathBuf,

    /// Where the stream comes from.
    #[command(flatten)]
    pub source: SourceArgs,

    /// When the matcher falls behind, drop the oldest queued frames (counted in the summary)
    /// instead of waiting for it.
    ///
    /// For a source that must never block (a writer that cannot be held back). Without it a
    /// file or standard input loses no frame. A serial port always drops late.
    #[arg(long)]
    pub drop_late: bool,

    /// Start PROGRAM with ARGS for each event (split on whitespace, no shell).
    ///
    /// The event is in its environment: MORPHMATCH_LABEL, MORPHMATCH_DISTANCE,
    /// MORPHMATCH_RATIO, MORPHMATCH_SCALE, MORPHMATCH_TIME (seconds), MORPHMATCH_WINDOW_START and
    /// MORPHMATCH_WINDOW_END (seconds), MORPHMATCH_TEMPLATE (index) and MORPHMATCH_FRAME (the input
    /// frame that released the event). The process is not waited for; its exit status is ignored.
    #[arg(long, value_name = "'PROGRAM ARGS'", value_parser = command_line)]
    pub exec: Option<ExecLine>,

    /// Print no event lines (the summary still goes to stderr).
    #[arg(long)]
    pub quiet: bool,

    /// How to match.
    #[command(flatten)]
    pub matching: MatchArgs,

    /// How to read the stream.
    #[command(flatten)]
    pub read: ReadArgs,
}

/// A program and its arguments, split on whitespace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExecLine(pub Vec<String>);

fn command_line(s: &str) -> Result<ExecLine, String> {
    let words: Vec<String> = s.split_whitespace().map(str::to_string).collect();
    if words.is_empty() {
        return Err("expected a program name".into());
    }
    Ok(ExecLine(words))
}

/// Start `argv` for `e`, with the event in its environment (numbers as in the event line).
fn spawn(argv: &[String], e: &WatchEvent) -> Result<Child, Error> {
    Command::new(&argv[0])
        .args(&argv[1..])
        .env("MORPHMATCH_LABEL", &e.label)
        .env("MORPHMATCH_DISTANCE", e.distance.to_string())
        .env("MORPHMATCH_RATIO", e.ratio.to_string())
        .env("MORPHMATCH_SCALE", e.scale.to_string())
        .env("MORPHMATCH_TIME", json::secs(e.decided_s).to_string())
        .env("MORPHMATCH_WINDOW_START", json::secs(e.start_s).to_string())
        .env("MORPHMATCH_WINDOW_END", json::secs(e.end_s).to_string())
        .env("MORPHMATCH_TEMPLATE", e.template.to_string())
        .env("MORPHMATCH_FRAME", e.frame.to_string())
        .stdin(Stdio::null())
        .spawn()
        .map_err(|err| Error::new(err).context(format!("--exec {}", argv[0])))
}

/// Stop `handle` on Ctrl-C (SIGINT, SIGTERM with the `termination`-less default: SIGINT only).
/// A handler already set in this process (a second run) is left as it is.
pub fn stop_on_ctrl_c(handle: crate::spotting::pipeline::StopHandle) {
    let _ = ctrlc::set_handler(move || handle.stop());
}

/// Run `watch`.
pub fn run(a: &WatchArgs) -> Result<u8, Error> {
    let bytes = read_pack_bytes(&a.templates)?;
    let settings = a
        .matching
        .for_pack(&parse_pack(&bytes, &a.templates)?, &a.templates);
    let read = &a.read.with_kinect_default();
    if read.start.is_some() || read.end.is_some() {
        return Err(Error::new(
            "watch: --start and --end are not supported on a stream yet",
        ));
    }
    a.source.check("watch")?;
    let probe = Watcher::new(bytes.clone(), WatchConfig::default())
        .map_err(|e| e.context(a.templates.display().to_string()))?;
    let fps = probe.fps();
    let cfg = WatchConfig {
        matcher: settings.config(fps)?,
        threshold_scale: settings.threshold_scale,
        overflow: if a.drop_late {
            Overflow::DropLate
        } else {
            Overflow::Lossless
        },
        ..WatchConfig::default()
    };
    let watcher = Watcher::new(bytes, cfg)?;
    let source = a.source.source(read);
    let name = source.name();
    let mut children: Vec<Child> = Vec::new();
    let out = io::stdout();
    let watch = watcher.on_event(|e: &WatchEvent| -> Result<bool, Error> {
        if !a.quiet {
            let mut w = out.lock();
            writeln!(w, "{}", e.to_json())?;
            w.flush()?;
        }
        if let Some(argv) = &a.exec {
            children.retain_mut(|c| !matches!(c.try_wait(), Ok(Some(_))));
            children.push(spawn(&argv.0, e)?);
        }
        Ok(true)
    });
    stop_on_ctrl_c(watch.stop_handle());
    let res = watch.run(source);
    for mut c in children {
        let _ = c.wait();
    }
    let summary = match res {
        Ok(s) => s,
        Err(WatchError::Callback(e) | WatchError::Pipeline(e)) => return Err(e.context(name)),
    };
    eprintln!("morphmatch: watch: {summary}");
    Ok(EXIT_OK)
}
