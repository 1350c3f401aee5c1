//! BVH: the whole-text parser and the frame-at-a-time reader on the same bytes must never panic,
//! and must agree.
#![no_main]

use libfuzzer_sys::fuzz_target;
use morphmatch::io::formats::bvh::{parse_str, BvhReader};
use morphmatch::io::formats::{read_stream, ReadOptions};

fuzz_target!(|data: &[u8]| {
    let streamed = BvhReader::new(data, "f", &ReadOptions::default())
        .and_then(|mut r| read_stream(&mut r, "f"));
    if let Ok(text) = std::str::from_utf8(data) {
        let whole = parse_str(text, "f");
        if let (Ok(a), Ok(b)) = (&whole, &streamed) {
            assert_eq!(a.all_series(), b.all_series());
        }
        assert_eq!(whole.is_ok(), streamed.is_ok());
    }
});
