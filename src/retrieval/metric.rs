//! The distances that retrieval, evaluation and classification rank by, behind one enum:
//! [`Metric::Emd`] (the paper's method, through [`crate::retrieval::compare::Comparer`] over the core's
//! `motion_distance`), [`Metric::Dtw`] and [`Metric::Us`] (the baselines of the core's `dtw` and
//! `scaling` modules), and [`Metric::Ed`] (the Euclidean distance of equal-length series).
//!
//! A clip is first turned into a [`Prepared`] item by [`Space::prepare`] (features for EMD,
//! frame-major samples for the others), once; [`Matcher::distance`] then compares two items under
//! a bound and says either the exact distance or that the distance is provably above the bound
//! ([`Outcome::Pruned`]), so that a k-NN search can skip full computations without changing its
//! answer. Nothing here reimplements EMD.
//!
//! ## The frame distance (DTW, US, ED)
//!
//! Between two frames, `d(a, b) = sum_j W_j · |a_j - b_j|`: the weighted sum over joints of the
//! Euclidean distance in R^3 between the joints' samples, angle channels differenced modulo 360
//! (docs/design.md, "Angles"). ED between two series of the same length is
//! `sqrt(sum_f d(a_f, b_f)^2)`; for one channel that is the UCR archive's Euclidean distance.
//!
//! ## The protocol ([`Protocol`], the paper's section 4)
//!
//! EMD, DTW and ED compare clips resampled to 128 frames (DTW with a Sakoe-Chiba band of 10% of
//! the length); Uniform Scaling compares the segments at their own length, the query's first 128
//! frames against each candidate's prefixes stretched by factors up to 1.2.

use std::fmt;

use morphmatch_core::distance::Distance;
use morphmatch_core::motion::{JointKind, Sample};

use crate::error::Error;
use crate::motion::Clip;
use crate::retrieval::compare::{Comparer, MotionFeatures};

/// A distance between motions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, clap::ValueEnum)]
pub enum Metric {
    /// EMD over Douglas-Peucker features, summed over joints with weights (paper eq. 1-3).
    Emd,
    /// Dynamic time warping with a Sakoe-Chiba band; LB_Keogh prunes.
    Dtw,
    /// Uniform Scaling (Keogh et al., VLDB 2004): the query's prefix against stretched prefixes.
    Us,
    /// Euclidean distance between equal-length series.
    Ed,
}

impl Metric {
    /// The short name (`emd`, `dtw`, `us`, `ed`).
    pub fn name(self) -> &'static str {
        match self {
            Metric::Emd => "emd",
            Metric::Dtw => "dtw",
            Metric::Us => "us",
            Metric::Ed => "ed",
        }
    }

    /// Whether `distance(a, b) == distance(b, a)` (US compares a query prefix: it is not).
    pub fn symmetric(self) -> bool {
        !matches!(self, Metric::Us)
    }

    /// Whether this build has the metric (the baselines come from the core).
    pub fn available(self) -> bool {
        match self {
            Metric::Emd | Metric::Ed => true,
            Metric::Dtw | Metric::Us => baselines::AVAILABLE,
        }
    }
}

impl fmt::Display for Metric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The moving root's heading-frame velocity as an extra linear pseudo-joint (docs/design.md, "The
/// root"; [`root_velocity`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootVelocity {
    /// Multiplies the velocity (body heights per second) before it becomes the joint's samples.
    pub scale: f32,
    /// The pseudo-joint's weight `W_j`.
    pub weight: f32,
    /// Its own Douglas-Peucker tolerance (EMD), in the scaled units.
    pub epsilon: f32,
    /// When the clips cannot have it (no translation track, no skeleton to give a body
    /// height), leave the pseudo-joint out instead of failing: the default's behaviour; a
    /// velocity asked for explicitly is required.
    pub optional: bool,
}

impl RootVelocity {
    /// The default, by measurement on the CMU benchmark (docs/measurements.md): scale 300 (a
    /// walk at 1.5 body heights per second becomes 450, the size of the joints' angle
    /// changes), weight 1, tolerance 80 (10 keeps most frames of the curve as key points and
    /// costs EMD several times its time for the same ranking), left out for clips that cannot
    /// have it.
    pub const DEFAULT: RootVelocity = RootVelocity {
        scale: 300.0,
        weight: 1.0,
        epsilon: 80.0,
        optional: true,
    };
}

/// How clips are turned into comparable items: the paper's protocol by default, with the
/// moving root's velocity as a pseudo-joint ([`RootVelocity::DEFAULT`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Protocol {
    /// Frames every clip is resampled to for EMD, DTW and ED (paper: 128).
    pub frames: usize,
    /// The Sakoe-Chiba band as a fraction of the length (docs/design.md: 10%).
    pub band: f32,
    /// Uniform Scaling: the query's first N frames (paper: 128).
    pub us_query: usize,
    /// Uniform Scaling: the largest stretch factor (docs/design.md: 1.2).
    pub us_max_stretch: f32,
    /// Douglas-Peucker tolerance, in the data's units (paper: 10 degrees).
    pub epsilon: f32,
    /// The ground distance's time scale (paper eq. 3: 128).
    pub lambda: f32,
    /// Unwrap angle channels within each clip first (docs/design.md, "Angles").
    pub unwrap: bool,
    /// Add the moving root's heading-frame velocity as a pseudo-joint.
    pub root_velocity: Option<RootVelocity>,
    /// The moving root's joint; `None` finds it from the data ([`Clip::moving_root`]).
    pub root: Option<String>,
}

impl Default for Protocol {
    fn default() -> Self {
        Protocol {
            frames: 128,
            band: 0.1,
            us_query: 128,
            us_max_stretch: 1.2,
            epsilon: morphmatch_core::simplify::DEFAULT_EPSILON,
            lambda: morphmatch_core::emd::DEFAULT_LAMBDA,
            unwrap: true,
            root_velocity: Some(RootVelocity::DEFAULT),
            root: None,
        }
    }
}

/// A clip made ready for one metric.
#[derive(Debug, Clone, PartialEq)]
pub enum Prepared {
    /// Per joint Douglas-Peucker features (EMD).
    Features(MotionFeatures),
    /// Frame-major samples: frame `f`, joint `j` at `f * joints + j` (DTW, US, ED).
    Frames {
        /// The samples.
        data: Vec<Sample>,
        /// Frames.
        frames: usize,
    },
}

impl Prepared {
    /// Frames of a frame-major item (0 for features).
    pub fn frame_count(&self) -> usize {
        match self {
            Prepared::Features(_) => 0,
            Prepared::Frames { frames, .. } => *frames,
        }
    }
}

/// The outcome of a bounded comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// The distance, computed in full.
    Exact(f32),
    /// The distance is proven above the bound; the full computation was skipped or abandoned.
    Pruned,
}

impl Outcome {
    /// The exact distance, if computed.
    pub fn exact(self) -> Option<f32> {
        match self {
            Outcome::Exact(d) => Some(d),
            Outcome::Pruned => None,
        }
    }
}

/// One metric over clips of one skeleton: the protocol, the joints' kinds and weights.
#[derive(Debug, Clone)]
pub struct Space {
    /// The metric.
    pub metric: Metric,
    /// How clips are prepared.
    pub protocol: Protocol,
    /// Per joint (pseudo-joints included), its weight `W_j`.
    pub weights: Vec<f32>,
    /// Per joint, its kind.
    pub kinds: Vec<JointKind>,
}

impl Space {
    /// A space for clips shaped like `like` (its joints), with per-joint `weights` (one per joint
    /// of `like`; a root-velocity pseudo-joint's weight is appended here).
    ///
    /// # Errors
    /// An unavailable metric, or weights that do not match the joints.
    pub fn new(
        metric: Metric,
        protocol: Protocol,
        like: &Clip,
        weights: Vec<f32>,
    ) -> Result<Space, Error> {
        if !metric.available() {
            return Err(Error::new(format!(
                "metric {metric} is not available in this build (it needs the core's baselines)"
            )));
        }
        if weights.len() != like.joint_count() {
            return Err(Error::new(format!(
                "{} weights for {} joints",
                weights.len(),
                like.joint_count()
            )));
        }
        let mut weights = weights;
        let mut kinds = like.kinds().to_vec();
        let mut protocol = protocol;
        if let Some(rv) = protocol.root_velocity {
            if let Err(e) = root_velocity(like, protocol.root.as_deref(), rv.scale) {
                if !rv.optional {
                    return Err(e.context(like.source.clone()));
                }
                protocol.root_velocity = None;
            }
        }
        if let Some(rv) = protocol.root_velocity {
            weights.push(rv.weight);
            kinds.push(JointKind::Linear);
        }
        Ok(Space {
            metric,
            protocol,
            weights,
            kinds,
        })
    }

    /// Joints per frame, pseudo-joints included.
    pub fn joints(&self) -> usize {
        self.kinds.len()
    }

    /// Turn a clip into this metric's item, per the protocol.
    ///
    /// # Errors
    /// A clip whose joints differ from the space's, a failed resampling or simplification, or a
    /// clip too short for Uniform Scaling's query; the clip's source is the context.
    pub fn prepare(&self, clip: &Clip) -> Result<Prepared, Error> {
        let ctx = || clip.source.clone();
        let extra = usize::from(self.protocol.root_velocity.is_some());
        if clip.joint_count() + extra != self.joints() || {
            let k = clip.kinds();
            k != &self.kinds[..k.len().min(self.kinds.len())]
        } {
            return Err(Error::new(format!(
                "{} joints where the database has {}: every clip must have the same skeleton",
                clip.joint_count(),
                self.joints() - extra
            ))
            .context(ctx()));
        }
        let mut c = clip.clone();
        if self.protocol.unwrap {
            c.unwrap_angles();
        }
        if self.metric != Metric::Us {
            c = c
                .resample(self.protocol.frames)
                .map_err(|e| Error::new(e).context(ctx()))?;
        }
        let velocity = match self.protocol.root_velocity {
            Some(rv) => Some(
                root_velocity(&c, self.protocol.root.as_deref(), rv.scale)
                    .map_err(|e| e.context(ctx()))?,
            ),
            None => None,
        };
        match self.metric {
            Metric::Emd => {
                let mut f = MotionFeatures::of(&c, self.protocol.epsilon, self.protocol.lambda)
                    .map_err(|e| Error::new(e).context(ctx()))?;
                if let Some(v) = velocity {
                    let vc = Clip::new(
                        vec!["root.velocity".into()],
                        vec![JointKind::Linear],
                        vec![v],
                        c.fps(),
                    )
                    .map_err(|e| Error::new(e).context(ctx()))?;
                    let eps = self
                        .protocol
                        .root_velocity
                        .map_or(self.protocol.epsilon, |r| r.epsilon);
                    let vf = MotionFeatures::of(&vc, eps, self.protocol.lambda)
                        .map_err(|e| Error::new(e).context(ctx()))?;
                    f.extend(vf);
                }
                Ok(Prepared::Features(f))
            }
            Metric::Dtw | Metric::Us | Metric::Ed => {
                let frames = c.frame_count();
                if self.metric == Metric::Us && frames < self.protocol.us_query {
                    return Err(Error::new(format!(
                        "{frames} frames, fewer than Uniform Scaling's query of {} (--us-query {frames} or less compares it)",
                        self.protocol.us_query
                    ))
                    .context(ctx()));
                }
                let j = self.joints();
                let mut data = Vec::with_capacity(frames * j);
                for f in 0..frames {
                    for k in 0..c.joint_count() {
                        data.push(c.series(k)[f]);
                    }
                    if let Some(v) = &velocity {
                        data.push(v[f]);
                    }
                }
                Ok(Prepared::Frames { data, frames })
            }
        }
    }
}

/// The moving root's velocity in its heading frame, one sample a frame: x lateral, y up, z
/// forward, in body heights per second times `scale` (docs/design.md, "The root").
///
/// The moving root is joint `root` when given, else the one [`Clip::moving_root`] finds; its
/// world path and heading come from [`Clip::root_path`]; the body height is
/// [`Clip::body_height`] (the root's rest height above the skeleton's lowest point), so that one
/// scale serves files in inches, centimetres and metres alike. A clip of positions without
/// translation tracks (Kinect) has a moving root only when `root` names its centre joint: the
/// path is that joint's, the heading from the hips ([`Clip::position_root_path`]), the body
/// height from the positions ([`Clip::position_body_height`]). Velocity is a central
/// difference of the world position (one-sided at the ends), rotated by minus the heading: the
/// same motion facing any direction gives the same samples.
///
/// # Errors
/// A clip without a translation track, a `root` it does not have, or a skeleton that gives no
/// body height.
pub fn root_velocity(clip: &Clip, root: Option<&str>, scale: f32) -> Result<Vec<Sample>, Error> {
    let (height, path) = match root {
        Some(r) if clip.translations().is_empty() => {
            let path = clip.position_root_path(r).map_err(Error::new)?;
            let height = clip.position_body_height(r).ok_or_else(|| {
                Error::new(format!(
                    "no body height for the root-velocity pseudo-joint: {r} is not above the other joints"
                ))
            })?;
            (height, path)
        }
        _ => {
            let track = clip.moving_root(root).map_err(Error::new)?.ok_or_else(|| {
                Error::new(
                    "no root translation for the root-velocity pseudo-joint (for positions, \
                     --root names the centre joint, e.g. HipCenter)",
                )
            })?;
            let height = clip.body_height(track).ok_or_else(|| {
                Error::new(format!(
                    "no body height for the root-velocity pseudo-joint: the skeleton gives no \
                     offsets below {} (the moving root)",
                    clip.translations()[track].joint
                ))
            })?;
            (height, clip.root_path(track).map_err(Error::new)?)
        }
    };
    let t = &path.positions;
    let n = t.len();
    let fps = clip.fps() as f32;
    let k = scale / height;
    let mut out = Vec::with_capacity(n);
    for (f, &h) in path.headings.iter().enumerate() {
        let (a, b) = (f.saturating_sub(1), (f + 1).min(n - 1));
        let dt = (b - a) as f32 / fps;
        let v = if dt > 0.0 {
            [0, 1, 2].map(|c| (t[b][c] - t[a][c]) / dt)
        } else {
            [0.0; 3]
        };
        let (s, c) = h.sin_cos();
        // Rotate the world velocity by -heading about y: forward becomes +z.
        let lateral = c * v[0] - s * v[2];
        let forward = s * v[0] + c * v[2];
        out.push([lateral * k, v[1] * k, forward * k]);
    }
    Ok(out)
}

/// The frame distance `sum_j W_j |a_j - b_j|` (module docs), angles modulo 360.
#[inline]
pub fn frame_distance(a: &[Sample], b: &[Sample], weights: &[f32], kinds: &[JointKind]) -> f32 {
    let mut s = 0.0f32;
    for j in 0..a.len() {
        let k = kinds[j];
        let (p, q) = (a[j], b[j]);
        let (dx, dy, dz) = (k.diff(p[0], q[0]), k.diff(p[1], q[1]), k.diff(p[2], q[2]));
        s += weights[j] * (dx * dx + dy * dy + dz * dz).sqrt();
    }
    s
}

/// Reusable state of comparisons: the EMD solvers and the baselines' row buffers. One a thread.
#[derive(Debug, Default)]
pub struct Matcher {
    comparer: Comparer,
    scratch: baselines::Scratch,
}

impl Matcher {
    /// A matcher.
    pub fn new() -> Self {
        Self::default()
    }

    /// The distance from query `q` to candidate `c` under `space`, or [`Outcome::Pruned`] when
    /// it is proven above `bound` (EMD: the core's centroid bounds and early abandoning; DTW:
    /// LB_Keogh then abandoning; US: its lower bound; ED: abandoning). With `bound` infinite the
    /// result is always exact. An exact result under the bound is the same value as without it.
    ///
    /// # Errors
    /// Items of another metric or shape, or the core's error.
    pub fn distance(
        &mut self,
        space: &Space,
        q: &Prepared,
        c: &Prepared,
        bound: f32,
    ) -> Result<Outcome, Error> {
        self.distance_in(space, q, c, bound, None)
    }

    /// As [`Matcher::distance`], with the query's envelope built once for a whole scan
    /// ([`QueryBounds`]): DTW then bounds each candidate against it instead of building the
    /// candidate's envelope (DTW is symmetric, so either side's envelope bounds it).
    ///
    /// # Errors
    /// As [`Matcher::distance`].
    pub fn distance_in(
        &mut self,
        space: &Space,
        q: &Prepared,
        c: &Prepared,
        bound: f32,
        query_envelope: Option<&QueryEnvelope>,
    ) -> Result<Outcome, Error> {
        match (space.metric, q, c) {
            (Metric::Emd, Prepared::Features(a), Prepared::Features(b)) => {
                match self.comparer.distance(a, b, &space.weights, bound)? {
                    Distance::Exact(d) => Ok(Outcome::Exact(d)),
                    Distance::Abandoned { .. } => Ok(Outcome::Pruned),
                }
            }
            (
                Metric::Ed,
                Prepared::Frames {
                    data: a, frames: n, ..
                },
                Prepared::Frames {
                    data: b, frames: m, ..
                },
            ) => {
                if n != m {
                    return Err(Error::new(format!(
                        "the Euclidean distance needs equal lengths, not {n} and {m} frames"
                    )));
                }
                Ok(euclidean(a, b, space, bound))
            }
            (Metric::Dtw, Prepared::Frames { .. }, Prepared::Frames { .. }) => {
                baselines::dtw(space, q, c, bound, query_envelope, &mut self.scratch)
            }
            (Metric::Us, Prepared::Frames { .. }, Prepared::Frames { .. }) => {
                baselines::us(space, q, c, bound, &mut self.scratch)
            }
            _ => Err(Error::new(format!(
                "items not prepared for metric {}",
                space.metric
            ))),
        }
    }

    /// The exact distance (no bound).
    ///
    /// # Errors
    /// As [`Matcher::distance`].
    pub fn exact(&mut self, space: &Space, q: &Prepared, c: &Prepared) -> Result<f32, Error> {
        match self.distance(space, q, c, f32::INFINITY)? {
            Outcome::Exact(d) => Ok(d),
            Outcome::Pruned => Err(Error::new("a comparison without a bound was pruned")),
        }
    }
}

/// Storage for a query's DTW envelope, kept for one scan of a database.
#[derive(Debug, Default)]
pub struct QueryBounds {
    upper: Vec<Sample>,
    lower: Vec<Sample>,
    deque: Vec<usize>,
}

/// A query's LB_Keogh envelope for candidates of its own length (DTW only).
#[derive(Debug, Clone, Copy)]
pub struct QueryEnvelope<'a>(morphmatch_core::dtw::Envelope<'a>);

impl QueryBounds {
    /// Storage for one query's envelope.
    pub fn new() -> Self {
        Self::default()
    }

    /// The query's envelope under `space`, when the metric is DTW (`None` otherwise).
    ///
    /// # Errors
    /// The core's error for a malformed item.
    pub fn envelope<'a>(
        &'a mut self,
        space: &Space,
        q: &Prepared,
    ) -> Result<Option<QueryEnvelope<'a>>, Error> {
        use morphmatch_core::dtw::{band_radius, Envelope, FrameMetric};
        let (Metric::Dtw, Prepared::Frames { data, frames }) = (space.metric, q) else {
            return Ok(None);
        };
        let metric = FrameMetric::new(&space.weights, &space.kinds);
        let radius = band_radius(*frames, space.protocol.band);
        let len = frames * space.joints();
        self.upper.resize(len, [0.0; 3]);
        self.lower.resize(len, [0.0; 3]);
        self.deque
            .resize(Envelope::deque_len(*frames, *frames, radius), 0);
        let env = Envelope::build(
            data,
            &metric,
            radius,
            *frames,
            &mut self.upper,
            &mut self.lower,
            &mut self.deque,
        )
        .map_err(Error::new)?;
        Ok(Some(QueryEnvelope(env)))
    }
}

/// ED (module docs), abandoned once the running sum of squares passes `bound^2`.
fn euclidean(a: &[Sample], b: &[Sample], space: &Space, bound: f32) -> Outcome {
    let j = space.joints();
    let limit = if bound.is_finite() {
        bound * bound * (1.0 + 1e-6)
    } else {
        f32::INFINITY
    };
    let mut s = 0.0f32;
    for (fa, fb) in a.chunks_exact(j).zip(b.chunks_exact(j)) {
        let d = frame_distance(fa, fb, &space.weights, &space.kinds);
        s += d * d;
        if s > limit {
            return Outcome::Pruned;
        }
    }
    Outcome::Exact(s.sqrt())
}

/// DTW and Uniform Scaling: the core's baselines, adapted to [`Prepared`] items.
mod baselines {
    use morphmatch_core::dtw::{band_radius, dtw as core_dtw, lb_keogh, Envelope, FrameMetric};
    use morphmatch_core::scaling::{self, uniform_scaling, us_lower_bound};
    use morphmatch_core::Sample;

    use super::{Outcome, Prepared, QueryEnvelope, Space};
    use crate::error::Error;

    /// Whether the core's `dtw` and `scaling` modules are wired in.
    pub const AVAILABLE: bool = true;

    /// Buffers reused across comparisons: DTW's two rows, an envelope and its deque.
    #[derive(Debug, Default)]
    pub struct Scratch {
        rows: Vec<f32>,
        upper: Vec<Sample>,
        lower: Vec<Sample>,
        deque: Vec<usize>,
    }

    fn frames(p: &Prepared) -> (&[Sample], usize) {
        match p {
            Prepared::Frames { data, frames } => (data, *frames),
            Prepared::Features(_) => (&[], 0),
        }
    }

    /// Banded DTW; under a finite bound, LB_Keogh (the candidate's envelope for the query's
    /// length) first, then the core's row-wise abandoning.
    pub fn dtw(
        space: &Space,
        q: &Prepared,
        c: &Prepared,
        bound: f32,
        qenv: Option<&QueryEnvelope>,
        s: &mut Scratch,
    ) -> Result<Outcome, Error> {
        let metric = FrameMetric::new(&space.weights, &space.kinds);
        let ((a, n), (b, m)) = (frames(q), frames(c));
        let radius = band_radius(n.max(m), space.protocol.band);
        let same = qenv.filter(|e| e.0.frames() == m && n == m);
        if let (true, Some(e)) = (bound.is_finite(), same) {
            if lb_keogh(b, &e.0, &metric).map_err(Error::new)? > bound {
                return Ok(Outcome::Pruned);
            }
        } else if bound.is_finite() {
            let len = n * space.joints();
            s.upper.resize(len, [0.0; 3]);
            s.lower.resize(len, [0.0; 3]);
            s.deque.resize(Envelope::deque_len(m, n, radius), 0);
            let env = Envelope::build(
                b,
                &metric,
                radius,
                n,
                &mut s.upper,
                &mut s.lower,
                &mut s.deque,
            )
            .map_err(Error::new)?;
            if lb_keogh(a, &env, &metric).map_err(Error::new)? > bound {
                return Ok(Outcome::Pruned);
            }
        }
        s.rows.resize(2 * (m + 1), 0.0);
        Ok(
            match core_dtw(a, b, &metric, radius, bound, &mut s.rows).map_err(Error::new)? {
                Some(d) => Outcome::Exact(d),
                None => Outcome::Pruned,
            },
        )
    }

    /// Uniform Scaling of the query's first `us_query` frames; under a finite bound, the
    /// candidate's envelope bound first, then the core's abandoning.
    pub fn us(
        space: &Space,
        q: &Prepared,
        c: &Prepared,
        bound: f32,
        s: &mut Scratch,
    ) -> Result<Outcome, Error> {
        let metric = FrameMetric::new(&space.weights, &space.kinds);
        let ((a, _), (b, m)) = (frames(q), frames(c));
        let (n, scale) = (space.protocol.us_query, space.protocol.us_max_stretch);
        if bound.is_finite() {
            let len = n * space.joints();
            s.upper.resize(len, [0.0; 3]);
            s.lower.resize(len, [0.0; 3]);
            s.deque.resize(scaling::deque_len(n, scale, m).max(1), 0);
            let env = scaling::envelope(
                b,
                &metric,
                n,
                scale,
                &mut s.upper,
                &mut s.lower,
                &mut s.deque,
            )
            .map_err(Error::new)?;
            if us_lower_bound(a, &env, &metric).map_err(Error::new)? > bound {
                return Ok(Outcome::Pruned);
            }
        }
        Ok(
            match uniform_scaling(a, b, &metric, n, scale, bound).map_err(Error::new)? {
                Some(d) => Outcome::Exact(d),
                None => Outcome::Pruned,
            },
        )
    }
}

/// Prepare every clip under `space`.
///
/// # Errors
/// The first clip that fails, named.
pub fn prepare_all<'a>(
    space: &Space,
    clips: impl IntoIterator<Item = &'a Clip>,
) -> Result<Vec<Prepared>, Error> {
    clips.into_iter().map(|c| space.prepare(c)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(vals: &[f32]) -> Clip {
        Clip::new(
            vec!["a".into()],
            vec![JointKind::Linear],
            vec![vals.iter().map(|&v| [v, 0.0, 0.0]).collect()],
            10.0,
        )
        .unwrap()
    }

    #[test]
    fn euclidean_matches_the_plain_formula_and_abandons() {
        let p = Protocol {
            frames: 4,
            ..Protocol::default()
        };
        let (a, b) = (line(&[0.0, 1.0, 2.0, 3.0]), line(&[1.0, 1.0, 0.0, 3.0]));
        let s = Space::new(Metric::Ed, p, &a, vec![1.0]).unwrap();
        let (qa, qb) = (s.prepare(&a).unwrap(), s.prepare(&b).unwrap());
        let mut m = Matcher::new();
        let d = m.exact(&s, &qa, &qb).unwrap();
        assert!((d - 5f32.sqrt()).abs() < 1e-6);
        assert_eq!(m.distance(&s, &qa, &qb, 2.0).unwrap(), Outcome::Pruned);
        assert_eq!(m.distance(&s, &qa, &qb, 2.5).unwrap(), Outcome::Exact(d));
    }
}
