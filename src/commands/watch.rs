//! `morphmatch watch --templates PACK [--input FILE|-] [--exec 'PROGRAM ARGS'] [--quiet]`: spot
//! gestures in a live stream through [`crate::pipeline`]; one JSON line per event on stdout,
//! flushed at once, and a summary on stderr at the end.
//!
//! `--exec` starts a process per event (program and arguments split on whitespace, no shell)
//! with the event in its environment: `MORPHMATCH_LABEL`, `MORPHMATCH_DISTANCE`,
//! `MORPHMATCH_RATIO`, `MORPHMATCH_TIME` (seconds) and `MORPHMATCH_TEMPLATE` (index).

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

use clap::Args;

use super::spot::{matcher_config, read_pack_bytes, MatchArgs};
use super::ReadArgs;
use crate::cli::{Error, EXIT_OK};
use crate::pipeline::{Source, WatchConfig, WatchError, Watcher};
use crate::spotting::SpotEvent;

/// Arguments of `watch`.
#[derive(Debug, Args)]
pub struct WatchArgs {
    /// The template pack (from `morphmatch templates build`).
    #[arg(long, value_name = "PACK")]
    pub templates: PathBuf,

    /// The stream: a file, or `-` for standard input (live, the default).
    ///
    /// A file is read as fast as the matcher takes it and nothing is dropped; standard input is
    /// read line by line as lines arrive, a line that does not parse is counted and skipped, and
    /// when the matcher falls behind the oldest queued frames are dropped and counted.
    #[arg(long, value_name = "FILE", default_value = "-")]
    pub input: PathBuf,

    /// Start PROGRAM with ARGS for each event (split on whitespace, no shell).
    ///
    /// The event is in its environment: MORPHMATCH_LABEL, MORPHMATCH_DISTANCE,
    /// MORPHMATCH_RATIO, MORPHMATCH_TIME (seconds) and MORPHMATCH_TEMPLATE (index).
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

/// Start `argv` for `e`, with the event in its environment.
fn spawn(argv: &[String], e: &SpotEvent) -> Result<Child, Error> {
    Command::new(&argv[0])
        .args(&argv[1..])
        .env("MORPHMATCH_LABEL", &e.label)
        .env("MORPHMATCH_DISTANCE", e.distance.to_string())
        .env("MORPHMATCH_RATIO", e.ratio.to_string())
        .env("MORPHMATCH_TIME", e.decided_s.to_string())
        .env("MORPHMATCH_TEMPLATE", e.template.to_string())
        .stdin(Stdio::null())
        .spawn()
        .map_err(|err| Error::new(err).context(format!("--exec {}", argv[0])))
}

/// Run `watch`.
pub fn run(a: &WatchArgs) -> Result<u8, Error> {
    let bytes = read_pack_bytes(&a.templates)?;
    crate::commands::spot::parse_pack(&bytes, &a.templates)?;
    let read = &a.read.with_kinect_default();
    if read.start.is_some() || read.end.is_some() {
        return Err(Error::new(
            "watch: --start and --end are not supported on a stream yet",
        ));
    }
    let probe = Watcher::new(bytes.clone(), WatchConfig::default())
        .map_err(|e| e.context(a.templates.display().to_string()))?;
    let fps = probe.fps();
    let cfg = WatchConfig {
        matcher: matcher_config(&a.matching, fps)?,
        threshold_scale: a.matching.threshold_scale,
        ..WatchConfig::default()
    };
    let watcher = Watcher::new(bytes, cfg)?;
    let source =
        Source::from_arg(&a.input, read.options()).with_relative_to(read.relative_to.clone());
    let mut children: Vec<Child> = Vec::new();
    let out = io::stdout();
    let res = watcher
        .on_event(|e: &SpotEvent| -> Result<bool, Error> {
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
        })
        .run(source);
    for mut c in children {
        let _ = c.wait();
    }
    let summary = match res {
        Ok(s) => s,
        Err(WatchError::Callback(e) | WatchError::Pipeline(e)) => {
            return Err(e.context(a.input.display().to_string()))
        }
    };
    eprintln!("morphmatch: watch: {summary}");
    Ok(EXIT_OK)
}
