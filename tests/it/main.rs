//! The integration test binary: reading the real corpus, malformed input, round trips, the CLI,
//! retrieval, evaluation and classification.

mod cli;
mod evaluation;
mod formats;
mod retrieval;
mod spot_eval;
mod spotting;
mod templates;
mod watch;

/// Shared fixtures of the modules above.
mod fixtures {
    use std::path::{Path, PathBuf};

    /// A bundled clip (`data/cmu-demo`).
    pub fn demo(rel: &str) -> PathBuf {
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data/cmu-demo")).join(rel)
    }

    /// Write a manifest of two walks, two runs and two jumps of the bundled clips to `path`.
    pub fn write_demo_manifest(path: &Path) {
        let rows = [
            ("07_01.bvh", 0, 150, "walk"),
            ("08_01.bvh", 0, 150, "walk"),
            ("09_01.bvh", 0, 140, "run"),
            ("09_02.bvh", 0, 130, "run"),
            ("02_04.bvh", 0, 240, "jump"),
            ("02_04.bvh", 240, 480, "jump"),
        ];
        let mut text = String::from("file,start_frame,end_frame,label\n");
        for (f, s, e, l) in rows {
            text.push_str(&format!("{},{s},{e},{l}\n", demo(f).display()));
        }
        std::fs::write(path, text).unwrap();
    }
}
