//! `morphmatch bench latency`: the live pipeline's latency as a user sees it, from a frame
//! written into `morphmatch watch`'s standard input to its event line on standard output.
//!
//! The benchmark starts this very binary ([`std::env::current_exe`]) as `watch --templates PACK
//! --input -`, writes the frames of a CSV recording into its stdin at a fixed rate (120 Hz by
//! default, each line flushed at its due time), and notes when each frame was written. Each event
//! line carries `frame`, the index of the input frame whose arrival released the event; its
//! latency is the line's arrival minus that frame's write. Both instants are taken in this
//! process on one monotonic clock. The figures are the median and the 99th percentile (nearest
//! rank) over the events; the target is p99 at most 5 ms.
//!
//! What it includes: the pipe both ways, line parsing, the channels and threads of the pipeline,
//! the core matcher's frame (every template and scale evaluated), competition's release, JSON
//! encoding. What it does not: the competition hold itself (an event is released `--hold`
//! seconds after its decision by design; the latency is measured from the releasing frame).

use std::io::{self, BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use clap::Args;

use crate::cli::args::{ranged, Interval};
use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::json;

/// Arguments of `bench latency`.
#[derive(Debug, Args)]
pub struct LatencyArgs {
    /// The template pack; by default the demo's (data/demo/demo.mmpk).
    #[arg(long, value_name = "PACK")]
    pub templates: Option<PathBuf>,

    /// A CSV recording (a header line, then one frame a line, as `morphmatch convert` writes);
    /// by default the demo's (data/demo/recording.csv).
    #[arg(long, value_name = "FILE")]
    pub input: Option<PathBuf>,

    /// Frames written per second.
    #[arg(long, value_name = "HZ", default_value_t = 120.0, value_parser = ranged::<f64>("a rate", Interval::open_closed(0.0, 100_000.0)))]
    pub rate: f64,

    /// Write the recording this many times, one after the other (its time column rewritten).
    #[arg(long, value_name = "N", default_value_t = 1,
          value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: u32,

    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The `q` quantile (nearest rank) of sorted durations.
fn pct(sorted: &[Duration], q: f64) -> Duration {
    if sorted.is_empty() {
        return Duration::ZERO;
    }
    let i = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Run `bench latency`.
///
/// # Errors
/// An unreadable recording, a `watch` that does not start or fails.
pub fn run(a: &LatencyArgs) -> Result<u8, Error> {
    let dir = crate::io::demo_dir();
    let pack = a.templates.clone().unwrap_or_else(|| dir.join("demo.mmpk"));
    let input = a.input.clone().unwrap_or_else(|| dir.join("recording.csv"));
    let text = std::fs::read_to_string(&input)
        .map_err(|e| Error::new(e).context(input.display().to_string()))?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines
        .next()
        .ok_or_else(|| Error::new(format!("{}: empty", input.display())))?
        .to_string();
    let body: Vec<&str> = lines.collect();
    let timed = header.split(',').next().is_some_and(|c| c.trim() == "time");
    let frames: Vec<String> = (0..a.repeat as usize)
        .flat_map(|_| body.iter())
        .enumerate()
        .map(|(i, l)| match (timed, l.split_once(',')) {
            (true, Some((_, rest))) => format!("{:.6},{rest}", i as f64 / a.rate),
            _ => (*l).to_string(),
        })
        .collect();

    let exe = std::env::current_exe().map_err(|e| Error::new(e).context("current_exe"))?;
    let mut child = Command::new(&exe)
        .args(["watch", "--input", "-", "--templates"])
        .arg(&pack)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| Error::new(e).context(exe.display().to_string()))?;
    let mut stdin = child.stdin.take().expect("piped stdin");
    let stdout = child.stdout.take().expect("piped stdout");
    let stderr = child.stderr.take().expect("piped stderr");
    let err_reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = io::Read::read_to_string(&mut BufReader::new(stderr), &mut s);
        s
    });

    let period = Duration::from_secs_f64(1.0 / a.rate);
    let n = frames.len();
    let (wtx, wrx) = mpsc::channel::<Vec<Instant>>();
    let writer = std::thread::spawn(move || -> io::Result<()> {
        let mut written = Vec::with_capacity(frames.len());
        writeln!(stdin, "{header}")?;
        stdin.flush()?;
        let start = Instant::now() + period;
        for (i, f) in frames.iter().enumerate() {
            let due = start + period * i as u32;
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
            let mut line = String::with_capacity(f.len() + 1);
            line.push_str(f);
            line.push('\n');
            let at = Instant::now();
            stdin.write_all(line.as_bytes())?;
            stdin.flush()?;
            written.push(at);
        }
        let _ = wtx.send(written);
        Ok(())
    });

    let mut arrivals: Vec<(u64, Instant)> = Vec::new();
    for line in BufReader::new(stdout).lines() {
        let line = line.map_err(|e| Error::new(e).context("watch's output"))?;
        let at = Instant::now();
        let v: serde_json::Value = serde_json::from_str(&line)
            .map_err(|e| Error::new(e).context(format!("watch printed {line:?}")))?;
        let frame = v["frame"]
            .as_u64()
            .ok_or_else(|| Error::new(format!("an event without a frame: {line}")))?;
        arrivals.push((frame, at));
    }
    writer
        .join()
        .map_err(|_| Error::new("the writer thread panicked"))?
        .map_err(|e| Error::new(e).context("writing to watch"))?;
    let written = wrx
        .recv()
        .map_err(|_| Error::new("the writer stopped early"))?;
    let status = child.wait().map_err(Error::new)?;
    let summary = err_reader.join().unwrap_or_default();
    if !status.success() {
        return Err(Error::new(format!("watch failed: {}", summary.trim())));
    }
    let mut lat: Vec<Duration> = arrivals
        .iter()
        .filter_map(|(f, at)| {
            written
                .get(*f as usize)
                .map(|w| at.saturating_duration_since(*w))
        })
        .collect();
    lat.sort_unstable();
    let (p50, p99, max) = (
        pct(&lat, 0.5),
        pct(&lat, 0.99),
        lat.last().copied().unwrap_or_default(),
    );
    let watch_line = summary
        .lines()
        .find(|l| l.starts_with("morphmatch: watch:"))
        .unwrap_or("")
        .trim_start_matches("morphmatch: watch: ")
        .to_string();
    let mut w = io::stdout().lock();
    if a.json {
        let v = serde_json::json!({
            "frames": n,
            "rate_hz": json::f64(a.rate),
            "events": lat.len(),
            "p50_ms": json::round(ms(p50), 3),
            "p99_ms": json::round(ms(p99), 3),
            "max_ms": json::round(ms(max), 3),
            "watch_summary": watch_line,
        });
        writeln!(w, "{v}")?;
    } else {
        writeln!(
            w,
            "bench latency: {n} frames written at {} Hz into `morphmatch watch --input -` \
             ({}, {})",
            a.rate,
            pack.display(),
            input.display()
        )?;
        writeln!(
            w,
            "frame written -> its event line read, over {} events: p50 {:.3} ms  p99 {:.3} ms  \
             max {:.3} ms  (target p99 <= 5 ms)",
            lat.len(),
            ms(p50),
            ms(p99),
            ms(max)
        )?;
        writeln!(w, "watch: {watch_line}")?;
    }
    Ok(EXIT_OK)
}
