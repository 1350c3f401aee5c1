//! `watch`: stdin end to end (a pack from a manifest over the bundled clips, `convert` output
//! piped in), event lines as JSON, and a bad line in the middle counted and skipped.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::fixtures::demo;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_morphmatch"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mm-watch-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// A pack of walks, runs and jumps of the bundled clips.
fn pack(name: &str) -> PathBuf {
    let m = tmp(&format!("{name}.csv"));
    crate::fixtures::write_demo_manifest(&m);
    let p = tmp(&format!("{name}.mmpk"));
    let out = bin()
        .args(["templates", "build", "--manifest"])
        .arg(&m)
        .arg("-o")
        .arg(&p)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    p
}

/// `convert`'s CSV of a bundled clip, as lines.
fn csv(clip: &str) -> Vec<String> {
    let out = bin().arg("convert").arg(demo(clip)).output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

/// Run `watch` on `lines` written to its stdin; its stdout and stderr.
fn watch(pack: &Path, lines: &[String]) -> (String, String) {
    let mut child = bin()
        .args(["watch", "--input", "-", "--templates"])
        .arg(pack)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let text = lines.join("\n") + "\n";
    let writer = std::thread::spawn(move || stdin.write_all(text.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(out.status.success(), "exit {:?}: {err}", out.status.code());
    (String::from_utf8(out.stdout).unwrap(), err)
}

#[test]
fn stdin_events_are_json_lines_with_the_fields() {
    let p = pack("events");
    let lines = csv("07_01.bvh");
    let (out, err) = watch(&p, &lines);
    let events: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(!events.is_empty(), "no events; stderr: {err}");
    for e in &events {
        for f in ["label", "distance", "ratio", "scale", "template", "time_s"] {
            assert!(e.get(f).is_some(), "{f} missing in {e}");
        }
        assert_eq!(e["label"], "walk", "{e}");
    }
    let frames = lines.len() - 1;
    assert!(
        err.contains(&format!("{frames} frames, {} events", events.len()))
            && err.contains("0 bad lines")
            && err.contains("latency p50"),
        "{err}"
    );
}

#[test]
fn a_bad_line_in_stdin_is_counted_and_skipped() {
    let p = pack("bad-line");
    let mut lines = csv("07_01.bvh");
    let frames = lines.len() - 1;
    lines.insert(150, "garbage,1,2".to_string());
    let (out, err) = watch(&p, &lines);
    assert!(err.contains("1 bad lines"), "{err}");
    assert!(err.contains(&format!("{frames} frames")), "{err}");
    assert!(out.lines().count() > 0, "the run stopped: {err}");
    assert!(err.contains(":151:"), "the bad line's position: {err}");
}
