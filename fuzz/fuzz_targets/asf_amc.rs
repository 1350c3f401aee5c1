//! ASF/AMC: the input is an ASF text, a NUL byte, then an AMC text; neither parser may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use morphmatch::io::formats::asf_amc::{parse_asf, AmcReader};
use morphmatch::io::formats::{read_stream, ReadOptions};

const FALLBACK: &str =
    ":root\n order TX TY TZ RX RY RZ\n:bonedata\n begin\n  name a\n  dof rx rz\n end\n";

fuzz_target!(|data: &[u8]| {
    let (asf, amc) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (&b""[..], data),
    };
    let skel = match std::str::from_utf8(asf).ok().map(|t| parse_asf(t, "s.asf")) {
        Some(Ok(s)) => s,
        _ => parse_asf(FALLBACK, "s.asf").expect("fallback skeleton parses"),
    };
    if let Ok(mut r) = AmcReader::new(amc, "m.amc", skel, &ReadOptions::default()) {
        let _ = read_stream(&mut r, "m.amc");
    }
});
