//! Retrieval: the pruned k-NN search returns the exhaustive search's top k (same clips, order and
//! distances) under EMD, DTW and Uniform Scaling, on real CMU segments (of the bundled clips, and
//! of the benchmark manifest in `../shared/data`) and on random series.

use morphmatch::io::formats::ReadOptions;
use morphmatch::motion::Clip;
use morphmatch::retrieval::metric::{Matcher, Metric, Prepared, Protocol, Space};
use morphmatch::retrieval::search::{knn, load};
use morphmatch_core::JointKind;

use crate::fixtures::{bundled, demo, fresh_dir, rng, shared};

/// `n` segments of the benchmark manifest, evenly spaced over it: two from each label group at
/// least.
fn benchmark_subset(n: usize) -> Vec<Clip> {
    let items = load(&shared("cmu/benchmark.csv"), &ReadOptions::default(), &[]).unwrap();
    let step = items.len() / n;
    items
        .into_iter()
        .step_by(step.max(1))
        .take(n)
        .map(|i| i.clip)
        .collect()
}

fn check_same_top_k(space: &Space, items: &[Prepared], k: usize) -> (usize, usize) {
    let mut m = Matcher::new();
    let (mut skipped, mut computed) = (0, 0);
    for q in 0..items.len() {
        let (full, fs) = knn(space, &mut m, items, &items[q], k, Some(q), false).unwrap();
        assert_eq!(fs.skipped, 0);
        let (pruned, ps) = knn(space, &mut m, items, &items[q], k, Some(q), true).unwrap();
        assert_eq!(pruned, full, "{} query {q}", space.metric);
        assert_eq!(ps.computed + ps.skipped, items.len() - 1);
        skipped += ps.skipped;
        computed += ps.computed;
    }
    (computed, skipped)
}

/// 16 segments of 131 to 240 frames cut from the eight bundled clips (one to four a clip).
fn bundled_segments() -> Vec<Clip> {
    let dir = fresh_dir("retrieval-segments");
    let mut m = String::from("file,start_frame,end_frame,label\n");
    for (f, cuts, l) in [
        ("07_01.bvh", &[(0, 150), (150, 300)][..], "walk"),
        ("08_01.bvh", &[(0, 150)][..], "walk"),
        ("09_01.bvh", &[(0, 149)][..], "run"),
        ("09_02.bvh", &[(0, 131)][..], "run"),
        ("02_04.bvh", &[(0, 240), (240, 480)][..], "jump"),
        (
            "02_09.bvh",
            &[(0, 240), (240, 480), (480, 720)][..],
            "swordplay",
        ),
        (
            "01_14.bvh",
            &[(0, 240), (600, 840), (1200, 1440), (1800, 2040)][..],
            "climb",
        ),
        ("06_08.bvh", &[(0, 170), (170, 340)][..], "other"),
    ] {
        for (s, e) in cuts {
            m.push_str(&format!("{},{s},{e},{l}\n", demo(f).display()));
        }
    }
    let p = dir.join("segments.csv");
    std::fs::write(&p, m).unwrap();
    let clips: Vec<Clip> = load(&p, &ReadOptions::default(), &[])
        .unwrap()
        .into_iter()
        .map(|i| i.clip)
        .collect();
    assert_eq!(clips.len(), 16);
    clips
}

/// Pruned and exhaustive 3-NN searches agree over `clips` under EMD, DTW and Uniform Scaling,
/// and the bounds prune some pairs under each.
fn pruned_equals_exhaustive(clips: &[Clip]) {
    for metric in [Metric::Emd, Metric::Dtw, Metric::Us] {
        let space = Space::new(
            metric,
            Protocol::default(),
            &clips[0],
            vec![1.0; clips[0].joint_count()],
        )
        .unwrap();
        let items: Vec<Prepared> = clips.iter().map(|c| space.prepare(c).unwrap()).collect();
        let (computed, skipped) = check_same_top_k(&space, &items, 3);
        assert!(
            skipped > 0,
            "{metric}: bounds never pruned ({computed} computed)"
        );
    }
}

#[test]
fn pruned_search_equals_exhaustive_on_bundled_cmu_segments() {
    pruned_equals_exhaustive(&bundled_segments());
}

#[test]
#[ignore = "needs ../shared/data (research-only corpora)"]
fn pruned_search_equals_exhaustive_on_benchmark_segments() {
    pruned_equals_exhaustive(&benchmark_subset(16));
}

#[test]
fn pruned_search_equals_exhaustive_on_random_series() {
    let mut rng = rng(4);
    let kinds = [JointKind::Angle, JointKind::Linear];
    let clips: Vec<Clip> = (0..30)
        .map(|_| {
            let frames = 40 + rng.usize(0..20);
            let mut series = vec![Vec::new(), Vec::new()];
            let (mut a, mut b) = ([0f32; 3], [0f32; 3]);
            for _ in 0..frames {
                for c in 0..3 {
                    a[c] += rng.f32() * 40.0 - 20.0;
                    b[c] += rng.f32() * 4.0 - 2.0;
                }
                series[0].push(a);
                series[1].push(b);
            }
            Clip::new(vec!["r".into(), "p".into()], kinds.to_vec(), series, 30.0).unwrap()
        })
        .collect();
    let protocol = Protocol {
        frames: 32,
        us_query: 32,
        ..Protocol::default()
    };
    for metric in [Metric::Emd, Metric::Dtw, Metric::Us, Metric::Ed] {
        let space = Space::new(metric, protocol.clone(), &clips[0], vec![1.0, 0.5]).unwrap();
        let items: Vec<Prepared> = clips.iter().map(|c| space.prepare(c).unwrap()).collect();
        for k in [1, 5] {
            check_same_top_k(&space, &items, k);
        }
    }
}

#[test]
fn a_folder_database_labels_by_file_stem() {
    let db = load(
        &bundled("cmu-demo"),
        &ReadOptions::default(),
        &["bvh".to_string()],
    )
    .unwrap();
    assert_eq!(db.len(), 8);
    assert_eq!(db[0].label, "01_14");
    assert!(load(
        &bundled("cmu-demo"),
        &ReadOptions::default(),
        &["amc".to_string()]
    )
    .is_err());
}

#[test]
fn root_velocity_of_a_walk_points_forward() {
    let clip =
        morphmatch::io::formats::read_path(&demo("07_01.bvh"), &ReadOptions::default()).unwrap();
    let v = morphmatch::retrieval::metric::root_velocity(&clip, None, 1.0).unwrap();
    let n = v.len() as f32;
    let forward = v.iter().map(|s| s[2]).sum::<f32>() / n;
    let lateral = v.iter().map(|s| s[0]).sum::<f32>() / n;
    // A walk moves forward in the body's heading frame (about a body height a second), far
    // more than sideways.
    assert!(forward > 0.5, "forward {forward}");
    assert!(
        lateral.abs() < 0.3 * forward,
        "lateral {lateral}, forward {forward}"
    );
}
