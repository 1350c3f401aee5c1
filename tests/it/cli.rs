//! The binary: `info`, `features`, `convert` on real files, exit codes and error lines.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_morphmatch"))
}

fn data(rel: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data")).join(rel)
}

#[test]
fn info_reports_and_fails_with_2_on_a_bad_file() {
    let out = bin()
        .arg("info")
        .arg(data("cmu-demo/01_14.bvh"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(
        s.contains("format: bvh") && s.contains("joints: 31") && s.contains("frames: 2339"),
        "{s}"
    );
    let bad = std::env::temp_dir().join(format!("mm-bad-{}.bvh", std::process::id()));
    std::fs::write(&bad, "HIERARCHY\nROOT\n").unwrap();
    let out = bin()
        .arg("info")
        .arg(data("cmu-demo/01_14.bvh"))
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8(out.stderr).unwrap();
    assert_eq!(
        e,
        format!(
            "morphmatch: {}:2:5: expected a joint name, found end of line\n",
            bad.display()
        )
    );
    std::fs::remove_file(&bad).unwrap();
}

#[test]
fn convert_pipes_into_info_and_features() {
    let mut conv = bin()
        .arg("convert")
        .arg(data("asf-amc/cmu-walk/walk_01.amc"))
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let pipe = conv.stdout.take().unwrap();
    let out = bin()
        .args(["info", "--json", "-"])
        .stdin(pipe)
        .output()
        .unwrap();
    assert!(conv.wait().unwrap().success());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frames"], 343);
    assert_eq!(v["format"], "csv");
    let out = bin()
        .args(["features", "--json", "--frames", "128", "--epsilon", "10"])
        .arg(data("cmu-demo/02_04.bvh"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frames"], 128);
    let j = &v["joints"][0];
    assert_eq!(j["name"], "Hips");
    let m: f64 = j["features"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f[4].as_f64().unwrap())
        .sum();
    assert!((m - 1.0).abs() < 1e-5);
}

#[test]
fn kinect_layout_flag_and_relative_joint() {
    let f = std::fs::read_dir(data("msrc12/data"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "csv"))
        .unwrap();
    let out = bin()
        .args(["info", "--layout", "kinect20"])
        .arg(&f)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("joints: 20"));
    let out = bin().args(["info"]).arg(&f).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains(":1:1: expected a header line"));
    let out = bin()
        .args(["features", "--layout", "kinect20", "--relative-to", "Nose"])
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no joint named \"Nose\""));
}

#[test]
fn weights_file_overrides() {
    let w = std::env::temp_dir().join(format!("mm-w-{}.txt", std::process::id()));
    std::fs::write(&w, "# fingers down\nLThumb 0.1\n").unwrap();
    let out = bin()
        .arg("features")
        .arg(data("cmu-demo/01_14.bvh"))
        .arg("--weights")
        .arg(&w)
        .output()
        .unwrap();
    assert!(out.status.success());
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(
        s.lines()
            .any(|l| l.starts_with("LThumb:") && l.ends_with("weight 0.1")),
        "{s}"
    );
    assert!(s
        .lines()
        .any(|l| l.starts_with("Hips:") && l.ends_with("weight 1")));
    std::fs::write(&w, "Thumb 0.1\n").unwrap();
    let out = bin()
        .arg("features")
        .arg(data("cmu-demo/01_14.bvh"))
        .arg("--weights")
        .arg(&w)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_file(&w).unwrap();
}
