//! `search` and `eval` through the binary on the bundled clips (`data/cmu-demo`), `classify` on
//! UCR gesture sets (`../shared/data/ucr`).

use std::path::{Path, PathBuf};

use crate::fixtures::{bin, bundled, demo, fresh_dir, shared};

fn tmp(name: &str) -> PathBuf {
    fresh_dir(&format!("eval-{name}"))
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn search_finds_the_query_itself_first() {
    for metric in ["emd", "dtw", "us"] {
        let out = bin()
            .args(["search", "--json", "-k", "3", "--metric", metric, "--db"])
            .arg(bundled("cmu-demo"))
            .arg("--query")
            .arg(demo("02_04.bvh"))
            .output()
            .unwrap();
        let v = json(&out);
        let hits = v["hits"].as_array().unwrap();
        assert_eq!(hits.len(), 3);
        assert_eq!(hits[0]["label"], "02_04", "{metric}: {v}");
        assert_eq!(hits[0]["distance"], 0.0);
        let (c, s) = (
            v["computed"].as_u64().unwrap(),
            v["skipped"].as_u64().unwrap(),
        );
        assert_eq!(c + s, 8);
    }
}

/// A small manifest: two segments of each of three demo clips.
fn small_manifest(dir: &Path) -> PathBuf {
    let mut m = String::from("file,start_frame,end_frame,label\n");
    for (f, l) in [
        ("07_01.bvh", "walk"),
        ("02_04.bvh", "jump"),
        ("09_01.bvh", "run"),
    ] {
        for (s, e) in [(0, 60), (60, 130)] {
            m.push_str(&format!("{},{s},{e},{l}\n", demo(f).display()));
        }
    }
    let p = dir.join("m.csv");
    std::fs::write(&p, m).unwrap();
    p
}

#[test]
fn eval_writes_every_figure_and_one_json_object() {
    let dir = tmp("figs");
    let m = small_manifest(&dir);
    let out_dir = dir.join("out");
    let out = bin()
        .args(["eval", "--json", "--us-query", "50", "--manifest"])
        .arg(&m)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    let v = json(&out);
    assert_eq!(v["clips"], 6);
    for metric in ["emd", "dtw", "us"] {
        let r = &v["metrics"][metric];
        let map = r["map"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&map), "{metric}: {r}");
        assert_eq!(r["precision_at_recall"].as_array().unwrap().len(), 11);
        assert_eq!(r["pairs"], 30);
        assert!(
            r["per_label"]["walk"]["query_ms"].is_number(),
            "{metric}: {r}"
        );
        for f in [
            format!("matrix-{metric}.png"),
            format!("matrix-{metric}.csv"),
        ] {
            assert!(out_dir.join(&f).is_file(), "{f}");
        }
    }
    for f in [
        "pr.png",
        "pr.csv",
        "pr-walk.png",
        "pr-jump.png",
        "pr-run.png",
        "eval.json",
    ] {
        assert!(out_dir.join(f).is_file(), "{f}");
    }
    let png = std::fs::read(out_dir.join("pr.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let csv = std::fs::read_to_string(out_dir.join("pr.csv")).unwrap();
    assert!(csv.starts_with("metric,label,recall,precision\nemd,all,0.0,"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The first `n` lines of a UCR TRAIN file, written to `dir`.
fn ucr_head(dir: &Path, set: &str, n: usize) -> PathBuf {
    let text = std::fs::read_to_string(shared(&format!("ucr/{set}/{set}_TRAIN.tsv"))).unwrap();
    let head: Vec<&str> = text.lines().take(n).collect();
    let p = dir.join(format!("{set}.tsv"));
    std::fs::write(&p, head.join("\n") + "\n").unwrap();
    p
}

#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn classify_leave_one_out_train_test_and_misaligned_channels_on_uwave() {
    let dir = tmp("ucr");
    let axes: Vec<PathBuf> = ["X", "Y", "Z"]
        .iter()
        .map(|a| ucr_head(&dir, &format!("UWaveGestureLibrary{a}"), 60))
        .collect();
    for metric in ["ed", "dtw", "emd"] {
        let out = bin()
            .args(["classify", "--json", "--metric", metric, "--train"])
            .arg(&axes[0])
            .output()
            .unwrap();
        let v = json(&out);
        assert_eq!(v["mode"], "leave-one-out");
        assert_eq!(v["series"], 60);
        let acc = v["accuracy"].as_f64().unwrap();
        assert!(acc > 0.3, "{metric}: {v}");
        let total: u64 = v["confusion"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|r| r.as_array().unwrap())
            .map(|x| x.as_u64().unwrap())
            .sum();
        assert_eq!(total, 60);
    }
    let list = axes
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(",");
    let out = bin()
        .args(["classify", "--json", "--metric", "ed", "--train", &list])
        .output()
        .unwrap();
    let three = json(&out);
    // Repeating the flag is the same as a comma list.
    let out = bin()
        .args(["classify", "--json", "--metric", "ed"])
        .args(
            axes.iter()
                .flat_map(|p| ["--train".into(), p.display().to_string()]),
        )
        .output()
        .unwrap();
    assert_eq!(json(&out)["accuracy"], three["accuracy"]);
    // A train/test split: the test set is the training set, so 1-NN is exact.
    let out = bin()
        .args([
            "classify", "--json", "--metric", "ed", "--train", &list, "--test", &list,
        ])
        .output()
        .unwrap();
    assert_eq!(json(&out)["accuracy"], 1.0);
    // Misaligned channels (another set's file) are an error.
    let other = ucr_head(&dir, "CricketX", 60);
    let out = bin()
        .args(["classify", "--train"])
        .arg(format!("{},{}", axes[0].display(), other.display()))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8(out.stderr).unwrap();
    assert!(e.contains("not aligned"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--select` keeps the best of its grid by leave-one-out on TRAIN and reports the grid; the
/// report says whether `--znorm` was on.
#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn classify_select_keeps_the_best_of_its_grid_and_znorm_on_pebble() {
    let dir = tmp("select");
    let train = ucr_head(&dir, "GesturePebbleZ1", 40);
    let out = bin()
        .args(["classify", "--json", "--select", "--train"])
        .arg(&train)
        .output()
        .unwrap();
    let v = json(&out);
    let grid = v["selection"].as_array().unwrap();
    assert_eq!(grid.len(), 15);
    let best = grid
        .iter()
        .map(|g| g["accuracy"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(v["accuracy"].as_f64().unwrap(), best, "{v}");
    let z = |extra: &[&str]| {
        let out = bin()
            .args(["classify", "--json", "--metric", "ed", "--train"])
            .arg(&train)
            .args(extra)
            .output()
            .unwrap();
        json(&out)
    };
    let (raw, zn) = (z(&[]), z(&["--znorm"]));
    assert_eq!(
        (raw["znorm"].as_bool(), zn["znorm"].as_bool()),
        (Some(false), Some(true))
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
