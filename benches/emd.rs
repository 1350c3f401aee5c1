//! The core's distances on random problems, under criterion: exact EMD between two feature sets
//! of n = 2 to 64 points (coordinates uniform in [0, 100), masses uniform in (0, 1] normalised,
//! lambda 1), and banded DTW between two 128-frame series of one linear joint (radius 13, a
//! tenth of the length).
//!
//! Run: `cargo bench -j2 --bench emd` (`cargo bench -j2 --bench emd -- dtw` for one group).
//! `morphmatch bench emd` and `morphmatch bench dtw` time the same problems without criterion.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use morphmatch::cli::bench::random_features as features;
use morphmatch_core::dtw::{dtw, FrameMetric};
use morphmatch_core::{EmdSolver, Feature, Ground, JointKind, Sample};

fn emd(c: &mut Criterion) {
    let mut rng = fastrand::Rng::with_seed(7);
    let ground = Ground {
        lambda: 1.0,
        kind: JointKind::Linear,
    };
    let mut solver = Box::new(EmdSolver::<64>::new());
    let mut group = c.benchmark_group("emd");
    for n in [2usize, 4, 8, 16, 32, 64] {
        // Several problems a size, solved in turn, so that one lucky problem does not decide.
        let problems: Vec<(Vec<Feature>, Vec<Feature>)> = (0..16)
            .map(|_| (features(&mut rng, n), features(&mut rng, n)))
            .collect();
        group.bench_with_input(BenchmarkId::from_parameter(n), &problems, |b, p| {
            let mut i = 0;
            b.iter(|| {
                let (x, y) = &p[i % p.len()];
                i += 1;
                black_box(solver.emd(black_box(x), black_box(y), &ground).unwrap())
            });
        });
    }
    group.finish();
}

fn dtw_128(c: &mut Criterion) {
    let mut rng = fastrand::Rng::with_seed(7);
    let metric = FrameMetric::new(&[1.0], &[JointKind::Linear]);
    let mut series = || -> Vec<Sample> {
        (0..128)
            .map(|_| [rng.f32() * 100.0, rng.f32() * 100.0, rng.f32() * 100.0])
            .collect()
    };
    let (a, b) = (series(), series());
    let mut scratch = vec![0.0f32; 2 * 129];
    c.bench_function("dtw/128x128 radius 13", |bench| {
        bench.iter(|| {
            black_box(
                dtw(
                    black_box(&a),
                    black_box(&b),
                    &metric,
                    13,
                    f32::INFINITY,
                    &mut scratch,
                )
                .unwrap(),
            )
        });
    });
}

criterion_group!(benches, emd, dtw_128);
criterion_main!(benches);
