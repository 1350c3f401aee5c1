//! Delimited text, with a header, the kinect20 preset or a column map chosen by the first byte:
//! never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use morphmatch::io::formats::csv::CsvReader;
use morphmatch::io::formats::{read_stream, Layout, ReadOptions};

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let opts = match sel % 3 {
        0 => ReadOptions::default(),
        1 => ReadOptions {
            layout: Layout::Kinect20,
            ..Default::default()
        },
        _ => ReadOptions {
            columns: Some(vec!["time".into(), "a.x".into(), "_".into(), "b.rz".into()]),
            sequence: None,
            ..Default::default()
        },
    };
    if let Ok(mut r) = CsvReader::new(rest, "f.csv", &opts) {
        let _ = read_stream(&mut r, "f.csv");
    }
});
