//! `templates record`: a scripted session on the bundled CMU recording (`data/record`), its
//! folder, a rebuild from that folder, `--extend`, the errors of a stream that ends early, a
//! session over a pseudo-terminal as a serial port, and `watch` firing on later repetitions; on
//! MSRC-12 (ignored), the automatic cuts of the user-dependent protocol's heads.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};

use crate::fixtures::{bin, bundled, fresh_dir, pty_pair, shared, wait_at_most};

fn session() -> PathBuf {
    bundled("record/session.csv")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `templates record` on the bundled session, two repetitions of each gesture, into `dir`.
fn record(dir: &Path, extra: &[&str]) -> (Output, PathBuf) {
    let pack = dir.join("gestures.mmpk");
    let out = bin()
        .args(["templates", "record", "--input"])
        .arg(session())
        .args(["--gesture", "jump", "--gesture", "punch", "--count", "2"])
        .args(["--background", "6", "-o"])
        .arg(&pack)
        .args(extra)
        .output()
        .unwrap();
    (out, pack)
}

/// The events of `watch` with `pack` on the bundled later repetitions: (label, time).
fn watch_later(pack: &Path) -> Vec<(String, f64)> {
    let out = bin()
        .args(["watch", "--templates"])
        .arg(pack)
        .arg("--input")
        .arg(bundled("record/later.csv"))
        .output()
        .unwrap();
    ok(&out)
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (
                v["label"].as_str().unwrap().to_string(),
                v["time_s"].as_f64().unwrap(),
            )
        })
        .collect()
}

/// Each gesture of `later.csv` fires during its repetition: from its start, 2 s before its end
/// (later-truth.csv), to 1 s after.
fn fires_on_later(pack: &Path) {
    let events = watch_later(pack);
    for (label, end) in [("jump", 3.4667), ("punch", 7.9667)] {
        assert!(
            events
                .iter()
                .any(|(l, e)| l == label && *e >= end - 2.0 && *e <= end + 1.0),
            "{label} ending at {end} s: {events:?}"
        );
    }
}

#[test]
fn a_scripted_session_is_cut_kept_and_built_and_the_folder_rebuilds_it() {
    let dir = fresh_dir("record-scripted");
    let (out, pack) = record(&dir, &[]);
    let report = ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("jump 2/2") && err.contains("punch 2/2"),
        "{err}"
    );
    // The separation table of `templates build`.
    assert!(report.contains("EMD (motion distance"), "{report}");
    let keep = dir.join("gestures.examples");
    let cuts = std::fs::read_to_string(keep.join("cuts.csv")).unwrap();
    let rows: Vec<Vec<&str>> = cuts
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let labels: Vec<&str> = rows.iter().map(|r| r[3]).collect();
    assert_eq!(labels, ["jump", "jump", "punch", "punch"], "{cuts}");
    // The repetitions of session.csv (make.sh): 2 s of motion from 1.5, 4.5, 8.5 and 11.5 s, at
    // 30 frames a second; a cut within a fifth of a second of each.
    for (r, start) in rows.iter().zip([1.5, 4.5, 8.5, 11.5]) {
        let (s, e): (f64, f64) = (r[1].parse().unwrap(), r[2].parse().unwrap());
        assert!((s / 30.0 - start).abs() <= 0.2, "{r:?}");
        assert!((e / 30.0 - (start + 2.0)).abs() <= 0.2, "{r:?}");
    }
    let truth = std::fs::read_to_string(keep.join("truth.csv")).unwrap();
    assert_eq!(truth.lines().count(), 5, "{truth}");
    // Each action point is its repetition's apex, inside its cut, with the cut's start.
    for (t, r) in truth.lines().skip(1).zip(&rows) {
        let f: Vec<f64> = t
            .split(',')
            .skip(1)
            .filter_map(|x| x.parse().ok())
            .collect();
        let (s, e): (f64, f64) = (r[1].parse().unwrap(), r[2].parse().unwrap());
        assert!(f.len() == 2 && (f[1] - s / 30.0).abs() < 1e-3, "{t} {r:?}");
        assert!(f[0] >= s / 30.0 && f[0] < e / 30.0, "{t} {r:?}");
    }
    let background = std::fs::read_to_string(keep.join("background.csv")).unwrap();
    assert!(background.contains("take-1.csv,"), "{background}");
    // README.txt's command rebuilds the same pack from the folder.
    let readme = std::fs::read_to_string(keep.join("README.txt")).unwrap();
    let line = readme
        .lines()
        .find(|l| l.trim_start().starts_with("morphmatch templates build"))
        .unwrap();
    let words: Vec<&str> = line.split_whitespace().collect();
    let again = dir.join("again.mmpk");
    let out = bin()
        .current_dir(&keep)
        .args(&words[1..words.len() - 1])
        .arg(&again)
        .output()
        .unwrap();
    ok(&out);
    assert_eq!(
        std::fs::read(&pack).unwrap(),
        std::fs::read(&again).unwrap(),
        "{line}"
    );
    fires_on_later(&pack);
    // The folder holds a take: recording into it again needs --extend.
    let (out, _) = record(&dir, &[]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--extend"));
}

#[test]
fn extend_adds_a_take_and_builds_from_both() {
    let dir = fresh_dir("record-extend");
    let (out, pack) = record(&dir, &[]);
    ok(&out);
    let plan = dir.join("plan.txt");
    std::fs::write(&plan, "# one more of each\njump 1\npunch 1\n").unwrap();
    let out = bin()
        .args(["templates", "record", "--input"])
        .arg(bundled("record/later.csv"))
        .arg("--plan")
        .arg(&plan)
        .args(["--background", "3", "--extend"])
        .arg(&pack)
        .output()
        .unwrap();
    ok(&out);
    let keep = dir.join("gestures.examples");
    assert!(keep.join("take-2.csv").exists());
    let truth = std::fs::read_to_string(keep.join("truth.csv")).unwrap();
    assert_eq!(
        truth
            .lines()
            .filter(|l| l.starts_with("take-2.csv"))
            .count(),
        2,
        "{truth}"
    );
    let shown = ok(&bin()
        .args(["templates", "show", "--json"])
        .arg(&pack)
        .output()
        .unwrap());
    let v: serde_json::Value = serde_json::from_str(&shown).unwrap();
    // Three examples of each label now (two from the first take, one from the second).
    assert_eq!(v["templates"].as_array().unwrap().len(), 6, "{shown}");
    fires_on_later(&pack);
}

#[test]
fn a_stream_that_ends_early_is_an_error_naming_what_was_cut() {
    let dir = fresh_dir("record-short");
    let pack = dir.join("p.mmpk");
    let out = bin()
        .args(["templates", "record", "--input"])
        .arg(session())
        .args(["--gesture", "jump", "--count", "9", "-o"])
        .arg(&pack)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("jump ") && err.contains("/9"), "{err}");
    assert!(!pack.exists());
    let out = bin()
        .args(["templates", "record", "--input"])
        .arg(session())
        .args(["--gesture", "a,b", "-o"])
        .arg(&pack)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let out = bin()
        .args(["templates", "record", "--input"])
        .arg(session())
        .args([
            "--gesture",
            "a",
            "--gesture",
            "b",
            "--count",
            "1",
            "--count",
            "2",
            "--count",
            "3",
            "-o",
        ])
        .arg(&pack)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("3 --count values for 2 gestures"));
}

#[test]
fn standard_input_is_live_with_prompts_a_countdown_and_a_bad_line_skipped() {
    let dir = fresh_dir("record-stdin");
    let pack = dir.join("gestures.mmpk");
    let mut child = bin()
        .args(["templates", "record", "--input", "-"])
        .args(["--gesture", "jump", "--gesture", "punch", "--count", "2"])
        .args(["--background", "6", "--countdown", "0.4", "-o"])
        .arg(&pack)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let text = std::fs::read_to_string(session()).unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        for (i, l) in text.lines().enumerate() {
            // In the walking after the repetitions: a frame lost inside one would change its
            // example (this is the bad line's test, not the examples').
            let line = if i == 450 { "not,a,frame" } else { l };
            if writeln!(stdin, "{line}").is_err() {
                break;
            }
        }
    });
    let out = wait_at_most(child, 300);
    let _ = writer.join();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    for said in [
        "stand still",
        "rest level",
        "gesture 1/2: jump",
        "go",
        "skipped",
        "jump 2/2",
        "punch 2/2",
    ] {
        assert!(err.contains(said), "no {said:?} in {err}");
    }
    fires_on_later(&pack);
}

#[test]
fn a_session_over_a_serial_port_makes_a_pack_that_fires_on_a_third_repetition() {
    use serialport::SerialPort;
    let dir = fresh_dir("record-serial");
    let (mut board, held) = pty_pair();
    let port = held.name().unwrap();
    let pack = dir.join("gestures.mmpk");
    let child = bin()
        .args(["templates", "record", "--serial", &port])
        .args(["--gesture", "jump", "--gesture", "punch", "--count", "2"])
        .args(["--background", "6", "--countdown", "0.4", "-o"])
        .arg(&pack)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let text = std::fs::read_to_string(session()).unwrap();
    // The board: a banner, then the session's header and frames; it writes while the port
    // takes them and stops when the other end is done.
    let writer = std::thread::spawn(move || {
        let _ = board.write_all(b"board v1 ready\r\n");
        for l in text.lines() {
            if board.write_all(format!("{l}\r\n").as_bytes()).is_err() {
                break;
            }
        }
        board
    });
    let out = wait_at_most(child, 300);
    drop(held);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    for prompt in [
        "stand still",
        "gesture 1/2: jump",
        "gesture 2/2: punch",
        "go",
        "punch 2/2",
    ] {
        assert!(err.contains(prompt), "no {prompt:?} in {err}");
    }
    drop(writer);
    fires_on_later(&pack);
}

#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn automatic_cuts_of_the_msrc12_user_protocol_heads() {
    let m = shared("msrc12");
    let files = crate::fixtures::files_in(&m.join("data"), "csv");
    let out = bin()
        .args([
            "eval-spot",
            "--protocol",
            "user",
            "--first",
            "2",
            "--cut",
            "auto",
        ])
        .arg("--truth")
        .arg(m.join("truth.csv"))
        .args(["--layout", "kinect20", "--json"])
        .args(&files)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_str(ok(&out).trim()).unwrap();
    let cuts = &v["cuts"];
    let (n, hits) = (
        cuts["cuts"].as_u64().unwrap(),
        cuts["hits"].as_u64().unwrap(),
    );
    // One cut per example asked for at most (70 recordings, 2 each), most of them found, and
    // most of those around their truth point (114 of 131 when measured); the trigger built from
    // them at 0.724 when measured, against 0.864 from the truth points.
    assert!((110..=140).contains(&n), "{v}");
    assert!(hits * 100 >= n * 82, "{v}");
    let f1 = v["macro"]["f1"].as_f64().unwrap();
    assert!(f1 > 0.65, "{v}");
}
