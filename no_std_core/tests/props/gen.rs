//! Strategies: feature sets, EMD problems with their degenerate classes, motions, and the
//! fixed-seed proptest configuration.

use morphmatch_core::{Feature, Ground, JointKind};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// A proptest configuration with `cases` cases and a fixed seed, so a failure reproduces on every
/// run; no regression files are written (the seed already pins the inputs).
pub fn config(cases: u32, seed: u64) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 2048,
        ..Config::default()
    }
}

/// The two time scales the properties run at: 1 (time barely matters) and 128 (the paper's default).
pub fn lambda() -> impl Strategy<Value = f32> {
    prop_oneof![Just(1.0f32), Just(128.0f32)]
}

/// Both joint kinds.
pub fn kind() -> impl Strategy<Value = JointKind> {
    prop_oneof![Just(JointKind::Linear), Just(JointKind::Angle)]
}

/// A ground of either kind, lambda 1 or 128.
pub fn ground() -> impl Strategy<Value = Ground> {
    (lambda(), kind()).prop_map(|(lambda, kind)| Ground { lambda, kind })
}

/// How a set's coordinates are drawn.
#[derive(Debug, Clone, Copy)]
pub enum Coords {
    /// Uniform over a wide range: [-100, 100) for linear data, [-540, 540) for angles, so that
    /// the circular difference matters.
    Spread,
    /// A coarse grid (four values per axis, 120 degrees apart for angles, so 0 and 360 meet):
    /// many duplicated points and tied distances.
    Grid,
    /// Angles straddling +-180 (values near 180 and -180, shifted by multiples of 360).
    Straddle,
}

/// How a set's masses are drawn.
#[derive(Debug, Clone, Copy)]
pub enum Masses {
    /// All `1 / n`: with equal sizes an assignment problem, massively degenerate.
    Uniform,
    /// Random in (0, 1], normalised.
    Random,
    /// Random, about a third of them exactly zero (at least one positive).
    SomeZero,
    /// Douglas-Peucker-like: random sorted times, each point half of its adjacent segments.
    Segments,
}

fn coords() -> impl Strategy<Value = Coords> {
    prop_oneof![
        3 => Just(Coords::Spread),
        2 => Just(Coords::Grid),
        1 => Just(Coords::Straddle),
    ]
}

fn mass_mode() -> impl Strategy<Value = Masses> {
    prop_oneof![
        2 => Just(Masses::Uniform),
        3 => Just(Masses::Random),
        1 => Just(Masses::SomeZero),
        1 => Just(Masses::Segments),
    ]
}

fn coord(c: Coords, kind: JointKind) -> BoxedStrategy<f32> {
    match (c, kind) {
        (Coords::Spread, JointKind::Linear) => (-100.0f32..100.0).boxed(),
        (Coords::Spread, JointKind::Angle) => (-540.0f32..540.0).boxed(),
        (Coords::Grid, JointKind::Linear) => (0i32..4).prop_map(|v| v as f32 * 10.0).boxed(),
        (Coords::Grid, JointKind::Angle) => (0i32..4).prop_map(|v| v as f32 * 120.0).boxed(),
        (Coords::Straddle, _) => (-30.0f32..30.0, -1i32..=1)
            .prop_map(|(d, k)| 180.0 + d + 360.0 * k as f32)
            .boxed(),
    }
}

fn time(c: Coords) -> BoxedStrategy<f32> {
    match c {
        Coords::Grid => (0i32..=4).prop_map(|v| v as f32 * 0.25).boxed(),
        _ => (0.0f32..=1.0).boxed(),
    }
}

/// Turn raw non-negative weights into masses summing to 1 (to f32 rounding).
pub fn normalise(w: &mut [f32]) {
    let total: f32 = w.iter().sum();
    for v in w.iter_mut() {
        *v /= total;
    }
}

/// A feature set of exactly `n` points.
pub fn set(n: usize, kind: JointKind) -> impl Strategy<Value = Vec<Feature>> {
    (coords(), mass_mode()).prop_flat_map(move |(c, mm)| set_with(n, kind, c, mm))
}

/// A feature set of exactly `n` points with the given modes.
pub fn set_with(
    n: usize,
    kind: JointKind,
    c: Coords,
    mm: Masses,
) -> impl Strategy<Value = Vec<Feature>> {
    let point = (coord(c, kind), coord(c, kind), coord(c, kind), time(c));
    let weights = match mm {
        Masses::Uniform => Just(vec![1.0f32; n]).boxed(),
        Masses::Random => prop::collection::vec(0.001f32..=1.0, n).boxed(),
        Masses::SomeZero => {
            prop::collection::vec(prop_oneof![1 => Just(0.0f32), 2 => 0.001f32..=1.0], n)
                .prop_map(|mut w| {
                    if w.iter().all(|&v| v == 0.0) {
                        w[0] = 1.0;
                    }
                    w
                })
                .boxed()
        }
        Masses::Segments => Just(Vec::new()).boxed(),
    };
    (prop::collection::vec(point, n), weights).prop_map(move |(pts, mut w)| {
        let mut s: Vec<Feature> = pts
            .iter()
            .map(|&(x, y, z, t)| Feature::new([x, y, z], t, 0.0))
            .collect();
        if let Masses::Segments = mm {
            let mut ts: Vec<f32> = s.iter().map(|f| f.t).collect();
            ts.sort_by(f32::total_cmp);
            if n > 1 {
                ts[0] = 0.0;
                ts[n - 1] = 1.0;
            }
            for (f, t) in s.iter_mut().zip(&ts) {
                f.t = *t;
            }
            morphmatch_core::simplify::assign_masses(&mut s);
        } else {
            normalise(&mut w);
            for (f, m) in s.iter_mut().zip(&w) {
                f.m = *m;
            }
        }
        s
    })
}

/// The class of an EMD problem, for the report of a failing case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// Two independent sets, sizes 1..=40 each.
    General,
    /// A set against itself, reordered: the optimum is 0, with many zero-cost cells.
    Identical,
    /// One point against 1..=40 (either side).
    OneVsMany,
    /// Equal sizes, uniform masses: an assignment problem.
    Assignment,
    /// Both sets drawn from a small pool of points, with repeats: duplicated points on each side
    /// and zero distances across.
    Duplicates,
}

/// An EMD problem: two sets and a ground.
#[derive(Debug, Clone)]
pub struct Case {
    /// What kind of problem it is.
    pub class: Class,
    /// The ground distance's parameters.
    pub g: Ground,
    /// Supplies.
    pub a: Vec<Feature>,
    /// Demands.
    pub b: Vec<Feature>,
}

/// A size in 1..=40, mostly small: the LP oracle's cost grows fast with size in debug builds.
pub fn size() -> impl Strategy<Value = usize> {
    prop_oneof![
        5 => 1usize..=8,
        3 => 9usize..=20,
        1 => 21usize..=40,
    ]
}

/// An EMD problem of any class.
pub fn case() -> impl Strategy<Value = Case> {
    (
        prop_oneof![
            4 => Just(Class::General),
            1 => Just(Class::Identical),
            1 => Just(Class::OneVsMany),
            2 => Just(Class::Assignment),
            2 => Just(Class::Duplicates),
        ],
        ground(),
    )
        .prop_flat_map(|(class, g)| case_of(class, g))
}

/// An EMD problem of the given class and ground.
pub fn case_of(class: Class, g: Ground) -> BoxedStrategy<Case> {
    let k = g.kind;
    let wrap = move |(a, b): (Vec<Feature>, Vec<Feature>)| Case { class, g, a, b };
    match class {
        Class::General => (size(), size())
            .prop_flat_map(move |(n, m)| (set(n, k), set(m, k)))
            .prop_map(wrap)
            .boxed(),
        Class::Identical => size()
            .prop_flat_map(move |n| set(n, k))
            .prop_flat_map(|a| {
                let b = Just(a.clone()).prop_shuffle();
                (Just(a), b)
            })
            .prop_map(wrap)
            .boxed(),
        Class::OneVsMany => (1usize..=40, any::<bool>())
            .prop_flat_map(move |(m, swap)| (set(1, k), set(m, k), Just(swap)))
            .prop_map(move |(one, many, swap)| {
                if swap {
                    wrap((many, one))
                } else {
                    wrap((one, many))
                }
            })
            .boxed(),
        Class::Assignment => size()
            .prop_flat_map(move |n| {
                (coords(), coords()).prop_flat_map(move |(ca, cb)| {
                    (
                        set_with(n, k, ca, Masses::Uniform),
                        set_with(n, k, cb, Masses::Uniform),
                    )
                })
            })
            .prop_map(wrap)
            .boxed(),
        Class::Duplicates => (1usize..=5, size(), size())
            .prop_flat_map(move |(p, n, m)| {
                (
                    set(p, k),
                    prop::collection::vec(0..p, n),
                    prop::collection::vec(0..p, m),
                    mass_mode(),
                    mass_mode(),
                )
            })
            .prop_map(move |(pool, ia, ib, ma, mb)| {
                let pick = |idx: &[usize], mm: Masses| {
                    let mut s: Vec<Feature> = idx.iter().map(|&i| pool[i]).collect();
                    let mut w: Vec<f32> = match mm {
                        Masses::Uniform | Masses::Segments => vec![1.0; s.len()],
                        _ => s.iter().map(|f| f.m.max(1e-3)).collect(),
                    };
                    normalise(&mut w);
                    for (f, m) in s.iter_mut().zip(&w) {
                        f.m = *m;
                    }
                    s
                };
                wrap((pick(&ia, ma), pick(&ib, mb)))
            })
            .boxed(),
    }
}

/// A motion of `joints` joints: per joint a feature set of 1..=12 points.
pub fn motion(grounds: &[Ground]) -> BoxedStrategy<Vec<Vec<Feature>>> {
    grounds
        .iter()
        .map(|g| {
            let k = g.kind;
            (1usize..=12).prop_flat_map(move |n| set(n, k)).boxed()
        })
        .collect::<Vec<_>>()
        .boxed()
}

/// The largest absolute coordinate or scaled time of the sets: the scale of their distances.
pub fn scale(sets: &[&[Feature]], lambda: f32) -> f64 {
    sets.iter()
        .flat_map(|s| s.iter())
        .map(|f| {
            let p = f.p.iter().fold(0.0f32, |m, v| m.max(v.abs()));
            f64::from(p.max(lambda * f.t.abs()))
        })
        .fold(1.0, f64::max)
}
