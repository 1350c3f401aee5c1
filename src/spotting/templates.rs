//! Spotting on the desktop: an owned template set for the core's streaming matcher, a matcher of
//! desktop capacities built on the heap, and replaying a clip through it.
//!
//! The matching is the core's ([`morphmatch_core::matcher`]); this module only sizes it, feeds
//! it a clip's frames with their timestamps, and collects the events.

use morphmatch_core::error::{Capacity, StreamError};
use morphmatch_core::matcher::{
    Event, Matcher, MatcherConfig, MatcherStats, NoObserver, Observer, Templates,
};
use morphmatch_core::motion::{Feature, Instant, JointKind, Sample};

use crate::json;
use crate::motion::Clip;
use crate::parallel::on_stack;

/// Joints a desktop matcher handles (CMU BVH has 31, Kinect 20, plus pseudo-joints).
pub const JOINTS: usize = 64;
/// Frames of its ring: the longest window (8.5 s at 120 Hz).
pub const WINDOW: usize = 1024;
/// Points per joint in a window or a template (key points plus the two window ends).
pub const POINTS: usize = 128;
/// Templates.
pub const TEMPLATES: usize = 64;
/// Raw frames kept for batch-feature mode (the equivalence check).
pub const RAW: usize = WINDOW;
/// Frames of a template for SPRING (17 s at 30 Hz, 4.2 s at 120 Hz).
pub const SPRING_FRAMES: usize = 512;

/// The matcher at desktop capacities.
pub type DesktopMatcher<'t, T> =
    Matcher<'t, T, JOINTS, WINDOW, POINTS, TEMPLATES, RAW, SPRING_FRAMES>;

/// One template held in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Template {
    /// Its label.
    pub label: String,
    /// Events need a distance below this.
    pub threshold: f32,
    /// Its duration in frames.
    pub frames: u32,
    /// Per joint, its batch Douglas-Peucker features (t over the example).
    pub features: Vec<Vec<Feature>>,
    /// Its raw frames for SPRING, frame-major (`frames × joints`; empty: none).
    pub spring: Vec<Sample>,
    /// SPRING events need a subsequence DTW distance at or under this.
    pub spring_threshold: f32,
}

/// Templates in memory with the joint layout they share.
#[derive(Debug, Clone, PartialEq)]
pub struct TemplateSet {
    /// Joint names.
    pub names: Vec<String>,
    /// Per joint, how its channels compare.
    pub kinds: Vec<JointKind>,
    /// Per joint weights.
    pub weights: Vec<f32>,
    /// Time scale of the ground distance.
    pub lambda: f32,
    /// Douglas-Peucker tolerance.
    pub epsilon: f32,
    /// Frame rate the templates were cut at (streams must match).
    pub fps: f64,
    /// The templates.
    pub templates: Vec<Template>,
}

impl Templates for TemplateSet {
    fn joints(&self) -> usize {
        self.kinds.len()
    }
    fn kind(&self, j: usize) -> JointKind {
        self.kinds[j]
    }
    fn weight(&self, j: usize) -> f32 {
        self.weights[j]
    }
    fn lambda(&self) -> f32 {
        self.lambda
    }
    fn epsilon(&self) -> f32 {
        self.epsilon
    }
    fn count(&self) -> usize {
        self.templates.len()
    }
    fn label(&self, k: usize) -> &str {
        &self.templates[k].label
    }
    fn threshold(&self, k: usize) -> f32 {
        self.templates[k].threshold
    }
    fn frames(&self, k: usize) -> u32 {
        self.templates[k].frames
    }
    fn features(&self, k: usize, j: usize, out: &mut [Feature]) -> Result<usize, StreamError> {
        let f = &self.templates[k].features[j];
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
        self.templates[k].spring.len() / self.kinds.len().max(1)
    }
    fn spring_sample(&self, k: usize, frame: usize, joint: usize) -> Option<Sample> {
        if joint >= self.kinds.len() {
            return None;
        }
        let i = frame.checked_mul(self.kinds.len())?.checked_add(joint)?;
        self.templates[k].spring.get(i).copied()
    }
    fn spring_threshold(&self, k: usize) -> f32 {
        self.templates[k].spring_threshold
    }
}

/// A template set with its thresholds replaced (calibrated ones, say): everything else is read
/// from the inner set.
#[derive(Debug, Clone)]
pub struct WithThresholds<'a, T> {
    /// The templates.
    pub inner: &'a T,
    /// Per template, the EMD threshold.
    pub emd: Vec<f32>,
    /// Per template, the SPRING threshold.
    pub spring: Vec<f32>,
}

impl<'a, T: Templates> WithThresholds<'a, T> {
    /// The inner set's own thresholds, each multiplied by `scale`.
    pub fn scaled(inner: &'a T, scale: f32) -> Self {
        let n = inner.count();
        WithThresholds {
            inner,
            emd: (0..n).map(|k| inner.threshold(k) * scale).collect(),
            spring: (0..n).map(|k| inner.spring_threshold(k) * scale).collect(),
        }
    }

    /// The inner set with the templates of `excluded` unable to fire (thresholds 0: no
    /// distance is below them), for calibrating on the recording they were cut from.
    pub fn masked(inner: &'a T, excluded: &[usize]) -> Self {
        let keep = |k: usize, t: f32| if excluded.contains(&k) { 0.0 } else { t };
        let n = inner.count();
        WithThresholds {
            inner,
            emd: (0..n).map(|k| keep(k, inner.threshold(k))).collect(),
            spring: (0..n).map(|k| keep(k, inner.spring_threshold(k))).collect(),
        }
    }
}

impl<T: Templates> Templates for WithThresholds<'_, T> {
    fn joints(&self) -> usize {
        self.inner.joints()
    }
    fn kind(&self, j: usize) -> JointKind {
        self.inner.kind(j)
    }
    fn weight(&self, j: usize) -> f32 {
        self.inner.weight(j)
    }
    fn lambda(&self) -> f32 {
        self.inner.lambda()
    }
    fn epsilon(&self) -> f32 {
        self.inner.epsilon()
    }
    fn count(&self) -> usize {
        self.inner.count()
    }
    fn label(&self, k: usize) -> &str {
        self.inner.label(k)
    }
    fn threshold(&self, k: usize) -> f32 {
        self.emd.get(k).copied().unwrap_or(f32::NAN)
    }
    fn frames(&self, k: usize) -> u32 {
        self.inner.frames(k)
    }
    fn features(&self, k: usize, j: usize, out: &mut [Feature]) -> Result<usize, StreamError> {
        self.inner.features(k, j, out)
    }
    fn spring_frames(&self, k: usize) -> usize {
        self.inner.spring_frames(k)
    }
    fn spring_sample(&self, k: usize, frame: usize, joint: usize) -> Option<Sample> {
        self.inner.spring_sample(k, frame, joint)
    }
    fn spring_threshold(&self, k: usize) -> f32 {
        self.spring.get(k).copied().unwrap_or(f32::NAN)
    }
}

/// A matcher's error for the command line: with refined features
/// ([`MatcherConfig::refine`]), running out of key points says which flag to change.
pub fn stream_error(e: StreamError, cfg: &MatcherConfig) -> crate::error::Error {
    match (e, cfg.refine) {
        (
            StreamError::CapacityExceeded {
                what: Capacity::KeyPoints,
                capacity,
            },
            Some(f),
        ) => crate::error::Error::new(format!(
            "{e} (--refine {f} simplifies at {f} of epsilon, which keeps more than {capacity} \
             key points a joint over a window here; a larger --refine keeps fewer)"
        )),
        _ => crate::error::Error::new(e),
    }
}

/// Build a desktop matcher on the heap. The matcher is about 1.5 MiB, too large for a thread's
/// default stack, so it is built on a scoped thread with a stack to match and moved out boxed.
///
/// # Errors
/// The core's [`StreamError`] from `Matcher::new`.
pub fn new_matcher<T: Templates + Sync>(
    templates: &T,
    cfg: MatcherConfig,
) -> Result<Box<DesktopMatcher<'_, T>>, StreamError> {
    let size = std::mem::size_of::<DesktopMatcher<'_, T>>();
    on_stack(4 * size + (8 << 20), || {
        Matcher::new(templates, cfg).map(Box::new)
    })
}

/// An event with its label owned, for reporting.
#[derive(Debug, Clone, PartialEq)]
pub struct SpotEvent {
    /// Template index.
    pub template: usize,
    /// Template label.
    pub label: String,
    /// Motion distance at the minimum.
    pub distance: f32,
    /// Distance over threshold.
    pub ratio: f32,
    /// Scale of the best window.
    pub scale: f32,
    /// Window start, seconds.
    pub start_s: f64,
    /// Window end, seconds.
    pub end_s: f64,
    /// Decision time, seconds.
    pub decided_s: f64,
}

impl From<&Event<'_>> for SpotEvent {
    fn from(e: &Event<'_>) -> Self {
        SpotEvent {
            template: e.template,
            label: e.label.to_string(),
            distance: e.distance,
            ratio: e.ratio,
            scale: e.scale,
            start_s: e.window_start.as_secs_f64(),
            end_s: e.window_end.as_secs_f64(),
            decided_s: e.decided_at.as_secs_f64(),
        }
    }
}

impl SpotEvent {
    /// The event as one JSON object (fields in docs/json.md): `f32` fields at their shortest
    /// decimal, times to the microsecond ([`crate::json`]).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "template": self.template,
            "label": self.label,
            "distance": json::f32(self.distance),
            "ratio": json::f32(self.ratio),
            "scale": json::f32(self.scale),
            "window_start_s": json::secs(self.start_s),
            "window_end_s": json::secs(self.end_s),
            "time_s": json::secs(self.decided_s),
        })
    }
}

/// What replaying a clip gave.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Replay {
    /// The events, in order.
    pub events: Vec<SpotEvent>,
    /// Frames the matcher rejected (non-finite samples, time going back).
    pub rejected: u64,
    /// The matcher's counters at the end.
    pub stats: MatcherStats,
}

/// Feed every frame of `clip` (its joints in the templates' order) to `matcher`, with the clip's
/// own timestamps, then flush what is pending at the end of the clip.
///
/// # Errors
/// An evaluation error of the core (a capacity); rejected frames are counted, not errors.
pub fn replay<T: Templates>(
    matcher: &mut DesktopMatcher<'_, T>,
    clip: &Clip,
) -> Result<Replay, StreamError> {
    replay_observed(matcher, clip, &mut NoObserver)
}

/// [`replay`], telling `obs` what the matcher decides ([`Matcher::feed_observed`]); the events
/// are the same.
///
/// # Errors
/// As [`replay`].
pub fn replay_observed<T: Templates, O: Observer>(
    matcher: &mut DesktopMatcher<'_, T>,
    clip: &Clip,
    obs: &mut O,
) -> Result<Replay, StreamError> {
    let mut out = Replay::default();
    let mut frame: Vec<Sample> = vec![[0.0; 3]; clip.joint_count()];
    for i in 0..clip.frame_count() {
        for (j, s) in frame.iter_mut().enumerate() {
            *s = clip.series(j)[i];
        }
        let t = Instant::from_micros((clip.time(i) * 1e6).round() as i64);
        match matcher.feed_observed(t, &frame, obs) {
            Ok(events) => out.events.extend(events.iter().map(SpotEvent::from)),
            Err(StreamError::NonFinite { .. } | StreamError::TimeWentBack) => out.rejected += 1,
            Err(e) => return Err(e),
        }
    }
    loop {
        let rest = matcher.flush_observed(obs);
        if rest.is_empty() {
            break;
        }
        out.events.extend(rest.iter().map(SpotEvent::from));
    }
    out.stats = matcher.stats();
    Ok(out)
}

/// The bundled clips (`data/cmu-demo`, see [`crate::io::cmu_demo_dir`]) with their names, in name
/// order, angles unwrapped.
///
/// # Errors
/// A missing folder or a clip that does not read.
pub fn demo_clips() -> Result<Vec<(String, Clip)>, crate::error::Error> {
    let dir = crate::io::cmu_demo_dir();
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .map_err(|e| crate::error::Error::new(e).context(dir.display().to_string()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    paths.sort();
    let mut out = Vec::new();
    for p in &paths {
        let mut c = crate::io::formats::read_path(p, &crate::io::formats::ReadOptions::default())?;
        c.unwrap_angles();
        out.push((
            p.file_stem()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned(),
            c,
        ));
    }
    if out.is_empty() {
        return Err(crate::error::Error::new(format!(
            "no BVH clips in {}",
            dir.display()
        )));
    }
    Ok(out)
}

/// Templates cut from clips for tests and benchmarks: `per_clip` one-second (120-frame) cuts
/// spread evenly over each clip, `max` in all, labelled `<clip>:<k>`; features at the paper's
/// settings (epsilon 10, lambda 128, uniform weights); each threshold `factor` times the
/// template's distance to its nearest other template.
///
/// # Errors
/// Clips shorter than a cut, or the core's error.
pub fn cut_templates(
    clips: &[(String, Clip)],
    per_clip: usize,
    max: usize,
    factor: f32,
) -> Result<TemplateSet, crate::error::Error> {
    use crate::error::Error;
    use crate::retrieval::compare::{Comparer, MotionFeatures};
    const CUT: usize = 120;
    let (_, first) = clips
        .first()
        .ok_or_else(|| Error::new("no clips to cut templates from"))?;
    let mut examples = Vec::new();
    for (name, c) in clips {
        for part in 1..=per_clip {
            let s = c.frame_count().saturating_sub(CUT) * part / (per_clip + 1);
            if s + CUT <= c.frame_count() && examples.len() < max {
                examples.push((
                    format!("{name}:{part}"),
                    c.range(s, s + CUT).map_err(Error::new)?,
                ));
            }
        }
    }
    let feats: Vec<MotionFeatures> = examples
        .iter()
        .map(|(_, c)| MotionFeatures::paper(c).map_err(Error::new))
        .collect::<Result<_, _>>()?;
    let weights = vec![1.0f32; first.joint_count()];
    let mut cmp = Comparer::new();
    let mut templates = Vec::new();
    for (k, f) in feats.iter().enumerate() {
        let mut nearest = f32::INFINITY;
        for (o, g) in feats.iter().enumerate() {
            if o != k {
                nearest = nearest.min(cmp.exact(f, g, &weights)?);
            }
        }
        templates.push(Template {
            label: examples[k].0.clone(),
            threshold: factor * nearest,
            frames: CUT as u32,
            features: f.joints.clone(),
            spring: Vec::new(),
            spring_threshold: 0.0,
        });
    }
    Ok(TemplateSet {
        names: first.joint_names().to_vec(),
        kinds: first.kinds().to_vec(),
        weights,
        lambda: 128.0,
        epsilon: 10.0,
        fps: first.fps(),
        templates,
    })
}
