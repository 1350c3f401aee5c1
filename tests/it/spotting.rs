//! Streaming on the real bundled clips (`data/cmu-demo`): the incremental simplifier's windows
//! hold every sample within epsilon, and the matcher's events with incremental features stay
//! within a bound of those with batch Douglas-Peucker on the same windows (plain features at most
//! 55% of the events differ, refined at 0.05 at most 10%).

use morphmatch::cli::args::{matcher_config, MatchArgs};
use morphmatch::motion::Clip;
use morphmatch::spotting::templates::{
    cut_templates, demo_clips, new_matcher, replay, SpotEvent, TemplateSet,
};
use morphmatch_core::incremental::Incremental;
use morphmatch_core::matcher::{FeatureMode, MatcherConfig};
use morphmatch_core::motion::Feature;

use crate::fixtures::demo;

fn clips() -> Vec<(String, Clip)> {
    demo_clips().unwrap()
}

#[test]
fn incremental_windows_hold_every_sample_within_epsilon() {
    let eps = 10.0f32;
    let window = 120u64;
    let mut checked = 0u64;
    let mut out = vec![Feature::default(); 512];
    for (name, clip) in clips() {
        for j in 0..clip.joint_count() {
            let s = clip.series(j);
            let mut inc = Incremental::<512>::new();
            for (i, &p) in s.iter().enumerate() {
                inc.push(i as u64, p, eps * eps);
                if (i as u64) < window {
                    continue;
                }
                let start = i as u64 - window;
                let n = inc.window(start, &mut out).unwrap();
                let f = &out[..n];
                for (k, q) in s[start as usize..=i].iter().enumerate() {
                    let t = k as f32 / window as f32;
                    let seg = f.windows(2).find(|w| w[0].t <= t && t <= w[1].t).unwrap();
                    let u = if seg[1].t > seg[0].t {
                        (t - seg[0].t) / (seg[1].t - seg[0].t)
                    } else {
                        0.0
                    };
                    let d: f32 = (0..3)
                        .map(|c| {
                            let e = q[c] - (seg[0].p[c] + (seg[1].p[c] - seg[0].p[c]) * u);
                            e * e
                        })
                        .sum::<f32>()
                        .sqrt();
                    assert!(
                        d <= eps * 1.0001 + 1e-3,
                        "{name} joint {j} frame {i} sample {k}: {d}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 1_000_000, "checked {checked} samples");
}

/// How two runs' events differ: events of the same template decided within 0.25 s of each other
/// are paired (one to one).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Differences {
    /// Events of either run without a pair.
    differ: usize,
    /// Of those, events within a tenth of their threshold (`ratio` at least 0.9).
    near: usize,
    /// All events, pairs counted once.
    total: usize,
}

impl std::ops::AddAssign for Differences {
    fn add_assign(&mut self, o: Self) {
        self.differ += o.differ;
        self.near += o.near;
        self.total += o.total;
    }
}

fn differences(a: &[SpotEvent], b: &[SpotEvent]) -> Differences {
    let mut used = vec![false; b.len()];
    let mut unpaired = Vec::new();
    for e in a {
        let hit = b.iter().enumerate().position(|(i, x)| {
            !used[i] && x.template == e.template && (x.decided_s - e.decided_s).abs() <= 0.25
        });
        match hit {
            Some(i) => used[i] = true,
            None => unpaired.push(e),
        }
    }
    let before = unpaired.len();
    unpaired.extend(b.iter().zip(&used).filter(|(_, u)| !**u).map(|(x, _)| x));
    Differences {
        differ: unpaired.len(),
        near: unpaired.iter().filter(|e| e.ratio >= 0.9).count(),
        total: a.len() + unpaired.len() - before,
    }
}

/// The differences of the mode against batch features over the bundled clips, the matcher set
/// as `base` otherwise; the events are printed unless `quiet`.
fn against_batch(
    set: &TemplateSet,
    clips: &[(String, Clip)],
    base: MatcherConfig,
    refine: Option<f32>,
    quiet: bool,
) -> Differences {
    let mut sum = Differences::default();
    for (name, clip) in clips {
        let mut runs = Vec::new();
        for (mode, refine) in [
            (FeatureMode::Incremental, refine),
            (FeatureMode::Batch, None),
        ] {
            let cfg = MatcherConfig {
                mode,
                refine,
                ..base
            };
            let mut m = new_matcher(set, cfg).unwrap();
            runs.push(replay(&mut m, clip).unwrap().events);
        }
        let show = |v: &Vec<SpotEvent>| {
            v.iter()
                .map(|e| format!("{}@{:.2}:{:.0}", e.label, e.decided_s, e.distance))
                .collect::<Vec<_>>()
                .join(" ")
        };
        if !quiet {
            eprintln!(
                "{name} {refine:?}: inc [{}]\n{name}: bat [{}]",
                show(&runs[0]),
                show(&runs[1])
            );
        }
        sum += differences(&runs[0], &runs[1]);
    }
    sum
}

/// The test's matcher: hop 4, no competition, no motion gate.
fn test_config() -> MatcherConfig {
    MatcherConfig {
        hop: 4,
        ..MatcherConfig::default()
    }
}

/// The matcher as `spot` runs it with no flag, for the bundled clips' 120 Hz (hop 2, competition
/// held 0.3 s, motion gate 2).
fn cli_config() -> MatcherConfig {
    matcher_config(&MatchArgs::default(), 120.0).unwrap()
}

/// The differing events over nine template sets (1 to 3 cuts a clip, thresholds at 0.5 to 0.7 of
/// the nearest other template), plain and refined at 0.1 and 0.05, with the test's matcher and
/// with the CLI's: refined features have fewer than half the plain features' differing events.
/// `cargo test --release --test it -- --ignored refined_features_halve --nocapture` prints the
/// table of docs/measurements.md ("Spotting").
#[test]
#[ignore = "a survey: 54 matcher runs a mode over the bundled clips, for the figures of docs/measurements.md"]
fn refined_features_halve_the_differing_events_over_nine_template_sets() {
    let clips = clips();
    let modes = [None, Some(0.1), Some(0.05)];
    for (what, base) in [("test", test_config()), ("cli", cli_config())] {
        let mut sums = [Differences::default(); 3];
        for per in [1usize, 2, 3] {
            for factor in [0.5f32, 0.6, 0.7] {
                let set = cut_templates(&clips, per, 16, factor).unwrap();
                let mut row = format!("{what}: {per} a clip, x{factor}:");
                for (i, f) in modes.iter().enumerate() {
                    let d = against_batch(&set, &clips, base, *f, true);
                    sums[i] += d;
                    row += &format!("  {f:?} {} of {}", d.differ, d.total);
                }
                println!("{row}");
            }
        }
        for (f, d) in modes.iter().zip(&sums) {
            println!(
                "{what} matcher, {f:?}: {} of {} events differ, {} of them within a tenth of \
                 their threshold",
                d.differ, d.total, d.near
            );
        }
        assert!(
            sums[1].differ * 2 < sums[0].differ && sums[2].differ * 2 < sums[0].differ,
            "{sums:?}"
        );
    }
}

/// One template from the middle of each bundled clip, at 0.6 of its nearest other template.
fn middle_templates(clips: &[(String, Clip)]) -> TemplateSet {
    cut_templates(clips, 1, 8, 0.6).unwrap()
}

/// With plain incremental features at most 55% of the events differ from batch Douglas-Peucker's
/// (at least 8 events). Opening-window key points differ from batch DP's by about epsilon per
/// joint, which moves distances near a threshold across it (docs/measurements.md, "Spotting",
/// incremental against batch features).
#[test]
fn plain_incremental_events_differ_from_batch_in_at_most_55_percent() {
    let clips = clips();
    let set = middle_templates(&clips);
    let Differences { differ, total, .. } = against_batch(&set, &clips, test_config(), None, false);
    eprintln!("incremental vs batch: {differ} of {total} events differ");
    assert!(total >= 8);
    assert!(
        (differ as f64) <= 0.55 * total as f64,
        "{differ} of {total} events differ"
    );
}

/// With refined features (the simplifiers at a twentieth of epsilon, each window simplified
/// again at epsilon) at most 10% of the events differ from batch Douglas-Peucker's (at least 8
/// events).
#[test]
fn refined_incremental_events_differ_from_batch_in_at_most_10_percent() {
    let clips = clips();
    let set = middle_templates(&clips);
    let Differences { differ, total, .. } =
        against_batch(&set, &clips, test_config(), Some(0.05), false);
    eprintln!("refined (0.05) vs batch: {differ} of {total} events differ");
    assert!(total >= 8);
    assert!(
        (differ as f64) <= 0.1 * total as f64,
        "{differ} of {total} events differ"
    );
}

#[test]
fn the_bundled_clips_come_with_their_labels() {
    assert!(demo("labels.csv").is_file());
}
