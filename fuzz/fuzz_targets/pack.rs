//! Template packs, as is or behind a valid checksum; never a panic, parts readable (see `harness::pack`).
#![no_main]

// Each target calls one of the harness functions.
#[allow(dead_code)]
#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = harness::pack(data);
});
