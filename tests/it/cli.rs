//! The binary: `info`, `features`, `convert` on real files, exit codes and error lines.

use std::process::Stdio;

use crate::fixtures::{bin, bundled, demo, files_in, shared};

#[test]
fn info_reports_and_fails_with_2_on_a_bad_file() {
    let out = bin().arg("info").arg(demo("01_14.bvh")).output().unwrap();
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
        .arg(demo("01_14.bvh"))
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
        .arg(bundled("asf-amc/cmu-walk/walk_01.amc"))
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
        .arg(demo("02_04.bvh"))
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
#[ignore = "needs ../shared/data (research-only corpora)"]
fn kinect_layout_flag_reads_msrc12_and_a_missing_joint_is_refused() {
    let f = files_in(&shared("msrc12/data"), "csv").remove(0);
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
fn a_weights_file_overrides_joint_weights_and_a_bad_name_is_refused() {
    let w = std::env::temp_dir().join(format!("mm-w-{}.txt", std::process::id()));
    std::fs::write(&w, "# fingers down\nLThumb 0.1\n").unwrap();
    let out = bin()
        .arg("features")
        .arg(demo("01_14.bvh"))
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
        .arg(demo("01_14.bvh"))
        .arg("--weights")
        .arg(&w)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_file(&w).unwrap();
}

#[test]
fn info_rounds_the_rate_for_people_and_json_keeps_it() {
    // The recording's time column is in steps of 0.008333 s: a mean rate of 119.99999883...
    let rec = crate::fixtures::demo_data("recording.csv");
    let out = bin().arg("info").arg(&rec).output().unwrap();
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(s.contains("  fps: 120\n"), "{s}");
    let out = bin().args(["info", "--json"]).arg(&rec).output().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let fps = v["fps"].as_f64().unwrap();
    assert!((fps - 120.0).abs() < 1e-5 && fps != 120.0, "{v}");
    assert_eq!(v["duration_s"].to_string(), "34.375");
}

#[test]
fn event_json_numbers_are_the_shortest_text_of_their_value() {
    let out = bin()
        .args(["spot", "--json", "--templates"])
        .arg(crate::fixtures::demo_data("demo.mmpk"))
        .arg(crate::fixtures::demo_data("recording.csv"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.lines().count() >= 20, "{text}");
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        for k in ["distance", "ratio", "scale"] {
            // The f32's own shortest decimal: it reads back to the same f32, and no shorter
            // text does.
            let t = v[k].to_string();
            let x: f32 = t.parse().unwrap();
            assert_eq!(t.trim_end_matches(".0"), x.to_string(), "{k} in {line}");
        }
        for k in ["window_start_s", "window_end_s", "time_s"] {
            let t = v[k].to_string();
            let decimals = t.split_once('.').map_or(0, |(_, d)| d.len());
            assert!(decimals <= 6, "{k} in {line}");
        }
    }
    assert!(text.contains("\"scale\":0.8,"), "{text}");
}

#[test]
fn an_asf_given_as_motion_names_its_amc() {
    let out = bin()
        .arg("info")
        .arg(bundled("asf-amc/cmu-walk/walk.asf"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8(out.stderr).unwrap();
    assert!(
        e.contains("walk.asf: this is an ASF skeleton, not motion: give its AMC motion file: ")
            && e.contains("walk_01.amc"),
        "{e}"
    );
}
