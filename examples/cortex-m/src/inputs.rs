//! The firmware's inputs as `morphmatch embed` writes them (`src/cli/commands/embed.rs` documents the
//! layouts): `stream.bin`, the recordings' frames, and `expected.bin`,
//! the events the host's `spot` found. Little-endian fixed-size records read in place from
//! flash: no allocation, no copy; every length is checked, a bad input is an error.

use morphmatch_core::motion::{Instant, Sample};

/// Why an input does not decode.
pub type Bad = &'static str;

/// A cursor over bytes.
#[derive(Clone)]
pub struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Reader { bytes }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], Bad> {
        if n > self.bytes.len() {
            return Err("truncated input");
        }
        let (head, rest) = self.bytes.split_at(n);
        self.bytes = rest;
        Ok(head)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], Bad> {
        let mut a = [0; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }

    fn u8(&mut self) -> Result<u8, Bad> {
        Ok(self.array::<1>()?[0])
    }

    fn u16(&mut self) -> Result<u16, Bad> {
        self.array().map(u16::from_le_bytes)
    }

    fn u32(&mut self) -> Result<u32, Bad> {
        self.array().map(u32::from_le_bytes)
    }

    fn i64(&mut self) -> Result<i64, Bad> {
        self.array().map(i64::from_le_bytes)
    }

    fn f32(&mut self) -> Result<f32, Bad> {
        self.array().map(f32::from_le_bytes)
    }

    fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
}

/// `stream.bin`: the header, then the recordings one at a time ([`Stream::next_recording`]).
pub struct Stream<'a> {
    /// Joints per frame.
    pub joints: usize,
    /// How many recordings follow.
    pub recordings: u16,
    rest: Reader<'a>,
}

/// One recording: its name and its frames, decoded on demand.
pub struct Recording<'a> {
    /// The file's stem on the host.
    pub name: &'a str,
    /// Frames.
    pub frames: usize,
    joints: usize,
    body: &'a [u8],
}

impl<'a> Stream<'a> {
    /// Check the header of `bytes`.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, Bad> {
        let mut r = Reader::new(bytes);
        if r.take(4)? != b"MMFS" {
            return Err("stream.bin: bad magic");
        }
        if r.u16()? != 4 {
            return Err("stream.bin: unsupported version");
        }
        let joints = usize::from(r.u16()?);
        let recordings = r.u16()?;
        r.u16()?;
        Ok(Stream {
            joints,
            recordings,
            rest: r,
        })
    }

    /// The next recording, `None` after the last.
    pub fn next_recording(&mut self) -> Result<Option<Recording<'a>>, Bad> {
        if self.rest.is_empty() {
            return Ok(None);
        }
        let len = usize::from(self.rest.u8()?);
        let name = core::str::from_utf8(self.rest.take(len)?).map_err(|_| "bad name")?;
        let frames = self.rest.u32()? as usize;
        let size = frames
            .checked_mul(frame_bytes(self.joints))
            .ok_or("frame count overflows")?;
        let body = self.rest.take(size)?;
        Ok(Some(Recording {
            name,
            frames,
            joints: self.joints,
            body,
        }))
    }
}

/// Bytes of one frame record: the time, then J samples.
fn frame_bytes(joints: usize) -> usize {
    8 + 12 * joints
}

impl Recording<'_> {
    /// Frame `i`: its time, and its samples written to `out` (at least `joints` long).
    pub fn frame(&self, i: usize, out: &mut [Sample]) -> Result<Instant, Bad> {
        let n = frame_bytes(self.joints);
        let at = i.checked_mul(n).ok_or("frame out of range")?;
        let rec = self.body.get(at..at + n).ok_or("frame out of range")?;
        let mut r = Reader::new(rec);
        let t = Instant::from_micros(r.i64()?);
        for s in out.get_mut(..self.joints).ok_or("too few joints")? {
            for v in s.iter_mut() {
                *v = r.f32()?;
            }
        }
        Ok(t)
    }
}

/// An event the host found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Expected {
    pub template: usize,
    pub distance: f32,
    pub ratio: f32,
    pub scale: f32,
    pub window_start_us: i64,
    pub window_end_us: i64,
    pub decided_us: i64,
}

/// `expected.bin`: per recording a count of events, then the events.
pub struct ExpectedEvents<'a> {
    /// Recordings.
    pub recordings: u16,
    rest: Reader<'a>,
}

impl<'a> ExpectedEvents<'a> {
    /// Check the header.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, Bad> {
        let mut r = Reader::new(bytes);
        if r.take(4)? != b"MMFE" {
            return Err("expected.bin: bad magic");
        }
        if r.u16()? != 1 {
            return Err("expected.bin: unsupported version");
        }
        let recordings = r.u16()?;
        Ok(ExpectedEvents {
            recordings,
            rest: r,
        })
    }

    /// The next recording's event count.
    pub fn count(&mut self) -> Result<u32, Bad> {
        self.rest.u32()
    }

    /// The next event.
    pub fn event(&mut self) -> Result<Expected, Bad> {
        let r = &mut self.rest;
        let template = usize::from(r.u16()?);
        r.u16()?;
        Ok(Expected {
            template,
            distance: r.f32()?,
            ratio: r.f32()?,
            scale: r.f32()?,
            window_start_us: r.i64()?,
            window_end_us: r.i64()?,
            decided_us: r.i64()?,
        })
    }

    /// Whether every byte was read.
    pub fn is_done(&self) -> bool {
        self.rest.is_empty()
    }
}
