//! Lines from a serial port, resynchronised after garbage and reconnected when the port goes
//! away: the framing layer of `morphmatch watch --serial` ([`crate::spotting::pipeline::Source::serial`]).
//!
//! [`SerialLines`] is a [`BufRead`] that yields only *clean* lines: complete (ended by `\n`),
//! valid UTF-8, without control characters other than tab and `\r`, and at most
//! [`SerialConfig::max_line`] bytes. Everything else (a partial line cut by a disconnect, binary
//! noise, a board's boot banner in another encoding, a line that never ends) is counted as a bad
//! line and skipped up to the next `\n`, so the CSV reader behind it always starts on a line
//! boundary. Lines that are clean but do not parse (the wrong field count, a word where a number
//! should be) are the CSV reader's to reject; the pipeline counts those as bad lines too.
//!
//! When a read fails (an unplugged USB adapter: the descriptor hangs up) or the port reports end
//! of input, the port is closed and reopened with exponential backoff
//! ([`SerialConfig::backoff_min`] doubling to [`SerialConfig::backoff_max`]); each successful
//! reopen is counted as a reconnect. A header line seen again after a reconnect (a board that
//! resets when the port opens prints its header again) is skipped silently. Reads time out every
//! [`SerialConfig::poll`] so that a stop request is noticed; a stop ends the lines (end of input).
//!
//! Not handled here: flow control, and writing to the board.

use std::io::{self, BufRead, Read};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How to open and read a serial port.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SerialConfig {
    /// The device, e.g. `/dev/ttyUSB0` or `/dev/ttyACM0`.
    pub path: PathBuf,
    /// Bits per second (ignored by pseudo-terminals and USB CDC devices).
    pub baud: u32,
    /// Longest clean line in bytes; longer ones are bad lines.
    pub max_line: usize,
    /// First wait before reopening a port that went away.
    pub backoff_min: Duration,
    /// Longest wait between two reopening attempts.
    pub backoff_max: Duration,
    /// How long one read waits before the stop flag is checked again.
    pub poll: Duration,
}

impl SerialConfig {
    /// `path` at `baud`, lines up to 64 KiB, backoff 50 ms doubling to 2 s, reads polled every
    /// 50 ms.
    pub fn new(path: impl Into<PathBuf>, baud: u32) -> Self {
        SerialConfig {
            path: path.into(),
            baud,
            max_line: 1 << 16,
            backoff_min: Duration::from_millis(50),
            backoff_max: Duration::from_secs(2),
            poll: Duration::from_millis(50),
        }
    }
}

/// What the serial layer counts, shared with the pipeline.
#[derive(Debug, Default)]
pub struct SerialCounters {
    /// Lines skipped by the framing (not the CSV reader's).
    pub bad_lines: AtomicU64,
    /// Successful reopenings after the port went away.
    pub reconnects: AtomicU64,
}

/// Open the port.
///
/// # Errors
/// The serialport crate's error (no such device, permission, busy).
pub fn open(cfg: &SerialConfig) -> Result<Box<dyn serialport::SerialPort>, serialport::Error> {
    serialport::new(cfg.path.to_string_lossy(), cfg.baud)
        .timeout(cfg.poll)
        .open()
}

/// Clean lines from a serial port (see the module's documentation).
pub struct SerialLines {
    cfg: SerialConfig,
    port: Option<Box<dyn serialport::SerialPort>>,
    /// Bytes read and not yet framed.
    raw: Vec<u8>,
    /// Where in `raw` the search for `\n` resumes.
    scanned: usize,
    /// Inside an over-long line: skip to the next `\n`.
    discarding: bool,
    /// The current clean line (with its `\n`) and how much of it was consumed.
    line: Vec<u8>,
    pos: usize,
    /// A header line to skip when it comes again (after a board reset).
    skip: Option<String>,
    counters: Arc<SerialCounters>,
    stop: Arc<AtomicBool>,
    ended: bool,
}

impl std::fmt::Debug for SerialLines {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SerialLines")
            .field("path", &self.cfg.path)
            .field("connected", &self.port.is_some())
            .finish_non_exhaustive()
    }
}

impl SerialLines {
    /// Lines from an opened `port`; `stop` ends them at the next poll.
    pub fn new(
        cfg: SerialConfig,
        port: Box<dyn serialport::SerialPort>,
        counters: Arc<SerialCounters>,
        stop: Arc<AtomicBool>,
    ) -> Self {
        SerialLines {
            cfg,
            port: Some(port),
            raw: Vec::new(),
            scanned: 0,
            discarding: false,
            line: Vec::new(),
            pos: 0,
            skip: None,
            counters,
            stop,
            ended: false,
        }
    }

    /// Skip this line (compared trimmed) whenever it comes again.
    pub fn skip_repeats_of(&mut self, header: &str) {
        self.skip = Some(header.trim().to_string());
    }

    /// The next clean line, without its `\n`; `None` once stopped.
    ///
    /// # Errors
    /// None in practice: read errors are disconnects, handled by reconnecting.
    pub fn next_line(&mut self) -> io::Result<Option<String>> {
        if self.pos >= self.line.len() && !self.next_clean()? {
            return Ok(None);
        }
        let l = String::from_utf8_lossy(&self.line[self.pos..]);
        let l = l.trim_end_matches(['\n', '\r']).to_string();
        self.pos = self.line.len();
        Ok(Some(l))
    }

    fn bad(&self) {
        self.counters.bad_lines.fetch_add(1, Ordering::Relaxed);
    }

    /// Frame the next clean line into `self.line`; `false` once stopped.
    fn next_clean(&mut self) -> io::Result<bool> {
        loop {
            if self.ended {
                return Ok(false);
            }
            if let Some(i) = memchr::memchr(b'\n', &self.raw[self.scanned..]) {
                let end = self.scanned + i + 1;
                let candidate: Vec<u8> = self.raw.drain(..end).collect();
                self.scanned = 0;
                if std::mem::take(&mut self.discarding) {
                    self.bad();
                    continue;
                }
                match clean(&candidate) {
                    None => self.bad(),
                    Some(text) => {
                        let t = text.trim();
                        if t.is_empty() || self.skip.as_deref() == Some(t) {
                            continue;
                        }
                        self.line = candidate;
                        self.pos = 0;
                        return Ok(true);
                    }
                }
                continue;
            }
            self.scanned = self.raw.len();
            if self.raw.len() > self.cfg.max_line {
                // An over-long line: drop what came so far, skip to its end, count it once.
                self.raw.clear();
                self.scanned = 0;
                self.discarding = true;
            }
            self.fill()?;
        }
    }

    /// Read more bytes, or reconnect; sets `ended` on a stop.
    fn fill(&mut self) -> io::Result<()> {
        if self.stop.load(Ordering::Relaxed) {
            self.ended = true;
            return Ok(());
        }
        let Some(port) = self.port.as_mut() else {
            self.reconnect();
            return Ok(());
        };
        let mut buf = [0u8; 4096];
        match port.read(&mut buf) {
            Ok(0) => self.disconnected("end of input"),
            Ok(n) => self.raw.extend_from_slice(&buf[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock
                ) => {}
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => self.disconnected(&e.to_string()),
        }
        Ok(())
    }

    fn disconnected(&mut self, why: &str) {
        self.port = None;
        // A line cut by the disconnect is garbage, whatever follows.
        if !self.raw.is_empty() || self.discarding {
            self.bad();
        }
        self.raw.clear();
        self.scanned = 0;
        self.discarding = false;
        if self.stop.load(Ordering::Relaxed) {
            return;
        }
        eprintln!(
            "morphmatch: {}: disconnected ({why}); reconnecting",
            self.cfg.path.display()
        );
    }

    /// Reopen with backoff until it works or a stop is requested.
    fn reconnect(&mut self) {
        let mut wait = self.cfg.backoff_min;
        loop {
            let until = Instant::now() + wait;
            while Instant::now() < until {
                if self.stop.load(Ordering::Relaxed) {
                    self.ended = true;
                    return;
                }
                std::thread::sleep(self.cfg.poll.min(until - Instant::now()));
            }
            if let Ok(p) = open(&self.cfg) {
                self.port = Some(p);
                self.counters.reconnects.fetch_add(1, Ordering::Relaxed);
                eprintln!("morphmatch: {}: reconnected", self.cfg.path.display());
                return;
            }
            wait = (wait * 2).min(self.cfg.backoff_max);
        }
    }
}

/// A line's text when it is clean: UTF-8 without control characters other than tab and `\r`.
fn clean(line: &[u8]) -> Option<&str> {
    let s = std::str::from_utf8(line).ok()?;
    s.chars()
        .all(|c| !c.is_control() || matches!(c, '\t' | '\r' | '\n'))
        .then_some(s)
}

impl Read for SerialLines {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = {
            let avail = self.fill_buf()?;
            let n = avail.len().min(buf.len());
            buf[..n].copy_from_slice(&avail[..n]);
            n
        };
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for SerialLines {
    fn fill_buf(&mut self) -> io::Result<&[u8]> {
        if self.pos >= self.line.len() && !self.next_clean()? {
            return Ok(&[]);
        }
        Ok(&self.line[self.pos..])
    }

    fn consume(&mut self, amt: usize) {
        self.pos = (self.pos + amt).min(self.line.len());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clean_lines_only() {
        assert_eq!(clean(b"1,2,3\r\n"), Some("1,2,3\r\n"));
        assert_eq!(clean(b"a\tb\n"), Some("a\tb\n"));
        assert_eq!(clean(b"\xff\xfe1,2\n"), None);
        assert_eq!(clean(b"1,\x002\n"), None);
        assert_eq!(clean(b"\x1b[0m boot\n"), None);
    }
}
