//! Read a motion file a frame at a time and print its frame count and per-joint means, holding
//! one frame in memory: `cargo run --release --example stream_frames -- FILE [--layout kinect20]`.
//!
//! Used to measure that the streaming readers' peak memory does not grow with the file's length.

use std::path::PathBuf;
use std::process::ExitCode;

use morphmatch::io::formats::{open_stream, Layout, ReadOptions, StreamFrame};

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next().map(PathBuf::from) else {
        eprintln!("usage: stream_frames FILE [--layout kinect20]");
        return ExitCode::from(2);
    };
    let mut opts = ReadOptions::default();
    if args.next().as_deref() == Some("--layout") && args.next().as_deref() == Some("kinect20") {
        opts.layout = Layout::Kinect20;
    }
    let mut stream = match open_stream(&path, &opts) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("stream_frames: {e}");
            return ExitCode::from(2);
        }
    };
    let joints = stream.header().joints.len();
    let mut sum = vec![[0f64; 3]; joints];
    let mut frame = StreamFrame::default();
    let mut n = 0u64;
    loop {
        match stream.next_frame(&mut frame) {
            Ok(true) => {
                n += 1;
                for (s, v) in sum.iter_mut().zip(&frame.joints) {
                    for c in 0..3 {
                        s[c] += f64::from(v[c]);
                    }
                }
            }
            Ok(false) => break,
            Err(e) => {
                eprintln!("stream_frames: {e}");
                return ExitCode::from(2);
            }
        }
    }
    let first = sum.first().map(|s| s.map(|v| v / n.max(1) as f64));
    println!("{} frames, {joints} joints, mean of joint 0: {first:?}", n);
    ExitCode::SUCCESS
}
