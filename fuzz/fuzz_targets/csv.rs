//! Delimited text under three option sets picked by the first byte; never a panic (see `harness::csv`).
#![no_main]

// Each target calls one of the harness functions.
#[allow(dead_code)]
#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = harness::csv(data);
});
