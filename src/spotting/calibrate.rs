//! Threshold calibration on recordings: one factor for every template's threshold, chosen by the
//! macro F1 of the real matcher on recordings with truth (docs/design.md, "Templates").
//!
//! A template's threshold from its examples (`mean + k σ` of its within-label distances) is set
//! on the cut examples, one window each. A stream is searched over every window, scale and
//! offset, so every template finds closer windows in it than in cut examples, and the competition
//! between templates changes which events survive. The factor that scales all thresholds is
//! therefore chosen where it matters: each factor of [`SWEEP`] multiplies the thresholds, the
//! recordings are spotted with the core's matcher (competition and all, as `spot` runs it), the
//! events are scored against the truth ([`crate::spotting::score`]), and the factor of the best macro F1
//! wins (the smaller factor on a tie: fewer false alarms).
//!
//! A template must not be calibrated on the recording it was cut from: it is at distance 0 from
//! its own example, which makes tight thresholds look right. A recording can be spotted with the
//! templates cut from it masked out ([`Recording::excluded`]: they cannot fire there), and its
//! truth points of a label whose every template is masked are then not scored. `eval-spot
//! --train` calibrates on the files it is given; `templates build` sets each template's
//! threshold apart instead ([`crate::spotting::decide`]).

use std::collections::BTreeMap;

use morphmatch_core::matcher::{MatcherConfig, Templates};

use crate::error::Error;
use crate::motion::Clip;
use crate::parallel::par_map;
use crate::spotting::score::{score, Detection, TruthPoint};
use crate::spotting::templates::{new_matcher, replay, stream_error, SpotEvent, WithThresholds};

/// The threshold factors tried.
pub const SWEEP: &[f32] = &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2];

/// A recording to spot: its name in the truth file and its clip, for spotting in the templates'
/// joint order and frame rate ([`conform`](crate::spotting::setup::conform)).
#[derive(Debug, Clone)]
pub struct Recording {
    /// The name truth points use (the file name, or `name#seq`).
    pub name: String,
    /// The frames.
    pub clip: Clip,
    /// The templates cut from this recording: they do not fire in it (a template is at distance
    /// 0 from its own example), and its truth points of a label whose every template is here
    /// are not scored.
    pub excluded: Vec<usize>,
}

/// What a sweep found.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The factor chosen.
    pub factor: f32,
    /// Every factor tried with its macro F1 on the recordings.
    pub points: Vec<(f32, f64)>,
}

impl Sweep {
    /// The macro F1 of the chosen factor.
    pub fn best_f1(&self) -> f64 {
        self.points
            .iter()
            .find(|p| p.0 == self.factor)
            .map_or(0.0, |p| p.1)
    }
}

/// Spot every recording with `set` and `cfg` (two at a time); events per recording name.
///
/// # Errors
/// A matcher error of the core, with the recording's name.
pub fn spot_all<T: Templates + Sync>(
    set: &T,
    cfg: MatcherConfig,
    recordings: &[Recording],
) -> Result<BTreeMap<String, Vec<SpotEvent>>, Error> {
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(2);
    let spotted = par_map(
        recordings,
        workers,
        None,
        "spotting",
        || (),
        |_, r| {
            let masked = WithThresholds::masked(set, &r.excluded);
            let mut m = new_matcher(&masked, cfg).map_err(Error::new)?;
            let rep = replay(&mut m, &r.clip)
                .map_err(|e| stream_error(e, &cfg).context(r.name.clone()))?;
            Ok((r.name.clone(), rep.events))
        },
    )?;
    Ok(spotted.into_iter().collect())
}

/// Events as the evaluation sees them: label and decision time.
pub fn detections(ev: &BTreeMap<String, Vec<SpotEvent>>) -> BTreeMap<String, Vec<Detection>> {
    ev.iter()
        .map(|(f, v)| {
            let d = v
                .iter()
                .map(|e| Detection {
                    label: e.label.clone(),
                    time_s: e.decided_s,
                })
                .collect();
            (f.clone(), d)
        })
        .collect()
}

/// Try every factor of [`SWEEP`] (times `base`) on `recordings` and keep the best.
///
/// # Errors
/// As [`spot_all`].
pub fn sweep<T: Templates + Sync>(
    set: &T,
    base: f32,
    cfg: MatcherConfig,
    recordings: &[Recording],
    truth: &[TruthPoint],
    tolerance: f64,
) -> Result<Sweep, Error> {
    let truth = scored(set, recordings, truth);
    let mut points = Vec::with_capacity(SWEEP.len());
    for &f in SWEEP {
        let cand = WithThresholds::scaled(set, base * f);
        let ev = spot_all(&cand, cfg, recordings)?;
        let f1 = score(&truth, &detections(&ev), tolerance).macro_prf().2;
        points.push((f, f1));
    }
    let factor = best(&points);
    Ok(Sweep { factor, points })
}

/// The truth points a calibration scores: those of a recording whose label has a template that
/// may fire in it (not every template of the label was cut from that recording).
pub fn scored<T: Templates>(
    set: &T,
    recordings: &[Recording],
    truth: &[TruthPoint],
) -> Vec<TruthPoint> {
    truth
        .iter()
        .filter(|p| {
            recordings
                .iter()
                .find(|r| r.name == p.file)
                .is_none_or(|r| {
                    (0..set.count()).any(|k| set.label(k) == p.label && !r.excluded.contains(&k))
                })
        })
        .cloned()
        .collect()
}

/// The factor of the highest F1, the smallest on a tie; 1 (the thresholds as they are) when no
/// factor found a true positive or nothing was tried.
fn best(points: &[(f32, f64)]) -> f32 {
    points
        .iter()
        .copied()
        .fold(None, |b: Option<(f32, f64)>, x| match b {
            Some(b) if b.1 >= x.1 => Some(b),
            _ => Some(x),
        })
        .filter(|b| b.1 > 0.0)
        .map_or(1.0, |b| b.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use morphmatch_core::motion::JointKind;

    fn set(labels: &[&str]) -> crate::spotting::templates::TemplateSet {
        crate::spotting::templates::TemplateSet {
            names: vec!["j".into()],
            kinds: vec![JointKind::Linear],
            weights: vec![1.0],
            lambda: 1.0,
            epsilon: 0.1,
            fps: 30.0,
            templates: labels
                .iter()
                .map(|l| crate::spotting::templates::Template {
                    label: (*l).into(),
                    threshold: 2.0,
                    frames: 10,
                    features: vec![vec![]],
                    spring: vec![],
                    spring_threshold: 3.0,
                })
                .collect(),
        }
    }

    fn point(file: &str, label: &str) -> TruthPoint {
        TruthPoint {
            file: file.into(),
            time_s: 1.0,
            label: label.into(),
            start_s: None,
        }
    }

    #[test]
    fn a_recording_neither_fires_nor_scores_the_templates_cut_from_it() {
        let s = set(&["A", "A", "B"]);
        let clip = Clip::new(
            vec!["j".into()],
            vec![JointKind::Linear],
            vec![vec![]],
            30.0,
        )
        .unwrap();
        let rec = |name: &str, excluded: Vec<usize>| Recording {
            name: name.into(),
            clip: clip.clone(),
            excluded,
        };
        let masked = WithThresholds::masked(&s, &[0, 2]);
        assert_eq!(
            (0..3).map(|k| masked.threshold(k)).collect::<Vec<_>>(),
            [0.0, 2.0, 0.0]
        );
        assert_eq!(masked.spring_threshold(0), 0.0);
        assert_eq!(masked.spring_threshold(1), 3.0);
        // r1 gave both A templates, r2 the B one: r1's A points and r2's B points are not
        // scored; every other point is, also those of recordings not spotted.
        let recs = [rec("r1", vec![0, 1]), rec("r2", vec![2])];
        let truth = [
            point("r1", "A"),
            point("r1", "B"),
            point("r2", "A"),
            point("r2", "B"),
            point("r3", "B"),
        ];
        let kept: Vec<(String, String)> = scored(&s, &recs, &truth)
            .into_iter()
            .map(|p| (p.file, p.label))
            .collect();
        let want = [("r1", "B"), ("r2", "A"), ("r3", "B")];
        assert_eq!(
            kept,
            want.map(|(f, l)| (f.to_string(), l.to_string())).to_vec()
        );
    }

    #[test]
    fn best_takes_the_highest_then_the_smallest() {
        assert_eq!(best(&[(0.5, 0.2), (0.7, 0.4), (0.9, 0.4), (1.0, 0.1)]), 0.7);
        assert_eq!(best(&[]), 1.0);
        assert_eq!(best(&[(0.3, 0.0), (0.4, 0.0)]), 1.0);
    }
}
