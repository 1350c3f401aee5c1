//! Cutting a person's repetitions out of a stream with no hand-made times (`templates record`):
//! a repetition is a burst of motion between rests.
//!
//! # The motion measure
//!
//! Per frame, the body's speed: the sum over joints of each joint's displacement from the
//! previous frame, times the frame rate (positions: Euclidean, in the data's units a second;
//! angles: each channel's difference wrapped to (-180, 180] degrees, then Euclidean). It is
//! smoothed by a trailing mean over [`SegmentConfig::smooth_s`]; the times of a cut are moved
//! back by half that window, the mean's delay.
//!
//! # The rest level
//!
//! The stream starts with a still moment of [`SegmentConfig::still_s`] seconds (the person is
//! asked to stand still): its smoothed speeds give the rest level, `median + max(k spread,
//! (r - 1) median)`, the spread being the median absolute deviation times 1.4826, with `k` =
//! [`SegmentConfig::rest_sds`] and `r` = [`SegmentConfig::rest_ratio`], so that sensor noise (a
//! Kinect's jitter), a living body's sway and the jump of a skeleton first found do not count as
//! motion. The still moment is the first window of that length with no speed above the level
//! learned from it: a person still moving when the stream starts is waited for. At rest, a later
//! window of that length that is quieter (a lower level learned from it, none of its speeds above
//! it) lowers the level: a person who settles after the start, or a skeleton that steadies once
//! found. A window of repeated frames (no speed at all: a frozen feed) does not.
//!
//! # Repetitions
//!
//! A gesture's cuts are its repetitions ([`Repetitions`]) only if each reaches, in pose, at least
//! [`SegmentConfig::reach_ratio`] of the largest among them ([`Cut::reach`]): a smaller movement is
//! a fidget or a sway, dropped even when it came first.
//!
//! # Bursts
//!
//! A burst starts when the smoothed speed rises above the rest level and ends at the last frame
//! above it once the speed has stayed at or under it for [`SegmentConfig::gap_s`] (a stroke's
//! turnaround, shorter, does not end it). A repetition ends where it started: while the pose is
//! farther from the burst's first pose than [`SegmentConfig::hold_ratio`] of the burst's largest
//! distance from it so far, the person is holding the gesture's apex (the return is still to
//! come) and the burst goes on, for at most [`SegmentConfig::hold_s`] of stillness (a gesture
//! that ends elsewhere, a step or a turn, ends too). A burst that ended so, away from its first
//! pose, waits for the next: if that one ends back within the same fraction of the first
//! burst's reach from its first pose, and the two fit in [`SegmentConfig::max_s`], they are one
//! repetition (a stroke, a long hold, the return); otherwise each is its own, given once the
//! next has ended or `max_s` from its start has passed at rest. A burst shorter than
//! [`SegmentConfig::min_s`] is dropped (a twitch). A burst that reaches [`SegmentConfig::max_s`]
//! ends at a rest, held pose or not; without a rest (repetitions performed back to back) it is
//! cut at its slowest moment, the least smoothed speed at least `min_s` from either end, and the
//! rest goes on as the next burst (its reach measured from the pose at the cut, its end still
//! back near the whole burst's first pose).
//!
//! # The apex
//!
//! Each cut's action point ([`Cut::apex`]) is its frame farthest in pose from its first frame
//! (the same distance as the speed's, between two poses): where a stroke turns round or a pose is
//! held, the moment a trigger should fire, not the end of the return.
//!
//! # Contract
//!
//! Pure: no I/O, no clock; frames are pushed one at a time with their joints' kinds
//! ([`Segmenter::push`]) and a cut comes back when it is decided. Non-finite samples count as no
//! motion. Memory: the current burst's smoothed speeds, distances from its first pose and poses
//! (at most `max_s` of each), its first pose, the poses over the smoothing's delay, the
//! smoothing window, the rest under way (at most `still_s`) and one held burst's first pose.

use std::collections::VecDeque;

use morphmatch_core::motion::{JointKind, Sample};

use crate::error::Error;
use crate::motion::Clip;

/// How repetitions are cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentConfig {
    /// Seconds at the start that are still: the rest level is learned over them.
    pub still_s: f64,
    /// Seconds of the trailing mean that smooths the speed.
    pub smooth_s: f64,
    /// Spreads (robust standard deviations) of the still moment's speed above its median that
    /// are still rest.
    pub rest_sds: f64,
    /// The rest level is at least this many times the still moment's median speed.
    pub rest_ratio: f64,
    /// Seconds under the rest level that end a burst.
    pub gap_s: f64,
    /// A burst ends only once its pose is back within this fraction of its largest distance
    /// from its first pose (1 or more: at any rest, held pose or not).
    pub hold_ratio: f64,
    /// Seconds under the rest level that end a burst even away from its first pose (the
    /// longest hold: a gesture that ends elsewhere, a step or a turn, still ends).
    pub hold_s: f64,
    /// Shortest repetition (seconds); shorter bursts are dropped.
    pub min_s: f64,
    /// Longest repetition (seconds); longer bursts are cut at their slowest moment.
    pub max_s: f64,
    /// A gesture's repetition reaches at least this fraction of the largest reach among its
    /// repetitions ([`Repetitions`]).
    pub reach_ratio: f64,
}

impl Default for SegmentConfig {
    /// A second still, a fifth of a second of smoothing, 0.3 s of gap, rest level 4 spreads or 2x
    /// the still median, a repetition back at least halfway to its first pose before it ends
    /// (or still for 0.8 s), repetitions from 0.4 to 4 s (a hand gesture's stroke and return;
    /// MSRC-12's gestures take 1 to 3 s).
    fn default() -> Self {
        SegmentConfig {
            still_s: 1.0,
            smooth_s: 0.2,
            rest_sds: 4.0,
            rest_ratio: 2.0,
            gap_s: 0.3,
            hold_ratio: 0.5,
            hold_s: 0.8,
            min_s: 0.4,
            max_s: 4.0,
            reach_ratio: 0.5,
        }
    }
}

impl SegmentConfig {
    /// Check the values: all finite, `still_s`, `smooth_s` and `max_s` positive, the rest
    /// non-negative, `min_s < max_s / 2` (so that an over-long burst can be cut).
    ///
    /// # Errors
    /// The first value out of range, by name.
    pub fn validate(&self) -> Result<(), Error> {
        let all = [
            ("still", self.still_s, true),
            ("smoothing", self.smooth_s, true),
            ("rest sds", self.rest_sds, false),
            ("rest ratio", self.rest_ratio, false),
            ("gap", self.gap_s, false),
            ("hold ratio", self.hold_ratio, false),
            ("hold", self.hold_s, false),
            ("min duration", self.min_s, false),
            ("max duration", self.max_s, true),
            ("reach ratio", self.reach_ratio, false),
        ];
        for (name, v, positive) in all {
            if !v.is_finite() || v < 0.0 || (positive && v == 0.0) {
                return Err(Error::new(format!(
                    "segmenter: {name} {v} must be a finite {}number",
                    if positive {
                        "positive "
                    } else {
                        "non-negative "
                    }
                )));
            }
        }
        if self.min_s * 2.0 >= self.max_s {
            return Err(Error::new(format!(
                "segmenter: the min duration {} s must be under half the max duration {} s",
                self.min_s, self.max_s
            )));
        }
        Ok(())
    }
}

/// A repetition: frames `[start, end)` of the stream (pushed frames, counted from 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut {
    /// First frame.
    pub start: usize,
    /// One past the last frame.
    pub end: usize,
    /// Its apex, the action point: the frame farthest in pose from its first frame (within
    /// `[start, end)`).
    pub apex: usize,
    /// How far the apex is from the first frame: the distance between their poses (the
    /// speed's, in the data's units), the repetition's size.
    pub reach: f64,
}

/// The still moment's speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rest {
    /// Median smoothed speed.
    pub median: f64,
    /// Its spread: the median absolute deviation, times 1.4826 (a standard deviation for
    /// normal noise).
    pub spread: f64,
    /// The level above which the body moves.
    pub level: f64,
}

impl Rest {
    /// The rest of the smoothed speeds `v` (see the module's doc); 0 for none.
    pub fn of(v: &[f64], cfg: &SegmentConfig) -> Rest {
        let median = |v: &mut Vec<f64>| -> f64 {
            if v.is_empty() {
                return 0.0;
            }
            v.sort_by(f64::total_cmp);
            let n = v.len();
            if n % 2 == 1 {
                v[n / 2]
            } else {
                0.5 * (v[n / 2 - 1] + v[n / 2])
            }
        };
        let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        let m = median(&mut s);
        let mut dev: Vec<f64> = s.iter().map(|x| (x - m).abs()).collect();
        let spread = 1.4826 * median(&mut dev);
        let level = m + (cfg.rest_sds * spread).max((cfg.rest_ratio - 1.0).max(0.0) * m);
        Rest {
            median: m,
            spread,
            level,
        }
    }
}

#[derive(Debug, Clone)]
enum State {
    /// Learning the rest level: the last smoothed speeds, up to the still moment's length.
    Learning(VecDeque<f64>),
    /// At rest.
    Resting,
    /// In a burst since frame `start`: the smoothed speeds from `start` on, each frame's
    /// distance from the pose it started from and the largest of them, and how many frames at
    /// the end are at or under the level.
    Moving {
        start: usize,
        speeds: Vec<f64>,
        away: Vec<f64>,
        peak: f64,
        below: usize,
        home: Vec<Sample>,
        /// The pose the cut starts from: `home`, or the pose at a split.
        first: Vec<Sample>,
        /// The poses of the frames from `start` on, one after the other (a pose is as many
        /// samples as `first`).
        trail: Vec<Sample>,
    },
}

/// The online segmenter (see the module's doc).
#[derive(Debug, Clone)]
pub struct Segmenter {
    cfg: SegmentConfig,
    fps: f64,
    prev: Option<Vec<Sample>>,
    window: VecDeque<f64>,
    /// The last poses, as many as the smoothing's delay: a burst's first pose is the oldest.
    poses: VecDeque<Vec<Sample>>,
    /// Frames pushed.
    index: usize,
    state: State,
    rest: Option<Rest>,
    /// Frames before this one start no burst ([`Segmenter::resume_at`]).
    quiet_until: usize,
    /// The smoothed speeds of the rest under way, up to the still moment's length.
    calm: VecDeque<f64>,
    /// A cut that ended held, waiting for its return, and its first pose.
    pending: Option<(Cut, Vec<Sample>)>,
    /// Cuts decided and not yet given.
    out: VecDeque<Cut>,
}

/// Frames in `s` seconds at `fps`, at least 1.
fn frames(s: f64, fps: f64) -> usize {
    ((s * fps).round() as usize).max(1)
}

/// The speed between two frames (see the module's doc), in units a frame.
pub fn displacement(prev: &[Sample], cur: &[Sample], kinds: &[JointKind]) -> f64 {
    let mut total = 0.0f64;
    for ((p, c), k) in prev.iter().zip(cur).zip(kinds) {
        let mut sq = 0.0f64;
        for ch in 0..3 {
            let mut d = c[ch] as f64 - p[ch] as f64;
            if *k == JointKind::Angle {
                d = (d + 180.0).rem_euclid(360.0) - 180.0;
            }
            sq += d * d;
        }
        if sq.is_finite() {
            total += sq.sqrt();
        }
    }
    total
}

impl Segmenter {
    /// A segmenter for a stream at `fps` frames a second.
    ///
    /// # Errors
    /// A bad configuration ([`SegmentConfig::validate`]) or frame rate.
    pub fn new(cfg: SegmentConfig, fps: f64) -> Result<Self, Error> {
        cfg.validate()?;
        if !(fps.is_finite() && fps > 0.0) {
            return Err(Error::new(format!(
                "segmenter: frame rate {fps} is not positive"
            )));
        }
        Ok(Segmenter {
            cfg,
            fps,
            prev: None,
            window: VecDeque::new(),
            poses: VecDeque::new(),
            index: 0,
            state: State::Learning(VecDeque::new()),
            rest: None,
            quiet_until: 0,
            calm: VecDeque::new(),
            pending: None,
            out: VecDeque::new(),
        })
    }

    /// The rest level, once learned.
    pub fn rest(&self) -> Option<Rest> {
        self.rest
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> usize {
        self.index
    }

    /// Whether a burst is under way.
    pub fn moving(&self) -> bool {
        matches!(self.state, State::Moving { .. })
    }

    /// The smoothing's delay in frames (a cut's times are moved back by it).
    fn lag(&self) -> usize {
        frames(self.cfg.smooth_s, self.fps) / 2
    }

    /// Drop the burst under way and the cuts not yet given, if any, and start none before frame
    /// `frame` (a countdown: the person gets ready).
    pub fn resume_at(&mut self, frame: usize) {
        if matches!(self.state, State::Moving { .. }) {
            self.state = State::Resting;
        }
        // Cuts decided and not yet given, and one waiting for its return, are of before.
        self.out.clear();
        self.pending = None;
        self.quiet_until = frame;
    }

    /// Push the next frame (one sample per joint, `kinds` alike); a repetition when one ends.
    pub fn push(&mut self, joints: &[Sample], kinds: &[JointKind]) -> Option<Cut> {
        if joints.iter().all(|s| s.iter().all(|&x| x == 0.0)) {
            // No reading (a Kinect that has not found the skeleton sends zeros): not motion, not
            // rest; the speed starts again from the next reading. A burst under way holds its
            // last values over it, so that its frames stay the stream's.
            self.prev = None;
            self.index += 1;
            if let State::Moving {
                speeds,
                away,
                trail,
                ..
            } = &mut self.state
            {
                if let (Some(&v), Some(&d)) = (speeds.last(), away.last()) {
                    speeds.push(v);
                    away.push(d);
                    let n = trail.len();
                    trail.extend_from_within(n - joints.len().min(n)..);
                }
            }
            return None;
        }
        let has_speed = self.prev.is_some();
        let speed = match &self.prev {
            Some(p) => displacement(p, joints, kinds) * self.fps,
            None => 0.0,
        };
        match &mut self.prev {
            Some(p) if p.len() == joints.len() => p.copy_from_slice(joints),
            p => *p = Some(joints.to_vec()),
        }
        let w = frames(self.cfg.smooth_s, self.fps);
        self.window.push_back(speed);
        if self.window.len() > w {
            self.window.pop_front();
        }
        // Summed again each frame (a few values): a running sum would leave rounding residue
        // above an exactly still rest.
        let smooth = self.window.iter().sum::<f64>() / self.window.len() as f64;
        if self.poses.len() > self.lag() {
            if let Some(mut p) = self.poses.pop_front() {
                p.copy_from_slice(joints);
                self.poses.push_back(p);
            }
        } else {
            self.poses.push_back(joints.to_vec());
        }
        let i = self.index;
        self.index += 1;
        let raw = self.step(i, smooth, has_speed, joints, kinds);
        self.merged(raw, joints, kinds)
    }

    /// The frame's cut, if one ended, and its first pose when it ended held away from it.
    fn step(
        &mut self,
        i: usize,
        smooth: f64,
        has_speed: bool,
        joints: &[Sample],
        kinds: &[JointKind],
    ) -> Option<(Cut, Option<Vec<Sample>>)> {
        let still = frames(self.cfg.still_s, self.fps);
        let lag = self.lag();
        match &mut self.state {
            State::Learning(v) => {
                // The still moment counts from the first reading; its first frame has no speed.
                if has_speed {
                    v.push_back(smooth);
                }
                if v.len() + 1 >= still {
                    // Still: no speed of the window above the level learned from it.
                    let r = Rest::of(v.make_contiguous(), &self.cfg);
                    if v.iter().all(|&x| x <= r.level) {
                        self.rest = Some(r);
                        self.state = State::Resting;
                    } else {
                        v.pop_front();
                    }
                }
                None
            }
            State::Resting => {
                let level = self.rest.map_or(0.0, |r| r.level);
                // A quieter still moment lowers the level (a person who settles after the
                // stream's start); repeated frames (a frozen feed, no speed at all) do not.
                if smooth > level {
                    self.calm.clear();
                } else {
                    self.calm.push_back(smooth);
                    if self.calm.len() >= still {
                        self.calm.pop_front();
                        let r = Rest::of(self.calm.make_contiguous(), &self.cfg);
                        if r.level < level
                            && r.median > 0.0
                            && self.calm.iter().all(|&x| x <= r.level)
                        {
                            self.rest = Some(r);
                        }
                    }
                }
                if smooth > level && i >= self.quiet_until {
                    let home = self
                        .poses
                        .front()
                        .map_or_else(|| joints.to_vec(), Vec::clone);
                    let away = displacement(&home, joints, kinds);
                    self.state = State::Moving {
                        start: i,
                        speeds: vec![smooth],
                        away: vec![away],
                        peak: away,
                        below: 0,
                        first: home.clone(),
                        home,
                        trail: joints.to_vec(),
                    };
                }
                None
            }
            State::Moving {
                start,
                speeds,
                away,
                peak,
                below,
                home,
                first,
                trail,
            } => {
                let level = self.rest.map_or(0.0, |r| r.level);
                speeds.push(smooth);
                trail.extend_from_slice(joints);
                let now = displacement(home, joints, kinds);
                away.push(now);
                *peak = peak.max(now);
                let back = now <= self.cfg.hold_ratio * *peak;
                if smooth > level {
                    *below = 0;
                } else {
                    *below += 1;
                }
                let (min, max, gap, hold) = (
                    frames(self.cfg.min_s, self.fps),
                    frames(self.cfg.max_s, self.fps),
                    frames(self.cfg.gap_s, self.fps),
                    frames(self.cfg.hold_s, self.fps),
                );
                // A rest that reaches the longest repetition ends it too, held pose or not.
                let full = speeds.len() >= max;
                if *below >= gap && (back || *below >= hold || full) {
                    // Ended at the last frame above the level.
                    let len = speeds.len() - *below;
                    let (a, b) = (*start, *start + len);
                    let apex = farthest(&away[..len]);
                    let reach = displacement(first, pose(trail, apex, first.len()), kinds);
                    // Ended away from its first pose by a hold: its return may be next.
                    let held = (!back && !full).then(|| std::mem::take(home));
                    self.state = State::Resting;
                    let cut = self.shifted(a, b, apex, reach);
                    return (len >= min).then_some((cut, held));
                }
                if speeds.len() >= max {
                    // Back-to-back repetitions: cut at the slowest moment.
                    let lo = min;
                    let hi = speeds.len() - min;
                    let split = (lo..hi)
                        .min_by(|&a, &b| speeds[a].total_cmp(&speeds[b]))
                        .unwrap_or(speeds.len() / 2);
                    let (a, b) = (*start, *start + split);
                    let apex = farthest(&away[..split]);
                    let n = first.len();
                    let reach = displacement(first, pose(trail, apex, n), kinds);
                    // The rest starts from the pose at the split (poses lead the smoothed
                    // speeds by the smoothing's delay, as at a burst's start); it ends, as the
                    // whole burst would, back near the burst's first pose.
                    *first = pose(trail, split.saturating_sub(lag), n).to_vec();
                    *start += split;
                    speeds.drain(..split);
                    away.drain(..split);
                    trail.drain(..(split * n).min(trail.len()));
                    *peak = away.iter().copied().fold(0.0, f64::max);
                    return Some((self.shifted(a, b, apex, reach), None));
                }
                None
            }
        }
    }

    /// A cut that ended held waits for the next burst: if that burst brings the pose back near
    /// the held cut's first pose, the two are one repetition (a stroke, a hold, a return).
    fn merged(
        &mut self,
        raw: Option<(Cut, Option<Vec<Sample>>)>,
        joints: &[Sample],
        kinds: &[JointKind],
    ) -> Option<Cut> {
        let max = frames(self.cfg.max_s, self.fps);
        if let Some((c, held)) = raw {
            if let Some((p, home)) = self.pending.take() {
                let back = displacement(&home, joints, kinds) <= self.cfg.hold_ratio * p.reach;
                if back && c.end - p.start <= max {
                    self.out.push_back(Cut {
                        start: p.start,
                        end: c.end,
                        apex: p.apex,
                        reach: p.reach,
                    });
                    return self.out.pop_front();
                }
                self.out.push_back(p);
            }
            match held {
                Some(home) => self.pending = Some((c, home)),
                None => self.out.push_back(c),
            }
        } else if let Some((p, _)) = &self.pending {
            if !self.moving() && self.index.saturating_sub(p.start) > max {
                if let Some((p, _)) = self.pending.take() {
                    self.out.push_back(p);
                }
            }
        }
        self.out.pop_front()
    }

    /// The end of the stream: the cuts not yet given, then the burst under way if it is long
    /// enough (`kinds` as pushed).
    pub fn finish(&mut self, kinds: &[JointKind]) -> Vec<Cut> {
        let mut out: Vec<Cut> = self.out.drain(..).collect();
        out.extend(self.pending.take().map(|(p, _)| p));
        let State::Moving {
            start,
            speeds,
            away,
            below,
            first,
            trail,
            ..
        } = std::mem::replace(&mut self.state, State::Resting)
        else {
            return out;
        };
        let len = speeds.len() - below;
        let apex = farthest(&away[..len]);
        let reach = displacement(&first, pose(&trail, apex, first.len()), kinds);
        if len >= frames(self.cfg.min_s, self.fps) {
            out.push(self.shifted(start, start + len, apex, reach));
        }
        out
    }

    /// A burst of smoothed frames `[a, b)` as frames of the stream: back by the smoothing's delay,
    /// not before the quiet frames; its apex `a + apex` (poses are not delayed) kept inside it.
    fn shifted(&self, a: usize, b: usize, apex: usize, reach: f64) -> Cut {
        let lag = self.lag();
        let start = a.saturating_sub(lag).max(self.quiet_until.min(a));
        let end = b.saturating_sub(lag).max(start + 1);
        Cut {
            start,
            end,
            apex: (a + apex).clamp(start, end - 1),
            reach,
        }
    }
}

/// One gesture's repetitions as they are cut: a cut that reaches less than
/// [`SegmentConfig::reach_ratio`] of the largest reach among them ([`Cut::reach`]) is a twitch, a
/// sway or a fidget, not a repetition, and is dropped, even when it came first.
#[derive(Debug, Clone, Default)]
pub struct Repetitions {
    ratio: f64,
    kept: Vec<Cut>,
}

impl Repetitions {
    /// None yet, with `cfg`'s reach ratio.
    pub fn new(cfg: &SegmentConfig) -> Self {
        Repetitions {
            ratio: cfg.reach_ratio,
            kept: Vec::new(),
        }
    }

    /// Take the next cut; the cuts that are not repetitions after it (`c` itself, or earlier
    /// ones that it outreaches), in their order.
    pub fn offer(&mut self, c: Cut) -> Vec<Cut> {
        let top = self.kept.iter().map(|k| k.reach).fold(c.reach, f64::max);
        // A non-finite reach is no repetition.
        let big = |k: &Cut| k.reach >= self.ratio * top;
        let mut dropped: Vec<Cut> = Vec::new();
        self.kept.push(c);
        self.kept.retain(|k| {
            let keep = big(k);
            if !keep {
                dropped.push(*k);
            }
            keep
        });
        dropped
    }

    /// The repetitions so far, in their order.
    pub fn kept(&self) -> &[Cut] {
        &self.kept
    }
}

/// The `i`-th pose of `n` samples of `trail` (the last when past its end, none when empty).
fn pose(trail: &[Sample], i: usize, n: usize) -> &[Sample] {
    let i = i.min((trail.len() / n.max(1)).saturating_sub(1));
    &trail[(i * n).min(trail.len())..((i + 1) * n).min(trail.len())]
}

/// The index of the largest of `away` (the first of equals; 0 for none).
fn farthest(away: &[f64]) -> usize {
    let mut best = 0;
    for (i, x) in away.iter().enumerate() {
        if *x > away[best] {
            best = i;
        }
    }
    best
}

/// Every repetition of `clip` (frames from its first), and the rest level learned from it: none
/// and no cut when no still moment was found.
///
/// # Errors
/// A bad configuration.
pub fn segment_clip(clip: &Clip, cfg: SegmentConfig) -> Result<(Vec<Cut>, Option<Rest>), Error> {
    let mut s = Segmenter::new(cfg, clip.fps())?;
    let mut cuts = Vec::new();
    let mut frame: Vec<Sample> = vec![[0.0; 3]; clip.joint_count()];
    for i in 0..clip.frame_count() {
        for (j, f) in frame.iter_mut().enumerate() {
            *f = clip.series(j)[i];
        }
        cuts.extend(s.push(&frame, clip.kinds()));
    }
    cuts.extend(s.finish(clip.kinds()));
    Ok((cuts, s.rest()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where the test joint rests (all zeros would be no reading).
    const HOME: Sample = [0.1, 1.0, 0.0];

    /// One linear joint at `fps`: still, then strokes out and back of `stroke` seconds with
    /// `rest` seconds still between them.
    fn strokes(fps: f64, still: f64, stroke: f64, rest: f64, n: usize) -> Vec<Sample> {
        let mut v = Vec::new();
        let hold = |v: &mut Vec<Sample>, s: f64| {
            for _ in 0..(s * fps).round() as usize {
                v.push(HOME);
            }
        };
        hold(&mut v, still);
        for _ in 0..n {
            let m = (stroke * fps).round() as usize;
            for i in 0..m {
                // A circle of radius 0.3 whose speed rises from rest and falls back to it.
                let u = i as f64 / m as f64;
                let tau = std::f64::consts::TAU;
                let a = tau * u - (tau * u).sin();
                v.push([
                    HOME[0] + (0.3 * a.sin()) as f32,
                    HOME[1] + (0.3 * (1.0 - a.cos())) as f32,
                    0.0,
                ]);
            }
            hold(&mut v, rest);
        }
        v
    }

    fn run(frames: &[Sample], fps: f64, cfg: SegmentConfig) -> Vec<Cut> {
        let mut s = Segmenter::new(cfg, fps).unwrap();
        let mut out: Vec<Cut> = frames
            .iter()
            .filter_map(|f| s.push(std::slice::from_ref(f), &[JointKind::Linear]))
            .collect();
        out.extend(s.finish(&[JointKind::Linear]));
        out
    }

    /// `n` frames of `at` with a deterministic jitter of up to `amp` on each axis.
    fn jitter(at: Sample, amp: f32, n: usize, seed: &mut u32) -> Vec<Sample> {
        let mut next = || {
            *seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (*seed >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0
        };
        (0..n)
            .map(|_| {
                [
                    at[0] + amp * next(),
                    at[1] + amp * next(),
                    at[2] + amp * next(),
                ]
            })
            .collect()
    }

    #[test]
    fn a_person_who_settles_lowers_the_rest_level_and_a_frozen_feed_does_not() {
        let fps = 30.0;
        let mut seed = 7;
        // A restless first second and a half, then a settled one and a half, then strokes
        // slower than the restless speed, on a faint jitter.
        let mut f = jitter(HOME, 0.03, 45, &mut seed);
        f.extend(jitter(HOME, 0.002, 45, &mut seed));
        let quiet = f.len();
        let cfg = SegmentConfig::default();
        let mut s = Segmenter::new(cfg, fps).unwrap();
        for x in &f {
            assert_eq!(s.push(std::slice::from_ref(x), &[JointKind::Linear]), None);
        }
        let settled = s.rest().unwrap().level;
        let mut first = Segmenter::new(cfg, fps).unwrap();
        for x in &f[..45] {
            first.push(std::slice::from_ref(x), &[JointKind::Linear]);
        }
        let restless = first.rest().unwrap().level;
        assert!(settled < restless / 4.0, "{settled} against {restless}");
        // Strokes a third as fast as the restless level: cut once settled.
        let m = 36;
        let mut strokes = Vec::new();
        for _ in 0..3 {
            for i in 0..m {
                let u = i as f64 / m as f64;
                let d = (restless / 3.0 / fps * m as f64 / 4.0)
                    * (1.0 - (std::f64::consts::TAU * u).cos());
                strokes.push([HOME[0] + d as f32, HOME[1], HOME[2]]);
            }
            strokes.extend(jitter(HOME, 0.002, 30, &mut seed));
        }
        let cuts: Vec<Cut> = strokes
            .iter()
            .filter_map(|x| s.push(std::slice::from_ref(x), &[JointKind::Linear]))
            .collect();
        assert_eq!(cuts.len(), 3, "{cuts:?}");
        for (k, c) in cuts.iter().enumerate() {
            assert!(c.start.abs_diff(quiet + k * (m + 30)) <= 4, "{k}: {c:?}");
        }
        // Two seconds of one repeated frame (no speed at all) leave the level as it was.
        let level = s.rest().unwrap().level;
        for _ in 0..60 {
            assert_eq!(s.push(&[HOME], &[JointKind::Linear]), None);
        }
        assert_eq!(s.rest().unwrap().level, level);
    }

    #[test]
    fn the_rest_of_a_split_burst_reaches_from_where_it_was_split() {
        let fps = 30.0;
        // Out 0.5 in 0.6 s, then a wiggle out there for 4.5 s with no rest, then still.
        let ease = |u: f64| 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
        let mut f = vec![HOME; 30];
        f.extend((0..18).map(|i| [HOME[0] + (0.5 * ease(i as f64 / 18.0)) as f32, HOME[1], 0.0]));
        f.extend((0..135).map(|i| {
            let w = 0.03 * (std::f64::consts::TAU * 2.0 * i as f64 / fps).sin();
            [HOME[0] + 0.5, HOME[1] + w as f32, 0.0]
        }));
        f.extend(std::iter::repeat_n([HOME[0] + 0.5, HOME[1], 0.0], 45));
        let cuts = run(&f, fps, SegmentConfig::default());
        // The move out, then the wiggle in pieces, each measured from where it starts (from the
        // burst's first pose, each would reach as far as the move out).
        assert!(cuts.len() >= 2, "{cuts:?}");
        assert!((cuts[0].reach - 0.5).abs() < 0.05, "{cuts:?}");
        assert!(cuts[1..].iter().all(|c| c.reach < 0.1), "{cuts:?}");
        // As a gesture's repetitions, the wiggle is no repetition.
        let mut r = Repetitions::new(&SegmentConfig::default());
        for c in &cuts {
            r.offer(*c);
        }
        assert_eq!(r.kept(), &cuts[..1]);
    }

    fn cut(start: usize, reach: f64) -> Cut {
        Cut {
            start,
            end: start + 30,
            apex: start + 15,
            reach,
        }
    }

    #[test]
    fn a_movement_that_reaches_under_half_the_largest_is_not_a_repetition() {
        let mut r = Repetitions::new(&SegmentConfig::default());
        // A fidget first: kept until a repetition outreaches it.
        assert!(r.offer(cut(0, 1.0)).is_empty());
        assert_eq!(r.offer(cut(40, 4.0)), vec![cut(0, 1.0)]);
        assert!(r.offer(cut(80, 2.5)).is_empty());
        assert_eq!(r.offer(cut(120, 1.9)), vec![cut(120, 1.9)]);
        assert_eq!(r.kept(), &[cut(40, 4.0), cut(80, 2.5)]);
        // A larger one drops those it outreaches, and not a non-finite reach's neighbours.
        assert_eq!(r.offer(cut(160, 6.0)), vec![cut(80, 2.5)]);
        assert_eq!(r.offer(cut(200, f64::NAN)).len(), 1);
        assert_eq!(r.kept(), &[cut(40, 4.0), cut(160, 6.0)]);
    }

    #[test]
    fn bursts_between_rests() {
        let fps = 30.0;
        let f = strokes(fps, 1.0, 1.0, 1.0, 3);
        let cuts = run(&f, fps, SegmentConfig::default());
        assert_eq!(cuts.len(), 3, "{cuts:?}");
        for (k, c) in cuts.iter().enumerate() {
            let start = 30 + k * 60;
            assert!(c.start.abs_diff(start) <= 3, "{k}: {c:?}");
            assert!(c.end.abs_diff(start + 30) <= 3, "{k}: {c:?}");
        }
    }

    /// One linear joint: still for `still` s, then `n` times a move out of `go` s (0.5 away,
    /// its speed rising and falling), a hold of `hold` s there, the move back and a second's rest.
    fn out_hold_back(fps: f64, still: f64, go: f64, hold: f64, n: usize) -> Vec<Sample> {
        let at = |d: f64| [HOME[0] + d as f32, HOME[1], HOME[2]];
        let ease = |u: f64| 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
        let m = (go * fps).round() as usize;
        let mut v = vec![HOME; (still * fps).round() as usize];
        for _ in 0..n {
            v.extend((0..m).map(|i| at(0.5 * ease(i as f64 / m as f64))));
            v.extend(std::iter::repeat_n(at(0.5), (hold * fps).round() as usize));
            v.extend((0..m).map(|i| at(0.5 * (1.0 - ease(i as f64 / m as f64)))));
            v.extend(std::iter::repeat_n(HOME, fps as usize));
        }
        v
    }

    #[test]
    fn a_held_apex_is_one_repetition_and_its_apex() {
        let fps = 30.0;
        // Out in 0.6 s, held 0.8 s, back in 0.6 s: the hold is longer than the gap.
        let f = out_hold_back(fps, 1.0, 0.6, 0.8, 2);
        let cuts = run(&f, fps, SegmentConfig::default());
        assert_eq!(cuts.len(), 2, "{cuts:?}");
        for (k, c) in cuts.iter().enumerate() {
            let start = 30 + k * 90;
            assert!(c.start.abs_diff(start) <= 3, "{k}: {c:?}");
            assert!(c.end.abs_diff(start + 60) <= 3, "{k}: {c:?}");
            // The apex is the first frame out there (the hold is all as far).
            assert!(c.apex.abs_diff(start + 18) <= 3, "{k}: {c:?}");
        }
        // Ending at any rest cuts the move out and the move back apart.
        let any = SegmentConfig {
            hold_ratio: 1.0,
            ..SegmentConfig::default()
        };
        assert_eq!(run(&f, fps, any).len(), 4);
        // A hold longer than hold_s ends the burst away from its first pose; the move back that
        // follows is the same repetition, decided when it ends.
        let long = out_hold_back(fps, 1.0, 0.6, 2.5, 1);
        let mut s = Segmenter::new(SegmentConfig::default(), fps).unwrap();
        let mut at = Vec::new();
        for (i, x) in long.iter().enumerate() {
            if let Some(c) = s.push(std::slice::from_ref(x), &[JointKind::Linear]) {
                at.push((i, c));
            }
        }
        assert!(s.finish(&[JointKind::Linear]).is_empty());
        assert_eq!(at.len(), 1, "{at:?}");
        let (i, c) = at[0];
        assert!(c.start.abs_diff(30) <= 3, "{c:?}");
        assert!(c.end.abs_diff(30 + 18 + 75 + 18) <= 3, "{c:?}");
        assert!(c.apex.abs_diff(30 + 18) <= 3, "{c:?}");
        assert!(i >= c.end, "given at {i}: {c:?}");
        // Longer than the longest repetition, stroke and return are two.
        let longer = out_hold_back(fps, 1.0, 0.6, 3.5, 1);
        let cuts = run(&longer, fps, SegmentConfig::default());
        assert_eq!(cuts.len(), 2, "{cuts:?}");
        assert!(cuts[0].end.abs_diff(30 + 18) <= 3, "{cuts:?}");
        // A move out, a hold, and a move farther out (no return): two cuts, the first given
        // once the second has ended.
        let mut on = out_hold_back(fps, 1.0, 0.6, 1.5, 1);
        on.truncate(30 + 18 + 45);
        let far = *on.last().unwrap();
        on.extend((1..=18).map(|i| [far[0] + 0.5 * i as f32 / 18.0, far[1], far[2]]));
        on.extend(std::iter::repeat_n(*on.last().unwrap(), 45));
        let cuts = run(&on, fps, SegmentConfig::default());
        assert_eq!(cuts.len(), 2, "{cuts:?}");
        assert!(cuts[0].end.abs_diff(30 + 18) <= 3, "{cuts:?}");
        assert!(cuts[1].start.abs_diff(30 + 18 + 45) <= 3, "{cuts:?}");
    }

    #[test]
    fn the_apex_of_a_stroke_out_and_back_is_its_turn() {
        let fps = 30.0;
        let cuts = run(
            &strokes(fps, 1.0, 1.0, 1.0, 2),
            fps,
            SegmentConfig::default(),
        );
        assert_eq!(cuts.len(), 2, "{cuts:?}");
        for (k, c) in cuts.iter().enumerate() {
            // The circle's far point, halfway round.
            assert!(c.apex.abs_diff(30 + k * 60 + 15) <= 2, "{k}: {c:?}");
        }
    }

    #[test]
    fn a_twitch_is_dropped_and_a_long_burst_is_cut() {
        let fps = 30.0;
        let f = strokes(fps, 1.0, 0.2, 1.0, 1);
        assert!(run(&f, fps, SegmentConfig::default()).is_empty());
        // Three strokes back to back, 1.5 s each: no rest ends them, max 2 s cuts them.
        let mut f = strokes(fps, 1.0, 1.5, 0.0, 3);
        f.extend(std::iter::repeat_n(HOME, 30));
        let cfg = SegmentConfig {
            max_s: 2.0,
            ..SegmentConfig::default()
        };
        let cuts = run(&f, fps, cfg);
        assert_eq!(cuts.len(), 3, "{cuts:?}");
        // The slowest moments are the strokes' ends, where each circle's speed falls to 0.
        assert!(cuts[0].end.abs_diff(30 + 45) <= 3, "{cuts:?}");
        assert!(cuts[1].end.abs_diff(30 + 90) <= 3, "{cuts:?}");
    }

    #[test]
    fn noise_at_rest_is_rest() {
        let fps = 30.0;
        let mut f = strokes(fps, 1.0, 1.0, 1.0, 2);
        // A jitter of 5 mm on every frame, as a Kinect's.
        for (i, s) in f.iter_mut().enumerate() {
            s[1] += if i % 2 == 0 { 0.005 } else { -0.005 };
        }
        assert_eq!(run(&f, fps, SegmentConfig::default()).len(), 2);
    }

    #[test]
    fn a_countdown_starts_nothing() {
        let fps = 30.0;
        let f = strokes(fps, 1.0, 1.0, 1.0, 2);
        let mut s = Segmenter::new(SegmentConfig::default(), fps).unwrap();
        let mut cuts = Vec::new();
        for (i, x) in f.iter().enumerate() {
            if i == 40 {
                // In the middle of the first stroke.
                s.resume_at(75);
            }
            cuts.extend(s.push(std::slice::from_ref(x), &[JointKind::Linear]));
        }
        assert_eq!(cuts.len(), 1, "{cuts:?}");
        assert!(cuts[0].start >= 90 - 3);
        // A move out held past hold_s waits for its return; a countdown then drops it.
        let f = out_hold_back(fps, 1.0, 0.6, 2.5, 1);
        let mut s = Segmenter::new(SegmentConfig::default(), fps).unwrap();
        let mut cuts = Vec::new();
        for (i, x) in f.iter().enumerate() {
            if i == 100 {
                s.resume_at(f.len());
            }
            cuts.extend(s.push(std::slice::from_ref(x), &[JointKind::Linear]));
        }
        cuts.extend(s.finish(&[JointKind::Linear]));
        assert!(cuts.is_empty(), "{cuts:?}");
    }

    #[test]
    fn zeros_are_no_reading_and_the_still_moment_starts_after_them() {
        let fps = 30.0;
        // Half a second of zeros (no skeleton), then the still second and two strokes.
        let mut f = vec![[0.0; 3]; 15];
        f.extend(strokes(fps, 1.0, 1.0, 1.0, 2));
        let cuts = run(&f, fps, SegmentConfig::default());
        assert_eq!(cuts.len(), 2, "{cuts:?}");
        assert!(cuts[0].start.abs_diff(15 + 30) <= 3, "{cuts:?}");
    }

    #[test]
    fn no_reading_inside_a_repetition_keeps_its_frames() {
        let fps = 30.0;
        let mut f = strokes(fps, 1.0, 1.0, 1.0, 2);
        let clean = run(&f, fps, SegmentConfig::default());
        // Three frames of no reading in the middle of the second stroke.
        for x in &mut f[100..103] {
            *x = [0.0; 3];
        }
        let gappy = run(&f, fps, SegmentConfig::default());
        assert_eq!(gappy.len(), 2, "{gappy:?}");
        assert_eq!(gappy[0], clean[0]);
        assert!(
            gappy[1].end.abs_diff(clean[1].end) <= 1,
            "{gappy:?} {clean:?}"
        );
        assert!(
            gappy[1].start.abs_diff(clean[1].start) <= 1,
            "{gappy:?} {clean:?}"
        );
    }

    #[test]
    fn angles_wrap_and_nan_is_still() {
        let k = [JointKind::Angle];
        assert!((displacement(&[[179.0, 0.0, 0.0]], &[[-179.0, 0.0, 0.0]], &k) - 2.0).abs() < 1e-9);
        assert_eq!(
            displacement(&[[f32::NAN, 0.0, 0.0]], &[[1.0, 0.0, 0.0]], &k),
            0.0
        );
    }

    #[test]
    fn bad_settings_are_errors() {
        let bad = SegmentConfig {
            min_s: 3.0,
            ..SegmentConfig::default()
        };
        assert!(bad.validate().is_err());
        let nan = SegmentConfig {
            gap_s: f64::NAN,
            ..SegmentConfig::default()
        };
        assert!(Segmenter::new(nan, 30.0).is_err());
        assert!(Segmenter::new(SegmentConfig::default(), 0.0).is_err());
    }
}
