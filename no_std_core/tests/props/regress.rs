//! Named degenerate cases: the assignment problem of two identical uniform sets of 32
//! points, where every basis is massively degenerate and a simplex without an anti-cycling rule
//! stalls; one point against 64, where the flow is forced; and the full 64 x 64 capacity.

use crate::oracle::{close, lp_emd, masses, ref_ground};
use morphmatch_core::{EmdSolver, Feature, Ground, JointKind};

use crate::rng::Rng;

fn uniform_set(rng: &mut Rng, n: usize, lo: f32, hi: f32) -> Vec<Feature> {
    (0..n)
        .map(|_| {
            Feature::new(
                [rng.range(lo, hi), rng.range(lo, hi), rng.range(lo, hi)],
                rng.range(0.0, 1.0),
                1.0 / n as f32,
            )
        })
        .collect()
}

fn random_masses(rng: &mut Rng, s: &mut [Feature]) {
    let mut w: Vec<f32> = s.iter().map(|_| rng.range(0.001, 1.0)).collect();
    crate::gen::normalise(&mut w);
    for (f, m) in s.iter_mut().zip(w) {
        f.m = m;
    }
}

const GROUNDS: [Ground; 4] = [
    Ground {
        lambda: 1.0,
        kind: JointKind::Linear,
    },
    Ground {
        lambda: 128.0,
        kind: JointKind::Linear,
    },
    Ground {
        lambda: 1.0,
        kind: JointKind::Angle,
    },
    Ground {
        lambda: 128.0,
        kind: JointKind::Angle,
    },
];

#[test]
fn regression_identical_uniform_32() {
    let mut solver = Box::new(EmdSolver::<64>::new());
    let mut rng = Rng(32);
    for g in GROUNDS {
        let a = uniform_set(&mut rng, 32, -400.0, 400.0);
        let mut b = a.clone();
        b.reverse();
        for b in [&a, &b] {
            let d = solver.emd(&a, b, &g).expect("identical uniform sets");
            assert!(d.abs() <= 1e-4 * 512.0, "{g:?}: EMD of identical sets {d}");
        }
        // All 32 points the same: every cell costs 0.
        let same = vec![Feature::new([5.0, -5.0, 170.0], 0.5, 1.0 / 32.0); 32];
        assert_eq!(solver.emd(&same, &same, &g), Ok(0.0), "{g:?}");
    }
}

#[test]
fn regression_uniform_32_on_a_grid() {
    // Two different uniform sets on a 3-value grid: duplicated points, many tied costs.
    let mut solver = Box::new(EmdSolver::<64>::new());
    let mut rng = Rng(3232);
    for g in GROUNDS {
        let grid = |rng: &mut Rng| {
            (0..32)
                .map(|_| {
                    let v = |rng: &mut Rng| (rng.u64() % 3) as f32 * 120.0;
                    Feature::new([v(rng), v(rng), v(rng)], (rng.u64() % 2) as f32, 1.0 / 32.0)
                })
                .collect::<Vec<_>>()
        };
        let (a, b) = (grid(&mut rng), grid(&mut rng));
        let want = lp_emd(&a, &b, g.lambda, g.kind).cost;
        let got = solver.emd(&a, &b, &g);
        assert!(
            matches!(got, Ok(d) if close(d, want)),
            "{g:?}: {got:?}, LP {want}"
        );
    }
}

#[test]
fn regression_one_vs_64() {
    let mut solver = Box::new(EmdSolver::<64>::new());
    let mut rng = Rng(64);
    for g in GROUNDS {
        let one = [Feature::new([10.0, 179.0, -179.0], 0.3, 1.0)];
        for uniform in [true, false] {
            let mut many = uniform_set(&mut rng, 64, -300.0, 300.0);
            if !uniform {
                random_masses(&mut rng, &mut many);
            }
            // The flow is forced: all of the single point's mass goes to each point.
            let m = masses(&many);
            let want: f64 = many
                .iter()
                .zip(&m)
                .map(|(f, w)| w * ref_ground(&one[0], f, g.lambda, g.kind))
                .sum();
            for got in [solver.emd(&one, &many, &g), solver.emd(&many, &one, &g)] {
                assert!(
                    matches!(got, Ok(d) if close(d, want)),
                    "{g:?} uniform={uniform}: {got:?}, closed form {want}"
                );
            }
        }
    }
}

#[test]
fn regression_full_capacity_64() {
    let mut solver = Box::new(EmdSolver::<64>::new());
    let mut rng = Rng(6464);
    let g = GROUNDS[3];
    let a = uniform_set(&mut rng, 64, -400.0, 400.0);
    let mut b = uniform_set(&mut rng, 64, -400.0, 400.0);
    random_masses(&mut rng, &mut b);
    let want = lp_emd(&a, &b, g.lambda, g.kind).cost;
    let got = solver.emd(&a, &b, &g);
    assert!(matches!(got, Ok(d) if close(d, want)), "{got:?}, LP {want}");
}
