//! # morphmatch's core on a Cortex-M4F
//!
//! Runs under QEMU's `mps2-an386` board (README, "On a microcontroller"). It embeds a template
//! pack and recorded streams written by `morphmatch embed` (`build.rs` finds them), feeds every
//! frame to the core's streaming matcher at a small part's capacities (6 joints, a 256-frame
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
use morphmatch_core::matcher::{Event, Matcher};
use morphmatch_core::pack::Pack;

use inputs::{Expected, ExpectedEvents, Stream};

/// Joints of the matcher (`morphmatch embed` checks a stream against the same capacities).
const JOINTS: usize = 6;
/// Frames of the window ring: the longest template at the largest scale.
const WINDOW: usize = 256;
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
    let joints = stream.joints;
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
        let mut m = match FwMatcher::new(&pack, stream.config) {
            Ok(m) => m,
            Err(e) => fail!("matcher: {}", e),
        };
        check.start(want);
        for i in 0..rec.frames {
            let time = match rec.frame(i, &mut frame) {
                Ok(t) => t,
                Err(e) => fail!("{}: frame {}: {}", rec.name, i, e),
            };
            let t0 = SYST::get_current();
            let fed = m.feed(time, &frame[..joints]);
            let t1 = SYST::get_current();
            let Some(slot) = costs.get_mut(logged) else {
                fail!("more than {} frames", MAX_FRAMES);
            };
            *slot = t0.wrapping_sub(t1) & SYST_MASK;
            logged += 1;
            match fed {
                Ok(events) => {
                    for e in &events {
                        check.event(e, &mut expected)?;
                    }
                }
                // Skipped, as the host's replay skips them.
                Err(StreamError::NonFinite { .. } | StreamError::TimeWentBack) => {}
                Err(e) => fail!("{}: frame {}: {}", rec.name, i, e),
            }
        }
        loop {
            let rest = m.flush();
            if rest.is_empty() {
                break;
            }
            for e in &rest {
                check.event(e, &mut expected)?;
            }
        }
        check.finish(&mut expected)?;
    }
    if !expected.is_done() {
        fail!("expected.bin has bytes left over");
    }

    let costs = &mut costs[..logged];
    costs.sort_unstable();
    let median = costs.get(costs.len() / 2).copied().unwrap_or(0);
    let p90 = costs.get(costs.len() * 9 / 10).copied().unwrap_or(0);
    let max = costs.last().copied().unwrap_or(0);
    let total: u64 = costs.iter().map(|&t| to_instructions(t)).sum();
    hprintln!(
        "events: {} matched, {} mismatched, {} expected; distances bit-identical to the host's: {}",
        check.matched,
        check.mismatched,
        check.expected_total,
        if check.bit_identical { "yes" } else { "no" }
    );
    hprintln!(
        "instructions per frame over {} frames: median {}, p90 {}, max {}, mean {}",
        logged,
        to_instructions(median),
        to_instructions(p90),
        to_instructions(max),
        total / logged.max(1) as u64
    );
    let (ram, stack_used, stack_size) = memory();
    hprintln!(
        "static RAM (data + bss) {} bytes, of which {} the cost log; stack high-water {} of {} bytes",
        ram,
        core::mem::size_of::<[u32; MAX_FRAMES]>(),
        stack_used,
        stack_size
    );
    Ok(check.mismatched == 0 && check.matched == check.expected_total)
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

/// Static RAM (data + bss), the stack's high-water mark and its size, in bytes.
fn memory() -> (usize, usize, usize) {
    extern "C" {
        static __sdata: u32;
        static __ebss: u32;
        static _stack_start: u32;
        static _stack_end: u32;
    }
    // SAFETY: only the symbols' addresses are taken (cortex-m-rt's link.x defines them); the
    // words between `_stack_end` and `_stack_start` are RAM, painted at reset, read one by one.
    unsafe {
        let data = core::ptr::addr_of!(__sdata) as usize;
        let bss_end = core::ptr::addr_of!(__ebss) as usize;
        let top = core::ptr::addr_of!(_stack_start) as usize;
        let bottom = core::ptr::addr_of!(_stack_end) as usize;
        let mut p = bottom;
        while p < top && core::ptr::read_volatile(p as *const u32) == 0xCCCC_CCCC {
            p += 4;
        }
        (bss_end - data, top - p, top - bottom)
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
