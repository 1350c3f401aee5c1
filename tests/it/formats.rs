//! Readers on real files (the bundled CMU clips, ASF/AMC walk and mocap6; MSRC-12, endorphin
//! and the whole CMU set from `../shared/data`), the malformed-input suite, and round trips.

use std::path::PathBuf;

use morphmatch::cli::commands::convert::write_clip;
use morphmatch::io::formats::bvh::{parse_str, BvhReader};
use morphmatch::io::formats::csv::CsvReader;
use morphmatch::io::formats::{
    read_path, read_stream, FormatError, Layout, MotionStream, ReadOptions, StreamFrame,
};
use morphmatch::io::manifest;
use morphmatch::motion::Clip;

use crate::fixtures::{bundled, bvh_tree, demo, files_in, rng, shared};

const SMALL: &str = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n  JOINT Spine\n  {\n    OFFSET 0 1 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.0083333\n1 2 3 30 20 10 5 6 7\n1 2 3 31 21 11 8 9 10\n";

fn bvh_err(text: &str) -> String {
    let whole = parse_str(text, "t.bvh").unwrap_err().to_string();
    let mut r = match BvhReader::new(text.as_bytes(), "t.bvh", &ReadOptions::default()) {
        Ok(r) => r,
        Err(e) => {
            assert_eq!(e.to_string(), whole, "stream and whole-text errors differ");
            return whole;
        }
    };
    let streamed = read_stream(&mut r, "t.bvh").unwrap_err().to_string();
    assert_eq!(streamed, whole, "stream and whole-text errors differ");
    whole
}

fn csv_err(text: &str, opts: &ReadOptions) -> String {
    let r = CsvReader::new(text.as_bytes(), "t.csv", opts);
    match r {
        Err(e) => e.to_string(),
        Ok(mut r) => read_stream(&mut r, "t.csv").unwrap_err().to_string(),
    }
}

/// Every file of `paths` parsed whole and streamed gives the same 31-joint, 120 Hz clip.
fn read_whole_and_streamed_alike(paths: Vec<PathBuf>) {
    assert!(!paths.is_empty());
    for p in paths {
        let text = std::fs::read_to_string(&p).unwrap();
        let whole = parse_str(&text, "x").unwrap();
        let streamed = read_path(&p, &ReadOptions::default()).unwrap();
        assert_eq!(whole.joint_count(), 31, "{}", p.display());
        assert_eq!(whole.all_series(), streamed.all_series());
        assert_eq!(whole.translations(), streamed.translations());
        assert!((whole.fps() - 120.0).abs() < 0.01);
    }
}

#[test]
fn bundled_cmu_bvh_read_whole_and_streamed_alike() {
    read_whole_and_streamed_alike(files_in(&bundled("cmu-demo"), "bvh"));
}

#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn every_cmu_bvh_reads_whole_and_streamed_alike() {
    let paths = bvh_tree(&shared("cmu"));
    assert_eq!(paths.len(), 98);
    read_whole_and_streamed_alike(paths);
}

#[test]
fn the_cmu_asf_amc_walk_reads_with_its_root_translation() {
    let walk = read_path(
        &bundled("asf-amc/cmu-walk/walk_01.amc"),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(walk.frame_count(), 343);
    assert_eq!(walk.joint_names()[0], "root");
    assert_eq!(
        walk.root_translation().unwrap()[0],
        [10.4194, 16.7048, -30.1003]
    );
    let lfemur = walk.joint_index("lfemur").unwrap();
    assert!(walk.series(lfemur).iter().any(|s| s[0] != 0.0));
}

#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn the_endorphin_asf_amc_maps_bones_by_name() {
    let endo = read_path(
        &shared("asf-amc/endorphin/walking.amc"),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(endo.frame_count(), 1741);
    assert_eq!(endo.joint_count(), 28);
    // Bones are listed alphabetically in this AMC, in bonedata order in the ASF: mapped by name.
    let ankle = endo.joint_index("LeftAnkleJoint").unwrap();
    assert_eq!(endo.series(ankle)[0], [6.83801, 7.14943, 3.00819]);
}

#[test]
fn mocap6_reads_with_its_header() {
    let p = bundled("mocap6/sensor_data_per_tstep.csv");
    let c = read_path(&p, &ReadOptions::default()).unwrap();
    assert_eq!(c.frame_count(), 2058);
    assert_eq!(c.joint_names()[0], "lowerback");
    assert_eq!(c.series(0)[0][0], "-3.02570063879".parse::<f32>().unwrap());
    assert_eq!(
        c.root_translation().unwrap()[0][1],
        "-0.697724747387".parse::<f32>().unwrap()
    );
    let one = ReadOptions {
        sequence: Some("0".into()),
        fps: Some(10.0),
        ..Default::default()
    };
    let s = read_path(&p, &one).unwrap();
    assert!(s.frame_count() > 0 && s.frame_count() < 2058);
}

#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn msrc12_reads_with_kinect20() {
    let opts = ReadOptions {
        layout: Layout::Kinect20,
        ..Default::default()
    };
    for p in files_in(&shared("msrc12/data"), "csv").into_iter().take(2) {
        let mut c = read_path(&p, &opts).unwrap();
        assert_eq!(c.joint_count(), 20);
        assert!((c.fps() - 30.0).abs() < 0.5, "{}", c.fps());
        c.relative_to("HipCenter").unwrap();
        assert!(c.series(0).iter().all(|s| *s == [0.0; 3]));
    }
}

#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn benchmark_manifest_reads_into_labelled_clips() {
    let m = manifest::read_entries(&shared("cmu/benchmark.csv")).unwrap();
    assert_eq!(m.len(), 79);
    let labels: std::collections::BTreeSet<_> = m.iter().map(|e| e.label.as_str()).collect();
    assert_eq!(labels.len(), 5);
    assert!(m.iter().all(|e| e.path.exists()));
    let clips = manifest::read(&shared("cmu/benchmark.csv"), &ReadOptions::default()).unwrap();
    assert_eq!(clips.len(), 79);
    for c in &clips {
        assert_eq!(c.clip.frame_count(), c.entry.end - c.entry.start);
        assert_eq!(c.clip.first_frame(), c.entry.start);
    }
}

fn round_trip(c: &Clip) -> Clip {
    let mut buf = Vec::new();
    write_clip(c, ',', &mut buf).unwrap();
    let mut r = CsvReader::new(&buf[..], "rt.csv", &ReadOptions::default()).unwrap();
    read_stream(&mut r, "rt.csv").unwrap()
}

/// `convert`'s CSV of each clip reads back as the same clip.
fn reads_back_exactly(clips: Vec<Clip>) {
    for c in clips {
        let back = round_trip(&c);
        assert_eq!(back.joint_names(), c.joint_names());
        assert_eq!(back.kinds(), c.kinds());
        assert_eq!(back.all_series(), c.all_series(), "{}", c.source);
        assert_eq!(back.translations(), c.translations());
        assert_eq!(back.frame_count(), c.frame_count());
        assert!(
            (back.fps() - c.fps()).abs() < 1e-9 * c.fps(),
            "{} vs {}",
            back.fps(),
            c.fps()
        );
        if let Some(t) = c.times() {
            assert_eq!(back.times().unwrap(), t);
        }
    }
}

#[test]
fn convert_output_reads_back_exactly() {
    reads_back_exactly(vec![
        read_path(&demo("01_14.bvh"), &ReadOptions::default()).unwrap(),
        read_path(
            &bundled("asf-amc/cmu-walk/walk_01.amc"),
            &ReadOptions::default(),
        )
        .unwrap(),
        read_path(
            &bundled("mocap6/sensor_data_per_tstep.csv"),
            &ReadOptions::default(),
        )
        .unwrap(),
        parse_str(SMALL, "s").unwrap().resample(7).unwrap(),
    ]);
}

#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn convert_output_of_a_kinect_recording_reads_back_exactly() {
    let opts = ReadOptions {
        layout: Layout::Kinect20,
        ..Default::default()
    };
    let kinect = files_in(&shared("msrc12/data"), "csv").remove(0);
    reads_back_exactly(vec![read_path(&kinect, &opts).unwrap()]);
}

#[test]
fn a_lying_frame_count_is_neither_allocated_nor_awaited_and_is_reported() {
    // A header declaring 4e9 frames: the reader must neither allocate for them nor hang; it
    // reports the shortfall at the end.
    let lying = SMALL.replace("Frames: 2", "Frames: 4000000000");
    let e = bvh_err(&lying);
    assert_eq!(e, "t.bvh:21:1: expected 4000000000 frames (as the Frames: line says), found end of file after 2");
    let e = bvh_err(&SMALL.replace("Frames: 2", "Frames: 99999999999999999999999"));
    assert_eq!(
        e,
        "t.bvh:17:9: expected an integer below 2^64, found \"99999999999999999999999\""
    );
}

#[test]
fn malformed_bvh() {
    let cases: Vec<(String, &str)> = vec![
        (
            String::new(),
            "t.bvh:1:1: expected HIERARCHY, found end of file",
        ),
        (
            SMALL[..60].to_string(),
            "t.bvh:5:24: expected a channel name (Xposition .. Zrotation), found end of file",
        ),
        (
            SMALL[..SMALL.find("MOTION").unwrap()].to_string(),
            "t.bvh:16:1: expected MOTION, found end of file",
        ),
        (
            SMALL.replace("Frames: 2\n", ""),
            "t.bvh:17:1: expected \"Frames:\", found \"Frame\"",
        ),
        (
            SMALL.replace(
                "CHANNELS 3 Zrotation Xrotation Yrotation",
                "CHANNELS 3 Zrotation Xrotation",
            ),
            "t.bvh:9:35: expected a channel name (Xposition .. Zrotation), found end of line",
        ),
        (
            SMALL.replace("CHANNELS 6", "CHANNELS 9"),
            "t.bvh:5:12: expected a channel count from 1 to 6, found \"9\"",
        ),
        (
            SMALL.replace("5 6 7\n", "5 6\n"),
            "t.bvh:19:19: expected 9 channel values (value 9 is missing or bad), found end of line",
        ),
        (
            SMALL.replace("8 9 10\n", "8 9 10 11\n"),
            "t.bvh:20:23: expected end of line after 9 channel values, found \"11\"",
        ),
        (
            SMALL.replace("30 20 10", "30 nan 10"),
            "t.bvh:19:10: expected 9 channel values (value 5 is missing or bad), found \"nan\"",
        ),
        (
            SMALL.replace("30 20 10", "30 inf 10"),
            "t.bvh:19:10: expected 9 channel values (value 5 is missing or bad), found \"inf\"",
        ),
        (
            SMALL.replace("30 20 10", "30 1e999 10"),
            "t.bvh:19:10: expected a finite number, found \"1e999\"",
        ),
        (
            SMALL.replace("Frame Time: 0.0083333", "Frame Time: -1"),
            "t.bvh:18:13: expected a positive frame time, found \"-1\"",
        ),
        (
            SMALL.replace("  }\n}\n", "  }\n"),
            "t.bvh:15:1: expected JOINT, End Site or \"}\", found \"MOTION\"",
        ),
        (
            SMALL[..SMALL.len() - 12].to_string(),
            "t.bvh:20:11: expected 9 channel values (value 6 is missing or bad), found end of file",
        ),
    ];
    for (text, want) in cases {
        let got = bvh_err(&text);
        assert_eq!(got, want, "for input:\n{text}");
    }
}

#[test]
fn garbage_never_panics_and_is_positioned() {
    let mut rng = rng(7);
    for n in 0..300 {
        let len = rng.usize(0..400);
        let mut bytes: Vec<u8> = (0..len).map(|_| rng.u8(..)).collect();
        if n % 3 == 0 {
            // Mutate a valid file instead, so that parsing goes deep.
            bytes = SMALL.as_bytes().to_vec();
            for _ in 0..rng.usize(1..6) {
                let i = rng.usize(0..bytes.len());
                bytes[i] = rng.u8(..);
            }
        }
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let _ = parse_str(&text, "g");
        if let Ok(mut r) = BvhReader::new(&bytes[..], "g", &ReadOptions::default()) {
            let mut f = StreamFrame::default();
            while let Ok(true) = r.next_frame(&mut f) {}
        }
        let _ = CsvReader::new(&bytes[..], "g", &ReadOptions::default())
            .map(|mut r| read_stream(&mut r, "g"));
    }
    let e = bvh_err_bytes(b"HIERARCHY\nROOT \xff\xfe\n");
    assert_eq!(e, "g:2:6: expected UTF-8 text, found byte 0xff");
}

fn bvh_err_bytes(b: &[u8]) -> String {
    match BvhReader::new(b, "g", &ReadOptions::default()) {
        Err(e) => e.to_string(),
        Ok(mut r) => read_stream(&mut r, "g").unwrap_err().to_string(),
    }
}

#[test]
fn malformed_csv() {
    let d = ReadOptions::default();
    assert_eq!(
        csv_err("", &d),
        "t.csv:1:1: expected a header or a frame line, found end of file"
    );
    assert_eq!(
        csv_err("a.rx,a.ry\n1,2\n3,NaN\n", &d),
        "t.csv:3:3: expected a number, found \"NaN\""
    );
    assert_eq!(
        csv_err("a.rx,a.ry\n1,2,3\n", &d),
        "t.csv:2:5: expected 2 fields (as the header has), got 3, found \"3\""
    );
    assert_eq!(
        csv_err("a.rx,a.ry\n1,2\n3", &d),
        "t.csv:3:2: expected 2 fields (as the header has), got 1, found end of line"
    );
    assert_eq!(csv_err("a.rx,a.x\n", &d), "t.csv:1:6: expected the same kind (angles rx ry rz or positions x y z) for every channel of a joint, found \"a.x\"");
    assert_eq!(
        csv_err("tstep\n1\n", &d),
        "t.csv: no joint with rotation or position channels"
    );
    let k = ReadOptions {
        layout: Layout::Kinect20,
        ..Default::default()
    };
    assert_eq!(
        csv_err("1 2 3\n", &k),
        "t.csv:1:6: expected 81 fields (as the header has), got 3, found end of line"
    );
    let bad_map = ReadOptions {
        columns: Some(vec!["a.q".into()]),
        ..Default::default()
    };
    assert!(
        csv_err("1\n", &bad_map).starts_with("t.csv: column map entry 1: expected joint.channel")
    );
}

#[test]
fn malformed_amc_and_asf() {
    let dir = std::env::temp_dir().join(format!("mm-amc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("s.asf"), ":units\n angle deg\n:root\n order TX TY TZ RX RY RZ\n:bonedata\n begin\n  name a\n  dof rx\n end\n").unwrap();
    let amc = dir.join("m.amc");
    let read = |text: &str| -> String {
        std::fs::write(&amc, text).unwrap();
        read_path(&amc, &ReadOptions::default())
            .unwrap_err()
            .to_string()
    };
    let name = amc.display().to_string();
    assert_eq!(read(""), format!("{name}: no frames"));
    assert_eq!(
        read("1\nroot 1 2 3 4 5 6\na 1 2\n"),
        format!("{name}:3:5: expected end of line after 1 numbers, found \"2\"")
    );
    assert_eq!(
        read("1\nroot 1 2 3 4 5\na 1\n"),
        format!("{name}:2:15: expected 6 numbers, found end of line")
    );
    assert_eq!(
        read("1\nroot 1 2 3 4 5 inf\na 1\n"),
        format!("{name}:2:16: expected 6 numbers, found \"inf\"")
    );
    assert_eq!(
        read("x\n"),
        format!("{name}:1:1: expected an unsigned integer, found \"x\"")
    );
    std::fs::write(dir.join("s.asf"), ":root\n axis XYZ\n").unwrap();
    let e = read("1\n");
    assert!(
        e.ends_with("s.asf:3:1: expected an order line in :root, found end of file"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn format_errors_are_errors() {
    fn is_error<E: std::error::Error>(_: &E) {}
    is_error(&FormatError::invalid("f", "m"));
}
