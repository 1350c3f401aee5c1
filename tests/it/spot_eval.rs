//! The spotting evaluation's matching rule and scores (docs/measurements.md, "Spotting") on hand-made cases.

use std::collections::BTreeMap;

use morphmatch::spotting::score::{match_file, parse_truth, quantile, score, Detection};

fn det(label: &str, t: f64) -> Detection {
    Detection {
        label: label.into(),
        time_s: t,
    }
}

#[test]
fn matching_is_one_to_one_greedy_by_time_distance() {
    // Truth a@1.0, a@2.0; events a@1.9 (nearest to 2.0), a@1.2 (nearest to 1.0), a@1.5 (left
    // over: both points taken), b@1.0 (wrong label), a@5 (outside the tolerance).
    let truth = [(1.0, "a"), (2.0, "a")];
    let ev = [
        det("a", 1.9),
        det("a", 1.2),
        det("a", 1.5),
        det("b", 1.0),
        det("a", 5.0),
    ];
    assert_eq!(
        match_file(&truth, &ev, 1.0),
        vec![Some(1), Some(0), None, None, None]
    );
    // Greedy by distance, not by event order: a@1.4 is 0.4 from 1.0 and 0.6 from 2.0, a@1.7 is
    // 0.3 from 2.0: 1.7 takes 2.0 first, then 1.4 takes 1.0.
    let ev = [det("a", 1.4), det("a", 1.7)];
    assert_eq!(match_file(&truth, &ev, 1.0), vec![Some(0), Some(1)]);
    // The tolerance is inclusive.
    assert_eq!(
        match_file(&[(1.0, "a")], &[det("a", 2.0)], 1.0),
        vec![Some(0)]
    );
}

#[test]
fn scores_per_label_macro_and_latency() {
    let truth = parse_truth(
        "file,time_s,label\nf.csv,1.0,a\nf.csv,3.0,a\nf.csv,5.0,b\ng.csv,1.0,b\n",
        "t",
    )
    .unwrap();
    let mut ev = BTreeMap::new();
    ev.insert(
        "f.csv".to_string(),
        vec![det("a", 1.25), det("a", 3.5), det("b", 8.0)],
    );
    ev.insert("g.csv".to_string(), vec![det("b", 0.75), det("a", 0.9)]);
    let s = score(&truth, &ev, 1.0);
    let a = &s.labels["a"];
    assert_eq!((a.tp, a.fp, a.fn_), (2, 1, 0));
    let b = &s.labels["b"];
    assert_eq!((b.tp, b.fp, b.fn_), (1, 1, 1));
    assert!((a.precision() - 2.0 / 3.0).abs() < 1e-12 && a.recall() == 1.0);
    assert!((b.f1() - 0.5).abs() < 1e-12);
    let (_, _, f) = s.macro_prf();
    assert!((f - (0.8 + 0.5) / 2.0).abs() < 1e-12, "{f}");
    assert_eq!(s.latencies(), vec![-0.25, 0.25, 0.5]);
    let lat = s.latencies();
    assert_eq!(quantile(&lat, 0.5), 0.25);
    assert_eq!(quantile(&lat, 0.9), 0.5);
    assert!(quantile(&[], 0.5).is_nan());
}

#[test]
fn truth_errors_name_the_line() {
    let e = parse_truth("file,time_s,label\nf.csv,x,a\n", "t.csv").unwrap_err();
    assert_eq!(
        e.to_string(),
        "t.csv:2:7: expected a time in seconds >= 0, found \"f.csv,x,a\""
    );
    let e = parse_truth("f.csv,1.0\n", "t.csv").unwrap_err();
    assert_eq!(
        e.to_string(),
        "t.csv:1:1: expected 3 fields, file,time_s,label (and optionally start_s), found \"f.csv,1.0\""
    );
    // The optional start of the repetition: at most the point's time.
    let e = parse_truth("f.csv,1.0,a,1.5\n", "t.csv").unwrap_err();
    assert_eq!(
        e.to_string(),
        "t.csv:1:13: expected a start in seconds >= 0 and at most time_s, found \"f.csv,1.0,a,1.5\""
    );
    let t = parse_truth(
        "file,time_s,label,start_s\nf.csv,1.0,a,0.25\ng.csv,2,b\n",
        "t.csv",
    )
    .unwrap();
    assert_eq!((t[0].start_s, t[1].start_s), (Some(0.25), None));
    assert!(parse_truth("f.csv,-1,a\n", "t.csv").is_err());
    // Header, blank lines, comments and CRLF are fine.
    let t = parse_truth(
        "file,time_s,label\r\n# note\r\na.csv,1.5,G1\r\n\r\nb.csv, 2 ,G2\n",
        "t.csv",
    )
    .unwrap();
    assert_eq!(t.len(), 2);
    assert_eq!(
        (t[1].file.as_str(), t[1].time_s, t[1].label.as_str()),
        ("b.csv", 2.0, "G2")
    );
}
