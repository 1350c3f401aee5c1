//! The f32 square root, on the FPU where the target has one; minimum, maximum and the u64
//! conversion without library calls on 32-bit Arm.
//!
//! `core` has no `f32::sqrt`, and libm's `sqrtf` has a hardware path on x86 (SSE) and AArch64
//! but not on 32-bit Arm, where it is a software routine of some 40 instructions. On Arm
//! hard-float targets (`thumbv7em-none-eabihf`: every VFP has `vsqrt.f32`) this module issues the
//! instruction; elsewhere it calls libm. Both are IEEE 754 square roots, correctly rounded, so a
//! firmware and its host compute bit-identical distances.

/// The square root of `x`, correctly rounded; NaN for negative or NaN `x`.
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[inline(always)]
#[allow(unsafe_code)]
pub fn sqrtf(x: f32) -> f32 {
    let bits: u32;
    let _saved: u32;
    // SAFETY: the instructions touch no memory and no stack. Rust's asm! offers FPU register
    // operands only with its `vfp2` feature (double precision), which the Cortex-M4F lacks, so
    // the value travels in core registers and s0 is saved and restored around the square root:
    // no register outside the declared operands changes.
    unsafe {
        core::arch::asm!(
            "vmov {saved}, s0",
            "vmov s0, {x}",
            "vsqrt.f32 s0, s0",
            "vmov {x}, s0",
            "vmov s0, {saved}",
            x = inout(reg) x.to_bits() => bits,
            saved = out(reg) _saved,
            options(pure, nomem, nostack)
        );
    }
    f32::from_bits(bits)
}

/// The square root of `x`, correctly rounded; NaN for negative or NaN `x`.
#[cfg(not(any(all(target_arch = "arm", target_abi = "eabihf"), feature = "std", test)))]
#[inline(always)]
pub fn sqrtf(x: f32) -> f32 {
    libm::sqrtf(x)
}

/// The square root of `x`, correctly rounded; NaN for negative or NaN `x`. With `std`, the
/// compiler's own square root, which vectorises (libm's is a scalar instruction per call, so
/// the cost loops stay scalar).
#[cfg(all(
    not(all(target_arch = "arm", target_abi = "eabihf")),
    any(feature = "std", test)
))]
#[inline(always)]
pub fn sqrtf(x: f32) -> f32 {
    x.sqrt()
}

/// The smaller of `x` and `y`, or the other one when one is NaN: IEEE 754-2008 `minNum`, as
/// `f32::min`. On 32-bit Arm, which has no `vminnm`, `f32::min` is a call to libm's `fminf`;
/// there this is `fminf`'s rule inline (two compares; `y` for equal arguments). Elsewhere it is
/// `f32::min`, which the compiler keeps inline and vectorises; the two can differ only in the
/// sign of a zero tie, which no comparison or sum tells apart.
#[cfg(target_arch = "arm")]
#[inline(always)]
pub fn min(x: f32, y: f32) -> f32 {
    if y.is_nan() || x < y {
        x
    } else {
        y
    }
}

/// The smaller of `x` and `y`, or the other one when one is NaN (`f32::min`; see the Arm
/// version).
#[cfg(not(target_arch = "arm"))]
#[inline(always)]
pub fn min(x: f32, y: f32) -> f32 {
    x.min(y)
}

/// The larger of `x` and `y`, or the other one when one is NaN: `maxNum`, as [`min`] is
/// `minNum` (on 32-bit Arm `fmaxf`'s rule inline, `x` for equal arguments).
#[cfg(target_arch = "arm")]
#[inline(always)]
pub fn max(x: f32, y: f32) -> f32 {
    if x.is_nan() || x < y {
        y
    } else {
        x
    }
}

/// The larger of `x` and `y`, or the other one when one is NaN (`f32::max`; see the Arm
/// version).
#[cfg(not(target_arch = "arm"))]
#[inline(always)]
pub fn max(x: f32, y: f32) -> f32 {
    x.max(y)
}

/// `d as f32`, through `u32` when `d` fits (a single conversion instruction on 32-bit Arm,
/// where a `u64` one is a library call). The wide case is out of line: inline, the compiler
/// computes both and selects, so the call happened every time. Elsewhere `d as f32` itself.
#[cfg(target_arch = "arm")]
#[inline(always)]
pub fn u64_to_f32(d: u64) -> f32 {
    match u32::try_from(d) {
        Ok(d) => d as f32,
        Err(_) => wide_to_f32(d),
    }
}

/// `d as f32` (see the Arm version).
#[cfg(not(target_arch = "arm"))]
#[inline(always)]
pub fn u64_to_f32(d: u64) -> f32 {
    d as f32
}

#[cfg(target_arch = "arm")]
#[cold]
#[inline(never)]
fn wide_to_f32(d: u64) -> f32 {
    d as f32
}

#[cfg(test)]
mod tests {
    #[test]
    fn agrees_with_libm() {
        for x in [
            0.0f32,
            -0.0,
            1.0,
            2.0,
            1e-40,
            3.4e38,
            f32::INFINITY,
            12345.678,
        ] {
            assert_eq!(super::sqrtf(x).to_bits(), libm::sqrtf(x).to_bits());
        }
        assert!(super::sqrtf(-1.0).is_nan());
        assert!(super::sqrtf(f32::NAN).is_nan());
    }

    #[test]
    fn min_max_are_libms() {
        let v = [
            0.0f32,
            -0.0,
            1.0,
            -1.5,
            1e-40,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        for &x in &v {
            for &y in &v {
                // Bit for bit on Arm; elsewhere equal values (a zero tie may differ in sign).
                let same = |a: f32, b: f32| {
                    if cfg!(target_arch = "arm") {
                        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
                    } else {
                        a == b || (a.is_nan() && b.is_nan())
                    }
                };
                assert!(same(super::min(x, y), libm::fminf(x, y)), "{x} {y}");
                assert!(same(super::max(x, y), libm::fmaxf(x, y)), "{x} {y}");
            }
        }
    }

    #[test]
    fn u64_to_f32_is_as() {
        for d in [
            0u64,
            1,
            255,
            (1 << 24) + 1,
            u32::MAX as u64,
            1 << 32,
            u64::MAX,
            123_456_789_012,
        ] {
            assert_eq!(super::u64_to_f32(d).to_bits(), (d as f32).to_bits());
        }
    }
}
