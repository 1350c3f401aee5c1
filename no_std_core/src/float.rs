//! The f32 square root, on the FPU where the target has one.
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
}
