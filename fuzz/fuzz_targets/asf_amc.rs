//! ASF/AMC: an ASF text, a NUL byte, an AMC text; never a panic (see `harness::asf_amc`).
#![no_main]

// Each target calls one of the harness functions.
#[allow(dead_code)]
#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = harness::asf_amc(data);
});
