//! BVH: the streamed and whole-text readers never panic and agree (see `harness::bvh`).
#![no_main]

// Each target calls one of the harness functions.
#[allow(dead_code)]
#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = harness::bvh(data);
});
