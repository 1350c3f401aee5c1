//! Live spotting: a reader thread, a bounded frame channel, the core's matcher on its own thread,
//! an event channel, and a sink (a callback) — docs/design.md's data flow
//! (`source -> parser -> channel map -> bounded channel -> matcher (core) -> event channel -> sinks`).
//!
//! ```no_run
//! use morphmatch::spotting::pipeline::{Source, WatchConfig, Watcher};
//! let pack = std::fs::read("gestures.mmpk").unwrap();
//! let watch = Watcher::new(pack, WatchConfig::default())
//!     .unwrap()
//!     .on_event(|e| {
//!         println!("{} at {:.2} s (frame {})", e.label, e.decided_s, e.frame);
//!         Ok::<bool, std::io::Error>(true)
//!     });
//! let stop = watch.stop_handle(); // e.g. for a Ctrl-C handler: stop.stop()
//! let summary = watch.run(Source::stdin(Default::default())).unwrap();
//! eprintln!("{}", summary);
//! ```
//!
//! # Sources
//!
//! [`Source::file`] (as fast as the matcher takes it, or [`Source::realtime`] at the file's own
//! frame rate), [`Source::stdin`] and [`Source::serial`] (see [`crate::io::serial`]: resynchronised
//! after garbage, reopened with backoff when the port goes away). Standard input, readers and
//! serial ports are *live*: a line that does not parse is counted ([`Summary::bad_lines`]) and
//! skipped. A file is not: a bad line is an error.
//!
//! # When the matcher falls behind: [`Overflow`]
//!
//! By default ([`Overflow::Lossless`]) the reader of a file, of standard input or of a reader
//! waits for the matcher when the frame channel is full: nothing is lost, and a pipe's writer is
//! held back by the pipe. [`Overflow::DropLate`] ([`WatchConfig::overflow`], `watch --drop-late`)
//! drops the oldest queued frames instead and counts them ([`Summary::dropped`]), for sources
//! that must never block. A serial port always drops late: a port that is not read loses bytes
//! mid-line in its driver's buffer, which costs more than a whole frame dropped.
//!
//! # Memory
//!
//! A run's memory does not grow with the stream: the channels are bounded, the latency is a
//! fixed-size [`LatencyHistogram`], the resampler keeps one frame, the core matcher has fixed
//! storage, and events go to the callback as they are decided (none is kept).
//!
//! Every source is brought to the templates' frame rate (see `Resampler` in the source) and its
//! times are counted from its first frame, as `morphmatch spot` does for a recording, so that
//! `watch --input FILE` and `spot FILE` report the same events.
//!
//! # The push contract of [`Watch::run`]'s callback
//!
//! - It is called once per event ([`WatchEvent`]: the [`SpotEvent`] and the input frame that
//!   released it), in the order the matcher decided them, **on the thread that called `run`**
//!   (the sink thread; the callback need not be `Send`).
//! - `Ok(true)`: go on. `Ok(false)`: stop cleanly; `run` returns the summary so far. `Err(e)`:
//!   abort; `run` returns [`WatchError::Callback`]`(e)`.
//! - A slow callback backs up the event channel; when that is full the matcher thread blocks,
//!   then the frame channel fills. The reader then blocks too ([`Overflow::Lossless`]), so no
//!   frame and no event is lost; with [`Overflow::DropLate`] (and on a serial port) it drops the
//!   oldest queued frames and counts them. Events already decided are never dropped.
//! - [`StopHandle::stop`] (from any thread, e.g. a Ctrl-C handler) ends the run like the end of
//!   the source: the matcher releases the events it holds, they reach the callback, and `run`
//!   returns the summary.
//!
//! Matching is the core's ([`crate::spotting::templates::new_matcher`]); joints are mapped to the pack's by
//! name from the stream's header, frames travel in the pack's joint order.

use std::fmt;
use std::io::{Cursor, Read};
use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant as WallClock};

use crossbeam_channel::{bounded, select, Receiver, Sender, TryRecvError, TrySendError};
use morphmatch_core::error::StreamError;
use morphmatch_core::matcher::{MatcherConfig, Templates};
use morphmatch_core::motion::{Instant, JointKind, Sample};

use crate::error::Error;
use crate::io::formats::csv::CsvReader;
use crate::io::formats::{
    open_stream, FormatError, MotionStream, ReadOptions, StreamFrame, StreamHeader,
};
use crate::io::serial::{SerialConfig, SerialCounters, SerialLines};
use crate::motion::interpolate;
use crate::spotting::setup::{pack_joint_names, parse_pack, MatchSettings, MatcherSettings};
use crate::spotting::templates::{new_matcher, stream_error, SpotEvent, WithThresholds};

/// Any byte stream (a socket, a child's pipe, a test's buffer), read as a live source.
#[derive(Clone)]
pub struct LiveReader(Arc<Mutex<Option<Box<dyn Read + Send>>>>);

impl fmt::Debug for LiveReader {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("LiveReader(..)")
    }
}

/// Where the frames come from.
#[derive(Debug, Clone)]
pub enum Input {
    /// A file: as fast as the matcher takes it, or at its own frame rate (`realtime`).
    File {
        /// The file.
        path: PathBuf,
        /// Replay at the file's frame rate instead of as fast as possible.
        realtime: bool,
    },
    /// Standard input, read a line at a time as lines arrive.
    Stdin,
    /// A serial port: lines, resynchronised after garbage, reconnected when it goes away.
    Serial(SerialConfig),
    /// Delimited text from any reader, live like standard input (taken by the first run).
    Reader(LiveReader),
}

/// Where frames come from, and how to read them.
#[derive(Debug, Clone)]
pub struct Source {
    /// The input.
    pub input: Input,
    /// How to read it.
    pub opts: ReadOptions,
    /// Make every linear joint's position relative to this joint's, frame by frame, as
    /// `Clip::relative_to` does for files (Kinect streams against packs built that way).
    pub relative_to: Option<String>,
}

impl Source {
    /// A file, read as fast as the matcher takes it; nothing is dropped.
    pub fn file(path: impl Into<PathBuf>, opts: ReadOptions) -> Self {
        Source {
            input: Input::File {
                path: path.into(),
                realtime: false,
            },
            opts,
            relative_to: None,
        }
    }

    /// Standard input, live: lines are read as they arrive.
    pub fn stdin(opts: ReadOptions) -> Self {
        Source {
            input: Input::Stdin,
            opts,
            relative_to: None,
        }
    }

    /// A serial port at `baud`, live; the other settings are [`SerialConfig::new`]'s.
    pub fn serial(path: impl Into<PathBuf>, baud: u32, opts: ReadOptions) -> Self {
        Source::serial_with(SerialConfig::new(path, baud), opts)
    }

    /// A serial port with every setting given.
    pub fn serial_with(cfg: SerialConfig, opts: ReadOptions) -> Self {
        Source {
            input: Input::Serial(cfg),
            opts,
            relative_to: None,
        }
    }

    /// Delimited text (the CSV forms of standard input) from any reader, live: a socket, a
    /// child process's output. Only the first run of a clone of this source gets the reader.
    pub fn reader(reader: impl Read + Send + 'static, opts: ReadOptions) -> Self {
        Source {
            input: Input::Reader(LiveReader(Arc::new(Mutex::new(Some(Box::new(reader)))))),
            opts,
            relative_to: None,
        }
    }

    /// `-` is [`Source::stdin`], anything else [`Source::file`].
    pub fn from_arg(path: &Path, opts: ReadOptions) -> Self {
        if path == Path::new("-") {
            Source::stdin(opts)
        } else {
            Source::file(path, opts)
        }
    }

    /// This source with positions made relative to joint `name` (see [`Source::relative_to`]).
    pub fn with_relative_to(mut self, name: Option<String>) -> Self {
        self.relative_to = name;
        self
    }

    /// A file source replayed at its own frame rate (no effect on live sources).
    pub fn realtime(mut self, on: bool) -> Self {
        if let Input::File { realtime, .. } = &mut self.input {
            *realtime = on;
        }
        self
    }

    /// Live sources (stdin, readers, serial) skip bad lines; files stop at a bad line.
    pub fn is_live(&self) -> bool {
        !matches!(self.input, Input::File { .. })
    }

    /// What the reader does when the matcher falls behind, given the configured policy: a serial
    /// port always drops late (see [`Overflow`]), any other source follows `configured`.
    pub fn overflow(&self, configured: Overflow) -> Overflow {
        match self.input {
            Input::Serial(_) => Overflow::DropLate,
            _ => configured,
        }
    }

    /// The input's name for messages.
    pub fn name(&self) -> String {
        match &self.input {
            Input::File { path, .. } => path.display().to_string(),
            Input::Stdin => "<stdin>".into(),
            Input::Serial(c) => c.path.display().to_string(),
            Input::Reader(_) => "<reader>".into(),
        }
    }
}

/// What the reader does when the frame channel is full (the matcher is behind).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Overflow {
    /// Wait for the matcher: no frame is lost; a pipe's writer is held back by the pipe.
    #[default]
    Lossless,
    /// Drop the oldest queued frames and count them ([`Summary::dropped`]): the reader never
    /// blocks. A serial port always runs this way.
    DropLate,
}

impl fmt::Display for Overflow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Overflow::Lossless => "lossless",
            Overflow::DropLate => "drop-late",
        })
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
    /// What the reader does when the frame channel is full (a serial port always drops late).
    pub overflow: Overflow,
}

impl Default for WatchConfig {
    fn default() -> Self {
        WatchConfig {
            matcher: MatcherConfig::default(),
            threshold_scale: 1.0,
            frame_capacity: 256,
            event_capacity: 256,
            overflow: Overflow::Lossless,
        }
    }
}

/// What a run counted.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Summary {
    /// Frames read from the source.
    pub frames: u64,
    /// Frames the matcher took (after resampling to the templates' rate).
    pub matched: u64,
    /// Events delivered to the callback.
    pub events: u64,
    /// Frames dropped because the frame channel was full ([`Overflow::DropLate`] only).
    pub dropped: u64,
    /// What the reader did when the matcher fell behind.
    pub policy: Overflow,
    /// Lines that did not parse or were garbage, skipped (live sources only).
    pub bad_lines: u64,
    /// Times a serial port was reopened after it went away.
    pub reconnects: u64,
    /// Frames the matcher rejected (non-finite samples, time going back).
    pub rejected: u64,
    /// Median time from a frame read to its matcher result (within a bucket of
    /// [`LatencyHistogram`], about 2.3%).
    pub latency_p50: Duration,
    /// 99th percentile of the same.
    pub latency_p99: Duration,
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} frames, {} events, {} dropped frames (policy: {}), {} bad lines, {} reconnects, \
             {} rejected frames, latency p50 {:.3} ms p99 {:.3} ms",
            self.frames,
            self.events,
            self.dropped,
            self.policy,
            self.bad_lines,
            self.reconnects,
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

/// An event as the pipeline delivers it: the matcher's event and the input frame that released
/// it. Dereferences to the [`SpotEvent`].
#[derive(Debug, Clone, PartialEq)]
pub struct WatchEvent {
    /// The event (times in seconds from the stream's first frame).
    pub event: SpotEvent,
    /// Index (from 0, counting every frame read, dropped ones too) of the input frame whose
    /// arrival released the event: its latency is measured from that frame's arrival.
    pub frame: u64,
}

impl Deref for WatchEvent {
    type Target = SpotEvent;
    fn deref(&self) -> &SpotEvent {
        &self.event
    }
}

impl WatchEvent {
    /// The event as one JSON object: [`SpotEvent::to_json`]'s fields and `frame`.
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = self.event.to_json();
        v["frame"] = self.frame.into();
        v
    }
}

/// Stops a running [`Watch`] from another thread (a Ctrl-C handler, a timer): the matcher stops
/// taking frames, releases the events it holds, and [`Watch::run`] returns the summary.
#[derive(Debug, Clone)]
pub struct StopHandle {
    flag: Arc<AtomicBool>,
    wake: Arc<Mutex<Option<Sender<()>>>>,
}

impl StopHandle {
    fn new() -> (Self, Receiver<()>) {
        let (tx, rx) = bounded(1);
        (
            StopHandle {
                flag: Arc::new(AtomicBool::new(false)),
                wake: Arc::new(Mutex::new(Some(tx))),
            },
            rx,
        )
    }

    /// Ask the watch to stop (idempotent; safe from a signal-handler thread).
    pub fn stop(&self) {
        self.flag.store(true, Ordering::SeqCst);
        // Dropping the only sender wakes every receiver at once.
        if let Ok(mut w) = self.wake.lock() {
            w.take();
        }
    }

    /// Whether a stop was asked for.
    pub fn is_stopped(&self) -> bool {
        self.flag.load(Ordering::SeqCst)
    }
}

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
        parse_pack(&pack, Path::new("pack"))?;
        Ok(Watcher { pack, cfg })
    }

    /// A watcher with the settings `morphmatch watch` uses when given no flag: the EMD metric,
    /// the pack's thresholds and the matcher settings the pack records (a version 1 pack: hop 2,
    /// scales 0.8, 1 and 1.25, competition with a 0.3 s hold; docs/design.md, "Streaming, in the
    /// core").
    ///
    /// # Errors
    /// The pack does not parse.
    pub fn with_defaults(pack: Vec<u8>) -> Result<Self, Error> {
        let (fps, recorded) = {
            let parsed = parse_pack(&pack, Path::new("pack"))?;
            (f64::from(parsed.fps()), parsed.settings())
        };
        let m = MatchSettings {
            matcher: MatcherSettings::from_pack(&recorded, fps),
            ..MatchSettings::default()
        };
        let cfg = WatchConfig {
            matcher: m.config(fps)?,
            threshold_scale: m.threshold_scale,
            ..WatchConfig::default()
        };
        Watcher::new(pack, cfg)
    }

    /// The settings.
    pub fn config(&self) -> WatchConfig {
        self.cfg
    }

    /// The pack's frame rate.
    pub fn fps(&self) -> f64 {
        parse_pack(&self.pack, Path::new("pack")).map_or(0.0, |p| f64::from(p.fps()))
    }

    /// Attach the callback (see the module's push contract).
    pub fn on_event<F, E>(self, callback: F) -> Watch<F>
    where
        F: FnMut(&WatchEvent) -> Result<bool, E>,
    {
        let (stop, stop_rx) = StopHandle::new();
        Watch {
            watcher: self,
            callback,
            stop,
            stop_rx,
        }
    }
}

/// A watcher with its callback.
#[derive(Debug)]
pub struct Watch<F> {
    watcher: Watcher,
    callback: F,
    stop: StopHandle,
    stop_rx: Receiver<()>,
}

/// A frame on its way to the matcher, in the pack's joint order and at its rate.
struct Msg {
    time: Instant,
    joints: Vec<Sample>,
    read_at: WallClock,
    frame: u64,
}

/// Counters the reader shares.
#[derive(Default)]
struct Counters {
    frames: AtomicU64,
    dropped: AtomicU64,
    bad_lines: AtomicU64,
    rejected: AtomicU64,
    serial: Arc<SerialCounters>,
}

impl<F, E> Watch<F>
where
    F: FnMut(&WatchEvent) -> Result<bool, E>,
{
    /// A handle that stops this watch from another thread (e.g. on Ctrl-C).
    pub fn stop_handle(&self) -> StopHandle {
        self.stop.clone()
    }

    /// Run until the source ends, the callback stops, a [`StopHandle::stop`], or an error;
    /// returns what was counted.
    ///
    /// The reader runs on a thread of its own, not joined after a stop: a reader blocked on
    /// standard input ends at its next line or end of input (a serial reader within
    /// [`SerialConfig::poll`]).
    ///
    /// # Errors
    /// [`WatchError::Callback`] with the callback's error; [`WatchError::Pipeline`] for a source
    /// that does not open, a bad line in a file, a stream lacking the pack's joints, or a core
    /// error other than a rejected frame.
    pub fn run(mut self, source: Source) -> Result<Summary, WatchError<E>> {
        let pe = WatchError::Pipeline;
        let pack = parse_pack(&self.watcher.pack, Path::new("pack")).map_err(pe)?;
        let names = pack_joint_names(&pack);
        let cfg = self.watcher.cfg;
        let set = WithThresholds::scaled(&pack, cfg.threshold_scale);
        let mut matcher = new_matcher(&set, cfg.matcher)
            .map_err(|e| WatchError::Pipeline(Error::new(e).context("templates")))?;

        let (frame_tx, frame_rx) = bounded::<Msg>(cfg.frame_capacity.max(1));
        let (event_tx, event_rx) = bounded::<WatchEvent>(cfg.event_capacity.max(1));
        let (header_tx, header_rx) = bounded::<Result<(), Error>>(1);
        let counters = Arc::new(Counters::default());
        let policy = source.overflow(cfg.overflow);
        let reader = Reader {
            source,
            names,
            kinds: (0..pack.joints()).map(|j| pack.kind(j)).collect(),
            fps: f64::from(pack.fps()),
            tx: frame_tx,
            drain: (policy == Overflow::DropLate).then(|| frame_rx.clone()),
            counters: Arc::clone(&counters),
            stop: Arc::clone(&self.stop.flag),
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
        let stop = self.stop.clone();
        let stop_rx = self.stop_rx.clone();
        let outcome = std::thread::scope(|s| {
            let m = std::thread::Builder::new()
                .name("morphmatch-matcher".into())
                .stack_size(16 << 20)
                .spawn_scoped(s, move || {
                    let mut lat = LatencyHistogram::new();
                    let mut rejected = 0u64;
                    let mut matched = 0u64;
                    let mut last = 0u64;
                    loop {
                        let msg = select! {
                            recv(frame_rx) -> m => match m {
                                Ok(m) => m,
                                Err(_) => break,
                            },
                            recv(stop_rx) -> _ => break,
                        };
                        last = msg.frame;
                        let r = matcher.feed(msg.time, &msg.joints);
                        lat.record(msg.read_at.elapsed());
                        match r {
                            Ok(found) => {
                                matched += 1;
                                for e in found.iter() {
                                    let e = WatchEvent {
                                        event: SpotEvent::from(e),
                                        frame: msg.frame,
                                    };
                                    if event_tx.send(e).is_err() {
                                        return Ok((lat, rejected, matched));
                                    }
                                }
                            }
                            Err(StreamError::NonFinite { .. } | StreamError::TimeWentBack) => {
                                rejected += 1;
                            }
                            Err(e) => return Err(stream_error(e, &cfg.matcher).context("matcher")),
                        }
                    }
                    // At the end of the stream or on a stop, held events are released.
                    loop {
                        let rest = matcher.flush();
                        if rest.is_empty() {
                            break;
                        }
                        for e in rest.iter() {
                            let e = WatchEvent {
                                event: SpotEvent::from(e),
                                frame: last,
                            };
                            if event_tx.send(e).is_err() {
                                return Ok((lat, rejected, matched));
                            }
                        }
                    }
                    Ok((lat, rejected, matched))
                })
                .expect("spawning the matcher thread");
            let mut cb_err = None;
            let mut early = false;
            for e in event_rx.iter() {
                match (self.callback)(&e) {
                    Ok(true) => events += 1,
                    Ok(false) => {
                        events += 1;
                        early = true;
                        break;
                    }
                    Err(err) => {
                        cb_err = Some(err);
                        early = true;
                        break;
                    }
                }
            }
            // Stopped (callback or handle) before the source ended: the reader may still block.
            stopped = early || stop.is_stopped();
            stop.stop();
            drop(event_rx);
            let m = m.join().expect("the matcher thread panicked");
            (m, cb_err)
        });
        let (m, cb_err) = outcome;
        if let Some(e) = cb_err {
            return Err(WatchError::Callback(e));
        }
        let (lat, rejected, matched) = m.map_err(pe)?;
        // At the end of the source the reader has ended (or is ending): its error matters. After
        // a stop, a live reader may still wait for a line; it is not joined.
        if !stopped || reader.is_finished() {
            reader
                .join()
                .unwrap_or_else(|_| Err(Error::new("the reader thread panicked")))
                .map_err(pe)?;
        }
        let serial = &counters.serial;
        Ok(Summary {
            frames: counters.frames.load(Ordering::Relaxed),
            matched,
            events,
            dropped: counters.dropped.load(Ordering::Relaxed),
            policy,
            bad_lines: counters.bad_lines.load(Ordering::Relaxed)
                + serial.bad_lines.load(Ordering::Relaxed),
            reconnects: serial.reconnects.load(Ordering::Relaxed),
            rejected: rejected + counters.rejected.load(Ordering::Relaxed),
            latency_p50: lat.percentile(0.5),
            latency_p99: lat.percentile(0.99),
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
    /// [`Overflow::DropLate`]: a receiver of the frame channel, to drop its oldest frame when full.
    drain: Option<Receiver<Msg>>,
    counters: Arc<Counters>,
    stop: Arc<AtomicBool>,
}

/// The pack's joints by name in a stream header.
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

/// Frames at a stream's own times in, frames at the templates' rate out (docs/design.md: template
/// durations are counted in frames, so the matcher must see the pack's rate, as `spot`'s
/// resampling gives it).
///
/// - A stream without a time column whose rate is within 0.1% of the pack's passes through,
///   frame `k` at `k / fps` (as `spot` does: it resamples such a clip onto the same frames).
/// - Otherwise output frame `k` at `k / fps` seconds after the first frame is interpolated
///   between the two input frames around it (angles along the shorter arc, as
///   `Clip::resample`), or taken as is when an input frame is within 1% of a period of it.
///   `spot` resamples by frame index over the whole clip instead, so the two agree exactly when
///   the clip spans a whole number of output periods, and to interpolation otherwise.
/// - Times are relative to the first frame (as `spot` reports them). On a live source a time
///   that goes back is a restarted clock (a board reset): the stream goes on one period later.
struct Resampler {
    out_fps: f64,
    kinds: Vec<JointKind>,
    live: bool,
    /// The input's nominal rate, for streams without a time column.
    in_fps: f64,
    pass: Option<bool>,
    first: Option<f64>,
    offset: f64,
    prev: Option<(f64, Vec<Sample>)>,
    period_in: f64,
    next: u64,
}

impl Resampler {
    fn new(out_fps: f64, in_fps: f64, kinds: Vec<JointKind>, live: bool) -> Self {
        Resampler {
            out_fps,
            kinds,
            live,
            in_fps,
            pass: None,
            first: None,
            offset: 0.0,
            prev: None,
            period_in: 1.0 / in_fps,
            next: 0,
        }
    }

    /// The stream time of input frame `index` (seconds from the first frame); `None`: a time
    /// that went back in a file (the frame is rejected).
    fn time(&mut self, index: u64, file_time: Option<f64>) -> Option<f64> {
        let Some(ft) = file_time else {
            return Some(index as f64 / self.in_fps);
        };
        let first = *self.first.get_or_insert(ft);
        let mut t = ft - first + self.offset;
        if let Some((pt, _)) = &self.prev {
            let pt = *pt;
            if t <= pt {
                if !self.live {
                    return None;
                }
                self.offset += pt + self.period_in - t;
                t = pt + self.period_in;
            } else {
                self.period_in = t - pt;
            }
        }
        Some(t)
    }

    /// Feed input frame `index`; `emit(time, joints)` receives each output frame it completes
    /// and returns `false` to stop. `false`: stopped, or (`None` inside) a rejected frame.
    fn push(
        &mut self,
        index: u64,
        file_time: Option<f64>,
        joints: Vec<Sample>,
        mut emit: impl FnMut(f64, Vec<Sample>) -> bool,
    ) -> Result<bool, ()> {
        let pass = *self.pass.get_or_insert(
            file_time.is_none() && (self.in_fps - self.out_fps).abs() <= 1e-3 * self.out_fps,
        );
        if pass {
            let t = self.next as f64 / self.out_fps;
            self.next += 1;
            return Ok(emit(t, joints));
        }
        let Some(t) = self.time(index, file_time) else {
            return Err(());
        };
        let snap = 0.01 / self.out_fps;
        loop {
            let tau = self.next as f64 / self.out_fps;
            if tau > t + snap {
                break;
            }
            let frame = match &self.prev {
                Some((pt, pj)) if t - tau > snap && tau > *pt => {
                    let f = ((tau - pt) / (t - pt)) as f32;
                    pj.iter()
                        .zip(&joints)
                        .zip(&self.kinds)
                        .map(|((a, b), &kind)| interpolate(a, b, kind, f))
                        .collect()
                }
                _ => joints.clone(),
            };
            self.next += 1;
            if !emit(tau, frame) {
                return Ok(false);
            }
        }
        self.prev = Some((t, joints));
        Ok(true)
    }
}

/// The lines of a serial port up to a header line that names the templates' joints (a board
/// may print anything before it); `None`: stopped first.
fn serial_stream(
    cfg: &SerialConfig,
    opts: &ReadOptions,
    names: &[String],
    kinds: &[JointKind],
    counters: &Counters,
    stop: &Arc<AtomicBool>,
) -> Result<Option<Box<dyn MotionStream>>, Error> {
    let name = cfg.path.display().to_string();
    let port = crate::io::serial::open(cfg).map_err(|e| Error::new(e).context(name.clone()))?;
    let mut lines = SerialLines::new(
        cfg.clone(),
        port,
        Arc::clone(&counters.serial),
        Arc::clone(stop),
    );
    if opts.columns.is_some() || opts.layout == crate::io::formats::Layout::Kinect20 {
        // The columns are known: the first clean line is data (or a header, skipped).
        return match CsvReader::new(lines, &name, opts) {
            Ok(r) => Ok(Some(Box::new(r))),
            Err(_) if stop.load(Ordering::Relaxed) => Ok(None),
            Err(e) => Err(Error::new(e)),
        };
    }
    let mut skipped = 0u64;
    loop {
        let Some(line) = lines.next_line()? else {
            return Ok(None);
        };
        let header = CsvReader::new(Cursor::new(line.as_bytes()), &name, opts)
            .ok()
            .filter(|r| map_names(r.header(), names, kinds).is_ok());
        if header.is_some() {
            lines.skip_repeats_of(&line);
            let rest = Cursor::new(format!("{line}\n").into_bytes()).chain(lines);
            return Ok(Some(Box::new(
                CsvReader::new(rest, &name, opts).map_err(Error::new)?,
            )));
        }
        counters.bad_lines.fetch_add(1, Ordering::Relaxed);
        skipped += 1;
        if skipped <= 3 {
            eprintln!(
                "morphmatch: {name}: skipped a line before the header (a header names the \
                 templates' joints, e.g. time,{}.rx,...; or give --columns)",
                names.first().map_or("joint", String::as_str)
            );
        }
    }
}

impl Reader {
    fn open(&self) -> Result<Option<Box<dyn MotionStream>>, Error> {
        match &self.source.input {
            Input::File { path, .. } => Ok(Some(open_stream(path, &self.source.opts)?)),
            Input::Stdin => Ok(Some(open_stream(Path::new("-"), &self.source.opts)?)),
            Input::Reader(r) => {
                let taken = r.0.lock().ok().and_then(|mut g| g.take());
                let reader = taken.ok_or_else(|| Error::new("the reader was taken by a run"))?;
                let buffered = std::io::BufReader::with_capacity(1 << 16, reader);
                Ok(Some(Box::new(CsvReader::new(
                    buffered,
                    "<reader>",
                    &self.source.opts,
                )?)))
            }
            Input::Serial(cfg) => serial_stream(
                cfg,
                &self.source.opts,
                &self.names,
                &self.kinds,
                &self.counters,
                &self.stop,
            ),
        }
    }

    fn run(self, header_tx: &Sender<Result<(), Error>>) -> Result<(), Error> {
        let name = self.source.name();
        let live = self.source.is_live();
        let mut stream = match self.open() {
            Ok(Some(s)) => s,
            Ok(None) => {
                // Stopped before the stream began: an empty run.
                let _ = header_tx.send(Ok(()));
                return Ok(());
            }
            Err(e) => {
                let _ = header_tx.send(Err(e));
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
        let in_fps = if header.fps_assumed && self.source.opts.fps.is_none() {
            self.fps
        } else {
            header.fps
        };
        let realtime = matches!(self.source.input, Input::File { realtime: true, .. });
        let mut resampler = Resampler::new(self.fps, in_fps, self.kinds.clone(), live);
        let _ = header_tx.send(Ok(()));
        let mut frame = StreamFrame::default();
        let mut index = 0u64;
        let mut last_bad: Option<(usize, usize)> = None;
        let mut started: Option<(WallClock, f64)> = None;
        while !self.stop.load(Ordering::Relaxed) {
            match stream.next_frame(&mut frame) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e @ FormatError::Syntax { .. }) if live => {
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
            if realtime {
                // Replay at the file's own rate: frame at t seconds is sent t after the first.
                let t = frame.time.unwrap_or(index as f64 / in_fps);
                let (t0, f0) = *started.get_or_insert((WallClock::now(), t));
                let due = t0 + Duration::from_secs_f64((t - f0).max(0.0));
                let now = WallClock::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
            }
            let read_at = WallClock::now();
            self.counters.frames.fetch_add(1, Ordering::Relaxed);
            let joints: Vec<Sample> = map
                .iter()
                .zip(&self.kinds)
                .map(|(&i, kind)| match reference {
                    Some(r) if *kind == JointKind::Linear => {
                        let (p, q) = (frame.joints[i], frame.joints[r]);
                        [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
                    }
                    _ => frame.joints[i],
                })
                .collect();
            let this = index;
            index += 1;
            let sent = resampler.push(this, frame.time, joints, |t, joints| {
                self.send(Msg {
                    time: Instant::from_micros((t * 1e6).round() as i64),
                    joints,
                    read_at,
                    frame: this,
                })
            });
            match sent {
                Ok(true) => {}
                Ok(false) => break,
                Err(()) => {
                    self.counters.rejected.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
        Ok(())
    }

    /// Send a frame: wait while the channel is full, or ([`Overflow::DropLate`]) drop the oldest
    /// queued frame.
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

/// Buckets a decade of [`LatencyHistogram`]: each spans a factor 10^(1/50), about 4.7%.
const BUCKETS_PER_DECADE: usize = 50;
/// Decades from [`LatencyHistogram::LOW`] to [`LatencyHistogram::HIGH`].
const DECADES: usize = 7;
/// Buckets between the low and the high end.
const BUCKETS: usize = BUCKETS_PER_DECADE * DECADES;

/// Per-frame latencies in fixed memory: counts in log-spaced buckets from 1 µs to 10 s (one
/// below, one above), with the exact least and greatest value seen, so that a stream of any
/// length costs the same few kilobytes.
///
/// A percentile is the nearest-rank sample (`round((n - 1) p)`, from 0) located to its bucket,
/// reported at the bucket's geometric middle and kept within the least and greatest value: it
/// is within half a bucket (about 2.3%) of the exact sample inside the range, and exact for one
/// sample.
#[derive(Debug, Clone)]
pub struct LatencyHistogram {
    counts: [u64; BUCKETS + 2],
    n: u64,
    min: Duration,
    max: Duration,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        LatencyHistogram::new()
    }
}

impl LatencyHistogram {
    /// The low end of the log-spaced buckets (shorter latencies share one bucket).
    pub const LOW: Duration = Duration::from_micros(1);
    /// The high end (longer latencies share one bucket).
    pub const HIGH: Duration = Duration::from_secs(10);

    /// An empty histogram.
    pub fn new() -> Self {
        LatencyHistogram {
            counts: [0; BUCKETS + 2],
            n: 0,
            min: Duration::MAX,
            max: Duration::ZERO,
        }
    }

    /// The bucket of `d`: 0 below [`Self::LOW`], `BUCKETS + 1` at or above [`Self::HIGH`].
    fn bucket(d: Duration) -> usize {
        if d < Self::LOW {
            return 0;
        }
        if d >= Self::HIGH {
            return BUCKETS + 1;
        }
        let decades = (d.as_secs_f64() / Self::LOW.as_secs_f64()).log10();
        1 + ((decades * BUCKETS_PER_DECADE as f64) as usize).min(BUCKETS - 1)
    }

    /// The geometric middle of bucket `b` (1 to `BUCKETS`).
    fn middle(b: usize) -> Duration {
        let exp = (b as f64 - 0.5) / BUCKETS_PER_DECADE as f64;
        Duration::from_secs_f64(Self::LOW.as_secs_f64() * 10f64.powf(exp))
    }

    /// Count one latency.
    pub fn record(&mut self, d: Duration) {
        self.counts[Self::bucket(d)] += 1;
        self.n += 1;
        self.min = self.min.min(d);
        self.max = self.max.max(d);
    }

    /// Latencies counted.
    pub fn len(&self) -> u64 {
        self.n
    }

    /// Whether none is counted.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The `p` quantile (`p` in [0, 1]), zero when empty.
    pub fn percentile(&self, p: f64) -> Duration {
        if self.n == 0 {
            return Duration::ZERO;
        }
        let rank = ((self.n - 1) as f64 * p.clamp(0.0, 1.0)).round() as u64;
        let mut seen = 0u64;
        for (b, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen > rank {
                let v = match b {
                    0 => self.min,
                    b if b == BUCKETS + 1 => self.max,
                    b => Self::middle(b),
                };
                return v.clamp(self.min, self.max);
            }
        }
        self.max
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latency_histogram_percentiles_are_within_a_bucket() {
        let mut h = LatencyHistogram::new();
        assert_eq!(h.percentile(0.5), Duration::ZERO);
        // 1 to 1000 µs: the nearest-rank p50 is 501 µs, p99 990 µs.
        for us in 1..=1000u64 {
            h.record(Duration::from_micros(us));
        }
        assert_eq!(h.len(), 1000);
        for (p, exact) in [(0.5, 501.0), (0.99, 990.0), (0.0, 1.0), (1.0, 1000.0)] {
            let got = h.percentile(p).as_secs_f64() * 1e6;
            assert!(
                (got - exact).abs() <= 0.024 * exact,
                "p{p}: {got} µs against {exact}"
            );
        }
        // Spread over decades: 10 µs ... 1 s.
        let mut h = LatencyHistogram::new();
        let mut all = Vec::new();
        for k in 0..5000u32 {
            let d = Duration::from_secs_f64(1e-5 * 10f64.powf(f64::from(k) / 1000.0));
            h.record(d);
            all.push(d);
        }
        all.sort_unstable();
        for p in [0.5, 0.9, 0.99] {
            let exact = all[((all.len() - 1) as f64 * p).round() as usize].as_secs_f64();
            let got = h.percentile(p).as_secs_f64();
            assert!(
                (got / exact - 1.0).abs() <= 0.024,
                "p{p}: {got} against {exact}"
            );
        }
    }

    #[test]
    fn latency_histogram_ends_and_one_sample() {
        let mut h = LatencyHistogram::new();
        h.record(Duration::from_micros(123));
        assert_eq!(h.percentile(0.5), Duration::from_micros(123));
        assert_eq!(h.percentile(0.99), Duration::from_micros(123));
        let mut h = LatencyHistogram::new();
        h.record(Duration::from_nanos(200));
        h.record(Duration::from_secs(30));
        assert_eq!(h.percentile(0.0), Duration::from_nanos(200));
        assert_eq!(h.percentile(1.0), Duration::from_secs(30));
        assert_eq!(
            std::mem::size_of::<LatencyHistogram>(),
            (BUCKETS + 2) * 8 + 40
        );
    }

    fn run(r: &mut Resampler, frames: &[(Option<f64>, f32)]) -> Vec<(f64, f32)> {
        let mut out = Vec::new();
        for (i, (t, v)) in frames.iter().enumerate() {
            let _ = r.push(i as u64, *t, vec![[*v; 3]], |t, j| {
                out.push((t, j[0][0]));
                true
            });
        }
        out
    }

    #[test]
    fn same_rate_passes_through() {
        let mut r = Resampler::new(120.0, 120.0048, vec![JointKind::Linear], false);
        let out = run(&mut r, &[(None, 1.0), (None, 2.0), (None, 3.0)]);
        assert_eq!(
            out,
            vec![(0.0, 1.0), (1.0 / 120.0, 2.0), (2.0 / 120.0, 3.0)]
        );
    }

    #[test]
    fn downsampling_takes_every_other_frame() {
        let mut r = Resampler::new(60.0, 120.0, vec![JointKind::Linear], false);
        let f: Vec<_> = (0..5).map(|i| (None, i as f32)).collect();
        let out = run(&mut r, &f);
        assert_eq!(
            out.iter().map(|o| o.1).collect::<Vec<_>>(),
            vec![0.0, 2.0, 4.0]
        );
    }

    #[test]
    fn upsampling_interpolates_angles_on_the_short_arc() {
        let mut r = Resampler::new(20.0, 10.0, vec![JointKind::Angle], false);
        let out = run(&mut r, &[(None, 170.0), (None, -170.0)]);
        assert_eq!(out.len(), 3);
        assert!((out[1].1 - 180.0).abs() < 1e-3, "{out:?}");
        assert!((out[1].0 - 0.05).abs() < 1e-12);
    }

    #[test]
    fn times_are_relative_to_the_first_frame_and_a_live_restart_goes_on() {
        let mut r = Resampler::new(10.0, 10.0, vec![JointKind::Linear], true);
        let out = run(
            &mut r,
            &[
                (Some(100.0), 0.0),
                (Some(100.1), 1.0),
                (Some(0.0), 2.0),
                (Some(0.1), 3.0),
            ],
        );
        let t: Vec<f64> = out.iter().map(|o| (o.0 * 10.0).round()).collect();
        assert_eq!(t, vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(
            out.iter().map(|o| o.1).collect::<Vec<_>>(),
            vec![0.0, 1.0, 2.0, 3.0]
        );
        let mut file = Resampler::new(10.0, 10.0, vec![JointKind::Linear], false);
        assert!(file.push(0, Some(5.0), vec![[0.0; 3]], |_, _| true).is_ok());
        assert!(file
            .push(1, Some(4.0), vec![[0.0; 3]], |_, _| true)
            .is_err());
    }
}
