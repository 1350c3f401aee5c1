//! `morphmatch templates record -o PACK [--input FILE|- [--realtime] | --serial PATH] --gesture
//! NAME [--count N] ...`: a person's examples recorded from a stream, each repetition cut
//! automatically ([`crate::spotting::segment`]), kept in a folder, and built into a pack as
//! `templates build --truth` builds one.
//!
//! # The session
//!
//! 1. A still moment ([`SegmentConfig::still_s`]): the rest level is learned (the first still
//!    window: a person still moving is asked again to stand still).
//! 2. Per gesture, in order: on a live stream a prompt and a countdown ([`RecordArgs::countdown`]
//!    seconds of stream time, during which no repetition starts), then repetitions are cut until
//!    its count is reached; each cut is reported on stderr as it is decided, and so is a fidget
//!    dropped ([`Repetitions`]: a cut that reaches under half as far as the gesture's largest).
//! 3. A stretch of ordinary movement ([`RecordArgs::background`] seconds) after the last
//!    repetition: the thresholds' negatives.
//!
//! A file (`--input FILE`) is the scripted mode: no prompt and no countdown, the gestures in
//! order. Reading stops when the session is done.
//!
//! # The folder (`--keep DIR`, by default the pack's name with `.examples`)
//!
//! - `take-N.csv`: the session's frames as read (after `--relative-to` and `--joints`), time in
//!   seconds from its first frame;
//! - `truth.csv`: one action point a repetition, at its cut's apex ([`Cut::apex`]: the pose
//!   farthest from the repetition's first), and the cut's start (`file,time_s,label,start_s`);
//! - `cuts.csv`: the cuts as a manifest (`file,start_frame,end_frame,label`);
//! - `background.csv`: each take's background stretch (`file,start_s,end_s`);
//! - `README.txt`: the `templates build` command that rebuilds the pack from the folder.
//!
//! `--extend PACK` adds a take to PACK's folder (new gestures or more examples of old ones) and
//! builds the pack again from every take.
//!
//! # The pack
//!
//! The folder is built as `templates build --truth` builds, with its defaults: each example the
//! second before its action point and a quarter after, from no earlier than its cut's start
//! (never the rest before the repetition), the thresholds set on the takes
//! (docs/design.md, "Templates"). The report, the separation table included, is `templates
//! build`'s.

use std::fs;
use std::io::{self, BufRead, Cursor, IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::{Args, Parser};
use morphmatch_core::motion::{JointKind, Sample};

use crate::cli::args::{ranged, Interval, MatcherArgs, ReadArgs, SourceArgs};
use crate::cli::commands::convert::write_clip;
use crate::cli::commands::templates::{run_build, BuildArgs};
use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::io::formats::csv::CsvReader;
use crate::io::formats::{open_stream, FormatError, Layout, MotionStream, StreamFrame};
use crate::io::serial::{SerialConfig, SerialCounters, SerialLines};
use crate::motion::Clip;
use crate::spotting::segment::{Cut, Repetitions, SegmentConfig, Segmenter};

/// Arguments of `templates record`.
#[derive(Debug, Args)]
pub struct RecordArgs {
    /// The pack to write (with --extend: PACK itself by default).
    #[arg(short, long, value_name = "PACK", required_unless_present = "extend")]
    pub output: Option<PathBuf>,

    /// A gesture to record, in order (repeatable).
    ///
    /// Without any, and with --serial on a terminal, the names are asked for on standard input.
    #[arg(long, value_name = "NAME", value_parser = gesture_name)]
    pub gesture: Vec<String>,

    /// Repetitions of each gesture: one value for all, or one per --gesture in order.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=64))]
    pub count: Vec<u32>,

    /// A plan file instead of --gesture and --count: `NAME [COUNT]` a line, `#` comments.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["gesture", "count"])]
    pub plan: Option<PathBuf>,

    /// Seconds of ordinary movement recorded after the last repetition, as negatives.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0,
          value_parser = ranged::<f64>("a number", Interval::NON_NEGATIVE))]
    pub background: f64,

    /// Seconds of countdown before each gesture on a live stream (no repetition starts in it).
    #[arg(long, value_name = "SECONDS", default_value_t = 3.0,
          value_parser = ranged::<f64>("a number", Interval::NON_NEGATIVE))]
    pub countdown: f64,

    /// Seconds still at the start, for the rest level.
    #[arg(long, value_name = "SECONDS", default_value_t = SegmentConfig::default().still_s,
          value_parser = ranged::<f64>("a number", Interval::POSITIVE))]
    pub still: f64,

    /// Shortest repetition in seconds; shorter bursts of motion are dropped.
    #[arg(long, value_name = "SECONDS", default_value_t = SegmentConfig::default().min_s,
          value_parser = ranged::<f64>("a number", Interval::NON_NEGATIVE))]
    pub min_duration: f64,

    /// Longest repetition in seconds; longer bursts are cut at their slowest moment.
    #[arg(long, value_name = "SECONDS", default_value_t = SegmentConfig::default().max_s,
          value_parser = ranged::<f64>("a number", Interval::POSITIVE))]
    pub max_duration: f64,

    /// The folder the examples are kept in (default: the pack's path with `.examples`).
    #[arg(long, value_name = "DIR")]
    pub keep: Option<PathBuf>,

    /// Add this take to PACK's folder and build PACK again from every take.
    #[arg(long, value_name = "PACK")]
    pub extend: Option<PathBuf>,

    /// Where the stream comes from.
    #[command(flatten)]
    pub source: SourceArgs,

    /// How to read the stream. With `--layout kinect20`, positions are made relative to
    /// HipCenter unless `--relative-to` names another joint (or `none`), as `watch` reads it.
    #[command(flatten)]
    pub read: ReadArgs,

    /// The matcher the thresholds are set with, as `templates build`'s.
    #[command(flatten, next_help_heading = "Matcher (for setting thresholds)")]
    pub matcher: MatcherArgs,
}

fn gesture_name(s: &str) -> Result<String, String> {
    let t = s.trim();
    if t.is_empty() || t.contains([',', '\n', '\r', '#']) {
        return Err(format!(
            "{s:?}: a gesture name is not empty and has no comma, '#' or line end"
        ));
    }
    Ok(t.to_string())
}

/// The gestures to record and how many times each.
fn plan(a: &RecordArgs) -> Result<Vec<(String, u32)>, Error> {
    if let Some(p) = &a.plan {
        let name = p.display().to_string();
        let text = fs::read_to_string(p).map_err(|e| Error::new(e).context(name.clone()))?;
        let mut out = Vec::new();
        for (k, line) in text.lines().enumerate() {
            let l = line.split('#').next().unwrap_or("").trim();
            if l.is_empty() {
                continue;
            }
            let at = |m: String| Error::new(m).context(format!("{name}:{}:1", k + 1));
            let mut w = l.split_whitespace();
            let g = gesture_name(w.next().unwrap_or("")).map_err(at)?;
            let n = match w.next() {
                None => 3,
                Some(c) => c
                    .parse::<u32>()
                    .ok()
                    .filter(|n| (1..=64).contains(n))
                    .ok_or_else(|| at(format!("{c:?} is not a count from 1 to 64")))?,
            };
            if let Some(x) = w.next() {
                return Err(at(format!("unexpected {x:?} after NAME COUNT")));
            }
            out.push((g, n));
        }
        if out.is_empty() {
            return Err(Error::new("no gesture in the plan").context(name));
        }
        return Ok(out);
    }
    let mut names = a.gesture.clone();
    if names.is_empty() {
        if a.source.serial.is_none() || !io::stdin().is_terminal() {
            return Err(Error::new(
                "templates record: give --gesture NAME (or --plan FILE); names are asked for \
                 only with --serial on a terminal",
            ));
        }
        names = ask_names()?;
    }
    let counts = match a.count.len() {
        0 => vec![3; names.len()],
        1 => vec![a.count[0]; names.len()],
        n if n == names.len() => a.count.clone(),
        n => {
            return Err(Error::new(format!(
                "{n} --count values for {} gestures: give one for all or one per gesture",
                names.len()
            )))
        }
    };
    Ok(names.into_iter().zip(counts).collect())
}

/// Gesture names typed on standard input, one a line, an empty line to finish.
fn ask_names() -> Result<Vec<String>, Error> {
    let mut names = Vec::new();
    let stdin = io::stdin();
    loop {
        eprint!(
            "morphmatch: record: gesture {} name (empty line: done): ",
            names.len() + 1
        );
        let mut line = String::new();
        if stdin.lock().read_line(&mut line)? == 0 || line.trim().is_empty() {
            break;
        }
        match gesture_name(&line) {
            Ok(n) => names.push(n),
            Err(e) => eprintln!("morphmatch: record: {e}"),
        }
    }
    if names.is_empty() {
        return Err(Error::new("templates record: no gesture named"));
    }
    Ok(names)
}

/// One recorded session: its frames and what was cut in it.
#[derive(Debug)]
pub struct Take {
    /// The frames (after the reference joint and the joint selection).
    pub clip: Clip,
    /// The repetitions and their gestures.
    pub cuts: Vec<(Cut, String)>,
    /// The background stretch, frames `[start, end)`.
    pub background: (usize, usize),
}

/// The next frame of a stream, or `None` at its end.
type NextFrame = Box<dyn FnMut(&mut StreamFrame) -> Result<bool, Error>>;

/// The stream `a` names: its joints and kinds, its frame rate, and its frames.
fn open(
    a: &RecordArgs,
    read: &ReadArgs,
    stop: &Arc<AtomicBool>,
) -> Result<(Vec<String>, Vec<JointKind>, f64, NextFrame), Error> {
    let opts = read.options();
    let mut stream: Box<dyn MotionStream> = match &a.source.serial {
        Some(port) => {
            let cfg = SerialConfig::new(port, a.source.baud);
            let name = port.display().to_string();
            let p =
                crate::io::serial::open(&cfg).map_err(|e| Error::new(e).context(name.clone()))?;
            let mut lines = SerialLines::new(
                cfg,
                p,
                Arc::new(SerialCounters::default()),
                Arc::clone(stop),
            );
            if opts.columns.is_some() || opts.layout == Layout::Kinect20 {
                Box::new(CsvReader::new(lines, &name, &opts).map_err(Error::new)?)
            } else {
                // A board may print anything before its header: the header is the first line
                // with a field that is not a number and a column that names a joint.
                loop {
                    let Some(line) = lines.next_line()? else {
                        return Err(Error::new("stopped before a header line").context(name));
                    };
                    let is_header = line
                        .split([',', '\t', ';'])
                        .any(|f| !f.trim().is_empty() && f.trim().parse::<f64>().is_err());
                    if is_header
                        && CsvReader::new(Cursor::new(line.as_bytes()), &name, &opts)
                            .is_ok_and(|r| !r.header().joints.is_empty())
                    {
                        lines.skip_repeats_of(&line);
                        let rest: Box<dyn BufRead> =
                            Box::new(Cursor::new(format!("{line}\n").into_bytes()).chain(lines));
                        break Box::new(CsvReader::new(rest, &name, &opts).map_err(Error::new)?);
                    }
                    eprintln!("morphmatch: {name}: skipped a line before the header");
                }
            }
        }
        None => open_stream(&a.source.input, &opts).map_err(Error::new)?,
    };
    let header = stream.header().clone();
    let fps = read.fps.unwrap_or(header.fps);
    let reference = match &read.relative_to {
        None => None,
        Some(r) => Some(
            header
                .joints
                .iter()
                .position(|j| j == r)
                .ok_or_else(|| Error::new(format!("no joint named {r:?} for --relative-to")))?,
        ),
    };
    let keep: Vec<usize> = match &read.joints {
        None => (0..header.joints.len()).collect(),
        Some(names) => names
            .iter()
            .map(|n| {
                header
                    .joints
                    .iter()
                    .position(|j| j == n)
                    .ok_or_else(|| Error::new(format!("no joint named {n:?} for --joints")))
            })
            .collect::<Result<_, _>>()?,
    };
    let names = keep.iter().map(|&i| header.joints[i].clone()).collect();
    let kinds: Vec<JointKind> = keep.iter().map(|&i| header.kinds[i]).collect();
    let all_kinds = header.kinds.clone();
    let realtime = a.source.realtime && a.source.serial.is_none();
    let live = a.source.is_live();
    let stop = Arc::clone(stop);
    let mut started: Option<(Instant, f64)> = None;
    let mut index = 0u64;
    let mut raw = StreamFrame::default();
    let mut last_bad: Option<(usize, usize)> = None;
    let next: NextFrame = Box::new(move |out: &mut StreamFrame| loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(false);
        }
        match stream.next_frame(&mut raw) {
            Ok(true) => {}
            Ok(false) => return Ok(false),
            Err(e @ FormatError::Syntax { .. }) if live => {
                // The reader has consumed the bad line; a position seen twice means it cannot
                // move on.
                let pos = e.position();
                if pos.is_some() && pos == last_bad {
                    return Err(Error::new(e));
                }
                last_bad = pos;
                eprintln!("morphmatch: skipped: {e}");
                continue;
            }
            Err(e) => return Err(Error::new(e)),
        }
        if realtime {
            let t = raw.time.unwrap_or(index as f64 / fps);
            let (t0, f0) = *started.get_or_insert((Instant::now(), t));
            let due = t0 + Duration::from_secs_f64((t - f0).max(0.0));
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        index += 1;
        out.time = raw.time;
        out.joints.clear();
        for &i in &keep {
            let s = raw.joints[i];
            out.joints.push(match reference {
                Some(r) if all_kinds[i] == JointKind::Linear => {
                    let q = raw.joints[r];
                    [s[0] - q[0], s[1] - q[1], s[2] - q[2]]
                }
                _ => s,
            });
        }
        return Ok(true);
    });
    Ok((names, kinds, fps, next))
}

/// What the session is doing.
enum Phase {
    /// Learning the rest level.
    Still,
    /// Recording gesture `g`; repetitions start from frame `from` (after a countdown).
    Gesture { g: usize, from: usize },
    /// Recording the background until frame `until`.
    Background { from: usize, until: usize },
}

/// Record one take from `a`'s stream with `plan` (see the module's doc).
///
/// # Errors
/// Reading, or a stream that ends before every repetition is cut.
pub fn record(
    a: &RecordArgs,
    plan: &[(String, u32)],
    stop: &Arc<AtomicBool>,
) -> Result<Take, Error> {
    let read = a.read.with_kinect_default();
    let (names, kinds, fps, mut next) = open(a, &read, stop)?;
    let cfg = SegmentConfig {
        still_s: a.still,
        min_s: a.min_duration,
        max_s: a.max_duration,
        ..SegmentConfig::default()
    };
    let mut seg = Segmenter::new(cfg, fps)?;
    let live = a.source.is_live();
    let countdown = if live { a.countdown } else { 0.0 };
    let say = |m: String| eprintln!("morphmatch: record: {m}");
    if live {
        say(format!("stand still for {} s", a.still));
    }
    let mut series: Vec<Vec<Sample>> = vec![Vec::new(); names.len()];
    let mut frame = StreamFrame::default();
    let mut phase = Phase::Still;
    let mut cuts: Vec<(Cut, String)> = Vec::new();
    let mut reps = Repetitions::new(&cfg);
    let mut done_in: Vec<u32> = vec![0; plan.len()];
    let mut ticks = 0u32;
    let secs = |f: usize| f as f64 / fps;
    let start_gesture = |g: usize, at: usize, say: &dyn Fn(String)| {
        let (name, n) = &plan[g];
        say(format!(
            "gesture {}/{}: {name}, {n} time{} {}",
            g + 1,
            plan.len(),
            if *n == 1 { "" } else { "s" },
            if countdown > 0.0 {
                format!("after the countdown ({countdown} s), resting between repetitions")
            } else {
                "resting between repetitions".to_string()
            }
        ));
        Phase::Gesture {
            g,
            from: at + (countdown * fps).round() as usize,
        }
    };
    let background_frames = (a.background * fps).round() as usize;
    let ended = loop {
        if !next(&mut frame)? {
            break true;
        }
        let i = seg.frames();
        for (s, x) in series.iter_mut().zip(&frame.joints) {
            s.push(*x);
        }
        let cut = seg.push(&frame.joints, &kinds);
        match &mut phase {
            Phase::Still => {
                if let Some(r) = seg.rest() {
                    if live {
                        say(format!(
                            "rest level {:.4} (still mean {:.4})",
                            r.level, r.median
                        ));
                    }
                    phase = start_gesture(0, i + 1, &say);
                    if let Phase::Gesture { from, .. } = phase {
                        seg.resume_at(from);
                    }
                    ticks = 0;
                } else if live && i + 1 == (3.0 * a.still * fps).round() as usize {
                    say(format!("still moving: stand still for {} s", a.still));
                }
            }
            Phase::Gesture { g, from } => {
                let (g, from) = (*g, *from);
                if i < from {
                    let left = secs(from - i).ceil() as u32;
                    if left != ticks {
                        ticks = left;
                        say(format!("{left}"));
                    }
                    continue;
                }
                if i == from && countdown > 0.0 {
                    say("go".into());
                }
                if let Some(c) = cut {
                    let (name, n) = &plan[g];
                    let dropped = reps.offer(c);
                    done_in[g] = reps.kept().len() as u32;
                    for d in &dropped {
                        say(format!(
                            "{name}: the movement at {:.2}-{:.2} s reaches under {} of the \
                             largest, not counted",
                            secs(d.start),
                            secs(d.end),
                            cfg.reach_ratio
                        ));
                    }
                    if !dropped.contains(&c) {
                        say(format!(
                            "{name} {}/{n}: {:.2}-{:.2} s ({:.2} s)",
                            done_in[g],
                            secs(c.start),
                            secs(c.end),
                            secs(c.end - c.start)
                        ));
                    }
                    if done_in[g] == *n {
                        cuts.extend(reps.kept().iter().map(|k| (*k, name.clone())));
                        reps = Repetitions::new(&cfg);
                        if g + 1 < plan.len() {
                            phase = start_gesture(g + 1, i + 1, &say);
                            if let Phase::Gesture { from, .. } = phase {
                                seg.resume_at(from);
                            }
                            ticks = 0;
                        } else {
                            say(format!(
                                "now {} s of ordinary movement (no gesture of the plan)",
                                a.background
                            ));
                            // From the repetition's end: a repetition that ended held is
                            // given only once its return could have come.
                            let from = c.end.min(i + 1);
                            phase = Phase::Background {
                                from,
                                until: from + background_frames,
                            };
                        }
                    }
                }
            }
            Phase::Background { until, .. } => {
                if i + 1 >= *until {
                    break false;
                }
            }
        }
    };
    if ended {
        for c in seg.finish(&kinds) {
            let Phase::Gesture { g, from } = &phase else {
                break;
            };
            if c.start >= *from && done_in[*g] < plan[*g].1 {
                reps.offer(c);
                done_in[*g] = reps.kept().len() as u32;
                if done_in[*g] == plan[*g].1 {
                    cuts.extend(reps.kept().iter().map(|k| (*k, plan[*g].0.clone())));
                }
                if done_in[*g] == plan[*g].1 && *g + 1 == plan.len() {
                    phase = Phase::Background {
                        from: c.end,
                        until: c.end + background_frames,
                    };
                }
            }
        }
    }
    let n = series.first().map_or(0, Vec::len);
    let background = match phase {
        Phase::Background { from, until } => {
            if until > n {
                eprintln!(
                    "morphmatch: record: the stream ended {:.1} s into the {} s of background",
                    secs(n.saturating_sub(from)),
                    a.background
                );
            }
            (from.min(n), until.min(n))
        }
        Phase::Still => {
            return Err(Error::new(format!(
                "the stream ended after {:.2} s, before the still moment of {} s was over",
                secs(n),
                a.still
            )))
        }
        Phase::Gesture { g, .. } => {
            let got: Vec<String> = plan
                .iter()
                .zip(&done_in)
                .map(|((name, want), have)| format!("{name} {have}/{want}"))
                .collect();
            return Err(Error::new(format!(
                "the stream ended before every repetition was cut (at {}: {}); rest between \
                 repetitions, or change --min-duration / --max-duration",
                plan[g].0,
                got.join(", ")
            )));
        }
    };
    let clip = Clip::new(names, kinds, series, fps).map_err(Error::new)?;
    Ok(Take {
        clip,
        cuts,
        background,
    })
}

/// The folder of a pack: `--keep`, or the pack's path with `.examples`.
fn folder(a: &RecordArgs, pack: &Path) -> PathBuf {
    a.keep
        .clone()
        .unwrap_or_else(|| pack.with_extension("examples"))
}

/// The takes already in `dir` (`take-N.csv`, by N).
fn takes_in(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut v: Vec<(u32, PathBuf)> = Vec::new();
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::new(e).context(dir.display().to_string())),
    };
    for e in entries {
        let p = e?.path();
        let n = p
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_prefix("take-"))
            .and_then(|n| n.strip_suffix(".csv"))
            .and_then(|n| n.parse().ok());
        if let Some(n) = n {
            v.push((n, p));
        }
    }
    v.sort();
    Ok(v.into_iter().map(|(_, p)| p).collect())
}

/// Append `lines` to `path`, with `header` first when the file is new.
fn append(path: &Path, header: &str, lines: &[String]) -> Result<(), Error> {
    let name = path.display().to_string();
    let new = !path.exists();
    let mut f = fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| Error::new(e).context(name.clone()))?;
    let mut text = String::new();
    if new {
        text.push_str(header);
        text.push('\n');
    }
    for l in lines {
        text.push_str(l);
        text.push('\n');
    }
    f.write_all(text.as_bytes())
        .map_err(|e| Error::new(e).context(name))
}

/// Write `take` into `dir` as `file` (see the module's doc).
fn keep(dir: &Path, file: &str, take: &Take) -> Result<(), Error> {
    let path = dir.join(file);
    let name = path.display().to_string();
    let f = fs::File::create(&path).map_err(|e| Error::new(e).context(name.clone()))?;
    let mut w = io::BufWriter::new(f);
    write_clip(&take.clip, ',', &mut w).map_err(|e| e.context(name.clone()))?;
    w.flush().map_err(|e| Error::new(e).context(name))?;
    let fps = take.clip.fps();
    let truth: Vec<String> = take
        .cuts
        .iter()
        .map(|(c, l)| {
            format!(
                "{file},{:.4},{l},{:.4}",
                c.apex as f64 / fps,
                c.start as f64 / fps
            )
        })
        .collect();
    append(&dir.join("truth.csv"), "file,time_s,label,start_s", &truth)?;
    let cuts: Vec<String> = take
        .cuts
        .iter()
        .map(|(c, l)| format!("{file},{},{},{l}", c.start, c.end))
        .collect();
    append(
        &dir.join("cuts.csv"),
        "file,start_frame,end_frame,label",
        &cuts,
    )?;
    let (b0, b1) = take.background;
    append(
        &dir.join("background.csv"),
        "file,start_s,end_s",
        &[format!(
            "{file},{:.4},{:.4}",
            b0 as f64 / fps,
            b1 as f64 / fps
        )],
    )
}

/// `templates build`'s arguments for the folder `dir` and the pack `pack`.
fn build_args(a: &RecordArgs, dir: &Path, pack: &Path) -> Result<BuildArgs, Error> {
    #[derive(Parser)]
    struct Only {
        #[command(flatten)]
        b: BuildArgs,
    }
    let mut b = Only::try_parse_from([
        "morphmatch".into(),
        "--truth".into(),
        dir.join("truth.csv").into_os_string(),
        "-o".into(),
        pack.as_os_str().to_owned(),
        "-".into(),
    ])
    .map_err(Error::new)?
    .b;
    b.files = takes_in(dir)?;
    b.matcher = a.matcher.clone();
    Ok(b)
}

/// Run `templates record`.
///
/// # Errors
/// A bad plan, reading, a stream that ends early, writing, or building.
pub fn run(a: &RecordArgs) -> Result<u8, Error> {
    a.source.check("templates record")?;
    let pack = a
        .output
        .clone()
        .or_else(|| a.extend.clone())
        .ok_or_else(|| Error::new("templates record: give -o PACK"))?;
    let dir = match &a.extend {
        Some(p) => folder(a, p),
        None => folder(a, &pack),
    };
    let existing = takes_in(&dir)?;
    if a.extend.is_some() && existing.is_empty() {
        return Err(Error::new(format!(
            "--extend: no take in {} (give --keep DIR, the folder the pack was recorded into)",
            dir.display()
        )));
    }
    if a.extend.is_none() && !existing.is_empty() {
        return Err(Error::new(format!(
            "{} holds takes already: give --extend PACK to add to them, or another --keep DIR",
            dir.display()
        )));
    }
    let plan = plan(a)?;
    fs::create_dir_all(&dir).map_err(|e| Error::new(e).context(dir.display().to_string()))?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let s = Arc::clone(&stop);
        let _ = ctrlc::set_handler(move || s.store(true, Ordering::Relaxed));
    }
    let take = record(a, &plan, &stop)?;
    let file = format!("take-{}.csv", existing.len() + 1);
    keep(&dir, &file, &take)?;
    eprintln!(
        "morphmatch: record: {} repetitions kept in {} ({file})",
        take.cuts.len(),
        dir.display()
    );
    let takes = takes_in(&dir)?;
    let b = build_args(a, &dir, &pack)?;
    let readme = format!(
        "Examples recorded by `morphmatch templates record` ({} takes).\n\
         Each action point is a repetition's apex, its pose farthest from its first; each\n\
         example the second before it (from the repetition's start at the earliest) and a\n\
         quarter after. Rebuild the pack from this folder with:\n\n  \
         morphmatch templates build --truth truth.csv {} -o PACK\n",
        takes.len(),
        takes
            .iter()
            .filter_map(|t| t.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect::<Vec<_>>()
            .join(" ")
    );
    fs::write(dir.join("README.txt"), readme)
        .map_err(|e| Error::new(e).context(dir.display().to_string()))?;
    run_build(&b)?;
    Ok(EXIT_OK)
}

/// How automatic cuts compare with truth action points ([`auto_sources`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CutCheck {
    /// Cuts made.
    pub cuts: usize,
    /// Cuts with a truth point inside them or within [`END_SLACK`] of their end.
    pub hits: usize,
    /// Recordings where fewer cuts than asked for were found.
    pub short: usize,
    /// Recordings segmented.
    pub recordings: usize,
}

/// Seconds after a cut's end within which its truth action point still counts as in it.
pub const END_SLACK: f64 = 0.3;

/// The sources `templates record` would give for recordings of one gesture each: per file of
/// `files`, its stretch up to halfway between its `k`-th and `(k + 1)`-th truth point (the
/// user-dependent protocol's head, [`crate::spotting::decide::cut_after`]), its first `k`
/// repetitions cut by the segmenter with `cfg` (fidgets dropped, [`Repetitions`]), labelled
/// with the file's truth label; each example `[apex - before, apex + after]` around its cut's
/// apex, from no earlier than the cut's start, as `templates record` builds with `templates
/// build`'s defaults. Truth is used only to end each head and to name its gesture, and for the
/// check.
///
/// # Errors
/// Reading a file. A head with no still moment gives no cut (and counts as short).
pub fn auto_sources(
    files: &[PathBuf],
    truth: &[crate::spotting::score::TruthPoint],
    k: usize,
    read: &ReadArgs,
    cfg: SegmentConfig,
    (before, after): (f64, f64),
) -> Result<(crate::cli::commands::templates::Sources, CutCheck), Error> {
    use crate::spotting::build::{cut_example, Example};
    use crate::spotting::calibrate::Recording;
    use crate::spotting::decide::cut_after;
    use crate::spotting::score::TruthPoint;
    let mut check = CutCheck::default();
    let mut heads: Vec<(String, Clip, String, Vec<Cut>)> = Vec::new();
    for f in files {
        let base = f.file_name().map_or_else(
            || f.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let mut times: Vec<(f64, String)> = truth
            .iter()
            .filter(|p| p.file == base)
            .map(|p| (p.time_s, p.label.clone()))
            .collect();
        if times.is_empty() {
            continue;
        }
        times.sort_by(|a, b| a.0.total_cmp(&b.0));
        let clip = read.read(f)?;
        let t0 = clip.time(0);
        let ts: Vec<f64> = times.iter().map(|t| t.0).collect();
        let end = cut_after(&ts, k).map_or(clip.frame_count(), |c| {
            (0..clip.frame_count())
                .find(|&i| clip.time(i) - t0 >= c)
                .unwrap_or(clip.frame_count())
        });
        let head = clip
            .range(0, end.max(2))
            .map_err(|e| Error::new(e).context(base.clone()))?;
        let (cuts, _) = crate::spotting::segment::segment_clip(&head, cfg)
            .map_err(|e| e.context(base.clone()))?;
        let mut reps = crate::spotting::segment::Repetitions::new(&cfg);
        for c in cuts {
            if reps.kept().len() == k {
                break;
            }
            reps.offer(c);
        }
        let cuts = reps.kept().to_vec();
        check.recordings += 1;
        if cuts.len() < k {
            check.short += 1;
        }
        for c in &cuts {
            let (a, b) = (head.time(c.start) - t0, head.time(c.end - 1) - t0);
            check.cuts += 1;
            if ts.iter().any(|&t| t >= a && t <= b + END_SLACK) {
                check.hits += 1;
            }
        }
        heads.push((base, head, times[0].1.clone(), cuts));
    }
    let mut sources = crate::cli::commands::templates::Sources::default();
    for (base, head, label, cuts) in heads {
        let t0 = head.time(0);
        for c in &cuts {
            let t = head.time(c.apex) - t0;
            let from = head.time(c.start) - t0;
            let Some((s, e)) = cut_example(&head, t, Some(from), before, after) else {
                continue;
            };
            sources.examples.push(Example {
                label: label.clone(),
                name: format!("{base}:{s}-{e}"),
                clip: head
                    .range(s, e)
                    .map_err(|e| Error::new(e).context(base.clone()))?,
                origin: Some((base.clone(), t)),
            });
            sources.truth.push(TruthPoint {
                file: base.clone(),
                time_s: t,
                label: label.clone(),
                start_s: Some(from),
            });
        }
        sources.recordings.push(Recording {
            name: base,
            clip: head,
            excluded: Vec::new(),
        });
    }
    Ok((sources, check))
}
