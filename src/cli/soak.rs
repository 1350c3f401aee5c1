//! `morphmatch bench soak`: memory of a long `morphmatch watch`, and its events against `spot`'s.
//!
//! The benchmark makes a long stream from a CSV recording (the demo's by default): its frames
//! over and over, the time column rewritten to `i / rate` for frame `i`, one hour at 120 Hz
//! (432,000 frames) unless told otherwise. It writes the stream as fast as the pipe takes it into
//! this very binary ([`std::env::current_exe`]) started as `watch --templates PACK --input -`,
//! and reads the child's `VmRSS` and `VmHWM` (peak resident set) from `/proc/PID/status` when
//! the first minute's frames are written and again every 50 ms until the stream ends. The figures:
//! the peak after the first minute and at the end, and their difference (a `watch` whose memory
//! grows with the stream shows it there; the target is at most 1 MiB), the frames, the wall time.
//!
//! It then writes the same stream into `spot --json -` and compares the event lines (`watch`'s
//! without its `frame` field) one by one, times within a microsecond (`spot` counts a file's
//! frames at its mean rate, `watch` at their own times), and checks the summary's 0 dropped
//! frames. The exit code is 2 when the events differ, a frame was dropped, or the peak grew by
//! more than 1 MiB.
//! Linux only (it reads `/proc`).

use std::io::{self, BufReader, Read, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use clap::Args;

use crate::cli::args::{ranged, Interval};
use crate::cli::{EXIT_ERROR, EXIT_OK};
use crate::error::Error;
use crate::json;

/// Arguments of `bench soak`.
#[derive(Debug, Args)]
pub struct SoakArgs {
    /// The template pack; by default the demo's (data/demo/demo.mmpk).
    #[arg(long, value_name = "PACK")]
    pub templates: Option<PathBuf>,

    /// A CSV recording with a time column, repeated to make the stream; by default the demo's
    /// (data/demo/recording.csv).
    #[arg(long, value_name = "FILE")]
    pub input: Option<PathBuf>,

    /// Frames in the stream (432,000: an hour at 120 Hz).
    #[arg(long, value_name = "N", default_value_t = 432_000,
          value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    pub frames: u64,

    /// The stream's frame rate (its time column is `i / rate`).
    #[arg(long, value_name = "HZ", default_value_t = 120.0,
          value_parser = ranged::<f64>("a rate", Interval::open_closed(0.0, 100_000.0)))]
    pub rate: f64,

    /// Do not run `spot` on the stream (memory figures only).
    #[arg(long)]
    pub no_spot: bool,

    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The header and the frames (without their time) of a recording with a time column.
fn recording(path: &std::path::Path) -> Result<(String, Vec<String>), Error> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::new(e).context(name.clone()))?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines
        .next()
        .ok_or_else(|| Error::new("empty").context(name.clone()))?
        .to_string();
    if header.split(',').next().map(str::trim) != Some("time") {
        return Err(Error::new("expected a time column first").context(name));
    }
    let body: Vec<String> = lines
        .map(|l| l.split_once(',').map_or("", |(_, rest)| rest).to_string())
        .collect();
    if body.is_empty() {
        return Err(Error::new("no frames").context(name));
    }
    Ok((header, body))
}

/// Write the stream into `w`; `at_minute` is set once the first minute's frames are written.
fn write_stream(
    w: &mut impl Write,
    header: &str,
    body: &[String],
    frames: u64,
    rate: f64,
    at_minute: Option<&AtomicBool>,
) -> io::Result<()> {
    let minute = (60.0 * rate).round() as u64;
    writeln!(w, "{header}")?;
    for i in 0..frames {
        let rest = &body[(i % body.len() as u64) as usize];
        writeln!(w, "{:.6},{rest}", i as f64 / rate)?;
        if i + 1 == minute {
            w.flush()?;
            if let Some(flag) = at_minute {
                flag.store(true, Ordering::SeqCst);
            }
        }
    }
    w.flush()
}

/// `VmRSS` and `VmHWM` of process `pid`, in KiB.
fn rss_kib(pid: u32) -> Option<(u64, u64)> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let field = |k: &str| -> Option<u64> {
        s.lines()
            .find_map(|l| l.strip_prefix(k))?
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .ok()
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

/// The child's standard output and standard error, read to their ends on threads of their own.
fn drain(
    child: &mut Child,
) -> (
    std::thread::JoinHandle<String>,
    std::thread::JoinHandle<String>,
) {
    let mut out = child.stdout.take().expect("piped stdout");
    let mut err = child.stderr.take().expect("piped stderr");
    let o = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out.read_to_string(&mut s);
        s
    });
    let e = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = BufReader::new(&mut err).read_to_string(&mut s);
        s
    });
    (o, e)
}

/// Event lines as JSON values without `watch`'s `frame`.
fn events(text: &str) -> Result<Vec<serde_json::Value>, Error> {
    text.lines()
        .map(|l| {
            let mut v: serde_json::Value =
                serde_json::from_str(l).map_err(|e| Error::new(e).context(format!("{l:?}")))?;
            if let Some(o) = v.as_object_mut() {
                o.remove("frame");
            }
            Ok(v)
        })
        .collect()
}

/// Whether two events are the same: every field equal, times within a microsecond. `spot` counts
/// a file's frames at its mean rate (`i / fps`), `watch` at their own times brought to the pack's
/// rate; over a long stream of times rounded to the microsecond the two clocks can round a time
/// to neighbouring microseconds.
fn same_event(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    let (Some(x), Some(y)) = (a.as_object(), b.as_object()) else {
        return a == b;
    };
    x.len() == y.len()
        && x.iter()
            .all(|(k, v)| match (k.ends_with("_s"), v.as_f64(), y.get(k)) {
                (true, Some(t), Some(u)) => u.as_f64().is_some_and(|u| (t - u).abs() <= 1.5e-6),
                (_, _, Some(u)) => v == u,
                _ => false,
            })
}

/// Run `bench soak`.
///
/// # Errors
/// An unreadable recording, a child that does not start or fails, no `/proc`.
pub fn run(a: &SoakArgs) -> Result<u8, Error> {
    let dir = crate::io::demo_dir();
    let pack = a.templates.clone().unwrap_or_else(|| dir.join("demo.mmpk"));
    let input = a.input.clone().unwrap_or_else(|| dir.join("recording.csv"));
    let (header, body) = recording(&input)?;
    let exe = std::env::current_exe().map_err(|e| Error::new(e).context("current_exe"))?;

    let start = Instant::now();
    let mut child = Command::new(&exe)
        .args(["watch", "--input", "-", "--templates"])
        .arg(&pack)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| Error::new(e).context(exe.display().to_string()))?;
    let pid = child.id();
    rss_kib(pid).ok_or_else(|| Error::new(format!("no /proc/{pid}/status")))?;
    let mut stdin = io::BufWriter::with_capacity(1 << 16, child.stdin.take().expect("piped"));
    let (out, err) = drain(&mut child);
    let at_minute = Arc::new(AtomicBool::new(false));
    // (VmRSS, VmHWM) when the first minute was written, and the last reading.
    let first = Arc::new(Mutex::new(None::<(u64, u64)>));
    let last = Arc::new(Mutex::new(None::<(u64, u64)>));
    let done = Arc::new(AtomicBool::new(false));
    let poller = {
        let (at_minute, first, last, done) = (
            Arc::clone(&at_minute),
            Arc::clone(&first),
            Arc::clone(&last),
            Arc::clone(&done),
        );
        std::thread::spawn(move || {
            while !done.load(Ordering::SeqCst) {
                if let Some(r) = rss_kib(pid) {
                    if at_minute.load(Ordering::SeqCst) {
                        first.lock().map(|mut f| *f.get_or_insert(r)).ok();
                    }
                    if let Ok(mut l) = last.lock() {
                        *l = Some(r);
                    }
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        })
    };
    let (h, b, n, rate, flag) = (&header, &body, a.frames, a.rate, &*at_minute);
    write_stream(&mut stdin, h, b, n, rate, Some(flag))
        .map_err(|e| Error::new(e).context("writing to watch"))?;
    // The stream is written: the last reading before the child exits is its peak at the end.
    drop(stdin);
    while child.try_wait().map_err(Error::new)?.is_none() {
        if let (Some(r), Ok(mut l)) = (rss_kib(pid), last.lock()) {
            *l = Some(r);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let status = child.wait().map_err(Error::new)?;
    done.store(true, Ordering::SeqCst);
    let _ = poller.join();
    let wall = start.elapsed();
    let watch_out = out.join().unwrap_or_default();
    let watch_err = err.join().unwrap_or_default();
    if !status.success() {
        return Err(Error::new(format!("watch failed: {}", watch_err.trim())));
    }
    let summary = watch_err
        .lines()
        .find_map(|l| l.strip_prefix("morphmatch: watch: "))
        .unwrap_or("")
        .to_string();
    let lock = |m: &Mutex<Option<(u64, u64)>>| m.lock().ok().and_then(|g| *g);
    let minute = lock(&first).unwrap_or_default();
    let end = lock(&last).unwrap_or_default();
    let growth = end.1 as i64 - minute.1 as i64;
    let watch_events = events(&watch_out)?;

    let spot = if a.no_spot {
        None
    } else {
        let mut child = Command::new(&exe)
            .args(["spot", "--json", "--templates"])
            .arg(&pack)
            .arg("-")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| Error::new(e).context(exe.display().to_string()))?;
        let mut stdin = io::BufWriter::with_capacity(1 << 16, child.stdin.take().expect("piped"));
        let (out, err) = drain(&mut child);
        write_stream(&mut stdin, &header, &body, a.frames, a.rate, None)
            .map_err(|e| Error::new(e).context("writing to spot"))?;
        drop(stdin);
        let status = child.wait().map_err(Error::new)?;
        let (out, err) = (
            out.join().unwrap_or_default(),
            err.join().unwrap_or_default(),
        );
        // spot exits 1 when it finds no event.
        if !matches!(status.code(), Some(0 | 1)) {
            return Err(Error::new(format!("spot failed: {}", err.trim())));
        }
        Some(events(&out)?)
    };
    let first_difference = spot.as_ref().and_then(|s| {
        s.iter()
            .zip(&watch_events)
            .position(|(x, y)| !same_event(x, y))
            .or((s.len() != watch_events.len()).then(|| s.len().min(watch_events.len())))
    });
    let same = spot.as_ref().map(|_| first_difference.is_none());
    let off_by_a_microsecond = spot.as_ref().map_or(0, |s| {
        s.iter().zip(&watch_events).filter(|(x, y)| x != y).count()
    });
    let no_drop = summary.contains(" 0 dropped frames");

    let mut w = io::stdout().lock();
    if a.json {
        let v = serde_json::json!({
            "frames": a.frames,
            "rate_hz": json::f64(a.rate),
            "wall_s": json::round(wall.as_secs_f64(), 3),
            "rss_kib": {"first_minute": minute.0, "end": end.0},
            "peak_rss_kib": {"first_minute": minute.1, "end": end.1, "growth": growth},
            "watch_events": watch_events.len(),
            "spot_events": spot.as_ref().map(Vec::len),
            "events_equal": same,
            "events_a_microsecond_apart": off_by_a_microsecond,
            "watch_summary": summary,
        });
        writeln!(w, "{v}")?;
    } else {
        writeln!(
            w,
            "bench soak: {} frames at {} Hz ({:.1} min of stream) written as fast as the pipe \
             takes them into `morphmatch watch --input -` ({}, {} repeated)",
            a.frames,
            a.rate,
            a.frames as f64 / a.rate / 60.0,
            pack.display(),
            input.display()
        )?;
        writeln!(
            w,
            "wall time {:.1} s; RSS after the first minute's frames {} KiB (peak {} KiB), at the \
             end {} KiB (peak {} KiB): peak growth {growth} KiB (target <= 1024)",
            wall.as_secs_f64(),
            minute.0,
            minute.1,
            end.0,
            end.1
        )?;
        match (&spot, first_difference) {
            (None, _) => writeln!(w, "events: watch {} (spot not run)", watch_events.len())?,
            (Some(s), None) => writeln!(
                w,
                "events: watch {}, spot {}: equal ({off_by_a_microsecond} with a time 1 µs apart)",
                watch_events.len(),
                s.len()
            )?,
            (Some(s), Some(i)) => writeln!(
                w,
                "events: watch {}, spot {}: DIFFER from event {i}",
                watch_events.len(),
                s.len()
            )?,
        }
        writeln!(w, "watch: {summary}")?;
    }
    let ok = same != Some(false) && no_drop && growth <= 1024;
    Ok(if ok { EXIT_OK } else { EXIT_ERROR })
}
