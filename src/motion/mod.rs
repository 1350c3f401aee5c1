//! The clip model: joints, their kinds and channel layout, a frame rate, and frames stored
//! joint-major, so that a joint's series is one contiguous `&[Sample]` for the core's
//! Douglas-Peucker ([`morphmatch_core::simplify::simplify`]).
//!
//! Translation channels (the root's position, above all) are kept apart from the joints as
//! [`Track`]s: by docs/design.md, "The root", the root's translation is not a joint, but how it moves
//! matters, so it stays available ([`Clip::root_translation`]) for a pseudo-joint built later;
//! [`Clip::translations_to_joints`] turns the tracks into linear joints on request.
//!
//! Operations: angle unwrapping ([`Clip::unwrap_angles`], docs/design.md "Angles"), positions relative
//! to a chosen joint ([`Clip::relative_to`], for Kinect data), a frame range ([`Clip::range`]),
//! resampling to N frames or to a frame rate ([`Clip::resample`], [`Clip::resample_fps`]: linear,
//! and for angle joints along the shorter arc), and per-joint features ([`Clip::features`]).

pub mod root;
pub mod weights;

use std::fmt;

use morphmatch_core::motion::{unwrap_samples, wrap180, Feature, JointKind, Sample};
use morphmatch_core::simplify::simplify;

/// A translation track kept apart from the joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// The joint whose position channels these are.
    pub joint: String,
    /// One sample a frame.
    pub series: Vec<Sample>,
}

/// A node of the skeleton's hierarchy, as the file declares it: a joint (BVH), a bone (ASF) or a
/// static bone without channels. The clip's joints and translation tracks refer to nodes by name.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Its name (a joint's or a track's name when it has channels).
    pub name: String,
    /// Index of its parent node, `None` for a root.
    pub parent: Option<usize>,
    /// Where it sits relative to its parent in the rest pose, in the file's units (BVH: the
    /// joint's `OFFSET`; ASF: the bone's end, `direction` times `length`).
    pub offset: [f32; 3],
}

/// A clip operation that cannot be done.
#[derive(Debug, Clone, PartialEq)]
pub enum ClipError {
    /// A frame range outside the clip or empty.
    BadRange {
        /// Requested start.
        start: usize,
        /// Requested end (exclusive).
        end: usize,
        /// The clip's frame count.
        frames: usize,
    },
    /// No joint of that name.
    NoJoint(String),
    /// A joint named as the moving root that has no translation channels.
    NoTranslation(String),
    /// A resampling target that is not usable (zero frames, non-positive rate).
    BadTarget(String),
    /// Douglas-Peucker failed on a joint.
    Simplify {
        /// The joint.
        joint: String,
        /// The core's error, displayed.
        cause: String,
    },
}

impl fmt::Display for ClipError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClipError::BadRange { start, end, frames } => write!(
                f,
                "frame range [{start}, {end}) is not a non-empty range within 0..{frames}"
            ),
            ClipError::NoJoint(j) => write!(f, "no joint named {j:?}"),
            ClipError::NoTranslation(j) => write!(
                f,
                "joint {j:?} has no translation channels: it cannot be the moving root"
            ),
            ClipError::BadTarget(m) => write!(f, "{m}"),
            ClipError::Simplify { joint, cause } => write!(f, "joint {joint}: {cause}"),
        }
    }
}

impl std::error::Error for ClipError {}

/// A motion clip: J joints x F frames, joint-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// The format it was read from (`bvh`, `asf/amc`, `csv`).
    pub format: &'static str,
    /// Where it came from (a file name).
    pub source: String,
    names: Vec<String>,
    kinds: Vec<JointKind>,
    channels: Vec<String>,
    fps: f64,
    fps_assumed: bool,
    series: Vec<Vec<Sample>>,
    tracks: Vec<Track>,
    skeleton: Vec<Node>,
    times: Option<Vec<f64>>,
    first_frame: usize,
    frames: usize,
    ignored: Vec<String>,
}

impl Clip {
    /// A clip from joint-major series (all the same length), names and kinds.
    ///
    /// # Errors
    /// [`ClipError::BadTarget`] when lengths disagree, there is no joint, or `fps` is not
    /// positive and finite.
    pub fn new(
        names: Vec<String>,
        kinds: Vec<JointKind>,
        series: Vec<Vec<Sample>>,
        fps: f64,
    ) -> Result<Clip, ClipError> {
        let frames = series.first().map_or(0, Vec::len);
        if names.is_empty() || names.len() != kinds.len() || names.len() != series.len() {
            return Err(ClipError::BadTarget(
                "a clip needs one name, kind and series per joint, and at least one joint".into(),
            ));
        }
        if series.iter().any(|s| s.len() != frames) {
            return Err(ClipError::BadTarget(
                "every joint series must have the same length".into(),
            ));
        }
        if !(fps.is_finite() && fps > 0.0) {
            return Err(ClipError::BadTarget(format!(
                "frame rate {fps} is not positive"
            )));
        }
        let channels = kinds
            .iter()
            .map(|k| match k {
                JointKind::Angle => "rx ry rz".to_string(),
                JointKind::Linear => "x y z".to_string(),
            })
            .collect();
        Ok(Clip {
            format: "memory",
            source: String::new(),
            names,
            kinds,
            channels,
            fps,
            fps_assumed: false,
            series,
            tracks: Vec::new(),
            skeleton: Vec::new(),
            times: None,
            first_frame: 0,
            frames,
            ignored: Vec::new(),
        })
    }

    /// Joint names.
    pub fn joint_names(&self) -> &[String] {
        &self.names
    }

    /// Per joint, what its channels hold.
    pub fn kinds(&self) -> &[JointKind] {
        &self.kinds
    }

    /// Per joint, its channels as the file named them.
    pub fn channels(&self) -> &[String] {
        &self.channels
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.names.len()
    }

    /// The index of a joint by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Joint `j`'s series, one sample a frame.
    ///
    /// # Panics
    /// If `j >= joint_count()` (a caller's bug).
    pub fn series(&self, j: usize) -> &[Sample] {
        &self.series[j]
    }

    /// All joint series.
    pub fn all_series(&self) -> &[Vec<Sample>] {
        &self.series
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// Whether the frame rate was assumed (the file does not state it).
    pub fn fps_assumed(&self) -> bool {
        self.fps_assumed
    }

    /// Set the frame rate (e.g. from `--fps`); the time column, if any, is dropped.
    pub fn set_fps(&mut self, fps: f64) {
        if fps.is_finite() && fps > 0.0 {
            self.fps = fps;
            self.fps_assumed = false;
            self.times = None;
        }
    }

    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// Duration in seconds: frames / fps.
    pub fn duration(&self) -> f64 {
        self.frames as f64 / self.fps
    }

    /// The per-frame times in seconds, when the file gave them.
    pub fn times(&self) -> Option<&[f64]> {
        self.times.as_deref()
    }

    /// The time of frame `i` in seconds: the file's timestamp, or `i / fps`.
    pub fn time(&self, i: usize) -> f64 {
        match &self.times {
            Some(t) => t.get(i).copied().unwrap_or(f64::NAN),
            None => i as f64 / self.fps,
        }
    }

    /// The index, in the source file, of this clip's frame 0 (after [`Clip::range`]).
    pub fn first_frame(&self) -> usize {
        self.first_frame
    }

    /// Columns of the file that were not read (delimited text with unknown column names).
    pub fn ignored_columns(&self) -> &[String] {
        &self.ignored
    }

    /// Translation tracks kept apart.
    pub fn translations(&self) -> &[Track] {
        &self.tracks
    }

    /// The first translation track, which belongs to the file's first root in every format
    /// (the moving root, the joint that carries the body, is [`Clip::moving_root`]).
    pub fn root_translation(&self) -> Option<&[Sample]> {
        self.tracks.first().map(|t| t.series.as_slice())
    }

    /// The skeleton's hierarchy, where the format declares one (BVH, ASF; empty otherwise).
    pub fn skeleton(&self) -> &[Node] {
        &self.skeleton
    }

    /// Set the skeleton's hierarchy (for clips built in memory).
    pub fn set_skeleton(&mut self, nodes: Vec<Node>) {
        self.skeleton = nodes;
    }

    /// Add a translation track (for clips built in memory).
    ///
    /// # Errors
    /// [`ClipError::BadTarget`] when its length is not the clip's frame count.
    pub fn push_track(&mut self, track: Track) -> Result<(), ClipError> {
        if track.series.len() != self.frames {
            return Err(ClipError::BadTarget(format!(
                "a track of {} frames in a clip of {}",
                track.series.len(),
                self.frames
            )));
        }
        self.tracks.push(track);
        Ok(())
    }

    /// Turn every translation track into a linear joint named `<joint>.t`, appended.
    pub fn translations_to_joints(&mut self) {
        for t in std::mem::take(&mut self.tracks) {
            self.names.push(format!("{}.t", t.joint));
            self.kinds.push(JointKind::Linear);
            self.channels.push("tx ty tz".into());
            self.series.push(t.series);
        }
    }

    /// Unwrap every angle joint's channels so that a crossing of +-180 degrees is not a
    /// 360-degree jump (docs/design.md, "Angles"). Linear joints are untouched.
    pub fn unwrap_angles(&mut self) {
        for (s, k) in self.series.iter_mut().zip(&self.kinds) {
            if *k == JointKind::Angle {
                unwrap_samples(s);
            }
        }
    }

    /// Make every linear joint's positions relative to joint `name`'s, frame by frame (the
    /// reference joint becomes zero). Angle joints are untouched.
    ///
    /// # Errors
    /// [`ClipError::NoJoint`].
    pub fn relative_to(&mut self, name: &str) -> Result<(), ClipError> {
        let r = self
            .joint_index(name)
            .ok_or_else(|| ClipError::NoJoint(name.to_string()))?;
        let reference = self.series[r].clone();
        for (s, k) in self.series.iter_mut().zip(&self.kinds) {
            if *k != JointKind::Linear {
                continue;
            }
            for (p, q) in s.iter_mut().zip(&reference) {
                for c in 0..3 {
                    p[c] -= q[c];
                }
            }
        }
        Ok(())
    }

    /// The joints named `names`, in that order, as a new clip (frames, times and translation
    /// tracks are kept).
    ///
    /// # Errors
    /// [`ClipError::NoJoint`] for a name the clip lacks; [`ClipError::BadTarget`] for no name.
    pub fn select_joints(&self, names: &[String]) -> Result<Clip, ClipError> {
        if names.is_empty() {
            return Err(ClipError::BadTarget("no joint to keep".into()));
        }
        let idx = names
            .iter()
            .map(|n| {
                self.joint_index(n)
                    .ok_or_else(|| ClipError::NoJoint(n.clone()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut c = self.clone();
        c.names = idx.iter().map(|&j| self.names[j].clone()).collect();
        c.kinds = idx.iter().map(|&j| self.kinds[j]).collect();
        c.channels = idx.iter().map(|&j| self.channels[j].clone()).collect();
        c.series = idx.iter().map(|&j| self.series[j].clone()).collect();
        Ok(c)
    }

    /// Frames `[start, end)` as a new clip.
    ///
    /// # Errors
    /// [`ClipError::BadRange`] unless `start < end <= frame_count()`.
    pub fn range(&self, start: usize, end: usize) -> Result<Clip, ClipError> {
        if !(start < end && end <= self.frames) {
            return Err(ClipError::BadRange {
                start,
                end,
                frames: self.frames,
            });
        }
        let mut c = self.clone();
        c.series = self.series.iter().map(|s| s[start..end].to_vec()).collect();
        for t in &mut c.tracks {
            t.series = t.series[start..end].to_vec();
        }
        c.times = self.times.as_ref().map(|t| t[start..end].to_vec());
        c.first_frame = self.first_frame + start;
        c.frames = end - start;
        Ok(c)
    }

    /// Resample to exactly `n` frames spanning the same time, by linear interpolation (angle
    /// joints along the shorter arc: `a + wrap180(b - a) * f`). The frame rate becomes
    /// `fps * (n - 1) / (frames - 1)` so the duration between first and last frame is kept.
    ///
    /// # Errors
    /// [`ClipError::BadTarget`] for `n == 0` or an empty clip.
    pub fn resample(&self, n: usize) -> Result<Clip, ClipError> {
        if n == 0 || self.frames == 0 {
            return Err(ClipError::BadTarget(format!(
                "cannot resample {} frames to {n}",
                self.frames
            )));
        }
        let src = self.frames;
        let pos = |i: usize| -> (usize, f32) {
            if n == 1 || src == 1 {
                return (0, 0.0);
            }
            let x = i as f64 * (src - 1) as f64 / (n - 1) as f64;
            let k = (x.floor() as usize).min(src - 1);
            (k, (x - k as f64) as f32)
        };
        let interp = |s: &[Sample], kind: JointKind| -> Vec<Sample> {
            (0..n)
                .map(|i| {
                    let (k, f) = pos(i);
                    let a = s[k];
                    if f == 0.0 || k + 1 >= src {
                        return a;
                    }
                    interpolate(&a, &s[k + 1], kind, f)
                })
                .collect()
        };
        let mut c = self.clone();
        c.series = self
            .series
            .iter()
            .zip(&self.kinds)
            .map(|(s, &k)| interp(s, k))
            .collect();
        for t in &mut c.tracks {
            t.series = interp(&t.series, JointKind::Linear);
        }
        c.times = self.times.as_ref().map(|t| {
            (0..n)
                .map(|i| {
                    let (k, f) = pos(i);
                    if k + 1 >= src {
                        t[k]
                    } else {
                        t[k] + (t[k + 1] - t[k]) * f as f64
                    }
                })
                .collect()
        });
        if src > 1 && n > 1 {
            c.fps = self.fps * (n - 1) as f64 / (src - 1) as f64;
        }
        c.frames = n;
        Ok(c)
    }

    /// Resample to frame rate `fps` over the same span (see [`Clip::resample`]).
    ///
    /// # Errors
    /// [`ClipError::BadTarget`] for a non-positive rate or a result of more than 2^24 frames.
    pub fn resample_fps(&self, fps: f64) -> Result<Clip, ClipError> {
        if !(fps.is_finite() && fps > 0.0) {
            return Err(ClipError::BadTarget(format!(
                "frame rate {fps} is not positive"
            )));
        }
        let span = self.frames.saturating_sub(1) as f64 / self.fps;
        let n = (span * fps).round() + 1.0;
        if n > (1u64 << 24) as f64 {
            return Err(ClipError::BadTarget(format!("{n} frames is too many")));
        }
        let mut c = self.resample(n as usize)?;
        c.fps = fps;
        Ok(c)
    }

    /// Per joint, the Douglas-Peucker key points as features `<x, y, z, t, m>` with tolerance
    /// `epsilon` (the core's [`simplify`]; capacity is the frame count, docs/design.md "Capacity").
    ///
    /// # Errors
    /// [`ClipError::Simplify`] naming the joint (empty clip, non-finite sample, bad epsilon).
    pub fn features(&self, epsilon: f32) -> Result<Vec<Vec<Feature>>, ClipError> {
        self.series
            .iter()
            .zip(&self.names)
            .map(|(s, name)| {
                let mut out = vec![Feature::default(); s.len().max(1)];
                let k = simplify(s, epsilon, &mut out).map_err(|e| ClipError::Simplify {
                    joint: name.clone(),
                    cause: e.to_string(),
                })?;
                out.truncate(k);
                Ok(out)
            })
            .collect()
    }
}

/// The sample a fraction `f` of the way from `a` to `b`: `a + (b - a) f`, angle channels along
/// the shorter arc (`a + wrap180(b - a) f`).
pub fn interpolate(a: &Sample, b: &Sample, kind: JointKind, f: f32) -> Sample {
    let mut o = [0.0; 3];
    for c in 0..3 {
        let d = match kind {
            JointKind::Angle => wrap180(b[c] - a[c]),
            JointKind::Linear => b[c] - a[c],
        };
        o[c] = a[c] + d * f;
    }
    o
}

/// Everything a [`Clip`] holds, for the readers that assemble one from a stream
/// (`io::formats`' clip builder); [`Clip::from_parts`] takes it as it is.
#[derive(Debug)]
pub(crate) struct ClipParts {
    pub format: &'static str,
    pub source: String,
    pub names: Vec<String>,
    pub kinds: Vec<JointKind>,
    pub channels: Vec<String>,
    pub fps: f64,
    pub fps_assumed: bool,
    pub series: Vec<Vec<Sample>>,
    pub tracks: Vec<Track>,
    pub skeleton: Vec<Node>,
    pub times: Option<Vec<f64>>,
    pub frames: usize,
    pub ignored: Vec<String>,
}

impl Clip {
    /// A clip from its parts, from the first frame (the reader has checked them).
    pub(crate) fn from_parts(p: ClipParts) -> Clip {
        Clip {
            format: p.format,
            source: p.source,
            names: p.names,
            kinds: p.kinds,
            channels: p.channels,
            fps: p.fps,
            fps_assumed: p.fps_assumed,
            series: p.series,
            tracks: p.tracks,
            skeleton: p.skeleton,
            times: p.times,
            first_frame: 0,
            frames: p.frames,
            ignored: p.ignored,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clip(vals: &[[f32; 3]], kind: JointKind) -> Clip {
        Clip::new(vec!["a".into()], vec![kind], vec![vals.to_vec()], 10.0).unwrap()
    }

    #[test]
    fn select_joints_keeps_the_named_in_order() {
        let names = vec!["a".to_string(), "b".to_string(), "c".to_string()];
        let kinds = vec![JointKind::Angle, JointKind::Linear, JointKind::Angle];
        let series = vec![vec![[1.0; 3]; 2], vec![[2.0; 3]; 2], vec![[3.0; 3]; 2]];
        let c = Clip::new(names, kinds, series, 30.0).unwrap();
        let s = c.select_joints(&["c".into(), "b".into()]).unwrap();
        assert_eq!(s.joint_names(), &["c".to_string(), "b".to_string()]);
        assert_eq!(s.kinds(), &[JointKind::Angle, JointKind::Linear]);
        assert_eq!(s.series(0), &[[3.0; 3]; 2]);
        assert_eq!((s.frame_count(), s.fps()), (2, 30.0));
        assert_eq!(
            c.select_joints(&["d".into()]).unwrap_err(),
            ClipError::NoJoint("d".into())
        );
        assert!(c.select_joints(&[]).is_err());
    }

    #[test]
    fn range_checks() {
        let c = clip(&[[0.0; 3], [1.0; 3], [2.0; 3]], JointKind::Linear);
        let r = c.range(1, 3).unwrap();
        assert_eq!(r.series(0), &[[1.0; 3], [2.0; 3]]);
        assert_eq!(r.first_frame(), 1);
        assert!(c.range(2, 2).is_err());
        assert!(c.range(0, 4).is_err());
    }

    #[test]
    fn resample_linear_and_angle() {
        let c = clip(&[[0.0; 3], [10.0; 3]], JointKind::Linear);
        let r = c.resample(3).unwrap();
        assert_eq!(r.series(0), &[[0.0; 3], [5.0; 3], [10.0; 3]]);
        assert_eq!(r.fps(), 20.0);
        let a = clip(&[[170.0; 3], [-170.0; 3]], JointKind::Angle);
        let r = a.resample(3).unwrap();
        assert_eq!(r.series(0)[1], [180.0; 3]);
        let r = c.resample_fps(30.0).unwrap();
        assert_eq!(r.frame_count(), 4);
        assert!(c.resample(0).is_err());
    }

    #[test]
    fn unwrap_and_relative() {
        let mut a = clip(&[[179.0; 3], [-179.0; 3]], JointKind::Angle);
        a.unwrap_angles();
        assert_eq!(a.series(0)[1], [181.0; 3]);
        let mut k = Clip::new(
            vec!["hip".into(), "hand".into()],
            vec![JointKind::Linear; 2],
            vec![vec![[1.0, 2.0, 3.0]], vec![[2.0, 2.0, 2.0]]],
            30.0,
        )
        .unwrap();
        k.relative_to("hip").unwrap();
        assert_eq!(k.series(1), &[[1.0, 0.0, -1.0]]);
        assert_eq!(k.series(0), &[[0.0; 3]]);
        assert!(k.relative_to("nose").is_err());
    }

    #[test]
    fn features_per_joint() {
        let c = clip(&[[0.0; 3], [0.0, 50.0, 0.0], [0.0; 3]], JointKind::Linear);
        let f = c.features(10.0).unwrap();
        assert_eq!(f[0].len(), 3);
        let m: f32 = f[0].iter().map(|f| f.m).sum();
        assert!((m - 1.0).abs() < 1e-6);
        assert!(c.features(-1.0).is_err());
    }
}
