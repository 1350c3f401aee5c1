//! # morphmatch's core on a Cortex-M4F
//!
//! Runs under QEMU's `mps2-an386` board (docs/firmware.md). It embeds a template
//! pack and recorded streams written by `morphmatch embed` (`build.rs` finds them), sets the
//! core's streaming matcher up with the settings the pack records (`Pack::settings`), feeds every
//! frame to it at a small part's capacities (6 joints, a 256-frame
//! window, 32 key points per joint, 8 templates), prints each event over semihosting and checks
//! it against the event the host's `morphmatch spot` found: the same template, window and
//! decision time, distance, ratio and scale within 1e-4 relative. It exits 0 only when every
//! event matched and none is missing or extra; any error, panic or fault exits 1.
//!
//! It also reports what the part needs: static RAM (from the linker's symbols), the stack's
//! high-water mark (cortex-m-rt's `paint-stack` fills the stack with `0xCCCCCCCC` at reset; the
//! lowest word no longer holding it marks the deepest use) and the instructions each frame took.
//! Instructions are counted with SysTick under `-icount shift=0`: QEMU then advances virtual
//! time by one nanosecond an instruction, and SysTick counts the board's 25 MHz clock in virtual
//! time, so a tick is 40 instructions; a calibration loop of known length measures that ratio
//! rather than assuming it. (DWT's cycle counter reads 0 in QEMU.)

#![no_std]
#![no_main]

mod inputs;

use core::panic::PanicInfo;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hprintln};
use morphmatch_core::error::StreamError;
use morphmatch_core::matcher::{Event, Matcher, MatcherConfig};
use morphmatch_core::motion::{Instant, Sample};
use morphmatch_core::pack::Pack;

use inputs::{Expected, ExpectedEvents, Stream};

/// Joints of the matcher (`morphmatch embed` checks a stream against the same capacities).
const JOINTS: usize = 6;
/// Frames of the window ring: the longest window (256 frames; the longest template at the
/// largest scale), plus the frames a budgeted evaluation may lag (the core's `max_lag`, 4 hops:
/// 32 frames, for hops up to 8).
const WINDOW: usize = 256 + 32;
/// Key points per joint in a window or template.
const POINTS: usize = 32;
/// Templates.
const TEMPLATES: usize = 8;

/// The matcher at those capacities, reading its templates from the pack in flash.
type FwMatcher<'t> = Matcher<'t, Pack<'t, TEMPLATES>, JOINTS, WINDOW, POINTS, TEMPLATES>;

static PACK: &[u8] = include_bytes!(concat!(env!("MORPHMATCH_FW_INPUTS"), "/pack.mmpk"));
static STREAM: &[u8] = include_bytes!(concat!(env!("MORPHMATCH_FW_INPUTS"), "/stream.bin"));
static EXPECTED: &[u8] = include_bytes!(concat!(env!("MORPHMATCH_FW_INPUTS"), "/expected.bin"));

/// Frames whose cost is logged (for the median); a longer stream is refused.
const MAX_FRAMES: usize = 4096;
/// SysTick's reload: it counts down 24 bits.
const SYST_MASK: u32 = 0x00FF_FFFF;
/// Iterations of the calibration loop (two instructions each).
const CALIBRATION_LOOPS: u32 = 1_000_000;
/// Relative tolerance on distance, ratio and scale against the host's.
const TOLERANCE: f32 = 1e-4;

#[entry]
fn main() -> ! {
    let ok = run().unwrap_or(false);
    hprintln!("{}", if ok { "PASS" } else { "FAIL" });
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

/// Print an error and fail.
macro_rules! fail {
    ($($arg:tt)*) => {{
        hprintln!("error: {}", format_args!($($arg)*));
        return Err(());
    }};
}

/// Everything; `Ok(true)` when every event matched the host's.
fn run() -> Result<bool, ()> {
    let Some(mut core) = cortex_m::Peripherals::take() else {
        fail!("core peripherals already taken");
    };
    core.SYST.set_clock_source(SystClkSource::Core);
    core.SYST.set_reload(SYST_MASK);
    core.SYST.clear_current();
    core.SYST.enable_counter();
    let (cal_instructions, cal_ticks) = calibrate();
    hprintln!(
        "SysTick: {} instructions in {} ticks ({} instructions a tick)",
        cal_instructions,
        cal_ticks,
        cal_instructions as f32 / cal_ticks.max(1) as f32
    );
    let to_instructions = |ticks: u32| u64::from(ticks) * cal_instructions / cal_ticks.max(1);

    let pack = match Pack::<TEMPLATES>::parse(PACK) {
        Ok(p) => p,
        Err(e) => fail!("pack: {}", e),
    };
    let mut stream = match Stream::parse(STREAM) {
        Ok(s) => s,
        Err(e) => fail!("{}", e),
    };
    let mut expected = match ExpectedEvents::parse(EXPECTED) {
        Ok(e) => e,
        Err(e) => fail!("{}", e),
    };
    if expected.recordings != stream.recordings || stream.joints > JOINTS {
        fail!(
            "stream.bin and expected.bin disagree, or more joints than {}",
            JOINTS
        );
    }
    hprintln!(
        "pack {} bytes: {} joints, {} templates; stream {} bytes, {} recordings; expected {} bytes; matcher state {} bytes",
        PACK.len(),
        pack.joints(),
        pack.templates(),
        STREAM.len(),
        stream.recordings,
        EXPECTED.len(),
        core::mem::size_of::<FwMatcher<'_>>()
    );

    let Some(costs) = cortex_m::singleton!(: [u32; MAX_FRAMES] = [0; MAX_FRAMES]) else {
        fail!("cost log already taken");
    };
    let mut logged = 0usize;
    let mut check = Check {
        bit_identical: true,
        ..Check::default()
    };
    let mut frame = [[0.0f32; 3]; JOINTS];
    let mut released = [None; TEMPLATES];
    let joints = stream.joints;
    let config = pack.settings().config();
    let hop = u64::from(config.hop.max(1));
    let (mut windows, mut abandoned) = (0u64, 0u64);
    let (mut build_stack, mut frames_stack) = (0usize, 0usize);
    for _ in 0..stream.recordings {
        let rec = match stream.next_recording() {
            Ok(Some(r)) => r,
            Ok(None) => fail!("stream.bin holds fewer recordings than its header says"),
            Err(e) => fail!("{}", e),
        };
        let want = match expected.count() {
            Ok(n) => n,
            Err(e) => fail!("{}", e),
        };
        hprintln!(
            "recording {}: {} frames, {} events expected",
            rec.name,
            rec.frames,
            want
        );
        paint_stack();
        // Borrowed where `build` wrote it, not moved out of the result: one copy on the stack.
        let mut built = build(&pack, config);
        let m = match &mut built {
            Ok(m) => m,
            Err(e) => fail!("matcher: {}", e),
        };
        build_stack = build_stack.max(stack_high_water());
        paint_stack();
        check.start(want);
        // The recording's costliest frame: its cost (ticks), number and windows.
        let mut worst = (0u32, 0, 0);
        for i in 0..rec.frames {
            let time = match rec.frame(i, &mut frame) {
                Ok(t) => t,
                Err(e) => fail!("{}: frame {}: {}", rec.name, i, e),
            };
            let before = m.stats().windows;
            let t0 = SYST::get_current();
            let fed = feed(m, time, &frame[..joints], &mut released);
            let t1 = SYST::get_current();
            // A frame evaluates when it computed template windows (every hop-th frame, and
            // the frames an evaluation the budget stopped carries on to).
            let evaluates = m.stats().windows != before;
            let Some(slot) = costs.get_mut(logged) else {
                fail!("more than {} frames", MAX_FRAMES);
            };
            let ticks = t0.wrapping_sub(t1) & SYST_MASK;
            if ticks > worst.0 {
                worst = (ticks, i, m.stats().windows - before);
            }
            *slot = ticks | if evaluates { EVALUATES } else { 0 };
            logged += 1;
            match fed {
                Ok(n) => {
                    for e in released[..n].iter().flatten() {
                        check.event(e, &mut expected)?;
                    }
                }
                // Skipped, as the host's replay skips them.
                Err(StreamError::NonFinite { .. } | StreamError::TimeWentBack) => {}
                Err(e) => fail!("{}: frame {}: {}", rec.name, i, e),
            }
        }
        loop {
            let n = flush(m, &mut released);
            if n == 0 {
                break;
            }
            for e in released[..n].iter().flatten() {
                check.event(e, &mut expected)?;
            }
        }
        hprintln!(
            "  costliest frame {}: {} instructions, {} template windows",
            worst.1,
            to_instructions(worst.0),
            worst.2
        );
        frames_stack = frames_stack.max(stack_high_water());
        windows += m.stats().windows;
        abandoned += m.stats().abandoned;
        check.finish(&mut expected)?;
    }
    if !expected.is_done() {
        fail!("expected.bin has bytes left over");
    }

    // Sorted, the other frames come first (no flag bit), then the evaluation frames.
    let costs = &mut costs[..logged];
    costs.sort_unstable();
    let split = costs.partition_point(|&c| c & EVALUATES == 0);
    let (other, eval) = costs.split_at(split);
    let ins = |c: u32| to_instructions(c & SYST_MASK);
    let total: u64 = costs.iter().map(|&c| ins(c)).sum();
    hprintln!(
        "events: {} matched, {} mismatched, {} expected; distances bit-identical to the host's: {}",
        check.matched,
        check.mismatched,
        check.expected_total,
        if check.bit_identical { "yes" } else { "no" }
    );
    hprintln!(
        "instructions per frame over {} frames (hop {}, budget {}): median {}, p90 {}, max {}, mean {}",
        logged,
        hop,
        config.budget.map_or(0, |b| b),
        ins(nth_of_two(other, eval, logged / 2)),
        ins(nth_of_two(other, eval, logged * 9 / 10)),
        ins(other.last().copied().unwrap_or(0)).max(ins(eval.last().copied().unwrap_or(0))),
        total / logged.max(1) as u64
    );
    for (what, part) in [("evaluation frames", eval), ("other frames", other)] {
        hprintln!(
            "  {} ({}): median {}, p90 {}, max {}",
            what,
            part.len(),
            ins(part.get(part.len() / 2).copied().unwrap_or(0)),
            ins(part.get(part.len() * 9 / 10).copied().unwrap_or(0)),
            ins(part.last().copied().unwrap_or(0))
        );
    }
    hprintln!(
        "matcher: {} template windows evaluated, {} skipped by the centroid bounds or abandoned",
        windows,
        abandoned
    );
    let (ram, stack_used, stack_size) = memory();
    hprintln!(
        "static RAM (data + bss) {} bytes, of which {} the cost log (measurement only)",
        ram,
        core::mem::size_of::<[u32; MAX_FRAMES]>()
    );
    hprintln!(
        "stack high-water {} bytes of {} (building the matcher {}, feeding frames {}; the matcher's {} bytes live on the stack)",
        stack_used.max(build_stack).max(frames_stack),
        stack_size,
        build_stack,
        frames_stack,
        core::mem::size_of::<FwMatcher<'_>>()
    );
    Ok(check.mismatched == 0 && check.matched == check.expected_total)
}

/// A matcher over `pack`. Not inlined, as a firmware would build it once at start-up: the
/// temporaries of the construction leave the stack when it returns.
#[inline(never)]
fn build<'t>(
    pack: &'t Pack<'t, TEMPLATES>,
    cfg: MatcherConfig,
) -> Result<FwMatcher<'t>, StreamError> {
    FwMatcher::new(pack, cfg)
}

/// Feed one frame; the events it released go to `out`, their count is returned. Not inlined,
/// so that the stack it needs is measured as a firmware's frame handler would need it.
#[inline(never)]
fn feed<'t>(
    m: &mut FwMatcher<'t>,
    time: Instant,
    joints: &[Sample],
    out: &mut [Option<Event<'t>>; TEMPLATES],
) -> Result<usize, StreamError> {
    // Read where `feed` returned it (a `?` would move the list, all of its capacity).
    match &m.feed(time, joints) {
        Ok(events) => {
            for (o, e) in out.iter_mut().zip(events) {
                *o = Some(*e);
            }
            Ok(events.len())
        }
        Err(e) => Err(*e),
    }
}

/// End of a recording: the events still pending, as [`feed`] gives them.
#[inline(never)]
fn flush<'t>(m: &mut FwMatcher<'t>, out: &mut [Option<Event<'t>>; TEMPLATES]) -> usize {
    let events = m.flush();
    for (o, e) in out.iter_mut().zip(&events) {
        *o = Some(*e);
    }
    events.len()
}

/// Flag bit of a logged cost: the frame evaluated the templates (ticks fit in 24 bits).
const EVALUATES: u32 = 1 << 31;

/// The `n`-th smallest (0-based) of two sorted slices together.
fn nth_of_two(a: &[u32], b: &[u32], n: usize) -> u32 {
    let mask = |c: u32| c & SYST_MASK;
    let (mut i, mut j) = (0, 0);
    loop {
        let x = a.get(i).map(|&c| mask(c));
        let y = b.get(j).map(|&c| mask(c));
        let take_a = match (x, y) {
            (Some(x), Some(y)) => x <= y,
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (None, None) => return 0,
        };
        let v = if take_a { x } else { y };
        if i + j == n {
            return v.unwrap_or(0);
        }
        if take_a {
            i += 1;
        } else {
            j += 1;
        }
    }
}

/// The events of the current recording against `expected.bin`'s.
#[derive(Default)]
struct Check {
    /// Events of this recording still expected.
    left: u32,
    /// Counters over every recording.
    matched: u32,
    mismatched: u32,
    expected_total: u32,
    bit_identical: bool,
}

impl Check {
    fn start(&mut self, want: u32) {
        self.left = want;
        self.expected_total += want;
    }

    /// One event the matcher released.
    fn event(&mut self, e: &Event<'_>, expected: &mut ExpectedEvents<'_>) -> Result<(), ()> {
        let verdict = if self.left == 0 {
            self.mismatched += 1;
            "EXTRA (the host has no such event)"
        } else {
            self.left -= 1;
            let want = match expected.event() {
                Ok(w) => w,
                Err(e) => fail!("{}", e),
            };
            let (same, exact) = same(e, &want);
            self.bit_identical &= exact;
            if same {
                self.matched += 1;
                "ok"
            } else {
                self.mismatched += 1;
                hprintln!(
                    "  host: template {} distance {} ratio {} scale {} window {}-{} us decided {} us",
                    want.template,
                    want.distance,
                    want.ratio,
                    want.scale,
                    want.window_start_us,
                    want.window_end_us,
                    want.decided_us
                );
                "MISMATCH"
            }
        };
        hprintln!(
            "  event {:>7.3} s  {:<10} template {}  distance {:.3}  ratio {:.4}  scale {:.2}  window {:.3}-{:.3} s  {}",
            e.decided_at.as_secs_f64(),
            e.label,
            e.template,
            e.distance,
            e.ratio,
            e.scale,
            e.window_start.as_secs_f64(),
            e.window_end.as_secs_f64(),
            verdict
        );
        Ok(())
    }

    /// End of a recording: the host's events the firmware did not fire.
    fn finish(&mut self, expected: &mut ExpectedEvents<'_>) -> Result<(), ()> {
        while self.left > 0 {
            self.left -= 1;
            self.mismatched += 1;
            match expected.event() {
                Ok(w) => hprintln!(
                    "  MISSING: the host's event of template {} decided at {} us",
                    w.template,
                    w.decided_us
                ),
                Err(e) => fail!("{}", e),
            }
        }
        Ok(())
    }
}

/// Whether `e` is the host's event `w` (within [`TOLERANCE`]), and whether bit for bit.
fn same(e: &Event<'_>, w: &Expected) -> (bool, bool) {
    let close = |a: f32, b: f32| (a - b).abs() <= TOLERANCE * a.abs().max(b.abs());
    let exact = e.distance.to_bits() == w.distance.to_bits()
        && e.ratio.to_bits() == w.ratio.to_bits()
        && e.scale.to_bits() == w.scale.to_bits();
    let same = e.template == w.template
        && e.window_start.micros() == w.window_start_us
        && e.window_end.micros() == w.window_end_us
        && e.decided_at.micros() == w.decided_us
        && close(e.distance, w.distance)
        && close(e.ratio, w.ratio)
        && close(e.scale, w.scale);
    (same, exact)
}

/// SysTick ticks of a loop of `2 * CALIBRATION_LOOPS` instructions: (instructions, ticks).
fn calibrate() -> (u64, u64) {
    let t0 = SYST::get_current();
    // SAFETY: a register-only countdown loop: no memory, no stack, flags clobbered (the
    // default for asm!).
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {n}, {n}, #1",
            "bne 2b",
            n = inout(reg) CALIBRATION_LOOPS => _,
            options(nomem, nostack),
        );
    }
    let t1 = SYST::get_current();
    (
        2 * u64::from(CALIBRATION_LOOPS),
        u64::from(t0.wrapping_sub(t1) & SYST_MASK),
    )
}

extern "C" {
    static __sdata: u32;
    static __ebss: u32;
    static _stack_start: u32;
    static _stack_end: u32;
}

/// The value cortex-m-rt's `paint-stack` fills the stack with at reset.
const PAINT: u32 = 0xCCCC_CCCC;

/// The stack's bounds: its lowest address (`_stack_end`, above .bss) and its top.
fn stack_bounds() -> (usize, usize) {
    // Only the addresses of symbols cortex-m-rt's link.x defines are taken.
    (
        core::ptr::addr_of!(_stack_end) as usize,
        core::ptr::addr_of!(_stack_start) as usize,
    )
}

/// Static RAM (data + bss), the stack's high-water mark since reset and its size, in bytes.
fn memory() -> (usize, usize, usize) {
    let (data, bss_end) = (
        core::ptr::addr_of!(__sdata) as usize,
        core::ptr::addr_of!(__ebss) as usize,
    );
    let (bottom, top) = stack_bounds();
    (bss_end - data, stack_high_water(), top - bottom)
}

/// Bytes from the stack's top down to the lowest word that no longer holds [`PAINT`].
fn stack_high_water() -> usize {
    let (bottom, top) = stack_bounds();
    let mut p = bottom;
    // SAFETY: aligned words of RAM between the stack's bounds.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

/// Paint the free stack below the current stack pointer again, so that the next
/// [`stack_high_water`] measures what ran since.
fn paint_stack() {
    let (bottom, _) = stack_bounds();
    // 64 bytes of margin below the pointer read here, for this function's own frame.
    let sp = cortex_m::register::msp::read() as usize - 64;
    let mut p = bottom;
    while p < sp {
        // SAFETY: aligned words of RAM below the stack pointer, which nothing uses: no
        // interrupt is enabled.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    hprintln!("panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    hprintln!("hard fault at pc {:#010x}", frame.pc());
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
