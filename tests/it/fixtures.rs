//! Fixtures of every module: the binary, paths to the bundled data (`data/`) and to the shared
//! research corpora (`../shared/data`), temporary folders, the demo manifest and the seeded
//! random number generator.
//!
//! Tests on bundled data run everywhere. Tests that need `../shared/data` (MSRC-12, UCR,
//! `asf-amc/endorphin`, the whole CMU set and its benchmark manifest) are marked
//! `#[ignore = "needs ../shared/data (research-only corpora)"]` and run with
//! `cargo test -- --ignored` beside that folder; [`shared`] fails such a test loudly when the
//! folder is absent.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The `morphmatch` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_morphmatch"))
}

/// Wait for `child` as `wait_with_output` does, for at most `secs` seconds: past that it is
/// killed and the test fails with what it wrote to stderr (a session that waits for frames that
/// never come fails instead of hanging).
pub fn wait_at_most(mut child: std::process::Child, secs: u64) -> std::process::Output {
    use std::io::Read;
    let drain = |r: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            if let Some(mut r) = r {
                let _ = r.read_to_end(&mut v);
            }
            v
        })
    };
    let out = drain(
        child
            .stdout
            .take()
            .map(|r| Box::new(r) as Box<dyn Read + Send>),
    );
    let err = drain(
        child
            .stderr
            .take()
            .map(|r| Box::new(r) as Box<dyn Read + Send>),
    );
    let until = std::time::Instant::now() + std::time::Duration::from_secs(secs);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if std::time::Instant::now() >= until {
            let _ = child.kill();
            let _ = child.wait();
            let err = err.join().unwrap_or_default();
            panic!(
                "still running after {secs} s, killed; its stderr:\n{}",
                String::from_utf8_lossy(&err)
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    std::process::Output {
        status,
        stdout: out.join().unwrap_or_default(),
        stderr: err.join().unwrap_or_default(),
    }
}

/// A file or folder of the bundled data (`data/`): `cmu-demo/`, `demo/`, `asf-amc/cmu-walk/`,
/// `mocap6/`.
pub fn bundled(rel: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data")).join(rel)
}

/// A bundled CMU clip (`data/cmu-demo`).
pub fn demo(rel: &str) -> PathBuf {
    bundled("cmu-demo").join(rel)
}

/// A file of the bundled demo (`data/demo`: its pack, recording and truth).
pub fn demo_data(rel: &str) -> PathBuf {
    bundled("demo").join(rel)
}

/// A file or folder of the shared corpora (`../shared/data`), for the ignored tests; panics,
/// naming the path, when it is absent.
pub fn shared(rel: &str) -> PathBuf {
    let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data")).join(rel);
    assert!(
        p.exists(),
        "{} is missing: this test needs the research-only corpora of ../shared/data beside the \
         checkout",
        p.display()
    );
    p
}

/// The files of `dir` with extension `ext`, sorted.
pub fn files_in(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

/// Every `.bvh` file under `dir`, recursively, sorted.
pub fn bvh_tree(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            out.extend(bvh_tree(&p));
        } else if p.extension().is_some_and(|e| e == "bvh") {
            out.push(p);
        }
    }
    out
}

/// A temporary folder of this test process named after `name`, created if absent (kept as is
/// otherwise: tests of one module may share it).
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mm-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// [`temp_dir`], emptied first.
pub fn fresh_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The seeded random number generator of the tests: the same `seed`, the same values.
pub fn rng(seed: u64) -> fastrand::Rng {
    fastrand::Rng::with_seed(seed)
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

/// A pseudo-terminal pair whose descriptors children do not inherit (serialport opens them
/// without close-on-exec; a child holding the board's end would keep the port from going away).
pub fn pty_pair() -> (serialport::TTYPort, serialport::TTYPort) {
    use nix::fcntl::{fcntl, FcntlArg, FdFlag};
    use std::os::fd::AsRawFd;
    let (a, b) = serialport::TTYPort::pair().unwrap();
    for fd in [a.as_raw_fd(), b.as_raw_fd()] {
        fcntl(fd, FcntlArg::F_SETFD(FdFlag::FD_CLOEXEC)).unwrap();
    }
    (a, b)
}
