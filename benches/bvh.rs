//! BVH parse throughput over the 98 CMU files of `../shared/data/cmu` (or, without that folder
//! beside the checkout, the 8 bundled clips of `data/cmu-demo`), against the `bvh_anim` crate on
//! the same bytes, in one run on one core; the first line says which set it ran on. Prints MB/s (MB = 10^6 bytes) for: our
//! whole-text parser (UTF-8 check + [`parse_str`]), our frame-at-a-time reader over the bytes,
//! and `bvh_anim::from_bytes`; each the best of 5 passes after a warm-up over all files.
//!
//! Run: `cargo bench -j2 --bench bvh` (set `MM_BENCH_PASSES` to change the pass count).

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use morphmatch::io::formats::bvh::{parse_str, BvhReader};
use morphmatch::io::formats::{read_stream, ReadOptions};

fn bvh_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            bvh_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "bvh") {
            out.push(p);
        }
    }
}

/// Best seconds of `passes` runs of `f` over every file.
fn best<F: FnMut(&[u8]) -> usize>(files: &[Vec<u8>], passes: usize, mut f: F) -> (f64, usize) {
    let mut best = f64::INFINITY;
    // One unmeasured warm-up pass, so that the first parser measured is not penalised.
    let mut frames = files.iter().map(|b| f(black_box(b))).sum();
    for _ in 0..passes {
        let t = Instant::now();
        frames = files.iter().map(|b| f(black_box(b))).sum();
        best = best.min(t.elapsed().as_secs_f64());
    }
    (best, frames)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let corpus = root.join("../shared/data/cmu");
    let (dir, set) = if corpus.is_dir() {
        (corpus, "the CMU corpus, ../shared/data/cmu")
    } else {
        (
            root.join("data/cmu-demo"),
            "the bundled clips, data/cmu-demo (../shared/data/cmu is absent)",
        )
    };
    let mut paths = Vec::new();
    bvh_files(&dir, &mut paths);
    let files: Vec<Vec<u8>> = paths
        .iter()
        .map(|p| std::fs::read(p).expect("a readable file"))
        .collect();
    let bytes: usize = files.iter().map(Vec::len).sum();
    let passes: usize = std::env::var("MM_BENCH_PASSES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let mb = bytes as f64 / 1e6;
    println!(
        "bvh parse: {} files of {set}, {mb:.1} MB, best of {passes} passes, one thread",
        files.len()
    );

    let (stream, f2) = best(&files, passes, |b| {
        let mut r = BvhReader::new(b, "bench", &ReadOptions::default()).expect("header parses");
        read_stream(&mut r, "bench").expect("parses").frame_count()
    });
    let (ours, f1) = best(&files, passes, |b| {
        let text = std::str::from_utf8(b).expect("UTF-8");
        parse_str(text, "bench").expect("parses").frame_count()
    });
    let (theirs, f3) = best(&files, passes, |b| {
        bvh_anim::from_bytes(b)
            .expect("bvh_anim parses")
            .frames()
            .len()
    });
    assert_eq!(f1, f2);
    assert_eq!(f1, f3, "bvh_anim and morphmatch disagree on frame counts");
    println!(
        "  morphmatch parse_str (whole text) {:8.1} MB/s  ({ours:.3} s, {f1} frames)",
        mb / ours
    );
    println!(
        "  morphmatch BvhReader (streamed)   {:8.1} MB/s  ({stream:.3} s)",
        mb / stream
    );
    println!(
        "  bvh_anim 0.4 from_bytes           {:8.1} MB/s  ({theirs:.3} s)",
        mb / theirs
    );
    println!(
        "  speed-up over bvh_anim: whole {:.2}x, streamed {:.2}x",
        theirs / ours,
        theirs / stream
    );
}
