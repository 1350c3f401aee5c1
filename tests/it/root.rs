//! The moving root and body-relative units: CMU clips re-rooted under a static root bone (as
//! game engines and animation tools export them) and rescaled to other units rank alike; `info`
//! names the moving root; `eval` with the defaults runs on clips of 20 to 600 frames.
//!
//! The two BVH rewrites below are the test's generators: [`reroot`] puts a static bone `Root`
//! (offset and channels all zero) above the hips, [`rescale`] multiplies every offset and
//! position channel by a factor.

use std::path::{Path, PathBuf};

use morphmatch::io::formats::bvh;
use morphmatch::retrieval::metric::root_velocity;

use crate::fixtures::{bin, demo, fresh_dir, shared};

/// CMU's BVH units are the ASF's `length 0.45` inches: this factor turns them into centimetres.
const TO_CM: f64 = 2.54 / 0.45;

/// `text` (a BVH file whose first root is `ROOT Hips`) with a static root bone above the hips.
pub fn reroot(text: &str) -> String {
    reroot_turned(text, 0.0)
}

/// As [`reroot`], the static bone turned `yaw` degrees about the vertical: the whole motion
/// faces another way.
pub fn reroot_turned(text: &str, yaw: f32) -> String {
    let mut out = String::with_capacity(text.len() * 2);
    let mut in_motion = false;
    let mut after_frame_time = false;
    let mut rooted = false;
    for line in text.lines() {
        let t = line.trim();
        if !rooted && t.starts_with("ROOT ") {
            out.push_str("ROOT Root\n{\n\tOFFSET 0.00000 0.00000 0.00000\n");
            out.push_str(
                "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n",
            );
            out.push_str(&format!("\tJOINT {}\n", &t[5..]));
            rooted = true;
            continue;
        }
        if t == "MOTION" {
            out.push_str("}\nMOTION\n");
            in_motion = true;
            continue;
        }
        if in_motion && t.starts_with("Frame Time:") {
            out.push_str(line);
            out.push('\n');
            after_frame_time = true;
            continue;
        }
        if after_frame_time && !t.is_empty() {
            out.push_str(&format!("0 0 0 0 {yaw} 0 "));
        }
        out.push_str(line);
        out.push('\n');
    }
    assert!(rooted && after_frame_time, "not a BVH text with a ROOT");
    out
}

/// `text` (a BVH file) with every OFFSET and position channel multiplied by `f`.
pub fn rescale(text: &str, f: f64) -> String {
    let mut position = Vec::new();
    let mut out = String::with_capacity(text.len() * 2);
    let mut frames = false;
    let scale = |v: &str| format!("{:.6}", v.parse::<f64>().unwrap() * f);
    for line in text.lines() {
        let t = line.trim();
        let mut w = t.split_whitespace();
        match w.next() {
            Some("OFFSET") if !frames => {
                let v: Vec<String> = w.map(scale).collect();
                out.push_str(&format!("OFFSET {}\n", v.join(" ")));
            }
            Some("CHANNELS") if !frames => {
                for c in w.skip(1) {
                    position.push(c.ends_with("position"));
                }
                out.push_str(line);
                out.push('\n');
            }
            Some("Frame") if t.starts_with("Frame Time:") => {
                frames = true;
                out.push_str(line);
                out.push('\n');
            }
            Some(_) if frames => {
                let v: Vec<String> = t
                    .split_whitespace()
                    .zip(&position)
                    .map(|(v, &p)| if p { scale(v) } else { v.to_string() })
                    .collect();
                out.push_str(&v.join(" "));
                out.push('\n');
            }
            _ => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out
}

/// A copy of manifest `src`'s clips under `dir`, each rewritten by `f`, and the new manifest.
fn rewritten(src: &Path, dir: &Path, f: &dyn Fn(&str) -> String) -> PathBuf {
    let base = src.parent().unwrap();
    let text = std::fs::read_to_string(src).unwrap();
    let mut m = String::new();
    for (i, line) in text.lines().enumerate() {
        if i == 0 {
            m.push_str(line);
            m.push('\n');
            continue;
        }
        let (file, rest) = line.split_once(',').unwrap();
        let from = if Path::new(file).is_absolute() {
            PathBuf::from(file)
        } else {
            base.join(file)
        };
        let to = dir.join(format!("{i}.bvh"));
        std::fs::write(&to, f(&std::fs::read_to_string(&from).unwrap())).unwrap();
        m.push_str(&format!("{},{rest}\n", to.display()));
    }
    let p = dir.join("manifest.csv");
    std::fs::write(&p, m).unwrap();
    p
}

/// `eval --json` of `manifest` with `args`: per metric, mAP and the 11 precisions.
fn eval(manifest: &Path, args: &[&str]) -> serde_json::Value {
    let out = bin()
        .args(["eval", "--json", "--manifest"])
        .arg(manifest)
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn map(v: &serde_json::Value, metric: &str) -> f64 {
    v["metrics"][metric]["map"].as_f64().unwrap()
}

/// Segments of the bundled clips, two a clip.
fn bundled_manifest(dir: &Path) -> PathBuf {
    let mut m = String::from("file,start_frame,end_frame,label\n");
    for (f, l) in [
        ("07_01.bvh", "walk"),
        ("08_01.bvh", "walk"),
        ("09_01.bvh", "run"),
        ("09_02.bvh", "run"),
        ("02_04.bvh", "jump"),
        ("02_09.bvh", "swordplay"),
    ] {
        for (s, e) in [(0, 64), (64, 128)] {
            m.push_str(&format!("{},{s},{e},{l}\n", demo(f).display()));
        }
    }
    let p = dir.join("m.csv");
    std::fs::write(&p, m).unwrap();
    p
}

#[test]
fn info_names_the_moving_root_under_a_static_root_bone() {
    let dir = fresh_dir("root-info");
    let f = dir.join("rerooted.bvh");
    std::fs::write(
        &f,
        reroot(&std::fs::read_to_string(demo("07_01.bvh")).unwrap()),
    )
    .unwrap();
    let run = |extra: &[&str]| {
        let out = bin().arg("info").args(extra).arg(&f).output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let text = run(&[]);
    assert!(
        text.contains("translation (kept apart): Root Hips"),
        "{text}"
    );
    assert!(
        text.contains("moving root: Hips (body height 15.7"),
        "{text}"
    );
    assert!(run(&["--root", "Root"]).contains("moving root: Root"));
    let out = bin()
        .args(["info", "--root", "LeftLeg"])
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8(out.stderr).unwrap();
    assert!(e.contains("\"LeftLeg\" has no translation channels"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn root_velocity_is_the_same_under_a_turned_static_root_and_in_centimetres() {
    let text = std::fs::read_to_string(demo("07_01.bvh")).unwrap();
    let v = |t: &str| {
        let c = bvh::parse_str(t, "t.bvh").unwrap();
        root_velocity(&c, None, 1.0).unwrap()
    };
    let base = v(&text);
    for (what, other) in [
        ("turned 90", v(&reroot_turned(&text, 90.0))),
        ("turned -135", v(&reroot_turned(&text, -135.0))),
        ("in centimetres", v(&rescale(&text, TO_CM))),
    ] {
        assert_eq!(other.len(), base.len());
        for (f, (a, b)) in base.iter().zip(&other).enumerate() {
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() < 1e-3, "{what}, frame {f}: {a:?} {b:?}");
            }
        }
    }
}

#[test]
fn a_static_root_bone_and_other_units_rank_alike() {
    let dir = fresh_dir("root-alike");
    let m = bundled_manifest(&dir);
    let (d1, d2) = (dir.join("rerooted"), dir.join("cm"));
    std::fs::create_dir_all(&d1).unwrap();
    std::fs::create_dir_all(&d2).unwrap();
    let rerooted = rewritten(&m, &d1, &reroot);
    let cm = rewritten(&m, &d2, &|t| rescale(t, TO_CM));
    let args = ["--metrics", "emd,dtw"];
    let (a, b, c) = (eval(&m, &args), eval(&rerooted, &args), eval(&cm, &args));
    for metric in ["emd", "dtw"] {
        let (x, y, z) = (map(&a, metric), map(&b, metric), map(&c, metric));
        assert!(
            (x - y).abs() < 1e-3 && (x - z).abs() < 1e-3,
            "{metric}: {x} {y} {z}"
        );
    }
    // The velocity counts: without it the ranking differs.
    let off = eval(&m, &["--metrics", "emd", "--no-root-velocity"]);
    assert_ne!(a["metrics"]["emd"]["map"], off["metrics"]["emd"]["map"]);
    assert_eq!(off["protocol"]["root_velocity"], serde_json::Value::Null);
    assert_eq!(a["protocol"]["root_velocity"]["scale"], 300.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn eval_runs_with_the_defaults_on_clips_of_20_to_600_frames() {
    let dir = fresh_dir("root-short");
    let mut m = String::from("file,start_frame,end_frame,label\n");
    for (f, l) in [("02_09.bvh", "swordplay"), ("01_14.bvh", "climb")] {
        for (s, e) in [(0, 20), (100, 160), (300, 600), (400, 1000)] {
            m.push_str(&format!("{},{s},{e},{l}\n", demo(f).display()));
        }
    }
    let p = dir.join("m.csv");
    std::fs::write(&p, m).unwrap();
    let out = bin().args(["eval", "--manifest"]).arg(&p).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("Uniform Scaling's query: 20 frames, the shortest clip's length"),
        "{text}"
    );
    let v = eval(&p, &[]);
    assert_eq!(v["protocol"]["us_query"], 20);
    for metric in ["emd", "dtw", "us"] {
        assert!((0.0..=1.0).contains(&map(&v, metric)), "{metric}: {v}");
    }
    // Asked for explicitly, a query longer than a clip is an error that names the flag.
    let out = bin()
        .args(["eval", "--metrics", "us", "--us-query", "128", "--manifest"])
        .arg(&p)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8(out.stderr).unwrap();
    assert!(
        e.contains("20 frames, fewer than Uniform Scaling's query of 128 (--us-query 20"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The CMU benchmark, its clips in centimetres and under a static root bone: the same mAP.
#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn cmu_benchmark_rerooted_and_in_centimetres_keeps_its_map() {
    let m = shared("cmu/benchmark.csv");
    let dir = fresh_dir("root-benchmark");
    let (d1, d2) = (dir.join("rerooted"), dir.join("cm"));
    std::fs::create_dir_all(&d1).unwrap();
    std::fs::create_dir_all(&d2).unwrap();
    let rerooted = rewritten(&m, &d1, &reroot);
    let cm = rewritten(&m, &d2, &|t| rescale(t, TO_CM));
    let args = ["--metrics", "emd"];
    let (a, b, c) = (eval(&m, &args), eval(&rerooted, &args), eval(&cm, &args));
    let (x, y, z) = (map(&a, "emd"), map(&b, "emd"), map(&c, "emd"));
    assert!(
        (x - y).abs() <= 0.01 && (x - z).abs() <= 0.01,
        "{x} {y} {z}"
    );
    assert!(x >= 0.90, "{a}");
    std::fs::remove_dir_all(&dir).unwrap();
}
