//! Replays the fuzz corpora through the parsers: every file of `fuzz/seeds/TARGET/` (named seeds
//! and crash reproducers) and `fuzz/corpus/TARGET/` (the minimised corpus the fuzzer grew) goes
//! through the same harness the cargo-fuzz target runs (`fuzz/harness.rs`), and must end in a
//! typed error or a success, never a panic. Seeds named `ok-*` (excerpts of real files, valid
//! hand-made packs) must parse.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

#[path = "../../fuzz/harness.rs"]
mod harness;

type Harness = fn(&[u8]) -> Result<(), String>;

const TARGETS: [(&str, Harness); 4] = [
    ("bvh", harness::bvh),
    ("asf_amc", harness::asf_amc),
    ("csv", harness::csv),
    ("pack", harness::pack),
];

fn fuzz_dir(rel: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fuzz")).join(rel)
}

/// The files of `dir`, sorted; none when it does not exist.
fn files(dir: &Path) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = rd
        .map(|e| e.expect("a readable corpus entry").path())
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

/// Runs one target's harness on every file of its seeds and corpus; returns the files replayed,
/// the panics (file and message) and the `ok-*` seeds that were rejected.
fn replay(target: &str, run: Harness) -> (usize, Vec<String>, Vec<String>) {
    let mut paths = files(&fuzz_dir("seeds").join(target));
    paths.extend(files(&fuzz_dir("corpus").join(target)));
    let (mut panics, mut rejected) = (Vec::new(), Vec::new());
    for p in &paths {
        let data = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        match catch_unwind(AssertUnwindSafe(|| run(&data))) {
            Ok(outcome) => {
                let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                if let (true, Err(e)) = (name.starts_with("ok-"), outcome) {
                    rejected.push(format!("{}: {e}", p.display()));
                }
            }
            Err(cause) => {
                let msg = cause
                    .downcast_ref::<String>()
                    .map(String::as_str)
                    .or_else(|| cause.downcast_ref::<&str>().copied())
                    .unwrap_or("(no message)");
                panics.push(format!("{}: {msg}", p.display()));
            }
        }
    }
    (paths.len(), panics, rejected)
}

fn check(target: &str) {
    let run = TARGETS
        .iter()
        .find(|(t, _)| *t == target)
        .expect("a known target")
        .1;
    let (n, panics, rejected) = replay(target, run);
    assert!(
        n > 0,
        "fuzz/seeds/{target} and fuzz/corpus/{target} are empty"
    );
    assert!(
        panics.is_empty(),
        "{target}: panics on\n{}",
        panics.join("\n")
    );
    assert!(
        rejected.is_empty(),
        "{target}: ok-* seeds rejected\n{}",
        rejected.join("\n")
    );
    let oks = files(&fuzz_dir("seeds").join(target))
        .iter()
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("ok-"))
        })
        .count();
    assert!(oks > 0, "fuzz/seeds/{target} holds no ok-* seed");
}

#[test]
fn bvh_corpus_replays_without_a_panic() {
    check("bvh");
}

#[test]
fn asf_amc_corpus_replays_without_a_panic() {
    check("asf_amc");
}

#[test]
fn csv_corpus_replays_without_a_panic() {
    check("csv");
}

#[test]
fn pack_corpus_replays_without_a_panic() {
    check("pack");
}

/// Every target named in `fuzz/Cargo.toml` is replayed here, and every corpus folder belongs to
/// a target.
#[test]
fn every_fuzz_target_has_a_replayed_corpus() {
    let manifest = std::fs::read_to_string(fuzz_dir("Cargo.toml")).expect("fuzz/Cargo.toml");
    let bins: Vec<&str> = manifest
        .lines()
        .filter_map(|l| l.strip_prefix("name = \""))
        .filter_map(|l| l.strip_suffix('"'))
        .filter(|n| *n != "morphmatch-fuzz")
        .collect();
    let mut known: Vec<&str> = TARGETS.iter().map(|(t, _)| *t).collect();
    let mut bins_sorted = bins.clone();
    known.sort_unstable();
    bins_sorted.sort_unstable();
    assert_eq!(
        known, bins_sorted,
        "fuzz targets and replayed targets differ"
    );
    for sub in ["seeds", "corpus"] {
        for dir in files_or_dirs(&fuzz_dir(sub)) {
            let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or("");
            assert!(
                known.contains(&name),
                "fuzz/{sub}/{name} belongs to no target"
            );
        }
    }
}

fn files_or_dirs(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.map(|e| e.expect("a readable entry").path())
                .filter(|p| p.is_dir())
                .collect()
        })
        .unwrap_or_default()
}
