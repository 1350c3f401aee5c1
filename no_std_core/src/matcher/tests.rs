//! Unit tests of the matcher on a synthetic stream: events at the gestures, SPRING, competition,
//! the motion gate, budgets, batch and refined features, bad frames, capacities and settings.

use super::bounds::joint_order;
use super::budget::max_lag;
use super::config::{Competition, FeatureMode, MatcherConfig, Metric};
use super::event::Event;
use super::observer::{Evaluated, Observer, Outcome, Removal};
use super::state::{Matcher, MatcherStats};
use super::templates::Templates;
use super::window::motion;
use crate::distance::Centroid;
use crate::emd::Ground;
use crate::error::{Capacity, ConfigError, StreamError};
use crate::motion::{Feature, Instant, JointKind, Sample};
use crate::simplify::simplify;
use std::vec::Vec;

#[test]
fn joints_are_ordered_by_how_far_the_template_is_from_the_others() {
    let g = Ground {
        lambda: 1.0,
        kind: JointKind::Linear,
    };
    let at = |x: f32| Centroid::of(&[Feature::new([x, 0.0, 0.0], 0.5, 1.0)], &g);
    // Template 0 differs from the others by 1 on joint 0, 5 on joint 1, 0 on joint 2 and
    // 3 on joint 3 (times a weight of 2: 6).
    let c = [
        [at(0.0), at(0.0), at(0.0), at(0.0)],
        [at(1.0), at(5.0), at(0.0), at(3.0)],
        [at(-1.0), at(-5.0), at(0.0), at(-3.0)],
    ];
    let w = [1.0, 1.0, 1.0, 2.0];
    let mut order = [0u8; 4];
    joint_order(&c, 0, &w, &mut order);
    assert_eq!(order, [3, 1, 0, 2]);
    // One template: the joints' own order.
    joint_order(&c[..1], 0, &w, &mut order);
    assert_eq!(order, [0, 1, 2, 3]);
    // Scores that are not finite count 0, and ties keep the joints' order.
    let w = [f32::INFINITY, 0.0, 0.0, 1.0];
    joint_order(&c, 0, &w, &mut order);
    assert_eq!(order, [3, 0, 1, 2]);
}

/// Templates cut from a synthetic stream, held in memory.
struct Owned {
    kinds: Vec<JointKind>,
    labels: Vec<&'static str>,
    thresholds: Vec<f32>,
    frames: Vec<u32>,
    features: Vec<Vec<Vec<Feature>>>,
    /// Per template, frame-major raw frames and a SPRING threshold.
    spring: Vec<Vec<Sample>>,
    spring_thresholds: Vec<f32>,
}

impl Templates for Owned {
    fn joints(&self) -> usize {
        self.kinds.len()
    }
    fn kind(&self, j: usize) -> JointKind {
        self.kinds[j]
    }
    fn weight(&self, _: usize) -> f32 {
        1.0
    }
    fn lambda(&self) -> f32 {
        128.0
    }
    fn epsilon(&self) -> f32 {
        2.0
    }
    fn count(&self) -> usize {
        self.labels.len()
    }
    fn label(&self, k: usize) -> &str {
        self.labels[k]
    }
    fn threshold(&self, k: usize) -> f32 {
        self.thresholds[k]
    }
    fn frames(&self, k: usize) -> u32 {
        self.frames[k]
    }
    fn features(&self, k: usize, j: usize, out: &mut [Feature]) -> Result<usize, StreamError> {
        let f = &self.features[k][j];
        let cap = out.len();
        out.get_mut(..f.len())
            .ok_or(StreamError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity: cap,
            })?
            .copy_from_slice(f);
        Ok(f.len())
    }
    fn spring_frames(&self, k: usize) -> usize {
        self.spring[k].len() / self.kinds.len()
    }
    fn spring_sample(&self, k: usize, frame: usize, joint: usize) -> Option<Sample> {
        self.spring[k]
            .get(frame * self.kinds.len() + joint)
            .copied()
    }
    fn spring_threshold(&self, k: usize) -> f32 {
        self.spring_thresholds[k]
    }
}

/// A gesture: a bump on joint 0 and a wave on joint 1, 40 frames; rest elsewhere.
fn gesture(i: usize) -> [Sample; 2] {
    let t = i as f32 / 39.0;
    let bump = 60.0 * libm::sinf(core::f32::consts::PI * t);
    [
        [bump, 0.0, 0.0],
        [0.0, 30.0 * libm::sinf(2.0 * core::f32::consts::PI * t), 0.0],
    ]
}

fn rest() -> [Sample; 2] {
    [[0.0; 3], [0.0; 3]]
}

fn templates() -> Owned {
    let frames: Vec<[Sample; 2]> = (0..40).map(gesture).collect();
    let mut features = Vec::new();
    for j in 0..2 {
        let s: Vec<Sample> = frames.iter().map(|f| f[j]).collect();
        let mut out = [Feature::default(); 64];
        let n = simplify(&s, 2.0, &mut out).unwrap();
        features.push(out[..n].to_vec());
    }
    Owned {
        kinds: std::vec![JointKind::Angle, JointKind::Linear],
        labels: std::vec!["bump"],
        thresholds: std::vec![25.0],
        frames: std::vec![40],
        features: std::vec![features],
        spring: std::vec![frames.iter().flatten().copied().collect()],
        spring_thresholds: std::vec![300.0],
    }
}

/// The stream of [`run`]: rest, the gesture at frame 100, rest, the gesture slower (50
/// frames) at 250, rest.
fn stream() -> Vec<[Sample; 2]> {
    let mut stream: Vec<[Sample; 2]> = (0..100).map(|_| rest()).collect();
    stream.extend((0..40).map(gesture));
    stream.extend((0..110).map(|_| rest()));
    stream.extend((0..50).map(|i| gesture(i * 39 / 49)));
    stream.extend((0..100).map(|_| rest()));
    stream
}

/// Events (label, window end frame, ratio) of a stream through a matcher of `cfg`.
fn events_of(t: &Owned, cfg: MatcherConfig) -> Vec<(String, u64, f32)> {
    events_in(t, cfg, &stream())
}

/// Events (label, window end frame, ratio) of `frames` through a matcher of `cfg`.
fn events_in(t: &Owned, cfg: MatcherConfig, frames: &[[Sample; 2]]) -> Vec<(String, u64, f32)> {
    let mut m = Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(t, cfg).unwrap();
    let mut out = Vec::new();
    let frame_of = |e: &Event<'_>| (e.window_end.micros() / 10_000) as u64;
    for (i, f) in frames.iter().enumerate() {
        for e in m.feed(Instant::from_millis(i as i64 * 10), f).unwrap() {
            assert!(e.window_start <= e.window_end && e.window_end <= e.decided_at);
            out.push((e.label.to_string(), frame_of(&e), e.ratio));
        }
    }
    for e in m.flush() {
        out.push((e.label.to_string(), frame_of(&e), e.ratio));
    }
    out
}

#[test]
fn spring_fires_once_per_gesture_with_its_subsequence() {
    let t = templates();
    let cfg = MatcherConfig {
        metric: Metric::Spring,
        ..MatcherConfig::default()
    };
    let ev = events_of(&t, cfg);
    assert_eq!(ev.len(), 2, "{ev:?}");
    assert!((129..=141).contains(&ev[0].1), "{ev:?}");
    assert!((289..=301).contains(&ev[1].1), "{ev:?}");
    assert!(ev.iter().all(|e| e.2 < 1.0));
}

#[test]
fn spring_needs_frames_and_capacity() {
    let mut t = templates();
    let cfg = MatcherConfig {
        metric: Metric::Spring,
        ..MatcherConfig::default()
    };
    assert!(matches!(
        Matcher::<'_, Owned, 2, 128, 64, 2, 0, 16>::new(&t, cfg),
        Err(StreamError::CapacityExceeded {
            what: Capacity::SpringFrames,
            capacity: 16
        })
    ));
    t.spring_thresholds[0] = f32::NAN;
    assert!(matches!(
        Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(&t, cfg),
        Err(StreamError::BadConfig(ConfigError::SpringThreshold {
            template: 0
        }))
    ));
}

#[test]
fn competition_keeps_the_smaller_ratio() {
    let mut t = templates();
    // A twin of the template with a looser threshold: the same distances, smaller ratios.
    t.labels.push("twin");
    t.thresholds.push(30.0);
    t.frames.push(40);
    t.features.push(t.features[0].clone());
    t.spring.push(t.spring[0].clone());
    t.spring_thresholds.push(400.0);
    for metric in [Metric::Emd, Metric::Spring] {
        let base = MatcherConfig {
            metric,
            hop: 2,
            ..MatcherConfig::default()
        };
        let all = events_of(&t, base);
        assert_eq!(all.len(), 4, "{metric:?} {all:?}");
        let cfg = MatcherConfig {
            compete: Some(Competition::default()),
            ..base
        };
        let won = events_of(&t, cfg);
        assert_eq!(won.len(), 2, "{metric:?} {won:?}");
        assert!(won.iter().all(|e| e.0 == "twin"), "{metric:?} {won:?}");
    }
}

fn run(mode: FeatureMode) -> Vec<(u64, f32)> {
    run_with(mode, None)
}

fn run_with(mode: FeatureMode, refine: Option<f32>) -> Vec<(u64, f32)> {
    let t = templates();
    let cfg = MatcherConfig {
        mode,
        hop: 2,
        refine,
        ..MatcherConfig::default()
    };
    let mut m = Matcher::<'_, Owned, 2, 128, 64, 2, 128>::new(&t, cfg).unwrap();
    let mut events = Vec::new();
    // Rest, the gesture at frame 100, rest, the gesture slower (50 frames) at 250, rest.
    let mut stream: Vec<[Sample; 2]> = (0..100).map(|_| rest()).collect();
    stream.extend((0..40).map(gesture));
    stream.extend((0..110).map(|_| rest()));
    stream.extend((0..50).map(|i| gesture(i * 39 / 49)));
    stream.extend((0..100).map(|_| rest()));
    for (i, f) in stream.iter().enumerate() {
        for e in m.feed(Instant::from_millis(i as i64 * 10), f).unwrap() {
            assert!(
                e.ratio < 1.0 && e.window_start <= e.window_end && e.window_end <= e.decided_at
            );
            events.push(((e.window_end.micros() / 10_000) as u64, e.distance));
        }
    }
    events
}

#[test]
fn fires_once_per_gesture_at_its_end() {
    let ev = run(FeatureMode::Incremental);
    assert_eq!(ev.len(), 2, "{ev:?}");
    // The gestures end at frames 139 and 299; their last frames are near rest, so the best
    // window may end a few frames early.
    assert!((129..=145).contains(&ev[0].0), "{ev:?}");
    assert!((289..=305).contains(&ev[1].0), "{ev:?}");
}

#[test]
fn a_turn_away_the_same_gestures_fire() {
    // The angle joint a full turn up: every window's plain centroid is 360 degrees from the
    // template's, so the bounds go through the circles, and the distances are the same.
    let t = templates();
    let turned: Vec<[Sample; 2]> = stream()
        .iter()
        .map(|f| [[f[0][0] + 360.0, f[0][1] - 360.0, f[0][2]], f[1]])
        .collect();
    let cfg = MatcherConfig::default();
    let (plain, away) = (events_of(&t, cfg), events_in(&t, cfg, &turned));
    assert_eq!(plain.len(), 2, "{plain:?}");
    assert_eq!(plain.len(), away.len(), "{plain:?} {away:?}");
    for (a, b) in plain.iter().zip(&away) {
        assert_eq!((&a.0, a.1), (&b.0, b.1), "{plain:?} {away:?}");
        assert!((a.2 - b.2).abs() < 1e-3, "{plain:?} {away:?}");
    }
}

#[test]
fn the_motion_gate_skips_rest_and_keeps_the_gestures() {
    let t = templates();
    let open = events_of(&t, MatcherConfig::default());
    let gated_cfg = MatcherConfig {
        motion_gate: Some(2.0),
        ..MatcherConfig::default()
    };
    let gated = events_of(&t, gated_cfg);
    // The same two gestures fire, at the same windows and distances.
    assert_eq!(open, gated);
    let mut m = Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(&t, gated_cfg).unwrap();
    for (i, f) in stream().iter().enumerate() {
        m.feed(Instant::from_millis(i as i64 * 10), f).unwrap();
    }
    // Windows of pure rest move nothing: none of them is compared.
    let st = m.stats();
    assert!(st.gated > st.windows / 3, "{st:?}");
    // The template's motion: the bump's path on joint 0 plus the wave's on joint 1.
    let f0 = &t.features[0];
    let mut sets = [[Feature::default(); 64]; 2];
    let mut lens = [0usize; 2];
    for j in 0..2 {
        sets[j][..f0[j].len()].copy_from_slice(&f0[j]);
        lens[j] = f0[j].len();
    }
    let mv = motion(&sets, &lens, &[1.0, 1.0]);
    assert!((230.0..250.0).contains(&mv), "{mv}");
    assert_eq!(motion(&sets, &lens, &[0.0, 0.0]), 0.0);
    for bad in [0.5, f32::NAN, f32::INFINITY] {
        let cfg = MatcherConfig {
            motion_gate: Some(bad),
            ..MatcherConfig::default()
        };
        assert!(matches!(
            Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(&t, cfg),
            Err(StreamError::BadConfig(ConfigError::MotionGate))
        ));
    }
}

/// The most EMD work one frame did, the stats, and every event (with the frame that decided
/// it), over the test stream.
fn budgeted_run(t: &Owned, cfg: MatcherConfig) -> (u64, MatcherStats, Vec<(Event<'_>, u64)>) {
    let mut m = Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(t, cfg).unwrap();
    let (mut before, mut most) = (0, 0);
    let mut events = Vec::new();
    for (i, f) in stream().iter().enumerate() {
        for e in m.feed(Instant::from_millis(i as i64 * 10), f).unwrap() {
            events.push((e, i as u64));
        }
        let work = m.stats().emd_work;
        most = most.max(work - before);
        before = work;
    }
    let last = stream().len() as u64;
    events.extend(m.flush().into_iter().map(|e| (e, last)));
    (most, m.stats(), events)
}

#[test]
fn a_budget_bounds_the_work_of_a_frame_and_only_delays_the_events() {
    let t = templates();
    for hop in [4u32, 8] {
        let open_cfg = MatcherConfig {
            hop,
            ..MatcherConfig::default()
        };
        let (open_most, open_stats, open) = budgeted_run(&t, open_cfg);
        assert!(!open.is_empty());
        assert_eq!(open_stats.budget_stops, 0);
        assert_eq!(open_stats.max_lag, 0);
        // A budget no frame reaches changes nothing.
        let loose = MatcherConfig {
            budget: Some(u32::MAX / 2),
            ..open_cfg
        };
        assert_eq!(open, budgeted_run(&t, loose).2);
        // The largest single step: an EMD's set-up at 64 points a side.
        let step = 3 * 64 * 64 + 2 * 64;
        // Budgets of a third and a half of the busiest unlimited frame.
        for budget in [open_most / 3, open_most / 2] {
            let budget = budget as u32;
            let cfg = MatcherConfig {
                budget: Some(budget),
                ..open_cfg
            };
            let (most, st, limited) = budgeted_run(&t, cfg);
            let at = format!("hop {hop}, budget {budget}: {st:?}");
            assert!(most <= u64::from(budget) + step, "{at}: {most}");
            assert!(most < open_most, "{at}: {most} against {open_most}");
            assert!(st.budget_stops > 0 && st.max_lag > 0, "{at}");
            assert_eq!(st.dropped_evaluations, 0, "{at}");
            // Every evaluation is made, on the same windows: the same events, bit for bit,
            // decided later (evaluations carried over frames queue the boundaries that
            // arrive meanwhile, with their samples).
            assert_eq!(limited.len(), open.len(), "{at}: {limited:?}");
            for ((a, fa), (b, fb)) in open.iter().zip(&limited) {
                let decided = Event {
                    decided_at: a.decided_at,
                    ..*b
                };
                assert_eq!(*a, decided, "{at}");
                assert!(fb >= fa && fb - fa <= st.max_lag, "{at}: {fa} {fb}");
                assert!(b.decided_at >= a.decided_at);
            }
        }
    }
    let cfg = MatcherConfig {
        budget: Some(0),
        ..MatcherConfig::default()
    };
    assert!(matches!(
        Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(&t, cfg),
        Err(StreamError::BadConfig(ConfigError::Budget))
    ));
}

#[test]
fn a_budget_too_small_for_the_stream_drops_whole_evaluations() {
    let t = templates();
    let cfg = MatcherConfig {
        budget: Some(1),
        ..MatcherConfig::default()
    };
    let (_, st, events) = budgeted_run(&t, cfg);
    assert!(st.dropped_evaluations > 0, "{st:?}");
    assert!(st.max_lag <= max_lag(1), "{st:?}");
    // The queue bounds how late a decision comes; whatever fires still is below its
    // threshold, on a window that ends before its decision.
    for (e, _) in &events {
        assert!(e.ratio < 1.0 && e.window_end <= e.decided_at, "{e:?}");
    }
}

#[test]
fn batch_features_give_the_same_events() {
    let a = run(FeatureMode::Incremental);
    let b = run(FeatureMode::Batch);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!(x.0.abs_diff(y.0) <= 2, "{a:?} {b:?}");
    }
}

#[test]
fn refined_features_come_nearer_batch_features() {
    let b = run(FeatureMode::Batch);
    let plain = run(FeatureMode::Incremental);
    let refined = run_with(FeatureMode::Incremental, Some(0.05));
    // On this stream the refined features are batch DP's, bit for bit; the plain ones not.
    assert_eq!(refined, b);
    assert_ne!(plain, b);
    let t = templates();
    for (mode, f, expected) in [
        (FeatureMode::Incremental, 0.0, ConfigError::Refine),
        (FeatureMode::Incremental, 1.5, ConfigError::Refine),
        (FeatureMode::Incremental, f32::NAN, ConfigError::Refine),
        (FeatureMode::Batch, 0.5, ConfigError::RefineMode),
    ] {
        let cfg = MatcherConfig {
            mode,
            refine: Some(f),
            ..MatcherConfig::default()
        };
        assert!(matches!(
            Matcher::<'_, Owned, 2, 128, 64, 2, 128>::new(&t, cfg),
            Err(StreamError::BadConfig(e)) if e == expected
        ));
    }
}

#[test]
fn bad_frames_are_rejected_and_skipped() {
    let t = templates();
    let mut m = Matcher::<'_, Owned, 2, 128, 64, 2>::new(&t, MatcherConfig::default()).unwrap();
    assert_eq!(
        m.feed(Instant::ZERO, &[[0.0; 3]]).unwrap_err(),
        StreamError::JointCountMismatch {
            expected: 2,
            found: 1
        }
    );
    assert_eq!(
        m.feed(Instant::ZERO, &[[f32::NAN, 0.0, 0.0], [0.0; 3]])
            .unwrap_err(),
        StreamError::NonFinite { joint: 0 }
    );
    assert!(m.feed(Instant::from_millis(5), &rest()).is_ok());
    assert_eq!(
        m.feed(Instant::ZERO, &rest()).unwrap_err(),
        StreamError::TimeWentBack
    );
    assert_eq!(m.stats().frames, 1);
}

#[test]
fn capacities_are_checked() {
    let t = templates();
    // 40 frames at scale 1.25 need 50 frames of ring.
    assert!(matches!(
        Matcher::<'_, Owned, 2, 32, 64, 2>::new(&t, MatcherConfig::default()),
        Err(StreamError::CapacityExceeded {
            what: Capacity::Frames,
            ..
        })
    ));
    assert!(matches!(
        Matcher::<'_, Owned, 1, 128, 64, 2>::new(&t, MatcherConfig::default()),
        Err(StreamError::CapacityExceeded {
            what: Capacity::Joints,
            ..
        })
    ));
    // With a budget the ring also holds the lag of max_lag(hop) frames (4 at hop 1).
    assert!(Matcher::<'_, Owned, 2, 50, 64, 2>::new(&t, MatcherConfig::default()).is_ok());
    let budgeted = MatcherConfig {
        budget: Some(100),
        ..MatcherConfig::default()
    };
    assert_eq!(max_lag(1), 4);
    assert!(matches!(
        Matcher::<'_, Owned, 2, 53, 64, 2>::new(&t, budgeted),
        Err(StreamError::CapacityExceeded {
            what: Capacity::Frames,
            capacity: 53
        })
    ));
    assert!(Matcher::<'_, Owned, 2, 54, 64, 2>::new(&t, budgeted).is_ok());
    let batch = MatcherConfig {
        mode: FeatureMode::Batch,
        ..MatcherConfig::default()
    };
    assert!(matches!(
        Matcher::<'_, Owned, 2, 128, 64, 2, 0>::new(&t, batch),
        Err(StreamError::BadConfig(ConfigError::RawRing {
            needed: 50,
            capacity: 0
        }))
    ));
}

#[test]
fn each_bad_setting_is_named_by_its_config_error() {
    let t = templates();
    let d = MatcherConfig::default();
    let mut nan_scale = d;
    nan_scale.scales[1] = f32::NAN;
    for (cfg, expected, shown) in [
        (
            MatcherConfig { hop: 0, ..d },
            ConfigError::Hop,
            "hop must be at least 1",
        ),
        (
            MatcherConfig {
                scale_count: 0,
                ..d
            },
            ConfigError::ScaleCount,
            "scale count must be 1 to 4",
        ),
        (
            MatcherConfig {
                scale_count: 5,
                ..d
            },
            ConfigError::ScaleCount,
            "scale count must be 1 to 4",
        ),
        (
            nan_scale,
            ConfigError::Scale { index: 1 },
            "scale 1 must be finite, above 0 and at most 4",
        ),
        (
            MatcherConfig {
                compete: Some(Competition {
                    hold: 10,
                    overlap: 1.5,
                }),
                ..d
            },
            ConfigError::Overlap,
            "competition overlap must be from 0 to 1",
        ),
    ] {
        let e = Matcher::<'_, Owned, 2, 128, 64, 2>::new(&t, cfg).err();
        assert_eq!(e, Some(StreamError::BadConfig(expected)), "{cfg:?}");
        assert_eq!(expected.to_string(), shown);
        assert_eq!(
            StreamError::BadConfig(expected).to_string(),
            std::format!("unusable matcher configuration: {shown}")
        );
    }
    // The templates' own settings: a template too short, then a threshold not finite.
    let mut short = templates();
    short.frames[0] = 1;
    assert_eq!(
        Matcher::<'_, Owned, 2, 128, 64, 2>::new(&short, d).err(),
        Some(StreamError::BadConfig(ConfigError::TemplateFrames {
            template: 0
        }))
    );
    let mut loose = templates();
    loose.thresholds[0] = f32::INFINITY;
    assert_eq!(
        Matcher::<'_, Owned, 2, 128, 64, 2>::new(&loose, d).err(),
        Some(StreamError::BadConfig(ConfigError::Threshold {
            template: 0
        }))
    );
}

/// What an observer heard: every report, in order.
#[derive(Default)]
struct Recorder {
    evaluated: Vec<Evaluated>,
    decided: Vec<(usize, i64)>,
    removed: Vec<((usize, i64), Removal)>,
    fired: Vec<(usize, i64)>,
}

impl Observer for Recorder {
    fn evaluated(&mut self, e: &Evaluated) {
        self.evaluated.push(*e);
    }
    fn decided(&mut self, e: &Event<'_>) {
        self.decided.push((e.template, e.window_end.micros()));
    }
    fn removed(&mut self, e: &Event<'_>, why: Removal) {
        self.removed
            .push(((e.template, e.window_end.micros()), why));
    }
    fn fired(&mut self, e: &Event<'_>) {
        self.fired.push((e.template, e.window_end.micros()));
    }
}

/// Feed `frames` to two matchers of `cfg`, one observed: the events of every frame and the
/// stats must be equal, and the observer's reports must add up to the stats and the events.
fn observed_equals_plain(t: &Owned, cfg: MatcherConfig, frames: &[[Sample; 2]]) -> Recorder {
    let mut plain = Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(t, cfg).unwrap();
    let mut seen = Matcher::<'_, Owned, 2, 128, 64, 2, 0, 64>::new(t, cfg).unwrap();
    let mut rec = Recorder::default();
    let mut returned = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        let at = Instant::from_millis(i as i64 * 10);
        let a = plain.feed(at, f);
        let b = seen.feed_observed(at, f, &mut rec);
        assert_eq!(a, b, "frame {i}");
        returned.extend(
            b.unwrap()
                .iter()
                .map(|e| (e.template, e.window_end.micros())),
        );
    }
    loop {
        let a = plain.flush();
        let b = seen.flush_observed(&mut rec);
        assert_eq!(a, b);
        if b.is_empty() {
            break;
        }
        returned.extend(b.iter().map(|e| (e.template, e.window_end.micros())));
    }
    let st = seen.stats();
    assert_eq!(plain.stats(), st);
    let count = |o: fn(&Outcome) -> bool| rec.evaluated.iter().filter(|e| o(&e.outcome)).count();
    assert_eq!(rec.evaluated.len() as u64, st.windows, "{st:?}");
    assert_eq!(count(|o| *o == Outcome::Gated) as u64, st.gated, "{st:?}");
    assert_eq!(
        count(|o| matches!(o, Outcome::Above { .. })) as u64,
        st.abandoned,
        "{st:?}"
    );
    assert_eq!(rec.decided.len() as u64, st.events, "{st:?}");
    assert_eq!(rec.removed.len() as u64, st.suppressed, "{st:?}");
    assert_eq!(rec.fired, returned);
    for e in &rec.evaluated {
        assert!(e.window_start <= e.window_end, "{e:?}");
        match e.outcome {
            Outcome::Distance(d) => assert!(d >= 0.0, "{e:?}"),
            Outcome::Above { lower_bound } => assert!(lower_bound > 0.0, "{e:?}"),
            Outcome::Gated | Outcome::Dropped => {}
        }
    }
    rec
}

/// The test templates and a twin of a looser threshold (the same distances, smaller ratios).
fn twins() -> Owned {
    let mut t = templates();
    t.labels.push("twin");
    t.thresholds.push(30.0);
    t.frames.push(40);
    t.features.push(t.features[0].clone());
    t.spring.push(t.spring[0].clone());
    t.spring_thresholds.push(400.0);
    t
}

/// Settings that exercise every report: plain, gated, competing, budgeted (short enough to
/// drop evaluations), SPRING.
fn observed_configs() -> [MatcherConfig; 6] {
    let d = MatcherConfig::default();
    [
        d,
        MatcherConfig {
            motion_gate: Some(2.0),
            hop: 2,
            ..d
        },
        MatcherConfig {
            compete: Some(Competition::default()),
            ..d
        },
        MatcherConfig {
            budget: Some(200),
            hop: 2,
            ..d
        },
        MatcherConfig {
            budget: Some(1),
            ..d
        },
        MatcherConfig {
            metric: Metric::Spring,
            compete: Some(Competition::default()),
            ..d
        },
    ]
}

#[test]
fn the_observer_hears_every_window_and_event_and_changes_nothing() {
    let t = twins();
    let mut heard = [false; 4];
    for cfg in observed_configs() {
        let rec = observed_equals_plain(&t, cfg, &stream());
        heard[0] |= rec.evaluated.iter().any(|e| e.outcome == Outcome::Gated);
        heard[1] |= rec.evaluated.iter().any(|e| e.outcome == Outcome::Dropped);
        heard[2] |= !rec.removed.is_empty();
        heard[3] |= rec
            .evaluated
            .iter()
            .any(|e| matches!(e.outcome, Outcome::Distance(d) if d < 25.0));
    }
    // Each kind of report happened on some setting.
    assert_eq!(heard, [true; 4]);
    // Competition between the twins: each gesture's loser is removed, beaten by the twin.
    let rec = observed_equals_plain(&t, observed_configs()[2], &stream());
    assert_eq!(rec.removed.len(), 2);
    assert!(rec
        .removed
        .iter()
        .all(|((k, _), why)| *k == 0 && *why == Removal::Beaten { by: 1 }));
    assert_eq!(rec.fired.len(), 2);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// Random streams (rest, gestures at random speeds and sizes, noise): observed and plain
    /// matchers give the same events and the reports add up, on every setting.
    #[test]
    fn observing_never_changes_the_events(
        parts in proptest::collection::vec((0u8..3, 10usize..80, 0.5f32..1.5), 1..8),
        noise in 0.0f32..3.0,
        seed in 0u32..1000,
    ) {
        let mut frames = Vec::new();
        let mut r = seed;
        let mut jitter = || {
            r = r.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            noise * ((r >> 16) as f32 / 32_768.0 - 1.0)
        };
        for (kind, len, size) in parts {
            for i in 0..len {
                let mut f = match kind {
                    0 => rest(),
                    _ => gesture(i * 39 / (len - 1)),
                };
                for s in f.iter_mut().flatten() {
                    *s = *s * size + jitter();
                }
                frames.push(f);
            }
        }
        let t = twins();
        for cfg in observed_configs() {
            observed_equals_plain(&t, cfg, &frames);
        }
    }
}
