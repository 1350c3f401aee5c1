//! Live spotting: a reader thread, a bounded frame channel, the core's matcher on its own thread,
//! an event channel, and a sink (a callback) — DESIGN.md's data flow
//! (`source -> parser -> channel map -> bounded channel -> matcher (core) -> event channel -> sinks`).
//!
//! ```no_run
//! use morphmatch::pipeline::{Source, WatchConfig, Watcher};
//! let pack = std::fs::read("gestures.mmpk").unwrap();
//! let summary = Watcher::new(pack, WatchConfig::default())
//!     .unwrap()
//!     .on_event(|e| {
//!         println!("{} at {:.2} s", e.label, e.decided_s);
//!         Ok::<bool, std::io::Error>(true)
//!     })
//!     .run(Source::stdin(Default::default()))
//!     .unwrap();
//! eprintln!("{}", summary);
//! ```
//!
//! # The push contract of [`Watch::run`]'s callback
//!
//! - It is called once per event, in the order the matcher decided them, **on the thread that
//!   called `run`** (which is the sink thread; the callback need not be `Send`).
//! - `Ok(true)`: go on. `Ok(false)`: stop cleanly; `run` returns the summary so far. `Err(e)`:
//!   abort; `run` returns [`WatchError::Callback`]`(e)`.
//! - A slow callback backs up the event channel; when that is full the matcher thread blocks,
//!   then the frame channel fills. For a file the reader then blocks too, so no frame and no
//!   event is lost; for a live source (stdin) the reader drops the oldest queued frames and
//!   counts them ([`Summary::dropped`]). Events already decided are never dropped.
//!
//! Matching is the core's ([`crate::spotting::new_matcher`]); joints are mapped to the pack's by
//! name from the stream's header, frames travel in the pack's joint order.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant as WallClock};

use crossbeam_channel::{bounded, Receiver, Sender, TryRecvError, TrySendError};
use morphmatch_core::error::StreamError;
use morphmatch_core::matcher::{MatcherConfig, Templates};
use morphmatch_core::motion::JointKind;
use morphmatch_core::motion::{Instant, Sample};

use crate::cli::Error;
use crate::formats::{open_stream, FormatError, ReadOptions, StreamFrame, StreamHeader};
use crate::spotting::{new_matcher, SpotEvent, WithThresholds};

/// Where frames come from.
#[derive(Debug, Clone)]
pub struct Source {
    /// A file, or `-` for standard input.
    pub path: PathBuf,
    /// How to read it.
    pub opts: ReadOptions,
    /// Live: a full frame channel drops the oldest frames and bad lines are skipped (stdin).
    /// Otherwise a full channel blocks the reader and a bad line is an error (files).
    pub live: bool,
    /// Make every linear joint's position relative to this joint's, frame by frame, as
    /// `Clip::relative_to` does for files (Kinect streams against packs built that way).
    pub relative_to: Option<String>,
}

impl Source {
    /// A file, read as fast as the matcher takes it; nothing is dropped.
    pub fn file(path: impl Into<PathBuf>, opts: ReadOptions) -> Self {
        Source {
            path: path.into(),
            opts,
            live: false,
            relative_to: None,
        }
    }

    /// Standard input, live: lines are read as they arrive.
    pub fn stdin(opts: ReadOptions) -> Self {
        Source {
            path: PathBuf::from("-"),
            opts,
            live: true,
            relative_to: None,
        }
    }

    /// This source with positions made relative to joint `name` (see [`Source::relative_to`]).
    pub fn with_relative_to(mut self, name: Option<String>) -> Self {
        self.relative_to = name;
        self
    }

    /// `-` is [`Source::stdin`], anything else [`Source::file`].
    pub fn from_arg(path: &Path, opts: ReadOptions) -> Self {
        if path == Path::new("-") {
            Source::stdin(opts)
        } else {
            Source::file(path, opts)
        }
    }
}

/// Settings of a watcher.
#[derive(Debug, Clone, Copy)]
pub struct WatchConfig {
    /// The core matcher's settings.
    pub matcher: MatcherConfig,
    /// Every template's thresholds are multiplied by this.
    pub threshold_scale: f32,
    /// Frames the frame channel holds.
    pub frame_capacity: usize,
    /// Events the event channel holds.
    pub event_capacity: usize,
}

impl Default for WatchConfig {
    fn default() -> Self {
        WatchConfig {
            matcher: MatcherConfig::default(),
            threshold_scale: 1.0,
            frame_capacity: 256,
            event_capacity: 256,
        }
    }
}

/// What a run counted.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Summary {
    /// Frames read from the source.
    pub frames: u64,
    /// Frames the matcher took.
    pub matched: u64,
    /// Events delivered to the callback.
    pub events: u64,
    /// Frames dropped because the frame channel was full (live sources only).
    pub dropped: u64,
    /// Lines that did not parse, skipped (live sources only).
    pub bad_lines: u64,
    /// Frames the matcher rejected (non-finite samples, time going back).
    pub rejected: u64,
    /// Median time from a frame read to its matcher result.
    pub latency_p50: Duration,
    /// 99th percentile of the same.
    pub latency_p99: Duration,
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} frames, {} events, {} dropped frames, {} bad lines, {} rejected frames, \
             latency p50 {:.3} ms p99 {:.3} ms",
            self.frames,
            self.events,
            self.dropped,
            self.bad_lines,
            self.rejected,
            self.latency_p50.as_secs_f64() * 1e3,
            self.latency_p99.as_secs_f64() * 1e3,
        )
    }
}

/// Why a run failed.
#[derive(Debug)]
pub enum WatchError<E> {
    /// The callback returned this error.
    Callback(E),
    /// The source, the pack or the matcher failed.
    Pipeline(Error),
}

impl<E: fmt::Display> fmt::Display for WatchError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WatchError::Callback(e) => write!(f, "{e}"),
            WatchError::Pipeline(e) => write!(f, "{e}"),
        }
    }
}

impl<E: fmt::Debug + fmt::Display> std::error::Error for WatchError<E> {}

/// A template pack and settings, ready to watch a source.
#[derive(Debug, Clone)]
pub struct Watcher {
    pack: Vec<u8>,
    cfg: WatchConfig,
}

impl Watcher {
    /// A watcher over a pack's bytes (from `morphmatch templates build`).
    ///
    /// # Errors
    /// The pack does not parse.
    pub fn new(pack: Vec<u8>, cfg: WatchConfig) -> Result<Self, Error> {
        crate::commands::spot::parse_pack(&pack, Path::new("pack"))?;
        Ok(Watcher { pack, cfg })
    }

    /// The pack's frame rate.
    pub fn fps(&self) -> f64 {
        crate::commands::spot::parse_pack(&self.pack, Path::new("pack"))
            .map_or(0.0, |p| f64::from(p.fps()))
    }

    /// Attach the callback (see the module's push contract).
    pub fn on_event<F, E>(self, callback: F) -> Watch<F>
    where
        F: FnMut(&SpotEvent) -> Result<bool, E>,
    {
        Watch {
            watcher: self,
            callback,
        }
    }
}

/// A watcher with its callback.
#[derive(Debug)]
pub struct Watch<F> {
    watcher: Watcher,
    callback: F,
}

/// A frame on its way to the matcher, in the pack's joint order.
struct Msg {
    time: Instant,
    joints: Vec<Sample>,
    read_at: WallClock,
}

/// Counters the reader shares.
#[derive(Default)]
struct Counters {
    frames: AtomicU64,
    dropped: AtomicU64,
    bad_lines: AtomicU64,
}

impl<F, E> Watch<F>
where
    F: FnMut(&SpotEvent) -> Result<bool, E>,
{
    /// Run until the source ends, the callback stops, or an error; returns what was counted.
    ///
    /// The reader runs on a thread of its own, not joined when the callback stops early: a
    /// reader blocked on a live source ends at its next line or end of input.
    ///
    /// # Errors
    /// [`WatchError::Callback`] with the callback's error; [`WatchError::Pipeline`] for a source
    /// that does not open, a bad line in a file, a stream lacking the pack's joints, or a core
    /// error other than a rejected frame.
    pub fn run(mut self, source: Source) -> Result<Summary, WatchError<E>> {
        let pe = WatchError::Pipeline;
        let pack =
            crate::commands::spot::parse_pack(&self.watcher.pack, Path::new("pack")).map_err(pe)?;
        let names = crate::commands::spot::pack_joint_names(&pack);
        let cfg = self.watcher.cfg;
        let set = WithThresholds::scaled(&pack, cfg.threshold_scale);
        let mut matcher = new_matcher(&set, cfg.matcher)
            .map_err(|e| WatchError::Pipeline(Error::new(e).context("templates")))?;

        let (frame_tx, frame_rx) = bounded::<Msg>(cfg.frame_capacity.max(1));
        let (event_tx, event_rx) = bounded::<SpotEvent>(cfg.event_capacity.max(1));
        let (header_tx, header_rx) = bounded::<Result<(), Error>>(1);
        let counters = Arc::new(Counters::default());
        let stop = Arc::new(AtomicBool::new(false));

        // The map needs only names and kinds: checked in the reader against the header.
        let kinds: Vec<_> = (0..pack.joints()).map(|j| pack.kind(j)).collect();
        let reader = Reader {
            source,
            names,
            kinds,
            fps: f64::from(pack.fps()),
            tx: frame_tx,
            drain: None,
            counters: Arc::clone(&counters),
            stop: Arc::clone(&stop),
        };
        let reader = if reader.source.live {
            Reader {
                drain: Some(frame_rx.clone()),
                ..reader
            }
        } else {
            reader
        };
        let reader = std::thread::Builder::new()
            .name("morphmatch-reader".into())
            .spawn(move || reader.run(&header_tx))
            .map_err(|e| WatchError::Pipeline(Error::new(e)))?;
        match header_rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(WatchError::Pipeline(e)),
            Err(_) => return Err(WatchError::Pipeline(Error::new("the reader stopped"))),
        }

        let mut events = 0u64;
        let mut stopped = false;
        let outcome = std::thread::scope(|s| {
            let m = std::thread::Builder::new()
                .name("morphmatch-matcher".into())
                .stack_size(16 << 20)
                .spawn_scoped(s, move || {
                    let mut lat: Vec<Duration> = Vec::new();
                    let mut rejected = 0u64;
                    let mut matched = 0u64;
                    for msg in frame_rx.iter() {
                        let r = matcher.feed(msg.time, &msg.joints);
                        lat.push(msg.read_at.elapsed());
                        match r {
                            Ok(found) => {
                                matched += 1;
                                for e in found.iter() {
                                    if event_tx.send(SpotEvent::from(e)).is_err() {
                                        return Ok((lat, rejected, matched));
                                    }
                                }
                            }
                            Err(StreamError::NonFinite { .. } | StreamError::TimeWentBack) => {
                                rejected += 1;
                            }
                            Err(e) => return Err(Error::new(e).context("matcher")),
                        }
                    }
                    loop {
                        let rest = matcher.flush();
                        if rest.is_empty() {
                            break;
                        }
                        for e in rest.iter() {
                            if event_tx.send(SpotEvent::from(e)).is_err() {
                                return Ok((lat, rejected, matched));
                            }
                        }
                    }
                    Ok((lat, rejected, matched))
                })
                .expect("spawning the matcher thread");
            let mut cb_err = None;
            for e in event_rx.iter() {
                match (self.callback)(&e) {
                    Ok(true) => events += 1,
                    Ok(false) => {
                        events += 1;
                        stopped = true;
                        break;
                    }
                    Err(err) => {
                        cb_err = Some(err);
                        stopped = true;
                        break;
                    }
                }
            }
            stop.store(true, Ordering::Relaxed);
            drop(event_rx);
            let m = m.join().expect("the matcher thread panicked");
            (m, cb_err)
        });
        let (m, cb_err) = outcome;
        if let Some(e) = cb_err {
            return Err(WatchError::Callback(e));
        }
        let (mut lat, rejected, matched) = m.map_err(pe)?;
        // At the end of the source the reader has ended (or is ending): its error matters. After
        // the callback stopped, a live reader may still wait for a line; it is not joined.
        let read_result = if stopped {
            Ok(())
        } else {
            reader
                .join()
                .unwrap_or_else(|_| Err(Error::new("the reader thread panicked")))
        };
        read_result.map_err(pe)?;
        lat.sort_unstable();
        let pct = |p: f64| {
            if lat.is_empty() {
                Duration::ZERO
            } else {
                lat[((lat.len() - 1) as f64 * p).round() as usize]
            }
        };
        Ok(Summary {
            frames: counters.frames.load(Ordering::Relaxed),
            matched,
            events,
            dropped: counters.dropped.load(Ordering::Relaxed),
            bad_lines: counters.bad_lines.load(Ordering::Relaxed),
            rejected,
            latency_p50: pct(0.5),
            latency_p99: pct(0.99),
        })
    }
}

/// The reader thread's state.
struct Reader {
    source: Source,
    names: Vec<String>,
    kinds: Vec<JointKind>,
    fps: f64,
    tx: Sender<Msg>,
    /// Live sources: a receiver of the frame channel, to drop its oldest frame when full.
    drain: Option<Receiver<Msg>>,
    counters: Arc<Counters>,
    stop: Arc<AtomicBool>,
}

/// The pack's joints by name in a stream header .
fn map_names(
    header: &StreamHeader,
    names: &[String],
    kinds: &[JointKind],
) -> Result<Vec<usize>, Error> {
    names
        .iter()
        .zip(kinds)
        .map(|(name, kind)| {
            let i = header
                .joints
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| {
                    Error::new(format!(
                        "the stream has no joint {name:?}, which the templates use"
                    ))
                })?;
            if header.kinds[i] != *kind {
                return Err(Error::new(format!(
                    "joint {name:?} is {:?} in the stream and {kind:?} in the templates",
                    header.kinds[i]
                )));
            }
            Ok(i)
        })
        .collect()
}

impl Reader {
    fn run(self, header_tx: &Sender<Result<(), Error>>) -> Result<(), Error> {
        let name = self.source.path.display().to_string();
        let mut stream = match open_stream(&self.source.path, &self.source.opts) {
            Ok(s) => s,
            Err(e) => {
                let _ = header_tx.send(Err(Error::new(e)));
                return Ok(());
            }
        };
        let header = stream.header().clone();
        let map = match map_names(&header, &self.names, &self.kinds) {
            Ok(m) => m,
            Err(e) => {
                let _ = header_tx.send(Err(e.context(name)));
                return Ok(());
            }
        };
        let reference = match &self.source.relative_to {
            None => None,
            Some(r) => match header.joints.iter().position(|j| j == r) {
                Some(i) => Some(i),
                None => {
                    let e = Error::new(format!("no joint named {r:?} for --relative-to"));
                    let _ = header_tx.send(Err(e.context(name)));
                    return Ok(());
                }
            },
        };
        // Without a time column, frames are at the stream's rate (the pack's, unless stated).
        let fps = if header.fps_assumed && self.source.opts.fps.is_none() {
            self.fps
        } else {
            header.fps
        };
        let _ = header_tx.send(Ok(()));
        let mut frame = StreamFrame::default();
        let mut index = 0u64;
        let mut last_bad: Option<(usize, usize)> = None;
        while !self.stop.load(Ordering::Relaxed) {
            match stream.next_frame(&mut frame) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e @ FormatError::Syntax { .. }) if self.source.live => {
                    // The CSV reader has consumed the bad line: the next call reads the next.
                    // A position seen twice means the reader cannot move on.
                    let pos = e.position();
                    if pos.is_some() && pos == last_bad {
                        return Err(Error::new(e));
                    }
                    last_bad = pos;
                    let n = self.counters.bad_lines.fetch_add(1, Ordering::Relaxed);
                    if n < 10 {
                        eprintln!("morphmatch: skipped: {e}");
                    }
                    continue;
                }
                Err(e) => return Err(Error::new(e)),
            }
            let read_at = WallClock::now();
            self.counters.frames.fetch_add(1, Ordering::Relaxed);
            let t = frame.time.unwrap_or(index as f64 / fps);
            index += 1;
            let msg = Msg {
                time: Instant::from_micros((t * 1e6).round() as i64),
                joints: map
                    .iter()
                    .zip(&self.kinds)
                    .map(|(&i, kind)| match reference {
                        Some(r) if *kind == JointKind::Linear => {
                            let (p, q) = (frame.joints[i], frame.joints[r]);
                            [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
                        }
                        _ => frame.joints[i],
                    })
                    .collect(),
                read_at,
            };
            if !self.send(msg) {
                break;
            }
        }
        Ok(())
    }

    /// Send a frame; a live source drops the oldest queued frame while the channel is full.
    /// `false`: the matcher is gone.
    fn send(&self, mut msg: Msg) -> bool {
        let Some(drain) = &self.drain else {
            return self.tx.send(msg).is_ok();
        };
        loop {
            match self.tx.try_send(msg) {
                Ok(()) => return true,
                Err(TrySendError::Disconnected(_)) => return false,
                Err(TrySendError::Full(m)) => {
                    msg = m;
                    match drain.try_recv() {
                        Ok(_) => {
                            self.counters.dropped.fetch_add(1, Ordering::Relaxed);
                        }
                        Err(TryRecvError::Empty) => {}
                        Err(TryRecvError::Disconnected) => return false,
                    }
                }
            }
        }
    }
}
