//! `templates build`, `show` and `segments`: packs from a manifest over the bundled clips and
//! from MSRC-12 action points (`../shared/data`), what `show` prints, a corrupted pack's error,
//! and a manifest from the bundled mocap6 frame labels.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::fixtures::{bin, bundled, shared, temp_dir};

fn tmp(name: &str) -> PathBuf {
    temp_dir("templates").join(name)
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    serde_json::from_str(&ok(out)).unwrap()
}

/// A manifest of two walks, two runs and two jumps of the bundled clips.
fn demo_manifest() -> PathBuf {
    let m = tmp("demo.csv");
    crate::fixtures::write_demo_manifest(&m);
    m
}

/// `spot --json` over a bundled clip: the events and stderr.
fn spot(pack: &Path, flags: &[&str]) -> (String, String) {
    let out = bin()
        .args(["spot", "--json"])
        .args(flags)
        .arg("--templates")
        .arg(pack)
        .arg(crate::fixtures::demo("02_04.bvh"))
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = |b: Vec<u8>| String::from_utf8(b).unwrap();
    (text(out.stdout), text(out.stderr))
}

#[test]
fn a_pack_records_its_matcher_settings_and_a_flag_that_overrides_one_says_so() {
    let recorded = tmp("recorded.mmpk");
    let plain = tmp("plain.mmpk");
    for (pack, flags) in [
        (
            &recorded,
            &["--hop", "4", "--budget", "1800", "--no-compete"][..],
        ),
        (&plain, &[][..]),
    ] {
        ok(&bin()
            .args(["templates", "build", "--manifest"])
            .arg(demo_manifest())
            .args(flags)
            .arg("-o")
            .arg(pack)
            .output()
            .unwrap());
    }
    let shown = json(
        &bin()
            .args(["templates", "show", "--json"])
            .arg(&recorded)
            .output()
            .unwrap(),
    );
    let st = &shown["settings"];
    assert_eq!(
        (
            st["hop"].as_u64(),
            st["budget"].as_u64(),
            st["compete"].as_bool()
        ),
        (Some(4), Some(1800), Some(false))
    );
    // Without flags, spot runs with the recorded settings: the events of the defaults' pack
    // given the same flags by hand, and nothing on stderr about settings.
    let (events, err) = spot(&recorded, &[]);
    assert!(!err.contains("the pack records"), "{err}");
    let (by_hand, _) = spot(&plain, &["--hop", "4", "--budget", "1800", "--no-compete"]);
    assert!(!events.is_empty());
    assert_eq!(events, by_hand);
    assert_ne!(
        events,
        spot(&plain, &[]).0,
        "the settings make a difference here"
    );
    // A flag equal to the recorded setting says nothing; one that changes it, one line.
    let (_, err) = spot(&recorded, &["--hop", "4"]);
    assert!(!err.contains("the pack records"), "{err}");
    let (overridden, err) = spot(&recorded, &["--hop", "2", "--compete"]);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("the pack records"))
        .collect();
    let name = recorded.display();
    assert_eq!(
        lines,
        [
            format!("morphmatch: {name}: competition: the pack records --no-compete, the flag gives --compete"),
            format!("morphmatch: {name}: hop: the pack records 4, the flag gives --hop 2"),
        ],
        "{err}"
    );
    assert_eq!(overridden, spot(&plain, &["--budget", "1800"]).0);
}

#[test]
fn a_version_1_pack_is_read_with_the_settings_it_was_used_with() {
    // The bundled pack in version 1: the same bytes without the settings section.
    let v2 = std::fs::read(crate::fixtures::demo_data("demo.mmpk")).unwrap();
    let section = usize::from(u16::from_le_bytes([v2[24], v2[25]])) + 2;
    let mut v1 = v2[..24].to_vec();
    v1[4..6].copy_from_slice(&1u16.to_le_bytes());
    v1.extend_from_slice(&v2[24 + section..v2.len() - 4]);
    let crc = morphmatch::core::pack::checksum(&v1);
    v1.extend_from_slice(&crc.to_le_bytes());
    let path = tmp("version1.mmpk");
    std::fs::write(&path, &v1).unwrap();
    let text = ok(&bin()
        .args(["templates", "show"])
        .arg(&path)
        .output()
        .unwrap());
    assert!(
        text.contains("template pack v1")
            && text.contains(
                "matcher settings (version 1 records none: those it was used with): hop 2,"
            ),
        "{text}"
    );
    // A version 1 pack spots with the competition of its time (a 0.3 s hold, a third of
    // overlap), so the bundled pack spots alike when told so; a flag on a version 1 pack
    // overrides a default, not a recorded setting: no line.
    let rec = crate::fixtures::demo_data("recording.csv");
    let run = |pack: &Path, flags: &[&str]| {
        bin()
            .args(["spot", "--json"])
            .args(flags)
            .arg("--templates")
            .arg(pack)
            .arg(&rec)
            .output()
            .unwrap()
    };
    let (a, b) = (
        run(&path, &[]),
        run(
            &crate::fixtures::demo_data("demo.mmpk"),
            &["--hold", "0.3", "--overlap", "0.33333334"],
        ),
    );
    assert_eq!(a.stdout, b.stdout);
    assert!(!a.stdout.is_empty());
    let c = run(&path, &["--hop", "3"]);
    assert!(!String::from_utf8_lossy(&c.stderr).contains("the pack records"));
}

#[test]
fn build_from_a_manifest_then_show_it() {
    let pack = tmp("demo.mmpk");
    let built = json(
        &bin()
            .args([
                "templates",
                "build",
                "--json",
                "--per-label",
                "1",
                "--manifest",
            ])
            .arg(demo_manifest())
            .arg("-o")
            .arg(&pack)
            .args(["--threshold", "run=123.5"])
            .output()
            .unwrap(),
    );
    assert_eq!(built["examples"], 6);
    // `--per-label 1`: the medoid of each label's two examples.
    let t = built["templates"].as_array().unwrap();
    let labels: Vec<&str> = t.iter().map(|t| t["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["jump", "run", "walk"]);
    assert_eq!(t[1]["emd"]["threshold"], 123.5);
    assert_eq!(t[1]["emd"]["overridden"], true);
    // Two examples a label: the threshold is the one within distance (sigma 0).
    let w = &t[2]["emd"];
    assert_eq!(
        w["threshold"].as_f64().unwrap() as f32,
        w["within"]["mean"].as_f64().unwrap() as f32
    );
    assert!(t[0]["spring"]["threshold"].as_f64().unwrap() > 0.0);

    let shown = json(
        &bin()
            .args(["templates", "show", "--json"])
            .arg(&pack)
            .output()
            .unwrap(),
    );
    assert_eq!(shown["version"], 2);
    // No matcher flag: the pack records the defaults it was (or would be) calibrated with.
    let st = &shown["settings"];
    assert_eq!(
        (st["hop"].as_u64(), st["compete"].as_bool()),
        (Some(2), Some(true))
    );
    assert_eq!(
        (st["hold_frames"].as_u64(), st["budget"].as_u64()),
        (Some(60), Some(0))
    );
    assert_eq!(shown["fps"].as_f64().unwrap().round(), 120.0);
    assert_eq!(shown["epsilon"], 10.0);
    assert_eq!(shown["lambda"], 128.0);
    let joints = shown["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 31);
    assert_eq!(joints[0]["name"], "Hips");
    assert_eq!(joints[0]["kind"], "angle");
    let st = shown["templates"].as_array().unwrap();
    assert_eq!(st.len(), 3);
    for (s, b) in st.iter().zip(t) {
        assert_eq!(s["label"], b["label"]);
        assert_eq!(s["threshold"], b["emd"]["threshold"]);
        assert_eq!(s["frames"], b["frames"]);
        let kp: u64 = s["key_points"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .sum();
        assert_eq!(kp, b["key_points"].as_u64().unwrap());
        assert_eq!(s["spring_frames"], b["frames"]);
    }
    let text = ok(&bin()
        .args(["templates", "show"])
        .arg(&pack)
        .output()
        .unwrap());
    assert!(text.contains("template pack v2"), "{text}");
    assert!(
        text.contains("matcher settings: hop 2, scales 0.8,1,1.25, competition on (hold 60 frames"),
        "{text}"
    );
    assert!(text.contains("31 joints, 3 templates"), "{text}");
    assert!(
        text.contains("RightHand") && text.contains("threshold 123.5000"),
        "{text}"
    );
    let table = ok(&bin()
        .args(["templates", "build", "--per-label", "1", "--manifest"])
        .arg(demo_manifest())
        .arg("-o")
        .arg(&pack)
        .output()
        .unwrap());
    assert!(
        table.contains("3 templates from 6 examples") && table.contains("betw<=thr"),
        "{table}"
    );
}

#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn build_from_msrc12_action_points_of_two_recordings() {
    let dir = shared("msrc12/data");
    let pack = tmp("msrc.mmpk");
    let built = json(
        &bin()
            .args([
                "templates",
                "build",
                "--json",
                "--layout",
                "kinect20",
                "--truth",
            ])
            .arg(shared("msrc12/truth.csv"))
            .arg(dir.join("P1_1_1_p06.csv"))
            .arg(dir.join("P1_1_2_p06.csv"))
            .arg("-o")
            .arg(&pack)
            .output()
            .unwrap(),
    );
    let t = built["templates"].as_array().unwrap();
    let mut labels: Vec<&str> = t.iter().map(|t| t["label"].as_str().unwrap()).collect();
    assert_eq!(labels.len(), 6, "three templates a label");
    labels.dedup();
    assert_eq!(labels, ["G1", "G2"]);
    // About ten repetitions a recording, each an example.
    for x in t {
        let n = x["label_examples"].as_u64().unwrap();
        assert!((8..=14).contains(&n), "{x}");
        // Three templates of ten examples: each holds the examples nearest it.
        assert!(
            (1..n).contains(&x["emd"]["within"]["n"].as_u64().unwrap()),
            "{x}"
        );
        assert_eq!(
            x["emd"]["between"]["n"].as_u64().unwrap() as usize,
            built["examples"].as_u64().unwrap() as usize - n as usize
        );
        // 1.25 s of a 30 Hz recording.
        let f = x["frames"].as_u64().unwrap();
        assert!((32..=40).contains(&f), "{x}");
    }
    // Positions in metres: the linear defaults, positions relative to HipCenter.
    assert_eq!(built["epsilon"].as_f64().unwrap() as f32, 0.05);
    assert_eq!(built["lambda"].as_f64().unwrap() as f32, 0.3);
    let shown = json(
        &bin()
            .args(["templates", "show", "--json"])
            .arg(&pack)
            .output()
            .unwrap(),
    );
    let joints = shown["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 20);
    assert!(joints.iter().all(|j| j["kind"] == "linear"));
    // HipCenter is the reference: constant zero, one or two key points.
    let hip = shown["templates"][0]["key_points"][0].as_u64().unwrap();
    assert!(hip <= 2, "{shown}");
}

#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn build_sets_thresholds_on_the_recordings_and_first_k_takes_the_first_points() {
    let dir = shared("msrc12/data");
    let files = [
        "P1_1_1_p06.csv",
        "P1_1_2_p06.csv",
        "P2_2_1_p05.csv",
        "P2_2_2_p05.csv",
    ];
    let build = |pack: &Path, extra: &[&str]| {
        let mut c = bin();
        c.args(["templates", "build", "--json", "--layout", "kinect20"])
            .args(extra)
            .arg("--truth")
            .arg(shared("msrc12/truth.csv"))
            .args(files.iter().map(|f| dir.join(f)))
            .arg("-o")
            .arg(pack);
        json(&c.output().unwrap())
    };
    let show = |pack: &Path| {
        json(
            &bin()
                .args(["templates", "show", "--json"])
                .arg(pack)
                .output()
                .unwrap(),
        )
    };
    // --first 2: two examples from each recording, four a label, three templates a label.
    let pack = tmp("first2.mmpk");
    let built = build(&pack, &["--first", "2"]);
    assert_eq!(built["examples"].as_u64(), Some(8), "{built}");
    assert_eq!(built["templates"].as_array().unwrap().len(), 6);
    let d = &built["decision"];
    assert_eq!(d["streams"].as_u64(), Some(4), "{built}");
    let shown = show(&pack);
    for (t, s) in d["templates"]
        .as_array()
        .unwrap()
        .iter()
        .zip(shown["templates"].as_array().unwrap())
    {
        // Two people, two examples each of G1 and G2: three other examples of its label in the
        // training stretches, enough without synthetic ones.
        let e = &t["emd"];
        assert_eq!(
            e["positives"].as_u64().unwrap() + e["missed"].as_u64().unwrap(),
            3,
            "{t}"
        );
        assert_eq!(e["synthetic"].as_u64(), Some(0), "{t}");
        assert_eq!(
            s["threshold"].as_f64().unwrap() as f32,
            t["emd"]["threshold"].as_f64().unwrap() as f32
        );
        assert_eq!(
            s["spring_threshold"].as_f64().unwrap() as f32,
            t["spring"]["threshold"].as_f64().unwrap() as f32
        );
    }
    // --no-calibrate: the pack holds the example-based thresholds.
    let plain = tmp("uncalibrated.mmpk");
    let built = build(&plain, &["--no-calibrate"]);
    assert!(built["decision"].is_null(), "{built}");
    let shown = show(&plain);
    for (t, s) in built["templates"]
        .as_array()
        .unwrap()
        .iter()
        .zip(shown["templates"].as_array().unwrap())
    {
        assert_eq!(
            s["threshold"].as_f64().unwrap() as f32,
            t["emd"]["threshold"].as_f64().unwrap() as f32
        );
    }
}

#[test]
fn a_corrupted_truncated_or_foreign_pack_exits_2_with_a_clear_error() {
    let pack = tmp("corrupt.mmpk");
    ok(&bin()
        .args(["templates", "build", "--manifest"])
        .arg(demo_manifest())
        .arg("-o")
        .arg(&pack)
        .output()
        .unwrap());
    let mut bytes = std::fs::read(&pack).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&pack, &bytes).unwrap();
    let out = bin()
        .args(["templates", "show"])
        .arg(&pack)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8(out.stderr).unwrap();
    let prefix = format!(
        "morphmatch: {}: checksum mismatch: stored 0x",
        pack.display()
    );
    assert!(
        e.starts_with(&prefix) && e.ends_with("(corrupt or truncated)\n"),
        "{e}"
    );
    std::fs::write(&pack, &bytes[..10]).unwrap();
    let out = bin()
        .args(["templates", "show"])
        .arg(&pack)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    std::fs::write(&pack, b"PK\x03\x04 not a pack").unwrap();
    let out = bin()
        .args(["templates", "show"])
        .arg(&pack)
        .output()
        .unwrap();
    let e = String::from_utf8(out.stderr).unwrap();
    assert_eq!(
        e,
        format!(
            "morphmatch: {}: not a template pack (magic is not MMPK)\n",
            pack.display()
        )
    );
}

#[test]
fn no_input_or_a_threshold_for_an_unknown_label_exits_2() {
    let out = bin()
        .args(["templates", "build", "-o", "x.mmpk"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = bin()
        .args(["templates", "build", "--manifest"])
        .arg(demo_manifest())
        .args(["-o", "x.mmpk", "--threshold", "nolabel=3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8(out.stderr).unwrap();
    assert!(e.contains("no example has label \"nolabel\""), "{e}");
}

#[test]
fn segments_turn_mocap6_frame_labels_into_a_manifest() {
    let out = bin()
        .args([
            "templates",
            "segments",
            "--sequence",
            "0",
            "--chunk",
            "20",
            "--file",
            "s.csv",
        ])
        .arg(bundled("mocap6/actions_per_tstep.csv"))
        .output()
        .unwrap();
    let text = ok(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "file,start_frame,end_frame,label");
    assert_eq!(lines[1], "s.csv,0,20,JumpJack");
    assert_eq!(lines[2], "s.csv,20,38,JumpJack");
    assert!(lines.iter().any(|l| l.ends_with(",Squat")));
}

/// `templates build` with its defaults on the demo's training recording sets each template's
/// threshold against that stream; the pack spots the demo's other recording (`eval-spot`) at
/// the F1 docs/measurements.md gives ("Spotting", the demo) less a margin.
#[test]
fn a_pack_built_with_thresholds_set_on_the_stream_spots_the_demo_recording() {
    let demo = bundled("demo");
    let pack = tmp("decided.mmpk");
    let built = json(
        &bin()
            .current_dir(&demo)
            .args([
                "templates",
                "build",
                "--json",
                "--truth",
                "train-truth.csv",
                "train.csv",
                "-o",
            ])
            .arg(&pack)
            .output()
            .unwrap(),
    );
    let decision = &built["decision"];
    assert_eq!(decision["streams"].as_u64(), Some(1), "{built}");
    let shown = json(
        &bin()
            .args(["templates", "show", "--json"])
            .arg(&pack)
            .output()
            .unwrap(),
    );
    // Every template's threshold is its decision's, set at a training F1 above 0.
    for (d, s) in decision["templates"]
        .as_array()
        .unwrap()
        .iter()
        .zip(shown["templates"].as_array().unwrap())
    {
        let th = d["emd"]["threshold"].as_f64().unwrap() as f32;
        assert_eq!(s["threshold"].as_f64().unwrap() as f32, th, "{d}");
        assert!(d["emd"]["train_f1"].as_f64().unwrap() > 0.0, "{d}");
        assert!(d["emd"]["negatives"].as_u64().unwrap() > 0, "{d}");
    }
    let scored = json(
        &bin()
            .arg("eval-spot")
            .arg("--json")
            .arg("--templates")
            .arg(&pack)
            .arg("--truth")
            .arg(demo.join("truth.csv"))
            .arg(demo.join("recording.csv"))
            .output()
            .unwrap(),
    );
    let f1 = scored["macro"]["f1"].as_f64().unwrap();
    assert!(f1 >= DEMO_EVAL_F1 - 0.05, "macro F1 {f1}: {scored}");
}

/// The macro F1 of `eval-spot` on the demo recording with the pack `templates build` makes from
/// the demo's training recording (docs/measurements.md, "Spotting").
const DEMO_EVAL_F1: f64 = 0.879;

/// `eval-spot --after-examples K` scores each recording from halfway between its K-th and
/// (K+1)-th action points: a pack whose templates fire only on the examples scores nothing
/// there, and with K at least a recording's point count it is not scored at all.
#[test]
fn after_examples_scores_only_after_the_cut() {
    let demo = bundled("demo");
    let pack = tmp("after.mmpk");
    ok(&bin()
        .current_dir(&demo)
        .args([
            "templates",
            "build",
            "--truth",
            "train-truth.csv",
            "train.csv",
            "-o",
        ])
        .arg(&pack)
        .output()
        .unwrap());
    let eval = |extra: &[&str]| {
        json(
            &bin()
                .arg("eval-spot")
                .arg("--json")
                .args(extra)
                .arg("--templates")
                .arg(&pack)
                .arg("--truth")
                .arg(demo.join("truth.csv"))
                .arg(demo.join("recording.csv"))
                .output()
                .unwrap(),
        )
    };
    let count = |v: &serde_json::Value| -> u64 {
        v["labels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l["tp"].as_u64().unwrap() + l["fn"].as_u64().unwrap())
            .sum()
    };
    let points = std::fs::read_to_string(demo.join("truth.csv"))
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("recording.csv"))
        .count() as u64;
    assert_eq!(count(&eval(&[])), points);
    assert_eq!(count(&eval(&["--after-examples", "5"])), points - 5);
    assert_eq!(count(&eval(&["--after-examples", "100"])), 0);
    // A recording --whole names is scored whole.
    assert_eq!(
        count(&eval(&["--after-examples", "5", "--whole", "^recording"])),
        points
    );
}
